"""Diagnostics of any fast map: its values against fresh direct integrations, and how far
it is from area-preserving.

* ``direct``: dω and δφ at arbitrary points by direct integration (the reference);
* ``fidelity``: a map's interpolation error at random off-grid points against it;
* ``map_jacobian_det`` / ``area_error``: det ∂(θ', ω')/∂(θ, ω) of its one-orbit map by
  central differences (the exact map's is 1).
"""
from __future__ import annotations

import math

import numpy as np

from .. import planar
from ..body import check_body
from ..core.bspline import direct_many
from ..core.dop853 import STATUS_OK, status_message

__all__ = ["direct", "fidelity", "map_jacobian_det", "area_error"]


def direct(omega, phi, body, rtol=1e-12, atol=1e-12, n_workers=None):
    """dω and δφ at arbitrary points by fresh direct integration (threads, nogil).

    Returns
    -------
    (dw, dphi) : ndarray
    """
    from concurrent.futures import ThreadPoolExecutor
    from ..run.ensemble import default_workers
    w = np.ascontiguousarray(np.asarray(omega, dtype=np.float64).ravel())
    ph = np.ascontiguousarray(np.broadcast_to(np.asarray(phi, dtype=np.float64), w.shape).ravel())
    p = planar.kernel_params(check_body(body))
    dw = np.empty(w.size)
    dp = np.empty(w.size)
    workers = int(n_workers) if n_workers else default_workers()
    chunks = [c for c in np.array_split(np.arange(w.size), 4 * workers) if c.size]

    def run(c):
        a, b = np.empty(c.size), np.empty(c.size)
        st = direct_many(w[c], ph[c], p, rtol, atol, a, b)
        if st != STATUS_OK:
            raise RuntimeError(f"direct integration failed ({status_message(st)})")
        dw[c], dp[c] = a, b

    with ThreadPoolExecutor(workers) as ex:
        list(ex.map(run, chunks))
    return dw, dp


def fidelity(table, n_points=256, omega_range=None, high=None, seed=20240611,
             rtol=None, atol=None, n_workers=None, reference=None):
    """Interpolation error of a table against fresh direct integrations.

    ``n_points`` random points uniform in ``omega_range`` × [0, π) and as many again
    uniform in ``[high, omega_range[1]]`` × [0, π) (so that the high-spin figures are
    well sampled), off the grid with probability 1; both are the body's (2006 HY51's
    tests use 15-1090 n and 800 n, ``studies.captures.table.ranges``) and must be given
    unless ``reference``, the result of an earlier call, whose points and direct
    integrations are then reused (to compare tables).

    Returns
    -------
    dict
        ``rms_n`` / ``max_n``: dω error over the whole range; ``rms_high_n`` /
        ``max_high_n``: above ``high``; ``rms_dw_n``: RMS of dω itself over the range;
        ``relative_rms``: ``rms_n / rms_dw_n``; ``dphi_rms_rad`` / ``dphi_max_rad``
        (whole range), ``dphi_rms_high_rad``; and the sample (``omega``, ``phi``,
        ``dw_direct``, ``dw_table``, ``dphi_direct``, ``dphi_table``).
    """
    if reference is not None:
        w = np.asarray(reference["omega"], dtype=float)
        ph = np.asarray(reference["phi"], dtype=float)
        dw_d = np.asarray(reference["dw_direct"], dtype=float)
        dp_d = np.asarray(reference["dphi_direct"], dtype=float)
        n_points = int(reference["n_points"])
        lo, hi = map(float, reference["omega_range"])
        high = float(reference["high"])
        if w.min() < table.omega_min or w.max() > table.omega_max:
            raise ValueError("the reference points exceed the table")
    else:
        if omega_range is None or high is None:
            raise ValueError("omega_range (n, [lo, hi]) and high (n) must be given, or a "
                             "reference")
        rng = np.random.default_rng(seed)
        lo, hi = map(float, omega_range)
        if lo < table.omega_min or hi > table.omega_max:
            raise ValueError(f"omega_range {omega_range} exceeds the table "
                             f"[{table.omega_min}, {table.omega_max}]")
        w = np.concatenate([rng.uniform(lo, hi, n_points), rng.uniform(high, hi, n_points)])
        ph = rng.uniform(0.0, math.pi, w.size)
        rtol = table.spec.rtol if rtol is None else rtol
        atol = table.spec.atol if atol is None else atol
        dw_d, dp_d = direct(w, ph, table.body, rtol, atol, n_workers)
    dw_t, dp_t = table.evaluate(w, ph)
    err = dw_t - dw_d
    perr = dp_t - dp_d
    allm = np.arange(w.size) < n_points
    him = w >= high
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))
    out = {"n_points": int(n_points), "omega_range": [lo, hi], "high": float(high),
           "rms_n": rms(err[allm]), "max_n": float(np.max(np.abs(err[allm]))),
           "rms_high_n": rms(err[him]), "max_high_n": float(np.max(np.abs(err[him]))),
           "n_high": int(him.sum()), "rms_dw_n": rms(dw_d[allm]),
           "dphi_rms_rad": rms(perr[allm]), "dphi_max_rad": float(np.max(np.abs(perr[allm]))),
           "dphi_rms_high_rad": rms(perr[him]),
           "omega": w, "phi": ph, "dw_direct": dw_d, "dw_table": dw_t,
           "dphi_direct": dp_d, "dphi_table": dp_t}
    out["relative_rms"] = out["rms_n"] / out["rms_dw_n"]
    return out


