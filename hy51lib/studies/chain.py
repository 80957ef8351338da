"""The sidewise chain of three half-integer resonances near 964 n (paper §3, Fig. 4).

``compute`` runs the section's experiments by direct integration (``hy51lib.islands``):

1. a scan of the aphelion spin at theta_ap = ``theta_line`` (pi/2: the sidewise
   symmetry line), grouped into islands (``catalogue.group_islands``);
2. the symmetric periodic point of every sidewise kappa:2 island found, with the trace
   of its one-orbit Jacobian; the three adjacent islands (kappa, kappa + 2, kappa + 4)
   with elliptic centres nearest ``target``; their half-widths on both sides of both
   axes (``islands.measure_side``: ``bisect.ray_boundary`` of *stays in the island for
   n_orbits orbits*);
3. the aphelion sections of Fig. 4: each centre and ``n_per_island`` seeded random
   starts about it, within ``start_scale`` of its measured half-widths.

Every stage is memoised under ``run.paths.cache_folder(mode, "chain")``.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .. import HY51, catalogue, islands
from ..body import body_from_params, body_params
from .._validate import with_defaults, check_int, check_real, check_seed
from ..core.dop853 import INTEGRATOR_VERSION
from ..run import ensemble, paths, store

__all__ = ["SECTION", "DEFAULTS", "RESULT_KEYS", "validate", "compute"]

SECTION = "chain"

#: The paper's parameters (the notebook's ``parameters`` cell).
DEFAULTS = dict(
    mode="paper",
    **body_params(HY51),      # name, e, period_days, sigma, a_au: the paper's body
    theta_line=math.pi / 2,   # the scan line (rad)
    scan_lo=961.0,            # scan range (n)
    scan_hi=967.0,
    scan_step=0.05,           # (n)
    scan_orbits=100,          # orbits of a scan start (early exit for escapes)
    target=964.0,             # pick the three adjacent kappa:2 islands nearest this (n)
    n_orbits=200,             # orbits of the stay tests and of Fig. 4
    n_per_island=7,           # random starts per island in Fig. 4
    seed=1929,
    start_scale=1.3,          # random starts within +-start_scale half-widths
    omega_band=0.5,           # |omega - omega_c| allowed inside an island (n)
    step_theta=0.05,          # outward step along the rays (rad, n)
    step_omega=0.05,
    tol_theta=2e-3,           # bisection tolerances (rad, n)
    tol_omega=2e-3,
    max_theta=1.2,            # farthest distance searched along a ray (rad, n)
    max_omega=0.5,
    n_workers=0,              # 0: all cores
)

#: The statistics of ``results/<mode>/chain.json``, in the order they are written.
RESULT_KEYS = (
    "body", "centers_n", "commensurabilities", "half_widths_omega_n", "half_widths_theta_rad",
    "half_widths_omega_plus_n", "half_widths_omega_minus_n", "half_widths_theta_plus_rad",
    "half_widths_theta_minus_rad", "bisection_tolerance", "center_traces", "center_elliptic",
    "scan_centres", "center_labels", "n_resonances", "all_sidewise", "scan_islands",
    "scan_range_n", "scan_step_n", "scan_orbits", "n_orbits", "starts_in_island", "n_starts",
    "orbits_integrated", "compute_wall_seconds", "compute_cpu_seconds", "ms_per_orbit",
    "workers",
)


def validate(params):
    """Check the section's parameters; return them complete (defaults filled in).

    Parameters
    ----------
    params : dict
        Any subset of ``DEFAULTS``; the body as ``body.body_from_params`` reads it
        (``name``, ``e``, ``period_days``, ``sigma``, ``a_au``).

    Returns
    -------
    dict
        Every parameter of ``DEFAULTS``, as float/int/str.

    Raises
    ------
    ValueError
        An unknown name, or a value of the wrong type or out of its range (the message
        names the parameter and the range).  Nothing is computed or written before.
    """
    p = with_defaults(params, DEFAULTS)
    out = {"mode": paths.check_mode(p["mode"])}
    out.update(body_params(body_from_params(p)))
    th = check_real("theta_line", p["theta_line"], 0.0, math.pi)
    if abs(th - math.pi / 2) > 1e-9:
        # the chain is sidewise: its symmetric centres lie on theta_ap = pi/2 (mod pi)
        raise ValueError(f"theta_line must be pi/2 (rad, the sidewise symmetry line), got {th!r}")
    out["theta_line"] = th
    out["scan_lo"] = check_real("scan_lo", p["scan_lo"], 0.0, 1e5, lo_open=True)
    out["scan_hi"] = check_real("scan_hi", p["scan_hi"], out["scan_lo"], 1e5, lo_open=True)
    out["scan_step"] = check_real("scan_step", p["scan_step"], 0.0,
                                  out["scan_hi"] - out["scan_lo"], lo_open=True)
    out["scan_orbits"] = check_int("scan_orbits", p["scan_orbits"], 4)
    out["target"] = check_real("target", p["target"], 0.0, 1e5, lo_open=True)
    out["n_orbits"] = check_int("n_orbits", p["n_orbits"], 4)   # stays_in_island: >= 4
    out["n_per_island"] = check_int("n_per_island", p["n_per_island"], 0, 10_000)
    out["seed"] = check_seed(p["seed"])
    out["start_scale"] = check_real("start_scale", p["start_scale"], 0.0, 10.0, lo_open=True)
    out["omega_band"] = check_real("omega_band", p["omega_band"], 0.0, 10.0, lo_open=True)
    for name, hi in (("step_theta", math.pi), ("step_omega", 10.0),
                     ("tol_theta", math.pi), ("tol_omega", 10.0),
                     ("max_theta", math.pi), ("max_omega", 10.0)):
        out[name] = check_real(name, p[name], 0.0, hi, lo_open=True)
    out["n_workers"] = check_int("n_workers", p["n_workers"], 0, 1024)
    return out


def _scan(p, cache, base_key, workers):
    """Stage 1: the scan at theta_line (memoised): per-start verdicts, arrays of shape (n,)."""
    omegas = p["scan_lo"] + p["scan_step"] * np.arange(
        int(round((p["scan_hi"] - p["scan_lo"]) / p["scan_step"])) + 1)
    key = dict(section=SECTION + "-scan", theta_line=p["theta_line"], lo=p["scan_lo"],
               hi=p["scan_hi"], step=p["scan_step"], orbits=p["scan_orbits"], **base_key)

    def run():
        w0, c0 = time.perf_counter(), time.process_time()
        res = ensemble.run_tasks(islands.scan_task,
                                 [dict(theta0=p["theta_line"], omega0=float(w),
                                       n_orbits=p["scan_orbits"], body=base_key["body"])
                                  for w in omegas],
                                 n_workers=workers, desc="scan")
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

    return key, store.memo(cache, SECTION + "-scan", key, run)


def _centres(p, cache, base_key, workers, scan_key, side_k2, kappas):
    """Stage 2a: the symmetric periodic point of each sidewise kappa:2 island (memoised)."""
    key = dict(section=SECTION + "-centres", scan=scan_key, kappas=kappas, **base_key)

    def run():
        w0, c0 = time.perf_counter(), time.process_time()
        guesses = [0.5 * (side_k2[k]["omega_lo"] + side_k2[k]["omega_hi"]) for k in kappas]
        res = ensemble.run_tasks(islands.center_task,
                                 [dict(theta_a=p["theta_line"], omega_guess=g, body=base_key["body"])
                                  for g in guesses],
                                 n_workers=workers, desc="centres")
        return dict(ok=np.array(["error" not in r for r in res]),
                    omega=np.array([r.get("omega", np.nan) for r in res]),
                    trace=np.array([r.get("trace", np.nan) for r in res]),
                    comm=np.array([str(r.get("commensurability")) for r in res]),
                    orbits=40 * len(res),   # a centre search integrates about 40 orbits
                    wall_seconds=time.perf_counter() - w0, cpu_seconds=time.process_time() - c0)

    return store.memo(cache, SECTION + "-centres", key, run)


def _islands(p, cache, base_key, workers, scan_key, chosen, centre_of):
    """Stages 2b and 3: half-widths by bisection and the sections of Fig. 4 (memoised)."""
    key = dict(section=SECTION, chosen=list(chosen), scan=scan_key, n_orbits=p["n_orbits"],
               n_per_island=p["n_per_island"], seed=p["seed"], start_scale=p["start_scale"],
               omega_band=p["omega_band"], steps=[p["step_theta"], p["step_omega"]],
               tols=[p["tol_theta"], p["tol_omega"]], maxima=[p["max_theta"], p["max_omega"]],
               centres=[centre_of[k]["omega"] for k in chosen], **base_key)
    n_orbits, n_per = p["n_orbits"], p["n_per_island"]

    def run():
        w0, c0 = time.perf_counter(), time.process_time()
        centres = [centre_of[k] for k in chosen]
        isls = [islands.Island(c["commensurability"], p["theta_line"], c["omega"],
                               kind="regular", orientation="sidewise",
                               omega_band=p["omega_band"]) for c in centres]
        # four rays per island, in the order (theta +, theta -, omega +, omega -)
        sides = [dict(island=isl, axis=a, sign=s, step=st, tol=tol, max_distance=mx,
                      n_orbits=n_orbits, body=base_key["body"])
                 for isl in isls
                 for a, st, tol, mx in (("theta", p["step_theta"], p["tol_theta"], p["max_theta"]),
                                        ("omega", p["step_omega"], p["tol_omega"], p["max_omega"]))
                 for s in (+1, -1)]
        bounds = ensemble.run_tasks(islands.measure_side, sides, n_workers=workers,
                                    batch_size=1, desc="bisections")
        # Fig. 4: each centre itself (its verdict names the island) and random starts
        # about it, scaled by its measured half-widths; trial j*1000 + i of the seed,
        # so a start does not depend on n_per_island of the other islands.
        starts = []
        for j, isl in enumerate(isls):
            b = bounds[4 * j: 4 * j + 4]
            hw_t = 0.5 * (b[0]["value"] + b[1]["value"])
            hw_w = 0.5 * (b[2]["value"] + b[3]["value"])
            starts.append(dict(theta0=isl.theta_c, omega0=isl.omega_c, n_orbits=n_orbits,
                               island=isl, j=j, body=base_key["body"]))
            for i in range(n_per):
                rng = ensemble.trial_rng(p["seed"], j * 1000 + i)
                starts.append(dict(
                    theta0=isl.theta_c + p["start_scale"] * hw_t * rng.uniform(-1, 1),
                    omega0=isl.omega_c + p["start_scale"] * hw_w * rng.uniform(-1, 1),
                    n_orbits=n_orbits, island=isl, j=j, body=base_key["body"]))
        secs = ensemble.run_tasks(islands.section_task, starts, n_workers=workers,
                                  desc="Fig. 4")
        orbits = sum(b["orbits"] for b in bounds) + sum(s["orbits"] for s in secs)
        return dict(
            centre_omega=np.array([c["omega"] for c in centres]),
            centre_trace=np.array([c["trace"] for c in centres]),
            centre_comm=np.array([c["commensurability"] for c in centres]),
            side_island=np.repeat(np.arange(len(isls)), 4),
            side_axis=np.array([b["axis"] for b in bounds]),
            side_sign=np.array([b["sign"] for b in bounds]),
            side_inside=np.array([b["inside"] for b in bounds]),
            side_outside=np.array([np.nan if b["outside"] is None else b["outside"]
                                   for b in bounds]),
            side_found=np.array([b["found"] for b in bounds]),
            start_island=np.array([s["j"] for s in starts]),
            start_is_centre=np.array([i % (n_per + 1) == 0 for i in range(len(starts))]),
            theta_ap=np.array([s["theta_ap"] for s in secs]),
            omega_ap=np.array([s["omega_ap"] for s in secs]),
            labels=np.array([s["label"] for s in secs]),
            comms=np.array([str(s["commensurability"]) for s in secs]),
            in_island=np.array([s["in_island"] for s in secs]),
            orbits=orbits, wall_seconds=time.perf_counter() - w0,
            cpu_seconds=time.process_time() - c0)

    return store.memo(cache, SECTION, key, run)


def compute(params):
    """Run the chain section: scan, centres, half-widths, Fig. 4's sections.

    Parameters
    ----------
    params : dict
        As returned by :func:`validate` (validated again here).

    Returns
    -------
    dict
        The statistics of ``RESULT_KEYS`` (centres in n, half-widths in rad and n,
        traces, labels, counts, costs) and, for the plots and the narrative:

        ``chosen`` : list of int
            The three kappa of the chain.
        ``half_width_brackets`` : list of dict
            Per island and axis ("theta" rad, "omega" n) and sign (+1, -1): the final
            bisection bracket ``inside``, ``outside``, ``value``, ``tolerance``.
        ``theta_ap``, ``omega_ap`` : ndarray, shape (n_starts, n_orbits + 1)
            Aphelion sections of Fig. 4 (rad, unwrapped; n).
        ``start_island`` : ndarray of int, shape (n_starts,)
            The island (0, 1, 2) each start was drawn about.
        ``start_is_centre``, ``in_island`` : ndarray of bool, shape (n_starts,)
            The start is the centre; its section stays in its island.
        ``theta_line`` : float
            The scan line, rad.

    Raises
    ------
    RuntimeError
        No three adjacent sidewise kappa:2 islands with elliptic centres in the range.
    """
    p = validate(params)
    cache = paths.cache_folder(p["mode"], SECTION)
    workers = p["n_workers"] or ensemble.default_workers()
    base_key = dict(body=body_from_params(p), integrator=INTEGRATOR_VERSION, islands=islands.ISLANDS_VERSION)

    scan_key, scan = _scan(p, cache, base_key, workers)
    keys = list(zip(scan["label"], scan["comm"]))
    groups = catalogue.group_islands(scan["omega0"], keys, scan["stable"], p["scan_step"])
    found = [dict(label=str(scan["label"][g[0]]), commensurability=str(scan["comm"][g[0]]),
                  omega_lo=float(scan["omega0"][g].min()),
                  omega_hi=float(scan["omega0"][g].max()), n_starts=int(g.size))
             for g in groups]

    side_k2 = {}
    for f in found:
        if f["label"] == "regular sidewise" and f["commensurability"].endswith(":2"):
            side_k2.setdefault(int(f["commensurability"].split(":")[0]), f)
    kappas = sorted(side_k2)
    # The centres are cheap: only islands with an elliptic centre form the chain.
    cent = _centres(p, cache, base_key, workers, scan_key, side_k2, kappas)
    centre_of = {k: dict(omega=float(cent["omega"][i]), trace=float(cent["trace"][i]),
                         commensurability=str(cent["comm"][i]))
                 for i, k in enumerate(kappas)
                 if cent["ok"][i] and str(cent["comm"][i]) == f"{k}:2"}
    stable_k = [k for k in kappas if k in centre_of and abs(centre_of[k]["trace"]) < 2]
    triples = [(k, k + 2, k + 4) for k in stable_k if k + 2 in stable_k and k + 4 in stable_k]
    if not triples:
        raise RuntimeError(f"no three adjacent sidewise kappa:2 islands with stable centres "
                           f"in {p['scan_lo']}..{p['scan_hi']} n")
    # nearest to the target; a tie goes to the lower triple
    chosen = min(triples, key=lambda t: (abs(np.mean([k / 2 for k in t]) - p["target"]), t[0]))

    data = _islands(p, cache, base_key, workers, scan_key, chosen, centre_of)
    n_isl = len(chosen)
    hw = {}
    brackets = []
    for j in range(n_isl):
        for a in ("theta", "omega"):
            vals = {}
            for s in (1, -1):
                m = ((data["side_island"] == j) & (data["side_axis"] == a)
                     & (data["side_sign"] == s))
                lo, hi = float(data["side_inside"][m][0]), float(data["side_outside"][m][0])
                vals[s] = dict(inside=lo, outside=hi, value=0.5 * (lo + hi), tolerance=hi - lo)
                brackets.append(dict(island=j, axis=a, sign=s, **vals[s]))
            hw[(j, a)] = vals
    is_c = data["start_is_centre"]
    centre_label = [f"{data['labels'][is_c][j]} {data['comms'][is_c][j]}" for j in range(n_isl)]
    comms = [str(c) for c in data["centre_comm"]]
    all_sidewise = all(lbl.startswith("regular sidewise") and lbl.endswith(":2")
                       and lbl.split()[-1] == c for lbl, c in zip(centre_label, comms))
    orbits = int(data["orbits"]) + int(scan["orbits"]) + int(cent["orbits"])
    cpu = float(data["cpu_seconds"]) + float(scan["cpu_seconds"]) + float(cent["cpu_seconds"])

    def side(a, s):
        return [hw[(j, a)][s]["value"] for j in range(n_isl)]

    def mean_side(a):
        return [0.5 * (hw[(j, a)][1]["value"] + hw[(j, a)][-1]["value"]) for j in range(n_isl)]

    return {
        "body": base_key["body"].as_dict(),
        "centers_n": [float(x) for x in data["centre_omega"]],
        "commensurabilities": comms,
        "half_widths_omega_n": mean_side("omega"),
        "half_widths_theta_rad": mean_side("theta"),
        "half_widths_omega_plus_n": side("omega", 1),
        "half_widths_omega_minus_n": side("omega", -1),
        "half_widths_theta_plus_rad": side("theta", 1),
        "half_widths_theta_minus_rad": side("theta", -1),
        "bisection_tolerance": {"theta_rad": p["tol_theta"], "omega_n": p["tol_omega"]},
        "center_traces": [float(x) for x in data["centre_trace"]],
        "center_elliptic": [bool(abs(x) < 2) for x in data["centre_trace"]],
        "scan_centres": {f"{k}:2": centre_of.get(k) for k in kappas},
        "center_labels": centre_label,
        "n_resonances": n_isl,
        "all_sidewise": bool(all_sidewise and n_isl == 3),
        "scan_islands": found,
        "scan_range_n": [p["scan_lo"], p["scan_hi"]],
        "scan_step_n": p["scan_step"],
        "scan_orbits": p["scan_orbits"],
        "n_orbits": p["n_orbits"],
        "starts_in_island": int(data["in_island"].sum()),
        "n_starts": int(data["in_island"].size),
        "orbits_integrated": orbits,
        "compute_wall_seconds": (float(data["wall_seconds"]) + float(scan["wall_seconds"])
                                 + float(cent["wall_seconds"])),
        "compute_cpu_seconds": cpu,
        "ms_per_orbit": 1e3 * cpu / orbits,
        "workers": workers,
        # for the plots and the narrative (not saved)
        "chosen": list(chosen),
        "half_width_brackets": brackets,
        "theta_ap": data["theta_ap"],
        "omega_ap": data["omega_ap"],
        "start_island": data["start_island"],
        "start_is_centre": data["start_is_centre"],
        "in_island": data["in_island"],
        "theta_line": p["theta_line"],
    }
