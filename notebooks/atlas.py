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
# # An atlas of high-spin resonances (beyond the paper)
#
# The paper maps a few islands (Figs. 3, 4, 6, 7).  Here every island crossed by four
# lines of the aphelion section, θ_ap ∈ {0, π/4, π/2, 3π/4}, between 950 n and 1100 n
# is found by direct integration and catalogued.
#
# **Method** (`hy51lib.islands.scan_start`): each start (θ_ap, ω_ap) on a grid of step
# 0.05 n (two starts at least in any island 0.1 n wide; the grid holds every
# quarter-integer, where the κ:1, κ:2 and κ:4 resonances sit) is integrated orbit by
# orbit and dropped as soon as
#
# * its aphelion spin leaves ±0.5 n of the start, or
# * no p/q with q ≤ 8 within that band keeps the resonant angle
#   ψ_k = θ_k − θ_0 − 2π (p/q) k within ±π/4 (the body slips against every nearby
#   commensurate rotation),
#
# which ends escaping starts within a few orbits.  A start that lasts `n_orbits` orbits
# is classified (`hy51lib.classify`: regular aligned/sidewise, switching, jumping, or
# chaotic); stable = not chaotic.  Adjacent stable starts of one line with the same
# commensurability form an island, named by its members' most frequent verdict.
# Islands on their own symmetry line (aligned on θ = 0, sidewise on θ = π/2) get their
# centre refined to the symmetric periodic point, with the trace of its one-orbit
# Jacobian (|trace| < 2: elliptic).  Where that point has period-doubled (trace < −2)
# and the island holds jumping starts, the island is the **jumping** resonance born
# there (its period-2 orbit alternates between two aphelion levels; the other members
# circulate around the pair), as the paper's 958.58 ↔ 958.42 n one (Fig. 7).
#
# Half-widths in the catalogue: in ω, half the extent of the island's stable starts plus
# half a step (resolution ±step/2); in θ, the largest |θ_ap − cycle| of any member's
# section (the outermost invariant curve found; a lower bound).  The 964:1 and chain
# notebooks measure half-widths precisely by bisection; this catalogue is the survey.

# %% tags=["parameters"]
mode = "paper"
omega_min = 950.0            # scan range (n)
omega_max = 1100.0
scan_step = 0.05             # (n)
thetas = [0.0, 0.7853981633974483, 1.5707963267948966, 2.356194490192345]  # scan lines (rad)
n_orbits = 64                # orbits a stable start must last
half_range = 0.5             # aphelion-spin band about the start (n)
psi_max = 0.7853981633974483 # largest resonant-angle excursion (rad)
max_order = 8                # largest q of the candidate p/q
refine_centres = True        # symmetric periodic points for regular islands
zooms = [[962.0, 968.0], [1040.0, 1044.0]]  # omega windows of the detail panels (n)
n_workers = 0                # 0: all cores

# %%
import csv
import io
import math
import time

import matplotlib.pyplot as plt
import numpy as np

from hy51lib import HY51, catalogue, islands
from hy51lib.run import ensemble, store
from hy51lib.run import outputs, paths
from hy51lib.core.dop853 import INTEGRATOR_VERSION

SECTION = "atlas"
P = paths.folders(mode)
t_start = time.perf_counter()
workers = n_workers or ensemble.default_workers()
n_w = int(round((omega_max - omega_min) / scan_step)) + 1
omegas = omega_min + scan_step * np.arange(n_w)
starts = [dict(theta0=float(t), omega0=float(w), n_orbits=n_orbits, half_range=half_range,
               psi_max=psi_max, max_order=max_order, keep_section=True)
          for t in thetas for w in omegas]
print(f"{len(starts)} starts: {len(thetas)} lines x {n_w} spins")

# %% [markdown]
# ## Scan (cached; checkpointed so an interrupted run resumes)

# %%
scan_key = dict(section=SECTION + "-scan", omega_min=omega_min, omega_max=omega_max,
                step=scan_step, thetas=list(thetas), n_orbits=n_orbits, half_range=half_range,
                psi_max=psi_max, max_order=max_order, body=HY51,
                integrator=INTEGRATOR_VERSION, islands=islands.ISLANDS_VERSION)
