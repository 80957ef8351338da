"""The statistics of §2: of one ensemble (any map of the problem), and of walks cut short.

* ``quantile`` (inverted CDF: an observed value, None among the uncaptured) and
  ``bootstrap``, the one percentile-bootstrap of the section: 95 % intervals of any
  statistics of the trials, resampled with one generator consumed in a fixed order
  (``quantile_ci`` is its interval of one quantile);
* ``statistics``: fractions, capture-time quantiles with their intervals, the regular
  end states and the checks, written so that the same function serves any ensemble;
* ``cut``: the first n walks as if each had run ``orbits`` orbits at most, their census
  redone (a capture completed by then is what the shorter run finds: same trajectories),
  which the grid studies and the maps' blocks read.
"""
from __future__ import annotations

import math

import numpy as np

from ... import fastmap
from .walks import KINDS, NAMED, census, kinds_of, onsets

__all__ = ["BOOTSTRAP_SEED", "quantile", "bootstrap", "quantile_ci", "statistics",
           "captured_by", "cut", "logrank_binned"]

#: Seed of the resamples of the bootstrap intervals (changing it is a new experiment).
BOOTSTRAP_SEED = 1


def quantile(x, q):
    """The ``q`` quantile of ``x`` (inverted CDF: an observed value), None when it falls
    among the uncaptured trials (stored as inf)."""
    v = float(np.quantile(x, q, method="inverted_cdf"))
    return v if math.isfinite(v) else None


def _end(v):
    return float(v) if math.isfinite(v) else None


def bootstrap(values, n, n_resamples, rng):
    """95 % percentile-bootstrap intervals of statistics of ``n`` trials.

    Parameters
    ----------
    values : callable
        ``values(idx) -> array_like, shape (k,)``: the statistics of the trials ``idx``
        (inf: undefined, e.g. a quantile among the uncaptured).
    n : int
        Trials (>= 1); each resample draws ``n`` of them with replacement.
    n_resamples : int
    rng : numpy.random.Generator
        Consumed in order, one ``rng.integers(0, n, n)`` per resample.

    Returns
    -------
    list of [lo, hi]
        One per statistic (inverted CDF of the resampled values: observed values);
        None where an end is undefined.
    """
    draws = np.array([values(rng.integers(0, n, n)) for _ in range(n_resamples)])
    lo, hi = np.quantile(draws, [0.025, 0.975], axis=0, method="inverted_cdf")
    return [[_end(a), _end(b)] for a, b in zip(lo, hi)]


def quantile_ci(x, q, n_resamples, rng):
    """``bootstrap`` interval of the ``q`` quantile of ``x`` (m,) over its entries (capture
    orbits, inf: not captured); ``[None, None]`` when ``x`` is empty (nothing drawn)."""
    if x.size == 0:
        return [None, None]
    return bootstrap(lambda idx: [np.quantile(x[idx], q, method="inverted_cdf")],
                     x.size, n_resamples, rng)[0]


