# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Where the 964:1 resonance exists: the σ–e stability map (paper §3, Fig. 5)
#
# The paper asks how the existence of the regular 964:1 circulation resonance depends
# on the triaxiality σ = (B−A)/C and the eccentricity e.  Every trial starts at the
# resonance, θ(0) = π at aphelion and ω(0) = 964 n, and is integrated for at most 100
# orbits together with two tangent (deviation) vectors that start orthonormal in a
# random orientation.  The GALI(2) index, the area spanned by the two unit deviation
# vectors, falls exponentially on a chaotic orbit, as both vectors turn towards the
# most unstable direction, but only as a power law on a regular one.  The paper sets
# the threshold at 10⁻¹² and colour-codes the number of orbits GALI(2) needs to fall
# below it: chaotic starts reach it in a few orbits (red), resonant ones not within
# the 100 orbits (saturated, yellow).  The paper finds a very sharp boundary, with the
# resonance existing only at sufficiently low σ and e, and 2006 HY51 (σ = 0.2,
# e = 0.9684) just inside the stable side.
#
# **Computed here** (`hy51lib.gali`): the planar equation in the eccentric anomaly and
# its tangent equations, a 6-component system integrated with the library's DOP853
# stepper; GALI(2) = |det[ŵ₁ ŵ₂]| of the unit vectors at every aphelion, where the
# vectors are renormalised.  The paper used ChaosTools.jl (Datseris 2018); this is the
# same indicator with our own integrator.  On top of the map:
#
# * the boundary σ at HY51's eccentricity, refined by bisection in σ (not just the
#   grid spacing), with its sensitivity to the integrator tolerance and to the random
#   orientation of the deviation vectors;
# * how sharp the transition is: the σ-distance over which the orbit count falls from
#   100 to below 20 at e = 0.9684;
# * the boundary σ_crit(e) for every eccentricity of the grid (bisection-refined).
#
# The grid runs in parallel through `hy51lib.run.ensemble.run_tasks` (a thread pool by
# default, the kernels are `nogil`; pass any `concurrent.futures` executor, e.g.
# Dask's, as `executor=`), with checkpoints, so a killed run resumes.

# %% tags=["parameters"]
mode = "paper"
n_sigma = 60                 # grid columns (σ)
n_e = 60                     # grid rows (e)
sigma_range = [0.05, 0.40]
e_range = [0.95, 0.99]
theta0 = 3.141592653589793   # π: aligned at aphelion, the paper's start
omega0 = 964.0               # units of n
max_orbits = 100
threshold = 1e-12
seed = 0                     # orientation of the initial orthonormal deviation vectors
rtol = 1e-12
atol = 1e-12
check_rtol = 1e-10           # a second tolerance for the sensitivity of σ_crit
check_seed = 1               # a second orientation for the same check
n_scan = 71                  # σ points of the fine scan at HY51's eccentricity
bisect_tol = 1e-4            # σ bracket of the refined σ_crit at HY51's e
bisect_tol_e = 1e-5          # e bracket of the refined e_crit at HY51's σ
boundary_steps = 3           # bisection halvings of the grid boundary in every row
width_level = 20             # "below ~20 orbits": the chaotic end of the transition
n_workers = 0                # threads (0: all cores)
bench_orbits = 20            # orbits timed for ms per orbit

# %%
import math
import os
import time

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from hy51lib import HY51, gali, planar
from hy51lib.run import ensemble, store
from hy51lib.run import outputs, paths
from hy51lib.testing.peers import best_of_interleaved

SECTION = "sigma_e"
P = paths.folders(mode)
t_start = time.perf_counter()
workers = n_workers or ensemble.default_workers()
phi = gali.orientation_from_seed(seed)
sig = np.linspace(sigma_range[0], sigma_range[1], n_sigma)
ecc = np.linspace(e_range[0], e_range[1], n_e)
base = dict(period=HY51.period, theta0=theta0, omega0=omega0, max_orbits=max_orbits,
            threshold=threshold, phi=phi, rtol=rtol, atol=atol)
