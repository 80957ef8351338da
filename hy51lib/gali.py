"""Chaos detection for the planar spin: GALI(2) and the maximal Lyapunov exponent.

The planar equation (``planar.py``, in the eccentric anomaly E, w = omega/n)

    dtheta/dE = w rho,    dw/dE = -(3/2) sigma sin 2(theta - f) / rho^2,   rho = 1 - e cos E

is integrated together with two copies of its tangent (variational) equations

    d(dtheta)/dE = rho dw,    d(dw)/dE = -3 sigma cos 2(theta - f) / rho^2 dtheta,

a 6-component system, with the same DOP853 stepper (``integrate.make_dop853``).
The two deviation vectors start orthonormal in a random (seeded) orientation and
are renormalised to unit length at every aphelion; GALI(2) there is the area of the
parallelogram of the two *unit* vectors, |det[w1_hat w2_hat]| (Skokos, Bountis &
Antonopoulos 2007).  Renormalising each vector only rescales it, so the unit
vectors, and hence the index, are the same as without renormalisation; the
renormalisation only keeps the numbers bounded.

For this one-degree-of-freedom, periodically forced system (an area-preserving
aphelion map of the (theta, w) plane), GALI(2) falls exponentially,
~ exp(-2 lambda k) (lambda: maximal Lyapunov exponent per orbit), on chaotic
orbits, and as a power law, ~ k^-2, on regular ones (KAM tori, resonance islands).
At an elliptic fixed point itself (the centre of an island: the 964:1 start
theta = pi, omega = 964 n of 2006 HY51 is one, to ~1e-4 n) the tangent map is a
rotation and GALI(2) oscillates without decaying at all.

Two levels, as in ChaosTools.jl:

* ``gali2(theta0, omega0, ...)`` validates its input and returns the GALI(2) series
  at the aphelia and the orbit count at which it fell below the threshold.
* ``gali2_orbits(theta0, w0, p, max_orbits, threshold, phi, rtol, atol)`` is the
  jitted (``nogil``) kernel for loops over many initial conditions: it stops at the
  first aphelion below the threshold and returns only (status, count, value).

The GALI loop itself is generic: ``make_gali2(step)`` builds it around any jitted
one-step "map + tangent map" function, so the very same code runs on the planar
aphelion map and on the Chirikov standard map (``standard_map_gali2``), the
textbook check in ``tests/test_gali.py``.

``lyapunov_max`` estimates the maximal Lyapunov exponent per orbit, either from two
nearby trajectories of the plain planar equation (Benettin's shadow method, run with
the default plain kernel, the Taylor series of ``hy51lib.taylor``: independent of the
tangent equations and of their DOP853 integrator) or from the growth of a tangent vector.
"""
from __future__ import annotations

import math
import numbers

import numpy as np
from numba import njit

from .body import HY51, Body, check_finite, check_n_orbits
from .integrate import (INTEGRATOR_VERSION, STATUS_NONFINITE, STATUS_OK, make_dop853,
                        status_message)
from . import planar
from .planar import _MAX_STEPS_PER_ORBIT, one_orbit, planar_step_limit

#: Default tolerances of the tangent (DOP853) integration: those of the planar DOP853
#: kernel (``planar.DOP853_RTOL``, ``planar.DEFAULT_ATOL``).
DEFAULT_RTOL = planar.DOP853_RTOL
DEFAULT_ATOL = planar.DEFAULT_ATOL

__all__ = ["tangent_rhs", "make_gali2", "gali2_orbits", "gali2", "GaliResult",
           "tangent_map", "lyapunov_max", "standard_map_gali2", "standard_map_lyapunov",
           "kernel_params", "orientation_from_seed", "gali2_count", "count_task",
           "bisect_boundary", "GALI_VERSION", "KERNEL_VERSION", "DEFAULT_RTOL",
           "DEFAULT_ATOL"]

#: Bumped whenever a change here can change results (cache keys use it).
GALI_VERSION = "gali2-2"

