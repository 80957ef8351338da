"""The fast tuple map: long random walks of the aphelion spin, and capture detection.

One orbit, aphelion to aphelion, is the map (docs/physics.md, "the fast map")

    φ  = (θ + π w) mod π
    w' = w + dω(w, φ)
    θ' = θ + π (w + w') + δφ(w, φ)

with ``w = ω_ap / n`` and dω, δφ interpolated from a table.  Every kind of map
(``KINDS``; ``maps.load(kind, ...)``) walks through the same functions here, with the
same detector, lanes, stop reasons and reproducibility: ``"bspline"``
(``maps.bspline.Table``, ours), ``"symplectic"`` (``maps.symplectic.SymplecticMap``,
area-preserving above its seam), ``"published"`` (``maps.published.PublishedTable``,
the authors' map) and ``"ode"`` (``maps.ode.OdeMap``, the equation of motion, one
direct integration per orbit).  Each supplies a scalar step to the one walker
(``core.walker.make_walker``; the protocol is ``maps.base.FastMap``); what follows
describes the B-spline map.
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
prefetch, on the machine these figures were first measured on.  On a 2-core Xeon at
2.0 GHz with 2 MiB of L2 per core (2026-12-17, ``make bench``): 65–75 ns with 8 lanes
against 100–110 ns for a plain serial walk (one lane, no prefetch).  The loop writes no history: each lane keeps a snapshot of its state every
K orbits, and the last K orbits of a finished trial are replayed from it with the
reference step (``step``; the replay must end in the walk's final state, bit for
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
  parameters.  ``quiet_runs`` runs the detector along a walk that never stops: the
  lengths of its quiet runs, and where each of several thresholds would declare.
* ``run_ensemble`` runs N independent walks from random initial conditions with
  per-trial seeds (``hy51lib.run.ensemble``), in threads or on any Executor.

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

from ._validate import check_finite, check_n_orbits
from .core.detector import (REASON_CAPTURED, REASON_LEFT_TABLE, REASON_MAX_ORBITS, REASONS,
                            capture_update, log_bin)
from .core.detector import quiet_runs as _quiet_runs_kernel
from .maps.base import KINDS, check_map, reduce_theta, theta_of
from .maps.bspline import KERNEL_VERSION

__all__ = ["CaptureDetector", "WalkResult", "QuietRuns", "KINDS", "check_map", "capture_update",
           "iterate", "walk", "walk_many", "quiet_runs", "log_bin",
           "random_initial", "initial_states", "run_ensemble", "trial_group",
           "run_quiet_ensemble", "quiet_task", "REASONS",
           "KERNEL_VERSION", "REASON_CAPTURED", "REASON_MAX_ORBITS", "REASON_LEFT_TABLE",
           "EdgeWarning", "warn_edges"]


class EdgeWarning(UserWarning):
    """Walks left the map's spin range, or were captured at the state they started from:
    the map's range or the starts do not fit the body's chaotic sea."""


def warn_edges(table, reasons, capture_orbits, what="walks"):
    """Warn (``EdgeWarning``) when walks left the map or were captured at orbit 0.

    A walk that leaves the map's spin range ends ``left_table``, and one captured at
    orbit 0 started on an island or above the chaotic sea: both say that the map's
    range or the starts were not made for this body.

    Parameters
    ----------
    table : fast map
        The map walked (its ``omega_min``, ``omega_max``, units of n, name the range).
    reasons : sequence of str
        Each walk's end (``WalkResult.reason``).
    capture_orbits : sequence of int or None
        Each walk's capture onset (``WalkResult.capture_orbit``).
    what : str
        What the walks are, for the message.

    Returns
    -------
    dict
        ``n``, ``left_table`` and ``captured_at_start`` (counts of walks).
    """
    n = len(reasons)
    left = sum(r == "left_table" for r in reasons)
    at_start = sum(c == 0 for c in capture_orbits)
    if left:
        warnings.warn(f"{left} of {n} {what} left the map's spin range "
                      f"[{table.omega_min:g}, {table.omega_max:g}] n (reason 'left_table'): "
                      f"the range does not hold this body's chaotic sea", EdgeWarning,
                      stacklevel=3)
    if at_start:
        warnings.warn(f"{at_start} of {n} {what} were captured at orbit 0 (fraction "
                      f"{at_start / n:.3g}): they started on an island or outside the chaotic "
                      f"sea, not in it", EdgeWarning, stacklevel=3)
    return {"n": n, "left_table": left, "captured_at_start": at_start}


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

    def rate_n(self, body) -> float:
        """The centre's slew rate in units of n per orbit for ``body``."""
        return self.rate_rad_per_day / body.n

    def key(self):
        return {**asdict(self), "kernel": KERNEL_VERSION}