# gali.KERNEL_VERSION: the DOP853 part of INTEGRATOR_VERSION, the only kernel used here.
key = dict(section=SECTION, sigma=sig, e=ecc, **base, integrator=gali.KERNEL_VERSION,
           gali=gali.GALI_VERSION)
print(f"{n_e} x {n_sigma} grid, {workers} workers, initial pair orientation φ = {phi:.4f} rad")

# %% [markdown]
# ## The map (cached on disk by a hash of every input)
#
# One task per grid point: the number of orbits for GALI(2) to fall below 10⁻¹²
# (100 when it does not).

# %%
def compute_map():
    t0 = time.perf_counter()
    tasks = [dict(base, sigma=float(s), e=float(e)) for e in ecc for s in sig]
    res = ensemble.run_tasks(gali.count_task, tasks, n_workers=workers,
                             checkpoint_dir=P["cache"] / "ck", job_key=key,
                             desc="σ–e grid")
    count = np.array([r[0] for r in res]).reshape(n_e, n_sigma)
    value = np.array([r[1] for r in res]).reshape(n_e, n_sigma)
    return dict(count=count, value=value, seconds=time.perf_counter() - t0)


grid = store.memo(P["cache"], f"{SECTION}-map", key, compute_map)
count = grid["count"]
print(f"grid: {float(grid['seconds']):.0f} s; stable (count = {max_orbits}) at "
      f"{np.mean(count >= max_orbits):.0%} of the points")

# %% [markdown]
# ## The boundary through HY51: a fine scan and bisection, in σ and in e
#
# A fine scan in σ at HY51's e = 0.9684 first, to see whether the count falls
# monotonically or leaves stable windows above the first chaotic σ; then bisection,
# between the last stable and the first chaotic scan point, for σ_crit, and between
# the last scan point above 20 orbits and the first below for the chaotic end of the
# transition.  The same σ_crit is recomputed at a looser tolerance and with another
# orientation of the deviation vectors: near the boundary the orbits are only weakly
# chaotic (sticky), so σ_crit is not meaningful below that spread.  The same again in
# e at HY51's σ = 0.2, since the boundary turns out to run at nearly constant e.

# %%
scan_key = dict(key, what="hy51-scans", e_hy=HY51.e, sigma_hy=HY51.sigma, n_scan=n_scan,
                bisect_tol=bisect_tol, bisect_tol_e=bisect_tol_e, width_level=width_level,
                check_rtol=check_rtol, check_seed=check_seed)


def first_below(c, level, start=0):
    idx = np.nonzero(np.asarray(c)[start:] < level)[0]
    return None if idx.size == 0 else int(start + idx[0])


def scan_and_bisect(param, fixed, values, tol, checks=True):
    """Counts along ``values`` of ``param`` (the other parameter fixed), and the crossings."""
    other = "e" if param == "sigma" else "sigma"
    tasks = [dict(base, **{param: float(v), other: fixed}) for v in values]
    c = np.array([r[0] for r in ensemble.run_tasks(
        gali.count_task, tasks, n_workers=workers, checkpoint_dir=P["cache"] / "ck",
        job_key=dict(scan_key, param=param), desc=f"scan in {param}")])
    nan2 = np.array([np.nan, np.nan])
    out = {"values": values, "count": c, "crit": nan2, "checks": np.full((2, 2), np.nan),
           "low": nan2}
    i = first_below(c, max_orbits)
    if i is None or i == 0:
        return out
    br = dict(base, **{other: fixed}, param=param, lo=float(values[i - 1]),
              hi=float(values[i]), tol=tol)
    jobs = [br]
    if checks:
        jobs += [dict(br, rtol=check_rtol, atol=check_rtol),
                 dict(br, phi=gali.orientation_from_seed(check_seed))]
    b = ensemble.run_tasks(gali.bisect_task, jobs, n_workers=workers, batch_size=1,
                           progress=False)
    out["crit"] = np.array([b[0]["lo"], b[0]["hi"]])
    if checks:
        out["checks"] = np.array([[x["lo"], x["hi"]] for x in b[1:]])
    j = first_below(c, width_level, i)
    if j is not None:
        lo = max(float(out["crit"][1]), float(values[j - 1]))
        if lo < values[j]:
            w = gali.bisect_task(dict(br, lo=lo, hi=float(values[j]), level=width_level))
            out["low"] = np.array([w["lo"], w["hi"]])
        else:
            out["low"] = np.array([lo, lo])
    return out


