"""Planar (1D) spin-orbit dynamics: direct integration from aphelion to aphelion.

The equation (docs/physics.md, planar model), in the mean anomaly M = n t and with
w = omega / n:

    dtheta/dM = w,    dw/dM = -(3/2) sigma (a/r)^3 sin 2(theta - f)

is integrated in the eccentric anomaly E (dM = (r/a) dE), which needs no Kepler
solve and spreads the perihelion passage over |E| <~ sqrt(2(1-e)/e):

    dtheta/dE = w rho,    dw/dE = -(3/2) sigma sin 2(theta - f) / rho^2,   rho = 1 - e cos E.

Orbit k (k = 0, 1, ...) runs from the aphelion E = (2k-1) pi (t = -T/2 + kT)
through the perihelion E = 2k pi to the aphelion E = (2k+1) pi.

Two kernels with one contract (stops in E, states (theta unwrapped, w)):

* ``method="taylor"`` (default): the hand-written adaptive Taylor series of
  ``hy51lib.core.taylor`` (2.6x faster than heyoka.py at equal accuracy at 964 n, see
  ``benchmarks/bench_planar.py``); one tolerance, ``rtol``.
* ``method="dop853"``: the shared DOP853 core of ``hy51lib.core.dop853`` with a cap on
  the torque phase advanced per step; ``rtol`` and ``atol``.
"""
import math

import numpy as np

from ._validate import check_choice, check_finite, check_n_orbits, check_tol
from .body import check_body
from .core import kepler, taylor
from .core.dop853 import STATUS_OK, status_message
from .core.planar import (MAX_PHASE_PER_STEP, MAX_STEPS_PER_ORBIT, integrate_stops,
                          integrate_stops_dop853, one_orbit, planar_rhs)

__all__ = ["aphelion_section", "orbit_dense", "planar_rhs", "integrate_stops",
           "integrate_stops_dop853", "one_orbit", "kernel_params", "METHODS",
           "DEFAULT_RTOL", "DEFAULT_ATOL", "DOP853_RTOL"]

METHODS = ("taylor", "dop853")
#: Default tolerance of the default (Taylor) kernel: over one orbit from 63 aphelion
#: states with |omega| <= 2000 n the worst errors against heyoka.py at 1e-15 were
#: 2.2e-9 n and 6.8e-9 rad (the requirement is 1e-7 n and 1e-6 rad; tests/test_planar.py).
DEFAULT_RTOL = taylor.DEFAULT_TOL
#: Default tolerances of the DOP853 kernel (worst one-orbit error over 80 states with
#: |omega| <= 2000 n: 8.9e-9 n, 2.8e-8 rad).
DOP853_RTOL = 1e-12
DEFAULT_ATOL = 1e-12


def kernel_params(body, max_phase=None):
    """Parameter vector of the planar kernels: (e, sigma, sqrt(1-e^2), phase cap [rad]).

    The last entry is used by the DOP853 kernel only (``MAX_PHASE_PER_STEP``).
    """
    return np.array([body.e, body.sigma, math.sqrt(1.0 - body.e ** 2),
                     MAX_PHASE_PER_STEP if max_phase is None else max_phase])


def _check_method(method):
    return check_choice("method", method, METHODS)


def tolerances(rtol, atol, method="taylor"):
    """The tolerances of ``method`` (its defaults for None), validated by ``check_tol``."""
    if rtol is None:
        rtol = DEFAULT_RTOL if method == "taylor" else DOP853_RTOL
    if atol is None:
        atol = DEFAULT_ATOL
    return check_tol(rtol, atol)


def _run(theta0, omega0, E_stops, body, rtol, atol, method="taylor"):
    p = kernel_params(body)
    out = np.empty((E_stops.size, 2))
    max_steps = MAX_STEPS_PER_ORBIT * max(1, int(math.ceil((E_stops[-1] + math.pi) / (2 * math.pi))))
    kernel = integrate_stops if method == "taylor" else integrate_stops_dop853
    status, done, steps = kernel(theta0, omega0, -math.pi, E_stops, p, rtol, atol,
                                 max_steps, out)
    if status != STATUS_OK:
        raise RuntimeError(f"planar integration failed after {done} stops: {status_message(status)}")
    return out


