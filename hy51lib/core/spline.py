"""Tensor cubic B-splines of the fast map's tables: weights, prefilter, packed evaluation.

The *prefilter* (B-spline coefficients from node values: an FFT in the periodic phase,
a banded not-a-knot solve in w) runs once per table; ``eval_packed`` evaluates both
interpolated functions (dω, δφ) of a packed table at one point; ``fill_row`` and
``direct_many`` sample the one-orbit map by direct integration (``core.planar.one_orbit``).
The layout of a packed table is documented in ``hy51lib.tables.Table``.
"""
import math

import numpy as np
from numba import njit

from .planar import one_orbit

#: Step budget of one sampled orbit (far above what any orbit of the tables needs).
MAX_STEPS_PER_SAMPLE = 20_000_000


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
    """dω and δφ at (w, j π / n_phi), j < n_phi, by direct integration; worst status."""
    worst = 0
    for j in range(n_phi):
        phi = math.pi * j / n_phi
        th0 = phi - math.pi * w
        th0 -= math.pi * math.floor(th0 / math.pi)      # same orientation, bounded number
        th1, w1, st = one_orbit(th0, w, p, rtol, atol, MAX_STEPS_PER_SAMPLE)
        if st != 0:
            worst = st
        dw[j] = w1 - w
        dphi[j] = th1 - th0 - math.pi * (w + w1)
    return worst


@njit(cache=True, nogil=True)
def direct_many(ws, phis, p, rtol, atol, dw, dphi):
    worst = 0
    for i in range(ws.size):
        th0 = phis[i] - math.pi * ws[i]
        th0 -= math.pi * math.floor(th0 / math.pi)
        th1, w1, st = one_orbit(th0, ws[i], p, rtol, atol, MAX_STEPS_PER_SAMPLE)
        if st != 0:
            worst = st
        dw[i] = w1 - ws[i]
        dphi[i] = th1 - th0 - math.pi * (ws[i] + w1)
    return worst


# Packed table layout (one float64 array, so that kernels take a single argument):
#   tab[0] = number of bands; band b's header starts at h = 1 + HEADER * b:
#   tab[h + 0..9] = w0, 1/h_w, n_phi/π, n_w, n_phi, offset of its coefficients in tab,
#                   row length 2 (n_phi + 3), blend start a, blend end b, 1/(b − a)
#   (a = b = +inf for the last band).  Coefficient (r, q, c) of a band — r: c_{r−1} in
#   w, q: c_{q−1} in φ with periodic padding, c: 0 = dω, 1 = δφ — is
#   tab[offset + r·row + 2q + c].
HEADER = 16


@njit(cache=True, nogil=True)
def eval_packed(tab, w, phi):
    """(dω, δφ) at ``w`` (inside the table: the caller checks) and φ ∈ [0, π).

    The reference implementation of the interpolant.  ``hy51lib.fastmap`` carries an
    identical copy of this arithmetic inside its loop kernel (numba passes arrays into
    inlined helpers with reference counting, which would cost more than the
    evaluation); ``tests/test_fastmap.py`` checks the two agree bit for bit.

    Between bands k and k + 1 (overlap (a, b)) the two cubic B-splines are mixed with
    the quintic smoothstep g(x) = x³(10 − 15x + 6x²), x = (w − a)/(b − a), whose
    first and second derivatives vanish at both ends, so the table is C².
    """
    h = 1
    while w >= tab[h + 8]:
        h += HEADER
    d0 = 0.0
    p0 = 0.0
    g = 0.0
    wt = 1.0
    while True:
        u = (w - tab[h]) * tab[h + 1]
        i = int(u)                      # u >= 0 inside the band: truncation = floor
        nw2 = int(tab[h + 3]) - 2
        if i > nw2:
            i = nw2
        elif i < 0:
            i = 0
        t = u - i
        v = phi * tab[h + 2]
        j = int(v)
        nphi = int(tab[h + 4])
        if j >= nphi:
            j = nphi - 1
        s = v - j
        a0, a1, a2, a3 = bspline_weights(t)
        b0, b1, b2, b3 = bspline_weights(s)
        row = int(tab[h + 6])
        k = int(tab[h + 5]) + i * row + 2 * j
        c00 = b0 * tab[k] + b1 * tab[k + 2] + b2 * tab[k + 4] + b3 * tab[k + 6]
        c01 = b0 * tab[k + 1] + b1 * tab[k + 3] + b2 * tab[k + 5] + b3 * tab[k + 7]
        k += row
        c10 = b0 * tab[k] + b1 * tab[k + 2] + b2 * tab[k + 4] + b3 * tab[k + 6]
        c11 = b0 * tab[k + 1] + b1 * tab[k + 3] + b2 * tab[k + 5] + b3 * tab[k + 7]
        k += row
        c20 = b0 * tab[k] + b1 * tab[k + 2] + b2 * tab[k + 4] + b3 * tab[k + 6]
        c21 = b0 * tab[k + 1] + b1 * tab[k + 3] + b2 * tab[k + 5] + b3 * tab[k + 7]
        k += row
        c30 = b0 * tab[k] + b1 * tab[k + 2] + b2 * tab[k + 4] + b3 * tab[k + 6]
        c31 = b0 * tab[k + 1] + b1 * tab[k + 3] + b2 * tab[k + 5] + b3 * tab[k + 7]
        d0 += wt * (a0 * c00 + a1 * c10 + a2 * c20 + a3 * c30)
        p0 += wt * (a0 * c01 + a1 * c11 + a2 * c21 + a3 * c31)
        if g > 0.0 or not w > tab[h + 7]:
            break
        # inside the overlap with the next band: mix in its interpolant
        x = (w - tab[h + 7]) * tab[h + 9]
        g = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
        d0 *= 1.0 - g
        p0 *= 1.0 - g
        wt = g
        h += HEADER
    return d0, p0


@njit(cache=True, nogil=True)
def eval_many(tab, wmin, wmax, ws, phis, dw, dphi):
    for i in range(ws.size):
        w = ws[i]
        if not (w >= wmin and w <= wmax) or not math.isfinite(phis[i]):
            dw[i] = np.nan
            dphi[i] = np.nan
            continue
        ph = phis[i] - math.pi * np.floor(phis[i] * (1.0 / math.pi))
        if ph >= math.pi or ph < 0.0:
            ph = 0.0
        dw[i], dphi[i] = eval_packed(tab, w, ph)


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
