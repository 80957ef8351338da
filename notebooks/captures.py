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
# # Long-term simulations of rotation: captures (paper §2, Figs. 1–2)
#
# The paper's §2 follows the planar spin of 2006 HY51 (e = 0.9684, σ = (B−A)/C = 0.2)
# for 512 random trials of 2.5·10⁸ orbits each, longer than a gigayear, with the *fast
# tuple map*: one orbit, aphelion to aphelion, is replaced by two smooth functions of
# the aphelion spin ω and of the free perihelion phase φ = (θ_ap + ω T/2) mod π,
# tabulated once by direct integration,
#
#     dω(ω, φ) = ω(+T/2) − ω(−T/2),   δφ(ω, φ) = θ(+T/2) − θ(−T/2) − T (ω(−T/2) + ω(+T/2))/2,
#
# and iterated as ω' = ω + dω, θ' = θ + (ω + ω')T/2 + δφ.  The paper reports that the
# chaotic aphelion spin wanders between ≈ 12 n and ≈ 1100 n, far below break-up; that
# all 512 trials ended in an equilibrium state — a *resonance*, in which the aphelion
# spin stays in a narrow range despite the perihelion impulses — with 25 % captured
# within 2.5·10⁶ orbits and 50 % within 6.5·10⁶; that the end states are quantized, the
# lowest high-spin one ≈ 963.5 n (1927:2), apart from a few trials stuck at the low end
# of ω; and (§3–4) that about two thirds are *regular* resonances, 90 % of those
# captured within 1.1·10⁷ orbits, median 3.4·10⁶.  Fig. 1 is a segment of one walk,
# chaotic then captured; Fig. 2 the histogram of the regular end states.
#
# **Computed here** (nothing is typed in from the paper):
#
# 1. the table (`hy51lib.tables`): dω and δφ by direct integration (`planar.one_orbit`)
#    on a banded (ω, φ) grid, interpolated by C² cubic B-splines periodic in φ; its
#    fidelity against fresh direct integrations at random off-grid points, and a
#    convergence study (error and capture statistics against grid size);
# 2. the ensemble (`hy51lib.fastmap`): N trials from θ0 uniform in [0, π), ω0 uniform
#    in [0, 970] n, seeded per trial from one master seed, walked until captured, or
#    until `max_orbits`, or until the walk leaves the table (it never extrapolates).
#    The detector is the published one (`model_orbit` in the authors' Julia notebook,
#    github.com/agoldin/2006HY51): a ±2 n band around a centre that, while the spin is
#    outside the band, steps toward it by 1e-4 rad/d per orbit; captured after
#    200 000 consecutive orbits inside; capture time = start of that quiet run;
# 3. the census of end states: the classifier (`hy51lib.classify`) names each captured
#    state from its last K map states — regular (aligned/sidewise, κ:1 or κ:2),
#    switching, jumping — and low-spin stalls are counted apart; each end state is
#    then *confirmed* by a direct integration of 200 orbits from it, and the map is
#    continued from it for `continue_orbits` more orbits to see whether it escapes;
# 4. Figs. 1 and 2, the impulse surface and the survival curve.
#
# A caveat the numbers below bear on: the exact aphelion map of this Hamiltonian
# problem preserves area in (θ, ω), so a chaotic orbit can stick to an island for a
# long time but cannot enter it; an *interpolated* map preserves area only to the
# accuracy of its derivatives.  We therefore report the area-preservation error
# (det J − 1 of the tabulated map) beside the capture statistics of each grid.

# %% tags=["parameters"]
mode = "paper"
n_trials = 512                  # random-walk trials
max_orbits = 250_000_000        # orbits per trial at most
sigma = 0.2                     # triaxiality (B - A)/C
master_seed = 2006              # per-trial seeds: ensemble.trial_rng(master_seed, i)
omega0_range = [0.0, 970.0]     # initial aphelion spin, uniform (units of n)
band_n = 2.0                    # capture detector: half-width of the band (n)
rate_rad_per_day = 1e-4         # ... largest move of its centre per orbit (rad/d)
quiet_orbits = 200_000          # ... orbits inside the band that make a capture
keep = 2000                     # last map states kept per trial for the classifier
group_size = 32                 # trials per task (checkpointed as they finish)
lanes = 8                       # walks interleaved per core
confirm_orbits = 200            # direct-integration orbits confirming each end state
confirm_margin_n = 0.05         # ... allowed beyond the map's ω range (n), or 50 % of it
continue_orbits = 10_000_000    # map orbits after capture: does the state escape its band?
low_end_max_n = 100.0           # a captured state below this spin is a low-end stall (n)
low_end_runs = 4                # direct integrations of the slow end (§3b) ...
low_end_orbits = 20_000         # ... of this many orbits each
classify_theta_concentration = 0.5  # classifier: least R of θ_ap mod π (0.5: libration <~ 0.6 rad)
fidelity_points = 500           # random off-grid points (and as many again above 800 n)
fidelity_range = [15.0, 1090.0] # the walked range of the fidelity test (n)
convergence_trials = 128        # trials per coarser grid of the convergence study
convergence_max_orbits = 50_000_000  # orbits per trial there (the main ensemble, cut here, is the reference)
# coarser grids: (k_omega per band, k_phi per band), subsampled from the table
convergence_levels = [[[2, 2, 2, 2], [1, 1, 1, 1]],
                      [[1, 1, 1, 1], [2, 2, 2, 2]],
                      [[2, 2, 2, 2], [2, 2, 2, 2]],
                      [[2, 4, 4, 4], [2, 2, 2, 2]]]
