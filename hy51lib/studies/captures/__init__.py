"""Paper §2 (Figs. 1–2): long random walks of the spin with the fast tuple map, captures.

The experiment of ``notebooks/captures.py``, one module per part, each importing only
those above it:

``params``
    the parameters (``Params``, ``DEFAULTS``, ``validate``) and what a run runs with
    (``Run``: cache folder, workers, executor);
``table``
    the table of the one-orbit map (bicubic B-splines of dω and δφ over a banded (ω, φ)
    grid), its fidelity against fresh direct integrations, the area error of any map;
``walks``
    the ensemble (N walks from θ0 uniform in [0, π), ω0 uniform in ``omega0_range``,
    seeded per trial, each walked until the published capture detector fires, until
    ``max_orbits`` or until it leaves the table), the census of its end states, their
    confirmation by the ODE and their permanence under the map, the slow end by direct
    integration, the example walk of Fig. 1, and walks that never stop (the ODE's own:
    ground truth);
``stats``
    the statistics of one ensemble (any map), the bootstrap, walks cut short;
``grids``
    the convergence study (coarser tables) and the refinement sequence (the published
    nodes, coarser, ours, finer; two maps on each);
``arbiter``, ``stickiness``
    the ODE's verdict on a map's captures; how long the quiet runs of a map last;
``compare``
    the same protocol on the other fast maps, and the one-sentence verdict.

``compute`` runs the stages in order and names their values for the results file in
one table, ``RESULTS``.  Every heavy intermediate is memoised under
``run.paths.cache_folder(mode, "captures")`` by a hash of everything that changes it
(``run.store.memo``); the walks and integrations are checkpointed as they finish, so an
interrupted paper run resumes.
"""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np

from ...core.dop853 import INTEGRATOR_VERSION
from ...maps import bspline
from ...run import ensemble, paths
from .compare import LABEL_RULE, ground_truth, map_block, ode_arbiter, other_maps, sticky, \
    verdict
from .grids import LABELS, convergence_statistics, convergence_study, converged, public, \
    refinement, walked_key
from .params import DEFAULTS, OTHER_MAPS, Params, Run, validate
from .stats import bootstrap, cut, quantile, quantile_ci, statistics
from .table import fidelity, impulse_surface, load_table, ranges
from .walks import KINDS, census, confirm_by_ode, example_walk, kinds_of, low_end, onsets, \
    load_average, pack, permanence, regular_states, run_walks, walker_ns_per_orbit

__all__ = ["Params", "Run", "DEFAULTS", "KINDS", "OTHER_MAPS", "LABELS", "RESULTS", "validate",
           "compute", "run_walks", "pack", "census", "kinds_of", "onsets", "statistics",
           "quantile", "quantile_ci", "bootstrap", "cut", "walker_ns_per_orbit", "load_average",
           "verdict"]

#: Errors of the table kept from its fidelity test (n, rad; ``fidelity_stats``).
_FIDELITY = ("rms_n", "max_n", "rms_high_n", "max_high_n", "rms_dw_n", "relative_rms",
             "dphi_rms_rad", "dphi_max_rad", "dphi_rms_high_rad")
#: Parameters the results file records (``parameters``).
_RECORDED = (
    "name", "e", "period_days", "sigma", "a_au", "n_trials", "max_orbits", "master_seed", "continue_orbits", "convergence_trials",
    "convergence_max_orbits", "classify_theta_concentration", "omega0_range", "band_n",
    "rate_rad_per_day", "quiet_orbits", "keep", "confirm_orbits", "low_end_max_n",
    "fidelity_points", "map_kinds", "symplectic_trials", "symplectic_max_orbits",
    "published_trials", "published_max_orbits", "halforbit_trials", "halforbit_max_orbits", "arbiter_captures", "arbiter_ode_orbits",
    "arbiter_gali_orbits", "arbiter_map_orbits", "arbiter_split_n", "entry_gali_orbits",
    "ode_walks", "ode_walks_orbits", "ode_walks_stage", "stickiness_trials", "stickiness_orbits",
    "stickiness_quiets", "stickiness_fit_range", "refinement_grids", "refinement_trials",
    "refinement_max_orbits")


