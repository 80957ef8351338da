"""The grid of a B-spline table: bands of uniform (w, φ) nodes, and each mode's grid.

A table is one or more *bands*, each a uniform grid in ``w = ω_ap / n`` (step ``h``)
times a uniform periodic grid of ``n_phi`` phases ``φ_j = j π / n_phi``.  Bands differ
in resolution because dω changes character along ω (measured, 2006 HY51, σ = 0.2):

* |w| ≲ 20 n: rotation no longer averages the weak torque near aphelion; dω has
  structure on 0.1 n scales in w (cubic-spline error 3e-4 n at h = 0.1 n, 1e-5 n at
  0.04 n) and needs ~100 phases;
* 20–450 n, the chaotic bulk: dω up to ≈ 96 n, harmonics of 2φ decaying by ~2 per
  order (64 phases: 4e-4 n), a ≈ 1 n ripple in w of amplitude up to 6e-2 n (h = 0.125 n:
  ≤ 2e-4 n).  On top sits structure no grid resolves: the torque just before the
  final aphelion depends on the final angle, which sweeps ~10² turns as φ varies at
  low spin, leaving ~1e-4 n wiggles on 0.01 rad scales — an error floor of ~2e-4 n;
* ≳ 450 n: nearly a pure sin 2φ (harmonic 2 is 1e-5 of it at 1000 n) with the ≈ 1 n
  ripple (the weak torque near aphelion shifts the perihelion phase by ~ c/w cos 2θ_ap;
  amplitude 2e-4 n at 800 n, 4e-5 n at 964 n), which a step coarser than ≈ 0.3 n
  aliases (h = 0.25 n: 3e-6 n at 800 n).

Adjacent bands overlap; inside the overlap the two interpolants are blended with a
quintic smoothstep weight, so the table is C² in both variables everywhere.  The
mode grids (``GRIDS``) follow these one-dimensional convergence measurements; the
captures notebook checks the result (error at random off-grid points and capture
statistics against coarser subsampled grids).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import functools

from .._validate import check_finite, check_real, check_tol
from ..body import HY51, check_body

__all__ = ["Band", "GridSpec", "GRIDS", "MEASURED", "SpinRange", "spin_range", "derive_grid",
           "grid_for", "sea_starts", "RANGE_TOL_N", "SEA_EDGE_N"]


@dataclass(frozen=True)
class Band:
    """A uniform (w, φ) grid: ``w`` from ``omega_lo`` to ``omega_hi`` (units of n,
    inclusive) in steps ``step``; ``n_phi`` phases ``j π / n_phi``, j = 0 … n_phi − 1."""

    omega_lo: float
    omega_hi: float
    step: float
    n_phi: int

    def __post_init__(self):
        lo = check_finite("omega_lo", self.omega_lo)
        hi = check_finite("omega_hi", self.omega_hi)
        h = check_finite("step", self.step)
        if not h > 0:
            raise ValueError(f"step must be > 0, got {h!r}")
        n = (hi - lo) / h
        if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 4:
            raise ValueError(f"(omega_hi - omega_lo) / step must be an integer >= 4, got {n!r}")
        if int(self.n_phi) != self.n_phi or self.n_phi < 4:
            raise ValueError(f"n_phi must be an integer >= 4, got {self.n_phi!r}")
        object.__setattr__(self, "omega_lo", lo)
        object.__setattr__(self, "omega_hi", hi)
        object.__setattr__(self, "step", h)
        object.__setattr__(self, "n_phi", int(self.n_phi))

    @property
    def n_omega(self) -> int:
        return int(round((self.omega_hi - self.omega_lo) / self.step)) + 1

    def omegas(self) -> np.ndarray:
        return self.omega_lo + self.step * np.arange(self.n_omega)

    def phis(self) -> np.ndarray:
        return math.pi * np.arange(self.n_phi) / self.n_phi

    @property
    def n_points(self) -> int:
        return self.n_omega * self.n_phi

    def key(self):
        return [self.omega_lo, self.omega_hi, self.step, self.n_phi]


@dataclass(frozen=True)
class GridSpec:
    """Bands (increasing, overlapping by >= 8 steps of the coarser one) and tolerances."""

    bands: tuple
    rtol: float = 1e-12
    atol: float = 1e-12

    def __post_init__(self):
        bands = tuple(b if isinstance(b, Band) else Band(*b) for b in self.bands)
        if not bands:
            raise ValueError("a GridSpec needs at least one band")
        for a, b in zip(bands[:-1], bands[1:]):
            h = max(a.step, b.step)
            if not (a.omega_lo < b.omega_lo and a.omega_hi < b.omega_hi):
                raise ValueError("bands must increase in omega")
            if a.omega_hi - b.omega_lo < 8 * h - 1e-9:
                raise ValueError(f"bands {a} and {b} must overlap by >= 8 steps ({8 * h} n)")
        object.__setattr__(self, "bands", bands)
        rtol, atol = check_tol(self.rtol, self.atol)
        object.__setattr__(self, "rtol", rtol)
        object.__setattr__(self, "atol", atol)

    @property
    def omega_min(self):
        return self.bands[0].omega_lo

    @property
    def omega_max(self):
        return self.bands[-1].omega_hi

    @property
    def n_points(self):
        return sum(b.n_points for b in self.bands)

    def blend_zones(self):
        """(a, b) of each overlap where band k hands over to band k + 1 (2 steps inside)."""
        out = []
        for a, b in zip(self.bands[:-1], self.bands[1:]):
            h = max(a.step, b.step)
            out.append((b.omega_lo + 2 * h, a.omega_hi - 2 * h))
        return out

    def key(self):
        return {"bands": [b.key() for b in self.bands], "rtol": self.rtol, "atol": self.atol}

    def _per_band(self, k_omega, k_phi):
        """(ω factors, φ factors), one per band, from an int or one int per band."""
        nb = len(self.bands)
        ko = (k_omega,) * nb if np.ndim(k_omega) == 0 else tuple(k_omega)
        kp = (k_phi,) * nb if np.ndim(k_phi) == 0 else tuple(k_phi)
        if len(ko) != nb or len(kp) != nb:
            raise ValueError(f"give one factor per band ({nb})")
        return ko, kp

    def subsample(self, k_omega=1, k_phi=1):
        """The grid made of every ``k_omega``-th ``w`` and ``k_phi``-th φ node of each band
        (an int, or one int per band)."""
        ko, kp = self._per_band(k_omega, k_phi)
        bands = []
        for b, a, c in zip(self.bands, ko, kp):
            a, c = int(a), int(c)
            if a < 1 or c < 1 or b.n_phi % c:
                raise ValueError(f"k_phi={c} must divide n_phi={b.n_phi} (k >= 1)")
            n = (b.n_omega - 1) // a
            bands.append(Band(b.omega_lo, b.omega_lo + n * a * b.step, a * b.step,
                              b.n_phi // c))
        return GridSpec(tuple(bands), self.rtol, self.atol)

    def refine(self, k_omega=2, k_phi=1):
        """The grid with ``k_omega`` times more ``w`` steps and ``k_phi`` times more
        phases in each band (ints, or one int per band), the same ends: every node of
        this grid is a node of the finer one, bit for bit when the factors are powers
        of two (``build(..., reuse=)`` then integrates only the new rows)."""
        ko, kp = self._per_band(k_omega, k_phi)
        if any(int(k) != k or k < 1 for k in ko + kp):
            raise ValueError(f"refinement factors must be integers >= 1, got {ko}, {kp}")
        bands = tuple(Band(b.omega_lo, b.omega_hi, b.step / int(a), b.n_phi * int(c))
                      for b, a, c in zip(self.bands, ko, kp))
        return GridSpec(bands, self.rtol, self.atol)


#: The grids of the two modes (units of n; chosen by the convergence study of
#: ``notebooks/captures.py``, see the module notes):
#:
#: ``paper`` — retrograde margin [−100, −1] n (0.25 n × 32 φ); the slow end [−5, 20] n,
#: where the torque near aphelion is no longer averaged by fast rotation and dω has
#: structure on 0.1 n scales (0.025 n × 128 φ); the chaotic bulk [16, 470] n, rich in
#: φ harmonics (0.125 n × 64 φ); and the high-spin range [450, 1500] n, nearly
#: sinusoidal in φ but with the ≈ 1 n ripple in ω (0.25 n × 32 φ).  Tolerance 1e-12.
#: ``ci`` — the same bands at 4–8 times coarser steps and 1e-10: a smoke-test table.
GRIDS = {
    "paper": GridSpec((Band(-100.0, -1.0, 0.25, 32), Band(-5.0, 20.0, 0.025, 128),
                       Band(16.0, 470.0, 0.125, 64), Band(450.0, 1500.0, 0.25, 32)),
                      rtol=1e-12, atol=1e-12),
    "ci": GridSpec((Band(-30.0, -1.0, 0.5, 16), Band(-5.0, 20.0, 0.1, 48),
                    Band(16.0, 470.0, 0.5, 32), Band(450.0, 1300.0, 1.0, 12)),
                   rtol=1e-10, atol=1e-10),
}


#: The body the mode grids ``GRIDS`` were measured on (their convergence study): 2006 HY51
#: with σ = 0.2, by ``Body.key``.  Any other body gets a grid derived from it
#: (``derive_grid``).
MEASURED = {"body": HY51.key(), "grids": GRIDS}

#: |dω| (units of n) below which a spin is outside the table's range (``spin_range``):
#: at 1500 n, the top of 2006 HY51's paper grid, the largest one-orbit kick is 2.0e-3 n.
RANGE_TOL_N = 2e-3
#: |dω| (units of n) that marks the edge of the chaotic sea: a kick A sin 2φ per orbit
#: makes a standard map of parameter K = 2π A, whose last invariant curve breaks at
#: K ≈ 0.97, A ≈ 0.15 n.  2006 HY51's largest kick is 0.23 n at 1000 n and 0.09 n at
#: 1100 n, where its sea ends (the paper's ≈ 1100 n).
SEA_EDGE_N = 0.1


@dataclass(frozen=True)
class SpinRange:
    """The spins of a body's one-orbit scan (``spin_range``), units of n.

    Attributes
    ----------
    omega_min, omega_max : float
        The table's range: the outermost scanned spins whose largest kick is at least
        ``tol_n``, widened by one scan step.
    sea_min, sea_max : float
        The outermost spins whose largest kick is at least ``edge_n``: the chaotic
        sea's extent by the standard-map criterion.
    omegas, amplitudes : tuple of float
        The scanned spins and the largest |dω| over the scan's phases at each.
    tol_n, edge_n : float
    orbits : int
        One-orbit integrations of the scan.
    """

    omega_min: float
    omega_max: float
    sea_min: float
    sea_max: float
    omegas: tuple
    amplitudes: tuple
    tol_n: float
    edge_n: float
    orbits: int


def _largest_kick(body, omegas, n_phi, rtol):
    from ..core.bspline import direct_many
    from ..core.dop853 import STATUS_OK, status_message
    from .. import planar
    w = np.repeat(np.asarray(omegas, dtype=np.float64), n_phi)
    ph = np.tile(math.pi * np.arange(n_phi) / n_phi, len(omegas))
    dw, dp = np.empty(w.size), np.empty(w.size)
    st = direct_many(w, ph, planar.kernel_params(body), rtol, rtol, dw, dp)
    if st != STATUS_OK:
        raise RuntimeError(f"the spin scan's integration failed ({status_message(st)})")
    return np.abs(dw).reshape(len(omegas), n_phi).max(axis=1)


@functools.lru_cache(maxsize=64)
def _spin_range(key, body, tol_n, edge_n, ratio, n_phi, rtol, limit):
    # outward from ω = 0 in geometric steps from 1 n, each side until the largest kick
    # stays below tol_n at 3 spins in a row
    out = {}
    orbits = 0
    for sign in (1.0, -1.0):
        ws, amps, below, w = [], [], 0, 1.0
        while below < 3:
            if w > limit:
                raise ValueError(f"the largest kick stays above tol_n = {tol_n:g} n up to "
                                 f"{sign * limit:g} n: no spin range below |omega| = {limit:g} n")
            a = float(_largest_kick(body, [sign * w], n_phi, rtol)[0])
            orbits += n_phi
            ws.append(sign * w)
            amps.append(a)
            below = below + 1 if a < tol_n else 0
            w *= ratio
        out[sign] = (ws, amps)
    ws = out[-1.0][0][::-1] + [0.0] + out[1.0][0]
    amps = out[-1.0][1][::-1] + [float(_largest_kick(body, [0.0], n_phi, rtol)[0])] + out[1.0][1]
    orbits += n_phi
    ws, amps = np.array(ws), np.array(amps)
    above = np.flatnonzero(amps >= tol_n)
    sea = np.flatnonzero(amps >= edge_n)
    lo = ws[max(above[0] - 1, 0)] if above.size else -1.0
    hi = ws[min(above[-1] + 1, ws.size - 1)] if above.size else 1.0
    return SpinRange(omega_min=float(min(lo, -1.0)), omega_max=float(max(hi, 1.0)),
                     sea_min=float(ws[sea[0]]) if sea.size else 0.0,
                     sea_max=float(ws[sea[-1]]) if sea.size else 0.0,
                     omegas=tuple(float(x) for x in ws), amplitudes=tuple(float(x) for x in amps),
                     tol_n=tol_n, edge_n=edge_n, orbits=orbits)


def spin_range(body, tol_n=RANGE_TOL_N, edge_n=SEA_EDGE_N, *, ratio=1.15, n_phi=8,
               rtol=1e-10, limit=1e4):
    """The spins where a body's one-orbit kick matters: the table's range and the sea's.

    One orbit (aphelion to aphelion) at ``n_phi`` phases of each spin, outward from
    ω = 0 in steps of a factor ``ratio`` from 1 n on each side, until the largest |dω|
    stays below ``tol_n`` at three spins in a row (a few hundred orbits in all).

    Parameters
    ----------
    body : Body
    tol_n : float
        Kick (units of n) below which a spin needs no table (> 0).
    edge_n : float
        Kick (units of n) at the chaotic sea's edge (>= tol_n).
    ratio : float
        Step factor of the scan (in (1, 2]).
    n_phi : int
        Phases per spin (>= 2).
    rtol : float
        Tolerance of the integrations.
    limit : float
        Largest |spin| scanned (units of n).

    Returns
    -------
    SpinRange
        For 2006 HY51 (σ = 0.2): table −712.5 … 1648.1 n, sea −267.9 … 1083.7 n
        in 856 orbits; at e = 0.98 sea −712.5 … 2179.6 n; 3200 Phaethon (σ = 0.1
        assumed) sea −9.4 … 115.8 n (checked by
        ``test_the_spin_range_of_known_bodies`` in ``tests/test_tables.py``).

    Raises
    ------
    ValueError
        A parameter out of range, or no range below ``limit``.
    """
    body = check_body(body)
    tol_n = check_real("tol_n", tol_n, 0.0, lo_open=True)
    edge_n = check_real("edge_n", edge_n, tol_n)
    ratio = check_real("ratio", ratio, 1.0, 2.0, lo_open=True)
    if int(n_phi) != n_phi or n_phi < 2:
        raise ValueError(f"n_phi must be an integer >= 2, got {n_phi!r}")
    rtol, _ = check_tol(rtol, 0.0)
    limit = check_real("limit", limit, 10.0)
    return _spin_range(repr(body.key()), body, tol_n, edge_n, ratio, int(n_phi), rtol, limit)


def _round_out(x, step, up):
    return (math.ceil(x / step) if up else math.floor(x / step)) * step


def _synchronous_spin(e):
    """The perihelion-synchronous spin √(1 + e) / (1 − e)^{3/2} (units of n)."""
    return math.sqrt(1 + e) / (1 - e) ** 1.5


def _whole(lo, hi, step, move_lo):
    """(lo, hi) with (hi − lo) / step a multiple of 4, the end ``move_lo`` says moved
    outward: every subsampled grid of the convergence study (factors 2 and 4, as on
    2006 HY51's paper grid) then keeps the band's ends, and so its overlaps."""
    n = round((hi - lo) / step)
    extra = (-n) % 4
    return (lo - extra * step, hi) if move_lo else (lo, hi + extra * step)


def derive_grid(body, mode):
    """A grid for a body the mode grids were not measured on: the mode grid's bands and
    resolutions (``GRIDS[mode]``), their edges moved to the body.

    The range is ``spin_range``'s.  The slow end keeps 2006 HY51's band, [−5, 20] n (its
    0.1 n structure is set by the slow rotation near aphelion, not by the orbit); the
    edge between the chaotic bulk and the high-spin band moves with the
    perihelion-synchronous spin w_p = √(1 + e) / (1 − e)^{3/2} (470 n at 2006 HY51's
    w_p = 249.8 n); steps and phases per band are the mode grid's (the ≈ 1 n ripple and
    the slow end's structure are in units of n).  Bands that the range leaves out are
    dropped.

    Parameters
    ----------
    body : Body
    mode : {"paper", "ci"}

    Returns
    -------
    GridSpec
    """
    if mode not in GRIDS:
        raise ValueError(f"mode must be one of {tuple(GRIDS)}, got {mode!r}")
    body = check_body(body)
    r = spin_range(body)
    ref = GRIDS[mode]
    retro, slow, bulk, high = ref.bands
    wp, wp_ref = _synchronous_spin(body.e), _synchronous_spin(HY51.e)
    edge = max(bulk.omega_lo + 40 * bulk.step, _round_out(470.0 * wp / wp_ref, high.step, True))
    lo, hi = r.omega_min, r.omega_max
    bands = []
    if lo < slow.omega_lo - 8 * retro.step:
        a, b = _whole(_round_out(lo, retro.step, False), retro.omega_hi, retro.step, True)
        bands.append(Band(a, b, retro.step, retro.n_phi))
    top_slow = slow.omega_hi
    bands.append(Band(slow.omega_lo, top_slow, slow.step, slow.n_phi))
    if hi > top_slow:
        b_hi = min(edge, _round_out(hi, bulk.step, True))
        b_hi = max(b_hi, bulk.omega_lo + 8 * bulk.step + (top_slow - bulk.omega_lo))
        a, b = _whole(bulk.omega_lo, _round_out(b_hi, bulk.step, True), bulk.step, False)
        bands.append(Band(a, b, bulk.step, bulk.n_phi))
        if hi > bands[-1].omega_hi:
            h_lo = _round_out(bands[-1].omega_hi - 8 * high.step - 12.0, high.step, False)
            h_hi = max(_round_out(hi, high.step, True), h_lo + 8 * high.step)
            a, b = _whole(h_lo, h_hi, high.step, False)
            bands.append(Band(a, b, high.step, high.n_phi))
    return GridSpec(tuple(bands), ref.rtol, ref.atol)


def grid_for(body, mode):
    """The mode's grid of a body: the measured ``GRIDS[mode]`` for the body they were
    measured on (``MEASURED``), else ``derive_grid(body, mode)``."""
    if mode not in GRIDS:
        raise ValueError(f"mode must be one of {tuple(GRIDS)}, got {mode!r}")
    body = check_body(body)
    if body.key() == MEASURED["body"]:
        return MEASURED["grids"][mode]
    return derive_grid(body, mode)


def sea_starts(body):
    """Default initial spins inside a body's chaotic sea: [0, 0.88 × the sea's top]
    (units of n; the paper's 0 … 970 n is 0.88 of 2006 HY51's 1100 n)."""
    r = spin_range(check_body(body))
    return [0.0, round(0.88 * r.sea_max, 3)]
