"""Adaptive Taylor series of the planar spin equation together with two tangent vectors.

The state part is the kernel of ``core.taylor`` (read its docstring first; the pieces
of a step both kernels share — series constants, geometry, step rule, compensated
sums, landing — are its inline helpers, written once): the
planar equation is integrated in the true anomaly f, with beta = sqrt(1-e^2),
q = 1 + e cos f, Q = q^2, psi = theta - f, G = exp(2 i psi), kw = -1.5 sigma / beta^3:

    dtheta/df = beta^3 w / Q,        dw/df = kw q Im(G).

Its variational (tangent) equations in the same variable: f is the independent
variable, so the deviation of psi is that of theta, (U, V) = (dtheta, dw), and

    dU/df = beta^3 V / Q,            dV/df = 2 kw q Re(G) U,

(the derivative of q sin 2psi with respect to theta is 2 q cos 2psi).  The change of
independent variable E -> f does not depend on the state, so the tangent vectors at a
stop are the same whether the flow is parametrised by E (as ``gali.tangent_rhs``) or
by f: at the aphelia (E = f = pi mod 2 pi) they are the columns of the Jacobian of the
aphelion map applied to the initial vectors, exactly as in the DOP853 GALI kernel.

Recurrences (Taylor coefficients in u = f - f0, index k; those of the state as in
``taylor``).  The tangent series are linear in (U, V) with coefficients built from
the state's series: with C = q Re(G) (one extra convolution, shared by both vectors)
and A = dU/df,

    C_k       = sum_{j=0}^{k} Re(G_j) q_{k-j},
    V_{k+1}   = 2 kw / (k+1) sum_{j=0}^{k} C_j U_{k-j},
    A_k       = (beta^3 V_k - sum_{j=1}^{k} Q_j A_{k-j}) / Q_0,    U_{k+1} = A_k / (k+1).

Per order k this is about 9k multiply-adds (the state's 4k, C's k, 2k per vector)
against 4k for the state alone; the per-step fixed cost (four libm calls, the step
size, the compensated sums) is shared.  All nine running sums of one order sit in one
loop: they are independent chains, so the loop runs at the multiply-add throughput
rather than at the latency of one chain (without reassociation, which ``fastmath``
is not allowed here: the compensated sums need exact IEEE operations).

Step size.  The Jorba-Zou rule of ``taylor`` on the state's last two coefficients
(relative to max(1, |w|)) and the same rule on each tangent vector's last two
coefficients, relative to that vector's size max(|U|, |V|) at the start of the step;
the smallest step wins.  The order is ``taylor.default_order(tol)``.  Why the tangent
part: the tangent coefficients are the derivatives of the state's with respect to
(theta0, w0), ~2 w_k per unit dtheta, so relative to a unit vector they are ~2|w|
times the state's coefficients relative to max(1, |w|).  Measured at 964 n after 10
orbits (the renormalised GALI state, against heyoka in long double): with the state's
rule alone (the plain kernel's steps) the tangent error was 3e-9 at tol 1e-13 and 5e-7
at tol 1e-12, 10 to 200 times the state's; with both rules state and tangent are both
at ~4e-11 at tol 1e-12 and 1e-13, for ~1.5 times the steps (5.6e3 instead of 3.6e3
per orbit at tol 1e-13).  The reference trajectory therefore takes smaller steps than
the plain kernel (``taylor.taylor_stops``) and is at least as accurate.  (Orders
above the default gave ~20 % fewer steps at equal error but no clear gain in time.)
Error budget (tests/test_taylor_tangent.py, against heyoka's variational system at
tol 1e-15, whose own error is up to ~1e-10 per orbit): one orbit, state <= ~1e-9 and
tangent <= ~1e-9 relative (``test_one_orbit_against_heyoka_variational``); ten orbits
on regular starts <= ~1e-8 (``test_ten_orbits_regular_...``); ten weakly chaotic
orbits against long double, state 5e-8, tangent 3e-7
(``test_ten_orbits_weakly_chaotic_against_long_double``).

Round-off.  theta is kept reduced to [0, 2 pi), and f and w are carried as
compensated (hi, lo) sums exactly as in ``taylor`` (the same floors: ~1e-11 rad at
964 n over 5 orbits).  The tangent components are plain doubles: they enter nothing
but themselves, their rounding is relative (~1e-16 per step, a few 1e-13 per orbit).

Status codes are those of ``core.dop853`` (``STATUS_OK`` etc.).
"""
import math

