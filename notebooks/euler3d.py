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
# # The 964:1 resonance in full 3D (paper §5, Fig. 8)
#
# §5 of the paper ("Inroads into the full 3D case") leaves the planar model, in which
# the C axis is held normal to the orbit, and integrates Euler's equations for the
# three body rates together with the orientation, with the solar gravity-gradient
# torque:
#
# $$ I\,\dot{\boldsymbol\Omega} + \boldsymbol\Omega\times(I\boldsymbol\Omega)
#    = 3n^2 (a/r)^3\,\hat{\mathbf r}\times I\hat{\mathbf r}, $$
#
# $\hat{\mathbf r}$ the unit vector to the Sun in body axes, principal moments
# A < B < C from $(B-A)/C = 0.1611$, $(C-A)/B = 0.3423$, $(C-B)/A = 0.1918$.  From
# the aphelion start $y = (-0.01, -0.01, \pi)$ rad, $\Omega = (0.01, -0.005, 964)\,n$
# the paper integrates 300 orbits (1251 yr) and plots, at aphelia, $\Omega_3/n$ (left)
# and the "pitch" (right), finding a complex free libration of up to 0.024 n and
# 0.02 rad: the 964:1 resonance survives the obliquity wobble.  It adds that
# "significantly" larger initial deviations of the spin rates grow exponentially and
# spin out of control in about 200 orbits.
#
# **Computed here** (`hy51lib.euler3d.aphelion_section_3d`): the same equations, with
# a unit quaternion for the orientation (renormalised at every apse), integrated in
# the eccentric anomaly with the library's DOP853 stepper and landing exactly on the
# aphelia.  Angles are reported in the x–y′–z″ sequence R = R_x(y1) R_y(y2) R_z(y3)
# from the orbit frame (X toward perihelion, Z the orbit normal): y3 is the spin angle
# about C (the planar θ), y2 the **pitch** (the middle Tait–Bryan angle, tilting C
# toward the line of apsides), y1 the roll.  The paper does not state its angle
# sequence, so the libration of both tilts and of the obliquity (angle of C from the
# orbit normal) is reported.
#
# 1. **Fig. 8**: the paper's start, 300 orbits; the libration of Ω3 and of the pitch,
#    each as half the peak-to-peak range and as the largest deviation, also for the
#    rate of the spin angle dy3/dt (not the same as Ω3 once C is tilted).
# 2. **Escape experiment**: the paper's escape claim, tested.  The deviations from the
#    pure planar state y = (0, 0, π), Ω = (0, 0, 964 n) are scaled by a factor, in
#    four families (the paper's deviations all together, the transverse rates alone,
#    the tilts alone, an offset of Ω3), on a grid and then by bisection, in parallel
#    through `hy51lib.run.ensemble.run_tasks`.

# %% tags=["parameters"]
mode = "paper"
angles0 = [-0.01, -0.01, 3.141592653589793]   # (y1, y2, y3) at aphelion, rad: the paper's start
omega0 = [0.01, -0.005, 964.0]                # (Ω1, Ω2, Ω3), units of n
n_orbits = 300
rtol = 1e-12
atol = 1e-12
# Escape experiment: scale factor grids (geometric) per family, orbits per trial.
escape_orbits_max = 300
escape_grid_points = 8
escape_families = ["paper", "rates", "tilts", "omega3"]
escape_scale_max = {"paper": 30.0, "rates": 500.0, "tilts": 30.0, "omega3": 50.0}
escape_bisect_steps = 3      # geometric bisections of the first escaping grid interval
spin_out_omega3_n = 1.0      # spun out: |Ω3 − 964 n| > this ...
spin_out_obliquity_rad = 0.5 # ... or the obliquity moved by more than this from its start
leave_phase_rad = 0.7853981633974483  # left 964:1: |y3 (mod π, centred)| > π/4
n_workers = 0                # threads (0: all cores)

# %%
import math
import time

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from hy51lib import HY51_3D, euler3d, planar
from hy51lib.run import ensemble, store
from hy51lib.run import outputs, paths
from hy51lib.core.dop853 import INTEGRATOR_VERSION

SECTION = "euler3d"
P = paths.folders(mode)
BODY = HY51_3D
A, B, C = BODY.moments
workers = int(n_workers) or ensemble.default_workers()
t_start = time.perf_counter()
print(f"moments A, B, C = {A:.6f}, {B:.6f}, {C:.6f} (C = 1); (B-A)/C = {(B - A) / C:.4f}, "
      f"(C-A)/B = {(C - A) / B:.4f}, (C-B)/A = {(C - B) / A:.4f}")

# %% [markdown]
# The three published ratios over-determine the two shape numbers A/C and B/C; the
# library takes the least-squares solution (`hy51lib.body.moments_from_ratios`), which
# reproduces each ratio to about 1e-4 (printed above).
#
# ## 1. The paper's start (Fig. 8), cached on disk by a hash of every input

