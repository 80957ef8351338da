"""Numba kernels: pure functions of floats and arrays, no I/O, threads or caches.

``kepler`` (anomalies), ``dop853`` (the adaptive Runge-Kutta core, ``make_dop853(rhs)``),
``taylor`` (the planar Taylor-series integrator), ``planar`` (the planar equation and
its integrators), ``tangent`` (planar + tangent vectors, the GALI(2) loop), ``euler3d``
(the 3D Euler equations), ``spline`` (B-spline weights, prefilter, packed evaluation),
``tuplemap`` (the fast map walker and capture detector), ``track`` (island tracking),
``_llvm`` (the prefetch intrinsic).  Modules here import only each other.
"""
