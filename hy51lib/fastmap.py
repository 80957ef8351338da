"""The fast tuple map: long random walks of the aphelion spin, and capture detection.

One orbit, aphelion to aphelion, is the map (PHYSICS.md, "Fast tuple map")

    φ  = (θ + π w) mod π
    w' = w + dω(w, φ)
    θ' = θ + π (w + w') + δφ(w, φ)

with ``w = ω_ap / n`` and dω, δφ interpolated from a ``hy51lib.tables.Table``.
The kernel carries (φ, w), reduced mod π every orbit (θ and θ + π are the same
orientation; the map depends on θ only through φ, and φ' = φ + 2π w' + δφ), so it keeps
full precision over 10⁹ orbits; θ_ap = (φ − π w) mod π is recovered where states are
stored, and the unwrapped rotation of the last K orbits is rebuilt from the per-orbit
increments θ' − θ = π (w + w') + δφ for the classifier.

Speed (``benchmarks/bench_fastmap.py``, one thread on the paper table): one walk is a
serial chain whose latency bounds it (~60 ns per orbit); the kernel interleaves
``lanes`` independent walks so that a core overlaps them, and issues a prefetch for
each lane's next table cell as soon as its new state is known, so that the cell
(somewhere in an 8 MB table in the chaotic zone, outside the L2 cache) arrives while
the other lanes step: ~25 ns per orbit with 8 lanes, against ~39 ns without the
prefetch.  The loop writes no history: each lane keeps a snapshot of its state every
K orbits, and the last K orbits of a finished trial are replayed from it with the
reference step (``_step``; the replay must end in the walk's final state, bit for
bit, or ``walk_many`` raises).  Array indices are unsigned so that numba emits no
negative-index checks, the capture detector is written with selects (its branches are
coin tosses in a chaotic walk), and the arithmetic is plain IEEE double (no fast-math,
no FMA contraction), so a trajectory is the same bit for bit on any x86-64 machine,
thread, process or Dask worker, whatever the number of lanes.

* ``iterate`` records a walk (every ``stride``-th state) for plots.
* ``walk`` keeps no history: it returns the final state, the stop reason
  (``captured``, ``max_orbits``, ``left_table``), the capture onset, the range of ω
  over the walk and the last K states.  Both run the very same jitted loop, so a
  walk replayed by ``iterate`` is bit-for-bit the same trajectory.
* ``capture_update`` is the capture detector (below); ``CaptureDetector`` holds its
  parameters.
* ``run_ensemble`` runs N independent walks from random initial conditions with
  per-trial seeds (``hy51lib.ensemble``), in threads or on any Executor.

Capture detector
----------------
The published detector (``model_orbit`` in the authors' Julia notebook,
github.com/agoldin/2006HY51): a band of ±``band`` around a centre ``c``.  Each orbit,
if the aphelion spin ``w`` is inside the band the quiet run goes on and ``c`` stays;
if it is outside, the run is broken and ``c`` steps by ``rate`` toward ``w`` (so the
centre follows the spin at a limited speed, and only while the spin is out of the
band).  The walk is *captured* once a run has lasted ``quiet`` orbits; the capture
time is the orbit at which that run began.  Defaults: band ±2 n, rate 1e-4 rad/d per
orbit (``1e-4 / n`` in units of n per orbit: 0.02424 n for 2006 HY51), ``quiet`` =
200 000 orbits.  A chaotic walk changes ω by ~0.01–90 n per orbit, and wanders out
of any fixed ±2 n band within 200 000 orbits even at the slow top of the chaotic
range, while a resonance keeps ω within a fraction of a unit of n.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from .body import HY51, check_finite, check_n_orbits
from ._llvm import prefetch
from .tables import HEADER, Table, bspline_weights, eval_packed

__all__ = ["CaptureDetector", "WalkResult", "capture_update", "iterate", "walk", "walk_many",
           "random_initial", "initial_states", "run_ensemble", "trial_group", "REASONS",
           "KERNEL_VERSION", "REASON_CAPTURED", "REASON_MAX_ORBITS", "REASON_LEFT_TABLE"]

#: Bumped whenever a change can alter walks (map arithmetic, detector semantics);
#: part of every cache and checkpoint key of ensembles.
KERNEL_VERSION = 3

_INV_PI = 1.0 / math.pi
# Unsigned constants for index arithmetic in the kernel (uint64 + uint64 stays uint64).
_U0, _U1, _U2, _U3, _U4, _U5, _U6, _U7, _U8, _U9 = (np.uint64(q) for q in range(10))
_UH = np.uint64(HEADER)

REASON_MAX_ORBITS = 0
REASON_CAPTURED = 1
REASON_LEFT_TABLE = 2
#: Stop reasons by code.
REASONS = {REASON_MAX_ORBITS: "max_orbits", REASON_CAPTURED: "captured",
           REASON_LEFT_TABLE: "left_table"}


@dataclass(frozen=True)
class CaptureDetector:
    """Parameters of the capture detector (see the module notes).

    Parameters
    ----------
    band_n : float
        Half-width of the band around the centre, units of n (> 0).
    rate_rad_per_day : float
        Largest move of the centre per orbit, rad/day (converted with the body's n).
    quiet_orbits : int
        Orbits a run must last inside the band to count as a capture (>= 1).
    """

    band_n: float = 2.0
    rate_rad_per_day: float = 1e-4
    quiet_orbits: int = 200_000

    def __post_init__(self):
        b = check_finite("band_n", self.band_n)
        r = check_finite("rate_rad_per_day", self.rate_rad_per_day)
        if not b > 0:
            raise ValueError(f"band_n must be > 0, got {b!r}")
        if not r >= 0:
            raise ValueError(f"rate_rad_per_day must be >= 0, got {r!r}")
        object.__setattr__(self, "band_n", b)
        object.__setattr__(self, "rate_rad_per_day", r)
        object.__setattr__(self, "quiet_orbits", check_n_orbits(self.quiet_orbits,
                                                                "quiet_orbits", 1))

    def rate_n(self, body=HY51) -> float:
        """The centre's slew rate in units of n per orbit for ``body``."""
        return self.rate_rad_per_day / body.n

    def key(self):
        return {**asdict(self), "kernel": KERNEL_VERSION}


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
def _phi_of(th, w):
    """φ = (θ + π w) mod π, in [0, π)."""
    phi = th + math.pi * w
    phi -= math.pi * np.floor(phi * _INV_PI)
    if phi >= math.pi or phi < 0.0:
        phi = 0.0
    return phi


@njit(cache=True, nogil=True)
def _cell(tab, itab, h, w, phi):
    """Where (w, φ) falls in band ``h`` (header offset): fractions t, s in the cell
    and the offset k of its first coefficient (the index arithmetic of
    ``tables.eval_packed``)."""
    u = (w - tab[h]) * tab[h + 1]
    i = min(max(int(u), 0), itab[h + 3])
    v = phi * tab[h + 2]
    j = min(int(v), itab[h + 4] - 1)
    return u - i, v - j, np.uint64(itab[h + 5] + i * itab[h + 6] + 2 * j)


def _theta_of(phi, w):
    """θ = (φ − π w) mod π, in [0, π) (arrays or floats)."""
    th = np.asarray(phi, dtype=np.float64) - math.pi * np.asarray(w, dtype=np.float64)
    th = th - math.pi * np.floor(th * _INV_PI)
    return np.where((th >= math.pi) | (th < 0.0), 0.0, th)


@njit(cache=True, nogil=True)
def _step(tab, phi, w):
    """One orbit of the map from (φ, w): (φ', w', θ' − θ).  The reference step
    (``tables.eval_packed``), used to replay the last orbits of a walk; the hot loop
    of ``_run_lanes`` carries the same arithmetic, bit for bit (tests check it)."""
    d0, p0 = eval_packed(tab, w, phi)
    w1 = w + d0
    dth = math.pi * (w + w1) + p0
    ph1 = phi + 2.0 * math.pi * w1 + p0
    ph1 -= math.pi * np.floor(ph1 * _INV_PI)
    if ph1 >= math.pi or ph1 < 0.0:
        ph1 = 0.0
    return ph1, w1, dth


@njit(cache=True, nogil=True)
def _replay(tab, phi, w, n, ring_ph, ring_w, ring_dth):
    """Run ``n`` orbits of ``_step`` from (φ, w) and keep the last ``m + 1`` states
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
        phi, w, dth = _step(tab, phi, w)
        if k + 1 >= n - m:
            if q > 0:
                ring_dth[q - 1] = dth
            ring_ph[q] = phi
            ring_w[q] = w
            q += 1
    return m


@njit(nogil=True, inline="always")
def _fill_lane(l, nxt, tab, itab, th0, w0, wmin, wmax, out_f, out_i, snap, lf, li, l_sa, l_pa):
    """Start the next trial (from ``nxt`` on) that begins inside the table in lane ``l``.

    Trials that start outside the table are finished on the spot (``left_table``).
    Returns the next unstarted trial index and whether the lane got one.
    """
    n = th0.size
    while nxt < n:
        tr = nxt
        nxt += 1
        ph_0 = _phi_of(th0[tr], w0[tr])
        out_f[tr, 0] = w0[tr]
        out_f[tr, 1] = w0[tr]
        out_f[tr, 2] = ph_0
        out_f[tr, 3] = w0[tr]
        snap[tr, 0] = ph_0
        snap[tr, 1] = w0[tr]
        snap[tr, 2] = 0.0
        if w0[tr] >= wmin and w0[tr] <= wmax:
            h = 1
            while w0[tr] >= tab[h + 8]:
                h += HEADER
            t0, s0, k0 = _cell(tab, itab, h, w0[tr], ph_0)
            b = 8 * l
            lf[b], lf[b + 1], lf[b + 2], lf[b + 3], lf[b + 4] = ph_0, w0[tr], w0[tr], w0[tr], w0[tr]
            lf[b + 5], lf[b + 6] = t0, s0
            li[b], li[b + 1], li[b + 2], li[b + 3] = tr, 0, 0, 0
            li[b + 4], li[b + 5] = h, np.int64(k0)
            for q in range(2):
                l_sa[l, q] = snap[tr, q]
                l_pa[l, q] = snap[tr, q]
            return nxt, True
        out_i[tr, 0] = 0
        out_i[tr, 1] = REASON_LEFT_TABLE
        out_i[tr, 2] = -1
    return nxt, False


@njit(cache=True, nogil=True)
def _run_lanes(tab, itab, wmin, wmax, th0, w0, max_orbits, band, rate, quiet, n_lanes, keep,
               snap, out_i, out_f, rec_start, rec_stride, rec_ph, rec_w):
    """Walk trials ``0 … n − 1`` through the map, ``n_lanes`` of them interleaved.

    One walk is a serial chain (each orbit needs the previous one) whose latency, not
    the arithmetic, bounds its speed; interleaving independent walks lets the core
    overlap them.  Every lane runs the very same arithmetic, so a trial's trajectory
    does not depend on the number of lanes or on its neighbours.

    The state carried is (φ, ω) with φ = (θ + π ω) mod π, the table's argument:
    φ' = φ + 2π ω' + δφ (mod π) needs one reduction per orbit; θ = (φ − π ω) mod π
    is recovered where it is stored (``_theta_of``).

    No history is written in the loop: every ``keep`` orbits a lane keeps a snapshot
    of its state, and at the end of a trial the snapshot that lies between ``keep``
    and ``2 keep`` orbits back is returned, from which ``_replay`` rebuilds the last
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
        rec_ph[0] = _phi_of(th0[0], w0[0])
        rec_w[0] = w0[0]
        m_rec = 1
        next_rec = rec_stride if n_rec > 1 else -1
    nxt = 0
    active = 0
    for l in range(L):
        nxt, started = _fill_lane(l, nxt, tab, itab, th0, w0, wmin, wmax, out_f, out_i, snap, lf,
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
                t, s, k = _cell(tab, itab, h, w, phi)
            w1 = w + d0
            ph1 = phi + 2.0 * math.pi * w1 + p0
            ph1 -= math.pi * np.floor(ph1 * _INV_PI)
            if ph1 >= math.pi or ph1 < 0.0:
                ph1 = 0.0
            # ---- ask now for the 4 coefficient rows of this lane's next orbit: they
            # arrive while the other lanes step (in the chaotic zone each orbit lands
            # in a new cell of an 8 MB table, i.e. outside the L2 cache) ----
            # (the band search and `_cell`, written out like the map step above: see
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
            out_i[tr, 0] = kk
            out_i[tr, 1] = reason
            out_i[tr, 2] = on if reason == REASON_CAPTURED else -1
            out_f[tr, 0] = lf[lb + _U3]
            out_f[tr, 1] = lf[lb + _U4]
            out_f[tr, 2] = ph1
            out_f[tr, 3] = w1
            # replay from the snapshot before the last: keep to 2 keep orbits back (or
            # the start), so the replay covers the last `keep` orbits
            snap[tr, 0] = l_pa[l, 0]
            snap[tr, 1] = l_pa[l, 1]
            snap[tr, 2] = max(li[lb + _U3] - keep, 0)
            li[lb + _U0] = -1
            active -= 1
            nxt, started = _fill_lane(l, nxt, tab, itab, th0, w0, wmin, wmax, out_f, out_i, snap, lf,
                                  li, l_sa, l_pa)
            if started:
                active += 1
    return m_rec


def _check_table(table):
    if not isinstance(table, Table):
        raise ValueError(f"table must be a hy51lib.tables.Table, got {type(table).__name__}")
    return table


def _reduce(theta):
    t = theta - math.pi * math.floor(theta / math.pi)
    return 0.0 if t >= math.pi or t < 0.0 else t


def iterate(table, theta0, omega0, n_orbits, *, stride=1, start=0):
    """Iterate the map and record the states, for plots.

    Parameters
    ----------
    table : tables.Table
    theta0 : float
        Orientation at the first aphelion, rad (any value; carried mod π).
    omega0 : float
        Aphelion spin, units of n, inside the table.
    n_orbits : int
        Orbits to run (>= 0).
    stride : int
        Record every ``stride``-th state (>= 1).
    start : int
        First state recorded (0: the initial one).

    Returns
    -------
    theta : ndarray
        θ_ap mod π at the recorded aphelia, rad.
    omega : ndarray
        ω_ap at the recorded aphelia, units of n.
    orbit : ndarray of int
        The orbit index of each recorded state.

    The same kernel as ``walk`` (with the capture detector switched off), so a walk
    replayed here is the same trajectory, bit for bit.  A walk leaving the table
    stops there (with a warning): the arrays end at the last state inside it.
    """
    table = _check_table(table)
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    n_orbits = check_n_orbits(n_orbits)
    stride = check_n_orbits(stride, "stride", 1)
    start = check_n_orbits(start, "start", 0)
    if not table.omega_min <= omega0 <= table.omega_max:
        raise ValueError(f"omega0 = {omega0} n is outside the table "
                         f"[{table.omega_min}, {table.omega_max}] n")
    n_rec = 0 if start > n_orbits else (n_orbits - start) // stride + 1
    rec_ph = np.empty(n_rec)
    rec_w = np.empty(n_rec)
    if n_orbits == 0:
        if n_rec:
            rec_ph[0], rec_w[0] = _reduce(theta0), omega0
        return rec_ph, rec_w, np.zeros(n_rec, dtype=np.int64)
    snap = np.zeros((1, 3))
    out_i = np.zeros((1, 3), dtype=np.int64)
    out_f = np.zeros((1, 4))
    tab, itab, wmin, wmax = table.kernel_args
    m = _run_lanes(tab, itab, wmin, wmax, np.array([_reduce(theta0)]), np.array([omega0]),
                   n_orbits, np.inf, 0.0, n_orbits + 1, 1, n_orbits + 1, snap,
                   out_i, out_f, start, stride, rec_ph, rec_w)
    rec_th = _theta_of(rec_ph[:m], rec_w[:m])
    orbit = start + stride * np.arange(m)
    if out_i[0, 1] == REASON_LEFT_TABLE:
        warnings.warn(f"the walk left the table at orbit {out_i[0, 0]}; recorded up to the "
                      f"last state inside it")
        if m and not (table.omega_min <= rec_w[m - 1] <= table.omega_max):
            m -= 1
    return rec_th[:m].copy(), rec_w[:m].copy(), orbit[:m]


@dataclass
class WalkResult:
    """The outcome of one walk (all spins in units of n, angles in rad).

    Attributes
    ----------
    theta0, omega0 : float
        Initial state.
    theta, omega : float
        Final state (θ mod π).
    n_orbits : int
        Orbits run.
    reason : str
        ``"captured"``, ``"max_orbits"`` or ``"left_table"``.
    capture_orbit : int or None
        Orbit at which the quiet run that ended in capture began (None otherwise).
    omega_min, omega_max : float
        Range of the aphelion spin over the walk.
    last_theta : ndarray, shape (K + 1,)
        Unwrapped θ_ap of the last K orbits (K + 1 aphelia, fewer if the walk was
        shorter; for ``classify``).
    last_omega : ndarray, shape (K + 1,)
        ω_ap at the same aphelia.
    """

    theta0: float
    omega0: float
    theta: float
    omega: float
    n_orbits: int
    reason: str
    capture_orbit: int | None
    omega_min: float
    omega_max: float
    last_theta: np.ndarray
    last_omega: np.ndarray

    @property
    def captured(self):
        return self.reason == "captured"


def walk_many(table, theta0, omega0, max_orbits, detector=CaptureDetector(), keep=2000,
              lanes=8):
    """``walk`` for many initial states at once, ``lanes`` walks interleaved per core.

    Parameters
    ----------
    theta0, omega0 : array_like, shape (n,)
        Initial aphelion states (rad; units of n).
    lanes : int
        Walks advanced together (8 hides the latency of one walk and of its table
        reads; the results do not depend on it).

    Returns
    -------
    list of WalkResult
        In the order of the initial states; identical to ``walk`` one by one.
    """
    table = _check_table(table)
    th0 = np.atleast_1d(np.asarray(theta0, dtype=np.float64)).ravel()
    w0 = np.atleast_1d(np.asarray(omega0, dtype=np.float64)).ravel()
    if th0.shape != w0.shape or not (np.all(np.isfinite(th0)) and np.all(np.isfinite(w0))):
        raise ValueError("theta0 and omega0 must be finite arrays of the same length")
    max_orbits = check_n_orbits(max_orbits, "max_orbits", 1)
    keep = check_n_orbits(keep, "keep", 4)
    lanes = check_n_orbits(lanes, "lanes", 1)
    if not isinstance(detector, CaptureDetector):
        raise ValueError("detector must be a CaptureDetector")
    n = th0.size
    if n == 0:
        return []
    K = keep + 1
    snap = np.zeros((n, 3))
    out_i = np.zeros((n, 3), dtype=np.int64)
    out_f = np.zeros((n, 4))
    th_r = np.array([_reduce(t) for t in th0])
    tab, itab, wmin, wmax = table.kernel_args
    empty = np.empty(0)
    _run_lanes(tab, itab, wmin, wmax, th_r, w0, max_orbits, detector.band_n,
               detector.rate_n(table.body), detector.quiet_orbits, lanes, keep,
               snap, out_i, out_f, 0, 1, empty, empty)
    ring_ph, ring_w, ring_dth = np.zeros(K), np.zeros(K), np.zeros(K)
    res = []
    for q in range(n):
        k, reason, onset = (int(x) for x in out_i[q])
        # rebuild the last `keep` orbits from the snapshot the kernel returned
        k0 = int(snap[q, 2])
        m = _replay(tab, snap[q, 0], snap[q, 1], k - k0, ring_ph, ring_w, ring_dth)
        if not (ring_ph[m] == out_f[q, 2] and ring_w[m] == out_f[q, 3]):
            raise RuntimeError(f"trial {q}: the replay of the last {m} orbits does not end in "
                               f"the walk's final state (kernel and eval_packed disagree)")
        th_first = float(_theta_of(ring_ph[0], ring_w[0]))
        lt = th_first + np.concatenate(([0.0], np.cumsum(ring_dth[:m])))
        res.append(WalkResult(theta0=float(th0[q]), omega0=float(w0[q]),
                              theta=float(_theta_of(out_f[q, 2], out_f[q, 3])),
                              omega=float(out_f[q, 3]),
                              n_orbits=k, reason=REASONS[reason],
                              capture_orbit=onset if reason == REASON_CAPTURED else None,
                              omega_min=float(out_f[q, 0]), omega_max=float(out_f[q, 1]),
                              last_theta=lt, last_omega=ring_w[:m + 1].copy()))
    return res


def walk(table, theta0, omega0, max_orbits, detector=CaptureDetector(), keep=2000):
    """Run the map until capture, ``max_orbits`` or leaving the table; keep no history.

    Parameters
    ----------
    table : tables.Table
    theta0, omega0 : float
        Initial aphelion state (rad; units of n).
    max_orbits : int
        Largest number of orbits (>= 1).
    detector : CaptureDetector
        Band, slew rate and quiet run of the capture detector.
    keep : int
        Number K of last orbits returned (>= 4).

    Returns
    -------
    WalkResult
    """
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    return walk_many(table, [theta0], [omega0], max_orbits, detector, keep, lanes=1)[0]


# ----------------------------------------------------------------------------- ensembles

def random_initial(rng, omega_range=(0.0, 970.0)):
    """Initial aphelion state of a trial: θ0 uniform in [0, π), ω0 uniform in
    ``omega_range`` (units of n), drawn in that order from ``rng``."""
    th = float(rng.uniform(0.0, math.pi))
    om = float(rng.uniform(*omega_range))
    return th, om


def initial_states(master_seed, trials, omega_range=(0.0, 970.0)):
    """The initial states of the given trial indices (``ensemble.trial_rng`` seeds)."""
    from .ensemble import trial_rng
    pairs = [random_initial(trial_rng(master_seed, int(i)), omega_range) for i in trials]
    return (np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs]))