# %%
key = dict(section=SECTION, part="fig8", angles0=list(angles0), omega0=list(omega0),
           n_orbits=n_orbits, rtol=rtol, atol=atol, body=BODY, integrator=INTEGRATOR_VERSION,
           model="euler3d-1")


def compute_fig8():
    t0 = time.perf_counter()
    ang, om = euler3d.aphelion_section_3d(angles0, omega0, n_orbits, BODY, rtol=rtol, atol=atol)
    return dict(angles=ang, omega=om, seconds=time.perf_counter() - t0)


fig8 = store.memo(P["cache"], SECTION, key, compute_fig8)
ang, om = fig8["angles"], fig8["omega"]
ms_per_orbit = 1e3 * float(fig8["seconds"]) / max(n_orbits, 1)
print(f"{n_orbits} orbits in {float(fig8['seconds']):.1f} s: {ms_per_orbit:.1f} ms per orbit")

# %% [markdown]
# ### Libration measures
# *Half peak-to-peak* is (max − min)/2 over the 301 aphelia; *largest deviation* is
# max |x − x_ref| with x_ref = 964 n for the rates and 0 for the tilts.  The rate of
# the spin angle follows from the body rates by the kinematics of the sequence,
# dy3/dt = Ω3 − (dy1/dt) sin y2 (`euler3d.angle_rates`).  The resonant phase is y3
# mod π, centred on the island (y3 ≡ π ≡ 0 mod π at aphelion).

# %%
def half_p2p(x):
    return 0.5 * float(np.max(x) - np.min(x))


def max_dev(x, ref):
    return float(np.max(np.abs(np.asarray(x) - ref)))


def phase(y3):
    """y3 mod π, centred on 0 (the aligned island at aphelion), in [−π/2, π/2)."""
    return np.mod(np.asarray(y3) + math.pi / 2, math.pi) - math.pi / 2


rates = euler3d.angle_rates(ang, om)
obl = euler3d.obliquity(ang)
phi = phase(ang[:, 2])
w3_ref = float(omega0[2])
lib = {
    "omega3_half_p2p_n": half_p2p(om[:, 2]),
    "omega3_max_deviation_n": max_dev(om[:, 2], w3_ref),
    "spin_rate_half_p2p_n": half_p2p(rates[:, 2]),
    "spin_rate_max_deviation_n": max_dev(rates[:, 2], w3_ref),
    "pitch_half_p2p_rad": half_p2p(ang[:, 1]),
    "pitch_max_abs_rad": max_dev(ang[:, 1], 0.0),
    "roll_half_p2p_rad": half_p2p(ang[:, 0]),
    "roll_max_abs_rad": max_dev(ang[:, 0], 0.0),
    "obliquity_min_rad": float(obl.min()),
    "obliquity_max_rad": float(obl.max()),
    "phase_max_abs_rad": float(np.max(np.abs(phi))),
    "transverse_rate_max_n": float(np.max(np.hypot(om[:, 0], om[:, 1]))),
    "omega3_mean_n": float(np.mean(om[:, 2])),
}
lib

# %%
paper_omega3, paper_pitch = 0.024, 0.02
cand_w = {"half the peak-to-peak of Ω3": lib["omega3_half_p2p_n"],
          "the largest deviation of Ω3 from 964 n": lib["omega3_max_deviation_n"],
          "half the peak-to-peak of dy3/dt": lib["spin_rate_half_p2p_n"],
          "the largest deviation of dy3/dt from 964 n": lib["spin_rate_max_deviation_n"]}
cand_p = {"half the peak-to-peak of the pitch y2": lib["pitch_half_p2p_rad"],
          "the largest |y2|": lib["pitch_max_abs_rad"],
          "half the peak-to-peak of the roll y1": lib["roll_half_p2p_rad"],
          "the largest |y1|": lib["roll_max_abs_rad"],
          "the largest obliquity": lib["obliquity_max_rad"]}
best_w = min(cand_w, key=lambda k: abs(math.log(cand_w[k] / paper_omega3)))
best_p = min(cand_p, key=lambda k: abs(math.log(cand_p[k] / paper_pitch)))
stable = bool(lib["phase_max_abs_rad"] < leave_phase_rad
              and lib["omega3_max_deviation_n"] < spin_out_omega3_n)
lines = ["| measure | ours | paper | ratio |", "|---|---|---|---|"]
lines += [f"| {k} | {v:.4f} n | {paper_omega3} n | {v / paper_omega3:.2f} |" for k, v in cand_w.items()]
lines += [f"| {k} | {v:.4f} rad | {paper_pitch} rad | {v / paper_pitch:.2f} |" for k, v in cand_p.items()]
w3 = om[:, 2]
if w3.max() <= w3_ref + 1e-6:
    side = f"Ω3 never rises above its starting {w3_ref:g} n (range {w3.min() - w3_ref:+.4f} … 0 n)"
