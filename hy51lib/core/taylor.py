"""Hand-written adaptive Taylor-series integrator for the planar spin equation.

The equation is that of ``hy51lib.planar`` (docs/physics.md, planar model).  With
w = omega / n, E the eccentric anomaly, rho = r/a = 1 - e cos E,
x = cos E - e, s = sqrt(1-e^2) sin E:

    dtheta/dE = w rho,
    dw/dE     = -(3/2) sigma (sin 2theta (x^2 - s^2) - cos 2theta (2 x s)) / rho^4.

The kernel's contract is in E (stops and start are eccentric anomalies, exactly as
``planar.integrate_stops``), but inside it integrates in the true anomaly f, because
there the right-hand side has the fewest series products.  With beta = sqrt(1-e^2),
q = 1 + e cos f (so r/a = beta^2 / q, dM/df = beta^3 / q^2) and psi = theta - f:

    dtheta/df = beta^3 w / q^2,
    dw/df     = -(3/2) sigma / beta^3 * q * sin 2psi.

Why f: the torque factor q sin 2(theta - f) is an entire function of f with a
trigonometric-polynomial geometric part (no division), and sin 2psi comes from the
single complex series G = exp(2 i psi).  The only division is by q^2, a
trigonometric polynomial of degree 2 whose Taylor coefficients are closed forms.
Per order k the recurrences cost about 4k multiply-adds:

    G_0 = exp(2 i psi_0),        k G_k = 2i sum_{j=0}^{k-1} psi'_j G_{k-1-j},
                                 psi'_j = T_j - [j == 0]           (2 per term)
    w_{k+1} = kw/(k+1) sum_{j=0}^{k} Im(G_j) q_{k-j},  kw = -1.5 sigma / beta^3  (1)
    T_k = (beta^3 w_k - sum_{j=1}^{k} Q_j T_{k-j}) / Q_0,  Q = q^2, T = dtheta/df  (1)
    theta_{k+1} = T_k / (k+1),

where q_j, Q_j (j >= 1) are the coefficients of 1 + e cos(f0+u) and of
(1 + e cos(f0+u))^2 = 1 + e^2/2 + 2e cos(f0+u) + (e^2/2) cos(2f0+2u), in closed
form from cos f0, sin f0 (O(p) per step, no recurrence).  In E the same system
needs about 6k per order (a division by the degree-4 polynomial rho^4 and a product
with X, Y) and the closed-form rho^4 loses digits near perihelion.

Steps are chosen from the last two Taylor coefficients (Jorba & Zou 2005):

    h = min_{j in {p-1, p}} (tol * max(1, |w|) / max(|theta_j|, |w_j|))^(1/j),

capped at 0.5 rad of f; there are no rejected steps.  The state is advanced by
Horner evaluation of the degree-p polynomials; a step clipped to land on a stop is
evaluated at the clipped h (exact for the polynomial).

Round-off.  theta is kept reduced to [0, 2 pi) (whole turns are added back in the
output), so the relative tolerance acts on a bounded number.  Two double-precision
accumulators would otherwise set an error floor (measured after 5 orbits against a
long-double reference): (i) the independent variable f, whose rounding in f += h
shifts the solution by dtheta/df * df, with dtheta/df ~ 15 w near aphelion
(floor ~3e-10 at 964 n), and (ii) w ~ 10^3, whose rounding to ulp(w) ~ 1e-13 per
step integrates into theta (~2e-10 at 2000 n).  Both are carried as compensated
(hi, lo) sums (Knuth's TwoSum); the floor is then ~1e-11 at 964 n and ~4e-11 at
2000 n.  (heyoka and our DOP853 in double precision have the first floor: heyoka at
tol 1e-15 is 3.7e-10 off the long-double solution at 964 n.)  1 + e cos f near
aphelion is computed as
(1-e) + e sin^2 f / (1 - cos f) to avoid cancellation, and the low-order
coefficients of q^2 as products of those of q.

Status codes are those of ``hy51lib.core.dop853`` (``STATUS_OK`` etc.).
"""
import math

