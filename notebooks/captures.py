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
# # Long-term simulations of rotation: captures (paper §2, Figs. 1–2)
#
# The paper's §2 follows the planar spin of 2006 HY51 (e = 0.9684, σ = (B−A)/C = 0.2)
# for 512 random trials of 2.5·10⁸ orbits each, longer than a gigayear, with the *fast
# tuple map*: one orbit, aphelion to aphelion, is replaced by two smooth functions of
# the aphelion spin ω and of the free perihelion phase φ = (θ_ap + ω T/2) mod π,
# tabulated once by direct integration,
#
#     dω(ω, φ) = ω(+T/2) − ω(−T/2),   δφ(ω, φ) = θ(+T/2) − θ(−T/2) − T (ω(−T/2) + ω(+T/2))/2,
#
# and iterated as ω' = ω + dω, θ' = θ + (ω + ω')T/2 + δφ.  The paper reports that the
# chaotic aphelion spin wanders between ≈ 12 n and ≈ 1100 n, far below break-up; that
# all 512 trials ended in an equilibrium state — a *resonance*, in which the aphelion
# spin stays in a narrow range despite the perihelion impulses — with 25 % captured
# within 2.5·10⁶ orbits and 50 % within 6.5·10⁶; that the end states are quantized, the
# lowest high-spin one ≈ 963.5 n (1927:2), apart from a few trials stuck at the low end
# of ω; and (§3–4) that about two thirds are *regular* resonances, 90 % of those
# captured within 1.1·10⁷ orbits, median 3.4·10⁶.  Fig. 1 is a segment of one walk,
# chaotic then captured; Fig. 2 the histogram of the regular end states.
#
# **Computed here** (nothing is typed in from the paper):
#
# 1. the table (`hy51lib.maps.bspline`): dω and δφ by direct integration (`planar.one_orbit`)
#    on a banded (ω, φ) grid, interpolated by C² cubic B-splines periodic in φ; its
#    fidelity against fresh direct integrations at random off-grid points, and a
#    convergence study (error and capture statistics against grid size);
# 2. the ensemble (`hy51lib.fastmap`): N trials from θ0 uniform in [0, π), ω0 uniform
#    in [0, 970] n, seeded per trial from one master seed, walked until captured, or
#    until `max_orbits`, or until the walk leaves the table (it never extrapolates).
#    The detector is the published one (`model_orbit` in the authors' Julia notebook,
#    github.com/agoldin/2006HY51): a ±2 n band around a centre that, while the spin is
#    outside the band, steps toward it by 1e-4 rad/d per orbit; captured after
#    200 000 consecutive orbits inside; capture time = start of that quiet run;
# 3. the census of end states: the classifier (`hy51lib.classify`) names each captured
#    state from its last K map states — regular (aligned/sidewise, κ:1 or κ:2),
#    switching, jumping — and low-spin stalls are counted apart; each end state is
#    then *confirmed* by a direct integration of 200 orbits from it, and the map is
#    continued from it for `continue_orbits` more orbits to see whether it escapes;
# 4. Figs. 1 and 2, the impulse surface and the survival curve;
# 5. the same protocol on three more maps (the area-preserving map with its seam, the
#    authors' own, the half-orbit map that preserves area at every spin), the equation
#    of motion as arbiter of their captures with the entry test, the stickiness of the
#    area-preserving map, and a refinement sequence of grids for the B-spline and the
#    area-preserving maps (§6–8);
# 6. the equation of motion walked with no map at all, from the same starts, beside
#    every map's walks (§9).
#
# A caveat the numbers below bear on: the exact aphelion map of this Hamiltonian
# problem preserves area in (θ, ω), so a chaotic orbit can stick to an island for a
# long time but cannot enter it; an *interpolated* map preserves area only to the
# accuracy of its derivatives.  We therefore report the area-preservation error
# (det J − 1 of the tabulated map) beside the capture statistics of each grid.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
n_trials = 512                  # random-walk trials
max_orbits = 250_000_000        # orbits per trial at most
master_seed = 2006              # per-trial seeds: ensemble.trial_rng(master_seed, i)
omega0_range = [0.0, 970.0]     # initial aphelion spin, uniform (units of n)
band_n = 2.0                    # capture detector: half-width of the band (n)
rate_rad_per_day = 1e-4         # ... largest move of its centre per orbit (rad/d)
quiet_orbits = 200_000          # ... orbits inside the band that make a capture
keep = 2000                     # last map states kept per trial for the classifier
group_size = 32                 # trials per task (checkpointed as they finish)
lanes = 8                       # walks interleaved per core
confirm_orbits = 200            # direct-integration orbits confirming each end state
confirm_margin_n = 0.05         # ... allowed beyond the map's ω range (n), or 50 % of it
continue_orbits = 10_000_000    # map orbits after capture: does the state escape its band?
low_end_max_n = 100.0           # a captured state below this spin is a low-end stall (n)
low_end_runs = 4                # direct integrations of the slow end (§3b) ...
low_end_orbits = 20_000         # ... of this many orbits each
classify_theta_concentration = 0.5  # classifier: least R of θ_ap mod π (0.5: libration <~ 0.6 rad)
fidelity_points = 500           # random off-grid points (and as many again at high spin)
fidelity_range = [15.0, 1090.0] # the walked range of the fidelity test (n)
convergence_trials = 128        # trials per coarser grid of the convergence study
convergence_max_orbits = 50_000_000  # orbits per trial there (the main ensemble, cut here, is the reference)
# coarser grids: (k_omega per band, k_phi per band), subsampled from the table
convergence_levels = [[[2, 2, 2, 2], [1, 1, 1, 1]],
                      [[1, 1, 1, 1], [2, 2, 2, 2]],
                      [[2, 2, 2, 2], [2, 2, 2, 2]],
                      [[2, 4, 4, 4], [2, 2, 2, 2]]]
