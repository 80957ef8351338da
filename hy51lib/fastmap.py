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

Speed: one walk is a serial chain whose latency bounds it (~55 ns per orbit here); the
kernel interleaves ``lanes`` independent walks so that a core overlaps them (~36 ns
per orbit per core with 2–4 lanes on the paper table, ``benchmarks/bench_fastmap.py``);
array indices are unsigned so that numba emits no negative-index checks, and the
arithmetic is plain IEEE double (no fast-math, no FMA contraction), so a trajectory
is the same bit for bit on any x86-64 machine, thread, process or Dask worker.

* ``iterate`` records a walk (every ``stride``-th state) for plots.
* ``walk`` keeps no history: it returns the final state, the stop reason
  (``captured``, ``max_orbits``, ``left_table``), the capture onset, the range of ω
  over the walk and the last K states.  Both run the very same jitted step, so a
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
from .tables import HEADER, Table, bspline_weights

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
    """
    d = w - centre
    if d > band:
        return centre + rate, k + 1, False
    if d < -band:
        return centre - rate, k + 1, False
    return centre, onset, (k - onset) >= quiet


@njit(cache=True, nogil=True, inline="always")
def _phi_of(th, w):
    """φ = (θ + π w) mod π, in [0, π)."""
    phi = th + math.pi * w
    phi -= math.pi * np.floor(phi * _INV_PI)
    if phi >= math.pi or phi < 0.0:
        phi = 0.0
    return phi


def _theta_of(phi, w):
    """θ = (φ − π w) mod π, in [0, π) (arrays or floats)."""
    th = np.asarray(phi, dtype=np.float64) - math.pi * np.asarray(w, dtype=np.float64)
    th = th - math.pi * np.floor(th * _INV_PI)
    return np.where((th >= math.pi) | (th < 0.0), 0.0, th)


@njit(nogil=True, inline="always")
def _fill_lane(l, nxt, th0, w0, wmin, wmax, ring_ph, ring_w, out_f, out_i, l_tr, l_ph, l_w,
               l_c, l_on, l_k, l_lo, l_hi, l_sl):
    """Start the next trial (from ``nxt`` on) that begins inside the table in lane ``l``.

    Trials that start outside the table are finished on the spot (``left_table``).
    Returns the next unstarted trial index and whether the lane got one.
    """
    n = th0.size
    while nxt < n:
        tr = nxt
        nxt += 1
        ph_0 = _phi_of(th0[tr], w0[tr])
        ring_ph[tr, 0] = ph_0
        ring_w[tr, 0] = w0[tr]
        out_f[tr, 0] = w0[tr]
        out_f[tr, 1] = w0[tr]
        out_f[tr, 2] = ph_0
        out_f[tr, 3] = w0[tr]
        if w0[tr] >= wmin and w0[tr] <= wmax:
            l_tr[l] = tr
            l_ph[l] = ph_0
            l_w[l] = w0[tr]
            l_c[l] = w0[tr]
            l_on[l] = 0
            l_k[l] = 0
            l_lo[l] = w0[tr]
            l_hi[l] = w0[tr]
            l_sl[l] = 0
            return nxt, True
        out_i[tr, 0] = 0
        out_i[tr, 1] = REASON_LEFT_TABLE
        out_i[tr, 2] = -1
        out_i[tr, 3] = 0
    return nxt, False


@njit(cache=True, nogil=True)
def _run_lanes(tab, itab, wmin, wmax, th0, w0, max_orbits, band, rate, quiet, n_lanes,
               ring_ph, ring_w, ring_dth, out_i, out_f, rec_start, rec_stride, rec_ph, rec_w):
    """Walk trials ``0 … n − 1`` through the map, ``n_lanes`` of them interleaved.

    One walk is a serial chain (each orbit needs the previous one) whose latency, not
    the arithmetic, bounds its speed; interleaving independent walks lets the core
    overlap them.  Every lane runs the very same arithmetic, so a trial's trajectory
    does not depend on the number of lanes or on its neighbours.

    The state carried is (φ, ω) with φ = (θ + π ω) mod π, the table's argument:
    φ' = φ + 2π ω' + δφ (mod π) needs one reduction per orbit; θ = (φ − π ω) mod π
    is recovered where it is stored (``_theta_of``).

    Parameters
    ----------
    tab, itab : packed table and its integer header (``tables.Table.packed``,
        ``ipacked``); wmin, wmax its ω range.
    th0, w0 : (n,) initial θ ∈ [0, π) and ω (units of n).
    max_orbits : orbits per trial at most.
    band, rate, quiet : capture detector (units of n, n per orbit, orbits).
    ring_ph, ring_w, ring_dth : (n, K) ring buffers: φ and ω of state k in slot
        k mod K, and the rotation θ_{k+1} − θ_k.
    out_i : (n, 4) int: orbits run, reason, capture onset (−1), final slot.
    out_f : (n, 4) float: ω min, ω max, final φ, final ω.
    rec_start, rec_stride, rec_ph, rec_w : record φ and ω of the states
        rec_start + j·rec_stride of trial 0 (size 0: no recording).
    """
    n = th0.size
    K = ring_ph.shape[1]
    Ku = np.uint64(K)
    L = min(n_lanes, n)
    l_tr = np.full(L, -1, dtype=np.int64)
    l_ph = np.zeros(L)
    l_w = np.zeros(L)
    l_c = np.zeros(L)
    l_on = np.zeros(L, dtype=np.int64)
    l_k = np.zeros(L, dtype=np.int64)
    l_lo = np.zeros(L)
    l_hi = np.zeros(L)
    l_sl = np.zeros(L, dtype=np.int64)
    n_rec = rec_ph.size
    m_rec = 0
    next_rec = rec_start
    if n_rec > 0 and rec_start == 0:
        rec_ph[0] = _phi_of(th0[0], w0[0])
        rec_w[0] = w0[0]
        m_rec = 1
        next_rec = rec_stride
    nxt = 0
    active = 0
    for l in range(L):
        # fill the lane with the next trial that starts inside the table
        nxt, started = _fill_lane(l, nxt, th0, w0, wmin, wmax, ring_ph, ring_w, out_f, out_i,
                                  l_tr, l_ph, l_w, l_c, l_on, l_k, l_lo, l_hi, l_sl)
        if started:
            active += 1
    # Hot loop: indices are unsigned (np.uint64) so that numba emits no negative-index
    # wraparound code for the ~60 array accesses per orbit (a third of the time).
    while active > 0:
        for l_ in range(L):
            l = np.uint64(l_)
            tr = l_tr[l]
            if tr < 0:
                continue
            tu = np.uint64(tr)
            phi = l_ph[l]
            w = l_w[l]
            # ---- the map step: a copy of tables.eval_packed (kept bit-identical) ----
            h = _U1
            while w >= tab[h + _U8]:
                h += _UH
            d0 = 0.0
            p0 = 0.0
            g = 0.0
            wt = 1.0
            while True:
                u = (w - tab[h]) * tab[h + _U1]
                i = int(u)
                nw2 = itab[h + _U3]
                if i > nw2:
                    i = nw2
                elif i < 0:
                    i = 0
                t = u - i
                v = phi * tab[h + _U2]
                j = int(v)
                nphi = itab[h + _U4]
                if j >= nphi:
                    j = nphi - 1
                s = v - j
                a0, a1, a2, a3 = bspline_weights(t)
                b0, b1, b2, b3 = bspline_weights(s)
                row = np.uint64(itab[h + _U6])
                k = np.uint64(itab[h + _U5] + i * itab[h + _U6] + 2 * j)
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
            w1 = w + d0
            dth = math.pi * (w + w1) + p0
            ph1 = phi + 2.0 * math.pi * w1 + p0
            ph1 -= math.pi * np.floor(ph1 * _INV_PI)
            if ph1 >= math.pi or ph1 < 0.0:
                ph1 = 0.0
            # ---- bookkeeping ----
            sl = np.uint64(l_sl[l])
            ring_dth[tu, sl] = dth
            sl += _U1
            if sl == Ku:
                sl = _U0
            ring_ph[tu, sl] = ph1
            ring_w[tu, sl] = w1
            l_sl[l] = sl
            kk = l_k[l] + 1
            l_k[l] = kk
            l_ph[l] = ph1
            l_w[l] = w1
            if w1 < l_lo[l]:
                l_lo[l] = w1
            elif w1 > l_hi[l]:
                l_hi[l] = w1
            if n_rec > 0 and tr == 0 and kk == next_rec and m_rec < n_rec:
                rec_ph[m_rec] = ph1
                rec_w[m_rec] = w1
                m_rec += 1
                next_rec += rec_stride
            reason = -1
            if not (w1 >= wmin and w1 <= wmax):
                reason = REASON_LEFT_TABLE
            else:
                c, on, cap = capture_update(l_c[l], l_on[l], kk, w1, band, rate, quiet)
                l_c[l] = c
                l_on[l] = on
                if cap:
                    reason = REASON_CAPTURED
                elif kk >= max_orbits:
                    reason = REASON_MAX_ORBITS
            if reason < 0:
                continue
            # ---- this trial is done: store it, start the next one in this lane ----
            out_i[tr, 0] = kk
            out_i[tr, 1] = reason
            out_i[tr, 2] = l_on[l] if reason == REASON_CAPTURED else -1
            out_i[tr, 3] = sl
            out_f[tr, 0] = l_lo[l]
            out_f[tr, 1] = l_hi[l]
            out_f[tr, 2] = ph1
            out_f[tr, 3] = w1
            l_tr[l] = -1
            active -= 1
            nxt, started = _fill_lane(l, nxt, th0, w0, wmin, wmax, ring_ph, ring_w, out_f, out_i,
                                      l_tr, l_ph, l_w, l_c, l_on, l_k, l_lo, l_hi, l_sl)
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
    ring = [np.zeros((1, 2)) for _ in range(3)]
    out_i = np.zeros((1, 4), dtype=np.int64)
    out_f = np.zeros((1, 4))
    tab, itab, wmin, wmax = table.kernel_args
    m = _run_lanes(tab, itab, wmin, wmax, np.array([_reduce(theta0)]), np.array([omega0]),
                   n_orbits, np.inf, 0.0, n_orbits + 1, 1, ring[0], ring[1], ring[2],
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
              lanes=4):
    """``walk`` for many initial states at once, ``lanes`` walks interleaved per core.

    Parameters
    ----------
    theta0, omega0 : array_like, shape (n,)
        Initial aphelion states (rad; units of n).
    lanes : int
        Walks advanced together (4 hides most of the latency of one walk).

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
    ring_ph = np.zeros((n, K))
    ring_w = np.zeros((n, K))
    ring_dth = np.zeros((n, K))
    out_i = np.zeros((n, 4), dtype=np.int64)
    out_f = np.zeros((n, 4))
    th_r = np.array([_reduce(t) for t in th0])
    tab, itab, wmin, wmax = table.kernel_args
    empty = np.empty(0)
    _run_lanes(tab, itab, wmin, wmax, th_r, w0, max_orbits, detector.band_n,
               detector.rate_n(table.body), detector.quiet_orbits, lanes,
               ring_ph, ring_w, ring_dth, out_i, out_f, 0, 1, empty, empty)
    res = []
    for q in range(n):
        k, reason, onset, sl = (int(x) for x in out_i[q])
        m = min(k, K - 1)
        idx = np.arange(sl - m, sl + 1) % K
        th_first = float(_theta_of(ring_ph[q, idx[0]], ring_w[q, idx[0]]))
        lt = th_first + np.concatenate(([0.0], np.cumsum(ring_dth[q, idx[:-1]])))
        res.append(WalkResult(theta0=float(th0[q]), omega0=float(w0[q]),
                              theta=float(_theta_of(out_f[q, 2], out_f[q, 3])),
                              omega=float(out_f[q, 3]),
                              n_orbits=k, reason=REASONS[reason],
                              capture_orbit=onset if reason == REASON_CAPTURED else None,
                              omega_min=float(out_f[q, 0]), omega_max=float(out_f[q, 1]),
                              last_theta=lt, last_omega=ring_w[q, idx].copy()))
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
                 checkpoint_dir=None, group_size=8, lanes=4, progress=True):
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
