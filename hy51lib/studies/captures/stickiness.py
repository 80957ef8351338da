"""Stickiness of a fast map's captures (§2): how long quiet runs last.

On an area-preserving map a chaotic orbit cannot enter an island; it can only stick to
its edge, and the time it stays near the edge has a power-law distribution: the
survival P(τ > t) of the recurrence times falls as t^(−γ) with γ ≈ 1.4–2 (Chirikov &
Shepelyansky 1984; Cristadoro & Ketzmerick 2008: 1.57 asymptotically).  A "capture" of
such a map is a quiet run that happened to last ``quiet`` orbits, and the walk leaves
again.  On a map that creates attractors, runs that reach an attractor never end.

For the first ``n`` walks of an ensemble, from their own initial states and for their
own number of orbits, the capture detector runs along the walk without ever stopping
(``fastmap.quiet_runs``):

* the lengths of all quiet runs (the spin inside the detector's band), histogrammed in
  log bins, and the length of the run still going on at the end (censored);
* their survival function by the Kaplan–Meier estimator over the bins (``survival``),
  and the exponent γ of a least-squares power law log S = c − γ log t over
  ``fit_range`` (``power_law_fit``), with a percentile-bootstrap interval over walks;
* per detector threshold: the fraction of walks it would declare captured, the median
  orbit of the declaration, and the fraction of those declared that leave the band
  again later in the walk (with the median orbits they stayed after the declaration).

The walks are the map's reference step chained chunk to chunk, which is the ensemble
walker's arithmetic; ``stickiness`` checks it: where a threshold equals the ensemble's
own detector, every declaration must fall at the ensemble's capture orbit, a walk the
ensemble captured later (or never) must not be declared captured, and where the orbits
are the ensemble's every uncaptured walk must end in the ensemble's final state
(``ensemble_mismatches`` counts the trials where that fails; 0 expected).
"""
from __future__ import annotations

import math
import time

import numpy as np

from ... import fastmap
from ..._validate import check_int, check_real
from ...run import ensemble, paths, store
from .params import Run

__all__ = ["VERSION", "sticky_task", "survival", "power_law_fit", "stickiness"]

#: Bumped whenever a change alters the statistics (part of the cache key).
VERSION = 1

_BOOTSTRAP_SEED = 11


def sticky_task(task):
    """One walk through ``fastmap.quiet_runs``: ``(map, θ0, ω0, orbits, detector,
    quiets, per_decade, n_decades)`` → dict of small arrays and numbers."""
    m, th0, w0, orbits, det, quiets, per_decade, n_decades = task
    q = fastmap.quiet_runs(m, th0, w0, orbits, det, quiets=quiets, per_decade=per_decade,
                           n_decades=n_decades)
    return {"hist": q.hist, "open_run": q.open_run, "declared": q.declared,
            "declared_onset": q.declared_onset, "left": q.left, "n_orbits": q.n_orbits,
            "left_table": q.reason == "left_table", "omega": q.omega,
            "omega_min": q.omega_min, "omega_max": q.omega_max}


