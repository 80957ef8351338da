"""The published map's kernels: FITPACK bicubic evaluation and its walker.

A numba port of FITPACK's ``fpbisp``/``fpbspl`` (the evaluation behind scipy's
``RectBivariateSpline`` and Julia's Dierckx ``Spline2D``): the same knot-interval
search, edge clamping and de Boor recurrence; ``fitpack_step`` is one orbit of the
authors' map, ``fitpack_run_lanes`` the interleaved walker with the capture detector of
``core.tuplemap``.  Pure numba functions; the validated API is ``hy51lib.published``.
"""
import math

import numpy as np
from numba import njit

from ._llvm import prefetch
from .tuplemap import (REASON_CAPTURED, REASON_LEFT_TABLE, REASON_MAX_ORBITS, capture_update,
                       finish_trial, next_trial)

_INV_PI = 1.0 / math.pi


@njit(cache=True, nogil=True, inline="always")
def locate(t, x, ih):
    """The knot interval of FITPACK ``fpbisp``: the largest l in [3, len(t) − 5]
    (0-based) with t[l] <= x, for x in [t[3], t[len(t) − 4]].

    FITPACK finds it by a linear search from the left; on the (uniform) published
    grid a guess from ``(x − t[3]) ih`` (``ih`` = 1 / node step) lands within one
    interval and the two loops finish the same search, so the result is identical.
    """
    lo = 3
    hi = t.size - 5
    g = int((x - t[3]) * ih) + 2       # node interval j -> knot interval j + 2 (j >= 2)
    if g < lo:
        g = lo
    if g > hi:
        g = hi
    while g < hi and t[g + 1] <= x:
        g += 1
    while g > lo and t[g] > x:
        g -= 1
    return g


def reciprocals(t):
    """The six knot-difference reciprocals of the cubic Cox–de Boor recursion of each
    knot interval l (0-based) at ``8 l … 8 l + 5`` (intervals 3 … len(t) − 5 used;
    8 slots, so that one interval's are one cache line), shape (8 len(t),).

    FITPACK's ``fpbspl`` divides by these knot differences at every evaluation; they
    do not depend on the argument, so the walker multiplies by their reciprocals (six
    divisions fewer per variable and orbit; the values change by an ulp or so).  For
    l in [3, len(t) − 5] none of the differences is zero (the only repeated knots are
    the 4-fold ends), so FITPACK's test for coincident knots never fires."""
    t = np.asarray(t, dtype=np.float64)
    R = np.zeros((t.size, 8))
    for l in range(3, t.size - 4):
        R[l, :6] = 1.0 / np.array([t[l + 1] - t[l], t[l + 1] - t[l - 1], t[l + 2] - t[l],
                                   t[l + 1] - t[l - 2], t[l + 2] - t[l - 1], t[l + 3] - t[l]])
    return R.ravel()


@njit(cache=True, nogil=True, inline="always")
def bspl3(t, R, l, x):
    """The four non-zero cubic B-splines at x on knot interval l (0-based): FITPACK
    ``fpbspl`` for k = 3 unrolled, in its order of operations, with the divisions by
    knot differences replaced by products with their reciprocals ``R[l]``."""
    tl2 = t[l - 2]
    tl1 = t[l - 1]
    t0 = t[l]
    tp1 = t[l + 1]
    tp2 = t[l + 2]
    tp3 = t[l + 3]
    # j = 1
    f = R[8 * l + 0]
    h0 = f * (tp1 - x)
    h1 = f * (x - t0)
    # j = 2
    f = h0 * R[8 * l + 1]
    g0 = f * (tp1 - x)
    g1 = f * (x - tl1)
    f = h1 * R[8 * l + 2]
    g1 = g1 + f * (tp2 - x)
    g2 = f * (x - t0)
    # j = 3
    f = g0 * R[8 * l + 3]
    b0 = f * (tp1 - x)
    b1 = f * (x - tl2)
    f = g1 * R[8 * l + 4]
    b1 = b1 + f * (tp2 - x)
    b2 = f * (x - tl1)
    f = g2 * R[8 * l + 5]
    b2 = b2 + f * (tp3 - x)
    b3 = f * (x - t0)
    return b0, b1, b2, b3