bootstrap = 2000                # resamples for the 95 % intervals
map_kinds = ["symplectic", "published", "halforbit"]  # other fast maps walked by the same protocol
symplectic_trials = 512         # ... trials on the area-preserving map (hy51lib.symplectic)
symplectic_max_orbits = 250_000_000  # ... orbits per trial there
published_trials = 512          # ... trials on the authors' own map (hy51lib.published)
published_max_orbits = 250_000_000   # ... orbits per trial there
halforbit_trials = 512          # ... trials on the half-orbit map (area-preserving at every spin)
halforbit_max_orbits = 250_000_000   # ... orbits per trial there
arbiter_captures = 48           # ODE arbiter: captures examined per map, half of them ...
arbiter_split_n = 200.0         # ... above this spin (n), half below (the first in trial order)
arbiter_ode_orbits = 10_000     # ... orbits of direct integration forward and backward
arbiter_gali_orbits = 10_000    # ... orbits of GALI(2) (Taylor tangent kernel)
arbiter_map_orbits = 1_000_000  # ... orbits of the map from the state moved by 1e-10 n
entry_gali_orbits = 2000        # entry test: GALI(2) orbits of its bisection (the short indicator)
ode_walks = 32                  # the equation of motion walked with no map from the first starts ...
ode_walks_orbits = 625_000      # ... this many orbits each (and every map alike)
ode_walks_stage = 31_250        # ... checkpointed every this many orbits
stickiness_trials = 128         # stickiness: the area-preserving map's first walks again ...
stickiness_orbits = 50_000_000  # ... this long, the detector never stopping them
stickiness_quiets = [20_000, 200_000, 2_000_000]   # ... detector thresholds compared (orbits)
stickiness_fit_range = [100.0, 10_000_000.0]       # ... run lengths of the power-law fit (orbits)
refinement_grids = ["published", "coarse", "table", "fine"]  # refinement sequence (see §8)
refinement_trials = 128         # ... trials per grid and map
refinement_max_orbits = 50_000_000  # ... orbits at which its statistics are read
n_workers = 0                   # 0: all cores

# %%
from hy51lib.studies import captures as study

# every parameter of the cell above, checked (type and range) before anything runs
params = study.validate({name: globals()[name] for name in study.DEFAULTS})

