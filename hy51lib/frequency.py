"""Frequency analysis of a spin state's orbit: a second, independent test of "regular".

A regular orbit of an area-preserving map lies on an invariant curve: its rotation
number exists and its main frequencies are fixed.  A chaotic one has neither, however
quiet it looks for a while.  So measure them on the two halves of a stretch of
aphelion states and compare (Laskar's frequency-map test):

* ``rotation_number``: the weighted Birkhoff average of the rotation per orbit,
  Δθ / 2π (turns per orbit; ⟨ω⟩/n of ``classify``), with the C∞ bump weight
  w(t) = exp(−1/(t(1 − t))) of Das, Sander & Yorke (2017): on a quasi-periodic orbit it
  converges faster than any power of N (measured here: two halves of 1000 orbits of a
  regular standard-map orbit agree to ~1e-13), on a chaotic one like N^(−1/2) at best;
* ``main_frequency``: the first frequency of NAFF (Laskar 1993): the maximum of
  |⟨x, e^(2πiνk)⟩| under a Hann window, from the FFT peak refined by a bounded scalar
  search; on a quasi-periodic signal its error falls like N^(−4);
* ``drift``: both measures on the first and the second half, and their differences.

``regular_by_frequency`` applies the rule of ``docs/physics.md`` ("Regular, confirmed
twice"): regular when both drifts are below their tolerances.  Checked on the Chirikov
standard map (invariant curves against the chaotic sea) and on signals of known
frequencies in ``tests/test_frequency.py``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["bump_weights", "rotation_number", "main_frequency", "Drift", "drift",
           "regular_by_frequency", "ROTATION_TOL", "FREQUENCY_TOL"]

#: Largest |rotation-number difference| between the two halves of a regular orbit
#: (turns per orbit).  Quasi-periodic orbits of 2 × 5000 orbits agree to ≲ 1e-11; the
#: chaotic states of the tests differ by ≳ 1e-5.
ROTATION_TOL = 1e-8
#: Largest |main-frequency difference| between the two halves (cycles per orbit).
FREQUENCY_TOL = 1e-6


def bump_weights(n):
    """The normalised weights w(t) = exp(−1/(t(1−t))), t = (k + ½)/n, k = 0 … n − 1."""
    t = (np.arange(n) + 0.5) / n
    w = np.exp(-1.0 / (t * (1.0 - t)))
    return w / w.sum()


def rotation_number(theta):
    """Turns per orbit of an unwrapped angle sampled once per orbit (rad): the weighted
    Birkhoff average of Δθ / 2π.

    Parameters
    ----------
    theta : array_like, shape (N + 1,)
        Unwrapped θ at consecutive aphelia, rad (N >= 2).
    """
    d = np.diff(np.asarray(theta, dtype=float)) / (2.0 * math.pi)
    if d.size < 2:
        raise ValueError(f"theta needs at least 3 samples, got {d.size + 1}")
    return float(np.dot(bump_weights(d.size), d))


def main_frequency(x):
    """The main frequency of a real or complex series sampled once per orbit (cycles
    per orbit, in [0, ½] for a real series): NAFF's first frequency.

    The mean is removed; the series is Hann-windowed; the FFT's highest peak is refined
    by maximising |Σ x_k h_k e^(−2πiνk)| over ν within one bin (``scipy.optimize.
    minimize_scalar``, bounded, xatol 1e-13)."""
    from scipy.optimize import minimize_scalar
    x = np.asarray(x)
    n = x.size
    if n < 8:
        raise ValueError(f"x needs at least 8 samples, got {n}")
    x = x - x.mean()
    win = np.hanning(n)
    y = x * win
    spec = np.abs(np.fft.fft(y))
    if np.isrealobj(x):
        spec = spec[: n // 2 + 1]
    j = int(np.argmax(spec))
    k = np.arange(n)

    def neg(nu):
        return -abs(np.dot(y, np.exp(-2j * math.pi * nu * k)))

    lo, hi = (j - 1) / n, (j + 1) / n
    if np.isrealobj(x):
        lo, hi = max(lo, 0.0), min(hi, 0.5)
    res = minimize_scalar(neg, bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-13, "maxiter": 200})
    return float(res.x)


@dataclass(frozen=True)
class Drift:
    """Frequency analysis of the two halves of a stretch of aphelion states.

    Attributes
    ----------
    rotation : (float, float)
        ``rotation_number`` of each half, turns per orbit.
    rotation_drift : float
        Their absolute difference.
    frequency : (float, float)
        ``main_frequency`` of ω_ap − ⟨ω_ap⟩ (its libration or its quasi-periodic
        modulation) of each half, cycles per orbit.
    frequency_drift : float
        Their absolute difference.
    n_orbits : int
        Orbits of the whole stretch.
    """

    rotation: tuple
    rotation_drift: float
    frequency: tuple
    frequency_drift: float
    n_orbits: int


def drift(theta, omega):
    """``Drift`` of a stretch: θ unwrapped (rad) and ω (units of n) at N + 1 consecutive
    aphelia, N >= 32, split into two halves of N/2 orbits."""
    th = np.asarray(theta, dtype=float)
    om = np.asarray(omega, dtype=float)
    if th.ndim != 1 or th.shape != om.shape:
        raise ValueError("theta and omega must be 1-D arrays of equal length")
    n = th.size - 1
    if n < 32:
        raise ValueError(f"drift needs at least 32 orbits, got {n}")
    if not (np.all(np.isfinite(th)) and np.all(np.isfinite(om))):
        raise ValueError("theta and omega must be finite")
    h = n // 2
    halves = [(th[:h + 1], om[:h + 1]), (th[h:2 * h + 1], om[h:2 * h + 1])]
    rot = tuple(rotation_number(a) for a, _ in halves)
    frq = tuple(main_frequency(b) for _, b in halves)
    return Drift(rot, abs(rot[1] - rot[0]), frq, abs(frq[1] - frq[0]), n)


def regular_by_frequency(d, rotation_tol=ROTATION_TOL, frequency_tol=FREQUENCY_TOL):
    """Whether a ``Drift`` is that of a regular orbit: both drifts within tolerance."""
    return bool(d.rotation_drift <= rotation_tol and d.frequency_drift <= frequency_tol)
