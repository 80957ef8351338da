"""The switching resonance 4169:4 (paper §4, Fig. 6).

One direct integration of the planar equation from the paper's start θ_ap = π/4,
ω = 1042.25 n, the classifier's verdict on it (kind, commensurability, θ cycles at
aphelion and perihelion), and a dense integration of the first perihelion passage.
The notebook ``notebooks/switching.py`` plots and saves what ``compute`` returns.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .. import HY51, classify, direct, planar
from ..body import body_from_params, body_params
from .._validate import with_defaults, check_n_orbits, check_start, check_tol
from ..core.dop853 import INTEGRATOR_VERSION
from ..run import paths, store

__all__ = ["SECTION", "DEFAULTS", "SAVED", "validate", "compute"]

SECTION = "switching"

#: The paper's parameters (the notebook's ``parameters`` cell).
DEFAULTS = dict(
    mode="paper",
    **body_params(HY51),         # name, e, period_days, sigma, a_au: the paper's body
    theta0=0.7853981633974483,   # π/4, rad
    omega0=1042.25,              # units of n
    n_orbits=80,
    rtol=1e-13,                  # the Taylor kernel's tolerance (its default)
    atol=1e-12,
)


def validate(params):
    """Check the parameters of the section; return them complete and typed.

    Parameters
    ----------
    params : dict
        Any of the keys of ``DEFAULTS`` (missing ones take the paper's values):
        ``mode`` ("paper" or "ci"), the body (``name``, ``e`` in [0, 1), ``period_days``
        > 0, ``sigma`` in (0, 1), ``a_au`` > 0 or None: ``body.body_from_params``),
        ``theta0`` (rad, finite), ``omega0`` (units of n, in [-1e5, 1e5]), ``n_orbits`` (integer >= 1), ``rtol`` in [1e-16, 1e-3], ``atol`` in
        [0, 1e-3].

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        Naming the offending parameter and its allowed range (also for unknown keys).
    """
    p = with_defaults(params, DEFAULTS)
    p["mode"] = paths.check_mode(p["mode"])
    body_from_params(p)
    p["theta0"], p["omega0"] = check_start(p["theta0"], p["omega0"])
    p["n_orbits"] = check_n_orbits(p["n_orbits"], minimum=1)
    p["rtol"], p["atol"] = check_tol(p["rtol"], p["atol"])
    return p


def _burst_times(body):
    """Times (days from perihelion) of the dense first orbit: sparse far from perihelion,
    801 points in the ±5 days where ω swings by many n."""
    return np.concatenate([np.linspace(-body.T / 2 * 0.999, -5, 50), np.linspace(-5, 5, 801)[1:],
                           np.linspace(5, body.T / 2, 50)[1:]])


def compute(params):
    """Run the section: the aphelion/perihelion section, its classification, the burst.

    Parameters
    ----------
    params : dict
        Validated parameters (``validate``).

    Returns
    -------
    dict
        The statistics saved in ``results/<mode>/switching.json``: ``omega_mean_n``,
        ``omega_spread_n`` (max − min), ``omega_std_n`` (units of n); ``theta_aphelion``,
        ``theta_perihelion`` (the θ cycles mod π, rad, sorted; perihelion read in
        [π/4, 5π/4) so the aligned value shows as π); ``commensurability`` ("p:q"),
        ``order``, ``mean_spin_n``, ``kind`` (the classifier's label),
        ``theta_concentration``, ``n_orbits``, ``ms_per_orbit``, ``burst_omega_range_n``
        ([min, max] of ω over the first orbit, units of n), ``wall_seconds``.
        For the plots (not saved): ``verdict`` (``classify.Classification``),
        ``theta_ap``, ``omega_ap`` (shape (n_orbits + 1,)), ``theta_peri``,
        ``omega_peri`` (shape (n_orbits,)), rad and units of n, and ``burst_t`` (days
        from perihelion), ``burst_omega`` (units of n), shape (m,).
    """
    p = validate(params)
    body = body_from_params(p)
    t_start = time.perf_counter()
    cache = paths.cache_folder(p["mode"], SECTION)
    data = direct.apse_run(p["theta0"], p["omega0"], p["n_orbits"], body, rtol=p["rtol"],
                           atol=p["atol"], cache_dir=cache, name=SECTION)
    verdict = classify.classify(data["theta_ap"], data["omega_ap"], data["theta_peri"],
                                data["omega_peri"])
    om = data["omega_ap"]

    def burst():
        t = _burst_times(body)
        th, w = planar.orbit_dense(p["theta0"], p["omega0"], t, body, rtol=p["rtol"], atol=p["atol"])
        return dict(t=t, theta=th, omega=w)

    burst_key = dict(theta0=p["theta0"], omega0=p["omega0"], rtol=p["rtol"], atol=p["atol"],
                     body=body, integrator=INTEGRATOR_VERSION)
    b = store.memo(cache, SECTION + "-burst", burst_key, burst)
    res = {
        "body": body.as_dict(),
        "omega_mean_n": float(np.mean(om)),
        "omega_spread_n": float(np.ptp(om)),
        "omega_std_n": float(np.std(om)),
        "theta_aphelion": sorted(verdict.theta_cycle) if verdict.theta_cycle else None,
        # mod π, read in [π/4, 5π/4) so that the aligned value shows as π, as in the paper
        "theta_perihelion": (sorted((x - math.pi / 4) % math.pi + math.pi / 4
                                    for x in verdict.theta_peri_cycle)
                             if verdict.theta_peri_cycle else None),
        "commensurability": verdict.commensurability,
        "order": verdict.order,
        "mean_spin_n": verdict.mean_spin_n,
        "kind": verdict.label,
        "theta_concentration": verdict.details.get("theta_concentration"),
        "n_orbits": int(p["n_orbits"]),
        "ms_per_orbit": 1e3 * float(data["seconds"]) / p["n_orbits"],
        "burst_omega_range_n": [float(b["omega"].min()), float(b["omega"].max())],
        "wall_seconds": time.perf_counter() - t_start,
    }
    arrays = dict(verdict=verdict, theta_ap=data["theta_ap"], omega_ap=om,
                  theta_peri=data["theta_peri"], omega_peri=data["omega_peri"],
                  burst_t=b["t"], burst_omega=b["omega"])
    return {**res, **arrays}


#: Keys of ``compute``'s result that go into the saved JSON (the rest are for plots).
SAVED = ("body", "omega_mean_n", "omega_spread_n", "omega_std_n", "theta_aphelion",
         "theta_perihelion",
         "commensurability", "order", "mean_spin_n", "kind", "theta_concentration", "n_orbits",
         "ms_per_orbit", "burst_omega_range_n", "wall_seconds")
