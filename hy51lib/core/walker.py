"""The one walker of every fast map: ``make_walker(step, ...)`` and ``make_replay(step)``.

A map kind supplies a scalar one-orbit step on the walkers' variables (φ, w), with
φ = (θ + π w) mod π the free perihelion phase and w = ω_ap / n::

    step(args, phi, w) -> (phi', w', theta' - theta, status)

(``args``: the map's arrays and numbers, as one tuple; ``status``: 0, the detector's
``REASON_LEFT_TABLE`` when the image lies outside the map, or a failure code >=
``detector.FIRST_FAILURE`` of the map's own when the step has no image), and
optionally::

    prefetch(args, phi, w) -> None    ask for the memory the step from (φ, w) reads

``make_walker`` binds them at compile time, as ``dop853.make_dop853`` binds a
right-hand side: they inline into one loop that interleaves independent walks (lanes)
so that the latency of one walk's chain of orbits and of its table reads hides behind
the others, and that carries the lane refill, the snapshots from which the last orbits
are replayed, the recording of one walk and the capture detector
(``detector.capture_update``) — written once for every kind.  Every lane runs the very
same arithmetic, so a trial's trajectory depends neither on the number of lanes nor on
its neighbours; plain IEEE double, no fast-math, no FMA contraction.

``make_replay(step)`` runs the same step in a plain loop and keeps the last states: the
reference the walker is checked against (``fastmap.walk_many`` replays the last orbits
of every walk from its snapshot and requires the walker's final state bit for bit).
"""
import math

import numpy as np
from numba import njit

from ._closures import njit_closure
from .detector import (FIRST_FAILURE, REASON_CAPTURED, REASON_LEFT_TABLE, REASON_MAX_ORBITS,
                       capture_update, reduce_pi)

__all__ = ["make_walker", "make_replay", "advance", "LANE_SLOTS"]

#: Slots per lane of the walker's state arrays (floats and ints alike).
LANE_SLOTS = 8

# Unsigned constants for index arithmetic (uint64 + uint64 stays uint64: numba then emits
# no negative-index wraparound code for the lane state's ~20 accesses per orbit).
_U = tuple(np.uint64(q) for q in range(LANE_SLOTS))
_U0, _U1, _U2, _U3, _U4, _U5, _U6, _U7 = _U
_US = np.uint64(LANE_SLOTS)


@njit(cache=True, nogil=True, inline="always")
def advance(phi, w, dw, dphi):
    """The step of every tabulated map from its impulse at (φ, w): (φ', w', θ' − θ) with
    w' = w + dω, θ' − θ = π (w + w') + δφ and φ' = (φ + 2π w' + δφ) mod π (the exact
    free half-rotations on either side of the perihelion impulse)."""
    w1 = w + dw
    dth = math.pi * (w + w1) + dphi
    return reduce_pi(phi + 2.0 * math.pi * w1 + dphi), w1, dth


@njit(cache=True, nogil=True, inline="always")
def _no_prefetch(args, phi, w):
    return None


def _jit(fn, name):
    """njit a generated function under a unique name, cached across processes."""
    return njit_closure(fn, name)


