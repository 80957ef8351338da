"""Full 3D rotation: Euler's equations with the solar gravity-gradient torque.

Equations (docs/physics.md, 3D model).  A rigid body with principal moments
A < B < C (body axes 1, 2, 3) and body-frame angular velocity Omega obeys

    I dOmega/dt + Omega x (I Omega) = 3 n^2 (a/r)^3 (r_hat x I r_hat),

``r_hat`` the unit vector from the body to the Sun in body axes.  Component-wise,
with the clock M = n t and w = Omega / n (units of n),

    dw1/dM = k1 (w2 w3 - 3 (a/r)^3 r2 r3),   k1 = (B - C)/A,
    dw2/dM = k2 (w3 w1 - 3 (a/r)^3 r3 r1),   k2 = (C - A)/B,
    dw3/dM = k3 (w1 w2 - 3 (a/r)^3 r1 r2),   k3 = (A - B)/C.

With the C axis normal to the orbit (r3 = 0, w1 = w2 = 0) the third line is the
planar equation dw/dM = -(3/2) sigma (a/r)^3 sin 2(theta - f), sigma = (B - A)/C.

Frames and orientation
----------------------
The inertial (orbit) frame has X toward perihelion (along the line of apsides),
Y in the orbit plane along the motion, Z along the orbit normal.  The orientation is
a unit quaternion ``q = (q0, q1, q2, q3)`` (scalar first) that rotates body vectors
into the orbit frame, ``v_orbit = R(q) v_body``, with the kinematics

    dq/dM = (1/2) q (x) (0, w)          (quaternion product, w in body axes).

The right-hand side uses R(q/|q|), so it is exact for any non-zero q; the stored
quaternion is *renormalised to |q| = 1 at every stop* (every apse), which removes the
slow drift of |q| that any non-symplectic integrator leaves (the change it makes is of
the order of the local error, ~rtol, and never accumulates).

Reported angles (the x-y'-z'' Cardan sequence)
----------------------------------------------
``R(q) = R_x(y1) R_y(y2) R_z(y3)``: from the orbit frame, turn by y1 about X, then by
y2 about the new y axis, then by y3 about the body C axis.  Hence

* y3 is the spin angle about C: with y1 = y2 = 0 it is the planar theta, the angle
  of the long (A) axis from the line of apsides.  Returned unwrapped (continuous).
* y2 is the middle angle, the **pitch** of this Tait-Bryan sequence (the angle
  plotted in the right panel of the paper's Fig. 8): it tilts the C axis toward the
  line of apsides, the X component of the C axis being sin y2.
* y1 (the roll) tilts the C axis away from the orbit plane's Y axis:
  C axis = (sin y2, -sin y1 cos y2, cos y1 cos y2) in the orbit frame, so the
  obliquity (angle of C from the orbit normal) is arccos(cos y1 cos y2).
* Canonical ranges y1 in (-pi, pi], y2 in [-pi/2, pi/2]; the sequence is singular
  (gimbal lock) at y2 = +-pi/2, far from anything near the planar state.
* Body rates and angle rates (units of n):
  w1 = y1' cos y2 cos y3 + y2' sin y3,  w2 = -y1' cos y2 sin y3 + y2' cos y3,
  w3 = y1' sin y2 + y3'  (see ``angle_rates``).

Integration
-----------
As in ``planar``, the independent variable is the eccentric anomaly E
(dM = rho dE, rho = r/a = 1 - e cos E); the Sun direction needs no Kepler solve:
rho (cos f, sin f, 0) = (cos E - e, sqrt(1 - e^2) sin E, 0) =: u, and in body axes
v = R(q)^T u (|v| = rho), so (a/r)^3 r_i r_j = v_i v_j / rho^5.  The state is
(q0, q1, q2, q3, w1, w2, w3, psi), psi = int w3 dM the accumulated spin phase, used
only to count whole turns of y3 between apses (it does not feed back).  Orbit k runs
from the aphelion E = (2k-1) pi through the perihelion E = 2k pi to the aphelion
E = (2k+1) pi.
"""
import math

import numpy as np