# %% [markdown]
# ## Running the experiments
# `hy51lib.studies.captures.compute` runs everything below: the table (built once by
# direct integration and cached in `.cache/<mode>/tables/` under a hash of the body,
# grid, tolerance and integrator version; interrupted builds resume), the fidelity test,
# the ensemble (trials in groups through `run.ensemble.run_tasks`, threads — the kernel
# releases the GIL — each finished group checkpointed), the census with its direct
# integrations and continued walks, the statistics and the convergence study.  Every
# heavy intermediate is memoised in `.cache/<mode>/captures/`, so re-running the
# notebook only re-plots.

# %%
import collections
import math

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from hy51lib.publish import report
from hy51lib.publish import verdict as words
from hy51lib.run import outputs, paths

SECTION = "captures"
res = study.compute(params)
R = res["results"]

def show(keys):
    print(report.text_table({"": R}, keys, width=24))


def save(fig, name):
    fig.tight_layout()
    outputs.savefig(fig, SECTION, name, mode, body=params)
    plt.show()


print(res["table"], f"\ndetector centre rate = {res['detector_rate_n']:.6f} n per orbit")

# %% [markdown]
# ## The answer, first
# The verdict is data (`R["verdict"]`: per map its counts, intervals and a label by the
# rule `R["verdict_rule"]`); `hy51lib.publish.verdict` writes the words from it, the
# quotable summary first (at most three sentences), then the whole verdict:

# %%
print(words.summary(R) or "(no summary: this run has no walks of the equation of motion)", "\n\n" + words.render(R))

# %% [markdown]
# ## 1. The table
#
# The grid is banded in ω because dω changes character along it: retrograde and slow
# spins (|ω| ≲ 20 n, where rotation no longer averages the weak torque near aphelion and
# dω has structure on 0.1 n scales), the chaotic bulk (dω up to ≈ 96 n, many harmonics
# of 2φ), and high spin (nearly sin 2φ with a ≈ 1 n ripple in ω).
#
# ### The impulse surface dω(φ, ω)
# (symmetric-log colour scale: the impulse spans four orders of magnitude.)

# %%
imp = res["impulse"]
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.4, 1]})
norm = matplotlib.colors.SymLogNorm(linthresh=1e-2, vmin=-100, vmax=100)
im = axes[0].pcolormesh(imp["phi"], imp["omega"], imp["dw"], shading="auto", cmap="RdBu_r", norm=norm)
fig.colorbar(im, ax=axes[0], label=r"$d\omega$ (n)")
axes[0].set(xlabel=r"$\varphi$ (rad)", ylabel=r"$\omega_{\rm ap}$ (n)")
for w0, d in imp["profiles"].items():
    m = np.nanmax(np.abs(d)) if np.isfinite(d).any() else np.nan
    axes[1].plot(imp["phi"], d / max(m, 1e-12), label=rf"$\omega_{{\rm ap}}$ = {w0:g} n (max $|d\omega|$ = {m:.3g} n)")
axes[1].set(xlabel=r"$\varphi$ (rad)", ylabel=r"$d\omega$ / max $|d\omega|$ (dimensionless)")
axes[1].legend(fontsize=7)
save(fig, "impulse")

# %% [markdown]
# ### Fidelity: the interpolated dω against fresh direct integrations
# `fidelity_points` random points uniform over the walked range and as many at high spin
# (above 800 n for 2006 HY51; for another body above its area-preserving map's seam,
# `studies.captures.table.ranges`); requirements: RMS ≤ 1e-4 n there, and RMS ≤ 1e-3 ×
# RMS(dω) overall.

# %%
fid, fs, RG = res["fidelity"], res["fidelity_stats"], res["ranges"]
print(", ".join(f"{k} {v:.3g}" for k, v in fs.items()))
fig, ax = plt.subplots(figsize=(7, 3.4))
ax.semilogy(fid["omega"], np.abs(fid["dw_table"] - fid["dw_direct"]) + 1e-16, ".", ms=3, label="random off-grid point")
ax.hlines(1e-4, RG.high_n, fid["omega"].max(), color="0.5", ls="--", lw=0.8, label=f"requirement above {RG.high_n:g} n (1e-4 n)")
ax.set(xlabel=r"$\omega_{\rm ap}$ (n)", ylabel=r"|table − direct| of $d\omega$ (n)",
       title=f"RMS {fs['rms_n']:.2g} n overall ({fs['relative_rms']:.1e} of RMS dω), "
             f"{fs['rms_high_n']:.2g} n above {RG.high_n:g} n")
