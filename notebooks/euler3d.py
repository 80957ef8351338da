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
# # The 964:1 resonance in full 3D (paper §5, Fig. 8)
#
# §5 of the paper ("Inroads into the full 3D case") leaves the planar model, in which
# the C axis is held normal to the orbit, and integrates Euler's equations for the
# three body rates together with the orientation, with the solar gravity-gradient
# torque:
#
# $$ I\,\dot{\boldsymbol\Omega} + \boldsymbol\Omega\times(I\boldsymbol\Omega)
#    = 3n^2 (a/r)^3\,\hat{\mathbf r}\times I\hat{\mathbf r}, $$
#
# $\hat{\mathbf r}$ the unit vector to the Sun in body axes, principal moments
# A < B < C from $(B-A)/C = 0.1611$, $(C-A)/B = 0.3423$, $(C-B)/A = 0.1918$.  From
# the aphelion start $y = (-0.01, -0.01, \pi)$ rad, $\Omega = (0.01, -0.005, 964)\,n$
# the paper integrates 300 orbits (1251 yr) and plots, at aphelia, $\Omega_3/n$ (left)
# and the "pitch" (right), finding a complex free libration of up to 0.024 n and
# 0.02 rad: the 964:1 resonance survives the obliquity wobble.  It adds that
# "significantly" larger initial deviations of the spin rates grow exponentially and
# spin out of control in about 200 orbits.
#
# **Computed here** (`hy51lib.euler3d.aphelion_section_3d`): the same equations, with
# a unit quaternion for the orientation (renormalised at every apse), integrated in
# the eccentric anomaly with the library's DOP853 stepper and landing exactly on the
# aphelia.  Angles are reported in the x–y′–z″ sequence R = R_x(y1) R_y(y2) R_z(y3)
# from the orbit frame (X toward perihelion, Z the orbit normal): y3 is the spin angle
# about C (the planar θ), y2 the **pitch** (the middle Tait–Bryan angle, tilting C
# toward the line of apsides), y1 the roll.  The paper does not state its angle
# sequence, so the libration of both tilts and of the obliquity (angle of C from the
# orbit normal) is reported.
#
# 1. **Fig. 8**: the paper's start, 300 orbits; the libration of Ω3 and of the pitch,
#    each as half the peak-to-peak range and as the largest deviation, also for the
#    rate of the spin angle dy3/dt (not the same as Ω3 once C is tilted).
# 2. **Escape experiment**: the paper's escape claim, tested.  The deviations from the
#    pure planar state y = (0, 0, π), Ω = (0, 0, 964 n) are scaled by a factor, in
#    four families (the paper's deviations all together, the transverse rates alone,
#    the tilts alone, an offset of Ω3), on a grid and then by bisection, in parallel
#    through `hy51lib.run.ensemble.run_tasks`; all of it in
#    `hy51lib.studies.euler3d.compute`, which this notebook calls once.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51 (3D)"        # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
# ... principal moments A, B, C (C = 1): the least-squares solution of the paper's
# (B-A)/C = 0.1611, (C-A)/B = 0.3423, (C-B)/A = 0.1918 (hy51lib.body.moments_from_ratios)
moments = [0.7039041296470945, 0.8649988183054471, 1.0]
a_au = 2.59                    # ... semi-major axis (au; labels only)
angles0 = [-0.01, -0.01, 3.141592653589793]   # (y1, y2, y3) at aphelion, rad: the paper's start
omega0 = [0.01, -0.005, 964.0]                # (Ω1, Ω2, Ω3), units of n
n_orbits = 300
rtol = 1e-12
atol = 1e-12
# Escape experiment: scale factor grids (geometric) per family, orbits per trial.
escape_orbits_max = 300
escape_grid_points = 8
escape_families = ["paper", "rates", "tilts", "omega3"]
escape_scale_max = {"paper": 30.0, "rates": 500.0, "tilts": 30.0, "omega3": 50.0}
escape_bisect_steps = 3      # geometric bisections of the first escaping grid interval
spin_out_omega3_n = 1.0      # spun out: |Ω3 − 964 n| > this ...
spin_out_obliquity_rad = 0.5 # ... or the obliquity moved by more than this from its start
leave_phase_rad = 0.7853981633974483  # left 964:1: |y3 (mod π, centred)| > π/4
n_workers = 0                # threads (0: all cores)