import numpy as np
from numba import njit

from .dop853 import (STATUS_MAX_STEPS, STATUS_NONFINITE, STATUS_OK,
                        STATUS_STEP_UNDERFLOW)

__all__ = ["taylor_stops", "taylor_stops_order", "default_order", "e_to_f",
           "DEFAULT_TOL", "MIN_ORDER", "MAX_ORDER", "TAYLOR_VERSION"]

#: Bumped whenever a change to the kernel can change results (cache keys use it).
TAYLOR_VERSION = "taylor-f-1"

#: Default tolerance.  Over one orbit from 63 aphelion states with |w| <= 2000 n
#: (regular and chaotic) the worst errors against a long-double heyoka reference were
#: 2.2e-9 n in w and 6.8e-9 rad in theta: a margin of ~50 on the library's
#: requirement (1e-7 n, 1e-6 rad; tests/test_taylor.py).  At 1e-12 the worst case was
#: 2.3e-8 n (margin 4) for ~10 % less work, hence the tighter default.
DEFAULT_TOL = 1e-13

#: Orders accepted by ``taylor_stops_order`` (clamped into this range).
MIN_ORDER = 4
MAX_ORDER = 40

_TWO_PI = 2.0 * math.pi
_PI = math.pi
_LN2 = 0.6931471805599453
_INV_SQRT2 = 0.7071067811865476
# Largest step in f (rad).  The coefficient-based step already sees the poles of
# 1/q^2 at f = pi +- i acosh(1/e); the cap only bounds the rare steps at |w| ~ 0.
_HMAX = 0.5
# Far below any step this equation needs at |w| <~ 1e7 (phase-limited steps near
# aphelion are ~1/(30 |w|)): a step this small means the series blew up.
_HMIN = 1e-14 * _PI
# fastmath: FMA contraction only (no reassociation, NaN checks stay valid); the
# compensated sums below are written so that contraction cannot break them.
_FM = {"contract"}


@njit(cache=True, nogil=True)
def default_order(tol):
    """Taylor order used for a tolerance: ``ceil(-ln(tol) / 2) + 3``, clamped.

    heyoka's rule is ``ceil(-ln(tol)/2) + 1``.  Here a step costs a fixed ~90 ns
    (four libm calls, the step size, the compensated updates) plus ~2p^2 multiply-
    adds (measured 124, 214, 369 ns per step at p = 8, 16, 24), so a longer series
    pays for itself sooner: at 964 n the cost at equal error is flat for p in
    [16, 22] and rises outside (tol 1e-9 ... 1e-15, 5 orbits, long-double reference).

    Parameters
    ----------
    tol : float
        Tolerance, in (0, 1).

    Returns
    -------
    int
        Order in [MIN_ORDER, MAX_ORDER].
    """
    if not (tol > 0.0 and tol < 1.0):
        return MIN_ORDER
    p = int(math.ceil(-0.5 * math.log(tol))) + 3
    return min(MAX_ORDER, max(MIN_ORDER, p))


@njit(cache=True, nogil=True)
def e_to_f(E, lam):
    """Split an eccentric anomaly into (orbit index, true anomaly as a hi+lo pair).

    Parameters
    ----------
    E : float
        Eccentric anomaly, rad.
    lam : float
        e / (1 + sqrt(1 - e^2)).

    Returns
    -------
    n : float
        Orbit index, ``floor((E + pi) / 2pi)`` (a whole number), so that
        r = E - 2 pi n is in [-pi, pi).
    f_hi, f_lo : float
        True anomaly of r, f = r + 2 atan(lam sin r / (1 - lam cos r)), as an
        unevaluated sum (f_lo is the rounding error of f_hi).  The correction vanishes
        at r = 0 and r = -pi, so apses map exactly onto apses.
    """
    n = float(math.floor((E + _PI) / _TWO_PI))
    r = E - n * _TWO_PI
    d = 2.0 * math.atan2(lam * math.sin(r), 1.0 - lam * math.cos(r))
    f = r + d
    bp = f - r
    lo = (r - (f - bp)) + (d - bp)
    return n, f, lo


