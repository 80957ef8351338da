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
* ``gali.gali2_orbits_taylor``: the same GALI(2) loop on the Taylor series of the
  state and tangent vectors (``hy51lib.core.taylor_tangent``), at each of ``--taylor-tols``;
* heyoka's ``taylor_adaptive`` (compact_mode=False) on the same 2- and 6-component
  systems in E (``peers.heyoka_planar``, ``peers.heyoka_planar_variational``), one
  ``propagate_until`` per orbit (renormalising the tangent vectors at each aphelion),
  at tolerance ``--tol``.

Accuracy is reported beside the speed, so that "matching tolerance" can be judged: the
spin after the first orbit against heyoka at tol 1e-15; and, for the three tangent
integrators, the GALI state after ``--orbits`` orbits -- theta, w and the two unit
tangent vectors, renormalised at every aphelion as in the GALI loop -- against
heyoka's variational system at tol 1e-15, as max(|dtheta| mod 2 pi, |dw|, |d u|, |d v|).
Headline: the cheapest Taylor tolerance whose GALI-state error is at most heyoka's at
``--tol``, its time over heyoka's (same interleaved timing: "at equal error").  Best of
``--repeat`` runs, interleaved (robust against other jobs on the machine; the load
average is printed).
"""
from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from hy51lib.core import tangent
from hy51lib import HY51, gali, planar
from hy51lib.testing import peers
from hy51lib.core import taylor, taylor_tangent
from hy51lib.run.timing import best_of_interleaved

TAYLOR_TOLS = (1e-12, 1e-13, 1e-14, 1e-15)


def heyoka_systems(body, tol):
    """heyoka's plain (2) and variational (6 components) planar systems at ``tol``."""
    t0 = time.perf_counter()
    ta_p = peers.heyoka_planar(body.e, body.sigma, tol)
    ta_t = peers.heyoka_planar_variational(body.e, body.sigma, tol)
    return ta_p, ta_t, time.perf_counter() - t0


def renormalise(y):
    """The GALI loop's renormalisation at an aphelion: unit tangent vectors, theta mod 2 pi."""
    y[2:4] /= math.hypot(y[2], y[3])
    y[4:6] /= math.hypot(y[4], y[5])
    y[0] %= 2 * math.pi


def gali_state_taylor(th0, w0, p, phi, n, tol):
    """(theta, w, u, v) after ``n`` orbits of the Taylor GALI loop (unit tangent vectors)."""
    y = np.array([th0, w0, math.cos(phi), math.sin(phi), -math.sin(phi), math.cos(phi)])
    ctx = taylor_tangent.make_context(-math.pi, tol, taylor.default_order(tol), 10**8)
    for k in range(n):
        assert taylor_tangent.orbit_step(k + 1, y, p, ctx) == 0
        renormalise(y)
    return y


def gali_state_dop853(th0, w0, p, phi, n, tol):
    """(theta, w, u, v) after ``n`` orbits of the DOP853 GALI loop (unit tangent vectors)."""
    y, ctx = tangent.planar_start(th0, w0, phi, tol, tol)
    for k in range(n):
        assert tangent.planar_orbit_step(k + 1, y, p, ctx) == 0
        renormalise(y)
    return y


def gali_state_heyoka(ta, th0, w0, phi, n):
    """The same with a heyoka variational integrator (one propagate_until per orbit)."""
    c, s = math.cos(phi), math.sin(phi)
    ta.time = -math.pi
    ta.state[:] = [th0, w0, c, s, -s, c]
    for k in range(n):
        ta.propagate_until(-math.pi + 2 * math.pi * (k + 1))
        renormalise(ta.state)
    return ta.state.copy()