elif w3.min() >= w3_ref - 1e-6:
    side = f"Ω3 never falls below its starting {w3_ref:g} n (range 0 … {w3.max() - w3_ref:+.4f} n)"
else:
    side = f"Ω3 ranges over {w3.min() - w3_ref:+.4f} … {w3.max() - w3_ref:+.4f} n about {w3_ref:g} n"
ratio_w = lib["omega3_max_deviation_n"] / lib["omega3_half_p2p_n"]
if "roll" in best_p:
    who = ("so the paper's 'pitch' is more likely the other tilt of its (unstated) sequence, "
           "our roll")
elif "obliquity" in best_p:
    who = "so the paper's 'pitch' is most like the total tilt of C, the obliquity"
else:
    who = "consistent with the paper's 'pitch' being the middle angle, our y2"
display(Markdown("\n".join(lines) + "\n\n" + (
    f"The paper's 0.024 n is closest to **{best_w}** ({cand_w[best_w]:.4f} n, ratio "
    f"{cand_w[best_w] / paper_omega3:.2f}).  The two Ω3 measures differ by a factor "
    f"{ratio_w:.2f} because {side}, with mean {lib['omega3_mean_n']:.4f} n; the rate of the spin "
    f"angle dy3/dt, which also carries the nutation through (dy1/dt) sin y2, swings by "
    f"±{lib['spin_rate_half_p2p_n']:.4f} n.  Of the angle measures the closest to the paper's "
    f"0.02 rad is **{best_p}** ({cand_p[best_p]:.4f} rad, ratio {cand_p[best_p] / paper_pitch:.2f}): "
    f"our pitch y2 librates by ±{lib['pitch_half_p2p_rad']:.4f} rad and the roll y1 by "
    f"±{lib['roll_half_p2p_rad']:.4f} rad, {who}.  "
    f"The resonant phase stays within ±{lib['phase_max_abs_rad']:.4f} rad of the island "
    f"centre over all {n_orbits} orbits: the 964:1 resonance is "
    f"{'**stable** in 3D from this start, as the paper finds' if stable else '**not** stable in 3D from this start, unlike the paper'}.  "
    f"The transverse rates, started at 0.01 n, are driven by the perihelion torques on the "
    f"tilted body to up to {lib['transverse_rate_max_n']:.1f} n at aphelia (C nutates about "
    f"the angular momentum by ≈ A·|Ω⊥|/(C Ω3) ≈ {lib['transverse_rate_max_n'] * A / (C * w3_ref):.3f} rad).")))

# %% [markdown]
# ### Fig. 8: Ω3/n (left) and the pitch (right) at aphelia

# %%
k = np.arange(ang.shape[0])
fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
axs[0].plot(k, om[:, 2], ".", ms=3, color="tab:blue")
axs[0].set_xlabel("orbit number")
axs[0].set_ylabel(r"$\Omega_3 / n$ at aphelion")
axs[0].ticklabel_format(axis="y", useOffset=False)
axs[1].plot(k, ang[:, 1], ".", ms=3, color="tab:red")
axs[1].set_xlabel("orbit number")
axs[1].set_ylabel(r"pitch $y_2$ at aphelion (rad)")
fig.suptitle(f"2006 HY51, 964:1 in 3D: Ω3 ± {lib['omega3_half_p2p_n']:.4f} n, "
             f"pitch ± {lib['pitch_half_p2p_rad']:.4f} rad", fontsize=10)
fig.tight_layout()
outputs.savefig(fig, SECTION, "fig8", mode)

# %% [markdown]
# The other angles (not in the paper): roll y1, obliquity, the resonant phase and the
# transverse body rates at aphelia.

# %%
fig, axs = plt.subplots(2, 2, figsize=(10, 5.6), sharex=True)
axs[0, 0].plot(k, ang[:, 0], ".", ms=2, label="roll y1")
axs[0, 0].plot(k, ang[:, 1], ".", ms=2, label="pitch y2")
axs[0, 0].legend(fontsize=8)
axs[0, 0].set_ylabel("tilt angle (rad)")
axs[0, 1].plot(k, obl, ".", ms=2, color="k")
axs[0, 1].set_ylabel("obliquity of C (rad)")
axs[1, 0].plot(k, phi, ".", ms=2, color="tab:green")
axs[1, 0].set_ylabel(r"$y_3$ mod $\pi$ (rad)")
axs[1, 1].plot(k, om[:, 0], ".", ms=2, label=r"$\Omega_1$")
axs[1, 1].plot(k, om[:, 1], ".", ms=2, label=r"$\Omega_2$")
axs[1, 1].legend(fontsize=8)
axs[1, 1].set_ylabel("body rate / n")
for a in axs[1]:
    a.set_xlabel("orbit number")