#: The integrator the GALI(2) kernels run on: the DOP853 part of
#: ``integrate.INTEGRATOR_VERSION`` ("dop853-2+taylor-f-1" -> "dop853-2"; the planar
#: Taylor kernel is not used by GALI(2)).  Cache keys of GALI results use
#: (GALI_VERSION, KERNEL_VERSION), so a change to the Taylor kernel alone does not
#: invalidate them.
KERNEL_VERSION = next(part for part in INTEGRATOR_VERSION.split("+")
                      if part.startswith("dop853"))

_TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------- kernels

@njit(cache=True, nogil=True)
def tangent_rhs(E, y, p, dy):
    """Planar equation plus two tangent vectors, in the eccentric anomaly.

    Parameters
    ----------
    E : float
        Eccentric anomaly, rad.
    y : ndarray, shape (6,)
        (theta, w, dtheta_1, dw_1, dtheta_2, dw_2); w = omega/n.
    p : ndarray, shape (4,)
        (e, sigma, sqrt(1 - e^2), largest torque phase per step); see ``kernel_params``.
    dy : ndarray, shape (6,)
        Output: the derivatives with respect to E.

    Notes
    -----
    With x = cos E - e, s = sqrt(1-e^2) sin E (rho cos f = x, rho sin f = s):
    rho^2 sin 2(theta - f) = sin 2theta (x^2 - s^2) - cos 2theta (2xs) and
    rho^2 cos 2(theta - f) = cos 2theta (x^2 - s^2) + sin 2theta (2xs).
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
    a = x * x - s * s
    b = 2.0 * x * s
    r2 = rho * rho
    r4 = r2 * r2
    sig = p[1]
    dy[0] = y[1] * rho
    dy[1] = -1.5 * sig * (s2t * a - c2t * b) / r4
    k = -3.0 * sig * (c2t * a + s2t * b) / r4
    dy[2] = rho * y[3]
    dy[3] = k * y[2]
    dy[4] = rho * y[5]
    dy[5] = k * y[4]


# The same per-step cap on the torque phase 2(theta - f) as the plain planar kernel
# (``planar.planar_step_limit`` reads only dtheta/dE and p), so both take the same steps.
_dop853_tangent = make_dop853(tangent_rhs, planar_step_limit)

# Context array of the planar one-orbit step (ctx, float64):
#   0: E at the current aphelion     1: proposed step h (0: estimate)
#   2: rtol / sqrt(3)   3: atol / sqrt(3)   4: step budget per orbit
#   5: steps taken (accumulated)     6: norm at which the tangent vectors are carried
_CTX_SIZE = 7

# Step-size control.  The stepper's error norm is the RMS over all six components of
# err_i / (atol + rtol |y_i|).  The tangent equations are linear, so the tangent
# vectors can be carried at any norm; they are carried at 1e-6 atol, where their
# local errors (~ rtol relative) are negligible against atol, and the tolerances are
# divided by sqrt(3) (6 components instead of 2 in the RMS).  The step-size control
# then sees exactly what it sees for the plain planar equation at (rtol, atol): the
# reference trajectory is integrated with the same steps and accuracy as
# ``planar.integrate_stops``, and the tangent vectors ride along, propagated by the
# same one-step linear maps for both vectors (the tangent map of the discrete
# Runge-Kutta flow).  With atol = 0 they are carried at norm 1 and do enter the control.
_TANGENT_NORM_PER_ATOL = 1e-6


@njit(cache=True, nogil=True)
def _planar_orbit_step(k, y, p, ctx):
    """Advance (theta, w, two tangent vectors) by one orbit, aphelion to aphelion.

    ``y`` (shape (6,)) is updated in place; theta is returned reduced to [0, 2 pi).
    Returns an ``integrate`` status code.
    """
    stops = np.empty(1)
    stops[0] = ctx[0] + _TWO_PI
    wrap = np.zeros(6)
    wrap[0] = _TWO_PI
    out = np.empty((1, 6))
    scale = ctx[6]
    for j in range(2, 6):
        y[j] *= scale
    status, done, steps, h = _dop853_tangent(ctx[0], y, stops, p, ctx[2], ctx[3], wrap,
                                             ctx[1], int(ctx[4]), out)
    ctx[5] += steps
    if status != STATUS_OK:
        for j in range(2, 6):
            y[j] /= scale
        return status
    ctx[0] = stops[0]
    ctx[1] = h
    y[0] = out[0, 0]
    y[1] = out[0, 1]
    for j in range(2, 6):
        y[j] = out[0, j] / scale
    y[0] -= _TWO_PI * math.floor(y[0] / _TWO_PI)
    return STATUS_OK


def make_gali2(step):
    """Build the GALI(2) loop around a one-step "map + tangent map" function.

    Parameters
    ----------
    step : numba-jitted function ``step(k, y, p, ctx) -> int``
        Advances ``y = (x1, x2, u1, u2, v1, v2)`` (a point of a 2-D phase space and
        two tangent vectors) by one iteration (the k-th, k = 1, 2, ...) in place and
        returns a status (0 = ok).  ``p`` are parameters, ``ctx`` a float64 scratch
        array the step may use to carry state between calls.

    Returns
    -------
    numba-jitted function
        ``run(y0, p, ctx, max_iter, threshold, series, lognorm) -> (status, count, value)``.
    """
    def _gali2_loop(y0, p, ctx, max_iter, threshold, series, lognorm):
        """GALI(2) of the two tangent vectors in ``y0[2:6]`` over up to ``max_iter`` steps.

        Parameters
        ----------
        y0 : ndarray, shape (6,)
            Point and two linearly independent tangent vectors (normalised here).
        p, ctx : ndarray
            Passed to ``step``.
        max_iter : int
            Iterations allowed.
        threshold : float
            Stop at the first iteration whose GALI(2) is below it (0: never stop).
        series : ndarray, shape (m,)
            GALI(2) after iteration k is written to ``series[k]`` for k < m
            (``series[0]``: the initial value); m = 0 records nothing.
        lognorm : ndarray, shape (2,)
            Accumulates the sum over iterations of log |u| and log |v| before each
            renormalisation (their growth: the tangent Lyapunov estimate).

        Returns
        -------
        status : int
            0, or the step's error code (``integrate.status_message``).
        count : int
            Iterations done: the first k with GALI(2) < threshold, else ``max_iter``
            (or the last good iteration on error).
        value : float
            GALI(2) after ``count`` iterations.
        """
        y = y0.copy()
        n1 = math.hypot(y[2], y[3])
        n2 = math.hypot(y[4], y[5])
        y[2] /= n1
        y[3] /= n1
        y[4] /= n2
        y[5] /= n2
        g = abs(y[2] * y[5] - y[3] * y[4])
        if series.size > 0:
            series[0] = g
        for k in range(1, max_iter + 1):
            status = step(k, y, p, ctx)
            if status != 0:
                return status, k - 1, g
            n1 = math.hypot(y[2], y[3])
            n2 = math.hypot(y[4], y[5])
            if not (math.isfinite(n1) and math.isfinite(n2)) or n1 == 0.0 or n2 == 0.0:
                return STATUS_NONFINITE, k - 1, g
            lognorm[0] += math.log(n1)
            lognorm[1] += math.log(n2)
            y[2] /= n1
            y[3] /= n1
            y[4] /= n2
            y[5] /= n2
            g = abs(y[2] * y[5] - y[3] * y[4])
            if k < series.size:
                series[k] = g
            if g < threshold:
                return 0, k, g
        return 0, max_iter, g

    _gali2_loop.__qualname__ = _gali2_loop.__name__ = f"gali2_{step.__name__}"
    return njit(cache=True, nogil=True)(_gali2_loop)


_gali2_planar = make_gali2(_planar_orbit_step)


@njit(cache=True, nogil=True)
def _planar_start(theta0, w0, phi, rtol, atol):
    y = np.empty(6)
    y[0] = theta0 - _TWO_PI * math.floor(theta0 / _TWO_PI)
    y[1] = w0
    y[2] = math.cos(phi)
    y[3] = math.sin(phi)
    y[4] = -math.sin(phi)
    y[5] = math.cos(phi)
    ctx = np.zeros(_CTX_SIZE)
    ctx[0] = -math.pi
    ctx[1] = 0.0
    ctx[2] = rtol / math.sqrt(3.0)
    ctx[3] = atol / math.sqrt(3.0)
    ctx[4] = _MAX_STEPS_PER_ORBIT
    ctx[6] = _TANGENT_NORM_PER_ATOL * atol if atol > 0.0 else 1.0
    return y, ctx


@njit(cache=True, nogil=True)
def gali2_orbits(theta0, w0, p, max_orbits, threshold, phi, rtol, atol):
    """Orbits for GALI(2) to fall below ``threshold`` (jitted, nogil; no validation).

    Parameters
    ----------
    theta0 : float
        Angle of the long axis from the apsidal line at the first aphelion, rad.
    w0 : float
        Spin at the first aphelion, units of n.
    p : ndarray, shape (4,)
        (e, sigma, sqrt(1 - e^2), largest torque phase per step); see ``kernel_params``.
    max_orbits : int
        Orbits allowed (>= 1).
    threshold : float
        GALI(2) threshold (the paper: 1e-12).
    phi : float
        Orientation of the initial orthonormal pair: (cos phi, sin phi) and
        (-sin phi, cos phi) in the (dtheta, dw) plane.
    rtol, atol : float
        Integrator tolerances.

    Returns
    -------
    status : int
        0, or an ``integrate`` error code.
    count : int
        First orbit whose GALI(2) at aphelion is below ``threshold``, else
        ``max_orbits``.
    value : float
        GALI(2) at that aphelion.
    """
    y, ctx = _planar_start(theta0, w0, phi, rtol, atol)
    series = np.empty(0)
    lognorm = np.zeros(2)
    return _gali2_planar(y, p, ctx, max_orbits, threshold, series, lognorm)


@njit(cache=True, nogil=True)
def _gali2_series(theta0, w0, p, max_orbits, threshold, phi, rtol, atol, series, lognorm):
    y, ctx = _planar_start(theta0, w0, phi, rtol, atol)
    status, count, g = _gali2_planar(y, p, ctx, max_orbits, threshold, series, lognorm)
    return status, count, g, ctx[5]


@njit(cache=True, nogil=True)
def _tangent_orbits(theta0, w0, p, n_orbits, rtol, atol, out):
    """Jacobian of the aphelion map after each of ``n_orbits`` orbits (no renormalisation).

    ``out`` (shape (n_orbits, 2, 2)) receives d(theta_k, w_k)/d(theta_0, w_0).
    """
    y, ctx = _planar_start(theta0, w0, 0.0, rtol, atol)
    for k in range(1, n_orbits + 1):
        status = _planar_orbit_step(k, y, p, ctx)
        if status != STATUS_OK:
            return status, k - 1
        out[k - 1, 0, 0] = y[2]
        out[k - 1, 1, 0] = y[3]
        out[k - 1, 0, 1] = y[4]
        out[k - 1, 1, 1] = y[5]
    return STATUS_OK, n_orbits


@njit(cache=True, nogil=True)
def _shadow_lyapunov(theta0, w0, p, n_orbits, d0, rtol, atol, logs):
    """Benettin's two-trajectory estimate: log of the separation growth in each orbit.

    The shadow starts ``d0`` away along (1, 1)/sqrt(2) in (theta, w) and is pulled back
    to distance ``d0`` along the current separation after every orbit.  Both runs use
    ``planar.one_orbit``, the default plain kernel (the adaptive Taylor series of
    ``hy51lib.taylor``), with tolerance ``rtol``: another integrator than the tangent
    system's DOP853, so the two estimates share no code but the equation.
    """
    th = theta0
    w = w0
    ths = theta0 + d0 / math.sqrt(2.0)
    ws = w0 + d0 / math.sqrt(2.0)
    for k in range(n_orbits):
        th1, w1, st1 = one_orbit(th, w, p, rtol, atol, _MAX_STEPS_PER_ORBIT)
        th2, w2, st2 = one_orbit(ths, ws, p, rtol, atol, _MAX_STEPS_PER_ORBIT)
        if st1 != STATUS_OK:
            return st1, k
        if st2 != STATUS_OK:
            return st2, k
        dth = th2 - th1
        dw = w2 - w1
        d = math.hypot(dth, dw)
        logs[k] = math.log(d / d0)
        shift = _TWO_PI * math.floor(th1 / _TWO_PI)
        th = th1 - shift
        w = w1
        ths = th + dth * (d0 / d)
        ws = w + dw * (d0 / d)
    return STATUS_OK, n_orbits


# ---------------------------------------------------------------- the standard map

@njit(cache=True, nogil=True)
def _standard_map_step(k, y, p, ctx):
    """Chirikov standard map p' = p + K sin x, x' = x + p' (mod 2 pi) and its tangent map."""
    K = p[0]
    x = y[0]
    c = K * math.cos(x)
    pn = y[1] + K * math.sin(x)
    xn = x + pn
    y[0] = xn - _TWO_PI * math.floor(xn / _TWO_PI)
    y[1] = pn - _TWO_PI * math.floor((pn + math.pi) / _TWO_PI)
    for j in (2, 4):
        dx = y[j]
        dp = y[j + 1] + c * dx
        y[j] = dx + dp
        y[j + 1] = dp
    return 0


