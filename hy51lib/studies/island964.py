"""The 964:1 island of 2006 HY51 by direct integration (paper §3, Fig. 3).

``compute(params)`` finds the island's centre (the symmetric periodic point at
theta_ap = 0, ``islands.symmetric_center``), integrates the seeded random starts of
Fig. 3 (``islands.section_task``), and measures, by stepping outward and bisecting
(``islands.measure_side``, built on ``hy51lib.bisect.ray_boundary``), the island's
half-widths on both sides of both axes through the centre and the smallest escape
kick of each sign (a constant kick at every perihelion, and a single kick at the
first perihelion).  Everything runs through ``run.ensemble.run_tasks`` and is cached
on disk (``run.store.memo`` under ``run.paths.cache_folder(mode, "island964")``).

The notebook ``notebooks/island964.py`` plots the result and saves it.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .. import HY51, islands
from ..body import body_from_params, body_params
from .._validate import with_defaults, check_int, check_n_orbits, check_real, check_seed
from ..core.dop853 import INTEGRATOR_VERSION
from ..run import ensemble, paths, store

__all__ = ["SECTION", "DEFAULTS", "AXES", "validate", "compute"]

SECTION = "island964"

#: The paper's parameters (those of the notebook's ``parameters`` cell).
DEFAULTS = dict(
    mode="paper",
    **body_params(HY51),  # name, e, period_days, sigma, a_au: the paper's body
    n_trials=20,          # random starts of Fig. 3
    n_orbits=200,         # orbits per start and per stay test
    seed=964,             # master seed of the random starts
    theta_spread=0.3,     # starts: theta uniform in +-theta_spread (rad) about the centre
    omega_spread=0.25,    # ... omega uniform in +-omega_spread (n) about the centre
    omega_guess=964.0,    # where to look for the centre (n)
    omega_band=0.5,       # |omega - omega_c| allowed inside the island (n)
    step_theta=0.05,      # outward step along the theta rays (rad)
    step_omega=0.05,      # ... along the omega rays (n)
    step_kick=0.02,       # ... of the kick (n per orbit)
    tol_theta=1e-3,       # bisection tolerance (rad)
    tol_omega=1e-3,       # (n)
    tol_kick=1e-3,        # (n per orbit)
    max_theta=1.2,        # give up a ray beyond this (rad)
    max_omega=0.5,        # (n)
    max_kick=1.0,         # (n per orbit)
    n_workers=0,          # threads (0: all cores)
)

#: The four measured lines through the centre: (axis, step, tol, max_distance) names
#: of the parameters; "kick" is a kick at every perihelion, "kick1" one at the first.
AXES = (("theta", "step_theta", "tol_theta", "max_theta"),
        ("omega", "step_omega", "tol_omega", "max_omega"),
        ("kick", "step_kick", "tol_kick", "max_kick"),
        ("kick1", "step_kick", "tol_kick", "max_kick"))

# Rough bound on the integration of the centre search (a few secant steps of one or
# two orbits each), counted into ``orbits_integrated`` as the notebook always did.
_CENTRE_SEARCH_ORBITS = 40


def validate(params):
    """Check every parameter of the section; return the completed, normalised dict.

    Parameters
    ----------
    params : dict
        Any subset of ``DEFAULTS`` (missing entries take the paper's values); the body
        as ``body.body_from_params`` reads it (``name``, ``e``, ``period_days``,
        ``sigma``, ``a_au``).

    Returns
    -------
    dict
        Every key of ``DEFAULTS``, with ints and floats normalised.

    Raises
    ------
    ValueError
        Naming the parameter and its allowed range, for an unknown name or a value of
        the wrong type or out of range.  Nothing is computed or written before.
    """
    p = with_defaults(params, DEFAULTS)
    out = {"mode": paths.check_mode(p["mode"])}
    out.update(body_params(body_from_params(p)))
    out["n_trials"] = check_int("n_trials", p["n_trials"], 1, 100_000)
    out["n_orbits"] = check_n_orbits(p["n_orbits"], "n_orbits", minimum=2)
    out["seed"] = check_seed(p["seed"])
    out["theta_spread"] = check_real("theta_spread", p["theta_spread"], 0.0, math.pi / 2,
                                     lo_open=True)
    out["omega_guess"] = check_real("omega_guess", p["omega_guess"], 0.0, 1e5, lo_open=True)
    out["omega_band"] = check_real("omega_band", p["omega_band"], 0.0, 10.0, lo_open=True)
    out["omega_spread"] = check_real("omega_spread", p["omega_spread"], 0.0, 10.0,
                                     lo_open=True)
    out["max_theta"] = check_real("max_theta", p["max_theta"], 0.0, math.pi, lo_open=True)
    out["max_omega"] = check_real("max_omega", p["max_omega"], 0.0, 10.0, lo_open=True)
    out["max_kick"] = check_real("max_kick", p["max_kick"], 0.0, 100.0, lo_open=True)
    for what in ("theta", "omega", "kick"):
        mx = out[f"max_{what}"]
        # a step beyond the ray's end would test only its end point
        out[f"step_{what}"] = check_real(f"step_{what}", p[f"step_{what}"], 0.0, mx,
                                         lo_open=True)
        out[f"tol_{what}"] = check_real(f"tol_{what}", p[f"tol_{what}"], 0.0, mx, lo_open=True)
    out["n_workers"] = check_int("n_workers", p["n_workers"], 0, 4096)
    return {k: out[k] for k in DEFAULTS}


def _cache_key(p):
    """Every input that changes the results (the key the notebook always used)."""
    return dict(section=SECTION, n_trials=p["n_trials"], n_orbits=p["n_orbits"], seed=p["seed"],
                theta_spread=p["theta_spread"], omega_spread=p["omega_spread"],
                omega_guess=p["omega_guess"], omega_band=p["omega_band"],
                steps=[p["step_theta"], p["step_omega"], p["step_kick"]],
                tols=[p["tol_theta"], p["tol_omega"], p["tol_kick"]],
                maxima=[p["max_theta"], p["max_omega"], p["max_kick"]],
                body=body_from_params(p), integrator=INTEGRATOR_VERSION,
                islands=islands.ISLANDS_VERSION)


def _integrate(p, workers):
    """Centre, Fig. 3 sections and the eight ray bisections, as a dict of arrays (cached)."""
    w0, c0 = time.perf_counter(), time.process_time()
    body = body_from_params(p)
    centre = islands.symmetric_center(0.0, p["omega_guess"], body)
    isl = islands.Island("964:1", 0.0, centre["omega"], kind="regular",
                         orientation="aligned", omega_band=p["omega_band"])
    # Fig. 3: seeded random starts near the centre (trial i from its own seed
    # sequence, so a start does not depend on n_trials), plus the centre itself, last.
    starts = []
    for i in range(p["n_trials"]):
        rng = ensemble.trial_rng(p["seed"], i)
        starts.append(dict(theta0=float(rng.uniform(-p["theta_spread"], p["theta_spread"])),
                           omega0=float(isl.omega_c + rng.uniform(-p["omega_spread"],
                                                                  p["omega_spread"])),
                           n_orbits=p["n_orbits"], island=isl, body=body))
    starts.append(dict(theta0=0.0, omega0=isl.omega_c, n_orbits=p["n_orbits"], island=isl,
                       body=body))
    sections = ensemble.run_tasks(islands.section_task, starts, n_workers=workers,
                                  desc="Fig. 3 sections")
    sides = [dict(island=isl, axis=a, sign=s, step=p[st], tol=p[tol], max_distance=p[mx],
                  n_orbits=p["n_orbits"], body=body) for a, st, tol, mx in AXES for s in (+1, -1)]
    # one task per batch: the rays differ widely in cost
    bounds = ensemble.run_tasks(islands.measure_side, sides, n_workers=workers, batch_size=1,
                                desc="bisections")
    orbits = (sum(s["orbits"] for s in sections) + sum(b["orbits"] for b in bounds)
              + _CENTRE_SEARCH_ORBITS)
    return dict(center_omega=centre["omega"], center_trace=centre["trace"],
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


def _sides(data):
    """The eight boundaries keyed by (axis, sign), from the cached arrays."""
    side = {}
    for a, s, lo, hi, f, n in zip(data["side_axis"], data["side_sign"], data["side_inside"],
                                  data["side_outside"], data["side_found"], data["side_evals"]):
        side[(str(a), int(s))] = dict(inside=float(lo),
                                      outside=None if np.isnan(hi) else float(hi),
                                      value=0.5 * (lo + hi) if f else float("nan"),
                                      tolerance=float(hi - lo) if f else float("inf"),
                                      found=bool(f), n_evals=int(n))
    return side


def _half(side, axis):
    """(+ side, - side, their mean, the wider bracket) along ``axis``."""
    pl, mi = side[(axis, 1)], side[(axis, -1)]
    return (pl["value"], mi["value"], 0.5 * (pl["value"] + mi["value"]),
            max(pl["tolerance"], mi["tolerance"]))


def compute(params):
    """Run every experiment of the section.

    Parameters
    ----------
    params : dict
        Parameters (see ``DEFAULTS``; validated here again).

    Returns
    -------
    dict
        ``stats``: every statistic of ``results/<mode>/island964.json`` (centre
        ``center_omega_n`` (n), ``center_trace``, half-widths ``half_width_*_rad`` /
        ``_n``, escape kicks (n per orbit; single kick n), ``boundaries`` (the eight
        bisection brackets), trial labels, cost).
        ``parameters``: the parameter record saved beside them.
        ``plot``: what Fig. 3 needs: ``theta_ap``, ``omega_ap`` (shape
        (n_trials + 1, n_orbits + 1): rad, n; the last row is the centre's orbit),
        ``in_island`` (bool, shape (n_trials + 1,)), ``omega_c`` (n) and the box
        half-widths ``theta_plus``, ``theta_minus`` (rad), ``omega_plus``,
        ``omega_minus`` (n).
    """
    p = validate(params)
    workers = p["n_workers"] or ensemble.default_workers()
    data = store.memo(paths.cache_folder(p["mode"], SECTION), SECTION, _cache_key(p),
                      lambda: _integrate(p, workers))
    side = _sides(data)
    th_p, th_m, hw_th, tol_th = _half(side, "theta")
    om_p, om_m, hw_om, tol_om = _half(side, "omega")
    k_p, k_m, _, tol_k = _half(side, "kick")
    k1_p, k1_m, _, tol_k1 = _half(side, "kick1")
    orbits = int(data["orbits"])
    stats = {
        "body": body_from_params(p).as_dict(),
        "center_omega_n": float(data["center_omega"]),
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
        "bisection_tolerance": {"theta_rad": p["tol_theta"], "omega_n": p["tol_omega"],
                                "kick_n_per_orbit": p["tol_kick"]},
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
                             f"|omega_k - omega_c| <= {p['omega_band']} n, and classify() gives "
                             "'regular aligned' 964:1 (kick tests: 'regular' 964:1)"),
        "n_trials": int(p["n_trials"]),
        "n_orbits": int(p["n_orbits"]),
        "trials_in_island": int(data["in_island"][:-1].sum()),
        "trial_labels": [f"{a} {b}" for a, b in zip(data["labels"][:-1], data["comms"][:-1])],
        "orbits_integrated": orbits,
        "compute_wall_seconds": float(data["wall_seconds"]),
        "compute_cpu_seconds": float(data["cpu_seconds"]),
        "ms_per_orbit": 1e3 * float(data["cpu_seconds"]) / orbits,
        "workers": workers,
    }
    parameters = {k: v for k, v in p.items() if k not in ("mode", "n_workers")}
    plot = dict(theta_ap=data["theta_ap"], omega_ap=data["omega_ap"],
                in_island=data["in_island"].astype(bool), omega_c=stats["center_omega_n"],
                theta_plus=th_p, theta_minus=th_m, omega_plus=om_p, omega_minus=om_m)
    return {"stats": stats, "parameters": parameters, "plot": plot}
