"""The Taylor-series tangent kernel (hy51lib.core.taylor_tangent) and GALI(2) on it.

References: heyoka.py's variational system of the planar equation in E
(``peers.heyoka_planar_variational``, tol 1e-15, written out from the equations, not
from our recurrences), finite differences of our own state series, the plain Taylor
kernel (same steps), and the DOP853 GALI(2) counts on cells of the sigma-e grid.

Error metrics: state, max(|dtheta| [rad], |dw| [n]); tangent, the largest component
error of the two vectors divided by max(1, largest component) (the tangent vectors are
linear: only their relative error means something).  The heyoka reference itself is
not exact: against heyoka in long double (tol 1e-19) it is off by up to ~1e-10 in the
state over one orbit (the w = 500 n start) and by ~2e-10 in the tangent at 964 n (a
double-precision floor that our kernel at tol 1e-15 shares), so the bounds below are
not tighter than that.
"""
import math

import numpy as np
import pytest

from hy51lib import HY51, gali
from hy51lib.core import taylor_tangent as tt
from hy51lib.testing import peers
from hy51lib.core import taylor
from hy51lib.core.dop853 import STATUS_MAX_STEPS, STATUS_NONFINITE, STATUS_OK

P = gali.kernel_params(HY51)

# Regular: the 964:1 island centre, 0.1 rad off it, a retrograde circulation.
REGULAR = [(math.pi, 964.0), (math.pi + 0.1, 964.0), (2.0, -300.0)]
# Chaotic (strongly: GALI(2) reaches 1e-12 within 10 orbits): the chaotic sea at
# ~500 n and at ~50 n, and near zero spin.
CHAOTIC = [(math.pi, 500.0), (1.0, 50.0), (0.3, 0.0)]
# Weakly chaotic: HY51's start on bodies past the stability boundary (sigma_crit ~
# 0.214 at HY51's e): GALI(2) reaches 1e-12 after ~14 and ~45 orbits and the tangent
# vectors grow by only ~1e3-1e4 in 10 orbits, so 10-orbit comparisons stay meaningful.
WEAK_SIGMAS = (0.24, 0.26)


def _aphelia(n):
    return np.array([-math.pi + 2.0 * math.pi * (k + 1) for k in range(n)])


def run_ours(theta0, w0, n_orbits, p=P, tol=1e-15, stops=None):
    stops = _aphelia(n_orbits) if stops is None else np.asarray(stops, dtype=float)
    out = np.empty((stops.size, 6))
    y0 = np.array([theta0, w0, 1.0, 0.0, 0.0, 1.0])
    status, done, steps = tt.taylor_tangent_stops(y0, -math.pi, stops, p, tol, 10**8, out)
    assert status == STATUS_OK and done == stops.size
    return out, steps


def state_err(a, b):
    return float(np.max(np.abs(a[:2] - b[:2])))


def tangent_err(a, b):
    return float(np.max(np.abs(a[2:] - b[2:])) / max(1.0, np.max(np.abs(b[2:]))))


@pytest.fixture(scope="module")
def heyoka_var():
    """run(theta0, w0, stops, sigma) -> heyoka states (n, 6) at tol 1e-15 (built once per sigma)."""
    pytest.importorskip("heyoka")
    cache = {}

    def run(theta0, w0, stops, sigma=HY51.sigma):
        if sigma not in cache:
            cache[sigma] = peers.heyoka_planar_variational(HY51.e, sigma, tol=1e-15)
        ta = cache[sigma]
        ta.time = -math.pi
        ta.state[:] = [theta0, w0, 1.0, 0.0, 0.0, 1.0]
        out = []
        for E in stops:
            ta.propagate_until(float(E))
            out.append(ta.state.copy())
        return np.array(out)

    return run


# ------------------------------------------------------------ against heyoka.py

