"""The equation of motion as a fast map: one direct integration per orbit.

``ode_step`` is the step of the ``core.walker`` protocol whose image is the exact
aphelion-to-aphelion map, integrated from the aphelion state (``planar.sample``: the
tables' own samples, so the ODE map equals a table at its nodes bit for bit); the
walker then walks the equation of motion itself with the capture detector, lanes,
snapshots and replays of every other kind.  Pure numba functions; the validated API is
``hy51lib.maps.ode``.
"""
from numba import njit

from .detector import FIRST_FAILURE
from .planar import sample
from .walker import advance, make_replay, make_walker

__all__ = ["ode_step", "ode_walk", "ode_replay", "REASON_ODE_FAILED"]

#: Stop reason of a walk whose orbit's integration failed (step budget, underflow).
REASON_ODE_FAILED = FIRST_FAILURE + 1


@njit(cache=True, nogil=True, inline="always")
def ode_step(args, phi, w):
    """One orbit of the equation of motion from (φ, w) (``args`` = (p, rtol): the planar
    kernel parameters and the Taylor tolerance): (φ', w', θ' − θ, status)."""
    p, rtol = args
    dw, dphi, st = sample(phi, w, p, rtol, rtol)
    ph1, w1, dth = advance(phi, w, dw, dphi)
    return ph1, w1, dth, (0 if st == 0 else REASON_ODE_FAILED)


#: The ODE map's walker and reference replay (``walker.make_walker``; nothing to prefetch).
ode_walk = make_walker(ode_step, name="walk_ode")
ode_replay = make_replay(ode_step, name="replay_ode")
