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
# # The equation of motion as ground truth (§2, beyond the paper)
#
# The paper's captures come from walks of an interpolated one-orbit map.  Here the
# equation of motion itself is walked, one direct integration per orbit (the Taylor
# kernel), with no map at all: the dynamics every map approximates.
#
# **The slow end.**  Walks started at spins in `zero_range` (−5 … +5 n): does the
# chaotic sea continue into retrograde spins, how far, and how often does a walk cross
# ω = 0?  The fast maps disagree about it: the B-spline map's walks of the paper's
# protocol never went below −0.012 n, the published map's reached −301.9 n
# (`results/paper/captures.json`, `omega_min_n`).
#
# **The sea.**  Walks from the paper's starts (the first `sea_walks` trials of the
# captures' master seed), the capture detector running along and never stopping them:
# the walks the paper's detector would declare captured, and whether they leave again.
#
# Walks are staged and checkpointed (a killed run resumes) and memoised by a hash of
# every input (`hy51lib.studies.ground_truth`); with `sea_walks = 0` the sea is not
# walked.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body ...
e = 0.9684
period_days = 1523.0925        # 4.17 yr
sigma = 0.2                    # (B - A)/C
a_au = 2.59
master_seed = 2006             # the captures' seeds
omega0_range = [0.0, 970.0]    # the paper's starts (n)
band_n = 2.0                   # the capture detector (paper): ±2 n band ...
rate_rad_per_day = 1e-4        # ... its centre's largest move per orbit
quiet_orbits = 200_000         # ... orbits in the band that make a capture
stickiness_quiets = [20_000, 200_000, 2_000_000]
zero_walks = 16                # walks from the slow end ...
zero_orbits = 200_000          # ... orbits each
zero_stage = 20_000            # ... checkpointed every
zero_range = [-5.0, 5.0]       # ... started in (n)
sea_walks = 32                 # walks from the paper's starts ...
sea_orbits = 625_000
sea_stage = 31_250            # ... checkpointed every
rtol = 1e-12                   # the Taylor kernel's tolerance
n_workers = 0                  # 0: all cores

# %%
from hy51lib.studies import ground_truth as study

params = study.validate(dict(
    mode=mode, name=name, e=e, period_days=period_days, sigma=sigma, a_au=a_au,
    master_seed=master_seed, omega0_range=omega0_range, band_n=band_n,
    rate_rad_per_day=rate_rad_per_day, quiet_orbits=quiet_orbits,
    stickiness_quiets=stickiness_quiets, zero_walks=zero_walks, zero_orbits=zero_orbits,
    zero_stage=zero_stage, zero_range=zero_range, sea_walks=sea_walks, sea_orbits=sea_orbits,
    sea_stage=sea_stage, rtol=rtol, n_workers=n_workers))

# %%
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from hy51lib.run import outputs

# %% [markdown]
# ## Compute (checkpointed, cached by a hash of every input)

# %%
res = study.compute(params)
stats = {k: res[k] for k in study.SAVED}

# %% [markdown]
# ## The slow end: how far retrograde, how often across ω = 0

# %%
z = stats["zero"]
if z is not None:
    q = res["zero_walks_data"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    k = np.arange(q["omega_min"].size)
    ax[0].vlines(k, q["omega_min"], q["omega_max"], color="tab:blue", label="range of ω over the walk")
    ax[0].axhline(0.0, color="0.5", lw=0.8, ls=":", label="ω = 0")
    ax[0].set_xlabel("walk")
    ax[0].set_ylabel("aphelion spin ω (units of n)")
    ax[0].legend(loc="upper right", fontsize=8)
    occ = q["occupancy"].sum(axis=0)
    edges = q["occupancy_edges"]
    ax[1].stairs(occ / max(occ.sum(), 1), edges, color="tab:blue", label="share of orbits")
    ax[1].set_xlim(min(-50.0, z["omega_min_n"] - 10), max(50.0, z["omega_max_n"] + 10))
    ax[1].set_xlabel("aphelion spin ω (units of n, 10 n bins)")
    ax[1].set_ylabel("share of all orbits")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    outputs.savefig(fig, study.SECTION, "slow_end", mode, body=params)
    plt.show()
    display(Markdown(
        f"{z['n_walks']} walks of {z['orbits'] // max(z['n_walks'], 1)} orbits from "
        f"{params['zero_range'][0]:g} … {params['zero_range'][1]:g} n: ω reached "
        f"{z['omega_min_n']:.2f} n (per walk, median {z['omega_min_median_n']:.2f} n) and "
        f"{z['omega_max_n']:.1f} n; {100 * z['walks_below_minus_1n']:.0f} % of the walks went "
        f"below −1 n, {100 * z['walks_below_minus_10n']:.0f} % below −10 n; "
        f"{100 * z['retrograde_fraction']:.2f} % of all orbits were retrograde; ω crossed 0 "
        f"{z['zero_crossings']} times ({z['zero_crossings_per_1e5_orbits']:.1f} per 1e5 orbits, "
        f"in {100 * z['walks_crossing_fraction']:.0f} % of the walks).  Cost: "
        f"{z['ms_per_orbit']:.3f} ms per orbit."))
    display(Markdown(
        f"Of the {z['prograde_walks']} walks started prograde none went lower than "
        f"{z['prograde_omega_min_n']:+.3f} n, and of the {z['retrograde_walks']} started "
        f"retrograde none higher than {z['retrograde_omega_max_n']:+.3f} n: "
        f"{100 * z['other_side_fraction']:.0f} % of the walks reached the other side by more "
        f"than {study.SIDE_MARGIN_N:g} n.  The crossings of ω = 0 are brief touches at the "
        f"slow end."))
v = stats["slow_end_verdict"]
if v is not None:
    maps_ = [k for k in ("bspline", "symplectic", "published") if f"{k}_crosses" in v]
    display(Markdown(
        f"**Which map is right about ω = 0** (rule: a map agrees when its walks of the "
        f"paper's protocol, all started prograde, reach below −{v['margin_n']:g} n exactly "
        f"when the ODE's prograde walks do): the ODE's prograde walks "
        f"{'do' if v['ode_prograde_crosses'] else 'do not'} cross; "
        + "; ".join(f"{k}: lowest spin {v[f'{k}_omega_min_n']:+.3f} n, "
                    f"{'crosses' if v[f'{k}_crosses'] else 'does not cross'}" for k in maps_)
        + f".  Agree with the ODE: {', '.join(v['agrees']) or 'none'}."))

# %% [markdown]
# ## The sea: what the paper's detector declares on the exact dynamics

# %%
s = stats["sea"]
if s is not None:
    display(Markdown("\n".join(
        [f"{s['n_walks']} walks, {s['orbits']:.3g} orbits in all (ω {s['omega_min_n']:.1f} … "
         f"{s['omega_max_n']:.1f} n, {s['ms_per_orbit']:.2f} ms per orbit):"] +
        [f"- a detector of {qo} quiet orbits declares {100 * f:.0f} % of the walks captured"
         + ("" if lf is None else f"; {100 * lf:.0f} % of those leave the band again")
         for qo, f, lf in zip(s["quiets"], s["declared_fraction"], s["declared_left_fraction"])])))
else:
    print("sea walks: not run (sea_walks = 0)")

# %%
outputs.save_results(study.SECTION, mode, stats,
                     parameters={k: v for k, v in params.items() if k != "mode"});
