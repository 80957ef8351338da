"""GALI(2) and the maximal Lyapunov exponent of the planar spin (hy51lib.gali).

Physics checked: on a chaotic orbit GALI(2) falls as exp(-2 lambda k), with lambda
measured independently from two nearby plain trajectories; on a regular orbit it falls
as a power law k^-2 (and not at all at an elliptic centre); the aphelion map is
area-preserving; the tangent equations agree with finite differences of
``planar.aphelion_section``; the same generic GALI loop gives the textbook results on
the Chirikov standard map.
"""
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from hy51lib import HY51, gali, planar


def _decay_rate(series, floor=1e-13):
    """-slope of log GALI(2) against the orbit number, over the values above ``floor``."""
    k = np.arange(series.size)
    m = series > floor
    assert m.sum() >= 3, series
    return -np.polyfit(k[m], np.log(series[m]), 1)[0], int(m.sum())


def _loglog_slope(series, k_min):
    k = np.arange(series.size)
    sel = k >= k_min
    return np.polyfit(np.log(k[sel]), np.log(series[sel]), 1)[0]


# ----------------------------------------------------------------------- chaotic start

@pytest.mark.slow
@pytest.mark.parametrize("omega0", [500.0, 700.0])
def test_chaotic_start_decays_at_twice_the_lyapunov_exponent(omega0):
    # theta = pi, omega = 500 n (and 700 n) lie in the chaotic sea of 2006 HY51.
    r = gali.gali2(math.pi, omega0, max_orbits=100, body=HY51)
    assert r.reached and r.count <= 10, r
    assert r.value < 1e-12 and r.series.size == r.count + 1
    # GALI(2) is followed below the threshold (threshold 0) down to the 1e-13 floor
    # of its double-precision determinant, and its rate compared with lambda from two
    # nearby trajectories of the plain equation (no tangent equations) over the same
    # orbits: a chaotic orbit wanders in spin, so lambda is a finite-time quantity and
    # only the same stretch of orbit is comparable (a 200-orbit average differs by up
    # to 25 %).  Tolerance 20 %.
    full = gali.gali2(math.pi, omega0, max_orbits=12, threshold=0.0, body=HY51)
    rate, n_pts = _decay_rate(full.series)
    lam = gali.lyapunov_max(math.pi, omega0, n_pts - 1, method="shadow", body=HY51)
    assert lam > 1.0
    assert abs(rate / (2.0 * lam) - 1.0) < 0.2, (rate, lam)


def test_tangent_and_shadow_lyapunov_estimates_agree():
    # Same trajectory (before integration errors separate them), two estimators:
    # the growth of a tangent vector and of a 1e-7 separation of two plain runs.
    for omega0 in (300.0, 500.0):
        a = gali.lyapunov_max(math.pi, omega0, 10, method="shadow", body=HY51)
        b = gali.lyapunov_max(math.pi, omega0, 10, method="tangent", body=HY51)
        assert abs(b / a - 1.0) < 0.15, (omega0, a, b)


def test_renormalisation_does_not_change_the_index():
    # GALI(2) from the unnormalised tangent map (Jacobian of the aphelion map applied
    # to the initial pair) equals the renormalised series, orbit by orbit.
    r = gali.gali2(math.pi, 500.0, max_orbits=3, threshold=0.0, seed=3, body=HY51)
    J = gali.tangent_map(math.pi, 500.0, 3, body=HY51)
    W = np.array([[math.cos(r.phi), -math.sin(r.phi)], [math.sin(r.phi), math.cos(r.phi)]])
    for k, tol in ((1, 1e-8), (2, 1e-5), (3, 1e-2)):   # the last value is ~1e-12
        M = J[k - 1] @ W
        g = abs(np.linalg.det(M)) / np.prod(np.linalg.norm(M, axis=0))
        assert abs(g / r.series[k] - 1.0) < tol, (k, g, r.series[k])


# ------------------------------------------------------------------ the 964:1 resonance

def test_964_start_stays_above_threshold_without_decay():
    # theta = pi, omega = 964 n is (within ~1e-4 n) the elliptic fixed point at the
    # centre of the 964:1 island: the tangent map is a rotation, GALI(2) oscillates.
    r = gali.gali2(math.pi, 964.0, max_orbits=100, body=HY51)
    assert not r.reached and r.count == 100
    s = r.series
    assert s.min() > 1e-3, s.min()
    assert abs(_loglog_slope(s, 10)) < 0.5
    assert abs(r.lyapunov_tangent) < 0.01