# %%
from hy51lib.studies import euler3d as study

params = study.validate({name: globals()[name] for name in study.DEFAULTS})  # the cell above

# %%
import math

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from hy51lib.run import outputs

SECTION = study.SECTION
res = study.compute(params)
stats = {k: v for k, v in res.items() if k not in study.UNSAVED}
lib, ang, om = res["libration"], res["angles"], res["omega"]
A, B, C = res["moments"]
print(f"moments A, B, C = {A:.6f}, {B:.6f}, {C:.6f} (C = 1); (B-A)/C = {(B - A) / C:.4f}, "
      f"(C-A)/B = {(C - A) / B:.4f}, (C-B)/A = {(C - B) / A:.4f}; Fig. 8: {n_orbits} orbits, "
      f"{res['ms_per_orbit']:.1f} ms per orbit")

# %% [markdown]
# The three published ratios over-determine the two shape numbers A/C and B/C; the
# library takes the least-squares solution (`hy51lib.body.moments_from_ratios`), which
# reproduces each ratio to about 1e-4 (printed above).
#
# ## 1. The paper's start (Fig. 8)
# ### Libration measures
# *Half peak-to-peak* is (max − min)/2 over the aphelia; *largest deviation* is
# max |x − x_ref| with x_ref = 964 n for the rates and 0 for the tilts.  The rate of
# the spin angle follows from the body rates by the kinematics of the sequence,
# dy3/dt = Ω3 − (dy1/dt) sin y2 (`euler3d.angle_rates`).  The resonant phase is y3
# mod π, centred on the island (y3 ≡ π ≡ 0 mod π at aphelion).

# %%
(paper_w, paper_p), best_w, best_p = (0.024, 0.02), res["paper_measure_omega3"], res["paper_measure_pitch"]
cw, cp = res["candidates_omega3"], res["candidates_pitch"]
lines = ["| measure | ours | paper | ratio |", "|---|---|---|---|"]
lines += [f"| {k} | {v:.4f} n | {paper_w} n | {v / paper_w:.2f} |" for k, v in cw.items()]
lines += [f"| {k} | {v:.4f} rad | {paper_p} rad | {v / paper_p:.2f} |" for k, v in cp.items()]
w3, w3_ref = om[:, 2] - omega0[2], omega0[2]
side = "never rises above" if w3.max() <= 1e-6 else "never falls below" if w3.min() >= -1e-6 else "moves both ways about"
display(Markdown("\n".join(lines) + "\n\n" + (
    f"The paper's 0.024 n is closest to **{best_w}** ({cw[best_w]:.4f} n).  Ω3 {side} its starting "
    f"{w3_ref:g} n (range {w3.min():+.4f} … {w3.max():+.4f} n, mean {lib['omega3_mean_n']:.4f} n), "
    f"so its largest deviation is {lib['omega3_max_deviation_n'] / lib['omega3_half_p2p_n']:.2f} × half its "
    f"range; dy3/dt, which also carries the nutation, has half peak-to-peak {lib['spin_rate_half_p2p_n']:.4f} n.  "
    f"Of the angle measures the closest to the paper's 0.02 rad is **{best_p}** "
    f"({cp[best_p]:.4f} rad; the paper does not state its angle sequence).  The resonant phase stays within "
    f"±{lib['phase_max_abs_rad']:.4f} rad of the island centre over all {n_orbits} orbits: 964:1 is "
    f"{'**stable** in 3D from this start, as the paper finds' if res['stable'] else '**not** stable in 3D from this start, unlike the paper'}.  "
    f"The transverse rates, started at 0.01 n, are driven by the perihelion torques to up to "
    f"{lib['transverse_rate_max_n']:.1f} n at aphelia (C nutates about the angular momentum by ≈ "
    f"A·|Ω⊥|/(C Ω3) ≈ {lib['transverse_rate_max_n'] * A / (C * w3_ref):.3f} rad).")))

