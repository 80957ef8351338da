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
# # A chain of sidewise half-integer resonances (paper §3, Fig. 4)
#
# The paper shows three adjacent regular resonances near 964 n, oriented *sidewise*
# at aphelion (θ_ap ≈ π/2 mod π) with half-integer commensurabilities κ:2, "beads on a
# string" in the aphelion section.
#
# **Computed here** by direct integration (`hy51lib.islands`):
#
# 1. a scan of ω at θ_ap = π/2: each start is followed while its aphelion spin stays
#    within 0.5 n and some p/q (q ≤ 8) keeps its resonant angle within ±π/4 of the
#    start (early exit), and survivors are classified; adjacent stable starts with the
#    same verdict form an island;
# 2. the centre of each sidewise κ:2 island found, as the symmetric periodic point at
#    θ_ap = π/2, with the trace of its one-orbit Jacobian (|trace| < 2: elliptic; below
#    963.5 n the centres have period-doubled, trace < −2, and host the jumping
#    resonances); the three adjacent islands (consecutive odd κ) with elliptic centres
#    nearest to 964 n; their half-widths on both sides of both axes by bisection of
#    the boundary of *stays in the island for 200 orbits* (as for 964:1:
#    |ψ| < π/2 about the κ:2 rotation, |ω − ω_c| ≤ 0.5 n, classified
#    "regular sidewise κ:2");
# 3. Fig. 4: one aphelion section of seeded random starts in and around the three.

# %% tags=["parameters"]
mode = "paper"
theta_line = 1.5707963267948966   # the scan line: pi/2 (rad)
scan_lo = 961.0                   # scan range (n)
scan_hi = 967.0
scan_step = 0.05                  # (n)
scan_orbits = 100                 # orbits of a scan start (early exit for escapes)
target = 964.0                    # pick the three adjacent kappa:2 islands nearest this (n)
n_orbits = 200                    # orbits of the stay tests and of Fig. 4
n_per_island = 7                  # random starts per island in Fig. 4
seed = 1929
start_scale = 1.3                 # random starts within +-start_scale half-widths
omega_band = 0.5                  # |omega - omega_c| allowed inside an island (n)
step_theta = 0.05                 # outward step along the rays (rad, n)
step_omega = 0.05
tol_theta = 2e-3                  # bisection tolerances (rad, n)
tol_omega = 2e-3
max_theta = 1.2
max_omega = 0.5
n_workers = 0                     # 0: all cores

# %%
import math
import time

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from hy51lib import HY51, catalogue, islands
from hy51lib.run import ensemble, store
from hy51lib.run import outputs, paths
from hy51lib.core.dop853 import INTEGRATOR_VERSION

SECTION = "chain"
P = paths.folders(mode)
t_start = time.perf_counter()
workers = n_workers or ensemble.default_workers()
base_key = dict(body=HY51, integrator=INTEGRATOR_VERSION, islands=islands.ISLANDS_VERSION)

# %% [markdown]
# ## 1. Scan at θ_ap = π/2 (cached)

# %%
scan_key = dict(section=SECTION + "-scan", theta_line=theta_line, lo=scan_lo, hi=scan_hi,
                step=scan_step, orbits=scan_orbits, **base_key)
omegas = scan_lo + scan_step * np.arange(int(round((scan_hi - scan_lo) / scan_step)) + 1)


def compute_scan():
    w0, c0 = time.perf_counter(), time.process_time()
    res = ensemble.run_tasks(islands.scan_task,
                             [dict(theta0=theta_line, omega0=float(w), n_orbits=scan_orbits)
                              for w in omegas], n_workers=workers, desc="scan")
    cols = {k: np.array([np.nan if r[k] is None else r[k] for r in res], dtype=float)
            for k in ("omega0", "omega_mean", "theta_dev", "n_done")}
    return dict(**cols, stable=np.array([r["stable"] for r in res]),
                label=np.array([str(r["label"]) for r in res]),
                comm=np.array([str(r["commensurability"]) for r in res]),
                kind=np.array([str(r["kind"]) for r in res]),
                theta_cycle0=np.array([r["theta_cycle"][0] if r["theta_cycle"] else np.nan
                                       for r in res]),
                orbits=int(sum(r["orbits"] for r in res)),
                wall_seconds=time.perf_counter() - w0, cpu_seconds=time.process_time() - c0)