SCALARS = ("theta0", "omega0", "n_done", "omega_mean", "omega_min", "omega_max", "theta_dev")


def compute_scan():
    w0, c0 = time.perf_counter(), time.process_time()
    res = ensemble.run_tasks(islands.scan_task, starts, n_workers=workers,
                             checkpoint_dir=P["cache"] / "checkpoints", job_key=scan_key,
                             batch_size=40, desc="atlas scan")
    out = {k: np.array([np.nan if r[k] is None else r[k] for r in res], dtype=float)
           for k in SCALARS}
    for k in ("kind", "orientation", "label", "commensurability", "reason"):
        out[k] = np.array([str(r[k]) for r in res])
    out["stable"] = np.array([r["stable"] for r in res])
    out["survived"] = np.array([r["survived"] for r in res])
    out["theta_cycle0"] = np.array([r["theta_cycle"][0] if r["theta_cycle"] else np.nan
                                    for r in res])
    out["level_hi"] = np.array([r["omega_levels"][0] if r["omega_levels"] else np.nan
                                for r in res])
    out["level_lo"] = np.array([r["omega_levels"][1] if r["omega_levels"] else np.nan
                                for r in res])
    st = [i for i, r in enumerate(res) if r["stable"]]
    out["sec_index"] = np.array(st, dtype=int)
    out["sec_theta"] = np.array([res[i]["theta_ap"] for i in st]).reshape(len(st), n_orbits + 1)
    out["sec_omega"] = np.array([res[i]["omega_ap"] for i in st]).reshape(len(st), n_orbits + 1)
    out["orbits"] = int(sum(r["orbits"] for r in res))
    out["wall_seconds"] = time.perf_counter() - w0
    out["cpu_seconds"] = time.process_time() - c0
    return out


scan = store.memo(P["cache"], SECTION + "-scan", scan_key, compute_scan)
print(f"{int(scan['stable'].sum())} stable starts of {scan['stable'].size}; "
      f"{int(scan['orbits'])} orbits")


def none_if_nan(x):
    return None if (isinstance(x, float) and math.isnan(x)) else x


def none_if_str(x):
    return None if x == "None" else x


records = []
for i in range(scan["stable"].size):
    lvl = (None if math.isnan(scan["level_hi"][i]) else
           (float(scan["level_hi"][i]), float(scan["level_lo"][i])))
    records.append(dict(
        theta0=float(scan["theta0"][i]), omega0=float(scan["omega0"][i]),
        stable=bool(scan["stable"][i]), kind=none_if_str(str(scan["kind"][i])),
        orientation=none_if_str(str(scan["orientation"][i])),
        label=none_if_str(str(scan["label"][i])),
        commensurability=none_if_str(str(scan["commensurability"][i])),
        omega_mean=float(scan["omega_mean"][i]),
        theta_dev=none_if_nan(float(scan["theta_dev"][i])), omega_levels=lvl,
        theta_cycle=(None if math.isnan(scan["theta_cycle0"][i])
                     else (float(scan["theta_cycle0"][i]),))))
rows = catalogue.catalogue_islands(records, scan_step)
print(f"{len(rows)} islands")

# %% [markdown]
# ## Centres of the regular islands on their symmetry lines (cached)

# %%
ref_idx = [j for j, r in enumerate(rows) if refine_centres and catalogue.on_symmetry_line(r)]
ref_key = dict(section=SECTION + "-centres", scan=scan_key,
               guesses=[[rows[j]["line_theta_rad"], rows[j]["center_omega_n"]] for j in ref_idx])


def compute_centres():
    w0, c0 = time.perf_counter(), time.process_time()
    res = ensemble.run_tasks(islands.center_task,
                             [dict(theta_a=rows[j]["line_theta_rad"] % math.pi,
                                   omega_guess=rows[j]["center_omega_n"], half_range=0.2)
                              for j in ref_idx], n_workers=workers, desc="centres")
    ok = np.array(["error" not in r for r in res])
    return dict(ok=ok, omega=np.array([r.get("omega", np.nan) for r in res]),
                trace=np.array([r.get("trace", np.nan) for r in res]),
                comm=np.array([str(r.get("commensurability")) for r in res]),
                orbits=40 * len(res), wall_seconds=time.perf_counter() - w0,
                cpu_seconds=time.process_time() - c0)