_gali2_standard = make_gali2(_standard_map_step)


def _check_threshold(threshold):
    threshold = check_finite("threshold", threshold)
    if not 0.0 <= threshold < 1.0:
        raise ValueError(f"threshold must be in [0, 1), got {threshold!r}")
    return threshold


def _check_seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or int(seed) < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    return int(seed)


def standard_map_gali2(x0, p0, K, n_iter, threshold=1e-12, seed=0):
    """GALI(2) of the Chirikov standard map through the same generic GALI loop.

    Parameters
    ----------
    x0, p0 : float
        Initial point (rad, any real; reduced mod 2 pi).
    K : float
        Kick strength, >= 0.
    n_iter : int
        Iterations allowed, >= 1.
    threshold : float
        Stop below this value, in [0, 1) (0: never).
    seed : int
        Seed of the random orientation of the initial orthonormal pair.

    Returns
    -------
    GaliResult
        ``series`` has the values after 0..count iterations; ``lyapunov_tangent`` is the
        growth rate of the first tangent vector per iteration.
    """
    x0 = check_finite("x0", x0)
    p0 = check_finite("p0", p0)
    K = check_finite("K", K)
    if K < 0.0:
        raise ValueError(f"K must be >= 0, got {K!r}")
    n_iter = check_n_orbits(n_iter, "n_iter", minimum=1)
    threshold = _check_threshold(threshold)
    phi = orientation_from_seed(_check_seed(seed))
    y = np.array([x0, p0, math.cos(phi), math.sin(phi), -math.sin(phi), math.cos(phi)])
    series = np.full(n_iter + 1, np.nan)
    lognorm = np.zeros(2)
    status, count, g = _gali2_standard(y, np.array([K]), np.zeros(1), n_iter, threshold,
                                       series, lognorm)
    return GaliResult(series=series[:count + 1].copy(), count=int(count),
                      reached=bool(g < threshold), value=float(g),
                      lyapunov_tangent=float(lognorm[0] / max(count, 1)), n_steps=count,
                      phi=phi)


