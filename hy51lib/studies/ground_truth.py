"""The equation of motion as ground truth: walks of the ODE itself, with no map at all.

Each walk is the aphelion map integrated orbit after orbit (``maps.ode.OdeMap``: the
Taylor kernel from each aphelion state to the next, at the tables' tolerance) from the
paper's initial conditions — trial ``i`` of the captures ensemble starts from
``ensemble.trial_rng(master_seed, i)`` — through the capture detector that never stops
(``fastmap.run_quiet_ensemble``): the lengths of its quiet runs, where each threshold
would have declared a capture and whether the walk left the band again, the range of
ω, its sign changes and the orbits spent at each spin.  The same walks of any fast map
from the same starts to the same horizon are what its statistics are set beside.

The walks advance in stages, checkpointed per walk and stage, so a killed run resumes
and a longer horizon reuses every stage already walked; the result is memoised under a
hash of every input.
"""
from __future__ import annotations

import numpy as np

from .. import fastmap
from ..maps.ode import OdeMap
from ..run import paths, store

__all__ = ["OCCUPANCY_EDGES", "PER_DECADE", "N_DECADES", "quiet_walks", "ode_walks",
           "pack_quiet"]

#: Bins (units of n) of the orbits each walk spends at each aphelion spin.
OCCUPANCY_EDGES = np.arange(-1000.0, 1610.0, 10.0)
#: Bins of the quiet-run histograms: per decade of run length, and decades.
PER_DECADE = 10
N_DECADES = 9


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


def quiet_walks(m, n_walks, n_orbits, p, cache, n_workers, *, omega_range=None, stage=None,
                name="captures-quiet", executor=None):
    """The first ``n_walks`` trials' walks on the map ``m`` to ``n_orbits`` orbits, never
    stopped (``fastmap.run_quiet_ensemble``, staged and checkpointed), memoised.

    Parameters
    ----------
    m : fast map (any kind; ``OdeMap`` for the equation of motion)
    p : dict
        The captures study's parameters (``master_seed``, ``omega0_range``, the
        detector's ``band_n`` and ``rate_rad_per_day``, ``quiet_orbits`` and
        ``stickiness_quiets``: the thresholds recorded).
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
    det = fastmap.CaptureDetector(band_n=p["band_n"], rate_rad_per_day=p["rate_rad_per_day"])
    quiets = sorted(set(p["stickiness_quiets"]) | {p["quiet_orbits"]})
    rng = list(p["omega0_range"] if omega_range is None else omega_range)
    key = dict(kind="quiet-walks", version=1, map=m.key(), n=n_walks, orbits=n_orbits,
               seed=p["master_seed"], omega_range=rng, band=det.band_n,
               rate=det.rate_rad_per_day, quiets=quiets, per_decade=PER_DECADE,
               n_decades=N_DECADES, edges=OCCUPANCY_EDGES)

    def run():
        import time
        t0 = time.perf_counter()
        tm = {}
        states = fastmap.run_quiet_ensemble(
            m, n_walks, n_orbits, p["master_seed"], detector=det, quiets=quiets,
            per_decade=PER_DECADE, n_decades=N_DECADES, occupancy_edges=OCCUPANCY_EDGES,
            omega_range=tuple(rng), stage=stage, executor=executor, n_workers=n_workers,
            checkpoint_dir=paths.checkpoint_folder(cache), timing=tm)
        out = pack_quiet(states)
        out["seconds"] = time.perf_counter() - t0
        out["task_seconds"] = tm["task_seconds"]
        return out

    return store.memo(cache, name, key, run)


def ode_walks(body, p, cache, n_workers, *, n_walks, n_orbits, stage, rtol,
              omega_range=None, name="captures-ode-walks", executor=None):
    """``quiet_walks`` of the equation of motion of ``body`` (``maps.ode.OdeMap`` at
    tolerance ``rtol``): the ground truth."""
    return quiet_walks(OdeMap(body, rtol), n_walks, n_orbits, p, cache, n_workers,
                       omega_range=omega_range, stage=stage, name=name, executor=executor)
