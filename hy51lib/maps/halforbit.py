"""The half-orbit map: every orbit exactly area-preserving, at every spin.

The B-spline map (``maps.bspline``) interpolates dω and δφ independently, so its det J
differs from 1 (``maps.diagnostics.map_jacobian_det``), and where it is below 1 an island
becomes a sink.  ``maps.symplectic`` fixes that above its seam (800 n for 2006 HY51) and
is the plain table below it.  Here every step preserves area by construction, from
−310 n to the top of the table, with no seam: kind ``"halforbit"``.

Construction
------------
No generating function of the whole one-orbit map exists over that range: measured with
the tangent kernel on 2006 HY51, the residual map R: (φ, w) → (ψ, w') has a
mixed-variable function G(φ, w') only where ∂w'/∂w > 0 (it fails on 0.17 … 174 n, one
window per 1 n of w: the aphelion ripple amplified by the perihelion kick), and K(ψ, w)
only above 211 n; the other two types exist nowhere.  But the *half-orbit* map H1,
aphelion → perihelion, has a generating function of the new angle (the perihelion
orientation θ_p) and the old momentum (the aphelion spin w) everywhere, because
∂θ_p/∂θ|_w stays in [0.27, 2.6] on the whole range:

    φ = θ_p + g_w(θ_p, w),       w_p = w + g_θ(θ_p, w)            (φ = θ + π w),

and the second half is H2 = C H1⁻¹ C, C: θ → −θ, by the time-reversal symmetry of the
planar equation ((t, θ, ω) → (−t, −θ, ω)).  So one orbit is H2 ∘ H1 with one function
g: two one-dimensional implicit solves (``core.halforbit.hg_step``), both monotone with
derivative 1 + g_θw = 1/(∂θ_p/∂θ|_w) > 0.  For *any* smooth g, π-periodic in θ_p (the
half map is exact symplectic: its flux vanishes), each half is a symplectic map, so the
orbit has det J = 1 to round-off — the fit's error is a symplectic model error, never a
source of area change.

The half map is also the better-conditioned thing to fit: the ≈ 1 n ripple of dω in w
comes from the torque near aphelion and depends on the aphelion orientation, which H1
sees directly (its residual at fixed θ_p is 7.7e-4 n at 60 n, against 0.28 n for R at
fixed φ), and no shear by the perihelion kick mixes it into the angle.

Table and fit
-------------
``HalfTable``: θ_p (mod π), the kick w_p − w and the lag φ − θ_p of H1 by direct
integration from each node (w, φ) of a banded grid (``maps.grid``: the bands of
``GRIDS``, aphelion to perihelion with the Taylor kernel, ``planar.half_sample``),
cached by ``maps.cache``.  Each node gives the gradient of g at the point (θ_p, w):
g_θ = kick, g_w = lag.  g is a tensor B-spline (quintic periodic in θ_p, so that g_w —
the lag — is as smooth in θ_p as a cubic table; cubic in w) on each band's grid,
fitted by linear least squares to both gradient samples of every node in the band,
with a weak second-difference penalty and a tiny ridge (``core.symplectic.gf_assemble``,
``gf_penalty``, ``gf_chol_solve``: banded normal equations, bandwidth 4 n_φ).  Adjacent
bands are blended in w with a quintic smoothstep — a blend of generating functions of
one type is one — after aligning their constants over the overlap.  The fit is cached
beside the table under the key of everything it reads.

Accuracy and cost
-----------------
``maps.diagnostics.fidelity`` compares the one-orbit dω with fresh direct integrations
(the captures study reports it per band against the B-spline table's).  The step's
Jacobian ``jacobian`` is analytic from g's second derivatives, and its det is 1 by the
construction's algebra, so it checks nothing; the check is by central differences of
the map's own evaluation (``maps.diagnostics.map_jacobian_det``), whose error on this
map is truncation ∝ ε² at large steps and round-off below: at 2000 random points of
−300 … 1080 n on the paper grid, RMS |det J − 1| = 3.1e-2, 4.9e-4, 7.5e-6, 2.8e-6 for
ε = 1e-3, 1e-4, 1e-5, 1e-6 n (the B-spline table's is ≈ 0.2 in the chaotic bulk, and
does not fall with ε).  The captures study's ``area_error`` uses ε = 1e-5.  A step costs two solves of 2–4 third-order iterations (Newton in blend
zones) and two evaluations of g.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from .. import planar
from .._memory import on_huge_pages
from .._validate import check_finite
from ..body import check_body
from ..body import HY51
from ..core.detector import REASONS as _WALK_REASONS
from ..core.detector import phi_of
from ..core.dop853 import INTEGRATOR_VERSION, STATUS_OK, status_message
from ..core.planar import half_sample
from ..core.halforbit import (NEWTON_MAXIT, NEWTON_TOL, REASON_NEWTON, hg_eval_many,
                              hg_half_many, hg_replay, hg_step, hg_walk)
from ..core.symplectic import HEADER_G, gf_gall_many, gf_gband_many_k
from ..run.store import load_npz, save_npz, stable_hash
from . import cache
from .base import FastMap, reduce_theta, theta_of
from .bspline import Table
from .grid import Band, GridSpec
from .symplectic import fit_gradients

__all__ = ["HalfTable", "HalfOrbitMap", "GRIDS", "load_or_build", "load_half_table",
           "fit", "step", "REASONS", "REASON_NEWTON", "KERNEL_VERSION", "FIT_VERSION",
           "HALF_FORMAT_VERSION", "NEWTON_TOL", "NEWTON_MAXIT", "HEADER_G"]

#: Bumped whenever a change can alter walks (the step's arithmetic).
KERNEL_VERSION = 1
#: Bumped whenever a change of the fit can alter g (part of the fit's cache key).
FIT_VERSION = 1
#: Bumped whenever the meaning or layout of a stored half-orbit table changes.
HALF_FORMAT_VERSION = 1
REASONS = {**_WALK_REASONS, REASON_NEWTON: "newton_failed"}

#: The half-orbit grids of the two modes (units of n).  ``paper``: −310 … 1200 n, which
#: holds every walk of the three maps' paper ensembles (−301.9 … 1100.9 n); 0.025 n ×
#: 128 phases at the slow end (−2 … 6 n, where ∂θ_p/∂θ falls to 0.27 and dω has
#: structure on 0.1 n scales), 0.05 n × 128 to 21 n, 0.1 n × 128 over the chaotic bulk
#: 20 … 472 n (three bands, so that each band's normal equations stay under 1 GB),
#: 0.1 n × 64 to 802 n, 0.25 n × 64 above and below.  ``ci``: the B-spline CI bands at
#: 1e-10.  The accuracy of each is measured, not assumed: ``diagnostics.fidelity`` per
#: band against fresh direct integrations (tests/test_halforbit.py on the CI grid).
GRIDS = {
    "paper": GridSpec((Band(-310.0, -48.0, 0.25, 64), Band(-50.0, -1.0, 0.1, 64),
                       Band(-2.0, 6.0, 0.025, 128), Band(5.0, 21.0, 0.05, 128),
                       Band(20.0, 170.0, 0.1, 128), Band(168.0, 320.0, 0.1, 128),
                       Band(318.0, 472.0, 0.1, 128), Band(470.0, 802.0, 0.1, 64),
                       Band(800.0, 1200.0, 0.25, 64)), rtol=1e-12, atol=1e-12),
    "ci": GridSpec((Band(-30.0, -1.0, 0.5, 16), Band(-5.0, 20.0, 0.1, 48),
                    Band(16.0, 470.0, 0.5, 32), Band(450.0, 1300.0, 1.0, 12)),
                   rtol=1e-10, atol=1e-10),
}


# ----------------------------------------------------------------------------- half table

class HalfTable:
    """The half-orbit map H1 sampled on a banded grid (module notes).

    Attributes
    ----------
    spec : GridSpec
    body : Body
    values : list of (θ_p, kick, lag)
        Per band, arrays of shape (n_omega, n_phi): θ_p mod π (rad), w_p − w (n) and
        φ − θ_p (rad) at the nodes (w, φ).
    info : dict
        Build information.
    """

    def __init__(self, spec, body, values, info=None, path=None):
        self.spec = spec
        self.body = check_body(body)
        self.values = [tuple(np.asarray(a, dtype=np.float64) for a in v) for v in values]
        for v, band in zip(self.values, spec.bands):
            if any(a.shape != (band.n_omega, band.n_phi) or not np.all(np.isfinite(a))
                   for a in v):
                raise ValueError(f"half-table values of band {band} must be finite, shape "
                                 f"{(band.n_omega, band.n_phi)}")
        self.info = dict(info or {})
        self.path = path
        self.omega_min = float(spec.omega_min)
        self.omega_max = float(spec.omega_max)

    @classmethod
    def from_function(cls, spec, gradient, body=HY51, iterations=60):
        """A half table of a given generating function: ``gradient(theta_p, w)`` returns
        (g_θ, g_w) (arrays, n and rad).  At each node (w, φ) θ_p solves
        φ = θ_p + g_w(θ_p, w) by fixed-point iteration (``iterations`` of them; it
        converges where |∂g_w/∂θ_p| < 1), so the table is that of the half map g
        generates: for tests and for maps of model dynamics.

        Raises
        ------
        ValueError
            When the iteration does not settle to 1e-13 rad.
        """
        if not isinstance(spec, GridSpec):
            raise ValueError("spec must be a GridSpec")
        values = []
        for band in spec.bands:
            W, PH = np.meshgrid(band.omegas(), band.phis(), indexing="ij")
            x = PH.copy()
            for _ in range(int(iterations)):
                x_new = PH - np.asarray(gradient(x, W)[1], dtype=float)
                done = np.max(np.abs(x_new - x)) < 1e-13
                x = x_new
                if done:
                    break
            else:
                raise ValueError("gradient: θ_p = φ − g_w(θ_p, w) did not settle "
                                 f"in {iterations} iterations (|∂g_w/∂θ_p| must be < 1)")
            kick = np.asarray(gradient(x, W)[0], dtype=float)
            values.append((np.mod(x, math.pi), kick, PH - x))
        return cls(spec, body, values, info={"from_function": True})

    def key(self):
        if getattr(self, "_key", None) is None:
            self._key = {**_half_key(self.spec, self.body),
                         "values": stable_hash([np.concatenate([a.ravel() for a in v])
                                                for v in self.values])}
        return self._key

    def samples(self):
        """Every node as flat arrays (w, θ_p, kick, lag)."""
        W, X, K, L = [], [], [], []
        for band, (thp, kick, lag) in zip(self.spec.bands, self.values):
            w = np.repeat(band.omegas(), band.n_phi)
            W.append(w)
            X.append(thp.ravel())
            K.append(kick.ravel())
            L.append(lag.ravel())
        return tuple(np.concatenate(a) for a in (W, X, K, L))


def _half_key(spec, body):
    return {"kind": "hy51lib.maps.half", "format": HALF_FORMAT_VERSION, "body": body.key(),
            "spec": spec.key(), "integrator": INTEGRATOR_VERSION}


def half_row_task(task):
    """θ_p, kick and lag of one row (w, j π / n_phi) by direct integration (module level:
    any executor runs it)."""
    w, n_phi, p, rtol = task
    out = np.empty((3, n_phi))
    for j in range(n_phi):
        thp, kick, lag, st = half_sample(math.pi * j / n_phi, float(w), p, rtol)
        if st != STATUS_OK:
            raise RuntimeError(f"half-orbit row w={w} n: integration failed "
                               f"({status_message(st)})")
        out[:, j] = thp, kick, lag
    return out


def build_half_table(spec, body=HY51, *, n_workers=None, executor=None, checkpoint_dir=None,
                     progress=True):
    """Tabulate H1 on ``spec`` by direct integration (no caching; ``load_half_table``)."""
    from ..run.ensemble import default_workers, run_tasks
    body = check_body(body)
    p = planar.kernel_params(body)
    tasks, where = [], []
    for bi, band in enumerate(spec.bands):
        for ri, w in enumerate(band.omegas()):
            tasks.append((float(w), band.n_phi, p, spec.rtol))
            where.append((bi, ri))
    workers = int(n_workers) if n_workers else default_workers()
    t0 = time.perf_counter()
    res = run_tasks(half_row_task, tasks, executor=executor, n_workers=workers,
                    checkpoint_dir=checkpoint_dir,
                    job_key=None if checkpoint_dir is None else _half_key(spec, body),
                    batch_size=max(1, len(tasks) // 256), desc=f"half table {len(tasks)} rows",
                    progress=progress)
    seconds = time.perf_counter() - t0
    vals = [tuple(np.empty((b.n_omega, b.n_phi)) for _ in range(3)) for b in spec.bands]
    for (bi, ri), row in zip(where, res):
        for c in range(3):
            vals[bi][c][ri] = row[c]
    info = {"integrator": INTEGRATOR_VERSION, "build_seconds": seconds, "workers": workers,
            "n_orbits": spec.n_points, "ms_per_half_orbit_core":
                1e3 * seconds * workers / max(spec.n_points, 1)}
    return HalfTable(spec, body, vals, info=info)


def _write_half(t, path):
    arrays = {f"{n}_{k}": a for k, v in enumerate(t.values)
              for n, a in zip(("thp", "kick", "lag"), v)}
    arrays["meta"] = np.array(json.dumps({"key": _half_key(t.spec, t.body),
                                          "spec": t.spec.key(), "body": t.body.as_dict(),
                                          "info": t.info}))
    save_npz(path, **arrays)


def _read_half(path):
    from ..body import Body
    data = load_npz(path)
    meta = json.loads(str(data["meta"]))
    s = meta["spec"]
    spec = GridSpec(tuple(Band(*b) for b in s["bands"]), s["rtol"], s["atol"])
    vals = [tuple(data[f"{n}_{k}"] for n in ("thp", "kick", "lag"))
            for k in range(len(spec.bands))]
    return (HalfTable(spec, Body.from_dict(meta["body"]), vals, info=meta["info"], path=path),
            meta["key"])


def load_half_table(body, mode="paper", *, spec=None, cache_dir=None, n_workers=None,
                    executor=None, progress=True, verbose=True):
    """The half-orbit table of a mode (``GRIDS``), from the cache or built and cached
    (``.cache/<mode>/tables``)."""
    from ..run.paths import cache_folder, check_mode
    check_mode(mode)
    spec = GRIDS[mode] if spec is None else spec
    if not isinstance(spec, GridSpec):
        raise ValueError("spec must be a GridSpec")
    body = check_body(body)
    folder = cache_folder(mode, "tables") if cache_dir is None else Path(cache_dir)
    key = _half_key(spec, body)
    t = cache.load_or_build(
        cache.table_file(folder, "half", key), key, _read_half,
        lambda ck: build_half_table(spec, body, n_workers=n_workers, executor=executor,
                                    checkpoint_dir=ck, progress=progress),
        _write_half, what="half table", describe=f"{spec.n_points} half orbits",
        verbose=verbose)
    t.body = body
    return t


# ----------------------------------------------------------------------------- the fit

def _fit_band(W, X, K, L, w_lo, step, n_cells, nphi, wq, lam, ridge):
    """Coefficients (n_cells + 3, nphi) of g on one band from gradient samples at the
    points (θ_p = X, w = W): g_θ = K, g_w = L (``maps.symplectic.fit_gradients``: there
    φ is θ_p and P is w)."""
    return fit_gradients(W, X, K, L, w_lo, step, n_cells, nphi, wq, lam, ridge)


def fit(half, *, lam=1e-4, ridge=1e-12, weight_lag=1.0):
    """The packed coefficients of g fitted to a ``HalfTable`` (module notes), and the
    fit's diagnostics per band (samples, RMS residuals of the kick and the lag, the
    smallest 1 + g_θw at the samples).

    Parameters
    ----------
    half : HalfTable
    lam, ridge : float
        Second-difference penalty and ridge relative to the mean diagonal of the data's
        normal matrix (> 0).
    weight_lag : float
        Weight of the lag (g_w) samples against the kick (g_θ) ones (> 0).

    Returns
    -------
    (ndarray, dict)
    """
    if not isinstance(half, HalfTable):
        raise ValueError(f"half must be a maps.halforbit.HalfTable, got {type(half).__name__}")
    for nm, x in (("lam", lam), ("ridge", ridge), ("weight_lag", weight_lag)):
        if not check_finite(nm, x) > 0:
            raise ValueError(f"{nm} must be > 0, got {x!r}")
    bands = half.spec.bands
    zones = half.spec.blend_zones() + [(np.inf, np.inf)]
    W, X, K, L = half.samples()
    nb = len(bands)
    header = np.zeros(1 + HEADER_G * nb)
    header[0] = nb
    blocks, off, coefs = [], header.size, []
    for b, band in enumerate(bands):
        m = (W >= band.omega_lo) & (W <= band.omega_hi)
        c = _fit_band(np.ascontiguousarray(W[m]), np.ascontiguousarray(X[m]),
                      np.ascontiguousarray(K[m]), np.ascontiguousarray(L[m]), band.omega_lo,
                      band.step, band.n_omega - 1, band.n_phi, float(weight_lag), float(lam),
                      float(ridge))
        cp = np.concatenate([c[:, -2:], c, c[:, :3]], axis=1).ravel()
        h = 1 + HEADER_G * b
        za, zb = zones[b]
        header[h:h + 11] = [band.omega_lo, 1.0 / band.step, band.n_phi / math.pi,
                            band.n_omega - 1, band.n_phi, off, band.n_phi + 5, za, zb,
                            0.0 if not np.isfinite(za) else 1.0 / (zb - za), band.omega_hi]
        blocks.append(cp)
        coefs.append(int(m.sum()))
        off += cp.size
    packed = np.concatenate([header] + blocks)
    # align the constants of adjacent bands over their blend zone (g itself enters the
    # blended lag through the smoothstep's derivative)
    for b in range(1, nb):
        za, zb = zones[b - 1]
        pz = np.linspace(za, zb, 41)
        fz = np.linspace(0, math.pi, 32, endpoint=False)
        PP, FF = [x.ravel() for x in np.meshgrid(pz, fz, indexing="ij")]
        ga = _gband_many(packed, 1 + HEADER_G * (b - 1), PP, FF)
        gb = _gband_many(packed, 1 + HEADER_G * b, PP, FF)
        o = int(header[1 + HEADER_G * b + 5])
        o_end = int(header[1 + HEADER_G * (b + 1) + 5]) if b + 1 < nb else packed.size
        packed[o:o_end] -= float(np.mean(gb - ga))
    info = {"bands": []}
    for b, band in enumerate(bands):
        m = (W >= band.omega_lo) & (W <= band.omega_hi)
        out = _gradients(packed, X[m], W[m])
        info["bands"].append({"omega_lo": band.omega_lo, "omega_hi": band.omega_hi,
                              "step": band.step, "n_phi": band.n_phi, "n_samples": coefs[b],
                              "rms_kick_n": float(np.sqrt(np.mean((out[:, 1] - K[m]) ** 2))),
                              "rms_lag_rad": float(np.sqrt(np.mean((out[:, 2] - L[m]) ** 2))),
                              "min_D": float(np.min(1.0 + out[:, 4]))})
    return packed, info


def _gband_many(gp, h, Ps, phis):
    out = np.empty(Ps.size)
    gf_gband_many_k(gp, h, np.ascontiguousarray(Ps), np.ascontiguousarray(phis), out)
    return out


def _gradients(gp, theta_p, w):
    """(n, 6): g, g_θ, g_w, g_θθ, g_θw, g_ww at (θ_p mod π, w), blended (NaN outside)."""
    ph, p = np.broadcast_arrays(np.asarray(theta_p, dtype=float), np.asarray(w, dtype=float))
    ph = np.ascontiguousarray(np.mod(ph.ravel(), math.pi))
    ph[ph >= math.pi] = 0.0
    out = np.empty((ph.size, 6))
    gf_gall_many(gp, np.ascontiguousarray(p.ravel()), ph, out)
    return out


def _fit_key(half, lam, ridge, weight_lag):
    return {"kind": "hy51lib.maps.halforbit.fit", "version": FIT_VERSION,
            "half": half.key(), "lam": lam, "ridge": ridge, "weight_lag": weight_lag}


# ----------------------------------------------------------------------------- the map

def _seed_values(m):
    """The seed table's values at the half grid's nodes, by g itself (each solve started
    from φ and w): the lag φ − θ_p of its half map and the orbit's dω (0 where the orbit
    leaves the table).  Interpolated between nodes, they start the solves within the
    table's interpolation error of their roots; seeds only shorten the solves: nothing
    else depends on them."""
    empty = (m.packed, float(NEWTON_TOL), np.zeros(0), np.zeros(0, dtype=np.int64))
    out = []
    for band in m.spec.bands:
        W, PH = np.meshgrid(band.omegas(), band.phis(), indexing="ij")
        ws, ps = np.ascontiguousarray(W.ravel()), np.ascontiguousarray(PH.ravel())
        dw, dp = np.empty(ws.size), np.empty(ws.size)
        st = np.empty(ws.size, dtype=np.int64)
        hg_eval_many(empty, m.omega_min, m.omega_max, ws, ps, dw, dp, st)
        thp, kick, lag = np.empty(ws.size), np.empty(ws.size), np.empty(ws.size)
        hg_half_many(m.packed, float(NEWTON_TOL), ws, ps, thp, kick, lag, st)
        out.append((np.where(np.isfinite(lag), lag, 0.0).reshape(W.shape),
                    np.where(np.isfinite(dw), dw, 0.0).reshape(W.shape)))
    return out


class HalfOrbitMap(FastMap):
    """The exactly area-preserving one-orbit map generated by g (module notes).

    Build with ``load_or_build`` (cached) or ``HalfOrbitMap(half, packed, info)``.

    Attributes
    ----------
    half : HalfTable
        The half-orbit samples g was fitted to.
    packed : ndarray
        The packed coefficients of g (``HEADER_G`` layout).
    info : dict
        The fit's diagnostics per band (``fit``).
    omega_min, omega_max, body, spec
        g's range (units of n), the body, the half table's grid.
    """

    kind = "halforbit"
    reasons = REASONS
    walker = staticmethod(hg_walk)
    replayer = staticmethod(hg_replay)

    def __init__(self, half, packed, info, fit_params=None, path=None, seeds=None):
        self.half = half
        self.packed = on_huge_pages(np.asarray(packed, dtype=np.float64))
        self.info = info
        self.fit_params = dict(fit_params or {})
        self.body = half.body
        self.spec = half.spec
        self.omega_min = half.omega_min
        self.omega_max = half.omega_max
        self.path = path
        self.seed_values = _seed_values(self) if seeds is None else seeds
        self.seeds = Table(self.spec, self.body, self.seed_values)
        self._args = (self.packed, float(NEWTON_TOL), self.seeds.packed, self.seeds.ipacked)

    @property
    def kernel_args(self):
        """(gp, tol, seed table, its integer header): what ``core.halforbit.hg_step``
        reads."""
        return self._args

    def gradients(self, theta_p, w):
        """(n, 6) array g, g_θ, g_w, g_θθ, g_θw, g_ww at (θ_p mod π, w) (NaN outside)."""
        return _gradients(self.packed, theta_p, w)

    def evaluate(self, omega, phi, return_status=False):
        """(dω [n], δφ [rad]) of one orbit from aphelion spin ``omega`` and free
        perihelion phase ``phi`` (as ``Table.evaluate``); NaN outside the table or where
        a solve fails.  ``return_status``: also the status (0 ok, else a ``REASONS``
        code)."""
        w, ph = np.broadcast_arrays(np.asarray(omega, dtype=np.float64),
                                    np.asarray(phi, dtype=np.float64))
        shape = w.shape
        ws, ps = np.ascontiguousarray(w.ravel()), np.ascontiguousarray(ph.ravel())
        dw, dp = np.empty(ws.size), np.empty(ws.size)
        st = np.empty(ws.size, dtype=np.int64)
        hg_eval_many(self.kernel_args, self.omega_min, self.omega_max, ws, ps, dw, dp, st)
        if shape == ():
            out = (float(dw[0]), float(dp[0]))
            return out + (int(st[0]),) if return_status else out
        out = (dw.reshape(shape), dp.reshape(shape))
        return out + (st.reshape(shape),) if return_status else out

    def half_map(self, omega, phi):
        """H1 of g at aphelion points (w, φ): (θ_p mod π, kick w_p − w, lag φ − θ_p,
        status), each shaped as the broadcast inputs."""
        w, ph = np.broadcast_arrays(np.asarray(omega, dtype=np.float64),
                                    np.asarray(phi, dtype=np.float64))
        ws, ps = np.ascontiguousarray(w.ravel()), np.ascontiguousarray(ph.ravel())
        out = [np.empty(ws.size) for _ in range(3)] + [np.empty(ws.size, dtype=np.int64)]
        hg_half_many(self.packed, float(NEWTON_TOL), ws, ps, *out)
        return tuple(a.reshape(w.shape) for a in out)

    def jacobian(self, omega, phi):
        """∂(φ', w')/∂(φ, w) of one orbit, analytic from g's second derivatives at the
        two solves' roots: (J of shape (..., 2, 2), det J).  Each half's Jacobian has
        det 1 identically (module notes); so the product has it to round-off."""
        w = np.asarray(omega, dtype=float)
        ph = np.asarray(phi, dtype=float)
        x, kick, lag, st = self.half_map(w, ph)
        dw, _ = self.evaluate(w, ph)
        w1 = w + dw
        a = self.gradients(x, w).reshape(np.shape(x) + (6,))
        b = self.gradients(-x, w1).reshape(np.shape(x) + (6,))
        D1, gtt1, gww1 = 1.0 + a[..., 4], a[..., 3], a[..., 5]
        D2, gtt2, gww2 = 1.0 + b[..., 4], b[..., 3], b[..., 5]
        J1 = np.empty(np.shape(x) + (2, 2))      # (θ_p, w_p) from (φ, w)
        J1[..., 0, 0] = 1.0 / D1
        J1[..., 0, 1] = -gww1 / D1
        J1[..., 1, 0] = gtt1 / D1
        J1[..., 1, 1] = D1 - gtt1 * gww1 / D1
        J2 = np.empty_like(J1)                   # (ψ, w') from (θ_p, w_p)
        J2[..., 0, 0] = D2 - gww2 * gtt2 / D2
        J2[..., 0, 1] = -gww2 / D2
        J2[..., 1, 0] = gtt2 / D2
        J2[..., 1, 1] = 1.0 / D2
        S = np.array([[1.0, 2.0 * math.pi], [0.0, 1.0]])   # φ' = ψ + 2π w'
        J = S @ J2 @ J1
        return J, J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]

    def key(self):
        return {"kind": "hy51lib.halforbit", "kernel": KERNEL_VERSION,
                "half": self.half.key(), "fit": self.fit_params,
                "coef": stable_hash([self.packed])}

    def ensemble_key(self):
        return {"kind": "halforbit.run_ensemble", "kernel": KERNEL_VERSION, "map": self.key()}

    def __repr__(self):
        bands = ", ".join(f"[{b['omega_lo']:g}, {b['omega_hi']:g}] n step {b['step']:g} x "
                          f"{b['n_phi']} θ" for b in self.info["bands"])
        return f"HalfOrbitMap({self.body.name or 'body'}: g on {bands})"

    # Pickling: a cached map travels as its file (a worker process loads it once).
    def __reduce__(self):
        if self.path is not None and Path(self.path).exists():
            return (cache.process_cached, (str(self.path), _read_map))
        return (HalfOrbitMap, (self.half, self.packed, self.info, self.fit_params))


def _write_map(m, path):
    seeds = {f"seed_{n}_{k}": a for k, v in enumerate(m.seed_values)
             for n, a in zip(("lag", "dw"), v)}
    save_npz(path, packed=m.packed, **seeds,
             meta=np.array(json.dumps({"key": _fit_key(m.half, **m.fit_params),
                                       "info": m.info, "fit": m.fit_params,
                                       "half": str(m.half.path) if m.half.path else None})))


def _read_map(path):
    data = load_npz(path)
    meta = json.loads(str(data["meta"]))
    half, _ = _read_half(Path(meta["half"]))
    seeds = [(data[f"seed_lag_{k}"], data[f"seed_dw_{k}"]) for k in range(len(half.values))]
    return (HalfOrbitMap(half, data["packed"], meta["info"], meta["fit"], path=path,
                          seeds=seeds), meta["key"])


def load_or_build(body, mode="paper", *, spec=None, cache_dir=None, n_workers=None,
                  executor=None, progress=True, verbose=True, lam=1e-4, ridge=1e-12,
                  weight_lag=1.0):
    """The half-orbit map of a mode: its half table (``load_half_table``) and the fit
    of g to it, each from the cache or built and cached (``.cache/<mode>/tables``)."""
    half = load_half_table(body, mode, spec=spec, cache_dir=cache_dir, n_workers=n_workers,
                           executor=executor, progress=progress, verbose=verbose)
    params = {"lam": float(lam), "ridge": float(ridge), "weight_lag": float(weight_lag)}
    key = _fit_key(half, **params)
    path = cache.table_file(Path(half.path).parent, "halforbit", key)

    def build(_ck):
        packed, info = fit(half, **params)
        return HalfOrbitMap(half, packed, info, params)

    m = cache.load_or_build(path, key, _read_map, build, _write_map, what="half-orbit fit",
                            describe=f"g on {len(half.spec.bands)} bands", verbose=verbose)
    m.half.body = m.body = half.body
    return m


def step(smap, theta, omega):
    """One orbit of the map: (θ' mod π, ω') from aphelion state (θ rad, ω units of n).

    Raises ValueError outside the table or when a solve fails."""
    if not isinstance(smap, HalfOrbitMap):
        raise ValueError(f"expected a HalfOrbitMap, got {type(smap).__name__}")
    theta = check_finite("theta", theta)
    omega = check_finite("omega", omega)
    if not smap.omega_min <= omega <= smap.omega_max:
        raise ValueError(f"omega = {omega} n is outside the table "
                         f"[{smap.omega_min}, {smap.omega_max}] n")
    ph1, w1, _, st = hg_step(smap.kernel_args, phi_of(reduce_theta(theta), omega), omega)
    if st != 0:
        raise ValueError(f"the step from ({theta}, {omega}) failed: {REASONS[st]}")
    return float(theta_of(ph1, w1)), float(w1)