cent = store.memo(P["cache"], SECTION + "-centres", ref_key, compute_centres) if ref_idx else \
    dict(ok=np.zeros(0, bool), omega=np.zeros(0), trace=np.zeros(0), comm=np.zeros(0, str),
         orbits=0, wall_seconds=0.0, cpu_seconds=0.0)
n_moved = 0
for m, j in enumerate(ref_idx):
    c = ({"error": "not found"} if not cent["ok"][m] else
         dict(omega=float(cent["omega"][m]), trace=float(cent["trace"][m]),
              commensurability=str(cent["comm"][m]), theta_a=rows[j]["line_theta_rad"]))
    # Kept only if it is this island's (same p:q, within its extent).
    if not catalogue.apply_centre(rows[j], c, records, scan_step):
        n_moved += 1
print(f"refined {len(ref_idx) - n_moved} centres ({n_moved} kept from the scan)")

# %% [markdown]
# ## Catalogue

# %%
buf = io.StringIO()
wr = csv.DictWriter(buf, fieldnames=list(catalogue.CATALOGUE_COLUMNS), extrasaction="ignore",
                    lineterminator="\n")
wr.writeheader()
for r in rows:
    wr.writerow({k: ("" if r[k] is None else (f"{r[k]:.10g}" if isinstance(r[k], float) else r[k]))
                 for k in catalogue.CATALOGUE_COLUMNS})
csv_path = P["results"] / "atlas.csv"
store.atomic_write_text(csv_path, buf.getvalue())
print(csv_path)
kinds = [r["kind"] for r in rows]
resonances = {(r["kind"], r["orientation"], r["commensurability"]) for r in rows}
for r in rows[:12]:
    print(f"{r['line_theta_rad']:.3f} {r['label']:>18s} {r['commensurability']:>8s} "
          f"{r['center_omega_n']:.4f} ±{r['half_width_omega_n']:.3f} n, "
          f"θ ±{r['half_width_theta_rad']:.3f}")

# %% [markdown]
# ## Cross-check with the captures section
# The fraction of the fast-map walks' end states (aphelion θ, ω, from
# `results/paper/captures.json`, if it exists) that lie on a catalogued island: inside
# the ellipse of its half-widths about its centre (of all end states, and of those in
# the scanned spin range).

# %%
def capture_end_states(doc):
    """(theta_ap, omega_ap) arrays of the captured walks' end states, or None."""
    if doc is None:
        return None
    cands = [("end_states", "theta_ap_rad", "omega_ap_n"), ("end_states", "theta_rad", "omega_n"),
             ("end_states", "theta", "omega")]
    for k, kt, kw in cands:
        es = doc.get(k)
        if isinstance(es, dict) and kt in es and kw in es:
            return np.asarray(es[kt], float), np.asarray(es[kw], float)
        if isinstance(es, list) and es and isinstance(es[0], dict) and kt in es[0] and kw in es[0]:
            return (np.array([e[kt] for e in es], float), np.array([e[kw] for e in es], float))
    for kt, kw in (("end_theta_ap_rad", "end_omega_ap_n"), ("end_theta_rad", "end_omega_n")):
        if kt in doc and kw in doc:
            return np.asarray(doc[kt], float), np.asarray(doc[kw], float)
    return None


cap_doc = outputs.load_results("captures", "paper")
ends = capture_end_states(cap_doc)
cap_fraction = cap_fraction_in_range = None
cap_note = ("results/paper/captures.json does not exist yet" if cap_doc is None else
            "captures.json has no end-state list (end_states.theta_ap_rad/omega_ap_n)"
            if ends is None else None)