def _check_inside(table, name, omega):
    if not table.omega_min <= omega <= table.omega_max:
        raise ValueError(f"{name} = {omega} n is outside the table "
                         f"[{table.omega_min}, {table.omega_max}] n")


def _check_detector(detector):
    if not isinstance(detector, CaptureDetector):
        raise ValueError(f"detector must be a fastmap.CaptureDetector, "
                         f"got {type(detector).__name__}")
    return detector


def iterate(table, theta0, omega0, n_orbits, *, stride=1, start=0):
    """Iterate the map and record the states, for plots.

    Parameters
    ----------
    table : fast map (``maps.bspline.Table``, ``maps.symplectic.SymplecticMap`` or
        ``published.PublishedTable``; see ``check_map``)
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
    replayed here is the same trajectory, bit for bit.  A walk that leaves the table
    (or, on the symplectic map, whose step fails) stops there with a warning: the arrays
    end at the last state inside it.
    """
    table = check_map(table)
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    n_orbits = check_n_orbits(n_orbits)
    stride = check_n_orbits(stride, "stride", 1)
    start = check_n_orbits(start, "start", 0)
    _check_inside(table, "omega0", omega0)
    n_rec = 0 if start > n_orbits else (n_orbits - start) // stride + 1
    rec_ph = np.empty(n_rec)
    rec_w = np.empty(n_rec)
    if n_orbits == 0:
        if n_rec:
            rec_ph[0], rec_w[0] = reduce_theta(theta0), omega0
        return rec_ph, rec_w, np.zeros(n_rec, dtype=np.int64)
    m, k, reason = table.record_kernel(theta0, omega0, n_orbits, start, stride, rec_ph, rec_w)
    rec_th = theta_of(rec_ph[:m], rec_w[:m])
    orbit = start + stride * np.arange(m)
    if reason != REASON_MAX_ORBITS:
        what = ("left the table" if reason == REASON_LEFT_TABLE
                else f"stopped ({table.reasons[reason]})")
        warnings.warn(f"the walk {what} at orbit {k}; recorded up to the last state inside "
                      f"the table")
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
              lanes=8, warn=True):
    """``walk`` for many initial states at once, ``lanes`` walks interleaved per core.

    Parameters
    ----------
    table : fast map (any of ``KINDS``; see ``check_map``)
    theta0, omega0 : array_like, shape (n,)
        Initial aphelion states (rad; units of n).
    max_orbits : int
        Largest number of orbits per walk (>= 1).
    detector : CaptureDetector
    keep : int
        Number K of last orbits returned per walk (>= 4).
    lanes : int
        Walks advanced together (8 hides the latency of one walk and of its table
        reads; the results do not depend on it).
    warn : bool
        Warn (``warn_edges``) when walks left the map or were captured at orbit 0.

    Returns
    -------
    list of WalkResult
        In the order of the initial states; identical to ``walk`` one by one.  A walk
        that starts outside the table ends at once (``left_table``, 0 orbits); one that
        steps out of it ends with the first state outside (never evaluated).
    """
    table = check_map(table)
    th0 = np.atleast_1d(np.asarray(theta0, dtype=np.float64)).ravel()
    w0 = np.atleast_1d(np.asarray(omega0, dtype=np.float64)).ravel()
    if th0.shape != w0.shape:
        raise ValueError(f"theta0 and omega0 must have the same length, got {th0.size} "
                         f"and {w0.size}")
    if not (np.all(np.isfinite(th0)) and np.all(np.isfinite(w0))):
        raise ValueError("theta0 and omega0 must be finite (in (-inf, inf))")
    max_orbits = check_n_orbits(max_orbits, "max_orbits", 1)
    keep = check_n_orbits(keep, "keep", 4)
    lanes = check_n_orbits(lanes, "lanes", 1)
    detector = _check_detector(detector)
    n = th0.size
    if n == 0:
        return []
    K = keep + 1
    snap = np.zeros((n, 3))
    out_i = np.zeros((n, 3), dtype=np.int64)
    out_f = np.zeros((n, 4))
    table.walk_kernel(th0, w0, max_orbits, detector.band_n, detector.rate_n(table.body),
                      detector.quiet_orbits, lanes, keep, snap, out_i, out_f)
    ring_ph, ring_w, ring_dth = np.zeros(K), np.zeros(K), np.zeros(K)
    res = []
    for q in range(n):
        k, reason, onset = (int(x) for x in out_i[q])
        # rebuild the last `keep` orbits from the snapshot the kernel returned
        k0 = int(snap[q, 2])
        m = table.replay_kernel(snap[q, 0], snap[q, 1], k - k0, ring_ph, ring_w, ring_dth)
        if not (ring_ph[m] == out_f[q, 2] and ring_w[m] == out_f[q, 3]):
            raise RuntimeError(f"trial {q}: the replay of the last {m} orbits does not end in "
                               f"the walk's final state (walker and reference step disagree)")
        th_first = float(theta_of(ring_ph[0], ring_w[0]))
        lt = th_first + np.concatenate(([0.0], np.cumsum(ring_dth[:m])))
        res.append(WalkResult(theta0=float(th0[q]), omega0=float(w0[q]),
                              theta=float(theta_of(out_f[q, 2], out_f[q, 3])),
                              omega=float(out_f[q, 3]),
                              n_orbits=k, reason=table.reasons[reason],
                              capture_orbit=onset if reason == REASON_CAPTURED else None,
                              omega_min=float(out_f[q, 0]), omega_max=float(out_f[q, 1]),
                              last_theta=lt, last_omega=ring_w[:m + 1].copy()))
    if warn:
        warn_edges(table, [r.reason for r in res], [r.capture_orbit for r in res])
    return res