ax.legend(fontsize=7)
save(fig, "fidelity")

# %% [markdown]
# ## 2. The ensemble

# %%
print(collections.Counter(str(r) for r in res["walks"]["reason"]))
print(f"{R['orbits_simulated']:.3e} orbits in {R['ensemble_seconds']:.1f} s: {R['ns_per_orbit_core']:.1f} ns per orbit per core "
      f"(CPU time), {R['ns_per_orbit_core_wall']:.1f} (wall × workers)")

# %% [markdown]
# ## 3. Census of the end states
# Each captured state is named from its last K = `keep` map states (unwrapped θ_ap,
# ω_ap) by `classify.classify`; a state below `low_end_max_n` is a *low-end stall*
# (the slow region near ω ≈ 0, where the impulses are tiny), whatever the classifier
# says; a captured state the classifier cannot name (its mean spin is no p/q with
# q ≤ 8, or θ_ap does not cluster) is *unclassified*.
#
# Confirmation: a direct integration of `confirm_orbits` orbits from the map's final
# state (`planar.aphelion_section`).  A named state is *confirmed* when the aphelion
# spin stays within the map's last-K range widened by max(`confirm_margin_n`, 50 % of
# the range) **and** the classifier names the direct integration the same (kind and
# commensurability; low-end stalls: the band only).  Unclassified states are not
# counted as confirmed.  Escape: the map continued for `continue_orbits` orbits from
# the final state; *escaped* when ω leaves ±`band_n` of the end state's mean.

# %%
print(collections.Counter(str(k) for k in res["kinds"]))
print("confirmed by direct integration:", int(np.sum(res["confirm"]["confirmed"])), "of", res["confirm"]["confirmed"].size,
      "| escaped within", continue_orbits, "more map orbits:", int(np.sum(res["escape"]["escaped"])))
labels = collections.Counter((r["label"], r["commensurability"]) for r in res["census"] if r)
for (lab, com), cnt in sorted(labels.items(), key=lambda kv: -kv[1])[:12]:
    print(f"{cnt:4d}  {lab:22s} {com}")

# %% [markdown]
# ### 3b. The slow end by direct integration
# `low_end_runs` direct integrations (`planar.aphelion_section`) of `low_end_orbits`
# orbits from θ uniform, ω uniform in 12–14 n (the paper's lower bound of the chaotic
# range): how low does the aphelion spin go, and how much time is spent below 2 n?

# %%
print("direct integration from 12-14 n: min ω", np.round(res["low_end"]["omega_min"], 3), "| fraction of orbits below 2 n",
      np.round(res["low_end"]["frac_below_2"], 4))

# %% [markdown]
# ## 4. Statistics
# Capture time = the orbit at which the quiet run that ended in capture began.
# Quantiles count uncaptured trials as later than `max_orbits` (a quantile that falls
# among them is undefined); the 95 % intervals are percentile bootstraps over trials
# (`study.statistics`, the same function for any ensemble).

# %%
show(["fraction_captured", "capture_orbits_q25", "capture_orbits_q25_ci", "capture_orbits_q50", "capture_orbits_q90",
      "regular_fraction", "regular_capture_orbits_median", "regular_capture_orbits_median_ci", "regular_capture_orbits_q90",
      "low_end_fraction", "lowest_regular_state_n", "lowest_regular_commensurability", "omega_min_n", "omega_max_n",
      "ode_confirmed_fraction", "escaped_after_capture_fraction"])

# %% [markdown]
# ### Survival: the trials not yet captured
# Both curves are fractions of all trials: not yet captured at all, and not yet
# captured into a regular resonance (trials that end elsewhere never are).

# %%
onset, reg_on, grid = res["onset"], res["regular_onset"], np.logspace(4, math.log10(max_orbits), 300)
fig, ax = plt.subplots(figsize=(6.5, 3.8))
for x, lab in ((onset, "not yet captured"), (reg_on, f"not yet in a regular resonance ({reg_on.size} end in one)")):
    ax.semilogx(grid, [1 - np.sum(x <= g) / onset.size for g in grid], label=lab)
