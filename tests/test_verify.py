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
    r = v.policy_of("switching", "omega_mean_n")
    assert r.policy == v.CLOSE and r.rtol == v.DIRECT_RTOL
    assert v.policy_of("switching", "kind").policy == v.CLOSE       # a string: still equal
    assert v.policy_of("captures", "bspline.fraction_captured").policy == v.STATISTICAL
    assert v.policy_of("captures", "compute_seconds.ensemble").policy == v.TIMING
    assert v.policy_of("captures", "convergence[3].rms_n").policy == v.CLOSE
    r = v.policy_of("ground_truth", "zero.walks_below_minus_1n")
    assert r.policy == v.STATISTICAL and r.trials == "{parent}n_walks"
    assert v.policy_of("ground_truth", "zero.omega_min_n").policy == v.SAMPLE
    assert v.policy_of("ground_truth", "body.e").policy == v.DETERMINISTIC
    assert v.policy_of("atlas", "captures_lowest_stable_regular_n").policy == v.SAMPLE
    assert v.policy_of("captures", "verdict_rule").policy == v.DETERMINISTIC
    # a map's fraction of its captures is a count of them, not of its trials
    assert v.policy_of("captures", "bspline.named_fraction_of_captured").trials == (
        "{parent}fraction_captured*{parent}n_trials")


@pytest.mark.parametrize("folder", [PAPER, PAPER.parent.parent / "reference" / "ci"])
def test_every_fraction_is_a_count_of_its_trials(folder):
    # a wrong denominator in RULES (a fraction of the captures read as one of the
    # trials) would give Fisher's test counts that are no counts
    checked = 0
    for f in folder.glob("*.json"):
        flat = v.flatten(json.loads(f.read_text()))
        for key, x in flat.items():
            r = v.policy_of(f.stem, key)
            if r.policy == v.STATISTICAL and r.trials and v._number(x) and v._trials(
                    r, key, flat) != 0:                     # 0: no capture to count
                assert v.counts_of(r, key, flat) is not None, (f.stem, key, x, r.trials)
                checked += 1
    assert checked >= 20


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
    assert summary.get("differs", 0) == 0 and summary["compatible"] == 1


def _ensemble(folder, draws, n):
    """A captures-like result of fractions over ``n`` trials, one per draw."""
    folder.mkdir()
    doc = {"n_trials": n, **{f"m{i}": {"n_trials": n, "fraction_captured": k / n}
                             for i, k in enumerate(draws)}}
    (folder / "captures.json").write_text(json.dumps(doc))


def test_redraws_of_one_ensemble_are_compatible_a_shift_is_not(tmp_path):
    # 60 fractions over 512 trials, each drawn twice at one p: the family (Holm, 1 %)
    # passes them; a shift of one of them from 0.30 to 0.45 is caught.  Checked over
    # 20 seeds: redraws fail at most once, the shift every time
    import numpy as np
    p = np.linspace(0.05, 0.95, 60)
    false_alarms = 0
    for seed in range(20):
        rng = np.random.default_rng(seed)
        a, b = rng.binomial(512, p), rng.binomial(512, p)
        _ensemble(tmp_path / f"a{seed}", a, 512)
        _ensemble(tmp_path / f"b{seed}", b, 512)
        rows, summary = v.verify(tmp_path / f"a{seed}", tmp_path / f"b{seed}")
        moved = [r for r in rows if r[1].endswith("fraction_captured") and r[4] != r[5]]
        assert len(moved) >= 50 and all(r[3] in ("compatible", "differs") for r in moved)
        false_alarms += summary.get("differs", 0) > 0
        b[18] = 0.45 * 512
        a[18] = 0.30 * 512
        _ensemble(tmp_path / f"c{seed}", b, 512)
        _ensemble(tmp_path / f"d{seed}", a, 512)
        rows, _ = v.verify(tmp_path / f"d{seed}", tmp_path / f"c{seed}")
        assert [r[1] for r in rows if r[3] == "differs"] == ["m18.fraction_captured"]
    assert false_alarms <= 1
    # a fraction beside one of the other's single-run interval is still compatible: two
    # draws are compared, not one against the other's interval
    _ensemble(tmp_path / "x", [150], 512)
    _ensemble(tmp_path / "y", [172], 512)
    ci = v._clopper_pearson(172, 512)
    assert not v._inside(150 / 512, ci)
    assert v.verify(tmp_path / "x", tmp_path / "y")[1].get("compatible") == 1


def _one(tmp_path, name, doc):
    d = tmp_path / name
    d.mkdir()
    (d / "captures.json").write_text(json.dumps(doc))
    return d


