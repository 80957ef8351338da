"""The impulse tables of the fast tuple map: dω and δφ on a (ω_ap, φ) grid.

One orbit, aphelion to aphelion, is replaced by two smooth functions of the aphelion
spin ``w = ω_ap / n`` and of the *free perihelion phase*

    φ = (θ_ap + π w) mod π                      (the phase free rotation would give),

tabulated once by direct integration (docs/physics.md, "the fast map"):

    dω(w, φ) = w(+T/2) − w(−T/2)                                  [units of n]
    δφ(w, φ) = θ(+T/2) − θ(−T/2) − π (w(−T/2) + w(+T/2))          [rad]

each value one call of ``planar.one_orbit`` from θ(−T/2) = φ − π w.  Both are
π-periodic in φ (θ and θ + π are the same orientation) and smooth: θ is integrated
unwrapped, so δφ is the small non-free part of the rotation and never jumps by π.
(``π (w + w')`` rather than ``2π w`` is subtracted so that δφ stays small where the
impulse is large; the map adds it back exactly.)

Grid
----
A table is one or more *bands*, each a uniform grid in ``w`` (step ``h``) times a
uniform periodic grid of ``n_phi`` phases ``φ_j = j π / n_phi``.  Bands differ in
resolution because dω changes character along ω (measured, 2006 HY51, σ = 0.2):

* |w| ≲ 20 n: rotation no longer averages the weak torque near aphelion; dω has
  structure on 0.1 n scales in w (cubic-spline error 3e-4 n at h = 0.1 n, 1e-5 n at
  0.04 n) and needs ~100 phases;
* 20–450 n, the chaotic bulk: dω up to ≈ 96 n, harmonics of 2φ decaying by ~2 per
  order (64 phases: 4e-4 n), a ≈ 1 n ripple in w of amplitude up to 6e-2 n (h = 0.125 n:
  ≤ 2e-4 n).  On top sits structure no grid resolves: the torque just before the
  final aphelion depends on the final angle, which sweeps ~10² turns as φ varies at
  low spin, leaving ~1e-4 n wiggles on 0.01 rad scales — an error floor of ~2e-4 n;
* ≳ 450 n: nearly a pure sin 2φ (harmonic 2 is 1e-5 of it at 1000 n) with the ≈ 1 n
  ripple (the weak torque near aphelion shifts the perihelion phase by ~ c/w cos 2θ_ap;
  amplitude 2e-4 n at 800 n, 4e-5 n at 964 n), which a step coarser than ≈ 0.3 n
  aliases (h = 0.25 n: 3e-6 n at 800 n).

Adjacent bands overlap; inside the overlap the two interpolants are blended with a
quintic smoothstep weight, so the table is C² in both variables everywhere.  The
mode grids (``GRIDS``) follow these one-dimensional convergence measurements; the
notebook ``notebooks/captures.py`` checks the result (error at random off-grid points
and capture statistics against coarser subsampled grids).

Note that the interpolated map preserves area only approximately (``map_jacobian_det``):
values accurate to 1e-4 n do not make derivatives accurate where the map shears
strongly (low spin), and the exact map's det J = 1 is what forbids chaotic orbits
from entering islands.

Interpolant
-----------
Tensor-product cubic B-splines (C², O(h⁴)): periodic in φ, not-a-knot at the ends of
each band in ``w``.  The *prefilter* (solving for B-spline coefficients, an FFT in φ
and a banded solve in ``w``) runs once when the table is loaded; the *evaluation*
(16 coefficients per function, both functions interleaved) is a jitted kernel used
by ``hy51lib.fastmap`` inside its loops.  Outside ``[omega_min, omega_max]`` the
table is undefined: ``evaluate`` returns NaN and the map stops (``left_table``).

Cache
-----
``load_or_build`` keys the file by a hash of everything that changes its values
(body, grid, tolerances, ``core.dop853.INTEGRATOR_VERSION``, format version), writes
atomically with a checksum, verifies it on load (a corrupt file is rebuilt with a
warning) and checkpoints finished rows while building, so an interrupted build
resumes where it stopped.
"""
from __future__ import annotations

import json
import math
import shutil
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import planar
from ._validate import check_body, check_finite, check_tol
from .body import HY51, Body
from .core.dop853 import INTEGRATOR_VERSION, STATUS_OK, status_message
from .run.paths import relative
from .run.store import load_npz, save_npz, stable_hash
from .core.spline import HEADER, coefficients, direct_many, eval_many, eval_packed, fill_row
from ._memory import on_huge_pages
from .core.tuplemap import (KERNEL_VERSION as _WALK_KERNEL, REASONS, reduce_thetas, replay,
                            run_lanes)

__all__ = ["Band", "GridSpec", "Table", "GRIDS", "load_or_build", "build", "table_path",
           "direct", "fidelity", "map_jacobian_det", "eval_packed", "TABLE_FORMAT_VERSION",
           "HEADER"]