def compute(params, *, table=None, maps=None) -> dict:
    """Run every experiment of the section.

    Parameters
    ----------
    params : dict or Params
        Parameters (``validate`` is applied).
    table : hy51lib.maps.bspline.Table, optional
        The map to walk instead of the mode's table (a small grid for tests, another
        grid); its body must be the parameters' body (``Params.body``).
    maps : dict, optional
        ``{kind: map}`` for the other kinds of ``map_kinds`` instead of the mode's
        (tests); a kind not in it is built (the area-preserving map fitted to ``table``).

    Returns
    -------
    dict
        ``results``: every statistic of ``results/<mode>/captures.json`` (``RESULTS``);
        ``parameters``: what the JSON records of the run; and for the figures: ``table``
        (the Table), ``detector_rate_n`` (n per orbit), ``fidelity`` (the sample of
        ``maps.diagnostics.fidelity``), ``impulse`` (``table.impulse_surface``),
        ``walks`` and ``census`` (per trial), ``kinds``, ``onset`` (capture orbit per
        trial, inf if none), ``regular_onset``, ``regular_states`` (n) and
        ``regular_order`` (q of each regular state), ``low_end`` (the direct
        integrations of the slow end), ``confirm``, ``escape``, ``example``
        (``walks.example_walk``), ``convergence`` (rows), ``convergence_trials``,
        ``maps`` (``compare.other_maps``), ``ranges`` (``table.ranges``: the spins of
        the fidelity and area tests), ``arbiter`` (``compare.ode_arbiter``),
        ``stickiness`` (``compare.sticky``, or None), ``refinement`` (rows),
        ``ode_walks`` (``compare.ground_truth``: the ODE's walks beside the maps').
    """
    p = validate(params).resolved()      # "auto" ranges derived from the body
    t_start = time.perf_counter()
    body = p.body()
    run = Run(paths.cache_folder(p.mode, "captures"), p.n_workers or ensemble.default_workers())
    if table is None:
        table, table_seconds = load_table(body, p.mode, run)
    else:
        if not isinstance(table, bspline.Table):
            raise ValueError(f"table must be a hy51lib.maps.bspline.Table, "
                             f"got {type(table).__name__}")
        if table.body.key() != body.key():
            raise ValueError(f"table belongs to {table.body}, not to the parameters' body "
                             f"{body}")
        table_seconds = 0.0
    info = dict(table.info)
    fid = fidelity(table, p, run)
    fid_stats = {k: float(fid[k]) for k in _FIDELITY}
    ens = run_walks(table, p.n_trials, p.max_orbits, p, run)
    rows = census(ens, p.classify_theta_concentration, p.low_end_max_n)
    conf = confirm_by_ode(ens, rows, body, p, run)
    esc = permanence(table, ens, p, run)
    low = low_end(body, p, run)
    st = statistics(ens, rows, confirm=conf, escape=esc, n_bootstrap=p.bootstrap)
    onset, reg_on = onsets(ens, rows)
    ex = example_walk(table, ens, rows, reg_on)
    walked = {walked_key(table): (ens, p.max_orbits)}     # walks any grid row may reuse
    conv, conv_seconds = convergence_study(table, fid, p, run, walked)
    # the same protocol on the other fast maps, and the ODE's verdict on every map's captures
    others = other_maps(table, body, p, run, maps=maps)
    walked.update({walked_key(d["map"]): (d["walks"], p.trials(k)[1]) for k, d in others.items()})
    blocks = {"bspline": map_block(table, ens, rows, p, p.n_trials, p.max_orbits, escape=esc),
              **{k: d["block"] for k, d in others.items()}}
    ensembles = {"bspline": {"map": table, "walks": ens}, **others}
    arb = ode_arbiter(ensembles, body, p, run)
    counts = {k: _counts(a) for k, a in arb.items()}
    truth = ground_truth(ensembles, body, p, run)
    stick = sticky(others, p, run)
    ref_rows, ref_seconds = refinement(
        table, fid, p, run, walked, published=others.get("published", {}).get("map"),
        fitted=others.get("symplectic", {}).get("map"))
    refined, ref_public = converged(ref_rows, p.bootstrap), public(ref_rows)

    s = SimpleNamespace(**locals())
    results = {}
    for name, value in RESULTS:
        results.update(value(s) if name == "*" else {name: value(s)})
    states, order = regular_states(rows)
    return {"results": results,
            "parameters": {**{k: getattr(p, k) for k in _RECORDED},
                           "table_grid": table.spec.key(), "integrator": INTEGRATOR_VERSION},
            "table": table, "table_seconds": table_seconds, "table_info": info,
            "detector_rate_n": p.detector().rate_n(body), "fidelity": fid,
            "ranges": ranges(body),
            "fidelity_stats": fid_stats, "impulse": impulse_surface(table), "walks": ens,
            "census": rows, "kinds": kinds_of(rows), "onset": onset, "regular_onset": reg_on,
            "regular_states": states, "regular_order": order, "low_end": low,
            "confirm": conf, "escape": esc, "example": ex, "convergence": conv,
            "convergence_trials": min(p.convergence_trials, p.n_trials), "maps": others,
            "arbiter": arb, "stickiness": stick, "refinement": ref_public,
            "ode_walks": truth}


def _counts(a):
    """An arbiter's verdict without its per-capture arrays (its entry test's too)."""
    out = {q: v for q, v in a.items() if q != "per_capture"}
    if a.get("entry") is not None:
        out["entry"] = {q: v for q, v in a["entry"].items() if q != "per_capture"}
    return out


def _insert_after(d, key, extra):
    """``d`` with the items of ``extra`` inserted after ``key`` (keeps the file's order)."""
    out = {}
    for k, v in d.items():
        out[k] = v
        if k == key:
            out.update(extra)
    return out


