"""Chaos detection for the planar spin: GALI(2) and the maximal Lyapunov exponent.

The planar equation (``planar.py``, in the eccentric anomaly E, w = omega/n)

    dtheta/dE = w rho,    dw/dE = -(3/2) sigma sin 2(theta - f) / rho^2,   rho = 1 - e cos E

is integrated together with two copies of its tangent (variational) equations

    d(dtheta)/dE = rho dw,    d(dw)/dE = -3 sigma cos 2(theta - f) / rho^2 dtheta,

a 6-component system, with the same DOP853 stepper (``core.dop853.make_dop853``), or
(``method="taylor"``) with the adaptive Taylor series of the same system in the true
anomaly (``core.taylor_tangent``: about 4x faster than DOP853 at 964 n and more
accurate, ``benchmarks/bench_gali.py``; on the σ–e grid its verdicts equal DOP853's,
``benchmarks/bench_gali_verdicts.py``).
The two deviation vectors start orthonormal in a random (seeded) orientation and
are renormalised to unit length at every aphelion; GALI(2) there is the area of the
parallelogram of the two *unit* vectors, |det[w1_hat w2_hat]| (Skokos, Bountis &
Antonopoulos 2007).  Renormalising each vector only rescales it, so the unit
vectors, and hence the index, are the same as without renormalisation; the
renormalisation only keeps the numbers bounded.

For this one-degree-of-freedom, periodically forced system (an area-preserving
aphelion map of the (theta, w) plane), GALI(2) falls exponentially,
~ exp(-2 lambda k) (lambda: maximal Lyapunov exponent per orbit), on chaotic
orbits, and as a power law, ~ k^-2, on regular ones (KAM tori, resonance islands).
At an elliptic fixed point itself (the centre of an island: the 964:1 start
theta = pi, omega = 964 n of 2006 HY51 is one, to ~1e-4 n) the tangent map is a
rotation and GALI(2) oscillates without decaying at all.

Two levels, as in ChaosTools.jl:

* ``gali2(theta0, omega0, ...)`` validates its input and returns the GALI(2) series
  at the aphelia and the orbit count at which it fell below the threshold.
* ``gali2_orbits(theta0, w0, p, max_orbits, threshold, phi, rtol, atol)`` is the
  jitted (``nogil``) kernel for loops over many initial conditions: it stops at the
  first aphelion below the threshold and returns only (status, count, value);
  ``gali2_orbits_taylor`` (same signature) is the same on the Taylor kernel.

The GALI loop itself is generic: ``make_gali2(step)`` builds it around any jitted
one-step "map + tangent map" function, so the very same code runs on the planar
aphelion map and on the Chirikov standard map (``standard_map_gali2``), the
textbook check in ``tests/test_gali.py``.

``lyapunov_max`` estimates the maximal Lyapunov exponent per orbit, either from two
nearby trajectories of the plain planar equation (Benettin's shadow method, run with
the default plain kernel, the Taylor series of ``hy51lib.core.taylor``: independent of the
tangent equations and of their DOP853 integrator) or from the growth of a tangent vector.
"""
from __future__ import annotations

import math

import numpy as np

from ._validate import (check_choice, check_finite, check_n_orbits, check_seed, check_start,
                        check_threshold, check_tol)
from .bisect import bisect_boundary
from .body import Body, check_body
from .core.dop853 import INTEGRATOR_VERSION, STATUS_OK, status_message
from . import planar
from .core.taylor_tangent import DEFAULT_TOL as _TAYLOR_TANGENT_TOL
from .core.taylor_tangent import TAYLOR_TANGENT_VERSION
from .core.tangent import (gali2_orbits, gali2_orbits_taylor, gali2_series,
                           gali2_series_taylor, gali2_standard,
                           make_gali2, shadow_lyapunov, tangent_orbits,
                           tangent_rhs)