def compute_scans():
    t0 = time.perf_counter()
    out = {}
    for name, x in scan_and_bisect("sigma", HY51.e,
                                   np.linspace(sigma_range[0], sigma_range[1], n_scan),
                                   bisect_tol).items():
        out["s_" + name] = x
    for name, x in scan_and_bisect("e", HY51.sigma,
                                   np.linspace(e_range[0], e_range[1], n_scan),
                                   bisect_tol_e).items():
        out["e_" + name] = x
    out["c_hy51"] = np.array(gali.gali2_count(theta0, omega0, HY51, max_orbits, threshold,
                                              phi=phi, rtol=rtol, atol=atol)[0])
    out["seconds"] = np.array(time.perf_counter() - t0)
    return out


scan = store.memo(P["cache"], f"{SECTION}-scans", scan_key, compute_scans)
sigma_crit = float(np.mean(scan["s_crit"]))
e_crit = float(np.mean(scan["e_crit"]))
print(f"σ_crit(e = {HY51.e}) = {sigma_crit:.5f}, e_crit(σ = {HY51.sigma}) = {e_crit:.6f}; "
      f"HY51 count = {int(scan['c_hy51'])}")

# %% [markdown]
# ## The boundary in every row and every column of the grid
#
# In each row (fixed e), the first σ from the low side where GALI(2) reaches the
# threshold, refined by a few bisection halvings between it and the grid point before
# (`boundary`, σ_crit(e)); rows stable across the whole σ range have it above the
# range (null, `boundary_kind = "above"`), rows chaotic everywhere below it.  Because
# the boundary runs nearly along constant e, the same in each column (fixed σ, first e
# from the low side, `boundary_e_crit`) is the better-conditioned description, and is
# the line drawn on the map.

# %%
bnd_key = dict(key, what="boundary-rows-columns", boundary_steps=boundary_steps)
kind_names = {0: "inside", 1: "above", -1: "below"}


def boundary_jobs(axis):
    jobs, where, kinds = [], [], []
    lines = count if axis == "sigma" else count.T
    vals, fixed = (sig, ecc) if axis == "sigma" else (ecc, sig)
    other = "e" if axis == "sigma" else "sigma"
    for r, line in enumerate(lines):
        i = first_below(line, max_orbits)
        kinds.append(1 if i is None else (-1 if i == 0 else 0))
        if i:
            where.append(r)
            jobs.append(dict(base, **{other: float(fixed[r])}, param=axis,
                             lo=float(vals[i - 1]), hi=float(vals[i]),
                             count_lo=int(line[i - 1]), count_hi=int(line[i]),
                             n_steps=boundary_steps))
    return jobs, where, np.array(kinds)


def compute_boundary():
    t0 = time.perf_counter()
    js, ws, ks = boundary_jobs("sigma")
    je, we, ke = boundary_jobs("e")
    res = ensemble.run_tasks(gali.bisect_task, js + je, n_workers=workers, batch_size=1,
                             checkpoint_dir=P["cache"] / "ck", job_key=bnd_key,
                             desc="boundary rows and columns") if js + je else []
    bs = np.full((n_e, 2), np.nan)
    be = np.full((n_sigma, 2), np.nan)
    for r, x in zip(ws, res[:len(js)]):
        bs[r] = (x["lo"], x["hi"])
    for r, x in zip(we, res[len(js):]):
        be[r] = (x["lo"], x["hi"])
    return dict(sigma_bracket=bs, sigma_kind=ks, e_bracket=be, e_kind=ke,
                seconds=time.perf_counter() - t0)


bnd = store.memo(P["cache"], f"{SECTION}-boundary", bnd_key, compute_boundary)
boundary = bnd["sigma_bracket"].mean(axis=1)
boundary_kind = [kind_names[int(k)] for k in bnd["sigma_kind"]]
boundary_e_crit = bnd["e_bracket"].mean(axis=1)
boundary_e_kind = [kind_names[int(k)] for k in bnd["e_kind"]]

