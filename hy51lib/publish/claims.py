"""The book's page "The paper, claim by claim", from the reproduction table's rows.

``reference/claims.yaml`` lists the claims of the paper's abstract, §§2–5 and
conclusions, each with the rows of ``reference/paper_values.yaml`` that test it.  A
claim's status follows one rule (``status``), so that the page cannot say more than
the rows:

* **corrected** — the claim carries a ``correction`` (the computations read it
  otherwise; the correction says how, naming the keys behind it);
* **fails** — else, some row of it *differs*;
* **holds** — else, some row of it *agrees*;
* else the claim's own ``status`` (allowed only where no row compares), or *not
  tested*.

``write_claims`` writes ``docs/claims.md`` (``make report``), and
``tests/test_store_report.py`` checks that the committed page is the rendering of the
committed results.
"""
from __future__ import annotations

from pathlib import Path

import yaml

from ..run.paths import project_root
from ..run.store import atomic_write_text
from .report import reproduction_table

__all__ = ["STATUSES", "read_claims", "status", "render", "write_claims"]

STATUSES = ("holds", "fails", "corrected", "not tested")


def read_claims(root=None):
    """The claims of ``reference/claims.yaml``, checked against the reference rows."""
    root = Path(root) if root is not None else project_root()
    claims = yaml.safe_load((root / "reference" / "claims.yaml").read_text())["claims"]
    keys = {f"{r['section']}.{r['key']}" for r in
            yaml.safe_load((root / "reference" / "paper_values.yaml").read_text())["rows"]}
    for c in claims:
        unknown = [k for k in c.get("rows", ()) if k not in keys]
        if unknown:
            raise ValueError(f"claims.yaml: claim {c['claim'][:40]!r} names rows {unknown} "
                             "that reference/paper_values.yaml does not hold")
        if c.get("status") is not None and c["status"] not in STATUSES:
            raise ValueError(f"claims.yaml: status must be one of {STATUSES}, "
                             f"got {c['status']!r}")
    return claims


def status(claim, row_status):
    """The status of a claim (module notes) from the statuses of its rows
    (``{"<section>.<key>": status}``)."""
    got = [row_status.get(k) for k in claim.get("rows", ())]
    own = claim.get("status")
    if own is not None and any(s in ("agrees", "differs") for s in got):
        raise ValueError("a claim whose rows compare takes its status from them, not from "
                         f"its own status {own!r}")
    if claim.get("correction"):
        return "corrected"
    if "differs" in got:
        return "fails"
    if "agrees" in got:
        return "holds"
    return "not tested" if own is None else own


def render(root=None):
    """The page's Markdown."""
    root = Path(root) if root is not None else project_root()
    rows = reproduction_table(root)
    row_status = {f"{r['section']}.{r['key']}": r["status"] for r in rows}
    ours = {f"{r['section']}.{r['key']}": r["ours_text"] for r in rows}
    lines = ["# The paper, claim by claim", "",
             "One line per claim of the paper's abstract, §§2–5 and conclusions "
             "(`reference/claims.yaml`). Its status follows from the rows of the "
             "{ref}`reproduction table <reproduction>` that test it: *corrected* where the "
             "computations read the claim otherwise (the correction says how), else "
             "*fails* if a row differs, *holds* if a row agrees, else *not tested*. "
             "Written by `make report`; do not edit by hand.", "",
             "| where | the paper says | status | rows (ours) | evidence |",
             "|---|---|---|---|---|"]
    for c in read_claims(root):
        st = status(c, row_status)
        cells = "; ".join(f"`{k}` {ours.get(k, '—')} ({row_status.get(k, '—')})"
                          for k in c.get("rows", ())) or "—"
        ev = ", ".join(f"[{e}](sections/{e}.ipynb)" for e in c.get("evidence", ())) or "—"
        text = c["claim"] + (f" *Corrected:* {c['correction']}." if c.get("correction") else "")
        lines.append(f"| {c['where']} | {text} | **{st}** | {cells} | {ev} |")
    counts = {}
    for c in read_claims(root):
        s = status(c, row_status)
        counts[s] = counts.get(s, 0) + 1
    lines += ["", "Summary: " + ", ".join(f"{counts[s]} {s}" for s in STATUSES if s in counts)
              + ".", ""]
    return "\n".join(lines)


def write_claims(root=None, path=None):
    """Write ``docs/claims.md``; return its path."""
    root = Path(root) if root is not None else project_root()
    out = Path(path) if path is not None else root / "docs" / "claims.md"
    atomic_write_text(out, render(root))
    return out