for q, ls in ((25, ":"), (50, "-.")):
    if R[f"capture_orbits_q{q}"]:
        ax.axvline(R[f"capture_orbits_q{q}"], color="0.5", lw=0.8, ls=ls, label=f"{q} % of all trials captured")
ax.set(xlabel="orbit number (capture onset)", ylabel=f"fraction of all {onset.size} trials", ylim=(0, 1.02))
ax.legend(fontsize=8)
save(fig, "survival")

# %% [markdown]
# ## Fig. 1: one walk, chaotic then captured
# The example is the regular capture whose capture time is nearest the median of the
# regular captures (a rule, not a pick).  It is replayed from its initial state with
# `fastmap.iterate` — the same kernel as the walker, so the replay reproduces the
# stored final state bit for bit (`study.example_walk` checks it).

# %%
EX = {"bspline": res["example"], **{k: d["example"] for k, d in res["maps"].items()}}
fig, axes = plt.subplots(2, len(EX), figsize=(5 * len(EX), 6.5), squeeze=False)
for (kind, ex), (a0, a1) in zip(EX.items(), axes.T):
    a0.plot(ex["k"] / 1e6, ex["omega"], ".", ms=0.5, color="tab:blue", alpha=0.6, label=f"aphelion spin (every {max(1, ex['end'] // 60_000)}th orbit)")
    a0.set(xlabel=r"orbit number ($10^6$)", title=f"{words.NAMES[kind]}, trial {ex['trial']}: captured after {ex['onset']:.3g} orbits\n({ex['label']})"
           if ex["captured"] else f"{words.NAMES[kind]}, trial {ex['trial']}: not captured")
    a1.plot(ex["k_zoom"] - ex["onset"], ex["omega_zoom"], ".", ms=1.5, color="tab:blue", label="aphelion spin (every orbit)")
    a1.set(xlabel=f"orbits since the capture onset (orbit {ex['onset']:,})", title="around the capture")
    for ax, x0, loc in zip((a0, a1), (ex["onset"] / 1e6, 0), ("lower right", "upper right")):
        ax.axvline(x0, color="tab:red", lw=0.8, ls="--", label="capture onset")
        ax.set_ylabel(r"$\omega_{\rm ap}$ (n)")
        ax.ticklabel_format(useOffset=False)
        ax.legend(fontsize=7, loc=loc, markerscale=6)
save(fig, "fig1")

# %% [markdown]
# ## Fig. 2: end spin states of the regular resonances
# Mean aphelion spin of each regular end state, in bins of n/2 centred on the
# commensurabilities; κ:1 (whole) and κ:2 (half-integer) stacked.

# %%
RS = {"bspline": res, **res["maps"]}
fig, axes = plt.subplots(1, len(RS), figsize=(5 * len(RS), 3.8), squeeze=False)
for ax, (kind, d) in zip(axes[0], RS.items()):
    reg_states, order = d["regular_states"], d["regular_order"]
    if reg_states.size:
        bins = np.arange(math.floor(reg_states.min()) - 1.25, math.ceil(reg_states.max()) + 1.5, 0.5)
        ax.hist([reg_states[order == 1], reg_states[order != 1]], bins=bins, stacked=True, color=["tab:blue", "tab:orange"],
                label=[r"$\kappa$:1 (whole multiple of n)", r"$\kappa$:2 (half-integer)"])
        ax.legend(fontsize=8)
    ax.set(xlabel=r"end state $\langle\omega_{\rm ap}\rangle$ (n)", ylabel="trials",
           title=f"{words.NAMES[kind]}: {reg_states.size} regular resonances of {R[kind]['n_trials']} trials")
    ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.ticklabel_format(useOffset=False)
save(fig, "fig2")

# %% [markdown]
# ## 5. Coarser grids: grid size against error and capture statistics
# Coarser tables are made by subsampling the nodes of this one (no new integration):
# `(k_omega, k_phi)` per band.  Each is checked against the same direct integrations as
# the fidelity test, for its area-preservation error at high spin (RMS of det J − 1 of
# the one-orbit map at random points near the top of the sea, 950–1090 n for 2006 HY51;
# the exact map has det J = 1), and
# walked with the first `convergence_trials` trials (the same seeds, hence the same
# initial states) for `convergence_max_orbits` orbits.  The reference row is the main
# ensemble cut at `convergence_max_orbits` (a capture completed by then is exactly what
# a shorter run would have found: the trajectories are the same).  §8 plots the grids
# that matter, with a finer one and both maps.