import numpy as np
from numba import njit

from .dop853 import (STATUS_MAX_STEPS, STATUS_NONFINITE, STATUS_OK,
                        STATUS_STEP_UNDERFLOW)
from .taylor import (_FM, _HMAX, _PI, _TWO_PI, MAX_ORDER, MIN_ORDER, TAYLOR_VERSION, advance_f,
                     default_order, e_to_f, geometry, land_step, ln_approx, series_tables,
                     state_arrays, state_step_log, two_sum, wrap_turns)

__all__ = ["taylor_tangent_stops", "taylor_tangent_stops_order", "taylor_tangent_orbit",
           "orbit_step", "make_context", "CTX_SIZE",
           "TAYLOR_TANGENT_VERSION", "DEFAULT_TOL"]

#: Bumped whenever a change to this kernel can change results; it contains the
#: version of the state kernel whose recurrences and step rule it shares.
TAYLOR_TANGENT_VERSION = "taylor-tangent-1+" + TAYLOR_VERSION

#: Default tolerance of the tangent kernel, that of the plain kernel
#: (``taylor.DEFAULT_TOL``).  At 964 n the GALI state after 10 orbits is then ~4e-11
#: off a long-double reference, against 1.2e-10 for heyoka's variational system at tol
#: 1e-15 (``benchmarks/bench_gali.py``; tol 1e-12 is as accurate there, for ~2 % fewer
#: steps).
DEFAULT_TOL = 1e-13