def statistics(walks, rows, *, confirm=None, escape=None, n_bootstrap=2000,
               seed=BOOTSTRAP_SEED) -> dict:
    """The statistics of one ensemble of walks (any map of the problem).

    Parameters
    ----------
    walks : dict of ndarray
        ``walks.run_walks``'s arrays (one row per trial).
    rows : list
        ``walks.census(walks, ...)``.
    confirm, escape : dict of ndarray, optional
        ``walks.confirm_by_ode`` and ``walks.permanence`` of these walks; their
        fractions are added when given.
    n_bootstrap : int
        Resamples of the 95 % intervals.
    seed : int
        Seed of the resamples (one generator for all intervals, in a fixed order).

    Returns
    -------
    dict
        ``fraction_captured`` / ``_left_table`` / ``_max_orbits``;
        ``capture_orbits_q25/q50/q90`` (orbits; None if among the uncaptured) and their
        ``_ci``; ``regular_fraction``, ``regular_capture_orbits_q90`` / ``_median`` and
        their ``_ci``; ``switching``/``jumping``/``unclassified``/``low_end_fraction``;
        ``regular_kappa1_fraction``, ``regular_aligned_fraction``;
        ``lowest_regular_state_n`` and its commensurability, ``highest_regular_state_n``,
        ``low_end_state_n`` (n); ``omega_min_n``/``omega_max_n`` (extremes over the
        walks) and their trial medians (n); ``regular_fraction_of_captured``,
        ``named_fraction_of_captured``; ``end_states`` (θ_ap mod π in rad, ω_ap in n of
        the captured walks); with ``confirm``/``escape``: ``ode_*_fraction``,
        ``escaped_after_capture_fraction`` and ``escaped_after_capture_by_kind``
        ({kind: [escaped, of]}).
    """
    rng = np.random.default_rng(seed)
    reason = walks["reason"]
    captured = reason == "captured"
    onset, reg_on = onsets(walks, rows)
    kind = kinds_of(rows)
    is_reg = kind == "regular"
    reg = [r for r in rows if r and r["kind"] == "regular"]
    reg_states = np.array([r["omega_mean"] for r in reg])
    low_states = np.array([r["omega_mean"] for r in rows if r and r["kind"] == "low_end"])
    st = {"fraction_captured": float(np.mean(captured)),
          "fraction_left_table": float(np.mean(reason == "left_table")),
          "fraction_max_orbits": float(np.mean(reason == "max_orbits"))}
    for q, name in ((0.25, "q25"), (0.5, "q50"), (0.9, "q90")):
        st[f"capture_orbits_{name}"] = quantile(onset, q)
        st[f"capture_orbits_{name}_ci"] = quantile_ci(onset, q, n_bootstrap, rng)
    st["regular_fraction"] = float(np.mean(is_reg))
    st["regular_capture_orbits_q90"] = quantile(reg_on, 0.9) if reg_on.size else None
    st["regular_capture_orbits_q90_ci"] = quantile_ci(reg_on, 0.9, n_bootstrap, rng)
    st["regular_capture_orbits_median"] = quantile(reg_on, 0.5) if reg_on.size else None
    st["regular_capture_orbits_median_ci"] = quantile_ci(reg_on, 0.5, n_bootstrap, rng)
    st["switching_fraction"] = float(np.mean(kind == "switching"))
    st["jumping_fraction"] = float(np.mean(kind == "jumping"))
    st["unclassified_fraction"] = float(np.mean(kind == "chaotic"))
    st["low_end_fraction"] = float(np.mean(kind == "low_end"))
    st["regular_kappa1_fraction"] = (float(np.mean([r["order"] == 1 for r in reg]))
                                     if reg_states.size else None)
    st["regular_aligned_fraction"] = (float(np.mean([r["orientation"] == "aligned" for r in reg]))
                                      if reg_states.size else None)
    if reg_states.size:
        j = int(np.argmin(reg_states))
        st["lowest_regular_state_n"] = float(reg_states[j])
        st["lowest_regular_commensurability"] = reg[j]["commensurability"]
        st["highest_regular_state_n"] = float(reg_states.max())
    else:
        st["lowest_regular_state_n"] = None
        st["lowest_regular_commensurability"] = None
    st["low_end_state_n"] = float(np.median(low_states)) if low_states.size else None
    st["omega_min_n"] = float(walks["omega_min"].min())
    st["omega_max_n"] = float(walks["omega_max"].max())
    st["omega_min_trial_median_n"] = float(np.median(walks["omega_min"]))
    st["omega_max_trial_median_n"] = float(np.median(walks["omega_max"]))
    n_cap = max(int(np.sum(captured)), 1)
    st["regular_fraction_of_captured"] = float(np.sum(is_reg) / n_cap)
    st["named_fraction_of_captured"] = float(np.sum(np.isin(kind, NAMED)) / n_cap)
    cap_idx = np.nonzero(captured)[0]
    # final aphelion states of the captured walks: the atlas's cross-check reads them
    st["end_states"] = {"theta_ap_rad": [float(x) for x in np.mod(walks["theta"][cap_idx], math.pi)],
                        "omega_ap_n": [float(x) for x in walks["omega"][cap_idx]]}
    if confirm is not None:
        has = bool(cap_idx.size)
        st["ode_confirmed_fraction"] = float(np.mean(confirm["confirmed"])) if has else None
        st["ode_in_band_fraction"] = float(np.mean(confirm["inside"])) if has else None
        st["ode_same_class_fraction"] = float(np.mean(confirm["same_class"])) if has else None
        named = np.array([kind[i] != "chaotic" for i in cap_idx], dtype=bool)
        st["ode_confirmed_fraction_of_named"] = (float(np.mean(confirm["confirmed"][named]))
                                                 if named.any() else None)
    if escape is not None:
        st["escaped_after_capture_fraction"] = (float(np.mean(escape["escaped"]))
                                                if cap_idx.size else None)
        ck = kind[cap_idx]
        st["escaped_after_capture_by_kind"] = {
            k: [int(np.sum(escape["escaped"][ck == k])), int(np.sum(ck == k))]
            for k in KINDS if np.any(ck == k)}
    return st