# %%
rows = res["convergence"]
cols = ("n_points", "rms_n", "rms_high_n", "area_error_rms_high", "fraction_captured", "named_fraction", "regular_fraction",
        "low_end_fraction")
print(report.text_table(dict(zip(["table"] + [f"L{q}" for q in range(1, len(rows))], rows)), cols))

# %% [markdown]
# ## 6. Three maps, and the equation of motion as the arbiter
# The same protocol (seeds, detector, census) on two more maps: the area-preserving map
# of `hy51lib.symplectic` (a generating function fitted to this table's samples; det J
# = 1 to round-off above its seam, 800 n for 2006 HY51, the plain table below) and the authors' own map
# (`hy51lib.published`: their 10001 × 151 grid and FITPACK bicubic, not periodic in φ).
# Then the decisive test, reachability: in the exact dynamics the chaotic sea and the
# island interiors are disjoint invariant sets, so a genuine capture is a sticky
# episode, chaotic under the ODE and leaving its band forward and (by time reversal,
# (t, θ, ω) → (−t, −θ, ω)) backward.  For the first `arbiter_captures` captures of
# each map, from the map's state at the capture declaration: GALI(2) under the ODE
# for `arbiter_gali_orbits` orbits (regular if it stays above 1e-10), the ODE forward
# and backward for `arbiter_ode_orbits` orbits, and on the forward run a second
# indicator, the drift of its rotation number and main frequency between its halves
# (`regular_both`: both say regular; where they disagree is counted apart); controls: the ODE from the state at
# the capture onset, and the map from the declared state moved by 1e-10 n
# (`hy51lib.studies.captures.arbiter`).  Fractions carry Clopper–Pearson 95 % intervals.
# Every capture of every map is also continued on its own map for `continue_orbits`
# more orbits (`escaped_after_capture_fraction`: the share that leaves its band; a
# sticky episode ends, an attractor of the map does not).

# %%
K = list(R["ode_arbiter"])
print(report.text_table({k: R[k] for k in K}, ("n_trials", "max_orbits", "fraction_captured", "fraction_captured_by_5e7",
      "capture_orbits_q25", "capture_orbits_q50", "regular_fraction", "low_end_fraction", "escaped_after_capture_fraction",
      "area_error_rms", "area_error_rms_bulk", "ns_per_orbit_core")))
print(report.text_table(R["ode_arbiter"], ("n", "n_high", "n_low", "regular", "regular_both", "regular_gali_only", "regular_frequency_only",
      "leaves_forward", "leaves_backward", "ode_stays", "control_stays", "map_control_stays", "orbits", "gali_orbits")))
print(report.text_table({k: a["entry"] for k, a in R["ode_arbiter"].items()}, ("n", "before_onset", "entries", "map_error", "boundary",
      "map_error_long", "map_error_fraction", "map_error_fraction_long", "dw_median_n", "dw_over_width_median", "onset_dw_median_n")))
print(report.text_table(R["verdict"], ("n", "regular", "regular_ci", "entry_map_error_fraction", "left_again", "low_end", "label")))

# %%
fig, axes = plt.subplots(1, len(K), figsize=(4 * len(K), 3.6), squeeze=False)
for ax, k in zip(axes[0], K):
    d = res["arbiter"][k]["per_capture"]
    for j, (m, o) in enumerate(zip(d["example_map_omega"], d["example_ode_omega"])):
        c = np.nanmean(m)     # each pair about the map's mean spin, so that two pairs share the axes
        ax.plot(np.arange(m.size) - (m.size - 1), m - c, lw=0.7, label=f"map, trial {d['example_trial'][j]} ({c:.4g} n)")
        ax.plot(np.arange(o.size), o - c, lw=0.7, ls="--", label="ODE from its capture state")
    ax.set(title=words.NAMES[k], xlabel="orbits from the capture declaration",
           ylabel=r"$\omega_{\rm ap} - \langle\omega_{\rm ap}\rangle_{\rm map}$ (n)")
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.22)) if d["example_trial"].size else ax.text(0.5, 0.5, "no captures", transform=ax.transAxes)
save(fig, "arbiter")

