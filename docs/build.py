"""Build the hy51lib book: ``python docs/build.py`` (what ``make html`` runs).

1. Stages the committed, executed notebooks ``results/paper/notebooks/*.ipynb`` as
   ``docs/sections/*.ipynb``, and those of the other bodies,
   ``results/<body>/paper/notebooks/*.ipynb``, as ``docs/bodies/<body>/*.ipynb`` (never
   executed; only the tqdm progress widgets, which need JavaScript from a CDN, are
   flattened to the final text they showed).
2. Writes ``docs/sections/index.md`` (the sections in the paper's order) and
   ``docs/_generated/glance.md`` (status counts per section, read from
   ``REPRODUCTION.md``), both ignored by git.
3. Runs Sphinx into ``_build/html`` with the warnings written to
   ``_build/sphinx-warnings.txt`` and sorts them: a warning from the book's own pages
   (the Markdown pages and the notebooks) fails the build; one from the API pages,
   which are generated from docstrings of modules that may be under refactoring, is
   reported and fails only with ``--strict``.

Files are rewritten only when their content changes, so Sphinx rebuilds incrementally.
"""

from __future__ import annotations

import argparse
import collections
import html
import json
import pathlib
import re
import shutil
import subprocess
import sys

DOCS = pathlib.Path(__file__).resolve().parent
ROOT = DOCS.parent
NOTEBOOKS = ROOT / "results" / "paper" / "notebooks"
BUILD = ROOT / "_build"
OUT = BUILD / "html"
WARNINGS = BUILD / "sphinx-warnings.txt"

# The paper's order; any other notebook follows, alphabetically.
ORDER = ["captures", "island964", "chain", "sigma_e", "switching", "jumping", "euler3d",
         "atlas"]
# Files that exist in docs/ only after staging (written by this script, ignored by git).
GENERATED = {"sections/index.md", "_generated/glance.md", "_generated/more-figures.md",
             "bodies/index.md"}


def staged_source(rel: str) -> pathlib.Path | None:
    """The committed file that the staged path ``docs/<rel>`` is made from, or None."""
    rel = rel.replace("\\", "/")
    if rel in GENERATED:
        return ROOT / "REPRODUCTION.md" if rel.endswith("glance.md") else DOCS / "build.py"
    if rel.startswith("sections/") and rel.endswith(".ipynb") and rel.count("/") == 1:
        return NOTEBOOKS / rel.removeprefix("sections/")
    if rel.startswith("bodies/") and rel.endswith(".ipynb") and rel.count("/") == 2:
        _, body, name = rel.split("/")
        return ROOT / "results" / body / "paper" / "notebooks" / name
    if rel.startswith("bodies/") and rel.endswith("/index.md") and rel.count("/") == 2:
        return DOCS / "build.py"
    return None


WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"