@njit(cache=True, nogil=True, fastmath=_FM)
def _integrate(y, turns0, n0, f0, f0lo, ns_arr, fs_arr, fslo_arr, p, tol, order, max_steps,
               out, unwrap):
    """Core: advance y = (theta, w, U1, V1, U2, V2) from f0 (orbit n0) through the stops.

    ``y[0]`` must be in [0, 2 pi) and ``turns0`` the whole turns already removed from
    it; the stops are (orbit index, f_hi, f_lo) triples (``taylor.e_to_f``).  ``out``
    (shape (m, 6)) receives the state at each stop, the angle unwrapped (plus
    2 pi * turns) if ``unwrap`` else reduced to [0, 2 pi).  ``y`` is left at the last
    stop reached (reduced angle).  Returns (status, n_done, n_steps, turns).
    """
    e = p[0]
    beta = p[2]
    b3 = beta * beta * beta
    kw = -1.5 * p[1] / b3
    ome = 1.0 - e
    P = int(min(MAX_ORDER, max(MIN_ORDER, order)))
    n = P + 1
    if not (tol > 0.0 and tol < 1.0):
        return STATUS_STEP_UNDERFLOW, 0, 0, turns0

    # Taylor coefficients: th, w, T = dtheta/df, (Gr, Gi) = G, q, Q as in ``taylor``;
    # Cc = q Re(G); U_a, V_a, A_a = dU_a/df for the two tangent vectors.
    th, w, T, Gr, Gi, q, Q = state_arrays(n)
    Cc = np.zeros(n)
    U1 = np.zeros(n)
    V1 = np.zeros(n)
    A1 = np.zeros(n)
    U2 = np.zeros(n)
    V2 = np.zeros(n)
    A2 = np.zeros(n)
    C1, S1, C2, S2, inv, c2k, kwk = series_tables(e, kw, n)
    kvk = np.zeros(n + 1)
    for k in range(1, n + 1):
        kvk[k] = 2.0 * kw / k
    ip1 = 1.0 / (P - 1)
    ip = 1.0 / P
    lntol = math.log(tol)
    lnhmax = math.log(_HMAX)

    turns = turns0
    thr = y[0]
    whi = y[1]
    wlo = 0.0
    u1 = y[2]
    v1 = y[3]
    u2 = y[4]
    v2 = y[5]
    ncur = n0
    fcur = f0
    flo = f0lo
    steps = 0
    for i in range(ns_arr.size):
        ns = ns_arr[i]
        fs = fs_arr[i]
        fslo = fslo_arr[i]
        while True:
            dist = (ns - ncur) * _TWO_PI + (fs - fcur) + (fslo - flo)
            if dist <= 0.0:
                break
            if steps >= max_steps:
                y[0] = thr
                y[1] = whi + wlo
                y[2] = u1
                y[3] = v1
                y[4] = u2
                y[5] = v2
                return STATUS_MAX_STEPS, i, steps, turns
            q0, iq = geometry(fcur, e, ome, n, C1, S1, C2, S2, q, Q)
            # --- order 0 and the order-1 coefficients that need only order 0
            th[0] = thr
            w[0] = whi
            ph = 2.0 * thr - 2.0 * fcur - 2.0 * flo
            gr0 = math.cos(ph)
            gi0 = math.sin(ph)
            Gr[0] = gr0
            Gi[0] = gi0
            t0 = b3 * iq * whi + b3 * iq * wlo
            T[0] = t0
            th[1] = t0
            w[1] = kw * (gi0 * q0)
            t0m1 = t0 - 1.0
            cc0 = gr0 * q0
            Cc[0] = cc0
            U1[0] = u1
            V1[0] = v1
            U2[0] = u2
            V2[0] = v2
            a10 = b3 * v1 * iq
            a20 = b3 * v2 * iq
            A1[0] = a10
            A2[0] = a20
            U1[1] = a10
            U2[1] = a20
            V1[1] = 2.0 * kw * (cc0 * u1)
            V2[1] = 2.0 * kw * (cc0 * u2)
            for k in range(1, P):
                # Terms with old coefficients first (one loop, nine independent sums),
                # the terms with the newest coefficients last.
                Qk = Q[k]
                qk = q[k]
                sr = 0.0
                si = 0.0
                at = Qk * t0
                sa1 = Qk * a10
                sa2 = Qk * a20
                aw = gi0 * qk
                ac = gr0 * qk
                sv1 = 0.0
                sv2 = 0.0
                for m in range(1, k):
                    km = k - m
                    tm = T[m]
                    sr += tm * Gr[km - 1]
                    si += tm * Gi[km - 1]
                    Qm = Q[m]
                    at += Qm * T[km]
                    sa1 += Qm * A1[km]
                    sa2 += Qm * A2[km]
                    qkm = q[km]
                    aw += Gi[m] * qkm
                    ac += Gr[m] * qkm
                    cm = Cc[m]
                    sv1 += cm * U1[km]
                    sv2 += cm * U2[km]
                sr += t0m1 * Gr[k - 1]
                si += t0m1 * Gi[k - 1]
                gr = -c2k[k] * si
                gi = c2k[k] * sr
                Gr[k] = gr
                Gi[k] = gi
                aw += gi * q0
                ac += gr * q0
                w[k + 1] = kwk[k + 1] * aw
                Cc[k] = ac
                tk = (b3 * w[k] - at) * iq
                T[k] = tk
                th[k + 1] = tk * inv[k + 1]
                sv1 += cc0 * U1[k]
                sv2 += cc0 * U2[k]
                sv1 += ac * u1
                sv2 += ac * u2
                V1[k + 1] = kvk[k + 1] * sv1
                V2[k + 1] = kvk[k + 1] * sv2
                ak1 = (b3 * V1[k] - sa1) * iq
                ak2 = (b3 * V2[k] - sa2) * iq
                A1[k] = ak1
                A2[k] = ak2
                U1[k + 1] = ak1 * inv[k + 1]
                U2[k + 1] = ak2 * inv[k + 1]
            # --- step size: ``taylor``'s rule on the state's last two coefficients ...
            lh = state_step_log(th, w, P, whi, lntol, lnhmax, ip1, ip)
            # The same rule on each tangent vector, relative to its own size (see the
            # module docstring: with the state's rule alone the tangent error is
            # 10-1000 times the state's).  A zero vector has no relative error.
            n1 = max(abs(u1), abs(v1))
            n2 = max(abs(u2), abs(v2))
            i1 = 1.0 / n1 if n1 > 0.0 else 0.0
            i2 = 1.0 / n2 if n2 > 0.0 else 0.0
            f1 = max(max(abs(U1[P - 1]), abs(V1[P - 1])) * i1,
                     max(abs(U2[P - 1]), abs(V2[P - 1])) * i2)
            f2 = max(max(abs(U1[P]), abs(V1[P])) * i1, max(abs(U2[P]), abs(V2[P])) * i2)
            if f1 > 0.0:
                lh = min(lh, (lntol - ln_approx(f1)) * ip1)
            if f2 > 0.0:
                lh = min(lh, (lntol - ln_approx(f2)) * ip)
            h, land, status = land_step(lh, dist)
            if status != STATUS_OK:
                y[0] = thr
                y[1] = whi + wlo
                return status, i, steps, turns
            # --- Horner, odd and even parts in h^2 (independent chains)
            h2 = h * h
            k_odd = P if (P & 1) == 1 else P - 1
            k_even = P - 1 if (P & 1) == 1 else P
            th_o = th[k_odd]
            w_o = w[k_odd]
            u1_o = U1[k_odd]
            v1_o = V1[k_odd]
            u2_o = U2[k_odd]
            v2_o = V2[k_odd]
            for k in range(k_odd - 2, 0, -2):
                th_o = th_o * h2 + th[k]
                w_o = w_o * h2 + w[k]
                u1_o = u1_o * h2 + U1[k]
                v1_o = v1_o * h2 + V1[k]
                u2_o = u2_o * h2 + U2[k]
                v2_o = v2_o * h2 + V2[k]
            th_e = th[k_even]
            w_e = w[k_even]
            u1_e = U1[k_even]
            v1_e = V1[k_even]
            u2_e = U2[k_even]
            v2_e = V2[k_even]
            for k in range(k_even - 2, 1, -2):
                th_e = th_e * h2 + th[k]
                w_e = w_e * h2 + w[k]
                u1_e = u1_e * h2 + U1[k]
                v1_e = v1_e * h2 + V1[k]
                u2_e = u2_e * h2 + U2[k]
                v2_e = v2_e * h2 + V2[k]
            thr += h * (th_o + h * th_e)
            u1 += h * (u1_o + h * u1_e)
            v1 += h * (v1_o + h * v1_e)
            u2 += h * (u2_o + h * u2_e)
            v2 += h * (v2_o + h * v2_e)
            whi, wlo = two_sum(whi, wlo, h * (w_o + h * w_e))
            thr, turns = wrap_turns(thr, turns)
            steps += 1
            if not (math.isfinite(thr) and math.isfinite(whi) and math.isfinite(u1)
                    and math.isfinite(v1) and math.isfinite(u2) and math.isfinite(v2)):
                y[0] = thr
                y[1] = whi + wlo
                return STATUS_NONFINITE, i, steps, turns
            if land:
                ncur = ns
                fcur = fs
                flo = fslo
                break
            fcur, flo, ncur = advance_f(fcur, flo, ncur, h)
        out[i, 0] = thr + turns * _TWO_PI if unwrap else thr
        out[i, 1] = whi + wlo
        out[i, 2] = u1
        out[i, 3] = v1
        out[i, 4] = u2
        out[i, 5] = v2
    y[0] = thr
    y[1] = whi + wlo
    y[2] = u1
    y[3] = v1
    y[4] = u2
    y[5] = v2
    return STATUS_OK, ns_arr.size, steps, turns