bootstrap = 2000                # resamples for the 95 % intervals
n_workers = 0                   # 0: all cores

# %%
import math
import time
from concurrent.futures import ThreadPoolExecutor

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from hy51lib import HY51, classify, fastmap, planar, tables
from hy51lib.run import ensemble, store
from hy51lib.run import outputs, paths
from hy51lib.core.dop853 import INTEGRATOR_VERSION

SECTION = "captures"
P = paths.folders(mode)
t_start = time.perf_counter()
workers = n_workers or ensemble.default_workers()
body = HY51.replace(sigma=sigma)
detector = fastmap.CaptureDetector(band_n=band_n, rate_rad_per_day=rate_rad_per_day,
                                   quiet_orbits=quiet_orbits)
print(body, f"\ndetector centre rate = {detector.rate_n(body):.6f} n per orbit")

# %% [markdown]
# ## 1. The table
#
# Built once by direct integration (cached in `.cache/<mode>/tables/` under a hash of
# the body, grid, tolerance and integrator version; interrupted builds resume).  The
# grid is banded in ω because dω changes character along it: retrograde and slow spins
# (|ω| ≲ 20 n, where rotation no longer averages the weak torque near aphelion and dω
# has structure on 0.1 n scales), the chaotic bulk (dω up to ≈ 96 n, many harmonics of
# 2φ), and high spin (nearly sin 2φ with a ≈ 1 n ripple in ω).

# %%
t0 = time.perf_counter()
table = tables.load_or_build(body, mode, n_workers=workers)
table_seconds = time.perf_counter() - t0
info = dict(table.info)
print(table)
print({k: info.get(k) for k in ("build_seconds", "workers", "n_orbits", "ms_per_orbit_core")})

# %% [markdown]
# ### The impulse surface dω(φ, ω)
# (symmetric-log colour scale: the impulse spans four orders of magnitude.)

# %%
wg = np.linspace(max(table.omega_min, -20.0), min(table.omega_max, 1150.0), 700)
pg = np.linspace(0, math.pi, 181)
W, PH = np.meshgrid(wg, pg, indexing="ij")
DW, _ = table.evaluate(W, PH)
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.4, 1]})
im = axes[0].pcolormesh(pg, wg, DW, shading="auto", cmap="RdBu_r",
                        norm=matplotlib.colors.SymLogNorm(linthresh=1e-2, vmin=-100, vmax=100))
fig.colorbar(im, ax=axes[0], label=r"$d\omega$ / n")
axes[0].set_xlabel(r"$\varphi$ (rad)")
axes[0].set_ylabel(r"$\omega_{ap}$ / n")
for w0 in (14.0, 50.0, 200.0, 500.0, 964.0):
    d, _ = table.evaluate(np.full(pg.size, w0), pg)
    axes[1].plot(pg, d / max(np.abs(d).max(), 1e-12), label=f"{w0:g} n (max |dω| {np.abs(d).max():.3g} n)")
axes[1].set_xlabel(r"$\varphi$ (rad)")
axes[1].set_ylabel(r"$d\omega$ / max$|d\omega|$")
axes[1].legend(fontsize=7)
fig.tight_layout()
outputs.savefig(fig, SECTION, "impulse", mode)

# %% [markdown]
# ### Fidelity: the interpolated dω against fresh direct integrations
# `fidelity_points` random points uniform over the walked range and as many above
# 800 n; requirements: RMS ≤ 1e-4 n above 800 n, and RMS ≤ 1e-3 × RMS(dω) overall.

# %%
fkey = dict(kind="fidelity", table=table.key(), n=fidelity_points, range=fidelity_range,
            seed=12345)
fid = store.memo(P["cache"], "captures-fidelity", fkey,
                 lambda: tables.fidelity(table, fidelity_points, tuple(fidelity_range),
                                         seed=12345, n_workers=workers))
fid_stats = {k: float(fid[k]) for k in ("rms_n", "max_n", "rms_high_n", "max_high_n",
                                        "rms_dw_n", "relative_rms", "dphi_rms_rad",
                                        "dphi_max_rad", "dphi_rms_high_rad")}
fid_stats