def captured_by(walks, n, orbits):
    """Whether each of the first ``n`` walks was captured within ``orbits`` orbits, (n,) bool
    (the detector declares a capture at the walk's last orbit)."""
    return (walks["reason"][:n] == "captured") & (walks["n_orbits"][:n] <= orbits)


def cut(walks, n, orbits, p):
    """The first ``n`` walks as if each had run ``orbits`` orbits at most, with their census.

    Parameters
    ----------
    walks : dict of ndarray
        ``walks.run_walks``'s arrays, of walks that ran ``orbits`` orbits or more.
    n, orbits : int
    p : Params
        The census's ``classify_theta_concentration`` and ``low_end_max_n``.

    Returns
    -------
    dict of ndarray, shape (n,)
        ``captured`` (bool, by ``orbits``), ``onset`` (capture orbit, inf if not
        captured by then) and ``kind`` (``walks.kinds_of`` of the census of the cut
        walks).
    """
    cap = captured_by(walks, n, orbits)
    on = np.where(cap, walks["capture_orbit"][:n], np.inf).astype(float)
    sub = {k: v[:n] for k, v in walks.items() if np.ndim(v) and len(v) == len(walks["trial"])}
    sub["reason"] = np.where(cap, "captured", "max_orbits")
    kind = kinds_of(census(sub, p.classify_theta_concentration, p.low_end_max_n))
    return {"captured": cap, "onset": on, "kind": kind}


def logrank_binned(hist_a, open_a, hist_b, open_b, per_decade):
    """The log-rank test of two samples of quiet-run lengths, from log-binned counts.

    Parameters
    ----------
    hist_a, hist_b : (n_bins,) or (n_walks, n_bins) int
        Completed runs per bin (``fastmap.QuietRuns.hist``; summed over walks).
    open_a, open_b : array_like of int
        The censored runs' lengths (one per walk, 0: none).
    per_decade : int

    Returns
    -------
    dict
        ``statistic`` (χ² with one degree of freedom), ``p_value``, ``events_a`` /
        ``events_b`` and ``expected_a`` (under the null of one survival law).

    Notes
    -----
    The bins are the event times (ties within a bin, Mantel's variance for ties), and a
    run censored in a bin is at risk in it, as in ``stickiness.survival``.  The runs of
    one walk are taken as independent (they are separated by excursions out of the
    band); where they are not, the p-value is too small.  Tested against
    ``scipy.stats.logrank`` on unbinned samples whose lengths sit on bin edges
    (tests/studies/test_study_entry.py).
    """
    from scipy.stats import chi2

    def prep(h, c):
        d = np.asarray(h, dtype=float)
        d = d.sum(axis=0) if d.ndim == 2 else d
        cen = np.zeros(d.size)
        for L in np.asarray(c, dtype=float).ravel():
            if L >= 1:
                cen[fastmap.log_bin(L, per_decade, d.size)] += 1
        at_risk = np.cumsum((d + cen)[::-1])[::-1]
        return d, at_risk

    da, ra = prep(hist_a, open_a)
    db, rb = prep(hist_b, open_b)
    if da.size != db.size:
        raise ValueError(f"the two histograms have {da.size} and {db.size} bins")
    d, r = da + db, ra + rb
    use = r > 0
    e_a = np.where(use, d * ra / np.where(use, r, 1.0), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = np.where(use & (r > 1), d * (ra / r) * (1 - ra / r) * (r - d) / (r - 1), 0.0)
    var = float(v.sum())
    o_minus_e = float(da.sum() - e_a.sum())
    stat = o_minus_e ** 2 / var if var > 0 else 0.0
    return {"statistic": stat, "p_value": float(chi2.sf(stat, 1)) if var > 0 else 1.0,
            "events_a": int(da.sum()), "events_b": int(db.sum()),
            "expected_a": float(e_a.sum())}