# %% [markdown]
# ## Cost: one orbit with and without the tangent vectors
#
# Timed here on HY51 at 964 n (best of seven, interleaved); `benchmarks/bench_gali.py` compares
# with heyoka's Taylor integrator as well.  The tangent system runs on the DOP853
# core and takes exactly the steps of the plain DOP853 kernel
# (`planar.integrate_stops_dop853`; its step-size control is set to see only the
# reference trajectory, `hy51lib/gali.py`), so that ratio is the cost of six
# components against two per step.  `planar.integrate_stops`, the library's default
# plain kernel, is now the adaptive Taylor series (`hy51lib.core.taylor`), faster still.

# %%
p_hy = gali.kernel_params(HY51)
stops = 2 * math.pi * np.arange(bench_orbits) + math.pi
buf = np.empty((bench_orbits, 2))
tol_plain = planar.DEFAULT_RTOL


def run_plain():
    assert planar.integrate_stops(theta0, omega0, -math.pi, stops, p_hy, tol_plain, atol,
                                  10**9, buf)[0] == 0


def run_plain_dop853():
    assert planar.integrate_stops_dop853(theta0, omega0, -math.pi, stops, p_hy, rtol, atol,
                                         10**9, buf)[0] == 0


def run_tangent():
    assert gali.gali2_orbits(theta0, omega0, p_hy, bench_orbits, 0.0, phi, rtol, atol)[0] == 0


for fn in (run_plain, run_plain_dop853, run_tangent):
    fn()   # compile or load from the cache
ms_plain, ms_plain_dop, ms_tan = (1e3 * t / bench_orbits for t in best_of_interleaved(
    (run_plain, run_plain_dop853, run_tangent)))
print(f"ms per orbit at 964 n: with tangent vectors (DOP853) {ms_tan:.2f}; plain DOP853 "
      f"{ms_plain_dop:.2f} (ratio {ms_tan / ms_plain_dop:.2f}); plain default kernel "
      f"(Taylor, tol {tol_plain:g}) {ms_plain:.2f} (ratio {ms_tan / ms_plain:.2f})")

# %% [markdown]
# ## Statistics

# %%
def finite_or_nan(x):
    return float(x) if np.isfinite(x) else math.nan


def window_count(c, level=max_orbits):
    i = first_below(c, level)
    return 0 if i is None else int(np.sum(np.asarray(c)[i:] >= level))


