"""The grid studies of §2: do the captures change as the map approaches the exact one?

Both walk the same trials (same master seed, detector and census as the main ensemble)
on other grids and set their statistics beside the grid's errors; every row is made by
one builder (``grid_row``: walks, dω error against the fidelity test's direct
integrations, area error det J − 1 at high spin and in the bulk).

The convergence study (``convergence_study``)
    coarser tables subsampled from ours (``convergence_levels``: every k_ω-th ω and
    k_φ-th φ node per band), the first ``convergence_trials`` trials cut at
    ``convergence_max_orbits`` orbits; the reference row is our table.

The refinement sequence (``refinement``)
    four grids, each walked by two maps, the B-spline table (``"bspline"``) and the
    area-preserving map fitted to that grid's samples (``"symplectic"``,
    ``maps.symplectic``; exact above its seam, 800 n, the plain table below), the
    first ``refinement_trials`` trials read at ``refinement_max_orbits`` orbits and at
    the orbit counts of ``CUTS`` the walks reached, each statistic with a 95 %
    percentile-bootstrap interval over the trials (one resample of trials for all
    statistics of a row):

    ``published``
        the authors' nodes (10001 × 151 over [−1000, 1600] n: 0.26 n by π/150; the
        ``"published"`` fast map's samples, reused: no new integration), with *our*
        interpolant (periodic in φ; the repeated node φ = π dropped);
    ``coarse``
        our grid with every other ω node (``Table.subsample(2, 1)``; in bands whose
        overlap would become too short, ``coarse_factors``, the step is kept);
    ``table``
        our grid (``maps.grid.GRIDS[mode]``);
    ``fine``
        our grid with twice the ω nodes (``GridSpec.refine(2)``: only the new rows are
        integrated, ``maps.bspline.build(reuse=)``).

    φ is not refined: halving the phases of our grid changes the area error at high spin
    by 2 % and the captured fraction within its interval (the convergence rows with
    ``k_phi = 2``), halving the ω nodes multiplies the area error by 20.

Walks already run on a map are not run again: ``walked`` maps each map's key to the
walks of it (the main ensemble, the other maps', and every row's as it is made), used
when they hold at least the trials and orbits asked (a cut of a longer run is what the
shorter one finds); so the refinement's ``table`` rows read the main ensembles, and its
``coarse`` B-spline row the convergence study's walks of the same grid when it has one.
"""
from __future__ import annotations

import numpy as np

from ... import maps
from ...maps import bspline, diagnostics, symplectic
from ...maps.bspline import Table
from ...maps.grid import Band, GridSpec
from ...run import store
from .params import GRIDS
from .stats import BOOTSTRAP_SEED, bootstrap, captured_by, cut, quantile
from .table import area_error, ranges
from .walks import NAMED, run_walks

__all__ = ["GRIDS", "REFINED", "CUTS", "LABELS", "published_grid_table", "coarse_factors",
           "grid_tables", "walked_key", "walks_on", "grid_row", "convergence_study",
           "convergence_statistics", "summary", "refinement", "converged", "public"]

#: The maps walked on every grid of the refinement sequence.
REFINED = ("bspline", "symplectic")
#: Orbit counts at which the refinement's statistics are read (where the walks ran that long).
CUTS = (50_000_000, 250_000_000)
LABELS = {"published": "published nodes", "coarse": "ours, ω ×2 coarser",
          "table": "ours", "fine": "ours, ω ×2 finer"}


def _cut_name(cut_orbits):
    return {50_000_000: "5e7", 250_000_000: "2p5e8"}.get(int(cut_orbits), f"{cut_orbits:.0e}")


# ----------------------------------------------------------------------------- the grids

def published_grid_table(pub):
    """Our φ-periodic B-spline ``Table`` on the nodes and samples of ``pub`` (a
    ``maps.published.PublishedTable``).

    The published grid includes φ = π, the same orientation as φ = 0 (integrated twice:
    the two columns agree to the integration tolerance), so the last column is dropped
    and the rest is one band of ``n_phi − 1`` periodic phases.  Its nodes ``j π /
    (n_phi − 1)`` and ``ω_lo + j h`` are the published ones to an ulp.
    """
    g = pub.grid
    band = Band(g.omega_lo, g.omega_hi, (g.omega_hi - g.omega_lo) / (g.n_omega - 1),
                g.n_phi - 1)
    info = {"integrator": "published samples (planar.one_orbit)", "samples": g.key()}
    return Table(GridSpec((band,), g.rtol, g.rtol), pub.body,
                 [(pub.dw[:, :-1], pub.dphi[:, :-1])], info=info)


