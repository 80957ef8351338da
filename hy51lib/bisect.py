"""One validated bisection for every boundary search of the package.

``bisect_boundary`` brackets the boundary between a point where a predicate holds and
one where it fails; ``ray_boundary`` steps outward along a ray first.  Both return a
``Boundary``.  Islands (stay tests), the σ–e stability boundary (GALI counts) and the
3D escape search all use them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ._validate import check_finite

__all__ = ["Boundary", "bisect_boundary", "ray_boundary"]


@dataclass(frozen=True)
class Boundary:
    """A boundary located along a line: ``inside`` passes, ``outside`` fails.

    Attributes
    ----------
    inside, outside : float
        The final bracket (positions along the line; ``outside`` None if none failed).
    value : float
        Midpoint of the bracket (``inside`` when not found).
    tolerance : float
        |outside - inside| (the bracket width; inf when not found).
    found : bool
    n_evals : int
        Predicate evaluations spent.
    inside_info, outside_info : object
        What the predicate returned beside its verdict at the final ``inside`` and
        ``outside`` (a predicate may return ``(verdict, info)``; None where the end was
        not evaluated here or the predicate returns a plain bool).
    """

    inside: float
    outside: float | None
    value: float
    tolerance: float
    found: bool
    n_evals: int
    inside_info: object = None
    outside_info: object = None

    def as_dict(self):
        return {"inside": self.inside, "outside": self.outside, "value": self.value,
                "tolerance": self.tolerance, "found": self.found, "n_evals": self.n_evals}


def _verdict(result):
    """Split a predicate's result into (bool, info)."""
    if isinstance(result, tuple):
        return bool(result[0]), result[1]
    return bool(result), None


def bisect_boundary(pred, inside, outside, tol=None, *, n_halvings=None, check_ends=False,
                    max_evals=200, inside_info=None, outside_info=None):
    """Bisect the boundary between a point where ``pred`` holds and one where it fails.

    Parameters
    ----------
    pred : callable
        ``pred(x) -> bool``, or ``-> (bool, info)`` to keep what was computed at the
        final bracket ends (``Boundary.inside_info``, ``outside_info``).
    inside, outside : float
        ``pred(inside)`` is True and ``pred(outside)`` is False (checked with
        ``check_ends``).  Either order along the line.
    tol : float, optional
        > 0: halve until |outside - inside| <= tol.
    n_halvings : int, optional
        Instead of ``tol``: exactly this many halvings (>= 0).
    check_ends : bool
        Evaluate both ends first and raise ``ValueError`` if they do not bracket.
    max_evals : int
        Raise ``RuntimeError`` rather than evaluate ``pred`` more often.
    inside_info, outside_info : object, optional
        Known infos of the two ends (kept unless the end moves).

    Returns
    -------
    Boundary

    Notes
    -----
    The one bisection of the package: island half-widths (``islands.measure_side``),
    the σ–e stability boundary (``gali.bisect_boundary``) and the 3D escape search use
    it.  Tested in ``tests/test_bisect.py``.
    """
    inside = check_finite("inside", inside)
    outside = check_finite("outside", outside)
    if (tol is None) == (n_halvings is None):
        raise ValueError("give exactly one of tol (> 0) and n_halvings (integer >= 0)")
    if tol is not None:
        tol = check_finite("tol", tol)
        if not tol > 0:
            raise ValueError(f"tol must be > 0, got {tol!r}")
    else:
        if isinstance(n_halvings, bool) or int(n_halvings) != n_halvings or n_halvings < 0:
            raise ValueError(f"n_halvings must be an integer >= 0, got {n_halvings!r}")
        n_halvings = int(n_halvings)
    if inside == outside:
        raise ValueError("inside and outside must differ")
    n = 0
    if check_ends:
        n += 2
        ok, inside_info = _verdict(pred(inside))
        if not ok:
            raise ValueError(f"pred(inside={inside!r}) is False: not a bracket")
        ok, outside_info = _verdict(pred(outside))
        if ok:
            raise ValueError(f"pred(outside={outside!r}) is True: not a bracket")
    k = 0
    while (abs(outside - inside) > tol) if tol is not None else (k < n_halvings):
        if n >= max_evals:
            raise RuntimeError(f"bisection did not converge in {max_evals} evaluations")
        mid = 0.5 * (inside + outside)
        n += 1
        k += 1
        ok, info = _verdict(pred(mid))
        if ok:
            inside, inside_info = mid, info
        else:
            outside, outside_info = mid, info
    return Boundary(inside=inside, outside=outside, value=0.5 * (inside + outside),
                    tolerance=abs(outside - inside), found=True, n_evals=n,
                    inside_info=inside_info, outside_info=outside_info)


def ray_boundary(pred, step, max_distance, tol, *, start=0.0):
    """The first failure of ``pred(d)`` along a ray d = start + step, start + 2 step, ...

    Steps outward from ``start`` (assumed inside, not evaluated) until ``pred`` fails
    or ``max_distance`` is passed, then bisects the last bracket to ``tol``.  This is
    the *innermost* boundary to within ``step`` (structure finer than ``step`` before
    it is not resolved).

    Returns
    -------
    Boundary
        ``found`` False (``outside`` None) when ``pred`` held up to ``max_distance``.
    """
    step = check_finite("step", step)
    max_distance = check_finite("max_distance", max_distance)
    start = check_finite("start", start)
    tol = check_finite("tol", tol)
    if not step > 0 or not tol > 0:
        raise ValueError(f"step and tol must be > 0, got step={step!r}, tol={tol!r}")
    if not max_distance > start:
        raise ValueError(f"max_distance must exceed start, got {max_distance!r} <= {start!r}")
    last_in = start
    n = 0
    k = 1
    while True:
        d = min(start + k * step, max_distance)
        n += 1
        if not pred(d):
            if abs(d - last_in) <= tol:
                return Boundary(inside=last_in, outside=d, value=0.5 * (last_in + d),
                                tolerance=abs(d - last_in), found=True, n_evals=n)
            b = bisect_boundary(pred, last_in, d, tol)
            return Boundary(inside=b.inside, outside=b.outside, value=b.value,
                            tolerance=b.tolerance, found=True, n_evals=n + b.n_evals)
        last_in = d
        if d >= max_distance:
            return Boundary(inside=last_in, outside=None, value=last_in,
                            tolerance=math.inf, found=False, n_evals=n)
        k += 1