checks = scan["s_checks"].mean(axis=1)
sigma_low = float(np.mean(scan["s_low"]))
e_low = float(np.mean(scan["e_low"]))
all_crit = np.r_[sigma_crit, checks]
stats = {
    "grid_shape": [int(n_e), int(n_sigma)],
    "grid_axes": ["e", "sigma"],
    "sigma_range": [float(sig[0]), float(sig[-1])],
    "e_range": [float(ecc[0]), float(ecc[-1])],
    "theta0": theta0, "omega0_n": omega0, "max_orbits": int(max_orbits),
    "threshold": threshold,
    "sigma_crit_at_hy51_e": sigma_crit,
    "sigma_crit_bracket": scan["s_crit"],
    "sigma_crit_at_check_rtol": finite_or_nan(checks[0]),
    "sigma_crit_at_check_seed": finite_or_nan(checks[1]),
    "sigma_crit_spread": float(np.nanmax(all_crit) - np.nanmin(all_crit)),
    "hy51_count": int(scan["c_hy51"]),
    "hy51_stable": bool(int(scan["c_hy51"]) >= max_orbits),
    "hy51_margin_sigma": sigma_crit - HY51.sigma,
    "width_level_orbits": int(width_level),
    "sigma_below_width_level": sigma_low,
    "transition_width_sigma": sigma_low - sigma_crit,
    "stable_windows_above_sigma_crit": window_count(scan["s_count"]),
    "e_crit_at_hy51_sigma": e_crit,
    "e_crit_bracket": scan["e_crit"],
    "e_crit_at_check_rtol": finite_or_nan(scan["e_checks"].mean(axis=1)[0]),
    "e_crit_at_check_seed": finite_or_nan(scan["e_checks"].mean(axis=1)[1]),
    "hy51_margin_e": e_crit - HY51.e,
    "e_below_width_level": e_low,
    "transition_width_e": e_low - e_crit,
    "stable_windows_above_e_crit": window_count(scan["e_count"]),
    "scan_sigma": scan["s_values"], "scan_sigma_count": scan["s_count"],
    "scan_e": scan["e_values"], "scan_e_count": scan["e_count"],
    "boundary_e": ecc,
    "boundary": boundary,
    "boundary_kind": boundary_kind,
    "boundary_sigma": sig,
    "boundary_e_crit": boundary_e_crit,
    "boundary_e_kind": boundary_e_kind,
    "stable_fraction": float(np.mean(count >= max_orbits)),
    "ms_per_orbit_tangent": ms_tan,
    "ms_per_orbit_plain": ms_plain,
    "ms_per_orbit_plain_kernel": "planar.integrate_stops (Taylor)",
    "ms_per_orbit_plain_dop853": ms_plain_dop,
    "tangent_cost_ratio": ms_tan / ms_plain,
    "tangent_cost_ratio_dop853": ms_tan / ms_plain_dop,
    "load_average_1min": os.getloadavg()[0],
    "wall_seconds": float(grid["seconds"] + scan["seconds"] + bnd["seconds"]),
    "wall_seconds_grid": float(grid["seconds"]),
    "workers": int(workers),
}
{k: v for k, v in stats.items() if not isinstance(v, (list, np.ndarray)) or len(v) <= 3}

# %% [markdown]
# ## Fig. 5: orbits for GALI(2) to fall below 10⁻¹²
#
# Red: chaos, the threshold reached within a few orbits; yellow: saturated at 100
# orbits, the regular 964:1 circulation resonance.  e runs along the horizontal axis,
# so the stable side is on the left, as in the paper's sentence ("close to the
# boundary on the left-hand side").  The white line is the bisection-refined
# boundary e_crit(σ) of each σ column, the star 2006 HY51 with σ = 0.2.

# %%
ds, de = sig[1] - sig[0], ecc[1] - ecc[0]
fig, ax = plt.subplots(figsize=(6.6, 4.8))
mesh = ax.pcolormesh(np.r_[ecc - de / 2, ecc[-1] + de / 2], np.r_[sig - ds / 2, sig[-1] + ds / 2],
                     count.T, cmap="autumn", norm=LogNorm(vmin=1, vmax=max_orbits),
                     shading="flat")
cb = fig.colorbar(mesh, ax=ax)
cb.set_label(f"orbits for GALI(2) < {threshold:g} (at most {max_orbits})")
inside = np.array([k == "inside" for k in boundary_e_kind])
ax.plot(boundary_e_crit[inside], sig[inside], "w-", lw=1.2, label="boundary (bisection in e)")
ax.plot([HY51.e], [HY51.sigma], "*", ms=13, mfc="k", mec="w", label="2006 HY51 (σ = 0.2)")
ax.set_xlabel("eccentricity e")
ax.set_ylabel(r"$\sigma = (B-A)/C$")
ax.set_title(r"$\theta(0)=\pi$, $\omega(0)=964\,n$ at aphelion")
ax.legend(loc="upper right", fontsize=8, framealpha=0.8)
outputs.savefig(fig, SECTION, "map", mode)

# %% [markdown]
# ## The transition through HY51, and what GALI(2) does on either side
#
# Left and middle: the orbit count along the fine scans through HY51, in σ at
# e = 0.9684 and in e at σ = 0.2, with the critical value and where the count falls
# below 20.  Right: GALI(2) histories — HY51 itself, which sits (to within ~10⁻⁴ n)
# on the elliptic centre of the island, where the tangent map is a rotation and
# GALI(2) oscillates without decaying; a start inside the island but off its centre,
# with the k⁻² power law of a regular orbit; and starts just above σ_crit and well
# into chaos, with the exponential fall.

