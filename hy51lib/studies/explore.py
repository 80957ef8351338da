"""The explorer: one start (θ0, ω0) of a body (σ, e), by direct integration and by the fast map.

``compute`` is the callback behind the widgets of ``notebooks/explore.py``: it integrates
the aphelion (and perihelion) section of the planar equation, iterates the fast map
from the same start when a table of that body is at hand (tables are built once per
body, minutes of direct integration, so the explorer never builds one on a click), and
names the resonance kind with ``classify``.  Tested in
``tests/studies/test_study_explore.py``.
"""
from __future__ import annotations

import math

import numpy as np

from .. import classify, fastmap, planar
from ..maps import bspline
from .._validate import check_int, check_start, with_defaults
from ..body import HY51, body_from_params, body_params
from ..run.paths import check_mode

__all__ = ["DEFAULTS", "validate", "body_of", "cached_table", "compute"]

#: The paper's body and the 964:1 island's centre (θ_ap = π, ω = 964 n).
DEFAULTS = {"mode": "paper", **body_params(HY51), "theta0": math.pi, "omega0": 964.0,
            "n_orbits": 60}


def validate(params):
    """Check the explorer's parameters; return them with defaults filled in.

    Raises ``ValueError`` naming the parameter and its range: the body (``name``, ``e``
    in [0, 1), ``period_days`` > 0, ``sigma`` in (0, 1), ``a_au`` > 0 or None, as
    ``body.body_from_params`` reads them), ``theta0`` finite (rad), ``omega0`` in
    [-1e5, 1e5] (units of n: the spins of any body's chaotic sea), ``n_orbits`` an
    integer in [5, 5000] (the classifier needs >= 4 orbits), ``mode`` in ("paper", "ci").
    """
    p = with_defaults(params, DEFAULTS)
    theta0, omega0 = check_start(p["theta0"], p["omega0"])
    return {"mode": check_mode(p["mode"]), **body_params(body_from_params(p)),
            "theta0": theta0, "omega0": omega0,
            "n_orbits": check_int("n_orbits", p["n_orbits"], 5, 5000)}


def body_of(params):
    """The body of the parameters (``body.body_from_params``)."""
    return body_from_params(params)


def cached_table(params):
    """The fast-map table of this body and mode if it is already cached, else None."""
    body = body_of(params)
    if not bspline.table_path(params["mode"], body).exists():
        return None
    return bspline.load_or_build(body, params["mode"], progress=False, verbose=False)


def compute(params, table=None):
    """Direct and fast-map sections from one start, and the classifier's verdict.

    Parameters
    ----------
    params : dict
        As returned by ``validate``.
    table : maps.bspline.Table, optional
        The fast map to iterate (default: ``cached_table(params)``); ignored when its
        body differs from the parameters' or the start lies outside it.

    Returns
    -------
    dict
        ``body`` (``Body.as_dict``), ``theta_ap``, ``omega_ap`` (shape (n_orbits + 1,): θ_ap mod π in rad, ω_ap in
        units of n, by direct integration), ``label``, ``kind``, ``commensurability``
        (the classifier's verdict), ``omega_mean_n``, ``omega_spread_n``, and
        ``map_theta_ap``, ``map_omega_ap`` (the fast map from the same start; None when
        no table applies) with ``map_note`` saying which.
    """
    params = validate(params)
    body = body_of(params)
    th, om, thp, omp = planar.aphelion_section(params["theta0"], params["omega0"],
                                               params["n_orbits"], body, perihelia=True)
    verdict = classify.classify(th, om, thp, omp)
    out = {"body": body.as_dict(), "theta_ap": np.mod(th, math.pi), "omega_ap": om, "label": verdict.label,
           "kind": verdict.kind, "commensurability": verdict.commensurability,
           "omega_mean_n": float(np.mean(om)), "omega_spread_n": float(np.ptp(om)),
           "map_theta_ap": None, "map_omega_ap": None}
    if table is None:
        table = cached_table(params)
    if table is None:
        out["map_note"] = (f"no fast-map table cached for sigma={params['sigma']:g}, "
                           f"e={params['e']:g} (maps.load('bspline', body) builds one)")
    elif table.body.key() != body.key():
        out["map_note"] = "the table given is of another body"
    elif not table.omega_min <= params["omega0"] <= table.omega_max:
        out["map_note"] = (f"omega0 outside the table ({table.omega_min:g} to "
                           f"{table.omega_max:g} n)")
    else:
        mt, mo, _ = fastmap.iterate(table, params["theta0"], params["omega0"],
                                    params["n_orbits"])
        out["map_theta_ap"], out["map_omega_ap"] = mt, mo
        out["map_note"] = f"fast map of the {params['mode']}-mode table"
    return out
