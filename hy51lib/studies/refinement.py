"""Convergence to the exact map: capture statistics on a refinement sequence of grids.

If the captures of §2 are physics, a better map must keep them; if the map makes them,
they must change as the map approaches the exact one.  This stage walks the same
trials (same master seed, detector and census as the main ensemble) on four grids,
for two maps on each:

``published``
    the authors' nodes (10001 × 151 over [−1000, 1600] n: 0.26 n by π/150; the
    ``"published"`` fast map's samples, reused: no new integration), with *our*
    interpolant (periodic in φ; the repeated node φ = π dropped);
``coarse``
    our grid with every other ω node (``Table.subsample(2, 1)``; in bands whose overlap
    would become too short, ``coarse_factors``, the step is kept);
``table``
    our grid (``maps.grid.GRIDS[mode]``);
``fine``
    our grid with twice the ω nodes (``GridSpec.refine(2)``: only the new rows are
    integrated, ``maps.bspline.build(reuse=)``).

φ is not refined: halving the phases of our grid changes the area error at high spin
by 2 % and the captured fraction within its interval (the ``convergence`` rows of the
captures study, ``k_phi = 2``), halving the ω nodes multiplies the area error by 20.

The maps are the B-spline table (``"bspline"``) and the area-preserving map fitted to
that grid's samples (``"symplectic"``, ``maps.symplectic``; exact above its seam,
800 n, the plain table below).  Each row gives the grid's errors (dω against the
captures study's direct integrations; RMS of det J − 1 at high spin and in the bulk)
and the statistics of its first ``n_trials`` walks cut at the orbit counts of
``CUTS`` that the walks reached, each with a 95 % percentile-bootstrap interval over
the trials (one resample of trials for all statistics of a row).

Walks already run elsewhere are reused, not rerun: the main ensemble for
(``bspline``, ``table``), the area-preserving map's ensemble for (``symplectic``,
``table``), the convergence study's level ``k_omega = 2`` for (``bspline``,
``coarse``), through the same memo keys.  Checked by
``tests/studies/test_study_refinement.py``.
"""
from __future__ import annotations

import math

import numpy as np

from .. import maps
from ..maps import bspline, diagnostics
from ..maps.bspline import Table
from ..maps.grid import Band, GridSpec
from . import captures as cap

__all__ = ["GRIDS", "KINDS", "CUTS", "LABELS", "published_grid_table", "coarse_factors",
           "grid_tables",
           "summary", "refinement", "converged", "public"]

#: The grids of the sequence (the authors' nodes, then ours from coarse to fine) and the
#: maps walked on each.
GRIDS = ("published", "coarse", "table", "fine")
KINDS = ("bspline", "symplectic")
#: Orbit counts at which the statistics are read (where the walks ran that long).
CUTS = (50_000_000, 250_000_000)
LABELS = {"published": "published nodes", "coarse": "ours, ω ×2 coarser",
          "table": "ours", "fine": "ours, ω ×2 finer"}


def _cut_name(cut):
    return {50_000_000: "5e7", 250_000_000: "2p5e8"}.get(int(cut), f"{cut:.0e}")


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


def grid_tables(table, grids=GRIDS, *, published=None, mode="paper", n_workers=None):
    """``{grid: Table}`` of the sequence.

    ``published``: the published map whose samples make the ``published`` grid (default:
    the mode's, ``maps.load("published", ...)``); ``fine`` is loaded from the
    mode's cache or built there, integrating only the rows ``table`` lacks."""
    out = {}
    for g in grids:
        if g == "published":
            if published is None:
                published = maps.load("published", table.body, mode, n_workers=n_workers,
                                      verbose=False)
            out[g] = published_grid_table(published)
        elif g == "coarse":
            out[g] = table.subsample(coarse_factors(table.spec), 1)
        elif g == "table":
            out[g] = table
        elif g == "fine":
            out[g] = bspline.load_or_build(table.body, mode, spec=table.spec.refine(2),
                                           reuse=table, n_workers=n_workers, verbose=False)
        else:
            raise ValueError(f"refinement grids must be among {GRIDS}, got {g!r}")
    return out


