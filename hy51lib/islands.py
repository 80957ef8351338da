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
from numba import njit

from . import planar
from .body import HY51, Body, check_finite, check_n_orbits
from .classify import classify
from .integrate import STATUS_OK, status_message

__all__ = ["Island", "TrackResult", "Boundary", "track_kernel", "track", "follows",
           "stays_in_island", "section_in_island", "bisect_boundary", "ray_boundary",
           "candidate_rotations",
           "symmetric_center", "perihelion_angle", "scan_start", "group_islands",
           "wrap_pi", "REASONS", "ISLANDS_VERSION", "measure_side", "section_task",
           "scan_task", "center_task", "catalogue_islands", "on_catalogue",
           "on_symmetry_line", "apply_centre",
           "CATALOGUE_COLUMNS"]

#: Bumped whenever a change here can change results (cache keys use it).
ISLANDS_VERSION = "islands-2"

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


@njit(cache=True, nogil=True)
def _wrap_half(x):
    return (x + 0.5 * math.pi) % math.pi - 0.5 * math.pi


# Cached safely: hy51lib keys numba's cache folder by a hash of all its sources (see
# hy51lib/__init__.py), so a change in ``planar.integrate_stops`` recompiles this too.
@njit(cache=True, nogil=True)
def track_kernel(theta0, w0, p, n_orbits, kick, kick_orbits, rots, theta_ref, psi_max,
                 w_lo, w_hi, rtol, atol, max_steps, out_ap, out_peri, alive):
    """Integrate orbit by orbit from an aphelion state; stop when it leaves the band.

    Parameters
    ----------
    theta0, w0 : float
        Aphelion angle (rad) and spin (units of n) at E = -pi.
    p : ndarray, shape (3,)
        ``planar._kernel_params(body)``.
    n_orbits : int
        Orbits to integrate at most.
    kick : float
        Added to w at the perihelia of the first ``kick_orbits`` orbits (units of n).
    kick_orbits : int
        Number of kicked orbits (>= n_orbits: every orbit).
    rots : ndarray, shape (m,)
        Candidate rotations per orbit, rad (2 pi p/q); m >= 1.
    theta_ref : float
        Reference orientation of the resonant angles, rad.
    psi_max : float
        A candidate dies when its |psi| reaches this (rad).
    w_lo, w_hi : float
        Band of the aphelion spin (units of n).
    rtol, atol : float
    max_steps : int
        Step budget per orbit.
    out_ap : ndarray, shape (n_orbits + 1, 2)
        Unwrapped theta and w at the aphelia (row 0: the start).
    out_peri : ndarray, shape (n_orbits, 2)
        The same at the perihelia (after the kick).
    alive : ndarray of int64, shape (m,)
        Output: 1 for the candidates still followed at the end, else 0.

    Returns
    -------
    n_done : int
        Orbits completed (rows 0..n_done of ``out_ap`` are filled).
    reason : int
        One of ``REASONS``.
    status : int
        Integrator status of the last call.
    """
    m = rots.size
    psi = np.empty(m)
    psi0 = _wrap_half(theta0 - theta_ref)
    for j in range(m):
        psi[j] = psi0
        alive[j] = 1
    out_ap[0, 0] = theta0
    out_ap[0, 1] = w0
    stop_p = np.empty(1)
    stop_p[0] = 0.0
    stop_a = np.empty(1)
    stop_a[0] = math.pi
    stops2 = np.empty(2)
    stops2[0] = 0.0
    stops2[1] = math.pi
    buf1 = np.empty((1, 2))
    buf2 = np.empty((2, 2))
    th_unw = theta0
    th = theta0 % (2.0 * math.pi)
    w = w0
    if not (w_lo <= w0 <= w_hi):
        return 0, 1, 0
    for k in range(n_orbits):
        if kick == 0.0 or k >= kick_orbits:
            status, done, steps = planar.integrate_stops(th, w, -math.pi, stops2, p, rtol,
                                                         atol, max_steps, buf2)
            if status != 0:
                return k, 3, status
            th_p = buf2[0, 0]
            w_p = buf2[0, 1]
            th_a = buf2[1, 0]
            w_a = buf2[1, 1]
        else:
            status, done, steps = planar.integrate_stops(th, w, -math.pi, stop_p, p, rtol,
                                                         atol, max_steps, buf1)
            if status != 0:
                return k, 3, status
            th_p = buf1[0, 0]
            w_p = buf1[0, 1] + kick
            status, done, steps = planar.integrate_stops(th_p, w_p, 0.0, stop_a, p, rtol,
                                                         atol, max_steps, buf1)
            if status != 0:
                return k, 3, status
            th_a = buf1[0, 0]
            w_a = buf1[0, 1]
        out_peri[k, 0] = th_unw + (th_p - th)
        out_peri[k, 1] = w_p
        dth = th_a - th
        th_unw += dth
        th = th_a % (2.0 * math.pi)
        w = w_a
        out_ap[k + 1, 0] = th_unw
        out_ap[k + 1, 1] = w
        if not (w_lo <= w <= w_hi):
            return k + 1, 1, 0
        n_alive = 0
        for j in range(m):
            if alive[j] == 1:
                psi[j] += dth - rots[j]
                if abs(psi[j]) >= psi_max:
                    alive[j] = 0
                else:
                    n_alive += 1
        if n_alive == 0:
            return k + 1, 2, 0
    return n_orbits, 0, 0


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


