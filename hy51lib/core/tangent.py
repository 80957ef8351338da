"""GALI(2) kernels: the planar equation with two tangent vectors, the generic GALI loop.

``make_gali2(step)`` builds the early-exit GALI(2) loop around any jitted one-step
"map + tangent map" function; it runs on the planar aphelion map (``planar_orbit_step``,
DOP853 through the 6-component variational system) and on the Chirikov standard map
(``standard_map_step``).  The validated API is ``hy51lib.gali``.
"""
import math

import numpy as np
from numba import njit

from ._closures import njit_closure
from .dop853 import STATUS_NONFINITE, STATUS_OK, make_dop853
from . import taylor_tangent
from .planar import MAX_STEPS_PER_ORBIT, one_orbit, planar_step_limit
from .taylor import default_order

_TWO_PI = 2.0 * math.pi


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
def planar_orbit_step(k, y, p, ctx):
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
            0, or the step's error code (``core.dop853.status_message``).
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

    return njit_closure(_gali2_loop, f"gali2_{step.__name__}")


gali2_planar = make_gali2(planar_orbit_step)


@njit(cache=True, nogil=True)
def planar_start(theta0, w0, phi, rtol, atol):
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
    ctx[4] = MAX_STEPS_PER_ORBIT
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
    y, ctx = planar_start(theta0, w0, phi, rtol, atol)
    series = np.empty(0)
    lognorm = np.zeros(2)
    return gali2_planar(y, p, ctx, max_orbits, threshold, series, lognorm)


@njit(cache=True, nogil=True)
def gali2_series(theta0, w0, p, max_orbits, threshold, phi, rtol, atol, series, lognorm):
    y, ctx = planar_start(theta0, w0, phi, rtol, atol)
    status, count, g = gali2_planar(y, p, ctx, max_orbits, threshold, series, lognorm)
    return status, count, g, ctx[5]


# The same loop on the Taylor kernel of the state and tangent vectors (``method="taylor"``).
gali2_taylor = make_gali2(taylor_tangent.orbit_step)


@njit(cache=True, nogil=True)
def taylor_start(theta0, w0, phi, tol):
    """Start vector and context of ``gali2_taylor``: the state and an orthonormal pair at
    angle ``phi`` (rad), the Taylor tolerance ``tol`` and its default order."""
    y = np.empty(6)
    y[0] = theta0 - _TWO_PI * math.floor(theta0 / _TWO_PI)
    y[1] = w0
    y[2] = math.cos(phi)
    y[3] = math.sin(phi)
    y[4] = -math.sin(phi)
    y[5] = math.cos(phi)
    ctx = taylor_tangent.make_context(-math.pi, tol, default_order(tol), MAX_STEPS_PER_ORBIT)
    return y, ctx


@njit(cache=True, nogil=True)
def gali2_orbits_taylor(theta0, w0, p, max_orbits, threshold, phi, rtol, atol):
    """``gali2_orbits`` on the Taylor kernel (``core.taylor_tangent``).

    Same signature and returns as ``gali2_orbits``; ``rtol`` is the Taylor tolerance
    (the order is ``taylor.default_order(rtol)``) and ``atol`` is not used (the step
    rule is relative to max(1, |w|)).
    """
    y, ctx = taylor_start(theta0, w0, phi, rtol)
    series = np.empty(0)
    lognorm = np.zeros(2)
    return gali2_taylor(y, p, ctx, max_orbits, threshold, series, lognorm)


@njit(cache=True, nogil=True)
def gali2_series_taylor(theta0, w0, p, max_orbits, threshold, phi, rtol, atol, series,
                        lognorm):
    """``gali2_series`` on the Taylor kernel (steps taken in the last slot)."""
    y, ctx = taylor_start(theta0, w0, phi, rtol)
    status, count, g = gali2_taylor(y, p, ctx, max_orbits, threshold, series, lognorm)
    return status, count, g, ctx[4]


@njit(cache=True, nogil=True)
def tangent_orbits(theta0, w0, p, n_orbits, rtol, atol, out):
    """Jacobian of the aphelion map after each of ``n_orbits`` orbits (no renormalisation).

    ``out`` (shape (n_orbits, 2, 2)) receives d(theta_k, w_k)/d(theta_0, w_0).
    """
    y, ctx = planar_start(theta0, w0, 0.0, rtol, atol)
    for k in range(1, n_orbits + 1):
        status = planar_orbit_step(k, y, p, ctx)
        if status != STATUS_OK:
            return status, k - 1
        out[k - 1, 0, 0] = y[2]
        out[k - 1, 1, 0] = y[3]
        out[k - 1, 0, 1] = y[4]
        out[k - 1, 1, 1] = y[5]
    return STATUS_OK, n_orbits


@njit(cache=True, nogil=True)
def shadow_lyapunov(theta0, w0, p, n_orbits, d0, rtol, atol, logs):
    """Benettin's two-trajectory estimate: log of the separation growth in each orbit.

    The shadow starts ``d0`` away along (1, 1)/sqrt(2) in (theta, w) and is pulled back
    to distance ``d0`` along the current separation after every orbit.  Both runs use
    ``planar.one_orbit``, the default plain kernel (the adaptive Taylor series of
    ``hy51lib.core.taylor``), with tolerance ``rtol``: another integrator than the tangent
    system's DOP853, so the two estimates share no code but the equation.
    """
    th = theta0
    w = w0
    ths = theta0 + d0 / math.sqrt(2.0)
    ws = w0 + d0 / math.sqrt(2.0)
    for k in range(n_orbits):
        th1, w1, st1 = one_orbit(th, w, p, rtol, atol, MAX_STEPS_PER_ORBIT)
        th2, w2, st2 = one_orbit(ths, ws, p, rtol, atol, MAX_STEPS_PER_ORBIT)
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


@njit(cache=True, nogil=True)
def standard_map_step(k, y, p, ctx):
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


gali2_standard = make_gali2(standard_map_step)
