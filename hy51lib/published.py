"""The published fast map: the authors' own table, interpolant and iteration, reproduced.

The paper's §2 captures were computed with a Julia notebook (``Asteroid_HY51.ipynb``,
github.com/agoldin/2006HY51).  This module is that computation in the library's
kernels, so that its statistics can be set beside those of ``hy51lib.tables`` /
``hy51lib.fastmap`` (our banded, φ-periodic B-spline table).  What the notebook does
(read from it; no code is copied):

Table (``grid_solve`` → ``ensmbl_solve``)
    The nodes are ``ω_j = ω_lo + (j / (N_ω − 1)) (ω_hi − ω_lo)``, j = 0 … N_ω − 1,
    with ``ω_lo = −1000 n``, ``ω_hi = 1600 n``, ``N_ω = 10001`` (a step of 0.26 n),
    and ``φ_i = (i / (N_φ − 1)) π``, i = 0 … N_φ − 1, ``N_φ = 151``: both ends
    φ = 0 and φ = π are nodes (the same orientation, integrated twice).  At each node
    one orbit is integrated from t = −T/2 with ω(−T/2) = ω_j and θ(−T/2) = φ_i − ω_j T/2
    to t = +T/2 (Julia ``AutoTsit5(Rosenbrock23())``, reltol = abstol = 1e-12, the
    right-hand side solving Kepler's equation in t), and two numbers are kept:
    ``dω = ω(T/2) − ω(−T/2)`` and ``δφ = θ(T/2) − θ(−T/2) − T (ω(−T/2) + ω(T/2)) / 2``.
    Here every node is one call of ``planar.one_orbit`` (our Taylor kernel in the
    eccentric anomaly, tolerance 1e-12) from θ(−T/2) reduced mod π (the same
    orientation; δφ does not depend on the reduction).  Spins are in units of n
    here, rad/day there: the grid, the functions and the spline are the same up to
    the factor n (a cubic spline is invariant under an affine change of variable).

Interpolant (``model_orbit``: ``Spline2D(omega_spl, phs_spl, z)``, Dierckx.jl)
    Dierckx's ``Spline2D`` on gridded data with its defaults ``kx = ky = 3``,
    ``s = 0``: FITPACK ``regrid``, the interpolating tensor-product cubic spline with
    not-a-knot ends in both variables (interior knots at the nodes except the second
    and the second-to-last), *not* periodic in φ.  scipy's
    ``RectBivariateSpline(kx=3, ky=3, s=0)`` calls the same FITPACK routine; this
    module takes its knots and coefficients and evaluates them with a numba port of
    FITPACK ``fpbisp`` / ``fpbspl`` (same interval search, same recursion, same
    summation order).  FITPACK clamps an argument outside the knot range to the end
    knot, i.e. outside [ω_lo, ω_hi] the published map would silently use the edge
    values; the walker here stops instead (``left_table``).

Iteration (``model_orbit`` / ``model_orbit_nomem``)
    With the aphelion state (θ, ω) in rad and rad/day, every orbit::

        φ   = mod(θ + ω T/2, π)                 (in [0, π): the node φ = π is never used)
        ω'  = ω + dω(ω, φ)
        θ'  = mod(θ + (ω + ω') T/2 + δφ(ω, φ), 2π)

    There is no check of ω against the table's range.  Initial states
    (``run_resonance_sims``): ω0 = 4 × rand() rad/day (uniform in [0, 969.6) n),
    θ0 = π × rand().  Capture: a centre ``c`` starts at ω0; each orbit, if
    ω' > c + 2n then c += 1e-4 rad/day and the count resets, if ω' < c − 2n then
    c −= 1e-4 and the count resets, else the count grows; stop ("stuck") once the
    count exceeds 200 000; the notebook records the orbit at which it stopped
    (``n_done``), which is 200 001 orbits after the quiet run began.  The paper's
    ensemble: 512 trials × 2.5e8 orbits (the notebook shows a 5000-trial run).

Here the state carried is (φ, w = ω/n) as in ``hy51lib.fastmap``: φ' = φ + 2π w' + δφ
(mod π) is the same recurrence as Julia's (θ mod 2π enters the map only through
φ = θ + π w mod π), reduced with a floor instead of an exact ``mod`` (the two differ
by at most an ulp of the unreduced phase, ~1e-12 rad at 10³ n, far below the table's
error).  The detector is ``fastmap.capture_update`` (the same rule; capture time is the
orbit at which the quiet run began), the initial states ``fastmap.initial_states``,
the results ``fastmap.WalkResult``: the ensembles of this module and of
``fastmap.run_ensemble`` with the same master seed start from the same states.

Two properties of the published map that ours does not share: the spline is not
periodic in φ, so dω and δφ have a kink across φ = 0 ≡ π (measured on the published
nodes: the jump of ∂dω/∂φ there has a median 0.008–0.013 n/rad and reaches 0.4 n/rad at
20–300 n, where |dω| reaches 96 n); and its ω step, 0.26 n, is at the limit below which
the ≈ 1 n ripple of dω is resolved.

Speed (``benchmarks/bench_published.py``, thread CPU time on a shared 2-core machine):
~105 ns per orbit on a table of the published size (24 MB of coefficients), ~90 ns on
one that fits in L2, against ~45 ns for ``fastmap`` on a table of our paper grid in the
same runs and ~50 µs for scipy's ``RectBivariateSpline.ev`` stepped in a Python loop.
The FITPACK evaluation is heavier than ``fastmap``'s uniform B-spline (general-knot
recursion in both variables); interleaving walks (``lanes``) gains little here.
The table costs ~2500 core-seconds of direct integration (1.65 ms per orbit on
average: 0.02 ms at 0 n, 3.5 ms at −1000 n).
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from . import planar
from ._validate import check_body, check_finite, check_n_orbits, check_tol
from .body import HY51
from .core.dop853 import INTEGRATOR_VERSION, STATUS_OK, status_message
from .core.fitpack import (fitpack_iterate, fitpack_replay, fitpack_run_lanes, fitpack_step,
                           reciprocals,
                           spline_eval, spline_many)
from .fastmap import (REASON_CAPTURED, REASON_LEFT_TABLE, REASONS,
                      CaptureDetector, WalkResult, initial_states)
from .run.store import load_npz, save_npz, stable_hash

__all__ = ["PublishedGrid", "PUBLISHED", "PublishedTable", "build", "load_or_build",
           "spline_eval", "walk_many", "walk", "iterate", "run_ensemble", "trial_group",
           "FORMAT_VERSION", "KERNEL_VERSION"]

#: Bumped whenever the meaning or layout of a stored published table changes.
FORMAT_VERSION = 1
#: Bumped whenever a change can alter walks; part of ensemble checkpoint keys.
KERNEL_VERSION = 1

_MAX_STEPS = 20_000_000
_INV_PI = 1.0 / math.pi


# ----------------------------------------------------------------------------- grid

@dataclass(frozen=True)
class PublishedGrid:
    """The published node grid: ``n_omega`` spins from ``omega_lo`` to ``omega_hi``
    (units of n, both ends included) times ``n_phi`` phases from 0 to π (both ends
    included), each node one orbit at tolerance ``rtol``.

    Parameters
    ----------
    omega_lo, omega_hi : float
        Range of the aphelion spin, units of n (``omega_lo < omega_hi``).
    n_omega, n_phi : int
        Nodes in ω and in φ (>= 4 each: a not-a-knot cubic needs 4).
    rtol : float
        Tolerance of the direct integrations (``planar.one_orbit``), in [1e-16, 1e-3].
    """

    omega_lo: float = -1000.0
    omega_hi: float = 1600.0
    n_omega: int = 10001
    n_phi: int = 151
    rtol: float = 1e-12

    def __post_init__(self):
        lo = check_finite("omega_lo", self.omega_lo)
        hi = check_finite("omega_hi", self.omega_hi)
        if not lo < hi:
            raise ValueError(f"omega_lo must be < omega_hi, got [{lo}, {hi}]")
        object.__setattr__(self, "omega_lo", lo)
        object.__setattr__(self, "omega_hi", hi)
        object.__setattr__(self, "n_omega", check_n_orbits(self.n_omega, "n_omega", 4))
        object.__setattr__(self, "n_phi", check_n_orbits(self.n_phi, "n_phi", 4))
        rtol, _ = check_tol(self.rtol, 0.0)
        object.__setattr__(self, "rtol", rtol)

    def omegas(self) -> np.ndarray:
        """The ω nodes, shape (n_omega,), units of n (the notebook's formula)."""
        j = np.arange(self.n_omega, dtype=np.float64)
        return (j / (self.n_omega - 1)) * (self.omega_hi - self.omega_lo) + self.omega_lo

    def phis(self) -> np.ndarray:
        """The φ nodes, shape (n_phi,), rad: 0 … π inclusive."""
        i = np.arange(self.n_phi, dtype=np.float64)
        return (i / (self.n_phi - 1.0)) * math.pi

    @property
    def n_points(self) -> int:
        return self.n_omega * self.n_phi

    def key(self):
        return {"omega_lo": self.omega_lo, "omega_hi": self.omega_hi,
                "n_omega": self.n_omega, "n_phi": self.n_phi, "rtol": self.rtol}


#: The grid of the authors' notebook (``SolveParamsG(1e-12, 1e-12, -1000 n, 1600 n,
#: 10001, 151)``).
PUBLISHED = PublishedGrid()


# ----------------------------------------------------------------------------- build

def _row_task(task):
    """dω and δφ of one ω row by direct integration (module level: any executor runs it).

    ``task`` = (w, phis, p, rtol).  Returns two arrays of shape (n_phi,).
    """
    from .core.spline import direct_many
    w, phis, p, rtol = task
    dw = np.empty(phis.size)
    dp = np.empty(phis.size)
    st = direct_many(np.full(phis.size, float(w)), phis, p, rtol, 0.0, dw, dp)
    if st != STATUS_OK:
        raise RuntimeError(f"published table row w={w} n: integration failed "
                           f"({status_message(st)})")
    return dw, dp


def _key(grid, body):
    return {"kind": "hy51lib.published", "format": FORMAT_VERSION, "body": body.key(),
            "grid": grid.key(), "integrator": INTEGRATOR_VERSION, "method": "taylor"}


def build(grid=PUBLISHED, body=HY51, *, n_workers=None, executor=None, checkpoint_dir=None,
          progress=True):
    """Tabulate dω and δφ on the published grid by direct integration (no caching).

    Parameters
    ----------
    grid : PublishedGrid
    body : Body
    n_workers : int, optional
        Threads (default: all cores); ``executor``: any concurrent.futures Executor.
    checkpoint_dir : path, optional
        Finished rows are kept there in batches; an interrupted build resumes.
    progress : bool

    Returns
    -------
    PublishedTable
    """
    from .run.ensemble import default_workers, run_tasks
    if not isinstance(grid, PublishedGrid):
        raise ValueError(f"grid must be a PublishedGrid, got {type(grid).__name__}")
    body = check_body(body)
    p = planar.kernel_params(body)
    phis = grid.phis()
    tasks = [(float(w), phis, p, grid.rtol) for w in grid.omegas()]
    workers = int(n_workers) if n_workers else default_workers()
    # ~256 batches whatever the number of workers (the checkpoint folder depends on
    # the batch size), so that an interrupted build loses little.
    batch = max(1, len(tasks) // 256)
    t0 = time.perf_counter()
    res = run_tasks(_row_task, tasks, executor=executor, n_workers=workers,
                    checkpoint_dir=checkpoint_dir,
                    job_key=None if checkpoint_dir is None else _key(grid, body),
                    batch_size=batch, desc=f"published table {len(tasks)} rows",
                    progress=progress)
    seconds = time.perf_counter() - t0
    dw = np.array([r[0] for r in res])
    dp = np.array([r[1] for r in res])
    info = {"integrator": INTEGRATOR_VERSION, "build_seconds": seconds, "workers": workers,
            "n_orbits": grid.n_points,
            "ms_per_orbit_core": 1e3 * seconds * workers / grid.n_points}
    return PublishedTable(grid, body, dw, dp, info=info)


def table_path(grid=PUBLISHED, body=HY51, cache_dir=None) -> Path:
    """The cache file of a published table (``.cache/paper/published/`` by default)."""
    if cache_dir is None:
        from .run.paths import cache_folder
        cache_dir = cache_folder("paper", "published")
    return Path(cache_dir) / f"published-{stable_hash(_key(grid, body))}.npz"


def load_or_build(grid=PUBLISHED, body=HY51, *, cache_dir=None, n_workers=None,
                  executor=None, progress=True, verbose=True):
    """The published table from the cache, or built by direct integration and cached.

    The file is named by a hash of the grid, body, integrator version and format, and
    verified by its checksum on load (an unusable file is rebuilt with a warning).

    Returns
    -------
    PublishedTable
    """
    import json
    import shutil
    if not isinstance(grid, PublishedGrid):
        raise ValueError(f"grid must be a PublishedGrid, got {type(grid).__name__}")
    body = check_body(body)
    path = table_path(grid, body, cache_dir)
    if path.exists():
        try:
            data = load_npz(path)
            meta = json.loads(str(data["meta"]))
            if meta["key"] != json.loads(json.dumps(_key(grid, body))):
                raise ValueError("stored key differs from the requested one")
            if verbose:
                print(f"[published] loaded {path}")
            return PublishedTable(grid, body, data["dw"], data["dphi"], info=meta["info"],
                                  path=path)
        except Exception as exc:  # corrupt, truncated or foreign: rebuild
            warnings.warn(f"published table cache {path} unusable ({exc}); rebuilding")
            path.unlink(missing_ok=True)
    ck = path.parent / f"partial-{path.stem}"
    if verbose:
        print(f"[published] building {grid.n_points} orbits -> {path}")
    t = build(grid, body, n_workers=n_workers, executor=executor, checkpoint_dir=ck,
              progress=progress)
    save_npz(path, dw=t.dw, dphi=t.dphi,
             meta=np.array(json.dumps({"key": _key(grid, body), "info": t.info})))
    shutil.rmtree(ck, ignore_errors=True)
    t.path = path
    return t


# ----------------------------------------------------------------------------- the table

class PublishedTable:
    """dω and δφ on a ``PublishedGrid``, with the published interpolant.

    Parameters
    ----------
    grid : PublishedGrid
    body : Body
    dw : ndarray, shape (n_omega, n_phi)
        dω at the nodes, units of n.
    dphi : ndarray, shape (n_omega, n_phi)
        δφ at the nodes, rad.
    info : dict, optional
        Build information (seconds, workers, ...).
    path : Path, optional
        The cache file it came from.
    """

    def __init__(self, grid, body, dw, dphi, info=None, path=None):
        if not isinstance(grid, PublishedGrid):
            raise ValueError(f"grid must be a PublishedGrid, got {type(grid).__name__}")
        self.grid = grid
        self.body = check_body(body)
        shape = (grid.n_omega, grid.n_phi)
        self.dw = np.ascontiguousarray(dw, dtype=np.float64)
        self.dphi = np.ascontiguousarray(dphi, dtype=np.float64)
        for name, a in (("dw", self.dw), ("dphi", self.dphi)):
            if a.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} must be finite")
        self.info = dict(info or {})
        self.path = path
        self._spline = None

    @classmethod
    def from_function(cls, grid, f, body=HY51):
        """A table whose node values come from ``f(W, PH) -> (dω, δφ)`` instead of
        integrations (test maps).  ``W`` (units of n) and ``PH`` (rad) are the node
        arrays, shape (n_omega, n_phi)."""
        W, PH = np.meshgrid(grid.omegas(), grid.phis(), indexing="ij")
        dw, dp = f(W, PH)
        return cls(grid, body, np.broadcast_to(dw, W.shape), np.broadcast_to(dp, W.shape))

    @property
    def omega_min(self):
        return self.grid.omega_lo

    @property
    def omega_max(self):
        return self.grid.omega_hi

    def key(self):
        return _key(self.grid, self.body) | {
            "values": stable_hash([self.dw, self.dphi])}

    # -- the interpolant -------------------------------------------------------------
    def _fit(self):
        """Knots and coefficients of the two interpolating bicubic splines (FITPACK
        ``regrid`` with s = 0, through scipy), and the packed kernel arguments."""
        if self._spline is None:
            from scipy.interpolate import RectBivariateSpline
            x, y = self.grid.omegas(), self.grid.phis()
            s_dw = RectBivariateSpline(x, y, self.dw, kx=3, ky=3, s=0)
            s_dp = RectBivariateSpline(x, y, self.dphi, kx=3, ky=3, s=0)
            tx, ty, c_dw = s_dw.tck
            tx2, ty2, c_dp = s_dp.tck
            if not (np.array_equal(tx, tx2) and np.array_equal(ty, ty2)):
                raise RuntimeError("the two splines of a published table have different knots")
            nky1 = ty.size - 4
            # dω and δφ coefficients interleaved, so that one cache line serves both
            cc = np.empty(2 * c_dw.size)
            cc[0::2] = c_dw
            cc[1::2] = c_dp
            tx = np.ascontiguousarray(tx)
            ty = np.ascontiguousarray(ty)
            self._spline = {"scipy": (s_dw, s_dp),
                            "args": (cc, tx, ty, reciprocals(tx), reciprocals(ty), nky1, (self.grid.n_omega - 1) / (x[-1] - x[0]),
                                     (self.grid.n_phi - 1) / (y[-1] - y[0]))}
        return self._spline

    @property
    def scipy_splines(self):
        """The two ``scipy.interpolate.RectBivariateSpline`` objects (dω, δφ)."""
        return self._fit()["scipy"]

    @property
    def kernel_args(self):
        """(cc, tx, ty, rx, ry, nky1, 1/h_ω, 1/h_φ, ω_min, ω_max): the kernels' arguments.

        ``cc`` has shape (2 (n_omega)(n_phi),): the FITPACK coefficients of dω and δφ
        interleaved (coefficient ``(i, j)`` of function ``f`` at ``2 (i nky1 + j) + f``);
        ``tx``, ``ty`` the knots, ``rx``, ``ry`` their ``reciprocals``.
        """
        return (*self._fit()["args"], self.omega_min, self.omega_max)

    def evaluate(self, omega, phi):
        """dω (units of n) and δφ (rad) of the published interpolant at (ω, φ).

        Parameters
        ----------
        omega : array_like
            Aphelion spin, units of n, in [omega_min, omega_max].
        phi : array_like
            Free perihelion phase, rad, in [0, π] (the spline's own domain: it is
            not periodic, so no reduction is made here).

        Returns
        -------
        (dw, dphi) : float or ndarray (broadcast shape)

        Raises
        ------
        ValueError
            If any point lies outside the domain (FITPACK would clamp it to the edge;
            this never extrapolates).
        """
        w, ph = np.broadcast_arrays(np.asarray(omega, dtype=np.float64),
                                    np.asarray(phi, dtype=np.float64))
        bad = ~((w >= self.omega_min) & (w <= self.omega_max))
        if np.any(bad):
            raise ValueError(f"omega must lie in [{self.omega_min}, {self.omega_max}] n "
                             f"(the published table); got {w[bad].ravel()[0]!r}")
        bad = ~((ph >= 0.0) & (ph <= math.pi))
        if np.any(bad):
            raise ValueError(f"phi must lie in [0, pi] rad; got {ph[bad].ravel()[0]!r}")
        shape = w.shape
        dw = np.empty(w.size)
        dp = np.empty(w.size)
        spline_many(*self.kernel_args[:8], np.ascontiguousarray(w.ravel()),
                     np.ascontiguousarray(ph.ravel()), dw, dp)
        if shape == ():
            return float(dw[0]), float(dp[0])
        return dw.reshape(shape), dp.reshape(shape)

    def __repr__(self):
        g = self.grid
        return (f"PublishedTable({self.body.name or 'body'}: [{g.omega_lo:g}, {g.omega_hi:g}] n "
                f"x {g.n_omega} nodes, phi [0, pi] x {g.n_phi} nodes; rtol={g.rtol:g})")

    # Pickling: a cached table travels as its path (a worker process loads it once).
    def __reduce__(self):
        if self.path is not None and Path(self.path).exists():
            return (_load_cached, (self.grid, self.body, str(Path(self.path).parent)))
        return (PublishedTable, (self.grid, self.body, self.dw, self.dphi, self.info, None))


_PROCESS_TABLES = {}


def _load_cached(grid, body, cache_dir):
    k = (stable_hash(_key(grid, body)), cache_dir)
    t = _PROCESS_TABLES.get(k)
    if t is None:
        t = load_or_build(grid, body, cache_dir=cache_dir, verbose=False, progress=False)
        _PROCESS_TABLES[k] = t
    return t


# ----------------------------------------------------------------------------- kernels


# ----------------------------------------------------------------------------- walks

def _check_table(table):
    if not isinstance(table, PublishedTable):
        raise ValueError(f"table must be a hy51lib.published.PublishedTable, "
                         f"got {type(table).__name__}")
    return table


def _check_detector(detector):
    if not isinstance(detector, CaptureDetector):
        raise ValueError(f"detector must be a fastmap.CaptureDetector, "
                         f"got {type(detector).__name__}")
    return detector


def phi_of(theta, w):
    """φ = (θ + π w) mod π in [0, π) (arrays), the same reduction as the kernels."""
    x = np.asarray(theta, dtype=np.float64) + math.pi * np.asarray(w, dtype=np.float64)
    x = x - math.pi * np.floor(x * _INV_PI)
    return np.where((x >= math.pi) | (x < 0.0), 0.0, x)


def theta_of(phi, w):
    """θ = (φ − π w) mod π in [0, π) (arrays)."""
    x = np.asarray(phi, dtype=np.float64) - math.pi * np.asarray(w, dtype=np.float64)
    x = x - math.pi * np.floor(x * _INV_PI)
    return np.where((x >= math.pi) | (x < 0.0), 0.0, x)


def iterate(table, theta0, omega0, n_orbits):
    """Every state of a walk through the published map (no detector), for plots and tests.

    Parameters
    ----------
    table : PublishedTable
    theta0 : float
        Orientation at the first aphelion, rad (any value; the map uses it mod π).
    omega0 : float
        Aphelion spin, units of n, inside the table.
    n_orbits : int
        Orbits to run (>= 0).

    Returns
    -------
    theta : ndarray, shape (m + 1,)
        θ_ap mod π, rad.
    omega : ndarray, shape (m + 1,)
        ω_ap, units of n.
    phi : ndarray, shape (m + 1,)
        The free perihelion phase φ = (θ_ap + π ω_ap) mod π that the map is evaluated at.

    ``m = n_orbits`` unless the walk leaves the table: then the arrays end at the
    first state outside it (with a warning).  Same step as ``walk_many``, bit for bit.
    """
    table = _check_table(table)
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    n_orbits = check_n_orbits(n_orbits)
    if not table.omega_min <= omega0 <= table.omega_max:
        raise ValueError(f"omega0 must lie in [{table.omega_min}, {table.omega_max}] n "
                         f"(the published table), got {omega0}")
    ph = np.empty(n_orbits + 1)
    om = np.empty(n_orbits + 1)
    dth = np.empty(max(n_orbits, 1))
    args = table.kernel_args
    m = fitpack_iterate(*args, float(phi_of(theta0, omega0)), omega0, n_orbits, ph, om, dth)
    if m < n_orbits:
        warnings.warn(f"the walk left the table at orbit {m}")
    ph, om = ph[:m + 1], om[:m + 1]
    return theta_of(ph, om), om, ph


def walk_many(table, theta0, omega0, max_orbits, detector=CaptureDetector(), keep=2000,
              lanes=8):
    """Walk the published map from many initial states until captured, ``max_orbits``
    or leaving the table (``fastmap.walk_many`` for the published map).

    Parameters
    ----------
    table : PublishedTable
    theta0, omega0 : array_like, shape (n,)
        Initial aphelion states: θ in rad (any value, used mod π), ω in units of n.
    max_orbits : int
        Largest number of orbits per walk (>= 1).
    detector : fastmap.CaptureDetector
        The capture detector (``fastmap.capture_update``).
    keep : int
        Number K of last orbits returned per walk (>= 4), for the classifier.
    lanes : int
        Walks interleaved per core (the results do not depend on it).

    Returns
    -------
    list of fastmap.WalkResult
        In the order of the initial states.  A walk that starts outside the table ends
        at once (``left_table``, 0 orbits); one that steps out of it ends with the
        first state outside (never evaluated).
    """
    table = _check_table(table)
    th0 = np.atleast_1d(np.asarray(theta0, dtype=np.float64)).ravel()
    w0 = np.atleast_1d(np.asarray(omega0, dtype=np.float64)).ravel()
    if th0.shape != w0.shape:
        raise ValueError(f"theta0 and omega0 must have the same length, got {th0.size} "
                         f"and {w0.size}")
    if not (np.all(np.isfinite(th0)) and np.all(np.isfinite(w0))):
        raise ValueError("theta0 and omega0 must be finite (in (-inf, inf))")
    max_orbits = check_n_orbits(max_orbits, "max_orbits", 1)
    keep = check_n_orbits(keep, "keep", 4)
    lanes = check_n_orbits(lanes, "lanes", 1)
    detector = _check_detector(detector)
    n = th0.size
    if n == 0:
        return []
    snap = np.zeros((n, 3))
    out_i = np.zeros((n, 3), dtype=np.int64)
    out_f = np.zeros((n, 4))
    ph0 = phi_of(th0, w0)
    args = table.kernel_args
    fitpack_run_lanes(*args, ph0, w0, max_orbits, detector.band_n, detector.rate_n(table.body),
               detector.quiet_orbits, lanes, keep, snap, out_i, out_f)
    K = keep + 1
    ring_ph, ring_w, ring_dth = np.zeros(K), np.zeros(K), np.zeros(K)
    res = []
    for q in range(n):
        k, reason, onset = (int(x) for x in out_i[q])
        k0 = int(snap[q, 2])
        if reason == REASON_LEFT_TABLE and k == 0:
            m = 0
            ring_ph[0], ring_w[0] = snap[q, 0], snap[q, 1]
        else:
            # the last step of a walk that left the table is the first state outside;
            # replay the steps before it (all inside) and append it
            n_rep = k - k0 - (1 if reason == REASON_LEFT_TABLE else 0)
            m = fitpack_replay(*args[:8], snap[q, 0], snap[q, 1], n_rep, ring_ph, ring_w, ring_dth)
            if reason == REASON_LEFT_TABLE:
                ph_e, w_e, dth_e = fitpack_step(*args[:8], ring_ph[m], ring_w[m])
                if m + 1 >= K:   # drop the oldest state to make room
                    ring_ph[:-1], ring_w[:-1], ring_dth[:-1] = (ring_ph[1:].copy(),
                                                                ring_w[1:].copy(),
                                                                ring_dth[1:].copy())
                    m -= 1
                ring_dth[m] = dth_e
                ring_ph[m + 1], ring_w[m + 1] = ph_e, w_e
                m += 1
            if not (ring_ph[m] == out_f[q, 2] and ring_w[m] == out_f[q, 3]):
                raise RuntimeError(f"trial {q}: the replay of the last {m} orbits does not "
                                   f"end in the walk's final state (kernel and fitpack_step disagree)")
        th_first = float(theta_of(ring_ph[0], ring_w[0]))
        lt = th_first + np.concatenate(([0.0], np.cumsum(ring_dth[:m])))
        res.append(WalkResult(theta0=float(th0[q]), omega0=float(w0[q]),
                              theta=float(theta_of(out_f[q, 2], out_f[q, 3])),
                              omega=float(out_f[q, 3]), n_orbits=k, reason=REASONS[reason],
                              capture_orbit=onset if reason == REASON_CAPTURED else None,
                              omega_min=float(out_f[q, 0]), omega_max=float(out_f[q, 1]),
                              last_theta=lt, last_omega=ring_w[:m + 1].copy()))
    return res


def walk(table, theta0, omega0, max_orbits, detector=CaptureDetector(), keep=2000):
    """One walk (``walk_many`` with one initial state); returns a ``fastmap.WalkResult``."""
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    return walk_many(table, [theta0], [omega0], max_orbits, detector, keep, lanes=1)[0]


def trial_group(task):
    """Walks of a group of trials (module level, so that process pools and Dask run it).

    ``task`` = (table, master_seed, trial indices, max_orbits, detector, keep,
    omega_range, lanes).  Returns one dict per trial (``WalkResult`` fields plus
    ``trial``); a trial's result depends on (master_seed, index) only.
    """
    table, seed, trials, max_orbits, detector, keep, omega_range, lanes = task
    th0, om0 = initial_states(seed, trials, omega_range)
    out = []
    for i, r in zip(trials, walk_many(table, th0, om0, max_orbits, detector, keep, lanes)):
        d = asdict(r)
        d["trial"] = int(i)
        out.append(d)
    return out


def run_ensemble(table, n_trials, max_orbits, master_seed=0, *, detector=CaptureDetector(),
                 keep=2000, omega_range=(0.0, 970.0), executor=None, n_workers=None,
                 checkpoint_dir=None, group_size=32, lanes=8, progress=True, first_trial=0):
    """N independent walks of the published map from random initial conditions.

    The same protocol as ``fastmap.run_ensemble``: trial ``i`` draws (θ0, ω0) from
    ``ensemble.trial_rng(master_seed, i)`` (``fastmap.random_initial``: θ0 uniform in
    [0, π), ω0 uniform in ``omega_range``, units of n), so results depend on
    (master_seed, i) only — not on the executor, the workers, the grouping or the
    order — and the two ensembles with one seed start from the same states.

    Parameters
    ----------
    table : PublishedTable
    n_trials : int
        Trials (>= 0).
    max_orbits : int
        Orbits per trial at most (>= 1).
    master_seed : int
        Master seed (>= 0).
    detector, keep, lanes
        As in ``walk_many``.
    omega_range : (float, float)
        Range of the initial spin, units of n, inside the table.
    executor, n_workers, checkpoint_dir, group_size, progress
        As in ``fastmap.run_ensemble`` (``ensemble.run_tasks``).
    first_trial : int
        Run trials ``first_trial … first_trial + n_trials − 1`` (an ensemble extended
        in stages is the same as one run at once).

    Returns
    -------
    list of dict
        One ``WalkResult`` (as a dict, with ``trial``) per trial, in trial order.
    """
    from .run.ensemble import run_tasks
    table = _check_table(table)
    n_trials = check_n_orbits(n_trials, "n_trials", 0)
    max_orbits = check_n_orbits(max_orbits, "max_orbits", 1)
    master_seed = check_n_orbits(master_seed, "master_seed", 0)
    group_size = check_n_orbits(group_size, "group_size", 1)
    lanes = check_n_orbits(lanes, "lanes", 1)
    keep = check_n_orbits(keep, "keep", 4)
    detector = _check_detector(detector)
    if len(omega_range) != 2:
        raise ValueError(f"omega_range must be (lo, hi), got {omega_range!r}")
    lo = check_finite("omega_range[0]", omega_range[0])
    hi = check_finite("omega_range[1]", omega_range[1])
    if not table.omega_min <= lo <= hi <= table.omega_max:
        raise ValueError(f"omega_range {omega_range} must lie inside the table "
                         f"[{table.omega_min}, {table.omega_max}] n")
    first_trial = check_n_orbits(first_trial, "first_trial", 0)
    end = first_trial + n_trials
    groups = [list(range(g, min(g + group_size, end)))
              for g in range(first_trial, end, group_size)]
    tasks = [(table, master_seed, g, max_orbits, detector, keep, (lo, hi), lanes)
             for g in groups]
    job = {"kind": "published.run_ensemble", "kernel": KERNEL_VERSION, "table": table.key(),
           "seed": master_seed, "first_trial": first_trial, "max_orbits": max_orbits, "detector": detector.key(),
           "keep": keep, "omega_range": [lo, hi], "group_size": group_size}
    res = run_tasks(trial_group, tasks, executor=executor, n_workers=n_workers,
                    checkpoint_dir=checkpoint_dir,
                    job_key=job if checkpoint_dir is not None else None,
                    batch_size=1, desc=f"{n_trials} published walks", progress=progress)
    return [d for grp in res for d in grp]


# ----------------------------------------------------------------------------- statistics

def pack(results, keep):
    """Ensemble results (list of dicts from ``run_ensemble``) as arrays, shape (n,)
    per field; ``last_theta`` / ``last_omega`` padded with NaN to (n, keep + 1).
    ``capture_orbit`` is −1 for walks that were not captured."""
    n = len(results)
    out = {k: np.array([r[k] for r in results]) for k in
           ("trial", "theta0", "omega0", "theta", "omega", "n_orbits", "omega_min", "omega_max")}
    out["reason"] = np.array([r["reason"] for r in results])
    out["capture_orbit"] = np.array([-1 if r["capture_orbit"] is None else r["capture_orbit"]
                                     for r in results], dtype=np.int64)
    lt = np.full((n, keep + 1), np.nan)
    lw = np.full((n, keep + 1), np.nan)
    for i, r in enumerate(results):
        m = r["last_theta"].size
        lt[i, :m] = r["last_theta"]
        lw[i, :m] = r["last_omega"]
    out["last_theta"] = lt
    out["last_omega"] = lw
    return out


def summarize(packed, max_orbits, *, theta_concentration=0.5, low_end_max_n=100.0):
    """Capture statistics of a packed ensemble, the way ``notebooks/captures.py`` counts.

    Capture time = the orbit at which the quiet run began; quantiles (``inverted_cdf``)
    count uncaptured walks as later than ``max_orbits`` (a quantile among them is
    None).  Each captured end state is named by ``classify.classify`` from its last
    K states (``theta_concentration`` as in captures.py); one whose mean spin is below
    ``low_end_max_n`` is a low-end stall whatever the classifier says.

    Returns
    -------
    dict
        ``n_trials``, ``max_orbits``, fractions ``captured`` / ``left_table`` /
        ``max_orbits_reached``, ``capture_orbits_q25`` / ``q50`` / ``q90`` (orbits),
        ``regular_fraction`` (of all trials) and the other kinds, ``regular_median``
        (capture orbits of the regular ones), the ω range walked (units of n).
    """
    from . import classify
    reason = packed["reason"]
    cap = reason == "captured"
    onset = np.where(cap, packed["capture_orbit"], np.inf).astype(float)
    kinds = []
    for i in np.nonzero(cap)[0]:
        th, om = packed["last_theta"][i], packed["last_omega"][i]
        ok = np.isfinite(th)
        c = classify.classify(th[ok], om[ok], theta_concentration=theta_concentration)
        kinds.append("low_end" if float(np.mean(om[ok])) < low_end_max_n else c.kind)
    kinds = np.array(kinds, dtype=object)
    n = reason.size

    def q(x, p):
        if x.size == 0:
            return None
        v = float(np.quantile(x, p, method="inverted_cdf"))
        return v if math.isfinite(v) else None

    reg = onset[np.nonzero(cap)[0][kinds == "regular"]] if kinds.size else np.zeros(0)
    out = {"n_trials": int(n), "max_orbits": float(max_orbits),
           "fraction_captured": float(np.mean(cap)),
           "fraction_left_table": float(np.mean(reason == "left_table")),
           "fraction_max_orbits": float(np.mean(reason == "max_orbits")),
           "capture_orbits_q25": q(onset, 0.25), "capture_orbits_q50": q(onset, 0.5),
           "capture_orbits_q90": q(onset, 0.9),
           "regular_capture_orbits_median": q(reg, 0.5),
           "regular_capture_orbits_q90": q(reg, 0.9),
           "omega_min_n": float(np.min(packed["omega_min"])),
           "omega_max_n": float(np.max(packed["omega_max"])),
           "orbits_simulated": float(np.sum(packed["n_orbits"]))}
    for k in ("regular", "switching", "jumping", "chaotic", "low_end"):
        out[("unclassified" if k == "chaotic" else k) + "_fraction"] = \
            float(np.sum(kinds == k) / n) if n else 0.0
    out["end_spins_captured_n"] = [float(np.nanmean(packed["last_omega"][i]))
                                   for i in np.nonzero(cap)[0]]
    out["end_kinds_captured"] = [str(k) for k in kinds]
    return out


def main(argv=None):
    """Build (or load) the published table and run the captures ensemble on it.

    ``python -m hy51lib.published --stages 64 512 --max-orbits 2.5e8 --out published_ensemble``
    runs trials 0–63, writes ``<out>.npz`` (the packed per-walk results) and
    ``<out>.json`` (the summary), then extends the ensemble to trials 0–511 and
    rewrites both.
    The protocol defaults are those of ``notebooks/captures.py`` (master seed 2006,
    ω0 uniform in [0, 970] n, the published detector, K = 2000 last states).
    """
    import argparse
    import json
    from .run.store import to_jsonable
    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--stages", type=int, nargs="+", default=[64])
    ap.add_argument("--max-orbits", type=float, default=2.5e8)
    ap.add_argument("--seed", type=int, default=2006)
    ap.add_argument("--workers", type=int, default=0)
    ap.add_argument("--group-size", type=int, default=8)
    ap.add_argument("--keep", type=int, default=2000)
    ap.add_argument("--out", default="published_ensemble")
    ap.add_argument("--grid", type=float, nargs=5, default=None,
                    metavar=("OMEGA_LO", "OMEGA_HI", "N_OMEGA", "N_PHI", "RTOL"),
                    help="another grid than the published one (smoke tests)")
    args = ap.parse_args(argv)
    grid = PUBLISHED if args.grid is None else PublishedGrid(
        args.grid[0], args.grid[1], int(args.grid[2]), int(args.grid[3]), args.grid[4])
    from .run.ensemble import default_workers
    from .run.paths import cache_folder
    workers = args.workers or default_workers()
    t0 = time.perf_counter()
    table = load_or_build(grid, n_workers=workers)
    table_seconds = time.perf_counter() - t0
    det = CaptureDetector(band_n=2.0, rate_rad_per_day=1e-4, quiet_orbits=200_000)
    max_orbits = int(args.max_orbits)
    res, done, seconds, cpu = [], 0, 0.0, 0.0
    for stage in args.stages:
        if stage <= done:
            continue
        t0, c0 = time.perf_counter(), time.process_time()
        res += run_ensemble(table, stage - done, max_orbits, args.seed, detector=det,
                            keep=args.keep, omega_range=(0.0, 970.0), n_workers=workers,
                            group_size=args.group_size, first_trial=done,
                            checkpoint_dir=cache_folder("paper", "published-checkpoints"))
        seconds += time.perf_counter() - t0
        cpu += time.process_time() - c0
        done = stage
        packed = pack(res, args.keep)
        save_npz(f"{args.out}.npz", **packed)
        summ = summarize(packed, max_orbits)
        summ.update({"master_seed": args.seed, "table": str(table.path),
                     "table_info": table.info, "table_load_or_build_seconds": table_seconds,
                     "ensemble_seconds": seconds, "ensemble_cpu_seconds": cpu,
                     "workers": workers,
                     "ns_per_orbit_cpu": 1e9 * cpu / max(summ["orbits_simulated"], 1.0)})
        with open(f"{args.out}.json", "w") as fh:
            json.dump(to_jsonable(summ), fh, indent=1)
        print(json.dumps(to_jsonable({k: v for k, v in summ.items()
                                      if not k.startswith("end_")}), indent=1), flush=True)
    return summ


if __name__ == "__main__":
    # Run through the imported module, not ``__main__``: checkpoint keys name the task
    # functions by module, so ``python -m`` must resume what an import started.
    from hy51lib import published as _published
    _published.main()
