"""Work-precision of the planar integrators against heyoka.py, all in one process.

For each start (theta0 = pi at aphelion, w0 in ``W0S``) and each tolerance, the
error after ``N_ORBITS`` orbits against a reference is set against the best-of-
``REPEATS`` time per orbit, for

* heyoka.py ``taylor_adaptive`` in E (compact_mode=False), tol in ``HEYOKA_TOLS``;
* our DOP853 (``planar.integrate_stops_dop853``, torque-phase step cap), rtol = atol in ``DOP853_TOLS``;
* our Taylor kernel (``taylor.taylor_stops``, default order), tol in ``TAYLOR_TOLS``.

Error: max(|dtheta| [rad], |dw| [n]) after the last orbit (the headline metric); the
JSON also has the max over all aphelia, which is less sensitive to the libration
phase at which the error vector happens to be sampled.

Reference: heyoka in extended precision (``np.longdouble``, tol 1e-19) where the
platform has it.  heyoka at tol 1e-15 in double precision is printed against it: its
own round-off floor (3.7e-10 after 5 orbits at 964 n, from the accumulated E and the
unreduced angle) lies above the errors of heyoka at tol 1e-14 and of the Taylor
kernel at its tightest tolerances, which a double-precision reference could not
resolve.  ``--ref double`` uses heyoka at tol 1e-15 (double) instead.

Timing: every configuration runs once per repeat, repeats interleaved, so that load
from other processes on a shared machine hits all of them alike; best of the repeats.
The time is the calling thread's CPU time (``time.thread_time``: every integrator
here runs in the calling thread), which a busy machine inflates far less than the
wall clock; the JSON has both (``--clock wall`` to tabulate the wall clock).

Headline: at 964 n, each of our integrators' time at the error heyoka reaches at tol
1e-12, by log-log interpolation along its Pareto front, divided by heyoka's time.

Tangent rows (the GALI(2) system, at 964 n only; ``--no-tangent`` skips them): the
planar equation with two tangent vectors, renormalised at every aphelion as in the
GALI loop, for ``N_ORBITS`` orbits; error: max(|dtheta| mod 2 pi, |dw|, |d u|, |d v|)
of that GALI state after the last orbit against heyoka's variational system
(``peers.heyoka_planar_variational``) at the same reference as the planar rows; the
JSON also has the error against heyoka's variational system at tol 1e-15 in double
(``err_vs_heyoka_1e15``).  Integrators: heyoka's variational system
(``heyoka-var``, tol in ``HEYOKA_TOLS``), our DOP853 GALI kernel (``dop853-tan``,
``gali.gali2_orbits``, rtol = atol in ``DOP853_TOLS``) and the Taylor tangent kernel
(``taylor-tan``, ``gali.gali2_orbits_taylor``, tol in ``TAYLOR_TOLS``); the timed
run is the jitted GALI kernel (threshold 0, so it never stops early).

Usage: ``python benchmarks/bench_planar.py [--quick] [--out DIR] [--ref {auto,double}]
[--repeats N] [--clock {cpu,wall}]``
(``--quick``: 964 n only, two or three tolerances each, for a smoke test).
Writes ``work_precision.png``, ``.pdf`` and ``.json`` into DIR (default: this folder).
"""
import argparse
import json
import math
import os
import platform
import sys
import time

import numpy as np

from hy51lib.core import tangent
from hy51lib import HY51, gali, planar
from hy51lib.testing import peers
from hy51lib.core import taylor, taylor_tangent

N_ORBITS = 5
REPEATS = 3
THETA0 = math.pi
W0S = (100.0, 500.0, 964.0, 1600.0)
HEYOKA_TOLS = (1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14)
DOP853_TOLS = (1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14)
TAYLOR_TOLS = (1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14, 1e-15)
QUICK_TOLS = (1e-10, 1e-12, 1e-14)
HEADLINE_W0 = 964.0
HEADLINE_TOL = 1e-12
MAX_STEPS = 10**8


def heyoka_integrator(tol, fp_type=None):
    """heyoka.py integrator of the planar equation in E (the equation of planar.py).

    Parameters
    ----------
    tol : float
        heyoka tolerance.
    fp_type : type, optional
        ``np.longdouble`` for the extended-precision reference; default double.
    """
    return peers.heyoka_planar(HY51.e, HY51.sigma, tol, fp_type)


