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

from .._validate import check_finite, check_tol

__all__ = ["Band", "GridSpec", "GRIDS"]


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
