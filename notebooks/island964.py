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
# (`hy51lib.planar`, DOP853 at 1e-12) through `hy51lib.islands`:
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
import math
import time

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from hy51lib import HY51, islands
from hy51lib.run import ensemble, store
from hy51lib.run import outputs, paths
from hy51lib.core.dop853 import INTEGRATOR_VERSION

SECTION = "island964"
P = paths.folders(mode)
t_start = time.perf_counter()
workers = n_workers or ensemble.default_workers()

# %% [markdown]
# ## Compute (cached on disk by a hash of every input)

# %%
key = dict(section=SECTION, n_trials=n_trials, n_orbits=n_orbits, seed=seed,
           theta_spread=theta_spread, omega_spread=omega_spread, omega_guess=omega_guess,
           omega_band=omega_band, steps=[step_theta, step_omega, step_kick],
           tols=[tol_theta, tol_omega, tol_kick], maxima=[max_theta, max_omega, max_kick],
           body=HY51, integrator=INTEGRATOR_VERSION, islands=islands.ISLANDS_VERSION)
AXES = [("theta", step_theta, tol_theta, max_theta), ("omega", step_omega, tol_omega, max_omega),
        ("kick", step_kick, tol_kick, max_kick), ("kick1", step_kick, tol_kick, max_kick)]


def compute():
    w0, c0 = time.perf_counter(), time.process_time()
    centre = islands.symmetric_center(0.0, omega_guess, HY51)
    isl = islands.Island("964:1", 0.0, centre["omega"], kind="regular",
                         orientation="aligned", omega_band=omega_band)
    # Fig. 3: seeded random starts near the centre, plus the centre itself (last).
    starts = []
    for i in range(n_trials):
        rng = ensemble.trial_rng(seed, i)
        starts.append(dict(theta0=float(rng.uniform(-theta_spread, theta_spread)),
                           omega0=float(isl.omega_c + rng.uniform(-omega_spread, omega_spread)),
                           n_orbits=n_orbits, island=isl))
    starts.append(dict(theta0=0.0, omega0=isl.omega_c, n_orbits=n_orbits, island=isl))
    sections = ensemble.run_tasks(islands.section_task, starts, n_workers=workers,
                                  desc="Fig. 3 sections")
    sides = [dict(island=isl, axis=a, sign=s, step=st, tol=tol, max_distance=mx,
                  n_orbits=n_orbits) for a, st, tol, mx in AXES for s in (+1, -1)]
    bounds = ensemble.run_tasks(islands.measure_side, sides, n_workers=workers, batch_size=1,
                                desc="bisections")
    # (+ about 40 orbits of the centre search)
    orbits = sum(s["orbits"] for s in sections) + sum(b["orbits"] for b in bounds) + 40
    out = dict(center_omega=centre["omega"], center_trace=centre["trace"],
               center_theta_peri=centre["theta_peri"],
               theta0=np.array([s["theta0"] for s in starts]),
               omega0=np.array([s["omega0"] for s in starts]),
               theta_ap=np.array([s["theta_ap"] for s in sections]),
               omega_ap=np.array([s["omega_ap"] for s in sections]),
               labels=np.array([s["label"] for s in sections]),
               comms=np.array([str(s["commensurability"]) for s in sections]),
               in_island=np.array([s["in_island"] for s in sections]),
               side_axis=np.array([b["axis"] for b in bounds]),
               side_sign=np.array([b["sign"] for b in bounds]),
               side_inside=np.array([b["inside"] for b in bounds]),
               side_outside=np.array([np.nan if b["outside"] is None else b["outside"]
                                      for b in bounds]),
               side_found=np.array([b["found"] for b in bounds]),
               side_evals=np.array([b["n_evals"] for b in bounds]),
               orbits=orbits, wall_seconds=time.perf_counter() - w0,
               cpu_seconds=time.process_time() - c0)
    return out


data = store.memo(P["cache"], SECTION, key, compute)
w_c = float(data["center_omega"])
print(f"centre: omega = {w_c:.9f} n, trace = {float(data['center_trace']):.4f}")

# %% [markdown]
# ## Half-widths and escape kicks

# %%
side = {}
for a, s, lo, hi, f, n in zip(data["side_axis"], data["side_sign"], data["side_inside"],
                              data["side_outside"], data["side_found"], data["side_evals"]):
    side[(str(a), int(s))] = dict(inside=float(lo), outside=None if np.isnan(hi) else float(hi),
                                  value=0.5 * (lo + hi) if f else float("nan"),
                                  tolerance=float(hi - lo) if f else float("inf"),
                                  found=bool(f), n_evals=int(n))


def half(axis):
    p, m = side[(axis, 1)], side[(axis, -1)]
    return (p["value"], m["value"], 0.5 * (p["value"] + m["value"]),
            max(p["tolerance"], m["tolerance"]))


th_p, th_m, hw_th, tol_th = half("theta")
om_p, om_m, hw_om, tol_om = half("omega")
k_p, k_m, _, tol_k = half("kick")
k1_p, k1_m, _, tol_k1 = half("kick1")
centre_label = f"{data['labels'][-1]} {data['comms'][-1]}"
print(f"theta half-width: +{th_p:.4f} / -{th_m:.4f} rad (mean {hw_th:.4f}, "
      f"bracket <= {tol_th:.1e})")
