"""hy51lib: spin-orbit resonances of high-eccentricity asteroids.

Reference companion to Makarov, Goldin & Veras, "Spin-orbit resonances of
high-eccentricity asteroids: regular, switching, and jumping".

Layers, each importing only the ones below it (``tests/test_layers.py``):

* ``core/``: numba kernels only (floats and arrays in; no I/O, threads or caches):
  ``kepler``, ``dop853``, ``taylor``, the right-hand sides and their integrators
  (``planar``, ``tangent``, ``euler3d``), ``spline``, ``tuplemap`` (the map walker),
  ``track``.
* ``body``, ``_validate``, ``bisect``: parameters, the one set of input checks, the one
  bisection.
* ``run/``: how work runs: ``store`` (hashes, atomic caches), ``ensemble`` (seeds,
  executors, checkpoints), ``paths`` (the folders), ``outputs`` (results and figures).
* the validated public API: ``planar``, ``euler3d``, ``gali``, ``tables``, ``fastmap``,
  ``islands``, ``catalogue``, ``classify``, ``direct``, returning result dataclasses.
* ``studies/``: one ``compute(params) -> dict`` per section of the paper.
* ``publish/``: ``report`` (results -> REPRODUCTION.md), ``pipeline`` (papermill).
* ``testing/``: ``peers`` (the heyoka.py references of the tests and benchmarks).
"""
import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path


def _configure_numba_cache():
    """Key numba's on-disk cache by a hash of every source file of the package.

    Numba invalidates a cached kernel only when *its own* file changes; a kernel that
    calls a jitted function of another module (planar -> taylor, gali -> planar, ...)
    would otherwise keep the callee's old machine code after an edit.  A cache folder
    named by the hash of all sources (and numba's version) makes any change a clean
    recompile.  An explicit ``NUMBA_CACHE_DIR`` is respected.
    """
    import numba

    if _os.environ.get("NUMBA_CACHE_DIR"):
        return
    h = _hashlib.sha256(numba.__version__.encode())
    pkg = _Path(__file__).parent
    for f in sorted(pkg.rglob("*.py")):      # every subfolder: core/ kernels call each other
        h.update(f.relative_to(pkg).as_posix().encode())
        h.update(f.read_bytes())
    base = _Path(_os.environ.get("HY51_CACHE_HOME")
                 or _Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache") / "hy51lib")
    numba.config.CACHE_DIR = str(base / "numba" / h.hexdigest()[:16])


_configure_numba_cache()

from .body import HY51, HY51_3D, Body, moments_from_ratios  # noqa: E402

__version__ = "0.1.0"
__all__ = ["Body", "HY51", "HY51_3D", "moments_from_ratios", "__version__"]
