"""The table of the one-orbit map that §2 walks, and the measures of any fast map's errors.

``load_table``: the mode's B-spline table (``maps.bspline.load_or_build``); ``fidelity``:
its dω and δφ errors against fresh direct integrations at random off-grid points (the
reference every other map's errors are measured against); ``area_error``: the RMS of
det J − 1 of any fast map at the section's points; ``impulse_surface``: dω for the
figure.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ...maps import bspline, diagnostics
from ...run import store

__all__ = ["FIDELITY_SEED", "HIGH_N", "AREA_SEED", "AREA_POINTS", "AREA_RANGE",
           "AREA_RANGE_BULK", "Ranges", "ranges", "load_table", "fidelity", "area_error",
           "impulse_surface"]

#: Points of the fidelity test (in its memo key: changing it is a new experiment).
FIDELITY_SEED = 12345
#: The "high spin" part of the fidelity test (n), or the whole range when it starts above.
HIGH_N = 800.0
#: Points of the area-preservation test: seed, number, and the ω ranges (n) of the high
#: spins (above the seam, where the regular captures of the maps lie) and of the
#: chaotic bulk (below the seam, where the area-preserving map is the plain table).
AREA_SEED = 3
AREA_POINTS = 4000
AREA_RANGE = (950.0, 1090.0)
AREA_RANGE_BULK = (16.0, 470.0)


@dataclass(frozen=True)
class Ranges:
    """The spins (units of n) of a body's fidelity and area tests: ``high_n`` (the
    high-spin part of the fidelity test), ``area`` (the area test at high spin, above
    the seam, where the maps capture) and ``area_bulk`` (the chaotic bulk)."""

    high_n: float
    area: tuple
    area_bulk: tuple


def ranges(body):
    """The test ranges of a body: ``HIGH_N``, ``AREA_RANGE``, ``AREA_RANGE_BULK`` for
    2006 HY51 (the body ``maps.grid.MEASURED`` names); for any other, moved to its sea
    as 2006 HY51's sit in its own: ``high_n`` at its area-preserving map's seam
    (``maps.symplectic.seam_for``), ``area`` from 0.877 to 1.006 of the sea's top
    (``maps.grid.spin_range``; 950 and 1090 n of 1083.7 n), above the seam; the bulk
    from 16 n to the grid's bulk edge (``maps.grid.derive_grid``: 470 n at w_p)."""
    from ...maps.grid import MEASURED, derive_grid, spin_range
    from ...maps.symplectic import seam_for
    if body.key() == MEASURED["body"]:
        return Ranges(HIGH_N, AREA_RANGE, AREA_RANGE_BULK)
    seam = seam_for(body)
    top = spin_range(body).sea_max
    g = derive_grid(body, "ci")
    lo = max(seam + 1.0, round(0.877 * top, 1))
    hi = max(lo + 10.0, min(round(1.006 * top, 1), g.omega_max - 10.0))
    bulk_hi = max(b.omega_hi for b in g.bands if b.omega_lo <= 16.0 < b.omega_hi)
    return Ranges(seam, (lo, hi), (16.0, float(bulk_hi)))


def load_table(body, mode, run):
    """The mode's table of the body (``maps.grid.grid_for``), from the cache or built.

    Returns
    -------
    (maps.bspline.Table, float)
        The table and the seconds it took to get it (load or build).
    """
    t0 = time.perf_counter()
    table = bspline.load_or_build(body, mode, n_workers=run.n_workers, executor=run.executor)
    return table, time.perf_counter() - t0


def fidelity(table, p, run):
    """Interpolation error of ``table`` at ``fidelity_points`` random off-grid points of
    ``fidelity_range`` (and as many above ``HIGH_N``) against fresh direct integrations
    (``maps.diagnostics.fidelity``), memoised.

    Returns
    -------
    dict
        ``maps.diagnostics.fidelity``'s errors (n, rad) and sample (arrays).
    """
    key = dict(kind="fidelity", table=table.key(), n=p.fidelity_points,
               range=p.fidelity_range, seed=FIDELITY_SEED)
    # a function of the body and the range: not in the key
    high = max(ranges(p.body()).high_n, p.fidelity_range[0])
    return store.memo(run.cache, "captures-fidelity", key,
                      lambda: diagnostics.fidelity(table, p.fidelity_points,
                                                   tuple(p.fidelity_range), high=high,
                                                   seed=FIDELITY_SEED, n_workers=run.n_workers))


def area_error(m, omega_range, phi_margin=0.0):
    """``maps.diagnostics.area_error`` of the fast map ``m`` at the section's
    ``AREA_POINTS`` points drawn from ``AREA_SEED``: (RMS, mean) of det J − 1
    (dimensionless) over ``omega_range`` (n) × [0, π) (``ranges(body).area`` or
    ``.area_bulk``)."""
    return diagnostics.area_error(m, omega_range, AREA_POINTS, AREA_SEED, phi_margin)


def impulse_surface(table, n_omega=700, n_phi=181, profiles=(14.0, 50.0, 200.0, 500.0, 964.0)):
    """dω of the table on a regular (ω, φ) grid and along φ at a few spins (for the plot).

    Returns
    -------
    dict
        ``omega`` (n_omega,) in units of n over the table's range clipped to
        [-20, 1150] n; ``phi`` (n_phi,) in [0, π] rad; ``dw`` (n_omega, n_phi) in units
        of n; ``profiles``: {ω (n): dω along ``phi``} (NaN off the table).
    """
    wg = np.linspace(max(table.omega_min, -20.0), min(table.omega_max, 1150.0), n_omega)
    pg = np.linspace(0, math.pi, n_phi)
    W, PH = np.meshgrid(wg, pg, indexing="ij")
    dw, _ = table.evaluate(W, PH)
    prof = {w0: table.evaluate(np.full(pg.size, w0), pg)[0] for w0 in profiles}
    return {"omega": wg, "phi": pg, "dw": dw, "profiles": prof}
