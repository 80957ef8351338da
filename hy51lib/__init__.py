"""hy51lib: spin-orbit resonances of high-eccentricity asteroids.

Reference companion to Makarov, Goldin & Veras, "Spin-orbit resonances of
high-eccentricity asteroids: regular, switching, and jumping".

Kernels (numba, pure functions of floats and arrays): ``kepler``, ``integrate``,
``planar``.  Orchestration (parameters, classification, reports): ``body``,
``classify``, ``report``.
"""
from .body import HY51, HY51_3D, Body, moments_from_ratios

__version__ = "0.1.0"
__all__ = ["Body", "HY51", "HY51_3D", "moments_from_ratios", "__version__"]