# %%
err = fid["dw_table"] - fid["dw_direct"]
fig, ax = plt.subplots(figsize=(7, 3.4))
ax.semilogy(fid["omega"], np.abs(err) + 1e-16, ".", ms=3)
ax.axhline(1e-4, color="0.5", ls="--", lw=0.8)
ax.set_xlabel(r"$\omega_{ap}$ / n")
ax.set_ylabel(r"|table − direct| in $d\omega$ (n)")
ax.set_title(f"RMS {fid_stats['rms_n']:.2g} n overall ({fid_stats['relative_rms']:.1e} of RMS dω), "
             f"{fid_stats['rms_high_n']:.2g} n above 800 n", fontsize=9)
fig.tight_layout()
outputs.savefig(fig, SECTION, "fidelity", mode)

# %% [markdown]
# ## 2. The ensemble
# Every trial is independent; trials run in groups through `ensemble.run_tasks`
# (threads, the kernel releases the GIL), each finished group checkpointed.

# %%
def pack(results):
    """Ensemble results (list of dicts) as arrays (for the cache)."""
    n = len(results)
    K = keep + 1
    out = {k: np.array([r[k] for r in results]) for k in
           ("trial", "theta0", "omega0", "theta", "omega", "n_orbits", "omega_min", "omega_max")}
    out["reason"] = np.array([r["reason"] for r in results])
    out["capture_orbit"] = np.array([-1 if r["capture_orbit"] is None else r["capture_orbit"]
                                     for r in results], dtype=np.int64)
    lt = np.full((n, K), np.nan)
    lw = np.full((n, K), np.nan)
    for i, r in enumerate(results):
        m = r["last_theta"].size
        lt[i, :m] = r["last_theta"]
        lw[i, :m] = r["last_omega"]
    out["last_theta"] = lt
    out["last_omega"] = lw
    return out


def run(tab, n, name, orbits=max_orbits):
    key = dict(kind="ensemble", table=tab.key(), n=n, max_orbits=orbits, seed=master_seed,
               detector=detector, keep=keep, omega0_range=omega0_range, group=group_size)

    def compute():
        t0, c0 = time.perf_counter(), time.process_time()
        res = fastmap.run_ensemble(tab, n, orbits, master_seed, detector=detector,
                                   keep=keep, omega_range=tuple(omega0_range),
                                   n_workers=workers, group_size=group_size, lanes=lanes,
                                   checkpoint_dir=P["cache"] / "captures-checkpoints")
        out = pack(res)
        out["seconds"] = time.perf_counter() - t0
        out["cpu_seconds"] = time.process_time() - c0   # all threads of this process
        out["workers"] = workers
        return out

    return store.memo(P["cache"], name, key, compute)


ens = run(table, n_trials, "captures-ensemble")
reason = ens["reason"]
captured = reason == "captured"
onset = np.where(captured, ens["capture_orbit"], np.inf).astype(float)
orbits_run = int(ens["n_orbits"].sum())
ens_seconds = float(ens["seconds"])
ns_per_orbit_core = 1e9 * float(ens["cpu_seconds"]) / orbits_run
ns_per_orbit_core_wall = 1e9 * ens_seconds * int(ens["workers"]) / orbits_run
print({r: int(np.sum(reason == r)) for r in np.unique(reason)},
      f"\n{orbits_run:.3e} orbits in {ens_seconds:.1f} s on {int(ens['workers'])} workers:"
      f" {ns_per_orbit_core:.1f} ns per orbit per core (CPU time), "
      f"{ns_per_orbit_core_wall:.1f} (wall × workers)")

# %% [markdown]
# ## 3. Census of the end states
# Each captured state is named from its last K = `keep` map states (unwrapped θ_ap,
# ω_ap) by `classify.classify`; a state below `low_end_max_n` is a *low-end stall*
# (the slow region near ω ≈ 0, where the impulses are tiny), whatever the classifier
# says; a captured state the classifier cannot name (its mean spin is no p/q with
# q ≤ 8, or θ_ap does not cluster) is *unclassified*.
#
# Confirmation: a direct integration of `confirm_orbits` orbits from the map's final
# state (`planar.aphelion_section`).  A named state is *confirmed* when the aphelion
# spin stays within the map's last-K range widened by max(`confirm_margin_n`, 50 % of
# the range) **and** the classifier names the direct integration the same (kind and
# commensurability; low-end stalls: the band only).  Unclassified states are not
# counted as confirmed.  Escape: the map continued for `continue_orbits` orbits from
# the final state; *escaped* when ω leaves ±`band_n` of the end state's mean.

# %%
def census_of(e):
    rows = []
    for i in range(e["trial"].size):
        if e["reason"][i] != "captured":
            rows.append(None)
            continue
        th = e["last_theta"][i]
        om = e["last_omega"][i]
        ok = np.isfinite(th)
        c = classify.classify(th[ok], om[ok], theta_concentration=classify_theta_concentration)
        low = float(np.mean(om[ok])) < low_end_max_n
        rows.append({"kind": "low_end" if low else c.kind, "classified": c.kind,
                     "orientation": c.orientation, "commensurability": c.commensurability,
                     "order": c.order, "omega_mean": c.omega_mean, "omega_spread": c.omega_spread,
                     "mean_spin": c.mean_spin_n, "label": "low-end stall" if low else c.label})
    return rows


