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
# **Computed here**: a direct integration of the planar equation (DOP853 in the
# eccentric anomaly, `hy51lib.planar.aphelion_section`) from θ_ap = π/4,
# ω = 1042.25 n, recording θ and ω at every aphelion and perihelion; the classifier
# (`hy51lib.classify`) then names the kind, the commensurability (from the mean
# rotation per orbit, not assumed) and the θ cycle.  Reproduces Fig. 6 and the
# numbers of the paragraph around it.

# %% tags=["parameters"]
mode = "paper"
theta0 = 0.7853981633974483   # π/4, rad: the paper's start
omega0 = 1042.25               # units of n
n_orbits = 80
rtol = 1e-13                  # the Taylor kernel's tolerance (its default)
atol = 1e-12

# %%
import math
import time

import matplotlib.pyplot as plt
import numpy as np

from hy51lib import HY51, classify, direct, planar
from hy51lib.run import outputs, paths
from hy51lib.run import store
from hy51lib.core.dop853 import INTEGRATOR_VERSION

SECTION = "switching"
P = paths.folders(mode)
t_start = time.perf_counter()

# %% [markdown]
# ## Compute (cached on disk by a hash of every input)

# %%
data = direct.apse_run(theta0, omega0, n_orbits, HY51, rtol=rtol, atol=atol,
                       cache_dir=P["cache"], name=SECTION)
verdict = classify.classify(data["theta_ap"], data["omega_ap"], data["theta_peri"],
                            data["omega_peri"])
verdict

# %% [markdown]
# ## Statistics

# %%
om = data["omega_ap"]
stats = {
    "omega_mean_n": float(np.mean(om)),
    "omega_spread_n": float(np.ptp(om)),
    "omega_std_n": float(np.std(om)),
    "theta_aphelion": sorted(verdict.theta_cycle) if verdict.theta_cycle else None,
    # mod π, read in [π/4, 5π/4) so that the aligned value shows as π, as in the paper
    "theta_perihelion": (sorted((x - math.pi / 4) % math.pi + math.pi / 4
                                for x in verdict.theta_peri_cycle)
                         if verdict.theta_peri_cycle else None),
    "commensurability": verdict.commensurability,
    "order": verdict.order,
    "mean_spin_n": verdict.mean_spin_n,
    "kind": verdict.label,
    "theta_concentration": verdict.details.get("theta_concentration"),
    "n_orbits": int(n_orbits),
    "ms_per_orbit": 1e3 * float(data["seconds"]) / n_orbits,
}
stats

# %% [markdown]
# ## Fig. 6: aphelion (blue) and perihelion (red) orientation mod π
# Perihelion k lies half an orbit after aphelion k.  The dashed line only guides the eye.

# %%
k = np.arange(om.size)
th_ap = np.mod(data["theta_ap"], math.pi)
th_pe = np.mod(data["theta_peri"], math.pi)
# Put π, not 0, for the aligned perihelion so that both cycles read as in the paper.
th_pe = np.where(th_pe < 0.25 * math.pi, th_pe + math.pi, th_pe)
t_all = np.concatenate([k, k[:-1] + 0.5])
y_all = np.concatenate([th_ap, th_pe])
order = np.argsort(t_all)
fig, ax = plt.subplots(figsize=(7, 3.6))
ax.plot(t_all[order], y_all[order], "--", color="0.6", lw=0.7, zorder=1)
ax.plot(k, th_ap, "o", color="tab:blue", ms=4, label="aphelion")
ax.plot(k[:-1] + 0.5, th_pe, "o", color="tab:red", ms=4, label="perihelion")
ax.set_yticks([0, math.pi / 4, math.pi / 2, 3 * math.pi / 4, math.pi])
ax.set_yticklabels(["0", "π/4", "π/2", "3π/4", "π"])
ax.set_xlim(-0.5, min(40, om.size - 1) + 0.5)
ax.set_xlabel("orbit number")
ax.set_ylabel(r"$\theta$ mod $\pi$")
ax.set_title(f"{verdict.commensurability} {verdict.kind} resonance, "
             f"ω_ap = {stats['omega_mean_n']:.4f} n")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
outputs.savefig(fig, SECTION, "fig6", mode)

# %% [markdown]
# ## The spin inside one orbit: the perihelion burst
# The aphelion spin hardly moves, yet within a few days of perihelion ω swings by
# many n.  A dense integration of the first orbit around t = 0.

# %%
def compute_burst():
    t = np.concatenate([np.linspace(-HY51.T / 2 * 0.999, -5, 50), np.linspace(-5, 5, 801)[1:],
                        np.linspace(5, HY51.T / 2, 50)[1:]])
    th, w = planar.orbit_dense(theta0, omega0, t, HY51, rtol=rtol, atol=atol)
    return dict(t=t, theta=th, omega=w)


burst_key = dict(theta0=theta0, omega0=omega0, rtol=rtol, atol=atol, body=HY51,
                 integrator=INTEGRATOR_VERSION)
burst = store.memo(P["cache"], SECTION + "-burst", burst_key, compute_burst)
fig, ax = plt.subplots(figsize=(6, 3.2))
sel = np.abs(burst["t"]) <= 5
ax.plot(burst["t"][sel], burst["omega"][sel], color="k", lw=1)
ax.set_xlabel("time from perihelion (days)")
ax.set_ylabel(r"$\omega / n$")
ax.set_title("perihelion passage of the switching resonance")
outputs.savefig(fig, SECTION, "burst", mode)
stats["burst_omega_range_n"] = [float(burst["omega"].min()), float(burst["omega"].max())]

# %%
stats["wall_seconds"] = time.perf_counter() - t_start
outputs.save_results(SECTION, mode, stats,
                    parameters=dict(theta0=theta0, omega0=omega0, n_orbits=n_orbits, rtol=rtol,
                                    atol=atol))
print(f"θ_ap cycles through {np.round(stats['theta_aphelion'], 4)} rad "
      f"(π/4 = {math.pi / 4:.4f}, 3π/4 = {3 * math.pi / 4:.4f}); "
      f"θ_peri through {np.round(stats['theta_perihelion'], 4)}; "
      f"spread of ω_ap {stats['omega_spread_n']:.2e} n.")