def standard_map_lyapunov(x0, p0, K, n_iter):
    """Maximal Lyapunov exponent per iteration of the standard map (tangent growth)."""
    r = standard_map_gali2(x0, p0, K, n_iter, threshold=0.0)
    return r.lyapunov_tangent


# ----------------------------------------------------------------------------- API

class GaliResult:
    """The outcome of one GALI(2) run.

    Attributes
    ----------
    series : ndarray, shape (count + 1,)
        GALI(2) at the aphelia 0, 1, ..., count (``series[0]`` = 1: orthonormal start).
    count : int
        Orbits to the first aphelion with GALI(2) below the threshold, else ``max_orbits``.
    reached : bool
        Whether the threshold was reached.
    value : float
        ``series[-1]``.
    lyapunov_tangent : float
        Mean log growth per orbit of the first tangent vector (a finite-time estimate of
        the maximal Lyapunov exponent).
    n_steps : int
        Integrator steps taken (accepted and rejected).
    phi : float
        Orientation of the initial orthonormal pair (rad).
    """

    __slots__ = ("series", "count", "reached", "value", "lyapunov_tangent", "n_steps", "phi")

    def __init__(self, series, count, reached, value, lyapunov_tangent, n_steps, phi):
        self.series = series
        self.count = count
        self.reached = reached
        self.value = value
        self.lyapunov_tangent = lyapunov_tangent
        self.n_steps = n_steps
        self.phi = phi

    def __repr__(self):
        return (f"GaliResult(count={self.count}, reached={self.reached}, value={self.value:.3g}, "
                f"lyapunov_tangent={self.lyapunov_tangent:.4g})")


