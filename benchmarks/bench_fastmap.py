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

Further rows, ratios in the same run: the ensemble walker (8 lanes) against a plain
serial walk of the same table (one walk, no lanes, no prefetch: ``tuplemap.replay``),
whose ratio shows how much of the memory latency the lanes hide (goal <= 0.35); the
same two on a table small enough to stay in the cache (``resident_ns``: what is left
when memory is free, the arithmetic and bookkeeping of an orbit); the walker on the
table's coefficients on 2 MiB pages (as built) against the same coefficients on
ordinary 4 KiB pages (``huge_pages``); and the walker on each kind of map from the same
states, short walks and long (``kinds_ns``, goals ``KIND_GOALS``: the published map at
<= 1.35x the B-spline one, the area-preserving map at <= 1.8x).

Peers, run in the same process and printed as ratios: the same map written the
straightforward way with scipy (``RectBivariateSpline`` bicubic on the high-spin band,
evaluated in a Python loop), and one orbit of direct integration
(``planar.aphelion_section``, the Taylor kernel at its default tolerance) at 964 n.
"""
from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from hy51lib import HY51, fastmap, planar
from hy51lib.maps import bspline, grid
from hy51lib.run import ensemble


def scipy_map_ns(table, n_orbits=20_000, band=-1, w0=1000.0, th0=0.4):
    """ns per orbit of the map done with scipy: a bicubic RectBivariateSpline of dω and
    δφ on one band (φ padded periodically), stepped in a Python loop."""
    from scipy.interpolate import RectBivariateSpline
    b = table.spec.bands[band]
    dw, dphi = table.values[band]
    ph = b.phis()
    pad = 3
    phx = np.concatenate([ph[-pad:] - math.pi, ph, ph[:pad] + math.pi])
    ext = [np.concatenate([v[:, -pad:], v, v[:, :pad]], axis=1) for v in (dw, dphi)]
    sd, sp = (RectBivariateSpline(b.omegas(), phx, v, kx=3, ky=3) for v in ext)
    lo, hi = b.omega_lo + 1.0, b.omega_hi - 1.0
    th, w = th0, w0
    t0 = time.thread_time()
    for _ in range(n_orbits):
        phi = (th + math.pi * w) % math.pi
        d = float(sd.ev(w, phi))
        w1 = min(max(w + d, lo), hi)
        th = (th + math.pi * (w + w1) + float(sp.ev(w, phi))) % math.pi
        w = w1
    return 1e9 * (time.thread_time() - t0) / n_orbits


def direct_orbit_ns(w0=964.0, n_orbits=20):
    """ns per orbit of direct integration (Taylor kernel, default tolerance)."""
    planar.aphelion_section(0.3, w0, 2, body=HY51)                            # compile / load
    t0 = time.thread_time()
    planar.aphelion_section(0.3, w0, n_orbits, body=HY51)
    return 1e9 * (time.thread_time() - t0) / n_orbits


def serial_walk_ns(table, th0, w0, n_orbits, repeat):
    """ns per orbit of a plain serial walk of the same table: one walk, no lanes, no
    prefetch, no detector (the map's reference replay: its step in a loop)."""
    ring = np.zeros(2), np.zeros(2), np.zeros(2)
    ph0 = table.start_phases(np.asarray(th0, dtype=float), np.asarray(w0, dtype=float))
    table.replay_kernel(ph0[0], w0[0], 10, *ring)                        # compile / load
    best = math.inf
    for _ in range(repeat):
        c0 = time.thread_time()
        for p, w in zip(ph0, w0):
            table.replay_kernel(p, w, n_orbits, *ring)
        best = min(best, time.thread_time() - c0)
    return 1e9 * best / (len(th0) * n_orbits)


def resident_ns(table, n_walks, n_orbits, det, repeat):
    """ns per orbit (thread CPU, best of ``repeat``) of the 8-lane walker and of the
    plain serial walk on a table that stays in the L1/L2 cache: one band of the top
    band's φ resolution, dω ≡ 0 (every walk keeps its ω, so it reads one row of cells,
    a few tens of kB) and δφ = 0.3 sin 2φ.  The same arithmetic per orbit as on the
    paper's 8 MB table, without its memory traffic: what the lanes cost when memory is
    free."""
    top = table.spec.bands[-1]
    small = bspline.Table.from_function(
        grid.GridSpec((grid.Band(960.0, 960.0 + 8 * top.step, top.step, top.n_phi),)),
        lambda W, PH: (0.0 * W, 0.3 * np.sin(2.0 * PH)), body=HY51)
    rng = np.random.default_rng(2)
    th0 = rng.uniform(0, math.pi, n_walks)
    w0 = rng.uniform(961.0, 960.0 + 7 * top.step, n_walks)
    fastmap.walk_many(small, th0[:2], w0[:2], 10, det, keep=4)           # compile / load
    best = math.inf
    for _ in range(repeat):
        c0 = time.thread_time()
        fastmap.walk_many(small, th0, w0, n_orbits, det, keep=4, lanes=8)
        best = min(best, time.thread_time() - c0)
    return {"lanes8": 1e9 * best / (n_walks * n_orbits),
            "serial": serial_walk_ns(small, th0, w0, n_orbits, repeat),
            "table_bytes": int(small.packed.nbytes)}


def huge_pages_ns(table, th0, w0, n_orbits, det, lanes, repeat):
    """ns per orbit (thread CPU, best of ``repeat``, alternated) of the ensemble walker
    on the table as built (coefficients on 2 MiB pages, ``hy51lib._memory``) and on the
    same coefficients in ordinary memory (4 KiB pages); the walks are identical."""
    import copy
    plain = copy.copy(table)
    plain.packed = np.array(table.packed)            # an ordinary heap copy
    best = {"huge_pages": math.inf, "ordinary_pages": math.inf}
    ends = {}
    for _ in range(repeat):
        for name, m in (("huge_pages", table), ("ordinary_pages", plain)):
            c0 = time.thread_time()
            r = fastmap.walk_many(m, th0, w0, n_orbits, det, keep=4, lanes=lanes)
            best[name] = min(best[name], time.thread_time() - c0)
            ends[name] = [(x.omega, x.theta, x.n_orbits) for x in r]
    if ends["huge_pages"] != ends["ordinary_pages"]:
        raise RuntimeError("walks differ between the two memories")
    return {k: 1e9 * v / (len(th0) * n_orbits) for k, v in best.items()}


#: Goals of the other kinds' walkers, as ratios to the B-spline walker's ns per orbit
#: (8 lanes, the same starts, one run): the published map's and the area-preserving
#: map's; the half-orbit map solves two implicit equations per orbit and has none yet.
KIND_GOALS = {"published": 1.35, "symplectic": 1.8}


def kinds_ns(table, mode, th0, w0, horizons, det, lanes, repeat):
    """ns per orbit (thread CPU, best of ``repeat``) of the ensemble walker on each kind
    of map from the same states, for each walk length of ``horizons`` (a short walk
    pays its start-up, a long one the steady state): the B-spline table, the
    area-preserving map fitted to it (``symplectic``, seam 800 n), the published map
    and the half-orbit map of ``mode`` (``maps.load``: built and cached when missing)."""
    from hy51lib import maps
    from hy51lib.maps import symplectic
    kinds = {"bspline": table, "symplectic": symplectic.build(table),
             "published": maps.load("published", HY51, mode, verbose=False),
             "halforbit": maps.load("halforbit", HY51, mode, verbose=False, progress=False)}
    out = {}
    for kind, m in kinds.items():
        fastmap.walk_many(m, th0[:2], w0[:2], 10, det, keep=4)            # compile / load
        out[kind] = {}
        for n_orbits in horizons:
            best = math.inf
            for _ in range(repeat):
                c0 = time.thread_time()
                fastmap.walk_many(m, th0, w0, n_orbits, det, keep=4, lanes=lanes)
                best = min(best, time.thread_time() - c0)
            out[kind][n_orbits] = 1e9 * best / (len(th0) * n_orbits)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mode", default="paper", choices=("paper", "ci"))
    ap.add_argument("--orbits", type=float, default=5e6, help="orbits per walk")
    ap.add_argument("--walks", type=int, default=16, help="walks per thread")
    ap.add_argument("--lanes", type=int, nargs="+", default=[1, 2, 4, 8, 16])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0, help="0: all cores")
    args = ap.parse_args(argv)
    table = bspline.load_or_build(HY51, args.mode, verbose=False)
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
    ours = out["single_thread"][lanes]["cpu_ns_per_orbit"]
    serial = serial_walk_ns(table, th0, w0, n_orb, args.repeat)
    out["serial_walk_ns_per_orbit"] = serial
    out["ratio_lanes8_to_serial"] = out["single_thread"].get(8, out["single_thread"][lanes])[
        "cpu_ns_per_orbit"] / serial
    print(f"plain serial walk (one lane, no prefetch): {serial:6.1f} ns/orbit -> 8 lanes / "
          f"serial = {out['ratio_lanes8_to_serial']:.2f}  (goal <= 0.35)")
    res = resident_ns(table, args.walks, n_orb, det, args.repeat)
    out["cache_resident_ns_per_orbit"] = res
    lanes8 = out["single_thread"].get(8, out["single_thread"][lanes])["cpu_ns_per_orbit"]
    print(f"on a cache-resident table ({res['table_bytes'] / 1e3:.0f} kB, same arithmetic): "
          f"8 lanes {res['lanes8']:.1f} ns/orbit, serial {res['serial']:.1f} -> memory is "
          f"{1 - res['lanes8'] / lanes8:.0%} of the 8-lane time on the paper's table, "
          f"{1 - res['serial'] / serial:.0%} of the serial walk's")
    hp = huge_pages_ns(table, th0, w0, n_orb, det, 8, args.repeat)
    out["huge_pages_ns_per_orbit"] = hp
    out["ratio_huge_to_ordinary_pages"] = hp["huge_pages"] / hp["ordinary_pages"]
    print(f"8 lanes, coefficients on huge pages {hp['huge_pages']:.1f} ns/orbit, on ordinary "
          f"pages {hp['ordinary_pages']:.1f} -> ratio {out['ratio_huge_to_ordinary_pages']:.2f}")
    horizons = (10_000, max(n_orb // 5, 10_000))
    kinds = kinds_ns(table, args.mode, th0, w0, horizons, det, 8, args.repeat)
    out["kinds_ns_per_orbit"] = kinds
    out["ratio_to_bspline"] = {k: {h: v[h] / kinds["bspline"][h] for h in v}
                               for k, v in kinds.items()}
    for h in horizons:
        print(f"map kinds, 8 lanes, walks of {h} orbits: " + ", ".join(
            f"{k} {v[h]:.1f} ns/orbit ({out['ratio_to_bspline'][k][h]:.2f} x bspline"
            + (f", goal <= {KIND_GOALS[k]}" if k in KIND_GOALS else "") + ")"
            for k, v in kinds.items()))
    peer = {"scipy_map_ns_per_orbit": scipy_map_ns(table),
            "direct_integration_ns_per_orbit_964n": direct_orbit_ns()}
    out["peers"] = peer
    out["ratio_to_scipy_map"] = ours / peer["scipy_map_ns_per_orbit"]
    out["ratio_to_direct_integration"] = ours / peer["direct_integration_ns_per_orbit_964n"]
    print(f"scipy map: {peer['scipy_map_ns_per_orbit'] / 1e3:.1f} us/orbit -> ours/scipy = "
          f"{out['ratio_to_scipy_map']:.2e}; direct integration at 964 n: "
          f"{peer['direct_integration_ns_per_orbit_964n'] / 1e6:.2f} ms/orbit -> ours/direct = "
          f"{out['ratio_to_direct_integration']:.2e}")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
