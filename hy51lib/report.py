"""Where results go, and the reproduction table (results -> REPRODUCTION.md).

Modes keep smoke runs away from the paper's outputs:

=========  ===============================  ===============================
mode       statistics, executed notebooks   figures
=========  ===============================  ===============================
``paper``  ``results/paper/``               ``figures/``
``ci``     ``results/ci/``                  ``results/ci/figures/``
=========  ===============================  ===============================

Heavy intermediate data (sections, tables, ensembles) are cached under
``.cache/<mode>/`` by ``store.memo`` so plotting never reruns a simulation.

The paper's values live in one data file, ``reference/paper_values.yaml``; ours come
only from ``results/paper/*.json``.  ``write_reproduction()`` puts them side by side.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
import subprocess
from pathlib import Path

import numpy as np

from .store import atomic_write_text

__all__ = ["MODES", "project_root", "paths", "save_results", "load_results", "savefig",
           "reference_rows", "reproduction_table", "write_reproduction", "to_jsonable"]

MODES = ("paper", "ci")


def project_root() -> Path:
    """The repository root: ``$HY51_ROOT``, else the first parent holding ``reference/``."""
    env = os.environ.get("HY51_ROOT")
    if env:
        return Path(env).resolve()
    here = Path.cwd().resolve()
    for d in (here, *here.parents):
        if (d / "reference" / "paper_values.yaml").exists():
            return d
    pkg = Path(__file__).resolve().parent.parent
    if (pkg / "reference" / "paper_values.yaml").exists():
        return pkg
    return here


def _check_mode(mode):
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    return mode


def paths(mode, root=None) -> dict:
    """Output folders of a mode: ``results``, ``figures``, ``notebooks``, ``cache``."""
    _check_mode(mode)
    root = Path(root) if root is not None else project_root()
    res = root / "results" / mode
    d = {"results": res,
         "figures": root / "figures" if mode == "paper" else res / "figures",
         "notebooks": res / "notebooks",
         "cache": root / ".cache" / mode}
    for p in d.values():
        p.mkdir(parents=True, exist_ok=True)
    return d


def to_jsonable(obj):
    """Convert numpy scalars/arrays and non-finite floats into plain JSON values."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def _git_commit(root):
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                              capture_output=True, text=True, timeout=10).stdout.strip() or None
    except Exception:
        return None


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
    from . import __version__
    root = Path(root) if root is not None else project_root()
    out = paths(mode, root)["results"] / f"{section}.json"
    doc = {"section": section, "mode": mode, **to_jsonable(stats),
           "_meta": {"hy51lib": __version__, "commit": _git_commit(root),
                     "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                     "python": platform.python_version(), "machine": platform.machine(),
                     "cores": os.cpu_count(),
                     "parameters": to_jsonable(parameters or {})}}
    atomic_write_text(out, json.dumps(doc, indent=2, sort_keys=False) + "\n")
    return out


def load_results(section, mode="paper", root=None):
    """The stored statistics of a section, or None."""
    root = Path(root) if root is not None else project_root()
    f = root / "results" / mode / f"{section}.json"
    if not f.exists():
        return None
    return json.loads(f.read_text())


def savefig(fig, section, name, mode, root=None):
    """Save a figure as ``<section>-<name>.pdf`` and ``.png`` in the mode's figure folder."""
    d = paths(mode, root)["figures"]
    stem = d / f"{section}-{name}"
    # no creation date in the PDF: an unchanged figure gives an unchanged file
    fig.savefig(stem.with_suffix(".pdf"), bbox_inches="tight", metadata={"CreationDate": None})
    fig.savefig(stem.with_suffix(".png"), dpi=150, bbox_inches="tight")
    return stem.with_suffix(".png")


# ----------------------------------------------------------------------------- table

def reference_rows(root=None):
    """The rows of ``reference/paper_values.yaml`` (list of dicts)."""
    import yaml
    root = Path(root) if root is not None else project_root()
    return yaml.safe_load((root / "reference" / "paper_values.yaml").read_text())["rows"]


def _lookup(doc, key):
    cur = doc
    for part in key.split("."):
        if isinstance(cur, dict) and part in cur:
            cur = cur[part]
        else:
            return None
    return cur


def _fmt(v):
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if v == 0:
            return "0"
        a = abs(v)
        if 100 <= a < 1e5:
            return f"{v:.8g}"  # spin rates: the paper quotes up to 8 digits
        return f"{v:.4g}" if 1e-3 <= a < 100 else f"{v:.3g}"
    if isinstance(v, list):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


