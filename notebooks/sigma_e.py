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
# **Computed here** (`hy51lib.studies.sigma_e`, through `hy51lib.gali`): the planar equation in the eccentric anomaly and
# its tangent equations, a 6-component system integrated by default with the
# library's Taylor series of the state and tangent vectors (`gali_method = "taylor"`,
# `hy51lib.core.taylor_tangent`; `"dop853"` selects the DOP853 stepper, whose orbit counts
# are identical on a 10 × 10 subgrid, `benchmarks/bench_gali_verdicts.py`); GALI(2) = |det[ŵ₁ ŵ₂]| of the unit vectors at every aphelion, where the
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
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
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
n_scan = 71                  # σ points of the fine scan at the body's eccentricity
bisect_tol = 1e-4            # σ bracket of the refined σ_crit at the body's e
bisect_tol_e = 1e-5          # e bracket of the refined e_crit at the body's σ
boundary_steps = 3           # bisection halvings of the grid boundary in every row
width_level = 20             # "below ~20 orbits": the chaotic end of the transition
n_workers = 0                # threads (0: all cores)
bench_orbits = 20            # orbits timed for ms per orbit
gali_method = "taylor"       # integrator of the tangent system: "taylor" or "dop853"

# %%
import time

from hy51lib.studies import sigma_e as study

t_start = time.perf_counter()
params = study.validate(dict(
    mode=mode, name=name, e=e, period_days=period_days, sigma=sigma, a_au=a_au,
    n_sigma=n_sigma, n_e=n_e, sigma_range=sigma_range, e_range=e_range,
    theta0=theta0, omega0=omega0, max_orbits=max_orbits, threshold=threshold, seed=seed,
    rtol=rtol, atol=atol, check_rtol=check_rtol, check_seed=check_seed, n_scan=n_scan,
    bisect_tol=bisect_tol, bisect_tol_e=bisect_tol_e, boundary_steps=boundary_steps,
    width_level=width_level, n_workers=n_workers, bench_orbits=bench_orbits,
    gali_method=gali_method))

# %%
import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from hy51lib.body import body_from_params
from hy51lib.run import outputs, paths
from hy51lib.run.timing import best_of_interleaved

SECTION = study.SECTION

# %% [markdown]
# ## What `study.compute` runs (each part cached on disk by a hash of every input)
#
# **The map.** One task per grid point: the number of orbits for GALI(2) to fall below
# 10⁻¹² (100 when it does not).
#
# **The boundary through the body: a fine scan and bisection, in σ and in e.**  A fine scan
# in σ at the body's e (2006 HY51's 0.9684) first, to see whether the count falls monotonically or
# leaves stable windows above the first chaotic σ; then bisection
# (`gali.bisect_task`, on `hy51lib.bisect.bisect_boundary`), between the last stable
# and the first chaotic scan point, for σ_crit, and between the last scan point above
# 20 orbits and the first below for the chaotic end of the transition.  The same
# σ_crit is recomputed at a looser tolerance and with another orientation of the
# deviation vectors: near the boundary the orbits are only weakly chaotic (sticky), so
# σ_crit is not meaningful below that spread.  The same again in e at the body's σ (0.2),
# since the boundary turns out to run at nearly constant e.
#
# **The boundary in every row and every column of the grid.**  In each row (fixed e),
# the first σ from the low side where GALI(2) reaches the threshold, refined by a few
# bisection halvings between it and the grid point before (`boundary`, σ_crit(e));
# rows stable across the whole σ range have it above the range (null,
# `boundary_kind = "above"`), rows chaotic everywhere below it.  Because the boundary
# runs nearly along constant e, the same in each column (fixed σ, first e from the low
# side, `boundary_e_crit`) is the better-conditioned description, and is the line
# drawn on the map.
#
# **Cost: one orbit with and without the tangent vectors**, timed on the body at its start
# (best of seven, interleaved; `benchmarks/bench_gali.py` compares with heyoka's
# Taylor integrator as well).  The DOP853 tangent system takes
# exactly the steps of the plain DOP853 kernel (`planar.integrate_stops_dop853`; its
# step-size control is set to see only the reference trajectory, `hy51lib/gali.py`),
# so that ratio is the cost of six components against two per step.
# `planar.integrate_stops`, the library's default plain kernel, is the adaptive Taylor
# series (`hy51lib.core.taylor`); the Taylor tangent kernel (the default here) adds the
# two tangent vectors to it.
#
# **GALI(2) histories** on either side of the boundary (the right panel of the
# transition figure below).

