"""Scaling of the studies' parallel work on a Dask cluster: one worker against two.

Usage::

    .venv/bin/python benchmarks/bench_scheduler.py [--tasks 64] [--orbits 40]

One workload, the σ–e grid's kind of task (``gali.count_task``: GALI(2) of one start
at a grid point, the Taylor tangent kernel), run through ``run.ensemble.run_tasks`` on a
``LocalCluster`` of 1 and then 2 worker processes (one thread each), in the same run,
after a warm-up that loads the compiled kernels in every worker.  Reported: the wall
time of each, the summed compute of the tasks (``task_seconds``), the speed-up 1 → 2,
and Amdahl's law extrapolated to 64 workers twice: with the serial fraction that the
speed-up implies (which also holds what two busy cores of one machine cost each other:
a lower bound on the speed-up), and with the dispatch overhead alone (the wall time of
two workers beyond their compute shared between them: pickling, scheduling,
collecting, checkpoints).  ``compute_ratio`` > 1: the compute per task grew from 1 to 2
workers (shared caches, memory, clock).  The extrapolation
assumes the cluster's workers are as fast as these and the tasks at least as many as
the workers; the σ–e grid has 3600 tasks, the captures' ensembles 16 groups of 32 trials
per map (at most 16 workers busy per ensemble: more help only across stages).
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from hy51lib import HY51


def _tasks(n, orbits):
    rng = np.random.default_rng(5)
    # 2006 HY51's period and its 964:1 start, over a patch of the sigma-e plane
    return [dict(sigma=float(s), e=float(e), period=HY51.period, theta0=math.pi, omega0=964.0,
                 max_orbits=int(orbits), method="taylor")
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
    S = w1 / w2
    # Amdahl from the speed-up alone: the serial fraction f with 1 / (f + (1 - f) / 2) = S.
    # It also holds what two busy cores lose to each other (compute_ratio > 1), so it is
    # an upper bound on the dispatch overhead, and its extrapolation a lower bound.
    f = min(max(2.0 / S - 1.0, 0.0), 1.0)
    s64 = 1.0 / (f + (1.0 - f) / 64.0)
    # the same with the per-core slowdown taken out: the overhead is what the wall time
    # of two workers has beyond their compute shared between them
    over = max(w2 - c2 / 2.0, 0.0)
    f_over = over / w1
    s64_over = 1.0 / (f_over + (1.0 - f_over) / 64.0)
    out = {"tasks": args.tasks, "orbits_per_task": args.orbits,
           "wall_seconds": {"1": w1, "2": w2}, "task_seconds": {"1": c1, "2": c2},
           "speedup_1_to_2": S, "compute_ratio_2_to_1": c2 / c1,
           "serial_fraction_from_speedup": f, "extrapolated_speedup_64_from_speedup": s64,
           "overhead_seconds_2": over, "serial_fraction_overhead": f_over,
           "extrapolated_speedup_64_overhead": s64_over}
    print(f"{args.tasks} GALI(2) tasks of {args.orbits} orbits: 1 worker {w1:.2f} s, "
          f"2 workers {w2:.2f} s -> speed-up {S:.2f} (ideal 2); tasks' compute "
          f"{c1:.2f} s / {c2:.2f} s (ratio {c2 / c1:.2f}; 1: cores that do not slow each other)")
    print(f"Amdahl from the speed-up: serial fraction {f:.3f} -> 64 workers: speed-up "
          f"{s64:.1f} (a lower bound); from the dispatch overhead alone ({over:.2f} s): "
          f"{f_over:.3f} -> {s64_over:.1f}")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
