"""Name the kind of a spin state from its sequence of aphelion (and perihelion) states.

The kinds (paper §4):

* **regular** — ω_ap nearly constant (weak libration), θ_ap mod π nearly constant:
  *aligned* (≈ 0 mod π) or *sidewise* (≈ π/2).  The mean rotation per orbit is then
  a whole number of half turns: a κ:2 (or κ:1 when κ is even) commensurability.
* **switching** — ω_ap nearly constant, θ_ap mod π cycles through P > 1 values,
  P orbits per cycle; the mean spin is p/f n with f > 2 (e.g. 4169:4).
* **jumping** — θ_ap mod π nearly constant, ω_ap alternating between two levels
  on consecutive orbits, each level off the commensurability by a finite amount: the
  period-2 orbit born where a κ:2 centre period-doubled (its one-orbit trace passed
  −2), around the old centre's mean spin (958.5 n = 1917:2 for the paper's Fig. 7).
* **unstable-centre** — what the rules above would call regular, where the caller
  has found the periodic centre of that resonance unstable (``centre_trace``,
  |trace J| >= 2 by direct integration: ``islands.symmetric_center``): no island
  surrounds a hyperbolic or period-doubled centre, so the state is not a resonance of
  that kind (the label says which: trace > 2 hyperbolic, < −2 period-doubled).
* **quasi-periodic** — ω_ap stays in the band but the mean spin is no p/q (or θ_ap
  does not cluster), and frequency analysis finds an invariant curve
  (``frequency.regular_by_frequency``: the rotation number and the main frequency of
  the two halves agree): regular motion that is not a resonance.
* **chaotic** — anything else (ω wanders beyond the band, or no order is found).

The commensurability comes from the *mean rotation*, ⟨ω⟩/n = Δθ/(2π N) over N
orbits of unwrapped θ, which is exact for a librating state; the aphelion spin
differs from ⟨ω⟩ by the net effect of the perihelion burst.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

__all__ = ["Classification", "classify", "commensurability", "orientation_of",
           "circular_mean_mod_pi", "KINDS", "centre_kind"]

#: The kinds ``classify`` names.
KINDS = ("regular", "switching", "jumping", "unstable-centre", "quasi-periodic", "chaotic")


def centre_kind(trace):
    """``"elliptic"`` (|trace| < 2: a stable centre, an island around it),
    ``"hyperbolic"`` (trace >= 2) or ``"period-doubled"`` (trace <= −2) of a periodic
    orbit from the trace of its Jacobian."""
    t = float(trace)
    if abs(t) < 2.0:
        return "elliptic"
    return "hyperbolic" if t >= 2.0 else "period-doubled"


@dataclass(frozen=True)
class Classification:
    """The verdict of ``classify`` and the figures that decided it.

    Attributes
    ----------
    kind : str
        ``"regular"``, ``"switching"``, ``"jumping"``, ``"unstable-centre"``,
        ``"quasi-periodic"`` or ``"chaotic"`` (``KINDS``).
    orientation : str or None
        ``"aligned"``, ``"sidewise"`` or ``"oblique"`` (θ_ap mod π of regular and
        jumping states); None otherwise.
    label : str
        ``kind`` with the orientation, e.g. ``"regular aligned"``.
    commensurability : str or None
        ``"p:q"`` of the mean spin ⟨ω⟩/n = p/q (q <= max_order), e.g. ``"964:1"``.
    order : int or None
        The denominator q.
    mean_spin_n : float
        ⟨ω⟩/n from the unwrapped θ (rotation per orbit / 2π).
    omega_mean : float
        Mean aphelion spin, units of n.
    omega_spread : float
        max − min of the aphelion spin, units of n (within each level for jumping).
    omega_levels : tuple of float or None
        Jumping: the (high, low) aphelion levels, units of n.
    offset_from_commensurability : float or None
        Aphelion spin (each level, for jumping: the high one) minus p/q, units of n.
    theta_cycle : tuple of float or None
        θ_ap mod π visited in turn (one value for regular/jumping, P for switching).
    theta_peri_cycle : tuple of float or None
        The same at perihelia, when given.
    details : dict
        The statistics behind the verdict.
    """

    kind: str
    orientation: str | None
    label: str
    commensurability: str | None
    order: int | None
    mean_spin_n: float
    omega_mean: float
    omega_spread: float
    omega_levels: tuple | None = None
    offset_from_commensurability: float | None = None
    theta_cycle: tuple | None = None
    theta_peri_cycle: tuple | None = None
    details: dict = field(default_factory=dict)

    def as_dict(self):
        """Plain-JSON form."""
        from .run.store import to_jsonable
        return to_jsonable({k: getattr(self, k) for k in self.__dataclass_fields__})


def circular_mean_mod_pi(theta):
    """Mean direction of angles defined mod π, in [0, π), and its concentration R in [0, 1].

    The mean of exp(2iθ): R = 1 for identical angles, R ≈ 0 for uniformly spread ones.
    """
    z = np.mean(np.exp(2j * np.asarray(theta, dtype=float)))
    return float(np.angle(z) / 2.0 % math.pi), float(abs(z))


def orientation_of(theta_mod_pi, tol=math.pi / 8):
    """``"aligned"`` (within ``tol`` of 0 mod π), ``"sidewise"`` (of π/2), else ``"oblique"``."""
    t = float(theta_mod_pi) % math.pi
    if min(t, math.pi - t) <= tol:
        return "aligned"
    if abs(t - math.pi / 2) <= tol:
        return "sidewise"
    return "oblique"


def commensurability(mean_spin_n, max_order=8, tol=2e-3):
    """The fraction p/q (q <= max_order) within ``tol`` of ``mean_spin_n``, or None.

    Returns
    -------
    (p, q) or None
    """
    fr = Fraction(float(mean_spin_n)).limit_denominator(int(max_order))
    if abs(float(fr) - mean_spin_n) <= tol:
        return fr.numerator, fr.denominator
    return None


def _cycle(theta, period):
    """Circular means mod π of θ in each residue class k mod ``period``, and the minimum R."""
    theta = np.asarray(theta, dtype=float)
    means, rs = [], []
    for k in range(period):
        m, r = circular_mean_mod_pi(theta[k::period])
        means.append(m)
        rs.append(r)
    return means, min(rs)


def classify(theta_ap, omega_ap, theta_peri=None, omega_peri=None, *, band=2.0,
             max_order=8, theta_concentration=0.9, jump_ratio=8.0, jump_min=1e-3,
             commensurability_tol=2e-3, centre_trace=None, frequency_check=True):
    """Name the kind of a sequence of aphelion states.

    Parameters
    ----------
    theta_ap : array_like, shape (N+1,)
        Unwrapped orientation at consecutive aphelia, rad (N >= 4 orbits).
    omega_ap : array_like, shape (N+1,)
        Aphelion spin, units of n.
    theta_peri, omega_peri : array_like, shape (N,), optional
        The same at the perihelia between them (reported, not required).
    band : float
        Largest |ω − median ω| of a resonant state, units of n (the capture band).
    max_order : int
        Largest denominator q of a commensurability p:q (and of a switching cycle).
    theta_concentration : float
        Least circular concentration R of θ_ap mod π in each cycle class to count
        as ordered (1 = all equal, 0 = uniform).
    jump_ratio : float
        Jumping when the even/odd level gap exceeds this many times the scatter
        within the levels.
    jump_min : float
        ... and exceeds this, units of n.
    commensurability_tol : float
        Tolerance on ⟨ω⟩/n of the p/q match.
    centre_trace : float, optional
        Trace of the one-orbit Jacobian of the resonance's periodic centre, when the
        caller has found it (``islands.symmetric_center``): a state the rules call
        regular is then ``"unstable-centre"`` unless |trace| < 2.
    frequency_check : bool
        Name ``"quasi-periodic"`` a state that stays in the band without a p/q lock
        when frequency analysis finds it regular (needs >= 32 orbits).

    Returns
    -------
    Classification
    """
    th = np.asarray(theta_ap, dtype=float)
    om = np.asarray(omega_ap, dtype=float)
    if th.ndim != 1 or th.shape != om.shape:
        raise ValueError("theta_ap and omega_ap must be 1-D arrays of equal length")
    if th.size < 5:
        raise ValueError(f"theta_ap needs at least 5 aphelia (4 orbits), got {th.size}")
    if not (np.all(np.isfinite(th)) and np.all(np.isfinite(om))):
        raise ValueError("theta_ap and omega_ap must be finite")
    if int(max_order) < 1:
        raise ValueError(f"max_order must be >= 1, got {max_order!r}")
    n_orb = th.size - 1
    mean_spin = float((th[-1] - th[0]) / (2.0 * math.pi * n_orb))
    med = float(np.median(om))
    excursion = float(np.max(np.abs(om - med)))
    spread = float(np.ptp(om))
    frac = commensurability(mean_spin, max_order, commensurability_tol)
    comm = None if frac is None else f"{frac[0]}:{frac[1]}"
    order = None if frac is None else frac[1]
    details = {"n_orbits": n_orb, "omega_excursion_n": excursion, "mean_spin_n": mean_spin}

    peri_cycle = None

    def verdict(kind, orient=None, **kw):
        label = kind if orient is None else f"{kind} {orient}"
        if kind == "unstable-centre":
            label = f"{orient} around a {details['centre']} centre"
        locked = kind not in ("chaotic", "quasi-periodic")
        return Classification(kind=kind, orientation=orient, label=label,
                              commensurability=comm if locked else None,
                              order=order if locked else None,
                              mean_spin_n=mean_spin, omega_mean=float(np.mean(om)),
                              omega_spread=kw.pop("spread", spread),
                              theta_peri_cycle=peri_cycle, details=details, **kw)

    def unlocked(reason):
        """No p/q order: quasi-periodic if frequency analysis finds an invariant curve."""
        details["reason"] = reason
        if frequency_check and n_orb >= 32:
            from .frequency import drift, regular_by_frequency
            d = drift(th, om)
            details.update({"rotation_drift": d.rotation_drift,
                            "frequency_drift": d.frequency_drift})
            if regular_by_frequency(d):
                return verdict("quasi-periodic")
        return verdict("chaotic")

    if excursion > band:
        details["reason"] = f"aphelion spin leaves the ±{band} n band"
        return verdict("chaotic")
    if frac is None:
        return unlocked(f"mean spin {mean_spin:.6f} n is no p/q with q <= {max_order}")
    # Rotation per orbit mod pi decides the theta cycle: (2 p / q) half-turns per orbit.
    p, q = frac
    period = q // math.gcd(2 * p, q)
    means, rmin = _cycle(th, period)
    details.update({"theta_cycle_period": period, "theta_concentration": rmin})
    if theta_peri is not None:
        tp = np.asarray(theta_peri, dtype=float)
        if tp.size >= period:
            peri_cycle = tuple(_cycle(tp, period)[0])
    if rmin < theta_concentration:
        return unlocked(f"θ_ap mod π does not cluster (R = {rmin:.3f})")
    if period > 1:
        return verdict("switching", theta_cycle=tuple(means),
                       offset_from_commensurability=float(np.mean(om)) - p / q)
    # Constant orientation: regular, or jumping between two aphelion levels.
    orient = orientation_of(means[0])
    even, odd = om[0::2], om[1::2]
    gap = float(np.mean(even) - np.mean(odd))
    scatter = float(max(np.std(even), np.std(odd)))
    details.update({"even_odd_gap_n": gap, "level_scatter_n": scatter})
    if abs(gap) > max(jump_min, jump_ratio * scatter):
        hi, lo = (float(np.mean(even)), float(np.mean(odd)))
        if hi < lo:
            hi, lo = lo, hi
        return verdict("jumping", orient, omega_levels=(hi, lo), theta_cycle=(means[0],),
                       offset_from_commensurability=hi - p / q,
                       spread=float(max(np.ptp(even), np.ptp(odd))))
    if centre_trace is not None:
        ck = centre_kind(centre_trace)
        details.update({"centre_trace": float(centre_trace), "centre": ck})
        if ck != "elliptic":
            details["reason"] = f"its {comm} centre is {ck} (trace {float(centre_trace):.4g})"
            return verdict("unstable-centre", orient, theta_cycle=(means[0],),
                           offset_from_commensurability=float(np.mean(om)) - p / q)
    return verdict("regular", orient, theta_cycle=(means[0],),
                   offset_from_commensurability=float(np.mean(om)) - p / q)