# %% [markdown]
# ### Fig. 8: Ω3/n (left) and the pitch (right) at aphelia
# The title gives each quantity's range: Ω3 moves on one side of its start only.

# %%
k = np.arange(ang.shape[0])
fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
axs[0].plot(k, om[:, 2], ".", ms=3, color="tab:blue")
axs[0].set(xlabel="orbit number", ylabel=r"$\Omega_3$ at aphelion (n)")
axs[0].ticklabel_format(axis="y", useOffset=False)
axs[1].plot(k, ang[:, 1], ".", ms=3, color="tab:red")
axs[1].set(xlabel="orbit number", ylabel=r"pitch $y_2$ at aphelion (rad)")
fig.suptitle(rf"2006 HY51, 964:1 in 3D: $\Omega_3 - {w3_ref:g}\,n$ from {w3.min():+.4f} to {w3.max():+.4f} n, "
             rf"pitch $y_2$ from {ang[:, 1].min():+.4f} to {ang[:, 1].max():+.4f} rad", fontsize=10)
fig.tight_layout()
outputs.savefig(fig, SECTION, "fig8", mode, body=params)
plt.show()

# %% [markdown]
# The other angles (not in the paper): roll y1, obliquity, the resonant phase and the
# transverse body rates at aphelia.

# %%
fig, axs = plt.subplots(2, 2, figsize=(10, 5.6), sharex=True)
axs[0, 0].plot(k, ang[:, 0], ".", ms=2, label="roll $y_1$")
axs[0, 0].plot(k, ang[:, 1], ".", ms=2, label="pitch $y_2$")
axs[0, 1].plot(k, res["obliquity"], ".", ms=2, color="k")
axs[1, 0].plot(k, res["phase"], ".", ms=2, color="tab:green")
axs[1, 1].plot(k, om[:, 0], ".", ms=2, label=r"$\Omega_1$")
axs[1, 1].plot(k, om[:, 1], ".", ms=2, label=r"$\Omega_2$")
for a, y in zip(axs.flat, ["tilt angle (rad)", "obliquity of C (rad)", r"$y_3$ mod $\pi$ (rad)", "body rate (n)"]):
    a.set(ylabel=y, xlabel="orbit number" if a in axs[1] else None)
for a in (axs[0, 0], axs[1, 1]):
    a.legend(fontsize=8)
fig.tight_layout()
outputs.savefig(fig, SECTION, "angles", mode, body=params)
plt.show()

# %% [markdown]
# ## 2. Escape experiment
#
# **What is varied.**  The deviation of a start from the pure planar resonant state
# y = (0, 0, π), Ω = (0, 0, 964 n) is the 5-vector (y1, y2, Ω1, Ω2, Ω3 − 964 n);
# the paper's start has (−0.01 rad, −0.01 rad, 0.01 n, −0.005 n, 0).  A start of
# family *f* at scale *s* multiplies part of it by *s*:
#
# | family | scaled by s | s up to | largest initial value |
# |---|---|---|---|
# | paper | all four of the paper's deviations | 30 | tilts 0.3 rad, Ω1 = 0.3 n |
# | rates | Ω1, Ω2 only (tilts as the paper) | 500 | Ω1 = 5 n, Ω2 = −2.5 n |
# | tilts | y1, y2 only (rates as the paper) | 30 | tilts 0.3 rad each |
# | omega3 | Ω3 − 964 n = 0.01 n · s | 50 | Ω3 = 964.5 n |
#
# (the upper ends are the `escape_scale_max` parameter).  **Spun out** is defined as
# the first aphelion with |Ω3 − 964 n| > 1 n (six planar island half-widths, 0.17 n)
# or with the obliquity moved by more than 0.5 rad from its start; **left 964:1** is
# the first aphelion with the resonant phase |y3 mod π| > π/4 (almost four planar
# half-widths, 0.21 rad: the phase circulates).  Each family is scanned on a
# geometric grid of scales, then the first escaping interval is bisected
# geometrically (`hy51lib.bisect.bisect_boundary` on log s).  Every trial is one full
# integration of `escape_orbits_max` orbits.  The same Ω3 offsets are also run in the
# planar model (σ = (B−A)/C, tilts and transverse rates dropped; its 964:1 island is
# ≈ 0.17 n wide).