from ._validate import check_finite, check_flag, check_n_orbits, check_tol, check_vec3
from .body import check_body
from .core.dop853 import STATUS_OK, status_message
from .core.euler3d import MAX_STEPS_PER_STOP, euler3d_rhs, integrate_stops_3d

__all__ = ["aphelion_section_3d", "quaternion_section", "euler3d_rhs", "integrate_stops_3d",
           "angles_to_quaternion", "quaternion_to_angles", "rotation_matrix", "obliquity",
           "angle_rates", "kinetic_energy", "angular_momentum", "kernel_params",
           "DEFAULT_RTOL", "DEFAULT_ATOL"]

#: Default tolerances.  Measured against an independent heyoka Taylor integration in time
#: (tests/test_euler3d.py, benchmarks/bench_euler3d.py): body rates within ~1e-9 n over 5
#: orbits from the Fig. 8 start at 964 n, ~2e-8 n over 20 planar orbits at 1203 n; tighten
#: to 1e-13 for better (about 1.4x the cost).
DEFAULT_RTOL = 1e-12
DEFAULT_ATOL = 1e-12
_TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------- kernels


# ----------------------------------------------------------------------------- geometry

def quaternion_product(a, b):
    """Quaternion product a (x) b, scalar first, broadcasting over leading axes."""
    a0, a1, a2, a3 = np.moveaxis(a, -1, 0)
    b0, b1, b2, b3 = np.moveaxis(b, -1, 0)
    return np.stack([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
                     a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                     a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
                     a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0], axis=-1)


def angles_to_quaternion(angles):
    """Unit quaternion of the angles (y1, y2, y3): R = R_x(y1) R_y(y2) R_z(y3).

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        (y1, y2, y3), rad.

    Returns
    -------
    ndarray, shape (..., 4)
        q = q_x(y1) (x) q_y(y2) (x) q_z(y3), scalar first, rotating body vectors into the
        orbit frame; q_x(a) = (cos a/2, sin a/2, 0, 0), etc.
    """
    y = np.asarray(angles, dtype=np.float64)
    h = 0.5 * y
    z = np.zeros(y.shape[:-1])
    qx = np.stack([np.cos(h[..., 0]), np.sin(h[..., 0]), z, z], axis=-1)
    qy = np.stack([np.cos(h[..., 1]), z, np.sin(h[..., 1]), z], axis=-1)
    qz = np.stack([np.cos(h[..., 2]), z, z, np.sin(h[..., 2])], axis=-1)
    return quaternion_product(quaternion_product(qx, qy), qz)