@njit(cache=True, nogil=True, fastmath=_FM)
def ln_approx(x):
    # ln x to ~1e-7 relative (frexp + atanh series): only the step size uses it, and
    # a step size accurate to 1e-7 is as good as an exact one.
    m, ex = math.frexp(x)
    if m < _INV_SQRT2:
        m *= 2.0
        ex -= 1
    z = (m - 1.0) / (m + 1.0)
    z2 = z * z
    return ex * _LN2 + 2.0 * z * (1.0 + z2 * (1.0 / 3.0 + z2 * (0.2 + z2 * (1.0 / 7.0))))


# ----------------------------------------------------------------------------- shared
# The pieces of a step that the state kernel here and the tangent kernel
# (``taylor_tangent``) share, written once.  Each is a whole statement or group of
# statements of the step, inlined into the caller with the same contraction-only
# fastmath, so both kernels compute exactly what they computed when the pieces were
# written out in each (bit for bit).

@njit(nogil=True, inline="always", fastmath=_FM)
def series_tables(e, kw, n):
    """Per-order constants of a step's recurrences, orders 0 … n − 1 (and n).

    Returns
    -------
    C1, S1, C2, S2 : (n,) ndarray
        Coefficient k of e cos(f0 + u) is C1[k] cos f0 + S1[k] sin f0, and of
        (e²/2) cos(2f0 + 2u) is C2[k] cos 2f0 + S2[k] sin 2f0 (u^k/k! with the
        derivative cycle cos -> −sin -> −cos -> sin).
    inv, c2k, kwk : (n + 1,) ndarray
        1/k, 2/k and kw/k (index 0 unused).
    """
    C1 = np.zeros(n)
    S1 = np.zeros(n)
    C2 = np.zeros(n)
    S2 = np.zeros(n)
    fac = 1.0
    for k in range(n):
        if k > 0:
            fac *= k
        r4 = k & 3
        cc = 1.0 if r4 == 0 else (-1.0 if r4 == 2 else 0.0)
        ss = -1.0 if r4 == 1 else (1.0 if r4 == 3 else 0.0)
        C1[k] = e * cc / fac
        S1[k] = e * ss / fac
        C2[k] = 0.5 * e * e * cc * 2.0 ** k / fac
        S2[k] = 0.5 * e * e * ss * 2.0 ** k / fac
    inv = np.zeros(n + 1)
    c2k = np.zeros(n + 1)
    kwk = np.zeros(n + 1)
    for k in range(1, n + 1):
        inv[k] = 1.0 / k
        c2k[k] = 2.0 / k
        kwk[k] = kw / k
    return C1, S1, C2, S2, inv, c2k, kwk


@njit(nogil=True, inline="always", fastmath=_FM)
def state_arrays(n):
    """Work arrays of the state's Taylor coefficients, orders 0 … n − 1: θ, w,
    T = dθ/df, (Gr, Gi) = exp(2i(θ − f)), q = 1 + e cos f, Q = q²."""
    return (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
            np.zeros(n))