# %%
summ, trials = stats["escape_search"]["families"], res["trials"]
growth, planar_rows = stats["escape_search"]["growth"], stats["escape_search"]["planar_omega3"]
lines = ["| family | scales searched | smallest spun-out scale | spins out after (orbits) | left 964:1 "
         "after (orbits) | phase e-folding (orbits, R²) | non-escaping scales above it |", "|" + "---|" * 7]
for f, s in summ.items():
    sf, g = s["escape_scale_factor"], growth.get(f, {})
    lo = (s["escape_bracket"] or [None])[0]
    row = [f, f"{s['scale_range'][0]:g} – {s['scale_range'][1]:g}", "none", "—", "—", "—", "—"]
    if sf is not None:
        row[2:] = [f"{sf:.3g} (above {lo:.3g})" if lo else f"{sf:.3g} (the smallest tried)",
                   s["escape_orbits"], str(s["leave_resonance_orbit"][s["scales"].index(sf)]).replace("None", "never"),
                   f"{g['efold_orbits']:.0f} ({g['r2']:.2f})" if g.get("efold_orbits") and g.get("r2") is not None
                   else "no steady growth", ", ".join(f"{x:.3g}" for x in s["stable_above_threshold"]) or "—"]
    lines.append("| " + " | ".join(map(str, row)) + " |")
display(Markdown("\n".join(lines)))

# %%
fig, axs = plt.subplots(1, 2, figsize=(11, 4))
for j, f in enumerate(escape_families):
    s = np.array(summ[f]["scales"])
    so = np.array([np.nan if x is None else x for x in summ[f]["spin_out_orbit"]], dtype=float)
    axs[0].plot(s, so, "o-", color=f"C{j}", label=f)
    never = np.isnan(so)
    axs[0].plot(s[never], np.full(never.sum(), escape_orbits_max * (1.04 + 0.04 * j)), "v",
                color=f"C{j}", mfc="none")
axs[0].plot([], [], "o", color="0.3", label="spun out (filled)")
axs[0].plot([], [], "v", color="0.3", mfc="none", label="not spun out within the run")
axs[0].axhline(escape_orbits_max, color="0.7", lw=0.8, label="end of the run")
axs[0].set(xscale="log", ylim=(-0.05 * escape_orbits_max, escape_orbits_max * (1.1 + 0.04 * len(escape_families))),
           xlabel="scale factor s of the deviations", ylabel="spun out after (orbits)")
axs[0].set_title("(a) every trial", fontsize=9)
axs[0].legend(fontsize=7)
fam = summ["paper"] if "paper" in summ else {"escape_scale_factor": None}
for sc, c, what in ((fam["escape_scale_factor"], "tab:red", "spins out"),
                    ((fam["escape_bracket"] or [None])[0] if fam["escape_scale_factor"] else None,
                     "tab:blue", "stays")):
    if sc:
        r = next(r for r in trials if r["family"] == "paper" and r["scale"] == sc)
        axs[1].plot(r["omega3"], ".", ms=2, color=c, label=f"paper ×{sc:.3g} ({what})")
axs[1].plot(om[:, 2], ".", ms=2, color="k", label="paper start")
axs[1].set(xlabel="orbit number", ylabel=r"$\Omega_3$ at aphelion (n)")
axs[1].set_title(r"(b) $\Omega_3$ of the paper family (about its threshold, if any)", fontsize=9)
axs[1].ticklabel_format(axis="y", useOffset=False)
axs[1].legend(fontsize=8)
fig.tight_layout()
outputs.savefig(fig, SECTION, "escape", mode, body=params)
plt.show()