def walk(table, theta0, omega0, max_orbits, detector=CaptureDetector(), keep=2000):
    """Run the map until capture, ``max_orbits`` or leaving the table; keep no history.

    Parameters
    ----------
    table : maps.bspline.Table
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

@dataclass
class QuietRuns:
    """The capture detector run along a walk that never stops (``quiet_runs``).

    Attributes
    ----------
    hist : ndarray of int, shape (n_bins,)
        Completed quiet runs by length: a run of L states inside the band counts in bin
        ``floor(per_decade log10 L)`` (the last bin also holds longer runs).
    per_decade : int
        Bins per decade of run length.
    open_run : int
        Length of the run still going on at the end (censored; 0 if the last state is
        outside the band).
    quiets : ndarray of int
        Detector thresholds, orbits.
    declared, declared_onset, left : ndarray of int, shape (len(quiets),)
        Per threshold: the orbit a walk stopped by that detector would end at (its
        capture declaration) and its capture onset (−1: never declared), and the first
        orbit after the declaration at which that quiet run ended (−1: the walk never
        left the band again).
    n_orbits : int
        Orbits run.
    reason : str
        ``"max_orbits"`` or ``"left_table"`` (then the walk ends at its last state
        inside the table).
    phi, omega : float
        Final state: φ (rad, the walkers' own variable) and ω (units of n).
    centre, onset : float, int
        The detector's state after the final state (its band's centre, units of n, and
        the first orbit of the current run): with ``phi`` and ``omega`` what
        ``quiet_runs(start=...)`` continues from.
    omega_min, omega_max : float
        Range of ω over the walk, units of n.
    zero_crossings : int
        Orbits at which ω changed sign (prograde ↔ retrograde).
    occupancy : ndarray of int or None
        Orbits whose ω fell in each bin of ``occupancy_edges`` (units of n; states
        1 … n_orbits), or None when no edges were given.
    occupancy_edges : ndarray or None
    """

    hist: np.ndarray
    per_decade: int
    open_run: int
    quiets: np.ndarray
    declared: np.ndarray
    declared_onset: np.ndarray
    left: np.ndarray
    n_orbits: int
    reason: str
    phi: float
    omega: float
    centre: float = math.nan
    onset: int = 0
    omega_min: float = math.nan
    omega_max: float = math.nan
    zero_crossings: int = 0
    occupancy: np.ndarray | None = None
    occupancy_edges: np.ndarray | None = None


def quiet_runs(table, theta0, omega0, n_orbits, detector=CaptureDetector(),
               quiets=(20_000, 200_000, 2_000_000), per_decade=10, n_decades=9,
               chunk=1_000_000, *, start=None, occupancy_edges=None):
    """Walk ``n_orbits`` orbits of the map, never stopping, through the capture detector.

    The stickiness statistics: every quiet run's length (``core.detector.quiet_runs``)
    and, for each threshold in ``quiets``, where a walk stopped by that detector would
    have been declared captured and whether the walk left the band again afterwards;
    and where the walk went (its range of ω, sign changes of ω, the orbits spent in each
    bin of ``occupancy_edges``).

    Parameters
    ----------
    table : fast map (``check_map``)
    theta0, omega0 : float
        Initial state (rad, units of n inside the table); ignored with ``start``.
    n_orbits : int
        Orbits the walk runs in all (>= 1; with ``start``, at least its orbits).
    detector : CaptureDetector
        Its band and rate (its ``quiet_orbits`` is not used: ``quiets`` are).
    quiets : sequence of int
        Thresholds (>= 1 orbit each).
    per_decade, n_decades : int
        Histogram bins per decade (>= 1) and decades of run length (>= 1).
    chunk : int
        Orbits per call of the map's reference step (>= 1; memory 24 bytes each).
    start : QuietRuns, optional
        A walk to continue (an earlier call's result, on the same map with the same
        detector): the result is the same as one call walking ``n_orbits`` at once
        (every step of a map depends on its state alone), with its thresholds, bins
        and occupancy edges.
    occupancy_edges : array_like, optional
        Increasing ω bin edges (units of n) of the ``occupancy`` histogram.

    Returns
    -------
    QuietRuns

    The walk is the map's ``replay_kernel`` chained chunk to chunk on (φ, ω), which is
    the walkers' arithmetic bit for bit (``test_quiet_runs_follow_the_walker_and_its_detector``
    in ``tests/test_fastmap.py`` checks the final state and the declaration against
    ``walk``).  It leaves the table: it stops at its last state
    inside.  The reference steps do not see a step's failure status (the symplectic
    map's Newton, the ODE map's integration), so callers compare with the ensemble
    walker where it matters (the captures study does).
    """
    table = check_map(table)
    detector = _check_detector(detector)
    chunk = check_n_orbits(chunk, "chunk", 1)
    if start is None:
        theta0 = check_finite("theta0", theta0)
        omega0 = check_finite("omega0", omega0)
        _check_inside(table, "omega0", omega0)
        n_orbits = check_n_orbits(n_orbits, "n_orbits", 1)
        q = np.array([check_n_orbits(x, "quiets", 1) for x in np.atleast_1d(quiets)],
                     dtype=np.int64)
        if q.size == 0:
            raise ValueError("quiets must hold at least one threshold (orbits >= 1)")
        per_decade = check_n_orbits(per_decade, "per_decade", 1)
        n_decades = check_n_orbits(n_decades, "n_decades", 1)
        edges = None
        if occupancy_edges is not None:
            edges = np.asarray(occupancy_edges, dtype=np.float64)
            if edges.ndim != 1 or edges.size < 2 or not np.all(np.diff(edges) > 0) \
                    or not np.all(np.isfinite(edges)):
                raise ValueError("occupancy_edges must be >= 2 increasing finite spins (n)")
        # state 0 in the map's own variables (its walker reduces θ0 and forms φ)
        r_ph, r_w = np.empty(1), np.empty(1)
        table.record_kernel(theta0, omega0, 1, 0, 1, r_ph, r_w)
        w0 = float(r_w[0])
        st = QuietRuns(np.zeros(per_decade * n_decades, dtype=np.int64), per_decade, 0, q,
                       np.full(q.size, -1, dtype=np.int64), np.full(q.size, -1, dtype=np.int64),
                       np.full(q.size, -1, dtype=np.int64), 0, "max_orbits", float(r_ph[0]), w0,
                       centre=w0, onset=0, omega_min=w0, omega_max=w0,
                       occupancy=None if edges is None else np.zeros(edges.size - 1, np.int64),
                       occupancy_edges=edges)
    else:
        if not isinstance(start, QuietRuns):
            raise ValueError(f"start must be a fastmap.QuietRuns, got {type(start).__name__}")
        n_orbits = check_n_orbits(n_orbits, "n_orbits", start.n_orbits)
        st = QuietRuns(**{k: (v.copy() if isinstance(v, np.ndarray) else v)
                          for k, v in asdict(start).items()})
        if st.reason != "max_orbits":
            return st                      # it left the table: there is nothing to continue
    k, phi, w, centre, onset = st.n_orbits, st.phi, st.omega, st.centre, st.onset
    m = max(1, min(chunk, n_orbits - k))
    ring_ph, ring_w, ring_dth = np.empty(m + 1), np.empty(m + 1), np.empty(m + 1)
    lo, hi, crossings = st.omega_min, st.omega_max, st.zero_crossings
    while k < n_orbits:
        n = min(m, n_orbits - k)
        table.replay_kernel(phi, w, n, ring_ph, ring_w, ring_dth)
        ws = ring_w[1:n + 1]
        bad = np.nonzero(~((ws >= table.omega_min) & (ws <= table.omega_max)))[0]
        if bad.size:                      # left the table: stop at the last state inside
            n = int(bad[0])
            ws = ws[:n]
            st.reason = "left_table"
        centre, onset = _quiet_runs_kernel(ws, k, centre, onset, detector.band_n,
                                           detector.rate_n(table.body), st.per_decade,
                                           st.hist, st.quiets, st.declared, st.declared_onset,
                                           st.left)
        if n:
            lo, hi = min(lo, float(ws.min())), max(hi, float(ws.max()))
            sign = np.signbit(ring_w[:n + 1])
            crossings += int(np.count_nonzero(sign[1:] != sign[:-1]))
            if st.occupancy is not None:
                st.occupancy += np.histogram(ws, st.occupancy_edges)[0]
            phi, w = float(ring_ph[n]), float(ring_w[n])
        k += n
        if st.reason != "max_orbits":
            break
    # the run going on at the end began at `onset` (k + 1 if the last state was outside)
    st.n_orbits, st.phi, st.omega, st.centre, st.onset = k, phi, w, float(centre), int(onset)
    st.omega_min, st.omega_max, st.zero_crossings = lo, hi, crossings
    st.open_run = int(k + 1 - onset)
    return st


def random_initial(rng, omega_range=(0.0, 970.0)):
    """Initial aphelion state of a trial: θ0 uniform in [0, π), ω0 uniform in
    ``omega_range`` (units of n), drawn in that order from ``rng``."""
    th = float(rng.uniform(0.0, math.pi))
    om = float(rng.uniform(*omega_range))
    return th, om


def initial_states(master_seed, trials, omega_range=(0.0, 970.0)):
    """The initial states of the given trial indices (``run.ensemble.trial_rng`` seeds)."""
    from .run.ensemble import trial_rng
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
    for i, r in zip(trials, walk_many(table, th0, om0, max_orbits, detector, keep, lanes,
                                      warn=False)):
        d = asdict(r)
        d["trial"] = int(i)
        out.append(d)
    return out


def run_ensemble(table, n_trials, max_orbits, master_seed=0, *, detector=CaptureDetector(),
                 keep=2000, omega_range=(0.0, 970.0), executor=None, n_workers=None,
                 checkpoint_dir=None, group_size=32, lanes=8, progress=True, first_trial=0,
                 timing=None):
    """N independent walks from random initial conditions (see ``random_initial``).

    Trial ``i`` draws its initial state from ``ensemble.trial_rng(master_seed, i)``, so
    the results depend on (master_seed, i) only — not on the executor, the number of
    workers, the grouping, the order of execution or the kind of map (ensembles of
    every kind with one seed start from the same states).  Trials run in groups of
    ``group_size`` (``lanes`` interleaved walks each) through ``run.ensemble.run_tasks``:
    a thread pool by default (the kernels release the GIL), or any Executor (e.g.
    Dask's ``Client.get_executor()``).  With ``checkpoint_dir`` every finished group is
    kept on disk and a restarted run repeats none of them.

    Parameters
    ----------
    table : fast map (any of ``KINDS``)
    n_trials : int
        Trials (>= 0).
    max_orbits : int
        Orbits per trial at most (>= 1).
    master_seed : int
        Master seed (>= 0).
    detector, keep, lanes
        As in ``walk_many``.
    omega_range : (float, float)
        Range of the initial spin, units of n, inside the table.
    first_trial : int
        Run trials ``first_trial … first_trial + n_trials − 1`` (an ensemble extended in
        stages is the same as one run at once).
    timing : dict, optional
        Filled as ``run.ensemble.run_tasks`` fills it; one batch is one group, so
        ``resumed_batches`` are the groups read from checkpoints.

    Returns
    -------
    list of dict
        One ``WalkResult`` (as a dict, with ``trial``) per trial, in trial order.
    """
    from .run.ensemble import run_tasks
    table = check_map(table)
    n_trials = check_n_orbits(n_trials, "n_trials", 0)
    max_orbits = check_n_orbits(max_orbits, "max_orbits", 1)
    master_seed = check_n_orbits(master_seed, "master_seed", 0)
    group_size = check_n_orbits(group_size, "group_size", 1)
    lanes = check_n_orbits(lanes, "lanes", 1)
    keep = check_n_orbits(keep, "keep", 4)
    first_trial = check_n_orbits(first_trial, "first_trial", 0)
    detector = _check_detector(detector)
    if len(omega_range) != 2:
        raise ValueError(f"omega_range must be (lo, hi), got {omega_range!r}")
    lo, hi = (check_finite("omega_range[0]", omega_range[0]),
              check_finite("omega_range[1]", omega_range[1]))
    if not (table.omega_min <= lo <= hi <= table.omega_max):
        raise ValueError(f"omega_range {omega_range} must lie inside the table "
                         f"[{table.omega_min}, {table.omega_max}] n")
    end = first_trial + n_trials
    groups = [list(range(g, min(g + group_size, end)))
              for g in range(first_trial, end, group_size)]
    tasks = [(table, master_seed, g, max_orbits, detector, keep, (lo, hi), lanes)
             for g in groups]
    job = {**table.ensemble_key(), "seed": master_seed, "max_orbits": max_orbits,
           "detector": detector.key(), "keep": keep, "omega_range": [lo, hi],
           "group_size": group_size}
    if first_trial:
        job["first_trial"] = first_trial
    res = run_tasks(trial_group, tasks, executor=executor, n_workers=n_workers,
                    checkpoint_dir=checkpoint_dir,
                    job_key=job if checkpoint_dir is not None else None,
                    batch_size=1, desc=f"{n_trials} {table.kind} walks", progress=progress,
                    timing=timing)
    out = [d for grp in res for d in grp]
    warn_edges(table, [d["reason"] for d in out], [d["capture_orbit"] for d in out],
               f"{table.kind} walks")
    return out


def quiet_task(task):
    """One walk of ``run_quiet_ensemble`` to its stage's end (module level: any executor).

    ``task`` = (table, θ0, ω0, orbits, detector, quiets, per_decade, n_decades, edges,
    chunk, start): ``quiet_runs`` from (θ0, ω0), or continuing ``start``."""
    table, th, om, orbits, det, quiets, per_decade, n_decades, edges, chunk, start = task
    return quiet_runs(table, th, om, orbits, det, quiets, per_decade, n_decades, chunk,
                      start=start, occupancy_edges=edges)


def run_quiet_ensemble(table, n_walks, n_orbits, master_seed=0, *, detector=CaptureDetector(),
                       quiets=(20_000, 200_000, 2_000_000), per_decade=10, n_decades=9,
                       occupancy_edges=None, omega_range=(0.0, 970.0), stage=None,
                       chunk=100_000, executor=None, n_workers=None, checkpoint_dir=None,
                       progress=True, timing=None):
    """``quiet_runs`` of the first ``n_walks`` trials of an ensemble, never stopped, in stages.

    Walk ``i`` starts from the state ``run_ensemble``'s trial ``i`` starts from
    (``initial_states(master_seed, ...)``), so the walks of every kind of map with one
    seed start alike.  The walks advance in stages of ``stage`` orbits (the last one
    ends at ``n_orbits``), each stage one task per walk through
    ``run.ensemble.run_tasks`` (threads, or any Executor), checkpointed per walk and
    stage under ``checkpoint_dir``: a killed run loses at most one stage of one walk
    per worker, and a longer horizon later reuses every stage already walked.  The
    result does not depend on the stages, the executor or the workers (a continued walk
    is the walk run at once: ``quiet_runs(start=...)``).

    Parameters
    ----------
    table : fast map (``check_map``; ``maps.ode.OdeMap`` walks the equation of motion)
    n_walks, n_orbits : int
        Walks (>= 1) and orbits each (>= 1).
    master_seed : int
    detector, quiets, per_decade, n_decades, occupancy_edges, chunk
        As in ``quiet_runs``.
    omega_range : (float, float)
        Range of the initial spins (units of n), inside the map.
    stage : int, optional
        Orbits per stage (default: one stage).
    timing : dict, optional
        Filled with ``task_seconds`` (the compute of every walk and stage, in whichever
        run it was done), ``resumed`` (walk-stages read from checkpoints), ``stages``.

    Returns
    -------
    list of QuietRuns
        In walk order.
    """
    from .run.ensemble import run_tasks
    table = check_map(table)
    n_walks = check_n_orbits(n_walks, "n_walks", 1)
    n_orbits = check_n_orbits(n_orbits, "n_orbits", 1)
    master_seed = check_n_orbits(master_seed, "master_seed", 0)
    stage = n_orbits if stage is None else check_n_orbits(stage, "stage", 1)
    chunk = check_n_orbits(chunk, "chunk", 1)
    detector = _check_detector(detector)
    lo, hi = (check_finite("omega_range[0]", omega_range[0]),
              check_finite("omega_range[1]", omega_range[1]))
    if not (table.omega_min <= lo <= hi <= table.omega_max):
        raise ValueError(f"omega_range {omega_range} must lie inside the map "
                         f"[{table.omega_min}, {table.omega_max}] n")
    q = [check_n_orbits(x, "quiets", 1) for x in np.atleast_1d(quiets)]
    edges = None if occupancy_edges is None else [float(x) for x in occupancy_edges]
    th0, w0 = initial_states(master_seed, range(n_walks), (lo, hi))
    job = {**table.ensemble_key(), "quiet": True, "seed": master_seed,
           "detector": detector.key(), "quiets": q, "per_decade": per_decade,
           "n_decades": n_decades, "edges": edges, "omega_range": [lo, hi], "stage": stage}
    states = [None] * n_walks
    tm_all = {"task_seconds": 0.0, "resumed": 0, "stages": 0}
    upto = 0
    while upto < n_orbits:
        upto = min(upto + stage, n_orbits)
        tasks = [(table, float(th0[i]), float(w0[i]), upto, detector, q, per_decade, n_decades,
                  edges, chunk, states[i]) for i in range(n_walks)]
        tm = {}
        states = run_tasks(quiet_task, tasks, executor=executor, n_workers=n_workers,
                           checkpoint_dir=checkpoint_dir,
                           job_key=None if checkpoint_dir is None else {**job, "upto": upto},
                           batch_size=1, desc=f"{n_walks} {table.kind} walks to {upto:.3g} orbits",
                           progress=progress, timing=tm)
        tm_all["task_seconds"] += tm["task_seconds"]
        tm_all["resumed"] += tm["resumed"]
        tm_all["stages"] += 1
    if timing is not None:
        timing.update(tm_all)
    return states