def _bootstrap(values, n, n_resamples, rng):
    """95 % percentile intervals of the statistics ``values(idx) -> ndarray`` (inf:
    undefined, e.g. a quantile among the uncaptured) over ``n_resamples`` resamples
    ``idx`` of the ``n`` trials (``rng`` consumed in a fixed order).  Returns one
    ``[lo, hi]`` per statistic, None where an end is undefined."""
    draws = np.array([values(rng.integers(0, n, n)) for _ in range(n_resamples)])
    lo, hi = np.quantile(draws, [0.025, 0.975], axis=0, method="inverted_cdf")
    return [[float(a) if math.isfinite(a) else None, float(b) if math.isfinite(b) else None]
            for a, b in zip(lo, hi)]


def summary(walks, n, orbits, ran, p, n_bootstrap, seed=cap.BOOTSTRAP_SEED):
    """Statistics of the first ``n`` walks cut at ``orbits`` (they ran ``ran`` ≥
    ``orbits`` orbits at most), with bootstrap intervals.

    Returns
    -------
    dict
        ``fraction_captured`` (by ``orbits``), ``capture_orbits_q25`` / ``_q50``
        (orbits; None among the uncaptured), ``regular_fraction`` and
        ``low_end_fraction`` (census of the end states), each with its ``_ci``; ``fraction_captured_by_<cut>`` and its ``_ci``
        for every cut of ``CUTS`` (None where the walks did not run that long);
        ``_captured``, the per-trial flags at ``orbits`` (for ``converged``; ``public``
        drops them).
    """
    reason, done = walks["reason"][:n], walks["n_orbits"][:n]
    cuts = [orbits] + [c for c in CUTS if c != orbits and c <= ran]
    cap_at = [(reason == "captured") & (done <= c) for c in cuts]
    on = np.where(cap_at[0], walks["capture_orbit"][:n], np.inf).astype(float)
    sub = {k: v[:n] for k, v in walks.items() if np.ndim(v) and len(v) == len(walks["trial"])}
    sub["reason"] = np.where(cap_at[0], "captured", "max_orbits")
    kind = cap.kinds_of(cap.census(sub, p["classify_theta_concentration"],
                                   p["low_end_max_n"]))
    reg, low = kind == "regular", kind == "low_end"

    def values(idx):
        row = [np.quantile(on[idx], q, method="inverted_cdf") for q in (0.25, 0.5)]
        row += [np.mean(reg[idx]), np.mean(low[idx])]
        return np.array(row + [np.mean(c[idx]) for c in cap_at])

    ci = _bootstrap(values, n, n_bootstrap, np.random.default_rng(seed))
    out = {"cut_orbits": float(orbits),
           "fraction_captured": float(np.mean(cap_at[0])), "fraction_captured_ci": ci[4],
           "capture_orbits_q25": cap.quantile(on, 0.25), "capture_orbits_q25_ci": ci[0],
           "capture_orbits_q50": cap.quantile(on, 0.5), "capture_orbits_q50_ci": ci[1],
           "regular_fraction": float(np.mean(reg)), "regular_fraction_ci": ci[2],
           "low_end_fraction": float(np.mean(low)), "low_end_fraction_ci": ci[3]}
    for cut in CUTS:
        name = f"fraction_captured_by_{_cut_name(cut)}"
        if cut in cuts:
            j = cuts.index(cut)
            out[name], out[name + "_ci"] = float(np.mean(cap_at[j])), ci[4 + j]
        else:
            out[name], out[name + "_ci"] = None, [None, None]
    out["_captured"] = cap_at[0]      # per trial, for paired comparisons (not stored)
    return out