#: Default tolerances of the tangent (DOP853) integration: those of the planar DOP853
#: kernel (``planar.DOP853_RTOL``, ``planar.DEFAULT_ATOL``).
DEFAULT_RTOL = planar.DOP853_RTOL
DEFAULT_ATOL = planar.DEFAULT_ATOL

__all__ = ["tangent_rhs", "make_gali2", "gali2_orbits", "gali2", "GaliResult",
           "tangent_map", "lyapunov_max", "standard_map_gali2", "standard_map_lyapunov",
           "kernel_params", "method_tolerances", "orientation_from_seed", "gali2_count", "count_task",
           "bisect_task", "GALI_VERSION", "KERNEL_VERSION", "TAYLOR_KERNEL_VERSION",
           "kernel_version", "gali2_orbits_taylor", "GALI_METHODS", "DEFAULT_METHOD", "DEFAULT_RTOL",
           "DEFAULT_ATOL", "TAYLOR_TOL"]

#: Bumped whenever a change here can change results (cache keys use it).
GALI_VERSION = "gali2-2"

#: The integrator the GALI(2) kernels run on: the DOP853 part of
#: ``core.dop853.INTEGRATOR_VERSION`` ("dop853-2+taylor-f-1" -> "dop853-2"; the planar
#: Taylor kernel is not used by GALI(2)).  Cache keys of GALI results use
#: (GALI_VERSION, KERNEL_VERSION), so a change to the Taylor kernel alone does not
#: invalidate them.
KERNEL_VERSION = next(part for part in INTEGRATOR_VERSION.split("+")
                      if part.startswith("dop853"))

#: The kernel of ``method="taylor"``: the Taylor series of the state and tangent
#: vectors (``core.taylor_tangent``).  Cache keys of Taylor GALI results use
#: (GALI_VERSION, TAYLOR_KERNEL_VERSION) -- ``kernel_version("taylor")`` -- so they
#: never collide with DOP853 results, whose keys are unchanged.
TAYLOR_KERNEL_VERSION = TAYLOR_TANGENT_VERSION

#: Integrators of the tangent system.
GALI_METHODS = ("dop853", "taylor")

#: The default integrator: the Taylor tangent kernel, ~4x faster than DOP853 and more
#: accurate against heyoka.py's variational system (``benchmarks/bench_gali.py``); on
#: the 60 x 60 sigma-e grid both give the same verdict in all 3600 cells
#: (``benchmarks/bench_gali_verdicts.py``).
DEFAULT_METHOD = "taylor"

#: Default tolerance of ``method="taylor"`` (that of the plain Taylor kernel).
TAYLOR_TOL = _TAYLOR_TANGENT_TOL


def kernel_version(method=DEFAULT_METHOD):
    """Version string of the integrator ``method`` uses, for cache keys."""
    return {"dop853": KERNEL_VERSION,
            "taylor": TAYLOR_KERNEL_VERSION}[check_choice("method", method, GALI_METHODS)]


def method_tolerances(method, rtol, atol):
    """Validated tolerances of ``method``, with its defaults for those not given (None)."""
    method = check_choice("method", method, GALI_METHODS)
    if rtol is None:
        rtol = DEFAULT_RTOL if method == "dop853" else TAYLOR_TOL
    if atol is None:
        atol = DEFAULT_ATOL
    return check_tol(rtol, atol)

_TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------- kernels


# ---------------------------------------------------------------- the standard map


