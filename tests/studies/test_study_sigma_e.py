"""hy51lib.studies.sigma_e: parameter checks and the GALI(2) σ–e boundary on a coarse grid."""
import math

import numpy as np
import pytest

from hy51lib import HY51, Body, gali
from hy51lib.studies import sigma_e as study

# A 3 x 3 grid and short scans, 30 orbits at most: seconds, not minutes.
SMALL = dict(mode="ci", n_sigma=3, n_e=3, sigma_range=[0.1, 0.35], e_range=[0.95, 0.99],
             max_orbits=30, n_scan=5, bisect_tol=0.02, bisect_tol_e=0.004, boundary_steps=1,
             width_level=10, n_workers=2, bench_orbits=2)


@pytest.mark.parametrize("bad, name", [
    (dict(n_sigma=1), "n_sigma"),
    (dict(n_e=2.5), "n_e"),
    (dict(sigma_range=[0.4, 0.05]), "sigma_range"),
    (dict(sigma_range=[0.0, 0.4]), "sigma_range"),
    (dict(sigma_range=0.2), "sigma_range"),
    (dict(e_range=[0.95, 1.0]), "e_range"),
    (dict(theta0=float("nan")), "theta0"),
    (dict(omega0=1e6), "omega0"),
    (dict(max_orbits=0), "max_orbits"),
    (dict(max_orbits=100.5), "max_orbits"),
    (dict(threshold=0.0), "threshold"),
    (dict(threshold=1.5), "threshold"),
    (dict(seed=-1), "seed"),
    (dict(rtol=1.0), "rtol"),
    (dict(check_rtol=0.0), "check_rtol"),
    (dict(check_seed=0.5), "check_seed"),
    (dict(n_scan=1), "n_scan"),
    (dict(bisect_tol=0.0), "bisect_tol"),
    (dict(bisect_tol_e=-1e-5), "bisect_tol_e"),
    (dict(boundary_steps=-1), "boundary_steps"),
    (dict(width_level=200), "width_level"),            # above max_orbits = 100
    (dict(n_workers=-5), "n_workers"),
    (dict(bench_orbits=0), "bench_orbits"),
    (dict(mode="fast"), "mode"),
    (dict(gali_method="rk4"), "gali_method"),          # not in GALI_METHODS
    (dict(n_sigmas=60), "n_sigmas"),
])
def test_validate_rejects_bad_input_naming_the_parameter(bad, name):
    with pytest.raises(ValueError, match=name):
        study.validate(bad)


def test_validate_completes_and_normalises():
    p = study.validate(dict(n_sigma=8.0, sigma_range=(0.05, 0.4)))
    assert p["n_sigma"] == 8 and isinstance(p["n_sigma"], int)
    assert p["sigma_range"] == [0.05, 0.4]
    assert study.validate({}) == study.DEFAULTS
    assert study.DEFAULTS["gali_method"] == "taylor" and set(study.GALI_METHODS) == {
        "taylor", "dop853"}


def test_gali_method_reaches_gali():
    assert study.gali_options(study.validate({})) == {"method": "taylor"}
    assert study.gali_options(study.validate({"gali_method": "dop853"})) == {"method": "dop853"}


def test_both_tangent_kernels_agree_on_grid_points():
    # the Taylor and DOP853 tangent integrations give the same orbit counts (the verdicts
    # of the map) at a regular, a boundary-near and a chaotic point
    for sigma, e in ((0.1, 0.96), (0.2, 0.9684), (0.35, 0.985)):
        body = HY51.replace(sigma=sigma, e=e)
        c_t = gali.gali2_count(math.pi, 964.0, body, max_orbits=100, phi=0.3, method="taylor")
        c_d = gali.gali2_count(math.pi, 964.0, body, max_orbits=100, phi=0.3, method="dop853")
        assert abs(c_t[0] - c_d[0]) <= 1, (sigma, e, c_t, c_d)


def test_helpers_find_the_first_drop_and_later_windows():
    c = [40, 40, 12, 40, 5, 3]
    assert study.first_below(c, 40) == 2
    assert study.first_below(c, 10, start=2) == 4
    assert study.first_below(c, 1) is None
    assert study.window_count(c, 40) == 1              # the 40 at index 3
    assert study.window_count([40, 40], 40) == 0


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("HY51_ROOT", str(tmp_path_factory.mktemp("root")))   # caches in a temp root
    try:
        yield study.compute(SMALL)
    finally:
        mp.undo()


def _count(sigma, e, p):
    """Orbits to the GALI(2) threshold at (sigma, e), straight from gali (no tasks, no cache)."""
    body = Body(e=e, period=HY51.period, sigma=sigma)
    return gali.gali2_count(p["theta0"], p["omega0"], body, p["max_orbits"], p["threshold"],
                            phi=gali.orientation_from_seed(p["seed"]), rtol=p["rtol"],
                            atol=p["atol"])[0]