def _compute_seconds(s):
    """Wall seconds of every computation behind the results, whenever it ran (read from
    the caches): {stage: seconds}."""
    out = {"table_build": s.info.get("build_seconds"), "ensemble": float(s.ens["seconds"]),
           "convergence": s.conv_seconds, "confirm": float(s.conf["seconds"]),
           "escape": float(s.esc["seconds"])}
    for k, d in s.others.items():
        out[f"ensemble_{k}"] = float(d["walks"]["seconds"])
        out[f"escape_{k}"] = float(d["escape"]["seconds"])
    for k, a in s.arb.items():
        out[f"arbiter_{k}"] = float(a["per_capture"]["seconds"])
        out[f"entry_{k}"] = float(a["entry"]["per_capture"]["seconds"])
    if s.truth is not None:
        out["ode_walks"] = s.truth["task_seconds"]
    if s.stick is not None:
        out["stickiness"] = s.stick["seconds"]
    out["refinement"] = s.ref_seconds
    return out


#: The results file, in its order: (name, value of the stages ``s`` of ``compute``); the
#: name ``"*"`` merges a dict of results (a whole statistics block, or none of it).
RESULTS = (
    ("body", lambda s: s.p.body().as_dict()),
    ("n_trials", lambda s: s.p.n_trials),
    ("max_orbits", lambda s: float(s.p.max_orbits)),
    ("sigma", lambda s: s.p.sigma),
    ("*", lambda s: _insert_after(s.st, "omega_min_trial_median_n", {
        "direct_low_end_omega_min_n": float(np.min(s.low["omega_min"])),
        "direct_low_end_fraction_below_2n": float(np.mean(s.low["frac_below_2"]))})),
    ("continue_orbits", lambda s: float(s.p.continue_orbits)),
    ("table_rms_error_high_n", lambda s: s.fid_stats["rms_high_n"]),
    ("table_max_error_high_n", lambda s: s.fid_stats["max_high_n"]),
    ("table_rms_error_n", lambda s: s.fid_stats["rms_n"]),
    ("table_max_error_n", lambda s: s.fid_stats["max_n"]),
    ("table_relative_rms_error", lambda s: s.fid_stats["relative_rms"]),
    ("table_dphi_rms_error_rad", lambda s: s.fid_stats["dphi_rms_rad"]),
    ("table_build_seconds", lambda s: s.info.get("build_seconds")),
    ("table_ms_per_orbit_core", lambda s: s.info.get("ms_per_orbit_core")),
    ("table_n_orbits", lambda s: int(s.table.spec.n_points)),
    ("ensemble_seconds", lambda s: float(s.ens["seconds"])),
    ("ns_per_orbit_core", lambda s: walker_ns_per_orbit(s.ens)),
    ("ns_per_orbit_core_wall", lambda s: walker_ns_per_orbit(s.ens, wall=True)),
    ("load_average_1min", lambda s: load_average(s.ens)),
    ("orbits_simulated", lambda s: float(int(s.ens["n_orbits"].sum()))),    # the B-spline map's
    ("orbits_simulated_by_map", lambda s: {k: b["orbits_simulated"] for k, b in s.blocks.items()}),
    ("orbits_simulated_total", lambda s: float(sum(b["orbits_simulated"] for b in s.blocks.values()))),
    ("example_trial", lambda s: s.ex["trial"]),
    ("example_capture_orbits", lambda s: s.ex["onset"] if s.ex["captured"] else None),
    ("convergence", lambda s: s.conv),
    ("convergence_max_orbits", lambda s: float(s.p.convergence_max_orbits)),
    ("*", lambda s: convergence_statistics(s.conv)),
    ("table_area_error_rms_high", lambda s: s.conv[0]["area_error_rms_high"]),
    ("*", lambda s: s.blocks),                      # "bspline", then the map_kinds
    ("ode_arbiter", lambda s: s.counts),
    ("refinement", lambda s: s.ref_public),
    ("refinement_converged", lambda s: s.refined),
    ("ode_walks", lambda s: s.truth),
    ("verdict", lambda s: verdict(s.blocks, s.counts)),
    ("verdict_rule", lambda s: LABEL_RULE),
    ("*", lambda s: {} if s.stick is None else {
        "stickiness_exponent": s.stick["exponent"],
        "stickiness_exponent_ci": s.stick["exponent_ci"],
        "stickiness": {k: s.stick[k] for k in (
            "n_walks", "orbits", "runs", "censored_runs", "fit_range", "fit_span",
            "fit_points", "per_quiet", "ensemble_checked", "ensemble_mismatches")}}),
    ("wall_seconds", lambda s: time.perf_counter() - s.t_start),   # this call (reads caches)
    ("compute_seconds", _compute_seconds),
    ("compute_seconds_total", lambda s: float(sum(v for v in _compute_seconds(s).values()
                                                  if v))),
)
