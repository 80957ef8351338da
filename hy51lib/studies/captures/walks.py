"""The walks of §2: ensembles on a fast map, their end states, and walks that never stop.

* ``run_walks``: the first N trials of the ensemble on a map (``fastmap.run_ensemble``),
  trial ``i`` from θ0 uniform in [0, π), ω0 uniform in ``omega0_range`` drawn from
  ``ensemble.trial_rng(master_seed, i)``, each walked until the capture detector fires,
  until its orbits are spent or until it leaves the table; ``pack`` stores them as arrays;
* ``census``: the classifier on the last ``keep`` map states of every captured walk
  (spins below ``low_end_max_n``: low-end stalls), with ``kinds_of``, ``onsets`` and
  ``regular_states`` reading it;
* the checks of the end states: ``confirm_by_ode`` (a direct integration from each) and
  ``permanence`` (the map continued from each); ``low_end``: direct integrations of the
  slow end of the chaotic range;
* ``example_walk``: the walk of Fig. 1, replayed;
* ground truth: ``quiet_walks`` walks any map, ``ode_walks`` the equation of motion itself
  (``maps.ode.OdeMap``), through the detector that never stops
  (``fastmap.run_quiet_ensemble``), in checkpointed stages.

Every function that computes is memoised in ``run.cache`` (``run.store.memo``) under a hash
of everything that changes its result; walks are checkpointed per group there too.
"""
from __future__ import annotations

import math
import time
from functools import partial

import numpy as np

from ... import classify, fastmap, planar
from ...core.dop853 import INTEGRATOR_VERSION
from ...maps.ode import OdeMap
from ...run import ensemble, paths, store, timing

__all__ = ["KINDS", "NAMED", "LOW_END_SEED", "OCCUPANCY_EDGES", "PER_DECADE", "N_DECADES",
           "pack", "run_walks", "census", "kinds_of", "onsets", "regular_states",
           "confirm_task", "confirm_by_ode", "permanence", "low_end", "example_walk",
           "walker_ns_per_orbit", "load_average", "pack_quiet", "quiet_walks", "ode_walks"]

#: The names ``census`` gives end states (``kinds_of``: ``"none"`` when not captured).
KINDS = ("regular", "switching", "jumping", "chaotic", "low_end")
#: The kinds the classifier names (not "chaotic": unclassified; not a low-end stall).
NAMED = ("regular", "switching", "jumping")

#: Seed of the starts of the direct integrations of the slow end (in their memo key).
LOW_END_SEED = 777

#: Bins (units of n) of the orbits each never-stopped walk spends at each aphelion spin.
OCCUPANCY_EDGES = np.arange(-1000.0, 1610.0, 10.0)
#: Bins of the quiet-run histograms: per decade of run length, and decades.
PER_DECADE = 10
N_DECADES = 9


# ----------------------------------------------------------------------------- the ensemble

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


def run_walks(m, n, orbits, p, run, name="captures-ensemble"):
    """The first ``n`` trials of the ensemble on the fast map ``m``, each for at most
    ``orbits`` orbits (``fastmap.run_ensemble``: groups of ``p.group_size`` trials
    through ``run.ensemble.run_tasks``, checkpointed), memoised as ``name``.

    Trial ``i`` starts from ``ensemble.trial_rng(master_seed, i)``, so the first ``n``
    trials of two ensembles start alike whatever their sizes or maps.

    Parameters
    ----------
    m : fast map (``fastmap.KINDS``)
    n, orbits : int
        Trials and orbits per trial.
    p : Params
    run : Run

    Returns
    -------
    dict of ndarray
        ``pack``'s arrays (one row per trial) plus ``seconds`` (wall), ``cpu_seconds``
        (all threads of this process), ``load_average_1min`` (2,) (at its start and
        end), ``workers``, ``walked_here`` (n,) bool (the
        trials this call walked; the rest came from checkpoints), ``task_seconds`` and
        ``untimed_groups``.
    """
    det = p.detector()
    key = dict(kind="ensemble", table=m.key(), n=n, max_orbits=orbits,
               seed=p.master_seed, detector=det, keep=p.keep,
               omega0_range=p.omega0_range, group=p.group_size)

    def walk():
        t0, c0 = time.perf_counter(), time.process_time()
        load0 = timing.load_average_1min()
        tm = {}
        res = fastmap.run_ensemble(m, n, orbits, p.master_seed, detector=det, keep=p.keep,
                                   omega_range=tuple(p.omega0_range), executor=run.executor,
                                   n_workers=run.n_workers, group_size=p.group_size,
                                   lanes=p.lanes, checkpoint_dir=paths.checkpoint_folder(run.cache),
                                   timing=tm)
        out = pack(res, p.keep)
        out["seconds"] = time.perf_counter() - t0
        out["cpu_seconds"] = time.process_time() - c0
        # the machine's 1-min load average at the start and the end, beside the CPU time:
        # a load above the workers says other work shared the cores (the CPU time of a
        # thread then grows too, through caches and memory bandwidth)
        out["load_average_1min"] = np.array([load0, timing.load_average_1min()])
        out["workers"] = run.n_workers
        # which trials this call walked (the rest came from checkpoints of earlier runs):
        # the walker's speed is this call's CPU time over their orbits only
        walked = np.ones(n, dtype=bool)
        for g in tm["resumed_batches"]:
            walked[g * p.group_size:(g + 1) * p.group_size] = False
        out["walked_here"] = walked
        out["task_seconds"] = tm["task_seconds"]
        out["untimed_groups"] = tm["untimed"]
        return out

    return store.memo(run.cache, name, key, walk)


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