#: Bumped whenever the meaning or layout of a stored table changes.
TABLE_FORMAT_VERSION = 1

_MAX_STEPS = 20_000_000


# ----------------------------------------------------------------------------- grid

@dataclass(frozen=True)
class Band:
    """A uniform (w, φ) grid: ``w`` from ``omega_lo`` to ``omega_hi`` (units of n,
    inclusive) in steps ``step``; ``n_phi`` phases ``j π / n_phi``, j = 0 … n_phi − 1."""

    omega_lo: float
    omega_hi: float
    step: float
    n_phi: int

    def __post_init__(self):
        lo = check_finite("omega_lo", self.omega_lo)
        hi = check_finite("omega_hi", self.omega_hi)
        h = check_finite("step", self.step)
        if not h > 0:
            raise ValueError(f"step must be > 0, got {h!r}")
        n = (hi - lo) / h
        if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 4:
            raise ValueError(f"(omega_hi - omega_lo) / step must be an integer >= 4, got {n!r}")
        if int(self.n_phi) != self.n_phi or self.n_phi < 4:
            raise ValueError(f"n_phi must be an integer >= 4, got {self.n_phi!r}")
        object.__setattr__(self, "omega_lo", lo)
        object.__setattr__(self, "omega_hi", hi)
        object.__setattr__(self, "step", h)
        object.__setattr__(self, "n_phi", int(self.n_phi))

    @property
    def n_omega(self) -> int:
        return int(round((self.omega_hi - self.omega_lo) / self.step)) + 1

    def omegas(self) -> np.ndarray:
        return self.omega_lo + self.step * np.arange(self.n_omega)

    def phis(self) -> np.ndarray:
        return math.pi * np.arange(self.n_phi) / self.n_phi

    @property
    def n_points(self) -> int:
        return self.n_omega * self.n_phi

    def key(self):
        return [self.omega_lo, self.omega_hi, self.step, self.n_phi]