def aphelia(n_orbits):
    """Eccentric anomalies of the aphelia ending orbits 1..n (the float values used by all)."""
    return np.array([-math.pi + 2.0 * math.pi * (k + 1) for k in range(n_orbits)])


def heyoka_run(ta, theta0, w0, stops, fp=float):
    """Propagate to each stop with propagate_until (lands exactly, like our kernels)."""
    ta.time = fp(-math.pi)
    ta.state[:] = [fp(theta0), fp(w0)]
    out = []
    steps = 0
    for E in stops:
        res = ta.propagate_until(fp(E))
        steps += int(res[3])
        out.append(ta.state.copy())
    return np.array(out), steps


def reference(theta0, w0, stops, kind):
    """Reference states at the stops, shape (n, 2), dtype longdouble or float."""
    if kind == "longdouble":
        ta = heyoka_integrator(1e-19, np.longdouble)
        return heyoka_run(ta, theta0, w0, stops, np.longdouble)[0]
    ta = heyoka_integrator(1e-15)
    return heyoka_run(ta, theta0, w0, stops)[0].astype(np.longdouble)


def errors(states, ref):
    """(final error, max over aphelia, final |dtheta|, final |dw|) against ref."""
    d = np.abs(np.asarray(states, dtype=np.float64).astype(np.longdouble) - ref).astype(float)
    return float(d[-1].max()), float(d.max()), float(d[-1, 0]), float(d[-1, 1])


def pareto(points):
    """Lower-left front of (time, err) points, sorted by time, errors strictly decreasing."""
    front = []
    for t, err in sorted(points):
        if err > 0 and (not front or err < front[-1][1]):
            front.append((t, err))
    return front


def time_at_error(points, target):
    """Time at which the Pareto front of ``points`` reaches ``target`` (log-log interp.).

    Returns None if the front never reaches it; the cheapest point if it always does.
    """
    front = pareto(points)
    if not front or front[-1][1] > target:
        return None
    if front[0][1] <= target:
        return front[0][0]
    for (t0, e0), (t1, e1) in zip(front[:-1], front[1:]):
        if e0 > target >= e1:
            a = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + a * (math.log(t1) - math.log(t0)))
    return None


def make_runners(w0, stops, tols, kind):
    """One closure per (integrator, tol): run() -> (states (n, 2), steps)."""
    p_taylor = np.array([HY51.e, HY51.sigma, math.sqrt(1.0 - HY51.e ** 2)])
    p_dop = planar.kernel_params(HY51)
    runners = []
    for tol in tols["heyoka"]:
        ta = heyoka_integrator(tol)

        def run(ta=ta):
            return heyoka_run(ta, THETA0, w0, stops)
        runners.append(("heyoka", tol, run))
    for tol in tols["dop853"]:
        def run(tol=tol):
            out = np.empty((stops.size, 2))
            st, done, steps = planar.integrate_stops_dop853(THETA0, w0, -math.pi, stops,
                                                            p_dop, tol, tol, MAX_STEPS, out)
            assert st == 0, st
            return out, steps
        runners.append(("dop853", tol, run))
    for tol in tols["taylor"]:
        def run(tol=tol):
            out = np.empty((stops.size, 2))
            st, done, steps = taylor.taylor_stops(THETA0, w0, -math.pi, stops, p_taylor,
                                                  tol, MAX_STEPS, out)
            assert st == 0, st
            return out, steps
        runners.append(("taylor", tol, run))
    return runners


def _renormalise(y):
    # as the GALI loop at an aphelion: unit tangent vectors, theta reduced
    y[2:4] /= math.hypot(float(y[2]), float(y[3]))
    y[4:6] /= math.hypot(float(y[4]), float(y[5]))
    y[0] %= 2.0 * math.pi


PHI = 0.3  # orientation of the initial orthonormal pair of the tangent rows