def refinement(table, fid, p, cache, n_workers, *, reuse=None, published=None,
               seam=None):
    """The refinement sequence (see the module notes).

    Parameters
    ----------
    table : tables.Table
        The mode's table (grid ``table``).
    fid : dict
        ``captures.fidelity(table, ...)``: its points and direct integrations measure
        every grid's dω error.
    p : dict
        The captures study's validated parameters (detector, seed, census, bootstrap;
        ``refinement_grids``, ``refinement_trials``, ``refinement_max_orbits``).
    reuse : dict, optional
        ``{(grid, kind): (walks, max_orbits)}``: walks already run (``captures.
        run_walks``) on that map, used instead of walking it again when they hold at
        least the trials and orbits asked (a cut of a longer run is what the shorter
        one finds).
    published : published.PublishedTable, optional
        The map whose samples make the ``published`` grid (default: the mode's).
    seam : float
        Seam of the area-preserving maps (units of n; ``maps.symplectic.build``).

    Returns
    -------
    (list of dict, float)
        One row per (grid, kind): ``grid``, ``label``, ``kind``, ``n_points``,
        ``steps_n`` (ω step of each band, n), ``rms_n``, ``rms_high_n`` (dω error,
        n), ``area_error_rms_high`` / ``_bulk`` (det J − 1), ``n_trials``,
        ``max_orbits_run`` (orbits the walks ran, ≥ the cut), ``reused`` (the walks
        came from another stage) and ``summary``'s statistics; and the wall seconds of
        the walks run here and of the fine grid's new rows, whenever they ran (cached).
    """
    from ..maps import symplectic as sym
    n = min(p["refinement_trials"], p["n_trials"])
    orbits = int(p["refinement_max_orbits"])
    tabs = grid_tables(table, p["refinement_grids"], published=published, mode=p["mode"],
                       n_workers=n_workers)
    nb = len(table.spec.bands)
    # the convergence study walks this grid already (same memo key: same map and trials)
    coarse_done = [coarse_factors(table.spec), [1] * nb] in p["convergence_levels"] and (
        min(p["convergence_trials"], p["n_trials"]) == n
        and int(p["convergence_max_orbits"]) == orbits)
    rows = []
    seconds = float(tabs["fine"].info.get("build_seconds") or 0.0) if "fine" in tabs else 0.0
    for g in p["refinement_grids"]:
        t = tabs[g]
        for kind in KINDS:
            m = t if kind == "bspline" else sym.build(t, sym.SEAM_N if seam is None else seam)
            have = (reuse or {}).get((g, kind))
            if have is not None and len(have[0]["trial"]) >= n and have[1] >= orbits:
                w, ran, reused = have[0], int(have[1]), True
            else:
                reused = coarse_done and (g, kind) == ("coarse", "bspline")
                name = "captures-convergence" if reused else "captures-refinement"
                w, ran = cap.run_walks(m, n, orbits, p, cache, n_workers, name=name), orbits
                seconds += 0.0 if reused else float(w["seconds"])
            f = diagnostics.fidelity(m, reference=fid)
            a_hi, _ = cap.area_error(m)
            a_bulk, _ = cap.area_error(m, cap.AREA_RANGE_BULK)
            row = {"grid": g, "label": LABELS[g], "kind": kind, "n_points": t.spec.n_points,
                   "steps_n": [b.step for b in t.spec.bands], "rms_n": f["rms_n"],
                   "rms_high_n": f["rms_high_n"], "area_error_rms_high": a_hi,
                   "area_error_rms_bulk": a_bulk, "n_trials": n, "max_orbits_run": float(ran),
                   "reused": bool(reused)}
            row.update(summary(w, n, orbits, ran, p, p["bootstrap"]))
            rows.append(row)
    return rows, seconds


def converged(rows, n_bootstrap=2000, seed=cap.BOOTSTRAP_SEED):
    """Per kind: the fraction captured on every grid with its interval, and the change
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
        ci = _bootstrap(lambda idx: np.array([np.mean(diff[idx])]), diff.size, n_bootstrap,
                        np.random.default_rng(seed))[0]
        d["change"], d["change_ci"] = float(np.mean(diff)), ci
        d["converged"] = bool(ci[0] <= 0.0 <= ci[1])
    return out


def public(rows):
    """The rows without their per-trial flags (what the results file keeps)."""
    return [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
