"""The fast maps compared (§2): the same protocol on every map, and the ODE's verdict.

``other_maps`` walks the maps of ``map_kinds`` (the area-preserving map fitted to our
table, the authors' published map) exactly as the main ensemble (seeds, detector, census,
continued walks); ``map_block`` is the statistics block of any map's ensemble;
``ode_arbiter`` asks the equation of motion about every map's captures (``arbiter``),
``sticky`` measures how long the area-preserving map's quiet runs last
(``stickiness``); ``verdict`` writes the one-sentence answer from those numbers.
"""
from __future__ import annotations

import math

import numpy as np

from ...maps import load as load_map
from ...maps import symplectic
from . import arbiter, entry, stickiness
from .stats import captured_by, logrank_binned, statistics
from .table import area_error, ranges
from .walks import PER_DECADE, census, example_walk, ode_walks, onsets, permanence, \
    load_average, quiet_walks, regular_states, run_walks, walker_ns_per_orbit

__all__ = ["map_block", "other_maps", "ode_arbiter", "ground_truth", "survival_of", "sticky",
           "verdict", "LABEL_RULE", "MIN_N"]

#: Keys of ``statistics`` left out of a map's block (the per-capture lists).
_BLOCK_SKIP = ("end_states",)


def map_block(m, walks, rows, p, n_trials, max_orbits, escape=None):
    """The statistics block of one map's ensemble.

    Parameters
    ----------
    m : fast map
    walks, rows : the ensemble (``walks.run_walks``) and its census
    p : Params
        The bootstrap's resamples.
    n_trials, max_orbits : int
        The ensemble's trials and orbits per trial.
    escape : dict of ndarray, optional
        ``walks.permanence`` of these walks.

    Returns
    -------
    dict
        ``kind``, ``n_trials``, ``max_orbits``, ``statistics``'s keys but the end
        states, ``fraction_captured_by_5e7``, the map's area errors (``area_error_rms`` /
        ``_mean`` at high spin, ``_bulk`` in the chaotic bulk; dimensionless),
        ``orbits_simulated``, ``ensemble_seconds``, its walker's ``ns_per_orbit_core`` and
        the machine's ``load_average_1min`` meanwhile.
    """
    st = statistics(walks, rows, escape=escape, n_bootstrap=p.bootstrap)
    out = {"kind": m.kind, "n_trials": n_trials, "max_orbits": float(max_orbits)}
    out.update({k: v for k, v in st.items() if k not in _BLOCK_SKIP})
    out["fraction_captured_by_5e7"] = float(
        captured_by(walks, n_trials, min(50_000_000, max_orbits)).mean())
    # a map not periodic in φ (the published one) has no derivative across φ = 0 ≡ π
    margin = 1e-4 if m.kind == "published" else 0.0
    rg = ranges(p.body())
    out["area_error_rms"], out["area_error_mean"] = area_error(m, rg.area, phi_margin=margin)
    out["area_error_rms_bulk"], out["area_error_mean_bulk"] = area_error(
        m, rg.area_bulk, phi_margin=margin)
    out["orbits_simulated"] = float(walks["n_orbits"].sum())
    out["ensemble_seconds"] = float(walks["seconds"])
    out["ns_per_orbit_core"] = walker_ns_per_orbit(walks)
    out["load_average_1min"] = load_average(walks)
    return out


def other_maps(table, body, p, run, maps=None):
    """The ensembles of the other fast maps (``map_kinds``), walked like the main one
    (memoised as ``captures-<kind>``).

    Parameters
    ----------
    table : maps.bspline.Table
        The main (B-spline) table; the area-preserving map is fitted to it.
    body : Body
    p : Params
    run : Run
    maps : dict, optional
        ``{kind: map}`` to use instead of building them (tests).

    Returns
    -------
    dict
        ``{kind: {"map", "walks", "rows", "escape", "block", "example",
        "regular_states", "regular_order"}}``: ``escape`` its captures continued
        (``walks.permanence``), ``block`` (``map_block``), ``example`` that map's walk
        for Fig. 1 (``walks.example_walk``), the regular states (n) and their q those of
        Fig. 2.
    """
    out = {}
    for kind in p.map_kinds:
        if maps is not None and kind in maps:
            m = maps[kind]
        elif kind == "symplectic":
            m = symplectic.build(table)
        else:
            m = load_map(kind, body, p.mode, n_workers=run.n_workers, executor=run.executor)
        n, orbits = p.trials(kind)
        w = run_walks(m, n, orbits, p, run, name=f"captures-{kind}")
        rows = census(w, p.classify_theta_concentration, p.low_end_max_n)
        states, order = regular_states(rows)
        # its captures continued as the main ensemble's are: do they leave again?
        esc = permanence(m, w, p, run)
        out[kind] = {"map": m, "walks": w, "rows": rows, "escape": esc,
                     "block": map_block(m, w, rows, p, n, orbits, escape=esc),
                     "example": example_walk(m, w, rows, onsets(w, rows)[1]),
                     "regular_states": states, "regular_order": order}
    return out