# %%
hist_key = dict(key, what="histories", sigma_crit=sigma_crit)


def compute_histories():
    sc = sigma_crit if math.isfinite(sigma_crit) else HY51.sigma
    cases = {"hy51": (HY51, theta0), "hy51_off_centre": (HY51, theta0 + 0.1),
             "above_crit": (HY51.replace(sigma=min(0.99, sc + 0.01)), theta0),
             "chaotic": (HY51.replace(sigma=min(0.99, sc + 0.1)), theta0)}
    out = {}
    for name, (body, th0) in cases.items():
        r = gali.gali2(th0, omega0, body, max_orbits=max_orbits, threshold=0.0, seed=seed,
                       rtol=rtol, atol=atol)
        out[name] = r.series
        out[name + "_sigma"] = np.array(body.sigma)
    return out


hist = store.memo(P["cache"], f"{SECTION}-histories", hist_key, compute_histories)
k = np.arange(max_orbits + 1)
off = hist["hy51_off_centre"]
sel = k >= 10
stats["hy51_off_centre_loglog_slope"] = float(np.polyfit(np.log(k[sel]), np.log(off[sel]), 1)[0])
stats["hy51_loglog_slope"] = float(np.polyfit(np.log(k[sel]), np.log(hist["hy51"][sel]), 1)[0])
stats["hy51_gali_min"] = float(np.min(hist["hy51"]))

fig, (a0, a1, a2) = plt.subplots(1, 3, figsize=(14, 3.8))
for ax, pre, crit, low, mark, lab in ((a0, "s", sigma_crit, sigma_low, HY51.sigma, "σ"),
                                      (a1, "e", e_crit, e_low, HY51.e, "e")):
    ax.semilogy(scan[pre + "_values"], scan[pre + "_count"], "o-", ms=3, color="tab:red")
    if math.isfinite(crit):
        ax.axvline(crit, color="k", ls="--", lw=0.8, label=f"{lab}_crit = {crit:.5g}")
    if math.isfinite(low):
        ax.axvline(low, color="0.5", ls=":", lw=0.8, label=f"< {width_level} orbits from {low:.5g}")
    ax.axvline(mark, color="tab:blue", lw=0.8, label=f"HY51, {lab} = {mark:g}")
    ax.set_xlabel(lab)
    ax.set_ylabel(f"orbits to GALI(2) < {threshold:g}")
    ax.legend(fontsize=7)
a0.set_title(f"e = {HY51.e}")
a1.set_title(f"σ = {HY51.sigma}")
for name, lab in (("hy51", "HY51 (σ = 0.2), θ(0) = π"),
                  ("hy51_off_centre", "HY51, θ(0) = π + 0.1"),
                  ("above_crit", f"σ = {float(hist['above_crit_sigma']):.3f}"),
                  ("chaotic", f"σ = {float(hist['chaotic_sigma']):.3f}")):
    a2.loglog(k[1:], np.maximum(hist[name][1:], 1e-17), lw=1, label=lab)
a2.loglog(k[10:], off[10] * (k[10:] / 10.0) ** -2, "k:", lw=0.8, label="∝ k⁻²")
a2.axhline(threshold, color="0.5", lw=0.6)
a2.set_xlabel("orbit k")
a2.set_ylabel("GALI(2) at aphelion")
a2.set_title(f"e = {HY51.e}")
a2.legend(fontsize=7)
fig.tight_layout()
outputs.savefig(fig, SECTION, "transition", mode)

# %% [markdown]
# ## Save

# %%
stats["notebook_seconds"] = time.perf_counter() - t_start
params = dict(n_sigma=n_sigma, n_e=n_e, sigma_range=sigma_range, e_range=e_range,
              theta0=theta0, omega0=omega0, max_orbits=max_orbits, threshold=threshold,
              seed=seed, phi=phi, rtol=rtol, atol=atol, check_rtol=check_rtol,
              check_seed=check_seed, n_scan=n_scan, bisect_tol=bisect_tol,
              bisect_tol_e=bisect_tol_e,
              boundary_steps=boundary_steps, width_level=width_level, workers=workers)
