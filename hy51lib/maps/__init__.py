"""The fast maps: the one-orbit spin map of a body, in five kinds, walked by one walker.

* ``base``: the protocol (``FastMap``, ``KINDS``, ``check_map``);
* ``grid``: the bands of a B-spline table and each mode's grid (``GRIDS``);
* ``bspline``: our banded, φ-periodic bicubic B-spline table (``Table``);
* ``symplectic``: the area-preserving map fitted to a table (``SymplecticMap``);
* ``published``: the authors' table and FITPACK interpolant (``PublishedTable``);
* ``ode``: the equation of motion itself, one direct integration per orbit (``OdeMap``);
* ``halforbit``: area-preserving at every spin, from a generating function of the
  half-orbit map fitted to its own table (``HalfOrbitMap``);
* ``diagnostics``: fidelity and area error of any map; ``cache``: the one
  load-or-build protocol of the tables.

``load(kind, body, mode)`` makes any kind; every kind walks through ``hy51lib.fastmap``.
"""
from __future__ import annotations

from .base import KINDS, FastMap, check_map

__all__ = ["KINDS", "FastMap", "check_map", "load"]


def load(kind, body, mode="paper", *, spec=None, cache_dir=None, n_workers=None, executor=None,
         progress=True, verbose=True, seam=None, reuse=None):
    """The fast map of a kind and mode, from the cache or built (and cached).

    Parameters
    ----------
    kind : {"bspline", "symplectic", "published", "ode", "halforbit"}
        ``"bspline"``: ``bspline.Table`` on ``grid.GRIDS[mode]``; ``"symplectic"``:
        ``symplectic.SymplecticMap`` fitted to that table (no further integration);
        ``"published"``: ``published.PublishedTable`` on ``published.GRIDS[mode]``;
        ``"ode"``: ``ode.OdeMap`` at the mode's tolerance (nothing to build);
        ``"halforbit"``: ``halforbit.HalfOrbitMap`` fitted to its half-orbit table on
        ``halforbit.GRIDS[mode]``.
    body : Body
    mode : {"paper", "ci"}
        Grid and cache folder (``.cache/<mode>/tables``, ``.../published``).
    spec : GridSpec or published.PublishedGrid, optional
        A grid other than the mode's (cached under its own hash).
    cache_dir : path, optional
        Instead of the mode's folder.
    n_workers, executor, progress, verbose
        As in ``bspline.build``.
    seam : float, optional
        ``kind="symplectic"``: the spin (units of n) from which on steps are
        area-preserving (default ``symplectic.seam_for(body)``).
    reuse : bspline.Table, optional
        Rows to copy instead of integrating when a B-spline table is built.

    Returns
    -------
    FastMap
    """
    from ..run.paths import check_mode
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    check_mode(mode)
    common = dict(cache_dir=cache_dir, n_workers=n_workers, executor=executor,
                  progress=progress, verbose=verbose)
    if kind == "published":
        from . import published
        grid = published.GRIDS[mode] if spec is None else spec
        if cache_dir is None:
            from ..run.paths import cache_folder
            common["cache_dir"] = cache_folder(mode, "published")
        return published.load_or_build(grid, body, **common)
    if kind == "ode":
        from . import grid, ode
        return ode.OdeMap(body, (grid.GRIDS[mode] if spec is None else spec).rtol)
    if kind == "halforbit":
        from . import halforbit
        if seam is not None or reuse is not None:
            raise ValueError("seam and reuse apply to the kinds built on a B-spline table, "
                             "not to kind='halforbit'")
        return halforbit.load_or_build(body, mode, spec=spec, **common)
    from . import bspline
    table = bspline.load_or_build(body, mode, spec=spec, reuse=reuse, **common)
    if kind == "bspline":
        return table
    from . import symplectic
    from .._validate import check_finite
    return symplectic.build(table, symplectic.seam_for(body) if seam is None else
                            check_finite("seam", seam))