def gali_state_error(y, ref):
    """max(|dtheta| (mod 2 pi), |dw|, |d tangent|) between two GALI states (unit vectors)."""
    d = np.abs(np.asarray(y, dtype=float) - np.asarray(ref, dtype=float))
    d[0] = abs((y[0] - ref[0] + math.pi) % (2 * math.pi) - math.pi)
    return float(d.max())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--orbits", type=int, default=20)
    ap.add_argument("--omega", type=float, default=964.0, help="initial spin, units of n")
    ap.add_argument("--theta", type=float, default=math.pi)
    ap.add_argument("--tol", type=float, default=1e-12, help="rtol = atol (heyoka: tol)")
    ap.add_argument("--taylor-tols", type=float, nargs="+", default=list(TAYLOR_TOLS),
                    help="tolerances of the Taylor tangent kernel")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall clock, or the calling thread's CPU time (robust on a busy "
                         "machine; every integrator here runs in the calling thread)")
    ap.add_argument("--no-heyoka", action="store_true")
    args = ap.parse_args(argv)
    n, th0, w0, tol = args.orbits, args.theta, args.omega, args.tol
    ttols = args.taylor_tols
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

    def tangent_taylor(t):
        st, count, g = gali.gali2_orbits_taylor(th0, w0, p, n, 0.0, phi, t, 0.0)
        assert st == 0
        return count

    fns = [plain, plain_taylor, tangent] + [lambda t=t: tangent_taylor(t) for t in ttols]
    have_heyoka = not args.no_heyoka
    if have_heyoka:
        try:
            ta_p, ta_t, t_build = heyoka_systems(body, tol)
            ref_p, ref_t, _ = heyoka_systems(body, 1e-15)
        except ImportError:
            print("  heyoka not installed: skipped")
            have_heyoka = False
    if have_heyoka:
        def hy_plain():
            ta_p.time = -math.pi
            ta_p.state[:] = [th0, w0]
            for k in range(n):
                ta_p.propagate_until(-math.pi + 2 * math.pi * (k + 1))

        def hy_tangent():
            gali_state_heyoka(ta_t, th0, w0, phi, n)

        def hy_tangent_ref():
            gali_state_heyoka(ref_t, th0, w0, phi, n)

        fns += [hy_plain, hy_tangent, hy_tangent_ref]
    for fn in fns:
        fn()  # compile / load from cache
    times = best_of_interleaved(fns, args.repeat,
                                clock=time.thread_time if args.clock == "cpu" else time.perf_counter)
    ms = [1e3 * t / n for t in times]
    ms_plain, ms_tay, ms_tan = ms[:3]
    ms_tt = ms[3:3 + len(ttols)]
    print(f"2006 HY51, theta0 = {th0:.4f}, omega0 = {w0:g} n, {n} orbits, tol = {tol:g}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {args.clock} clock")
    print(f"  DOP853 plain    : {ms_plain:8.3f} ms/orbit  ({steps['dop853'] / n:.0f} steps/orbit)")
    print(f"  Taylor plain    : {ms_tay:8.3f} ms/orbit  (planar default, tol "
          f"{planar.DEFAULT_RTOL:g}, {steps['taylor'] / n:.0f} steps/orbit)")
    print(f"  DOP853 tangent  : {ms_tan:8.3f} ms/orbit  (ratio to DOP853 plain "
          f"{ms_tan / ms_plain:.2f}, to Taylor plain {ms_tan / ms_tay:.2f})")
    for t, m in zip(ttols, ms_tt):
        print(f"  Taylor tangent  : {m:8.3f} ms/orbit  (tol {t:g}, order "
              f"{taylor.default_order(t)}; to DOP853 tangent {m / ms_tan:.2f}, to Taylor "
              f"plain {m / ms_tay:.2f})")
    if not have_heyoka:
        return 0
    ms_hp, ms_ht, ms_h15 = ms[-3:]
    print(f"  heyoka build (compact_mode=False, both systems): {t_build:.1f} s")
    print(f"  heyoka plain    : {ms_hp:8.3f} ms/orbit  (DOP853 / heyoka {ms_plain / ms_hp:.2f})")
    print(f"  heyoka tangent  : {ms_ht:8.3f} ms/orbit  (DOP853 / heyoka {ms_tan / ms_ht:.2f}; "
          f"heyoka tangent / plain {ms_ht / ms_hp:.2f})")
    print(f"  heyoka tangent  : {ms_h15:8.3f} ms/orbit  (tol 1e-15, the reference below)")
    # accuracy after one orbit against heyoka at 1e-15
    th1, w1 = planar.aphelion_section(th0, w0, 1, body, rtol=tol, atol=tol, method="dop853")
    th1t, w1t = planar.aphelion_section(th0, w0, 1, body)
    ref_p.time = -math.pi
    ref_p.state[:] = [th0, w0]
    ref_p.propagate_until(math.pi)
    w_ref = float(ref_p.state[1])
    ta_p.time = -math.pi
    ta_p.state[:] = [th0, w0]
    ta_p.propagate_until(math.pi)
    print(f"  one-orbit spin error vs heyoka 1e-15: DOP853 {abs(w1[-1] - w_ref):.2e} n, "
          f"Taylor {abs(w1t[-1] - w_ref):.2e} n, heyoka {abs(float(ta_p.state[1]) - w_ref):.2e} n")
    # accuracy of the GALI state after n orbits against heyoka's variational system at 1e-15
    ref = gali_state_heyoka(ref_t, th0, w0, phi, n)
    err_hy = gali_state_error(gali_state_heyoka(ta_t, th0, w0, phi, n), ref)
    err_dop = gali_state_error(gali_state_dop853(th0, w0, p, phi, n, tol), ref)
    err_tt = [gali_state_error(gali_state_taylor(th0, w0, p, phi, n, t), ref) for t in ttols]
    print(f"  GALI state (theta, w, unit tangents) after {n} orbits vs heyoka variational "
          f"1e-15: heyoka {tol:g} {err_hy:.2e}, DOP853 {tol:g} {err_dop:.2e}, "
          + ", ".join(f"Taylor {t:g} {e:.2e}" for t, e in zip(ttols, err_tt)))
    ok = [(m, t, e) for t, m, e in zip(ttols, ms_tt, err_tt) if e <= err_hy]
    if ok:
        m, t, e = min(ok)
        print(f"  at equal error: Taylor tangent (tol {t:g}, error {e:.2e}) {m:.3f} ms/orbit vs "
              f"heyoka tangent (tol {tol:g}, error {err_hy:.2e}) {ms_ht:.3f} ms/orbit: "
              f"ratio {m / ms_ht:.3f}")
    else:
        print(f"  no Taylor tolerance reaches heyoka's error {err_hy:.2e}")
    # The Taylor errors against the tol-1e-15 reference are at that reference's own
    # error (~1e-10 against long double at 964 n, benchmarks/bench_planar.py): the
    # default Taylor tolerance is then as accurate as heyoka at 1e-15.
    i = ttols.index(gali.TAYLOR_TOL) if gali.TAYLOR_TOL in ttols else -1
    print(f"  Taylor tangent (tol {ttols[i]:g}, error {err_tt[i]:.2e} vs heyoka 1e-15) / heyoka "
          f"tangent at tol 1e-15: {ms_tt[i] / ms_h15:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
