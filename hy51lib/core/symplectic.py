"""Kernels of the area-preserving fast map: a mixed-variable generating function G(φ, w′).

One orbit is S₂∘R∘S₁ with S₁, S₂ the exact free half-rotations (shears) and R generated
by F(φ, P) = φP + G(φ, P), P = w′: w = P + G_φ(φ, P), ψ = φ + G_P(φ, P); det J = 1 for
any smooth G.  G is a tensor B-spline (quintic, periodic in φ; cubic in P) fitted by
least squares to the table's samples (``gf_assemble``, ``gf_penalty``, ``gf_chol_solve``);
each step solves w = P + G_φ(φ, P) for P by Chebyshev's method seeded by the table
(``gf_sym_step``); ``gf_step`` is walked by ``core.walker``
(``gf_walk``, ``gf_replay``).  Pure numba functions; the validated API is
``hy51lib.symplectic``.
"""
import math

import numpy as np
from numba import njit

from ._llvm import prefetch
from .detector import FIRST_FAILURE, REASON_LEFT_TABLE, reduce_pi
from .bspline import eval_packed, prefetch_cell
from .walker import advance, make_replay, make_walker

#: Stop reason of a walk whose step's implicit equation has no root.
REASON_NEWTON = FIRST_FAILURE



#: Accept a Chebyshev step (cubic convergence: the error after it is ~|Δd|³ G_φPPP/6,
#: < 1e-16 n for |Δd| ≤ 1e-5) when it stays in its P-cell; plain Newton steps (blend
#: zones) are accepted at ``NEWTON_TOL_BLEND`` (error ~ Δd² ≲ 1e-18 n).
NEWTON_TOL = 1e-5


NEWTON_TOL_BLEND = 1e-9


NEWTON_MAXIT = 30


_INV_PI = 1.0 / math.pi


# Packed layout of G (one float64 array): gp[0] = number of bands; band b's header at
# h = 1 + HEADER_G b: P_lo, 1/h_P, n_phi/π, n_cells, n_phi, offset, row length
# (n_phi + 5), blend start a, blend end b, 1/(b − a), P_hi.  Coefficient (r, p) —
# r: c_{r−1} in P, p: c_{p−2} in φ, periodically padded — at offset + r·row + p.
HEADER_G = 16


@njit(inline="always", nogil=True)
def gf_quintic(t):
    """Uniform quintic B-spline weights of c_{j−2} … c_{j+3} at fraction t of cell j,
    their first and second derivatives (per unit cell)."""
    t2 = t * t
    t3 = t2 * t
    t4 = t3 * t
    t5 = t4 * t
    m = 1.0 - t
    m2 = m * m
    m3 = m2 * m
    k = 1.0 / 120.0
    q0 = m3 * m2 * k
    q1 = (26.0 - 50.0 * t + 20.0 * t2 + 20.0 * t3 - 20.0 * t4 + 5.0 * t5) * k
    q2 = (66.0 - 60.0 * t2 + 30.0 * t4 - 10.0 * t5) * k
    q3 = (26.0 + 50.0 * t + 20.0 * t2 - 20.0 * t3 - 20.0 * t4 + 10.0 * t5) * k
    q4 = (1.0 + 5.0 * t + 10.0 * t2 + 10.0 * t3 + 5.0 * t4 - 5.0 * t5) * k
    q5 = t5 * k
    d0 = -m2 * m2 * (1.0 / 24.0)
    d1 = (-50.0 + 40.0 * t + 60.0 * t2 - 80.0 * t3 + 25.0 * t4) * k
    d2 = (-120.0 * t + 120.0 * t3 - 50.0 * t4) * k
    d3 = (50.0 + 40.0 * t - 60.0 * t2 - 80.0 * t3 + 50.0 * t4) * k
    d4 = (5.0 + 20.0 * t + 30.0 * t2 + 20.0 * t3 - 25.0 * t4) * k
    d5 = t4 * (1.0 / 24.0)
    e0 = m3 * (1.0 / 6.0)
    e1 = (40.0 + 120.0 * t - 240.0 * t2 + 100.0 * t3) * k
    e2 = (-120.0 + 360.0 * t2 - 200.0 * t3) * k
    e3 = (40.0 - 120.0 * t - 240.0 * t2 + 200.0 * t3) * k
    e4 = (20.0 + 60.0 * t + 60.0 * t2 - 100.0 * t3) * k
    e5 = t3 * (1.0 / 6.0)
    return q0, q1, q2, q3, q4, q5, d0, d1, d2, d3, d4, d5, e0, e1, e2, e3, e4, e5