# %%
res = study.compute(params, timer=best_of_interleaved)
stats, fig_data = res["stats"], res["plot"]
sig, ecc, count = fig_data["sigma"], fig_data["e"], fig_data["count"]
sigma_crit, e_crit = fig_data["sigma_crit"], fig_data["e_crit"]
B, w0 = body_from_params(params), stats["omega0_n"]     # the body, its start (n)
for label, key in (("stable fraction of the grid", "stable_fraction"),
                  (f"σ_crit at e = {B.e:g}", "sigma_crit_at_body_e"),
                  (f"  … at rtol {check_rtol:g}", "sigma_crit_at_check_rtol"),
                  (f"  … with seed {check_seed}", "sigma_crit_at_check_seed"),
                  (f"e_crit at σ = {B.sigma:g}", "e_crit_at_body_sigma"),
                  (f"{name}: orbit count", "body_count"),
                  ("transition width in σ", "transition_width_sigma"),
                  ("transition width in e", "transition_width_e"),
                  ("ms per orbit, tangent (Taylor)", "ms_per_orbit_tangent_taylor"),
                  ("ms per orbit, tangent (DOP853)", "ms_per_orbit_tangent_dop853"),
                  ("  ratio to plain DOP853", "tangent_cost_ratio_dop853"),
                  ("  ratio to plain Taylor", "tangent_cost_ratio")):
    print(f"{label:<32} {stats[key]:.6g}")

# %% [markdown]
# ## Fig. 5: orbits for GALI(2) to fall below 10⁻¹²
#
# Red: chaos, the threshold reached within a few orbits; yellow: saturated at 100
# orbits, the regular 964:1 circulation resonance.  e runs along the horizontal axis,
# so the stable side is on the left, as in the paper's sentence ("close to the
# boundary on the left-hand side").  The white line is the bisection-refined
# boundary e_crit(σ) of each σ column, the star the body (2006 HY51 with σ = 0.2).
# The discussion below reads the paper's body; another body's values are in the
# printed lines and the figures.

# %%
ds, de = sig[1] - sig[0], ecc[1] - ecc[0]
fig, ax = plt.subplots(figsize=(6.6, 4.8))
mesh = ax.pcolormesh(np.r_[ecc - de / 2, ecc[-1] + de / 2], np.r_[sig - ds / 2, sig[-1] + ds / 2],
                     count.T, cmap="autumn", norm=LogNorm(vmin=1, vmax=max_orbits),
                     shading="flat")
cb = fig.colorbar(mesh, ax=ax)
thr = rf"$10^{{{math.log10(threshold):.0f}}}$"
cb.set_label(f"orbits until GALI(2) < {thr} (orbit number;\nfew: chaotic, {max_orbits}: regular)")
inside = np.array([k == "inside" for k in stats["boundary_e_kind"]])
ax.plot(np.asarray(stats["boundary_e_crit"])[inside], sig[inside], "w-", lw=1.2,
        label=r"boundary $e_{\rm crit}(\sigma)$ (bisection in $e$)")
ax.plot([B.e], [B.sigma], "*", ms=13, mfc="k", mec="w",
        label=rf"{name} ($e$ = {B.e:g}, $\sigma$ = {B.sigma:g})")
ax.set_xlabel(r"eccentricity $e$ (dimensionless)")
ax.set_ylabel(r"triaxiality $\sigma = (B-A)/C$ (dimensionless)")
ax.ticklabel_format(useOffset=False)
ax.set_title(rf"$\theta(0)$ = {params['theta0']:.4g} rad, $\omega(0)$ = {w0:g} $n$ at aphelion")
ax.legend(loc="upper right", fontsize=8, facecolor="0.4", labelcolor="w", framealpha=0.9)
outputs.savefig(fig, SECTION, "map", mode, body=params)
plt.show()

# %% [markdown]
# ## The transition through the body, and what GALI(2) does on either side
#
# Left and middle: the orbit count along the fine scans through the body, in σ at
# its e and in e at its σ (2006 HY51: 0.9684 and 0.2), with the critical value and where the count falls
# below 20.  Right: GALI(2) histories — HY51 itself, which sits (to within ~10⁻⁴ n)
# on the elliptic centre of the island, where the tangent map is a rotation and
# GALI(2) oscillates without decaying; a start inside the island but off its centre,
# with the k⁻² power law of a regular orbit; and starts just above σ_crit and well
# into chaos, with the exponential fall.

