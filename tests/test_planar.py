import math

import numpy as np
import pytest

from hy51lib import HY51, Body, planar
from hy51lib.planar import kernel_params, integrate_stops

# Aphelion states sampling |omega| <= 2000 n: retrograde, slow, the low-end, chaotic
# middle, the resonances and beyond.
STATES = [(2.1, -2000.0), (0.4, -964.0), (1.3, -150.0), (2.9, -3.0), (0.0, 0.0), (1.0, 2.5),
          (0.7, 12.0), (2.2, 100.0), (0.3, 500.0), (math.pi, 964.0), (1.1, 1042.25),
          (2.6, 1300.0), (0.9, 1600.0), (1.9, 1900.0), (0.5, 2000.0)]


@pytest.mark.parametrize("method", planar.METHODS)
@pytest.mark.parametrize("theta0, w0", STATES)
def test_one_orbit_against_heyoka(heyoka_planar, theta0, w0, method):
    # at each method's default tolerance
    th, om = planar.aphelion_section(theta0, w0, 1, method=method, body=HY51)
    th_ref, om_ref = heyoka_planar(theta0, w0)
    assert abs(om[-1] - om_ref) < 1e-7, (om[-1], om_ref)
    assert abs(th[-1] - th_ref) < 1e-6, (th[-1], th_ref)


def _scipy_time_domain(theta0, w0, body, rtol=1e-13):
    """Independent reference: the equation in time t (days) with a Kepler solve, scipy DOP853."""
    from scipy.integrate import solve_ivp
    e, n, s = body.e, body.n, body.sigma

    def kepler_E(M):
        E = M + 0.85 * e * np.sign(np.sin(M)) if abs(M) > 1e-300 else 0.0
        for _ in range(60):
            d = (E - e * math.sin(E) - M) / (1 - e * math.cos(E))
            E -= d
            if abs(d) < 1e-16:
                break
        return E

    def rhs(t, y):
        M = math.remainder(n * t, 2 * math.pi)
        E = kepler_E(M)
        r = 1 - e * math.cos(E)
        f = 2 * math.atan2(math.sqrt(1 + e) * math.sin(E / 2), math.sqrt(1 - e) * math.cos(E / 2))
        return [y[1], -1.5 * n * n * s / r**3 * math.sin(2 * (y[0] - f))]

    sol = solve_ivp(rhs, (-body.T / 2, body.T / 2), [theta0, w0 * n], method="DOP853",
                    rtol=rtol, atol=rtol, max_step=body.T / 50)
    assert sol.success
    return sol.y[0, -1], sol.y[1, -1] / n


@pytest.mark.slow
@pytest.mark.parametrize("theta0, w0", [(0.8, 30.0), (math.pi, 964.0)])
def test_one_orbit_against_scipy_dop853_in_time(theta0, w0):
    th, om = planar.aphelion_section(theta0, w0, 1, body=HY51)
    th_ref, om_ref = _scipy_time_domain(theta0, w0, HY51)
    assert abs(om[-1] - om_ref) < 2e-8
    assert abs(th[-1] - th_ref) < 2e-7


@pytest.mark.parametrize("method", planar.METHODS)
def test_time_reversal_symmetry(method):
    # phi(t) = -theta(-t) solves the same equation: from (-theta1, omega1) at -T/2 the
    # body reaches (-theta0, omega0) at +T/2.
    theta0, w0 = 0.37, 300.0
    th, om = planar.aphelion_section(theta0, w0, 1, method=method, body=HY51)
    th2, om2 = planar.aphelion_section(-th[-1], om[-1], 1, method=method, body=HY51)
    assert om2[-1] == pytest.approx(w0, abs=1e-8)
    assert th2[-1] == pytest.approx(-theta0, abs=1e-7)


@pytest.mark.parametrize("kernel", [integrate_stops, planar.integrate_stops_dop853])
def test_free_rotation_without_torque(kernel):
    p = kernel_params(HY51)
    p[1] = 0.0  # sigma = 0: free rotation, theta advances by 2 pi w per orbit exactly
    out = np.empty((3, 2))
    stops = np.array([math.pi, 3 * math.pi, 5 * math.pi])
    status, done, steps = kernel(0.25, 964.3, -math.pi, stops, p, 1e-12, 1e-12, 10**6, out)
    assert status == 0 and done == 3
    assert np.allclose(out[:, 1], 964.3, rtol=0, atol=1e-12)
    assert np.allclose(out[:, 0], 0.25 + 2 * math.pi * 964.3 * np.arange(1, 4), rtol=1e-13)


