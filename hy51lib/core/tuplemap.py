"""The fast map's walker: one orbit of the interpolated map per step, many lanes at once.

``run_lanes`` interleaves independent walks (lanes) so that the memory latency of one
lane's table look-up hides behind the arithmetic of the others, prefetches the next
cell (``_llvm.prefetch``) and runs the capture detector (``capture_update``) inline.
``step`` is the reference one-orbit step (``spline.eval_packed``), used to replay the
last orbits of a walk; the hot loop carries the same arithmetic bit for bit.  The
validated API is ``hy51lib.fastmap``.
"""
import math

import numpy as np
from numba import njit

from ._llvm import prefetch
from .spline import HEADER, bspline_weights, eval_packed


_INV_PI = 1.0 / math.pi


# Unsigned constants for index arithmetic in the kernel (uint64 + uint64 stays uint64).
_U0, _U1, _U2, _U3, _U4, _U5, _U6, _U7, _U8, _U9 = (np.uint64(q) for q in range(10))


_UH = np.uint64(HEADER)


#: Bumped whenever a change can alter walks of the B-spline map (its arithmetic, the
#: detector's semantics); part of every cache and checkpoint key of its ensembles
#: (re-exported as ``fastmap.KERNEL_VERSION``).
KERNEL_VERSION = 3


REASON_MAX_ORBITS = 0


REASON_CAPTURED = 1


REASON_LEFT_TABLE = 2


#: Stop reasons by code.
REASONS = {REASON_MAX_ORBITS: "max_orbits", REASON_CAPTURED: "captured",
           REASON_LEFT_TABLE: "left_table"}


@njit(cache=True, nogil=True, inline="always")
def capture_update(centre, onset, k, w, band, rate, quiet):
    """One orbit of the capture detector (the published one, see the module notes).

    Parameters
    ----------
    centre : float
        Current centre of the band, units of n.
    onset : int
        First orbit of the current quiet run.
    k : int
        Index of the state ``w`` (orbits since the start).
    w : float
        Aphelion spin of state ``k``, units of n.
    band, rate : float
        Half-width of the band and the centre's step per orbit, units of n.
    quiet : int
        Orbits a run must last to be a capture.

    Returns
    -------
    centre, onset, captured : float, int, bool
        Outside the band the centre steps by ``rate`` toward ``w`` and the run breaks
        (the next run can begin at ``k + 1``); inside, the centre stays and
        ``captured`` is true once ``k - onset >= quiet``.

    Written with selects, not branches: in a chaotic walk the side of the band is a
    coin toss every orbit, and a mispredicted branch costs more than both arms.
    """
    d = w - centre
    above = d > band
    below = d < -band
    out = above | below
    c_new = centre + rate if above else (centre - rate if below else centre)
    on_new = k + 1 if out else onset
    return c_new, on_new, (not out) & ((k - onset) >= quiet)


@njit(cache=True, nogil=True, inline="always")
def log_bin(length, per_decade, n_bins):
    """Histogram bin of a run of ``length`` >= 1 orbits: floor(per_decade log10 length),
    the last of ``n_bins`` bins also holding longer runs (``quiet_runs``, and the
    survival function of ``studies.stickiness`` that reads its histograms)."""
    return min(int(math.floor(per_decade * math.log10(length))), n_bins - 1)