census = census_of(ens)


def confirm(i):
    om_map = ens["last_omega"][i][np.isfinite(ens["last_omega"][i])]
    lo, hi = float(om_map.min()), float(om_map.max())
    m = max(confirm_margin_n, 0.5 * (hi - lo))
    th, om = planar.aphelion_section(float(ens["theta"][i]), float(ens["omega"][i]),
                                     confirm_orbits, body)
    inside = bool(np.all((om >= lo - m) & (om <= hi + m)))
    c = classify.classify(th, om, theta_concentration=classify_theta_concentration)
    same = (c.kind == census[i]["classified"] and c.commensurability == census[i]["commensurability"])
    k = census[i]["kind"]
    confirmed = inside and (k == "low_end" or (k != "chaotic" and same))
    return {"confirmed": confirmed, "inside": inside, "same_class": same, "ode_lo": float(om.min()),
            "ode_hi": float(om.max()), "map_lo": lo, "map_hi": hi, "ode_label": c.label,
            "ode_comm": c.commensurability or ""}


cap_idx = np.nonzero(captured)[0]
ckey = dict(kind="confirm", ensemble=store.stable_hash(ens["omega"]), n=int(cap_idx.size),
            orbits=confirm_orbits, margin=confirm_margin_n, body=body,
            integrator=INTEGRATOR_VERSION, theta_concentration=classify_theta_concentration,
            rule=4)


def compute_confirm():
    t0 = time.perf_counter()
    with ThreadPoolExecutor(workers) as ex:
        rows = list(ex.map(confirm, cap_idx))
    out = ({k: np.array([r[k] for r in rows]) for k in rows[0]} if rows else
           {k: np.zeros(0, bool) for k in ("confirmed", "inside", "same_class")})
    out["seconds"] = time.perf_counter() - t0
    return out


conf = store.memo(P["cache"], "captures-confirm", ckey, compute_confirm)
kind = np.array([r["kind"] if r else "none" for r in census])


def compute_escape():
    t0 = time.perf_counter()
    if cap_idx.size == 0:
        return {"escaped": np.zeros(0, bool), "excursion": np.zeros(0),
                "left_table": np.zeros(0, bool), "seconds": 0.0}
    centre = np.array([np.nanmean(ens["last_omega"][i]) for i in cap_idx])
    res = fastmap.walk_many(table, ens["theta"][cap_idx], ens["omega"][cap_idx], continue_orbits,
                            fastmap.CaptureDetector(quiet_orbits=10**15), keep=4, lanes=lanes)
    lo = np.array([r.omega_min for r in res])
    hi = np.array([r.omega_max for r in res])
    return {"escaped": (hi - centre > band_n) | (centre - lo > band_n),
            "excursion": np.maximum(hi - centre, centre - lo),
            "left_table": np.array([r.reason == "left_table" for r in res]),
            "seconds": time.perf_counter() - t0}


ekey = dict(kind="escape", table=table.key(), ensemble=store.stable_hash(ens["omega"]),
            orbits=continue_orbits, band=band_n, version=2)
esc = store.memo(P["cache"], "captures-escape", ekey, compute_escape)
print({k: int(np.sum(kind == k)) for k in np.unique(kind)})
print("confirmed by direct integration:", int(np.sum(conf["confirmed"])), "of", cap_idx.size,
      "| escaped within", continue_orbits, "more map orbits:", int(np.sum(esc["escaped"])))

# %%
import collections
labels = collections.Counter((r["label"], r["commensurability"]) for r in census if r)
for (lab, com), cnt in sorted(labels.items(), key=lambda kv: -kv[1])[:25]:
    print(f"{cnt:4d}  {lab:22s} {com}")

# %% [markdown]
# ### 3b. The slow end by direct integration
# `low_end_runs` direct integrations (`planar.aphelion_section`) of `low_end_orbits`
# orbits from θ uniform, ω uniform in 12–14 n (the paper's lower bound of the chaotic
# range): how low does the aphelion spin go, and how much time is spent below 2 n?

# %%
lkey = dict(kind="lowend", runs=low_end_runs, orbits=low_end_orbits, body=body,
            integrator=INTEGRATOR_VERSION, seed=777)


def compute_low():
    rng_l = np.random.default_rng(777)
    starts = [(rng_l.uniform(0, math.pi), rng_l.uniform(12.0, 14.0)) for _ in range(low_end_runs)]
    with ThreadPoolExecutor(workers) as ex:
        oms = list(ex.map(lambda s: planar.aphelion_section(s[0], s[1], low_end_orbits, body)[1],
                          starts))
    return {"omega_min": np.array([o.min() for o in oms]),
            "frac_below_2": np.array([np.mean(o < 2.0) for o in oms]),
            "frac_below_12": np.array([np.mean(o < 12.0) for o in oms])}