def heyoka_gali_state(ta, w0, n, fp=float):
    """GALI state (theta, w, u, v) after n orbits of a heyoka variational integrator."""
    c, s = math.cos(PHI), math.sin(PHI)
    ta.time = fp(-math.pi)
    ta.state[:] = [fp(v) for v in (THETA0, w0, c, s, -s, c)]
    steps = 0
    for k in range(n):
        res = ta.propagate_until(fp(-math.pi) + fp(2.0 * math.pi) * (k + 1))
        steps += int(res[3])
        st = ta.state
        st[2:4] /= np.hypot(st[2], st[3])
        st[4:6] /= np.hypot(st[4], st[5])
        st[0] = st[0] % fp(2.0 * math.pi)
    return ta.state.copy(), steps


def gali_error(y, ref):
    """max(|dtheta| mod 2 pi, |dw|, |d tangent|) of a GALI state against a reference."""
    d = np.abs(np.asarray(y, dtype=np.float64).astype(np.longdouble) - ref).astype(float)
    dth = float(y[0]) - float(ref[0])
    d[0] = abs((dth + math.pi) % (2.0 * math.pi) - math.pi)
    return float(d.max())


def make_tangent_runners(w0, tols):
    """(name, tol, timed(), state()) per configuration: timed runs the jitted kernel,
    state returns (GALI state after N_ORBITS, steps) from the same one-orbit steps."""
    p = gali.kernel_params(HY51)
    c, s = math.cos(PHI), math.sin(PHI)
    runners = []
    for tol in tols["heyoka"]:
        ta = peers.heyoka_planar_variational(HY51.e, HY51.sigma, tol)

        def run(ta=ta):
            return heyoka_gali_state(ta, w0, N_ORBITS)
        runners.append(("heyoka-var", tol, run, run))
    for tol in tols["dop853"]:
        def timed(tol=tol):
            assert gali.gali2_orbits(THETA0, w0, p, N_ORBITS, 0.0, PHI, tol, tol)[0] == 0

        def state(tol=tol):
            y, ctx = tangent.planar_start(THETA0, w0, PHI, tol, tol)
            for k in range(N_ORBITS):
                assert tangent.planar_orbit_step(k + 1, y, p, ctx) == 0
                _renormalise(y)
            return y, int(ctx[5])
        runners.append(("dop853-tan", tol, timed, state))
    for tol in tols["taylor"]:
        def timed(tol=tol):
            assert gali.gali2_orbits_taylor(THETA0, w0, p, N_ORBITS, 0.0, PHI, tol, 0.0)[0] == 0

        def state(tol=tol):
            y = np.array([THETA0, w0, c, s, -s, c])
            ctx = taylor_tangent.make_context(-math.pi, tol, taylor.default_order(tol),
                                              MAX_STEPS)
            for k in range(N_ORBITS):
                assert taylor_tangent.orbit_step(k + 1, y, p, ctx) == 0
                _renormalise(y)
            return y, int(ctx[4])
        runners.append(("taylor-tan", tol, timed, state))
    return runners


def bench_tangent(w0, tols, kind, repeats, clock):
    """The tangent (GALI) rows at w0: one block like ``bench_one``'s."""
    if kind == "longdouble":
        ta = peers.heyoka_planar_variational(HY51.e, HY51.sigma, 1e-19, np.longdouble)
        ref = heyoka_gali_state(ta, w0, N_ORBITS, np.longdouble)[0]
    else:
        ta = peers.heyoka_planar_variational(HY51.e, HY51.sigma, 1e-15)
        ref = heyoka_gali_state(ta, w0, N_ORBITS)[0].astype(np.longdouble)
    hy15 = heyoka_gali_state(peers.heyoka_planar_variational(HY51.e, HY51.sigma, 1e-15),
                             w0, N_ORBITS)[0]
    runners = make_tangent_runners(w0, tols)
    results = {}
    for name, tol, timed, state in runners:  # untimed first: errors, steps, compile
        y, steps = state()
        timed()
        results[(name, tol)] = dict(integrator=name, tol=tol, steps_per_orbit=steps / N_ORBITS,
                                    err_final=gali_error(y, ref),
                                    err_vs_heyoka_1e15=gali_error(y, hy15.astype(np.longdouble)),
                                    cpu_ms_per_orbit_all=[], wall_ms_per_orbit_all=[])
    for _ in range(repeats):
        for name, tol, timed, state in runners:
            c0, t0 = time.thread_time(), time.perf_counter()
            timed()
            t1, c1 = time.perf_counter(), time.thread_time()
            results[(name, tol)]["cpu_ms_per_orbit_all"].append(1e3 * (c1 - c0) / N_ORBITS)
            results[(name, tol)]["wall_ms_per_orbit_all"].append(1e3 * (t1 - t0) / N_ORBITS)
    rows = []
    for r in results.values():
        r["cpu_ms_per_orbit"] = min(r["cpu_ms_per_orbit_all"])
        r["wall_ms_per_orbit"] = min(r["wall_ms_per_orbit_all"])
        r["ms_per_orbit"] = r["cpu_ms_per_orbit"] if clock == "cpu" else r["wall_ms_per_orbit"]
        rows.append(r)
    return dict(w0=w0, theta0=THETA0, n_orbits=N_ORBITS, rows=rows, kind="tangent",
                phi=PHI, heyoka_1e15_vs_reference=gali_error(hy15, ref))