@njit(nogil=True, inline="always", fastmath=_FM)
def geometry(fcur, e, ome, n, C1, S1, C2, S2, q, Q):
    """The Taylor coefficients of q = 1 + e cos f and Q = q² at f = ``fcur`` into ``q``
    and ``Q`` (orders 0 … n − 1); returns (q0, 1/Q0).

    1 + e cos f loses ~5 digits to cancellation near aphelion, where dθ/df ~ 1/q² is
    largest: there 1 + cos f = sin²f / (1 − cos f) is used (``ome`` = 1 − e).  The
    closed form of Q_k cancels for small k near aphelion; the products of q's
    coefficients do not (Q_k h^k / Q_0 for k >= 3 is negligible)."""
    c1 = math.cos(fcur)
    s1 = math.sin(fcur)
    c2 = c1 * c1 - s1 * s1
    s2 = 2.0 * s1 * c1
    for k in range(1, n):
        a = C1[k] * c1 + S1[k] * s1
        q[k] = a
        Q[k] = 2.0 * a + C2[k] * c2 + S2[k] * s2
    if c1 < 0.0:
        q0 = ome + e * (s1 * s1 / (1.0 - c1))
    else:
        q0 = 1.0 + e * c1
    q[0] = q0
    Q[0] = q0 * q0
    Q[1] = 2.0 * q0 * q[1]
    Q[2] = 2.0 * q0 * q[2] + q[1] * q[1]
    return q0, 1.0 / Q[0]


@njit(nogil=True, inline="always", fastmath=_FM)
def state_step_log(th, w, P, whi, lntol, lnhmax, ip1, ip):
    """ln h of the Jorba–Zou step from the state's last two Taylor coefficients (orders
    P − 1 and P), relative to max(1, |w|), capped at ln ``_HMAX``."""
    scale = max(1.0, abs(whi))
    e1 = max(abs(th[P - 1]), abs(w[P - 1]))
    e2 = max(abs(th[P]), abs(w[P]))
    lh = lnhmax
    lts = lntol + ln_approx(scale)
    if e1 > 0.0:
        lh = min(lh, (lts - ln_approx(e1)) * ip1)
    if e2 > 0.0:
        lh = min(lh, (lts - ln_approx(e2)) * ip)
    return lh


@njit(nogil=True, inline="always", fastmath=_FM)
def two_sum(hi, lo, d):
    """(hi, lo) + d as a compensated sum (Knuth's TwoSum, then renormalised); no product,
    so contraction cannot break it."""
    s = hi + d
    bp = s - hi
    lo += (hi - (s - bp)) + (d - bp)
    hi = s + lo
    lo -= hi - s
    return hi, lo


@njit(nogil=True, inline="always", fastmath=_FM)
def wrap_turns(thr, turns):
    """θ back into [0, 2π), the whole turns counted apart (a bounded number keeps the
    relative tolerance meaningful)."""
    if thr >= _TWO_PI or thr < 0.0:
        kk = math.floor(thr / _TWO_PI)
        thr -= kk * _TWO_PI
        turns += kk
    return thr, turns


@njit(nogil=True, inline="always", fastmath=_FM)
def advance_f(fcur, flo, ncur, h):
    """f += h, compensated; wrapping by 2π is exact (Sterbenz)."""
    fcur, flo = two_sum(fcur, flo, h)
    if fcur >= _PI:
        fcur -= _TWO_PI
        ncur += 1.0
    return fcur, flo, ncur


@njit(nogil=True, inline="always", fastmath=_FM)
def land_step(lh, dist):
    """The step h = exp(lh), clipped to land on the next stop ``dist`` away:
    (h, landed, status) with status ``STATUS_NONFINITE`` (a NaN coefficient makes lh
    NaN) or ``STATUS_STEP_UNDERFLOW`` (h below ``_HMIN``: the series blew up)."""
    h = math.exp(lh)
    if not (h > 0.0):
        return h, False, STATUS_NONFINITE
    land = h >= dist
    if land:
        h = dist
    elif h < _HMIN:
        return h, False, STATUS_STEP_UNDERFLOW
    return h, land, STATUS_OK


