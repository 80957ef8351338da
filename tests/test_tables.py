import math
import pickle

import numpy as np
import pytest

from hy51lib import HY51, planar
from hy51lib.maps import bspline, diagnostics, grid
from hy51lib.maps.bspline import Table
from hy51lib.maps.grid import Band, GridSpec




def synthetic(spec, f, body=HY51):
    """A table of the kicks ``f`` on ``spec`` (synthetic, not physics: 2006 HY51 only
    labels it)."""
    return Table.from_function(spec, f, body)


def smooth(W, PH):
    return (np.sin(2 * PH) * (1 + 0.01 * W) + 0.3 * np.cos(4 * PH + 0.1 * W),
            0.01 * np.cos(2 * PH) * np.exp(-W / 50))


# --------------------------------------------------------------------------- grids

def test_band_and_spec_validation():
    with pytest.raises(ValueError):
        Band(0, 1.1, 0.25, 16)          # not a whole number of steps
    with pytest.raises(ValueError):
        Band(0, 10, 0.25, 3)            # too few phases
    with pytest.raises(ValueError):
        Band(0, 10, -1, 16)
    with pytest.raises(ValueError):     # overlap shorter than 8 steps
        GridSpec((Band(0, 10, 0.5, 16), Band(8, 20, 0.5, 16)))
    with pytest.raises(ValueError):
        GridSpec((Band(0, 10, 0.5, 16),), rtol=0.5)
    s = GridSpec((Band(0, 10, 0.5, 16), Band(5, 20, 0.25, 8)))
    assert s.omega_min == 0 and s.omega_max == 20
    assert s.n_points == 21 * 16 + 61 * 8
    (a, b), = s.blend_zones()
    assert 5 < a < b < 10


@pytest.mark.parametrize("mode", ["paper", "ci"])
def test_mode_grids_cover_the_walk(mode):
    g = grid.GRIDS[mode]
    assert g.omega_min <= -2 and g.omega_max >= 1100      # the walked range (paper ≈ 12–1100 n)
    for b in g.bands:
        if mode == "paper" and b.omega_hi > 500:
            assert b.step <= 1 / 3 + 1e-12                  # resolves the ≈ 1 n ripple


# --------------------------------------------------------------------------- interpolant

def test_nodes_are_reproduced_and_phi_is_periodic():
    spec = GridSpec((Band(0, 10, 0.5, 16), Band(6, 20, 0.25, 12)))
    t = synthetic(spec, smooth)
    (za, zb), = spec.blend_zones()
    for k, (band, (dw, dp)) in enumerate(zip(spec.bands, t.values)):
        W, PH = np.meshgrid(band.omegas(), band.phis(), indexing="ij")
        keep = (W <= za) if k == 0 else (W >= zb)      # where this band alone is used
        a, b = t.evaluate(W[keep], PH[keep])
        assert np.max(np.abs(a - dw[keep])) < 1e-12
        assert np.max(np.abs(b - dp[keep])) < 1e-12
    w = np.linspace(0, 20, 97)
    for shift in (math.pi, -2 * math.pi, 7 * math.pi):
        a0, b0 = t.evaluate(w, 0.37)
        a1, b1 = t.evaluate(w, 0.37 + shift)
        assert np.allclose(a0, a1, atol=1e-12, rtol=0) and np.allclose(b0, b1, atol=1e-12, rtol=0)


def test_matches_scipy_splines():
    """Not-a-knot in w and periodic in φ: the very splines scipy builds."""
    from scipy.interpolate import CubicSpline, make_interp_spline
    spec = GridSpec((Band(0, 12, 0.5, 16),))
    rng = np.random.default_rng(1)
    vals = rng.normal(size=(25, 16))
    t = Table(spec, HY51, [(vals, vals * 0.5)])
    band = spec.bands[0]
    # along w at a node phase
    w = np.linspace(0, 12, 301)
    ref = make_interp_spline(band.omegas(), vals[:, 5], k=3)(w)
    assert np.max(np.abs(t.evaluate(w, band.phis()[5])[0] - ref)) < 1e-12
    # along φ at a node spin
    ph = np.linspace(0, math.pi, 301)
    y = np.append(vals[7], vals[7, 0])
    ref = CubicSpline(np.append(band.phis(), math.pi), y, bc_type="periodic")(ph)
    assert np.max(np.abs(t.evaluate(band.omegas()[7], ph)[0] - ref)) < 1e-12