fig.tight_layout()
outputs.savefig(fig, SECTION, "angles", mode)

# %% [markdown]
# ## 2. Escape experiment
#
# **What is varied.**  The deviation of a start from the pure planar resonant state
# y = (0, 0, π), Ω = (0, 0, 964 n) is the 5-vector (y1, y2, Ω1, Ω2, Ω3 − 964 n);
# the paper's start has (−0.01 rad, −0.01 rad, 0.01 n, −0.005 n, 0).  A start of
# family *f* at scale *s* multiplies part of it by *s*:
#
# | family | scaled by s | s up to | largest initial value |
# |---|---|---|---|
# | paper | all four of the paper's deviations | 30 | tilts 0.3 rad, Ω1 = 0.3 n |
# | rates | Ω1, Ω2 only (tilts as the paper) | 500 | Ω1 = 5 n, Ω2 = −2.5 n |
# | tilts | y1, y2 only (rates as the paper) | 30 | tilts 0.3 rad each |
# | omega3 | Ω3 − 964 n = 0.01 n · s | 50 | Ω3 = 964.5 n |
#
# (the upper ends are the `escape_scale_max` parameter).  **Spun out** is defined as
# the first aphelion with |Ω3 − 964 n| > 1 n (six planar island half-widths, 0.17 n)
# or with the obliquity moved by more than 0.5 rad from its start; **left 964:1** is
# the first aphelion with the resonant phase |y3 mod π| > π/4 (almost four planar
# half-widths, 0.21 rad: the phase circulates).  Each family is scanned on a
# geometric grid of scales, then the first escaping interval is bisected
# geometrically.  Every trial is one full integration of `escape_orbits_max` orbits.

# %%
UNIT = {"paper": np.array([-0.01, -0.01, 0.01, -0.005, 0.0]),
        "rates": np.array([0.0, 0.0, 0.01, -0.005, 0.0]),
        "tilts": np.array([-0.01, -0.01, 0.0, 0.0, 0.0]),
        "omega3": np.array([0.0, 0.0, 0.0, 0.0, 0.01])}
BASE = {"paper": np.zeros(5),
        "rates": np.array([-0.01, -0.01, 0.0, 0.0, 0.0]),
        "tilts": np.array([0.0, 0.0, 0.01, -0.005, 0.0]),
        "omega3": np.array([-0.01, -0.01, 0.01, -0.005, 0.0])}
VARIED = {"paper": "(y1, y2, Ω1, Ω2) = s × (−0.01 rad, −0.01 rad, 0.01 n, −0.005 n), Ω3 = 964 n",
          "rates": "(Ω1, Ω2) = s × (0.01, −0.005) n; y1 = y2 = −0.01 rad, Ω3 = 964 n",
          "tilts": "(y1, y2) = s × (−0.01, −0.01) rad; Ω1 = 0.01 n, Ω2 = −0.005 n, Ω3 = 964 n",
          "omega3": "Ω3 = 964 n + s × 0.01 n; the paper's tilts and transverse rates"}


def start(family, s):
    d = BASE[family] + s * UNIT[family]
    return [d[0], d[1], math.pi], [d[2], d[3], 964.0 + d[4]]


def probe(task):
    """One trial: (family, scale) -> spin-out and leave-resonance orbits (-1: never)."""
    family, s = task
    y0, w0 = start(family, s)
    a, w = euler3d.aphelion_section_3d(y0, w0, escape_orbits_max, BODY, rtol=rtol, atol=atol)
    ob = euler3d.obliquity(a)
    ph = phase(a[:, 2])
    out = (np.abs(w[:, 2] - 964.0) > spin_out_omega3_n) | (np.abs(ob - ob[0]) > spin_out_obliquity_rad)
    leave = np.abs(ph) > leave_phase_rad
    return dict(family=family, scale=float(s),
                spin_out=int(np.argmax(out)) if out.any() else -1,
                leave=int(np.argmax(leave)) if leave.any() else -1,
                max_dev=float(np.max(np.abs(w[:, 2] - 964.0))),
                max_dobl=float(np.max(np.abs(ob - ob[0]))),
                omega3=w[:, 2].astype(np.float32), obl=ob.astype(np.float32),
                phase=ph.astype(np.float32))


def pack(results):
    fam = np.array([escape_families.index(r["family"]) for r in results], dtype=np.int64)
    d = dict(family=fam, **{f: np.array([r[f] for r in results])
                            for f in ("scale", "spin_out", "leave", "max_dev", "max_dobl")})
    for f in ("omega3", "obl", "phase"):
        d[f] = np.stack([r[f] for r in results]) if results else np.empty((0, escape_orbits_max + 1))
    return d