@njit(cache=True, nogil=True, fastmath=_FM)
def taylor_stops_order(theta0, w0, E0, E_stops, p, tol, order, max_steps, out):
    """Integrate the planar equation with Taylor order ``order`` and record at stops.

    Same contract as ``taylor_stops``, with the Taylor order given explicitly.

    Parameters
    ----------
    theta0, w0 : float
        Initial angle (rad, any branch) and spin (units of the mean motion n).
    E0 : float
        Initial eccentric anomaly (rad).
    E_stops : ndarray, shape (m,)
        Increasing eccentric anomalies >= E0 (rad); the integrator lands on each.
        A stop not after the current point is recorded without stepping.
    p : ndarray, shape (3,) or longer
        (e, sigma, sqrt(1 - e^2)), 0 <= e < 1; further entries (such as the step cap
        of ``planar``'s parameter array) are ignored, so the same array serves both.
    tol : float
        Tolerance on the last Taylor terms, relative to max(1, |w|), in (0, 1).
    order : int
        Taylor order, clamped to [MIN_ORDER, MAX_ORDER].
    max_steps : int
        Step budget for this call.
    out : ndarray, shape (m, 2)
        Receives (theta unwrapped [rad], w [n]) at each stop.

    Returns
    -------
    status, n_done, n_steps : int
        Status code (``hy51lib.core.dop853``), rows of ``out`` filled, steps taken.
    """
    e = p[0]
    beta = p[2]
    b3 = beta * beta * beta
    kw = -1.5 * p[1] / b3
    lam = e / (1.0 + beta)
    ome = 1.0 - e
    P = int(min(MAX_ORDER, max(MIN_ORDER, order)))
    n = P + 1
    if not (tol > 0.0 and tol < 1.0):
        return STATUS_STEP_UNDERFLOW, 0, 0

    # Work arrays, once per call (``state_arrays``).
    th, w, T, Gr, Gi, q, Q = state_arrays(n)
    C1, S1, C2, S2, inv, c2k, kwk = series_tables(e, kw, n)
    ip1 = 1.0 / (P - 1)
    ip = 1.0 / P
    lntol = math.log(tol)
    lnhmax = math.log(_HMAX)

    turns = float(math.floor(theta0 / _TWO_PI))
    thr = theta0 - turns * _TWO_PI
    whi = w0
    wlo = 0.0
    ncur, fcur, flo = e_to_f(E0, lam)
    steps = 0
    for i in range(E_stops.size):
        ns, fs, fslo = e_to_f(E_stops[i], lam)
        while True:
            dist = (ns - ncur) * _TWO_PI + (fs - fcur) + (fslo - flo)
            if dist <= 0.0:
                break
            if steps >= max_steps:
                return STATUS_MAX_STEPS, i, steps
            q0, iq = geometry(fcur, e, ome, n, C1, S1, C2, S2, q, Q)
            th[0] = thr
            w[0] = whi
            ph = 2.0 * thr - 2.0 * fcur - 2.0 * flo
            Gr[0] = math.cos(ph)
            Gi[0] = math.sin(ph)
            T[0] = b3 * iq * whi + b3 * iq * wlo
            th[1] = T[0]
            w[1] = kw * (Gi[0] * q0)
            t0m1 = T[0] - 1.0
            gr0 = Gr[0]
            gi0 = Gi[0]
            t0 = T[0]
            q1 = q[1]
            Q1 = Q[1]
            # Order k = 1 has only the j = 0 terms.  From k = 2 on, the newest values
            # (index k-1: grp, gip, tp, wprev) are carried in registers.
            gi = c2k[1] * (t0m1 * gr0)
            gr = -c2k[1] * (t0m1 * gi0)
            Gr[1] = gr
            Gi[1] = gi
            wprev = w[1]
            wn = kwk[2] * (gi0 * q1 + gi * q0)
            w[2] = wn
            tk = (b3 * wprev - Q1 * t0) * iq
            T[1] = tk
            th[2] = tk * inv[2]
            grp = gr
            gip = gi
            tp = tk
            wprev = wn
            for k in range(2, P):
                # Old terms (m = 1 .. k-2) first, the newest last: the long sums of
                # order k then overlap with the short critical path through order k-1
                # (measured ~20 % faster than the natural order at P = 16).
                sr = 0.0
                si = 0.0
                at = Q[k] * t0
                aw = gi0 * q[k]
                for m in range(1, k - 1):
                    tm = T[m]
                    sr += tm * Gr[k - 1 - m]
                    si += tm * Gi[k - 1 - m]
                    at += Q[k - m] * tm
                    aw += Gi[m] * q[k - m]
                sr += tp * gr0
                si += tp * gi0
                at += Q1 * tp
                aw += gip * q1
                sr += t0m1 * grp
                si += t0m1 * gip
                gi = c2k[k] * sr
                gr = -c2k[k] * si
                Gr[k] = gr
                Gi[k] = gi
                wn = kwk[k + 1] * (aw + gi * q0)
                w[k + 1] = wn
                tk = (b3 * wprev - at) * iq
                T[k] = tk
                th[k + 1] = tk * inv[k + 1]
                grp = gr
                gip = gi
                tp = tk
                wprev = wn
            # Jorba-Zou step from the last two coefficients, in logarithms (one exp).
            h, land, status = land_step(state_step_log(th, w, P, whi, lntol, lnhmax, ip1, ip),
                                        dist)
            if status != STATUS_OK:
                return status, i, steps
            # sum_{k=1}^{P} c_k h^k = h (Odd(h^2) + h Even(h^2)): four independent
            # Horner chains of length P/2 instead of two of length P (the update is on
            # the critical path from one step to the next).
            h2 = h * h
            k_odd = P if (P & 1) == 1 else P - 1
            th_odd = th[k_odd]
            w_odd = w[k_odd]
            for k in range(k_odd - 2, 0, -2):
                th_odd = th_odd * h2 + th[k]
                w_odd = w_odd * h2 + w[k]
            k_even = P - 1 if (P & 1) == 1 else P
            th_even = th[k_even]
            w_even = w[k_even]
            for k in range(k_even - 2, 1, -2):
                th_even = th_even * h2 + th[k]
                w_even = w_even * h2 + w[k]
            thr += h * (th_odd + h * th_even)
            # w += dw as a compensated sum
            whi, wlo = two_sum(whi, wlo, h * (w_odd + h * w_even))
            thr, turns = wrap_turns(thr, turns)
            steps += 1
            if not (math.isfinite(thr) and math.isfinite(whi)):
                return STATUS_NONFINITE, i, steps
            if land:
                ncur = ns
                fcur = fs
                flo = fslo
                break
            fcur, flo, ncur = advance_f(fcur, flo, ncur, h)
        out[i, 0] = thr + turns * _TWO_PI
        out[i, 1] = whi + wlo
    return STATUS_OK, E_stops.size, steps


