"""The atlas study: parameter checks and the science of a small scan (964:1 and 1929:2)."""
import csv
import io
import json
import math

import pytest

from hy51lib import catalogue
from hy51lib.studies import atlas as study

# Small: the aligned 964:1 island on theta = 0 and the sidewise 1929:2 one on pi/2.
SMALL = dict(mode="ci", omega_min=963.9, omega_max=964.6, scan_step=0.1,
             thetas=[0.0, math.pi / 2], n_orbits=16, zooms=[[963.9, 964.6]], n_workers=2)
TIMING = ("seconds", "ms_per")


@pytest.mark.parametrize("bad, name", [
    (dict(mode="fast"), "mode"),
    (dict(n_orbits=-5), "n_orbits"),
    (dict(n_orbits=24.5), "n_orbits"),
    (dict(scan_step=0.0), "scan_step"),
    (dict(omega_min=966.0, omega_max=963.0), "omega_max"),
    (dict(thetas=[]), "thetas"),
    (dict(thetas=[0.0, 4.0]), r"thetas\[1\]"),
    (dict(thetas=[0.0, 0.0]), "thetas"),
    (dict(psi_max=1.5 * math.pi), "psi_max"),
    (dict(half_range=float("inf")), "half_range"),
    (dict(max_order=0), "max_order"),
    (dict(refine_centres="yes"), "refine_centres"),
    (dict(zooms=[[968.0, 962.0]]), r"zooms\[0\]"),
    (dict(zooms=[[962.0]]), r"zooms\[0\]"),
    (dict(n_workers=-1), "n_workers"),
    (dict(sigma=1.5), "sigma"), (dict(sigmaa=0.2), "sigmaa"),
])
def test_validate_rejects_bad_input(bad, name, tmp_path, monkeypatch):
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    with pytest.raises(ValueError, match=name):
        study.validate(bad)
    assert not any(tmp_path.iterdir()), "validate wrote a file"


def test_validate_fills_the_paper_defaults():
    assert study.validate({}) == study.DEFAULTS


def _fake_captures(root, theta, omega):
    d = root / "results" / study.CAPTURES_MODE
    d.mkdir(parents=True)
    (d / "captures.json").write_text(json.dumps(
        {"end_states": {"theta_ap_rad": theta, "omega_ap_n": omega}}))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    root = tmp_path_factory.mktemp("atlas")
    # end states: the two island centres (approx.), one between them, one out of range
    _fake_captures(root, [0.0, math.pi / 2, math.pi / 4, 0.0], [964.0, 964.5, 964.25, 1000.0])
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HY51_ROOT", str(root))
        yield study.compute(study.validate(SMALL)), root


def test_catalogue_holds_the_aligned_and_sidewise_islands(small):
    res, _ = small
    got = {(r["kind"], r["orientation"], r["commensurability"]) for r in res["rows"]}
    assert got == {("regular", "aligned", "964:1"), ("regular", "sidewise", "1929:2")}
    assert res["n_islands"] == 2 == res["n_regular"] == res["n_resonances"]
    assert res["n_regular_aligned"] == 1 and res["n_regular_sidewise"] == 1
    assert res["n_switching"] == res["n_jumping"] == 0 and res["jumping_islands"] == []
    assert res["n_starts"] == 2 * 8
    assert set(study.RESULT_KEYS) <= set(res)


def test_centres_are_the_elliptic_symmetric_points_at_the_commensurate_spins(small):
    res, _ = small
    assert res["n_centres_refined"] == 2 and res["n_regular_elliptic"] == 2
    for r in res["rows"]:
        p, q = map(int, r["commensurability"].split(":"))
        assert abs(r["center_omega_n"] - p / q) < 1e-3           # near p/q n
        assert r["elliptic"] and abs(r["trace"]) < 2
        assert r["omega_lo_n"] <= r["center_omega_n"] <= r["omega_hi_n"]
        assert 0 < r["half_width_theta_rad"] < math.pi / 2
        line = 0.0 if r["orientation"] == "aligned" else math.pi / 2
        assert r["line_theta_rad"] == pytest.approx(line)
    assert abs(res["lowest_regular_aligned_n"] - 964.0) < 1e-3
    assert abs(res["lowest_regular_elliptic_sidewise_n"] - 964.5) < 1e-3


def test_captures_cross_check_counts_the_end_states_on_islands(small):
    res, _ = small
    # the two centres are on the catalogue; the point between them and the far one are not
    on, _ = catalogue.on_catalogue([0.0, math.pi / 2, math.pi / 4, 0.0],
                                   [964.0, 964.5, 964.25, 1000.0], res["rows"])
    assert on.tolist() == [True, True, False, False]
    assert res["captures_on_catalogue_fraction"] == pytest.approx(0.5)
    assert res["captures_on_catalogue_fraction_in_range"] == pytest.approx(2 / 3)
    assert res["captures_note"].startswith("2 of 3 end states")
    # both islands are regular with elliptic centres: the lowest end state on one is 964 n
    assert res["captures_on_stable_regular"] == 2
    assert res["captures_lowest_stable_regular_n"] == 964.0
    assert res["captures_lowest_stable_regular_commensurability"] == "964:1"


def test_an_end_state_around_an_unstable_centre_is_no_regular_resonance(small):
    res, root = small
    # the same catalogue with the 964:1 centre made hyperbolic: its end state no longer
    # counts, the lowest stable one is the 1929:2 island's
    rows = [dict(r, elliptic=False, trace=2.5) if r["commensurability"] == "964:1" else r
            for r in res["rows"]]
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HY51_ROOT", str(root))
        cap = study._captures_check(study.validate(SMALL), rows)
    assert cap["n_stable"] == 1
    assert cap["lowest_stable"] == 964.5 and cap["lowest_stable_comm"] == "1929:2"
    assert cap["frac"] == res["captures_on_catalogue_fraction"]     # still on an island


def test_catalogue_csv_has_one_row_per_island(small):
    res, _ = small
    rows = list(csv.DictReader(io.StringIO(res["catalogue_csv_text"])))
    assert len(rows) == res["n_islands"]
    assert list(rows[0]) == list(catalogue.CATALOGUE_COLUMNS)
    assert res["catalogue_csv"] == "results/ci/atlas.csv"
    assert res["sec_theta"].shape == (res["n_stable_starts"], SMALL["n_orbits"] + 1)


def test_missing_captures_and_fresh_rerun_are_reproducible(small, tmp_path, monkeypatch):
    # a fresh root: no captures.json, no cache; every statistic but the captures' the same
    res, _ = small
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    again = study.compute(study.validate(SMALL))
    assert again["captures_on_catalogue_fraction"] is None
    assert "does not exist" in again["captures_note"]
    for k in study.RESULT_KEYS:
        if not k.startswith("captures") and not any(t in k for t in TIMING):
            assert again[k] == res[k], k
    assert (tmp_path / ".cache" / "ci" / "atlas").is_dir()


def test_the_scan_range_auto_is_both_ends_or_neither():
    from hy51lib.studies import atlas
    p = atlas.validate(dict(omega_min="auto", omega_max="auto", zooms="auto"))
    assert p["omega_min"] == p["omega_max"] == p["zooms"] == "auto"
    with pytest.raises(ValueError, match="both be 'auto'"):
        atlas.validate(dict(omega_min="auto"))
    # the rule: these fractions of 2006 HY51's sea top give its 950-1100 n
    assert [f * 1083.7 for f in atlas.AUTO_RANGE] == pytest.approx([950.0, 1100.0])
