"""Cost of one orbit with tangent vectors (GALI(2)) against plain integration.

Usage::

    .venv/bin/python benchmarks/bench_gali.py [--orbits 20] [--omega 964] [--tol 1e-12]
                                             [--no-heyoka]

Times, at 2006 HY51 from theta = pi (aphelion), for ``--orbits`` consecutive orbits:

* ``planar.integrate_stops_dop853``: the plain planar equation (2 components), DOP853
  (the like-for-like comparison: the tangent kernel takes exactly its steps);
* ``planar.integrate_stops``: the library's default plain kernel, the adaptive Taylor
  series of ``hy51lib.core.taylor`` (at its default tolerance);
* ``gali.gali2_orbits``: the planar equation plus two tangent vectors (6 components),
  DOP853, renormalised at each aphelion (threshold 0: never stops early);
* heyoka's ``taylor_adaptive`` (compact_mode=False) on the same 2- and 6-component
  systems in E, one ``propagate_until`` per orbit (renormalising the tangent vectors
  at each aphelion), at tolerance ``--tol``.

Accuracy is reported beside the speed, so that "matching tolerance" can be judged: the
spin after the first orbit against heyoka at tol 1e-15.  Best of ``--repeat`` runs,
interleaved (robust against other jobs on the machine; the load average is printed).
"""
from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from hy51lib import HY51, gali, planar
from hy51lib.run.timing import best_of_interleaved


def heyoka_systems(body, tol):
    import heyoka as hy
    e, sig = body.e, body.sigma
    sq = math.sqrt(1 - e * e)
    th, w, u1, v1, u2, v2 = hy.make_vars("th", "w", "u1", "v1", "u2", "v2")
    E = hy.time
    cE, sE = hy.cos(E), hy.sin(E)
    rho = 1 - e * cE
    x, s = cE - e, sq * sE
    a, b = x * x - s * s, 2 * x * s
    s2, c2 = hy.sin(2 * th), hy.cos(2 * th)
    dw = -1.5 * sig * (s2 * a - c2 * b) / rho**4
    kk = -3.0 * sig * (c2 * a + s2 * b) / rho**4
    plain = [(th, w * rho), (w, dw)]
    tangent = plain + [(u1, rho * v1), (v1, kk * u1), (u2, rho * v2), (v2, kk * u2)]
    t0 = time.perf_counter()
    ta_p = hy.taylor_adaptive(plain, [0.0] * 2, time=-math.pi, tol=tol, compact_mode=False)
    ta_t = hy.taylor_adaptive(tangent, [0.0] * 6, time=-math.pi, tol=tol, compact_mode=False)
    return ta_p, ta_t, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--orbits", type=int, default=20)
    ap.add_argument("--omega", type=float, default=964.0, help="initial spin, units of n")
    ap.add_argument("--theta", type=float, default=math.pi)
    ap.add_argument("--tol", type=float, default=1e-12, help="rtol = atol (heyoka: tol)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-heyoka", action="store_true")
    args = ap.parse_args(argv)
    n, th0, w0, tol = args.orbits, args.theta, args.omega, args.tol
    body = HY51
    p = gali.kernel_params(body)
    phi = 0.3
    stops = 2 * math.pi * np.arange(n) + math.pi
    buf = np.empty((n, 2))

    steps = {}

    def plain():
        st, done, steps["dop853"] = planar.integrate_stops_dop853(th0, w0, -math.pi, stops, p,
                                                                  tol, tol, 10**9, buf)
        assert st == 0

    def plain_taylor():
        st, done, steps["taylor"] = planar.integrate_stops(th0, w0, -math.pi, stops, p,
                                                           planar.DEFAULT_RTOL, tol, 10**9, buf)
        assert st == 0

    def tangent():
        st, count, g = gali.gali2_orbits(th0, w0, p, n, 0.0, phi, tol, tol)
        assert st == 0
        return count

    for fn in (plain, plain_taylor, tangent):
        fn()  # compile / load from cache
    t_plain, t_tay, t_tan = best_of_interleaved((plain, plain_taylor, tangent), args.repeat)
    ms_plain, ms_tay, ms_tan = 1e3 * t_plain / n, 1e3 * t_tay / n, 1e3 * t_tan / n
    print(f"2006 HY51, theta0 = {th0:.4f}, omega0 = {w0:g} n, {n} orbits, tol = {tol:g}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"  DOP853 plain    : {ms_plain:8.3f} ms/orbit  ({steps['dop853'] / n:.0f} steps/orbit)")
    print(f"  Taylor plain    : {ms_tay:8.3f} ms/orbit  (planar default, tol "
          f"{planar.DEFAULT_RTOL:g}, {steps['taylor'] / n:.0f} steps/orbit)")
    print(f"  DOP853 tangent  : {ms_tan:8.3f} ms/orbit  (ratio to DOP853 plain "
          f"{ms_tan / ms_plain:.2f}, to Taylor plain {ms_tan / ms_tay:.2f})")
    th1, w1 = planar.aphelion_section(th0, w0, 1, body, rtol=tol, atol=tol, method="dop853")
    th1t, w1t = planar.aphelion_section(th0, w0, 1, body)
    if args.no_heyoka:
        return 0
    try:
        ta_p, ta_t, t_build = heyoka_systems(body, tol)
        ref_p, _, _ = heyoka_systems(body, 1e-15)
    except ImportError:
        print("  heyoka not installed: skipped")
        return 0
    print(f"  heyoka build (compact_mode=False, both systems): {t_build:.1f} s")

    def hy_plain(ta):
        ta.time = -math.pi
        ta.state[:] = [th0, w0]
        for k in range(n):
            ta.propagate_until(-math.pi + 2 * math.pi * (k + 1))
        return float(ta.state[1])

    c, s_ = math.cos(phi), math.sin(phi)

    def hy_tangent():
        ta_t.time = -math.pi
        ta_t.state[:] = [th0, w0, c, s_, -s_, c]
        for k in range(n):
            ta_t.propagate_until(-math.pi + 2 * math.pi * (k + 1))
            st = ta_t.state
            n1, n2 = math.hypot(st[2], st[3]), math.hypot(st[4], st[5])
            st[2:4] /= n1
            st[4:6] /= n2
            st[0] = math.fmod(st[0], 2 * math.pi)
        return float(ta_t.state[1])

    t_hp, t_ht = best_of_interleaved((lambda: hy_plain(ta_p), hy_tangent), args.repeat)
    ms_hp, ms_ht = 1e3 * t_hp / n, 1e3 * t_ht / n
    print(f"  heyoka plain    : {ms_hp:8.3f} ms/orbit  (DOP853 / heyoka {ms_plain / ms_hp:.2f})")
    print(f"  heyoka tangent  : {ms_ht:8.3f} ms/orbit  (DOP853 / heyoka {ms_tan / ms_ht:.2f}; "
          f"heyoka tangent / plain {ms_ht / ms_hp:.2f})")
    # accuracy after one orbit against heyoka at 1e-15
    ref_p.time = -math.pi
    ref_p.state[:] = [th0, w0]
    ref_p.propagate_until(math.pi)
    w_ref = float(ref_p.state[1])
    ta_p.time = -math.pi
    ta_p.state[:] = [th0, w0]
    ta_p.propagate_until(math.pi)
    print(f"  one-orbit spin error vs heyoka 1e-15: DOP853 {abs(w1[-1] - w_ref):.2e} n, "
          f"Taylor {abs(w1t[-1] - w_ref):.2e} n, heyoka {abs(float(ta_p.state[1]) - w_ref):.2e} n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
