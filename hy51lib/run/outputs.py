"""Writing a section's outputs: its statistics (``results/<mode>/<section>.json``) and figures.

Folders come from ``run.paths.folders``; JSON values from ``run.store.to_jsonable``.
"""
from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
from pathlib import Path

from .paths import folders, project_root
from .store import atomic_write_text, to_jsonable

__all__ = ["save_results", "load_results", "savefig", "provenance"]


def _git_commit(root):
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                              capture_output=True, text=True, timeout=10).stdout.strip() or None
    except Exception:
        return None


def _cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def provenance() -> dict:
    """Where a result was computed: Python, machine architecture, CPU model, cores."""
    return {"python": platform.python_version(), "machine": platform.machine(),
            "cpu": _cpu_model(), "cores": os.cpu_count()}


def save_results(section, mode, stats, parameters=None, root=None) -> Path:
    """Write ``results/<mode>/<section>.json`` atomically.

    Parameters
    ----------
    section : str
        Notebook/section name (``switching``, ``captures``, ...).
    mode : {"paper", "ci"}
    stats : dict
        Every statistic the section computes (plain values, lists, numpy values).
    parameters : dict, optional
        The notebook's parameters, recorded beside the statistics.
    """
    from .. import __version__
    root = Path(root) if root is not None else project_root()
    out = folders(mode, root)["results"] / f"{section}.json"
    doc = {"section": section, "mode": mode, **to_jsonable(stats),
           "_meta": {"hy51lib": __version__, "commit": _git_commit(root),
                     "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                     **provenance(),
                     "parameters": to_jsonable(parameters or {})}}
    atomic_write_text(out, json.dumps(doc, indent=2, sort_keys=False) + "\n")
    return out


def load_results(section, mode="paper", root=None):
    """The stored statistics of a section, or None."""
    root = Path(root) if root is not None else project_root()
    f = folders(mode, root)["results"] / f"{section}.json"
    if not f.exists():
        return None
    return json.loads(f.read_text())


def savefig(fig, section, name, mode, root=None):
    """Save a figure as ``<section>-<name>.pdf`` and ``.png`` in the mode's figure folder."""
    d = folders(mode, root)["figures"]
    stem = d / f"{section}-{name}"
    # no creation date in the PDF: an unchanged figure gives an unchanged file
    fig.savefig(stem.with_suffix(".pdf"), bbox_inches="tight", metadata={"CreationDate": None})
    fig.savefig(stem.with_suffix(".png"), dpi=150, bbox_inches="tight")
    return stem.with_suffix(".png")