@pytest.mark.parametrize("theta0, w0", REGULAR + CHAOTIC + [(0.4, -964.0), (5.0, 1600.0)])
def test_one_orbit_against_heyoka_variational(heyoka_var, theta0, w0):
    # Measured over these states, at tol 1e-15 and at the default 1e-13 alike: state
    # <= 4.7e-11, tangent <= 2.3e-10 (at 964 n, where heyoka's own tangent is 2.3e-10 off
    # the long-double solution).
    ref = heyoka_var(theta0, w0, [math.pi])[0]
    for tol in (1e-15, tt.DEFAULT_TOL):
        ours = run_ours(theta0, w0, 1, tol=tol)[0][0]
        assert state_err(ours, ref) < 5e-10
        assert tangent_err(ours, ref) < 1e-9


@pytest.mark.parametrize("theta0, w0", REGULAR)
def test_ten_orbits_regular_against_heyoka_variational(heyoka_var, theta0, w0):
    # Measured (tol 1e-15, every aphelion): state <= 2.0e-9 (the retrograde start; the
    # heyoka reference drifts ~1e-10 rad per orbit), tangent <= 1.1e-8.
    stops = _aphelia(10)
    ref = heyoka_var(theta0, w0, stops)
    ours = run_ours(theta0, w0, 10)[0]
    assert max(state_err(a, b) for a, b in zip(ours, ref)) < 2e-8
    assert max(tangent_err(a, b) for a, b in zip(ours, ref)) < 5e-8


@pytest.mark.parametrize("sigma", WEAK_SIGMAS)
def test_ten_orbits_weakly_chaotic_against_heyoka_variational(heyoka_var, sigma):
    # The tangent vectors grow ~3e3-6e3-fold in 10 orbits and the errors with them.
    # Measured against this reference: state <= 5.9e-8, tangent <= 3.9e-7 -- heyoka's
    # own error: against heyoka in long double (tol 1e-19) heyoka at 1e-15 is off by up
    # to 7e-8 and 4e-7 and ours by less (the long-double test below is the tighter one).
    p = gali.kernel_params(HY51.replace(sigma=sigma))
    stops = _aphelia(10)
    ref = heyoka_var(math.pi, 964.0, stops, sigma)
    ours = run_ours(math.pi, 964.0, 10, p=p)[0]
    assert np.max(np.abs(ref[-1, 2:])) > 1e3          # it is chaotic: the vectors grow
    assert max(state_err(a, b) for a, b in zip(ours, ref)) < 5e-7
    assert max(tangent_err(a, b) for a, b in zip(ours, ref)) < 3e-6


def test_ten_orbits_weakly_chaotic_against_long_double():
    # heyoka in extended precision (tol 1e-19) where the platform has it.  Measured at
    # sigma = 0.26, tol 1e-15: <= 9e-9 in the state and 6e-8 in the tangent with the
    # state-only step rule (the tangent rule of the kernel only lowers them); heyoka at
    # 1e-15 in double is at 3e-8 and 3e-7 against the same reference.
    hy = pytest.importorskip("heyoka")
    if np.finfo(np.longdouble).eps > 1e-17:
        pytest.skip("no extended long double on this platform")
    sigma = WEAK_SIGMAS[-1]
    p = gali.kernel_params(HY51.replace(sigma=sigma))
    stops = _aphelia(10)
    ta = peers.heyoka_planar_variational(HY51.e, sigma, tol=1e-19, fp_type=np.longdouble)
    ta.time = np.longdouble(-math.pi)
    ta.state[:] = [np.longdouble(v) for v in (math.pi, 964.0, 1.0, 0.0, 0.0, 1.0)]
    ref = []
    for E in stops:
        ta.propagate_until(np.longdouble(E))
        ref.append(ta.state.astype(float))
    ours = run_ours(math.pi, 964.0, 10, p=p)[0]
    assert max(state_err(a, b) for a, b in zip(ours, ref)) < 5e-8
    assert max(tangent_err(a, b) for a, b in zip(ours, ref)) < 3e-7
    del hy


def test_interior_stops_against_heyoka_variational(heyoka_var):
    # Stops away from the apses: the E -> f conversion of the stop points; the tangent
    # vectors at a stop do not depend on the time variable (its change is state-free).
    stops = [-2.5, -math.pi / 2, -0.3, 0.0, 0.05, 1.0, math.pi / 2, 3.0, math.pi]
    ours = run_ours(math.pi + 0.1, 964.0, 0, stops=stops)[0]
    ref = heyoka_var(math.pi + 0.1, 964.0, stops)
    for a, b in zip(ours, ref):       # measured: state <= 7.1e-11, tangent <= 1.5e-10
        assert state_err(a, b) < 1e-9
        assert tangent_err(a, b) < 1e-9