def test_964_island_off_centre_decays_as_k_to_minus_two():
    # Inside the island but 0.1 rad off its centre: a regular orbit with twist, so the
    # two deviation vectors align with the invariant curve and GALI(2) ~ k^-2.
    r = gali.gali2(math.pi + 0.1, 964.0, max_orbits=200, threshold=1e-12, body=HY51)
    assert not r.reached
    assert r.series[100] > 1e-12
    slope = _loglog_slope(r.series, 10)
    assert abs(slope + 2.0) < 0.3, slope


# ---------------------------------------------------------------------- tangent map

@pytest.mark.parametrize("theta0, omega0", [(math.pi + 0.1, 964.0), (math.pi, 500.0),
                                            (1.0, 150.0)])
def test_tangent_map_against_finite_differences(theta0, omega0):
    n_orb = 2
    J = gali.tangent_map(theta0, omega0, n_orb, body=HY51)[-1]
    eps = 1e-6
    fd = np.empty((2, 2))
    for c, d in enumerate(((1.0, 0.0), (0.0, 1.0))):
        a = planar.aphelion_section(theta0 + eps * d[0], omega0 + eps * d[1], n_orb, body=HY51)
        b = planar.aphelion_section(theta0 - eps * d[0], omega0 - eps * d[1], n_orb, body=HY51)
        fd[0, c] = (a[0][-1] - b[0][-1]) / (2 * eps)
        fd[1, c] = (a[1][-1] - b[1][-1]) / (2 * eps)
    err = np.abs(J - fd).max() / np.abs(J).max()
    assert err < 1e-3, (J, fd)
    # The aphelion map is area-preserving.
    assert abs(np.linalg.det(J) - 1.0) < 1e-5


def test_tangent_rhs_is_the_jacobian_of_the_planar_rhs():
    p = gali.kernel_params(HY51.replace(sigma=0.3))
    rng = np.random.default_rng(5)
    for _ in range(5):
        E, th, w = rng.uniform(-math.pi, math.pi), rng.uniform(0, 6), rng.uniform(-50, 50)
        y = np.array([th, w, 1.0, 0.0, 0.0, 1.0])
        dy = np.empty(6)
        gali.tangent_rhs(E, y, p, dy)
        f0 = np.empty(2)
        planar.planar_rhs(E, y[:2], p, f0)
        np.testing.assert_allclose(dy[:2], f0, rtol=1e-14, atol=1e-14)
        h = 1e-6
        cols = []
        for d in ((h, 0.0), (0.0, h)):
            fp, fm = np.empty(2), np.empty(2)
            planar.planar_rhs(E, y[:2] + d, p, fp)
            planar.planar_rhs(E, y[:2] - d, p, fm)
            cols.append((fp - fm) / (2 * h))
        jac = np.column_stack(cols)
        np.testing.assert_allclose(dy[2:4], jac[:, 0], rtol=1e-6, atol=1e-6 * abs(jac).max())
        np.testing.assert_allclose(dy[4:6], jac[:, 1], rtol=1e-6, atol=1e-6 * abs(jac).max())


# ------------------------------------------------------------- the two levels of API

@pytest.mark.parametrize("method, kernel, tol", [
    ("dop853", "gali2_orbits", 1e-12), ("taylor", "gali2_orbits_taylor", gali.TAYLOR_TOL)])
def test_low_level_kernel_matches_high_level_and_stops_early(method, kernel, tol):
    p = gali.kernel_params(HY51)
    phi = gali.orientation_from_seed(7)
    st, count, g = getattr(gali, kernel)(math.pi, 500.0, p, 100, 1e-12, phi, tol, 1e-12)
    r = gali.gali2(math.pi, 500.0, max_orbits=100, threshold=1e-12, seed=7, method=method, body=HY51)
    assert st == 0 and count == r.count and g == r.value
    assert count < 100 and g < 1e-12
    assert gali.gali2_count(math.pi, 500.0, seed=7, method=method, body=HY51) == (count, g)
    assert gali.DEFAULT_METHOD == "taylor" and gali.gali2(
        math.pi, 500.0, max_orbits=100, threshold=1e-12, seed=7, body=HY51).value == (
        gali.gali2(math.pi, 500.0, max_orbits=100, threshold=1e-12, seed=7,
                   method="taylor", body=HY51).value)
    # a different seed is a different (random) orientation, same verdict
    assert gali.gali2(math.pi, 500.0, seed=8, body=HY51).phi != r.phi
    assert gali.gali2(math.pi, 500.0, seed=8, body=HY51).reached


def test_kernel_runs_in_threads():
    p = gali.kernel_params(HY51)
    starts = [(math.pi, 400.0), (math.pi, 500.0), (1.0, 600.0), (2.0, 300.0)]

    def one(s):
        return gali.gali2_orbits(s[0], s[1], p, 50, 1e-12, 0.4, 1e-12, 1e-12)

    serial = [one(s) for s in starts]
    with ThreadPoolExecutor(2) as ex:
        threaded = list(ex.map(one, starts))
    assert serial == threaded


