"""The B-spline map: dω and δφ tabulated by direct integration on a banded (ω_ap, φ) grid.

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
impulse is large; the map adds it back exactly.)  The grid is ``maps.grid``'s.

Note that the interpolated map preserves area only approximately
(``maps.diagnostics.map_jacobian_det``): values accurate to 1e-4 n do not make
derivatives accurate where the map shears strongly (low spin), and the exact map's
det J = 1 is what forbids chaotic orbits from entering islands.

Interpolant
-----------
Tensor-product cubic B-splines (C², O(h⁴)): periodic in φ, not-a-knot at the ends of
each band in ``w``.  The *prefilter* (solving for B-spline coefficients, an FFT in φ
and a banded solve in ``w``) runs once when the table is made; the *evaluation*
(``core.bspline.eval_packed``: 16 coefficients per function, both functions
interleaved) is the step of the walker (``core.bspline.bspline_walk``).  Outside
``[omega_min, omega_max]`` the table is undefined: ``evaluate`` returns NaN and a walk
stops (``left_table``).

Cache
-----
``load_or_build`` keys the file by a hash of everything that changes its values
(body, grid, tolerances, ``core.dop853.INTEGRATOR_VERSION``, format version), writes
atomically with a checksum, verifies it on load (a corrupt file is rebuilt with a
warning) and checkpoints finished rows while building, so an interrupted build
resumes where it stopped (``maps.cache``).
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from .. import planar
from .._memory import on_huge_pages
from ..body import Body, check_body
from ..core.bspline import (HEADER, bspline_replay, bspline_walk, coefficients, eval_many,
                            fill_row)
from ..core.dop853 import INTEGRATOR_VERSION, STATUS_OK, status_message
from ..run.store import load_npz, save_npz, stable_hash
from . import cache
from .base import FastMap
from .grid import GRIDS, Band, GridSpec, grid_for

__all__ = ["Table", "load_or_build", "build", "table_path", "row_task", "KERNEL_VERSION",
           "TABLE_FORMAT_VERSION", "HEADER"]

#: Bumped whenever the meaning or layout of a stored table changes.
TABLE_FORMAT_VERSION = 1

#: Bumped whenever a change can alter walks of the B-spline map (its arithmetic, the
#: walker's, the detector's semantics); part of every cache and checkpoint key of its
#: ensembles (re-exported as ``fastmap.KERNEL_VERSION``).
KERNEL_VERSION = 3


class Table(FastMap):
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
        """``(packed, ipacked)``: what the walker's step reads (``core.bspline``)."""
        return self.packed, self.ipacked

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
        eval_many(self.packed, self.ipacked, self.omega_min, self.omega_max, ws, ps, dw, dp)
        if shape == ():
            return float(dw[0]), float(dp[0])
        return dw.reshape(shape), dp.reshape(shape)

    @classmethod
    def from_function(cls, spec: GridSpec, f, body: Body):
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

    # -- the fast-map protocol (``maps.base.FastMap``) --
    #: Which fast map this is (``maps.load(kind, ...)``).
    kind = "bspline"
    walker = staticmethod(bspline_walk)
    replayer = staticmethod(bspline_replay)

    def ensemble_key(self):
        """What of this map enters an ensemble's checkpoint key."""
        return {"kind": "fastmap.run_ensemble", "kernel": KERNEL_VERSION, "table": self.key()}

    def __repr__(self):
        bands = ", ".join(f"[{b.omega_lo:g}, {b.omega_hi:g}] n step {b.step:g} x {b.n_phi} φ"
                          for b in self.spec.bands)
        return f"Table({self.body.name or 'body'}: {bands}; rtol={self.spec.rtol:g})"

    # Pickling: a table that lives in a cache file travels as its path (workers load
    # it once per process); otherwise as its values.
    def __reduce__(self):
        if self.path is not None and self.path.exists():
            return (cache.process_cached, (str(self.path), _read))
        return (Table, (self.spec, self.body, self.values, None, self.build_seconds,
                        self.info))