def test_cubic_polynomials_in_w_are_exact():
    spec = GridSpec((Band(-3, 9, 0.75, 8),))
    t = synthetic(spec, lambda W, P: (0.2 * W**3 - W**2 + 3 + 0 * P, 0.01 * W + 0 * P))
    w = np.linspace(-3, 9, 131)
    assert np.max(np.abs(t.evaluate(w, 1.0)[0] - (0.2 * w**3 - w**2 + 3))) < 1e-10


def test_blend_is_c1_and_accurate():
    spec = GridSpec((Band(0, 30, 0.25, 32), Band(20, 60, 0.5, 32)))
    t = synthetic(spec, smooth)
    w = np.linspace(15, 35, 40001)
    for phi in (0.1, 1.3, 2.9):
        d, p = t.evaluate(w, phi)
        true = smooth(w, phi)[0]
        assert np.max(np.abs(d - true)) < 1e-4
        dd = np.gradient(d, w)
        assert np.max(np.abs(np.diff(dd))) < 1e-3        # no kink: C¹
        assert np.max(np.abs(np.diff(d))) < 1e-3          # no jump: C⁰


def test_outside_the_table_is_nan_never_extrapolated():
    spec = GridSpec((Band(0, 10, 0.5, 16),))
    t = synthetic(spec, smooth)
    d, p = t.evaluate([-1e-9, 0.0, 10.0, 10.0 + 1e-9, np.nan], [0.3] * 5)
    assert np.isnan(d[0]) and np.isnan(d[3]) and np.isnan(d[4])
    assert np.isfinite(d[1]) and np.isfinite(d[2])
    assert math.isnan(t.evaluate(11.0, 0.2)[0])


def test_subsample_and_pickle():
    spec = GridSpec((Band(0, 10, 0.25, 16), Band(6, 20, 0.25, 16)))
    t = synthetic(spec, smooth)
    s = t.subsample(2, 2)
    assert s.spec.bands[0].step == 0.5 and s.spec.bands[0].n_phi == 8
    b = s.spec.bands[1]
    W, PH = np.meshgrid(b.omegas(), b.phis(), indexing="ij")
    assert np.allclose(s.values[1][0], smooth(W, PH)[0])
    u = pickle.loads(pickle.dumps(t))
    assert np.array_equal(u.packed, t.packed) and u.key() == t.key()


# --------------------------------------------------------------------------- direct integration

def test_definitions_by_direct_integration():
    """dω and δφ of the table are those of docs/physics.md, and π-periodic in φ."""
    w, phi = 964.0, 0.8
    dw, dp = diagnostics.direct([w, w], [phi, phi + math.pi], body=HY51)
    p = planar.kernel_params(HY51)
    th0 = phi - math.pi * w
    th1, w1, st = planar.one_orbit(th0, w, p, 1e-12, 1e-12, 10_000_000)
    assert st == 0
    assert abs(dw[0] - (w1 - w)) < 1e-9
    assert abs(dp[0] - (th1 - th0 - math.pi * (w + w1))) < 1e-8
    assert abs(dw[1] - dw[0]) < 1e-8 and abs(dp[1] - dp[0]) < 1e-7


SMALL = GridSpec((Band(960.0, 968.0, 0.25, 16),), rtol=1e-12, atol=1e-12)


@pytest.fixture(scope="module")
def small_table(tmp_path_factory):
    d = tmp_path_factory.mktemp("tables")
    return bspline.load_or_build(HY51, "ci", spec=SMALL, cache_dir=d, progress=False,
                                verbose=False), d


def test_small_table_fidelity(small_table):
    t, _ = small_table
    with pytest.raises(ValueError, match="omega_range"):          # the body's, never a default
        diagnostics.fidelity(t, n_points=200)
    f = diagnostics.fidelity(t, n_points=200, omega_range=(960.5, 967.5), high=960.5, seed=3)
    # paper-mode requirement above 800 n: RMS <= 1e-4 n
    assert f["rms_high_n"] < 2e-5 and f["max_high_n"] < 1e-4
    assert f["dphi_rms_rad"] < 1e-4


def test_cache_roundtrip_corruption_and_key(small_table):
    t, d = small_table
    path = bspline.table_path(SMALL, HY51, cache_dir=d)
    assert path == t.path and path.exists()
    u = bspline.load_or_build(HY51, "ci", spec=SMALL, cache_dir=d, verbose=False)
    assert u.build_seconds is None and np.array_equal(u.packed, t.packed)
    # a different body or tolerance is a different file
    assert bspline.table_path(SMALL, HY51.replace(sigma=0.19), cache_dir=d) != path
    spec2 = GridSpec(SMALL.bands, rtol=1e-11, atol=1e-11)
    assert bspline.table_path(spec2, HY51, cache_dir=d) != path
    # corrupt: warned and rebuilt
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.warns(UserWarning, match="unusable"):
        v = bspline.load_or_build(HY51, "ci", spec=SMALL, cache_dir=d, progress=False,
                                 verbose=False)
    assert np.array_equal(v.packed, t.packed)
    assert bspline.load_or_build(HY51, "ci", spec=SMALL, cache_dir=d, verbose=False).build_seconds is None