@njit(cache=True, nogil=True, inline="always")
def eval_at(cc, tx, ty, rx, ry, nky1, lx, ly, w, phi):
    """(dω, δφ) at (w, φ) on knot intervals (lx, ly): FITPACK ``fpbisp``'s sum
    Σ_i Σ_j c_ij hx_i hy_j for both functions, contracted over φ first for each of the
    four ω rows (four independent short chains instead of FITPACK's one chain of 16
    additions: the order of the sum differs, its value by an ulp or so)."""
    a0, a1, a2, a3 = bspl3(tx, rx, lx, w)
    b0, b1, b2, b3 = bspl3(ty, ry, ly, phi)
    k = 2 * ((lx - 3) * nky1 + (ly - 3))
    row = 2 * nky1
    d0 = (cc[k] * b0 + cc[k + 2] * b1) + (cc[k + 4] * b2 + cc[k + 6] * b3)
    p0 = (cc[k + 1] * b0 + cc[k + 3] * b1) + (cc[k + 5] * b2 + cc[k + 7] * b3)
    k += row
    d1 = (cc[k] * b0 + cc[k + 2] * b1) + (cc[k + 4] * b2 + cc[k + 6] * b3)
    p1 = (cc[k + 1] * b0 + cc[k + 3] * b1) + (cc[k + 5] * b2 + cc[k + 7] * b3)
    k += row
    d2 = (cc[k] * b0 + cc[k + 2] * b1) + (cc[k + 4] * b2 + cc[k + 6] * b3)
    p2 = (cc[k + 1] * b0 + cc[k + 3] * b1) + (cc[k + 5] * b2 + cc[k + 7] * b3)
    k += row
    d3 = (cc[k] * b0 + cc[k + 2] * b1) + (cc[k + 4] * b2 + cc[k + 6] * b3)
    p3 = (cc[k + 1] * b0 + cc[k + 3] * b1) + (cc[k + 5] * b2 + cc[k + 7] * b3)
    return (a0 * d0 + a1 * d1) + (a2 * d2 + a3 * d3), (a0 * p0 + a1 * p1) + (a2 * p2 + a3 * p3)


@njit(cache=True, nogil=True)
def spline_eval(cc, tx, ty, rx, ry, nky1, ihx, ihy, w, phi):
    """(dω, δφ) at one point with FITPACK ``fpbisp`` semantics, including its edges:
    an argument outside the knot range is clamped to the end knot (the published
    map's behaviour, which the walkers here never rely on).  Arguments as in
    ``PublishedTable.kernel_args``."""
    tb = tx[3]
    te = tx[tx.size - 4]
    x = min(max(w, tb), te)
    tb = ty[3]
    te = ty[ty.size - 4]
    y = min(max(phi, tb), te)
    return eval_at(cc, tx, ty, rx, ry, nky1, locate(tx, x, ihx), locate(ty, y, ihy), x, y)


@njit(cache=True, nogil=True)
def spline_many(cc, tx, ty, rx, ry, nky1, ihx, ihy, ws, phis, dw, dphi):
    for i in range(ws.size):
        dw[i], dphi[i] = spline_eval(cc, tx, ty, rx, ry, nky1, ihx, ihy, ws[i], phis[i])


@njit(cache=True, nogil=True, inline="always")
def reduce_pi(x):
    """x mod π in [0, π) (floor form; see the module notes)."""
    x -= math.pi * np.floor(x * _INV_PI)
    if x >= math.pi or x < 0.0:
        x = 0.0
    return x


@njit(cache=True, nogil=True)
def fitpack_step(cc, tx, ty, rx, ry, nky1, ihx, ihy, phi, w):
    """One orbit of the published map from (φ, w) inside the table: (φ', w', θ' − θ).
    The reference step: the walker's hot loop does the same operations (checked bit
    for bit by every ``walk_many``)."""
    d, p = eval_at(cc, tx, ty, rx, ry, nky1, locate(tx, w, ihx), locate(ty, phi, ihy), w, phi)
    w1 = w + d
    dth = math.pi * (w + w1) + p
    ph1 = reduce_pi(phi + 2.0 * math.pi * w1 + p)
    return ph1, w1, dth