def print_tangent_table(block):
    print(f"\nGALI state (theta, w, two unit tangent vectors), w0 = {block['w0']:g} n, "
          f"error after {block['n_orbits']} orbits (heyoka variational tol 1e-15 double vs "
          f"reference: {block['heyoka_1e15_vs_reference']:.1e})")
    print(f"  {'integrator':<10} {'tol':>7} {'ms/orbit':>9} {'wall':>7} {'steps/orb':>9} "
          f"{'err':>9} {'vs hy1e-15':>10}")
    for r in block["rows"]:
        print(f"  {r['integrator']:<10} {r['tol']:>7.0e} {r['ms_per_orbit']:>9.3f} "
              f"{r['wall_ms_per_orbit']:>7.3f} {r['steps_per_orbit']:>9.0f} "
              f"{r['err_final']:>9.2e} {r['err_vs_heyoka_1e15']:>10.2e}")


def bench_one(w0, tols, kind, repeats, clock):
    stops = aphelia(N_ORBITS)
    ref = reference(THETA0, w0, stops, kind)
    hy15 = heyoka_run(heyoka_integrator(1e-15), THETA0, w0, stops)[0]
    runners = make_runners(w0, stops, tols, kind)
    results = {}
    for name, tol, run in runners:  # untimed first run: errors, steps, numba compile
        states, steps = run()
        err_final, err_max, dth, dw = errors(states, ref)
        results[(name, tol)] = dict(integrator=name, tol=tol, steps_per_orbit=steps / N_ORBITS,
                                    err_final=err_final, err_max_aphelia=err_max,
                                    dtheta_final=dth, dw_final=dw,
                                    cpu_ms_per_orbit_all=[], wall_ms_per_orbit_all=[])
    for _ in range(repeats):
        for name, tol, run in runners:
            c0, t0 = time.thread_time(), time.perf_counter()
            run()
            t1, c1 = time.perf_counter(), time.thread_time()
            results[(name, tol)]["cpu_ms_per_orbit_all"].append(1e3 * (c1 - c0) / N_ORBITS)
            results[(name, tol)]["wall_ms_per_orbit_all"].append(1e3 * (t1 - t0) / N_ORBITS)
    rows = []
    for r in results.values():
        r["cpu_ms_per_orbit"] = min(r["cpu_ms_per_orbit_all"])
        r["wall_ms_per_orbit"] = min(r["wall_ms_per_orbit_all"])
        r["ms_per_orbit"] = r["cpu_ms_per_orbit"] if clock == "cpu" else r["wall_ms_per_orbit"]
        rows.append(r)
    return dict(w0=w0, theta0=THETA0, n_orbits=N_ORBITS, rows=rows,
                heyoka_1e15_vs_reference=errors(hy15, ref)[0])