def rotation_matrix(q):
    """Rotation matrix R(q/|q|) (body -> orbit frame) of quaternions, shape (..., 3, 3)."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (q2 * q2 + q3 * q3)
    R[..., 0, 1] = 2 * (q1 * q2 - q0 * q3)
    R[..., 0, 2] = 2 * (q1 * q3 + q0 * q2)
    R[..., 1, 0] = 2 * (q1 * q2 + q0 * q3)
    R[..., 1, 1] = 1 - 2 * (q1 * q1 + q3 * q3)
    R[..., 1, 2] = 2 * (q2 * q3 - q0 * q1)
    R[..., 2, 0] = 2 * (q1 * q3 - q0 * q2)
    R[..., 2, 1] = 2 * (q2 * q3 + q0 * q1)
    R[..., 2, 2] = 1 - 2 * (q1 * q1 + q2 * q2)
    return R


def quaternion_to_angles(q):
    """Angles (y1, y2, y3) of quaternions, in the canonical ranges.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Body-to-orbit quaternions (normalised here).

    Returns
    -------
    ndarray, shape (..., 3)
        y1 = atan2(-R23, R33) in (-pi, pi], y2 = asin(R13) in [-pi/2, pi/2],
        y3 = atan2(-R12, R11) in (-pi, pi] (rad).  Unwrapping y3 over a trajectory
        needs the turn count, which ``aphelion_section_3d`` supplies.
    """
    R = rotation_matrix(q)
    y1 = np.arctan2(-R[..., 1, 2], R[..., 2, 2])
    y2 = np.arctan2(R[..., 0, 2], np.hypot(R[..., 1, 2], R[..., 2, 2]))
    y3 = np.arctan2(-R[..., 0, 1], R[..., 0, 0])
    return np.stack([y1, y2, y3], axis=-1)


def obliquity(angles):
    """Angle between the body C axis and the orbit normal, rad in [0, pi].

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        (y1, y2, y3), rad.

    Returns
    -------
    ndarray, shape (...)
        arccos(cos y1 cos y2).
    """
    y = np.asarray(angles, dtype=np.float64)
    return np.arccos(np.clip(np.cos(y[..., 0]) * np.cos(y[..., 1]), -1.0, 1.0))


def angle_rates(angles, omega):
    """Rates of the angles, (dy1/dt, dy2/dt, dy3/dt) in units of n, from the body rates.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        (y1, y2, y3), rad; |y2| < pi/2.
    omega : array_like, shape (..., 3)
        Body rates (w1, w2, w3), units of n.

    Returns
    -------
    ndarray, shape (..., 3)
        y1' = (w1 cos y3 - w2 sin y3)/cos y2, y2' = w1 sin y3 + w2 cos y3,
        y3' = w3 - y1' sin y2 (units of n).
    """
    y = np.asarray(angles, dtype=np.float64)
    w = np.asarray(omega, dtype=np.float64)
    c3, s3 = np.cos(y[..., 2]), np.sin(y[..., 2])
    d1 = (w[..., 0] * c3 - w[..., 1] * s3) / np.cos(y[..., 1])
    d2 = w[..., 0] * s3 + w[..., 1] * c3
    d3 = w[..., 2] - d1 * np.sin(y[..., 1])
    return np.stack([d1, d2, d3], axis=-1)


def kinetic_energy(omega, moments):
    """Rotational kinetic energy (1/2) sum I_i w_i^2 (units of the moments times n^2)."""
    w = np.asarray(omega, dtype=np.float64)
    return 0.5 * np.sum(np.asarray(moments, dtype=np.float64) * w * w, axis=-1)


def angular_momentum(omega, moments, q=None):
    """Angular momentum I w, in body axes, or in the orbit frame when ``q`` is given.

    Parameters
    ----------
    omega : array_like, shape (..., 3)
        Body rates, units of n.
    moments : sequence of 3 float
        (A, B, C).
    q : array_like, shape (..., 4), optional
        Body-to-orbit quaternions.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    L = np.asarray(moments, dtype=np.float64) * np.asarray(omega, dtype=np.float64)
    if q is None:
        return L
    return np.einsum("...ij,...j->...i", rotation_matrix(q), L)


# ----------------------------------------------------------------------------- drivers

def kernel_params(body, torque=True):
    """Kernel parameter vector (e, sqrt(1-e^2), k1, k2, k3, torque), shape (6,)."""
    A, B, C = body.moments
    return np.array([body.e, math.sqrt(1.0 - body.e ** 2), (B - C) / A, (C - A) / B,
                     (A - B) / C, 1.0 if torque else 0.0])


def _check_body(body):
    return check_body(body, moments=True)


def _stops(n_orbits, perihelia):
    k = np.arange(n_orbits, dtype=np.float64)
    if perihelia:
        stops = np.empty(2 * n_orbits)
        stops[0::2] = _TWO_PI * k
        stops[1::2] = _TWO_PI * k + math.pi
        return stops
    return _TWO_PI * k + math.pi


def _run(q0, w0, psi0, stops, body, rtol, atol, torque):
    y0 = np.empty(8)
    y0[:4] = q0
    y0[4:7] = w0
    y0[7] = psi0
    out = np.empty((stops.size, 8))
    p = kernel_params(body, torque)
    status, done, steps = integrate_stops_3d(y0, -math.pi, stops, p, rtol, atol,
                                             MAX_STEPS_PER_STOP, out)
    if status != STATUS_OK:
        raise RuntimeError(f"3D integration failed after {done} stops: {status_message(status)}")
    return out, steps


