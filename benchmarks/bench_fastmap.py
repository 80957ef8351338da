"""Speed of the fast tuple map: ns per orbit per core.

Usage::

    .venv/bin/python benchmarks/bench_fastmap.py [--mode paper|ci] [--orbits 5e6]
                                                 [--walks 8] [--lanes 1 2 4 8]

Walks from random aphelion states (θ0 uniform in [0, π), ω0 uniform in [0, 970] n)
with the capture detector switched off (a walk never stops early), on the cached
table of ``--mode`` (built if missing).  Reported for each number of interleaved
walks per core (``--lanes``): CPU time per orbit of one thread (``time.thread_time``,
robust against other processes on a shared machine) and wall time per orbit; then
the throughput of all cores together (one thread per core, wall time).  Best of
``--repeat`` runs.  Target: <= 25 ns per orbit per core.
"""
from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from hy51lib import HY51, ensemble, fastmap, tables


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mode", default="paper", choices=("paper", "ci"))
    ap.add_argument("--orbits", type=float, default=5e6, help="orbits per walk")
    ap.add_argument("--walks", type=int, default=8, help="walks per thread")
    ap.add_argument("--lanes", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0, help="0: all cores")
    args = ap.parse_args(argv)
    table = tables.load_or_build(HY51, args.mode, verbose=False)
    det = fastmap.CaptureDetector(quiet_orbits=10**15)
    n_orb = int(args.orbits)
    rng = np.random.default_rng(1)
    th0 = rng.uniform(0, math.pi, args.walks)
    w0 = rng.uniform(0, 970, args.walks)
    fastmap.walk_many(table, th0[:2], w0[:2], 10, det)           # compile / load
    out = {"mode": args.mode, "orbits_per_walk": n_orb, "walks": args.walks, "single_thread": {}}
    for lanes in args.lanes:
        best_cpu = best_wall = math.inf
        for _ in range(args.repeat):
            c0, t0 = time.thread_time(), time.perf_counter()
            fastmap.walk_many(table, th0, w0, n_orb, det, keep=4, lanes=lanes)
            best_cpu = min(best_cpu, time.thread_time() - c0)
            best_wall = min(best_wall, time.perf_counter() - t0)
        n = args.walks * n_orb
        out["single_thread"][lanes] = {"cpu_ns_per_orbit": 1e9 * best_cpu / n,
                                       "wall_ns_per_orbit": 1e9 * best_wall / n}
        print(f"lanes={lanes}: {1e9 * best_cpu / n:6.1f} ns/orbit (thread CPU), "
              f"{1e9 * best_wall / n:6.1f} ns/orbit (wall)")
    threads = args.threads or ensemble.default_workers()
    lanes = min(out["single_thread"], key=lambda k: out["single_thread"][k]["cpu_ns_per_orbit"])

    def job(seed):
        r = np.random.default_rng(seed)
        fastmap.walk_many(table, r.uniform(0, math.pi, args.walks), r.uniform(0, 970, args.walks),
                          n_orb, det, keep=4, lanes=lanes)
        return args.walks * n_orb

    best = math.inf
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        with ThreadPoolExecutor(threads) as ex:
            n = sum(ex.map(job, range(threads)))
        best = min(best, time.perf_counter() - t0)
    out["all_cores"] = {"threads": threads, "lanes": lanes,
                        "wall_ns_per_orbit_per_core": 1e9 * best * threads / n,
                        "orbits_per_second": n / best}
    print(f"{threads} threads, lanes={lanes}: {1e9 * best * threads / n:6.1f} ns/orbit/core "
          f"(wall), {n / best:.3g} orbits/s")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
