"""Paper §2 (Figs. 1–2): long random walks of the spin with the fast tuple map, captures.

The experiment of ``notebooks/captures.py``:

1. the table of the one-orbit map (``maps.bspline.load_or_build``: bicubic B-splines of dω and
   δφ over a banded (ω, φ) grid) and its fidelity against fresh direct integrations;
2. the ensemble (``run_walks``): N walks from θ0 uniform in [0, π), ω0 uniform in
   ``omega0_range``, seeded per trial, each walked until the published capture detector
   fires, until ``max_orbits`` or until it leaves the table;
3. the census of the end states (``census``: the classifier on the last ``keep`` map
   states; spins below ``low_end_max_n`` are low-end stalls), their confirmation by a
   direct integration (``confirm_by_ode``) and their permanence under the map
   (``permanence``); the slow end of the chaotic range by direct integration
   (``low_end``);
4. the statistics of one ensemble (``statistics``: fractions, capture-time quantiles
   with percentile-bootstrap intervals, the regular end states, the checks), written so
   that the same function serves any ensemble (another map of the same problem, a
   coarser table);
5. the convergence study (``convergence_study``): coarser subsampled tables against
   their value error, area-preservation error and capture statistics;
6. the data of the figures: the impulse surface, the example walk of Fig. 1;
7. the same protocol on the other fast maps (``other_maps``), the ODE's verdict on their
   captures (``ode_arbiter``, ``studies.arbiter``) and the stickiness of the
   area-preserving map's quiet runs (``sticky``, ``studies.stickiness``).

Every heavy intermediate is memoised under ``run.paths.cache_folder(mode, "captures")``
by a hash of everything that changes it (``run.store.memo``); the ensemble walks are
checkpointed per group, so an interrupted paper run resumes.
"""
from __future__ import annotations

import math
import time
from functools import partial

import numpy as np

from .. import HY51, classify, fastmap, planar
from ..maps import bspline, diagnostics
from ..maps import load as load_map
from ..maps.grid import GRIDS as TABLE_GRIDS
from .._validate import with_defaults, check_int, check_names, check_real, check_seed
from ..core.dop853 import INTEGRATOR_VERSION
from ..run import ensemble, paths, store

__all__ = ["DEFAULTS", "KINDS", "validate", "compute", "load_table", "fidelity",
           "impulse_surface", "area_error", "detector_of", "pack", "run_walks", "census",
           "kinds_of", "confirm_task", "confirm_by_ode", "permanence", "low_end", "quantile",
           "bootstrap_ci", "onsets", "statistics", "truncated_summary", "convergence_study",
           "convergence_statistics", "example_walk", "OTHER_MAPS", "map_block", "other_maps",
           "ode_arbiter", "sticky", "verdict", "regular_states"]

#: The paper's parameters (the ``parameters`` cell of ``notebooks/captures.py``).
DEFAULTS = dict(
    mode="paper",
    n_trials=512,                   # random-walk trials
    max_orbits=250_000_000,         # orbits per trial at most
    sigma=0.2,                      # triaxiality (B - A)/C
    master_seed=2006,               # per-trial seeds: ensemble.trial_rng(master_seed, i)
    omega0_range=[0.0, 970.0],      # initial aphelion spin, uniform (units of n)
    band_n=2.0,                     # capture detector: half-width of the band (n)
    rate_rad_per_day=1e-4,          # ... largest move of its centre per orbit (rad/d)
    quiet_orbits=200_000,           # ... orbits inside the band that make a capture
    keep=2000,                      # last map states kept per trial for the classifier
    group_size=32,                  # trials per task (checkpointed as they finish)
    lanes=8,                        # walks interleaved per core
    confirm_orbits=200,             # direct-integration orbits confirming each end state
    confirm_margin_n=0.05,          # ... allowed beyond the map's ω range (n), or 50 % of it
    continue_orbits=10_000_000,     # map orbits after capture: does the state escape its band?
    low_end_max_n=100.0,            # a captured state below this spin is a low-end stall (n)
    low_end_runs=4,                 # direct integrations of the slow end (§3b) ...
    low_end_orbits=20_000,          # ... of this many orbits each
    classify_theta_concentration=0.5,  # classifier: least R of θ_ap mod π
    fidelity_points=500,            # random off-grid points (and as many again above 800 n)
    fidelity_range=[15.0, 1090.0],  # the walked range of the fidelity test (n)
    convergence_trials=128,         # trials per coarser grid of the convergence study
    convergence_max_orbits=50_000_000,  # orbits per trial there
    convergence_levels=[[[2, 2, 2, 2], [1, 1, 1, 1]],
                        [[1, 1, 1, 1], [2, 2, 2, 2]],
                        [[2, 2, 2, 2], [2, 2, 2, 2]],
                        [[2, 4, 4, 4], [2, 2, 2, 2]]],
    bootstrap=2000,                 # resamples for the 95 % intervals
    map_kinds=["symplectic", "published"],  # other fast maps walked by the same protocol
    symplectic_trials=512,          # ... trials on the area-preserving map
    symplectic_max_orbits=250_000_000,  # ... orbits per trial there
    published_trials=512,           # ... trials on the authors' published map
    published_max_orbits=250_000_000,   # ... orbits per trial there
    arbiter_captures=48,            # ODE arbiter: captures examined per map (the first ones)
    arbiter_ode_orbits=10_000,      # ... orbits forward and backward from each
    arbiter_gali_orbits=2000,       # ... orbits of GALI(2) from each
    arbiter_map_orbits=1_000_000,   # ... orbits of the map control (state moved by 1e-10 n)
    stickiness_trials=128,          # stickiness (area-preserving map): its first walks again,
    stickiness_orbits=50_000_000,   # ... this long, the detector never stopping them
    stickiness_quiets=[20_000, 200_000, 2_000_000],  # ... thresholds compared (orbits)
    stickiness_fit_range=[100.0, 10_000_000.0],      # ... run lengths of the power law (orbits)
    refinement_grids=["published", "coarse", "table", "fine"],  # refinement sequence
    refinement_trials=128,          # ... trials per grid and map (B-spline, area-preserving)
    refinement_max_orbits=50_000_000,   # ... orbits at which its statistics are read
    n_workers=0,                    # 0: all cores
)

#: The fast maps the ``map_kinds`` parameter may name (the main ensemble is "bspline").
OTHER_MAPS = ("symplectic", "published")

#: The names ``census`` gives end states (``"none"``: not captured).
KINDS = ("regular", "switching", "jumping", "chaotic", "low_end")
_NAMED = ("regular", "switching", "jumping")

#: Fixed seeds of the section (part of the cache keys: changing one is a new experiment).
FIDELITY_SEED = 12345     # points of the fidelity test
LOW_END_SEED = 777        # starts of the direct integrations of the slow end
BOOTSTRAP_SEED = 1        # resamples of the bootstrap intervals
AREA_SEED = 3             # points of the area-preservation test
AREA_RANGE = (950.0, 1090.0)   # ω range of the area-preservation test (n): the high spins
AREA_POINTS = 4000
HIGH_N = 800.0            # ``maps.diagnostics.fidelity``: the "high spin" part of the test (n), or
                          # the whole range when it starts above this


