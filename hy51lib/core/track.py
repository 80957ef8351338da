"""Island tracking kernels: orbit-by-orbit integration with a stay test, perihelion angles.

``track_kernel`` follows an aphelion state and stops when it leaves a resonance's band
(spin out of the band, or the long axis slipping away from the rotating reference);
``peri_angle`` integrates to the next perihelion.  Pure numba functions; the validated
API is ``hy51lib.islands``.
"""
import math

import numpy as np
from numba import njit

from .planar import integrate_stops


@njit(cache=True, nogil=True)
def _wrap_half(x):
    return (x + 0.5 * math.pi) % math.pi - 0.5 * math.pi


# Cached safely: hy51lib keys numba's cache folder by a hash of all its sources (see
# hy51lib/__init__.py), so a change in ``planar.integrate_stops`` recompiles this too.
@njit(cache=True, nogil=True)
def track_kernel(theta0, w0, p, n_orbits, kick, kick_orbits, rots, theta_ref, psi_max,
                 w_lo, w_hi, rtol, atol, max_steps, out_ap, out_peri, alive):
    """Integrate orbit by orbit from an aphelion state; stop when it leaves the band.

    Parameters
    ----------
    theta0, w0 : float
        Aphelion angle (rad) and spin (units of n) at E = -pi.
    p : ndarray, shape (3,)
        ``planar.kernel_params(body)``.
    n_orbits : int
        Orbits to integrate at most.
    kick : float
        Added to w at the perihelia of the first ``kick_orbits`` orbits (units of n).
    kick_orbits : int
        Number of kicked orbits (>= n_orbits: every orbit).
    rots : ndarray, shape (m,)
        Candidate rotations per orbit, rad (2 pi p/q); m >= 1.
    theta_ref : float
        Reference orientation of the resonant angles, rad.
    psi_max : float
        A candidate dies when its |psi| reaches this (rad).
    w_lo, w_hi : float
        Band of the aphelion spin (units of n).
    rtol, atol : float
    max_steps : int
        Step budget per orbit.
    out_ap : ndarray, shape (n_orbits + 1, 2)
        Unwrapped theta and w at the aphelia (row 0: the start).
    out_peri : ndarray, shape (n_orbits, 2)
        The same at the perihelia (after the kick).
    alive : ndarray of int64, shape (m,)
        Output: 1 for the candidates still followed at the end, else 0.

    Returns
    -------
    n_done : int
        Orbits completed (rows 0..n_done of ``out_ap`` are filled).
    reason : int
        One of ``REASONS``.
    status : int
        Integrator status of the last call.
    """
    m = rots.size
    psi = np.empty(m)
    psi0 = _wrap_half(theta0 - theta_ref)
    for j in range(m):
        psi[j] = psi0
        alive[j] = 1
    out_ap[0, 0] = theta0
    out_ap[0, 1] = w0
    stop_p = np.empty(1)
    stop_p[0] = 0.0
    stop_a = np.empty(1)
    stop_a[0] = math.pi
    stops2 = np.empty(2)
    stops2[0] = 0.0
    stops2[1] = math.pi
    buf1 = np.empty((1, 2))
    buf2 = np.empty((2, 2))
    th_unw = theta0
    th = theta0 % (2.0 * math.pi)
    w = w0
    if not (w_lo <= w0 <= w_hi):
        return 0, 1, 0
    for k in range(n_orbits):
        if kick == 0.0 or k >= kick_orbits:
            status, done, steps = integrate_stops(th, w, -math.pi, stops2, p, rtol,
                                                         atol, max_steps, buf2)
            if status != 0:
                return k, 3, status
            th_p = buf2[0, 0]
            w_p = buf2[0, 1]
            th_a = buf2[1, 0]
            w_a = buf2[1, 1]
        else:
            status, done, steps = integrate_stops(th, w, -math.pi, stop_p, p, rtol,
                                                         atol, max_steps, buf1)
            if status != 0:
                return k, 3, status
            th_p = buf1[0, 0]
            w_p = buf1[0, 1] + kick
            status, done, steps = integrate_stops(th_p, w_p, 0.0, stop_a, p, rtol,
                                                         atol, max_steps, buf1)
            if status != 0:
                return k, 3, status
            th_a = buf1[0, 0]
            w_a = buf1[0, 1]
        out_peri[k, 0] = th_unw + (th_p - th)
        out_peri[k, 1] = w_p
        dth = th_a - th
        th_unw += dth
        th = th_a % (2.0 * math.pi)
        w = w_a
        out_ap[k + 1, 0] = th_unw
        out_ap[k + 1, 1] = w
        if not (w_lo <= w <= w_hi):
            return k + 1, 1, 0
        n_alive = 0
        for j in range(m):
            if alive[j] == 1:
                psi[j] += dth - rots[j]
                if abs(psi[j]) >= psi_max:
                    alive[j] = 0
                else:
                    n_alive += 1
        if n_alive == 0:
            return k + 1, 2, 0
    return n_orbits, 0, 0


@njit(cache=True, nogil=True)
def peri_angle(theta_a, w, p, rtol, atol, max_steps):
    stops = np.empty(1)
    stops[0] = 0.0
    out = np.empty((1, 2))
    status, done, steps = integrate_stops(theta_a, w, -math.pi, stops, p, rtol, atol,
                                                 max_steps, out)
    return out[0, 0], out[0, 1], status