@njit(inline="always", nogil=True)
def gf_cubic(t):
    """Uniform cubic B-spline weights of c_{i−1} … c_{i+2}, first and second derivatives."""
    t2 = t * t
    m = 1.0 - t
    a0 = m * m * m * (1.0 / 6.0)
    a1 = 0.5 * t2 * t - t2 + (2.0 / 3.0)
    a3 = t2 * t * (1.0 / 6.0)
    a2 = 1.0 - a0 - a1 - a3
    b0 = -0.5 * m * m
    b1 = 1.5 * t2 - 2.0 * t
    b3 = 0.5 * t2
    b2 = -(b0 + b1 + b3)
    return a0, a1, a2, a3, b0, b1, b2, b3, m, 3.0 * t - 2.0, 1.0 - 3.0 * t, t


@njit(inline="always", nogil=True)
def gf_w_cell(gp, h, P):
    """Cell index i (clamped to the band) and fraction t of spin ``P`` in band ``h``."""
    u = (P - gp[h]) * gp[h + 1]
    i = int(math.floor(u))
    nc = int(gp[h + 3])
    if i > nc - 1:
        i = nc - 1
    elif i < 0:
        i = 0
    return i, u - i


@njit(inline="always", nogil=True)
def gf_phi_cell(gp, h, phi):
    """Cell index j and fraction s of the angle ``phi`` ∈ [0, π) in band ``h``."""
    v = phi * gp[h + 2]
    j = int(v)
    nphi = int(gp[h + 4])
    if j >= nphi:
        j = nphi - 1
    return j, v - j


@njit(inline="always", nogil=True)
def gf_gband(gp, h, P, phi):
    """G, G_φ, G_P, G_φφ, G_φP, G_PP of band ``h`` at (φ ∈ [0, π), P)."""
    i, t = gf_w_cell(gp, h, P)
    j, s = gf_phi_cell(gp, h, phi)
    q0, q1, q2, q3, q4, q5, d0, d1, d2, d3, d4, d5, e0, e1, e2, e3, e4, e5 = gf_quintic(s)
    a0, a1, a2, a3, b0, b1, b2, b3, c0, c1, c2, c3 = gf_cubic(t)
    row = int(gp[h + 6])
    k = int(gp[h + 5]) + i * row + j
    g = 0.0
    gf = 0.0
    gff = 0.0
    gpp = 0.0
    gfp = 0.0
    gpp2 = 0.0
    for m in range(4):
        x0 = gp[k]
        x1 = gp[k + 1]
        x2 = gp[k + 2]
        x3 = gp[k + 3]
        x4 = gp[k + 4]
        x5 = gp[k + 5]
        r0 = q0 * x0 + q1 * x1 + q2 * x2 + q3 * x3 + q4 * x4 + q5 * x5
        r1 = d0 * x0 + d1 * x1 + d2 * x2 + d3 * x3 + d4 * x4 + d5 * x5
        r2 = e0 * x0 + e1 * x1 + e2 * x2 + e3 * x3 + e4 * x4 + e5 * x5
        if m == 0:
            wa, wb, wc = a0, b0, c0
        elif m == 1:
            wa, wb, wc = a1, b1, c1
        elif m == 2:
            wa, wb, wc = a2, b2, c2
        else:
            wa, wb, wc = a3, b3, c3
        g += wa * r0
        gf += wa * r1
        gff += wa * r2
        gpp += wb * r0
        gfp += wb * r1
        gpp2 += wc * r0
        k += row
    sp = gp[h + 1]
    sf = gp[h + 2]
    return g, gf * sf, gpp * sp, gff * sf * sf, gfp * sf * sp, gpp2 * sp * sp