print(outputs.save_results(SECTION, mode, stats, params))
print(f"σ_crit at e = 0.9684: {sigma_crit:.4f} (checks {checks[0]:.4f} at rtol "
      f"{check_rtol:g}, {checks[1]:.4f} with seed {check_seed}); HY51 stable: "
      f"{stats['hy51_stable']}; transition width {stats['transition_width_sigma']:.4f}")

# %% [markdown]
# ## Reading the map against the paper
#
# The numbers quoted below are printed by the next cell from the statistics above.
#
# * **A sharp boundary, running at nearly constant e.**  Along e at σ = 0.2 the
#   count falls from the saturated 100 to below 20 within a few 10⁻⁴ in e
#   (`transition_width_e`); along σ at e = 0.9684 the same fall takes a few
#   hundredths in σ (`transition_width_sigma`), and the boundary e_crit(σ) moves by
#   only a few 10⁻³ in e over the whole σ range (`boundary_e_crit`).  So the 964:1
#   resonance exists only if σ *and* e are low enough, as the paper says, but e
#   dominates.  A plausible reading (not computed here): the perihelion kick is the
#   torque averaged over the body's rotations during the passage, which lasts
#   ~ (1−e)^{3/2}/n; at 964 n the averaging suppresses the kick roughly
#   exponentially in the number of rotations per passage, so the kick grows steeply
#   with e and only in proportion to σ.
# * **HY51 just on the stable side.**  GALI(2) at HY51 stays far above the threshold
#   (`hy51_stable`); the margins to the boundary are σ_crit − 0.2 in σ
#   (`hy51_margin_sigma`) and e_crit − 0.9684 in e (`hy51_margin_e`), the latter
#   smaller than the transition width in e.  This is the paper's "located close to
#   the boundary on the left-hand side, just enough for the stable 964:1 circulation
#   resonance to emerge".
# * **The first loss of stability is well defined; the transition is ragged.**  The
#   σ_crit found by bisection is the same at a looser tolerance and with another
#   random orientation of the deviation vectors (`sigma_crit_spread`, against a
#   10⁻⁴ bracket), and no stable σ reappears above it on the scan
#   (`stable_windows_above_sigma_crit`).  Past σ_crit, though, the orbits are only
#   weakly chaotic (sticky): the count jumps up and down between ~20 and ~90
#   before settling at ~10, so the "width" depends on the level chosen (20 here).
# * **No power law at the start itself.**  θ(0) = π, ω(0) = 964 n is, to within
#   ~10⁻⁴ n, the elliptic fixed point at the centre of the 964:1 island (for HY51's σ
#   and e).  There the tangent map is a rotation: GALI(2) oscillates at O(0.1–1) and
#   does not decay (`hy51_loglog_slope` ≈ 0); the k⁻² decay of a regular orbit shows
#   0.1 rad off the centre (`hy51_off_centre_loglog_slope`).  Either way the threshold
#   is not reached within 100 orbits, so the yellow area is the same.

# %%
print(f"σ_crit(e = 0.9684) = {stats['sigma_crit_at_hy51_e']:.4f} "
      f"(spread {stats['sigma_crit_spread']:.4f}); e_crit(σ = 0.2) = "
      f"{stats['e_crit_at_hy51_sigma']:.5f}")
print(f"margins of HY51: Δσ = {stats['hy51_margin_sigma']:+.4f}, "
      f"Δe = {stats['hy51_margin_e']:+.5f}; transition widths: "
      f"{stats['transition_width_sigma']:.4f} in σ, {stats['transition_width_e']:.5f} in e")
inside_e = np.asarray(boundary_e_crit)[[k == "inside" for k in boundary_e_kind]]
if inside_e.size:
    print(f"e_crit(σ) over σ = {sig[0]:.2f} … {sig[-1]:.2f}: {inside_e.min():.4f} … "
          f"{inside_e.max():.4f}")
print(f"GALI(2) log-log slope over orbits 10–100: {stats['hy51_loglog_slope']:+.2f} at HY51's "
      f"start, {stats['hy51_off_centre_loglog_slope']:+.2f} 0.1 rad off it")
