"""The repository's citation metadata, its self-containedness, and its Markdown links.

* ``CITATION.cff`` is valid CFF 1.2.0 (``cffconvert --validate``) and agrees with
  ``pyproject.toml``.
* No file tracked by git refers to files outside the repository: the physics note is
  ``docs/physics.md``, and nothing may point at the directory beside the repository
  that once held it.
* Every relative link in ``README.md`` and in the book's Markdown pages (``docs/``)
  resolves: Markdown links and images, MyST ``{doc}`` roles and ``{include}``
  directives.  Targets that ``docs/build.py`` stages at build time (the section pages,
  the generated snippets) count as resolved when their committed source exists.
"""

import importlib.util
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _load_build():
    spec = importlib.util.spec_from_file_location("hy51_docs_build", DOCS / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# ----------------------------------------------------------------------------------
# CITATION.cff

def _cffconvert_command():
    """How to run cffconvert: imported in this interpreter, or an executable.

    cffconvert 2.0.0 pins jsonschema < 4, which some tools (JupyterLab's server) cannot
    share; an environment that holds those can point HY51_CFFCONVERT (or PATH) at a
    cffconvert installed elsewhere.
    """
    if importlib.util.find_spec("cffconvert") is not None:
        return [sys.executable, "-c", "from cffconvert.cli.cli import cli; cli()"]
    exe = os.environ.get("HY51_CFFCONVERT") or shutil.which("cffconvert")
    if exe and pathlib.Path(exe).is_file():
        return [exe]
    return None


def test_citation_cff_validates_with_cffconvert():
    cmd = _cffconvert_command()
    if cmd is None:
        pytest.skip("cffconvert cannot be imported (pip install -e '.[test]'), and neither "
                    "HY51_CFFCONVERT nor PATH names a cffconvert executable")
    proc = subprocess.run(cmd + ["--validate", "-i", str(ROOT / "CITATION.cff")],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "valid" in (proc.stdout + proc.stderr).lower()


def test_citation_cff_agrees_with_the_project():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    version = re.search(r'^version\s*=\s*"([^"]+)"',
                        (ROOT / "pyproject.toml").read_text(encoding="utf-8"),
                        re.MULTILINE).group(1)
    assert cff["cff-version"] == "1.2.0"
    assert cff["type"] == "software"
    assert str(cff["version"]) == version
    assert cff["license"] == "MIT"
    assert cff["title"].startswith("hy51lib")
    paper = cff["preferred-citation"]
    assert paper["type"] == "article"
    assert [a["family-names"] for a in paper["authors"]] == ["Makarov", "Goldin", "Veras"]
    assert "regular, switching, and jumping" in paper["title"]


def test_license_is_mit():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License")
    assert "Copyright (c) 2026 the hy51lib authors" in text


# ----------------------------------------------------------------------------------
# Self-containedness

# Spelled in pieces so that this file does not contain what it looks for.
FORBIDDEN = ["..".__add__("/shared"), "shared/".__add__("PHYSICS")]


def _tracked_files():
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    proc = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True)
    if proc.returncode != 0:
        pytest.skip("not a git work tree: " + proc.stderr.decode(errors="replace").strip())
    return [ROOT / p for p in proc.stdout.decode().split("\0") if p]


def test_no_tracked_file_refers_outside_the_repository():
    hits = []
    for path in _tracked_files():
        try:
            data = path.read_bytes()
        except (FileNotFoundError, IsADirectoryError):      # deleted in the work tree
            continue
        if b"\0" in data[:8192]:
            continue                                        # binary
        for lineno, line in enumerate(data.decode("utf-8", "replace").splitlines(), 1):
            if any(needle in line for needle in FORBIDDEN):
                hits.append(f"{path.relative_to(ROOT)}:{lineno}: {line.strip()[:120]}")
    assert not hits, "references to files outside the repository:\n" + "\n".join(hits)


# ----------------------------------------------------------------------------------
# Relative links

def _markdown_pages():
    build = _load_build()
    skip = {DOCS / "sections", DOCS / "_generated", DOCS / "api" / "generated"}
    pages = [ROOT / "README.md"]
    for p in sorted(DOCS.rglob("*.md")):
        if not any(s == p.parent or s in p.parents for s in skip):
            pages.append(p)
    return pages, build


FENCE = re.compile(r"^(\s*)(`{3,}|~{3,}|:{3,})(.*)$")
INLINE_LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REF_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")
DOC_ROLE = re.compile(r"\{doc\}`(?:[^`<]*<)?([^`>]+)>?`")
INCLUDE = re.compile(r"^(`{3,}|:{3,})\{include\}\s+(\S+)")


def _links(text):
    """(line number, kind, target) of every link outside code in a MyST/Markdown text."""
    out, fence, directives = [], None, []
    for lineno, line in enumerate(text.splitlines(), 1):
        m = FENCE.match(line)
        if fence is not None:
            if m and m.group(2)[0] == fence[0] and len(m.group(2)) >= len(fence) \
                    and not m.group(3).strip():
                fence = None
            continue
        if m:
            inc = INCLUDE.match(line.strip())
            if inc:
                out.append((lineno, "include", inc.group(2)))
            # A directive fence ({note}, {container}, ...) holds Markdown; a code fence,
            # {eval-rst} and {toctree} do not.
            info, mark = m.group(3).strip(), m.group(2)
            if not info and directives and directives[-1][0] == mark[0] \
                    and len(mark) >= len(directives[-1]):
                directives.pop()                # the end of a Markdown-holding directive
            elif info.startswith("{") and not info.startswith(
                    ("{eval-rst}", "{toctree}", "{code", "{include}")):
                directives.append(mark)
            else:
                fence = mark                    # code, reST, toctree: no Markdown inside
            continue
        code_free = re.sub(r"`[^`]*`", "``", line)        # no links inside code spans
        for target in INLINE_LINK.findall(code_free):
            out.append((lineno, "link", target))
        ref = REF_DEF.match(line)
        if ref:
            out.append((lineno, "link", ref.group(1)))
        for target in DOC_ROLE.findall(line):
            out.append((lineno, "doc", target))
    return out


def _slug(heading):
    """GitHub's (and MyST's myst_heading_anchors) anchor of a heading."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def _anchors(md_path):
    text = md_path.read_text(encoding="utf-8")
    slugs = {_slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.*?)\s*#*\s*$", text, re.M)}
    slugs |= set(re.findall(r"^\(([\w-]+)\)=\s*$", text, re.M))      # MyST targets
    return slugs


def _resolves(page, kind, target, build):
    if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target) or target.startswith("#"):
        return True                           # absolute URL, mailto:, in-page anchor
    path, _, anchor = target.partition("#")
    base = DOCS if (kind == "doc" and path.startswith("/")) else page.parent
    candidates = [(base / path.lstrip("/")).resolve()]
    if kind == "doc":
        candidates = [c.with_name(c.name + ext) for c in candidates for ext in (".md", ".ipynb")]
    for cand in candidates:
        found = cand.exists()
        if not found and DOCS in cand.parents:
            src = build.staged_source(cand.relative_to(DOCS).as_posix())
            found = src is not None and src.exists()
        if found:
            if anchor and cand.suffix == ".md" and cand.exists():
                return anchor in _anchors(cand)
            return True
    return False


def test_relative_links_resolve():
    pages, build = _markdown_pages()
    broken, n = [], 0
    for page in pages:
        for lineno, kind, target in _links(page.read_text(encoding="utf-8")):
            n += 1
            if not _resolves(page, kind, target, build):
                broken.append(f"{page.relative_to(ROOT)}:{lineno}: {kind} -> {target}")
    assert not broken, "unresolved relative links:\n" + "\n".join(broken)
    assert n > 0, "no links found: the link scanner is broken"


def test_link_scanner_finds_what_it_should():
    text = "\n".join([
        "See [a](x.md) and ![b](img/y.png) and [c](https://e.org) and `[no](z.md)`.",
        "{doc}`sections/captures` and {doc}`Physics <physics>`",
        "```python",
        "[no](inside-code.md)",
        "```",
        ":::{container} row",
        "[yes](inside-container.md)",
        ":::",
        "```{include} ../REPRODUCTION.md",
        "```",
        "[r]: ref-target.md",
    ])
    targets = [t for _, _, t in _links(text)]
    assert targets == ["x.md", "img/y.png", "https://e.org", "sections/captures", "physics",
                       "inside-container.md", "../REPRODUCTION.md", "ref-target.md"]