def load_average(walks):
    """[start, end] 1-min load average of the machine while the run that made ``walks``
    walked (``run_walks``); None for caches written before it was recorded."""
    la = walks.get("load_average_1min")
    return None if la is None else [float(x) for x in la]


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


def kinds_of(rows):
    """The kind of every trial of a census (``"none"``: not captured), as an array of str."""
    return np.array([r["kind"] if r else "none" for r in rows])


def onsets(walks, rows=None):
    """Capture orbit of every trial (inf: not captured); with ``rows`` (its census), also
    those of the regular resonances alone.  Returns ``onset`` or ``(onset, regular_onset)``."""
    captured = walks["reason"] == "captured"
    on = np.where(captured, walks["capture_orbit"], np.inf).astype(float)
    if rows is None:
        return on
    return on, on[kinds_of(rows) == "regular"]


def regular_states(rows):
    """Mean spin (n) and order q of every regular end state of a census (Fig. 2)."""
    reg = [r for r in rows if r and r["kind"] == "regular"]
    return np.array([r["omega_mean"] for r in reg]), np.array([r["order"] for r in reg])


# ----------------------------------------------------------------------------- the checks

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


def confirm_by_ode(walks, rows, body, p, run):
    """``confirm_task`` for every captured walk (``run_tasks``), memoised.

    Returns
    -------
    dict of ndarray
        One entry per captured trial (in trial order): ``confirmed``, ``inside``,
        ``same_class`` (bool), ``ode_lo``/``ode_hi``/``map_lo``/``map_hi`` (n),
        ``ode_label``, ``ode_comm``; and ``seconds``.
    """
    cap_idx = np.nonzero(walks["reason"] == "captured")[0]
    key = dict(kind="confirm", ensemble=store.stable_hash(walks["omega"]), n=int(cap_idx.size),
               orbits=p.confirm_orbits, margin=p.confirm_margin_n, body=body,
               integrator=INTEGRATOR_VERSION,
               theta_concentration=p.classify_theta_concentration, rule=4)

    def integrate():
        t0 = time.perf_counter()
        tasks = [(float(walks["theta"][i]), float(walks["omega"][i]),
                  walks["last_omega"][i][np.isfinite(walks["last_omega"][i])], rows[i],
                  p.confirm_orbits, p.confirm_margin_n, p.classify_theta_concentration, body)
                 for i in cap_idx]
        res = ensemble.run_tasks(confirm_task, tasks, executor=run.executor,
                                 n_workers=run.n_workers,
                                 desc="direct integrations of the end states")
        out = ({k: np.array([r[k] for r in res]) for k in res[0]} if res else
               {k: np.zeros(0, bool) for k in ("confirmed", "inside", "same_class")})
        out["seconds"] = time.perf_counter() - t0
        return out

    return store.memo(run.cache, "captures-confirm", key, integrate)