if ends is not None:
    th_e, om_e = ends
    in_range = (om_e >= omega_min) & (om_e <= omega_max)
    on, which = catalogue.on_catalogue(th_e, om_e, rows)
    cap_fraction = float(on.sum() / max(1, on.size))
    cap_fraction_in_range = float(on.sum() / max(1, in_range.sum()))
    cap_note = (f"{int(on.sum())} of {int(in_range.sum())} end states in "
                f"{omega_min}..{omega_max} n ({om_e.size} in all) on a catalogued island")
print(cap_fraction, cap_note)

# %% [markdown]
# ## Figure: all islands in the (θ mod π, ω) plane
# θ mod π is drawn in [−3π/8, 5π/8) so that the four lines (3π/4 ≡ −π/4) are interior.
# Top left: every island as a bar of its θ half-width (a lower bound: the outermost
# member's section) about its centre; top right: the stability of the symmetric centres
# (the trace crosses −2 near 963.5 n: below it the κ:1 and κ:2 centres have
# period-doubled into jumping resonances); bottom: the members' aphelion sections in
# two spin windows.

# %%
COL = {"regular": "tab:blue", "switching": "tab:orange", "jumping": "tab:red"}


def xmap(t):
    return (np.asarray(t) + 3 * math.pi / 8) % math.pi - 3 * math.pi / 8


def theta_omega_axes(ax, lo, hi):
    """θ_ap mod π (centred as ``xmap`` puts it) against ω_ap / n from lo to hi."""
    ax.set_xlim(-3 * math.pi / 8, 5 * math.pi / 8)
    ax.set_ylim(lo, hi)
    ax.set_xticks([-math.pi / 4, 0, math.pi / 4, math.pi / 2])
    ax.set_xticklabels(["3π/4", "0", "π/4", "π/2"])
    ax.set_xlabel(r"$\theta_{\rm ap}$ mod $\pi$")
    ax.set_ylabel(r"$\omega_{\rm ap}/n$")


fig, axs = plt.subplots(2, 2, figsize=(11, 9))
ax = axs[0, 0]
for k, lw, alpha in (("switching", 0.5, 0.6), ("regular", 0.7, 1.0), ("jumping", 0.8, 1.0)):
    for r in rows:
        if r["kind"] == k:
            x = float(xmap(r["center_theta_rad"]))
            h = r["half_width_theta_rad"] or 0.01
            ax.hlines(r["center_omega_n"], x - h, x + h, color=COL[k], lw=lw, alpha=alpha)
for k, c in COL.items():
    ax.plot([], [], color=c, label=f"{k} ({kinds.count(k)})")
theta_omega_axes(ax, omega_min, omega_max)
ax.legend(fontsize=8, loc="upper left")
ax.set_title(f"{len(rows)} islands on 4 lines, step {scan_step} n", fontsize=10)

ax = axs[0, 1]
for orient, mk in (("aligned", "o"), ("sidewise", "s")):
    for k, c in COL.items():
        sel = [r for r in rows if r["kind"] == k and r["orientation"] == orient
               and r["trace"] is not None]
        if sel:
            ax.plot([r["center_omega_n"] for r in sel], [r["trace"] for r in sel], mk,
                    mfc="none", color=c, ms=3, label=f"{k} {orient}")
ax.axhline(-2, color="0.5", lw=0.7, ls="--")
ax.axhline(2, color="0.5", lw=0.7, ls="--")
ax.set_xlabel(r"centre $\omega/n$")
ax.set_ylabel("trace of the one-orbit Jacobian at the centre")
ax.set_xlim(omega_min, omega_max)
ax.legend(fontsize=7)
med = {k: np.median([r["half_width_omega_n"] for r in rows if r["kind"] == k])
       for k in COL if any(r["kind"] == k for r in rows)}
ax.set_title("stability of the symmetric centres (elliptic: |trace| < 2)\nmedian ω "
             "half-width: " + ", ".join(f"{k} {v:.3f}" for k, v in med.items()) + " n",
             fontsize=9)