scan = store.memo(P["cache"], SECTION + "-scan", scan_key, compute_scan)
keys = list(zip(scan["label"], scan["comm"]))
groups = catalogue.group_islands(scan["omega0"], keys, scan["stable"], scan_step)
found = []
for g in groups:
    found.append(dict(label=str(scan["label"][g[0]]), commensurability=str(scan["comm"][g[0]]),
                      omega_lo=float(scan["omega0"][g].min()),
                      omega_hi=float(scan["omega0"][g].max()), n_starts=int(g.size)))
for f in found:
    print(f"{f['label']:>18s} {f['commensurability']:>8s}  {f['omega_lo']:.3f} .. "
          f"{f['omega_hi']:.3f} ({f['n_starts']} starts)")

# %% [markdown]
# ## 2. Three adjacent sidewise κ:2 islands: centres, half-widths (cached)

# %%
side_k2 = {}
for f in found:
    if f["label"] == "regular sidewise" and f["commensurability"].endswith(":2"):
        kappa = int(f["commensurability"].split(":")[0])
        side_k2.setdefault(kappa, f)
kappas = sorted(side_k2)

# The symmetric periodic point of each sidewise kappa:2 island found (cheap), so that
# only islands with a stable (elliptic) centre form the chain.
cent_key = dict(section=SECTION + "-centres", scan=scan_key, kappas=kappas, **base_key)


def compute_centres():
    w0, c0 = time.perf_counter(), time.process_time()
    guesses = [0.5 * (side_k2[k]["omega_lo"] + side_k2[k]["omega_hi"]) for k in kappas]
    res = ensemble.run_tasks(islands.center_task,
                             [dict(theta_a=theta_line, omega_guess=g) for g in guesses],
                             n_workers=workers, desc="centres")
    return dict(ok=np.array(["error" not in r for r in res]),
                omega=np.array([r.get("omega", np.nan) for r in res]),
                trace=np.array([r.get("trace", np.nan) for r in res]),
                comm=np.array([str(r.get("commensurability")) for r in res]),
                orbits=40 * len(res), wall_seconds=time.perf_counter() - w0,
                cpu_seconds=time.process_time() - c0)


cent = store.memo(P["cache"], SECTION + "-centres", cent_key, compute_centres)
centre_of = {k: dict(omega=float(cent["omega"][i]), trace=float(cent["trace"][i]),
                     commensurability=str(cent["comm"][i]))
             for i, k in enumerate(kappas)
             if cent["ok"][i] and str(cent["comm"][i]) == f"{k}:2"}
stable_k = [k for k in kappas if k in centre_of and abs(centre_of[k]["trace"]) < 2]
for k in kappas:
    c = centre_of.get(k)
    kind = None if c is None else ("elliptic" if abs(c["trace"]) < 2 else "unstable")
    print(f"{k}:2 centre", "not found" if c is None else
          f"{c['omega']:.6f} n, trace {c['trace']:.4f} ({kind})")
triples = [(k, k + 2, k + 4) for k in stable_k if k + 2 in stable_k and k + 4 in stable_k]
if not triples:
    raise RuntimeError(f"no three adjacent sidewise kappa:2 islands with stable centres in "
                       f"{scan_lo}..{scan_hi} n")
# nearest to the target; a tie goes to the lower triple
chosen = min(triples, key=lambda t: (abs(np.mean([k / 2 for k in t]) - target), t[0]))
print("chosen:", [f"{k}:2" for k in chosen])

isl_key = dict(section=SECTION, chosen=list(chosen), scan=scan_key, n_orbits=n_orbits,
               n_per_island=n_per_island, seed=seed, start_scale=start_scale,
               omega_band=omega_band, steps=[step_theta, step_omega],
               tols=[tol_theta, tol_omega], maxima=[max_theta, max_omega],
               centres=[centre_of[k]["omega"] for k in chosen], **base_key)


