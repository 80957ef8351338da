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
# # Jumping resonance near 958.5 n (paper §4, Fig. 7)
#
# The paper's second new kind: the aphelion orientation stays near π/2 (sidewise),
# while the aphelion spin alternates between two levels on consecutive orbits, each
# off the half-integer commensurability 958.5 n by a finite amount (paper: 958.57923 n
# and 958.42041 n).  The tilt at perihelion left by the offset drives the spin to the
# other level, which tilts it the other way at the next perihelion.
#
# **Computed here**: a direct integration (`hy51lib.planar.aphelion_section`) from
# θ_ap = π/2, ω = 958.57923 n; the two levels, the aphelion orientation and its
# spread, the offset from the nearest κ:2 commensurability, and the kind named by the
# classifier.  Reproduces Fig. 7.

# %% tags=["parameters"]
mode = "paper"
theta0 = 1.5707963267948966   # π/2, rad: the paper's start
omega0 = 958.57923            # units of n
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

SECTION = "jumping"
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
# The offset from commensurability is each level minus the nearest κ/2; "not
# commensurate" means the aphelion spin never sits at κ/2 n, although the mean
# rotation per orbit (which keeps θ_ap fixed mod π) is a whole number of half turns.

# %%
om = data["omega_ap"]
th_ap = np.mod(data["theta_ap"], math.pi)
mean_dir, conc = classify.circular_mean_mod_pi(th_ap)
p, q = (int(x) for x in verdict.commensurability.split(":")) if verdict.commensurability else (None, None)
hi, lo = verdict.omega_levels if verdict.omega_levels else (float("nan"), float("nan"))
stats = {
    "omega_high_n": hi,
    "omega_low_n": lo,
    "omega_level_gap_n": hi - lo,
    "omega_level_spread_n": verdict.omega_spread,
    "theta_aphelion_mean": mean_dir,
    "theta_aphelion_spread": float(np.ptp(np.angle(np.exp(2j * (th_ap - mean_dir))) / 2)),
    "theta_perihelion_mean": classify.circular_mean_mod_pi(data["theta_peri"])[0],
    "mean_spin_n": verdict.mean_spin_n,
    "nearest_commensurability": verdict.commensurability,
    "offset_from_commensurability_n": (hi - p / q) if q else None,
    "offset_low_from_commensurability_n": (lo - p / q) if q else None,
    "kind": verdict.kind,
    "orientation": verdict.orientation,
    "n_orbits": int(n_orbits),
    "ms_per_orbit": 1e3 * float(data["seconds"]) / n_orbits,
}
stats

# %% [markdown]
# ## Fig. 7: the aphelion spin, stepwise (the steps only guide the eye)

# %%
k = np.arange(om.size)
fig, ax = plt.subplots(figsize=(7, 3.4))
ax.step(k, om, where="post", color="k", lw=0.8)
ax.plot(k, om, "o", color="tab:blue", ms=3)
if q:
    ax.axhline(p / q, color="0.6", ls=":", lw=0.8, label=f"{p}/{q} = {p / q:g}")
    ax.legend(loc="center right", fontsize=8)
ax.set_xlim(-0.5, min(40, om.size - 1) + 0.5)
ax.set_xlabel("orbit number")
ax.set_ylabel(r"$\omega_{\rm ap} / n$")
ax.set_title(f"jumping resonance: {lo:.5f} n ↔ {hi:.5f} n, θ_ap ≈ {mean_dir:.4f} rad")
outputs.savefig(fig, SECTION, "fig7", mode)

# %% [markdown]
# The aphelion orientation (not shown in the paper): a narrow, irregular scatter
# about π/2 with no periodic libration.

# %%
fig, ax = plt.subplots(figsize=(7, 2.8))
ax.plot(k, th_ap - math.pi / 2, ".", color="tab:blue")
ax.set_xlabel("orbit number")
ax.set_ylabel(r"$\theta_{\rm ap}$ mod $\pi$ − π/2 (rad)")
outputs.savefig(fig, SECTION, "theta", mode)

# %%
stats["wall_seconds"] = time.perf_counter() - t_start
outputs.save_results(SECTION, mode, stats,
                    parameters=dict(theta0=theta0, omega0=omega0, n_orbits=n_orbits, rtol=rtol,
                                    atol=atol))
print(f"levels {hi:.5f} n and {lo:.5f} n (offsets {stats['offset_from_commensurability_n']:+.5f}, "
      f"{stats['offset_low_from_commensurability_n']:+.5f} n from {p}/{q}); θ_ap = {mean_dir:.5f} rad "
      f"± {stats['theta_aphelion_spread'] / 2:.1e}")
