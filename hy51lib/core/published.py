"""The published map's kernels: FITPACK bicubic evaluation and its walker.

A numba port of FITPACK's ``fpbisp``/``fpbspl`` (the evaluation behind scipy's
``RectBivariateSpline`` and Julia's Dierckx ``Spline2D``): the same knot-interval
search, edge clamping and de Boor recurrence; ``fitpack_step`` is one orbit of the
authors' map, walked by ``core.walker`` (``fitpack_walk``, ``fitpack_replay``).  Pure
numba functions; the validated API is ``hy51lib.published``.
"""
import numpy as np
from numba import njit

from ._llvm import prefetch
from .walker import advance, make_replay, make_walker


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
def fitpack_step(args, phi, w):
    """One orbit of the published map from (φ, w) inside the table (``walker``
    protocol; ``args`` = ``PublishedTable.kernel_args[:8]``): (φ', w', θ' − θ, 0)."""
    cc, tx, ty, rx, ry, nky1, ihx, ihy = args
    d, p = eval_at(cc, tx, ty, rx, ry, nky1, locate(tx, w, ihx), locate(ty, phi, ihy), w, phi)
    ph1, w1, dth = advance(phi, w, d, p)
    return ph1, w1, dth, 0


@njit(cache=True, nogil=True, inline="always")
def fitpack_prefetch(args, phi, w):
    """Ask for the 4 coefficient rows (both functions) and the knot reciprocals of the
    cell the next step from (φ, w) reads (``walker`` protocol)."""
    cc, tx, ty, rx, ry, nky1, ihx, ihy = args
    ix = locate(tx, w, ihx)
    kq = 2 * ((ix - 3) * nky1 + (locate(ty, phi, ihy) - 3))
    for _ in range(4):
        prefetch(cc, kq)
        prefetch(cc, kq + 7)
        kq += 2 * nky1
    prefetch(rx, 8 * ix)


#: The published map's walker and reference replay (``walker.make_walker``).
fitpack_walk = make_walker(fitpack_step, fitpack_prefetch, name="walk_published")
fitpack_replay = make_replay(fitpack_step, name="replay_published")
