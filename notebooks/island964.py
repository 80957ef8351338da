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
# # The 964:1 island (paper §3, Fig. 3)
#
# The paper maps the 964:1 regular (aligned) resonance with 20 direct integrations of
# 200 orbits from random aphelion states near it, and reads off a half-width of
# 0.21 rad in θ and 0.17 n in ω; it adds that a perturbation of about 0.17 n per
# orbit removes the body from the resonance.
#
# **Computed here**, all by direct integration of the planar equation
# (`hy51lib.planar`, the adaptive Taylor-series kernel at its default tolerance 1e-13)
# through `hy51lib.islands`, in `hy51lib.studies.island964`:
#
# * the island's centre: the symmetric periodic point at θ_ap = 0 (the reversibility of
#   the equation makes a start at θ_ap = 0 whose perihelion angle is 0 mod π/2
#   periodic; a 1-D root in ω), and the trace of its one-orbit Jacobian (|trace| < 2:
#   elliptic);
# * Fig. 3: the aphelion section (θ mod π in [−π/2, π/2), ω/n) of the seeded random
#   starts;
# * half-widths by bisection, on both sides of both axes through the centre, of the
#   boundary between starts that **stay in the island** for 200 orbits and starts that
#   do not.  *Stays* means (`islands.stays_in_island`): at every one of the 200
#   aphelia the resonant angle ψ_k = θ_k − θ_c − 2π·964·k stays within ±π/2 (the body
#   never slips half a turn against the 964:1 rotation) and |ω_k − ω_c| ≤ 0.5 n, and
#   the classifier names the 200-orbit section "regular aligned 964:1".  Each
#   half-width is the distance to the *first* failing start along the ray (stepped
#   outward, then bisected to the stated tolerance);
# * the escape kick: a constant Δω added at every perihelion, starting at the centre;
#   the smallest |Δω| (each sign) after which the start no longer stays in 964:1
#   within 200 orbits (same test without the orientation clause, as a steady kick
#   shifts the libration centre).  For comparison, also a single kick at the first
#   perihelion only.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
n_trials = 20            # random starts of Fig. 3
n_orbits = 200           # orbits per start and per stay test
seed = 964               # master seed of the random starts
theta_spread = 0.3       # starts: theta uniform in +-theta_spread (rad) about the centre
omega_spread = 0.25      # ... omega uniform in +-omega_spread (n) about the centre
omega_guess = 964.0      # where to look for the centre (n)
omega_band = 0.5         # |omega - omega_c| allowed inside the island (n)
step_theta = 0.05        # outward step along the theta rays (rad)
step_omega = 0.05        # ... along the omega rays (n)
step_kick = 0.02         # ... of the kick (n per orbit)
tol_theta = 1e-3         # bisection tolerance (rad)
tol_omega = 1e-3         # bisection tolerance (n)
tol_kick = 1e-3          # bisection tolerance (n per orbit)
max_theta = 1.2          # give up a ray beyond this (rad)
max_omega = 0.5          # (n)
max_kick = 1.0           # (n per orbit)
n_workers = 0            # 0: all cores

# %%
import time

from hy51lib.studies import island964 as study

t_start = time.perf_counter()
params = study.validate(dict(
    mode=mode, name=name, e=e, period_days=period_days, sigma=sigma, a_au=a_au,
    n_trials=n_trials, n_orbits=n_orbits, seed=seed, theta_spread=theta_spread,
    omega_spread=omega_spread, omega_guess=omega_guess, omega_band=omega_band,
    step_theta=step_theta, step_omega=step_omega, step_kick=step_kick, tol_theta=tol_theta,
    tol_omega=tol_omega, tol_kick=tol_kick, max_theta=max_theta, max_omega=max_omega,
    max_kick=max_kick, n_workers=n_workers))

# %%
import math

import matplotlib
import matplotlib.pyplot as plt
from matplotlib.legend_handler import HandlerTuple
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from hy51lib import islands
from hy51lib.run import outputs, paths

SECTION = study.SECTION

# %% [markdown]
# ## Compute (cached on disk by a hash of every input)
#
# `hy51lib.studies.island964.compute`: the centre, the Fig. 3 sections and the eight
# bisections (θ±, ω±, kick at every perihelion ±, single kick ±).