@njit(cache=True, nogil=True)
def fitpack_iterate(cc, tx, ty, rx, ry, nky1, ihx, ihy, wmin, wmax, phi, w, n, out_ph, out_w, out_dth):
    """``n`` orbits of ``fitpack_step``; states 0 … m in out_ph/out_w, rotations in out_dth.
    Stops early (returns m < n) when ω leaves [wmin, wmax]."""
    out_ph[0] = phi
    out_w[0] = w
    for k in range(n):
        phi, w, dth = fitpack_step(cc, tx, ty, rx, ry, nky1, ihx, ihy, phi, w)
        out_dth[k] = dth
        out_ph[k + 1] = phi
        out_w[k + 1] = w
        if not (w >= wmin and w <= wmax):
            return k + 1
    return n


@njit(cache=True, nogil=True)
def fitpack_record(cc, tx, ty, rx, ry, nky1, ihx, ihy, wmin, wmax, phi, w, n, start, stride,
                   rec_ph, rec_w):
    """``n`` orbits of ``fitpack_step`` from (φ, w), recording φ and ω of the states
    ``start + j·stride`` (state 0 is the initial one) in ``rec_ph`` / ``rec_w`` until
    they are full.  Stops after the first state outside [wmin, wmax].

    Returns
    -------
    m, k : int
        States recorded; orbits run.
    left : bool
        Whether state k lies outside the table (the walk stopped there).
    """
    m = 0
    n_rec = rec_ph.size
    nxt = start
    if n_rec > 0 and start == 0:
        rec_ph[0] = phi
        rec_w[0] = w
        m = 1
        nxt = stride
    for k in range(1, n + 1):
        phi, w, _ = fitpack_step(cc, tx, ty, rx, ry, nky1, ihx, ihy, phi, w)
        if k == nxt and m < n_rec:
            rec_ph[m] = phi
            rec_w[m] = w
            m += 1
            nxt += stride
        if not (w >= wmin and w <= wmax):
            return m, k, True
    return m, n, False


@njit(cache=True, nogil=True)
def fitpack_replay(cc, tx, ty, rx, ry, nky1, ihx, ihy, phi, w, n, ring_ph, ring_w, ring_dth):
    """Run ``n`` orbits of ``fitpack_step`` from (φ, w) and keep the last m + 1 states
    (m = min(n, K − 1), K = ring size) with the rotations between them.  Returns m."""
    K = ring_ph.size
    m = min(n, K - 1)
    q = 0
    if n - m == 0:
        ring_ph[0] = phi
        ring_w[0] = w
        q = 1
    for k in range(n):
        phi, w, dth = fitpack_step(cc, tx, ty, rx, ry, nky1, ihx, ihy, phi, w)
        if k + 1 >= n - m:
            if q > 0:
                ring_dth[q - 1] = dth
            ring_ph[q] = phi
            ring_w[q] = w
            q += 1
    return m


@njit(nogil=True, inline="always")
def _fp_start(l, tr, ph, w, tx, ty, ihx, ihy, tr_, lph, lw, lc, lmn, lmx, lon, lk, lsk, lx, ly,
              sa, pa):
    """Lane ``l`` takes trial ``tr`` from (φ0, ω0) = (``ph``, ``w``), with its knot cells."""
    tr_[l] = tr
    lph[l] = ph
    lw[l] = w
    lc[l] = w
    lmn[l] = w
    lmx[l] = w
    lon[l] = 0
    lk[l] = 0
    lsk[l] = 0
    lx[l] = locate(tx, w, ihx)
    ly[l] = locate(ty, ph, ihy)
    sa[l, 0] = ph
    sa[l, 1] = w
    pa[l, 0] = ph
    pa[l, 1] = w