@njit(cache=True, nogil=True)
def quiet_runs(ws, k0, centre, onset, band, rate, per_decade, hist, quiets, declared,
               declared_onset, left):
    """The capture detector over a stretch of a walk, never stopping: the lengths of its
    quiet runs, and when each of several thresholds would have declared a capture.

    Parameters
    ----------
    ws : (m,) float
        Aphelion spins of states ``k0 + 1 … k0 + m`` of the walk, units of n.
    k0 : int
        Index of the state before ``ws[0]``.
    centre, onset : float, int
        The detector's state after state ``k0`` (a new walk: ω0 and 0).
    band, rate : float
        Half-width of the band (n) and the centre's step per orbit (n).
    per_decade : int
        Histogram bins per decade of run length: a run of L >= 1 states inside the band
        counts in bin ``min(floor(per_decade log10 L), hist.size − 1)``.
    hist : (n_bins,) int64, updated
        Runs that ended in this stretch (the state after the run is outside the band).
    quiets : (q,) int
        Detector thresholds (orbits).
    declared, declared_onset, left : (q,) int64, updated
        For threshold ``quiets[i]``: the orbit of the first capture declaration
        (−1 before) and its run's onset — the orbit and onset a walk stopped by that
        detector reports (``capture_update`` semantics) — and the first orbit after
        the declaration at which that run ended (the walk left the band; −1 before).

    Returns
    -------
    centre, onset : the detector's state after the last state.
    """
    nb = hist.size
    for q in range(ws.size):
        k = k0 + 1 + q
        w = ws[q]
        # the detector's own step; the run breaks exactly when it restarts the onset
        # (onset <= k, so a break is on_new = k + 1 != onset)
        c_new, on_new, _ = capture_update(centre, onset, k, w, band, rate, 0)
        if on_new != onset:
            run = k - onset
            if run >= 1:
                hist[log_bin(run, per_decade, nb)] += 1
            for i in range(quiets.size):
                if declared[i] >= 0 and left[i] < 0 and declared_onset[i] == onset:
                    left[i] = k
        else:
            for i in range(quiets.size):
                if declared[i] < 0 and k - onset >= quiets[i]:
                    declared[i] = k
                    declared_onset[i] = onset
        centre, onset = c_new, on_new
    return centre, onset


@njit(cache=True, nogil=True, inline="always")
def phi_of(th, w):
    """φ = (θ + π w) mod π, in [0, π)."""
    phi = th + math.pi * w
    phi -= math.pi * np.floor(phi * _INV_PI)
    if phi >= math.pi or phi < 0.0:
        phi = 0.0
    return phi


@njit(cache=True, nogil=True)
def cell(tab, itab, h, w, phi):
    """Where (w, φ) falls in band ``h`` (header offset): fractions t, s in the cell
    and the offset k of its first coefficient (the index arithmetic of
    ``tables.eval_packed``)."""
    u = (w - tab[h]) * tab[h + 1]
    i = min(max(int(u), 0), itab[h + 3])
    v = phi * tab[h + 2]
    j = min(int(v), itab[h + 4] - 1)
    return u - i, v - j, np.uint64(itab[h + 5] + i * itab[h + 6] + 2 * j)


def reduce_theta(theta):
    """θ mod π in [0, π) of one float (math.floor form; the walkers' starting θ)."""
    t = theta - math.pi * math.floor(theta / math.pi)
    return 0.0 if t >= math.pi or t < 0.0 else t


def reduce_thetas(theta):
    """``reduce_theta`` of every element of a 1-D array, as a new float array."""
    return np.array([reduce_theta(float(t)) for t in theta], dtype=np.float64)


def theta_of(phi, w):
    """θ = (φ − π w) mod π, in [0, π) (arrays or floats)."""
    th = np.asarray(phi, dtype=np.float64) - math.pi * np.asarray(w, dtype=np.float64)
    th = th - math.pi * np.floor(th * _INV_PI)
    return np.where((th >= math.pi) | (th < 0.0), 0.0, th)


@njit(cache=True, nogil=True)
def step(tab, phi, w):
    """One orbit of the map from (φ, w): (φ', w', θ' − θ).  The reference step
    (``tables.eval_packed``), used to replay the last orbits of a walk; the hot loop
    of ``run_lanes`` carries the same arithmetic, bit for bit (tests check it)."""
    d0, p0 = eval_packed(tab, w, phi)
    w1 = w + d0
    dth = math.pi * (w + w1) + p0
    ph1 = phi + 2.0 * math.pi * w1 + p0
    ph1 -= math.pi * np.floor(ph1 * _INV_PI)
    if ph1 >= math.pi or ph1 < 0.0:
        ph1 = 0.0
    return ph1, w1, dth


