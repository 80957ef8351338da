"""Physical parameters of a rotating body on a Keplerian orbit, with validation.

The dynamics depend only on the eccentricity ``e``, the triaxiality ``sigma``
(and, in 3D, the three principal moments); the orbital period only sets the unit
of time.  Every kernel works in dimensionless form: the mean anomaly
``M = n t`` is the clock and spin rates are in units of the mean motion ``n``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._validate import check_finite

__all__ = ["Body", "HY51", "HY51_3D", "moments_from_ratios", "check_body"]

DAYS_PER_YEAR = 365.25


def moments_from_ratios(b_minus_a_over_c, c_minus_a_over_b, c_minus_b_over_a):
    """Principal moments ``(A, B, C)`` with ``C = 1`` from the three triaxiality ratios.

    The three ratios over-determine the two free shape numbers (``A/C``, ``B/C``);
    this returns the least-squares solution of the (linear in A, B) system

        B - A = r1,   1 - A = r2 B,   1 - B = r3 A            (C = 1)

    Parameters
    ----------
    b_minus_a_over_c, c_minus_a_over_b, c_minus_b_over_a : float
        (B-A)/C, (C-A)/B, (C-B)/A.

    Returns
    -------
    tuple of float
        (A, B, C), normalised to C = 1.
    """
    r1, r2, r3 = (float(b_minus_a_over_c), float(c_minus_a_over_b), float(c_minus_b_over_a))
    mat = np.array([[-1.0, 1.0], [1.0, r2], [r3, 1.0]])
    rhs = np.array([r1, 1.0, 1.0])
    (a, b), *_ = np.linalg.lstsq(mat, rhs, rcond=None)
    return (float(a), float(b), 1.0)


@dataclass(frozen=True)
class Body:
    """An immutable description of a body on a Keplerian orbit.

    Parameters
    ----------
    e : float
        Orbital eccentricity, in [0, 1).
    period : float
        Orbital period in days, > 0.
    sigma : float, optional
        Triaxiality (B - A)/C, in (0, 1).  Derived from ``moments`` when omitted.
    moments : tuple of 3 float, optional
        Principal moments of inertia (A, B, C) in any common unit, positive,
        A <= B <= C and C <= A + B (the triangle inequality of a rigid body).
    a : float, optional
        Semi-major axis in au.  Only labels plots (``q``); the dynamics do not use it.
    name : str, optional
        A label.

    Attributes
    ----------
    n : float
        Mean motion 2 pi / period, rad/day.
    T : float
        Orbital period, days (same as ``period``).
    q : float or None
        Perihelion distance a (1 - e) in au, when ``a`` is given.
    """

    e: float
    period: float
    sigma: float | None = None
    moments: tuple | None = None
    a: float | None = None
    name: str = field(default="", compare=False)

    def __post_init__(self):
        e = check_finite("e", self.e)
        if not 0.0 <= e < 1.0:
            raise ValueError(f"e must be in [0, 1) (a closed orbit), got {e!r}")
        period = check_finite("period", self.period)
        if not period > 0.0:
            raise ValueError(f"period must be > 0 days, got {period!r}")
        moments = self.moments
        if moments is not None:
            try:
                moments = tuple(check_finite(f"moments[{i}]", m) for i, m in enumerate(moments))
            except TypeError:
                raise ValueError(f"moments must be a tuple (A, B, C), got {self.moments!r}") from None
            if len(moments) != 3:
                raise ValueError(f"moments must have 3 entries (A, B, C), got {len(moments)}")
            A, B, C = moments
            if min(moments) <= 0.0:
                raise ValueError(f"moments must be positive, got {moments!r}")
            if not (A <= B <= C):
                raise ValueError(f"moments must be ordered A <= B <= C, got {moments!r}")
            if C > (A + B) * (1.0 + 1e-12):
                raise ValueError(f"moments must satisfy C <= A + B (rigid body), got {moments!r}")
        sigma = self.sigma
        if sigma is None:
            if moments is None:
                raise ValueError("sigma must be given (in (0, 1)) when moments are not")
            sigma = (moments[1] - moments[0]) / moments[2]
        sigma = check_finite("sigma", sigma)
        if not 0.0 < sigma < 1.0:
            raise ValueError(f"sigma must be in (0, 1), got {sigma!r}")
        if moments is not None:
            implied = (moments[1] - moments[0]) / moments[2]
            if abs(implied - sigma) > 1e-9 * max(1.0, abs(sigma)):
                raise ValueError(
                    f"sigma={sigma!r} disagrees with the moments, whose (B-A)/C = {implied!r}")
        a = self.a
        if a is not None:
            a = check_finite("a", a)
            if not a > 0.0:
                raise ValueError(f"a must be > 0 au, got {a!r}")
        object.__setattr__(self, "e", e)
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "sigma", sigma)
        object.__setattr__(self, "moments", moments)
        object.__setattr__(self, "a", a)

    @property
    def n(self) -> float:
        """Mean motion, rad/day."""
        return 2.0 * math.pi / self.period

    @property
    def T(self) -> float:
        """Orbital period, days."""
        return self.period

    @property
    def q(self):
        """Perihelion distance a (1 - e), au (None without ``a``)."""
        return None if self.a is None else self.a * (1.0 - self.e)

    def replace(self, **changes) -> "Body":
        """A copy with some parameters changed (validated again)."""
        d = dict(e=self.e, period=self.period, sigma=self.sigma, moments=self.moments,
                 a=self.a, name=self.name)
        if "moments" in changes and "sigma" not in changes:
            d["sigma"] = None
        if "sigma" in changes and "moments" not in changes:
            d["moments"] = None
        d.update(changes)
        return Body(**d)

    def as_dict(self) -> dict:
        """Every field, as plain JSON values (``from_dict`` makes the body again)."""
        return {"e": self.e, "period": self.period, "sigma": self.sigma,
                "moments": None if self.moments is None else list(self.moments),
                "a": self.a, "name": self.name}

    @classmethod
    def from_dict(cls, d) -> "Body":
        """The body of ``as_dict`` (or of ``key``: then without ``a`` and ``name``)."""
        m = d.get("moments")
        return cls(e=d["e"], period=d["period"], sigma=d.get("sigma"),
                   moments=None if m is None else tuple(m), a=d.get("a"),
                   name=d.get("name", ""))

    def key(self) -> dict:
        """Every parameter that changes a result, for cache keys."""
        return {"e": self.e, "period": self.period, "sigma": self.sigma,
                "moments": None if self.moments is None else list(self.moments)}

    def planar_params(self) -> np.ndarray:
        """Kernel parameter vector ``[e, sigma]`` of the planar equations (float64, shape (2,))."""
        return np.array([self.e, self.sigma], dtype=np.float64)


def check_body(body, *, moments=False):
    """Return ``body`` if it is a ``Body`` (with principal moments when ``moments``), else
    raise ``ValueError``."""
    if not isinstance(body, Body):
        raise ValueError(f"body must be a hy51lib.Body, got {type(body).__name__}")
    if moments and body.moments is None:
        raise ValueError("body must have principal moments (A, B, C) for the 3D model "
                         "(e.g. hy51lib.HY51_3D), got moments=None")
    return body


#: 2006 HY51 with the planar runs' triaxiality (docs/physics.md).
HY51 = Body(e=0.9684, period=4.17 * DAYS_PER_YEAR, sigma=0.2, a=2.59, name="2006 HY51")

#: 2006 HY51 with the 3D run's moments: (B-A)/C = 0.1611, (C-A)/B = 0.3423, (C-B)/A = 0.1918.
HY51_3D = Body(e=0.9684, period=4.17 * DAYS_PER_YEAR,
               moments=moments_from_ratios(0.1611, 0.3423, 0.1918), a=2.59,
               name="2006 HY51 (3D)")