@njit(inline="always", nogil=True)
def gf_gall(gp, P, phi):
    """(G, G_φ, G_P, G_φφ, G_φP, G_PP) at (φ, P), blended across bands; ok = P inside."""
    nb = int(gp[0])
    lo = gp[1]
    hi = gp[1 + (nb - 1) * HEADER_G + 10]
    if not (P >= lo and P <= hi):
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
    h = 1
    while P >= gp[h + 8]:
        h += HEADER_G
    g, gf, gq, gff, gfq, gqq = gf_gband(gp, h, P, phi)
    if P > gp[h + 7]:
        # overlap with the next band: G = (1 − s) G_k + s G_{k+1}, s(x) quintic smoothstep
        a = gp[h + 7]
        ib = gp[h + 9]
        x = (P - a) * ib
        sm = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
        s1 = 30.0 * x * x * (1.0 + x * (-2.0 + x)) * ib
        s2 = 60.0 * x * (1.0 + x * (-3.0 + 2.0 * x)) * ib * ib
        H, Hf, Hq, Hff, Hfq, Hqq = gf_gband(gp, h + HEADER_G, P, phi)
        c = 1.0 - sm
        dg = H - g
        dq = Hq - gq
        gqq = c * gqq + sm * Hqq + 2.0 * s1 * dq + s2 * dg
        gfq = c * gfq + sm * Hfq + s1 * (Hf - gf)
        gq = c * gq + sm * Hq + s1 * dg
        gff = c * gff + sm * Hff
        gf = c * gf + sm * Hf
        g = c * g + sm * H
    return g, gf, gq, gff, gfq, gqq, True


@njit(inline="always", nogil=True)
def gf_quintic01(t):
    """``gf_quintic`` without the second derivatives (the hot loop's φ weights).

    A copy, not a call: its first weight is m²·m²·m where ``gf_quintic``'s is m³·m²,
    and the two roundings differ, so sharing either would move the fitted G (whose
    normal equations use ``gf_quintic``) or every walk's bits."""
    t2 = t * t
    t3 = t2 * t
    t4 = t3 * t
    t5 = t4 * t
    m = 1.0 - t
    m2 = m * m
    k = 1.0 / 120.0
    q0 = m2 * m2 * m * k
    q1 = (26.0 - 50.0 * t + 20.0 * t2 + 20.0 * t3 - 20.0 * t4 + 5.0 * t5) * k
    q2 = (66.0 - 60.0 * t2 + 30.0 * t4 - 10.0 * t5) * k
    q3 = (26.0 + 50.0 * t + 20.0 * t2 - 20.0 * t3 - 20.0 * t4 + 10.0 * t5) * k
    q4 = (1.0 + 5.0 * t + 10.0 * t2 + 10.0 * t3 + 5.0 * t4 - 5.0 * t5) * k
    q5 = t5 * k
    d0 = -m2 * m2 * (1.0 / 24.0)
    d1 = (-50.0 + 40.0 * t + 60.0 * t2 - 80.0 * t3 + 25.0 * t4) * k
    d2 = (-120.0 * t + 120.0 * t3 - 50.0 * t4) * k
    d3 = (50.0 + 40.0 * t - 60.0 * t2 - 80.0 * t3 + 50.0 * t4) * k
    d4 = (5.0 + 20.0 * t + 30.0 * t2 + 20.0 * t3 - 25.0 * t4) * k
    d5 = t4 * (1.0 / 24.0)
    return q0, q1, q2, q3, q4, q5, d0, d1, d2, d3, d4, d5


@njit(nogil=True, inline="always")
def gf_sym_step(tab, itab, gp, seam, tol, maxit, phi, w):
    """(dω, δφ, status, Newton iterations) of one orbit from (φ ∈ [0, π), w) inside
    the table.

    Solves w = P + G_φ(φ, P) for d = P − w (seed: the table's dω); δφ = G_P.
    status 0: ok; REASON_NEWTON: no root (D ≤ 0, an iterate below G's range, or no
    convergence); REASON_LEFT_TABLE: an iterate above G's range.  Below ``seam``: the
    plain table.

    Outside the blend zones the φ weights are computed once per step and the
    contraction over φ (value and φ-derivative of the 4 coefficient rows) once per
    P-cell, so a Newton iteration costs only the cubic weights in P; in a blend zone
    the general ``gf_gall`` is used (the same function of (φ, P), blended).
    """
    # one evaluation of the table and one return: written with a return for each side
    # of the seam, the walker inlined two copies of the table's evaluation and walked
    # 1.25-1.3x slower (measured once, 8 lanes, bench_fastmap.py's starts)
    d, p0 = eval_packed(tab, itab, w, phi)
    st = 0
    it = 0
    if w >= seam:
        d, p0, st, it = gf_sym_solve(gp, tol, maxit, phi, w, d)
    return d, p0, st, it