# %% [markdown]
# ### Does the deviation grow exponentially before the escape?
# For the smallest spun-out start of each family and, for contrast, the largest one
# below it that stays: the envelope of the resonant phase (max |y3 mod π| over
# consecutive windows of 20 orbits), and the e-folding time of a straight-line fit of
# its logarithm over the windows up to the one in which the phase leaves 964:1
# (with the fit's R²: near 1 for a clean exponential).

# %%
fig, ax = plt.subplots(figsize=(7, 3.4))
for j, f in enumerate(escape_families):
    env = res["envelopes"].get(f)
    if env:
        ax.semilogy(env["orbit"], env["leaves"], "o-", color=f"C{j}", ms=3,
                    label=f"{f} ×{env['leaves_scale']:.3g} (spins out)")
    if env and "stays" in env:
        ax.semilogy(env["orbit"], env["stays"], ":", color=f"C{j}",
                    label=f"{f} ×{env['stays_scale']:.3g} (stays)")
ax.axhline(leave_phase_rad, color="0.6", lw=0.8, label="left 964:1")
if not res["envelopes"]:
    ax.text(0.5, 0.5, "no start of the search spun out", transform=ax.transAxes, ha="center")
ax.set(xlabel="orbit number", ylabel=f"max |$y_3$ mod π| per {study.WIN} orbits (rad)")
ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
outputs.savefig(fig, SECTION, "growth", mode, body=params)
plt.show()

# %%
n_esc = sum(stats[f"escape_{f}_escapes"] for f in summ)
txt = (f"Of {stats['escape_search']['n_trials']} trials of {escape_orbits_max} orbits, {n_esc} of the "
       f"{len(summ)} families searched spin out (table above).")
p3 = [r for r in planar_rows if r["spin_out"] >= 0]
if "omega3" in summ:
    txt += (f"  In the planar model the Ω3 offset first spins out at s = {p3[0]['scale']:.3g} "
            f"(Ω3 − 964 = {0.01 * p3[0]['scale']:.3g} n) after {p3[0]['spin_out']} orbits." if p3 else
            "  In the planar model no Ω3 offset searched spins out.")
if all(f in summ and stats[f"escape_{f}_escapes"] for f in ("paper", "tilts")):
    txt += (f"  The paper-direction threshold s = {stats['escape_paper_scale']:.3g} and the tilts-only one "
            f"s = {stats['escape_tilts_scale']:.3g} (tilts of ≈ {0.01 * stats['escape_tilts_scale']:.2f} rad "
            f"each) {'coincide: the tilts, not the transverse rates, decide' if math.isclose(stats['escape_paper_scale'], stats['escape_tilts_scale'], rel_tol=0.05) else 'differ'}.")
if "rates" in summ and not stats["escape_rates_escapes"]:
    txt += (f"  The transverse rates alone, up to |Ω1| = {0.01 * stats['escape_rates_scale_max']:.3g} n, never "
            f"spin the body out (the perihelion torques drive them to ≈ {lib['transverse_rate_max_n']:.0f} n anyway).")
if stats["escape_spin_rates_escapes"]:
    f = stats["escape_spin_rates_family"]
    txt += (f"  A larger deviation of a spin rate does spin it out: "
            f"{ {'rates': 'the transverse rates', 'omega3': 'an offset of Ω3'}[f] } after "
            f"{stats['escape_spin_rates_orbits']} orbits, as the paper's 'about 200 orbits' says.")
elif stats["escape_spin_rates_escapes"] is False:
    txt += "  No deviation of the spin rates searched spins the body out."
display(Markdown(txt))

# %%
outputs.save_results(SECTION, mode, stats,
                     parameters={k: v for k, v in params.items() if k not in ("mode", "n_workers")})
print("\n".join(f"{f:>7}: escapes {stats[f'escape_{f}_escapes']!s:5}  scale {stats[f'escape_{f}_scale']}  "
                f"orbits {stats[f'escape_{f}_orbits']}" for f in escape_families))