low = store.memo(P["cache"], "captures-lowend", lkey, compute_low)
print("direct integration from 12-14 n: min ω", np.round(low["omega_min"], 3),
      "| fraction of orbits below 2 n", np.round(low["frac_below_2"], 4))

# %% [markdown]
# ## 4. Statistics
# Capture time = the orbit at which the quiet run that ended in capture began.
# Quantiles count uncaptured trials as later than `max_orbits` (a quantile that falls
# among them is undefined); the 95 % intervals are percentile bootstraps over trials.

# %%
rng_b = np.random.default_rng(1)


def quantile(x, q):
    v = float(np.quantile(x, q, method="inverted_cdf"))
    return v if math.isfinite(v) else None


def boot(x, q):
    if x.size == 0:
        return [None, None]
    vals = np.array([np.quantile(x[rng_b.integers(0, x.size, x.size)], q, method="inverted_cdf")
                     for _ in range(bootstrap)])
    lo, hi = np.quantile(vals, [0.025, 0.975], method="inverted_cdf")
    return [float(lo) if math.isfinite(lo) else None, float(hi) if math.isfinite(hi) else None]


is_reg = kind == "regular"
reg_on = onset[is_reg]
reg_states = np.array([r["omega_mean"] for r in census if r and r["kind"] == "regular"])
reg_comm = [r["commensurability"] for r in census if r and r["kind"] == "regular"]
low_states = np.array([r["omega_mean"] for r in census if r and r["kind"] == "low_end"])
stats = {
    "n_trials": int(n_trials),
    "max_orbits": float(max_orbits),
    "sigma": float(sigma),
    "fraction_captured": float(np.mean(captured)),
    "fraction_left_table": float(np.mean(reason == "left_table")),
    "fraction_max_orbits": float(np.mean(reason == "max_orbits")),
}
for q, name in ((0.25, "q25"), (0.5, "q50"), (0.9, "q90")):
    stats[f"capture_orbits_{name}"] = quantile(onset, q)
    stats[f"capture_orbits_{name}_ci"] = boot(onset, q)
stats.update({
    "regular_fraction": float(np.mean(is_reg)),
    "regular_capture_orbits_q90": quantile(reg_on, 0.9) if reg_on.size else None,
    "regular_capture_orbits_q90_ci": boot(reg_on, 0.9),
    "regular_capture_orbits_median": quantile(reg_on, 0.5) if reg_on.size else None,
    "regular_capture_orbits_median_ci": boot(reg_on, 0.5),
    "switching_fraction": float(np.mean(kind == "switching")),
    "jumping_fraction": float(np.mean(kind == "jumping")),
    "unclassified_fraction": float(np.mean(kind == "chaotic")),
    "low_end_fraction": float(np.mean(kind == "low_end")),
    "regular_kappa1_fraction": float(np.mean([r["order"] == 1 for r in census if r and r["kind"] == "regular"])) if reg_states.size else None,
    "regular_aligned_fraction": float(np.mean([r["orientation"] == "aligned" for r in census if r and r["kind"] == "regular"])) if reg_states.size else None,
})
if reg_states.size:
    j = int(np.argmin(reg_states))
    stats["lowest_regular_state_n"] = float(reg_states[j])
    stats["lowest_regular_commensurability"] = reg_comm[j]
    stats["highest_regular_state_n"] = float(reg_states.max())
else:
    stats["lowest_regular_state_n"] = None
    stats["lowest_regular_commensurability"] = None
stats["low_end_state_n"] = float(np.median(low_states)) if low_states.size else None
stats["omega_min_n"] = float(ens["omega_min"].min())
stats["omega_max_n"] = float(ens["omega_max"].max())
stats["omega_min_trial_median_n"] = float(np.median(ens["omega_min"]))
stats["direct_low_end_omega_min_n"] = float(np.min(low["omega_min"]))
stats["direct_low_end_fraction_below_2n"] = float(np.mean(low["frac_below_2"]))
stats["omega_max_trial_median_n"] = float(np.median(ens["omega_max"]))
n_cap = max(int(np.sum(captured)), 1)
stats["regular_fraction_of_captured"] = float(np.sum(is_reg) / n_cap)
stats["named_fraction_of_captured"] = float(np.sum(np.isin(kind, ["regular", "switching", "jumping"])) / n_cap)
# Final aphelion states of the captured walks, for the atlas's cross-check.
stats["end_states"] = {"theta_ap_rad": [float(x) for x in np.mod(ens["theta"][cap_idx], math.pi)],
                       "omega_ap_n": [float(x) for x in ens["omega"][cap_idx]]}
stats["ode_confirmed_fraction"] = float(np.mean(conf["confirmed"])) if cap_idx.size else None
stats["ode_in_band_fraction"] = float(np.mean(conf["inside"])) if cap_idx.size else None
stats["ode_same_class_fraction"] = float(np.mean(conf["same_class"])) if cap_idx.size else None
named = np.array([kind[i] not in ("chaotic",) for i in cap_idx], dtype=bool)
stats["ode_confirmed_fraction_of_named"] = (float(np.mean(conf["confirmed"][named]))
                                            if named.any() else None)