def compute_islands():
    w0, c0 = time.perf_counter(), time.process_time()
    centres = [centre_of[k] for k in chosen]
    isls = [islands.Island(c["commensurability"], theta_line, c["omega"], kind="regular",
                           orientation="sidewise", omega_band=omega_band) for c in centres]
    sides = [dict(island=isl, axis=a, sign=s, step=st, tol=tol, max_distance=mx,
                  n_orbits=n_orbits)
             for isl in isls
             for a, st, tol, mx in (("theta", step_theta, tol_theta, max_theta),
                                    ("omega", step_omega, tol_omega, max_omega))
             for s in (+1, -1)]
    bounds = ensemble.run_tasks(islands.measure_side, sides, n_workers=workers, batch_size=1,
                                desc="bisections")
    # Fig. 4: random starts about each centre, scaled by its measured half-widths,
    # plus each centre itself (its verdict names the island).
    starts = []
    for j, isl in enumerate(isls):
        b = bounds[4 * j: 4 * j + 4]
        hw_t = 0.5 * (b[0]["value"] + b[1]["value"])
        hw_w = 0.5 * (b[2]["value"] + b[3]["value"])
        starts.append(dict(theta0=isl.theta_c, omega0=isl.omega_c, n_orbits=n_orbits,
                           island=isl, j=j))
        for i in range(n_per_island):
            rng = ensemble.trial_rng(seed, j * 1000 + i)
            starts.append(dict(theta0=isl.theta_c + start_scale * hw_t * rng.uniform(-1, 1),
                               omega0=isl.omega_c + start_scale * hw_w * rng.uniform(-1, 1),
                               n_orbits=n_orbits, island=isl, j=j))
    secs = ensemble.run_tasks(islands.section_task, starts, n_workers=workers, desc="Fig. 4")
    orbits = sum(b["orbits"] for b in bounds) + sum(s["orbits"] for s in secs)
    return dict(
        centre_omega=np.array([c["omega"] for c in centres]),
        centre_trace=np.array([c["trace"] for c in centres]),
        centre_comm=np.array([c["commensurability"] for c in centres]),
        side_island=np.repeat(np.arange(len(isls)), 4),
        side_axis=np.array([b["axis"] for b in bounds]),
        side_sign=np.array([b["sign"] for b in bounds]),
        side_inside=np.array([b["inside"] for b in bounds]),
        side_outside=np.array([np.nan if b["outside"] is None else b["outside"] for b in bounds]),
        side_found=np.array([b["found"] for b in bounds]),
        start_island=np.array([s["j"] for s in starts]),
        start_is_centre=np.array([i % (n_per_island + 1) == 0 for i in range(len(starts))]),
        theta_ap=np.array([s["theta_ap"] for s in secs]),
        omega_ap=np.array([s["omega_ap"] for s in secs]),
        labels=np.array([s["label"] for s in secs]),
        comms=np.array([str(s["commensurability"]) for s in secs]),
        in_island=np.array([s["in_island"] for s in secs]),
        orbits=orbits, wall_seconds=time.perf_counter() - w0, cpu_seconds=time.process_time() - c0)


data = store.memo(P["cache"], SECTION, isl_key, compute_islands)

# %%
n_isl = len(chosen)
hw = {}
for j in range(n_isl):
    for a in ("theta", "omega"):
        vals = {}
        for s in (1, -1):
            m = (data["side_island"] == j) & (data["side_axis"] == a) & (data["side_sign"] == s)
            lo, hi = float(data["side_inside"][m][0]), float(data["side_outside"][m][0])
            vals[s] = dict(inside=lo, outside=hi, value=0.5 * (lo + hi), tolerance=hi - lo)
        hw[(j, a)] = vals
is_c = data["start_is_centre"]
centre_label = [f"{data['labels'][is_c][j]} {data['comms'][is_c][j]}" for j in range(n_isl)]
for j in range(n_isl):
    print(f"{data['centre_comm'][j]}: omega_c = {data['centre_omega'][j]:.6f} n, trace "
          f"{data['centre_trace'][j]:.3f}; half-widths theta +{hw[(j, 'theta')][1]['value']:.4f}"
          f"/-{hw[(j, 'theta')][-1]['value']:.4f} rad, omega +{hw[(j, 'omega')][1]['value']:.4f}"
          f"/-{hw[(j, 'omega')][-1]['value']:.4f} n; centre orbit: {centre_label[j]}")

# %% [markdown]
# ## Fig. 4: aphelion section of the three islands
# θ mod π about π/2 (sidewise); colours: the island a start was drawn about;
# grey: starts that leave their island within the run. Dashed boxes: measured half-widths.

# %%
fig, ax = plt.subplots(figsize=(6.4, 5.0))
colors = ["tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown"]
for i in range(data["theta_ap"].shape[0]):
    x = np.mod(data["theta_ap"][i], math.pi)
    y = data["omega_ap"][i]
    if data["in_island"][i]:
        ax.plot(x, y, ".", ms=1.8, color=colors[int(data["start_island"][i]) % len(colors)])
    else:
        ax.plot(x, y, ".", ms=1.0, color="0.75", zorder=0)
