"""The published fast map: the authors' own table, interpolant and iteration, reproduced.

The paper's §2 captures were computed with a Julia notebook (``Asteroid_HY51.ipynb``,
github.com/agoldin/2006HY51).  This module is that computation in the library's
kernels, so that its statistics can be set beside those of ``maps.bspline`` /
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
error).  A ``PublishedTable`` is a fast map of kind ``"published"``: it is walked by
``fastmap.iterate`` / ``walk_many`` / ``run_ensemble`` (its kernels are
``core.published``'s), with the detector ``fastmap.capture_update`` (the same rule;
capture time is the orbit at which the quiet run began), so ensembles on it and on the
B-spline table with one master seed start from the same states.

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

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import planar
from .._memory import on_huge_pages
from .._validate import check_finite, check_n_orbits, check_tol
from ..body import HY51, check_body
from ..core.detector import phis_of
from ..core.dop853 import INTEGRATOR_VERSION, STATUS_OK, status_message
from ..core.published import (fitpack_replay, fitpack_walk, reciprocals, spline_eval,
                              spline_many)
from ..run.store import load_npz, save_npz, stable_hash
from . import cache
from .base import FastMap

__all__ = ["PublishedGrid", "PUBLISHED", "GRIDS", "PublishedTable", "build", "load_or_build",
           "table_path", "spline_eval", "FORMAT_VERSION", "KERNEL_VERSION"]

#: Bumped whenever the meaning or layout of a stored published table changes.
FORMAT_VERSION = 1
#: Bumped whenever a change can alter walks; part of ensemble checkpoint keys.
KERNEL_VERSION = 1

_MAX_STEPS = 20_000_000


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

#: The grid of each mode: the published one for the paper; for CI a coarse grid of the
#: same construction over the spins the CI walks reach (2 n by π/15, 1.1e4 orbits).
GRIDS = {"paper": PUBLISHED, "ci": PublishedGrid(-30.0, 1300.0, 666, 16, 1e-10)}


# ----------------------------------------------------------------------------- build

def _row_task(task):
    """dω and δφ of one ω row by direct integration (module level: any executor runs it).

    ``task`` = (w, phis, p, rtol).  Returns two arrays of shape (n_phi,).
    """
    from ..core.bspline import direct_many
    w, phis, p, rtol = task
    dw = np.empty(phis.size)
    dp = np.empty(phis.size)
    st = direct_many(np.full(phis.size, float(w)), phis, p, rtol, 0.0, dw, dp)
    if st != STATUS_OK:
        raise RuntimeError(f"published table row w={w} n: integration failed "
                           f"({status_message(st)})")
    return dw, dp


def _key(grid, body):
    # "hy51lib.published": the kind's fixed name in every cache key of its results
    return {"kind": "hy51lib.published", "format": FORMAT_VERSION, "body": body.key(),
            "grid": grid.key(), "integrator": INTEGRATOR_VERSION, "method": "taylor"}


def _check(grid, body):
    """(grid, body), validated: a ``PublishedGrid`` and a ``Body``."""
    if not isinstance(grid, PublishedGrid):
        raise ValueError(f"grid must be a PublishedGrid, got {type(grid).__name__}")
    return grid, check_body(body)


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
    from ..run.ensemble import default_workers, run_tasks
    grid, body = _check(grid, body)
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
        from ..run.paths import cache_folder
        cache_dir = cache_folder("paper", "published")
    return cache.table_file(cache_dir, "published", _key(grid, body))


def _read(path):
    """(PublishedTable, the key stored with it) of a cache file."""
    from ..body import Body
    data = load_npz(path)
    meta = json.loads(str(data["meta"]))
    key = meta["key"]
    # files written before the grid and body were stored name them in their key only
    grid = PublishedGrid(**meta.get("grid", key["grid"]))
    body = Body.from_dict(meta.get("body", key["body"]))
    return (PublishedTable(grid, body, data["dw"], data["dphi"], info=meta["info"], path=path),
            key)


def _write(t, path):
    save_npz(path, dw=t.dw, dphi=t.dphi,
             meta=np.array(json.dumps({"key": _key(t.grid, t.body), "grid": t.grid.key(),
                                       "body": t.body.as_dict(), "info": t.info})))


def load_or_build(grid=PUBLISHED, body=HY51, *, cache_dir=None, n_workers=None,
                  executor=None, progress=True, verbose=True):
    """The published table from the cache, or built by direct integration and cached.

    The file is named by a hash of the grid, body, integrator version and format, and
    verified by its checksum on load (an unusable file is rebuilt with a warning;
    ``maps.cache``).

    Returns
    -------
    PublishedTable
    """
    grid, body = _check(grid, body)
    t = cache.load_or_build(
        table_path(grid, body, cache_dir), _key(grid, body), _read,
        lambda ck: build(grid, body, n_workers=n_workers, executor=executor, checkpoint_dir=ck,
                         progress=progress),
        _write, what="published", describe=f"{grid.n_points} orbits", verbose=verbose)
    t.body = body        # the stored key is this body's; a file may lack its labels
    return t


# ----------------------------------------------------------------------------- the table

class PublishedTable(FastMap):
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
        self.grid, self.body = _check(grid, body)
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
            cc = on_huge_pages(np.empty(2 * c_dw.size))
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
        """(cc, tx, ty, rx, ry, nky1, 1/h_ω, 1/h_φ): what the walker's step reads.

        ``cc`` has shape (2 (n_omega)(n_phi),): the FITPACK coefficients of dω and δφ
        interleaved (coefficient ``(i, j)`` of function ``f`` at ``2 (i nky1 + j) + f``);
        ``tx``, ``ty`` the knots, ``rx``, ``ry`` their ``reciprocals``.
        """
        return self._fit()["args"]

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
        spline_many(*self.kernel_args, np.ascontiguousarray(w.ravel()),
                     np.ascontiguousarray(ph.ravel()), dw, dp)
        if shape == ():
            return float(dw[0]), float(dp[0])
        return dw.reshape(shape), dp.reshape(shape)

    # -- the fast-map protocol (``maps.base.FastMap``) --
    kind = "published"
    walker = staticmethod(fitpack_walk)
    replayer = staticmethod(fitpack_replay)

    def start_phases(self, theta0, omega0):
        """φ0 = (θ0 + π ω0) mod π from the raw θ0, as the notebook forms
        ``mod(θ + ω T/2, π)`` (no reduction of θ0 first)."""
        return phis_of(np.ascontiguousarray(theta0, dtype=np.float64),
                       np.ascontiguousarray(omega0, dtype=np.float64))

    def ensemble_key(self):
        return {"kind": "published.run_ensemble", "kernel": KERNEL_VERSION,
                "table": self.key()}

    def __repr__(self):
        g = self.grid
        return (f"PublishedTable({self.body.name or 'body'}: [{g.omega_lo:g}, {g.omega_hi:g}] n "
                f"x {g.n_omega} nodes, phi [0, pi] x {g.n_phi} nodes; rtol={g.rtol:g})")

    # Pickling: a cached table travels as its path (a worker process loads it once).
    def __reduce__(self):
        if self.path is not None and Path(self.path).exists():
            return (cache.process_cached, (str(self.path), _read))
        return (PublishedTable, (self.grid, self.body, self.dw, self.dphi, self.info, None))


# ----------------------------------------------------------------------------- command line

def main(argv=None):
    """Build (or load) the published table: ``python -m hy51lib.maps.published [--workers N]``.

    The build is checkpointed, so this resumes one that an import started (or an
    interrupted run).  The ensembles on the table are run by the captures study
    (``studies.captures``, ``map_kinds``) through ``fastmap.run_ensemble``.
    """
    import argparse
    from ..run.ensemble import default_workers
    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--workers", type=int, default=0, help="0: all cores")
    args = ap.parse_args(argv)
    t = load_or_build(n_workers=args.workers or default_workers())
    print(t)
    return t


if __name__ == "__main__":
    # Run through the imported module, not ``__main__``: checkpoint keys name the task
    # functions by module, so ``python -m`` must resume what an import started.
    from hy51lib.maps import published as _published
    _published.main()