def _table_key(spec, body):
    # "hy51lib.tables": the kind's fixed name in every cache key of its results
    return {"kind": "hy51lib.tables", "format": TABLE_FORMAT_VERSION, "body": body.key(),
            "spec": spec.key(), "integrator": INTEGRATOR_VERSION}


def table_path(spec_or_mode, body, cache_dir=None) -> Path:
    """The cache file of a table (``.cache/<mode>/tables/`` by default; a mode's table
    is on the body's grid, ``grid.grid_for``)."""
    spec, mode = _resolve(spec_or_mode, body)
    if cache_dir is None:
        from ..run.paths import cache_folder
        cache_dir = cache_folder(mode, "tables")
    return cache.table_file(cache_dir, "table", _table_key(spec, body))


def _resolve(spec_or_mode, body):
    if isinstance(spec_or_mode, GridSpec):
        return spec_or_mode, "paper"
    if spec_or_mode not in GRIDS:
        raise ValueError(f"mode must be one of {tuple(GRIDS)} or a GridSpec, got {spec_or_mode!r}")
    return grid_for(body, spec_or_mode), spec_or_mode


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
        raise ValueError(f"reuse must be a hy51lib.maps.bspline.Table, got {type(table).__name__}")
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


def build(spec_or_mode, body, *, n_workers=None, executor=None,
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
    from ..run.ensemble import default_workers, run_tasks
    body = check_body(body)
    spec, _ = _resolve(spec_or_mode, body)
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
                                          "body": table.body.as_dict(), "info": table.info}))
    save_npz(path, **arrays)


def _read(path):
    """(Table, the key stored with it) of a cache file."""
    data = load_npz(path)
    meta = json.loads(str(data["meta"]))
    s = meta["spec"]
    spec = GridSpec(tuple(Band(*b) for b in s["bands"]), s["rtol"], s["atol"])
    bk = dict(meta["body"])
    if "name" in meta and "name" not in bk:      # files written before Body.as_dict
        bk["name"] = meta["name"]
    body = Body.from_dict(bk)
    vals = [(data[f"dw_{k}"], data[f"dphi_{k}"]) for k in range(len(spec.bands))]
    return Table(spec, body, vals, path=path, info=meta.get("info")), meta.get(
        "key", _table_key(spec, body))


def load_or_build(body, mode="paper", *, spec=None, cache_dir=None, n_workers=None,
                  executor=None, progress=True, verbose=True, reuse=None):
    """The B-spline table of a mode, from the cache or built (and cached) by direct
    integration (``maps.cache``).

    Parameters
    ----------
    body : Body
        Orbit and shape.
    mode : {"paper", "ci"}
        Which grid (``maps.grid.grid_for(body, mode)``: ``GRIDS[mode]`` for the body they
        were measured on, else derived from the body) and cache folder
        (``.cache/<mode>/tables``).
    spec : GridSpec, optional
        A grid other than the mode's (cached in the mode's folder under its own hash).
    cache_dir : path, optional
        Instead of the mode's folder.
    n_workers, executor, progress
        As in ``build``.
    reuse : Table, optional
        Rows to copy instead of integrating (``build``): a refined grid
        (``GridSpec.refine``) of a cached table costs only its new rows.

    Returns
    -------
    Table
    """
    if mode not in GRIDS:
        raise ValueError(f"mode must be one of {tuple(GRIDS)}, got {mode!r}")
    body = check_body(body)
    spec = grid_for(body, mode) if spec is None else spec
    if not isinstance(spec, GridSpec):
        raise ValueError("spec must be a GridSpec")
    if cache_dir is None:
        from ..run.paths import cache_folder
        cache_dir = cache_folder(mode, "tables")
    path = cache.table_file(cache_dir, "table", _table_key(spec, body))
    got = "" if reuse is None else " (the rows the reused table holds are copied)"
    t = cache.load_or_build(
        path, _table_key(spec, body), _read,
        lambda ck: build(spec, body, n_workers=n_workers, executor=executor, checkpoint_dir=ck,
                         progress=progress, reuse=reuse),
        _write, what="tables", describe=f"{spec.n_points} orbits{got}", verbose=verbose)
    t.body = body        # the stored key is this body's; a file may lack its labels
    return t