def coarse_factors(spec):
    """ω factors of ``coarse``: 2 in every band, or, where the doubled steps no longer
    give adjacent bands the overlap a grid needs (8 steps), 2 from the first band on
    that allows it (1 below: e.g. the CI grid, whose bands overlap by 4 n)."""
    nb = len(spec.bands)
    for first in range(nb):
        ko = [1] * first + [2] * (nb - first)
        try:
            spec.subsample(ko, 1)
        except ValueError:
            continue
        return ko
    return [1] * nb


def grid_tables(table, grids, run, *, published=None, mode="paper"):
    """``{grid: Table}`` of the refinement sequence (names from ``GRIDS``).

    ``published``: the published map whose samples make the ``published`` grid (default:
    the mode's, ``maps.load("published", ...)``); ``fine`` is loaded from the mode's
    cache or built there, integrating only the rows ``table`` lacks."""
    out = {}
    for g in grids:
        if g == "published":
            if published is None:
                published = maps.load("published", table.body, mode, n_workers=run.n_workers,
                                      executor=run.executor, verbose=False)
            out[g] = published_grid_table(published)
        elif g == "coarse":
            out[g] = table.subsample(coarse_factors(table.spec), 1)
        elif g == "table":
            out[g] = table
        elif g == "fine":
            out[g] = bspline.load_or_build(table.body, mode, spec=table.spec.refine(2),
                                           reuse=table, n_workers=run.n_workers,
                                           executor=run.executor, verbose=False)
        else:
            raise ValueError(f"refinement grids must be among {GRIDS}, got {g!r}")
    return out


# ----------------------------------------------------------------------------- the rows

def walked_key(m):
    """The key of the map ``m`` in a ``walked`` dict (``walks_on``)."""
    return store.stable_hash(m.key())


def walks_on(m, n, orbits, p, run, walked, name):
    """The first ``n`` walks on ``m`` for ``orbits`` orbits: those of ``walked`` when it
    holds at least as many, as long, else ``walks.run_walks`` memoised as ``name`` (and
    added to ``walked``).

    Parameters
    ----------
    walked : dict
        ``{walked_key(map): (walks, orbits they ran)}``.

    Returns
    -------
    (dict of ndarray, int, bool)
        The walks, the orbits they ran (>= ``orbits``) and whether they were reused.
    """
    k = walked_key(m)
    have = walked.get(k)
    if have is not None and len(have[0]["trial"]) >= n and have[1] >= orbits:
        return have[0], int(have[1]), True
    w = run_walks(m, n, orbits, p, run, name=name)
    walked[k] = (w, orbits)
    return w, orbits, False


def grid_row(t, m, fid, n, orbits, p, run, walked, name):
    """What every grid study measures of the map ``m`` on the grid of the table ``t``.

    Parameters
    ----------
    t : maps.bspline.Table
        The grid (its nodes and samples; ``m`` itself for the B-spline map).
    m : fast map
    fid : dict
        ``table.fidelity`` of the study's table: its points and direct integrations
        measure ``m``'s dω error.
    n, orbits : int
        Trials walked (``walks_on``) and the orbits they are read at.
    name : str
        Memo name of walks run here.

    Returns
    -------
    dict
        ``n_points``, ``steps_n`` (ω step of each band, n), ``rms_n``, ``rms_high_n``
        (dω error, n), ``area_error_rms_high`` / ``_mean_high`` / ``_rms_bulk`` (det J −
        1, dimensionless), ``n_trials``, ``max_orbits_run``, ``reused``; ``seconds``
        (wall, of walks run here; 0 when reused), ``walks`` and ``ran`` (orbits).
    """
    w, ran, reused = walks_on(m, n, orbits, p, run, walked, name)
    f = diagnostics.fidelity(m, reference=fid)
    rg = ranges(p.body())
    a_hi, a_mean = area_error(m, rg.area)
    a_bulk, _ = area_error(m, rg.area_bulk)
    return {"n_points": t.spec.n_points, "steps_n": [b.step for b in t.spec.bands],
            "rms_n": f["rms_n"], "rms_high_n": f["rms_high_n"], "area_error_rms_high": a_hi,
            "area_error_mean_high": a_mean, "area_error_rms_bulk": a_bulk, "n_trials": n,
            "max_orbits_run": float(ran), "reused": bool(reused),
            "seconds": 0.0 if reused else float(w["seconds"]), "walks": w, "ran": ran}


def _pick(row, names):
    return {k: row[k] for k in names}


# ----------------------------------------------------------------------------- convergence

#: What a convergence row keeps of ``grid_row``.
_CONVERGENCE = ("n_points", "rms_n", "rms_high_n", "area_error_rms_high", "area_error_mean_high")


