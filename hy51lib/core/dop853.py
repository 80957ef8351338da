"""The shared adaptive core: an explicit Runge-Kutta 8(5,3) pair (Dormand-Prince DOP853).

``make_dop853(rhs)`` returns a numba kernel that integrates ``dy/dx = rhs(x, y, p)``
forward and lands exactly on a list of stop points (apse anomalies), recording the
state there.  Every model (planar, tangent/GALI, 3D Euler) instantiates this one
stepper with its own jitted right-hand side, once, at module level: the right-hand
side is bound at compile time (a closure constant, so it inlines and the kernel
caches on disk), rather than passed as a first-class function value.

The coefficients are those of Hairer, Norsett & Wanner (Solving ODEs I, II.10),
taken from scipy's implementation so that both use the very same tableau; the
step-size control and the combined 5th/3rd-order error estimate follow the same
reference.  The error norm is the RMS over components of
``err_i / (atol + rtol max(|y_i|, |y_new_i|))``.

Angles that the right-hand side sees only through periodic functions may be
*wrapped* (``wrap[i] > 0``): after every accepted step the state keeps the reduced
angle and the whole periods are accumulated apart, added back only in the recorded
output.  A fast-spinning angle then never grows to thousands of radians inside an
orbit, so its trigonometric arguments keep full precision and the relative
tolerance acts on a bounded number (measured: at |omega| = 2000 n this cut the
one-orbit error from 6e-5 rad to 4e-8 rad at the same step count).
"""
import math

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _coef

from ._closures import njit_closure

__all__ = ["make_dop853", "STATUS_OK", "STATUS_MAX_STEPS", "STATUS_STEP_UNDERFLOW",
           "STATUS_NONFINITE", "status_message", "INTEGRATOR_VERSION"]

#: Version of the package's integrator kernels (this DOP853 core and the planar Taylor
#: kernel, ``core.taylor.TAYLOR_VERSION``), bumped whenever a change can alter results;
#: every cache key includes it.  tests/test_planar.py checks that it names the Taylor one.
INTEGRATOR_VERSION = "dop853-2+taylor-f-1"

_NS = _coef.N_STAGES  # 12 stages, plus the FSAL evaluation at the new point
_A = np.ascontiguousarray(_coef.A[:_NS, :_NS], dtype=np.float64)
_B = np.ascontiguousarray(_coef.B, dtype=np.float64)
_C = np.ascontiguousarray(_coef.C[:_NS], dtype=np.float64)
_E3 = np.ascontiguousarray(_coef.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_coef.E5, dtype=np.float64)

STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_UNDERFLOW = 2
STATUS_NONFINITE = 3

_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 4.0
_ERR_EXP = -1.0 / 8.0


def status_message(status):
    """Human-readable meaning of a kernel status code."""
    return {STATUS_OK: "ok", STATUS_MAX_STEPS: "maximum number of steps exceeded",
            STATUS_STEP_UNDERFLOW: "step size underflow (tolerance too tight?)",
            STATUS_NONFINITE: "non-finite state encountered"}.get(int(status), "unknown")


@njit(cache=True, nogil=True)
def _no_limit(x, y, dydx, p):
    return math.inf