def make_walker(step, prefetch=None, name=None):
    """Build the lane walker of one map kind.

    Parameters
    ----------
    step : numba-jitted function
        ``step(args, phi, w) -> (phi1, w1, dth, status)`` (module notes).
    prefetch : numba-jitted function, optional
        ``prefetch(args, phi, w)``: called as soon as a lane's new state is known and
        its walk goes on, for the memory its next step reads first.
    name : str, optional
        Name of the compiled kernel (default ``walk_<step name>``).

    Returns
    -------
    numba-jitted function
        ``run_lanes(args, wmin, wmax, ph0, w0, max_orbits, band, rate, quiet, n_lanes,
        keep, snap, out_i, out_f, rec_start, rec_stride, rec_ph, rec_w) -> m_rec``:

        * ``args``: the map's tuple; ``wmin``, ``wmax``: its ω range (units of n);
        * ``ph0``, ``w0`` : (n,) initial φ ∈ [0, π) and ω (units of n) of trials
          0 … n − 1; a trial starting outside [wmin, wmax] ends at once (0 orbits,
          ``left_table``);
        * ``max_orbits`` orbits per trial at most; ``band``, ``rate``, ``quiet``: the
          capture detector (units of n, n per orbit, orbits);
        * ``n_lanes`` walks interleaved; ``keep`` (>= 1) orbits between snapshots;
        * outputs ``snap`` (n, 3): φ, ω and orbit of the replay start of each trial
          (the snapshot ``keep`` … 2 ``keep`` orbits before its end, or its start);
          ``out_i`` (n, 3): orbits run, reason, capture onset (−1 unless captured);
          ``out_f`` (n, 4): ω min, ω max, final φ, final ω;
        * ``rec_ph``, ``rec_w``: φ and ω of states ``rec_start + j·rec_stride`` of
          trial 0 (state 0 is its start; size 0: no recording); returns how many.

        A step that fails (status >= ``FIRST_FAILURE``) ends its trial with that status
        as the reason, at its last state (its orbit not counted, the detector not
        updated); a status ``REASON_LEFT_TABLE`` or an image outside [wmin, wmax] ends
        it with the first state outside (counted, never evaluated).
    """
    pre = _no_prefetch if prefetch is None else prefetch
    base = name or f"walk_{step.__name__}"

    def run_lanes(args, wmin, wmax, ph0, w0, max_orbits, band, rate, quiet, n_lanes, keep, snap,
                  out_i, out_f, rec_start, rec_stride, rec_ph, rec_w):
        n = ph0.size
        L = min(n_lanes, n)
        # Lane state, LANE_SLOTS per lane in one float and one int array (two base
        # pointers, so that the loop keeps its values in registers):
        #   lf: φ, ω, detector centre, ω min, ω max, (unused: eight slots keep the lane
        #       stride a power of two), and φ, ω of the last snapshot
        #   li: trial (−1: idle), quiet-run onset, orbits run, orbit of the last snapshot
        lf = np.zeros(LANE_SLOTS * L)
        li = np.zeros(LANE_SLOTS * L, dtype=np.int64)
        # φ, ω of the snapshot before the last (at max(li[3] − keep, 0)): the replay start
        lpa = np.zeros(2 * L)
        for l in range(L):
            li[LANE_SLOTS * l] = -1
        n_rec = rec_ph.size
        m_rec = 0
        next_rec = rec_start if n_rec > 0 else -1
        if n_rec > 0 and rec_start == 0:
            rec_ph[0] = ph0[0]
            rec_w[0] = w0[0]
            m_rec = 1
            next_rec = rec_stride if n_rec > 1 else -1
        nxt = 0
        active = 0
        for l in range(L):
            nxt = _start(l, nxt, args, ph0, w0, wmin, wmax, lf, li, lpa, out_i, out_f, snap)
            if li[LANE_SLOTS * l] >= 0:
                active += 1
        while active > 0:
            for l_ in range(L):
                l = np.uint64(l_)
                lb = l * _US
                tr = li[lb]
                if tr < 0:
                    continue
                phi = lf[lb]
                w = lf[lb + _U1]
                ph1, w1, dth, st = step(args, phi, w)
                kk = li[lb + _U2]
                if st >= FIRST_FAILURE:
                    # no image: the walk ends at its last state, with the step's reason
                    reason = st
                    on = li[lb + _U1]
                    ph1 = phi
                    w1 = w
                else:
                    kk += 1
                    li[lb + _U2] = kk
                    lf[lb] = ph1
                    lf[lb + _U1] = w1
                    lf[lb + _U3] = min(lf[lb + _U3], w1)
                    lf[lb + _U4] = max(lf[lb + _U4], w1)
                    if kk == li[lb + _U3] + keep:
                        lpa[_U2 * l] = lf[lb + _U6]
                        lpa[_U2 * l + _U1] = lf[lb + _U7]
                        lf[lb + _U6] = ph1
                        lf[lb + _U7] = w1
                        li[lb + _U3] = kk
                    if kk == next_rec and tr == 0:
                        rec_ph[m_rec] = ph1
                        rec_w[m_rec] = w1
                        m_rec += 1
                        next_rec = next_rec + rec_stride if m_rec < n_rec else -1
                    inside = (w1 >= wmin) & (w1 <= wmax) & (st == 0)
                    c, on, cap = capture_update(lf[lb + _U2], li[lb + _U1], kk, w1, band, rate,
                                                quiet)
                    lf[lb + _U2] = c
                    li[lb + _U1] = on
                    if inside & (not cap) & (kk < max_orbits):
                        pre(args, ph1, w1)
                        continue
                    reason = (REASON_LEFT_TABLE if not inside else
                              (REASON_CAPTURED if cap else REASON_MAX_ORBITS))
                # ---- this trial is done: store it, start the next one in this lane ----
                out_i[tr, 0] = kk
                out_i[tr, 1] = reason
                out_i[tr, 2] = on if reason == REASON_CAPTURED else -1
                out_f[tr, 0] = lf[lb + _U3]
                out_f[tr, 1] = lf[lb + _U4]
                out_f[tr, 2] = ph1
                out_f[tr, 3] = w1
                snap[tr, 0] = lpa[_U2 * l]
                snap[tr, 1] = lpa[_U2 * l + _U1]
                snap[tr, 2] = max(li[lb + _U3] - keep, 0)
                active -= 1
                nxt = _start(l_, nxt, args, ph0, w0, wmin, wmax, lf, li, lpa, out_i, out_f, snap)
                if li[lb] >= 0:
                    active += 1
        return m_rec

    @njit(nogil=True, inline="always")
    def _start(l, nxt, args, ph0, w0, wmin, wmax, lf, li, lpa, out_i, out_f, snap):
        """Lane ``l`` takes the next trial, from ``nxt`` on, that starts inside
        [wmin, wmax] (idle, li[trial] = −1, when none is left).  Each trial passed over
        gets its initial outputs (ω min = ω max = final ω = ω0, final φ = φ0, replay
        from orbit 0); one that starts outside is finished on the spot (``left_table``
        after 0 orbits).  Returns the next unstarted index."""
        b = LANE_SLOTS * l
        li[b] = -1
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
                lf[b], lf[b + 1], lf[b + 2], lf[b + 3], lf[b + 4] = (ph0[tr], w0[tr], w0[tr],
                                                                     w0[tr], w0[tr])
                lf[b + 6], lf[b + 7] = ph0[tr], w0[tr]
                li[b], li[b + 1], li[b + 2], li[b + 3] = tr, 0, 0, 0
                lpa[2 * l] = ph0[tr]
                lpa[2 * l + 1] = w0[tr]
                pre(args, ph0[tr], w0[tr])
                return nxt
            out_i[tr, 0] = 0
            out_i[tr, 1] = REASON_LEFT_TABLE
            out_i[tr, 2] = -1
        return nxt

    return _jit(run_lanes, base)


def make_replay(step, name=None):
    """The reference walk of one map kind: ``step`` in a plain loop.

    Returns
    -------
    numba-jitted function
        ``replay(args, phi, w, n, ring_ph, ring_w, ring_dth) -> m``: ``n`` orbits from
        (φ, w), keeping the last ``m + 1`` states (``m = min(n, K − 1)``, K =
        ``ring_ph.size``) in order: φ and ω of each and the rotation θ' − θ to the next.
        Steps are taken whatever their status (callers check the states).
    """
    def replay(args, phi, w, n, ring_ph, ring_w, ring_dth):
        K = ring_ph.size
        m = min(n, K - 1)
        q = 0
        if n - m == 0:
            ring_ph[0] = phi
            ring_w[0] = w
            q = 1
        for k in range(n):
            phi, w, dth, st = step(args, phi, w)
            if k + 1 >= n - m:
                if q > 0:
                    ring_dth[q - 1] = dth
                ring_ph[q] = phi
                ring_w[q] = w
                q += 1
        return m

    return _jit(replay, name or f"replay_{step.__name__}")
