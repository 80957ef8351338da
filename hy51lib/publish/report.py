"""The reproduction table: the paper's values beside ours (results -> REPRODUCTION.md).

The paper's values live in one data file, ``reference/paper_values.yaml``; ours come
only from ``results/paper/*.json``.  ``write_reproduction()`` puts them side by side.
A row compares only a result of one of the paper's own bodies (``paper: true`` in
``reference/bodies.yaml``); a result of another body is listed with status *other body*.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..run.paths import project_root
from ..run.outputs import is_paper_body, load_results, recorded_body
from ..run.store import atomic_write_text

__all__ = ["reference_rows", "of_the_papers_body", "reproduction_table", "write_reproduction"]


# ----------------------------------------------------------------------------- table

def reference_rows(root=None):
    """The rows of ``reference/paper_values.yaml`` (list of dicts)."""
    import yaml
    root = Path(root) if root is not None else project_root()
    return yaml.safe_load((root / "reference" / "paper_values.yaml").read_text())["rows"]


def of_the_papers_body(doc):
    """Whether a results document is of one of the paper's bodies.

    By ``run.outputs.is_paper_body``; a document that records no body was written when
    every section was of 2006 HY51: it is."""
    rec = recorded_body(doc)
    return rec is None or is_paper_body(rec)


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


def text_table(columns, keys, width=12):
    """A fixed-width text table for a notebook: one row per key, one column per entry
    of ``columns`` (``{column name: {key: value}}``), values as REPRODUCTION.md writes
    them (a missing value is "—")."""
    w0 = max(len(k) for k in keys) + 2
    lines = [" " * w0 + "".join(f"{c:>{width}s}" for c in columns)]
    for k in keys:
        lines.append(f"{k:<{w0}s}" + "".join(f"{_fmt(col.get(k)):>{width}s}"
                                             for col in columns.values()))
    return "\n".join(lines)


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


def _compare_above(row, bound):
    """(difference text, status) of a row whose value was not reached within the run:
    it lies above ``bound`` (a row's ``unreached`` names the key of the bound, e.g. a
    capture quantile beyond the orbits walked).  It *differs* when the bound alone puts
    it outside the tolerance, else it is *undetermined*."""
    paper = row.get("paper")
    kind = row.get("compare", "abs")
    if paper is None or kind == "info":
        return "—", "reported"
    b = float(paper)
    tol = float(row.get("tolerance", 0.0))
    if kind == "at_least":           # above a bound at or over the paper's: holds
        return f"> {bound - b:+.3g}", "agrees" if bound >= b else "undetermined"
    out = {"abs": bound - b > tol, "rel": bound - b > tol * abs(b),
           "factor": b > 0 and bound / b > tol, "at_most": bound > b}.get(kind)
    if out is None:
        raise ValueError(f"compare {kind!r} of row {row.get('key')} has no lower-bound form")
    return f"> {bound - b:+.3g}", "differs" if out else "undetermined"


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
        if doc is not None and not of_the_papers_body(doc):
            rows.append({**row, "ours": _lookup(doc, row["key"]),
                         "ours_text": _fmt(_lookup(doc, row["key"])), "difference": "—",
                         "status": "other body",
                         "commit": doc.get("_meta", {}).get("commit")})
            continue
        ours = None if doc is None else _lookup(doc, row["key"])
        bound = None if doc is None or ours is not None or not row.get("unreached") else \
            _lookup(doc, row["unreached"])
        if bound is not None:
            diff, status = _compare_above(row, float(bound))
            text = f"> {_fmt(float(bound))}"
        else:
            diff, status = _compare(row, ours)
            text = _fmt(ours)
        rows.append({**row, "ours": ours, "ours_text": text, "difference": diff,
                     "status": status,
                     "commit": None if doc is None else doc.get("_meta", {}).get("commit")})
    return rows


def write_reproduction(root=None, mode="paper", path=None):
    """Regenerate ``REPRODUCTION.md`` from ``results/<mode>/`` and the reference file."""
    root = Path(root) if root is not None else project_root()
    rows = reproduction_table(root, mode)
    lines = ["# Reproduction table", "",
             "Generated by `python -m hy51lib.publish.pipeline report` from `results/paper/*.json` "
             "(ours) and `reference/paper_values.yaml` (the paper's). Do not edit by hand.", "",
             "Status: *agrees* — within the stated tolerance (a bound the paper states is "
             "compared as a bound: ≤ paper, ≥ paper); *differs* — outside it (every such row "
             "has a note); *reported* — the paper states no value to compare with (its "
             "paper column is empty); *undetermined* — ours was not reached within the run "
             "(\"> bound\") and the bound does not decide; *not computed* — its section has "
             "not run in paper mode yet; *other body* — the result is of a body that is not "
             "the paper's (`reference/bodies.yaml`), so nothing is compared.", "",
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
                     f"{_fmt(r.get('paper'))} | {r['ours_text']} | {r['difference']} | "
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
                          f"{meta.get('cores', '—')} | {meta.get('cpu') or '—'} "
                          f"| {meta.get('commit') or '—'} | {meta.get('date', '—')} |")
    if timing:
        lines += ["## Runs behind these numbers", "",
                  "Wall time of the last notebook run (short when it reloaded cached results) "
                  "and, where the section records it, of the computation behind them.", "",
                  "| section | last run (s) | computation (s) | cores | CPU | commit | date |",
                  "|---|---|---|---|---|---|---|", *timing, ""]
    notes = [r for r in rows if r.get("note")]
    if notes:
        lines += ["## Notes", ""]
        lines += [f"- `{r['section']}.{r['key']}`: {r['note']}" for r in notes]
        lines.append("")
    out = Path(path) if path is not None else root / "REPRODUCTION.md"
    atomic_write_text(out, "\n".join(lines))
    return out