@dataclass(frozen=True)
class GridSpec:
    """Bands (increasing, overlapping by >= 8 steps of the coarser one) and tolerances."""

    bands: tuple
    rtol: float = 1e-12
    atol: float = 1e-12

    def __post_init__(self):
        bands = tuple(b if isinstance(b, Band) else Band(*b) for b in self.bands)
        if not bands:
            raise ValueError("a GridSpec needs at least one band")
        for a, b in zip(bands[:-1], bands[1:]):
            h = max(a.step, b.step)
            if not (a.omega_lo < b.omega_lo and a.omega_hi < b.omega_hi):
                raise ValueError("bands must increase in omega")
            if a.omega_hi - b.omega_lo < 8 * h - 1e-9:
                raise ValueError(f"bands {a} and {b} must overlap by >= 8 steps ({8 * h} n)")
        object.__setattr__(self, "bands", bands)
        rtol, atol = check_tol(self.rtol, self.atol)
        object.__setattr__(self, "rtol", rtol)
        object.__setattr__(self, "atol", atol)

    @property
    def omega_min(self):
        return self.bands[0].omega_lo

    @property
    def omega_max(self):
        return self.bands[-1].omega_hi

    @property
    def n_points(self):
        return sum(b.n_points for b in self.bands)

    def blend_zones(self):
        """(a, b) of each overlap where band k hands over to band k + 1 (2 steps inside)."""
        out = []
        for a, b in zip(self.bands[:-1], self.bands[1:]):
            h = max(a.step, b.step)
            out.append((b.omega_lo + 2 * h, a.omega_hi - 2 * h))
        return out

    def key(self):
        return {"bands": [b.key() for b in self.bands], "rtol": self.rtol, "atol": self.atol}

    def _per_band(self, k_omega, k_phi):
        """(ω factors, φ factors), one per band, from an int or one int per band."""
        nb = len(self.bands)
        ko = (k_omega,) * nb if np.ndim(k_omega) == 0 else tuple(k_omega)
        kp = (k_phi,) * nb if np.ndim(k_phi) == 0 else tuple(k_phi)
        if len(ko) != nb or len(kp) != nb:
            raise ValueError(f"give one factor per band ({nb})")
        return ko, kp

    def subsample(self, k_omega=1, k_phi=1):
        """The grid made of every ``k_omega``-th ``w`` and ``k_phi``-th φ node of each band
        (an int, or one int per band)."""
        ko, kp = self._per_band(k_omega, k_phi)
        bands = []
        for b, a, c in zip(self.bands, ko, kp):
            a, c = int(a), int(c)
            if a < 1 or c < 1 or b.n_phi % c:
                raise ValueError(f"k_phi={c} must divide n_phi={b.n_phi} (k >= 1)")
            n = (b.n_omega - 1) // a
            bands.append(Band(b.omega_lo, b.omega_lo + n * a * b.step, a * b.step,
                              b.n_phi // c))
        return GridSpec(tuple(bands), self.rtol, self.atol)

    def refine(self, k_omega=2, k_phi=1):
        """The grid with ``k_omega`` times more ``w`` steps and ``k_phi`` times more
        phases in each band (ints, or one int per band), the same ends: every node of
        this grid is a node of the finer one, bit for bit when the factors are powers
        of two (``build(..., reuse=)`` then integrates only the new rows)."""
        ko, kp = self._per_band(k_omega, k_phi)
        if any(int(k) != k or k < 1 for k in ko + kp):
            raise ValueError(f"refinement factors must be integers >= 1, got {ko}, {kp}")
        bands = tuple(Band(b.omega_lo, b.omega_hi, b.step / int(a), b.n_phi * int(c))
                      for b, a, c in zip(self.bands, ko, kp))
        return GridSpec(bands, self.rtol, self.atol)


#: The grids of the two modes (units of n; chosen by the convergence study of
#: ``notebooks/captures.py``, see the module notes):
#:
#: ``paper`` — retrograde margin [−100, −1] n (0.25 n × 32 φ); the slow end [−5, 20] n,
#: where the torque near aphelion is no longer averaged by fast rotation and dω has
#: structure on 0.1 n scales (0.025 n × 128 φ); the chaotic bulk [16, 470] n, rich in
#: φ harmonics (0.125 n × 64 φ); and the high-spin range [450, 1500] n, nearly
#: sinusoidal in φ but with the ≈ 1 n ripple in ω (0.25 n × 32 φ).  Tolerance 1e-12.
#: ``ci`` — the same bands at 4–8 times coarser steps and 1e-10: a smoke-test table.
GRIDS = {
    "paper": GridSpec((Band(-100.0, -1.0, 0.25, 32), Band(-5.0, 20.0, 0.025, 128),
                       Band(16.0, 470.0, 0.125, 64), Band(450.0, 1500.0, 0.25, 32)),
                      rtol=1e-12, atol=1e-12),
    "ci": GridSpec((Band(-30.0, -1.0, 0.5, 16), Band(-5.0, 20.0, 0.1, 48),
                    Band(16.0, 470.0, 0.5, 32), Band(450.0, 1300.0, 1.0, 12)),
                   rtol=1e-10, atol=1e-10),
}


# ----------------------------------------------------------------------------- kernels


# ----------------------------------------------------------------------------- prefilter


# ----------------------------------------------------------------------------- table

class Table:
    """Tabulated dω and δφ with their spline coefficients.

    Build with ``load_or_build`` (cached) or ``build``; ``Table(spec, body, values)``
    wraps values computed elsewhere (``values`` = list of (dω, δφ) arrays of shape
    (n_omega, n_phi), one pair per band).

    Attributes
    ----------
    spec : GridSpec
    body : Body
    values : list of (ndarray, ndarray)
    omega_min, omega_max : float
        The tabulated range of ``w`` (units of n); outside it nothing is defined.
    path : Path or None
        The cache file it came from.
    build_seconds : float or None
        Wall time of the build (None when loaded from the cache).
    """

    def __init__(self, spec: GridSpec, body: Body, values, path=None, build_seconds=None,
                 info=None):
        self.spec = spec
        self.body = body
        self.values = [(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
                       for a, b in values]
        if len(self.values) != len(spec.bands):
            raise ValueError("one (dw, dphi) pair per band is required")
        for (a, b), band in zip(self.values, spec.bands):
            if a.shape != (band.n_omega, band.n_phi) or b.shape != a.shape:
                raise ValueError(f"values of band {band} must have shape "
                                 f"{(band.n_omega, band.n_phi)}, got {a.shape}")
            if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
                raise ValueError("table values must be finite")
        self.path = None if path is None else Path(path)
        self.build_seconds = build_seconds
        self.info = dict(info or {})
        self.omega_min = float(spec.omega_min)
        self.omega_max = float(spec.omega_max)
        nb = len(spec.bands)
        header = np.zeros(1 + HEADER * nb)
        header[0] = nb
        zones = spec.blend_zones() + [(np.inf, np.inf)]
        blocks, off = [], header.size
        for b, ((a, d), band) in enumerate(zip(self.values, spec.bands)):
            c = coefficients(a, d).ravel()
            za, zb = zones[b]
            h = 1 + HEADER * b
            header[h:h + 10] = [band.omega_lo, 1.0 / band.step, band.n_phi / math.pi,
                                band.n_omega, band.n_phi, off, 2 * (band.n_phi + 3), za, zb,
                                0.0 if not np.isfinite(za) else 1.0 / (zb - za)]
            blocks.append(c)
            off += c.size
        # on huge pages: the walkers look up a new cell of it every orbit (see _memory)
        self.packed = on_huge_pages(np.concatenate([header] + blocks))
        # The integer header entries as integers, for kernels that index with them:
        # ipacked[h + 3] = n_w − 2, [h + 4] = n_phi, [h + 5] = offset, [h + 6] = row.
        self.ipacked = np.zeros(header.size, dtype=np.int64)
        for b in range(nb):
            h = 1 + HEADER * b
            self.ipacked[h + 3] = int(header[h + 3]) - 2
            for q in (4, 5, 6):
                self.ipacked[h + q] = int(header[h + q])
        self._key = None

    @property
    def kernel_args(self):
        """``(packed, ipacked, omega_min, omega_max)`` for the jitted kernels."""
        return self.packed, self.ipacked, self.omega_min, self.omega_max

    def key(self):
        """What identifies the values (for cache keys of results computed from the table)."""
        if self._key is None:
            self._key = {"kind": "hy51lib.tables", "format": TABLE_FORMAT_VERSION,
                         "body": self.body.key(), "spec": self.spec.key(),
                         "integrator": self.info.get("integrator", INTEGRATOR_VERSION),
                         "values": stable_hash([np.concatenate([a.ravel(), b.ravel()])
                                                for a, b in self.values])}
        return self._key

    def evaluate(self, omega, phi):
        """Interpolated (dω [units of n], δφ [rad]) at aphelion spin ``omega`` (units of n)
        and free perihelion phase ``phi`` (rad, any value: reduced mod π).

        NaN outside ``[omega_min, omega_max]`` (never extrapolated).  Broadcasts.
        """
        w, ph = np.broadcast_arrays(np.asarray(omega, dtype=np.float64),
                                    np.asarray(phi, dtype=np.float64))
        shape = w.shape
        ws = np.ascontiguousarray(w.ravel())
        ps = np.ascontiguousarray(ph.ravel())
        dw = np.empty(ws.size)
        dp = np.empty(ws.size)
        eval_many(self.packed, self.omega_min, self.omega_max, ws, ps, dw, dp)
        if shape == ():
            return float(dw[0]), float(dp[0])
        return dw.reshape(shape), dp.reshape(shape)

    @classmethod
    def from_function(cls, spec: GridSpec, f, body: Body = HY51):
        """A table of values given by a function instead of integrations (analytic
        test maps, other models).

        Parameters
        ----------
        spec : GridSpec
        f : callable
            ``f(W, PH) -> (dω, δφ)`` on the node arrays of one band, shape
            (n_omega, n_phi): W in units of n, PH in rad; dω in units of n, δφ in rad.
        body : Body
            The body the table is said to belong to.
        """
        vals = []
        for b in spec.bands:
            W, PH = np.meshgrid(b.omegas(), b.phis(), indexing="ij")
            vals.append(f(W, PH))
        return cls(spec, body, vals)

    def subsample(self, k_omega=1, k_phi=1):
        """A coarser table made of every ``k_omega``-th w and ``k_phi``-th φ node (ints, or
        one int per band; no new integration: for convergence studies)."""
        spec = self.spec.subsample(k_omega, k_phi)
        vals = []
        for (a, b), old, new in zip(self.values, self.spec.bands, spec.bands):
            ko = int(round(new.step / old.step))
            kp = old.n_phi // new.n_phi
            m = (new.n_omega - 1) * ko + 1
            vals.append((a[:m:ko, ::kp], b[:m:ko, ::kp]))
        return Table(spec, self.body, vals, info=self.info)

    # -- the fast-map protocol: what fastmap.iterate / walk_many / run_ensemble call --
    #: Which fast map this is (``load_or_build(kind=...)``).
    kind = "bspline"
    #: Stop reasons of its walks, by code.
    reasons = REASONS

    def walk_kernel(self, theta0, omega0, max_orbits, band, rate, quiet, lanes, keep, snap,
                    out_i, out_f):
        """Run ``core.tuplemap.run_lanes`` on validated arrays (see ``fastmap.walk_many``)."""
        tab, itab, wmin, wmax = self.kernel_args
        empty = np.empty(0)
        run_lanes(tab, itab, wmin, wmax, reduce_thetas(theta0), omega0, max_orbits, band, rate,
                  quiet, lanes, keep, snap, out_i, out_f, 0, 1, empty, empty)

    def record_kernel(self, theta0, omega0, n_orbits, start, stride, rec_ph, rec_w):
        """Record φ, ω of states ``start + j·stride`` of one walk with the walkers' own
        loop (detector off).  Returns (states recorded, orbits run, reason code)."""
        tab, itab, wmin, wmax = self.kernel_args
        snap = np.zeros((1, 3))
        out_i = np.zeros((1, 3), dtype=np.int64)
        out_f = np.zeros((1, 4))
        m = run_lanes(tab, itab, wmin, wmax, reduce_thetas([theta0]), np.array([omega0]),
                      n_orbits, np.inf, 0.0, n_orbits + 1, 1, n_orbits + 1, snap, out_i, out_f,
                      start, stride, rec_ph, rec_w)
        return m, int(out_i[0, 0]), int(out_i[0, 1])

    def replay_kernel(self, phi, w, n, ring_ph, ring_w, ring_dth):
        """``core.tuplemap.replay``: the last orbits of a walk from its snapshot."""
        return replay(self.packed, phi, w, n, ring_ph, ring_w, ring_dth)

    def ensemble_key(self):
        """What of this map enters an ensemble's checkpoint key."""
        return {"kind": "fastmap.run_ensemble", "kernel": _WALK_KERNEL, "table": self.key()}

    def __repr__(self):
        bands = ", ".join(f"[{b.omega_lo:g}, {b.omega_hi:g}] n step {b.step:g} x {b.n_phi} φ"
                          for b in self.spec.bands)
        return f"Table({self.body.name or 'body'}: {bands}; rtol={self.spec.rtol:g})"

    # Pickling: a table that lives in a cache file travels as its path (workers load
    # it once per process); otherwise as its values.
    def __reduce__(self):
        if self.path is not None and self.path.exists():
            return (_load_cached, (str(self.path),))
        return (Table, (self.spec, self.body, self.values, None, self.build_seconds,
                        self.info))


_PROCESS_TABLES = {}


def _load_cached(path):
    t = _PROCESS_TABLES.get(path)
    if t is None:
        t = _read(Path(path))
        _PROCESS_TABLES[path] = t
    return t


# ----------------------------------------------------------------------------- build

def _table_key(spec, body):
    return {"kind": "hy51lib.tables", "format": TABLE_FORMAT_VERSION, "body": body.key(),
            "spec": spec.key(), "integrator": INTEGRATOR_VERSION}


def table_path(spec_or_mode="paper", body=HY51, cache_dir=None) -> Path:
    """The cache file of a table (``.cache/<mode>/tables/`` by default)."""
    spec, mode = _resolve(spec_or_mode)
    if cache_dir is None:
        from .run.paths import cache_folder
        cache_dir = cache_folder(mode, "tables")
    return Path(cache_dir) / f"table-{stable_hash(_table_key(spec, body))}.npz"


def _resolve(spec_or_mode):
    if isinstance(spec_or_mode, GridSpec):
        return spec_or_mode, "paper"
    if spec_or_mode not in GRIDS:
        raise ValueError(f"mode must be one of {tuple(GRIDS)} or a GridSpec, got {spec_or_mode!r}")
    return GRIDS[spec_or_mode], spec_or_mode


def row_task(task):
    """One table row by direct integration (module level: runs in any executor)."""
    w, n_phi, p, rtol, atol = task
    dw = np.empty(n_phi)
    dp = np.empty(n_phi)
    st = fill_row(float(w), int(n_phi), p, rtol, atol, dw, dp)
    if st != STATUS_OK:
        raise RuntimeError(f"table row w={w} n: integration failed ({status_message(st)})")
    return dw, dp


def _reusable_rows(table, spec, body):
    """``{(band index, row index of spec): (dω, δφ)}`` of the rows of ``spec`` that
    ``table`` already holds: the same body, tolerances and integrator, a band with the
    same phases, and a node whose ``w`` is bit for bit the new row's (so the copied
    row is exactly what integrating it again would give)."""
    if not isinstance(table, Table):
        raise ValueError(f"reuse must be a hy51lib.tables.Table, got {type(table).__name__}")
    same = (table.body.key() == body.key() and table.spec.rtol == spec.rtol
            and table.spec.atol == spec.atol
            and table.info.get("integrator", INTEGRATOR_VERSION) == INTEGRATOR_VERSION)
    if not same:
        raise ValueError("reuse: the table's body, tolerances or integrator differ from "
                         "the grid's, so none of its rows can be reused")
    out = {}
    for bi, band in enumerate(spec.bands):
        w = band.omegas()
        for (dw, dp), old in zip(table.values, table.spec.bands):
            if old.n_phi != band.n_phi:
                continue
            i = np.rint((w - old.omega_lo) / old.step).astype(np.int64)
            ok = (i >= 0) & (i < old.n_omega)
            ok[ok] &= old.omega_lo + old.step * i[ok] == w[ok]
            for ri in np.nonzero(ok)[0]:
                out.setdefault((bi, int(ri)), (dw[i[ri]], dp[i[ri]]))
    return out


def build(spec_or_mode="paper", body=HY51, *, n_workers=None, executor=None,
          checkpoint_dir=None, progress=True, reuse=None):
    """Tabulate by direct integration (no caching of the result; see ``load_or_build``).

    Parameters
    ----------
    spec_or_mode : GridSpec or {"paper", "ci"}
    body : Body
    n_workers : int, optional
        Threads (default: all cores).  ``executor``: any concurrent.futures Executor.
    checkpoint_dir : path, optional
        Finished rows are saved there in batches, so an interrupted build resumes.
    progress : bool
        Progress bar.
    reuse : Table, optional
        A table of the same body and tolerances whose rows (same ``w`` bit for bit, same
        phases) are copied instead of integrated again: a grid refined from it
        (``GridSpec.refine``) integrates only its new rows.  The values, and so the
        table's key, are those of a build without it (checked by
        ``test_refined_build_reuses_rows`` in ``tests/test_tables.py``).

    Returns
    -------
    Table
    """
    from .run.ensemble import default_workers, run_tasks
    spec, _ = _resolve(spec_or_mode)
    body = check_body(body)
    p = planar.kernel_params(body)
    known = {} if reuse is None else _reusable_rows(reuse, spec, body)
    tasks, where = [], []
    for bi, band in enumerate(spec.bands):
        for ri, w in enumerate(band.omegas()):
            if (bi, ri) not in known:
                tasks.append((float(w), band.n_phi, p, spec.rtol, spec.atol))
                where.append((bi, ri))
    # ~256 batches whatever the number of workers (the checkpoint folder depends on the
    # batch size), so that an interrupted build loses little and resumes anywhere.
    workers = int(n_workers) if n_workers else default_workers()
    batch = max(1, len(tasks) // 256)
    t0 = time.perf_counter()
    job = _table_key(spec, body)
    if known:   # the batches are of the remaining rows: another checkpoint job
        job = {**job, "reuse": reuse.key()["values"]}
    res = run_tasks(row_task, tasks, executor=executor, n_workers=workers,
                    checkpoint_dir=checkpoint_dir,
                    job_key=None if checkpoint_dir is None else job,
                    batch_size=batch, desc=f"table {len(tasks)} rows", progress=progress)
    seconds = time.perf_counter() - t0
    vals = [(np.empty((b.n_omega, b.n_phi)), np.empty((b.n_omega, b.n_phi))) for b in spec.bands]
    for (bi, ri), (dw, dp) in list(zip(where, res)) + list(known.items()):
        vals[bi][0][ri] = dw
        vals[bi][1][ri] = dp
    n_new = sum(spec.bands[bi].n_phi for bi, _ in where)
    info = {"integrator": INTEGRATOR_VERSION, "build_seconds": seconds, "workers": workers,
            "n_orbits": n_new, "n_orbits_reused": spec.n_points - n_new,
            "ms_per_orbit_core": 1e3 * seconds * workers / max(n_new, 1)}
    return Table(spec, body, vals, build_seconds=seconds, info=info)


def _write(table, path):
    arrays = {}
    for k, (a, b) in enumerate(table.values):
        arrays[f"dw_{k}"] = a
        arrays[f"dphi_{k}"] = b
    arrays["meta"] = np.array(json.dumps({"key": _table_key(table.spec, table.body),
                                          "spec": table.spec.key(),
                                          "body": table.body.key(),
                                          "name": table.body.name, "info": table.info}))
    save_npz(path, **arrays)


def _read(path):
    data = load_npz(path)
    meta = json.loads(str(data["meta"]))
    s = meta["spec"]
    spec = GridSpec(tuple(Band(*b) for b in s["bands"]), s["rtol"], s["atol"])
    bk = meta["body"]
    body = Body(e=bk["e"], period=bk["period"], sigma=bk["sigma"],
                moments=None if bk["moments"] is None else tuple(bk["moments"]),
                name=meta.get("name", ""))
    vals = [(data[f"dw_{k}"], data[f"dphi_{k}"]) for k in range(len(spec.bands))]
    return Table(spec, body, vals, path=path, info=meta.get("info"))


#: The kinds of fast map ``load_or_build`` makes, all walked by ``fastmap``: our banded
#: φ-periodic B-spline table, the area-preserving map of ``hy51lib.symplectic`` and the
#: authors' published table (``hy51lib.published``).
KINDS = ("bspline", "symplectic", "published")


def load_or_build(body=HY51, mode="paper", *, kind="bspline", spec=None, cache_dir=None,
                  n_workers=None, executor=None, progress=True, verbose=True, seam=800.0,
                  reuse=None):
    """The fast map of a mode, from the cache or built (and cached) by direct integration.

    Parameters
    ----------
    body : Body
        Orbit and shape (default 2006 HY51, σ = 0.2).
    mode : {"paper", "ci"}
        Which grid (``GRIDS[mode]``; ``published.GRIDS[mode]`` for ``kind="published"``)
        and which cache folder (``.cache/<mode>/tables``, ``.../published``).
    kind : {"bspline", "symplectic", "published"}
        ``"bspline"``: our banded, φ-periodic bicubic B-spline ``Table`` (the default).
        ``"symplectic"``: ``symplectic.SymplecticMap`` fitted to that table's samples
        (area-preserving above ``seam``; no further integration).  ``"published"``: the
        authors' table and FITPACK interpolant (``published.PublishedTable``).  Every
        kind walks through ``fastmap.iterate`` / ``walk_many`` / ``run_ensemble``.
    spec : GridSpec or published.PublishedGrid, optional
        A grid other than the mode's (cached in the mode's folder under its own hash).
    cache_dir : path, optional
        Instead of the mode's folder.
    n_workers, executor, progress
        As in ``build``.
    seam : float
        ``kind="symplectic"`` only: the spin (units of n) from which on steps are
        area-preserving (``symplectic.SymplecticMap.from_table``).
    reuse : Table, optional
        Rows to copy instead of integrating when the table is built (``build``): a
        refined grid (``GridSpec.refine``) of a cached table costs only its new rows.

    Returns
    -------
    Table, SymplecticMap or PublishedTable
        ``table.evaluate(omega, phi)`` → (dω in units of n, δφ in rad).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if mode not in GRIDS:
        raise ValueError(f"mode must be one of {tuple(GRIDS)}, got {mode!r}")
    if kind == "published":
        from . import published
        grid = published.GRIDS[mode] if spec is None else spec
        if cache_dir is None:
            from .run.paths import cache_folder
            cache_dir = cache_folder(mode, "published")
        return published.load_or_build(grid, body, cache_dir=cache_dir, n_workers=n_workers,
                                       executor=executor, progress=progress, verbose=verbose)
    if kind == "symplectic":
        from . import symplectic
        seam = check_finite("seam", seam)
        base = load_or_build(body, mode, spec=spec, cache_dir=cache_dir, n_workers=n_workers,
                             executor=executor, progress=progress, verbose=verbose,
                             reuse=reuse)
        return symplectic.build(base, seam)
    spec = GRIDS[mode] if spec is None else spec
    if not isinstance(spec, GridSpec):
        raise ValueError("spec must be a GridSpec")
    body = check_body(body)
    if cache_dir is None:
        from .run.paths import cache_folder
        cache_dir = cache_folder(mode, "tables")
    cache_dir = Path(cache_dir)
    path = cache_dir / f"table-{stable_hash(_table_key(spec, body))}.npz"
    if path.exists():
        try:
            t = _read(path)
            if _table_key(t.spec, t.body) != _table_key(spec, body):
                raise ValueError("stored key differs from the requested one")
            if verbose:
                print(f"[tables] loaded {relative(path)}")
            return t
        except Exception as exc:  # corrupt, truncated or foreign: rebuild
            warnings.warn(f"table cache {path} unusable ({exc}); rebuilding")
            path.unlink(missing_ok=True)
    ck = cache_dir / f"partial-{path.stem}"
    if verbose:
        got = "" if reuse is None else " (the rows the reused table holds are copied)"
        print(f"[tables] building {spec.n_points} orbits{got} -> {relative(path)}")
    t = build(spec, body, n_workers=n_workers, executor=executor, checkpoint_dir=ck,
              progress=progress, reuse=reuse)
    _write(t, path)
    shutil.rmtree(ck, ignore_errors=True)
    t.path = path
    return t


# ----------------------------------------------------------------------------- fidelity

def direct(omega, phi, body=HY51, rtol=1e-12, atol=1e-12, n_workers=None):
    """dω and δφ at arbitrary points by fresh direct integration (threads, nogil).

    Returns
    -------
    (dw, dphi) : ndarray
    """
    from concurrent.futures import ThreadPoolExecutor
    from .run.ensemble import default_workers
    w = np.ascontiguousarray(np.asarray(omega, dtype=np.float64).ravel())
    ph = np.ascontiguousarray(np.broadcast_to(np.asarray(phi, dtype=np.float64), w.shape).ravel())
    p = planar.kernel_params(check_body(body))
    dw = np.empty(w.size)
    dp = np.empty(w.size)
    workers = int(n_workers) if n_workers else default_workers()
    chunks = [c for c in np.array_split(np.arange(w.size), 4 * workers) if c.size]

    def run(c):
        a, b = np.empty(c.size), np.empty(c.size)
        st = direct_many(w[c], ph[c], p, rtol, atol, a, b)
        if st != STATUS_OK:
            raise RuntimeError(f"direct integration failed ({status_message(st)})")
        dw[c], dp[c] = a, b

    with ThreadPoolExecutor(workers) as ex:
        list(ex.map(run, chunks))
    return dw, dp


def fidelity(table, n_points=256, omega_range=(15.0, 1090.0), high=800.0, seed=20240611,
             rtol=None, atol=None, n_workers=None, reference=None):
    """Interpolation error of a table against fresh direct integrations.

    ``n_points`` random points uniform in ``omega_range`` × [0, π) and as many again
    uniform in ``[high, omega_range[1]]`` × [0, π) (so that the high-spin figures are
    well sampled), off the grid with probability 1.  ``reference``: the result of an
    earlier call, whose points and direct integrations are reused (to compare tables).

    Returns
    -------
    dict
        ``rms_n`` / ``max_n``: dω error over the whole range; ``rms_high_n`` /
        ``max_high_n``: above ``high``; ``rms_dw_n``: RMS of dω itself over the range;
        ``relative_rms``: ``rms_n / rms_dw_n``; ``dphi_rms_rad`` / ``dphi_max_rad``
        (whole range), ``dphi_rms_high_rad``; and the sample (``omega``, ``phi``,
        ``dw_direct``, ``dw_table``, ``dphi_direct``, ``dphi_table``).
    """
    if reference is not None:
        w = np.asarray(reference["omega"], dtype=float)
        ph = np.asarray(reference["phi"], dtype=float)
        dw_d = np.asarray(reference["dw_direct"], dtype=float)
        dp_d = np.asarray(reference["dphi_direct"], dtype=float)
        n_points = int(reference["n_points"])
        lo, hi = map(float, reference["omega_range"])
        high = float(reference["high"])
        if w.min() < table.omega_min or w.max() > table.omega_max:
            raise ValueError("the reference points exceed the table")
    else:
        rng = np.random.default_rng(seed)
        lo, hi = map(float, omega_range)
        if lo < table.omega_min or hi > table.omega_max:
            raise ValueError(f"omega_range {omega_range} exceeds the table "
                             f"[{table.omega_min}, {table.omega_max}]")
        w = np.concatenate([rng.uniform(lo, hi, n_points), rng.uniform(high, hi, n_points)])
        ph = rng.uniform(0.0, math.pi, w.size)
        rtol = table.spec.rtol if rtol is None else rtol
        atol = table.spec.atol if atol is None else atol
        dw_d, dp_d = direct(w, ph, table.body, rtol, atol, n_workers)
    dw_t, dp_t = table.evaluate(w, ph)
    err = dw_t - dw_d
    perr = dp_t - dp_d
    allm = np.arange(w.size) < n_points
    him = w >= high
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))
    out = {"n_points": int(n_points), "omega_range": [lo, hi], "high": float(high),
           "rms_n": rms(err[allm]), "max_n": float(np.max(np.abs(err[allm]))),
           "rms_high_n": rms(err[him]), "max_high_n": float(np.max(np.abs(err[him]))),
           "n_high": int(him.sum()), "rms_dw_n": rms(dw_d[allm]),
           "dphi_rms_rad": rms(perr[allm]), "dphi_max_rad": float(np.max(np.abs(perr[allm]))),
           "dphi_rms_high_rad": rms(perr[him]),
           "omega": w, "phi": ph, "dw_direct": dw_d, "dw_table": dw_t,
           "dphi_direct": dp_d, "dphi_table": dp_t}
    out["relative_rms"] = out["rms_n"] / out["rms_dw_n"]
    return out


def map_jacobian_det(table, omega, phi, eps=1e-5):
    """det ∂(θ', ω')/∂(θ, ω) of the tabulated one-orbit map at (ω, φ).

    The exact aphelion map of the planar (Hamiltonian) problem preserves area:
    det = 1.  The interpolated map does so only to the accuracy of the derivatives of
    dω and δφ (central differences of the spline with step ``eps``): det − 1 measures
    how far the fast map is from conservative — where it is not, chaotic orbits can
    drift into (or out of) islands, which the exact dynamics forbids.

    With φ = θ + π ω, ω' = ω + dω, θ' = θ + π (ω + ω') + δφ:
    ∂ω'/∂θ = dω_φ, ∂ω'/∂ω = 1 + dω_ω + π dω_φ, ∂θ'/∂θ = 1 + π ∂ω'/∂θ + δφ_φ,
    ∂θ'/∂ω = π + π ∂ω'/∂ω + δφ_ω + π δφ_φ.
    """
    w = np.asarray(omega, dtype=np.float64)
    ph = np.asarray(phi, dtype=np.float64)
    a_p, b_p = table.evaluate(w, ph + eps)
    a_m, b_m = table.evaluate(w, ph - eps)
    c_p, d_p = table.evaluate(w + eps, ph)
    c_m, d_m = table.evaluate(w - eps, ph)
    dw_phi, dp_phi = (a_p - a_m) / (2 * eps), (b_p - b_m) / (2 * eps)
    dw_w, dp_w = (c_p - c_m) / (2 * eps), (d_p - d_m) / (2 * eps)
    wt = dw_phi
    ww = 1.0 + dw_w + math.pi * dw_phi
    tt = 1.0 + math.pi * wt + dp_phi
    tw = math.pi + math.pi * ww + dp_w + math.pi * dp_phi
    return tt * ww - tw * wt
