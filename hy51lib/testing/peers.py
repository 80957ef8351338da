"""The peer integrator: heyoka.py Taylor integrators of our equations, for tests and benchmarks.

Independent references, written from the equations (docs/physics.md) and not from our kernels:
one place builds each system, so the tests and the benchmarks compare against the same
thing.  heyoka.py is an optional dependency (extras ``test`` and ``bench``), imported here
only when a builder is called.  Timings against them use ``run.timing.best_of_interleaved``.
"""
import math

__all__ = ["heyoka_planar", "heyoka_planar_variational", "heyoka_euler3d"]


def heyoka_planar(e, sigma, tol=1e-15, fp_type=None):
    """heyoka ``taylor_adaptive`` of the planar equation in the eccentric anomaly E.

    dtheta/dE = w rho,  dw/dE = -1.5 sigma (sin 2theta (x^2 - s^2) - cos 2theta (2 x s)) / rho^4,
    rho = 1 - e cos E, x = cos E - e, s = sqrt(1-e^2) sin E (w = omega / n).

    Parameters
    ----------
    e, sigma : float
        Eccentricity and (B - A)/C.
    tol : float
        heyoka tolerance.
    fp_type : type, optional
        e.g. ``numpy.longdouble`` for an extended-precision reference; default double.

    Returns
    -------
    heyoka.taylor_adaptive
        State (theta, w), time E = -pi (an aphelion); set ``state`` and ``time`` to use.
    """
    import heyoka as hy
    sq = math.sqrt(1.0 - e * e)
    th, w = hy.make_vars("th", "w")
    E = hy.time
    cE, sE = hy.cos(E), hy.sin(E)
    rho = 1.0 - e * cE
    x, s = cE - e, sq * sE
    dw = -1.5 * sigma * (hy.sin(2.0 * th) * (x * x - s * s)
                         - hy.cos(2.0 * th) * (2.0 * x * s)) / rho**4
    sys_ = [(th, w * rho), (w, dw)]
    if fp_type is None:
        return hy.taylor_adaptive(sys_, [0.0, 0.0], time=-math.pi, tol=tol, compact_mode=False)
    return hy.taylor_adaptive(sys_, [fp_type(0), fp_type(0)], time=fp_type(-math.pi),
                              tol=fp_type(tol), compact_mode=False, fp_type=fp_type)


def heyoka_planar_variational(e, sigma, tol=1e-15, fp_type=None):
    """heyoka ``taylor_adaptive`` of the planar equation in E plus two tangent vectors.

    The system of ``heyoka_planar`` and, for each tangent vector (u, v) = (dtheta, dw),
    its variational equations written out by hand from it:

        du/dE = rho v,
        dv/dE = -3 sigma (cos 2theta (x^2 - s^2) + sin 2theta (2 x s)) / rho^4 u

    (the theta-derivative of dw/dE; the same system as ``benchmarks/bench_gali.py``
    times).  State (theta, w, u1, v1, u2, v2), time E = -pi (an aphelion).

    Parameters
    ----------
    e, sigma : float
        Eccentricity and (B - A)/C.
    tol : float
        heyoka tolerance.
    fp_type : type, optional
        e.g. ``numpy.longdouble`` for an extended-precision reference; default double.

    Returns
    -------
    heyoka.taylor_adaptive
        6-component integrator; set ``state`` and ``time`` to use.
    """
    import heyoka as hy
    sq = math.sqrt(1.0 - e * e)
    th, w, u1, v1, u2, v2 = hy.make_vars("th", "w", "u1", "v1", "u2", "v2")
    E = hy.time
    cE, sE = hy.cos(E), hy.sin(E)
    rho = 1.0 - e * cE
    x, s = cE - e, sq * sE
    a, b = x * x - s * s, 2.0 * x * s
    s2, c2 = hy.sin(2.0 * th), hy.cos(2.0 * th)
    dw = -1.5 * sigma * (s2 * a - c2 * b) / rho**4
    kk = -3.0 * sigma * (c2 * a + s2 * b) / rho**4
    sys_ = [(th, w * rho), (w, dw), (u1, rho * v1), (v1, kk * u1), (u2, rho * v2),
            (v2, kk * u2)]
    if fp_type is None:
        return hy.taylor_adaptive(sys_, [0.0] * 6, time=-math.pi, tol=tol, compact_mode=False)
    return hy.taylor_adaptive(sys_, [fp_type(0)] * 6, time=fp_type(-math.pi),
                              tol=fp_type(tol), compact_mode=False, fp_type=fp_type)


def heyoka_euler3d(body, tol=1e-15):
    """heyoka ``taylor_adaptive`` of the 3D equations in the mean anomaly M = n t.

    A formulation independent of ``hy51lib.euler3d``: the rotation matrix R (body to
    orbit frame, 9 components, dR/dM = R [w]x) instead of a quaternion, time instead of
    E, and the Sun direction from heyoka's own Kepler solve kepE(e, M); Euler's equations
    dw1/dM = (B-C)/A (w2 w3 - 3 (a/r)^3 v2 v3) and cyclically, v = R^T (cos f, sin f, 0).

    Parameters
    ----------
    body : Body
        With ``moments`` (A, B, C).
    tol : float

    Returns
    -------
    heyoka.taylor_adaptive
        State (R row-major, w1, w2, w3) (12), time M = -pi (an aphelion).
    """
    import heyoka as hy
    A, B, C = body.moments
    e = body.e
    R = [[hy.make_vars(f"r{i}{j}") for j in range(3)] for i in range(3)]
    w1, w2, w3 = hy.make_vars("w1", "w2", "w3")
    E = hy.kepE(e, hy.time)
    cE, sE = hy.cos(E), hy.sin(E)
    rho = 1 - e * cE
    c, s = (cE - e) / rho, math.sqrt(1 - e * e) * sE / rho  # cos f, sin f
    v = [R[0][i] * c + R[1][i] * s for i in range(3)]  # r_hat in body axes (up to sign)
    g = 3.0 / (rho * rho * rho)  # 3 (a/r)^3
    W = [[None, -w3, w2], [w3, None, -w1], [-w2, w1, None]]  # [w]x
    sys_ = [(R[i][j], hy.sum([R[i][k] * W[k][j] for k in range(3) if W[k][j] is not None]))
            for i in range(3) for j in range(3)]
    sys_ += [(w1, (B - C) / A * (w2 * w3 - g * v[1] * v[2])),
             (w2, (C - A) / B * (w3 * w1 - g * v[2] * v[0])),
             (w3, (A - B) / C * (w1 * w2 - g * v[0] * v[1]))]
    return hy.taylor_adaptive(sys_, [0.0] * 12, time=-math.pi, tol=tol, compact_mode=False)