# %% [markdown]
# ## 7. Stickiness of the area-preserving map
# The map's first `stickiness_trials` walks again, from the same states for
# `stickiness_orbits` orbits, the detector running along without ever stopping them
# (`hy51lib.studies.captures.stickiness`): the survival P(τ ≥ t) of the quiet runs (the spin
# inside the ±2 n band; Kaplan–Meier over log bins, the runs open at the end censored),
# a power law fitted over `stickiness_fit_range` with a bootstrap interval over walks
# (area-preserving maps: γ ≈ 1.4–2, Chirikov & Shepelyansky 1984, Cristadoro &
# Ketzmerick 2008), and per detector threshold the walks it would declare captured and
# how many of those then leave the band.  The walks are checked against the ensemble's
# (same declarations, same final states: `ensemble_mismatches` must be 0).

# %%
S = res["stickiness"]     # None when map_kinds leaves the area-preserving map out
if S is not None:
    print(report.text_table({f"quiet {q['quiet']:.0e}": q for q in S["per_quiet"]}, ("fraction_declared", "declared_q50",
          "fraction_left_again", "stay_q50")), f"\nchecked against the ensemble: {S['ensemble_checked']} walks, {S['ensemble_mismatches']} differ")
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    ax.loglog(S["survival_t"], np.where(S["survival"] > 0, S["survival"], np.nan), drawstyle="steps-post", label=f"{S['n_walks']} walks, {S['runs']:,} quiet runs")
    ax.loglog(S["fit_span"], 10 ** S["fit_intercept"] * np.array(S["fit_span"]) ** -S["exponent"], "k--", lw=0.8, label=rf"least-squares $t^{{-\gamma}}$: $\gamma$ = "
              f"{S['exponent']:.2f} (95 % interval {S['exponent_ci'][0]:.2f}–{S['exponent_ci'][1]:.2f})")
    ax.set(xlabel="length t of a quiet run (orbits)", ylabel=r"P($\tau \geq t$) (fraction of runs)")
    ax.legend(fontsize=8)
    save(fig, "stickiness")

# %% [markdown]
# ## 8. Convergence to the exact map: the refinement sequence
# If the captures are physics, a better map keeps them; if the map makes them, they
# change as the map approaches the exact one.  The same first `refinement_trials`
# trials, cut at `refinement_max_orbits` orbits, on four grids (`hy51lib.studies.
# captures.grids`): the authors' nodes (0.26 n by π/150, their samples, our periodic
# interpolant), ours with every other ω node, ours, and ours with twice the ω nodes
# (only the new rows integrated); φ is not refined, since halving its nodes barely moves
# the area error (§5).  On each grid both maps: the B-spline table and the
# area-preserving map fitted to that grid's samples (det J = 1 above its seam, the plain
# table below, so its bulk area error is the table's).  Bars: 95 % bootstrap intervals
# over the trials.

# %%
RF = res["refinement"]
print(report.text_table({f"{r['kind']}: {r['label']}": r for r in RF}, ("n_points", "rms_high_n", "area_error_rms_high",
      "area_error_rms_bulk", "fraction_captured", "fraction_captured_by_2p5e8", "capture_orbits_q50", "regular_fraction",
      "low_end_fraction")))
print(report.text_table(R["refinement_converged"], ("table", "fine", "change", "change_ci", "converged")))
MK, COL = {"published": "s", "coarse": "v", "table": "o", "fine": "^"}, {"bspline": "tab:blue", "symplectic": "tab:red"}
fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
for ax, (x, y) in zip(axes, (("rms_high_n", "fraction_captured"), ("area_error_rms_high", "fraction_captured"),
                             ("area_error_rms_high", "regular_fraction"))):
    for r in RF:
        lo, hi = r[y + "_ci"]
        ax.errorbar(r[x], r[y], yerr=[[r[y] - lo], [hi - r[y]]], fmt=MK[r["grid"]], color=COL[r["kind"]], capsize=2)
    ax.set_xscale("log")
    ax.set(ylabel=f"{y.replace('_', ' ')} of {RF[0]['n_trials']} trials\nby {RF[0]['cut_orbits']:.0e} orbits")
