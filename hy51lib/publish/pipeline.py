"""Execute the section notebooks with papermill and regenerate the reproduction table.

Usage::

    python -m hy51lib.publish.pipeline run --mode paper              # every section, paper values
    python -m hy51lib.publish.pipeline run --mode ci switching       # one section, CI values
    python -m hy51lib.publish.pipeline run --mode paper jumping -p n_orbits=80
    python -m hy51lib.publish.pipeline report                        # REPRODUCTION.md only

Sources are jupytext percent-format scripts ``notebooks/<section>.py`` whose first
code cell is tagged ``parameters`` (the paper's values).  In CI mode the values of
``notebooks/ci.yaml`` are injected; ``-p name=value`` injects more.  The executed
notebook is written to ``results/<mode>/notebooks/<section>.ipynb``.
"""
from __future__ import annotations

import argparse
import ast
import os
import sys
import time
from pathlib import Path

from ..run.paths import folders, project_root, relative
from .report import write_reproduction

__all__ = ["SECTIONS", "NOTEBOOKS", "available_sections", "ci_parameters", "execute", "main"]

#: The paper's sections, in the order their notebooks run.
SECTIONS = ("switching", "jumping", "island964", "chain", "atlas", "sigma_e", "euler3d", "captures")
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


def execute(section, mode="paper", extra=None, root=None, log_output=False):
    """Execute one section's notebook; return the path of the executed notebook.

    Parameters
    ----------
    section : str
        Name of ``notebooks/<section>.py``.
    mode : {"paper", "ci"}
    extra : dict, optional
        More parameters to inject (override both the notebook and ci.yaml).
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
    out_dir = folders(mode, root)["notebooks"]
    nb = jupytext.read(src)
    nb.metadata.setdefault("kernelspec", {"name": "python3", "display_name": "Python 3",
                                          "language": "python"})
    src_ipynb = out_dir / f".{section}.input.ipynb"
    jupytext.write(nb, src_ipynb)
    out = out_dir / f"{section}.ipynb"
    t0 = time.perf_counter()
    # The kernel draws with the inline backend whatever MPLBACKEND the caller set (the
    # Makefile sets Agg for scripts): the executed notebooks must show their figures.
    saved_backend = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
    try:
        pm.execute_notebook(str(src_ipynb), str(out), parameters=params, cwd=str(root),
                            kernel_name="python3", log_output=log_output, progress_bar=False)
    finally:
        if saved_backend is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = saved_backend
        src_ipynb.unlink(missing_ok=True)
        _relative_metadata(out, section, root)
    print(f"[{mode}] {section}: {time.perf_counter() - t0:.1f} s -> {relative(out, root)}")
    return out


def _relative_metadata(path, section, root):
    """Papermill records the absolute input and output paths of a run in the notebook's
    metadata; a committed notebook must hold no path of the machine it ran on."""
    import json
    if not path.exists():
        return
    nb = json.loads(path.read_text())
    pm_meta = nb.get("metadata", {}).get("papermill")
    if not pm_meta:
        return
    pm_meta["input_path"] = f"notebooks/{section}.py"
    pm_meta["output_path"] = relative(path, root)
    path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")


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


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m hy51lib.publish.pipeline", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="execute notebooks")
    run.add_argument("sections", nargs="*", help="default: all")
    run.add_argument("--mode", choices=("paper", "ci"), default="paper")
    run.add_argument("-p", action="append", metavar="NAME=VALUE", help="inject a parameter")
    run.add_argument("--log-output", action="store_true")
    sub.add_parser("report", help="regenerate REPRODUCTION.md from results/paper")
    args = ap.parse_args(argv)
    root = project_root()
    if args.cmd == "report":
        print(write_reproduction(root))
        return 0
    sections = args.sections or available_sections(root)
    extra = _parse_kv(args.p)
    failed = []
    for s in sections:
        try:
            execute(s, args.mode, extra, root, log_output=args.log_output)
        except Exception as exc:  # keep going, report at the end
            print(f"[{args.mode}] {s}: FAILED: {exc}", file=sys.stderr)
            failed.append(s)
    if args.mode == "paper":
        print(write_reproduction(root))
    if failed:
        print(f"failed sections: {failed}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