def continue_group(task):
    """Map walks with a detector that never fires (``permanence``'s tasks; module level:
    any executor runs it).  ``task`` = (map, θ, ω arrays, orbits, lanes); returns
    (ω min, ω max (n), left the table) per walk."""
    m, theta, omega, orbits, lanes = task
    res = fastmap.walk_many(m, theta, omega, orbits,
                            fastmap.CaptureDetector(quiet_orbits=10**15), keep=4, lanes=lanes)
    return [(r.omega_min, r.omega_max, r.reason == "left_table") for r in res]


def permanence(m, walks, p, run):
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
    key = dict(kind="escape", table=m.key(), ensemble=store.stable_hash(walks["omega"]),
               orbits=p.continue_orbits, band=p.band_n, version=2)

    def walk_on():
        t0 = time.perf_counter()
        if cap_idx.size == 0:
            return {"escaped": np.zeros(0, bool), "excursion": np.zeros(0),
                    "left_table": np.zeros(0, bool), "seconds": 0.0}
        centre = np.array([np.nanmean(walks["last_omega"][i]) for i in cap_idx])
        g = p.group_size
        groups = [cap_idx[a:a + g] for a in range(0, cap_idx.size, g)]
        tasks = [(m, walks["theta"][ix], walks["omega"][ix], p.continue_orbits, p.lanes)
                 for ix in groups]
        res = [r for grp in ensemble.run_tasks(continue_group, tasks, executor=run.executor,
                                               n_workers=run.n_workers, batch_size=1,
                                               desc="continued walks")
               for r in grp]
        lo = np.array([r[0] for r in res])
        hi = np.array([r[1] for r in res])
        band = p.band_n
        return {"escaped": (hi - centre > band) | (centre - lo > band),
                "excursion": np.maximum(hi - centre, centre - lo),
                "left_table": np.array([r[2] for r in res]),
                "seconds": time.perf_counter() - t0}

    return store.memo(run.cache, "captures-escape", key, walk_on)


def low_end_run(start, orbits, body):
    """The aphelion spins (n) of ``orbits`` orbits of the ODE from ``start`` = (θ rad, ω n)."""
    return planar.aphelion_section(start[0], start[1], orbits, body)[1]


def low_end(body, p, run):
    """``low_end_runs`` direct integrations of ``low_end_orbits`` orbits from θ uniform in
    [0, π), ω uniform in 12–14 n (the paper's lower end of the chaotic range), memoised.

    Returns
    -------
    dict of ndarray, shape (low_end_runs,)
        ``omega_min`` (n), ``frac_below_2``, ``frac_below_12`` (fractions of orbits).
    """
    key = dict(kind="lowend", runs=p.low_end_runs, orbits=p.low_end_orbits, body=body,
               integrator=INTEGRATOR_VERSION, seed=LOW_END_SEED)

    def integrate():
        rng = np.random.default_rng(LOW_END_SEED)
        starts = [(rng.uniform(0, math.pi), rng.uniform(12.0, 14.0))
                  for _ in range(p.low_end_runs)]
        oms = ensemble.run_tasks(partial(low_end_run, orbits=p.low_end_orbits, body=body),
                                 starts, executor=run.executor, n_workers=run.n_workers,
                                 desc="slow-end integrations")
        return {"omega_min": np.array([o.min() for o in oms]),
                "frac_below_2": np.array([np.mean(o < 2.0) for o in oms]),
                "frac_below_12": np.array([np.mean(o < 12.0) for o in oms])}

    return store.memo(run.cache, "captures-lowend", key, integrate)


# ----------------------------------------------------------------------------- Fig. 1

def example_walk(m, walks, rows, regular_onset, n_points=60_000, around=3000):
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
    _, om_x, k_x = fastmap.iterate(m, th0, om0, ex_end, stride=stride)
    if walks["reason"][ex] != "left_table":   # a walk that left the table has no last state
        _, om_end, _ = fastmap.iterate(m, th0, om0, ex_end, stride=ex_end, start=ex_end)
        if om_end.size == 0 or om_end[-1] != walks["omega"][ex]:
            raise RuntimeError(f"the replay of trial {ex} does not reproduce its walk")
    zoom = max(0, ex_onset - around)
    _, om_z, k_z = fastmap.iterate(m, th0, om0, min(ex_end, ex_onset + around), start=zoom)
    row = rows[ex]
    label = f"{row['label']} {row['commensurability'] or ''}".strip() if row else ""
    return {"trial": ex, "onset": ex_onset, "end": ex_end,
            "captured": bool(walks["reason"][ex] == "captured"), "label": label,
            "k": k_x, "omega": om_x, "k_zoom": k_z, "omega_zoom": om_z}