@njit(cache=True, nogil=True)
def fitpack_run_lanes(cc, tx, ty, rx, ry, nky1, ihx, ihy, wmin, wmax, ph0, w0, max_orbits, band, rate,
               quiet, n_lanes, keep, snap, out_i, out_f):
    """Walk trials 0 … n − 1 through the published map, ``n_lanes`` interleaved.

    A single walk is a serial chain (latency-bound); independent walks in the same
    loop let the core overlap them, and the next orbit's coefficient rows are
    prefetched as soon as a lane's new state is known.  Every lane runs the same
    arithmetic, so a trial's trajectory does not depend on the lanes or neighbours.

    Parameters
    ----------
    cc, tx, ty, rx, ry, nky1, ihx, ihy, wmin, wmax : ``PublishedTable.kernel_args``.
    ph0, w0 : (n,) initial φ ∈ [0, π) and ω (units of n).
    max_orbits, band, rate, quiet : orbits at most; capture detector (n, n/orbit, orbits).
    n_lanes, keep : walks interleaved; orbits between snapshots.
    snap : (n, 3) out: φ, ω and orbit of the replay start of each trial.
    out_i : (n, 3) out: orbits run, reason, capture onset (−1).
    out_f : (n, 4) out: ω min, ω max, final φ, final ω.
    """
    n = ph0.size
    L = min(n_lanes, n)
    tr_ = np.full(L, -1, dtype=np.int64)
    lph = np.zeros(L)
    lw = np.zeros(L)
    lc = np.zeros(L)
    lmn = np.zeros(L)
    lmx = np.zeros(L)
    lon = np.zeros(L, dtype=np.int64)
    lk = np.zeros(L, dtype=np.int64)
    lsk = np.zeros(L, dtype=np.int64)
    lx = np.zeros(L, dtype=np.int64)
    ly = np.zeros(L, dtype=np.int64)
    sa = np.zeros((L, 2))
    pa = np.zeros((L, 2))
    row = 2 * nky1
    nxt = 0
    active = 0
    for l in range(L):
        tr, nxt = next_trial(nxt, ph0, w0, wmin, wmax, out_f, out_i, snap)
        if tr >= 0:
            _fp_start(l, tr, ph0[tr], w0[tr], tx, ty, ihx, ihy, tr_, lph, lw, lc, lmn, lmx, lon,
                      lk, lsk, lx, ly, sa, pa)
            active += 1
    while active > 0:
        for l in range(L):
            tr = tr_[l]
            if tr < 0:
                continue
            phi = lph[l]
            w = lw[l]
            d, p = eval_at(cc, tx, ty, rx, ry, nky1, lx[l], ly[l], w, phi)
            w1 = w + d
            ph1 = reduce_pi(phi + 2.0 * math.pi * w1 + p)
            inside = (w1 >= wmin) & (w1 <= wmax)
            if inside:
                ix = locate(tx, w1, ihx)
                iy = locate(ty, ph1, ihy)
                lx[l] = ix
                ly[l] = iy
                kq = 2 * ((ix - 3) * nky1 + (iy - 3))
                for _ in range(4):
                    prefetch(cc, kq)
                    prefetch(cc, kq + 7)
                    kq += row
                prefetch(rx, 8 * ix)
            kk = lk[l] + 1
            lk[l] = kk
            lph[l] = ph1
            lw[l] = w1
            lmn[l] = min(lmn[l], w1)
            lmx[l] = max(lmx[l], w1)
            if kk == lsk[l] + keep:
                pa[l, 0] = sa[l, 0]
                pa[l, 1] = sa[l, 1]
                sa[l, 0] = ph1
                sa[l, 1] = w1
                lsk[l] = kk
            c, on, cap = capture_update(lc[l], lon[l], kk, w1, band, rate, quiet)
            lc[l] = c
            lon[l] = on
            if inside & (not cap) & (kk < max_orbits):
                continue
            reason = (REASON_LEFT_TABLE if not inside else
                      (REASON_CAPTURED if cap else REASON_MAX_ORBITS))
            finish_trial(tr, kk, reason, on, lmn[l], lmx[l], ph1, w1, pa[l, 0], pa[l, 1], lsk[l],
                         keep, out_i, out_f, snap)
            tr_[l] = -1
            active -= 1
            tr, nxt = next_trial(nxt, ph0, w0, wmin, wmax, out_f, out_i, snap)
            if tr >= 0:
                _fp_start(l, tr, ph0[tr], w0[tr], tx, ty, ihx, ihy, tr_, lph, lw, lc, lmn, lmx, lon,
                          lk, lsk, lx, ly, sa, pa)
                active += 1