@njit(cache=True, nogil=True)
def replay(tab, phi, w, n, ring_ph, ring_w, ring_dth):
    """Run ``n`` orbits of ``step`` from (φ, w) and keep the last ``m + 1`` states
    (``m = min(n, K − 1)``, K = ``ring_ph.size``) in order: φ, ω of each and the
    rotation to the next.  Returns m."""
    K = ring_ph.size
    m = min(n, K - 1)
    q = 0
    if n - m == 0:
        ring_ph[0] = phi
        ring_w[0] = w
        q = 1
    for k in range(n):
        phi, w, dth = step(tab, phi, w)
        if k + 1 >= n - m:
            if q > 0:
                ring_dth[q - 1] = dth
            ring_ph[q] = phi
            ring_w[q] = w
            q += 1
    return m


@njit(nogil=True, inline="always")
def finish_trial(tr, n_orbits, reason, onset, w_min, w_max, ph, w, snap_ph, snap_w, snap_k,
                 keep, out_i, out_f, snap):
    """Store a finished trial: orbits run, reason, capture onset (−1 unless captured),
    ω range, final (φ, ω), and the replay start — the snapshot before the last, i.e.
    ``keep`` … 2 ``keep`` orbits back (or the start), whose replay covers the last
    ``keep`` orbits.  The store of the walkers that share ``next_trial``."""
    out_i[tr, 0] = n_orbits
    out_i[tr, 1] = reason
    out_i[tr, 2] = onset if reason == REASON_CAPTURED else -1
    out_f[tr, 0] = w_min
    out_f[tr, 1] = w_max
    out_f[tr, 2] = ph
    out_f[tr, 3] = w
    snap[tr, 0] = snap_ph
    snap[tr, 1] = snap_w
    snap[tr, 2] = max(snap_k - keep, 0)


@njit(nogil=True, inline="always")
def next_trial(nxt, ph0, w0, wmin, wmax, out_f, out_i, snap):
    """The next trial, from ``nxt`` on, that starts inside the table's [wmin, wmax].

    The lane-refill rule of the walkers (``run_lanes`` here and
    ``fitpack.fitpack_run_lanes``; ``genfunc.gf_run_lanes`` writes the same rule out, see
    the note there on why): each trial passed over gets its initial outputs
    (ω min = ω max = final ω = ω0, final φ = φ0 = ``ph0[tr]``, replay from orbit 0), and
    one that starts outside the table is finished on the spot (``left_table`` after 0
    orbits).  Returns (trial, nxt): the trial (−1 when none is left) and the next
    unstarted index.
    """
    n = w0.size
    while nxt < n:
        tr = nxt
        nxt += 1
        out_f[tr, 0] = w0[tr]
        out_f[tr, 1] = w0[tr]
        out_f[tr, 2] = ph0[tr]
        out_f[tr, 3] = w0[tr]
        snap[tr, 0] = ph0[tr]
        snap[tr, 1] = w0[tr]
        snap[tr, 2] = 0.0
        if w0[tr] >= wmin and w0[tr] <= wmax:
            return tr, nxt
        out_i[tr, 0] = 0
        out_i[tr, 1] = REASON_LEFT_TABLE
        out_i[tr, 2] = -1
    return -1, nxt


@njit(nogil=True, inline="always")
def phis_of(th0, w0):
    """``phi_of`` of every trial's start: (n,) φ0 ∈ [0, π)."""
    ph0 = np.empty(th0.size)
    for i in range(th0.size):
        ph0[i] = phi_of(th0[i], w0[i])
    return ph0


@njit(nogil=True, inline="always")
def _fill_lane(l, nxt, tab, itab, ph0, w0, wmin, wmax, out_f, out_i, snap, lf, li, l_sa, l_pa):
    """Start the next trial that begins inside the table (``next_trial``) in lane ``l``.
    Returns the next unstarted trial index and whether the lane got one."""
    tr, nxt = next_trial(nxt, ph0, w0, wmin, wmax, out_f, out_i, snap)
    if tr < 0:
        return nxt, False
    ph_0 = ph0[tr]
    h = 1
    while w0[tr] >= tab[h + 8]:
        h += HEADER
    t0, s0, k0 = cell(tab, itab, h, w0[tr], ph_0)
    b = 8 * l
    lf[b], lf[b + 1], lf[b + 2], lf[b + 3], lf[b + 4] = ph_0, w0[tr], w0[tr], w0[tr], w0[tr]
    lf[b + 5], lf[b + 6] = t0, s0
    li[b], li[b + 1], li[b + 2], li[b + 3] = tr, 0, 0, 0
    li[b + 4], li[b + 5] = h, np.int64(k0)
    for q in range(2):
        l_sa[l, q] = snap[tr, q]
        l_pa[l, q] = snap[tr, q]
    return nxt, True