# ----------------------------------------------------------------------------- never stopped

def pack_quiet(states):
    """A list of ``fastmap.QuietRuns`` as arrays, one row per walk."""
    out = {}
    for k in ("hist", "declared", "declared_onset", "left", "occupancy"):
        out[k] = np.array([getattr(s, k) for s in states])
    for k in ("open_run", "n_orbits", "onset", "zero_crossings"):
        out[k] = np.array([getattr(s, k) for s in states], dtype=np.int64)
    for k in ("phi", "omega", "centre", "omega_min", "omega_max"):
        out[k] = np.array([getattr(s, k) for s in states], dtype=np.float64)
    out["reason"] = np.array([s.reason for s in states])
    out["quiets"] = np.asarray(states[0].quiets)
    out["occupancy_edges"] = np.asarray(states[0].occupancy_edges)
    return out


def quiet_walks(m, n_walks, n_orbits, p, run, *, omega_range=None, stage=None,
                name="captures-quiet"):
    """The first ``n_walks`` trials' walks on the map ``m`` to ``n_orbits`` orbits, never
    stopped (``fastmap.run_quiet_ensemble``, staged and checkpointed), memoised.

    Walk ``i`` starts where trial ``i`` of the ensemble starts, so the walks of any map
    (``OdeMap``: the equation of motion) from the same starts to the same horizon are
    what the statistics of its ensembles are set beside.  A killed run resumes from its
    stages, and a longer horizon reuses every stage already walked.

    Parameters
    ----------
    m : fast map (any kind; ``OdeMap`` for the equation of motion)
    n_walks, n_orbits : int
    p : Params
        ``master_seed``, ``omega0_range``, the detector's ``band_n`` and
        ``rate_rad_per_day``, and the thresholds recorded: ``quiet_orbits`` and
        ``stickiness_quiets``.
    run : Run
    omega_range : (float, float), optional
        Initial spins (units of n; default ``omega0_range``).
    stage : int, optional
        Orbits per checkpointed stage (default: one stage).

    Returns
    -------
    dict of ndarray
        ``pack_quiet``'s arrays and ``seconds`` (wall), ``task_seconds`` (the compute of
        every walk-stage, whichever run did it).
    """
    det = fastmap.CaptureDetector(band_n=p.band_n, rate_rad_per_day=p.rate_rad_per_day)
    quiets = sorted(set(p.stickiness_quiets) | {p.quiet_orbits})
    rng = list(p.omega0_range if omega_range is None else omega_range)
    key = dict(kind="quiet-walks", version=1, map=m.key(), n=n_walks, orbits=n_orbits,
               seed=p.master_seed, omega_range=rng, band=det.band_n,
               rate=det.rate_rad_per_day, quiets=quiets, per_decade=PER_DECADE,
               n_decades=N_DECADES, edges=OCCUPANCY_EDGES)

    def walk():
        t0 = time.perf_counter()
        tm = {}
        states = fastmap.run_quiet_ensemble(
            m, n_walks, n_orbits, p.master_seed, detector=det, quiets=quiets,
            per_decade=PER_DECADE, n_decades=N_DECADES, occupancy_edges=OCCUPANCY_EDGES,
            omega_range=tuple(rng), stage=stage, executor=run.executor,
            n_workers=run.n_workers, checkpoint_dir=paths.checkpoint_folder(run.cache),
            timing=tm)
        out = pack_quiet(states)
        out["seconds"] = time.perf_counter() - t0
        out["task_seconds"] = tm["task_seconds"]
        return out

    return store.memo(run.cache, name, key, walk)


def ode_walks(body, p, run, *, n_walks, n_orbits, stage, rtol, omega_range=None,
              name="captures-ode-walks"):
    """``quiet_walks`` of the equation of motion of ``body`` (``maps.ode.OdeMap`` at
    tolerance ``rtol``): the ground truth, with no map at all."""
    return quiet_walks(OdeMap(body, rtol), n_walks, n_orbits, p, run,
                       omega_range=omega_range, stage=stage, name=name)