print(f"omega half-width: +{om_p:.4f} / -{om_m:.4f} n (mean {hw_om:.4f}, bracket <= {tol_om:.1e})")
print(f"escape kick (every perihelion): +{k_p:.4f} / -{k_m:.4f} n per orbit")
print(f"escape kick (first perihelion only): +{k1_p:.4f} / -{k1_m:.4f} n")
print("centre orbit:", centre_label)

# %% [markdown]
# ## Fig. 3: aphelion section near 964:1
# Each colour is one start (200 aphelia); grey: starts that leave the island. The box
# marks the measured half-widths about the centre (cross).

# %%
fig, ax = plt.subplots(figsize=(6.4, 4.6))
cmap = matplotlib.colormaps["viridis"]
n_st = data["theta_ap"].shape[0]
for i in range(n_st - 1):
    x = islands.wrap_pi(data["theta_ap"][i])
    y = data["omega_ap"][i]
    if data["in_island"][i]:
        ax.plot(x, y, ".", ms=2.0, color=cmap(i / max(1, n_st - 2)))
    else:
        ax.plot(x, y, ".", ms=1.2, color="0.7", zorder=0)
ax.plot([0], [w_c], "+", color="k", ms=10, mew=1.2)
ax.add_patch(matplotlib.patches.Rectangle((-th_m, w_c - om_m), th_p + th_m, om_p + om_m,
                                          fill=False, ls="--", lw=0.8, ec="tab:red"))
ax.set_xlim(-math.pi / 2, math.pi / 2)
ax.set_ylim(w_c - 2 * omega_spread, w_c + 2 * omega_spread)
ax.set_xlabel(r"$\theta_{\rm ap}$ mod $\pi$ (rad)")
ax.set_ylabel(r"$\omega_{\rm ap}/n$")
ax.set_title(f"964:1 island: {int(data['in_island'][:-1].sum())} of {n_st - 1} starts stay "
             f"{n_orbits} orbits", fontsize=10)
outputs.savefig(fig, SECTION, "fig3", mode)

# %% [markdown]
# ## Statistics

# %%
orbits = int(data["orbits"])
stats = {
    "center_omega_n": w_c,
    "center_theta_rad": 0.0,
    "center_trace": float(data["center_trace"]),
    "center_elliptic": abs(float(data["center_trace"])) < 2,
    "kind": str(data["labels"][-1]),
    "commensurability": str(data["comms"][-1]),
    "half_width_theta_rad": hw_th,
    "half_width_omega_n": hw_om,
    "half_width_theta_plus_rad": th_p,
    "half_width_theta_minus_rad": th_m,
    "half_width_omega_plus_n": om_p,
    "half_width_omega_minus_n": om_m,
    "bisection_tolerance": {"theta_rad": tol_theta, "omega_n": tol_omega,
                            "kick_n_per_orbit": tol_kick},
    "bracket_width": {"theta_rad": tol_th, "omega_n": tol_om, "kick_n_per_orbit": tol_k,
                      "single_kick_n": tol_k1},
    "escape_kick_n_per_orbit": min(k_p, k_m),
    "escape_kick_plus_n_per_orbit": k_p,
    "escape_kick_minus_n_per_orbit": k_m,
    "escape_single_kick_n": min(k1_p, k1_m),
    "escape_single_kick_plus_n": k1_p,
    "escape_single_kick_minus_n": k1_m,
    "boundaries": {f"{a}{'+' if s > 0 else '-'}": v for (a, s), v in side.items()},
    "stays_definition": ("for n_orbits aphelia |theta_k - theta_c - 2 pi 964 k| < pi/2 and "
                         f"|omega_k - omega_c| <= {omega_band} n, and classify() gives "
                         "'regular aligned' 964:1 (kick tests: 'regular' 964:1)"),
    "n_trials": int(n_trials),
    "n_orbits": int(n_orbits),
    "trials_in_island": int(data["in_island"][:-1].sum()),
    "trial_labels": [f"{a} {b}" for a, b in zip(data["labels"][:-1], data["comms"][:-1])],
    "orbits_integrated": orbits,
    "compute_wall_seconds": float(data["wall_seconds"]),
    "compute_cpu_seconds": float(data["cpu_seconds"]),
    "ms_per_orbit": 1e3 * float(data["cpu_seconds"]) / orbits,
    "workers": workers,
}
stats

# %%
stats["wall_seconds"] = time.perf_counter() - t_start
outputs.save_results(SECTION, mode, stats,
                    parameters=dict(n_trials=n_trials, n_orbits=n_orbits, seed=seed,
                                    theta_spread=theta_spread, omega_spread=omega_spread,
                                    omega_guess=omega_guess, omega_band=omega_band,
                                    step_theta=step_theta, step_omega=step_omega,
                                    step_kick=step_kick, tol_theta=tol_theta,
                                    tol_omega=tol_omega, tol_kick=tol_kick,
                                    max_theta=max_theta, max_omega=max_omega,
                                    max_kick=max_kick))