def kernel_params(body):
    """Kernel parameter vector of ``body``: that of the plain planar kernels.

    (e, sigma, sqrt(1 - e^2), largest torque phase per step), shape (4,); see
    ``planar.kernel_params``.
    """
    return planar.kernel_params(_check_body(body))


def orientation_from_seed(seed):
    """The random orientation angle (rad, in [0, 2 pi)) of the initial pair for ``seed``."""
    rng = np.random.default_rng(np.random.SeedSequence(_check_seed(seed)))
    return float(rng.uniform(0.0, _TWO_PI))


def _check_body(body):
    if not isinstance(body, Body):
        raise ValueError(f"body must be a hy51lib.Body, got {type(body).__name__}")
    return body


def _check_tol(rtol, atol):
    rtol = check_finite("rtol", rtol)
    atol = check_finite("atol", atol)
    if not 1e-16 <= rtol <= 1e-3:
        raise ValueError(f"rtol must be in [1e-16, 1e-3], got {rtol!r}")
    if not 0.0 <= atol <= 1e-3:
        raise ValueError(f"atol must be in [0, 1e-3], got {atol!r}")
    if rtol == 0.0 and atol == 0.0:  # pragma: no cover - excluded by the rtol range
        raise ValueError("rtol and atol cannot both be 0")
    return rtol, atol