def test_a_map_fraction_counts_its_own_trials_and_nothing_hides_a_change(tmp_path):
    # halforbit's 8 trials, not the headline 32: 4 of 8 against 0 of 8 is Fisher's p =
    # 0.077, a redraw; counted over 32 it would be p = 2.5e-6
    ref = {"n_trials": 32, "fraction_captured": 0.25,
           "halforbit": {"n_trials": 8, "fraction_captured": 0.5, "regular_fraction": 0.5}}
    ours = json.loads(json.dumps(ref))
    ours["halforbit"]["regular_fraction"] = 0.0
    rows, summary = v.verify(_one(tmp_path, "a", ours), _one(tmp_path, "b", ref))
    (row,) = [r for r in rows if r[1] == "halforbit.regular_fraction"]
    assert row[3] == "compatible" and abs(row[6][1] - 0.0769) < 1e-3
    # a fraction that became null, or NaN, over a positive number of trials differs
    for bad in (None, float("nan")):
        ours = json.loads(json.dumps(ref))
        ours["fraction_captured"] = bad
        rows, _ = v.verify(_one(tmp_path, f"n{bad}", ours), tmp_path / "b")
        assert [r[3] for r in rows if r[1] == "fraction_captured"] == ["differs"], bad
    # a fraction of no captures at all is undetermined, not a difference
    ours = json.loads(json.dumps(ref))
    ours["halforbit"].update(fraction_captured=0.0, regular_fraction_of_captured=0.0)
    ref2 = json.loads(json.dumps(ref))
    ref2["halforbit"]["regular_fraction_of_captured"] = 0.75
    rows, _ = v.verify(_one(tmp_path, "z", ours), _one(tmp_path, "z2", ref2))
    assert [r[3] for r in rows if r[1] == "halforbit.regular_fraction_of_captured"] == [
        "undetermined"]


def test_close_keeps_strings_counts_and_the_body_exact():
    r = v.policy_of("eccentricity", "rows[0].first_islands.aligned.centre_trace")
    assert r.policy == v.CLOSE
    assert v._close(-0.1074549, -0.1074549 * (1 + 3e-6), r.rtol, r.atol)
    assert not v._close("regular", "jumping", r.rtol, r.atol)
    assert not v._close(20000, 20001, r.rtol, r.atol)           # an integer: exactly
    assert not v._close(True, False, r.rtol, r.atol)
    assert v.policy_of("eccentricity", "body.e").policy == v.DETERMINISTIC
    assert v.policy_of("sigma_e", "body.period").policy == v.DETERMINISTIC


def test_timings_and_provenance_are_ignored_a_deterministic_change_is_not(twin):
    def timing(d):
        d["wall_seconds"] = 1e9
        d["_meta"]["date"] = "1999-01-01"
        d["_meta"]["cpu"] = "AMD EPYC"
    _edit(twin, "switching", timing)
    assert v.verify(twin, PAPER, sections=["switching"])[1].get("differs", 0) == 0
    # a regular orbit's result moves by rounding across CPUs (at most 3.1e-6 relative,
    # measured): 1e-9 relative is within DIRECT_RTOL, 1e-3 is not
    w = json.loads((PAPER / "switching.json").read_text())["omega_mean_n"]
    _edit(twin, "switching", lambda d: d.__setitem__("omega_mean_n", w * (1 + 1e-9)))
    rows, summary = v.verify(twin, PAPER, sections=["switching"])
    assert summary.get("differs", 0) == 0 and summary[f"within {v.DIRECT_RTOL:g}"] == 1
    _edit(twin, "switching", lambda d: d.__setitem__("omega_mean_n", w * (1 + 1e-3)))
    rows, summary = v.verify(twin, PAPER, sections=["switching"])
    assert [r[1] for r in rows if r[3] == "differs"] == ["omega_mean_n"]
    # a deterministic key (the captures' number of trials) must be identical
    _edit(twin, "captures", lambda d: d.__setitem__("n_trials", d["n_trials"] + 1))
    rows, summary = v.verify(twin, PAPER, sections=["captures"])
    assert "n_trials" in [r[1] for r in rows if r[3] == "differs"]
    (twin / "jumping.json").unlink()
    assert v.verify(twin, PAPER, sections=["jumping"])[1]["differs"] == 1


def test_the_command_exits_nonzero_on_a_difference(twin, capsys):
    _edit(twin, "jumping", lambda d: d.__setitem__("kind", "regular"))
    assert v.main([str(twin), "--reference", str(PAPER)]) == 1
    out = capsys.readouterr().out
    assert "jumping" in out and "kind" in out and "1 differs" in out
    shutil.copy(PAPER / "jumping.json", twin / "jumping.json")
    assert v.main([str(twin), "--reference", str(PAPER)]) == 0


def test_an_exponent_of_few_walks_has_no_yardstick(tmp_path):
    # the CI-mode survival exponent over 4 walks: 2.60 (2.56-2.63) on one code path,
    # 1.41 (0.71-1.52) on another; over 128 walks the same two would differ
    def doc(n, g, ci):
        return {"n_walks": n, "rows": [{"exponent": g, "exponent_ci": ci}]}
    for n, status in ((4, "undetermined"), (128, "differs")):
        a, b = tmp_path / f"a{n}", tmp_path / f"b{n}"
        for d, (g, ci) in ((a, (1.411, [0.709, 1.519])), (b, (2.604, [2.558, 2.631]))):
            d.mkdir()
            (d / "eccentricity.json").write_text(json.dumps(doc(n, g, ci)))
        rows, _ = v.verify(a, b)
        assert [r[3] for r in rows if r[1] == "rows[0].exponent"] == [status], n