def survival(hist, open_runs, per_decade):
    """Kaplan–Meier survival of quiet-run lengths from log-binned counts.

    Parameters
    ----------
    hist : (n_bins,) or (n_walks, n_bins) int
        Completed runs per bin (bin b: lengths in [10^(b/d), 10^((b+1)/d)), d =
        ``per_decade``); summed over walks.
    open_runs : array_like of int
        Lengths of the censored runs (one per walk, 0: none).
    per_decade : int

    Returns
    -------
    t, s : ndarray
        The bins' lower edges (orbits) and S(t) = P(τ >= t) there (S(1) = 1).  An event
        in a bin is taken to happen before a run censored in the same bin.
    """
    d = np.asarray(hist, dtype=float)
    if d.ndim == 2:
        d = d.sum(axis=0)
    nb = d.size
    c = np.zeros(nb)
    for L in np.asarray(open_runs, dtype=float).ravel():
        if L >= 1:
            c[fastmap.log_bin(L, per_decade, nb)] += 1
    at_risk = np.cumsum((d + c)[::-1])[::-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        step = np.where(at_risk > 0, 1.0 - d / at_risk, 1.0)
    s = np.concatenate([[1.0], np.cumprod(step)[:-1]])
    return 10.0 ** (np.arange(nb) / per_decade), s


def power_law_fit(t, s, lo, hi):
    """The least-squares line log10 S = c − γ log10 t over lo <= t <= hi where S > 0.
    Returns (γ, c, points used); NaN with fewer than 3 points."""
    t, s = np.asarray(t, dtype=float), np.asarray(s, dtype=float)
    use = (t >= lo) & (t <= hi) & (s > 0)
    if use.sum() < 3:
        return math.nan, math.nan, int(use.sum())
    slope, c = np.polyfit(np.log10(t[use]), np.log10(s[use]), 1)
    return float(-slope), float(c), int(use.sum())


def stickiness(m, walks, *, n_walks, n_orbits, detector, quiets=(20_000, 200_000, 2_000_000),
               fit_range=(1e2, 1e7), per_decade=10, n_decades=9, n_bootstrap=2000,
               ensemble_quiet=None, ensemble_orbits=None, run=Run()):
    """The stickiness statistics of the first ``n_walks`` walks of an ensemble on ``m``.

    Parameters
    ----------
    m : fast map (``fastmap.check_map``)
    walks : dict of ndarray
        The ensemble (``walks.pack``): ``theta0``, ``omega0``, ``reason``,
        ``n_orbits``, ``capture_orbit``, ``omega`` (its initial states are walked again).
    n_walks, n_orbits : int
        Walks (>= 1; at most the ensemble's) and orbits of each (>= 1).
    detector : fastmap.CaptureDetector
        Band and rate.
    quiets : sequence of int
        Detector thresholds compared (orbits).
    fit_range : (float, float)
        Run lengths of the power-law fit (orbits), 1 <= lo < hi.
    per_decade, n_decades : int
        Histogram bins.
    n_bootstrap : int
        Resamples of walks for the exponent's interval.
    ensemble_quiet, ensemble_orbits : int, optional
        The ensemble's own threshold and orbits: where the threshold is one here and
        the ensemble walked at least ``n_orbits``, the walks are checked against it
        (declarations; final states too when the orbits are equal).
    run : Run
        Workers and executor of the walks; with ``run.cache``, memoise there
        (``run.store.memo``) and checkpoint every finished walk meanwhile.

    Returns
    -------
    dict
        ``exponent``, ``exponent_ci``, ``fit_intercept`` (c), ``fit_range``,
        ``fit_span`` (the run lengths actually fitted: S > 0), ``fit_points``, ``n_walks``,
        ``orbits``, ``runs`` (completed), ``survival_t``, ``survival``, ``per_quiet`` (one
        dict per threshold: ``quiet``, ``fraction_declared``, ``declared_q50``,
        ``fraction_left_again``, ``stay_q50``), ``ensemble_checked``,
        ``ensemble_mismatches``, ``seconds``, ``per_walk`` (the arrays).
    """
    fastmap.check_map(m)
    n_walks = check_int("n_walks", n_walks, 1)
    n_orbits = check_int("n_orbits", n_orbits, 1)
    quiets = [check_int("quiets", q, 1) for q in quiets]
    lo = check_real("fit_range[0]", fit_range[0], 1.0)
    hi = check_real("fit_range[1]", fit_range[1], lo, lo_open=True)
    n_walks = min(n_walks, int(np.asarray(walks["theta0"]).size))
    th0 = np.asarray(walks["theta0"], dtype=float)[:n_walks]
    w0 = np.asarray(walks["omega0"], dtype=float)[:n_walks]
    key = dict(kind="stickiness", version=VERSION, map=m.key(), theta0=th0, omega0=w0,
               n_orbits=n_orbits, band=detector.band_n, rate=detector.rate_n(m.body),
               quiets=quiets, per_decade=per_decade, n_decades=n_decades,
               walker=m.ensemble_key())

    def walk():
        t0 = time.perf_counter()
        tasks = [(m, float(th0[i]), float(w0[i]), n_orbits, detector, tuple(quiets),
                  per_decade, n_decades) for i in range(n_walks)]
        # one walk per batch, checkpointed beside the memo: an interrupted run resumes
        ck = {} if run.cache is None else dict(checkpoint_dir=paths.checkpoint_folder(run.cache),
                                               job_key=key)
        res = ensemble.run_tasks(sticky_task, tasks, executor=run.executor,
                                 n_workers=run.n_workers, batch_size=1,
                                 desc=f"quiet runs of {n_walks} {m.kind} walks", **ck)
        out = {k: np.array([r[k] for r in res]) for k in res[0]}
        out["seconds"] = time.perf_counter() - t0
        return out

    d = walk() if run.cache is None else store.memo(run.cache, f"stickiness-{m.kind}", key, walk)
    hist, open_run = d["hist"], d["open_run"]
    t, s = survival(hist, open_run, per_decade)
    gamma, c0, npts = power_law_fit(t, s, lo, hi)
    used = t[(t >= lo) & (t <= hi) & (s > 0)]
    span = [float(used.min()), float(used.max())] if used.size else [math.nan, math.nan]
    rng = np.random.default_rng(_BOOTSTRAP_SEED)
    boot = []
    for _ in range(n_bootstrap):
        ix = rng.integers(0, n_walks, n_walks)
        g = power_law_fit(*survival(hist[ix], open_run[ix], per_decade), lo, hi)[0]
        boot.append(g)
    boot = np.array(boot)
    boot = boot[np.isfinite(boot)]
    ci = ([float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))]
          if boot.size else [math.nan, math.nan])
    per_quiet = []
    for i, q in enumerate(quiets):
        dec = d["declared"][:, i]
        got = dec >= 0
        left = d["left"][:, i]
        per_quiet.append({
            "quiet": q, "fraction_declared": float(got.mean()),
            "declared_q50": float(np.median(dec[got])) if got.any() else None,
            "fraction_left_again": float((left[got] >= 0).mean()) if got.any() else None,
            "stay_q50": (float(np.median((left - dec)[got & (left >= 0)]))
                         if (got & (left >= 0)).any() else None)})
    checked = mismatches = 0
    if ensemble_quiet in quiets and ensemble_orbits is not None and ensemble_orbits >= n_orbits:
        iq = quiets.index(ensemble_quiet)
        for i in range(n_walks):
            reason = str(walks["reason"][i])
            if reason == "captured" and int(walks["n_orbits"][i]) <= n_orbits:
                ok = (d["declared"][i, iq] == int(walks["n_orbits"][i])
                      and d["declared_onset"][i, iq] == int(walks["capture_orbit"][i]))
            elif reason == "max_orbits" and ensemble_orbits == n_orbits:
                ok = (d["declared"][i, iq] < 0
                      and float(d["omega"][i]) == float(walks["omega"][i]))
            elif reason in ("captured", "max_orbits"):
                # the ensemble walked on past these walks' end (captured later, or not
                # at all): nothing may be declared within them
                ok = d["declared"][i, iq] < 0
            else:
                continue
            checked += 1
            mismatches += int(not ok)
    return {"exponent": gamma, "exponent_ci": ci, "fit_intercept": c0, "fit_range": [lo, hi],
            "fit_span": span, "fit_points": npts,
            "n_walks": n_walks, "orbits": n_orbits, "runs": int(hist.sum()),
            "censored_runs": int(np.sum(open_run > 0)),
            "survival_t": t, "survival": s, "per_quiet": per_quiet,
            "ensemble_checked": checked, "ensemble_mismatches": mismatches,
            "seconds": float(d["seconds"]), "per_walk": d}
