"""Scaling of the studies' parallel work on a Dask cluster: one worker against two.

Usage::

    .venv/bin/python benchmarks/bench_scheduler.py [--tasks 64] [--orbits 40]

One workload, the σ–e grid's kind of task (``gali.count_task``: GALI(2) of one start
at a grid point, the Taylor tangent kernel), run through ``run.ensemble.run_tasks`` on a
``LocalCluster`` of 1 and then 2 worker processes (one thread each), in the same run,
after a warm-up that loads the compiled kernels in every worker.  Reported: the wall
time of each, the summed compute of the tasks (``task_seconds``), the speed-up 1 → 2,
the serial part of each run (its wall time less its compute shared by its workers:
dispatching, pickling, collecting, checkpoints) and Amdahl's law T(N) = s + C / N
(C the compute of one worker's run) extrapolated to 64 workers.  When the compute per
task grows from 1 to 2 workers, the two shared a busy machine (``compute_ratio``).  The extrapolation
assumes the cluster's workers are as fast as these and the tasks at least as many as
the workers; the σ–e grid has 3600 tasks, the captures' ensembles 16 groups of 32 trials
per map (at most 16 workers busy per ensemble: more help only across stages).
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np


def _tasks(n, orbits):
    rng = np.random.default_rng(5)
    return [dict(sigma=float(s), e=float(e), max_orbits=int(orbits), method="taylor")
            for s, e in zip(rng.uniform(0.05, 0.3, n), rng.uniform(0.9, 0.98, n))]


def run(n_workers, tasks):
    import distributed
    from hy51lib import gali
    from hy51lib.run import ensemble
    with distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ex = client.get_executor()
        ensemble.run_tasks(gali.count_task, tasks[:2 * n_workers], executor=ex,
                           batch_size=1, progress=False)                  # warm-up
        t = {}
        t0 = time.perf_counter()
        out = ensemble.run_tasks(gali.count_task, tasks, executor=ex, batch_size=1,
                                 progress=False, timing=t)
        wall = time.perf_counter() - t0
    return out, wall, t["task_seconds"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", type=int, default=64)
    ap.add_argument("--orbits", type=int, default=40)
    args = ap.parse_args(argv)
    tasks = _tasks(args.tasks, args.orbits)
    r1, w1, c1 = run(1, tasks)
    r2, w2, c2 = run(2, tasks)
    if r1 != r2:
        raise RuntimeError("the results differ between 1 and 2 workers")
    s1, s2 = w1 - c1, w2 - c2 / 2.0        # serial part: wall less compute per worker
    s = max(s1, s2, 0.0)
    w64 = s + c1 / 64.0
    out = {"tasks": args.tasks, "orbits_per_task": args.orbits,
           "wall_seconds": {"1": w1, "2": w2}, "task_seconds": {"1": c1, "2": c2},
           "speedup_1_to_2": w1 / w2, "compute_ratio_2_to_1": c2 / c1,
           "serial_seconds": {"1": s1, "2": s2}, "serial_fraction": s / w1,
           "extrapolated_wall_seconds_64": w64, "extrapolated_speedup_64": w1 / w64}
    print(f"{args.tasks} GALI(2) tasks of {args.orbits} orbits: 1 worker {w1:.2f} s, "
          f"2 workers {w2:.2f} s -> speed-up {w1 / w2:.2f} (ideal 2); tasks' compute "
          f"{c1:.2f} s / {c2:.2f} s (ratio {c2 / c1:.2f}; 1: an idle machine)")
    print(f"serial part {s1:.2f} s / {s2:.2f} s ({100 * s / w1:.1f} % of one worker's time) "
          f"-> 64 workers {w64:.2f} s, speed-up {w1 / w64:.1f}")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
