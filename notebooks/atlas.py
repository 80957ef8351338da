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
# # An atlas of high-spin resonances (beyond the paper)
#
# The paper maps a few islands (Figs. 3, 4, 6, 7).  Here every island crossed by four
# lines of the aphelion section, θ_ap ∈ {0, π/4, π/2, 3π/4}, between 950 n and 1100 n
# is found by direct integration and catalogued.
#
# **Method** (`hy51lib.islands.scan_start`): each start (θ_ap, ω_ap) on a grid of step
# 0.05 n (two starts at least in any island 0.1 n wide; the grid holds every
# quarter-integer, where the κ:1, κ:2 and κ:4 resonances sit) is integrated orbit by
# orbit and dropped as soon as
#
# * its aphelion spin leaves ±0.5 n of the start, or
# * no p/q with q ≤ 8 within that band keeps the resonant angle
#   ψ_k = θ_k − θ_0 − 2π (p/q) k within ±π/4 (the body slips against every nearby
#   commensurate rotation),
#
# which ends escaping starts within a few orbits.  A start that lasts `n_orbits` orbits
# is classified (`hy51lib.classify`: regular aligned/sidewise, switching, jumping, or
# chaotic); stable = not chaotic.  Adjacent stable starts of one line with the same
# commensurability form an island, named by its members' most frequent verdict.
# Islands on their own symmetry line (aligned on θ = 0, sidewise on θ = π/2) get their
# centre refined to the symmetric periodic point, with the trace of its one-orbit
# Jacobian (|trace| < 2: elliptic).  Where that point has period-doubled (trace < −2)
# and the island holds jumping starts, the island is the **jumping** resonance born
# there (its period-2 orbit alternates between two aphelion levels; the other members
# circulate around the pair), as the paper's 958.58 ↔ 958.42 n one (Fig. 7).
#
# Half-widths in the catalogue: in ω, half the extent of the island's stable starts plus
# half a step (resolution ±step/2); in θ, the largest |θ_ap − cycle| of any member's
# section (the outermost invariant curve found; a lower bound).  The 964:1 and chain
# notebooks measure half-widths precisely by bisection; this catalogue is the survey.
#
# The experiments live in `hy51lib.studies.atlas` (`compute(params)`, memoised and
# checkpointed under `.cache/<mode>/atlas/`); this notebook validates the parameters,
# runs it once, writes the catalogue and the figure, and saves the statistics.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
omega_min = 950.0            # scan range (n)
omega_max = 1100.0
scan_step = 0.05             # (n)
thetas = [0.0, 0.7853981633974483, 1.5707963267948966, 2.356194490192345]  # scan lines (rad)
n_orbits = 64                # orbits a stable start must last
half_range = 0.5             # aphelion-spin band about the start (n)
psi_max = 0.7853981633974483 # largest resonant-angle excursion (rad)
max_order = 8                # largest q of the candidate p/q
refine_centres = True        # symmetric periodic points for regular islands
zooms = [[962.0, 968.0], [1040.0, 1044.0]]  # omega windows of the detail panels (n)
n_workers = 0                # 0: all cores

# %%
from hy51lib.studies import atlas as study

params = study.validate(dict(
    mode=mode, name=name, e=e, period_days=period_days, sigma=sigma, a_au=a_au,
    omega_min=omega_min, omega_max=omega_max, scan_step=scan_step, thetas=thetas,
    n_orbits=n_orbits, half_range=half_range, psi_max=psi_max, max_order=max_order,
    refine_centres=refine_centres, zooms=zooms, n_workers=n_workers))

# %%
import math
import time

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from hy51lib.run import outputs, paths, store

t_start = time.perf_counter()

# %% [markdown]
# ## The experiments: scan, catalogue, symmetric centres, captures cross-check (cached)
# The cross-check: the fraction of the fast-map walks' end states (aphelion θ, ω, from
# `results/paper/captures.json`, if it exists) that lie on a catalogued island: inside
# the ellipse of its half-widths about its centre (of all end states, and of those in
# the scanned spin range).

# %%
res = study.compute(params)
rows = res["rows"]
(w_lo, w_hi), windows = res["scan_range_n"], res["zooms"]   # "auto" resolved for the body
csv_path = paths.project_root() / res["catalogue_csv"]
store.atomic_write_text(csv_path, res["catalogue_csv_text"])
print(f"{res['n_stable_starts']} stable starts of {res['n_starts']}; {len(rows)} islands "
      f"({res['n_centres_refined']} centres refined) -> {paths.relative(csv_path)}")
for r in rows[:12]:
    print(f"{r['line_theta_rad']:.3f} {r['label']:>18s} {r['commensurability']:>8s} "
          f"{r['center_omega_n']:.4f} ±{r['half_width_omega_n']:.3f} n, "
          f"θ ±{r['half_width_theta_rad'] or math.nan:.3f} rad")
print("captures:", res["captures_on_catalogue_fraction"], "-", res["captures_note"])

# %% [markdown]
# ## Figure: all islands in the (θ mod π, ω) plane
# θ mod π is drawn in [−3π/16, 13π/16) so that the four scan lines 0, π/4, π/2, 3π/4
# are interior and in increasing order, with the widest margin about the broad aligned
# islands of θ = 0 (θ is π-periodic: a section reaching past one end of the window
# reappears at the other).
# Top left: every island as a bar of its θ half-width (a lower bound: the outermost
# member's section) about its centre; top right: the stability of the symmetric centres
# (the trace crosses −2 near 963.5 n: below it the κ:1 and κ:2 centres have
# period-doubled into jumping resonances); bottom: the members' aphelion sections in
# two spin windows, coloured by the member's verdict.