def quaternion_section(q0, omega0, n_orbits, body, rtol=DEFAULT_RTOL,
                       atol=DEFAULT_ATOL, torque=True, perihelia=False, psi0=0.0):
    """Quaternions and body rates at successive aphelia (and perihelia).

    Parameters
    ----------
    q0 : array_like, shape (4,)
        Body-to-orbit quaternion (scalar first) at the first aphelion t = -T/2; any
        non-zero length (it is normalised).
    omega0 : array_like, shape (3,)
        Body rates (w1, w2, w3) at the first aphelion, units of n.
    n_orbits : int
        Number of orbits, >= 0.
    body : Body
        Must have ``moments`` (A, B, C); e sets the orbit.
    rtol, atol : float
        Local error tolerances of the integrator.
    torque : bool
        False: free rigid body (no solar torque), e.g. to check the conservation laws.
    perihelia : bool
        Also return the states at the ``n_orbits`` perihelia.
    psi0 : float
        Initial spin phase (rad); ``psi`` = psi0 + int w3 dM.

    Returns
    -------
    q : ndarray, shape (n_orbits + 1, 4)
        Unit quaternions at the aphelia t = -T/2 + kT.
    omega : ndarray, shape (n_orbits + 1, 3)
        Body rates at the aphelia, units of n.
    psi : ndarray, shape (n_orbits + 1,)
        Accumulated spin phase at the aphelia, rad.
    q_peri, omega_peri, psi_peri : ndarray, shapes (n_orbits, 4), (n_orbits, 3), (n_orbits,)
        Only with ``perihelia=True``: the same at the perihelia t = kT.
    n_steps : int
        Integrator steps taken (last element of the tuple).
    """
    try:
        q0 = np.asarray(q0, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"q0 must be 4 finite real numbers, got {q0!r}") from None
    if q0.shape != (4,):
        raise ValueError(f"q0 must have shape (4,), got shape {q0.shape}")
    if not np.all(np.isfinite(q0)) or not np.linalg.norm(q0) > 0.0:
        raise ValueError(f"q0 must be finite and non-zero, got {q0.tolist()}")
    w0 = check_vec3("omega0", omega0, "units of n")
    n_orbits = check_n_orbits(n_orbits)
    body = _check_body(body)
    rtol, atol = check_tol(rtol, atol)
    torque = check_flag("torque", torque)
    perihelia = check_flag("perihelia", perihelia)
    psi0 = check_finite("psi0", psi0)
    q0 = q0 / np.linalg.norm(q0)
    return _section(q0, w0, psi0, n_orbits, body, rtol, atol, torque, perihelia)


def _section(q0, w0, psi0, n_orbits, body, rtol, atol, torque, perihelia):
    if n_orbits == 0:
        res = (q0[None, :].copy(), w0[None, :].copy(), np.array([psi0]))
        if perihelia:
            res += (np.empty((0, 4)), np.empty((0, 3)), np.empty(0))
        return res + (0,)
    out, steps = _run(q0, w0, psi0, _stops(n_orbits, perihelia), body, rtol, atol, torque)
    ap = out[1::2] if perihelia else out
    res = (np.vstack([q0, ap[:, :4]]), np.vstack([w0, ap[:, 4:7]]),
           np.concatenate(([psi0], ap[:, 7])))
    if perihelia:
        pe = out[0::2]
        res += (pe[:, :4].copy(), pe[:, 4:7].copy(), pe[:, 7].copy())
    return res + (steps,)


def _unwrap_spin(y3_wrapped, psi, y3_start):
    """Continuous y3 from its wrapped values and the spin phase psi (same stops).

    y3 - psi = -int y1' sin y2 dM changes little between stops, so each y3 is put on
    the branch nearest to psi plus the previous difference.
    """
    y3 = np.empty_like(y3_wrapped)
    y3[0] = y3_wrapped[0] + _TWO_PI * np.round((y3_start - y3_wrapped[0]) / _TWO_PI)
    d = y3[0] - psi[0]
    for k in range(1, y3.size):
        guess = psi[k] + d
        y3[k] = y3_wrapped[k] + _TWO_PI * np.round((guess - y3_wrapped[k]) / _TWO_PI)
        d = y3[k] - psi[k]
    return y3