# %%
fig, (a0, a1, a2) = plt.subplots(1, 3, figsize=(14, 3.8))
for ax, pre, crit, low, mark, lab, fixed in (
        (a0, "sigma", sigma_crit, fig_data["sigma_low"], B.sigma, r"\sigma", f"$e$ = {B.e:g}"),
        (a1, "e", e_crit, fig_data["e_low"], B.e, "e", rf"$\sigma$ = {B.sigma:g}")):
    ax.semilogy(stats["scan_" + pre], stats[f"scan_{pre}_count"], "o-", ms=3, color="tab:red",
                label="orbit count (scan)")
    if math.isfinite(crit):
        ax.axvline(crit, color="k", ls="--", lw=0.8, label=rf"${lab}_{{\rm crit}}$ = {crit:.5g}")
    if math.isfinite(low):
        ax.axvline(low, color="0.5", ls=":", lw=0.8,
                   label=f"< {width_level} orbits from {low:.5g}")
    ax.axvline(mark, color="tab:blue", lw=0.8, label=f"{name}, ${lab}$ = {mark:g}")
    ax.set_xlabel(f"${lab}$ (dimensionless)")
    ax.set_ylabel(f"orbits until GALI(2) < {thr} (orbit number)")
    ax.ticklabel_format(axis="x", useOffset=False)
    ax.set_title(fixed)
    ax.legend(fontsize=7)
hist, hsig = fig_data["histories"], fig_data["history_sigma"]
k = np.arange(max_orbits + 1)
for case, lab in (("body", rf"{name} ($\sigma$ = {B.sigma:g}), its start"),
                  ("body_off_centre", rf"{name}, $\theta(0)$ + 0.1 rad"),
                  ("above_crit", rf"$\sigma$ = {hsig['above_crit']:.3f}"),
                  ("chaotic", rf"$\sigma$ = {hsig['chaotic']:.3f}")):
    a2.loglog(k[1:], np.maximum(hist[case][1:], 1e-17), lw=1, label=lab)
off = hist["body_off_centre"]
a2.loglog(k[10:], off[10] * (k[10:] / 10.0) ** -2, "k:", lw=0.8, label=r"$\propto k^{-2}$")
a2.axhline(threshold, color="0.5", lw=0.6, label=f"threshold {thr}")
a2.set_xlabel("orbit number $k$")
a2.set_ylabel("GALI(2) at aphelion (dimensionless)")
a2.set_title(f"$e$ = {B.e:g}")
a2.legend(fontsize=7)
fig.tight_layout()
outputs.savefig(fig, SECTION, "transition", mode, body=params)
plt.show()

# %% [markdown]
# ## Save

# %%
stats["notebook_seconds"] = time.perf_counter() - t_start
print(paths.relative(outputs.save_results(SECTION, mode, stats, res["parameters"])))
print(f"σ_crit at e = {B.e:g}: {sigma_crit:.4f} (checks {stats['sigma_crit_at_check_rtol']:.4f} "
      f"at rtol {check_rtol:g}, {stats['sigma_crit_at_check_seed']:.4f} with seed "
      f"{check_seed}); {name} stable: {stats['body_stable']}; transition width "
      f"{stats['transition_width_sigma']:.4f}")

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
#   (`body_stable`); the margins to the boundary are σ_crit − 0.2 in σ
#   (`body_margin_sigma`) and e_crit − 0.9684 in e (`body_margin_e`), the latter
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
#   does not decay (`body_loglog_slope` ≈ 0); the k⁻² decay of a regular orbit shows
#   0.1 rad off the centre (`body_off_centre_loglog_slope`).  Either way the threshold
#   is not reached within 100 orbits, so the yellow area is the same.

# %%
print(f"σ_crit(e = {B.e:g}) = {stats['sigma_crit_at_body_e']:.4f} "
      f"(spread {stats['sigma_crit_spread']:.4f}); e_crit(σ = {B.sigma:g}) = "
      f"{stats['e_crit_at_body_sigma']:.5f}")
print(f"margins of {name}: Δσ = {stats['body_margin_sigma']:+.4f}, "
      f"Δe = {stats['body_margin_e']:+.5f}; transition widths: "
      f"{stats['transition_width_sigma']:.4f} in σ, {stats['transition_width_e']:.5f} in e")
inside_e = np.asarray(stats["boundary_e_crit"])[inside]
if inside_e.size:
    print(f"e_crit(σ) over σ = {sig[0]:.2f} … {sig[-1]:.2f}: {inside_e.min():.4f} … "
          f"{inside_e.max():.4f}")
print(f"GALI(2) log-log slope over orbits 10–100: {stats['body_loglog_slope']:+.2f} at {name}'s "
      f"start, {stats['body_off_centre_loglog_slope']:+.2f} 0.1 rad off it")