# %%
res = study.compute(params)
stats, fig_data = res["stats"], res["plot"]
print(f"centre: ω_c = {stats['center_omega_n']:.9f} n, one-orbit trace "
      f"{stats['center_trace']:.4f} (|trace| < 2: elliptic)")
for label, plus, minus, unit in (
        ("half-width θ", "half_width_theta_plus_rad", "half_width_theta_minus_rad", "rad"),
        ("half-width ω", "half_width_omega_plus_n", "half_width_omega_minus_n", "n"),
        ("escape kick, every perihelion", "escape_kick_plus_n_per_orbit",
         "escape_kick_minus_n_per_orbit", "n per orbit"),
        ("escape kick, first perihelion only", "escape_single_kick_plus_n",
         "escape_single_kick_minus_n", "n")):
    print(f"{label:<36} +{stats[plus]:.4f} / -{stats[minus]:.4f} {unit}")
print(f"centre orbit: {stats['kind']} {stats['commensurability']}; "
      f"{stats['trials_in_island']} of {stats['n_trials']} starts stay {n_orbits} orbits")

# %% [markdown]
# ## Fig. 3: aphelion section near 964:1
#
# Each colour is one start that stays in the island (its 200 aphelia); grey: the
# aphelia of starts that leave it.  The dashed box marks the measured half-widths
# about the centre (cross), on each side separately.

# %%
fig, ax = plt.subplots(figsize=(6.4, 4.6))
cmap = matplotlib.colormaps["viridis"]
w_c = fig_data["omega_c"]
n_st = fig_data["theta_ap"].shape[0] - 1          # the last row is the centre's own orbit
stay_handles = []
for i in range(n_st):
    x, y = islands.wrap_pi(fig_data["theta_ap"][i]), fig_data["omega_ap"][i]
    if fig_data["in_island"][i]:
        stay_handles += ax.plot(x, y, ".", ms=2.0, color=cmap(i / max(1, n_st - 1)))
    else:
        ax.plot(x, y, ".", ms=1.2, color="0.7", zorder=0)
th_p, th_m = fig_data["theta_plus"], fig_data["theta_minus"]
om_p, om_m = fig_data["omega_plus"], fig_data["omega_minus"]
ax.plot([0], [w_c], "+", color="k", ms=10, mew=1.2)
ax.add_patch(Rectangle((-th_m, w_c - om_m), th_p + th_m, om_p + om_m,
                       fill=False, ls="--", lw=0.8, ec="tab:red"))
ax.set_xlim(-math.pi / 2, math.pi / 2)
ax.set_ylim(w_c - 2 * omega_spread, w_c + 2 * omega_spread)
ax.ticklabel_format(axis="y", useOffset=False)
ax.set_xlabel(r"$\theta_{\rm ap}$ mod $\pi$ (rad)")
ax.set_ylabel(r"$\omega_{\rm ap}$ ($n$)")
ax.set_title(f"964:1 island: {stats['trials_in_island']} of {n_st} starts stay "
             f"{n_orbits} orbits", fontsize=10)
dot = dict(ls="none", marker=".", ms=7)
handles = [tuple(Line2D([], [], color=h.get_color(), **dot) for h in stay_handles[::max(
               1, len(stay_handles) // 4)][:4]) or Line2D([], [], color=cmap(0.5), **dot),
           Line2D([], [], color="0.7", **dot),
           Line2D([], [], color="k", ls="none", marker="+", ms=10, mew=1.2),
           Rectangle((0, 0), 1, 1, fill=False, ls="--", lw=0.8, ec="tab:red")]
labels = ["stays in the island (one colour per start)", "leaves the island",
          rf"centre: $\theta_{{\rm ap}} = 0$, $\omega_c$ = {w_c:.4f} $n$",
          r"half-widths $\pm\Delta\theta$, $\pm\Delta\omega$ (bisection)"]
ax.legend(handles, labels, handler_map={tuple: HandlerTuple(ndivide=None)}, loc="upper right",
          fontsize=7.5, framealpha=0.85)
outputs.savefig(fig, SECTION, "fig3", mode, body=params)
plt.show()

# %% [markdown]
# ## Save

# %%
stats["wall_seconds"] = time.perf_counter() - t_start
print(paths.relative(outputs.save_results(SECTION, mode, stats, parameters=res["parameters"])))
