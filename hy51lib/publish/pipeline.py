"""Execute the section notebooks with papermill and regenerate the reproduction table.

Usage::

    python -m hy51lib.publish.pipeline run --mode paper              # every section, paper values
    python -m hy51lib.publish.pipeline run --mode ci switching       # one section, CI values
    python -m hy51lib.publish.pipeline run --mode paper jumping -p n_orbits=80
    python -m hy51lib.publish.pipeline run --mode paper --scheduler tcp://host:8786
    python -m hy51lib.publish.pipeline run --mode ci --body phaethon    # another body
    python -m hy51lib.publish.pipeline report                        # REPRODUCTION.md only

Sources are jupytext percent-format scripts ``notebooks/<section>.py`` whose first
code cell is tagged ``parameters`` (the paper's values).  In CI mode the values of
``notebooks/ci.yaml`` are injected; ``-p name=value`` injects more.  A name that the
parameters cell does not assign is an error, raised before anything runs or is written.
The executed notebook is written to ``results/<mode>/notebooks/<section>.ipynb`` (of a
body that is not the paper's, to its own folder: ``results/<output>/<mode>/notebooks/``,
``run.outputs.output_of``).  ``--body KEY`` injects the parameters of a body of
``reference/bodies.yaml`` into every section that applies to it and skips the others,
saying why (``PAPER_BODY_ONLY``, ``SECTIONS_3D``).

Runs side by side on one checkout are safe: every run works on temporary files of its
own (unique names) and replaces its outputs atomically, so no run ever reads another's
half-written file; two runs of one section (and mode) serialise on a lock file
(``lock_path``: in the system's temporary directory, keyed by the output folder, so a
run whose parameters are refused leaves nothing in the checkout), the later one saying
whom it waits for.
"""
from __future__ import annotations

import argparse
import ast
import contextlib
import fcntl
import hashlib
import json
import os
import socket
import sys
import tempfile
import time
from pathlib import Path

from ..run.outputs import bodies, output_of
from ..run.paths import folders, project_root, relative
from ..run.store import atomic_write_text
from .claims import write_claims
from .glance import write_glance
from .report import write_reproduction

__all__ = ["SECTIONS", "NOTEBOOKS", "available_sections", "ci_parameters", "parameter_names",
           "check_parameters", "lock_path", "section_lock", "execute", "main"]

#: The paper's sections, in the order their notebooks run.
SECTIONS = ("switching", "jumping", "island964", "chain", "atlas", "sigma_e", "euler3d", "captures",
            "ground_truth", "eccentricity")
#: Every notebook the pipeline runs: the sections, then the explorer for readers.
NOTEBOOKS = SECTIONS + ("explore",)


def available_sections(root=None):
    root = Path(root) if root is not None else project_root()
    return [s for s in NOTEBOOKS if (root / "notebooks" / f"{s}.py").exists()]


def ci_parameters(section, root=None) -> dict:
    """The CI-mode parameter overrides of a section (``notebooks/ci.yaml``)."""
    import yaml
    root = Path(root) if root is not None else project_root()
    f = root / "notebooks" / "ci.yaml"
    data = yaml.safe_load(f.read_text()) if f.exists() else {}
    return dict((data or {}).get(section, {}) or {})


def _parameters_cell(section, root=None) -> list:
    """The statements of the ``parameters`` cell of ``notebooks/<section>.py`` (parsed
    from the source, nothing executed)."""
    import jupytext
    root = Path(root) if root is not None else project_root()
    nb = jupytext.read(root / "notebooks" / f"{section}.py")
    for cell in nb.cells:
        if cell.cell_type == "code" and "parameters" in cell.metadata.get("tags", []):
            return ast.parse(cell.source).body
    raise ValueError(f"notebooks/{section}.py has no cell tagged 'parameters'")


def parameter_names(section, root=None) -> list:
    """The names the ``parameters`` cell of ``notebooks/<section>.py`` assigns."""
    names = []
    for node in _parameters_cell(section, root):
        targets = node.targets if isinstance(node, ast.Assign) else (
            [node.target] if isinstance(node, (ast.AnnAssign, ast.AugAssign)) else [])
        names += [t.id for t in targets if isinstance(t, ast.Name)]
    return names


def notebook_parameters(section, root=None) -> dict:
    """The values the ``parameters`` cell of ``notebooks/<section>.py`` assigns (literals
    only)."""
    return {t.id: ast.literal_eval(node.value) for node in _parameters_cell(section, root)
            if isinstance(node, ast.Assign) for t in node.targets if isinstance(t, ast.Name)}


