"""Tensor cubic B-splines of the fast map's tables: weights, prefilter, packed evaluation.

The *prefilter* (B-spline coefficients from node values: an FFT in the periodic phase,
a banded not-a-knot solve in w) runs once per table; ``eval_packed`` evaluates both
interpolated functions (dω, δφ) of a packed table at one point, and is the step of the
B-spline map's walker (``bspline_walk``, ``core.walker``); ``fill_row`` and
``direct_many`` sample the one-orbit map by direct integration (``core.planar.sample``).
The layout of a packed table is documented below (``HEADER``).
"""
import math

import numpy as np
from numba import njit

from ._llvm import prefetch
from .detector import reduce_pi
from .planar import sample
from .walker import advance, make_replay, make_walker

@njit(inline="always", nogil=True)
def bspline_weights(t):
    """Uniform cubic B-spline weights at fraction ``t`` in [0, 1) of a cell (they sum to 1).

    Written out (not a loop) because the fast map evaluates 2 x 4 of them per orbit;
    ``inline="always"`` puts them into the caller's IR, so sharing costs nothing.
    """
    t2 = t * t
    t3 = t2 * t
    mt = 1.0 - t
    w0 = mt * mt * mt * (1.0 / 6.0)
    w3 = t3 * (1.0 / 6.0)
    w1 = 0.5 * t3 - t2 + (2.0 / 3.0)
    w2 = 1.0 - w0 - w1 - w3
    return w0, w1, w2, w3


@njit(cache=True, nogil=True)
def fill_row(w, n_phi, p, rtol, atol, dw, dphi):
    """dω and δφ at (w, j π / n_phi), j < n_phi, by direct integration
    (``planar.sample``); worst status."""
    worst = 0
    for j in range(n_phi):
        dw[j], dphi[j], st = sample(math.pi * j / n_phi, w, p, rtol, atol)
        if st != 0:
            worst = st
    return worst


@njit(cache=True, nogil=True)
def direct_many(ws, phis, p, rtol, atol, dw, dphi):
    """dω and δφ at the points (ws[i], phis[i]) by direct integration; worst status."""
    worst = 0
    for i in range(ws.size):
        dw[i], dphi[i], st = sample(phis[i], ws[i], p, rtol, atol)
        if st != 0:
            worst = st
    return worst


# Packed table layout (one float64 array, so that kernels take a single argument):
#   tab[0] = number of bands; band b's header starts at h = 1 + HEADER * b:
#   tab[h + 0..9] = w0, 1/h_w, n_phi/π, n_w, n_phi, offset of its coefficients in tab,
#                   row length 2 (n_phi + 3), blend start a, blend end b, 1/(b − a)
#   (a = b = +inf for the last band).  Coefficient (r, q, c) of a band — r: c_{r−1} in
#   w, q: c_{q−1} in φ with periodic padding, c: 0 = dω, 1 = δφ — is
#   tab[offset + r·row + 2q + c].  The integer entries are repeated in an int64 array
#   ``itab`` of the header's size: itab[h + 3] = n_w − 2, [h + 4] = n_phi,
#   [h + 5] = offset, [h + 6] = row.
HEADER = 16

# Unsigned constants for index arithmetic in the evaluation (uint64 + uint64 stays
# uint64: numba then emits no negative-index wraparound code for its ~40 array reads).
_U1, _U2, _U3, _U4, _U5, _U6, _U7, _U8, _U9 = (np.uint64(q) for q in range(1, 10))
_UH = np.uint64(HEADER)


@njit(nogil=True, inline="always")
def _band_of(tab, w):
    """Header offset of the band holding ``w`` (the first of a blend zone)."""
    h = _U1
    while w >= tab[h + _U8]:
        h += _UH
    return h


@njit(nogil=True, inline="always")
def _cell(tab, itab, h, w, phi):
    """Fractions t, s of (w, φ) in its cell of band ``h`` and the offset of the cell's
    first coefficient."""
    u = (w - tab[h]) * tab[h + _U1]
    i = min(max(int(u), 0), itab[h + _U3])
    v = phi * tab[h + _U2]
    j = min(int(v), itab[h + _U4] - 1)
    return u - i, v - j, np.uint64(itab[h + _U5] + i * itab[h + _U6] + 2 * j)