@njit(nogil=True, inline="always")
def gf_sym_solve(gp, tol, maxit, phi, w, d):
    """``gf_sym_step`` above the seam from the seed ``d`` (the table's dω at (w, φ)):
    (dω, δφ, status, iterations)."""
    p0 = 0.0
    nb = int(gp[0])
    lo = gp[1]
    hi = gp[1 + (nb - 1) * HEADER_G + 10]
    hcur = -1
    icur = -1
    j = 0
    q0 = q1 = q2 = q3 = q4 = q5 = 0.0
    e0 = e1 = e2 = e3 = e4 = e5 = 0.0
    r00 = r01 = r02 = r03 = 0.0
    r10 = r11 = r12 = r13 = 0.0
    for it in range(maxit):
        P = w + d
        if not (P >= lo and P <= hi):
            if P > lo:
                return d, p0, REASON_LEFT_TABLE, it
            return d, p0, REASON_NEWTON, it
        h = 1
        while P >= gp[h + 8]:
            h += HEADER_G
        if P > gp[h + 7]:
            # blend zone: plain Newton on the blended G
            g, gf, gq, gff, gfq, gqq, ok = gf_gall(gp, P, phi)
            hcur = -1
            D = 1.0 + gfq
            if not D > 0.0:
                return d, p0, REASON_NEWTON, it + 1
            dd = -(d + gf) / D
            d += dd
            if abs(dd) <= NEWTON_TOL_BLEND:
                return d, gq + gqq * dd, 0, it + 1
            continue
        u = (P - gp[h]) * gp[h + 1]
        i = int(u)
        nc = int(gp[h + 3])
        if i > nc - 1:
            i = nc - 1
        elif i < 0:
            i = 0
        t = u - i
        if h != hcur:
            v = phi * gp[h + 2]
            j = int(v)
            nphi = int(gp[h + 4])
            if j >= nphi:
                j = nphi - 1
            q0, q1, q2, q3, q4, q5, e0, e1, e2, e3, e4, e5 = gf_quintic01(v - j)
            hcur = h
            icur = -1
        if i != icur:
            row = int(gp[h + 6])
            k = int(gp[h + 5]) + i * row + j
            x0, x1, x2, x3, x4, x5 = gp[k], gp[k + 1], gp[k + 2], gp[k + 3], gp[k + 4], gp[k + 5]
            r00 = q0 * x0 + q1 * x1 + q2 * x2 + q3 * x3 + q4 * x4 + q5 * x5
            r10 = e0 * x0 + e1 * x1 + e2 * x2 + e3 * x3 + e4 * x4 + e5 * x5
            k += row
            x0, x1, x2, x3, x4, x5 = gp[k], gp[k + 1], gp[k + 2], gp[k + 3], gp[k + 4], gp[k + 5]
            r01 = q0 * x0 + q1 * x1 + q2 * x2 + q3 * x3 + q4 * x4 + q5 * x5
            r11 = e0 * x0 + e1 * x1 + e2 * x2 + e3 * x3 + e4 * x4 + e5 * x5
            k += row
            x0, x1, x2, x3, x4, x5 = gp[k], gp[k + 1], gp[k + 2], gp[k + 3], gp[k + 4], gp[k + 5]
            r02 = q0 * x0 + q1 * x1 + q2 * x2 + q3 * x3 + q4 * x4 + q5 * x5
            r12 = e0 * x0 + e1 * x1 + e2 * x2 + e3 * x3 + e4 * x4 + e5 * x5
            k += row
            x0, x1, x2, x3, x4, x5 = gp[k], gp[k + 1], gp[k + 2], gp[k + 3], gp[k + 4], gp[k + 5]
            r03 = q0 * x0 + q1 * x1 + q2 * x2 + q3 * x3 + q4 * x4 + q5 * x5
            r13 = e0 * x0 + e1 * x1 + e2 * x2 + e3 * x3 + e4 * x4 + e5 * x5
            icur = i
        a0, a1, a2, a3, b0, b1, b2, b3, c0, c1, c2, c3 = gf_cubic(t)
        sp = gp[h + 1]
        sf = gp[h + 2]
        sp2 = sp * sp
        gf = (a0 * r10 + a1 * r11 + a2 * r12 + a3 * r13) * sf
        gfq = (b0 * r10 + b1 * r11 + b2 * r12 + b3 * r13) * (sf * sp)
        gfqq = (c0 * r10 + c1 * r11 + c2 * r12 + c3 * r13) * (sf * sp2)
        D = 1.0 + gfq
        if not D > 0.0:
            return d, p0, REASON_NEWTON, it + 1
        # Chebyshev's step (third order); within a P-cell G is a cubic polynomial in
        # P, so the Taylor expansions below are exact to their order
        inv = 1.0 / D
        n1 = (d + gf) * inv
        dd = -n1 - 0.5 * gfqq * n1 * n1 * inv
        d += dd
        inew = int((w + d - gp[h]) * sp)
        if inew > nc - 1:
            inew = nc - 1
        elif inew < 0:
            inew = 0
        if abs(dd) <= tol and inew == i and w + d <= gp[h + 7]:
            gq = (b0 * r00 + b1 * r01 + b2 * r02 + b3 * r03) * sp
            gqq = (c0 * r00 + c1 * r01 + c2 * r02 + c3 * r03) * sp2
            gqqq = (3.0 * (r01 - r02) + r03 - r00) * (sp2 * sp)
            return d, gq + dd * (gqq + 0.5 * dd * gqqq), 0, it + 1
    return d, p0, REASON_NEWTON, maxit


