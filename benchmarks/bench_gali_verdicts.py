"""GALI(2) verdicts on the sigma-e grid: the Taylor tangent kernel against DOP853.

Usage::

    .venv/bin/python benchmarks/bench_gali_verdicts.py [--stride 3] [--taylor-tol 1e-12 ...]
                                                      [--out FILE.json]

The grid, start, orbit limit, threshold, orientation and DOP853 tolerances are the
paper-mode parameters of ``notebooks/sigma_e.py`` (read from its ``parameters`` cell,
not copied); ``--stride s`` takes every s-th sigma and e of that grid (3: 20 x 20 of
the 60 x 60 cells).  For every cell, single-threaded, the orbit count to the GALI(2)
threshold with ``method="dop853"`` and with ``method="taylor"`` at each
``--taylor-tol`` (default: the tolerance the notebook passes, ``rtol``, and
``gali.TAYLOR_TOL``).  The verdict is "regular" when the count reaches the orbit limit,
else "chaotic".  Every cell whose verdict differs is printed with both counts and the
minimum GALI(2) of each run, and whether it lies on the grid's regular/chaotic
boundary (a 4-neighbour with the other DOP853 verdict); cells whose counts differ but
not their verdict are summarised.
"""
from __future__ import annotations

import argparse
import ast
import json
import os
import time
from pathlib import Path

import numpy as np

from hy51lib import HY51, Body, gali

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "sigma_e.py"


def notebook_parameters(path=NOTEBOOK):
    """The assignments of the notebook's ``parameters`` cell, as a dict."""
    text = path.read_text()
    start = text.index('# %% tags=["parameters"]')
    cell = text[start:].split("\n# %%", 1)[0]
    out = {}
    for node in ast.parse(cell).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            out[node.targets[0].id] = ast.literal_eval(node.value)
    return out


def run_cell(sigma, e, prm, phi, method, tol):
    body = Body(e=e, period=HY51.period, sigma=sigma)
    t0 = time.perf_counter()
    r = gali.gali2(prm["theta0"], prm["omega0"], body, max_orbits=prm["max_orbits"],
                   threshold=prm["threshold"], seed=prm["seed"], rtol=tol,
                   atol=prm["atol"], method=method)
    assert abs(r.phi - phi) == 0.0
    return dict(count=r.count, gali_min=float(np.min(r.series)), orbits=r.count,
                seconds=time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stride", type=int, default=3)
    ap.add_argument("--taylor-tol", type=float, nargs="*", default=None)
    ap.add_argument("--out", default=None, help="write the per-cell results as JSON")
    args = ap.parse_args(argv)
    prm = notebook_parameters()
    phi = gali.orientation_from_seed(prm["seed"])
    sig = np.linspace(*prm["sigma_range"], prm["n_sigma"])[::args.stride]
    ecc = np.linspace(*prm["e_range"], prm["n_e"])[::args.stride]
    tols = args.taylor_tol or sorted({prm["rtol"], gali.TAYLOR_TOL}, reverse=True)
    runs = [("dop853", prm["rtol"])] + [("taylor", t) for t in tols]
    limit = prm["max_orbits"]
    print(f"{ecc.size} x {sig.size} cells of the sigma_e grid (stride {args.stride}); "
          f"theta0 = {prm['theta0']:.4f}, omega0 = {prm['omega0']:g} n, {limit} orbits, "
          f"threshold {prm['threshold']:g}, phi = {phi:.4f}; load {os.getloadavg()[0]:.1f}")
    res = {r: np.empty((ecc.size, sig.size), dtype=object) for r in runs}
    secs = {r: 0.0 for r in runs}
    for r in runs:  # compile / load from the cache outside the timing
        run_cell(float(sig[0]), float(ecc[0]), dict(prm, max_orbits=1), phi, *r)
    t_start = time.perf_counter()
    for i, e in enumerate(ecc):
        for j, s in enumerate(sig):
            for r in runs:
                c = run_cell(float(s), float(e), prm, phi, *r)
                res[r][i, j] = c
                secs[r] += c["seconds"]
        print(f"  row {i + 1}/{ecc.size} (e = {e:.5f}) done, {time.perf_counter() - t_start:.0f} s",
              flush=True)
    count = {r: np.array([[c["count"] for c in row] for row in res[r]]) for r in runs}
    orbits = {r: int(count[r].sum()) for r in runs}
    ref = count[runs[0]]
    reg = ref >= limit
    boundary = np.zeros_like(reg)
    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        sh = np.zeros_like(reg)
        a = slice(max(di, 0), reg.shape[0] + min(di, 0))
        b = slice(max(-di, 0), reg.shape[0] + min(-di, 0))
        c_ = slice(max(dj, 0), reg.shape[1] + min(dj, 0))
        d = slice(max(-dj, 0), reg.shape[1] + min(-dj, 0))
        sh[a, c_] = reg[b, d] != reg[a, c_]
        boundary |= sh
    print(f"DOP853 rtol = atol = {prm['rtol']:g}: {reg.sum()} regular, {(~reg).sum()} chaotic; "
          f"{orbits[runs[0]]} orbits in {secs[runs[0]]:.1f} s "
          f"({1e3 * secs[runs[0]] / orbits[runs[0]]:.2f} ms/orbit)")
    summary = []
    for r in runs[1:]:
        c = count[r]
        diff = np.argwhere((c >= limit) != reg)
        dc = np.abs(c - ref)
        print(f"Taylor tol {r[1]:g}: {orbits[r]} orbits in {secs[r]:.1f} s "
              f"({1e3 * secs[r] / orbits[r]:.2f} ms/orbit); verdicts differing from DOP853: "
              f"{len(diff)}; counts differing: {(dc > 0).sum()} (by more than 1: "
              f"{(dc > 1).sum()}, max {dc.max()})")
        cells = []
        for i, j in diff:
            a, b = res[runs[0]][i, j], res[r][i, j]
            cells.append(dict(e=float(ecc[i]), sigma=float(sig[j]), count_dop853=int(a["count"]),
                              count_taylor=int(b["count"]),
                              gali_min_dop853=a["gali_min"], gali_min_taylor=b["gali_min"],
                              on_boundary=bool(boundary[i, j])))
            print(f"    e = {ecc[i]:.6f}, sigma = {sig[j]:.6f}: count DOP853 {a['count']}, "
                  f"Taylor {b['count']}; min GALI(2) {a['gali_min']:.2e} / "
                  f"{b['gali_min']:.2e}; on the boundary: {bool(boundary[i, j])}")
        for i, j in np.argwhere((dc > 1) & ((c >= limit) == reg)):
            print(f"    (same verdict) e = {ecc[i]:.6f}, sigma = {sig[j]:.6f}: count "
                  f"DOP853 {ref[i, j]}, Taylor {c[i, j]}")
        summary.append(dict(tol=r[1], n_verdicts_differ=len(diff), cells=cells,
                            n_counts_differ=int((dc > 0).sum()),
                            n_counts_differ_by_more_than_1=int((dc > 1).sum()),
                            ms_per_orbit=1e3 * secs[r] / orbits[r]))
    print(f"total {time.perf_counter() - t_start:.0f} s")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(dict(sigma=sig.tolist(), e=ecc.tolist(), stride=args.stride,
                           parameters=prm, phi=phi,
                           dop853_ms_per_orbit=1e3 * secs[runs[0]] / orbits[runs[0]],
                           counts={f"{m}:{t:g}": count[(m, t)].tolist() for m, t in runs},
                           taylor=summary), fh, indent=1)
    return summary


if __name__ == "__main__":
    main()
