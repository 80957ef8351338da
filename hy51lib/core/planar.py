"""Planar spin kernels: the equation of motion in the eccentric anomaly and its integrators.

    dtheta/dE = w rho,    dw/dE = -(3/2) sigma sin 2(theta - f) / rho^2,   rho = 1 - e cos E

(w = omega / n; see ``docs/physics.md``).  Pure numba functions of floats and arrays;
the validated API is ``hy51lib.planar``.
"""
import math

import numpy as np
from numba import njit

from .dop853 import make_dop853
from .taylor import taylor_stops


MAX_STEPS_PER_ORBIT = 2_000_000


@njit(cache=True, nogil=True)
def planar_rhs(E, y, p, dy):
    """Right-hand side in the eccentric anomaly.

    Parameters
    ----------
    E : float
        Eccentric anomaly, rad.
    y : ndarray, shape (2,)
        (theta [rad], w = omega/n).
    p : ndarray, shape (4,)
        (e, sigma, sqrt(1 - e^2), largest torque phase per step [rad]).
    dy : ndarray, shape (2,)
        Output: (dtheta/dE, dw/dE).

    Notes
    -----
    With x = cos E - e and s = sqrt(1-e^2) sin E (so rho cos f = x, rho sin f = s),
    rho^2 sin 2(theta - f) = sin 2theta (x^2 - s^2) - cos 2theta (2 x s); no atan2 is needed.
    """
    e = p[0]
    cE = math.cos(E)
    sE = math.sin(E)
    rho = 1.0 - e * cE
    x = cE - e
    s = p[2] * sE
    th2 = 2.0 * y[0]
    s2t = math.sin(th2)
    c2t = math.cos(th2)
    r2 = rho * rho
    dy[0] = y[1] * rho
    dy[1] = -1.5 * p[1] * (s2t * (x * x - s * s) - c2t * (2.0 * x * s)) / (r2 * r2)


@njit(cache=True, nogil=True)
def planar_step_limit(E, y, dy, p):
    """Largest step (in E) advancing the torque phase 2(theta - f) by at most p[3] rad.

    The phase rate is 2 |dtheta/dE - df/dE| <= 2 |w| rho + 2 df/dE, with
    df/dE = sqrt(1-e^2)/rho; the cap keeps DOP853's error estimate reliable
    on the fast far-field oscillation (without it, rare steps with hΩ ≳ 2 pass
    the test with errors 1e3 times the tolerance).
    """
    rho = 1.0 - p[0] * math.cos(E)
    rate = 2.0 * abs(dy[0]) + 2.0 * p[2] / rho
    return p[3] / rate


_dop853_planar = make_dop853(planar_rhs, planar_step_limit)


@njit(cache=True, nogil=True)
def integrate_stops(theta0, w0, E0, E_stops, p, rtol, atol, max_steps, out):
    """Integrate the planar equation from (theta0, w0) at E0 and record at each stop.

    The default kernel: ``core.taylor.taylor_stops`` with tolerance ``rtol`` (``atol`` is
    not used: the Taylor step criterion is relative to max(1, |w|)).  Arguments and
    returns as in ``integrate_stops_dop853``.
    """
    return taylor_stops(theta0, w0, E0, E_stops, p, rtol, max_steps, out)


@njit(cache=True, nogil=True)
def integrate_stops_dop853(theta0, w0, E0, E_stops, p, rtol, atol, max_steps, out):
    """Integrate the planar equation from (theta0, w0) at E0 and record at each stop (DOP853).

    Parameters
    ----------
    theta0, w0 : float
        Initial angle (rad) and spin (units of n).
    E0 : float
        Initial eccentric anomaly (rad).
    E_stops : ndarray, shape (m,)
        Increasing eccentric anomalies > E0.
    p : ndarray, shape (4,)
        (e, sigma, sqrt(1 - e^2), largest torque phase per step [rad]).
    rtol, atol : float
        Tolerances.
    max_steps : int
        Step budget.
    out : ndarray, shape (m, 2)
        (theta unwrapped, w) at the stops.

    Returns
    -------
    status, n_done, n_steps : int
    """
    y0 = np.empty(2)
    y0[0] = theta0
    y0[1] = w0
    wrap = np.zeros(2)
    wrap[0] = 2.0 * math.pi
    status, done, steps, h = _dop853_planar(E0, y0, E_stops, p, rtol, atol, wrap,
                                    0.0, max_steps, out)
    return status, done, steps


@njit(cache=True, nogil=True)
def one_orbit(theta0, w0, p, rtol, atol, max_steps):
    """One orbit aphelion to aphelion with the default (Taylor) kernel.

    Returns (theta(T/2) unwrapped [rad], w(T/2) [n], status) from theta0, w0 at -T/2;
    ``rtol`` is the Taylor tolerance (``atol`` unused, kept for a uniform signature).
    """
    stops = np.empty(1)
    stops[0] = math.pi
    out = np.empty((1, 2))
    status, done, steps = integrate_stops(theta0, w0, -math.pi, stops, p, rtol, atol,
                                          max_steps, out)
    return out[0, 0], out[0, 1], status


#: Step budget of one sampled orbit (far above what any orbit of the tables needs).
MAX_STEPS_PER_SAMPLE = 20_000_000


@njit(cache=True, nogil=True, inline="always")
def sample(phi, w, p, rtol, atol):
    """The one-orbit map at free perihelion phase ``phi`` (rad) and aphelion spin ``w``
    (units of n): (dω [n], δφ [rad], status) by one direct integration from
    θ(−T/2) = (φ − π w) mod π — the tables' samples, and the ODE map's step."""
    th0 = phi - math.pi * w
    th0 -= math.pi * math.floor(th0 / math.pi)      # same orientation, bounded number
    th1, w1, st = one_orbit(th0, w, p, rtol, atol, MAX_STEPS_PER_SAMPLE)
    return w1 - w, th1 - th0 - math.pi * (w + w1), st


@njit(cache=True, nogil=True)
def half_orbit(theta0, w0, p, rtol, max_steps):
    """Aphelion to perihelion (E from −π to 0) with the default (Taylor) kernel: (theta at
    perihelion unwrapped [rad], w there [n], status) from theta0, w0 at −T/2."""
    stops = np.zeros(1)
    out = np.empty((1, 2))
    status, done, steps = integrate_stops(theta0, w0, -math.pi, stops, p, rtol, rtol,
                                          max_steps, out)
    return out[0, 0], out[0, 1], status


@njit(cache=True, nogil=True)
def half_sample(phi, w, p, rtol):
    """The half-orbit map at free perihelion phase ``phi`` (rad) and aphelion spin ``w``
    (units of n): (θ_p mod π [rad], kick w_p − w [n], lag φ − θ_p [rad], status) by one
    direct integration from θ(−T/2) = (φ − π w) mod π to perihelion, φ = θ(−T/2) + π w
    unreduced, so the lag is the small non-free part of the half rotation."""
    th0 = phi - math.pi * w
    th0 -= math.pi * math.floor(th0 / math.pi)
    thp, wp, st = half_orbit(th0, w, p, rtol, MAX_STEPS_PER_SAMPLE)
    lag = (th0 + math.pi * w) - thp
    return thp - math.pi * math.floor(thp / math.pi), wp - w, lag, st


#: Largest phase of the torque, 2(theta - f), advanced in one step (rad).
MAX_PHASE_PER_STEP = 2.0