def standard_map_gali2(x0, p0, K, n_iter, threshold=1e-12, seed=0):
    """GALI(2) of the Chirikov standard map through the same generic GALI loop.

    Parameters
    ----------
    x0, p0 : float
        Initial point (rad, any real; reduced mod 2 pi).
    K : float
        Kick strength, >= 0.
    n_iter : int
        Iterations allowed, >= 1.
    threshold : float
        Stop below this value, in [0, 1) (0: never).
    seed : int
        Seed of the random orientation of the initial orthonormal pair.

    Returns
    -------
    GaliResult
        ``series`` has the values after 0..count iterations; ``lyapunov_tangent`` is the
        growth rate of the first tangent vector per iteration.
    """
    x0 = check_finite("x0", x0)
    p0 = check_finite("p0", p0)
    K = check_finite("K", K)
    if K < 0.0:
        raise ValueError(f"K must be >= 0, got {K!r}")
    n_iter = check_n_orbits(n_iter, "n_iter", minimum=1)
    threshold = check_threshold(threshold)
    phi = orientation_from_seed(check_seed(seed))
    y = np.array([x0, p0, math.cos(phi), math.sin(phi), -math.sin(phi), math.cos(phi)])
    series = np.full(n_iter + 1, np.nan)
    lognorm = np.zeros(2)
    status, count, g = gali2_standard(y, np.array([K]), np.zeros(1), n_iter, threshold,
                                       series, lognorm)
    return GaliResult(series=series[:count + 1].copy(), count=int(count),
                      reached=bool(g < threshold), value=float(g),
                      lyapunov_tangent=float(lognorm[0] / max(count, 1)), n_steps=count,
                      phi=phi)


def standard_map_lyapunov(x0, p0, K, n_iter):
    """Maximal Lyapunov exponent per iteration of the standard map (tangent growth)."""
    r = standard_map_gali2(x0, p0, K, n_iter, threshold=0.0)
    return r.lyapunov_tangent


# ----------------------------------------------------------------------------- API

class GaliResult:
    """The outcome of one GALI(2) run.

    Attributes
    ----------
    series : ndarray, shape (count + 1,)
        GALI(2) at the aphelia 0, 1, ..., count (``series[0]`` = 1: orthonormal start).
    count : int
        Orbits to the first aphelion with GALI(2) below the threshold, else ``max_orbits``.
    reached : bool
        Whether the threshold was reached.
    value : float
        ``series[-1]``.
    lyapunov_tangent : float
        Mean log growth per orbit of the first tangent vector (a finite-time estimate of
        the maximal Lyapunov exponent).
    n_steps : int
        Integrator steps taken (accepted and rejected).
    phi : float
        Orientation of the initial orthonormal pair (rad).
    """

    __slots__ = ("series", "count", "reached", "value", "lyapunov_tangent", "n_steps", "phi")

    def __init__(self, series, count, reached, value, lyapunov_tangent, n_steps, phi):
        self.series = series
        self.count = count
        self.reached = reached
        self.value = value
        self.lyapunov_tangent = lyapunov_tangent
        self.n_steps = n_steps
        self.phi = phi

    def __repr__(self):
        return (f"GaliResult(count={self.count}, reached={self.reached}, value={self.value:.3g}, "
                f"lyapunov_tangent={self.lyapunov_tangent:.4g})")


def kernel_params(body):
    """Kernel parameter vector of ``body``: that of the plain planar kernels.

    (e, sigma, sqrt(1 - e^2), largest torque phase per step), shape (4,); see
    ``planar.kernel_params``.
    """
    return planar.kernel_params(check_body(body))


def orientation_from_seed(seed):
    """The random orientation angle (rad, in [0, 2 pi)) of the initial pair for ``seed``."""
    rng = np.random.default_rng(np.random.SeedSequence(check_seed(seed)))
    return float(rng.uniform(0.0, _TWO_PI))


