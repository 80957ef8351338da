"""Cached direct integrations from one aphelion state (orchestration for the notebooks).

``apse_run`` wraps ``planar.aphelion_section(..., perihelia=True)`` with what every
section built on one trajectory needs: a disk cache keyed by a hash of every input
(``run.store.memo``), and a timing taken after the compiled kernels are loaded, so
``seconds`` measures integration only.
"""
import time

import numpy as np

from . import planar
from .run import store
from .core.dop853 import INTEGRATOR_VERSION

__all__ = ["apse_run"]

_VERSION = "apse_run-1"


def apse_run(theta0, omega0, n_orbits, body, *, rtol=None, atol=None, method="taylor",
             cache_dir=None, name="apse"):
    """Aphelion and perihelion states of one trajectory, cached on disk.

    Parameters
    ----------
    theta0 : float
        Orientation at the first aphelion, rad.
    omega0 : float
        Spin at the first aphelion, units of n.
    n_orbits : int
        Orbits to integrate (>= 1).
    body : Body
    rtol, atol : float, optional
        Tolerances (defaults of ``planar.aphelion_section``).
    method : {"taylor", "dop853"}
    cache_dir : path, optional
        Cache folder (no caching when None).
    name : str
        Prefix of the cache file.

    Returns
    -------
    dict
        ``theta_ap``, ``omega_ap`` (shape (n_orbits + 1,)), ``theta_peri``,
        ``omega_peri`` (shape (n_orbits,)): rad and units of n; ``seconds``: wall time
        of the integration.
    """
    def compute():
        # Validates the input and loads the kernels before the clock starts.
        planar.aphelion_section(theta0, omega0, 1, body, rtol=rtol, atol=atol, method=method)
        t0 = time.perf_counter()
        th, om, tp, op = planar.aphelion_section(theta0, omega0, n_orbits, body, rtol=rtol,
                                                 atol=atol, perihelia=True, method=method)
        return dict(theta_ap=th, omega_ap=om, theta_peri=tp, omega_peri=op,
                    seconds=np.float64(time.perf_counter() - t0))

    if cache_dir is None:
        return compute()
    key = dict(kind=_VERSION, theta0=theta0, omega0=omega0, n_orbits=n_orbits, body=body,
               rtol=rtol, atol=atol, method=method, integrator=INTEGRATOR_VERSION)
    return store.memo(cache_dir, name, key, compute)