def test_count_task_and_bisection():
    base = dict(e=HY51.e, period=HY51.period, theta0=math.pi, omega0=964.0, max_orbits=100,
                threshold=1e-12, phi=0.0)
    with pytest.raises(ValueError, match="period"):               # no 2006 HY51 default
        gali.count_task({k: v for k, v in dict(base, sigma=0.2).items() if k != "period"})
    with pytest.raises(ValueError, match="omega0"):               # even with nothing to count
        gali.bisect_task({k: v for k, v in dict(base, lo=0.2, hi=0.3, n_steps=0).items()
                          if k != "omega0"})
    assert gali.count_task(dict(base, sigma=0.2))[0] == 100       # HY51: stable
    assert gali.count_task(dict(base, sigma=0.3))[0] < 100        # well past the boundary
    b = gali.bisect_task(dict(base, lo=0.2, hi=0.3, count_lo=100, n_steps=2))
    assert b["n_eval"] == 2 and 0.2 <= b["lo"] < b["hi"] <= 0.3
    assert b["hi"] - b["lo"] == pytest.approx(0.025)
    assert b["count_lo"] >= 100 and (b["count_hi"] is None or b["count_hi"] < 100)


# ------------------------------------------------------------- the standard map

def test_standard_map_regular_torus_power_law():
    # K = 0.5: (x, p) = (0.5, 2.0) lies on a rotational KAM torus.
    r = gali.standard_map_gali2(0.5, 2.0, 0.5, 10_000, threshold=1e-12)
    assert not r.reached and r.count == 10_000
    assert abs(_loglog_slope(r.series, 100) + 2.0) < 0.1
    assert abs(r.lyapunov_tangent) < 5e-3


def test_standard_map_chaotic_rate_is_twice_lyapunov():
    K = 5.0
    lam = gali.standard_map_lyapunov(1.0, 1.0, K, 200_000)
    assert abs(lam / math.log(K / 2) - 1.0) < 0.1        # Chirikov: lambda ~ ln(K/2)
    rng = np.random.default_rng(1)
    rates = []
    for i in range(20):
        x, p = rng.uniform(0, 2 * math.pi, 2)
        r = gali.standard_map_gali2(x, p, K, 200, threshold=1e-12, seed=i)
        assert r.reached and r.count < 40
        rates.append(_decay_rate(r.series)[0])
    # one short run fluctuates by ~25 %; the mean over 20 starts by ~6 %
    assert abs(np.mean(rates) / (2 * lam) - 1.0) < 0.2, (np.mean(rates), lam)


# ---------------------------------------------------------------------- bad input

@pytest.mark.parametrize("kwargs, name", [
    (dict(theta0=float("nan")), "theta0"),
    (dict(omega0="fast"), "omega0"),
    (dict(omega0=1e9), "omega0"),
    (dict(max_orbits=0), "max_orbits"),
    (dict(max_orbits=2.5), "max_orbits"),
    (dict(threshold=1.5), "threshold"),
    (dict(threshold=-1e-12), "threshold"),
    (dict(seed=-1), "seed"),
    (dict(seed=1.5), "seed"),
    (dict(rtol=0.1), "rtol"),
    (dict(atol=-1.0), "atol"),
    (dict(body="HY51"), "body"),
])
def test_bad_input_names_the_parameter(kwargs, name):
    args = dict(theta0=math.pi, omega0=964.0, body=HY51)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        gali.gali2(**args)


def test_bad_input_other_entry_points():
    with pytest.raises(ValueError, match="method"):
        gali.lyapunov_max(math.pi, 500.0, 10, method="qr", body=HY51)
    with pytest.raises(ValueError, match="d0"):
        gali.lyapunov_max(math.pi, 500.0, 10, d0=0.0, body=HY51)
    with pytest.raises(ValueError, match="n_orbits"):
        gali.tangent_map(math.pi, 500.0, 0, body=HY51)
    with pytest.raises(ValueError, match="K"):
        gali.standard_map_gali2(0.0, 0.0, -1.0, 10)
    with pytest.raises(ValueError, match="n_iter"):
        gali.standard_map_gali2(0.0, 0.0, 1.0, 0)
    with pytest.raises(ValueError, match="param"):
        gali.bisect_task(dict(param="period", lo=0.1, hi=0.2, e=0.9))
    with pytest.raises(ValueError, match="lo, hi"):
        gali.bisect_task(dict(lo=0.3, hi=0.2, e=0.9))
    with pytest.raises(ValueError, match="phi"):
        gali.gali2_count(math.pi, 964.0, phi=float("inf"), body=HY51)