def print_table(block):
    print(f"\nw0 = {block['w0']:g} n, theta0 = pi, error after {block['n_orbits']} orbits "
          f"(heyoka tol 1e-15 double vs reference: {block['heyoka_1e15_vs_reference']:.1e})")
    print(f"  {'integrator':<8} {'tol':>7} {'ms/orbit':>9} {'wall':>7} {'steps/orb':>9} "
          f"{'err':>9} {'|dth|':>9} {'|dw|':>9} {'max(aph)':>9}")
    for r in block["rows"]:
        print(f"  {r['integrator']:<8} {r['tol']:>7.0e} {r['ms_per_orbit']:>9.3f} "
              f"{r['wall_ms_per_orbit']:>7.3f} "
              f"{r['steps_per_orbit']:>9.0f} {r['err_final']:>9.2e} {r['dtheta_final']:>9.2e} "
              f"{r['dw_final']:>9.2e} {r['err_max_aphelia']:>9.2e}")


def _names(block):
    if block.get("kind") == "tangent":
        return "heyoka-var", ("taylor-tan", "dop853-tan")
    return "heyoka", ("taylor", "dop853")


def headline(block, metric="err_final"):
    rows = block["rows"]
    peer, ours = _names(block)
    ref = [r for r in rows if r["integrator"] == peer and r["tol"] == HEADLINE_TOL]
    if not ref:
        return None
    t_h, e_h = ref[0]["ms_per_orbit"], ref[0][metric]
    out = dict(w0=block["w0"], metric=metric, heyoka_tol=HEADLINE_TOL, heyoka_ms=t_h,
               heyoka_err=e_h, kind=block.get("kind", "planar"))
    for name in ours:
        pts = [(r["ms_per_orbit"], r[metric]) for r in rows if r["integrator"] == name]
        t = time_at_error(pts, e_h)
        out[name + "_ms"] = t
        out[name + "_ratio"] = None if t is None else t / t_h
    return out


def print_headline(h):
    print(f"\nHeadline at {h['w0']:g} n ({h['kind']}, {h['metric']}): heyoka tol "
          f"{h['heyoka_tol']:.0e} reaches {h['heyoka_err']:.2e} in {h['heyoka_ms']:.3f} ms/orbit")
    for name in (("taylor-tan", "dop853-tan") if h["kind"] == "tangent" else ("taylor", "dop853")):
        if name + "_ms" not in h:
            continue
        t, r = h[name + "_ms"], h[name + "_ratio"]
        if t is None:
            print(f"  {name:<7}: does not reach that error in the tolerance range")
        else:
            verdict = f"{1 / r:.2f}x faster" if r <= 1 else f"{r:.2f}x slower"
            print(f"  {name:<7}: {t:.3f} ms/orbit at that error, time_ours/time_heyoka = "
                  f"{r:.3f} ({verdict})")


