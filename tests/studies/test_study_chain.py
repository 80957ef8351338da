"""The chain study: parameter checks and the science of a small run (three κ:2 islands)."""
import math

import numpy as np
import pytest

from hy51lib import islands
from hy51lib.body import HY51
from hy51lib.run import ensemble
from hy51lib.studies import chain as study

# Small: one scan start on each of 963.5, 964.0, ..., 965.5 n, short stay tests.
SMALL = dict(mode="ci", scan_lo=963.5, scan_hi=965.5, scan_step=0.5, scan_orbits=20,
             n_orbits=20, n_per_island=2, step_theta=0.1, step_omega=0.1, tol_theta=0.05,
             tol_omega=0.05, n_workers=2)


@pytest.mark.parametrize("bad, name", [
    (dict(mode="fast"), "mode"),
    (dict(n_per_island=-5), "n_per_island"),
    (dict(scan_orbits=2.5), "scan_orbits"),
    (dict(n_orbits=0), "n_orbits"),
    (dict(scan_step=0.0), "scan_step"),
    (dict(scan_lo=965.0, scan_hi=964.0), "scan_hi"),
    (dict(tol_theta=-1e-3), "tol_theta"),
    (dict(max_omega=float("nan")), "max_omega"),
    (dict(start_scale=1.5j), "start_scale"),
    (dict(theta_line=0.0), "theta_line"),
    (dict(seed=-1), "seed"),
    (dict(n_workers="all"), "n_workers"),
    (dict(n_sigma=3), "n_sigma"),
])
def test_validate_rejects_bad_input(bad, name, tmp_path, monkeypatch):
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    with pytest.raises(ValueError, match=name):
        study.validate(bad)
    assert not any(tmp_path.iterdir()), "validate wrote a file"


def test_validate_fills_the_paper_defaults():
    p = study.validate({})
    assert p == study.DEFAULTS
    assert study.validate(dict(n_orbits=40.0))["n_orbits"] == 40


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    root = tmp_path_factory.mktemp("chain")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HY51_ROOT", str(root))
        yield study.compute(study.validate(SMALL)), root


def test_finds_the_three_sidewise_half_integer_resonances(small):
    res, _ = small
    assert res["commensurabilities"] == ["1927:2", "1929:2", "1931:2"]
    assert res["n_resonances"] == 3 and res["all_sidewise"]
    assert res["center_labels"] == [f"regular sidewise {c}" for c in res["commensurabilities"]]
    # the centres sit at the commensurate spins kappa/2 (to 1e-3 n) and are elliptic
    for w, c in zip(res["centers_n"], res["commensurabilities"]):
        kappa = int(c.split(":")[0])
        assert abs(w - kappa / 2) < 1e-3
    assert all(res["center_elliptic"]) and all(abs(t) < 2 for t in res["center_traces"])
    assert set(res["scan_centres"]) >= set(res["commensurabilities"])
    assert set(study.RESULT_KEYS) <= set(res)


def test_half_widths_are_bisection_brackets_inside_the_known_range(small):
    res, _ = small
    for j in range(3):
        for key, lo, hi in (("half_widths_theta_rad", 0.05, 1.2),
                            ("half_widths_omega_n", 0.05, 0.5)):
            assert lo < res[key][j] < hi, (key, j, res[key][j])
    for b in res["half_width_brackets"]:
        tol = SMALL["tol_theta"] if b["axis"] == "theta" else SMALL["tol_omega"]
        assert 0 <= b["inside"] < b["outside"]
        assert b["outside"] - b["inside"] <= tol + 1e-12
        assert b["value"] == pytest.approx(0.5 * (b["inside"] + b["outside"]))
    # the mean half-width is the mean of the two sides
    for j in range(3):
        assert res["half_widths_omega_n"][j] == pytest.approx(
            0.5 * (res["half_widths_omega_plus_n"][j] + res["half_widths_omega_minus_n"][j]))


def test_bracket_ends_recomputed_independently(small):
    # Re-run the stay test at both ends of one bracket: inside stays, outside leaves.
    res, _ = small
    b = next(b for b in res["half_width_brackets"] if b["island"] == 1 and b["axis"] == "omega"
             and b["sign"] == 1)
    isl = islands.Island(res["commensurabilities"][1], res["theta_line"], res["centers_n"][1],
                         kind="regular", orientation="sidewise", omega_band=0.5)
    assert islands.stays_in_island(isl.theta_c, isl.omega_c + b["inside"], isl, SMALL["n_orbits"], body=HY51)
    assert not islands.stays_in_island(isl.theta_c, isl.omega_c + b["outside"], isl,
                                       SMALL["n_orbits"], body=HY51)


def test_fig4_starts_are_reproducible_from_the_seed(small):
    res, _ = small
    n_per = SMALL["n_per_island"]
    assert res["n_starts"] == 3 * (n_per + 1) == res["theta_ap"].shape[0]
    assert res["theta_ap"].shape == (res["n_starts"], SMALL["n_orbits"] + 1)
    # every centre stays in its own island
    assert res["in_island"][res["start_is_centre"]].all()
    for j in range(3):
        hw_t = 0.5 * (res["half_widths_theta_plus_rad"][j] + res["half_widths_theta_minus_rad"][j])
        hw_w = 0.5 * (res["half_widths_omega_plus_n"][j] + res["half_widths_omega_minus_n"][j])
        for i in range(n_per):
            rng = ensemble.trial_rng(study.DEFAULTS["seed"], j * 1000 + i)
            th0 = res["theta_line"] + 1.3 * hw_t * rng.uniform(-1, 1)
            w0 = res["centers_n"][j] + 1.3 * hw_w * rng.uniform(-1, 1)
            k = j * (n_per + 1) + 1 + i
            assert res["start_island"][k] == j
            assert res["theta_ap"][k, 0] == pytest.approx(th0, abs=1e-12)
            assert res["omega_ap"][k, 0] == pytest.approx(w0, abs=1e-12)
    assert res["starts_in_island"] == int(res["in_island"].sum())


def test_cached_rerun_gives_identical_statistics(small):
    res, root = small
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HY51_ROOT", str(root))
        again = study.compute(study.validate(SMALL))
    timing = ("seconds", "ms_per")
    for k in study.RESULT_KEYS:
        if not any(t in k for t in timing):
            assert again[k] == res[k], k
    assert np.array_equal(again["omega_ap"], res["omega_ap"])
    assert (root / ".cache" / "ci" / "chain").is_dir()
    assert math.isfinite(res["ms_per_orbit"]) and res["orbits_integrated"] > 0