def ode_arbiter(ensembles, body, p, run):
    """``arbiter.arbiter`` on the captures of every map, and the entry test
    (``entry.entry``) on those regular under the ODE: ``{kind: verdict}``, the entry
    test's counts under ``"entry"``.

    ``ensembles``: ``{kind: {"map": fast map, "walks": its ensemble}}``."""
    out = {}
    for kind, d in ensembles.items():
        a = arbiter.arbiter(
            d["map"], d["walks"], body, n_captures=p.arbiter_captures,
            ode_orbits=p.arbiter_ode_orbits, gali_orbits=p.arbiter_gali_orbits,
            map_orbits=p.arbiter_map_orbits, band_n=p.band_n, run=run,
            split_n=p.arbiter_split_n)
        pc = a["per_capture"]
        idx = arbiter.select(d["walks"], p.arbiter_captures, p.arbiter_split_n)
        a["entry"] = entry.entry(
            d["map"], d["walks"], idx, arbiter.regular_by_rule(pc),
            pc["ode_omega_max"] - pc["ode_omega_min"], pc["band_lo"], pc["band_hi"], body,
            gali_orbits=p.entry_gali_orbits, long_orbits=p.arbiter_gali_orbits,
            ode_orbits=p.arbiter_ode_orbits, threshold=a["threshold"], run=run)
        out[kind] = a
    return out


def survival_of(q, quiet):
    """The quiet runs of a set of never-stopped walks (``walks.pack_quiet``): their
    Kaplan–Meier survival and the walks the detector of threshold ``quiet`` declares
    captured.

    Returns
    -------
    dict
        ``t`` (orbits, the bins' lower edges) and ``s`` (P(τ >= t)), ``runs`` (completed
        runs), ``censored`` (runs open at the horizon), ``declared_fraction`` and
        ``declared_left_fraction`` (of those, the share whose quiet run then ended),
        ``omega_min_n``, ``omega_max_n``.
    """
    t, s = stickiness.survival(q["hist"], q["open_run"], PER_DECADE)
    j = [int(x) for x in q["quiets"]].index(int(quiet))
    dec = np.asarray(q["declared"])[:, j] >= 0
    left = np.asarray(q["left"])[:, j] >= 0
    keep = s > 0
    return {"t": [float(x) for x in t[keep]], "s": [float(x) for x in s[keep]],
            "runs": int(np.asarray(q["hist"]).sum()),
            "censored": int(np.sum(np.asarray(q["open_run"]) > 0)),
            "declared_fraction": float(dec.mean()),
            "declared_left_fraction": float(left[dec].mean()) if dec.any() else None,
            "omega_min_n": float(np.min(q["omega_min"])),
            "omega_max_n": float(np.max(q["omega_max"]))}


def ground_truth(ensembles, body, p, run):
    """The equation of motion walked with no map, beside every map, on the same starts.

    The first ``ode_walks`` trials' starts, walked ``ode_walks_orbits`` orbits each and
    never stopped, by the ODE (``walks.ode_walks``: the Taylor kernel at the mode's
    table tolerance, checkpointed every ``ode_walks_stage`` orbits; the same memo as
    the ground-truth section's) and by every map of ``ensembles``
    (``walks.quiet_walks``), the capture detector run along.  Each map's quiet-run
    lengths are set against the ODE's by the log-rank test (``stats.logrank_binned``).

    Returns
    -------
    dict or None
        ``n_walks``, ``orbits_per_walk``, ``total_orbits`` (of the ODE), ``quiet``
        (the detector's threshold), ``survival`` (``{"ode" or kind: survival_of}``),
        ``p_value`` and ``logrank`` per map, ``task_seconds`` of the ODE walks; None
        when ``ode_walks`` is 0.
    """
    if not p.ode_walks:
        return None
    from ...maps.grid import GRIDS
    q_ode = ode_walks(body, p, run, n_walks=p.ode_walks, n_orbits=p.ode_walks_orbits,
                      stage=p.ode_walks_stage, rtol=GRIDS[p.mode].rtol)
    sets = {"ode": q_ode}
    for kind, d in ensembles.items():
        sets[kind] = quiet_walks(d["map"], p.ode_walks, p.ode_walks_orbits, p, run,
                                 name=f"captures-quiet-{kind}")
    out = {"n_walks": p.ode_walks, "orbits_per_walk": float(p.ode_walks_orbits),
           "total_orbits": float(np.sum(q_ode["n_orbits"])), "quiet": p.quiet_orbits,
           "survival": {k: survival_of(q, p.quiet_orbits) for k, q in sets.items()},
           "logrank": {}, "p_value": {},
           "task_seconds": float(q_ode["task_seconds"])}
    for kind in ensembles:
        lr = logrank_binned(sets[kind]["hist"], sets[kind]["open_run"], q_ode["hist"],
                            q_ode["open_run"], PER_DECADE)
        out["logrank"][kind] = lr
        out["p_value"][kind] = lr["p_value"]
    return out