@njit(cache=True, nogil=True)
def taylor_stops(theta0, w0, E0, E_stops, p, tol, max_steps, out):
    """Integrate the planar equation from (theta0, w0) at E0 and record at each stop.

    Drop-in alternative to ``planar.integrate_stops`` (one tolerance instead of
    rtol, atol); the Taylor order is ``default_order(tol)``.

    Parameters
    ----------
    theta0, w0 : float
        Initial angle (rad) and spin (units of the mean motion n).
    E0 : float
        Initial eccentric anomaly (rad).
    E_stops : ndarray, shape (m,)
        Increasing eccentric anomalies > E0 (rad); the integrator lands on each.
    p : ndarray, shape (3,) or longer
        (e, sigma, sqrt(1 - e^2)); further entries are ignored.
    tol : float
        Tolerance, in (0, 1); ``DEFAULT_TOL`` is the recommended value.
    max_steps : int
        Step budget for this call (about 3600 steps per orbit at 964 n and the
        default tolerance, growing about linearly with |w|).
    out : ndarray, shape (m, 2)
        Receives (theta unwrapped [rad], w [n]) at the stops.

    Returns
    -------
    status, n_done, n_steps : int
        Status code (``hy51lib.core.dop853``), rows of ``out`` filled, steps taken.
    """
    return taylor_stops_order(theta0, w0, E0, E_stops, p, tol, default_order(tol),
                              max_steps, out)
