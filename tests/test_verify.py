"""``make verify``: the committed run against itself, perturbed statistics, timings."""
import json
import shutil
from pathlib import Path

import pytest

from hy51lib.publish import verify as v

PAPER = Path(__file__).resolve().parent.parent / "results" / "paper"


@pytest.fixture
def twin(tmp_path):
    """A copy of the committed results to perturb."""
    d = tmp_path / "rerun"
    shutil.copytree(PAPER, d, ignore=shutil.ignore_patterns("notebooks", "*.csv"))
    return d


def _edit(folder, section, fn):
    f = folder / f"{section}.json"
    doc = json.loads(f.read_text())
    fn(doc)
    f.write_text(json.dumps(doc))


def test_the_committed_run_is_identical_to_itself():
    rows, summary = v.verify(PAPER, PAPER)
    assert summary.get("differs", 0) == 0 and summary.get("within interval", 0) == 0
    assert summary["identical"] > 1000 and set(summary) <= {"identical", "ignored"}


def test_every_policy_comes_from_the_table():
    for f in PAPER.glob("*.json"):
        for key in v.flatten(json.loads(f.read_text())):
            assert v.policy_of(f.stem, key).policy in (
                v.DETERMINISTIC, v.CLOSE, v.STATISTICAL, v.SAMPLE, v.INTERVAL, v.TIMING,
                v.PROVENANCE)
    assert v.policy_of("switching", "omega_mean_n").policy == v.DETERMINISTIC
    assert v.policy_of("captures", "bspline.fraction_captured").policy == v.STATISTICAL
    assert v.policy_of("captures", "compute_seconds.ensemble").policy == v.TIMING
    assert v.policy_of("captures", "convergence[3].rms_n").policy == v.CLOSE
    r = v.policy_of("ground_truth", "zero.walks_below_minus_1n")
    assert r.policy == v.STATISTICAL and r.trials == "{parent}n_walks"
    assert v.policy_of("ground_truth", "zero.omega_min_n").policy == v.SAMPLE
    assert v.policy_of("ground_truth", "body.e").policy == v.DETERMINISTIC
    assert v.policy_of("atlas", "captures_lowest_stable_regular_n").policy == v.SAMPLE


def test_a_statistic_outside_its_interval_is_caught_inside_it_passes(twin):
    ref = json.loads((PAPER / "captures.json").read_text())
    lo, hi = ref["capture_orbits_q25_ci"]

    def outside(d):
        d["capture_orbits_q25"] = hi * 1.5
        d["bspline"]["fraction_captured"] = 0.0 if ref["bspline"]["fraction_captured"] > 0.2 else 1.0

    _edit(twin, "captures", outside)
    rows, summary = v.verify(twin, PAPER, sections=["captures"])
    bad = {r[1] for r in rows if r[3] == "differs"}
    assert bad == {"capture_orbits_q25", "bspline.fraction_captured"}
    shutil.copy(PAPER / "captures.json", twin / "captures.json")
    _edit(twin, "captures", lambda d: d.__setitem__("capture_orbits_q25", 0.5 * (lo + hi)))
    rows, summary = v.verify(twin, PAPER, sections=["captures"])
    assert summary.get("differs", 0) == 0 and summary["within interval"] >= 1


def test_timings_and_provenance_are_ignored_a_deterministic_change_is_not(twin):
    def timing(d):
        d["wall_seconds"] = 1e9
        d["_meta"]["date"] = "1999-01-01"
        d["_meta"]["cpu"] = "AMD EPYC"
    _edit(twin, "switching", timing)
    assert v.verify(twin, PAPER, sections=["switching"])[1].get("differs", 0) == 0
    _edit(twin, "switching", lambda d: d.__setitem__("omega_mean_n", d["omega_mean_n"] + 1e-12))
    rows, summary = v.verify(twin, PAPER, sections=["switching"])
    assert [r[1] for r in rows if r[3] == "differs"] == ["omega_mean_n"]
    (twin / "jumping.json").unlink()
    assert v.verify(twin, PAPER, sections=["jumping"])[1]["differs"] == 1


def test_the_command_exits_nonzero_on_a_difference(twin, capsys):
    _edit(twin, "jumping", lambda d: d.__setitem__("kind", "regular"))
    assert v.main([str(twin), "--reference", str(PAPER)]) == 1
    out = capsys.readouterr().out
    assert "jumping" in out and "kind" in out and "1 differs" in out
    shutil.copy(PAPER / "jumping.json", twin / "jumping.json")
    assert v.main([str(twin), "--reference", str(PAPER)]) == 0