def unpack(d):
    rows = []
    for i in range(d["scale"].size):
        rows.append(dict(family=escape_families[int(d["family"][i])], scale=float(d["scale"][i]),
                         spin_out=int(d["spin_out"][i]), leave=int(d["leave"][i]),
                         max_dev=float(d["max_dev"][i]), max_dobl=float(d["max_dobl"][i]),
                         omega3=d["omega3"][i], obl=d["obl"][i], phase=d["phase"][i]))
    return rows


grids = {f: np.geomspace(1.0, float(escape_scale_max[f]), int(escape_grid_points))
         for f in escape_families}
esc_key = dict(section=SECTION, part="escape-scan", grids={f: g for f, g in grids.items()},
               unit={f: UNIT[f] for f in escape_families}, base={f: BASE[f] for f in escape_families},
               n_orbits=escape_orbits_max, rtol=rtol, atol=atol, body=BODY,
               criteria=[spin_out_omega3_n, spin_out_obliquity_rad, leave_phase_rad],
               integrator=INTEGRATOR_VERSION, model="euler3d-1")


def compute_scan():
    t0 = time.perf_counter()
    tasks = [(f, s) for f in escape_families for s in grids[f]]
    res = ensemble.run_tasks(probe, tasks, n_workers=workers, batch_size=1, desc="escape scan")
    d = pack(res)
    d["seconds"] = time.perf_counter() - t0
    return d


scan = store.memo(P["cache"], SECTION + "-scan", esc_key, compute_scan)
scan_rows = unpack(scan)
print(f"scan: {len(scan_rows)} trials of {escape_orbits_max} orbits in {float(scan['seconds']):.0f} s")

# %% [markdown]
# Bisection of the first escaping grid interval of each family (the families run in
# parallel, each one sequentially).

# %%
def bisect_family(family):
    rows = sorted([r for r in scan_rows if r["family"] == family], key=lambda r: r["scale"])
    first = next((i for i, r in enumerate(rows) if r["spin_out"] >= 0), None)
    if first is None or first == 0:
        return []
    lo, hi = rows[first - 1]["scale"], rows[first]["scale"]
    extra = []
    for _ in range(int(escape_bisect_steps)):
        mid = math.sqrt(lo * hi)
        r = probe((family, mid))
        extra.append(r)
        if r["spin_out"] >= 0:
            hi = mid
        else:
            lo = mid
    return extra


def compute_bisect():
    t0 = time.perf_counter()
    res = ensemble.run_tasks(bisect_family, escape_families, n_workers=workers, batch_size=1,
                             desc="bisection")
    d = pack([r for fam in res for r in fam])
    d["seconds"] = time.perf_counter() - t0
    return d


bis = store.memo(P["cache"], SECTION + "-bisect", dict(esc_key, part="escape-bisect",
                                                       steps=int(escape_bisect_steps)),
                 compute_bisect)
all_rows = scan_rows + unpack(bis)
print(f"bisection: {bis['scale'].size} more trials in {float(bis['seconds']):.0f} s")

# %% [markdown]
# The same Ω3-offset family in the planar model (σ = (B−A)/C, the tilts and
# transverse rates dropped), for comparison: the planar 964:1 island is ≈ 0.17 n wide.

# %%
FLAT = BODY.replace(moments=None, sigma=BODY.sigma)


def planar_probe(s):
    th, w = planar.aphelion_section(math.pi, 964.0 + 0.01 * s, escape_orbits_max, FLAT,
                                    rtol=rtol, atol=atol)
    out = np.abs(w - 964.0) > spin_out_omega3_n
    leave = np.abs(phase(th)) > leave_phase_rad
    return (int(np.argmax(out)) if out.any() else -1, int(np.argmax(leave)) if leave.any() else -1)


def compute_planar():
    res = ensemble.run_tasks(planar_probe, list(grids["omega3"]), n_workers=workers, progress=False)
    scales = [float(x) for x in grids["omega3"]]
    first = next((i for i, r in enumerate(res) if r[0] >= 0), None)
    if first:
        lo, hi = scales[first - 1], scales[first]
        for _ in range(int(escape_bisect_steps)):
            mid = math.sqrt(lo * hi)
            r = planar_probe(mid)
            scales.append(mid)
            res.append(r)
            lo, hi = (lo, mid) if r[0] >= 0 else (mid, hi)
    return dict(scale=np.array(scales), res=np.array(res, dtype=np.int64).reshape(-1, 2))


planar_cmp = store.memo(P["cache"], SECTION + "-planar", dict(esc_key, part="planar-omega3-bisect",
                                                              steps=int(escape_bisect_steps)),
                        compute_planar)