def test_methods_agree_over_twenty_orbits():
    a = planar.aphelion_section(0.3, 1203.37, 20, body=HY51)
    b = planar.aphelion_section(0.3, 1203.37, 20, method="dop853", rtol=1e-13, atol=1e-13, body=HY51)
    assert np.max(np.abs(a[1] - b[1])) < 2e-8
    assert np.max(np.abs(a[0] - b[0])) < 1e-6


def test_integrator_version_names_both_kernels():
    from hy51lib.core import dop853, taylor
    assert taylor.TAYLOR_VERSION in dop853.INTEGRATOR_VERSION


@pytest.mark.parametrize("method", planar.METHODS)
def test_perihelia_do_not_change_the_aphelia(method):
    th, om = planar.aphelion_section(math.pi, 964.0, 4, method=method, body=HY51)
    th2, om2, thp, omp = planar.aphelion_section(math.pi, 964.0, 4, perihelia=True,
                                                 method=method, body=HY51)
    assert thp.shape == (4,) and th2.shape == (5,)
    assert np.allclose(om, om2, atol=1e-8) and np.allclose(th, th2, atol=1e-7)
    # the perihelion state of orbit 0 is the one reached by a dense run at t = 0
    th3, om3 = planar.orbit_dense(math.pi, 964.0, [0.0], HY51)
    assert om3[0] == pytest.approx(omp[0], abs=1e-8)
    assert th3[0] == pytest.approx(thp[0], abs=1e-7)


def test_orbit_dense_hits_the_aphelion():
    t = np.array([-10.0, 0.0, 10.0, HY51.T / 2])
    th, om = planar.orbit_dense(0.3, 964.0, t, body=HY51)
    tha, oma, thp, omp = planar.aphelion_section(0.3, 964.0, 1, perihelia=True, body=HY51)
    assert om[-1] == pytest.approx(oma[-1], abs=1e-8)
    assert om[1] == pytest.approx(omp[0], abs=1e-8)
    assert th[1] == pytest.approx(thp[0], abs=1e-7)


def test_other_body():
    b = Body(e=0.5, period=365.25, sigma=0.1)
    th, om = planar.aphelion_section(0.0, 1.5, 3, body=b)
    assert np.all(np.isfinite(om)) and om.shape == (4,)
    # a circular orbit and an aligned start: the torque vanishes by symmetry at 1:1
    c = Body(e=0.0, period=10.0, sigma=0.3)
    th, om = planar.aphelion_section(math.pi, 1.0, 5, body=c)
    assert np.allclose(om, 1.0, atol=1e-10)


@pytest.mark.parametrize("kw, word", [
    (dict(n_orbits=-1), "n_orbits must be an integer >= 0"),
    (dict(n_orbits=2.5), "n_orbits must be an integer >= 0"),
    (dict(n_orbits="3"), "n_orbits must be an integer >= 0"),
    (dict(n_orbits=True), "n_orbits must be an integer >= 0"),
    (dict(theta0=float("nan")), "theta0 must be finite"),
    (dict(theta0=float("inf")), "theta0 must be finite"),
    (dict(omega0=float("-inf")), "omega0 must be finite"),
    (dict(omega0=None), "omega0 must be a finite real"),
    (dict(rtol=0.0), "rtol must be in"),
    (dict(body="HY51"), "body must be a hy51lib.Body"),
    (dict(method="rk4"), "method must be one of"),
])
def test_bad_input_raises_before_compiled_code(monkeypatch, kw, word):
    def boom(*a, **k):
        raise AssertionError("compiled code ran before validation")
    monkeypatch.setattr(planar, "integrate_stops", boom)
    monkeypatch.setattr(planar, "integrate_stops_dop853", boom)
    args = dict(theta0=0.0, omega0=964.0, n_orbits=3, body=HY51)
    args.update(kw)
    with pytest.raises(ValueError) as exc:
        planar.aphelion_section(**args)
    assert word in str(exc.value)


@pytest.mark.parametrize("kw", [dict(e=1.0), dict(e=1.2), dict(sigma=0.0), dict(sigma=-1.0)])
def test_bad_body_raises(kw):
    with pytest.raises(ValueError):
        planar.aphelion_section(0.0, 964.0, 3, body=HY51.replace(**kw))


def test_zero_orbits():
    th, om = planar.aphelion_section(1.0, 2.0, 0, body=HY51)
    assert th.tolist() == [1.0] and om.tolist() == [2.0]
