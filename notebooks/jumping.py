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
#
# The paper also says that θ_ap varies "random process-like … without any signs of a
# periodic libration-like modulation".  That is measured here, not repeated: a
# periodogram of θ_ap mod π − π/2 over a run of at least `periodogram_orbits` orbits
# (`hy51lib.studies.jumping.periodogram`).

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
theta0 = 1.5707963267948966   # π/2, rad: the paper's start
omega0 = 958.57923            # units of n
n_orbits = 80
rtol = 1e-13                  # the Taylor kernel's tolerance (its default)
atol = 1e-12
periodogram_orbits = 400       # length of the run whose θ_ap periodogram is taken

# %%
from hy51lib.studies import jumping as study

params = study.validate(dict(mode=mode, name=name, e=e, period_days=period_days, sigma=sigma,
                             a_au=a_au, theta0=theta0, omega0=omega0, n_orbits=n_orbits,
                             rtol=rtol, atol=atol, periodogram_orbits=periodogram_orbits))

# %%
import math

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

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
# The offset from commensurability is each level minus the nearest κ/2.  Neither
# level sits at κ/2 n, but their mean does: the paper's "non-commensurate" resonance
# is a period-2 orbit of the aphelion map.  Its centre, the symmetric periodic point
# of the sidewise line near the mean spin, has period-doubled (the trace of its
# one-orbit Jacobian is below −2), and the two levels are the orbit born there.

# %%
hi, lo = stats["omega_high_n"], stats["omega_low_n"]
# another body or start may give no resonance, or one without two levels
resonant = stats["nearest_commensurability"] is not None and bool(np.isfinite(hi))
p, q = ((int(x) for x in stats["nearest_commensurability"].split(":"))
        if stats["nearest_commensurability"] else (0, 0))
if not resonant:
    print(f"no levels: the classifier reads the orbit as {stats['kind']} "
          f"(mean spin {stats['mean_spin_n']:.4f} n)")
else:
    print(f"levels {hi:.5f} n and {lo:.5f} n (offsets {stats['offset_from_commensurability_n']:+.5f}, "
          f"{stats['offset_low_from_commensurability_n']:+.5f} n from {p}/{q}); θ_ap = "
          f"{stats['theta_aphelion_mean']:.5f} rad ± {stats['theta_aphelion_spread'] / 2:.1e}")
    print(f"mean spin − {p}/{q} = {stats['mean_spin_offset_n']:+.1e} n: "
          f"{'commensurate' if stats['mean_spin_commensurate'] else 'not commensurate'} "
          f"(within {study.COMMENSURATE_TOL_N:g} n)")
if stats["centre_kind"] is not None:
    print(f"centre {stats['centre_commensurability']} at {stats['centre_omega_n']:.7f} n, "
          f"trace {stats['centre_trace']:.3f}: {stats['centre_kind']}")

# %% [markdown]
# ## Fig. 7: the aphelion spin, stepwise (the steps only guide the eye)

# %%
om = res["omega_ap"]
k = np.arange(om.size)
fig, ax = plt.subplots(figsize=(7, 3.4))
ax.step(k, om, where="post", color="k", lw=0.8, label="guide to the eye")
ax.plot(k, om, "o", color="tab:blue", ms=3, label=r"$\omega_{\rm ap}$ at each aphelion")
if resonant:
    ax.axhline(p / q, color="0.6", ls=":", lw=0.8, label=f"{p}/{q} = {p / q:g}")
ax.legend(loc="center right", fontsize=8)
ax.set_xlim(-0.5, min(40, om.size - 1) + 0.5)
ax.ticklabel_format(axis="y", useOffset=False)
ax.set_xlabel("orbit number")
ax.set_ylabel(r"$\omega_{\rm ap}$ (n)")
ax.set_title(rf"jumping resonance: {lo:.5f} n ↔ {hi:.5f} n, $\theta_{{\rm ap}}$ ≈ "
             f"{stats['theta_aphelion_mean']:.4f} rad" if resonant else f"{stats['kind']}: no levels")
outputs.savefig(fig, SECTION, "fig7", mode, body=params)
plt.show()

# %% [markdown]
# ## The aphelion orientation and its periodogram (not shown in the paper)

# %%
if resonant:  # a libration to analyse: a chaotic orbit has none
    pg = res["periodogram"]
    th_long = np.mod(res["theta_ap_long"], math.pi) - math.pi / 2
    kk = np.arange(min(60, th_long.size))
    tt = np.linspace(0, kk[-1], 40 * kk.size)
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.2), gridspec_kw=dict(width_ratios=[1.6, 1]))
    axs[0].plot(tt, 1e6 * (pg["mean"] + pg["amplitude"] * np.cos(2 * np.pi * pg["peak_frequency"] * tt
                                                                + pg["phase"])),
                color="0.6", lw=0.7, label="the periodogram peak's sinusoid")
    axs[0].plot(kk, 1e6 * th_long[kk], "o", color="tab:blue", ms=3, label="aphelion k")
    axs[0].set_xlabel("orbit number")
    axs[0].set_ylabel(r"$\theta_{\rm ap}$ mod $\pi$ − π/2 (μrad)")
    axs[0].set_title(f"(a) the first {kk.size} of {stats['periodogram_orbits']} orbits", fontsize=9)
    axs[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.0), ncols=2)
    axs[0].set_ylim(-1.6e6 * pg["amplitude"], 1.9e6 * pg["amplitude"])
    axs[1].semilogy(pg["frequency"], pg["share"], color="k", lw=0.8)
    axs[1].plot(pg["peak_frequency"], pg["power_share"], "o", color="tab:red", ms=5,
                label=f"peak: period {stats['theta_ap_period_orbits']:.2f} orbits, "
                      f"{100 * stats['theta_ap_power_share']:.0f}% of the variance")
    axs[1].axvline(0.5, color="0.6", ls=":", lw=0.8, label="Nyquist limit (1/2 per orbit)")
    axs[1].set_xlabel("frequency (cycles per orbit)")
    axs[1].set_ylabel("share of the variance")
    axs[1].set_title(r"(b) periodogram of $\theta_{\rm ap}$ − π/2", fontsize=9)
    axs[1].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    outputs.savefig(fig, SECTION, "theta", mode, body=params)
    plt.show()

# %%
if resonant:  # what follows reads a libration: a chaotic orbit has none
    display(Markdown(
        f"θ_ap stays within ±{stats['theta_aphelion_spread'] / 2:.1e} rad of "
        f"{stats['theta_aphelion_mean']:.5f} rad (π/2 = {math.pi / 2:.5f}), but it is not a random "
        f"scatter: over {stats['periodogram_orbits']} orbits one frequency, "
        f"{stats['theta_ap_peak_frequency']:.3f} cycles per orbit (an apparent period of "
        f"{stats['theta_ap_period_orbits']:.2f} ± {stats['theta_ap_period_resolution_orbits']:.2f} "
        f"orbits), carries {100 * stats['theta_ap_power_share']:.1f}% of its variance.  The "
        f"libration is periodic; sampled once per orbit so close to the Nyquist limit of 2 orbits, "
        f"consecutive aphelia catch it at nearly opposite phases, so the points alternate in sign "
        f"with an amplitude that seems to vary at random; they all lie on one sinusoid (panel a).  Aphelion sampling cannot tell the "
        f"apparent frequency f from 1 − f (a true period of {1 / (1 - stats['theta_ap_peak_frequency']):.2f} orbits)."))

# %%
outputs.save_results(SECTION, mode, stats,
                    parameters={k: v for k, v in params.items() if k != "mode"});