def aphelion_section(theta0, omega0, n_orbits, body, rtol=None, atol=None,
                     perihelia=False, method="taylor"):
    """States at successive aphelia (and perihelia) by direct integration.

    Parameters
    ----------
    theta0 : float
        Angle of the long (A) axis from the line of apsides at the first aphelion
        (t = -T/2), rad.
    omega0 : float
        Spin rate at the first aphelion, in units of the mean motion n.
    n_orbits : int
        Number of orbits, >= 0.
    body : Body
        Orbit and shape (e, sigma); the period only sets the time unit.
    rtol, atol : float, optional
        Tolerances (default: ``DEFAULT_RTOL`` for Taylor, ``DOP853_RTOL`` and
        ``DEFAULT_ATOL`` for DOP853; the Taylor kernel uses ``rtol`` only).
    perihelia : bool
        Also return the states at the ``n_orbits`` perihelia.
    method : {"taylor", "dop853"}
        The kernel (see the module notes).

    Returns
    -------
    theta : ndarray, shape (n_orbits + 1,)
        Unwrapped angle at the aphelia t = -T/2 + kT, rad.
    omega : ndarray, shape (n_orbits + 1,)
        Spin at the aphelia, units of n.
    theta_peri, omega_peri : ndarray, shape (n_orbits,)
        Only with ``perihelia=True``: the same at the perihelia t = kT.
    """
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    n_orbits = check_n_orbits(n_orbits)
    body = check_body(body)
    method = _check_method(method)
    rtol, atol = tolerances(rtol, atol, method)
    if n_orbits == 0:
        th, om = np.array([theta0]), np.array([omega0])
        return (th, om, np.empty(0), np.empty(0)) if perihelia else (th, om)
    k = np.arange(n_orbits)
    if perihelia:
        stops = np.empty(2 * n_orbits)
        stops[0::2] = 2.0 * math.pi * k
        stops[1::2] = 2.0 * math.pi * k + math.pi
    else:
        stops = 2.0 * math.pi * k + math.pi
    out = _run(theta0, omega0, stops, body, rtol, atol, method)
    if perihelia:
        theta = np.concatenate(([theta0], out[1::2, 0]))
        omega = np.concatenate(([omega0], out[1::2, 1]))
        return theta, omega, out[0::2, 0].copy(), out[0::2, 1].copy()
    return np.concatenate(([theta0], out[:, 0])), np.concatenate(([omega0], out[:, 1]))


def orbit_dense(theta0, omega0, t, body, rtol=None, atol=None, method="taylor"):
    """theta and omega at chosen times within and after the first orbit, for plots.

    Parameters
    ----------
    theta0, omega0 : float
        State at the aphelion t = -T/2 (rad, units of n).
    t : array_like, shape (m,)
        Increasing times in days, all > -T/2 (perihelion at t = 0).  Sample densely
        near t = 0 to see the perihelion burst.
    body : Body
    rtol, atol : float, optional
    method : {"taylor", "dop853"}

    Returns
    -------
    theta : ndarray, shape (m,)
        rad, unwrapped.
    omega : ndarray, shape (m,)
        Units of n.
    """
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    body = check_body(body)
    method = _check_method(method)
    rtol, atol = tolerances(rtol, atol, method)
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError("t must be a non-empty 1-D array of finite times (days)")
    if t[0] <= -body.T / 2 or np.any(np.diff(t) <= 0):
        raise ValueError(f"t must be increasing and > -T/2 = {-body.T / 2!r} days")
    E = kepler.time_to_E(t, body)
    out = _run(theta0, omega0, E, body, rtol, atol, method)
    return out[:, 0].copy(), out[:, 1].copy()