# ------------------------------------------------------ internal consistency

@pytest.mark.parametrize("theta0, w0", [(math.pi + 0.1, 964.0), (1.0, 50.0), (2.0, -300.0)])
def test_tangent_vectors_are_derivatives_of_the_state(theta0, w0):
    # Central differences of the kernel's own state (no heyoka): checks the tangent
    # recurrences, independently of any other integrator.  At a perihelion (E = 0) and
    # after one orbit.  Difference-quotient error ~1e-7 relative (eps^2 and rounding).
    stops = np.array([0.0, math.pi])
    ours = run_ours(theta0, w0, 0, stops=stops)[0]
    eps = 1e-6
    for col, d in ((0, (eps, 0.0)), (1, (0.0, eps))):
        a = run_ours(theta0 + d[0], w0 + d[1], 0, stops=stops)[0][:, :2]
        b = run_ours(theta0 - d[0], w0 - d[1], 0, stops=stops)[0][:, :2]
        fd = (a - b) / (2.0 * eps)
        tan = ours[:, 2 + 2 * col:4 + 2 * col]
        assert np.max(np.abs(fd - tan)) < 1e-5 * max(1.0, np.max(np.abs(tan)))


@pytest.mark.parametrize("theta0, w0", REGULAR + CHAOTIC)
def test_state_as_the_plain_kernel_with_no_larger_steps(theta0, w0):
    # The step rule is the plain kernel's on the state plus the same rule on the
    # tangent vectors: at least as many steps as taylor.taylor_stops (measured 1.15x to
    # 1.55x, 1.55x at 964 n, tol 1e-13) and the same state to within the plain kernel's
    # error (measured difference <= 1.6e-9, at 500 n).
    for tol in (1e-13, 1e-15):
        ours, steps = run_ours(theta0, w0, 1, tol=tol)
        out = np.empty((1, 2))
        st, done, steps_plain = taylor.taylor_stops(theta0, w0, -math.pi, np.array([math.pi]),
                                                    P, tol, 10**8, out)
        assert st == STATUS_OK and steps_plain <= steps <= 2 * steps_plain
        assert np.max(np.abs(ours[0, :2] - out[0])) < 1e-8


@pytest.mark.parametrize("theta0, w0", REGULAR + CHAOTIC)
def test_aphelion_map_preserves_area(theta0, w0):
    # det of the one-orbit Jacobian = 1: measured |det - 1| <= 1.1e-14 on the regular
    # starts, 1.4e-11 = 1.5e-16 |J|^2 at 500 n (|J| = 310: cancellation in the det).
    J = run_ours(theta0, w0, 1)[0][0, 2:].reshape(2, 2).T
    assert abs(np.linalg.det(J) - 1.0) < 1e-12 * max(1.0, np.max(np.abs(J)) ** 2)


def test_orbit_step_contract():
    # orbit_step = taylor_tangent_orbit: the state of taylor_tangent_stops at the next
    # aphelion, theta reduced to [0, 2 pi), steps counted in ctx.
    ref, steps = run_ours(math.pi + 0.1, 964.0, 2, tol=1e-13)
    y = np.array([math.pi + 0.1, 964.0, 1.0, 0.0, 0.0, 1.0])
    ctx = tt.make_context(-math.pi, 1e-13, taylor.default_order(1e-13), 10**7)
    for k in (1, 2):
        assert tt.orbit_step(k, y, P, ctx) == STATUS_OK
        assert 0.0 <= y[0] < 2.0 * math.pi
        assert abs((y[0] - ref[k - 1, 0] + math.pi) % (2 * math.pi) - math.pi) < 1e-10
        np.testing.assert_allclose(y[1:], ref[k - 1, 1:], rtol=0.0, atol=1e-10)
    assert ctx[4] == steps and ctx[0] == pytest.approx(3.0 * math.pi)