def gali2(theta0, omega0, body, max_orbits=100, threshold=1e-12, seed=0,
          rtol=None, atol=None, method=DEFAULT_METHOD):
    """GALI(2) at successive aphelia of the planar spin, until it falls below a threshold.

    Parameters
    ----------
    theta0 : float
        Angle of the long (A) axis from the apsidal line at the first aphelion, rad.
    omega0 : float
        Spin at the first aphelion, units of the mean motion n, in [-1e5, 1e5].
    body : Body
        Orbit and shape (e, sigma).
    max_orbits : int
        Orbits allowed, >= 1.
    threshold : float
        Stop at the first aphelion where GALI(2) is below it, in [0, 1) (0: never stop).
    seed : int
        Seed (>= 0) of the random orientation of the initial orthonormal pair.
    rtol, atol : float, optional
        Integrator tolerances.  ``"dop853"``: on the state and on the tangent vectors,
        default ``DEFAULT_RTOL``, ``DEFAULT_ATOL``.  ``"taylor"``: ``rtol`` is the
        tolerance of the step rule (relative to max(1, |w|); default ``TAYLOR_TOL``)
        and ``atol`` is not used.
    method : {"taylor", "dop853"}
        Integrator of the tangent system: the Taylor series in f (the default,
        ``DEFAULT_METHOD``: ``core.taylor_tangent``, tested against heyoka.py's
        variational system in ``tests/test_taylor_tangent.py``) or DOP853 in E
        (``tangent_rhs``).

    Returns
    -------
    GaliResult
        ``series`` (GALI(2) at aphelia 0..count), ``count`` (orbits to the threshold,
        else ``max_orbits``), ``reached``, ``value``, ``lyapunov_tangent``, ``n_steps``.

    Raises
    ------
    ValueError
        On bad input (before any compiled code runs).
    RuntimeError
        If the integrator fails.
    """
    theta0, omega0 = check_start(theta0, omega0)
    body = check_body(body)
    max_orbits = check_n_orbits(max_orbits, "max_orbits", minimum=1)
    threshold = check_threshold(threshold)
    phi = orientation_from_seed(seed)
    rtol, atol = method_tolerances(method, rtol, atol)
    p = kernel_params(body)
    series = np.full(max_orbits + 1, np.nan)
    lognorm = np.zeros(2)
    run = gali2_series if method == "dop853" else gali2_series_taylor
    status, count, g, steps = run(theta0, omega0, p, max_orbits, threshold, phi, rtol, atol,
                                  series, lognorm)
    if status != STATUS_OK:
        raise RuntimeError(f"GALI(2) integration failed after {count} orbits: "
                           f"{status_message(status)}")
    return GaliResult(series=series[:count + 1].copy(), count=int(count),
                      reached=bool(g < threshold), value=float(g),
                      lyapunov_tangent=float(lognorm[0] / max(count, 1)), n_steps=int(steps),
                      phi=phi)