@njit(cache=True, nogil=True)
def run_lanes(tab, itab, wmin, wmax, th0, w0, max_orbits, band, rate, quiet, n_lanes, keep,
               snap, out_i, out_f, rec_start, rec_stride, rec_ph, rec_w):
    """Walk trials ``0 … n − 1`` through the map, ``n_lanes`` of them interleaved.

    One walk is a serial chain (each orbit needs the previous one) whose latency, not
    the arithmetic, bounds its speed; interleaving independent walks lets the core
    overlap them.  Every lane runs the very same arithmetic, so a trial's trajectory
    does not depend on the number of lanes or on its neighbours.

    The state carried is (φ, ω) with φ = (θ + π ω) mod π, the table's argument:
    φ' = φ + 2π ω' + δφ (mod π) needs one reduction per orbit; θ = (φ − π ω) mod π
    is recovered where it is stored (``theta_of``).

    No history is written in the loop: every ``keep`` orbits a lane keeps a snapshot
    of its state, and at the end of a trial the snapshot that lies between ``keep``
    and ``2 keep`` orbits back is returned, from which ``replay`` rebuilds the last
    ``keep`` orbits exactly.

    Parameters
    ----------
    tab, itab : packed table and its integer header (``tables.Table.packed``,
        ``ipacked``); wmin, wmax its ω range.
    th0, w0 : (n,) initial θ ∈ [0, π) and ω (units of n).
    max_orbits : orbits per trial at most.
    band, rate, quiet : capture detector (units of n, n per orbit, orbits).
    n_lanes : walks interleaved.
    keep : orbits between snapshots (>= 1).
    snap : (n, 3) float: φ, ω and orbit of the replay start of each trial.
    out_i : (n, 3) int: orbits run, reason, capture onset (−1).
    out_f : (n, 4) float: ω min, ω max, final φ, final ω.
    rec_start, rec_stride, rec_ph, rec_w : record φ and ω of the states
        rec_start + j·rec_stride of trial 0 (size 0: no recording).
    """
    n = th0.size
    L = min(n_lanes, n)
    # Lane state, 8 slots per lane in one float and one int array (two base pointers
    # instead of thirteen: the hot loop then keeps its values in registers).
    #   lf: φ, ω, detector centre, ω min, ω max, and the cell of the current state
    #       (computed with the prefetch at the end of the previous orbit): t, s
    #   li: trial (−1: idle), quiet-run onset, orbits run, orbit of the last snapshot,
    #       band header offset h, coefficient offset k
    lf = np.zeros(8 * L)
    li = np.zeros(8 * L, dtype=np.int64)
    for l in range(L):
        li[8 * l] = -1
    # φ, ω of the last snapshot (at orbit li[3], a multiple of keep) and of the one
    # before (at max(li[3] − keep, 0))
    l_sa = np.zeros((L, 2))
    l_pa = np.zeros((L, 2))
    n_rec = rec_ph.size
    m_rec = 0
    next_rec = rec_start if n_rec > 0 else -1
    if n_rec > 0 and rec_start == 0:
        rec_ph[0] = phi_of(th0[0], w0[0])
        rec_w[0] = w0[0]
        m_rec = 1
        next_rec = rec_stride if n_rec > 1 else -1
    ph0 = phis_of(th0, w0)
    nxt = 0
    active = 0
    for l in range(L):
        nxt, started = _fill_lane(l, nxt, tab, itab, ph0, w0, wmin, wmax, out_f, out_i, snap, lf,
                                  li, l_sa, l_pa)
        if started:
            active += 1
    # Hot loop: indices are unsigned (np.uint64) so that numba emits no negative-index
    # wraparound code for the ~50 array accesses per orbit.
    while active > 0:
        for l_ in range(L):
            l = np.uint64(l_)
            lb = l * _U8
            tr = li[lb + _U0]
            if tr < 0:
                continue
            phi = lf[lb + _U0]
            w = lf[lb + _U1]
            # ---- the map step: a copy of tables.eval_packed (kept bit-identical) ----
            h = np.uint64(li[lb + _U4])
            t = lf[lb + _U5]
            s = lf[lb + _U6]
            k = np.uint64(li[lb + _U5])
            d0 = 0.0
            p0 = 0.0
            g = 0.0
            wt = 1.0
            while True:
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
                x = (w - tab[h + _U7]) * tab[h + _U9]
                g = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
                d0 *= 1.0 - g
                p0 *= 1.0 - g
                wt = g
                h += _UH
                t, s, k = cell(tab, itab, h, w, phi)
            w1 = w + d0
            ph1 = phi + 2.0 * math.pi * w1 + p0
            ph1 -= math.pi * np.floor(ph1 * _INV_PI)
            if ph1 >= math.pi or ph1 < 0.0:
                ph1 = 0.0
            # ---- ask now for the 4 coefficient rows of this lane's next orbit: they
            # arrive while the other lanes step (in the chaotic zone each orbit lands
            # in a new cell of an 8 MB table, i.e. outside the L2 cache) ----
            # (the band search and `cell`, written out like the map step above: see
            # tables.eval_packed on why the hot loop carries copies)
            inside = (w1 >= wmin) & (w1 <= wmax)
            if inside:
                hq = _U1
                while w1 >= tab[hq + _U8]:
                    hq += _UH
                uq = (w1 - tab[hq]) * tab[hq + _U1]
                iq = min(max(int(uq), 0), itab[hq + _U3])
                vq = ph1 * tab[hq + _U2]
                jq = min(int(vq), itab[hq + _U4] - 1)
                rq = np.uint64(itab[hq + _U6])
                kq = np.uint64(itab[hq + _U5] + iq * itab[hq + _U6] + 2 * jq)
                li[lb + _U4] = np.int64(hq)
                lf[lb + _U5] = uq - iq
                lf[lb + _U6] = vq - jq
                li[lb + _U5] = np.int64(kq)
                prefetch(tab, kq)
                prefetch(tab, kq + _U7)
                kq += rq
                prefetch(tab, kq)
                prefetch(tab, kq + _U7)
                kq += rq
                prefetch(tab, kq)
                prefetch(tab, kq + _U7)
                kq += rq
                prefetch(tab, kq)
                prefetch(tab, kq + _U7)
            # ---- bookkeeping ----
            kk = li[lb + _U2] + 1
            li[lb + _U2] = kk
            lf[lb + _U0] = ph1
            lf[lb + _U1] = w1
            lf[lb + _U3] = min(lf[lb + _U3], w1)
            lf[lb + _U4] = max(lf[lb + _U4], w1)
            if kk == li[lb + _U3] + keep:
                l_pa[l, 0] = l_sa[l, 0]
                l_pa[l, 1] = l_sa[l, 1]
                l_sa[l, 0] = ph1
                l_sa[l, 1] = w1
                li[lb + _U3] = kk
            if kk == next_rec and tr == 0:
                rec_ph[m_rec] = ph1
                rec_w[m_rec] = w1
                m_rec += 1
                next_rec = next_rec + rec_stride if m_rec < n_rec else -1
            c, on, cap = capture_update(lf[lb + _U2], li[lb + _U1], kk, w1, band, rate, quiet)
            lf[lb + _U2] = c
            li[lb + _U1] = on
            if inside & (not cap) & (kk < max_orbits):
                continue
            # ---- this trial is done: store it, start the next one in this lane ----
            reason = (REASON_LEFT_TABLE if not inside else
                      (REASON_CAPTURED if cap else REASON_MAX_ORBITS))
            finish_trial(tr, kk, reason, on, lf[lb + _U3], lf[lb + _U4], ph1, w1, l_pa[l, 0],
                         l_pa[l, 1], li[lb + _U3], keep, out_i, out_f, snap)
            li[lb + _U0] = -1
            active -= 1
            nxt, started = _fill_lane(l, nxt, tab, itab, ph0, w0, wmin, wmax, out_f, out_i, snap, lf,
                                  li, l_sa, l_pa)
            if started:
                active += 1
    return m_rec