def trial_group(task):
    """Walks of a group of trials (module level, so that process pools and Dask run it).

    ``task`` = (table, master_seed, trial indices, max_orbits, detector, keep,
    omega_range, lanes).  Returns one dict per trial (``WalkResult`` fields plus
    ``trial``).  A trial's result depends on (master_seed, index) only.
    """
    table, seed, trials, max_orbits, detector, keep, omega_range, lanes = task
    th0, om0 = initial_states(seed, trials, omega_range)
    out = []
    for i, r in zip(trials, walk_many(table, th0, om0, max_orbits, detector, keep, lanes)):
        d = asdict(r)
        d["trial"] = int(i)
        out.append(d)
    return out


def run_ensemble(table, n_trials, max_orbits, master_seed=0, *, detector=CaptureDetector(),
                 keep=2000, omega_range=(0.0, 970.0), executor=None, n_workers=None,
                 checkpoint_dir=None, group_size=32, lanes=8, progress=True):
    """N independent walks from random initial conditions (see ``random_initial``).

    Trial ``i`` draws its initial state from ``ensemble.trial_rng(master_seed, i)``, so
    the results depend on (master_seed, i) only — not on the executor, the number of
    workers, the grouping or the order of execution.  Trials run in groups of
    ``group_size`` (``lanes`` interleaved walks each) through ``ensemble.run_tasks``: a
    thread pool by default (the kernel releases the GIL), or any Executor (e.g. Dask's
    ``Client.get_executor()``).  With ``checkpoint_dir`` every finished group is kept on
    disk and a restarted run repeats none of them.

    Returns
    -------
    list of dict
        One ``WalkResult`` (as a dict, with ``trial``) per trial, in trial order.
    """
    from .ensemble import run_tasks
    table = _check_table(table)
    n_trials = check_n_orbits(n_trials, "n_trials", 0)
    max_orbits = check_n_orbits(max_orbits, "max_orbits", 1)
    group_size = check_n_orbits(group_size, "group_size", 1)
    lanes = check_n_orbits(lanes, "lanes", 1)
    lo, hi = (check_finite("omega_range[0]", omega_range[0]),
              check_finite("omega_range[1]", omega_range[1]))
    if not (table.omega_min <= lo <= hi <= table.omega_max):
        raise ValueError(f"omega_range {omega_range} must lie inside the table "
                         f"[{table.omega_min}, {table.omega_max}] n")
    if not isinstance(detector, CaptureDetector):
        raise ValueError("detector must be a CaptureDetector")
    groups = [list(range(g, min(g + group_size, n_trials)))
              for g in range(0, n_trials, group_size)]
    tasks = [(table, int(master_seed), g, max_orbits, detector, int(keep), (lo, hi), lanes)
             for g in groups]
    job = {"kind": "fastmap.run_ensemble", "kernel": KERNEL_VERSION, "table": table.key(),
           "seed": int(master_seed),
           "max_orbits": max_orbits, "detector": detector.key(), "keep": int(keep),
           "omega_range": [lo, hi], "group_size": group_size}
    res = run_tasks(trial_group, tasks, executor=executor, n_workers=n_workers,
                    checkpoint_dir=checkpoint_dir,
                    job_key=job if checkpoint_dir is not None else None,
                    batch_size=1, desc=f"{n_trials} walks", progress=progress)
    return [d for grp in res for d in grp]