stats["escaped_after_capture_fraction"] = float(np.mean(esc["escaped"])) if cap_idx.size else None
cap_kind = kind[cap_idx]
stats["escaped_after_capture_by_kind"] = {
    k: [int(np.sum(esc["escaped"][cap_kind == k])), int(np.sum(cap_kind == k))]
    for k in ("regular", "switching", "jumping", "chaotic", "low_end") if np.any(cap_kind == k)}
stats["continue_orbits"] = float(continue_orbits)
stats.update({"table_rms_error_high_n": fid_stats["rms_high_n"],
              "table_max_error_high_n": fid_stats["max_high_n"],
              "table_rms_error_n": fid_stats["rms_n"], "table_max_error_n": fid_stats["max_n"],
              "table_relative_rms_error": fid_stats["relative_rms"],
              "table_dphi_rms_error_rad": fid_stats["dphi_rms_rad"],
              "table_build_seconds": info.get("build_seconds"),
              "table_ms_per_orbit_core": info.get("ms_per_orbit_core"),
              "table_n_orbits": int(table.spec.n_points),
              "ensemble_seconds": ens_seconds, "ns_per_orbit_core": ns_per_orbit_core,
              "ns_per_orbit_core_wall": ns_per_orbit_core_wall,
              "orbits_simulated": float(orbits_run)})
{k: v for k, v in stats.items() if not k.endswith("_ci")}

# %% [markdown]
# ### Survival: the fraction of trials not yet captured

# %%
grid = np.logspace(4, math.log10(max_orbits), 300)
fig, ax = plt.subplots(figsize=(6.5, 3.8))
ax.semilogx(grid, [np.mean(onset > g) for g in grid], label=f"all trials ({n_trials})")
if reg_on.size:
    ax.semilogx(grid, [np.mean(reg_on > g) for g in grid], label=f"of the {reg_on.size} regular resonances")
for q in (0.25, 0.5):
    v = stats[f"capture_orbits_q{int(q * 100)}"]
    if v:
        ax.axvline(v, color="0.6", lw=0.7, ls=":")
ax.set_xlabel("orbits")
ax.set_ylabel("fraction not captured")
ax.set_ylim(0, 1.02)
ax.legend()
fig.tight_layout()
outputs.savefig(fig, SECTION, "survival", mode)

# %% [markdown]
# ## Fig. 1: one walk, chaotic then captured
# The example is the regular capture whose capture time is nearest the median of the
# regular captures (a rule, not a pick).  It is replayed from its initial state with
# `fastmap.iterate` — the same kernel as the walker, so the replay reproduces the
# stored final state bit for bit (checked below).

# %%
if reg_on.size:
    cand = np.nonzero(is_reg)[0]
    ex = int(cand[np.argmin(np.abs(onset[cand] - np.median(reg_on)))])
elif cap_idx.size:
    ex = int(cap_idx[np.argmin(np.abs(onset[cap_idx] - np.median(onset[cap_idx])))])
else:
    ex = 0