@njit(nogil=True, inline="always")
def gf_prefetch_g(gp, P, phi):
    """Ask for the 4 coefficient rows of G's cell at (φ, P) (6 doubles per row; nothing
    outside G's range)."""
    nb = int(gp[0])
    if not (P >= gp[1] and P <= gp[1 + (nb - 1) * HEADER_G + 10]):
        return
    h = 1
    while P >= gp[h + 8]:
        h += HEADER_G
    i = int((P - gp[h]) * gp[h + 1])
    nc = int(gp[h + 3])
    if i > nc - 1:
        i = nc - 1
    elif i < 0:
        i = 0
    j = int(phi * gp[h + 2])
    nphi = int(gp[h + 4])
    if j >= nphi:
        j = nphi - 1
    row = int(gp[h + 6])
    k = int(gp[h + 5]) + i * row + j
    for _ in range(4):
        prefetch(gp, k)
        prefetch(gp, k + 5)
        k += row


@njit(cache=True, nogil=True)
def gf_eval_many(tab, itab, gp, seam, tol, maxit, wmin, wmax, ws, phis, dw, dphi, status, iters):
    for i in range(ws.size):
        w = ws[i]
        if not (w >= wmin and w <= wmax) or not math.isfinite(phis[i]):
            dw[i] = np.nan
            dphi[i] = np.nan
            status[i] = REASON_LEFT_TABLE
            iters[i] = 0
            continue
        d, p, st, it = gf_sym_step(tab, itab, gp, seam, tol, maxit, reduce_pi(phis[i]), w)
        status[i] = st
        iters[i] = it
        if st != 0:
            d = np.nan
            p = np.nan
        dw[i] = d
        dphi[i] = p


@njit(cache=True, nogil=True)
def gf_gall_many(gp, Ps, phis, out):
    for i in range(Ps.size):
        g, gf, gq, gff, gfq, gqq, ok = gf_gall(gp, Ps[i], phis[i])
        if not ok:
            out[i, :] = np.nan
            continue
        out[i, 0] = g
        out[i, 1] = gf
        out[i, 2] = gq
        out[i, 3] = gff
        out[i, 4] = gfq
        out[i, 5] = gqq


@njit(cache=True, nogil=True)
def gf_assemble(n_rows, nphi, p_lo, inv_hp, inv_hf, Ps, phis, gf_data, gq_data, wq, ab, rhs):
    """Normal equations (banded, by rows: ab[b, u + a − b] = N[a, b], a ≤ b) of the
    gradient least squares: Σ (G_φ − gf)² + (wq (G_P − gq))² over the samples."""
    u = ab.shape[1] - 1
    nc = n_rows - 3
    idx = np.empty(24, dtype=np.int64)
    v1 = np.empty(24)
    v2 = np.empty(24)
    for n in range(Ps.size):
        uu = (Ps[n] - p_lo) * inv_hp
        i = int(math.floor(uu))
        if i > nc - 1:
            i = nc - 1
        elif i < 0:
            i = 0
        t = uu - i
        vv = phis[n] * inv_hf
        j = int(vv)
        if j >= nphi:
            j = nphi - 1
        s = vv - j
        q = gf_quintic(s)
        c = gf_cubic(t)
        z = 0
        for m in range(4):
            for l in range(6):
                qq = (j - 2 + l) % nphi
                idx[z] = (i + m) * nphi + qq
                v1[z] = c[m] * q[6 + l] * inv_hf
                v2[z] = c[4 + m] * inv_hp * q[l] * wq
                z += 1
        y1 = gf_data[n]
        y2 = gq_data[n] * wq
        for a in range(24):
            ia = idx[a]
            rhs[ia] += v1[a] * y1 + v2[a] * y2
            for b in range(24):
                ib = idx[b]
                if ia <= ib:
                    ab[ib, u + ia - ib] += v1[a] * v1[b] + v2[a] * v2[b]