def make_dop853(rhs, step_limit=None):
    """Build the DOP853 kernel for one right-hand side.

    Parameters
    ----------
    rhs : numba-jitted function ``rhs(x, y, p, dydx) -> None``
        Writes the derivative at ``x`` (float) and ``y`` (shape (n,)) into ``dydx``
        (shape (n,)); ``p`` is a parameter array passed through unchanged.
    step_limit : numba-jitted function ``step_limit(x, y, dydx, p) -> float``, optional
        Largest step allowed from state ``y`` with derivative ``dydx`` (inf: none).
        For oscillatory right-hand sides, capping the phase advanced per step keeps
        the embedded error estimate in its asymptotic regime, where it is reliable.

    Returns
    -------
    numba-jitted function
        ``kernel(x0, y0, x_stops, p, rtol, atol, wrap, h0, max_steps, out)``
        -> ``(status, n_stops_done, n_steps, h)``; see its docstring.
    """
    has_limit = step_limit is not None
    limit_fn = step_limit if has_limit else _no_limit

    def _initial_step(x0, y0, f0, p, rtol, atol, work):
        # Hairer's starting step (Solving ODEs I, II.4), order 8.
        n = y0.size
        d0 = 0.0
        d1 = 0.0
        for j in range(n):
            sc = atol + rtol * abs(y0[j])
            d0 += (y0[j] / sc) ** 2
            d1 += (f0[j] / sc) ** 2
        d0 = math.sqrt(d0 / n)
        d1 = math.sqrt(d1 / n)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        for j in range(n):
            work[0, j] = y0[j] + h0 * f0[j]
        rhs(x0 + h0, work[0], p, work[1])
        d2 = 0.0
        for j in range(n):
            sc = atol + rtol * abs(y0[j])
            d2 += ((work[1, j] - f0[j]) / sc) ** 2
        d2 = math.sqrt(d2 / n) / h0
        if max(d1, d2) <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
        return min(100.0 * h0, h1)

    _initial_step = njit_closure(_initial_step, f"dop853_init_{rhs.__name__}")

    def _dop853(x0, y0, x_stops, p, rtol, atol, wrap, h0, max_steps, out):
        """Integrate ``dy/dx = rhs(x, y, p)`` from ``x0`` and record the state at each stop.

        Parameters
        ----------
        x0 : float
            Initial value of the independent variable.
        y0 : ndarray, shape (n,)
            Initial state.
        x_stops : ndarray, shape (m,)
            Increasing stop points, all > ``x0``; the stepper lands on each exactly.
        p : ndarray
            Parameters passed to ``rhs`` unchanged.
        rtol, atol : float
            Relative and absolute tolerances of the local error (RMS norm).
        wrap : ndarray, shape (n,)
            Period of each component seen only through periodic functions (0: none).
            Wrapped at each stop; ``out`` holds the unwrapped values.
        h0 : float
            First step (<= 0: Hairer's estimate).
        max_steps : int
            Accepted plus rejected steps allowed in this call.
        out : ndarray, shape (m, n)
            Filled with the states at the stops.

        Returns
        -------
        status : int
            ``STATUS_OK`` or an error code (see ``status_message``).
        n_stops_done : int
            Number of rows of ``out`` filled.
        n_steps : int
            Steps taken (accepted and rejected).
        h : float
            The step proposed for continuing (reuse it as ``h0`` of the next call).
        """
        n = y0.size
        K = np.empty((_NS + 1, n))
        y = y0.copy()
        ynew = np.empty(n)
        ytmp = np.empty(n)
        offset = np.zeros(n)
        # The output adds back whole periods; reduce the start too.
        for j in range(n):
            if wrap[j] > 0.0:
                k = math.floor(y[j] / wrap[j])
                y[j] -= k * wrap[j]
                offset[j] += k * wrap[j]
        x = x0
        rhs(x, y, p, K[0])
        h = h0
        if h <= 0.0:
            h = _initial_step(x0, y, K[0], p, rtol, atol, K[1:3])
        steps = 0
        rejected = False
        for i in range(x_stops.size):
            xend = x_stops[i]
            while x < xend:
                if steps >= max_steps:
                    return STATUS_MAX_STEPS, i, steps, h
                if has_limit:
                    h = min(h, limit_fn(x, y, K[0], p))
                span = xend - x
                clipped = h >= span
                hh = span if clipped else h
                if hh < 1e-14 * max(1.0, abs(x)):
                    return STATUS_STEP_UNDERFLOW, i, steps, h
                for s in range(1, _NS):
                    for j in range(n):
                        acc = 0.0
                        for m in range(s):
                            acc += _A[s, m] * K[m, j]
                        ytmp[j] = y[j] + hh * acc
                    rhs(x + _C[s] * hh, ytmp, p, K[s])
                for j in range(n):
                    acc = 0.0
                    for m in range(_NS):
                        acc += _B[m] * K[m, j]
                    ynew[j] = y[j] + hh * acc
                rhs(x + hh, ynew, p, K[_NS])
                err5 = 0.0
                err3 = 0.0
                for j in range(n):
                    sc = atol + rtol * max(abs(y[j]), abs(ynew[j]))
                    a5 = 0.0
                    a3 = 0.0
                    for m in range(_NS + 1):
                        a5 += _E5[m] * K[m, j]
                        a3 += _E3[m] * K[m, j]
                    err5 += (a5 / sc) ** 2
                    err3 += (a3 / sc) ** 2
                steps += 1
                if err5 == 0.0 and err3 == 0.0:
                    errn = 0.0
                else:
                    errn = hh * err5 / math.sqrt((err5 + 0.01 * err3) * n)
                if not math.isfinite(errn):
                    # A non-finite trial state: shrink hard and retry.
                    h = hh * _MIN_FACTOR
                    rejected = True
                    continue
                if errn < 1.0:
                    if errn == 0.0:
                        factor = _MAX_FACTOR
                    else:
                        factor = min(_MAX_FACTOR, _SAFETY * errn ** _ERR_EXP)
                    if rejected:
                        factor = min(1.0, factor)
                    rejected = False
                    x = xend if clipped else x + hh
                    for j in range(n):
                        y[j] = ynew[j]
                        K[0, j] = K[_NS, j]
                        # Periodic components: keep them reduced (see module notes).
                        if wrap[j] > 0.0 and abs(y[j]) > wrap[j]:
                            kw = math.floor(y[j] / wrap[j])
                            y[j] -= kw * wrap[j]
                            offset[j] += kw * wrap[j]
                    # A step shortened to land on a stop says nothing against the longer one.
                    h = max(h, hh * factor) if clipped else hh * factor
                else:
                    h = hh * max(_MIN_FACTOR, _SAFETY * errn ** _ERR_EXP)
                    rejected = True
            for j in range(n):
                if not math.isfinite(y[j]):
                    return STATUS_NONFINITE, i, steps, h
                out[i, j] = y[j] + offset[j]
                if wrap[j] > 0.0:
                    k = math.floor(y[j] / wrap[j])
                    if k != 0.0:
                        y[j] -= k * wrap[j]
                        offset[j] += k * wrap[j]
        return STATUS_OK, x_stops.size, steps, h

    tag = rhs.__name__ + ("" if step_limit is None else "_" + step_limit.__name__)
    return njit_closure(_dop853, f"dop853_{tag}")