planar_rows = sorted([dict(scale=float(x), spin_out=int(r[0]), leave=int(r[1]))
                      for x, r in zip(planar_cmp["scale"], planar_cmp["res"])],
                     key=lambda r: r["scale"])
planar_rows

# %% [markdown]
# ### Results per family

# %%
def family_summary(family):
    rows = sorted([r for r in all_rows if r["family"] == family], key=lambda r: r["scale"])
    esc = [r for r in rows if r["spin_out"] >= 0]
    first = esc[0] if esc else None
    stable_above = [r["scale"] for r in rows if first and r["scale"] > first["scale"] and r["spin_out"] < 0]
    below = [r["scale"] for r in rows if first and r["scale"] < first["scale"]]
    d0 = UNIT[family]
    return {
        "varied": VARIED[family],
        "unit_deviation": {"y1_rad": d0[0], "y2_rad": d0[1], "omega1_n": d0[2], "omega2_n": d0[3],
                           "omega3_minus_964_n": d0[4]},
        "scale_range": [float(grids[family][0]), float(grids[family][-1])],
        "scales": [r["scale"] for r in rows],
        "spin_out_orbit": [r["spin_out"] if r["spin_out"] >= 0 else None for r in rows],
        "leave_resonance_orbit": [r["leave"] if r["leave"] >= 0 else None for r in rows],
        "max_omega3_deviation_n": [r["max_dev"] for r in rows],
        "max_obliquity_change_rad": [r["max_dobl"] for r in rows],
        "escape_scale_factor": first["scale"] if first else None,
        "escape_orbits": first["spin_out"] if first else None,
        "escape_bracket": [max(below) if below else None, first["scale"]] if first else None,
        "stable_above_threshold": stable_above,
    }


summ = {f: family_summary(f) for f in escape_families}
lines = ["| family | scales searched | smallest spun-out scale | spins out after (orbits) | "
         "left 964:1 after (orbits) | non-escaping scales above it |", "|---|---|---|---|---|---|"]
for f, s in summ.items():
    rng = f"{s['scale_range'][0]:g} – {s['scale_range'][1]:g}"
    sf = s["escape_scale_factor"]
    if sf is None:
        lines.append(f"| {f} | {rng} | none | — | — | — |")
        continue
    lo = s["escape_bracket"][0]
    thr = f"{sf:.3g} (above {lo:.3g})" if lo else f"{sf:.3g} (the smallest tried)"
    lv = s["leave_resonance_orbit"][s["scales"].index(sf)]
    above = ", ".join(f"{x:.3g}" for x in s["stable_above_threshold"]) or "—"
    lines.append(f"| {f} | {rng} | {thr} | {s['escape_orbits']} | {lv} | {above} |")
display(Markdown("\n".join(lines)))

# %%
fig, axs = plt.subplots(1, 2, figsize=(11, 4))
for j, f in enumerate(escape_families):
    rows = sorted([r for r in all_rows if r["family"] == f], key=lambda r: r["scale"])
    s = np.array([r["scale"] for r in rows])
    so = np.array([r["spin_out"] if r["spin_out"] >= 0 else np.nan for r in rows], dtype=float)
    axs[0].plot(s, so, "o-", color=f"C{j}", label=f)
    never = np.isnan(so)
    axs[0].plot(s[never], np.full(never.sum(), escape_orbits_max * (1.04 + 0.04 * j)), "v", color=f"C{j}",
                mfc="none")
axs[0].axhline(escape_orbits_max, color="0.7", lw=0.8)
axs[0].set_xscale("log")
axs[0].set_xlabel("scale factor s of the deviations")
axs[0].set_ylabel("spun out after (orbits)")
axs[0].set_title("open triangles: not spun out within the run", fontsize=9)
axs[0].legend(fontsize=8)
fam = summ["paper"]
if fam["escape_scale_factor"]:
    r_out = next(r for r in all_rows if r["family"] == "paper" and r["scale"] == fam["escape_scale_factor"])
    axs[1].plot(r_out["omega3"], ".", ms=2, color="tab:red", label=f"paper ×{r_out['scale']:.3g} (spins out)")
    lo = fam["escape_bracket"][0]
    if lo:
        r_in = next(r for r in all_rows if r["family"] == "paper" and r["scale"] == lo)
        axs[1].plot(r_in["omega3"], ".", ms=2, color="tab:blue", label=f"paper ×{lo:.3g} (stays)")
axs[1].plot(om[:, 2], ".", ms=2, color="k", label="paper start")
axs[1].set_xlabel("orbit number")
axs[1].set_ylabel(r"$\Omega_3 / n$ at aphelion")
axs[1].ticklabel_format(axis="y", useOffset=False)
axs[1].legend(fontsize=8)
fig.tight_layout()
outputs.savefig(fig, SECTION, "escape", mode)

