"""Speed of the published-map walker (``hy51lib.published``): ns per orbit per core.

Usage::

    .venv/bin/python benchmarks/bench_published.py [--orbits 2e6] [--walks 8]
                                                   [--lanes 1 4 8] [--synthetic]

Walks from random aphelion states (θ0 uniform in [0, π), ω0 uniform in [0, 970] n)
with the capture detector switched off, on the cached published table (10001 × 151
nodes; ``--synthetic``: a table of the same size and layout whose node values are a
chaotic-looking function, so that the benchmark needs no build).  Reported per number
of interleaved walks (``--lanes``): CPU time of the thread per orbit
(``time.thread_time``, robust against other processes on a shared machine).  Peers in
the same process: ``fastmap.walk_many`` (our banded B-spline map) on the cached paper
table if there is one, else on a synthetic table of the paper grid (same size and
layout), and the published map done the straightforward way, scipy's
``RectBivariateSpline.ev`` (the same FITPACK spline) stepped in a Python loop.
Best of ``--repeat`` runs.
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from hy51lib import HY51, fastmap
from hy51lib.maps import bspline, grid, published


def synthetic_kicks(W, PH):
    """Node values that make walks wander over 0–1100 n (not physics: a load generator)."""
    return (30.0 * np.exp(-np.abs(W) / 250.0) * np.sin(2 * PH + 0.05 * W) + 0.5 * np.exp(-W / 50.0),
            0.02 * np.cos(2 * PH) * np.exp(-np.abs(W) / 300.0))


def best_cpu(fn, repeat):
    best = math.inf
    for _ in range(repeat):
        c0 = time.thread_time()
        fn()
        best = min(best, time.thread_time() - c0)
    return best


def scipy_loop_ns(table, n_orbits=20_000, th0=0.4, w0=500.0):
    """ns per orbit of the published map with scipy ``.ev`` in a Python loop."""
    s_dw, s_dp = table.scipy_splines
    th, w = th0, w0
    t0 = time.thread_time()
    for _ in range(n_orbits):
        ph = (th + math.pi * w) % math.pi
        d = float(s_dw.ev(w, ph))
        p = float(s_dp.ev(w, ph))
        w1 = min(max(w + d, table.omega_min), table.omega_max)
        th = (th + math.pi * (w + w1) + p) % (2 * math.pi)
        w = w1
    return 1e9 * (time.thread_time() - t0) / n_orbits


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--orbits", type=float, default=2e6, help="orbits per walk")
    ap.add_argument("--walks", type=int, default=8, help="walks per run")
    ap.add_argument("--lanes", type=int, nargs="+", default=[1, 4, 8])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--synthetic", action="store_true")
    args = ap.parse_args(argv)
    if args.synthetic or not published.table_path().exists():
        pt = published.PublishedTable.from_function(published.PUBLISHED, synthetic_kicks)
        which = "synthetic"
    else:
        pt = published.load_or_build(verbose=False)
        which = "published"
    if bspline.table_path("paper", body=HY51).exists():
        bt = bspline.load_or_build(HY51, "paper", verbose=False)
        bwhich = "paper"
    else:
        bt = bspline.Table.from_function(grid.GRIDS["paper"], synthetic_kicks, body=HY51)
        bwhich = "synthetic"
    det = fastmap.CaptureDetector(quiet_orbits=10**15)
    rng = np.random.default_rng(1)
    th0 = rng.uniform(0, math.pi, args.walks)
    w0 = rng.uniform(0, 970, args.walks)
    n_orb = int(args.orbits)
    n = args.walks * n_orb
    fastmap.walk_many(pt, th0[:2], w0[:2], 10, det, keep=4)      # compile / load
    fastmap.walk_many(bt, th0[:2], w0[:2], 10, det, keep=4)
    out = {"published_table": which, "bspline_table": bwhich, "orbits_per_walk": n_orb,
           "walks": args.walks, "published": {}, "fastmap": {}}
    for lanes in args.lanes:
        c = best_cpu(lambda: fastmap.walk_many(pt, th0, w0, n_orb, det, keep=4, lanes=lanes),
                     args.repeat)
        f = best_cpu(lambda: fastmap.walk_many(bt, th0, w0, n_orb, det, keep=4, lanes=lanes),
                     args.repeat)
        out["published"][lanes] = 1e9 * c / n
        out["fastmap"][lanes] = 1e9 * f / n
        print(f"lanes={lanes}: published {1e9 * c / n:6.1f} ns/orbit, "
              f"fastmap (B-spline) {1e9 * f / n:6.1f} ns/orbit (thread CPU)")
    out["scipy_ev_loop_ns_per_orbit"] = scipy_loop_ns(pt)
    best = min(out["published"].values())
    out["ratio_scipy_to_published"] = out["scipy_ev_loop_ns_per_orbit"] / best
    out["ratio_published_to_fastmap"] = best / min(out["fastmap"].values())
    print(f"scipy .ev loop: {out['scipy_ev_loop_ns_per_orbit'] / 1e3:.1f} us/orbit "
          f"({out['ratio_scipy_to_published']:.0f} x the jitted walker); published / fastmap "
          f"= {out['ratio_published_to_fastmap']:.2f}")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