def aphelion_section_3d(angles0, omega0, n_orbits, body, rtol=DEFAULT_RTOL,
                        atol=DEFAULT_ATOL, torque=True, perihelia=False):
    """Angles and body rates at successive aphelia (and perihelia), full 3D.

    Integrates Euler's equations with the solar gravity-gradient torque,

        I dOmega/dt + Omega x (I Omega) = 3 n^2 (a/r)^3 (r_hat x I r_hat),

    with quaternion kinematics dq/dt = (1/2) q (x) (0, Omega) (q renormalised at every
    apse), in the eccentric anomaly (dt = (r/a) dE / n) with the shared DOP853 core,
    landing exactly on the apses.  See the module docstring for the frames and the
    angle sequence R = R_x(y1) R_y(y2) R_z(y3).

    Parameters
    ----------
    angles0 : array_like, shape (3,)
        (y1, y2, y3) at the first aphelion t = -T/2, rad.  y3 is the spin angle about C
        (the planar theta, from the line of apsides); y1 (roll) and y2 (pitch) tilt C.
    omega0 : array_like, shape (3,)
        Body rates (Omega1, Omega2, Omega3) about A, B, C at the first aphelion, units
        of n.  ``angles0 = (0, 0, theta)``, ``omega0 = (0, 0, omega)`` is the planar state.
    n_orbits : int
        Number of orbits, >= 0.
    body : Body
        Must have ``moments`` (A, B, C), A <= B <= C (e.g. ``HY51_3D``); e sets the orbit,
        the period only the time unit.
    rtol, atol : float
        Local error tolerances of the integrator (RMS over q, w and the spin phase).
    torque : bool
        False: free rigid body (no solar torque).
    perihelia : bool
        Also return the states at the ``n_orbits`` perihelia.

    Returns
    -------
    angles : ndarray, shape (n_orbits + 1, 3)
        (y1, y2, y3) at the aphelia t = -T/2 + kT, rad; y1 in (-pi, pi], y2 in
        [-pi/2, pi/2], y3 unwrapped (continuous, starting at ``angles0[2]``).
    omega : ndarray, shape (n_orbits + 1, 3)
        Body rates at the aphelia, units of n.
    angles_peri, omega_peri : ndarray, shape (n_orbits, 3)
        Only with ``perihelia=True``: the same at the perihelia t = kT.

    Raises
    ------
    ValueError
        Non-finite or wrongly shaped ``angles0``/``omega0``, ``n_orbits`` not an integer
        >= 0, ``body`` without moments, tolerances out of range (checked before any
        compiled code runs).
    RuntimeError
        If the integrator fails (step budget, non-finite state).
    """
    y0 = check_vec3("angles0", angles0, "rad")
    w0 = check_vec3("omega0", omega0, "units of n")
    n_orbits = check_n_orbits(n_orbits)
    body = _check_body(body)
    rtol, atol = check_tol(rtol, atol)
    torque = check_flag("torque", torque)
    perihelia = check_flag("perihelia", perihelia)
    q0 = angles_to_quaternion(y0)
    res = _section(q0, w0, float(y0[2]), n_orbits, body, rtol, atol, torque, perihelia)
    q, w, psi = res[0], res[1], res[2]
    if perihelia and n_orbits > 0:
        # Unwrap y3 along the interleaved apse sequence a0, p0, a1, p1, ...
        qp, wp, psip = res[3], res[4], res[5]
        qa = np.empty((2 * n_orbits + 1, 4))
        qa[0::2] = q
        qa[1::2] = qp
        psia = np.empty(2 * n_orbits + 1)
        psia[0::2] = psi
        psia[1::2] = psip
        ang = quaternion_to_angles(qa)
        ang[:, 2] = _unwrap_spin(ang[:, 2], psia, float(y0[2]))
        return ang[0::2].copy(), w, ang[1::2].copy(), wp
    ang = quaternion_to_angles(q)
    ang[:, 2] = _unwrap_spin(ang[:, 2], psi, float(y0[2]))
    if perihelia:
        return ang, w, np.empty((0, 3)), np.empty((0, 3))
    return ang, w