axes[0].set_xlabel(rf"RMS error of $d\omega$ above {RG.high_n:g} n (n)")
for ax in axes[1:]:
    ax.set_xlabel(rf"area error at {RG.area[0]:g}–{RG.area[1]:g} n, RMS of det $J$ − 1 (dimensionless)")
handles = [matplotlib.lines.Line2D([], [], marker=m, ls="", color="0.3", label=study.LABELS[g]) for g, m in MK.items()]
handles += [matplotlib.lines.Line2D([], [], color=c, label=f"{k} map") for k, c in (("B-spline", "tab:blue"), ("area-preserving", "tab:red"))]
axes[0].legend(handles=handles, fontsize=7)
save(fig, "refinement")

# %% [markdown]
# ## 9. The equation of motion with no map
# The first `ode_walks` trials' starts, walked `ode_walks_orbits` orbits each by the
# equation of motion itself (one direct integration per orbit, the Taylor kernel;
# checkpointed every `ode_walks_stage` orbits, memoised with the ground-truth section's
# walks) and by every map alike, the detector running along without stopping them.
# The survival P(τ ≥ t) of the quiet runs of each (Kaplan–Meier over log bins), each
# map against the ODE by the log-rank test, and the share of walks the paper's
# detector declares captured by that horizon.

# %%
OW = R["ode_walks"]
if OW:
    print(report.text_table(OW["survival"], ("runs", "censored", "declared_fraction", "declared_left_fraction", "omega_min_n", "omega_max_n")))
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for k, sv in OW["survival"].items():
        ax.loglog(sv["t"], sv["s"], drawstyle="steps-post", label=("equation of motion" if k == "ode" else
                  f"{words.NAMES[k]} (log-rank p = {OW['p_value'][k]:.2g})") + f": {sv['runs']:,} runs")
    ax.set(xlabel="length t of a quiet run (orbits)", ylabel=r"P($\tau \geq t$) (fraction of runs)",
           title=f"{OW['n_walks']} walks of {OW['orbits_per_walk']:.3g} orbits from the same starts")
    ax.legend(fontsize=7)
    save(fig, "ode_walks")

# %% [markdown]
# ## Reading the results
#
# * **Captures and the detector.**  The published detector keeps its centre fixed while
#   the spin is inside the ±2 n band, so a walk is "captured" only if it stays within a
#   fixed 4 n window for 200 000 orbits.  At the slow top of the chaotic range
#   (≈ 1000–1100 n, impulses ≈ 0.01–0.2 n) a detector whose centre also followed the
#   spin *inside* the band would declare slowly diffusing walks captured (seen in
#   development runs: such "captures" were mostly not resonances); the published one
#   does not.
# * **Capture is not a property of the exact dynamics.**  The aphelion map of the
#   planar problem preserves area, so a chaotic orbit cannot enter a stability island;
#   it can stick near one for a long time.  The tabulated map preserves area only to
#   the accuracy of the table's derivatives (the det J − 1 column of §5).  A captured end
#   state the ODE calls regular lies on an island no exact trajectory from the chaotic
#   sea can reach: the map made that capture (the entry test of §6 finds the step in
#   and measures it against the ODE's own step); one the ODE calls chaotic is a sticky
#   episode, which leaves again.  The islands are real; reaching them from the sea
#   takes a dissipative torque (tides, YORP) that the conservative model leaves out.
# * **Which grid makes the captures.**  §8 walks the same trials on the published nodes
#   and on ours, coarser, as is and finer, with two interpolants each.  A statistic
#   that moves beyond its paired interval when the grid is refined has not converged;
#   the verdict at the top says, in numbers, which ones have, and what the published
#   nodes do under interpolants other than FITPACK's.
# * **The chaotic range.**  `omega_min_n` / `omega_max_n` are the extremes over all
#   walks; the slow end is checked by direct integration in §3b (`direct_low_end_*`),
#   independently of the table.

# %% [markdown]
# ## Results

# %%
print("wrote", paths.relative(outputs.save_results(SECTION, mode, R, res["parameters"])))
show(["fraction_captured", "regular_fraction", "stickiness_exponent", "wall_seconds", "compute_seconds_total"])