def test_status_codes():
    y0 = np.array([math.pi, 964.0, 1.0, 0.0, 0.0, 1.0])
    out = np.zeros((1, 6))
    assert tt.taylor_tangent_stops(y0, -math.pi, np.array([math.pi]), P, 1e-13, 100,
                                   out) == (STATUS_MAX_STEPS, 0, 100)
    y0[2] = math.nan
    assert tt.taylor_tangent_stops(y0, -math.pi, np.array([math.pi]), P, 1e-13, 100,
                                   out)[0] == STATUS_NONFINITE
    y = np.array([math.nan, 964.0, 1.0, 0.0, 0.0, 1.0])
    assert tt.taylor_tangent_orbit(y, P, 1e-13, 17, 1000)[0] == STATUS_NONFINITE


# ------------------------------------------------------------------ GALI(2)

def test_gali_decays_exponentially_on_a_chaotic_orbit():
    # As tests/test_gali.py for DOP853: rate of the decay = 2 lambda (lambda from two
    # plain trajectories, no tangent equations), within 20 %.
    r = gali.gali2(math.pi, 500.0, max_orbits=100, method="taylor", body=HY51)
    assert r.reached and r.count <= 10 and r.value < 1e-12
    full = gali.gali2(math.pi, 500.0, max_orbits=12, threshold=0.0, method="taylor", body=HY51)
    k = np.arange(full.series.size)
    m = full.series > 1e-13
    assert m.sum() >= 3
    rate = -np.polyfit(k[m], np.log(full.series[m]), 1)[0]
    lam = gali.lyapunov_max(math.pi, 500.0, int(m.sum()) - 1, method="shadow", body=HY51)
    assert lam > 1.0 and abs(rate / (2.0 * lam) - 1.0) < 0.2, (rate, lam)


def test_gali_bounded_at_the_island_centre_and_power_law_off_it():
    r = gali.gali2(math.pi, 964.0, max_orbits=100, method="taylor", body=HY51)
    assert not r.reached and r.count == 100
    k = np.arange(r.series.size)
    assert r.series.min() > 1e-3
    assert abs(np.polyfit(np.log(k[10:]), np.log(r.series[10:]), 1)[0]) < 0.5
    off = gali.gali2(math.pi + 0.1, 964.0, max_orbits=200, method="taylor", body=HY51)
    assert not off.reached
    k = np.arange(off.series.size)
    slope = np.polyfit(np.log(k[10:]), np.log(off.series[10:]), 1)[0]
    assert abs(slope + 2.0) < 0.3, slope


def test_gali_series_agrees_with_dop853():
    # The same orbits: at the island centre the two GALI(2) series agree to the
    # tangent error (measured ~1e-8 relative); on a chaotic orbit they agree down to
    # 1e-12 to ~1e-3 relative (measured 1e-3 at 7.5e-13; the DOP853 tangent error at
    # rtol 1e-12, amplified); below ~1e-14 both are at the rounding floor of the
    # determinant of two nearly parallel unit vectors and are not compared.
    a = gali.gali2(math.pi, 964.0, max_orbits=30, method="taylor", seed=3, body=HY51)
    b = gali.gali2(math.pi, 964.0, max_orbits=30, method="dop853", seed=3, body=HY51)
    np.testing.assert_allclose(a.series, b.series, rtol=1e-6)
    a = gali.gali2(math.pi, 500.0, max_orbits=5, threshold=0.0, method="taylor", seed=3, body=HY51)
    b = gali.gali2(math.pi, 500.0, max_orbits=5, threshold=0.0, method="dop853", seed=3, body=HY51)
    m = b.series > 1e-13
    assert m.sum() >= 4 and b.series[m].min() < 1e-12
    np.testing.assert_allclose(a.series[m], b.series[m], rtol=1e-2)


# HY51 and bodies past its boundary at HY51's e (counts ~56, 45, 14, 13 with DOP853);
# two corners of the paper's sigma-e grid (sigma 0.05..0.40, e 0.95..0.99).
CELLS = [(0.2, HY51.e), (0.22, HY51.e), (0.24, HY51.e), (0.26, HY51.e), (0.3, HY51.e),
         (0.05, 0.95), (0.4, 0.99)]


