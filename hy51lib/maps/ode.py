"""The equation of motion as a fast map: every orbit one direct integration (no table).

``OdeMap`` walks through ``hy51lib.fastmap`` like every other kind (same detector,
lanes, stop reasons, replays, ensembles), with the step ``core.ode.ode_step``: the
aphelion state (θ, ω) integrated over one orbit by the Taylor kernel at tolerance
``rtol``.  It is the ground truth the interpolated maps approximate; its cost grows with
|ω| (``benchmarks``: ~0.02 ms per orbit at 0 n, ~2 ms at 964 n), so it walks millions
of orbits, not the 1e11 of an ensemble.  Its domain [``omega_min``, ``omega_max``] only
bounds a walk (it stops ``left_table`` outside); the dynamics are defined at any spin.
"""
from __future__ import annotations

import numpy as np

from .. import planar
from .._validate import check_finite, check_tol
from ..body import check_body
from ..core.detector import REASONS as _WALK_REASONS
from ..core.dop853 import INTEGRATOR_VERSION
from ..core.ode import REASON_ODE_FAILED, ode_replay, ode_walk
from .base import FastMap

__all__ = ["OdeMap", "KERNEL_VERSION", "REASONS"]

#: Bumped whenever a change can alter its walks (beyond ``INTEGRATOR_VERSION``).
KERNEL_VERSION = 1
REASONS = {**_WALK_REASONS, REASON_ODE_FAILED: "integration_failed"}


class OdeMap(FastMap):
    """The exact one-orbit map of ``body`` by direct integration (module notes).

    Parameters
    ----------
    body : Body
    rtol : float
        Tolerance of each orbit's integration (the tables' own: 1e-12 in paper mode).
    omega_range : (float, float)
        Domain of the walks, units of n (a walk that leaves it stops ``left_table``).
    """

    kind = "ode"
    reasons = REASONS
    walker = staticmethod(ode_walk)
    replayer = staticmethod(ode_replay)

    def __init__(self, body, rtol=1e-12, omega_range=(-5000.0, 5000.0)):
        self.body = check_body(body)
        self.rtol, _ = check_tol(rtol, 0.0)
        lo = check_finite("omega_range[0]", omega_range[0])
        hi = check_finite("omega_range[1]", omega_range[1])
        if not lo < hi:
            raise ValueError(f"omega_range must be (lo, hi) with lo < hi (units of n), "
                             f"got {omega_range!r}")
        self.omega_min, self.omega_max = lo, hi
        self._args = (planar.kernel_params(self.body), float(self.rtol))
        self.path = None

    @property
    def kernel_args(self):
        """(planar kernel parameters, tolerance): what ``core.ode.ode_step`` reads."""
        return self._args

    def evaluate(self, omega, phi):
        """(dω [n], δφ [rad]) of one orbit by direct integration (NaN outside the domain)."""
        from .diagnostics import direct
        w, ph = np.broadcast_arrays(np.asarray(omega, dtype=np.float64),
                                    np.asarray(phi, dtype=np.float64))
        out_w, out_p = np.full(w.shape, np.nan), np.full(w.shape, np.nan)
        ok = (w >= self.omega_min) & (w <= self.omega_max) & np.isfinite(ph)
        if ok.any():
            a, b = direct(w[ok], np.mod(ph[ok], np.pi), self.body, self.rtol, self.rtol)
            out_w[ok], out_p[ok] = a, b
        if w.shape == ():
            return float(out_w), float(out_p)
        return out_w, out_p

    def key(self):
        """What identifies its values (the body, tolerance, integrator and domain)."""
        return {"kind": "hy51lib.maps.ode", "kernel": KERNEL_VERSION, "body": self.body.key(),
                "rtol": self.rtol, "integrator": INTEGRATOR_VERSION,
                "omega_range": [self.omega_min, self.omega_max]}

    def ensemble_key(self):
        return {"kind": "ode.run_ensemble", "map": self.key()}

    def __repr__(self):
        return (f"OdeMap({self.body.name or 'body'}: rtol={self.rtol:g}, "
                f"[{self.omega_min:g}, {self.omega_max:g}] n)")
