"""hy51lib: spin-orbit resonances of high-eccentricity asteroids.

Reference companion to Makarov, Goldin & Veras, "Spin-orbit resonances of
high-eccentricity asteroids: regular, switching, and jumping".

Layers, each importing only the ones below it (``tests/test_layers.py``):

* ``core/``: numba kernels only (floats and arrays in; no I/O, threads or caches):
  ``kepler``, ``dop853``, ``taylor``, ``taylor_tangent``, the right-hand sides and their
  integrators (``planar``, ``tangent``, ``euler3d``), the fast maps' one walker
  (``walker``, ``detector``) and their steps (``bspline``, ``symplectic``,
  ``halforbit``, ``published``, ``ode``), ``track``.
* ``body``, ``_validate``, ``bisect``: parameters, the one set of input checks, the one
  bisection.
* ``run/``: how work runs: ``store`` (hashes, atomic caches), ``ensemble`` (seeds,
  executors, checkpoints), ``paths`` (the folders), ``outputs`` (results and figures).
* the validated public API: ``planar``, ``euler3d``, ``gali``, ``maps/`` (the fast maps:
  ``grid``, ``bspline``, ``symplectic``, ``halforbit``, ``published``, ``ode``,
  ``diagnostics``, ``cache``;
  ``maps.load(kind, body, mode)``), ``fastmap`` (walks, ensembles, the capture
  detector), ``islands``, ``catalogue``, ``classify``, ``direct``, returning result
  dataclasses.
* ``studies/``: one ``compute(params) -> dict`` per section of the paper.
* ``publish/``: ``report`` (results -> REPRODUCTION.md), ``pipeline`` (papermill).
* ``testing/``: ``peers`` (the heyoka.py references of the tests and benchmarks).
"""
import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path


def _code_digest(path):
    """SHA-256 of a source file's code: its syntax tree without docstrings (comments,
    layout and line numbers are not in the tree), so that editing prose changes it not."""
    import ast
    tree = ast.parse(path.read_bytes())
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
                and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return _hashlib.sha256(ast.dump(tree).encode()).hexdigest()


def _configure_numba_cache():
    """Key numba's on-disk cache by a hash of the code of every kernel module (``core/``,
    the only jitted code of the package) and numba's version.

    Numba invalidates a cached kernel only when *its own* file changes; a kernel that
    calls a jitted function of another module (the walker -> a map's step, planar ->
    taylor, ...) would otherwise keep the callee's old machine code after an edit.  A
    cache folder named by the hash of all kernel sources makes any change of code a clean
    recompile, while an edit of docstrings or comments recompiles nothing
    (``_code_digest``).  Each file's digest is remembered by (size, mtime) in the cache
    folder, so an import parses only the files that changed.  An explicit
    ``NUMBA_CACHE_DIR`` is respected.
    """
    import json

    import numba

    if _os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = _Path(_os.environ.get("HY51_CACHE_HOME")
                 or _Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache") / "hy51lib")
    memo_file = base / "numba" / "code-digests.json"
    try:
        memo = json.loads(memo_file.read_text())
    except (OSError, ValueError):
        memo = {}
    h = _hashlib.sha256(numba.__version__.encode())
    core = _Path(__file__).parent / "core"
    fresh = {}
    for f in sorted(core.rglob("*.py")):
        st = f.stat()
        stamp = [st.st_size, st.st_mtime_ns]
        name = f.relative_to(core).as_posix()
        got = memo.get(name)
        digest = got[1] if got and got[0] == stamp else _code_digest(f)
        fresh[name] = [stamp, digest]
        h.update(name.encode())
        h.update(digest.encode())
    if fresh != memo:
        try:
            memo_file.parent.mkdir(parents=True, exist_ok=True)
            tmp = memo_file.with_name(f".{memo_file.name}.{_os.getpid()}.tmp")
            tmp.write_text(json.dumps(fresh))
            _os.replace(tmp, memo_file)
        except OSError:
            pass
    numba.config.CACHE_DIR = str(base / "numba" / h.hexdigest()[:16])


_configure_numba_cache()

from .body import HY51, HY51_3D, Body, moments_from_ratios  # noqa: E402

__version__ = "0.1.0"
__all__ = ["Body", "HY51", "HY51_3D", "moments_from_ratios", "__version__"]
