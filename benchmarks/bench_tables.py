"""Cost of building the impulse tables: ms per orbit, and the build time it implies.

Usage::

    .venv/bin/python benchmarks/bench_tables.py [--mode paper|ci] [--rows 3]

Times ``spline.fill_row`` (one row = n_phi direct integrations, ``planar.one_orbit``)
for ``--rows`` rows spread over each band of the mode's grid, on one thread
(``time.thread_time``), fits the cost per orbit as a function of |ω|, and
extrapolates the whole table on all cores (assuming perfect scaling).  Prints the
recorded build time of the cached table too, when there is one.  Target (paper
table): <= 15 minutes on 2 cores.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from hy51lib import HY51, planar
from hy51lib.maps import bspline, grid
from hy51lib.core import spline
from hy51lib.run import ensemble


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mode", default="paper", choices=("paper", "ci"))
    ap.add_argument("--rows", type=int, default=3, help="sample rows per band")
    ap.add_argument("--cores", type=int, default=0, help="0: this machine's")
    args = ap.parse_args(argv)
    spec = grid.GRIDS[args.mode]
    p = planar.kernel_params(HY51)
    dw = np.empty(256)
    dp = np.empty(256)
    spline.fill_row(100.0, 4, p, spec.rtol, spec.atol, dw, dp)         # compile / load
    samples = []
    for band in spec.bands:
        for w in np.linspace(band.omega_lo, band.omega_hi, args.rows):
            c0 = time.thread_time()
            spline.fill_row(float(w), band.n_phi, p, spec.rtol, spec.atol, dw, dp)
            samples.append((abs(float(w)), (time.thread_time() - c0) / band.n_phi))
    s = np.array(samples)
    coef = np.polyfit(s[:, 0], s[:, 1], 1)                   # cost per orbit ~ a |w| + b
    total = 0.0
    for band in spec.bands:
        total += band.n_phi * np.sum(np.maximum(np.polyval(coef, np.abs(band.omegas())), 1e-7))
    cores = args.cores or ensemble.default_workers()
    out = {"mode": args.mode, "n_orbits": spec.n_points, "rtol": spec.rtol,
           "ms_per_orbit": {f"{w:g}": 1e3 * c for w, c in samples},
           "core_seconds": total, "cores": cores, "minutes_on_cores": total / cores / 60}
    for w, c in samples:
        print(f"|w| = {w:7.1f} n: {1e3 * c:7.3f} ms/orbit")
    print(f"{spec.n_points} orbits: {total:.0f} core-s, ≈ {total / cores / 60:.1f} min on "
          f"{cores} cores (perfect scaling)")
    path = bspline.table_path(args.mode, HY51)
    if path.exists():
        info = bspline.load_or_build(HY51, args.mode, verbose=False).info
        out["recorded_build"] = {k: info.get(k) for k in ("build_seconds", "workers",
                                                           "ms_per_orbit_core")}
        print("recorded build of the cached table:", out["recorded_build"])
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
