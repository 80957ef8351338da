"""The package's layers import only downwards (every import, lazy ones inside functions too).

Ranks, lowest first::

    core/  <  body, _validate, bisect  <  run/  <  the public API  <  studies/  <  publish/

``testing/`` (heyoka.py references) may import the API but nothing of the package may
import it.  Within a rank, modules may import each other (``core/`` modules call each
other's kernels).
"""
import ast
from pathlib import Path

import pytest

import hy51lib

PKG = Path(hy51lib.__file__).parent
BASE = {"hy51lib.body", "hy51lib._validate", "hy51lib.bisect", "hy51lib"}


def rank(mod):
    parts = mod.split(".")
    if len(parts) >= 2 and parts[1] == "core":
        return 0
    if mod in BASE:
        return 1
    if len(parts) >= 2 and parts[1] == "run":
        return 2
    if len(parts) >= 2 and parts[1] == "studies":
        return 4
    if len(parts) >= 2 and parts[1] == "publish":
        return 5
    if len(parts) >= 2 and parts[1] == "testing":
        return 6
    return 3


def module_name(path):
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports_of(path):
    """Every module of the package that ``path`` imports (absolute or relative, any depth)."""
    mod = module_name(path)
    is_pkg = path.name == "__init__.py"
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "hy51lib")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = mod.split(".") if is_pkg else mod.split(".")[:-1]
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "hy51lib":
                continue
            # "from pkg import name": name may be a submodule
            for a in node.names:
                sub = f"{target}.{a.name}"
                out.add(sub if (PKG.parent / (sub.replace(".", "/") + ".py")).exists()
                        or (PKG.parent / sub.replace(".", "/")).is_dir() else target)
    return out


SOURCES = sorted(PKG.rglob("*.py"))


def test_the_walker_sees_imports():
    # The checker itself: a relative import two levels up and a lazy one are both seen.
    got = imports_of(PKG / "publish" / "report.py")
    assert "hy51lib.run.store" in got and "hy51lib.run.outputs" in got
    assert "hy51lib.run.ensemble" in imports_of(PKG / "maps" / "diagnostics.py")  # lazy


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_only_go_down(path):
    mod = module_name(path)
    bad = sorted(t for t in imports_of(path) if t != mod and rank(t) > rank(mod)
                 and not (mod == "hy51lib" and rank(t) <= 1))
    assert not bad, f"{mod} (rank {rank(mod)}) imports upward: {bad}"


@pytest.mark.parametrize("path", sorted((PKG / "core").rglob("*.py")),
                         ids=lambda p: str(p.relative_to(PKG)))
def test_core_imports_only_core(path):
    bad = sorted(t for t in imports_of(path) if not t.startswith("hy51lib.core"))
    assert not bad, f"{module_name(path)} imports {bad}"


def cycles(graph):
    """The import cycles of ``graph`` ({module: modules it imports}): its strongly
    connected components of more than one module, each sorted (Tarjan's algorithm)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_the_cycle_finder():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"d", "f"}, "f": {"e"}}
    assert cycles(g) == [["a", "b", "c"], ["e", "f"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles():
    # Every import counts, lazy ones inside functions too: a cycle hidden in a function
    # is still two modules that cannot be understood (or moved) one without the other.
    graph = {module_name(p): imports_of(p) - {module_name(p)} for p in SOURCES}
    assert not cycles(graph), cycles(graph)


def test_rank_assignment():
    assert rank("hy51lib.core.taylor") < rank("hy51lib.body") < rank("hy51lib.run.store")
    assert rank("hy51lib.run.store") < rank("hy51lib.maps.bspline") < rank("hy51lib.studies.captures")
    assert rank("hy51lib.studies.captures") < rank("hy51lib.publish.report")


def _inside(mod, folder):
    """Whether ``mod`` is in ``hy51lib.<folder>`` (the package or below; not a module
    whose name merely starts alike, like ``hy51lib.published``)."""
    pkg = f"hy51lib.{folder}"
    return mod == pkg or mod.startswith(pkg + ".")


def test_inside_is_by_package_not_prefix():
    assert _inside("hy51lib.publish.report", "publish") and _inside("hy51lib.publish", "publish")
    assert not _inside("hy51lib.published", "publish")


@pytest.mark.parametrize("folder", ["studies", "publish", "testing"])
def test_nothing_outside_a_folder_imports_it(folder):
    # studies return dicts (notebooks save them); publish is the top; testing is for tests.
    bad = {}
    for path in SOURCES:
        mod = module_name(path)
        if _inside(mod, folder):
            continue
        hits = sorted(t for t in imports_of(path) if _inside(t, folder))
        if hits:
            bad[mod] = hits
    assert not bad, bad