def test_interrupted_build_resumes(tmp_path, monkeypatch):
    spec = GridSpec((Band(10.0, 14.0, 0.25, 8),), rtol=1e-10, atol=1e-10)   # 17 rows
    real = bspline.row_task
    calls = {"n": 0}

    def flaky(task):
        calls["n"] += 1
        if calls["n"] > 9:
            raise KeyboardInterrupt("killed")
        return real(task)

    flaky.__qualname__ = real.__qualname__          # the same job for the checkpoints
    flaky.__module__ = real.__module__
    monkeypatch.setattr(bspline, "row_task", flaky)
    with pytest.raises(KeyboardInterrupt):
        bspline.load_or_build(HY51, "ci", spec=spec, cache_dir=tmp_path, n_workers=1,
                             progress=False, verbose=False)
    assert not bspline.table_path(spec, HY51, cache_dir=tmp_path).exists()
    partial = [p for p in tmp_path.iterdir() if p.name.startswith("partial-")]
    assert len(partial) == 1
    saved = len(list(partial[0].rglob("batch-*.pkl")))
    assert 1 <= saved <= 9
    calls["n"] = -10_000                             # no more failures; count the rest

    t = bspline.load_or_build(HY51, "ci", spec=spec, cache_dir=tmp_path, n_workers=1,
                             progress=False, verbose=False)
    redone = calls["n"] + 10_000
    assert redone == 17 - saved                      # saved rows are not redone
    monkeypatch.setattr(bspline, "row_task", real)
    ref = bspline.build(spec, HY51, n_workers=2, progress=False)
    assert np.array_equal(ref.values[0][0], t.values[0][0])
    assert np.array_equal(ref.values[0][1], t.values[0][1])
    assert not any(p.name.startswith("partial-") for p in tmp_path.iterdir())


def test_refined_build_reuses_rows(tmp_path, monkeypatch):
    """A grid refined ×2 in w integrates only its new rows; the copied ones are bit for
    bit what integrating them again gives, so the table (and its key) is a full build's."""
    spec = GridSpec((Band(10.0, 16.0, 0.5, 8), Band(11.0, 20.0, 0.5, 8)), rtol=1e-10,
                    atol=1e-10)
    fine = spec.refine(2)
    assert [b.step for b in fine.bands] == [0.25, 0.25]
    assert [b.n_omega for b in fine.bands] == [25, 37]
    assert spec.refine([1, 2], [2, 1]).bands[0].n_phi == 16
    with pytest.raises(ValueError, match="integers >= 1"):
        spec.refine(0)
    coarse = bspline.build(spec, HY51, n_workers=1, progress=False)
    real = bspline.row_task
    seen = []

    def counting(task):
        seen.append(task[0])
        return real(task)

    monkeypatch.setattr(bspline, "row_task", counting)
    t = bspline.load_or_build(HY51, "ci", spec=fine, cache_dir=tmp_path, n_workers=1,
                             progress=False, verbose=False, reuse=coarse)
    # the new rows only: odd nodes of both bands (12 + 18), none of the 13 + 19 reused
    assert len(seen) == 30 and all((w - 10.0) % 0.5 == 0.25 for w in seen)
    assert t.info["n_orbits_reused"] == coarse.spec.n_points
    monkeypatch.setattr(bspline, "row_task", real)
    ref = bspline.build(fine, HY51, n_workers=1, progress=False)
    assert t.key() == ref.key()
    for (a, b), (c, d) in zip(t.values, ref.values):
        assert np.array_equal(a, c) and np.array_equal(b, d)
    other = GridSpec(spec.bands, rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError, match="tolerances"):
        bspline.build(other.refine(2), HY51, reuse=coarse, progress=False)


# ------------------------------------------------------------------ grids of any body

