"""The capture detector of the walks, their stop reasons and the one reduction mod π.

``capture_update`` is one orbit of the published detector (``model_orbit`` in the
authors' Julia notebook: a band of ±band around a centre that follows the spin at a
limited rate while the spin is outside it; captured once a quiet run has lasted
``quiet`` orbits); ``quiet_runs`` runs it along a walk that never stops.  ``reduce_pi``
is the reduction of an angle mod π that every walker, replay and map step uses, and
``phi_of`` / ``phis_of`` form the walkers' phase φ = (θ + π w) mod π from it.  Pure numba
functions; the validated API is ``hy51lib.fastmap``.
"""
import math

import numpy as np
from numba import njit

__all__ = ["REASON_MAX_ORBITS", "REASON_CAPTURED", "REASON_LEFT_TABLE", "FIRST_FAILURE",
           "REASONS", "reduce_pi", "phi_of", "phis_of", "capture_update", "log_bin",
           "quiet_runs"]

_INV_PI = 1.0 / math.pi

#: Stop reasons of a walk, by code.  A map step returns a status: 0 (ok),
#: ``REASON_LEFT_TABLE`` (its image lies outside the map's domain: the walk moves there
#: and ends) or a failure code >= ``FIRST_FAILURE`` of the map's own (the step has no
#: image: the walk ends at its last state, with that reason).
REASON_MAX_ORBITS = 0
REASON_CAPTURED = 1
REASON_LEFT_TABLE = 2
FIRST_FAILURE = 3
REASONS = {REASON_MAX_ORBITS: "max_orbits", REASON_CAPTURED: "captured",
           REASON_LEFT_TABLE: "left_table"}


@njit(cache=True, nogil=True, inline="always")
def reduce_pi(x):
    """x mod π in [0, π): x − π floor(x/π), with the rare rounding to π (or below 0)
    sent to 0.  Every walker, replay and map step reduces with this one rule."""
    x -= math.pi * np.floor(x * _INV_PI)
    if x >= math.pi or x < 0.0:
        x = 0.0
    return x


@njit(cache=True, nogil=True, inline="always")
def phi_of(th, w):
    """φ = (θ + π w) mod π, in [0, π)."""
    return reduce_pi(th + math.pi * w)


@njit(cache=True, nogil=True)
def phis_of(th0, w0):
    """``phi_of`` of every element: (n,) φ0 ∈ [0, π) of the starts (θ0 rad, w0 units of n)."""
    ph0 = np.empty(th0.size)
    for i in range(th0.size):
        ph0[i] = phi_of(th0[i], w0[i])
    return ph0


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
    survival function of the stickiness study that reads its histograms)."""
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
