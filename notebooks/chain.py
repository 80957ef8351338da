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
# # A chain of sidewise half-integer resonances (paper §3, Fig. 4)
#
# The paper shows three adjacent regular resonances near 964 n, oriented *sidewise*
# at aphelion (θ_ap ≈ π/2 mod π) with half-integer commensurabilities κ:2, "beads on a
# string" in the aphelion section.
#
# **Computed here** by direct integration (`hy51lib.islands`):
#
# 1. a scan of ω at θ_ap = π/2: each start is followed while its aphelion spin stays
#    within 0.5 n and some p/q (q ≤ 8) keeps its resonant angle within ±π/4 of the
#    start (early exit), and survivors are classified; adjacent stable starts with the
#    same verdict form an island;
# 2. the centre of each sidewise κ:2 island found, as the symmetric periodic point at
#    θ_ap = π/2, with the trace of its one-orbit Jacobian (|trace| < 2: elliptic; below
#    963.5 n the centres have period-doubled, trace < −2, and host the jumping
#    resonances); the three adjacent islands (consecutive odd κ) with elliptic centres
#    nearest to 964 n; their half-widths on both sides of both axes by bisection of
#    the boundary of *stays in the island for 200 orbits* (as for 964:1:
#    |ψ| < π/2 about the κ:2 rotation, |ω − ω_c| ≤ 0.5 n, classified
#    "regular sidewise κ:2");
# 3. Fig. 4: one aphelion section of seeded random starts in and around the three.
#
# The experiments live in `hy51lib.studies.chain` (`compute(params)`, memoised under
# `.cache/<mode>/chain/`); this notebook validates the parameters, runs it once, plots
# and saves.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
theta_line = 1.5707963267948966   # the scan line: pi/2 (rad)
scan_lo = 961.0                   # scan range (n)
scan_hi = 967.0
scan_step = 0.05                  # (n)
scan_orbits = 100                 # orbits of a scan start (early exit for escapes)
target = 964.0                    # pick the three adjacent kappa:2 islands nearest this (n)
n_orbits = 200                    # orbits of the stay tests and of Fig. 4
n_per_island = 7                  # random starts per island in Fig. 4
seed = 1929
start_scale = 1.3                 # random starts within +-start_scale half-widths
omega_band = 0.5                  # |omega - omega_c| allowed inside an island (n)
step_theta = 0.05                 # outward step along the rays (rad, n)
step_omega = 0.05
tol_theta = 2e-3                  # bisection tolerances (rad, n)
tol_omega = 2e-3
max_theta = 1.2
max_omega = 0.5
n_workers = 0                     # 0: all cores

# %%
from hy51lib.studies import chain as study

params = study.validate(dict(
    mode=mode, name=name, e=e, period_days=period_days, sigma=sigma, a_au=a_au,
    theta_line=theta_line, scan_lo=scan_lo, scan_hi=scan_hi, scan_step=scan_step,
    scan_orbits=scan_orbits, target=target, n_orbits=n_orbits, n_per_island=n_per_island,
    seed=seed, start_scale=start_scale, omega_band=omega_band, step_theta=step_theta,
    step_omega=step_omega, tol_theta=tol_theta, tol_omega=tol_omega, max_theta=max_theta,
    max_omega=max_omega, n_workers=n_workers))

# %%
import math
import time

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from hy51lib.run import outputs, paths

t_start = time.perf_counter()

# %% [markdown]
# ## The experiments: scan, centres, half-widths, Fig. 4's sections (cached)

# %%
res = study.compute(params)

# %% [markdown]
# ### Islands of the scan at θ_ap = π/2

# %%
for f in res["scan_islands"]:
    print(f"{f['label']:>18s} {f['commensurability']:>8s}  {f['omega_lo']:.3f} .. "
          f"{f['omega_hi']:.3f} n ({f['n_starts']} starts)")
for k, c in res["scan_centres"].items():
    print(f"{k} centre", "not found" if c is None else
          f"{c['omega']:.6f} n, trace {c['trace']:.4f} "
          f"({'elliptic' if abs(c['trace']) < 2 else 'unstable'})")
print("chosen:", ", ".join(res["commensurabilities"]))

# %% [markdown]
# ### The three islands: centres and half-widths (bisection brackets ± tolerance)

