"""The fast-map protocol: what every kind of one-orbit map supplies, and the one walker.

A fast map is the aphelion-to-aphelion map of the planar spin in the walkers' variables
(φ, w), φ = (θ + π w) mod π the free perihelion phase and w = ω_ap / n, given by a
scalar step (``core.walker`` protocol).  A kind subclasses ``FastMap`` and sets

* ``kind`` (one of ``KINDS``), ``reasons`` (stop reasons by code), ``body``,
  ``omega_min`` / ``omega_max`` (units of n: outside, nothing is defined);
* ``walker`` and ``replayer``: the kind's kernels built by ``core.walker.make_walker``
  and ``make_replay`` from its step;
* ``kernel_args``: the tuple of arrays and numbers its step reads;
* ``key()`` (what identifies its values, for cache keys) and ``ensemble_key()``;
* ``evaluate(omega, phi)`` → (dω in units of n, δφ in rad) where it has them;

and inherits ``walk_kernel``, ``record_kernel`` and ``replay_kernel``, which
``hy51lib.fastmap`` calls: every kind walks through the same code, with the same
detector, lanes, stop reasons and reproducibility.  The starting phase of a walk is
φ0 = (θ0 mod π + π ω0) mod π (``start_phases``); the published map overrides it with
its notebook's rule (θ0 not reduced first).
"""
from __future__ import annotations

import math

import numpy as np

from ..core.detector import REASONS, phis_of

__all__ = ["FastMap", "KINDS", "check_map", "reduce_theta", "reduce_thetas", "theta_of"]

#: The kinds of fast map (``maps.load(kind, ...)``), all walked by ``hy51lib.fastmap``:
#: the banded φ-periodic B-spline table, the area-preserving map fitted to it (above its
#: seam), the authors' published table and FITPACK interpolant, the equation of motion
#: itself (one direct integration per orbit: the ground truth the others approximate),
#: and the half-orbit map, area-preserving at every spin.
KINDS = ("bspline", "symplectic", "published", "ode", "halforbit")

_INV_PI = 1.0 / math.pi


def reduce_theta(theta):
    """θ mod π in [0, π) of one float (the walkers' reduction, in Python)."""
    t = theta - math.pi * math.floor(theta / math.pi)
    return 0.0 if t >= math.pi or t < 0.0 else t


def reduce_thetas(theta):
    """``reduce_theta`` of every element of a 1-D array, as a new float array."""
    return np.array([reduce_theta(float(t)) for t in theta], dtype=np.float64)


def theta_of(phi, w):
    """θ = (φ − π w) mod π, in [0, π) (arrays or floats)."""
    th = np.asarray(phi, dtype=np.float64) - math.pi * np.asarray(w, dtype=np.float64)
    th = th - math.pi * np.floor(th * _INV_PI)
    return np.where((th >= math.pi) | (th < 0.0), 0.0, th)


class FastMap:
    """Base of every fast map (see the module notes): the walker protocol."""

    kind = None
    #: Stop reasons of its walks, by code.
    reasons = REASONS
    #: Its compiled walker and reference replay (``core.walker``).
    walker = None
    replayer = None

    @property
    def kernel_args(self):
        """The tuple the kind's step reads."""
        raise NotImplementedError

    def start_phases(self, theta0, omega0):
        """φ0 of walks from (θ0 rad, ω0 units of n): (θ0 mod π + π ω0) mod π."""
        return phis_of(reduce_thetas(theta0), np.ascontiguousarray(omega0, dtype=np.float64))

    def walk_kernel(self, theta0, omega0, max_orbits, band, rate, quiet, lanes, keep, snap,
                    out_i, out_f):
        """Run the walker on validated arrays (see ``fastmap.walk_many``)."""
        empty = np.empty(0)
        self.walker(self.kernel_args, self.omega_min, self.omega_max,
                    self.start_phases(theta0, omega0), omega0, max_orbits, band, rate, quiet,
                    lanes, keep, snap, out_i, out_f, 0, 1, empty, empty)

    def record_kernel(self, theta0, omega0, n_orbits, start, stride, rec_ph, rec_w):
        """Record φ, ω of states ``start + j·stride`` of one walk with the walker's own
        loop (detector off).  Returns (states recorded, orbits run, reason code)."""
        snap = np.zeros((1, 3))
        out_i = np.zeros((1, 3), dtype=np.int64)
        out_f = np.zeros((1, 4))
        w0 = np.array([float(omega0)])
        m = self.walker(self.kernel_args, self.omega_min, self.omega_max,
                        self.start_phases(np.array([float(theta0)]), w0), w0, n_orbits, np.inf,
                        0.0, n_orbits + 1, 1, n_orbits + 1, snap, out_i, out_f, start, stride,
                        rec_ph, rec_w)
        return m, int(out_i[0, 0]), int(out_i[0, 1])

    def replay_kernel(self, phi, w, n, ring_ph, ring_w, ring_dth):
        """The reference step in a loop: the last orbits of a walk from its snapshot."""
        return self.replayer(self.kernel_args, phi, w, n, ring_ph, ring_w, ring_dth)


def check_map(table):
    """``table`` if it is a fast map of one of ``KINDS``, else ValueError."""
    if not isinstance(table, FastMap) or table.kind not in KINDS:
        raise ValueError(f"table must be a fast map of kind {KINDS} "
                         f"(maps.load(kind, ...)), got {type(table).__name__}")
    return table