def output_for(section, params, root=None):
    """The output folder (``run.outputs.output_of``) of a run of ``section`` with the
    injected ``params``: None for the paper's bodies.  A body the parameters do not make
    (a bad value) gives None: the notebook's own validation then refuses it."""
    values = {**notebook_parameters(section, root), **params}
    try:
        return output_of(values, root)
    except ValueError:
        return None


#: Sections about the paper's body alone, with the reason: with another body
#: (``run --body``) they are skipped, saying why.
PAPER_BODY_ONLY = {
    "switching": "it starts on 2006 HY51's 4169:4 switching resonance (1042.25 n)",
    "jumping": "it starts on 2006 HY51's jumping resonance (958.58 n)",
    "island964": "it measures 2006 HY51's 964:1 island",
    "chain": "it measures 2006 HY51's 1927:2, 1929:2, 1931:2 chain",
    "euler3d": "it follows 2006 HY51's 964:1 resonance in 3D",
    "eccentricity": "it varies 2006 HY51's eccentricity (give another body's period and "
                    "sigma to it by hand, -p)",
}
def _without_hy51_maps(names):
    """The map kinds or grids of a run without the authors' (``published``) and without
    the half-orbit map (its grids, ``maps.halforbit.GRIDS``, are 2006 HY51's)."""
    return [k for k in names if k not in ("published", "halforbit")]


#: What a run of another body injects into a section besides the body: its ranges
#: derived from the body (``maps.grid.sea_starts`` and ``spin_range``), not 2006 HY51's
#: 0-970 n starts, 15-1090 n fidelity test and 100 n low end; no authors' map (their
#: grid and FITPACK fit are 2006 HY51's); the atlas near the top of the body's sea, and
#: the sigma-e map of the body's own lowest stable aligned resonance there, about its e.
DERIVED = {"ground_truth": {"omega0_range": "auto"},
           "atlas": {"omega_min": "auto", "omega_max": "auto", "zooms": "auto"},
           "sigma_e": {"omega0": "auto", "e_range": "auto"},
           "captures": {"omega0_range": "auto", "fidelity_range": "auto",
                        "low_end_max_n": "auto", "map_kinds": _without_hy51_maps,
                        "refinement_grids": _without_hy51_maps}}
#: Sections whose body is given by its principal moments (the others by sigma).
SECTIONS_3D = ("euler3d",)


def body_sections(key, sections, root=None, mode="paper"):
    """The sections a run of the body ``key`` of ``reference/bodies.yaml`` runs, their
    injected body parameters, and the skipped ones with the reason.

    Returns
    -------
    (list of str, dict, dict)
        Sections to run, ``{section: parameters}`` (``body.body_params``, and for another
        body than the paper's the ``DERIVED`` ones), ``{section: reason}``.
    """
    known = bodies(root)
    if key not in known:
        raise ValueError(f"body must be a key of reference/bodies.yaml ({', '.join(known)}), "
                         f"got {key!r}")
    entry = known[key]
    three_d = "moments" in entry["params"]
    run, skipped = [], {}
    for s in sections:
        if (s in SECTIONS_3D) != three_d:
            skipped[s] = ("the body has no principal moments (the 3D model needs A, B, C)"
                          if not three_d else "the body is given by its moments, for the 3D "
                          "model only")
        elif not entry["paper"] and s in PAPER_BODY_ONLY:
            skipped[s] = PAPER_BODY_ONLY[s]
        else:
            run.append(s)
    params = {}
    for s in run:
        params[s] = dict(entry["params"])
        if not entry["paper"]:
            # a callable of DERIVED maps the value the run would otherwise have
            current = {**notebook_parameters(s, root),
                       **(ci_parameters(s, root) if mode == "ci" else {})}
            params[s].update({k: v(current[k]) if callable(v) else v
                              for k, v in DERIVED.get(s, {}).items()})
    return run, params, skipped


def check_parameters(section, params, root=None):
    """ValueError unless every name of ``params`` is a parameter of the section's
    notebook (its ``parameters`` cell); the error names the unknown ones and the accepted
    names."""
    known = parameter_names(section, root)
    bad = sorted(set(params) - set(known))
    if bad:
        raise ValueError(f"unknown parameter{'s' if len(bad) > 1 else ''} {', '.join(bad)} "
                         f"for section {section!r}; accepted names: {', '.join(known)}")