def convergence_study(table, fid, p, run, walked):
    """Coarser tables subsampled from ``table`` (``convergence_levels``) against their
    errors and their capture statistics (``grid_row``; the coarser grids' walks memoised
    as ``captures-convergence``).

    Returns
    -------
    (list of dict, float)
        One row per grid, the table first: ``grid``, ``k_omega``, ``k_phi``, ``n_points``,
        ``rms_n``, ``rms_high_n`` (n), ``area_error_rms_high`` / ``_mean_high``
        (dimensionless), and of the first ``convergence_trials`` walks cut at
        ``convergence_max_orbits``: ``fraction_captured``, ``capture_q25`` /
        ``capture_q50`` (orbits; None among the uncaptured), ``regular_fraction``,
        ``named_fraction``, ``unclassified_fraction``, ``low_end_fraction``; and the
        wall seconds of the walks run here.
    """
    n = min(p.convergence_trials, p.n_trials)
    orbits = p.convergence_max_orbits
    one = [1] * len(table.spec.bands)
    levels = [("table", one, one, table)] + [
        (f"k_omega={list(ko)}, k_phi={list(kp)}", ko, kp, table.subsample(ko, kp))
        for ko, kp in p.convergence_levels]
    rows, seconds = [], 0.0
    for label, ko, kp, t in levels:
        r = grid_row(t, t, fid, n, orbits, p, run, walked, "captures-convergence")
        seconds += r["seconds"]
        c = cut(r["walks"], n, orbits, p)
        kd = c["kind"]
        rows.append({"grid": label, "k_omega": ko, "k_phi": kp, **_pick(r, _CONVERGENCE),
                     "fraction_captured": float(np.mean(c["captured"])),
                     "capture_q25": quantile(c["onset"], 0.25),
                     "capture_q50": quantile(c["onset"], 0.5),
                     "regular_fraction": float(np.mean(kd == "regular")),
                     "named_fraction": float(np.mean(np.isin(kd, NAMED))),
                     "unclassified_fraction": float(np.mean(kd == "chaotic")),
                     "low_end_fraction": float(np.mean(kd == "low_end"))})
    return rows, seconds


def convergence_statistics(rows):
    """Range of the captured fraction across grids and, with more than two grids, its
    Spearman rank correlation with the area-preservation error at high spin."""
    fc = np.array([r["fraction_captured"] for r in rows])
    ae = np.array([r["area_error_rms_high"] for r in rows])
    out = {"convergence_fraction_captured_range": [float(fc.min()), float(fc.max())]}
    if len(rows) > 2:
        from scipy.stats import spearmanr
        out["convergence_capture_vs_area_error_spearman"] = float(spearmanr(ae, fc)[0])
    return out


# ----------------------------------------------------------------------------- refinement

#: What a refinement row keeps of ``grid_row``.
_REFINEMENT = ("n_points", "steps_n", "rms_n", "rms_high_n", "area_error_rms_high",
               "area_error_rms_bulk", "n_trials", "max_orbits_run", "reused")


def summary(walks, n, orbits, ran, p, n_bootstrap, seed=BOOTSTRAP_SEED):
    """Statistics of the first ``n`` walks cut at ``orbits`` (they ran ``ran`` ≥
    ``orbits`` orbits at most), with bootstrap intervals.

    Returns
    -------
    dict
        ``cut_orbits``; ``fraction_captured`` (by ``orbits``), ``capture_orbits_q25`` /
        ``_q50`` (orbits; None among the uncaptured), ``regular_fraction`` and
        ``low_end_fraction`` (census of the cut walks), each with its ``_ci``;
        ``fraction_captured_by_<cut>`` and its ``_ci`` for every cut of ``CUTS`` (None
        where the walks did not run that long); ``_captured``, the per-trial flags at
        ``orbits`` (for ``converged``; ``public`` drops them).
    """
    c = cut(walks, n, orbits, p)
    cuts = [orbits] + [x for x in CUTS if x != orbits and x <= ran]
    cap_at = [c["captured"]] + [captured_by(walks, n, x) for x in cuts[1:]]
    on = c["onset"]
    reg, low = c["kind"] == "regular", c["kind"] == "low_end"

    def values(idx):
        row = [np.quantile(on[idx], q, method="inverted_cdf") for q in (0.25, 0.5)]
        row += [np.mean(reg[idx]), np.mean(low[idx])]
        return np.array(row + [np.mean(a[idx]) for a in cap_at])

    ci = bootstrap(values, n, n_bootstrap, np.random.default_rng(seed))
    out = {"cut_orbits": float(orbits),
           "fraction_captured": float(np.mean(cap_at[0])), "fraction_captured_ci": ci[4],
           "capture_orbits_q25": quantile(on, 0.25), "capture_orbits_q25_ci": ci[0],
           "capture_orbits_q50": quantile(on, 0.5), "capture_orbits_q50_ci": ci[1],
           "regular_fraction": float(np.mean(reg)), "regular_fraction_ci": ci[2],
           "low_end_fraction": float(np.mean(low)), "low_end_fraction_ci": ci[3]}
    for x in CUTS:
        name = f"fraction_captured_by_{_cut_name(x)}"
        if x in cuts:
            j = cuts.index(x)
            out[name], out[name + "_ci"] = float(np.mean(cap_at[j])), ci[4 + j]
        else:
            out[name], out[name + "_ci"] = None, [None, None]
    out["_captured"] = cap_at[0]      # per trial, for paired comparisons (not stored)
    return out


