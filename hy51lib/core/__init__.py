"""Numba kernels: pure functions of floats and arrays, no I/O, threads or caches.

``kepler`` (anomalies), ``dop853`` (the adaptive Runge-Kutta core, ``make_dop853(rhs)``),
``taylor`` and ``taylor_tangent`` (the planar Taylor-series integrator, without and with
tangent vectors), ``planar`` (the planar equation, its integrators and the one-orbit
sample), ``tangent`` (planar + tangent vectors, the GALI(2) loop), ``euler3d`` (the 3D
Euler equations); the fast maps: ``walker`` (the one lane walker of every kind,
``make_walker(step)``, and its replay), ``detector`` (the capture detector, stop
reasons, the reduction mod π), and one step per kind, each named after its API
partner in ``hy51lib.maps``: ``bspline`` (B-spline weights, prefilter, packed
evaluation), ``symplectic`` (the mixed-variable generating function G and its
Chebyshev solve), ``halforbit`` (the half-orbit generating function g, two solves per
orbit), ``published`` (FITPACK evaluation) and ``ode`` (the equation of motion, one
orbit per step); ``track`` (island tracking), ``_llvm`` (the prefetch intrinsic).
Modules here import only each other.
"""