def lock_path(section, mode, root=None, output=None):
    """The lock file of one section's runs in one checkout and mode.

    It lives in the system's temporary directory, named by a digest of the resolved
    output folder: two checkouts never share a lock, two runs in one checkout always do,
    and nothing is written into the checkout before the notebook's own validation runs.
    """
    out_dir = Path(folders(mode, root, output)["notebooks"]).resolve()
    key = hashlib.sha256(str(out_dir).encode()).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / "hy51lib-locks" / f"{key}-{section}.lock"


@contextlib.contextmanager
def section_lock(section, mode, root=None, wait=True, stream=None, output=None):
    """Hold the lock of one section's run (the file ``lock_path`` names).

    A second run of the same section and mode waits until the first is done, saying
    which run it waits for (``wait=True``), or stops at once with a ``RuntimeError``
    naming it (``wait=False``).  The lock is an ``flock`` on the file, so a killed run
    releases it; the file records the holder (host, pid, start time) for the message.
    """
    stream = stream if stream is not None else sys.stderr
    path = lock_path(section, mode, root, output)
    path.parent.mkdir(parents=True, exist_ok=True)
    fh = open(path, "a+")
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "another run"
            if not wait:
                raise RuntimeError(f"section {section!r} ({mode} mode) is being run by "
                                   f"{holder}") from None
            print(f"[{mode}] {section}: waiting for {holder}", file=stream, flush=True)
            fcntl.flock(fh, fcntl.LOCK_EX)
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()}, started "
                 f"{time.strftime('%Y-%m-%d %H:%M:%S')}")
        fh.flush()
        yield path
    finally:
        fh.close()                      # releases the flock


def execute(section, mode="paper", extra=None, root=None, log_output=False, wait=True):
    """Execute one section's notebook; return the path of the executed notebook.

    Parameters
    ----------
    section : str
        Name of ``notebooks/<section>.py``.
    mode : {"paper", "ci"}
    extra : dict, optional
        More parameters to inject (override both the notebook and ci.yaml); each must
        be a name of the notebook's parameters cell (``check_parameters``).
    wait : bool
        When another run holds the section: wait for it (True) or raise RuntimeError.

    Raises
    ------
    ValueError
        An unknown section or parameter name, before anything runs or is written.
    """
    import jupytext
    import papermill as pm

    root = Path(root) if root is not None else project_root()
    src = root / "notebooks" / f"{section}.py"
    if not src.exists():
        raise ValueError(f"section must be one of {available_sections(root)}, got {section!r}")
    params = {"mode": mode}
    if mode == "ci":
        params.update(ci_parameters(section, root))
    params.update(extra or {})
    check_parameters(section, params, root)
    output = output_for(section, params, root)
    out_dir = folders(mode, root, output)["notebooks"]
    nb = jupytext.read(src)
    nb.metadata.setdefault("kernelspec", {"name": "python3", "display_name": "Python 3",
                                          "language": "python"})
    out = out_dir / f"{section}.ipynb"
    # this run's own temporary files: papermill writes its output as it goes, so the
    # executed notebook replaces ``out`` only when it is complete
    tag = f"{os.getpid()}-{time.monotonic_ns()}"
    src_ipynb = out_dir / f".{section}.{tag}.input.ipynb"
    tmp_out = out_dir / f".{section}.{tag}.ipynb"
    with section_lock(section, mode, root, wait=wait, output=output):
        jupytext.write(nb, src_ipynb)
        t0 = time.perf_counter()
        # The kernel draws with the inline backend whatever MPLBACKEND the caller set (the
        # Makefile sets Agg for scripts): the executed notebooks must show their figures.
        saved_backend = os.environ.get("MPLBACKEND")
        os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
        try:
            pm.execute_notebook(str(src_ipynb), str(tmp_out), parameters=params,
                                cwd=str(root), kernel_name="python3", log_output=log_output,
                                progress_bar=False)
        finally:
            if saved_backend is None:
                os.environ.pop("MPLBACKEND", None)
            else:
                os.environ["MPLBACKEND"] = saved_backend
            src_ipynb.unlink(missing_ok=True)
            if tmp_out.exists():
                _relative_metadata(tmp_out, out, section, root)
                os.replace(tmp_out, out)
    print(f"[{mode}] {section}: {time.perf_counter() - t0:.1f} s -> {relative(out, root)}")
    return out