@njit(cache=True, nogil=True)
def taylor_tangent_stops_order(y0, E0, E_stops, p, tol, order, max_steps, out):
    """Planar equation plus two tangent vectors from E0, recorded at stops in E.

    Parameters
    ----------
    y0 : ndarray, shape (6,)
        (theta [rad, any branch], w [n], U1, V1, U2, V2): the state and two tangent
        vectors in (dtheta [rad], dw [n]) coordinates.  Not modified.
    E0 : float
        Initial eccentric anomaly (rad).
    E_stops : ndarray, shape (m,)
        Increasing eccentric anomalies >= E0 (rad); the integrator lands on each.
    p : ndarray, shape (3,) or longer
        (e, sigma, sqrt(1 - e^2)); further entries are ignored.
    tol : float
        Tolerance of the step rule, relative to max(1, |w|), in (0, 1).
    order : int
        Taylor order, clamped to [taylor.MIN_ORDER, taylor.MAX_ORDER].
    max_steps : int
        Step budget for this call.
    out : ndarray, shape (m, 6)
        Receives (theta unwrapped, w, U1, V1, U2, V2) at each stop.

    Returns
    -------
    status, n_done, n_steps : int
        Status code (``core.dop853``), rows of ``out`` filled, steps taken.
    """
    lam = p[0] / (1.0 + p[2])
    y = y0.copy()
    turns = float(math.floor(y[0] / _TWO_PI))
    y[0] -= turns * _TWO_PI
    n0, f0, f0lo = e_to_f(E0, lam)
    m = E_stops.size
    ns = np.empty(m)
    fs = np.empty(m)
    fslo = np.empty(m)
    for i in range(m):
        ns[i], fs[i], fslo[i] = e_to_f(E_stops[i], lam)
    status, done, steps, _ = _integrate(y, turns, n0, f0, f0lo, ns, fs, fslo, p, tol, order,
                                        max_steps, out, True)
    return status, done, steps


