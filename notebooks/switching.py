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
# # Switching resonance 4169:4 (paper §4, Fig. 6)
#
# The paper's first new kind of resonance: the aphelion spin stays nearly constant at
# ω ≈ 1042.25 n, while the orientation at aphelion, θ_ap mod π, switches between π/4
# and 3π/4 on consecutive orbits, and the orientation at perihelion between π/2
# (sidewise) and π (aligned).
#
# **Computed here**: a direct integration of the planar equation (`hy51lib.planar.aphelion_section`,
# through `hy51lib.studies.switching.compute`) from θ_ap = π/4,
# ω = 1042.25 n, recording θ and ω at every aphelion and perihelion; the classifier
# (`hy51lib.classify`) then names the kind, the commensurability (from the mean
# rotation per orbit, not assumed) and the θ cycle.  Reproduces Fig. 6 and the
# numbers of the paragraph around it.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
theta0 = 0.7853981633974483   # π/4, rad: the paper's start
omega0 = 1042.25               # units of n
n_orbits = 80
rtol = 1e-13                  # the Taylor kernel's tolerance (its default)
atol = 1e-12

# %%
from hy51lib.studies import switching as study

params = study.validate(dict(mode=mode, name=name, e=e, period_days=period_days, sigma=sigma,
                             a_au=a_au, theta0=theta0, omega0=omega0, n_orbits=n_orbits,
                             rtol=rtol, atol=atol))

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

from hy51lib.run import outputs

SECTION = study.SECTION

# %% [markdown]
# ## Compute (cached on disk by a hash of every input)

# %%
res = study.compute(params)
stats = {k: res[k] for k in study.SAVED}
verdict = res["verdict"]
print(f"classifier: {verdict.label}, {verdict.commensurability} (⟨ω⟩ = {verdict.mean_spin_n:.6f} n)")

# %% [markdown]
# ## Statistics

# %%
print(f"ω_ap: mean {stats['omega_mean_n']:.6f} n, max − min {stats['omega_spread_n']:.2e} n, "
      f"std {stats['omega_std_n']:.2e} n over {stats['n_orbits']} orbits "
      f"({stats['ms_per_orbit']:.1f} ms per orbit)")

# %% [markdown]
# ## Fig. 6: aphelion (blue) and perihelion (red) orientation mod π
# Perihelion k lies half an orbit after aphelion k.  The dashed line only guides the eye.

# %%
om = res["omega_ap"]
k = np.arange(om.size)
th_ap = np.mod(res["theta_ap"], math.pi)
th_pe = np.mod(res["theta_peri"], math.pi)
# Put π, not 0, for the aligned perihelion so that both cycles read as in the paper.
th_pe = np.where(th_pe < 0.25 * math.pi, th_pe + math.pi, th_pe)
t_all = np.concatenate([k, k[:-1] + 0.5])
y_all = np.concatenate([th_ap, th_pe])
order = np.argsort(t_all)
fig, ax = plt.subplots(figsize=(7, 3.6))
ax.plot(t_all[order], y_all[order], "--", color="0.6", lw=0.7, zorder=1, label="time order")
ax.plot(k, th_ap, "o", color="tab:blue", ms=4, label="aphelion")
ax.plot(k[:-1] + 0.5, th_pe, "o", color="tab:red", ms=4, label="perihelion")
ax.set_yticks([0, math.pi / 4, math.pi / 2, 3 * math.pi / 4, math.pi])
ax.set_yticklabels(["0", "π/4", "π/2", "3π/4", "π"])
ax.set_xlim(-0.5, min(40, om.size - 1) + 0.5)
ax.set_xlabel("orbit number")
ax.set_ylabel(r"$\theta$ mod $\pi$ (rad)")
ax.set_title((f"{verdict.commensurability} {verdict.kind} resonance, "
              if verdict.commensurability else f"{verdict.kind}: no resonance, mean ")
             + rf"$\omega_{{\rm ap}}$ = {stats['omega_mean_n']:.4f} n")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
outputs.savefig(fig, SECTION, "fig6", mode, body=params)
plt.show()

# %% [markdown]
# ## The spin inside one orbit: the perihelion burst
# The aphelion spin hardly moves, yet within a few days of perihelion ω swings by
# many n.  A dense integration of the first orbit around t = 0.

# %%
fig, ax = plt.subplots(figsize=(6, 3.2))
sel = np.abs(res["burst_t"]) <= 5
ax.plot(res["burst_t"][sel], res["burst_omega"][sel], color="k", lw=1)
ax.set_xlabel("time from perihelion (days)")
ax.set_ylabel(r"$\omega$ (n)")
ax.ticklabel_format(axis="y", useOffset=False)
ax.set_title(f"perihelion passage of the {verdict.kind} orbit" if verdict.kind != "switching"
             else "perihelion passage of the switching resonance")
outputs.savefig(fig, SECTION, "burst", mode, body=params)
plt.show()

# %%
outputs.save_results(SECTION, mode, stats,
                    parameters={k: v for k, v in params.items() if k != "mode"})
if stats["theta_aphelion"] is None:  # another body or start: no cycle to show
    print(f"no cycle: the classifier reads the orbit as {stats['kind']}; "
          f"spread of ω_ap {stats['omega_spread_n']:.2e} n.")
else:
    print(f"θ_ap cycles through {np.round(stats['theta_aphelion'], 4)} rad "
          f"(π/4 = {math.pi / 4:.4f}, 3π/4 = {3 * math.pi / 4:.4f}); "
          f"θ_peri through {np.round(stats['theta_perihelion'], 4)}; "
          f"spread of ω_ap {stats['omega_spread_n']:.2e} n.")
