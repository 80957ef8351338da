"""Mapping resonance islands by direct integration: stay tests, bisection, scans, grouping.

Orchestration level (paper §3, Figs. 3-4, and the atlas of high-spin resonances).  One
jitted loop, :func:`track_kernel`, integrates orbit by orbit over
``planar.integrate_stops`` and stops as soon as the aphelion state leaves the band of a
resonance, so escaping starts cost a few orbits instead of hundreds.

Definitions
-----------
*Resonant angle.*  For a commensurability p:q the mean rotation is ``p/q`` turns per
orbit, so over k orbits the unwrapped aphelion angle advances by ``2 pi (p/q) k`` plus a
bounded libration.  The resonant angle of orbit k is

    psi_k = theta_k - theta_ref - 2 pi (p/q) k,      psi_0 = wrap(theta_0 - theta_ref)

with ``wrap`` into [-pi/2, pi/2) (theta and theta + pi are one orientation).  A start
*follows* p:q while ``|psi_k| < psi_max`` (default pi/2: the orientation never slips a
half turn against the resonant rotation) and the aphelion spin stays in
``[omega_lo, omega_hi]``.

*Stays in the island* (:func:`stays_in_island`).  The start (theta_0, omega_0) at
aphelion stays in the island of an :class:`Island` (p:q, centre (theta_c, omega_c)) when

1. it follows p:q for all ``n_orbits`` orbits with ``theta_ref = theta_c``,
   ``psi_max = pi/2`` and ``|omega_k - omega_c| <= omega_band`` (0.5 n by default, the
   spacing of the kappa:2 chain), and
2. ``classify`` names its aphelion section (and perihelia) with the island's kind
   (e.g. ``"regular"``), its orientation (e.g. ``"aligned"``, optional) and the
   commensurability ``"p:q"`` (``band`` = ``omega_band``).

*Half-width* along a ray from the centre (:func:`ray_boundary`): the distance to the
*first* start along the ray that does not stay, found by stepping outward and then
bisecting the last bracket; the result is the bracket (inside, outside) and its width.

*Symmetric centres* (:func:`symmetric_center`).  The planar equation is reversible:
with perihelion orientation theta_p = 0 mod pi/2, theta(t) -> 2 theta_p - theta(-t)
maps solutions to solutions.  An aphelion start at theta_a in {0, pi/2} (mod pi) whose
perihelion angle is 0 mod pi/2 is therefore a periodic point of the section mod pi
(omega(T/2) = omega(-T/2), theta(T/2) = 2 theta_p - theta_a): a one-dimensional root
in omega, which locates island centres to ~1e-9 n.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from . import planar
from ._validate import check_finite, check_n_orbits
from .bisect import ray_boundary
from .body import check_body
from .classify import classify
from .core.dop853 import STATUS_OK, status_message
from .core.track import peri_angle, track_kernel

__all__ = ["Island", "TrackResult", "track", "follows", "stays_in_island",
           "section_in_island", "candidate_rotations", "symmetric_center", "perihelion_angle",
           "scan_start", "wrap_pi", "REASONS", "ISLANDS_VERSION", "measure_side",
           "section_task", "scan_task", "center_task"]

#: Bumped whenever a change here can change results (cache keys use it).
ISLANDS_VERSION = "islands-3"

#: Why a tracked start stopped.
REASON_COMPLETED = 0
REASON_OMEGA_BAND = 1
REASON_SLIPPED = 2
REASON_INTEGRATOR = 3
REASONS = {REASON_COMPLETED: "completed", REASON_OMEGA_BAND: "aphelion spin left the band",
           REASON_SLIPPED: "resonant angle slipped (|psi| >= psi_max) for every p:q",
           REASON_INTEGRATOR: "integrator failure"}

_MAX_STEPS_PER_ORBIT = 2_000_000
_TWO_PI = 2.0 * math.pi


def wrap_pi(x):
    """Angles into [-pi/2, pi/2) (orientations are defined mod pi)."""
    return (np.asarray(x, dtype=float) + math.pi / 2) % math.pi - math.pi / 2


@dataclass(frozen=True)
class TrackResult:
    """The outcome of :func:`track`: how far the start followed its resonance(s).

    Attributes
    ----------
    n_done : int
        Orbits completed.
    survived : bool
        All requested orbits completed inside the band.
    reason : str
        ``REASONS[...]``.
    theta_ap, omega_ap : ndarray, shape (n_done + 1,)
        Unwrapped aphelion angle (rad) and spin (n).
    theta_peri, omega_peri : ndarray, shape (n_done,)
        The same at the perihelia (after the kick).
    alive : tuple of str
        The candidate commensurabilities "p:q" still followed at the end.
    """

    n_done: int
    survived: bool
    reason: str
    theta_ap: np.ndarray
    omega_ap: np.ndarray
    theta_peri: np.ndarray
    omega_peri: np.ndarray
    alive: tuple = ()


def _as_fractions(commensurabilities):
    out = []
    for c in commensurabilities:
        if isinstance(c, str):
            try:
                a, b = c.split(":")
                fr = Fraction(int(a), int(b))
            except (ValueError, ZeroDivisionError):
                raise ValueError(f"commensurability must look like 'p:q' (q >= 1), "
                                 f"got {c!r}") from None
        elif isinstance(c, Fraction):
            fr = c
        elif isinstance(c, tuple) and len(c) == 2:
            if int(c[1]) < 1:
                raise ValueError(f"commensurability q must be >= 1, got {c!r}")
            fr = Fraction(int(c[0]), int(c[1]))
        else:
            raise ValueError(f"commensurability must be 'p:q', (p, q) or a Fraction, got {c!r}")
        if fr.denominator < 1:
            raise ValueError(f"commensurability q must be >= 1, got {c!r}")
        out.append(fr)
    if not out:
        raise ValueError("at least one commensurability is required")
    return out


def _fr_str(fr):
    return f"{fr.numerator}:{fr.denominator}"


def candidate_rotations(omega0, half_range=1.0, max_order=8):
    """Every p/q (q <= max_order) within ``half_range`` n of ``omega0``, as "p:q" strings."""
    omega0 = check_finite("omega0", omega0)
    half_range = check_finite("half_range", half_range)
    if half_range <= 0:
        raise ValueError(f"half_range must be > 0 n, got {half_range!r}")
    if int(max_order) < 1:
        raise ValueError(f"max_order must be >= 1, got {max_order!r}")
    seen = set()
    for q in range(1, int(max_order) + 1):
        lo = math.ceil((omega0 - half_range) * q)
        hi = math.floor((omega0 + half_range) * q)
        for pp in range(lo, hi + 1):
            seen.add(Fraction(pp, q))
    return [_fr_str(f) for f in sorted(seen)]


def track(theta0, omega0, n_orbits, commensurabilities, *, body, kick=0.0,
          kick_orbits=None, theta_ref=None, psi_max=math.pi / 2, omega_band=None,
          rtol=planar.DEFAULT_RTOL, atol=planar.DEFAULT_ATOL):
    """Follow an aphelion start orbit by orbit while it follows one of the resonances.

    Parameters
    ----------
    theta0 : float
        Aphelion angle, rad.
    omega0 : float
        Aphelion spin, units of n.
    n_orbits : int
        At most this many orbits (>= 1).
    commensurabilities : sequence of "p:q" (or (p, q) or Fraction)
        Candidate resonances; the start is followed while at least one keeps
        |psi| < psi_max (see the module notes).
    body : Body
    kick : float
        Change of the spin added at every perihelion, units of n per orbit.
    kick_orbits : int, optional
        Kick only the first ``kick_orbits`` perihelia (default: all).
    theta_ref : float, optional
        Reference orientation of psi (default: ``theta0``).
    psi_max : float
        In (0, pi]: largest |psi|, rad.
    omega_band : (float, float), optional
        Allowed aphelion spin (lo, hi), units of n (default: ``omega0 +- 2``).
    rtol, atol : float

    Returns
    -------
    TrackResult
    """
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    n_orbits = check_n_orbits(n_orbits, minimum=1)
    body = check_body(body)
    kick = check_finite("kick", kick)
    kick_orbits = n_orbits if kick_orbits is None else check_n_orbits(kick_orbits, "kick_orbits")
    psi_max = check_finite("psi_max", psi_max)
    if not 0.0 < psi_max <= math.pi:
        raise ValueError(f"psi_max must be in (0, pi] rad, got {psi_max!r}")
    theta_ref = theta0 if theta_ref is None else check_finite("theta_ref", theta_ref)
    if omega_band is None:
        omega_band = (omega0 - 2.0, omega0 + 2.0)
    try:
        lo, hi = (check_finite("omega_band[0]", omega_band[0]),
                  check_finite("omega_band[1]", omega_band[1]))
    except (TypeError, IndexError):
        raise ValueError(f"omega_band must be (lo, hi) in n, got {omega_band!r}") from None
    if not lo < hi:
        raise ValueError(f"omega_band must have lo < hi, got {omega_band!r}")
    rtol, atol = planar.tolerances(rtol, atol)
    fracs = _as_fractions(commensurabilities)
    rots = np.array([_TWO_PI * float(f) for f in fracs])
    out_ap = np.empty((n_orbits + 1, 2))
    out_peri = np.empty((n_orbits, 2))
    alive = np.zeros(rots.size, dtype=np.int64)
    n_done, reason, status = track_kernel(theta0, omega0, planar.kernel_params(body),
                                          n_orbits, kick, kick_orbits, rots, theta_ref,
                                          psi_max, lo, hi,
                                          rtol, atol, _MAX_STEPS_PER_ORBIT, out_ap,
                                          out_peri, alive)
    if reason == REASON_INTEGRATOR:
        raise RuntimeError(f"planar integration failed in orbit {n_done}: "
                           f"{status_message(status)}")
    return TrackResult(n_done=int(n_done), survived=(reason == REASON_COMPLETED),
                       reason=REASONS[int(reason)],
                       theta_ap=out_ap[:n_done + 1, 0].copy(),
                       omega_ap=out_ap[:n_done + 1, 1].copy(),
                       theta_peri=out_peri[:n_done, 0].copy(),
                       omega_peri=out_peri[:n_done, 1].copy(),
                       alive=(tuple(_fr_str(f) for f, a in zip(fracs, alive) if a)
                              if reason == REASON_COMPLETED else ()))


def follows(theta0, omega0, n_orbits, commensurability, **kw):
    """True when the start follows ``commensurability`` for ``n_orbits`` (see :func:`track`)."""
    return track(theta0, omega0, n_orbits, [commensurability], **kw).survived


# ----------------------------------------------------------------------------- islands

@dataclass(frozen=True)
class Island:
    """A resonance island: commensurability, centre and the verdict its orbits get.

    Parameters
    ----------
    commensurability : str
        ``"p:q"``, e.g. ``"964:1"``.
    theta_c : float
        Aphelion orientation of the centre, rad (mod pi).
    omega_c : float
        Aphelion spin of the centre, units of n.
    kind : str
        The ``classify`` kind its orbits get (``"regular"``, ``"switching"``, ...).
    orientation : str or None
        ... and orientation (``"aligned"``, ``"sidewise"``), or None to accept any.
    omega_band : float
        Largest |omega_k - omega_c| of an orbit in the island, n.
    psi_max : float
        Largest |psi| about theta_c, rad.
    """

    commensurability: str
    theta_c: float
    omega_c: float
    kind: str = "regular"
    orientation: str | None = None
    omega_band: float = 0.5
    psi_max: float = math.pi / 2

    def __post_init__(self):
        fr = _as_fractions([self.commensurability])[0]
        object.__setattr__(self, "commensurability", _fr_str(fr))
        object.__setattr__(self, "theta_c", check_finite("theta_c", self.theta_c))
        object.__setattr__(self, "omega_c", check_finite("omega_c", self.omega_c))
        if self.kind not in ("regular", "switching", "jumping"):
            raise ValueError(f"kind must be regular, switching or jumping, got {self.kind!r}")
        if self.orientation not in (None, "aligned", "sidewise", "oblique"):
            raise ValueError(f"orientation must be aligned, sidewise, oblique or None, "
                             f"got {self.orientation!r}")
        if not check_finite("omega_band", self.omega_band) > 0:
            raise ValueError(f"omega_band must be > 0 n, got {self.omega_band!r}")
        if not 0 < check_finite("psi_max", self.psi_max) <= math.pi:
            raise ValueError(f"psi_max must be in (0, pi], got {self.psi_max!r}")

    @property
    def fraction(self):
        return _as_fractions([self.commensurability])[0]

    def key(self):
        return {"commensurability": self.commensurability, "theta_c": self.theta_c,
                "omega_c": self.omega_c, "kind": self.kind, "orientation": self.orientation,
                "omega_band": self.omega_band, "psi_max": self.psi_max}


def stays_in_island(theta0, omega0, island, n_orbits=200, *, body, kick=0.0,
                    kick_orbits=None, check_orientation=True, rtol=planar.DEFAULT_RTOL,
                    atol=planar.DEFAULT_ATOL, return_track=False):
    """Does the aphelion start stay in ``island`` for ``n_orbits`` orbits?

    True when (1) it follows the island's p:q about ``theta_c`` with ``|psi| <
    psi_max`` and ``|omega - omega_c| <= omega_band`` at every aphelion, and (2)
    ``classify`` gives the island's kind, commensurability and (when
    ``check_orientation``) orientation.  ``n_orbits`` must be >= 4.

    Returns
    -------
    bool, or (bool, TrackResult, Classification or None) with ``return_track``.
    """
    if not isinstance(island, Island):
        raise ValueError(f"island must be an islands.Island, got {type(island).__name__}")
    n_orbits = check_n_orbits(n_orbits, minimum=4)
    tr = track(theta0, omega0, n_orbits, [island.commensurability], body=body, kick=kick,
               kick_orbits=kick_orbits, theta_ref=island.theta_c, psi_max=island.psi_max,
               omega_band=(island.omega_c - island.omega_band,
                           island.omega_c + island.omega_band), rtol=rtol, atol=atol)
    cl = None
    ok = tr.survived
    if ok:
        cl = _island_classification(tr.theta_ap, tr.omega_ap, tr.theta_peri, tr.omega_peri,
                                    island)
        ok = _verdict_matches(cl, island, check_orientation)
    return (ok, tr, cl) if return_track else ok


def _island_classification(theta_ap, omega_ap, theta_peri, omega_peri, island):
    return classify(theta_ap, omega_ap, theta_peri, omega_peri, band=island.omega_band,
                    max_order=max(8, island.fraction.denominator))


def _verdict_matches(cl, island, check_orientation):
    return (cl.kind == island.kind and cl.commensurability == island.commensurability
            and (not check_orientation or island.orientation is None
                 or cl.orientation == island.orientation))


def section_in_island(theta_ap, omega_ap, island, theta_peri=None, omega_peri=None, *,
                      check_orientation=True):
    """The test of :func:`stays_in_island` applied to an already computed section.

    Parameters
    ----------
    theta_ap, omega_ap : array_like, shape (N+1,)
        Unwrapped aphelion angles (rad) and spins (n) from the start (N >= 4).
    island : Island
    theta_peri, omega_peri : array_like, shape (N,), optional

    Returns
    -------
    bool
    """
    if not isinstance(island, Island):
        raise ValueError(f"island must be an islands.Island, got {type(island).__name__}")
    th = np.asarray(theta_ap, dtype=float)
    om = np.asarray(omega_ap, dtype=float)
    if th.ndim != 1 or th.shape != om.shape or th.size < 5:
        raise ValueError("theta_ap and omega_ap must be 1-D, of equal length >= 5")
    if np.any(np.abs(om - island.omega_c) > island.omega_band):
        return False
    k = np.arange(th.size)
    psi = wrap_pi(th[0] - island.theta_c) + (th - th[0]) - _TWO_PI * float(island.fraction) * k
    if np.any(np.abs(psi[1:]) >= island.psi_max):
        return False
    cl = _island_classification(th, om, theta_peri, omega_peri, island)
    return _verdict_matches(cl, island, check_orientation)


# ----------------------------------------------------------------------------- bisection


# ----------------------------------------------------------------------------- centres


def perihelion_angle(theta_a, omega_a, body, rtol=planar.DEFAULT_RTOL,
                     atol=planar.DEFAULT_ATOL):
    """Unwrapped angle (rad) and spin (n) at the first perihelion from an aphelion start."""
    theta_a = check_finite("theta_a", theta_a)
    omega_a = check_finite("omega_a", omega_a)
    th, w, status = peri_angle(theta_a, omega_a, planar.kernel_params(check_body(body)),
                                rtol, atol, _MAX_STEPS_PER_ORBIT)
    if status != STATUS_OK:
        raise RuntimeError(f"planar integration failed: {status_message(status)}")
    return float(th), float(w)


def symmetric_center(theta_a, omega_guess, body, *, half_range=0.2, xtol=1e-10,
                     rtol=planar.DEFAULT_RTOL, atol=planar.DEFAULT_ATOL):
    """The symmetric periodic point (theta_a, omega*) nearest ``omega_guess``.

    ``theta_a`` must be 0 or pi/2 mod pi.  Solves theta_peri(omega) = 0 mod pi/2 (see
    the module notes) with Brent's method in ``omega_guess +- half_range``.

    Returns
    -------
    dict
        ``omega`` (n), ``theta_peri`` (mod pi, rad), ``commensurability`` ("p:q" of the
        rotation per orbit 2 (theta_peri - theta_a)), ``trace`` of the one-orbit
        Jacobian (|trace| < 2: elliptic, a stable centre) and ``elliptic``.
    """
    from scipy.optimize import brentq

    theta_a = check_finite("theta_a", theta_a)
    omega_guess = check_finite("omega_guess", omega_guess)
    r = theta_a % math.pi
    if min(abs(r), abs(r - math.pi / 2), abs(r - math.pi)) > 1e-12:
        raise ValueError(f"theta_a must be 0 or pi/2 mod pi, got {theta_a!r}")
    if not 0 < half_range <= 0.24:
        raise ValueError(f"half_range must be in (0, 0.24] n, got {half_range!r}")
    quarter = math.pi / 2

    def h(w):
        th, _ = perihelion_angle(theta_a, w, body, rtol, atol)
        return (th + quarter / 2) % quarter - quarter / 2

    # theta_peri grows by ~pi per n: sample the bracket, keep the smooth sign change
    # (h jumps from +pi/4 to -pi/4 at the wrap; a root has small |h| on both sides).
    ws = np.linspace(omega_guess - half_range, omega_guess + half_range, 17)
    hs = np.array([h(w) for w in ws])
    roots = []
    for i in range(ws.size - 1):
        if hs[i] == 0.0:
            roots.append(ws[i])
        elif hs[i] * hs[i + 1] < 0 and abs(hs[i] - hs[i + 1]) < quarter / 2:
            roots.append(brentq(h, ws[i], ws[i + 1], xtol=xtol, rtol=1e-15))
    if not roots:
        raise RuntimeError(f"no symmetric periodic point within ±{half_range} n of "
                           f"{omega_guess} at theta_a = {theta_a}")
    w = min(roots, key=lambda x: abs(x - omega_guess))
    th_p, _ = perihelion_angle(theta_a, w, body, rtol, atol)
    rot = 2.0 * (th_p - theta_a)
    fr = Fraction(rot / _TWO_PI).limit_denominator(2)
    trace = _one_orbit_trace(theta_a, w, body, rtol, atol)
    return {"omega": float(w), "theta_a": theta_a, "theta_peri": float(th_p % math.pi),
            "commensurability": _fr_str(fr), "trace": trace, "elliptic": abs(trace) < 2.0}


def resonance_centre(c, body, *, half_range=0.2, rtol=planar.DEFAULT_RTOL,
                     atol=planar.DEFAULT_ATOL):
    """The periodic centre of the κ:1 or κ:2 resonance a classification names.

    For a state that ``classify`` calls regular or jumping (or that a caller may call
    so), aligned or sidewise, with a period-1 θ_ap cycle, the centre is the symmetric
    periodic point on its orientation's symmetry line (θ_ap = 0 or π/2) nearest its
    mean aphelion spin (``symmetric_center``).  Its trace decides what the state is
    (``classify.centre_kind``): an elliptic centre has an island (a resonance); a
    period-doubled one has the period-2 orbit of a jumping resonance around it; a
    hyperbolic one has neither.

    Parameters
    ----------
    c : classify.Classification
    body : Body
    half_range : float
        Search half-width around the state's mean aphelion spin, units of n.

    Returns
    -------
    dict or None
        ``symmetric_center``'s dict plus ``centre`` (``classify.centre_kind``); None
        when the classification has no such centre (another kind, an oblique
        orientation, a longer cycle) or none lies within ``half_range``.
    """
    from .classify import centre_kind
    if c.kind not in ("regular", "jumping", "unstable-centre") or c.order not in (1, 2) or \
            c.orientation not in ("aligned", "sidewise"):
        return None
    line = 0.0 if c.orientation == "aligned" else math.pi / 2
    try:
        out = symmetric_center(line, c.omega_mean, body, half_range=half_range, rtol=rtol,
                               atol=atol)
    except RuntimeError:          # no symmetric periodic point that close
        return None
    out["centre"] = centre_kind(out["trace"])
    return out


def _one_orbit_trace(theta_a, w, body, rtol, atol, eps=1e-6):
    """Trace of the Jacobian of the one-orbit map at (theta_a, w), central differences."""
    p = planar.kernel_params(body)
    jac = np.empty((2, 2))
    for col, (dt, dw) in enumerate(((eps, 0.0), (0.0, eps))):
        plus = planar.one_orbit(theta_a + dt, w + dw, p, rtol, atol, _MAX_STEPS_PER_ORBIT)
        minus = planar.one_orbit(theta_a - dt, w - dw, p, rtol, atol, _MAX_STEPS_PER_ORBIT)
        jac[0, col] = (plus[0] - minus[0]) / (2 * eps)
        jac[1, col] = (plus[1] - minus[1]) / (2 * eps)
    return float(np.trace(jac))


# ----------------------------------------------------------------------------- scans

def scan_start(theta0, omega0, n_orbits, *, body, half_range=0.5, max_order=8,
               psi_max=math.pi / 4, keep_section=False, rtol=planar.DEFAULT_RTOL,
               atol=planar.DEFAULT_ATOL):
    """One start of a resonance scan: follow every p/q near ``omega0``, classify survivors.

    The start is tracked while its aphelion spin stays within ``half_range`` n of
    ``omega0`` and at least one p/q (q <= max_order, within ``half_range``) keeps
    |psi| < psi_max about ``theta0``.  A survivor's section is classified (band
    ``half_range``).

    Returns
    -------
    dict (small, picklable)
        ``theta0``, ``omega0``, ``n_done``, ``survived``, ``stable`` (survived and not
        chaotic), ``kind``, ``orientation``, ``label``, ``commensurability``,
        ``omega_mean``, ``omega_min``, ``omega_max``, ``omega_levels``,
        ``theta_cycle``, ``theta_dev`` (largest |theta_ap - cycle mean| mod pi, rad),
        ``reason``; with ``keep_section`` and a stable start also ``theta_ap``,
        ``omega_ap``.
    """
    cands = candidate_rotations(omega0, half_range, max_order)
    tr = track(theta0, omega0, n_orbits, cands, body=body, theta_ref=theta0,
               psi_max=psi_max, omega_band=(omega0 - half_range, omega0 + half_range),
               rtol=rtol, atol=atol)
    res = {"theta0": float(theta0), "omega0": float(omega0), "n_done": tr.n_done,
           "survived": tr.survived, "stable": False, "kind": None, "orientation": None,
           "label": None, "commensurability": None, "omega_mean": float(np.mean(tr.omega_ap)),
           "omega_min": float(np.min(tr.omega_ap)), "omega_max": float(np.max(tr.omega_ap)),
           "omega_levels": None, "theta_cycle": None, "theta_dev": None,
           "reason": tr.reason}
    if tr.survived and tr.n_done >= 4:
        cl = classify(tr.theta_ap, tr.omega_ap, tr.theta_peri, tr.omega_peri,
                      band=half_range, max_order=max_order)
        res.update(kind=cl.kind, orientation=cl.orientation, label=cl.label,
                   commensurability=cl.commensurability, omega_levels=cl.omega_levels,
                   theta_cycle=cl.theta_cycle,
                   # a resonance's island: quasi-periodic motion (no p/q lock, an
                   # invariant curve) is regular but surrounds no centre of its own
                   stable=cl.kind not in ("chaotic", "quasi-periodic"))
        if cl.theta_cycle:
            P = len(cl.theta_cycle)
            k = np.arange(tr.theta_ap.size) % P
            dev = wrap_pi(tr.theta_ap - np.asarray(cl.theta_cycle)[k])
            res["theta_dev"] = float(np.max(np.abs(dev)))
        if keep_section and res["stable"]:
            res["theta_ap"] = tr.theta_ap
            res["omega_ap"] = tr.omega_ap
    return res


# ----------------------------------------------------------------------------- tasks
# Module-level task functions for ``run.ensemble.run_tasks`` (each returns a small dict
# including ``orbits``, the number of orbits it integrated, for cost accounting).

def _counting(pred_with_orbits):
    """Wrap ``f(x) -> (bool, orbits)`` as a predicate that accumulates ``orbits``."""
    total = [0]

    def pred(x):
        ok, n = pred_with_orbits(x)
        total[0] += n
        return ok
    return pred, total


def measure_side(task):
    """Half-width of an island along one signed axis (a ``run_tasks`` task).

    Parameters
    ----------
    task : dict
        ``island`` (Island), ``axis`` ("theta", "omega", "kick" or "kick1"),
        ``sign`` (+1/-1), ``step``, ``tol``, ``max_distance``, ``n_orbits``, ``body``;
        optional ``rtol``, ``atol``.  "theta"/"omega": starts (theta_c +- d, omega_c)
        / (theta_c, omega_c +- d); "kick": start at the centre with a kick +-d at
        every perihelion (orientation not required, since a steady kick shifts the
        libration centre); "kick1": the same with a single kick at the first
        perihelion.

    Returns
    -------
    dict
        ``axis``, ``sign``, the Boundary fields, ``orbits``.
    """
    isl = task["island"]
    axis, sign = task["axis"], float(task["sign"])
    if axis not in ("theta", "omega", "kick", "kick1"):
        raise ValueError(f"axis must be theta, omega, kick or kick1, got {axis!r}")
    if sign not in (1.0, -1.0):
        raise ValueError(f"sign must be +1 or -1, got {task['sign']!r}")
    body = _task_body(task)
    kw = dict(body=body, rtol=task.get("rtol", planar.DEFAULT_RTOL),
              atol=task.get("atol", planar.DEFAULT_ATOL), return_track=True)
    n_orbits = task["n_orbits"]

    def one(d):
        if axis == "theta":
            ok, tr, _ = stays_in_island(isl.theta_c + sign * d, isl.omega_c, isl, n_orbits, **kw)
        elif axis == "omega":
            ok, tr, _ = stays_in_island(isl.theta_c, isl.omega_c + sign * d, isl, n_orbits, **kw)
        else:
            ok, tr, _ = stays_in_island(isl.theta_c, isl.omega_c, isl, n_orbits,
                                        kick=sign * d, check_orientation=False,
                                        kick_orbits=1 if axis == "kick1" else None, **kw)
        return ok, tr.n_done

    pred, total = _counting(one)
    b = ray_boundary(pred, task["step"], task["max_distance"], task["tol"])
    return {"axis": axis, "sign": int(sign), **b.as_dict(), "orbits": int(total[0])}


def _task_body(task):
    """The body of a ``run_tasks`` task: every task names its body (no default)."""
    if "body" not in task:
        raise ValueError("a task must name its body (task['body'], a hy51lib.Body)")
    return check_body(task["body"])


def section_task(task):
    """An aphelion (and perihelion) section and its verdict (a ``run_tasks`` task).

    ``task``: ``theta0``, ``omega0``, ``n_orbits``, ``body``; optional ``band``,
    ``island`` (then ``in_island``: :func:`section_in_island` of the section).
    Returns the arrays (small: a few hundred states) and the classifier's label.
    """
    body = _task_body(task)
    th, om, tp, op = planar.aphelion_section(task["theta0"], task["omega0"], task["n_orbits"],
                                             body, perihelia=True)
    cl = classify(th, om, tp, op, band=task.get("band", 2.0))
    res = {"theta_ap": th, "omega_ap": om, "label": cl.label,
           "commensurability": cl.commensurability, "orbits": int(task["n_orbits"])}
    if task.get("island") is not None:
        res["in_island"] = section_in_island(th, om, task["island"], tp, op)
    return res


def scan_task(task):
    """:func:`scan_start` as a ``run_tasks`` task: ``task`` holds its arguments (``body``
    among them).

    With ``keep_section`` the aphelion section of a stable start is returned too
    (``theta_ap``, ``omega_ap``), for plots.
    """
    kw = {k: task[k] for k in ("half_range", "max_order", "psi_max") if k in task}
    res = scan_start(task["theta0"], task["omega0"], task["n_orbits"],
                     body=_task_body(task), keep_section=task.get("keep_section", False),
                     **kw)
    res["orbits"] = res["n_done"]
    return res


def center_task(task):
    """:func:`symmetric_center` as a ``run_tasks`` task (``theta_a``, ``omega_guess``,
    ``body``).

    Returns the centre dict, or ``{"error": ...}`` when no symmetric point is found.
    """
    try:
        c = symmetric_center(task["theta_a"], task["omega_guess"], _task_body(task),
                             half_range=task.get("half_range", 0.2))
    except RuntimeError as exc:
        return {"error": str(exc)}
    return c


# ----------------------------------------------------------------------------- catalogue