ex_onset = int(ens["capture_orbit"][ex])
ex_end = int(ens["n_orbits"][ex])
stride = max(1, ex_end // 60_000)
th_x, om_x, k_x = fastmap.iterate(table, float(ens["theta0"][ex]), float(ens["omega0"][ex]),
                                  ex_end, stride=stride)
_, om_end, _ = fastmap.iterate(table, float(ens["theta0"][ex]), float(ens["omega0"][ex]),
                               ex_end, stride=ex_end, start=ex_end)
assert om_end[-1] == ens["omega"][ex], "replay must reproduce the walk"
zoom = max(0, ex_onset - 3000)
th_z, om_z, k_z = fastmap.iterate(table, float(ens["theta0"][ex]), float(ens["omega0"][ex]),
                                  min(ex_end, ex_onset + 3000), start=zoom)
fig, axes = plt.subplots(2, 1, figsize=(7.5, 6))
axes[0].plot(k_x, om_x, ",", color="tab:blue", alpha=0.6)
axes[0].axvline(ex_onset, color="tab:red", lw=0.8, ls="--")
axes[0].set_xlabel("orbit")
axes[0].set_ylabel(r"$\omega_{ap}$ / n")
axes[0].set_title(f"trial {ex}: captured after {ex_onset:.3g} orbits "
                  f"({census[ex]['label']} {census[ex]['commensurability'] or ''})" if census[ex] else
                  f"trial {ex}", fontsize=9)
axes[1].plot(k_z, om_z, ".", ms=1.5, color="tab:blue")
axes[1].axvline(ex_onset, color="tab:red", lw=0.8, ls="--")
axes[1].set_xlabel("orbit")
axes[1].set_ylabel(r"$\omega_{ap}$ / n")
axes[1].set_title("around the capture (every orbit)", fontsize=9)
fig.tight_layout()
outputs.savefig(fig, SECTION, "fig1", mode)
stats["example_trial"] = ex
stats["example_capture_orbits"] = ex_onset if captured[ex] else None

# %% [markdown]
# ## Fig. 2: end spin states of the regular resonances
# Mean aphelion spin of each regular end state, in bins of n/2 centred on the
# commensurabilities; κ:1 (whole) and κ:2 (half-integer) stacked.

# %%
fig, ax = plt.subplots(figsize=(7, 3.8))
if reg_states.size:
    order = np.array([r["order"] for r in census if r and r["kind"] == "regular"])
    lo = math.floor(reg_states.min()) - 1
    hi = math.ceil(reg_states.max()) + 1
    bins = np.arange(lo - 0.25, hi + 0.5, 0.5)      # one bin per multiple of n/2
    ax.hist([reg_states[order == 1], reg_states[order != 1]], bins=bins, stacked=True,
            label=["κ:1", "κ:2"], color=["tab:blue", "tab:orange"])
    ax.legend()
ax.set_xlabel(r"end state $\langle\omega_{ap}\rangle$ / n")
ax.set_ylabel("trials")
ax.set_title(f"{reg_states.size} regular resonances of {n_trials} trials", fontsize=9)
fig.tight_layout()
outputs.savefig(fig, SECTION, "fig2", mode)

# %% [markdown]
# ## 5. Convergence: grid size against error and capture statistics
# Coarser tables are made by subsampling the nodes of this one (no new integration):
# `(k_omega, k_phi)` per band.  Each is checked against the same direct integrations as
# the fidelity test, for its area-preservation error at high spin (RMS of det J − 1 of
# the one-orbit map at random points in 950–1090 n; the exact map has det J = 1), and
# walked with the first `convergence_trials` trials (the same seeds, hence the same
# initial states) for `convergence_max_orbits` orbits.  The reference row is the main
# ensemble cut at `convergence_max_orbits` (a capture completed by then is exactly what
# a shorter run would have found: the trajectories are the same).

# %%
def summary(e, n, orbits):
    cap = (e["reason"][:n] == "captured") & (e["n_orbits"][:n] <= orbits)
    on = np.where(cap, e["capture_orbit"][:n], np.inf).astype(float)
    sub = {k: v[:n] for k, v in e.items() if np.ndim(v) and len(v) == len(e["trial"])}
    sub["reason"] = np.where(cap, "captured", "max_orbits")
    kd = np.array([r["kind"] if r else "none" for r in census_of(sub)])
    return {"fraction_captured": float(np.mean(cap)),
            "capture_q25": quantile(on, 0.25), "capture_q50": quantile(on, 0.5),
            "regular_fraction": float(np.mean(kd == "regular")),
            "named_fraction": float(np.mean(np.isin(kd, ["regular", "switching", "jumping"]))),
            "unclassified_fraction": float(np.mean(kd == "chaotic")),
            "low_end_fraction": float(np.mean(kd == "low_end"))}


rng_a = np.random.default_rng(3)
wa = rng_a.uniform(950.0, 1090.0, 4000)
pa = rng_a.uniform(0.0, math.pi, wa.size)


def area_error(tab):
    d = tables.map_jacobian_det(tab, wa, pa) - 1.0
    return float(np.sqrt(np.mean(d ** 2))), float(np.mean(d))


nc = min(convergence_trials, n_trials)
rms_a, mean_a = area_error(table)
conv_rows = [{"grid": "table", "k_omega": [1] * len(table.spec.bands),
              "k_phi": [1] * len(table.spec.bands), "n_points": table.spec.n_points,
              "rms_n": fid_stats["rms_n"], "rms_high_n": fid_stats["rms_high_n"],
              "area_error_rms_high": rms_a, "area_error_mean_high": mean_a,
              **summary(ens, nc, convergence_max_orbits)}]
conv_seconds = 0.0
for ko, kp in convergence_levels:
    sub = table.subsample(ko, kp)
    f = tables.fidelity(sub, reference=fid)
    e = run(sub, nc, "captures-convergence", convergence_max_orbits)
    conv_seconds += float(e["seconds"])
    rms_a, mean_a = area_error(sub)
    conv_rows.append({"grid": f"k_omega={ko}, k_phi={kp}", "k_omega": ko, "k_phi": kp,
                      "n_points": sub.spec.n_points, "rms_n": f["rms_n"],
                      "rms_high_n": f["rms_high_n"], "area_error_rms_high": rms_a,
                      "area_error_mean_high": mean_a,
                      **summary(e, nc, convergence_max_orbits)})
for q, r in enumerate(conv_rows):
    print(f"{'L' + str(q) if q else 'table':5s} {r['grid']:44s} {r['n_points']:7d} pts  rms {r['rms_n']:.1e} n  >800 n {r['rms_high_n']:.1e} n"
          f"  |detJ-1| {r['area_error_rms_high']:.1e} | captured {r['fraction_captured']:.2f}"
          f"  q25 {r['capture_q25']}  named {r['named_fraction']:.2f}  regular {r['regular_fraction']:.2f}"
          f"  low-end {r['low_end_fraction']:.2f}")

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
npts = np.array([r["n_points"] for r in conv_rows])
names = ["table"] + [f"L{q}" for q in range(1, len(conv_rows))]
ae = np.array([r["area_error_rms_high"] for r in conv_rows])
for key_, mk, lab in (("rms_n", "o", "dω RMS, 15–1090 n"), ("rms_high_n", "s", "dω RMS, > 800 n")):
    axes[0].loglog(npts, [r[key_] for r in conv_rows], mk, label=lab)
axes[0].loglog(npts, ae, "^", label="RMS det J − 1, 950–1090 n")
for x, y, t in zip(npts, [r["rms_n"] for r in conv_rows], names):
    axes[0].annotate(t, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
axes[0].set_xlabel("table nodes")
axes[0].set_ylabel("error (n; det J − 1 dimensionless)")
axes[0].legend(fontsize=7)
for key_, mk, lab in (("fraction_captured", "o", "captured"), ("named_fraction", "s", "named resonance"),
                      ("regular_fraction", "^", "regular"), ("low_end_fraction", "v", "low end")):
    axes[1].semilogx(ae, [r[key_] for r in conv_rows], mk, label=lab)
for x, y, t in zip(ae, [r["fraction_captured"] for r in conv_rows], names):
    axes[1].annotate(t, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
axes[1].set_xlabel("area-preservation error of the map at high spin (RMS det J − 1)")
axes[1].set_ylabel(f"fraction of {nc} trials by {convergence_max_orbits:.0e} orbits")
axes[1].legend(fontsize=7)
fig.tight_layout()
outputs.savefig(fig, SECTION, "convergence", mode)
stats["convergence"] = conv_rows
stats["convergence_max_orbits"] = float(convergence_max_orbits)
fc = np.array([r["fraction_captured"] for r in conv_rows])
ae = np.array([r["area_error_rms_high"] for r in conv_rows])
stats["convergence_fraction_captured_range"] = [float(fc.min()), float(fc.max())]
if len(conv_rows) > 2:
    from scipy.stats import spearmanr
    rho = spearmanr(ae, fc)[0]
    stats["convergence_capture_vs_area_error_spearman"] = float(rho)
    print(f"captured by {convergence_max_orbits:.0e} orbits: {fc.min():.2f}–{fc.max():.2f} across grids; "
          f"Spearman correlation with the area-preservation error at high spin: {rho:+.2f}")
stats["table_area_error_rms_high"] = conv_rows[0]["area_error_rms_high"]

# %% [markdown]
# ## Reading the results
#
# * **Captures and the detector.**  The published detector keeps its centre fixed while
#   the spin is inside the ±2 n band, so a walk is "captured" only if it stays within a
#   fixed 4 n window for 200 000 orbits.  At the slow top of the chaotic range
#   (≈ 1000–1100 n, impulses ≈ 0.01–0.2 n) a detector whose centre also followed the
#   spin *inside* the band would declare slowly diffusing walks captured (seen in
#   development runs: such "captures" were mostly not resonances); the published one
#   does not.
# * **Capture is not a property of the exact dynamics.**  The aphelion map of the
#   planar problem preserves area, so a chaotic orbit cannot enter a stability island;
#   it can stick near one for a long time.  The tabulated map preserves area only to
#   the accuracy of the table's derivatives (the det J − 1 column of §5).  Captured end
#   states are genuine resonances (the direct integrations from them stay in them), but
#   how often and how soon walks reach them depends on the table; §5 measures this.
# * **The chaotic range.**  `omega_min_n` / `omega_max_n` are the extremes over all
#   walks; the slow end is checked by direct integration in §3b (`direct_low_end_*`),
#   independently of the table.

# %% [markdown]
# ## Results

# %%
stats["wall_seconds"] = time.perf_counter() - t_start      # this execution (reads caches)
# wall time of every computation behind these results, whenever it ran (from the caches)
stats["compute_seconds"] = {"table_build": info.get("build_seconds"), "ensemble": ens_seconds,
                            "convergence": conv_seconds, "confirm": float(conf["seconds"]),
                            "escape": float(esc["seconds"])}
stats["compute_seconds_total"] = float(sum(v for v in stats["compute_seconds"].values() if v))
params = dict(n_trials=n_trials, max_orbits=max_orbits, sigma=sigma, master_seed=master_seed,
              continue_orbits=continue_orbits, convergence_trials=convergence_trials,
              convergence_max_orbits=convergence_max_orbits,
              classify_theta_concentration=classify_theta_concentration,
              omega0_range=omega0_range, band_n=band_n, rate_rad_per_day=rate_rad_per_day,
              quiet_orbits=quiet_orbits, keep=keep, confirm_orbits=confirm_orbits,
              low_end_max_n=low_end_max_n, fidelity_points=fidelity_points,
              table_grid=table.spec.key(), integrator=INTEGRATOR_VERSION)
out = outputs.save_results(SECTION, mode, stats, params)
print(out)
{k: v for k, v in stats.items() if k != "convergence"}
