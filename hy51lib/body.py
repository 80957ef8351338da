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

from ._validate import check_finite, check_real

__all__ = ["Body", "HY51", "HY51_3D", "moments_from_ratios", "check_body", "body_params",
           "body_from_params", "BODY_PARAMS", "BODY_PARAMS_3D", "read_bodies", "PAPER_BODIES"]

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


#: The paper's bodies: its results are compared with the paper only for these (by
#: ``Body.key``), and they are the entries of ``reference/bodies.yaml`` marked ``paper``.
PAPER_BODIES = (HY51, HY51_3D)

#: The names under which a section's parameters (its notebook's ``parameters`` cell) give
#: the body: planar sections by ``sigma``, the 3D section by the principal ``moments``.
BODY_PARAMS = ("name", "e", "period_days", "sigma", "a_au")
BODY_PARAMS_3D = ("name", "e", "period_days", "moments", "a_au")


def body_params(body, *, moments=False) -> dict:
    """The parameters that give ``body`` in a section's parameters (``BODY_PARAMS``, or
    ``BODY_PARAMS_3D`` when ``moments``); ``body_from_params`` makes the body again.

    Parameters
    ----------
    body : Body
    moments : bool
        Give the principal moments ``[A, B, C]`` instead of ``sigma`` (the 3D model).

    Returns
    -------
    dict
        ``name``, ``e``, ``period_days`` (days), ``sigma`` or ``moments``, ``a_au`` (au,
        or None): plain JSON values.
    """
    check_body(body, moments=moments)
    d = {"name": body.name, "e": body.e, "period_days": body.period}
    if moments:
        d["moments"] = list(body.moments)
    else:
        d["sigma"] = body.sigma
    d["a_au"] = body.a
    return d


def body_from_params(p, *, moments=False) -> Body:
    """The body a section's parameters give (the keys of ``body_params``).

    Parameters
    ----------
    p : mapping
        Holds ``name`` (str), ``e`` in [0, 1), ``period_days`` > 0, ``sigma`` in (0, 1)
        (or, when ``moments``, ``moments`` = [A, B, C] with A <= B <= C <= A + B) and
        ``a_au`` > 0 or None.

    Raises
    ------
    ValueError
        Naming the parameter as the section's parameters spell it, and its range.
    """
    keys = BODY_PARAMS_3D if moments else BODY_PARAMS
    missing = [k for k in keys if k not in p]
    if missing:
        raise ValueError(f"the body's parameters {missing} are missing (a body is given by "
                         f"{list(keys)})")
    if not isinstance(p["name"], str) or not p["name"].strip():
        raise ValueError(f"name must be a non-empty string (the body's name), got {p['name']!r}")
    period = check_real("period_days", p["period_days"], 0.0, lo_open=True)
    a = None if p["a_au"] is None else check_real("a_au", p["a_au"], 0.0, lo_open=True)
    if moments:
        m = p["moments"]
        if not isinstance(m, (list, tuple)) or len(m) != 3:
            raise ValueError(f"moments must be a list [A, B, C] of 3 positive numbers, got {m!r}")
        return Body(e=p["e"], period=period, moments=tuple(m), a=a, name=p["name"])
    return Body(e=p["e"], period=period, sigma=p["sigma"], a=a, name=p["name"])


def read_bodies(text):
    """The bodies of a bodies file (YAML text, as ``reference/bodies.yaml``), checked.

    Parameters
    ----------
    text : str
        A YAML mapping ``bodies: {key: entry}``; each entry gives the body's parameters
        (``name``, ``e``, ``period_days``, ``sigma`` or ``moments``, ``a_au``), ``paper``
        (bool: the paper's own body) and ``source`` (where the elements come from).

    Returns
    -------
    dict
        ``key -> {"body": Body, "params": body_params(body), "paper": bool, "source": str}``.

    Raises
    ------
    ValueError
        Naming the entry and the field: a missing or unknown field, a value out of range.
    """
    import yaml

    doc = yaml.safe_load(text)
    if not isinstance(doc, dict) or not isinstance(doc.get("bodies"), dict) or not doc["bodies"]:
        raise ValueError("a bodies file must hold a non-empty mapping 'bodies: {key: entry}'")
    out = {}
    for key, entry in doc["bodies"].items():
        if not isinstance(entry, dict):
            raise ValueError(f"bodies[{key!r}] must be a mapping of the body's parameters")
        three_d = "moments" in entry
        allowed = set(BODY_PARAMS_3D if three_d else BODY_PARAMS) | {"paper", "source"}
        unknown = sorted(set(entry) - allowed)
        missing = sorted(allowed - set(entry))
        if unknown or missing:
            raise ValueError(f"bodies[{key!r}]: unknown fields {unknown}, missing {missing}; "
                             f"an entry has {sorted(allowed)}")
        if not isinstance(entry["paper"], bool) or not isinstance(entry["source"], str):
            raise ValueError(f"bodies[{key!r}]: paper must be true/false and source a text")
        try:
            body = body_from_params(entry, moments=three_d)
        except ValueError as exc:
            raise ValueError(f"bodies[{key!r}]: {exc}") from None
        if entry["paper"] != any(body.key() == b.key() for b in PAPER_BODIES):
            raise ValueError(f"bodies[{key!r}]: paper must be true exactly for the paper's "
                             f"bodies (body.PAPER_BODIES), got {entry['paper']!r}")
        out[str(key)] = {"body": body, "params": body_params(body, moments=three_d),
                         "paper": entry["paper"], "source": " ".join(entry["source"].split())}
    return out