def _check_body(body):
    if not isinstance(body, Body):
        raise ValueError(f"body must be a hy51lib.Body, got {type(body).__name__}")
    return body


def track(theta0, omega0, n_orbits, commensurabilities, *, body=HY51, kick=0.0,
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
    body = _check_body(body)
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
    rtol, atol = planar._check_tol(rtol, atol)
    fracs = _as_fractions(commensurabilities)
    rots = np.array([_TWO_PI * float(f) for f in fracs])
    out_ap = np.empty((n_orbits + 1, 2))
    out_peri = np.empty((n_orbits, 2))
    alive = np.zeros(rots.size, dtype=np.int64)
    n_done, reason, status = track_kernel(theta0, omega0, planar._kernel_params(body),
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


def stays_in_island(theta0, omega0, island, n_orbits=200, *, body=HY51, kick=0.0,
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
    """

    inside: float
    outside: float | None
    value: float
    tolerance: float
    found: bool
    n_evals: int

    def as_dict(self):
        return {"inside": self.inside, "outside": self.outside, "value": self.value,
                "tolerance": self.tolerance, "found": self.found, "n_evals": self.n_evals}


def bisect_boundary(pred, inside, outside, tol, *, check_ends=False, max_evals=200):
    """Bisect the boundary between a point where ``pred`` holds and one where it fails.

    Parameters
    ----------
    pred : callable
        ``pred(x) -> bool``.
    inside, outside : float
        ``pred(inside)`` is True and ``pred(outside)`` is False (checked with
        ``check_ends``).
    tol : float
        > 0: stop when |outside - inside| <= tol.
    check_ends : bool
        Evaluate both ends first and raise ``ValueError`` if they do not bracket.

    Returns
    -------
    Boundary
    """
    inside = check_finite("inside", inside)
    outside = check_finite("outside", outside)
    tol = check_finite("tol", tol)
    if not tol > 0:
        raise ValueError(f"tol must be > 0, got {tol!r}")
    if inside == outside:
        raise ValueError("inside and outside must differ")
    n = 0
    if check_ends:
        n += 2
        if not pred(inside):
            raise ValueError(f"pred(inside={inside!r}) is False: not a bracket")
        if pred(outside):
            raise ValueError(f"pred(outside={outside!r}) is True: not a bracket")
    while abs(outside - inside) > tol:
        if n >= max_evals:
            raise RuntimeError(f"bisection did not reach tol={tol} in {max_evals} evaluations")
        mid = 0.5 * (inside + outside)
        n += 1
        if pred(mid):
            inside = mid
        else:
            outside = mid
    return Boundary(inside=inside, outside=outside, value=0.5 * (inside + outside),
                    tolerance=abs(outside - inside), found=True, n_evals=n)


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


# ----------------------------------------------------------------------------- centres

@njit(cache=True, nogil=True)
def _peri_angle(theta_a, w, p, rtol, atol, max_steps):
    stops = np.empty(1)
    stops[0] = 0.0
    out = np.empty((1, 2))
    status, done, steps = planar.integrate_stops(theta_a, w, -math.pi, stops, p, rtol, atol,
                                                 max_steps, out)
    return out[0, 0], out[0, 1], status


def perihelion_angle(theta_a, omega_a, body=HY51, rtol=planar.DEFAULT_RTOL,
                     atol=planar.DEFAULT_ATOL):
    """Unwrapped angle (rad) and spin (n) at the first perihelion from an aphelion start."""
    theta_a = check_finite("theta_a", theta_a)
    omega_a = check_finite("omega_a", omega_a)
    th, w, status = _peri_angle(theta_a, omega_a, planar._kernel_params(_check_body(body)),
                                rtol, atol, _MAX_STEPS_PER_ORBIT)
    if status != STATUS_OK:
        raise RuntimeError(f"planar integration failed: {status_message(status)}")
    return float(th), float(w)


def symmetric_center(theta_a, omega_guess, body=HY51, *, half_range=0.2, xtol=1e-10,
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


def _one_orbit_trace(theta_a, w, body, rtol, atol, eps=1e-6):
    """Trace of the Jacobian of the one-orbit map at (theta_a, w), central differences."""
    p = planar._kernel_params(body)
    jac = np.empty((2, 2))
    for col, (dt, dw) in enumerate(((eps, 0.0), (0.0, eps))):
        plus = planar.one_orbit(theta_a + dt, w + dw, p, rtol, atol, _MAX_STEPS_PER_ORBIT)
        minus = planar.one_orbit(theta_a - dt, w - dw, p, rtol, atol, _MAX_STEPS_PER_ORBIT)
        jac[0, col] = (plus[0] - minus[0]) / (2 * eps)
        jac[1, col] = (plus[1] - minus[1]) / (2 * eps)
    return float(np.trace(jac))


# ----------------------------------------------------------------------------- scans

def scan_start(theta0, omega0, n_orbits, *, body=HY51, half_range=0.5, max_order=8,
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
                   theta_cycle=cl.theta_cycle, stable=cl.kind != "chaotic")
        if cl.theta_cycle:
            P = len(cl.theta_cycle)
            k = np.arange(tr.theta_ap.size) % P
            dev = wrap_pi(tr.theta_ap - np.asarray(cl.theta_cycle)[k])
            res["theta_dev"] = float(np.max(np.abs(dev)))
        if keep_section and res["stable"]:
            res["theta_ap"] = tr.theta_ap
            res["omega_ap"] = tr.omega_ap
    return res


def group_islands(omega, keys, stable, step, *, max_gap=1):
    """Group the stable starts of one scan line into islands.

    Parameters
    ----------
    omega : array_like, shape (n,)
        Start spins of the scan line (any order), units of n.
    keys : sequence, shape (n,)
        What must agree within an island (e.g. (label, commensurability)).
    stable : array_like of bool, shape (n,)
    step : float
        Scan step, n.  Starts farther apart than ``max_gap`` steps (plus 1 %)
        are never joined, nor are starts separated by an unstable one.
    max_gap : int
        >= 1.

    Returns
    -------
    list of ndarray
        Indices into ``omega`` of each island's starts, in increasing omega.
    """
    omega = np.asarray(omega, dtype=float)
    stable = np.asarray(stable, dtype=bool)
    keys = list(keys)
    if omega.ndim != 1 or stable.shape != omega.shape or len(keys) != omega.size:
        raise ValueError("omega, keys and stable must have the same length")
    step = check_finite("step", step)
    if not step > 0:
        raise ValueError(f"step must be > 0 n, got {step!r}")
    if int(max_gap) < 1:
        raise ValueError(f"max_gap must be >= 1, got {max_gap!r}")
    order = np.argsort(omega, kind="stable")
    groups, cur = [], []
    limit = step * int(max_gap) * 1.01
    for i in order:
        if not stable[i]:
            if cur:
                groups.append(np.array(cur))
                cur = []
            continue
        if cur and (omega[i] - omega[cur[-1]] <= limit) and keys[i] == keys[cur[-1]]:
            cur.append(i)
        else:
            if cur:
                groups.append(np.array(cur))
            cur = [i]
    if cur:
        groups.append(np.array(cur))
    return groups


# ----------------------------------------------------------------------------- tasks
# Module-level task functions for ``ensemble.run_tasks`` (each returns a small dict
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
        ``sign`` (+1/-1), ``step``, ``tol``, ``max_distance``, ``n_orbits``; optional
        ``body``, ``rtol``, ``atol``.  "theta"/"omega": starts (theta_c +- d, omega_c)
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
    body = task.get("body", HY51)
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


def section_task(task):
    """An aphelion (and perihelion) section and its verdict (a ``run_tasks`` task).

    ``task``: ``theta0``, ``omega0``, ``n_orbits``; optional ``body``, ``band``,
    ``island`` (then ``in_island``: :func:`section_in_island` of the section).
    Returns the arrays (small: a few hundred states) and the classifier's label.
    """
    body = task.get("body", HY51)
    th, om, tp, op = planar.aphelion_section(task["theta0"], task["omega0"], task["n_orbits"],
                                             body, perihelia=True)
    cl = classify(th, om, tp, op, band=task.get("band", 2.0))
    res = {"theta_ap": th, "omega_ap": om, "label": cl.label,
           "commensurability": cl.commensurability, "orbits": int(task["n_orbits"])}
    if task.get("island") is not None:
        res["in_island"] = section_in_island(th, om, task["island"], tp, op)
    return res


def scan_task(task):
    """:func:`scan_start` as a ``run_tasks`` task: ``task`` holds its arguments.

    With ``keep_section`` the aphelion section of a stable start is returned too
    (``theta_ap``, ``omega_ap``), for plots.
    """
    kw = {k: task[k] for k in ("half_range", "max_order", "psi_max") if k in task}
    res = scan_start(task["theta0"], task["omega0"], task["n_orbits"],
                     body=task.get("body", HY51), keep_section=task.get("keep_section", False),
                     **kw)
    res["orbits"] = res["n_done"]
    return res


def center_task(task):
    """:func:`symmetric_center` as a ``run_tasks`` task (``theta_a``, ``omega_guess``).

    Returns the centre dict, or ``{"error": ...}`` when no symmetric point is found.
    """
    try:
        c = symmetric_center(task["theta_a"], task["omega_guess"], task.get("body", HY51),
                             half_range=task.get("half_range", 0.2))
    except RuntimeError as exc:
        return {"error": str(exc)}
    return c


# ----------------------------------------------------------------------------- catalogue

CATALOGUE_COLUMNS = ("island", "line_theta_rad", "kind", "orientation", "label",
                     "commensurability", "center_omega_n", "center_theta_rad",
                     "omega_lo_n", "omega_hi_n", "n_starts", "half_width_omega_n",
                     "half_width_theta_rad", "resolution_omega_n", "omega_level_high_n",
                     "omega_level_low_n", "trace", "elliptic", "member_labels")


def catalogue_islands(scan, step):
    """Group the stable starts of a scan into islands (rows of the atlas catalogue).

    Parameters
    ----------
    scan : list of dict
        :func:`scan_start` results (any mix of scan lines).
    step : float
        The scan step in omega, n.

    Returns
    -------
    list of dict
        One row per island (see ``CATALOGUE_COLUMNS``) and ``members``, the indices
        of its starts in ``scan``.

    Notes
    -----
    An island is a run of adjacent stable starts of one line with the same
    commensurability (the classifier may name the starts of one resonance
    differently, e.g. the period-2 islands of a jumping resonance and the regular
    orbits around them); its kind, orientation and label are the most frequent among
    its members (ties: the most central member's), all counted in ``member_labels``.
    Centre: the member of that label whose section keeps closest to its theta cycle
    (smallest ``theta_dev``); its omega is that member's mean aphelion spin (for
    jumping: the level nearest its start).  Half-widths: omega, half the extent of
    the stable starts plus half a step (resolution +- step/2); theta, the largest
    |theta_ap - cycle| of any member (the outermost invariant curve found: a lower
    bound).
    """
    step = check_finite("step", step)
    if not step > 0:
        raise ValueError(f"step must be > 0 n, got {step!r}")
    lines = sorted({round(r["theta0"], 12) for r in scan})
    rows = []
    for lt in lines:
        idx = [i for i, r in enumerate(scan) if round(r["theta0"], 12) == lt]
        om = np.array([scan[i]["omega0"] for i in idx])
        st = np.array([bool(scan[i]["stable"]) for i in idx])
        keys = [scan[i]["commensurability"] for i in idx]
        for g in group_islands(om, keys, st, step):
            members = [idx[j] for j in g]
            rs = [scan[i] for i in members]
            devs = [r["theta_dev"] if r["theta_dev"] is not None else math.inf for r in rs]
            counts = {}
            for r in rs:
                counts[r["label"]] = counts.get(r["label"], 0) + 1
            top = max(counts.values())
            central = rs[int(np.argmin(devs))]
            label = central["label"] if counts[central["label"]] == top else \
                next(lb for lb in counts if counts[lb] == top)
            pick = [k for k, r in enumerate(rs) if r["label"] == label]
            c = rs[min(pick, key=lambda k: devs[k])]
            w_c = c["omega_mean"]
            hi_lvl = lo_lvl = None
            if c["kind"] == "jumping" and c["omega_levels"]:
                hi_lvl, lo_lvl = c["omega_levels"]
                w_c = hi_lvl if abs(hi_lvl - c["omega0"]) < abs(lo_lvl - c["omega0"]) else lo_lvl
            th_c = float(c["theta_cycle"][0]) if c["theta_cycle"] else float(lt)
            w0s = [r["omega0"] for r in rs]
            finite = [d for d in devs if math.isfinite(d)]
            rows.append({
                "island": len(rows), "line_theta_rad": float(lt), "kind": c["kind"],
                "orientation": c["orientation"], "label": c["label"],
                "commensurability": c["commensurability"], "center_omega_n": float(w_c),
                "center_theta_rad": th_c % math.pi,
                "omega_lo_n": float(min(w0s)), "omega_hi_n": float(max(w0s)),
                "n_starts": len(rs),
                "half_width_omega_n": 0.5 * (max(w0s) - min(w0s)) + 0.5 * step,
                "half_width_theta_rad": float(max(finite)) if finite else None,
                "resolution_omega_n": 0.5 * step, "omega_level_high_n": hi_lvl,
                "omega_level_low_n": lo_lvl, "trace": None, "elliptic": None,
                "member_labels": ";".join(f"{k}:{v}" for k, v in
                                          sorted(counts.items(), key=lambda kv: -kv[1])),
                "members": members})
    return rows


def on_symmetry_line(row):
    """Is a catalogue row a regular or jumping island on its own symmetry line?

    Aligned islands on theta_ap = 0, sidewise ones on theta_ap = pi/2 (mod pi): there the
    symmetric periodic point (:func:`symmetric_center`) is the island's centre.
    """
    lt = row["line_theta_rad"] % math.pi
    return row["kind"] in ("regular", "jumping") and (
        (row["orientation"] == "aligned" and min(lt, math.pi - lt) < 1e-9) or
        (row["orientation"] == "sidewise" and abs(lt - math.pi / 2) < 1e-9))


def apply_centre(row, centre, scan, step):
    """Put a symmetric periodic point into a catalogue row (in place); True if used.

    Used when it has the row's commensurability and lies within a step of the row's
    stable starts: the row's centre becomes it, with its ``trace`` and ``elliptic``.
    A row whose centre has period-doubled (trace < -2) and that holds jumping starts
    is the jumping resonance born there: kind "jumping", centre the (unstable)
    periodic point, levels the median of its jumping members' levels.

    Parameters
    ----------
    row : dict
        From :func:`catalogue_islands`.
    centre : dict
        From :func:`symmetric_center` (or ``{"error": ...}``).
    scan : list of dict
        The records the row's ``members`` index.
    step : float
        Scan step, n.
    """
    if "error" in centre or centre.get("commensurability") != row["commensurability"]:
        return False
    if not row["omega_lo_n"] - step <= centre["omega"] <= row["omega_hi_n"] + step:
        return False
    row["center_omega_n"] = float(centre["omega"])
    row["center_theta_rad"] = float(centre["theta_a"]) % math.pi
    row["trace"] = float(centre["trace"])
    row["elliptic"] = bool(abs(centre["trace"]) < 2)
    jumpers = [scan[i] for i in row["members"] if scan[i]["kind"] == "jumping"
               and scan[i]["omega_levels"]]
    if centre["trace"] < -2 and jumpers:
        row["kind"] = "jumping"
        row["label"] = f"jumping {row['orientation']}"
        row["omega_level_high_n"] = float(np.median([r["omega_levels"][0] for r in jumpers]))
        row["omega_level_low_n"] = float(np.median([r["omega_levels"][1] for r in jumpers]))
    elif row["kind"] == "jumping":
        row["omega_level_high_n"] = row["omega_level_low_n"] = None
        row["kind"], row["label"] = "regular", f"regular {row['orientation']}"
    return True


def on_catalogue(theta, omega, rows, *, scale=1.0):
    """For each aphelion state, is it inside a catalogued island?

    Inside: (wrap(theta - theta_c)/hw_theta)^2 + ((omega - omega_c)/hw_omega)^2 <= scale^2
    for some row (hw_theta at least 0.02 rad so a point-like island still counts).

    Returns
    -------
    ndarray of bool, and ndarray of int (the island index, -1 if none)
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if theta.shape != omega.shape:
        raise ValueError("theta and omega must have the same shape")
    which = np.full(theta.shape, -1, dtype=int)
    for r in rows:
        hw_t = max(r["half_width_theta_rad"] or 0.0, 0.02)
        hw_w = r["half_width_omega_n"]
        d = (wrap_pi(theta - r["center_theta_rad"]) / hw_t) ** 2 + \
            ((omega - r["center_omega_n"]) / hw_w) ** 2
        which[(d <= scale ** 2) & (which < 0)] = r["island"]
    return which >= 0, which