# %%
COL = {"regular": "tab:blue", "switching": "tab:orange", "jumping": "tab:red"}
X0 = -3 * math.pi / 16                 # left end of the drawn θ mod π range (rad)


def xmap(t):
    return (np.asarray(t) - X0) % math.pi + X0


def theta_omega_axes(ax, lo, hi):
    """θ_ap mod π (as ``xmap`` puts it) against ω_ap from lo to hi (n), padded."""
    pad = 0.03 * (hi - lo)             # so islands at the ends of the range are not cut
    ax.set_xlim(X0, X0 + math.pi)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_xticks([0, math.pi / 4, math.pi / 2, 3 * math.pi / 4])
    ax.set_xticklabels(["0", r"$\pi/4$", r"$\pi/2$", r"$3\pi/4$"])
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_xlabel(r"$\theta_{\rm ap}$ mod $\pi$ (rad)")
    ax.set_ylabel(r"$\omega_{\rm ap}$ ($n$)")


kinds = [r["kind"] for r in rows]
fig, axs = plt.subplots(2, 2, figsize=(11, 9))
ax = axs[0, 0]
for k, lw, alpha in (("switching", 0.5, 0.6), ("regular", 0.7, 1.0), ("jumping", 0.8, 1.0)):
    for r in rows:
        if r["kind"] == k:
            x = float(xmap(r["center_theta_rad"]))
            h = r["half_width_theta_rad"] or 0.01
            ax.hlines(r["center_omega_n"], x - h, x + h, color=COL[k], lw=lw, alpha=alpha)
theta_omega_axes(ax, w_lo, w_hi)
ax.set_title(f"{len(rows)} islands on {len(thetas)} lines, step {scan_step} n\n"
             r"(bar: $\theta$ half-width about the centre)", fontsize=10)

ax = axs[0, 1]
for orient, mk in (("aligned", "o"), ("sidewise", "s")):
    for k, c in COL.items():
        sel = [r for r in rows if r["kind"] == k and r["orientation"] == orient
               and r["trace"] is not None]
        if sel:
            ax.plot([r["center_omega_n"] for r in sel], [r["trace"] for r in sel], mk,
                    mfc="none", color=c, ms=3, label=f"{k} {orient}")
ax.axhline(-2, color="0.5", lw=0.7, ls="--", label=r"$|{\rm trace}| = 2$ (stability limit)")
ax.axhline(2, color="0.5", lw=0.7, ls="--")
ax.set_xlabel(r"centre $\omega_{\rm ap}$ ($n$)")
ax.set_ylabel("trace of the one-orbit Jacobian at the centre")
pad = 0.03 * (w_hi - w_lo)
ax.set_xlim(w_lo - pad, w_hi + pad)
ax.ticklabel_format(axis="x", useOffset=False)
ax.legend(fontsize=7)
med = {k: np.median([r["half_width_omega_n"] for r in rows if r["kind"] == k])
       for k in COL if k in kinds}
ax.set_title("stability of the symmetric centres (elliptic: |trace| < 2)\n"
             r"median $\omega$ half-width: "
             + ", ".join(f"{k} {v:.3f}" for k, v in med.items()) + " n", fontsize=9)

sec_i = res["sec_index"]
for ax, (lo, hi) in zip(axs[1], windows):
    lo, hi = max(lo, w_lo - 0.5), min(hi, w_hi + 0.5)
    if lo >= hi:
        ax.set_title("window outside the scan range", fontsize=10)
        continue
    for m, i in enumerate(sec_i):
        if lo <= res["omega0"][i] <= hi:
            ax.plot(xmap(res["sec_theta"][m]), res["sec_omega"][m], ".", ms=0.8,
                    color=COL.get(str(res["kind"][i]), "k"))
    for r in rows:
        if lo <= r["center_omega_n"] <= hi and r["kind"] != "switching":
            x = float(xmap(r["center_theta_rad"]))
            dx = (r["half_width_theta_rad"] or 0.0) + 0.05   # beside the island ...
            right = x < 5 * math.pi / 8                       # ... and inside the axes
            ax.annotate(r["commensurability"], (x + dx if right else x - dx,
                                                r["center_omega_n"]),
                        fontsize=6, va="center", ha="left" if right else "right")
    theta_omega_axes(ax, lo, hi)
    ax.set_title(f"sections of the stable starts, {lo:g}–{hi:g} n", fontsize=10)
# one legend for the colours of all panels: bars (islands), points (sections), centres
handles = [matplotlib.lines.Line2D([], [], color=c, marker="o", ms=4, mfc="none",
                                   label=f"{k} ({kinds.count(k)} islands)")
           for k, c in COL.items()]
fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3,
           fontsize=9, title="kind of the island (bars, centres) or of the member (sections)",
           title_fontsize=9)
fig.tight_layout()
outputs.savefig(fig, study.SECTION, "islands", mode, body=params)
plt.show()

# %% [markdown]
# ## Statistics

# %%
stats = {k: res[k] for k in study.RESULT_KEYS}
stats["wall_seconds"] = time.perf_counter() - t_start
out = outputs.save_results(study.SECTION, mode, stats,
                           parameters={k: v for k, v in params.items()
                                       if k not in ("mode", "n_workers")})
print(f"{stats['n_islands']} islands: {stats['n_regular']} regular "
      f"({stats['n_regular_aligned']} aligned, {stats['n_regular_sidewise']} sidewise), "
      f"{stats['n_switching']} switching, {stats['n_jumping']} jumping; "
      f"{stats['orbits_integrated']} orbits -> {paths.relative(out)}")