@njit(cache=True, nogil=True)
def taylor_tangent_stops(y0, E0, E_stops, p, tol, max_steps, out):
    """``taylor_tangent_stops_order`` at the order ``taylor.default_order(tol)``."""
    return taylor_tangent_stops_order(y0, E0, E_stops, p, tol, default_order(tol),
                                      max_steps, out)


@njit(cache=True, nogil=True)
def taylor_tangent_orbit(y, p, tol, order, max_steps):
    """Advance (theta, w, U1, V1, U2, V2) by one orbit, aphelion to aphelion, in place.

    The orbit runs from f = -pi to f = pi exactly (the equation is 2 pi-periodic in
    f, so no orbit index or accumulated anomaly enters).

    Parameters
    ----------
    y : ndarray, shape (6,)
        State at an aphelion (theta in rad, any branch; w in n) and two tangent
        vectors in (dtheta, dw); on return the state one orbit later, theta reduced
        to [0, 2 pi).  On failure ``y`` holds the last state reached.
    p : ndarray, shape (3,) or longer
        (e, sigma, sqrt(1 - e^2)); further entries are ignored.
    tol : float
        Tolerance, in (0, 1).
    order : int
        Taylor order (clamped).
    max_steps : int
        Step budget for the orbit.

    Returns
    -------
    status, n_steps : int
    """
    y[0] -= _TWO_PI * math.floor(y[0] / _TWO_PI)
    ns = np.ones(1)
    fs = np.full(1, -_PI)
    fslo = np.zeros(1)
    out = np.empty((1, 6))
    status, done, steps, _ = _integrate(y, 0.0, 0.0, -_PI, 0.0, ns, fs, fslo, p, tol,
                                        order, max_steps, out, False)
    return status, steps


# Context array of ``orbit_step`` (float64, ``CTX_SIZE``):
#   0: E at the current aphelion (bookkeeping only: each orbit runs f = -pi .. pi)
#   1: tol     2: Taylor order     3: step budget per orbit     4: steps taken (summed)
CTX_SIZE = 5


@njit(cache=True, nogil=True)
def make_context(E0, tol, order, max_steps):
    """Context array of ``orbit_step``: shape (CTX_SIZE,), see the layout above."""
    ctx = np.zeros(CTX_SIZE)
    ctx[0] = E0
    ctx[1] = tol
    ctx[2] = order
    ctx[3] = max_steps
    return ctx


@njit(cache=True, nogil=True)
def orbit_step(k, y, p, ctx):
    """One orbit of the state and two tangent vectors: the step of ``core.tangent.make_gali2``.

    Same contract as ``core.tangent.planar_orbit_step``: ``y`` = (theta, w, U1, V1, U2, V2)
    at an aphelion, advanced in place to the next one, theta reduced to [0, 2 pi),
    tangent vectors in (dtheta, dw).  ``k`` (the orbit number) is not used; ``ctx``
    is a ``make_context`` array (its step counter is incremented).

    Returns
    -------
    int
        Status code (``core.dop853``).
    """
    status, steps = taylor_tangent_orbit(y, p, ctx[1], int(ctx[2]), int(ctx[3]))
    ctx[4] += steps
    if status == STATUS_OK:
        ctx[0] += _TWO_PI
    return status