# ----------------------------------------------------------------------------- parameters

def _check_range(name, value, lo=-math.inf, hi=math.inf):
    """[a, b] with lo <= a < b <= hi (floats), else ``ValueError`` naming ``name``."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError(f"{name} must be a pair [a, b] with {lo:g} <= a < b <= {hi:g} "
                         f"(units of n), got {value!r}")
    a = check_real(f"{name}[0]", value[0], lo, hi)
    b = check_real(f"{name}[1]", value[1], lo, hi)
    if not a < b:
        raise ValueError(f"{name} must be a pair [a, b] with a < b (units of n), got {value!r}")
    return [a, b]


def _check_levels(value):
    """Convergence levels: a list of [k_omega, k_phi], each a list of ints >= 1 (one per
    band of the table); whether they fit the table is checked by ``Table.subsample``."""
    msg = ("convergence_levels must be a list of [k_omega, k_phi] pairs, each a list of "
           "integers >= 1 (one per band), got ")
    if not isinstance(value, (list, tuple)):
        raise ValueError(msg + repr(value))
    out = []
    for lev in value:
        if not isinstance(lev, (list, tuple)) or len(lev) != 2:
            raise ValueError(msg + repr(value))
        pair = []
        for ks in lev:
            if not isinstance(ks, (list, tuple)) or not ks:
                raise ValueError(msg + repr(value))
            pair.append([check_int("convergence_levels factor", k, 1) for k in ks])
        if len(pair[0]) != len(pair[1]):
            raise ValueError(msg + repr(value))
        out.append(pair)
    return out


def validate(params) -> dict:
    """Check every parameter of the section; return a complete, normalised copy.

    Missing parameters take their ``DEFAULTS``; an unknown name is an error.  Only
    Python runs here (no compiled code, no file written).

    Parameters
    ----------
    params : dict
        Parameters of the section (see ``DEFAULTS``; orbit counts are integers, spins
        in units of n).

    Returns
    -------
    dict
        The parameters with ints as ints and floats as floats.

    Raises
    ------
    ValueError
        Naming the parameter and its allowed range.
    """
    if not isinstance(params, dict):
        raise ValueError(f"params must be a dict, got {type(params).__name__}")
    p = with_defaults(params, DEFAULTS)
    q = {"mode": paths.check_mode(p["mode"])}
    for name, lo in (("n_trials", 1), ("max_orbits", 1), ("quiet_orbits", 1), ("keep", 4),
                     ("group_size", 1), ("lanes", 1), ("confirm_orbits", 4),
                     ("continue_orbits", 1), ("low_end_runs", 1), ("low_end_orbits", 1),
                     ("fidelity_points", 1), ("convergence_trials", 1),
                     ("convergence_max_orbits", 1), ("bootstrap", 1), ("n_workers", 0),
                     ("symplectic_trials", 1), ("symplectic_max_orbits", 1),
                     ("published_trials", 1), ("published_max_orbits", 1),
                     ("arbiter_captures", 1), ("arbiter_ode_orbits", 1),
                     ("arbiter_gali_orbits", 1), ("arbiter_map_orbits", 1),
                     ("stickiness_trials", 1), ("stickiness_orbits", 1),
                     ("refinement_trials", 1), ("refinement_max_orbits", 1)):
        q[name] = check_int(name, p[name], lo)
    q["master_seed"] = check_seed(p["master_seed"], "master_seed")
    q["sigma"] = check_real("sigma", p["sigma"], 0.0, 1.0, lo_open=True)
    q["band_n"] = check_real("band_n", p["band_n"], 0.0, lo_open=True)
    q["rate_rad_per_day"] = check_real("rate_rad_per_day", p["rate_rad_per_day"], 0.0)
    q["confirm_margin_n"] = check_real("confirm_margin_n", p["confirm_margin_n"], 0.0)
    q["low_end_max_n"] = check_real("low_end_max_n", p["low_end_max_n"], 0.0)
    q["classify_theta_concentration"] = check_real(
        "classify_theta_concentration", p["classify_theta_concentration"], 0.0, 1.0)
    grid = TABLE_GRIDS[q["mode"]]
    q["omega0_range"] = _check_range("omega0_range", p["omega0_range"],
                                     grid.omega_min, grid.omega_max)
    q["fidelity_range"] = _check_range("fidelity_range", p["fidelity_range"],
                                       grid.omega_min, grid.omega_max)
    q["convergence_levels"] = _check_levels(p["convergence_levels"])
    q["map_kinds"] = check_names("map_kinds", p["map_kinds"], OTHER_MAPS)
    sq = p["stickiness_quiets"]
    if not isinstance(sq, (list, tuple)) or not sq:
        raise ValueError(f"stickiness_quiets must be a non-empty list of orbit counts >= 1, "
                         f"got {sq!r}")
    q["stickiness_quiets"] = [check_int("stickiness_quiets", x, 1) for x in sq]
    q["stickiness_fit_range"] = _check_range("stickiness_fit_range", p["stickiness_fit_range"],
                                             1.0)
    from .refinement import GRIDS as _RG
    q["refinement_grids"] = check_names("refinement_grids", p["refinement_grids"], _RG)
    return {k: q[k] for k in DEFAULTS}


# ----------------------------------------------------------------------------- the table

def load_table(body, mode, n_workers):
    """The mode's table (``maps.grid.GRIDS[mode]``), from the cache or built.

    Returns
    -------
    (Table, float)
        The table and the seconds it took to get it (load or build).
    """
    t0 = time.perf_counter()
    table = bspline.load_or_build(body, mode, n_workers=n_workers)
    return table, time.perf_counter() - t0


def fidelity(table, p, cache, n_workers):
    """Interpolation error of ``table`` at ``fidelity_points`` random off-grid points
    (and as many above ``HIGH_N``) against fresh direct integrations
    (``maps.diagnostics.fidelity``, memoised).  Returns its dict (arrays of the sample included)."""
    key = dict(kind="fidelity", table=table.key(), n=p["fidelity_points"],
               range=p["fidelity_range"], seed=FIDELITY_SEED)
    high = max(HIGH_N, p["fidelity_range"][0])     # a function of the range: not in the key
    return store.memo(cache, "captures-fidelity", key,
                      lambda: diagnostics.fidelity(table, p["fidelity_points"],
                                              tuple(p["fidelity_range"]), high=high,
                                              seed=FIDELITY_SEED, n_workers=n_workers))


def impulse_surface(table, n_omega=700, n_phi=181, profiles=(14.0, 50.0, 200.0, 500.0, 964.0)):
    """dω of the table on a regular (ω, φ) grid and along φ at a few spins (for the plot).

    Returns
    -------
    dict
        ``omega`` (n_omega,) in units of n over the table's range clipped to
        [-20, 1150] n; ``phi`` (n_phi,) in [0, π] rad; ``dw`` (n_omega, n_phi) in units
        of n; ``profiles``: {ω (n): dω along ``phi``} (NaN off the table).
    """
    wg = np.linspace(max(table.omega_min, -20.0), min(table.omega_max, 1150.0), n_omega)
    pg = np.linspace(0, math.pi, n_phi)
    W, PH = np.meshgrid(wg, pg, indexing="ij")
    dw, _ = table.evaluate(W, PH)
    prof = {w0: table.evaluate(np.full(pg.size, w0), pg)[0] for w0 in profiles}
    return {"omega": wg, "phi": pg, "dw": dw, "profiles": prof}


def area_error(table, omega_range=AREA_RANGE, phi_margin=0.0):
    """``maps.diagnostics.area_error`` at the section's ``AREA_POINTS`` points drawn from
    ``AREA_SEED``: (RMS, mean) of det J − 1 over ``omega_range`` × [0, π)."""
    return diagnostics.area_error(table, omega_range, AREA_POINTS, AREA_SEED, phi_margin)


# ----------------------------------------------------------------------------- the walks

def detector_of(p):
    """The capture detector of the parameters (``fastmap.CaptureDetector``)."""
    return fastmap.CaptureDetector(band_n=p["band_n"], rate_rad_per_day=p["rate_rad_per_day"],
                                   quiet_orbits=p["quiet_orbits"])


def pack(results, keep):
    """Walk results (list of ``WalkResult`` dicts) as arrays, one row per trial.

    Returns
    -------
    dict of ndarray
        ``trial``, ``theta0``, ``omega0``, ``theta``, ``omega`` (final state, rad and n),
        ``n_orbits``, ``omega_min``, ``omega_max`` (n), ``reason`` (str),
        ``capture_orbit`` (-1: not captured), ``last_theta`` / ``last_omega``
        (n, keep + 1), NaN-padded.
    """
    n = len(results)
    out = {k: np.array([r[k] for r in results]) for k in
           ("trial", "theta0", "omega0", "theta", "omega", "n_orbits", "omega_min", "omega_max")}
    out["reason"] = np.array([r["reason"] for r in results])
    out["capture_orbit"] = np.array([-1 if r["capture_orbit"] is None else r["capture_orbit"]
                                     for r in results], dtype=np.int64)
    lt = np.full((n, keep + 1), np.nan)
    lw = np.full((n, keep + 1), np.nan)
    for i, r in enumerate(results):
        m = r["last_theta"].size
        lt[i, :m] = r["last_theta"]
        lw[i, :m] = r["last_omega"]
    out["last_theta"] = lt
    out["last_omega"] = lw
    return out


def run_walks(table, n, orbits, p, cache, n_workers, name="captures-ensemble"):
    """The first ``n`` trials of the ensemble on ``table``, each for at most ``orbits``
    orbits (``fastmap.run_ensemble``: groups through ``run.ensemble.run_tasks``,
    checkpointed), memoised.

    Trial ``i`` starts from ``ensemble.trial_rng(master_seed, i)``, so the first ``n``
    trials of two ensembles start alike whatever their sizes or tables.

    Returns
    -------
    dict of ndarray
        ``pack``'s arrays plus ``seconds`` (wall), ``cpu_seconds`` (all threads of this
        process) and ``workers``.
    """
    det = detector_of(p)
    key = dict(kind="ensemble", table=table.key(), n=n, max_orbits=orbits,
               seed=p["master_seed"], detector=det, keep=p["keep"],
               omega0_range=p["omega0_range"], group=p["group_size"])

    def walk():
        t0, c0 = time.perf_counter(), time.process_time()
        tm = {}
        res = fastmap.run_ensemble(table, n, orbits, p["master_seed"], detector=det,
                                   keep=p["keep"], omega_range=tuple(p["omega0_range"]),
                                   n_workers=n_workers, group_size=p["group_size"],
                                   lanes=p["lanes"], checkpoint_dir=paths.checkpoint_folder(cache),
                                   timing=tm)
        out = pack(res, p["keep"])
        out["seconds"] = time.perf_counter() - t0
        out["cpu_seconds"] = time.process_time() - c0
        out["workers"] = n_workers
        # which trials this call walked (the rest came from checkpoints of earlier runs):
        # the walker's speed is this call's CPU time over their orbits only
        walked = np.ones(n, dtype=bool)
        for g in tm["resumed_batches"]:
            walked[g * p["group_size"]:(g + 1) * p["group_size"]] = False
        out["walked_here"] = walked
        out["task_seconds"] = tm["task_seconds"]
        out["untimed_groups"] = tm["untimed"]
        return out

    return store.memo(cache, name, key, walk)


# ----------------------------------------------------------------------------- the census

def census(walks, theta_concentration=0.5, low_end_max_n=100.0):
    """Name the end state of every captured walk from its last map states.

    Parameters
    ----------
    walks : dict of ndarray
        ``run_walks``'s arrays (``reason``, ``last_theta``, ``last_omega``).
    theta_concentration : float
        The classifier's least concentration of θ_ap mod π (``classify.classify``).
    low_end_max_n : float
        A state whose mean spin is below this (units of n) is a low-end stall,
        whatever the classifier says.

    Returns
    -------
    list of (dict or None)
        One per trial; None when not captured, else ``kind`` (one of ``KINDS``),
        ``classified`` (the classifier's kind), ``orientation``, ``commensurability``
        ("p:q" or None), ``order`` (q), ``omega_mean`` / ``omega_spread`` (n),
        ``mean_spin``, ``label``.
    """
    rows = []
    for i in range(walks["trial"].size):
        if walks["reason"][i] != "captured":
            rows.append(None)
            continue
        th = walks["last_theta"][i]
        om = walks["last_omega"][i]
        ok = np.isfinite(th)
        c = classify.classify(th[ok], om[ok], theta_concentration=theta_concentration)
        low = float(np.mean(om[ok])) < low_end_max_n
        rows.append({"kind": "low_end" if low else c.kind, "classified": c.kind,
                     "orientation": c.orientation, "commensurability": c.commensurability,
                     "order": c.order, "omega_mean": c.omega_mean,
                     "omega_spread": c.omega_spread, "mean_spin": c.mean_spin_n,
                     "label": "low-end stall" if low else c.label})
    return rows


def regular_states(rows):
    """Mean spin (n) and order q of every regular end state of a census (Fig. 2)."""
    reg = [r for r in rows if r and r["kind"] == "regular"]
    return np.array([r["omega_mean"] for r in reg]), np.array([r["order"] for r in reg])


def kinds_of(rows):
    """The kind of every trial (``"none"``: not captured), as an array of str."""
    return np.array([r["kind"] if r else "none" for r in rows])


def confirm_task(task):
    """Direct integration from one end state (module level: any executor runs it).

    ``task`` = (θ, ω final state, rad and n; ω of the map's last states (n); the census
    row; orbits; margin (n); θ concentration; body).  The rule: the aphelion spin stays
    within the map's range widened by max(margin, 50 % of it), **and** the classifier
    names the integration as the map (kind and commensurability; low-end stalls: the
    band only; unclassified states are never confirmed).
    """
    theta, omega, om_map, row, orbits, margin, conc, body = task
    lo, hi = float(om_map.min()), float(om_map.max())
    m = max(margin, 0.5 * (hi - lo))
    th, om = planar.aphelion_section(theta, omega, orbits, body)
    inside = bool(np.all((om >= lo - m) & (om <= hi + m)))
    c = classify.classify(th, om, theta_concentration=conc)
    same = c.kind == row["classified"] and c.commensurability == row["commensurability"]
    k = row["kind"]
    confirmed = inside and (k == "low_end" or (k != "chaotic" and same))
    return {"confirmed": confirmed, "inside": inside, "same_class": same,
            "ode_lo": float(om.min()), "ode_hi": float(om.max()), "map_lo": lo, "map_hi": hi,
            "ode_label": c.label, "ode_comm": c.commensurability or ""}


def confirm_by_ode(walks, rows, body, p, cache, n_workers):
    """``confirm_task`` for every captured walk (threads via ``run_tasks``), memoised.

    Returns
    -------
    dict of ndarray
        One entry per captured trial (in trial order): ``confirmed``, ``inside``,
        ``same_class`` (bool), ``ode_lo``/``ode_hi``/``map_lo``/``map_hi`` (n),
        ``ode_label``, ``ode_comm``; and ``seconds``.
    """
    cap_idx = np.nonzero(walks["reason"] == "captured")[0]
    key = dict(kind="confirm", ensemble=store.stable_hash(walks["omega"]), n=int(cap_idx.size),
               orbits=p["confirm_orbits"], margin=p["confirm_margin_n"], body=body,
               integrator=INTEGRATOR_VERSION,
               theta_concentration=p["classify_theta_concentration"], rule=4)

    def run():
        t0 = time.perf_counter()
        tasks = [(float(walks["theta"][i]), float(walks["omega"][i]),
                  walks["last_omega"][i][np.isfinite(walks["last_omega"][i])], rows[i],
                  p["confirm_orbits"], p["confirm_margin_n"],
                  p["classify_theta_concentration"], body) for i in cap_idx]
        res = ensemble.run_tasks(confirm_task, tasks, n_workers=n_workers,
                                 desc="direct integrations of the end states")
        out = ({k: np.array([r[k] for r in res]) for k in res[0]} if res else
               {k: np.zeros(0, bool) for k in ("confirmed", "inside", "same_class")})
        out["seconds"] = time.perf_counter() - t0
        return out

    return store.memo(cache, "captures-confirm", key, run)


def _continue_group(task):
    """Map walks with a detector that never fires (``permanence``'s tasks)."""
    table, theta, omega, orbits, lanes = task
    res = fastmap.walk_many(table, theta, omega, orbits,
                            fastmap.CaptureDetector(quiet_orbits=10**15), keep=4, lanes=lanes)
    return [(r.omega_min, r.omega_max, r.reason == "left_table") for r in res]


def permanence(table, walks, p, cache, n_workers):
    """Continue every captured walk for ``continue_orbits`` map orbits from its final state.

    *Escaped*: ω leaves ±``band_n`` of the mean of the walk's last states.  Groups of
    ``group_size`` walks run through ``run_tasks`` (each walk is independent of its
    group and lanes, so the result does not depend on the grouping).

    Returns
    -------
    dict of ndarray
        Per captured trial: ``escaped`` (bool), ``excursion`` (largest |ω − centre|, n),
        ``left_table`` (bool); and ``seconds``.
    """
    cap_idx = np.nonzero(walks["reason"] == "captured")[0]
    key = dict(kind="escape", table=table.key(), ensemble=store.stable_hash(walks["omega"]),
               orbits=p["continue_orbits"], band=p["band_n"], version=2)

    def run():
        t0 = time.perf_counter()
        if cap_idx.size == 0:
            return {"escaped": np.zeros(0, bool), "excursion": np.zeros(0),
                    "left_table": np.zeros(0, bool), "seconds": 0.0}
        centre = np.array([np.nanmean(walks["last_omega"][i]) for i in cap_idx])
        g = p["group_size"]
        groups = [cap_idx[a:a + g] for a in range(0, cap_idx.size, g)]
        tasks = [(table, walks["theta"][ix], walks["omega"][ix], p["continue_orbits"],
                  p["lanes"]) for ix in groups]
        res = [r for grp in ensemble.run_tasks(_continue_group, tasks, n_workers=n_workers,
                                               batch_size=1, desc="continued walks")
               for r in grp]
        lo = np.array([r[0] for r in res])
        hi = np.array([r[1] for r in res])
        band = p["band_n"]
        return {"escaped": (hi - centre > band) | (centre - lo > band),
                "excursion": np.maximum(hi - centre, centre - lo),
                "left_table": np.array([r[2] for r in res]),
                "seconds": time.perf_counter() - t0}

    return store.memo(cache, "captures-escape", key, run)


def _low_end_run(start, orbits, body):
    return planar.aphelion_section(start[0], start[1], orbits, body)[1]


def low_end(body, p, cache, n_workers):
    """``low_end_runs`` direct integrations of ``low_end_orbits`` orbits from θ uniform in
    [0, π), ω uniform in 12–14 n (the paper's lower end of the chaotic range), memoised.

    Returns
    -------
    dict of ndarray, shape (low_end_runs,)
        ``omega_min`` (n), ``frac_below_2``, ``frac_below_12`` (fractions of orbits).
    """
    key = dict(kind="lowend", runs=p["low_end_runs"], orbits=p["low_end_orbits"], body=body,
               integrator=INTEGRATOR_VERSION, seed=LOW_END_SEED)

    def run():
        rng = np.random.default_rng(LOW_END_SEED)
        starts = [(rng.uniform(0, math.pi), rng.uniform(12.0, 14.0))
                  for _ in range(p["low_end_runs"])]
        oms = ensemble.run_tasks(partial(_low_end_run, orbits=p["low_end_orbits"], body=body),
                                 starts, n_workers=n_workers, desc="slow-end integrations")
        return {"omega_min": np.array([o.min() for o in oms]),
                "frac_below_2": np.array([np.mean(o < 2.0) for o in oms]),
                "frac_below_12": np.array([np.mean(o < 12.0) for o in oms])}

    return store.memo(cache, "captures-lowend", key, run)


# ----------------------------------------------------------------------------- statistics

def quantile(x, q):
    """The ``q`` quantile of ``x`` (inverted CDF: an observed value), None when it falls
    among the uncaptured trials (stored as inf)."""
    v = float(np.quantile(x, q, method="inverted_cdf"))
    return v if math.isfinite(v) else None


def bootstrap_ci(x, q, n_resamples, rng):
    """95 % percentile-bootstrap interval of the ``q`` quantile of ``x`` over its entries.

    Parameters
    ----------
    x : ndarray, shape (m,)
        Capture orbits (inf: not captured).
    q : float
    n_resamples : int
    rng : numpy.random.Generator
        Consumed in order (nothing drawn when ``x`` is empty).

    Returns
    -------
    [lo, hi]
        Floats, or None where an end is undefined (among the uncaptured trials).
    """
    if x.size == 0:
        return [None, None]
    vals = np.array([np.quantile(x[rng.integers(0, x.size, x.size)], q, method="inverted_cdf")
                     for _ in range(n_resamples)])
    lo, hi = np.quantile(vals, [0.025, 0.975], method="inverted_cdf")
    return [float(lo) if math.isfinite(lo) else None, float(hi) if math.isfinite(hi) else None]


def onsets(walks, rows=None):
    """Capture orbit of every trial (inf: not captured); with ``rows``, also those of the
    regular resonances alone.  Returns ``onset`` or ``(onset, regular_onset)``."""
    captured = walks["reason"] == "captured"
    on = np.where(captured, walks["capture_orbit"], np.inf).astype(float)
    if rows is None:
        return on
    return on, on[kinds_of(rows) == "regular"]


def statistics(walks, rows, *, confirm=None, escape=None, n_bootstrap=2000,
               seed=BOOTSTRAP_SEED) -> dict:
    """The statistics of one ensemble of walks (any map of the problem).

    Parameters
    ----------
    walks : dict of ndarray
        ``run_walks``'s arrays (one row per trial).
    rows : list
        ``census(walks, ...)``.
    confirm, escape : dict of ndarray, optional
        ``confirm_by_ode`` and ``permanence`` of these walks; their fractions are added
        when given.
    n_bootstrap : int
        Resamples of the 95 % intervals.
    seed : int
        Seed of the resamples (one generator, consumed in a fixed order).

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
        st[f"capture_orbits_{name}_ci"] = bootstrap_ci(onset, q, n_bootstrap, rng)
    st["regular_fraction"] = float(np.mean(is_reg))
    st["regular_capture_orbits_q90"] = quantile(reg_on, 0.9) if reg_on.size else None
    st["regular_capture_orbits_q90_ci"] = bootstrap_ci(reg_on, 0.9, n_bootstrap, rng)
    st["regular_capture_orbits_median"] = quantile(reg_on, 0.5) if reg_on.size else None
    st["regular_capture_orbits_median_ci"] = bootstrap_ci(reg_on, 0.5, n_bootstrap, rng)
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
    st["named_fraction_of_captured"] = float(np.sum(np.isin(kind, _NAMED)) / n_cap)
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


# ----------------------------------------------------------------------------- convergence

def truncated_summary(walks, n, orbits, theta_concentration, low_end_max_n):
    """Capture statistics of the first ``n`` walks as if each had run ``orbits`` orbits
    at most (a capture completed by then is what the shorter run finds: same
    trajectories).  Fractions of the ``n`` trials; quantiles in orbits (None: among the
    uncaptured)."""
    cap = (walks["reason"][:n] == "captured") & (walks["n_orbits"][:n] <= orbits)
    on = np.where(cap, walks["capture_orbit"][:n], np.inf).astype(float)
    sub = {k: v[:n] for k, v in walks.items() if np.ndim(v) and len(v) == len(walks["trial"])}
    sub["reason"] = np.where(cap, "captured", "max_orbits")
    kd = kinds_of(census(sub, theta_concentration, low_end_max_n))
    return {"fraction_captured": float(np.mean(cap)),
            "capture_q25": quantile(on, 0.25), "capture_q50": quantile(on, 0.5),
            "regular_fraction": float(np.mean(kd == "regular")),
            "named_fraction": float(np.mean(np.isin(kd, _NAMED))),
            "unclassified_fraction": float(np.mean(kd == "chaotic")),
            "low_end_fraction": float(np.mean(kd == "low_end"))}


def convergence_study(table, walks, fid, p, cache, n_workers):
    """Coarser tables subsampled from ``table`` (``convergence_levels``) against their
    error and their capture statistics.

    Each level is checked against the same direct integrations as ``fid``, for its
    area-preservation error (``area_error``), and walked with the first
    ``convergence_trials`` trials for ``convergence_max_orbits`` orbits; the reference
    row is ``walks`` (the main ensemble) cut there.

    Returns
    -------
    (list of dict, float)
        One row per grid (``grid``, ``k_omega``, ``k_phi``, ``n_points``, ``rms_n``,
        ``rms_high_n`` (n), ``area_error_rms_high`` / ``_mean_high`` (dimensionless),
        and ``truncated_summary``'s statistics), the table first; and the wall seconds
        of the walks of the coarser grids.
    """
    nc = min(p["convergence_trials"], p["n_trials"])
    orbits = p["convergence_max_orbits"]
    summ = partial(truncated_summary, n=nc, orbits=orbits,
                   theta_concentration=p["classify_theta_concentration"],
                   low_end_max_n=p["low_end_max_n"])
    nb = len(table.spec.bands)
    rms_a, mean_a = area_error(table)
    rows = [{"grid": "table", "k_omega": [1] * nb, "k_phi": [1] * nb,
             "n_points": table.spec.n_points, "rms_n": float(fid["rms_n"]),
             "rms_high_n": float(fid["rms_high_n"]), "area_error_rms_high": rms_a,
             "area_error_mean_high": mean_a, **summ(walks)}]
    seconds = 0.0
    for ko, kp in p["convergence_levels"]:
        sub = table.subsample(ko, kp)
        f = diagnostics.fidelity(sub, reference=fid)
        e = run_walks(sub, nc, orbits, p, cache, n_workers, name="captures-convergence")
        seconds += float(e["seconds"])
        rms_a, mean_a = area_error(sub)
        rows.append({"grid": f"k_omega={ko}, k_phi={kp}", "k_omega": ko, "k_phi": kp,
                     "n_points": sub.spec.n_points, "rms_n": f["rms_n"],
                     "rms_high_n": f["rms_high_n"], "area_error_rms_high": rms_a,
                     "area_error_mean_high": mean_a, **summ(e)})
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


# ----------------------------------------------------------------------------- Fig. 1

def example_walk(table, walks, rows, regular_onset, n_points=60_000, around=3000):
    """The walk of Fig. 1, replayed: the regular capture whose capture orbit is nearest
    the median of the regular captures (else of all captures; else trial 0).

    The replay (``fastmap.iterate``, the walker's own kernel) must end in the stored
    final state bit for bit.

    Returns
    -------
    dict
        ``trial``, ``onset`` (capture orbit; -1: not captured), ``end`` (orbits walked),
        ``captured`` (bool), ``label``; ``k`` / ``omega`` (every stride-th orbit, about
        ``n_points``; n), ``k_zoom`` / ``omega_zoom`` (every orbit within ``around`` of
        the onset; n).

    Raises
    ------
    RuntimeError
        If the replay does not reproduce the walk.
    """
    onset = onsets(walks)
    kind = kinds_of(rows)
    cap_idx = np.nonzero(walks["reason"] == "captured")[0]
    if regular_onset.size:
        cand = np.nonzero(kind == "regular")[0]
        ex = int(cand[np.argmin(np.abs(onset[cand] - np.median(regular_onset)))])
    elif cap_idx.size:
        ex = int(cap_idx[np.argmin(np.abs(onset[cap_idx] - np.median(onset[cap_idx])))])
    else:
        ex = 0
    ex_onset = int(walks["capture_orbit"][ex])
    ex_end = int(walks["n_orbits"][ex])
    th0, om0 = float(walks["theta0"][ex]), float(walks["omega0"][ex])
    stride = max(1, ex_end // n_points)
    _, om_x, k_x = fastmap.iterate(table, th0, om0, ex_end, stride=stride)
    if walks["reason"][ex] != "left_table":   # a walk that left the table has no last state
        _, om_end, _ = fastmap.iterate(table, th0, om0, ex_end, stride=ex_end, start=ex_end)
        if om_end.size == 0 or om_end[-1] != walks["omega"][ex]:
            raise RuntimeError(f"the replay of trial {ex} does not reproduce its walk")
    zoom = max(0, ex_onset - around)
    _, om_z, k_z = fastmap.iterate(table, th0, om0, min(ex_end, ex_onset + around), start=zoom)
    row = rows[ex]
    label = f"{row['label']} {row['commensurability'] or ''}".strip() if row else ""
    return {"trial": ex, "onset": ex_onset, "end": ex_end,
            "captured": bool(walks["reason"][ex] == "captured"), "label": label,
            "k": k_x, "omega": om_x, "k_zoom": k_z, "omega_zoom": om_z}


# ----------------------------------------------------------------------------- three maps

#: ω range of the area test in the chaotic bulk, where the captures of the maps happen (n).
AREA_RANGE_BULK = (16.0, 470.0)

#: Keys of ``statistics`` kept in a map's block of the results (the per-capture lists
#: are left out).
_BLOCK_SKIP = ("end_states",)


def map_block(m, walks, rows, p, n_trials, max_orbits, escape=None):
    """The statistics block of one map's ensemble (the keys of the top level, plus the
    map's area errors, the fraction captured by 5e7 orbits and its walker's speed; with
    ``escape`` (``permanence``) the fraction of its captures that leave the band when
    continued)."""
    st = statistics(walks, rows, escape=escape, n_bootstrap=p["bootstrap"])
    out = {"kind": m.kind, "n_trials": n_trials, "max_orbits": float(max_orbits)}
    out.update({k: v for k, v in st.items() if k not in _BLOCK_SKIP})
    cut = truncated_summary(walks, n_trials, min(50_000_000, max_orbits),
                            p["classify_theta_concentration"], p["low_end_max_n"])
    out["fraction_captured_by_5e7"] = cut["fraction_captured"]
    margin = 1e-4 if m.kind == "published" else 0.0
    out["area_error_rms"], out["area_error_mean"] = area_error(m, phi_margin=margin)
    out["area_error_rms_bulk"], out["area_error_mean_bulk"] = area_error(
        m, AREA_RANGE_BULK, phi_margin=margin)
    out["orbits_simulated"] = float(walks["n_orbits"].sum())
    out["ensemble_seconds"] = float(walks["seconds"])
    out["ns_per_orbit_core"] = walker_ns_per_orbit(walks)
    return out


def walker_ns_per_orbit(walks, wall=False):
    """Nanoseconds per map orbit and core of the run that made ``walks`` (``run_walks``):
    its CPU time (``wall``: wall time × workers) over the orbits of the trials it walked
    itself (``walked_here``; caches written before that was recorded count every
    trial).  None when it walked none."""
    here = np.asarray(walks.get("walked_here", np.ones(len(walks["n_orbits"]), dtype=bool)))
    orbits = float(np.sum(walks["n_orbits"][here]))
    spent = (float(walks["seconds"]) * int(walks["workers"]) if wall
             else float(walks["cpu_seconds"]))
    return 1e9 * spent / orbits if orbits > 0 else None


def other_maps(table, body, p, cache, n_workers, maps=None):
    """The ensembles of the other fast maps (``map_kinds``), walked like the main one.

    Parameters
    ----------
    table : maps.bspline.Table
        The main (B-spline) table; the area-preserving map is fitted to it.
    maps : dict, optional
        ``{kind: map}`` to use instead of building them (tests).

    Returns
    -------
    dict
        ``{kind: {"map", "walks", "rows", "escape", "block", "example",
        "regular_states", "regular_order"}}``: ``escape`` its captures continued
        (``permanence``), ``example`` that map's walk for Fig. 1
        (``example_walk``), the regular states (n) and their q those of Fig. 2.
    """
    from ..maps import symplectic
    out = {}
    for kind in p["map_kinds"]:
        if maps is not None and kind in maps:
            m = maps[kind]
        elif kind == "symplectic":
            m = symplectic.build(table)
        else:
            m = load_map(kind, body, p["mode"], n_workers=n_workers)
        n, orbits = p[f"{kind}_trials"], p[f"{kind}_max_orbits"]
        w = run_walks(m, n, orbits, p, cache, n_workers, name=f"captures-{kind}")
        rows = census(w, p["classify_theta_concentration"], p["low_end_max_n"])
        states, order = regular_states(rows)
        # its captures continued as the main ensemble's are: do they leave again?
        esc = permanence(m, w, p, cache, n_workers)
        out[kind] = {"map": m, "walks": w, "rows": rows, "escape": esc,
                     "block": map_block(m, w, rows, p, n, orbits, escape=esc),
                     "example": example_walk(m, w, rows, onsets(w, rows)[1]),
                     "regular_states": states, "regular_order": order}
    return out


def ode_arbiter(maps, body, p, cache, n_workers):
    """``studies.arbiter.arbiter`` on the captures of every map: ``{kind: verdict}``."""
    from . import arbiter
    out = {}
    for kind, d in maps.items():
        out[kind] = arbiter.arbiter(
            d["map"], d["walks"], body, n_captures=p["arbiter_captures"],
            ode_orbits=p["arbiter_ode_orbits"], gali_orbits=p["arbiter_gali_orbits"],
            map_orbits=p["arbiter_map_orbits"], band_n=p["band_n"], cache=cache,
            n_workers=n_workers)
    return out


def sticky(others, p, cache, n_workers):
    """``studies.stickiness.stickiness`` on the area-preserving map's ensemble (None when
    ``map_kinds`` leaves that map out), checked against it where the detector and orbits
    coincide."""
    from . import stickiness
    if "symplectic" not in others:
        return None
    d = others["symplectic"]
    return stickiness.stickiness(
        d["map"], d["walks"], n_walks=p["stickiness_trials"], n_orbits=p["stickiness_orbits"],
        detector=detector_of(p), quiets=p["stickiness_quiets"],
        fit_range=p["stickiness_fit_range"], n_bootstrap=p["bootstrap"],
        ensemble_quiet=p["quiet_orbits"], ensemble_orbits=p["symplectic_max_orbits"],
        cache=cache, n_workers=n_workers)


def refine(table, fid, walks, others, p, cache, n_workers):
    """``studies.refinement.refinement`` on the refinement sequence, reusing the main
    ensemble and the area-preserving map's (its rows of the grid ``table``)."""
    from . import refinement
    reuse = {("table", "bspline"): (walks, p["max_orbits"])}
    seam = None
    if "symplectic" in others:
        reuse[("table", "symplectic")] = (others["symplectic"]["walks"],
                                          p["symplectic_max_orbits"])
        seam = others["symplectic"]["map"].seam
    pub = others["published"]["map"] if "published" in others else None
    return refinement.refinement(table, fid, p, cache, n_workers, reuse=reuse, published=pub,
                                 seam=seam)


def verdict(blocks, arbiter_counts, stick=None, quiet=None, refined=None, rows=None,
            continued=None):
    """The one-sentence answer, written from the numbers (no number is typed in).

    The claim made depends on the evidence: a map whose captures the ODE finds mostly
    regular (on invariant curves no trajectory from the chaotic sea can reach) made
    them; captures the ODE finds chaotic and leaving the band are sticky episodes.
    ``stick`` (``sticky``'s result) adds the survival exponent of the area-preserving
    map's quiet runs and whether the walks its detector (threshold ``quiet``) declares
    captured leave again; ``refined`` (``refinement.converged``) and ``rows`` (its
    rows) how the fraction captured moves from our grid to the grid twice as fine in
    ω, and what the published nodes do under our interpolants; ``continued`` (orbits)
    how many of each map's captures leave their band when the map goes on that long
    (its block's ``escaped_after_capture_fraction``)."""
    parts = []
    for kind, a in arbiter_counts.items():
        n = a["n"]
        b = blocks.get(kind, {})
        if not n:
            parts.append(f"the {kind} map captured none of its "
                         f"{b.get('n_trials', 0)} walks")
            continue
        share = a["regular"] / n
        what = ("map-made (regular under the ODE, unreachable from the chaotic sea)"
                if share > 0.5 else "sticky episodes of the chaotic sea (chaotic under the ODE)")
        esc = b.get("escaped_after_capture_fraction")
        again = ("" if continued is None or esc is None else
                 f", and continued on the map for {continued:.0e} orbits "
                 f"{100 * esc:.0f} % of its captures leave their band")
        parts.append(f"{a['regular']} of {n} captures of the {kind} map "
                     f"({100 * b.get('fraction_captured', 0):.0f} % of its walks captured) "
                     f"are regular under the ODE and {a['leaves_forward']} leave their band "
                     f"within {a['orbits']} orbits{again}: {what}")
    if stick is not None and math.isfinite(stick["exponent"]):
        pq = next((x for x in stick["per_quiet"] if x["quiet"] == quiet), None)
        text = (f"on the area-preserving map quiet runs survive as t^-{stick['exponent']:.2f} "
                f"(95 % interval {stick['exponent_ci'][0]:.2f}-{stick['exponent_ci'][1]:.2f}, "
                f"runs of {stick['fit_span'][0]:.2g}-{stick['fit_span'][1]:.2g} orbits)")
        if pq is not None and pq["fraction_left_again"] is not None:
            k = round(pq["fraction_declared"] * stick["n_walks"])
            text += (f", and of its {k} walks declared captured within {stick['orbits']:.0e} "
                     f"orbits {100 * pq['fraction_left_again']:.0f} % leave the band again")
        parts.append(text)
    names = {"bspline": "B-spline", "symplectic": "area-preserving"}
    by = {(r["grid"], r["kind"]): r for r in rows or ()}
    cut = next(iter(by.values()))["cut_orbits"] if by else 0.0
    moves = [f"from {100 * d['table']:.0f} % to {100 * d['fine']:.0f} % on the "
             f"{names.get(k, k)} map (paired 95 % interval of the change "
             f"{100 * d['change_ci'][0]:+.0f} to {100 * d['change_ci'][1]:+.0f} points: "
             f"{'converged' if d['converged'] else 'not converged'})"
             for k, d in (refined or {}).items() if d.get("converged") is not None]
    if moves:
        parts.append(f"refining our grid twice in ω changes the fraction captured by "
                     f"{cut:.0e} orbits " + " and ".join(moves))
    pub = [(k, by[("published", k)]) for k in names if ("published", k) in by]
    if pub:
        text = "on the published nodes our interpolants capture " + " and ".join(
            f"{100 * r['fraction_captured']:.0f} % ({names[k]}; "
            f"{100 * r['low_end_fraction']:.0f} % low-end stalls)" for k, r in pub)
        ours = [by[("table", k)]["fraction_captured"] for k, _ in pub if ("table", k) in by]
        if ours and min(r["fraction_captured"] for _, r in pub) > 2 * max(ours):
            text += (f" against at most {100 * max(ours):.0f} % on ours: the published grid, "
                     "not its FITPACK interpolant, makes most of the published map's captures")
        parts.append(text)
    return "; ".join(parts) + "."


# ----------------------------------------------------------------------------- compute

def _insert_after(d, key, extra):
    """``d`` with the items of ``extra`` inserted after ``key`` (keeps the JSON's order)."""
    out = {}
    for k, v in d.items():
        out[k] = v
        if k == key:
            out.update(extra)
    return out


def compute(params, *, table=None, maps=None) -> dict:
    """Run every experiment of the section.

    Parameters
    ----------
    params : dict
        Parameters (``validate`` is applied).
    table : hy51lib.maps.bspline.Table, optional
        The map to walk instead of the mode's table (a small grid for tests, another
        grid); its body must be 2006 HY51 with the given ``sigma``.
    maps : dict, optional
        ``{kind: map}`` for the other kinds of ``map_kinds`` instead of the mode's
        (tests); a kind not in it is built.

    Returns
    -------
    dict
        ``results``: every statistic of ``results/<mode>/captures.json`` (``statistics``
        of the ensemble, the slow end, the table's errors and timings, the example trial,
        the convergence study, timings); ``parameters``: what the JSON records of the
        run; and for the figures: ``table`` (the Table), ``detector_rate_n`` (n per
        orbit), ``fidelity`` (``maps.diagnostics.fidelity``'s sample), ``impulse``
        (``impulse_surface``), ``census`` (per trial), ``kinds``, ``onset`` (capture
        orbit per trial, inf if none), ``regular_onset``, ``regular_states`` (n) and
        ``regular_order`` (q of each regular state), ``low_end`` (the direct
        integrations of the slow end), ``confirm``, ``escape``, ``example``
        (``example_walk``), ``convergence`` (rows), ``convergence_trials``, ``maps``
        (``other_maps``), ``arbiter`` (``ode_arbiter``), ``stickiness`` (``sticky``, or
        None).
    """
    p = validate(params)
    t_start = time.perf_counter()
    mode = p["mode"]
    workers = p["n_workers"] or ensemble.default_workers()
    body = HY51.replace(sigma=p["sigma"])
    cache = paths.cache_folder(mode, "captures")
    if table is None:
        table, table_seconds = load_table(body, mode, workers)
    else:
        if not isinstance(table, bspline.Table):
            raise ValueError(f"table must be a hy51lib.maps.bspline.Table, got {type(table).__name__}")
        if table.body.key() != body.key():
            raise ValueError(f"table belongs to {table.body}, not to sigma={p['sigma']}")
        table_seconds = 0.0
    info = dict(table.info)

    fid = fidelity(table, p, cache, workers)
    fid_stats = {k: float(fid[k]) for k in ("rms_n", "max_n", "rms_high_n", "max_high_n",
                                            "rms_dw_n", "relative_rms", "dphi_rms_rad",
                                            "dphi_max_rad", "dphi_rms_high_rad")}
    ens = run_walks(table, p["n_trials"], p["max_orbits"], p, cache, workers)
    rows = census(ens, p["classify_theta_concentration"], p["low_end_max_n"])
    conf = confirm_by_ode(ens, rows, body, p, cache, workers)
    esc = permanence(table, ens, p, cache, workers)
    low = low_end(body, p, cache, workers)

    orbits_run = int(ens["n_orbits"].sum())
    ens_seconds = float(ens["seconds"])
    st = statistics(ens, rows, confirm=conf, escape=esc, n_bootstrap=p["bootstrap"])
    st = _insert_after(st, "omega_min_trial_median_n", {
        "direct_low_end_omega_min_n": float(np.min(low["omega_min"])),
        "direct_low_end_fraction_below_2n": float(np.mean(low["frac_below_2"]))})
    stats = {"n_trials": p["n_trials"], "max_orbits": float(p["max_orbits"]),
             "sigma": p["sigma"], **st}
    stats["continue_orbits"] = float(p["continue_orbits"])
    stats.update({"table_rms_error_high_n": fid_stats["rms_high_n"],
                  "table_max_error_high_n": fid_stats["max_high_n"],
                  "table_rms_error_n": fid_stats["rms_n"], "table_max_error_n": fid_stats["max_n"],
                  "table_relative_rms_error": fid_stats["relative_rms"],
                  "table_dphi_rms_error_rad": fid_stats["dphi_rms_rad"],
                  "table_build_seconds": info.get("build_seconds"),
                  "table_ms_per_orbit_core": info.get("ms_per_orbit_core"),
                  "table_n_orbits": int(table.spec.n_points),
                  "ensemble_seconds": ens_seconds,
                  "ns_per_orbit_core": walker_ns_per_orbit(ens),
                  "ns_per_orbit_core_wall": walker_ns_per_orbit(ens, wall=True),
                  "orbits_simulated": float(orbits_run)})

    onset, reg_on = onsets(ens, rows)
    ex = example_walk(table, ens, rows, reg_on)
    stats["example_trial"] = ex["trial"]
    stats["example_capture_orbits"] = ex["onset"] if ex["captured"] else None

    conv_rows, conv_seconds = convergence_study(table, ens, fid, p, cache, workers)
    stats["convergence"] = conv_rows
    stats["convergence_max_orbits"] = float(p["convergence_max_orbits"])
    stats.update(convergence_statistics(conv_rows))
    stats["table_area_error_rms_high"] = conv_rows[0]["area_error_rms_high"]

    # the same protocol on the other fast maps, and the ODE's verdict on every map's captures
    others = other_maps(table, body, p, cache, workers, maps=maps)
    blocks = {"bspline": map_block(table, ens, rows, p, p["n_trials"], p["max_orbits"],
                                   escape=esc)}
    blocks.update({k: d["block"] for k, d in others.items()})
    arb = ode_arbiter({"bspline": {"map": table, "walks": ens}, **others}, body, p, cache,
                      workers)
    stats.update(blocks)
    stats["ode_arbiter"] = {k: {q: v for q, v in a.items() if q != "per_capture"}
                            for k, a in arb.items()}
    stick = sticky(others, p, cache, workers)
    ref_rows, ref_seconds = refine(table, fid, ens, others, p, cache, workers)
    from .refinement import converged, public
    stats["refinement"] = public(ref_rows)
    stats["refinement_converged"] = converged(ref_rows, p["bootstrap"])
    stats["verdict"] = verdict(blocks, stats["ode_arbiter"], stick, p["quiet_orbits"],
                               stats["refinement_converged"], stats["refinement"],
                               continued=p["continue_orbits"])
    if stick is not None:
        stats["stickiness_exponent"] = stick["exponent"]
        stats["stickiness_exponent_ci"] = stick["exponent_ci"]
        stats["stickiness"] = {k: stick[k] for k in (
            "n_walks", "orbits", "runs", "censored_runs", "fit_range", "fit_span", "fit_points",
            "per_quiet", "ensemble_checked", "ensemble_mismatches")}

    stats["wall_seconds"] = time.perf_counter() - t_start      # this call (reads caches)
    # wall time of every computation behind these results, whenever it ran (from the caches)
    stats["compute_seconds"] = {"table_build": info.get("build_seconds"), "ensemble": ens_seconds,
                                "convergence": conv_seconds, "confirm": float(conf["seconds"]),
                                "escape": float(esc["seconds"])}
    for k, d in others.items():
        stats["compute_seconds"][f"ensemble_{k}"] = float(d["walks"]["seconds"])
        stats["compute_seconds"][f"escape_{k}"] = float(d["escape"]["seconds"])
    for k, a in arb.items():
        stats["compute_seconds"][f"arbiter_{k}"] = float(a["per_capture"]["seconds"])
    if stick is not None:
        stats["compute_seconds"]["stickiness"] = stick["seconds"]
    stats["compute_seconds"]["refinement"] = ref_seconds
    stats["compute_seconds_total"] = float(sum(v for v in stats["compute_seconds"].values() if v))
    recorded = {k: p[k] for k in (
        "n_trials", "max_orbits", "sigma", "master_seed", "continue_orbits",
        "convergence_trials", "convergence_max_orbits", "classify_theta_concentration",
        "omega0_range", "band_n", "rate_rad_per_day", "quiet_orbits", "keep",
        "confirm_orbits", "low_end_max_n", "fidelity_points", "map_kinds",
        "symplectic_trials", "symplectic_max_orbits", "published_trials",
        "published_max_orbits", "arbiter_captures", "arbiter_ode_orbits",
        "arbiter_gali_orbits", "arbiter_map_orbits", "stickiness_trials", "stickiness_orbits",
        "stickiness_quiets", "stickiness_fit_range", "refinement_grids", "refinement_trials",
        "refinement_max_orbits")}
    recorded.update(table_grid=table.spec.key(), integrator=INTEGRATOR_VERSION)

    kinds = kinds_of(rows)
    states, order = regular_states(rows)
    return {"results": stats, "parameters": recorded,
            "table": table, "table_seconds": table_seconds, "table_info": info,
            "detector_rate_n": detector_of(p).rate_n(body),
            "fidelity": fid, "fidelity_stats": fid_stats, "impulse": impulse_surface(table),
            "walks": ens, "census": rows, "kinds": kinds, "onset": onset, "regular_onset": reg_on,
            "regular_states": states, "regular_order": order,
            "low_end": low, "confirm": conf, "escape": esc, "example": ex,
            "convergence": conv_rows, "convergence_trials": min(p["convergence_trials"],
                                                                p["n_trials"]),
            "maps": others, "arbiter": arb, "stickiness": stick,
            "refinement": stats["refinement"]}