def _check_start(theta0, omega0):
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    if abs(omega0) > 1e5:
        raise ValueError(f"omega0 must be in [-1e5, 1e5] (units of n), got {omega0!r}")
    return theta0, omega0


def gali2(theta0, omega0, body=HY51, max_orbits=100, threshold=1e-12, seed=0,
          rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """GALI(2) at successive aphelia of the planar spin, until it falls below a threshold.

    Parameters
    ----------
    theta0 : float
        Angle of the long (A) axis from the apsidal line at the first aphelion, rad.
    omega0 : float
        Spin at the first aphelion, units of the mean motion n, in [-1e5, 1e5].
    body : Body
        Orbit and shape (e, sigma).
    max_orbits : int
        Orbits allowed, >= 1.
    threshold : float
        Stop at the first aphelion where GALI(2) is below it, in [0, 1) (0: never stop).
    seed : int
        Seed (>= 0) of the random orientation of the initial orthonormal pair.
    rtol, atol : float
        Integrator tolerances (on the state and on the tangent vectors).

    Returns
    -------
    GaliResult
        ``series`` (GALI(2) at aphelia 0..count), ``count`` (orbits to the threshold,
        else ``max_orbits``), ``reached``, ``value``, ``lyapunov_tangent``, ``n_steps``.

    Raises
    ------
    ValueError
        On bad input (before any compiled code runs).
    RuntimeError
        If the integrator fails.
    """
    theta0, omega0 = _check_start(theta0, omega0)
    body = _check_body(body)
    max_orbits = check_n_orbits(max_orbits, "max_orbits", minimum=1)
    threshold = _check_threshold(threshold)
    phi = orientation_from_seed(seed)
    rtol, atol = _check_tol(rtol, atol)
    p = kernel_params(body)
    series = np.full(max_orbits + 1, np.nan)
    lognorm = np.zeros(2)
    status, count, g, steps = _gali2_series(theta0, omega0, p, max_orbits, threshold, phi,
                                            rtol, atol, series, lognorm)
    if status != STATUS_OK:
        raise RuntimeError(f"GALI(2) integration failed after {count} orbits: "
                           f"{status_message(status)}")
    return GaliResult(series=series[:count + 1].copy(), count=int(count),
                      reached=bool(g < threshold), value=float(g),
                      lyapunov_tangent=float(lognorm[0] / max(count, 1)), n_steps=int(steps),
                      phi=phi)


def tangent_map(theta0, omega0, n_orbits, body=HY51, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """Jacobians of the aphelion map, d(theta_k, w_k)/d(theta_0, w_0), k = 1..n_orbits.

    Parameters
    ----------
    theta0, omega0 : float
        State at the first aphelion (rad, units of n).
    n_orbits : int
        Orbits, >= 1.
    body : Body
    rtol, atol : float

    Returns
    -------
    ndarray, shape (n_orbits, 2, 2)
        Row index: (theta, w) at aphelion k; column index: (theta_0, w_0).
        The map is area-preserving, so each determinant is 1 (up to the tolerance).
    """
    theta0, omega0 = _check_start(theta0, omega0)
    n_orbits = check_n_orbits(n_orbits, minimum=1)
    body = _check_body(body)
    rtol, atol = _check_tol(rtol, atol)
    out = np.empty((n_orbits, 2, 2))
    status, done = _tangent_orbits(theta0, omega0, kernel_params(body), n_orbits, rtol, atol,
                                   out)
    if status != STATUS_OK:
        raise RuntimeError(f"tangent integration failed after {done} orbits: "
                           f"{status_message(status)}")
    return out


def lyapunov_max(theta0, omega0, n_orbits, body=HY51, method="shadow", d0=1e-7,
                 rtol=None, atol=None, return_series=False):
    """Maximal Lyapunov exponent of the planar spin, per orbit (natural log).

    Parameters
    ----------
    theta0, omega0 : float
        State at the first aphelion (rad, units of n).
    n_orbits : int
        Orbits to average over, >= 1.
    body : Body
    method : {"shadow", "tangent"}
        ``"shadow"``: two trajectories of the plain equation ``d0`` apart in (theta, w),
        pulled back to ``d0`` every orbit (Benettin et al. 1976), integrated with the
        default plain kernel (``planar.one_orbit``, Taylor series): independent of the
        tangent equations and of their integrator.  ``"tangent"``: growth of one
        tangent vector (DOP853, renormalised every orbit).
    d0 : float
        Initial separation of the shadow trajectory, in (0, 1e-2].
    rtol, atol : float, optional
        Tolerances; default ``planar.DEFAULT_RTOL`` (Taylor, ``atol`` unused) for
        ``"shadow"``, ``DEFAULT_RTOL``, ``DEFAULT_ATOL`` (DOP853) for ``"tangent"``.
    return_series : bool
        Also return the per-orbit log growth factors (shape (n_orbits,)); with
        ``"tangent"`` only the mean is available and the series is None.

    Returns
    -------
    float, or (float, ndarray or None)
        The exponent per orbit (the mean of log(d_k / d0)).
    """
    theta0, omega0 = _check_start(theta0, omega0)
    n_orbits = check_n_orbits(n_orbits, minimum=1)
    body = _check_body(body)
    if method not in ("shadow", "tangent"):
        raise ValueError(f"method must be 'shadow' or 'tangent', got {method!r}")
    d0 = check_finite("d0", d0)
    if not 0.0 < d0 <= 1e-2:
        raise ValueError(f"d0 must be in (0, 1e-2], got {d0!r}")
    if method == "shadow":
        rtol = planar.DEFAULT_RTOL if rtol is None else rtol
    else:
        rtol = DEFAULT_RTOL if rtol is None else rtol
    atol = DEFAULT_ATOL if atol is None else atol
    rtol, atol = _check_tol(rtol, atol)
    p = kernel_params(body)
    if method == "tangent":
        series = np.empty(0)
        lognorm = np.zeros(2)
        status, count, g, steps = _gali2_series(theta0, omega0, p, n_orbits, 0.0, 0.0, rtol,
                                                atol, series, lognorm)
        if status != STATUS_OK:
            raise RuntimeError(f"tangent integration failed after {count} orbits: "
                               f"{status_message(status)}")
        lam = float(lognorm[0] / n_orbits)
        return (lam, None) if return_series else lam
    logs = np.empty(n_orbits)
    status, done = _shadow_lyapunov(theta0, omega0, p, n_orbits, d0, rtol, atol, logs)
    if status != STATUS_OK:
        raise RuntimeError(f"shadow integration failed after {done} orbits: "
                           f"{status_message(status)}")
    lam = float(logs.mean())
    return (lam, logs) if return_series else lam


# ------------------------------------------------------------ many initial conditions

def gali2_count(theta0, omega0, body=HY51, max_orbits=100, threshold=1e-12, seed=0,
                phi=None, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """Orbits for GALI(2) to fall below ``threshold`` (validated; no series kept).

    Parameters are those of ``gali2``; ``phi`` (rad), when given, sets the orientation
    of the initial orthonormal pair directly instead of ``seed``.

    Returns
    -------
    count : int
        First aphelion with GALI(2) below the threshold, else ``max_orbits``.
    value : float
        GALI(2) there.
    """
    theta0, omega0 = _check_start(theta0, omega0)
    body = _check_body(body)
    max_orbits = check_n_orbits(max_orbits, "max_orbits", minimum=1)
    threshold = _check_threshold(threshold)
    phi = orientation_from_seed(seed) if phi is None else check_finite("phi", phi)
    rtol, atol = _check_tol(rtol, atol)
    status, count, g = gali2_orbits(theta0, omega0, kernel_params(body), max_orbits,
                                    threshold, phi, rtol, atol)
    if status != STATUS_OK:
        raise RuntimeError(f"GALI(2) integration failed after {count} orbits at e={body.e}, "
                           f"sigma={body.sigma}: {status_message(status)}")
    return int(count), float(g)


def _task_body(task):
    return Body(e=task["e"], period=task.get("period", HY51.period), sigma=task["sigma"])


def count_task(task):
    """``gali2_count`` for one grid point, for ``ensemble.run_tasks`` (any executor).

    ``task`` is a dict with ``sigma``, ``e`` and optionally ``period`` (days),
    ``theta0``, ``omega0``, ``max_orbits``, ``threshold``, ``phi``, ``rtol``, ``atol``.
    Returns ``(count, value)``.
    """
    return gali2_count(task.get("theta0", math.pi), task.get("omega0", 964.0), _task_body(task),
                       max_orbits=task.get("max_orbits", 100),
                       threshold=task.get("threshold", 1e-12), phi=task.get("phi", 0.0),
                       rtol=task.get("rtol", DEFAULT_RTOL), atol=task.get("atol", DEFAULT_ATOL))


def bisect_boundary(task):
    """Bisect in sigma or in e (the other fixed) for where the orbit count drops below a level.

    ``task`` is a ``count_task`` dict without the bisected parameter, plus ``param``
    (``"sigma"``, the default, or ``"e"``), ``lo`` (count >= level there), ``hi``
    (count < level there; ``lo`` < ``hi``), and optionally ``level`` (default
    ``max_orbits``: any GALI(2) decay to the threshold), ``tol`` (bracket width to
    reach, default 1e-4) or ``n_steps`` (a fixed number of halvings).  The count need
    not be monotonic: the result is *a* crossing inside the bracket, the first one when
    the bracket holds only one.

    Returns
    -------
    dict
        ``lo``, ``hi`` (final bracket), ``count_lo``, ``count_hi`` (their counts when
        evaluated here, else those passed in or None), ``n_eval``.
    """
    param = task.get("param", "sigma")
    if param not in ("sigma", "e"):
        raise ValueError(f"param must be 'sigma' or 'e', got {param!r}")
    lo = check_finite("lo", task["lo"])
    hi = check_finite("hi", task["hi"])
    if not 0.0 < lo < hi < 1.0:
        raise ValueError(f"lo, hi must satisfy 0 < lo < hi < 1 for {param}, got {lo!r}, {hi!r}")
    level = int(task.get("level", task.get("max_orbits", 100)))
    tol = check_finite("tol", task.get("tol", 1e-4))
    if not tol > 0.0:
        raise ValueError(f"tol must be > 0, got {tol!r}")
    n_steps = task.get("n_steps")
    if n_steps is None:
        n_steps = max(0, int(math.ceil(math.log2((hi - lo) / tol))))
    c_lo = task.get("count_lo")
    c_hi = task.get("count_hi")
    n_eval = 0
    for _ in range(int(n_steps)):
        mid = 0.5 * (lo + hi)
        c, _g = count_task({**task, param: mid})
        n_eval += 1
        if c >= level:
            lo, c_lo = mid, c
        else:
            hi, c_hi = mid, c
    return {"lo": lo, "hi": hi, "count_lo": c_lo, "count_hi": c_hi, "n_eval": n_eval}