def _compare(row, ours):
    """(difference text, status) of one row."""
    paper = row.get("paper")
    kind = row.get("compare", "abs")
    if ours is None:
        return "—", "not computed"
    if kind == "info" or paper is None:
        return "—", "reported"
    if kind == "equal":
        return "—", "agrees" if ours == paper else "differs"
    if kind == "bool":
        return "—", "agrees" if bool(ours) == bool(paper) else "differs"
    if kind in ("abs", "rel", "factor"):
        if isinstance(ours, list) or isinstance(paper, list):
            a = np.atleast_1d(np.asarray(ours, dtype=float))
            b = np.atleast_1d(np.asarray(paper, dtype=float))
            if a.shape != b.shape:
                return "—", "differs"
            diff = a - b
            txt = ", ".join(_fmt(float(x)) for x in diff)
        else:
            a, b = float(ours), float(paper)
            diff = np.array([a - b])
            txt = f"{a - b:+.3g}"
        tol = float(row.get("tolerance", 0.0))
        if kind == "abs":
            ok = np.all(np.abs(diff) <= tol)
        elif kind == "rel":
            ok = np.all(np.abs(diff) <= tol * np.abs(b))
        else:  # factor: within a multiplicative factor
            ok = np.all((np.asarray(a) > 0) & (np.maximum(a / b, b / a) <= tol))
        return txt, "agrees" if ok else "differs"
    if kind == "at_most":
        return f"{float(ours) - float(paper):+.3g}", "agrees" if float(ours) <= float(paper) else "differs"
    if kind == "at_least":
        return f"{float(ours) - float(paper):+.3g}", "agrees" if float(ours) >= float(paper) else "differs"
    raise ValueError(f"unknown compare kind {kind!r} in row {row.get('key')}")


def reproduction_table(root=None, mode="paper"):
    """Rows (dicts) of the reproduction table: paper value, ours, difference, status."""
    root = Path(root) if root is not None else project_root()
    cache = {}
    rows = []
    for row in reference_rows(root):
        sec = row["section"]
        if sec not in cache:
            cache[sec] = load_results(sec, mode, root)
        doc = cache[sec]
        ours = None if doc is None else _lookup(doc, row["key"])
        diff, status = _compare(row, ours)
        rows.append({**row, "ours": ours, "difference": diff, "status": status,
                     "commit": None if doc is None else doc.get("_meta", {}).get("commit")})
    return rows


def write_reproduction(root=None, mode="paper", path=None):
    """Regenerate ``REPRODUCTION.md`` from ``results/<mode>/`` and the reference file."""
    root = Path(root) if root is not None else project_root()
    rows = reproduction_table(root, mode)
    lines = ["# Reproduction table", "",
             "Generated by `python -m hy51lib.pipeline report` from `results/paper/*.json` "
             "(ours) and `reference/paper_values.yaml` (the paper's). Do not edit by hand.", "",
             "Status: *agrees* — within the stated tolerance; *differs* — outside it (see the "
             "notes); *reported* — the paper gives no number to compare with; "
             "*not computed* — its section has not run in paper mode yet.", "",
             "| where | quantity | paper | ours | difference | tolerance | status |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        tol = r.get("tolerance")
        tol_txt = "—" if tol is None else (f"×{tol}" if r.get("compare") == "factor" else
                                           (f"±{tol}" if r.get("compare", "abs") == "abs" else
                                            f"{r.get('compare')} {tol}"))
        if r.get("compare") in ("equal", "bool", "info"):
            tol_txt = r.get("compare")
        elif r.get("compare") in ("at_least", "at_most"):
            tol_txt = "≥ paper" if r["compare"] == "at_least" else "≤ paper"
        lines.append(f"| {r['where']} | {r['quantity']} (`{r['section']}.{r['key']}`) | "
                     f"{_fmt(r.get('paper'))} | {_fmt(r['ours'])} | {r['difference']} | "
                     f"{tol_txt} | {r['status']} |")
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    lines += ["", "Summary: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())), ""]
    timing = []
    for sec in sorted({r["section"] for r in rows}):
        doc = load_results(sec, mode, root)
        if doc is not None:
            meta = doc.get("_meta", {})
            compute = doc.get("compute_wall_seconds", doc.get("compute_seconds_total"))
            timing.append(f"| {sec} | {_fmt(doc.get('wall_seconds'))} | {_fmt(compute)} | "
                          f"{meta.get('cores', '—')} "
                          f"| {meta.get('commit') or '—'} | {meta.get('date', '—')} |")
    if timing:
        lines += ["## Runs behind these numbers", "",
                  "Wall time of the last notebook run (short when it reloaded cached results) "
                  "and, where the section records it, of the computation behind them.", "",
                  "| section | last run (s) | computation (s) | cores | commit | date |",
                  "|---|---|---|---|---|---|", *timing, ""]
    notes = [r for r in rows if r.get("note")]
    if notes:
        lines += ["## Notes", ""]
        lines += [f"- `{r['section']}.{r['key']}`: {r['note']}" for r in notes]
        lines.append("")
    out = Path(path) if path is not None else root / "REPRODUCTION.md"
    atomic_write_text(out, "\n".join(lines))
    return out