@njit(cache=True, nogil=True)
def gf_penalty(n_rows, nphi, lam_p, lam_f, ridge, ab):
    """Add λ_P Σ (Δ²_P c)² + λ_φ Σ (Δ²_φ c)² + ridge Σ c² to the banded normal matrix."""
    u = ab.shape[1] - 1
    idx = np.empty(3, dtype=np.int64)
    cf = np.array([1.0, -2.0, 1.0])
    for r in range(n_rows):
        for q in range(nphi):
            a0 = r * nphi + q
            ab[a0, u] += ridge
            if r >= 1 and r <= n_rows - 2:
                for z in range(3):
                    idx[z] = (r - 1 + z) * nphi + q
                for x in range(3):
                    for y in range(3):
                        if idx[x] <= idx[y]:
                            ab[idx[y], u + idx[x] - idx[y]] += lam_p * cf[x] * cf[y]
            for z in range(3):
                idx[z] = r * nphi + (q - 1 + z) % nphi
            for x in range(3):
                for y in range(3):
                    if idx[x] <= idx[y]:
                        ab[idx[y], u + idx[x] - idx[y]] += lam_f * cf[x] * cf[y]


@njit(cache=True, nogil=True)
def gf_chol_solve(B, rhs):
    """Solve N x = rhs for a symmetric positive definite band matrix N given by rows,
    B[i, u + j − i] = N[i, j] (i − u ≤ j ≤ i): Cholesky N = L Lᵀ in place (row-wise,
    contiguous dot products), then the two triangular solves.  Returns x, or an empty
    array if N is not positive definite."""
    N = B.shape[0]
    u = B.shape[1] - 1
    for i in range(N):
        m0 = max(i - u, 0)
        for k in range(u + 1):
            j = i - u + k
            if j < 0:
                continue
            s = B[i, k]
            oi = u - i
            oj = u - j
            for m in range(m0, j):
                s -= B[i, m + oi] * B[j, m + oj]
            if j == i:
                if not s > 0.0:
                    return np.empty(0)
                B[i, u] = math.sqrt(s)
            else:
                B[i, k] = s / B[j, u]
    y = rhs.copy()
    for i in range(N):
        s = y[i]
        oi = u - i
        for m in range(max(i - u, 0), i):
            s -= B[i, m + oi] * y[m]
        y[i] = s / B[i, u]
    for i in range(N - 1, -1, -1):
        x = y[i] / B[i, u]
        y[i] = x
        oi = u - i
        for m in range(max(i - u, 0), i):
            y[m] -= B[i, m + oi] * x
    return y


@njit(cache=True, nogil=True)
def gf_gband_many_k(gp, h, Ps, phis, out):
    for i in range(Ps.size):
        out[i] = gf_gband(gp, h, Ps[i], phis[i])[0]


@njit(cache=True, nogil=True, inline="always")
def gf_step(args, phi, w):
    """One orbit of the area-preserving map from (φ, w) (``walker`` protocol; ``args`` =
    (tab, itab, gp, seam)): (φ', w', θ' − θ, status), by ``gf_sym_step``.  Status
    ``REASON_NEWTON``: the implicit equation has no root (the walk ends at its last
    state)."""
    tab, itab, gp, seam = args
    d0, p0, st, it = gf_sym_step(tab, itab, gp, seam, NEWTON_TOL, NEWTON_MAXIT, phi, w)
    ph1, w1, dth = advance(phi, w, d0, p0)
    return ph1, w1, dth, st


@njit(cache=True, nogil=True, inline="always")
def gf_prefetch(args, phi, w):
    """The table cell of the next step's seed (``walker`` protocol)."""
    tab, itab, gp, seam = args
    prefetch_cell(tab, itab, w, phi)


#: The area-preserving map's walker and reference replay (``walker.make_walker``).  Only
#: the table cell of the seed is prefetched: G (0.8 MB for 2006 HY51's paper table)
#: stays in the cache, and a separate pass over the lanes computing every seed first,
#: to prefetch G's cell meanwhile, made the walk 1.25-1.3x slower (measured once, 8
#: lanes, ``bench_fastmap.py``'s starts).
gf_walk = make_walker(gf_step, gf_prefetch, name="walk_symplectic")
gf_replay = make_replay(gf_step, name="replay_symplectic")