sec_i = scan["sec_index"]
for ax, (lo, hi) in zip(axs[1], zooms):
    lo, hi = max(lo, omega_min - 0.5), min(hi, omega_max + 0.5)
    if lo >= hi:
        ax.set_title("window outside the scan range", fontsize=10)
        continue
    for m, i in enumerate(sec_i):
        if lo <= scan["omega0"][i] <= hi:
            ax.plot(xmap(scan["sec_theta"][m]), scan["sec_omega"][m], ".", ms=0.8,
                    color=COL.get(str(scan["kind"][i]), "k"))
    for r in rows:
        if lo <= r["center_omega_n"] <= hi and r["kind"] != "switching":
            ax.annotate(r["commensurability"], (float(xmap(r["center_theta_rad"])) + 0.22,
                                                r["center_omega_n"]), fontsize=6, va="center")
    theta_omega_axes(ax, lo, hi)
    ax.set_title(f"sections of the stable starts, {lo:g}–{hi:g} n", fontsize=10)
fig.tight_layout()
outputs.savefig(fig, SECTION, "islands", mode)

# %% [markdown]
# ## Statistics

# %%
orbits = int(scan["orbits"]) + int(cent["orbits"])
cpu = float(scan["cpu_seconds"]) + float(cent["cpu_seconds"])
reg = [r for r in rows if r["kind"] == "regular"]


def lowest(orientation, elliptic=False):
    """Lowest centre spin of the regular islands of an orientation (stable centre only)."""
    return min((r["center_omega_n"] for r in reg if r["orientation"] == orientation
                and (r["elliptic"] or not elliptic)), default=None)


stats = {
    "n_islands": len(rows),
    "n_regular": kinds.count("regular"),
    "n_switching": kinds.count("switching"),
    "n_jumping": kinds.count("jumping"),
    "n_regular_aligned": sum(r["orientation"] == "aligned" for r in reg),
    "n_regular_sidewise": sum(r["orientation"] == "sidewise" for r in reg),
    "n_resonances": len(resonances),
    "n_single_start_islands": sum(r["n_starts"] == 1 for r in rows),
    "scan_step_n": scan_step,
    "scan_range_n": [omega_min, omega_max],
    "scan_lines_rad": list(thetas),
    "n_orbits": n_orbits,
    "n_starts": len(starts),
    "n_stable_starts": int(scan["stable"].sum()),
    "n_centres_refined": len(ref_idx) - n_moved,
    "n_regular_elliptic": sum(bool(r["elliptic"]) for r in reg),
    "lowest_regular_aligned_n": lowest("aligned"),
    "lowest_regular_sidewise_n": lowest("sidewise"),
    "lowest_regular_elliptic_aligned_n": lowest("aligned", elliptic=True),
    "lowest_regular_elliptic_sidewise_n": lowest("sidewise", elliptic=True),
    "switching_commensurabilities": sorted({r["commensurability"] for r in rows
                                            if r["kind"] == "switching"}),
    "jumping_islands": [dict(commensurability=r["commensurability"],
                             center_omega_n=r["center_omega_n"],
                             levels=[r["omega_level_high_n"], r["omega_level_low_n"]],
                             line_theta_rad=r["line_theta_rad"])
                        for r in rows if r["kind"] == "jumping"],
    "captures_on_catalogue_fraction": cap_fraction,
    "captures_on_catalogue_fraction_in_range": cap_fraction_in_range,
    "captures_note": cap_note,
    "catalogue_csv": str(csv_path.relative_to(paths.project_root())),
    "orbits_integrated": orbits,
    "compute_wall_seconds": float(scan["wall_seconds"]) + float(cent["wall_seconds"]),
    "compute_cpu_seconds": cpu,
    "ms_per_orbit": 1e3 * cpu / max(1, orbits),
    "workers": workers,
}
{k: v for k, v in stats.items() if k != "jumping_islands"}

# %%
stats["wall_seconds"] = time.perf_counter() - t_start
outputs.save_results(SECTION, mode, stats,
                    parameters=dict(omega_min=omega_min, omega_max=omega_max, scan_step=scan_step,
                                    thetas=list(thetas), n_orbits=n_orbits, half_range=half_range,
                                    psi_max=psi_max, max_order=max_order,
                                    refine_centres=refine_centres, zooms=zooms))