# %% [markdown]
# ### Does the deviation grow exponentially before the escape?
# For the smallest spun-out start of each family and, for contrast, the largest one
# below it that stays: the envelope of the resonant phase (max |y3 mod π| over
# consecutive windows of 20 orbits), and the e-folding time of a straight-line fit of
# its logarithm over the windows up to the one in which the phase leaves 964:1
# (with the fit's R²: near 1 for a clean exponential).

# %%
WIN = 20


def phase_envelope(r):
    ph = np.abs(np.asarray(r["phase"], dtype=float))
    nw = ph.size // WIN
    return np.array([ph[j * WIN:(j + 1) * WIN].max() for j in range(nw)])


growth = {}
fig, ax = plt.subplots(figsize=(7, 3.4))
for j, f in enumerate(escape_families):
    s = summ[f]
    if not s["escape_scale_factor"]:
        continue
    r = next(r for r in all_rows if r["family"] == f and r["scale"] == s["escape_scale_factor"])
    env = phase_envelope(r)
    jl = min(env.size - 1, r["leave"] // WIN) if r["leave"] >= 0 else env.size - 1
    kc = (np.arange(env.size) + 0.5) * WIN
    g = {"window_orbits": WIN, "phase_envelope_first_rad": float(env[0]),
         "phase_envelope_at_leave_rad": float(env[jl]), "leave_orbit": r["leave"]}
    if jl >= 2:
        coef = np.polyfit(kc[:jl + 1], np.log(env[:jl + 1]), 1)
        fit = np.polyval(coef, kc[:jl + 1])
        res = np.log(env[:jl + 1]) - fit
        tot = np.log(env[:jl + 1]) - np.log(env[:jl + 1]).mean()
        g["efold_orbits"] = float(1.0 / coef[0]) if coef[0] > 0 else None
        g["r2"] = float(1.0 - np.sum(res ** 2) / np.sum(tot ** 2)) if np.sum(tot ** 2) > 0 else None
    growth[f] = g
    ax.semilogy(kc, env, "o-", color=f"C{j}", ms=3, label=f"{f} ×{r['scale']:.3g} (leaves)")
    lo = s["escape_bracket"][0]
    if lo:
        r_in = next(r for r in all_rows if r["family"] == f and r["scale"] == lo)
        ax.semilogy(kc, phase_envelope(r_in), ":", color=f"C{j}", label=f"{f} ×{lo:.3g} (stays)")
ax.axhline(leave_phase_rad, color="0.6", lw=0.8)
ax.text(2, leave_phase_rad * 1.05, "left 964:1", fontsize=7, color="0.4")
ax.set_xlabel("orbit number")
ax.set_ylabel(f"max |y3 mod π| per {WIN} orbits (rad)")
ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
outputs.savefig(fig, SECTION, "growth", mode)
growth

# %%
n_tr = len(all_rows)
any_esc = {f: s for f, s in summ.items() if s["escape_scale_factor"]}
if not any_esc:
    txt = (f"**Nothing spun out.**  None of the {n_tr} trials ({escape_orbits_max} orbits each; "
           + "; ".join(f"{f}: s = {s['scale_range'][0]:g}–{s['scale_range'][1]:g}" for f, s in summ.items())
           + ") met the spin-out criterion.  The paper's claim is not reproduced within this range.")
else:
    parts = []
    for f, s in any_esc.items():
        g = growth.get(f, {})
        ef, r2 = g.get("efold_orbits"), g.get("r2")
        lo = s["escape_bracket"][0]
        stays = f"s = {lo:.3g} stays" if lo else "the smallest scale tried"
        parts.append(f"*{f}*: s = {s['escape_scale_factor']:.3g} ({stays}) spins out after "
                     f"{s['escape_orbits']} orbits, its phase having left 964:1 at orbit {g.get('leave_orbit')}"
                     + (f"; the phase envelope grew from {g['phase_envelope_first_rad']:.2f} rad with an "
                        f"e-folding of ≈ {ef:.0f} orbits (R² = {r2:.2f})" if ef and r2 is not None else
                        f"; the phase envelope did not grow steadily before (from "
                        f"{g.get('phase_envelope_first_rad', float('nan')):.2f} rad)"))
    none = [f for f in summ if f not in any_esc]
    txt = (f"Of {n_tr} trials of {escape_orbits_max} orbits, the smallest spun-out scale per family: "
           + "; ".join(parts) + "."
           + (f"  Nothing spun out in the {', '.join(none)} famil{'y' if len(none) == 1 else 'ies'} "
              f"(s up to {', '.join(str(summ[f]['scale_range'][1]) for f in none)})." if none else ""))
    p3 = [r for r in planar_rows if r["spin_out"] >= 0]
    if "omega3" in summ:
        txt += (f"  In the planar model the Ω3 offset first spins out at s = {p3[0]['scale']:.3g} "
                f"(Ω3 − 964 = {0.01 * p3[0]['scale']:.3g} n; the largest staying offset below it is "
                f"{0.01 * max([r['scale'] for r in planar_rows if r['scale'] < p3[0]['scale']] or [float('nan')]):.3g} n), "
                f"after {p3[0]['spin_out']} orbits."
                if p3 else "  In the planar model no Ω3 offset of the grid spins out.")
    pa, ti, ra = summ.get("paper"), summ.get("tilts"), summ.get("rates")
    if pa and ti and pa["escape_scale_factor"] and ti["escape_scale_factor"]:
        same = math.isclose(pa["escape_scale_factor"], ti["escape_scale_factor"], rel_tol=0.05)
        txt += (f"  The paper-direction threshold {'equals' if same else 'differs from'} the tilts-only one "
                f"({pa['escape_scale_factor']:.3g} vs {ti['escape_scale_factor']:.3g}, i.e. tilts of "
                f"≈ {0.01 * ti['escape_scale_factor']:.2f} rad each)"
                + (": the tilts, not the transverse rates, decide" if same else "") + ".")
    if ra and not ra["escape_scale_factor"]:
        txt += (f"  Transverse rates up to |Ω1| = {0.01 * ra['scale_range'][1]:.3g} n never spin the body out: the "
                f"perihelion torques on the tilted body drive them to ≈ {lib['transverse_rate_max_n']:.0f} n "
                f"anyway.")
        causes = [c for f, c in (("tilts", "large *tilts*"),
                                 ("omega3", "an Ω3 offset beyond the planar island")) if f in any_esc]
        if causes:
            txt += (f"  So, within the ranges searched, the escape the paper describes happens for "
                    f"{' or '.join(causes)}, not for 'significantly' larger transverse spin rates.")
display(Markdown(txt))

# %% [markdown]
# ## Summary statistics

# %%
head = summ.get("paper") or next(iter(summ.values()))
stats = {
    "n_orbits": int(n_orbits),
    "omega3_libration_n": lib["omega3_half_p2p_n"],
    "pitch_libration_rad": lib["pitch_half_p2p_rad"],
    "stable": stable,
    "escape_scale_factor": head["escape_scale_factor"],
    "escape_orbits": head["escape_orbits"],
    "escape_search": {
        "criterion": (f"spun out: first aphelion with |Omega3 - 964 n| > {spin_out_omega3_n} n or "
                      f"|obliquity - obliquity(0)| > {spin_out_obliquity_rad} rad; left 964:1: "
                      f"|y3 mod pi (centred)| > {leave_phase_rad:.4f} rad"),
        "headline_family": "paper",
        "n_orbits_per_trial": int(escape_orbits_max),
        "n_trials": n_tr,
        "families": summ,
        "growth": growth,
        "planar_omega3": planar_rows,
        "wall_seconds": float(scan["seconds"]) + float(bis["seconds"]),
    },
    "ms_per_orbit": ms_per_orbit,
    "libration": lib,
    "omega3_max_deviation_n": lib["omega3_max_deviation_n"],
    "spin_rate_libration_n": lib["spin_rate_half_p2p_n"],
    "spin_rate_max_deviation_n": lib["spin_rate_max_deviation_n"],
    "pitch_max_abs_rad": lib["pitch_max_abs_rad"],
    "roll_libration_rad": lib["roll_half_p2p_rad"],
    "paper_measure_omega3": best_w,
    "paper_measure_pitch": best_p,
    "angle_sequence": "R = R_x(y1) R_y(y2) R_z(y3) (x-y'-z'', body to orbit frame); pitch = y2",
    "rtol": rtol,
    "atol": atol,
}
stats["compute_seconds"] = (float(fig8["seconds"]) + float(scan["seconds"]) + float(bis["seconds"]))
stats["wall_seconds"] = time.perf_counter() - t_start  # this execution (cached parts load)
outputs.save_results(SECTION, mode, stats,
                    parameters=dict(angles0=list(angles0), omega0=list(omega0), n_orbits=n_orbits,
                                    rtol=rtol, atol=atol, escape_orbits_max=escape_orbits_max,
                                    escape_grid_points=escape_grid_points,
                                    escape_families=list(escape_families),
                                    escape_scale_max=dict(escape_scale_max),
                                    escape_bisect_steps=escape_bisect_steps,
                                    spin_out_omega3_n=spin_out_omega3_n,
                                    spin_out_obliquity_rad=spin_out_obliquity_rad,
                                    leave_phase_rad=leave_phase_rad))
{k: v for k, v in stats.items() if k not in ("escape_search", "libration")}