def write_if_changed(path: pathlib.Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _widget_text(model_id: str, state: dict) -> str | None:
    """Final text of a tqdm progress widget (an HBox of HTML, progress bar, HTML)."""
    model = state.get(model_id)
    if model is None:
        return None
    parts = []
    for child in model.get("state", {}).get("children", []):
        sub = state.get(child.removeprefix("IPY_MODEL_"), {})
        if sub.get("model_name") == "HTMLModel":
            parts.append(html.unescape(sub["state"].get("value", "")))
    text = " ".join(p.replace("\u2007", " ").strip() for p in parts if p)
    return text or None


def stage_notebook(src: pathlib.Path, dst: pathlib.Path) -> None:
    nb = json.loads(src.read_text(encoding="utf-8"))
    state = nb.get("metadata", {}).pop("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    for cell in nb.get("cells", []):
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if WIDGET_VIEW in data:
                text = _widget_text(data.pop(WIDGET_VIEW).get("model_id", ""), state)
                if text is not None:
                    data["text/plain"] = text
    write_if_changed(dst, json.dumps(nb, indent=1, ensure_ascii=False) + "\n")


def stage_sections() -> list[str]:
    names = sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb") if not p.name.startswith("."))
    if not names:
        sys.exit(f"build.py: no executed notebooks in {NOTEBOOKS.relative_to(ROOT)}")
    names = [n for n in ORDER if n in names] + [n for n in names if n not in ORDER]
    target = DOCS / "sections"
    for stale in target.glob("*.ipynb"):
        if stale.stem not in names:
            stale.unlink()
    for name in names:
        stage_notebook(NOTEBOOKS / f"{name}.ipynb", target / f"{name}.ipynb")
    toc = "\n".join(names)
    write_if_changed(target / "index.md", f"""# Sections

One page per section of the paper: the notebooks exactly as `make figures` executed and
committed them (`results/paper/notebooks/`), rendered without running them again.

```{{toctree}}
:maxdepth: 1

{toc}
```
""")
    return names


def stage_bodies() -> list[str]:
    """The other bodies' executed notebooks as ``docs/bodies/<body>/``, one page per body
    (its name and source from ``reference/bodies.yaml``), and ``docs/bodies/index.md``."""
    import yaml
    known = yaml.safe_load((ROOT / "reference" / "bodies.yaml").read_text())["bodies"]
    bodies = sorted(p.parent.parent.name for p in (ROOT / "results").glob("*/paper/notebooks")
                    if p.parent.parent.name in known and any(p.glob("*.ipynb")))
    target = DOCS / "bodies"
    for stale in target.glob("*/"):
        if stale.name not in bodies:
            shutil.rmtree(stale)
    for b in bodies:
        src = ROOT / "results" / b / "paper" / "notebooks"
        names = sorted(p.stem for p in src.glob("*.ipynb") if not p.name.startswith("."))
        names = [n for n in ORDER if n in names] + [n for n in names if n not in ORDER]
        for stale in (target / b).glob("*.ipynb"):
            if stale.stem not in names:
                stale.unlink()
        for name in names:
            stage_notebook(src / f"{name}.ipynb", target / b / f"{name}.ipynb")
        e = known[b]
        shape = (f"σ = {e['sigma']}" if "sigma" in e else f"moments {e['moments']}")
        write_if_changed(target / b / "index.md", f"""# {e['name']}

e = {e['e']}, P = {e['period_days']} d, {shape}, a = {e['a_au']} au.
{" ".join(e['source'].split())}

The sections that apply to this body (`make figures BODY={b}`), executed and committed
(`results/{b}/paper/notebooks/`); the others are about 2006 HY51's own resonances.

```{{toctree}}
:maxdepth: 1

{chr(10).join(names)}
```
""")
    entries = "\n".join(f"{b}/index" for b in bodies)
    write_if_changed(target / "index.md", f"""# Other bodies

The paper's method on other high-eccentricity bodies of `reference/bodies.yaml`: the
table, the starts and the area-preserving map's seam derived from each body's own
one-orbit kicks (`hy51lib.maps.grid`, see the physics note), the sections that apply to
it run by `make figures BODY=<key>`.  Nothing here is compared with the paper.

```{{toctree}}
:maxdepth: 2

{entries or "(none yet)"}
```
""")
    return bodies


def _tables(markdown: str) -> list[list[list[str]]]:
    """The body rows of every pipe table in a Markdown text, as lists of cells."""
    tables, rows, in_table = [], [], False
    for line in markdown.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if all(re.fullmatch(r":?-{3,}:?", c) for c in cells):
                in_table = True
            elif in_table:
                rows.append(cells)
            continue
        if in_table:
            tables.append(rows)
        rows, in_table = [], False
    if in_table:
        tables.append(rows)
    return tables


def write_glance() -> None:
    """Status counts per section of the reproduction table (its first table)."""
    tables = _tables((ROOT / "REPRODUCTION.md").read_text(encoding="utf-8"))
    if not tables:
        sys.exit("build.py: REPRODUCTION.md holds no table")
    counts: dict[str, collections.Counter] = {}
    statuses = ["agrees", "differs", "reported", "not computed"]
    for row in tables[0]:
        key = re.search(r"`([A-Za-z0-9_]+)\.[^`]+`", row[1])
        section = key.group(1) if key else "other"
        counts.setdefault(section, collections.Counter())[row[-1]] += 1
    order = [s for s in ORDER if s in counts] + sorted(s for s in counts if s not in ORDER)
    lines = ["| section | " + " | ".join(statuses) + " |",
             "|---|" + "---:|" * len(statuses)]
    for s in order:
        link = f"[{s}](sections/{s}.ipynb)" if (DOCS / "sections" / f"{s}.ipynb").exists() else s
        lines.append(f"| {link} | " + " | ".join(str(counts[s][k] or "") for k in statuses) + " |")
    total = collections.Counter()
    for c in counts.values():
        total.update(c)
    lines.append("| **all** | " + " | ".join(f"**{total[k]}**" for k in statuses) + " |")
    differ = [s for s in order if counts[s]["differs"]]
    lines += ["", "Sections with a row outside its tolerance: "
              + (", ".join(f"*{s}*" for s in differ) if differ else "none") + "."]
    write_if_changed(DOCS / "_generated" / "glance.md", "\n".join(lines) + "\n")


def write_more_figures(sections: list[str]) -> None:
    """The committed figures that gallery.md does not show, grouped by notebook."""
    shown = set(re.findall(r"\.\./figures/([\w.-]+\.png)", (DOCS / "gallery.md").read_text(
        encoding="utf-8")))
    lines = []
    for png in sorted((ROOT / "figures").glob("*.png")):
        if png.name in shown:
            continue
        section = png.stem.split("-")[0]
        made_by = (f"[{section}](sections/{section}.ipynb)" if section in sections
                   else f"`{section}`")
        lines += [":::{container} more-figure",
                  f"```{{image}} ../figures/{png.name}",
                  f":alt: {png.name}",
                  "```", "",
                  f"`figures/{png.name}`, made by {made_by}",
                  ":::", ""]
    body = "\n".join(lines) if lines else "(none)\n"
    write_if_changed(DOCS / "_generated" / "more-figures.md",
                     "::::{container} more-figures\n\n" + body + "::::\n")


def classify_warnings(text: str) -> tuple[list[str], list[str]]:
    """Split Sphinx's warning log into (book pages, API pages)."""
    own, api = [], []
    api_dir = str(DOCS / "api" / "generated")
    for line in text.splitlines():
        if "WARNING" not in line and "ERROR" not in line and "CRITICAL" not in line:
            continue                     # continuation lines of a multi-line warning
        # autodoc reports docstring problems at the module's file or at the stub page.
        in_api = line.startswith(api_dir) or "docstring of " in line or line.startswith(
            str(ROOT / "hy51lib"))
        (api if in_api else own).append(line)
    return own, api


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strict", action="store_true",
                    help="fail on any warning, the API pages' included")
    ap.add_argument("--clean", action="store_true", help="build from scratch")
    args = ap.parse_args(argv)

    if args.clean:
        shutil.rmtree(BUILD, ignore_errors=True)
        shutil.rmtree(DOCS / "api" / "generated", ignore_errors=True)
    names = stage_sections()
    bodies = stage_bodies()
    write_glance()
    write_more_figures(names)
    BUILD.mkdir(exist_ok=True)
    cmd = [sys.executable, "-m", "sphinx", "-b", "html", "--keep-going", "-q",
           "-d", str(BUILD / "doctrees"), "-w", str(WARNINGS), str(DOCS), str(OUT)]
    proc = subprocess.run(cmd, cwd=ROOT)
    own, api = classify_warnings(WARNINGS.read_text(encoding="utf-8")
                                 if WARNINGS.exists() else "")
    print(f"build.py: {len(names)} section pages, {len(bodies)} other bodies; sphinx warnings: {len(own) + len(api)} "
          f"({len(own)} from the book's pages, {len(api)} from the API pages); "
          f"log: {WARNINGS.relative_to(ROOT)}")
    if proc.returncode != 0:
        print(f"build.py: sphinx-build exited {proc.returncode}", file=sys.stderr)
        return proc.returncode
    if own or (args.strict and api):
        print("build.py: failing on warnings:", *(own + (api if args.strict else [])),
              sep="\n  ", file=sys.stderr)
        return 1
    print(f"build.py: site in {OUT.relative_to(ROOT)}/index.html")
    return 0


if __name__ == "__main__":
    sys.exit(main())