def tangent_map(theta0, omega0, n_orbits, body, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """Jacobians of the aphelion map, d(theta_k, w_k)/d(theta_0, w_0), k = 1..n_orbits.

    Parameters
    ----------
    theta0, omega0 : float
        State at the first aphelion (rad, units of n).
    n_orbits : int
        Orbits, >= 1.
    body : Body
    rtol, atol : float

    Returns
    -------
    ndarray, shape (n_orbits, 2, 2)
        Row index: (theta, w) at aphelion k; column index: (theta_0, w_0).
        The map is area-preserving, so each determinant is 1 (up to the tolerance).
    """
    theta0, omega0 = check_start(theta0, omega0)
    n_orbits = check_n_orbits(n_orbits, minimum=1)
    body = check_body(body)
    rtol, atol = check_tol(rtol, atol)
    out = np.empty((n_orbits, 2, 2))
    status, done = tangent_orbits(theta0, omega0, kernel_params(body), n_orbits, rtol, atol,
                                   out)
    if status != STATUS_OK:
        raise RuntimeError(f"tangent integration failed after {done} orbits: "
                           f"{status_message(status)}")
    return out


def lyapunov_max(theta0, omega0, n_orbits, body, method="shadow", d0=1e-7,
                 rtol=None, atol=None, return_series=False):
    """Maximal Lyapunov exponent of the planar spin, per orbit (natural log).

    Parameters
    ----------
    theta0, omega0 : float
        State at the first aphelion (rad, units of n).
    n_orbits : int
        Orbits to average over, >= 1.
    body : Body
    method : {"shadow", "tangent"}
        ``"shadow"``: two trajectories of the plain equation ``d0`` apart in (theta, w),
        pulled back to ``d0`` every orbit (Benettin et al. 1976), integrated with the
        default plain kernel (``planar.one_orbit``, Taylor series): independent of the
        tangent equations and of their integrator.  ``"tangent"``: growth of one
        tangent vector (DOP853, renormalised every orbit).
    d0 : float
        Initial separation of the shadow trajectory, in (0, 1e-2].
    rtol, atol : float, optional
        Tolerances; default ``planar.DEFAULT_RTOL`` (Taylor, ``atol`` unused) for
        ``"shadow"``, ``DEFAULT_RTOL``, ``DEFAULT_ATOL`` (DOP853) for ``"tangent"``.
    return_series : bool
        Also return the per-orbit log growth factors (shape (n_orbits,)); with
        ``"tangent"`` only the mean is available and the series is None.

    Returns
    -------
    float, or (float, ndarray or None)
        The exponent per orbit (the mean of log(d_k / d0)).
    """
    theta0, omega0 = check_start(theta0, omega0)
    n_orbits = check_n_orbits(n_orbits, minimum=1)
    body = check_body(body)
    if method not in ("shadow", "tangent"):
        raise ValueError(f"method must be 'shadow' or 'tangent', got {method!r}")
    d0 = check_finite("d0", d0)
    if not 0.0 < d0 <= 1e-2:
        raise ValueError(f"d0 must be in (0, 1e-2], got {d0!r}")
    if method == "shadow":
        rtol = planar.DEFAULT_RTOL if rtol is None else rtol
    else:
        rtol = DEFAULT_RTOL if rtol is None else rtol
    atol = DEFAULT_ATOL if atol is None else atol
    rtol, atol = check_tol(rtol, atol)
    p = kernel_params(body)
    if method == "tangent":
        series = np.empty(0)
        lognorm = np.zeros(2)
        status, count, g, steps = gali2_series(theta0, omega0, p, n_orbits, 0.0, 0.0, rtol,
                                                atol, series, lognorm)
        if status != STATUS_OK:
            raise RuntimeError(f"tangent integration failed after {count} orbits: "
                               f"{status_message(status)}")
        lam = float(lognorm[0] / n_orbits)
        return (lam, None) if return_series else lam
    logs = np.empty(n_orbits)
    status, done = shadow_lyapunov(theta0, omega0, p, n_orbits, d0, rtol, atol, logs)
    if status != STATUS_OK:
        raise RuntimeError(f"shadow integration failed after {done} orbits: "
                           f"{status_message(status)}")
    lam = float(logs.mean())
    return (lam, logs) if return_series else lam


# ------------------------------------------------------------ many initial conditions

def gali2_count(theta0, omega0, body, max_orbits=100, threshold=1e-12, seed=0,
                phi=None, rtol=None, atol=None, method=DEFAULT_METHOD):
    """Orbits for GALI(2) to fall below ``threshold`` (validated; no series kept).

    Parameters are those of ``gali2`` (``method``: ``gali2_orbits`` for ``"dop853"``,
    ``gali2_orbits_taylor`` for ``"taylor"``); ``phi`` (rad), when given, sets the
    orientation of the initial orthonormal pair directly instead of ``seed``.

    Returns
    -------
    count : int
        First aphelion with GALI(2) below the threshold, else ``max_orbits``.
    value : float
        GALI(2) there.
    """
    theta0, omega0 = check_start(theta0, omega0)
    body = check_body(body)
    max_orbits = check_n_orbits(max_orbits, "max_orbits", minimum=1)
    threshold = check_threshold(threshold)
    phi = orientation_from_seed(seed) if phi is None else check_finite("phi", phi)
    rtol, atol = method_tolerances(method, rtol, atol)
    kernel = gali2_orbits if method == "dop853" else gali2_orbits_taylor
    status, count, g = kernel(theta0, omega0, kernel_params(body), max_orbits, threshold,
                              phi, rtol, atol)
    if status != STATUS_OK:
        raise RuntimeError(f"GALI(2) integration failed after {count} orbits at e={body.e}, "
                           f"sigma={body.sigma}: {status_message(status)}")
    return int(count), float(g)


def _task_body(task):
    # every task names its body's elements and its start (no 2006 HY51 default)
    missing = [k for k in ("e", "period", "sigma", "theta0", "omega0") if k not in task]
    if missing:
        raise ValueError(f"a GALI(2) task must give {', '.join(missing)} (its body's e, period "
                         f"(days) and sigma, and its start theta0 (rad), omega0 (n))")
    return Body(e=task["e"], period=task["period"], sigma=task["sigma"])


def count_task(task):
    """``gali2_count`` for one grid point, for ``run.ensemble.run_tasks`` (any executor).

    ``task`` is a dict with ``sigma``, ``e``, ``period`` (days), ``theta0`` (rad),
    ``omega0`` (units of n) and optionally ``max_orbits``, ``threshold``, ``phi``, ``rtol``, ``atol``,
    ``method`` (default ``"dop853"``; tolerances not given take the method's defaults).
    Returns ``(count, value)``.
    """
    body = _task_body(task)
    return gali2_count(task["theta0"], task["omega0"], body,
                       max_orbits=task.get("max_orbits", 100),
                       threshold=task.get("threshold", 1e-12), phi=task.get("phi", 0.0),
                       rtol=task.get("rtol"), atol=task.get("atol"),
                       method=task.get("method", "dop853"))


def bisect_task(task):
    """Bisect in sigma or in e (the other fixed) for where the orbit count drops below a level.

    ``task`` is a ``count_task`` dict without the bisected parameter, plus ``param``
    (``"sigma"``, the default, or ``"e"``), ``lo`` (count >= level there), ``hi``
    (count < level there; ``lo`` < ``hi``), and optionally ``level`` (default
    ``max_orbits``: any GALI(2) decay to the threshold), ``tol`` (bracket width to
    reach, default 1e-4) or ``n_steps`` (a fixed number of halvings).  The count need
    not be monotonic: the result is *a* crossing inside the bracket, the first one when
    the bracket holds only one.

    Returns
    -------
    dict
        ``lo``, ``hi`` (final bracket), ``count_lo``, ``count_hi`` (their counts when
        evaluated here, else those passed in or None), ``n_eval``.
    """
    param = task.get("param", "sigma")
    if param not in ("sigma", "e"):
        raise ValueError(f"param must be 'sigma' or 'e', got {param!r}")
    lo = check_finite("lo", task["lo"])
    hi = check_finite("hi", task["hi"])
    if not 0.0 < lo < hi < 1.0:
        raise ValueError(f"lo, hi must satisfy 0 < lo < hi < 1 for {param}, got {lo!r}, {hi!r}")
    level = int(task.get("level", task.get("max_orbits", 100)))
    tol = check_finite("tol", task.get("tol", 1e-4))
    if not tol > 0.0:
        raise ValueError(f"tol must be > 0, got {tol!r}")
    n_steps = task.get("n_steps")
    if n_steps is None:
        n_steps = max(0, int(math.ceil(math.log2((hi - lo) / tol))))
    n_steps = check_n_orbits(n_steps, "n_steps")
    _task_body({**task, param: lo})       # its body and start, even if nothing is counted

    def holds(x):
        c, _g = count_task({**task, param: x})
        return c >= level, c

    b = bisect_boundary(holds, lo, hi, n_halvings=n_steps, max_evals=n_steps + 1,
                        inside_info=task.get("count_lo"), outside_info=task.get("count_hi"))
    return {"lo": b.inside, "hi": b.outside, "count_lo": b.inside_info,
            "count_hi": b.outside_info, "n_eval": b.n_evals}