def plot(blocks, path_base, clock_label="CPU"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FormatStrFormatter
    n = len(blocks)
    ncol = 2 if n > 1 else 1
    nrow = (n + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 4.2 * nrow), squeeze=False)
    style = {"heyoka": ("C0", "o", "heyoka taylor_adaptive"),
             "dop853": ("C1", "s", "DOP853 (planar.integrate_stops_dop853)"),
             "taylor": ("C2", "^", "Taylor (taylor.taylor_stops)"),
             "heyoka-var": ("C0", "o", "heyoka variational system"),
             "dop853-tan": ("C1", "s", "DOP853 tangent (gali.gali2_orbits)"),
             "taylor-tan": ("C2", "^", "Taylor tangent (gali.gali2_orbits_taylor)")}
    for ax, block in zip(axes.ravel(), blocks):
        tangent = block.get("kind") == "tangent"
        for name, (color, marker, label) in style.items():
            if name.endswith(("-var", "-tan")) != tangent:
                continue
            rs = sorted((r for r in block["rows"] if r["integrator"] == name),
                        key=lambda r: -r["tol"])
            if not rs:
                continue
            ax.loglog([r["ms_per_orbit"] for r in rs], [r["err_final"] for r in rs],
                      marker=marker, color=color, label=label)
            for r in rs:
                ax.annotate(f"{-math.log10(r['tol']):.0f}", (r["ms_per_orbit"], r["err_final"]),
                            textcoords="offset points", xytext=(3, 3), fontsize=6, color=color)
            if name in ("heyoka", "heyoka-var"):
                h = [r for r in rs if r["tol"] == HEADLINE_TOL]
                if h:
                    ax.axhline(h[0]["err_final"], color=color, lw=0.6, ls=":")
        ax.set_title(f"{'GALI state + tangents, ' if tangent else ''}w0 = {block['w0']:g} n, "
                     f"theta0 = pi, {block['n_orbits']} orbits", fontsize=9)
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(FormatStrFormatter("%g"))
        ax.tick_params(axis="x", which="minor", labelsize=6)
        ax.set_xlabel(f"time per orbit (ms, {clock_label})")
        ax.set_ylabel("error after the last orbit (max |dθ|, |dw|, |d tangent|)" if tangent
                      else "error after the last orbit (max |dθ| rad, |dw| n)", fontsize=8)
        if tangent:
            ax.legend(fontsize=7)
        ax.grid(True, which="both", lw=0.3)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    axes.ravel()[0].legend(fontsize=7)
    fig.suptitle("Planar spin equation, e = 0.9684, σ = 0.2 (labels: -log10 tol)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path_base + ".png", dpi=150)
    fig.savefig(path_base + ".pdf")
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="964 n only, two or three tolerances each")
    ap.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)),
                    help="output directory (default: benchmarks/)")
    ap.add_argument("--ref", choices=("auto", "double"), default="auto",
                    help="reference: heyoka long double tol 1e-19 (auto, if available) or "
                         "heyoka double tol 1e-15")
    ap.add_argument("--repeats", type=int, default=REPEATS, help="timing repeats (best of)")
    ap.add_argument("--no-tangent", action="store_true",
                    help="skip the tangent (GALI) rows")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                    help="time by the calling thread's CPU clock (default; robust to other "
                         "processes on a shared machine) or by the wall clock")
    args = ap.parse_args(argv)
    kind = "double"
    if args.ref == "auto" and np.finfo(np.longdouble).eps < 1e-17:
        kind = "longdouble"
    if args.quick:
        w0s = (HEADLINE_W0,)
        tols = dict(heyoka=QUICK_TOLS, dop853=QUICK_TOLS[:2], taylor=QUICK_TOLS)
    else:
        w0s = W0S
        tols = dict(heyoka=HEYOKA_TOLS, dop853=DOP853_TOLS, taylor=TAYLOR_TOLS)
    t_start = time.perf_counter()
    blocks = []
    for w0 in w0s:
        block = bench_one(w0, tols, kind, args.repeats, args.clock)
        print_table(block)
        blocks.append(block)
    if not args.no_tangent:
        block = bench_tangent(HEADLINE_W0, tols, kind, args.repeats, args.clock)
        print_tangent_table(block)
        blocks.append(block)
    heads = []
    for block in blocks:
        if block["w0"] == HEADLINE_W0:
            metrics = (("err_final",) if block.get("kind") == "tangent"
                       else ("err_final", "err_max_aphelia"))
            for metric in metrics:
                h = headline(block, metric)
                if h:
                    print_headline(h)
                    heads.append(h)
    os.makedirs(args.out, exist_ok=True)
    base = os.path.join(args.out, "work_precision")
    plot(blocks, base, "CPU" if args.clock == "cpu" else "wall")
    import heyoka
    import numba
    meta = dict(reference=("heyoka long double tol 1e-19" if kind == "longdouble"
                           else "heyoka double tol 1e-15"),
                e=HY51.e, sigma=HY51.sigma, n_orbits=N_ORBITS, repeats=args.repeats,
                clock=args.clock,
                quick=args.quick, python=sys.version.split()[0], numpy=np.__version__,
                numba=numba.__version__, heyoka=heyoka.__version__,
                machine=platform.machine(), processor=platform.processor(),
                cpu_count=os.cpu_count(), taylor_version=taylor.TAYLOR_VERSION,
                taylor_tangent_version=taylor_tangent.TAYLOR_TANGENT_VERSION,
                dop853_tangent_version=gali.KERNEL_VERSION, tangent_phi=PHI,
                taylor_default_orders={f"{t:.0e}": taylor.default_order(t) for t in TAYLOR_TOLS},
                wall_s=time.perf_counter() - t_start)
    with open(base + ".json", "w") as fh:
        json.dump(dict(meta=meta, blocks=blocks, headline=heads), fh, indent=1)
    print(f"\nwrote {base}.png, .pdf, .json ({meta['wall_s']:.0f} s)")
    return blocks, heads


if __name__ == "__main__":
    main()
