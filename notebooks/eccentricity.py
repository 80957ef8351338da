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
# # How the sea and the stickiness scale with e (beyond the paper)
#
# The paper studies one body, 2006 HY51 at e = 0.9684.  Here its period and σ are kept
# and the eccentricity varies.  For each e the body's own table (its spin range and
# bands derived from its one-orbit kicks, `hy51lib.maps.grid`) carries the
# area-preserving map (exact above its seam, `hy51lib.maps.symplectic.seam_for`), and
# walks from starts in the body's sea run with the paper's capture detector along them,
# never stopped (`hy51lib.studies.eccentricity`):
#
# - how far the chaotic sea reaches (the one-orbit scan, and the walks themselves);
# - how sticky it is: the survival exponent γ of the quiet runs, with its interval;
# - what the detector would declare captured, and how much of it leaves again;
# - where the first stable regular resonances lie at the top of the sea.

# %% tags=["parameters"]
mode = "paper"
name = "2006 HY51"             # the body: its name ...
e = 0.9684                     # ... orbital eccentricity (replaced by each of e_values)
period_days = 1523.0925        # ... orbital period (days): 4.17 yr
sigma = 0.2                    # ... triaxiality (B - A)/C
a_au = 2.59                    # ... semi-major axis (au; labels only)
e_values = [0.9, 0.95, 0.9684, 0.98]
n_walks = 128                  # walks per eccentricity ...
n_orbits = 50_000_000          # ... of this many orbits each
master_seed = 2006
band_n = 2.0                   # the paper's capture detector: ±2 n band ...
rate_rad_per_day = 1e-4        # ... its centre's largest move per orbit
quiets = [20_000, 200_000, 2_000_000]   # detector thresholds compared (orbits)
fit_range = [100.0, 10_000_000.0]       # run lengths of the power-law fit (orbits)
bootstrap = 2000               # resamples of the exponent's interval
island_from = 0.8              # first regular islands: commensurate starts from ...
island_to = 1.0                # ... to this fraction of the sea's top
island_orbits = 64             # ... each followed this many orbits
n_workers = 0                  # 0: all cores

# %%
from hy51lib.studies import eccentricity as study

params = study.validate({name: globals()[name] for name in study.DEFAULTS})  # the cell above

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
# ## The sea, its stickiness and its first islands, against e

# %%
rows = stats["rows"]
es = np.array([r["e"] for r in rows])
fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
ax[0].fill_between(es, [r["sea_scan_n"][0] for r in rows], [r["sea_scan_n"][1] for r in rows],
                   color="tab:blue", alpha=0.25, label="sea by the one-orbit scan (kick ≥ 0.1 n)")
ax[0].plot(es, [r["omega_max_n"] for r in rows], "o-", color="tab:blue",
           label="highest spin of the walks")
ax[0].plot(es, [r["omega_min_n"] for r in rows], "s-", color="tab:purple",
           label="lowest spin of the walks")
for k, mk in (("aligned", "^"), ("sidewise", "v")):
    pts = [(r["e"], r["first_islands"][k]["omega_n"]) for r in rows if r["first_islands"][k]]
    if pts:
        ax[0].plot(*zip(*pts), mk, color="tab:green", ls="none",
                   label=f"lowest stable regular resonance, {k}")
ax[0].set_xlabel("eccentricity e")
ax[0].set_ylabel("aphelion spin ω (units of n)")
ax[0].legend(fontsize=7, loc="upper left")
g = np.array([r["exponent"] for r in rows])
ci = np.array([r["exponent_ci"] for r in rows])
ax[1].errorbar(es, g, yerr=[g - ci[:, 0], ci[:, 1] - g], fmt="o", color="tab:red", capsize=3,
               label="survival exponent γ of the quiet runs (95 % interval)")
ax[1].axhline(1.57, color="0.5", ls=":", lw=0.8,
              label="γ = 1.57 (Cristadoro & Ketzmerick 2008, asymptotic)")
ax[1].set_xlabel("eccentricity e")
ax[1].set_ylabel("γ (dimensionless)")
ax[1].legend(fontsize=7)
fig.tight_layout()
outputs.savefig(fig, study.SECTION, "scaling", mode, body=params)
plt.show()

# %%
lines = ["| e | table (n) | sea, scan (n) | walks reach (n) | γ (95 %) | declared captured "
         "(quiet runs of 2e4 / 2e5 / 2e6 orbits) | of those, leave again | lowest stable "
         "regular (aligned; sidewise) |", "|---|---|---|---|---|---|---|---|"]
for r in rows:
    dec = " / ".join(f"{100 * q['fraction_declared']:.0f} %" for q in r["per_quiet"])
    left = " / ".join("—" if q["fraction_left_again"] is None
                      else f"{100 * q['fraction_left_again']:.0f} %" for q in r["per_quiet"])
    isl = "; ".join("none" if r["first_islands"][k] is None else
                    f"{r['first_islands'][k]['omega_n']:g} n ({r['first_islands'][k]['commensurability']})"
                    for k in ("aligned", "sidewise"))
    lines.append(f"| {r['e']:g} | {r['table_range_n'][0]:.0f} … {r['table_range_n'][1]:.0f} | "
                 f"{r['sea_scan_n'][0]:.0f} … {r['sea_scan_n'][1]:.0f} | "
                 f"{r['omega_min_n']:.1f} … {r['omega_max_n']:.1f} | {r['exponent']:.2f} "
                 f"({r['exponent_ci'][0]:.2f}–{r['exponent_ci'][1]:.2f}) | {dec} | {left} | "
                 f"{isl} |")
display(Markdown("\n".join(lines)))

# %%
outputs.save_results(study.SECTION, mode, stats,
                     parameters={k: v for k, v in params.items() if k != "mode"})
print(f"{len(rows)} eccentricities, {stats['n_walks']} walks of {stats['n_orbits']:.3g} "
      f"orbits each, in {stats['wall_seconds']:.0f} s")