def sticky(others, p, run):
    """``stickiness.stickiness`` on the area-preserving map's ensemble (None when
    ``map_kinds`` leaves that map out), checked against it where the detector and orbits
    coincide."""
    if "symplectic" not in others:
        return None
    d = others["symplectic"]
    return stickiness.stickiness(
        d["map"], d["walks"], n_walks=p.stickiness_trials, n_orbits=p.stickiness_orbits,
        detector=p.detector(), quiets=p.stickiness_quiets,
        fit_range=p.stickiness_fit_range, n_bootstrap=p.bootstrap,
        ensemble_quiet=p.quiet_orbits, ensemble_orbits=p.symplectic_max_orbits, run=run)


#: Fewer examined captures than this and a map's label is "undetermined".
MIN_N = 20
#: The rule of a map's label (``verdict``), as the results file states it.
LABEL_RULE = (f"undetermined with fewer than {MIN_N} captures examined; else map-made when the "
              "Clopper-Pearson 95 % interval of the share the ODE calls regular (GALI(2) and "
              "the frequency drift both) lies above 1/2, sticky when it lies below 1/2, "
              "mixed when it contains 1/2")


def label(n, ci):
    """A map's label by ``LABEL_RULE`` from its examined captures ``n`` and the interval
    ``ci`` of the share regular under the ODE."""
    if n < MIN_N:
        return "undetermined"
    if ci[0] > 0.5:
        return "map-made"
    if ci[1] < 0.5:
        return "sticky"
    return "mixed"


def verdict(blocks, arbiter_counts):
    """The §2 verdict as data: one entry per map, its label from ``LABEL_RULE``.

    Parameters
    ----------
    blocks : dict
        ``{kind: map_block}``.
    arbiter_counts : dict
        ``{kind: ode_arbiter's counts}`` (with ``entry``, the entry test's counts, where
        it ran).

    Returns
    -------
    dict
        ``{kind: {"n", "regular", "regular_fraction", "regular_ci", "n_high", "n_low",
        "entry_map_error_fraction", "entry_map_error_fraction_ci",
        "entry_map_error_fraction_long", "entries", "left_again", "low_end",
        "fraction_captured", "label"}}`` (the label by ``LABEL_RULE``).  ``regular``
        counts the captures regular by both indicators where the frequency analysis ran
        (else by GALI(2)); ``left_again`` is the share of the map's captures that leave
        their band when the map goes on (``escaped_after_capture_fraction``),
        ``low_end`` the share of its captures below ``low_end_max_n``
        (``low_end_fraction``).  Prose is rendered from it in ``publish.verdict``.
    """
    out = {}
    for kind, a in arbiter_counts.items():
        n = int(a["n"])
        reg = int(a.get("regular_both", a["regular"]))
        ci = arbiter.clopper_pearson(reg, n)
        e = a.get("entry") or {}
        b = blocks.get(kind, {})
        out[kind] = {"n": n, "regular": reg, "regular_fraction": reg / n if n else None,
                     "regular_ci": ci, "n_high": a.get("n_high"), "n_low": a.get("n_low"),
                     "entries": e.get("entries"),
                     "entry_map_error_fraction": e.get("map_error_fraction"),
                     "entry_map_error_fraction_ci": e.get("map_error_fraction_ci"),
                     "entry_map_error_fraction_long": e.get("map_error_fraction_long"),
                     "left_again": b.get("escaped_after_capture_fraction"),
                     "low_end": b.get("low_end_fraction"),
                     "fraction_captured": b.get("fraction_captured"),
                     "label": label(n, ci)}
    return out