def _relative_metadata(path, final, section, root):
    """Papermill records the absolute input and output paths of a run in the notebook's
    metadata; a committed notebook must hold no path of the machine it ran on.  Rewrites
    ``path`` (atomically) with the repository-relative ones of ``final``."""
    nb = json.loads(path.read_text())
    pm_meta = nb.get("metadata", {}).get("papermill")
    if not pm_meta:
        return
    pm_meta["input_path"] = f"notebooks/{section}.py"
    pm_meta["output_path"] = relative(final, root)
    atomic_write_text(path, json.dumps(nb, indent=1, ensure_ascii=False) + "\n")


def _parse_kv(items):
    out = {}
    for it in items or []:
        if "=" not in it:
            raise SystemExit(f"-p expects name=value, got {it!r}")
        k, v = it.split("=", 1)
        try:
            out[k] = ast.literal_eval(v)
        except (ValueError, SyntaxError):
            out[k] = v
    return out


def _use_scheduler(address):
    """Check that a Dask scheduler answers at ``address``, then name it to every kernel
    the run starts (``run.ensemble.SCHEDULER_ENV``, inherited by the notebooks)."""
    from ..run.ensemble import SCHEDULER_ENV, scheduler_executor
    if not isinstance(address, str) or "://" not in address:
        raise ValueError(f"scheduler must be an address like tcp://host:8786, got {address!r}")
    try:
        _, threads = scheduler_executor(address)
    except OSError as exc:
        raise OSError(f"no Dask scheduler answers at {address}: {exc}") from None
    os.environ[SCHEDULER_ENV] = address
    print(f"scheduler {address}: {threads} worker threads", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m hy51lib.publish.pipeline", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="execute notebooks")
    run.add_argument("sections", nargs="*", help="default: all")
    run.add_argument("--mode", choices=("paper", "ci"), default="paper")
    run.add_argument("-p", action="append", metavar="NAME=VALUE", help="inject a parameter")
    run.add_argument("--log-output", action="store_true")
    run.add_argument("--no-wait", action="store_true",
                     help="stop at once if another run holds a section, instead of waiting")
    run.add_argument("--body", metavar="KEY", default=None,
                     help="run the sections that apply to this body of reference/bodies.yaml "
                          "(its parameters injected; results in results/KEY/<mode>/)")
    run.add_argument("--scheduler", metavar="ADDRESS", default=None,
                     help="run every study's parallel work on this Dask scheduler "
                          "(tcp://host:8786; the cache folder must be shared with the workers)")
    sub.add_parser("report", help="regenerate REPRODUCTION.md, the README's glance and "
                                  "docs/claims.md from results/paper")
    args = ap.parse_args(argv)
    root = project_root()
    if args.cmd == "report":
        print(write_reproduction(root))
        print(write_glance(root))
        print(write_claims(root))
        return 0
    sections = args.sections or available_sections(root)
    extra = _parse_kv(args.p)
    # every section and every injected name checked before anything runs or is written
    try:
        for s in sections:
            if s not in available_sections(root):
                raise ValueError(f"section must be one of {available_sections(root)}, "
                                 f"got {s!r}")
        extras = {s: dict(extra) for s in sections}
        if args.body is not None:
            sections, given, skipped = body_sections(args.body, sections, root, args.mode)
            # the body is the body: its parameters are not set by hand; the derived
            # ranges are defaults that -p may override
            both = sorted(set(bodies(root)[args.body]["params"]) & set(extra))
            if both:
                raise ValueError(f"--body {args.body} gives {both}: do not set them with -p")
            extras = {s: {**given[s], **extra} for s in sections}
            for s, why in skipped.items():
                print(f"[{args.mode}] {s}: skipped for {args.body}: {why}")
        for s in sections:
            check_parameters(s, {"mode": args.mode, **extras[s]}, root)
        if args.scheduler is not None:
            _use_scheduler(args.scheduler)
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    failed = []
    for s in sections:
        try:
            execute(s, args.mode, extras[s], root, log_output=args.log_output,
                    wait=not args.no_wait)
        except Exception as exc:  # keep going, report at the end
            print(f"[{args.mode}] {s}: FAILED: {exc}", file=sys.stderr)
            failed.append(s)
    if args.mode == "paper" and (args.body is None or bodies(root)[args.body]["paper"]):
        print(write_reproduction(root))
        print(write_glance(root))
        print(write_claims(root))
    if failed:
        print(f"failed sections: {failed}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