def test_the_spin_range_of_known_bodies():
    # The scan's sea against independent statements: 2006 HY51's sea ends near 1100 n
    # (the paper) and its retrograde sea reaches -234 n (the ODE walks of ground_truth);
    # at e = 0.98 the authors' script needs spins up to about 2300 n; 3200 Phaethon's
    # sea lies below about 115 n.
    from hy51lib.body import Body
    from hy51lib.maps import grid
    r = grid.spin_range(HY51)
    assert 1000 < r.sea_max < 1200 and -300 < r.sea_min < -200
    assert r.omega_max > 1500 and r.omega_min < -300 and r.orbits < 1000
    # beyond the range no kick reaches tol_n; inside, the largest kick exceeds it
    amps = dict(zip(r.omegas, r.amplitudes))
    assert all(a < r.tol_n for w, a in amps.items() if w > r.omega_max or w < r.omega_min)
    assert max(amps.values()) > 50
    assert 2000 < grid.spin_range(HY51.replace(e=0.98)).sea_max < 2500
    ph = grid.spin_range(Body(e=0.89, period=523.5, sigma=0.1))
    assert 100 < ph.sea_max < 130 and ph.omega_max < 300


def test_the_kick_is_linear_in_sigma_at_high_spin():
    # First-order perturbation theory: far above the sea the kick is proportional to
    # the torque, i.e. to sigma (independent of the scan's bookkeeping).
    from hy51lib.maps.grid import _largest_kick
    a1 = _largest_kick(HY51.replace(sigma=0.01), [1500.0], 16, 1e-12)[0]
    a2 = _largest_kick(HY51.replace(sigma=0.02), [1500.0], 16, 1e-12)[0]
    assert a2 / a1 == pytest.approx(2.0, rel=1e-3)


def test_a_body_gets_the_measured_grid_or_one_derived_from_it():
    from hy51lib.body import Body
    from hy51lib.maps import grid
    assert grid.grid_for(HY51, "paper") is grid.GRIDS["paper"]
    assert grid.grid_for(HY51.replace(name="renamed", a=None), "ci") is grid.GRIDS["ci"]
    ph = Body(e=0.89, period=523.5, sigma=0.1)
    r = grid.spin_range(ph)
    for mode in ("paper", "ci"):
        g = grid.grid_for(ph, mode)
        ref = grid.GRIDS[mode]
        assert g.omega_min <= r.omega_min and g.omega_max >= r.omega_max
        assert g.omega_max < ref.omega_max          # a smaller body of spins than HY51's
        # the mode's resolutions, band by band, and its tolerances
        assert {(b.step, b.n_phi) for b in g.bands} <= {(b.step, b.n_phi) for b in ref.bands}
        assert (g.rtol, g.atol) == (ref.rtol, ref.atol)
    assert bspline.table_path("ci", ph) != bspline.table_path("ci", HY51)
    with pytest.raises(ValueError, match="tol_n"):
        grid.spin_range(ph, tol_n=0.0)
    with pytest.raises(ValueError, match="mode"):
        grid.grid_for(ph, "fast")


def test_a_derived_grid_survives_the_convergence_studys_subsampling():
    # the moved bands' lengths are whole multiples of 4 steps: subsampled by the
    # convergence study's levels the bands keep their ends (and so their overlaps)
    from hy51lib.body import Body
    from hy51lib.maps import grid
    from hy51lib.publish import pipeline
    from hy51lib.studies import captures
    levels = {"paper": captures.DEFAULTS["convergence_levels"],
              "ci": pipeline.ci_parameters("captures")["convergence_levels"]}
    for body in (Body(e=0.89, period=523.5, sigma=0.1), HY51.replace(e=0.9)):
        for mode in ("paper", "ci"):
            g = grid.derive_grid(body, mode)
            for ko, kp in levels[mode]:
                s = g.subsample(ko, kp)
                assert [(b.omega_lo, b.omega_hi) for b in s.bands] == \
                    [(b.omega_lo, b.omega_hi) for b in g.bands]


def test_a_reloaded_table_is_the_built_one_body_included(tmp_path):
    # the file keeps every field of the body (a, name too): read back with bspline._read,
    # the table equals the one written, with the same body, not merely the same key
    from hy51lib.body import Body
    body = Body(e=0.95, period=800.0, sigma=0.15, a=1.7, name="a test body")
    spec = GridSpec((Band(100.0, 104.0, 0.5, 8),), rtol=1e-10, atol=1e-10)
    t = bspline.build(spec, body, n_workers=1, progress=False)
    f = tmp_path / "t.npz"
    bspline._write(t, f)
    u, key = bspline._read(f)
    assert u.body == body and u.body.name == body.name and u.body.a == 1.7
    assert key == bspline._table_key(spec, body)
    assert all(np.array_equal(a, c) and np.array_equal(b, d)
               for (a, b), (c, d) in zip(t.values, u.values))
