"""3D spin kernels: Euler's equations with the gravity-gradient torque, in the eccentric anomaly.

The state is the attitude quaternion and the body rates (see ``hy51lib.euler3d`` for the
equations and conventions).  Pure numba functions; the validated API is ``hy51lib.euler3d``.
"""
import math

import numpy as np
from numba import njit

from .dop853 import STATUS_OK, make_dop853

_TWO_PI = 2.0 * math.pi


MAX_STEPS_PER_STOP = 5_000_000


@njit(cache=True, nogil=True)
def euler3d_rhs(E, y, p, dy):
    """Right-hand side of the 3D equations in the eccentric anomaly.

    Parameters
    ----------
    E : float
        Eccentric anomaly, rad.
    y : ndarray, shape (8,)
        (q0, q1, q2, q3, w1, w2, w3, psi): body-to-orbit quaternion (scalar first),
        body rates in units of n, accumulated spin phase (rad).
    p : ndarray, shape (6,)
        (e, sqrt(1 - e^2), k1, k2, k3, torque) with k1 = (B-C)/A, k2 = (C-A)/B,
        k3 = (A-B)/C; torque = 1.0 (solar torque) or 0.0 (free rigid body).
    dy : ndarray, shape (8,)
        Output d/dE of the state.

    Notes
    -----
    dq/dE = (rho/2) q (x) (0, w);  dw1/dE = k1 (rho w2 w3 - 3 tq v2 v3 / rho^4) and
    cyclically;  dpsi/dE = rho w3;  with v = R(q/|q|)^T (cos E - e, sqrt(1-e^2) sin E, 0).
    """
    e = p[0]
    cE = math.cos(E)
    sE = math.sin(E)
    rho = 1.0 - e * cE
    q0 = y[0]
    q1 = y[1]
    q2 = y[2]
    q3 = y[3]
    w1 = y[4]
    w2 = y[5]
    w3 = y[6]
    hr = 0.5 * rho
    dy[0] = hr * (-q1 * w1 - q2 * w2 - q3 * w3)
    dy[1] = hr * (q0 * w1 + q2 * w3 - q3 * w2)
    dy[2] = hr * (q0 * w2 + q3 * w1 - q1 * w3)
    dy[3] = hr * (q0 * w3 + q1 * w2 - q2 * w1)
    g1 = rho * w2 * w3
    g2 = rho * w3 * w1
    g3 = rho * w1 * w2
    if p[5] != 0.0:
        x = cE - e
        s = p[1] * sE
        two = 2.0 / (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        # First two rows of R(q/|q|), i.e. v = R^T (x, s, 0).
        r11 = 1.0 - two * (q2 * q2 + q3 * q3)
        r12 = two * (q1 * q2 - q0 * q3)
        r13 = two * (q1 * q3 + q0 * q2)
        r21 = two * (q1 * q2 + q0 * q3)
        r22 = 1.0 - two * (q1 * q1 + q3 * q3)
        r23 = two * (q2 * q3 - q0 * q1)
        v1 = r11 * x + r21 * s
        v2 = r12 * x + r22 * s
        v3 = r13 * x + r23 * s
        r2 = rho * rho
        c = 3.0 * p[5] / (r2 * r2)
        g1 -= c * v2 * v3
        g2 -= c * v3 * v1
        g3 -= c * v1 * v2
    dy[4] = p[2] * g1
    dy[5] = p[3] * g2
    dy[6] = p[4] * g3
    dy[7] = rho * w3


dop853_3d = make_dop853(euler3d_rhs)


@njit(cache=True, nogil=True)
def integrate_stops_3d(y0, E0, E_stops, p, rtol, atol, max_steps, out):
    """Integrate the 3D equations from ``y0`` at ``E0``, renormalising q at every stop.

    Parameters
    ----------
    y0 : ndarray, shape (8,)
        (q0, q1, q2, q3, w1, w2, w3, psi) at ``E0``; q need not be normalised.
    E0 : float
        Initial eccentric anomaly, rad.
    E_stops : ndarray, shape (m,)
        Increasing eccentric anomalies > E0, rad.
    p : ndarray, shape (6,)
        See ``euler3d_rhs``.
    rtol, atol : float
        Local error tolerances (RMS norm over the 8 components).
    max_steps : int
        Step budget between consecutive stops.
    out : ndarray, shape (m, 8)
        The states at the stops: q normalised, psi unwrapped.

    Returns
    -------
    status, n_done, n_steps : int
        ``STATUS_OK`` or an error code (``core.dop853.status_message``), rows of ``out``
        filled, steps taken (accepted and rejected).
    """
    n = 8
    y = y0.copy()
    nq = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3])
    for j in range(4):
        y[j] /= nq
    offset = _TWO_PI * math.floor(y[7] / _TWO_PI)
    y[7] -= offset
    wrap = np.zeros(n)
    stop = np.empty(1)
    buf = np.empty((1, n))
    h = 0.0
    x = E0
    total = 0
    for i in range(E_stops.size):
        stop[0] = E_stops[i]
        status, done, steps, h = dop853_3d(x, y, stop, p, rtol, atol, wrap, h,
                                            max_steps, buf)
        total += steps
        if status != STATUS_OK:
            return status, i, total
        for j in range(n):
            y[j] = buf[0, j]
        nq = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3])
        for j in range(4):
            y[j] /= nq
        k = math.floor(y[7] / _TWO_PI)
        if k != 0.0:
            y[7] -= k * _TWO_PI
            offset += k * _TWO_PI
        for j in range(n):
            out[i, j] = y[j]
        out[i, 7] += offset
        x = E_stops[i]
    return STATUS_OK, E_stops.size, total