# %%
for j, c in enumerate(res["commensurabilities"]):
    print(f"{c}: ω_c = {res['centers_n'][j]:.6f} n, trace {res['center_traces'][j]:.3f}; "
          f"θ +{res['half_widths_theta_plus_rad'][j]:.4f}/-{res['half_widths_theta_minus_rad'][j]:.4f}"
          f" rad, ω +{res['half_widths_omega_plus_n'][j]:.4f}/-{res['half_widths_omega_minus_n'][j]:.4f}"
          f" n; centre orbit: {res['center_labels'][j]}")

# %% [markdown]
# ## Fig. 4: aphelion section of the three islands
# θ_ap mod π about π/2 (sidewise).  Colours: the island a start was drawn about (its
# section stays in the island); grey: starts that leave their island within the run;
# black +: the symmetric periodic points (centres); dashed boxes: the half-widths
# measured by bisection on the four rays from each centre.

# %%
fig, ax = plt.subplots(figsize=(6.4, 5.0))
colors = ["tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown"]
th_line = res["theta_line"]
for i in range(res["theta_ap"].shape[0]):
    x, y = np.mod(res["theta_ap"][i], math.pi), res["omega_ap"][i]
    if res["in_island"][i]:
        ax.plot(x, y, ".", ms=1.8, color=colors[int(res["start_island"][i]) % len(colors)])
    else:
        ax.plot(x, y, ".", ms=1.0, color="0.75", zorder=0)
handles = []
for j, comm in enumerate(res["commensurabilities"]):
    wc = res["centers_n"][j]
    tp, tm = res["half_widths_theta_plus_rad"][j], res["half_widths_theta_minus_rad"][j]
    wp, wm = res["half_widths_omega_plus_n"][j], res["half_widths_omega_minus_n"][j]
    ax.plot([th_line], [wc], "+", color="k", ms=9)
    ax.add_patch(matplotlib.patches.Rectangle((th_line - tm, wc - wm), tp + tm, wp + wm,
                                              fill=False, ls="--", lw=0.7, ec="tab:red"))
    ax.annotate(comm, (th_line + tp + 0.05, wc), fontsize=8, va="center")
    handles.append(matplotlib.lines.Line2D([], [], ls="", marker="o", ms=4,
                                           color=colors[j % len(colors)],
                                           label=f"starts about {comm}, stay in it"))
handles += [
    matplotlib.lines.Line2D([], [], ls="", marker="o", ms=4, color="0.75",
                            label="starts that leave their island"),
    matplotlib.lines.Line2D([], [], ls="", marker="+", ms=9, color="k",
                            label="centre (symmetric periodic point)"),
    matplotlib.patches.Patch(fill=False, ls="--", lw=0.7, ec="tab:red",
                             label="half-widths (bisection)")]
ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
ax.set_xlim(math.pi / 4, 3 * math.pi / 4)
ax.set_ylim(min(res["centers_n"]) - 0.5, max(res["centers_n"]) + 0.5)
ax.set_xticks([math.pi / 4, 3 * math.pi / 8, math.pi / 2, 5 * math.pi / 8, 3 * math.pi / 4])
ax.set_xticklabels([r"$\pi/4$", r"$3\pi/8$", r"$\pi/2$", r"$5\pi/8$", r"$3\pi/4$"])
ax.ticklabel_format(axis="y", useOffset=False)
ax.set_xlabel(r"$\theta_{\rm ap}$ mod $\pi$ (rad)")
ax.set_ylabel(r"$\omega_{\rm ap}$ ($n$)")
ax.set_title(f"three adjacent sidewise half-integer resonances ({res['n_orbits']} orbits each)",
             fontsize=10)
outputs.savefig(fig, study.SECTION, "fig4", mode, body=params)
plt.show()

# %% [markdown]
# ## Statistics

# %%
stats = {k: res[k] for k in study.RESULT_KEYS}
stats["wall_seconds"] = time.perf_counter() - t_start
out = outputs.save_results(study.SECTION, mode, stats,
                           parameters={k: v for k, v in params.items()
                                       if k not in ("mode", "n_workers")})
print(f"{stats['n_resonances']} resonances {stats['commensurabilities']}, all sidewise: "
      f"{stats['all_sidewise']}; {stats['starts_in_island']}/{stats['n_starts']} starts stay; "
      f"{stats['orbits_integrated']} orbits -> {paths.relative(out)}")
