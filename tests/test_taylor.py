"""The hand-written Taylor kernel (hy51lib.core.taylor) against heyoka.py and DOP853."""
import math

import numpy as np
import pytest

from hy51lib import HY51, planar
from hy51lib.testing import peers
from hy51lib.core import taylor
from hy51lib.core.dop853 import STATUS_MAX_STEPS, STATUS_NONFINITE, STATUS_OK

P = np.array([HY51.e, HY51.sigma, math.sqrt(1.0 - HY51.e ** 2)])

# Aphelion spins over |w| <= 2000 n: retrograde, near zero, the resonance, beyond;
# the angles are random (seeded) so no state sits on a symmetry of the torque.
W0S = (-2000.0, -964.0, -3.0, 0.0, 0.37, 964.0, 1600.0, 2000.0)
THETA0S = np.random.default_rng(2006).uniform(0.0, 2.0 * math.pi, len(W0S))
STATES = list(zip(THETA0S.tolist(), W0S))


@pytest.fixture(scope="module")
def heyoka_ref():
    """heyoka.py, the planar equation in E exactly as in planar.py, tol 1e-15, built once."""
    pytest.importorskip("heyoka")
    ta = peers.heyoka_planar(P[0], P[1], tol=1e-15)

    def run(theta0, w0, stops):
        ta.time = -math.pi
        ta.state[:] = [theta0, w0]
        out = []
        for E_stop in stops:
            ta.propagate_until(float(E_stop))
            out.append(ta.state.copy())
        return np.array(out)

    return run


def run_taylor(theta0, w0, stops, tol=taylor.DEFAULT_TOL, E0=-math.pi, max_steps=10**7):
    stops = np.asarray(stops, dtype=np.float64)
    out = np.empty((stops.size, 2))
    status, done, steps = taylor.taylor_stops(theta0, w0, E0, stops, P, tol, max_steps, out)
    assert status == STATUS_OK and done == stops.size, (status, done)
    return out


@pytest.mark.parametrize("theta0, w0", STATES)
def test_one_orbit_against_heyoka(heyoka_ref, theta0, w0):
    th, w = run_taylor(theta0, w0, [math.pi])[0]
    th_ref, w_ref = heyoka_ref(theta0, w0, [math.pi])[0]
    assert abs(w - w_ref) < 1e-7, (w, w_ref)
    assert abs(th - th_ref) < 1e-6, (th, th_ref)


def test_interior_stops_against_heyoka(heyoka_ref):
    # Stops away from the apses exercise the E -> f conversion of the stop points.
    stops = [-2.5, -math.pi / 2, -0.3, 0.0, 0.05, 1.0, math.pi / 2, 3.0, math.pi]
    ours = run_taylor(math.pi, 964.0, stops)
    ref = heyoka_ref(math.pi, 964.0, stops)
    assert np.max(np.abs(ours[:, 1] - ref[:, 1])) < 1e-7
    assert np.max(np.abs(ours[:, 0] - ref[:, 0])) < 1e-6


def test_three_orbits_against_dop853():
    stops = np.array([math.pi, 3.0 * math.pi, 5.0 * math.pi])
    out = np.empty((3, 2))
    status, done, steps = planar.integrate_stops_dop853(math.pi, 964.0, -math.pi, stops,
                                                        planar.kernel_params(HY51), 1e-13,
                                                        1e-13, 10**8, out)
    assert status == STATUS_OK
    ours = run_taylor(math.pi, 964.0, stops)
    np.testing.assert_allclose(ours, out, rtol=0.0, atol=1e-8)


def test_stops_within_one_call_equal_chained_calls():
    both = run_taylor(math.pi, 964.0, [0.0, math.pi])
    first = run_taylor(math.pi, 964.0, [0.0])[0]
    second = run_taylor(first[0], first[1], [math.pi], E0=0.0)[0]
    np.testing.assert_allclose(both[0], first, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(both[1], second, rtol=0.0, atol=1e-11)


def test_theta_branch_only_shifts_the_output():
    # theta enters only through sin/cos 2 theta; the kernel reduces it internally.
    # (The shifted start is itself rounded to ~1e-12 rad, hence the bounds.)
    a = run_taylor(0.7, 964.0, [math.pi])[0]
    b = run_taylor(0.7 + 2.0 * math.pi * 1000, 964.0, [math.pi])[0]
    assert abs((b[0] - 2.0 * math.pi * 1000) - a[0]) < 1e-9
    assert abs(b[1] - a[1]) < 1e-10


def test_circular_orbit_conserves_the_pendulum_energy():
    # e = 0: f = E = M, psi = theta - M obeys psi'' = -1.5 sigma sin 2psi, so
    # (w - 1)^2 / 2 - 0.75 sigma cos 2psi is conserved.
    p0 = np.array([0.0, 0.2, 1.0])
    stops = np.linspace(0.5, 10 * 2 * math.pi, 40)
    out = np.empty((stops.size, 2))
    theta0, w0 = 0.3, 1.4
    status, done, _ = taylor.taylor_stops(theta0, w0, 0.0, stops, p0, 1e-13, 10**7, out)
    assert status == STATUS_OK
    energy = 0.5 * (out[:, 1] - 1.0) ** 2 - 0.75 * 0.2 * np.cos(2.0 * (out[:, 0] - stops))
    e0 = 0.5 * (w0 - 1.0) ** 2 - 0.75 * 0.2 * math.cos(2.0 * theta0)
    assert np.max(np.abs(energy - e0)) < 1e-12


def test_status_codes():
    stops = np.array([0.0, math.pi])
    out = np.zeros((2, 2))
    status, done, steps = taylor.taylor_stops(math.pi, 964.0, -math.pi, stops, P, 1e-12, 100, out)
    assert (status, done, steps) == (STATUS_MAX_STEPS, 0, 100)
    status, done, steps = taylor.taylor_stops(math.nan, 964.0, -math.pi, stops, P, 1e-12, 100, out)
    assert status == STATUS_NONFINITE and done == 0


def test_default_order_grows_with_precision():
    orders = [taylor.default_order(10.0 ** -k) for k in range(6, 17)]
    assert orders == sorted(orders) and orders[0] >= taylor.MIN_ORDER
    assert taylor.default_order(1e-12) == 17