def map_jacobian_det(table, omega, phi, eps=1e-5):
    """det ∂(θ', ω')/∂(θ, ω) of the tabulated one-orbit map at (ω, φ).

    The exact aphelion map of the planar (Hamiltonian) problem preserves area:
    det = 1.  The interpolated map does so only to the accuracy of the derivatives of
    dω and δφ (central differences of the spline with step ``eps``): det − 1 measures
    how far the fast map is from conservative — where it is not, chaotic orbits can
    drift into (or out of) islands, which the exact dynamics forbids.

    With φ = θ + π ω, ω' = ω + dω, θ' = θ + π (ω + ω') + δφ:
    ∂ω'/∂θ = dω_φ, ∂ω'/∂ω = 1 + dω_ω + π dω_φ, ∂θ'/∂θ = 1 + π ∂ω'/∂θ + δφ_φ,
    ∂θ'/∂ω = π + π ∂ω'/∂ω + δφ_ω + π δφ_φ.
    """
    w = np.asarray(omega, dtype=np.float64)
    ph = np.asarray(phi, dtype=np.float64)
    a_p, b_p = table.evaluate(w, ph + eps)
    a_m, b_m = table.evaluate(w, ph - eps)
    c_p, d_p = table.evaluate(w + eps, ph)
    c_m, d_m = table.evaluate(w - eps, ph)
    dw_phi, dp_phi = (a_p - a_m) / (2 * eps), (b_p - b_m) / (2 * eps)
    dw_w, dp_w = (c_p - c_m) / (2 * eps), (d_p - d_m) / (2 * eps)
    wt = dw_phi
    ww = 1.0 + dw_w + math.pi * dw_phi
    tt = 1.0 + math.pi * wt + dp_phi
    tw = math.pi + math.pi * ww + dp_w + math.pi * dp_phi
    return tt * ww - tw * wt


def area_error(table, omega_range, n_points=4000, seed=3, phi_margin=0.0):
    """RMS and mean of det J − 1 of a fast map's one-orbit map at ``n_points`` random
    points of ``omega_range`` × [0, π) drawn from ``seed`` (the exact map has det J = 1;
    dimensionless; ``map_jacobian_det``).

    ``omega_range`` is cut to the table's range (minus the derivative step) when the
    table does not cover it (small test tables); (None, None) if nothing is left.
    ``phi_margin`` > 0 moves the phases into [margin, π − margin] (a map that is not
    periodic in φ, like the published one, has no derivative across φ = 0 ≡ π)."""
    lo = max(omega_range[0], table.omega_min + 1e-3)
    hi = min(omega_range[1], table.omega_max - 1e-3)
    if not hi > lo:
        return None, None
    rng = np.random.default_rng(seed)
    wa = rng.uniform(lo, hi, n_points)
    pa = rng.uniform(0.0, math.pi, wa.size)
    if phi_margin > 0:
        pa = np.clip(pa, phi_margin, math.pi - phi_margin)
    d = map_jacobian_det(table, wa, pa) - 1.0
    d = d[np.isfinite(d)]   # the area-preserving map is undefined where its step fails
    if not d.size:
        return None, None
    return float(np.sqrt(np.mean(d ** 2))), float(np.mean(d))