@pytest.mark.parametrize("sigma, e", CELLS)
def test_counts_to_threshold_agree_with_dop853(sigma, e):
    # The paper's set-up (theta = pi, 964 n, 100 orbits, threshold 1e-12) with the
    # notebook's tolerance 1e-12 and the Taylor default; the counts agree to within
    # one orbit (GALI(2) crosses 1e-12 between two aphelia in both).
    body = HY51.replace(sigma=sigma, e=e)
    c_dop, g_dop = gali.gali2_count(math.pi, 964.0, body, phi=0.7, rtol=1e-12, atol=1e-12)
    for tol in (1e-12, tt.DEFAULT_TOL):
        c_tay, g_tay = gali.gali2_count(math.pi, 964.0, body, phi=0.7, rtol=tol,
                                        method="taylor")
        assert abs(c_tay - c_dop) <= 1, (tol, c_tay, c_dop)
        assert (c_tay >= 100) == (c_dop >= 100)


# ------------------------------------------------------------------ the API

def test_the_default_is_named_and_dop853_stays_reachable():
    # the default method is the one gali.DEFAULT_METHOD names, at every level
    r0 = gali.gali2(math.pi, 500.0, max_orbits=20, seed=2, body=HY51)
    r1 = gali.gali2(math.pi, 500.0, max_orbits=20, seed=2, method=gali.DEFAULT_METHOD, body=HY51)
    assert gali.DEFAULT_METHOD == "taylor"
    assert np.array_equal(r0.series, r1.series) and r0.n_steps == r1.n_steps
    assert gali.kernel_version() == gali.kernel_version("taylor") == gali.TAYLOR_KERNEL_VERSION
    assert gali.kernel_version("dop853") == gali.KERNEL_VERSION != gali.TAYLOR_KERNEL_VERSION
    assert taylor.TAYLOR_VERSION in gali.TAYLOR_KERNEL_VERSION
    # the DOP853 path: its high level is its low-level kernel, and its count task too
    r2 = gali.gali2(math.pi, 500.0, max_orbits=20, seed=2, method="dop853",
                    rtol=gali.DEFAULT_RTOL, atol=gali.DEFAULT_ATOL, body=HY51)
    st, count, g = gali.gali2_orbits(math.pi, 500.0, P, 20, 1e-12, r2.phi,
                                     gali.DEFAULT_RTOL, gali.DEFAULT_ATOL)
    assert (count, g) == (r2.count, r2.value)
    assert gali.count_task(dict(sigma=0.2, e=HY51.e, period=HY51.period, theta0=math.pi,
                                omega0=964.0, phi=r2.phi, max_orbits=5,
                                method="dop853")) == \
        gali.gali2_count(math.pi, 964.0, max_orbits=5, phi=r2.phi, method="dop853", body=HY51)
    # two methods, one trajectory: their GALI(2) series agree where both are resolved
    assert np.allclose(r0.series[:3], r2.series[:3], rtol=1e-5)


def test_taylor_levels_agree():
    r = gali.gali2(math.pi, 500.0, max_orbits=100, seed=7, method="taylor", body=HY51)
    st, count, g = gali.gali2_orbits_taylor(math.pi, 500.0, P, 100, 1e-12, r.phi,
                                            gali.TAYLOR_TOL, 0.0)
    assert st == 0 and (count, g) == (r.count, r.value)
    assert gali.gali2_count(math.pi, 500.0, seed=7, method="taylor", body=HY51) == (count, g)
    assert gali.count_task(dict(sigma=HY51.sigma, e=HY51.e, period=HY51.period,
                                theta0=math.pi, omega0=500.0, phi=r.phi,
                                method="taylor")) == (count, g)
    assert r.n_steps > 0


def test_bad_method():
    with pytest.raises(ValueError, match="method"):
        gali.gali2(math.pi, 964.0, method="rk4", body=HY51)
    with pytest.raises(ValueError, match="method"):
        gali.gali2_count(math.pi, 964.0, method="taylor2", body=HY51)