def test_hy51_sits_on_the_stable_side(small):
    s = small["stats"]
    assert s["body_stable"] and s["body_count"] == SMALL["max_orbits"]
    assert s["sigma_crit_at_body_e"] > HY51.sigma and s["body_margin_sigma"] > 0
    # NaN when no scan point past the crossing falls below width_level
    assert not (s["transition_width_sigma"] < 0) and not (s["transition_width_e"] < 0)


def test_bisected_brackets_are_narrow_and_bracket_the_drop(small):
    s, p = small["stats"], study.validate(SMALL)
    mo = p["max_orbits"]
    lo, hi = s["sigma_crit_bracket"]
    assert 0 < hi - lo <= p["bisect_tol"]
    # independent recount at the two ends: stable below, GALI(2) decays above
    assert _count(lo, HY51.e, p) >= mo > _count(hi, HY51.e, p)
    lo, hi = s["e_crit_bracket"]
    assert 0 < hi - lo <= p["bisect_tol_e"]
    assert _count(HY51.sigma, lo, p) >= mo > _count(HY51.sigma, hi, p)
    # the loss of stability at HY51's e is insensitive to tolerance and orientation
    assert s["sigma_crit_spread"] <= p["bisect_tol"]


def test_map_is_stable_at_low_sigma_and_e_chaotic_at_high(small):
    s, plot, p = small["stats"], small["plot"], study.validate(SMALL)
    count = plot["count"]
    assert count.shape == (p["n_e"], p["n_sigma"])
    assert count[0, 0] == p["max_orbits"] and count[-1, -1] < p["width_level"]
    assert 0 < s["stable_fraction"] < 1
    assert s["stable_fraction"] == np.mean(count >= p["max_orbits"])
    # one grid point recounted directly
    assert count[1, 2] == _count(float(plot["sigma"][2]), float(plot["e"][1]), p)
    # the column boundaries lie between grid rows, where the column's count drops
    for j, (ec, kind) in enumerate(zip(s["boundary_e_crit"], s["boundary_e_kind"])):
        if kind == "inside":
            i = int(np.argmax(count[:, j] < p["max_orbits"]))
            assert plot["e"][i - 1] <= ec <= plot["e"][i]


def test_gali_histories_regular_and_chaotic(small):
    s, hist, p = small["stats"], small["plot"]["histories"], study.validate(SMALL)
    assert all(len(h) == p["max_orbits"] + 1 for h in hist.values())
    # 0.1 rad off HY51's start, the k^-2 law of a regular orbit ...
    assert -2.5 < s["body_off_centre_loglog_slope"] < -1.5
    # ... at the start itself (the island's elliptic centre) GALI(2) only oscillates
    # (over orbits 10-30 the oscillation still tilts the fit; -0.08 over 10-100)
    assert s["body_loglog_slope"] > s["body_off_centre_loglog_slope"] + 1.0
    assert s["body_gali_min"] > 0.05
    # well into chaos, the exponential fall through the threshold
    assert np.min(hist["chaotic"]) < p["threshold"]


def test_cost_is_measured_only_with_a_timer(tmp_path, monkeypatch, small):
    assert "ms_per_orbit_tangent" not in small["stats"]
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    calls = []

    def timer(fns):
        calls.append(len(fns))
        return [1.0, 2.0, 4.0, 0.5]       # seconds: plain, plain DOP853, tangent DOP853, Taylor
    # the cached parts are recomputed in the fresh root: keep it tiny
    r = study.compute(dict(SMALL, n_sigma=2, n_e=2, n_scan=2, max_orbits=5, width_level=5),
                      timer=timer)
    assert calls == [4]
    assert r["stats"]["ms_per_orbit_tangent"] == 1e3 * 0.5 / SMALL["bench_orbits"]   # Taylor
    assert r["stats"]["ms_per_orbit_tangent_dop853"] == 1e3 * 4.0 / SMALL["bench_orbits"]
    assert r["stats"]["tangent_taylor_speedup_over_dop853"] == 8.0
    assert math.isnan(r["stats"]["body_loglog_slope"])     # no orbits 10.. to fit


def test_auto_start_and_eccentricities_are_checked_then_derived():
    from hy51lib.studies import sigma_e
    p = sigma_e.validate(dict(omega0="auto", e_range="auto"))
    assert p["omega0"] == p["e_range"] == "auto"
    with pytest.raises(ValueError, match="theta0"):
        sigma_e.validate(dict(omega0="auto", theta0=float("nan")))
    # e_range from the body's e (no integration): 2006 HY51's own grid
    r = sigma_e.resolve(dict(sigma_e.validate(dict(e_range="auto"))))
    assert r["e_range"] == pytest.approx([0.95, 0.99]) and r["omega0"] == 964.0
