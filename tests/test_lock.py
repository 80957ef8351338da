"""The lock files (``requirements/``, ``make lock``) against ``pyproject.toml``.

Each target's lock must pin, for the Python running the tests, every requirement that
``pyproject.toml`` states for that target (the package's dependencies and the target's
extras) at a version its specifier allows, with hashes; the targets must agree on every
package they share; and results must record what they were computed with.
"""
import re
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from hy51lib.run import outputs

ROOT = Path(__file__).resolve().parent.parent
LOCKS = ROOT / "requirements"

#: The extras behind each lock file (as the Makefile installs them).
TARGETS = {"figures": ["notebooks"], "test": ["notebooks", "test", "bench", "dask"],
           "docs": ["notebooks", "docs"], "live": ["live"]}


def _pyproject():
    try:
        import tomllib
    except ImportError:                             # Python 3.10
        tomllib = pytest.importorskip("tomli")
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _requirements(project, extras):
    """The requirements of the package with ``extras``, self-references expanded."""
    name = canonicalize_name(project["name"])
    todo, seen, out = list(extras), set(), [Requirement(r) for r in project["dependencies"]]
    while todo:
        e = todo.pop()
        if e in seen:
            continue
        seen.add(e)
        for r in project["optional-dependencies"][e]:
            req = Requirement(r)
            if canonicalize_name(req.name) == name:
                todo.extend(req.extras)
            else:
                out.append(req)
    return [r for r in out if r.marker is None or r.marker.evaluate()]


def _blocks(path):
    """(requirement line, number of hashes) of every entry of a lock file."""
    out, cur = [], None
    for line in Path(path).read_text().splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        if s.startswith("--hash="):
            cur[1] += 1
            continue
        cur = [s.rstrip("\\").strip(), 0]
        out.append(cur)
    return out


@pytest.mark.parametrize("target", sorted(TARGETS))
def test_lock_satisfies_pyproject(target):
    path = LOCKS / f"{target}.txt"
    pins = outputs.lock_pins(path)
    for req in _requirements(_pyproject(), TARGETS[target]):
        v = pins.get(canonicalize_name(req.name))
        assert v is not None, f"{req.name} ({req}) is not pinned in {path.name}"
        assert req.specifier.contains(v, prereleases=True), \
            f"{path.name} pins {req.name}=={v}, outside {req.specifier}"


@pytest.mark.parametrize("target", sorted(TARGETS) + ["cffconvert"])
def test_every_pin_is_exact_and_hashed(target):
    blocks = _blocks(LOCKS / f"{target}.txt")
    assert blocks
    for line, n_hash in blocks:
        assert re.match(r"^[A-Za-z0-9_.\-]+(\[[^\]]*\])?==[^ ;]+", line), line
        assert n_hash >= 1, f"{line}: no hash"


def test_targets_agree_on_shared_packages():
    pins = {t: outputs.lock_pins(LOCKS / f"{t}.txt") for t in TARGETS}
    ref = outputs.lock_pins(LOCKS / "all.txt")
    for t, p in pins.items():
        for name, v in p.items():
            assert ref.get(name) == v, f"{t}.txt pins {name}=={v}, all.txt {ref.get(name)}"


def test_results_record_versions_and_the_lock(tmp_path):
    (tmp_path / "requirements").mkdir()
    lock = tmp_path / outputs.LOCK_FILE
    have = outputs.versions()
    lock.write_text("".join(f"{k}=={have[k]} \\\n    --hash=sha256:00\n"
                            for k in outputs.LIBRARIES))
    meta = outputs.provenance(tmp_path)
    for k in ("python",) + outputs.LIBRARIES:
        assert meta[k] == have[k] and meta[k]
    assert meta["matches_lock"] is True and len(meta["lock_sha256"]) == 16
    lock.write_text(lock.read_text().replace(f"numpy=={have['numpy']}", "numpy==0.0.1"))
    assert outputs.provenance(tmp_path)["matches_lock"] is False
    out = outputs.save_results("demo", "ci", {"x": 1.0}, root=tmp_path)
    import json
    doc = json.loads(out.read_text())
    assert doc["_meta"]["numba"] == have["numba"] and doc["_meta"]["matches_lock"] is False