for j in range(n_isl):
    wc = float(data["centre_omega"][j])
    tp, tm = hw[(j, "theta")][1]["value"], hw[(j, "theta")][-1]["value"]
    wp, wm = hw[(j, "omega")][1]["value"], hw[(j, "omega")][-1]["value"]
    ax.plot([theta_line], [wc], "+", color="k", ms=9)
    ax.add_patch(matplotlib.patches.Rectangle((theta_line - tm, wc - wm), tp + tm, wp + wm,
                                              fill=False, ls="--", lw=0.7, ec="tab:red"))
    ax.annotate(str(data["centre_comm"][j]), (theta_line + tp + 0.05, wc), fontsize=8,
                va="center")
ax.set_xlim(math.pi / 4, 3 * math.pi / 4)
ax.set_ylim(float(data["centre_omega"].min()) - 0.5, float(data["centre_omega"].max()) + 0.5)
ax.set_xticks([math.pi / 4, 3 * math.pi / 8, math.pi / 2, 5 * math.pi / 8, 3 * math.pi / 4])
ax.set_xticklabels(["π/4", "3π/8", "π/2", "5π/8", "3π/4"])
ax.set_xlabel(r"$\theta_{\rm ap}$ mod $\pi$")
ax.set_ylabel(r"$\omega_{\rm ap}/n$")
ax.set_title("three adjacent sidewise half-integer resonances", fontsize=10)
outputs.savefig(fig, SECTION, "fig4", mode)

# %% [markdown]
# ## Statistics

# %%
comms = [str(c) for c in data["centre_comm"]]
all_sidewise = all(lbl.startswith("regular sidewise") and lbl.endswith(":2")
                   and lbl.split()[-1] == c for lbl, c in zip(centre_label, comms))
# (the centre searches: about 40 orbits each)
orbits = int(data["orbits"]) + int(scan["orbits"]) + int(cent["orbits"])
cpu = float(data["cpu_seconds"]) + float(scan["cpu_seconds"]) + float(cent["cpu_seconds"])
stats = {
    "centers_n": [float(x) for x in data["centre_omega"]],
    "commensurabilities": comms,
    "half_widths_omega_n": [0.5 * (hw[(j, "omega")][1]["value"] + hw[(j, "omega")][-1]["value"])
                            for j in range(n_isl)],
    "half_widths_theta_rad": [0.5 * (hw[(j, "theta")][1]["value"] + hw[(j, "theta")][-1]["value"])
                              for j in range(n_isl)],
    "half_widths_omega_plus_n": [hw[(j, "omega")][1]["value"] for j in range(n_isl)],
    "half_widths_omega_minus_n": [hw[(j, "omega")][-1]["value"] for j in range(n_isl)],
    "half_widths_theta_plus_rad": [hw[(j, "theta")][1]["value"] for j in range(n_isl)],
    "half_widths_theta_minus_rad": [hw[(j, "theta")][-1]["value"] for j in range(n_isl)],
    "bisection_tolerance": {"theta_rad": tol_theta, "omega_n": tol_omega},
    "center_traces": [float(x) for x in data["centre_trace"]],
    "center_elliptic": [bool(abs(x) < 2) for x in data["centre_trace"]],
    "scan_centres": {f"{k}:2": centre_of.get(k) for k in kappas},
    "center_labels": centre_label,
    "n_resonances": n_isl,
    "all_sidewise": bool(all_sidewise and n_isl == 3),
    "scan_islands": found,
    "scan_range_n": [scan_lo, scan_hi],
    "scan_step_n": scan_step,
    "scan_orbits": scan_orbits,
    "n_orbits": n_orbits,
    "starts_in_island": int(data["in_island"].sum()),
    "n_starts": int(data["in_island"].size),
    "orbits_integrated": orbits,
    "compute_wall_seconds": (float(data["wall_seconds"]) + float(scan["wall_seconds"])
                             + float(cent["wall_seconds"])),
    "compute_cpu_seconds": cpu,
    "ms_per_orbit": 1e3 * cpu / orbits,
    "workers": workers,
}
stats

# %%
stats["wall_seconds"] = time.perf_counter() - t_start
outputs.save_results(SECTION, mode, stats,
                    parameters=dict(theta_line=theta_line, scan_lo=scan_lo, scan_hi=scan_hi,
                                    scan_step=scan_step, scan_orbits=scan_orbits, target=target,
                                    n_orbits=n_orbits, n_per_island=n_per_island, seed=seed,
                                    start_scale=start_scale, omega_band=omega_band,
                                    step_theta=step_theta, step_omega=step_omega,
                                    tol_theta=tol_theta, tol_omega=tol_omega,
                                    max_theta=max_theta, max_omega=max_omega))