def refinement(table, fid, p, run, walked, *, published=None, fitted=None):
    """The refinement sequence (see the module notes).

    Parameters
    ----------
    table : maps.bspline.Table
        The mode's table (grid ``table``).
    fid : dict
        ``table.fidelity(table, ...)``: its points and direct integrations measure
        every grid's dω error.
    p : Params
        ``refinement_grids``, ``refinement_trials``, ``refinement_max_orbits``, and the
        detector, seed, census and bootstrap of the section.
    run : Run
    walked : dict
        Walks already run (``walks_on``); the rows' walks are added.
    published : maps.published.PublishedTable, optional
        The map whose samples make the ``published`` grid (default: the mode's).
    fitted : maps.symplectic.SymplecticMap, optional
        The area-preserving map already fitted to ``table`` (its seam is every grid's);
        default: fitted here, at the body's seam (``maps.symplectic.seam_for``).

    Returns
    -------
    (list of dict, float)
        One row per (grid, map): ``grid``, ``label``, ``kind``, ``n_points``,
        ``steps_n`` (ω step of each band, n), ``rms_n``, ``rms_high_n`` (dω error,
        n), ``area_error_rms_high`` / ``_bulk`` (det J − 1), ``n_trials``,
        ``max_orbits_run`` (orbits the walks ran, ≥ the cut), ``reused`` (the walks
        came from another stage) and ``summary``'s statistics; and the wall seconds of
        the walks run here and of the fine grid's new rows, whenever they ran (cached).
    """
    n = min(p.refinement_trials, p.n_trials)
    orbits = p.refinement_max_orbits
    tabs = grid_tables(table, p.refinement_grids, run, published=published, mode=p.mode)
    seam = symplectic.seam_for(table.body) if fitted is None else fitted.seam
    rows = []
    seconds = float(tabs["fine"].info.get("build_seconds") or 0.0) if "fine" in tabs else 0.0
    for g in p.refinement_grids:
        t = tabs[g]
        for kind in REFINED:
            if kind == "bspline":
                m = t
            elif g == "table" and fitted is not None:
                m = fitted
            else:
                m = symplectic.build(t, seam)
            r = grid_row(t, m, fid, n, orbits, p, run, walked, "captures-refinement")
            seconds += r["seconds"]
            rows.append({"grid": g, "label": LABELS[g], "kind": kind, **_pick(r, _REFINEMENT),
                         **summary(r["walks"], n, orbits, r["ran"], p, p.bootstrap)})
    return rows, seconds


def converged(rows, n_bootstrap=2000, seed=BOOTSTRAP_SEED):
    """Per map: the fraction captured on every grid with its interval, and the change
    from ``table`` to ``fine`` with a *paired* bootstrap interval (the same trials
    walk both grids, so the trials are resampled together).  The fraction has
    converged when that interval contains 0.

    Parameters
    ----------
    rows : list of dict
        ``refinement``'s rows, with their per-trial ``_captured`` flags.

    Returns
    -------
    dict
        ``{kind: {grid: value, grid + "_ci": [lo, hi], ..., "change": fine − table,
        "change_ci": [lo, hi], "converged": bool}}`` (the last three None without both
        grids).
    """
    out, flags = {}, {}
    for r in rows:
        d = out.setdefault(r["kind"], {})
        d[r["grid"]], d[r["grid"] + "_ci"] = r["fraction_captured"], r["fraction_captured_ci"]
        flags[(r["kind"], r["grid"])] = np.asarray(r["_captured"], dtype=float)
    for kind, d in out.items():
        a, b = flags.get((kind, "table")), flags.get((kind, "fine"))
        if a is None or b is None:
            d["change"] = d["change_ci"] = d["converged"] = None
            continue
        diff = b - a
        ci = bootstrap(lambda idx: np.array([np.mean(diff[idx])]), diff.size, n_bootstrap,
                       np.random.default_rng(seed))[0]
        d["change"], d["change_ci"] = float(np.mean(diff)), ci
        d["converged"] = bool(ci[0] <= 0.0 <= ci[1])
    return out


def public(rows):
    """The rows without their per-trial flags (what the results file keeps)."""
    return [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
