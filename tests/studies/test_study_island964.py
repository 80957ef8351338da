"""hy51lib.studies.island964: parameter checks and the 964:1 island on a short run."""
import math

import numpy as np
import pytest

from hy51lib import islands
from hy51lib.body import HY51
from hy51lib.run import ensemble
from hy51lib.studies import island964 as study

SMALL = dict(mode="ci", n_trials=2, n_orbits=20, step_theta=0.1, step_omega=0.1,
             step_kick=0.05, tol_theta=0.02, tol_omega=0.02, tol_kick=0.02, n_workers=2)


@pytest.mark.parametrize("bad, name", [
    (dict(n_trials=-5), "n_trials"),
    (dict(n_trials=2.5), "n_trials"),
    (dict(n_orbits=40.5), "n_orbits"),
    (dict(n_orbits=0), "n_orbits"),
    (dict(mode="fast"), "mode"),
    (dict(seed=-1), "seed"),
    (dict(theta_spread=2.0), "theta_spread"),
    (dict(omega_spread=0.0), "omega_spread"),
    (dict(omega_guess=float("nan")), "omega_guess"),
    (dict(omega_band=-0.5), "omega_band"),
    (dict(step_theta=0.0), "step_theta"),
    (dict(step_omega=2.0), "step_omega"),      # beyond max_omega = 0.5
    (dict(tol_kick=-1e-3), "tol_kick"),
    (dict(max_theta=4.0), "max_theta"),
    (dict(n_workers=-1), "n_workers"),
    (dict(n_workers="all"), "n_workers"),
    (dict(n_trails=20), "n_trails"),           # a typo is not silently ignored
])
def test_validate_rejects_bad_input_naming_the_parameter(bad, name):
    with pytest.raises(ValueError, match=name):
        study.validate(bad)


def test_validate_completes_and_normalises():
    p = study.validate(dict(n_orbits=40.0))
    assert p["n_orbits"] == 40 and isinstance(p["n_orbits"], int)
    assert set(p) == set(study.DEFAULTS)
    assert study.validate({}) == study.DEFAULTS


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("HY51_ROOT", str(tmp_path_factory.mktemp("root")))   # caches in a temp root
    try:
        yield study.compute(SMALL)
    finally:
        mp.undo()


def test_centre_is_the_elliptic_964_point(small):
    s = small["stats"]
    assert abs(s["center_omega_n"] - 964.0) < 0.01            # within 1e-2 n of 964 n
    assert s["center_elliptic"] and abs(s["center_trace"]) < 2
    assert (s["kind"], s["commensurability"]) == ("regular aligned", "964:1")


def test_half_widths_are_brackets_of_the_stay_test(small):
    s, p = small["stats"], study.validate(SMALL)
    isl = islands.Island("964:1", 0.0, s["center_omega_n"], kind="regular",
                         orientation="aligned", omega_band=p["omega_band"])
    for axis, tol in (("theta", p["tol_theta"]), ("omega", p["tol_omega"])):
        for sign in "+-":
            b = s["boundaries"][axis + sign]
            assert b["found"] and 0 < b["inside"] < b["outside"]
            assert b["outside"] - b["inside"] <= tol
            # the bracket ends, checked independently of the bisection
            sg = 1 if sign == "+" else -1
            start = ((lambda d: (sg * d, isl.omega_c)) if axis == "theta"
                     else (lambda d: (0.0, isl.omega_c + sg * d)))
            assert islands.stays_in_island(*start(b["inside"]), isl, p["n_orbits"], body=HY51)
            assert not islands.stays_in_island(*start(b["outside"]), isl, p["n_orbits"], body=HY51)
    # the paper's island (0.21 rad, 0.17 n) within a factor of two
    assert 0.1 < s["half_width_theta_rad"] < 0.45
    assert 0.08 < s["half_width_omega_n"] < 0.35


def test_escape_kick_is_smaller_than_the_half_width(small):
    s = small["stats"]
    # a steady kick at every perihelion ends the resonance before the island's half-width
    assert 0 < s["escape_kick_n_per_orbit"] < s["half_width_omega_n"]
    assert s["escape_kick_n_per_orbit"] == min(s["escape_kick_plus_n_per_orbit"],
                                               s["escape_kick_minus_n_per_orbit"])
    assert 0 < s["escape_single_kick_n"] < s["half_width_omega_n"]


def test_starts_come_from_the_trial_seeds(small):
    p, plot = study.validate(SMALL), small["plot"]
    assert plot["theta_ap"].shape == (p["n_trials"] + 1, p["n_orbits"] + 1)
    for i in range(p["n_trials"]):
        rng = ensemble.trial_rng(p["seed"], i)
        th0 = rng.uniform(-p["theta_spread"], p["theta_spread"])
        w0 = plot["omega_c"] + rng.uniform(-p["omega_spread"], p["omega_spread"])
        assert math.isclose(plot["theta_ap"][i][0], th0, abs_tol=1e-12)
        assert math.isclose(plot["omega_ap"][i][0], w0, abs_tol=1e-9)
    assert plot["in_island"][-1]        # the centre's own orbit stays
    assert small["stats"]["trials_in_island"] == int(np.sum(plot["in_island"][:-1]))


def test_compute_is_reproducible(small, tmp_path, monkeypatch):
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))            # a fresh cache: recomputed
    again = study.compute(dict(SMALL, n_orbits=20))
    skip = ("compute_wall_seconds", "compute_cpu_seconds", "ms_per_orbit")
    assert {k: v for k, v in again["stats"].items() if k not in skip} == \
        {k: v for k, v in small["stats"].items() if k not in skip}