@njit(cache=True, nogil=True, inline="always")
def eval_packed(tab, itab, w, phi):
    """(dω, δφ) of a packed table at ``w`` (inside the table: the caller checks) and
    φ ∈ [0, π): the one evaluation of the B-spline map (walker step, Newton seed of the
    area-preserving map, ``eval_many``).

    Between bands k and k + 1 (overlap (a, b)) the two cubic B-splines are mixed with
    the quintic smoothstep g(x) = x³(10 − 15x + 6x²), x = (w − a)/(b − a), whose
    first and second derivatives vanish at both ends, so the table is C².
    """
    h = _band_of(tab, w)
    d0 = 0.0
    p0 = 0.0
    g = 0.0
    wt = 1.0
    while True:
        t, s, k = _cell(tab, itab, h, w, phi)
        a0, a1, a2, a3 = bspline_weights(t)
        b0, b1, b2, b3 = bspline_weights(s)
        row = np.uint64(itab[h + _U6])
        c00 = b0 * tab[k] + b1 * tab[k + _U2] + b2 * tab[k + _U4] + b3 * tab[k + _U6]
        c01 = b0 * tab[k + _U1] + b1 * tab[k + _U3] + b2 * tab[k + _U5] + b3 * tab[k + _U7]
        k += row
        c10 = b0 * tab[k] + b1 * tab[k + _U2] + b2 * tab[k + _U4] + b3 * tab[k + _U6]
        c11 = b0 * tab[k + _U1] + b1 * tab[k + _U3] + b2 * tab[k + _U5] + b3 * tab[k + _U7]
        k += row
        c20 = b0 * tab[k] + b1 * tab[k + _U2] + b2 * tab[k + _U4] + b3 * tab[k + _U6]
        c21 = b0 * tab[k + _U1] + b1 * tab[k + _U3] + b2 * tab[k + _U5] + b3 * tab[k + _U7]
        k += row
        c30 = b0 * tab[k] + b1 * tab[k + _U2] + b2 * tab[k + _U4] + b3 * tab[k + _U6]
        c31 = b0 * tab[k + _U1] + b1 * tab[k + _U3] + b2 * tab[k + _U5] + b3 * tab[k + _U7]
        d0 += wt * (a0 * c00 + a1 * c10 + a2 * c20 + a3 * c30)
        p0 += wt * (a0 * c01 + a1 * c11 + a2 * c21 + a3 * c31)
        if g > 0.0 or not w > tab[h + _U7]:
            break
        # inside the overlap with the next band: mix in its interpolant
        x = (w - tab[h + _U7]) * tab[h + _U9]
        g = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
        d0 *= 1.0 - g
        p0 *= 1.0 - g
        wt = g
        h += _UH
    return d0, p0


@njit(cache=True, nogil=True, inline="always")
def bspline_step(args, phi, w):
    """One orbit of the B-spline map from (φ, w) inside the table (``walker`` protocol;
    ``args`` = (tab, itab)): (φ', w', θ' − θ, 0)."""
    tab, itab = args
    d0, p0 = eval_packed(tab, itab, w, phi)
    ph1, w1, dth = advance(phi, w, d0, p0)
    return ph1, w1, dth, 0


@njit(cache=True, nogil=True, inline="always")
def prefetch_cell(tab, itab, w, phi):
    """Ask for the 4 coefficient rows of the cell of (w, φ) (first band of a blend zone;
    both functions: 8 doubles from the row's first, two cache lines at most): in the
    chaotic zone each orbit lands in a new cell of a table larger than the L2 cache."""
    h = _band_of(tab, w)
    _, _, k = _cell(tab, itab, h, w, phi)
    row = np.uint64(itab[h + _U6])
    for _ in range(4):
        prefetch(tab, k)
        prefetch(tab, k + _U7)
        k += row


@njit(cache=True, nogil=True, inline="always")
def bspline_prefetch(args, phi, w):
    """``prefetch_cell`` of the B-spline map's next step (``walker`` protocol)."""
    tab, itab = args
    prefetch_cell(tab, itab, w, phi)


#: The B-spline map's walker and reference replay (``walker.make_walker``).
bspline_walk = make_walker(bspline_step, bspline_prefetch, name="walk_bspline")
bspline_replay = make_replay(bspline_step, name="replay_bspline")


@njit(cache=True, nogil=True)
def eval_many(tab, itab, wmin, wmax, ws, phis, dw, dphi):
    for i in range(ws.size):
        w = ws[i]
        if not (w >= wmin and w <= wmax) or not math.isfinite(phis[i]):
            dw[i] = np.nan
            dphi[i] = np.nan
            continue
        dw[i], dphi[i] = eval_packed(tab, itab, w, reduce_pi(phis[i]))


def prefilter_phi(y):
    """Periodic cubic B-spline coefficients along axis 1 (nodes j π / n)."""
    n = y.shape[1]
    k = np.arange(n // 2 + 1)
    denom = (4.0 + 2.0 * np.cos(2.0 * math.pi * k / n)) / 6.0
    return np.fft.irfft(np.fft.rfft(y, axis=1) / denom, n=n, axis=1)


def prefilter_omega(y):
    """Not-a-knot cubic B-spline coefficients c_{-1} … c_{n} along axis 0 (n nodes)."""
    from scipy.linalg import solve_banded
    n = y.shape[0]
    m = n + 2
    # Banded storage with 4 sub- and 4 super-diagonals: ab[4 + r - c, c] = A[r, c].
    ab = np.zeros((9, m))

    def put(r, c, v):
        ab[4 + r - c, c] = v

    for c, v in enumerate((1.0, -4.0, 6.0, -4.0, 1.0)):   # 4th difference = 0 (not-a-knot)
        put(0, c, v)
        put(m - 1, m - 5 + c, v)
    for r in range(1, m - 1):
        put(r, r - 1, 1.0 / 6.0)
        put(r, r, 4.0 / 6.0)
        put(r, r + 1, 1.0 / 6.0)
    rhs = np.zeros((m,) + y.shape[1:])
    rhs[1:-1] = y
    return solve_banded((4, 4), ab, rhs)


def coefficients(dw, dphi):
    """Kernel coefficient block (n_w + 2, n_phi + 3, 2) of one band."""
    out = []
    for y in (dw, dphi):
        c = prefilter_omega(prefilter_phi(np.asarray(y, dtype=np.float64)))
        c = np.concatenate([c[:, -1:], c, c[:, :2]], axis=1)   # periodic padding
        out.append(c)
    return np.ascontiguousarray(np.stack(out, axis=-1))
