"""The published map (``hy51lib.published``): FITPACK evaluator, table, walker."""
import math
import warnings

import numpy as np
import pytest

from hy51lib import HY51, fastmap, planar
from hy51lib.maps import published
from hy51lib.fastmap import CaptureDetector
from hy51lib.core.detector import phis_of
from hy51lib.maps.published import PublishedGrid, PublishedTable

GRID = PublishedGrid(-20.0, 120.0, 141, 31)


def kicks(W, PH):
    """A chaotic-looking synthetic map (not physics): strong at low spin, weak above."""
    return (4.0 * np.exp(-np.abs(W) / 40.0) * np.sin(2 * PH + 0.07 * W) - 0.001 * (W - 50.0),
            0.05 * np.cos(2 * PH + 0.01 * W) * np.exp(-np.abs(W) / 60.0))


@pytest.fixture(scope="module")
def table():
    return PublishedTable.from_function(GRID, kicks)


@pytest.fixture(scope="module")
def noisy():
    """Rough node values, so that the spline is far from any low-order polynomial."""
    rng = np.random.default_rng(5)
    W, PH = np.meshgrid(GRID.omegas(), GRID.phis(), indexing="ij")
    return PublishedTable(GRID, HY51, np.sin(3 * PH) * W + rng.standard_normal(W.shape),
                          np.cos(PH) + 0.1 * rng.standard_normal(W.shape))


# --------------------------------------------------------------------------- evaluator

def test_evaluator_matches_scipy(noisy):
    """The numba FITPACK port against RectBivariateSpline.ev at random points, the
    nodes and the corners of the domain."""
    rng = np.random.default_rng(1)
    w = np.concatenate([rng.uniform(-20, 120, 20000), GRID.omegas()[::7], [-20.0, 120.0, -20.0, 120.0]])
    ph = np.concatenate([rng.uniform(0, math.pi, 20000), GRID.phis()[np.arange(w.size - 20004) % GRID.n_phi],
                         [0.0, 0.0, math.pi, math.pi]])
    dw, dp = noisy.evaluate(w, ph)
    s_dw, s_dp = noisy.scipy_splines
    ref_w, ref_p = s_dw.ev(w, ph), s_dp.ev(w, ph)
    scale_w, scale_p = np.abs(ref_w).max(), np.abs(ref_p).max()
    assert np.max(np.abs(dw - ref_w)) <= 1e-12 * scale_w
    assert np.max(np.abs(dp - ref_p)) <= 1e-12 * scale_p


def test_evaluator_clamps_like_fitpack(noisy):
    """Outside the knot range FITPACK (hence Dierckx ``evaluate``) clamps to the edge;
    the raw kernel reproduces that (the public API refuses such points instead)."""
    args = noisy.kernel_args[:8]
    s_dw, s_dp = noisy.scipy_splines
    for x, y in [(-30.0, 1.0), (150.0, 2.0), (40.0, -0.4), (40.0, 3.5), (-25.0, 4.0)]:
        d, p = published.spline_eval(*args, x, y)
        assert d == pytest.approx(float(s_dw.ev(x, y)), rel=1e-12, abs=1e-12)
        assert p == pytest.approx(float(s_dp.ev(x, y)), rel=1e-12, abs=1e-12)
        xc, yc = min(max(x, -20.0), 120.0), min(max(y, 0.0), math.pi)
        assert d == noisy.evaluate(xc, yc)[0]


def test_spline_interpolates_nodes_and_is_not_periodic(noisy):
    W, PH = np.meshgrid(GRID.omegas(), GRID.phis(), indexing="ij")
    dw, dp = noisy.evaluate(W, PH)
    assert np.max(np.abs(dw - noisy.dw)) < 1e-9 * np.abs(noisy.dw).max()
    assert np.max(np.abs(dp - noisy.dphi)) < 1e-9 * np.abs(noisy.dphi).max()
    # rough data: the slopes at φ = 0 and φ = π differ (no periodicity is imposed)
    e = 1e-6
    w = 50.3
    left = (noisy.evaluate(w, e)[0] - noisy.evaluate(w, 0.0)[0]) / e
    right = (noisy.evaluate(w, math.pi)[0] - noisy.evaluate(w, math.pi - e)[0]) / e
    assert abs(left - right) > 1e-3


def test_evaluate_rejects_outside(table):
    with pytest.raises(ValueError, match="omega"):
        table.evaluate(121.0, 1.0)
    with pytest.raises(ValueError, match="phi"):
        table.evaluate(10.0, -0.1)
    with pytest.raises(ValueError, match="phi"):
        table.evaluate(10.0, np.nan)


# --------------------------------------------------------------------------- table

def test_nodes_reproduce_direct_integration():
    """Each node is one orbit from θ(−T/2) = φ − π ω: checked against an independent
    integration (``planar.aphelion_section`` from the unreduced angle)."""
    g = PublishedGrid(-300.0, 964.0, 4, 5, rtol=1e-12)
    t = published.build(g, HY51, n_workers=2, progress=False)
    for i, w in enumerate(g.omegas()):
        for j, ph in enumerate(g.phis()):
            th0 = ph - math.pi * w
            th, om = planar.aphelion_section(th0, w, 1, HY51, rtol=1e-12)
            assert t.dw[i, j] == pytest.approx(om[1] - om[0], abs=1e-7)
            assert t.dphi[i, j] == pytest.approx(th[1] - th[0] - math.pi * (om[0] + om[1]), abs=1e-6)
    # φ = 0 and φ = π are the same orientation: equal values, integrated twice
    np.testing.assert_allclose(t.dw[:, 0], t.dw[:, -1], atol=1e-7)
    assert np.max(np.abs(t.dw)) > 1.0          # the impulse at low spin is not trivial


def test_load_or_build_caches(tmp_path):
    g = PublishedGrid(900.0, 1000.0, 4, 4, rtol=1e-10)
    a = published.load_or_build(g, cache_dir=tmp_path, n_workers=1, progress=False, verbose=False)
    b = published.load_or_build(g, cache_dir=tmp_path, n_workers=1, progress=False, verbose=False)
    assert b.path == a.path and a.path.exists()
    assert np.array_equal(a.dw, b.dw) and np.array_equal(a.dphi, b.dphi)
    assert b.key() == a.key()
    other = published.table_path(PublishedGrid(900.0, 1000.0, 4, 4, rtol=1e-11), cache_dir=tmp_path)
    assert other != a.path


# --------------------------------------------------------------------------- walker

def julia_like(table, theta0, w0, n):
    """The notebook's iteration written out with scipy: θ mod 2π, φ = mod(θ + π w, π)."""
    s_dw, s_dp = table.scipy_splines
    th, w = theta0, w0
    ws, ths = [w], [th]
    for _ in range(n):
        ph = np.mod(th + math.pi * w, math.pi)
        d, p = float(s_dw.ev(w, ph)), float(s_dp.ev(w, ph))
        w1 = w + d
        th = np.mod(th + math.pi * (w + w1) + p, 2 * math.pi)
        w = w1
        ws.append(w)
        ths.append(th)
    return np.array(ths), np.array(ws)


def phi_carried(table, theta0, w0, n):
    """The same recurrence carried in φ with the kernel's arithmetic, with scipy."""
    s_dw, s_dp = table.scipy_splines
    ph = float(phis_of(np.array([theta0]), np.array([w0]))[0])
    w = w0
    out = [w]
    for _ in range(n):
        d, p = float(s_dw.ev(w, ph)), float(s_dp.ev(w, ph))
        w1 = w + d
        x = ph + 2.0 * math.pi * w1 + p
        ph = x - math.pi * math.floor(x * (1.0 / math.pi))
        w = w1
        out.append(w)
    return np.array(out)


def test_walk_agrees_with_scipy_iteration(table):
    """1000 orbits of a chaotic walk: every step is the scipy step from the same state
    (to rounding: the jitted sum is ordered differently from FITPACK's), and the walk
    follows the φ-carried scipy iteration for as long as rounding lets a chaotic orbit:
    a one-ulp difference grows to ~1e-10 n within 6 orbits of this map, so the two are
    compared over those only."""
    th, om, _ = fastmap.iterate(table, 0.7, 30.0, 1000)
    ph = phis_of(th, om)      # the carried φ to ~1e-13 rad (a rounding of it)
    s_dw, s_dp = table.scipy_splines
    d_ref = s_dw.ev(om[:-1], ph[:-1])
    p_ref = s_dp.ev(om[:-1], ph[:-1])
    np.testing.assert_allclose(om[1:], om[:-1] + d_ref, rtol=0, atol=1e-10)
    ph_ref = np.mod(ph[:-1] + 2 * math.pi * om[1:] + p_ref, math.pi)
    dph = np.mod(ph[1:] - ph_ref + 1.0, math.pi) - 1.0
    assert np.max(np.abs(dph)) < 1e-11
    ref = phi_carried(table, 0.7, 30.0, 1000)
    np.testing.assert_allclose(om[:6], ref[:6], rtol=0, atol=1e-9)
    assert np.ptp(om) > 10.0                   # it did wander


def test_phi_carrying_is_the_notebook_recurrence():
    """In a regular region the θ-mod-2π form of the notebook and the φ form agree to
    rounding over 1000 orbits (they are one map, rounded differently)."""
    g = PublishedGrid(40.0, 60.0, 41, 21)
    t = PublishedTable.from_function(g, lambda W, P: (0.01 * np.sin(2 * P), 1e-3 * np.cos(2 * P)))
    th, om, _ = fastmap.iterate(t, 0.3, 50.1, 1000)
    th_j, om_j = julia_like(t, 0.3, 50.1, 1000)
    np.testing.assert_allclose(om, om_j, rtol=0, atol=1e-9)
    d = np.mod(th - th_j + math.pi / 2, math.pi) - math.pi / 2
    assert np.max(np.abs(d)) < 1e-8


def test_walk_many_matches_iterate_and_lanes(table):
    rng = np.random.default_rng(3)
    th0 = rng.uniform(0, math.pi, 11)
    w0 = rng.uniform(0.0, 100.0, 11)
    det = CaptureDetector(quiet_orbits=10 ** 9)
    runs = [fastmap.walk_many(table, th0, w0, 3000, det, keep=50, lanes=L) for L in (1, 3, 8)]
    for q in range(11):
        r = runs[0][q]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")     # the walks that leave the table
            th, om, _ = fastmap.iterate(table, th0[q], w0[q], r.n_orbits)
        # a walk ends with the first state outside the table, iterate before it
        cut = -1 if r.reason == "left_table" else None
        lo, lt = r.last_omega[:cut], r.last_theta[:cut]
        assert lo[-1] == om[-1] and (cut or r.theta == th[-1])
        np.testing.assert_array_equal(lo, om[-lo.size:])
        d = np.mod(lt - th[-lo.size:] + 1.0, math.pi) - 1.0
        assert np.max(np.abs(d)) < 1e-9
        for other in runs[1:]:
            o = other[q]
            assert (o.omega, o.theta, o.n_orbits, o.reason, o.omega_min, o.omega_max) == \
                   (r.omega, r.theta, r.n_orbits, r.reason, r.omega_min, r.omega_max)
            assert np.array_equal(o.last_theta, r.last_theta)


def test_capture_and_left_table():
    g = PublishedGrid(0.0, 100.0, 11, 5)
    still = PublishedTable.from_function(g, lambda W, P: (0 * W, 0 * W))
    r = fastmap.walk(still, 0.1, 50.0, 10_000, CaptureDetector(quiet_orbits=100))
    assert r.reason == "captured" and r.capture_orbit == 0 and r.n_orbits == 100
    up = PublishedTable.from_function(g, lambda W, P: (1.0 + 0 * W, 0 * W))
    r = fastmap.walk(up, 0.1, 95.5, 10_000, CaptureDetector(quiet_orbits=100), keep=4)
    assert r.reason == "left_table" and r.n_orbits == 5 and r.omega > 100.0
    np.testing.assert_allclose(r.last_omega, [96.5, 97.5, 98.5, 99.5, 100.5])   # K + 1 states
    r = fastmap.walk(up, 0.1, 100.5, 10, CaptureDetector(quiet_orbits=100))
    assert r.reason == "left_table" and r.n_orbits == 0
    r = fastmap.walk(up, 0.1, 10.0, 7)
    assert r.reason == "max_orbits" and r.n_orbits == 7 and r.omega == 17.0


def drift(W, PH):
    """ω climbs by exactly 0.37 n per orbit whatever φ (δφ alone depends on φ): a walk
    leaves the top of the table (120 n) after a number of orbits fixed by its ω0."""
    return 0.37 + 0 * W, 0.3 * np.sin(2 * PH) + 0.1 * np.cos(4 * PH + 0.02 * W)


def test_ensemble_reproducible_across_workers(table):
    """Ensembles are bit for bit the same whatever the workers, groups and lanes: on the
    chaotic map, and on one whose walks have different lengths by construction, so that
    lanes finish and refill at different orbits (the property under test)."""
    kw = dict(detector=CaptureDetector(quiet_orbits=300), keep=20, omega_range=(0.0, 100.0),
              progress=False)
    climb = PublishedTable.from_function(GRID, drift)
    for m in (table, climb):
        a = fastmap.run_ensemble(m, 9, 20_000, 11, n_workers=1, group_size=9, lanes=1, **kw)
        b = fastmap.run_ensemble(m, 9, 20_000, 11, n_workers=2, group_size=2, lanes=4, **kw)
        assert [r["trial"] for r in a] == list(range(9))
        for x, y in zip(a, b):
            for k in x:
                if isinstance(x[k], np.ndarray):
                    assert np.array_equal(x[k], y[k])
                else:
                    assert x[k] == y[k]
    # the climbing walks: each leaves the table after ceil((120 - ω0) / 0.37) orbits (up
    # to one orbit of rounding at the edge): the seeded starts give walks of many lengths
    n = np.array([r["n_orbits"] for r in a])
    expect = np.ceil((120.0 - np.array([r["omega0"] for r in a])) / 0.37)
    assert all(r["reason"] == "left_table" for r in a)
    assert np.all(np.abs(n - expect) <= 1) and len(set(n)) > 5


def test_initial_states_are_fastmap_ones(table):
    res = fastmap.run_ensemble(table, 4, 10, 2006, omega_range=(0.0, 100.0), progress=False,
                                 keep=4)
    th0, w0 = fastmap.initial_states(2006, range(4), (0.0, 100.0))
    assert np.array_equal([r["theta0"] for r in res], th0)
    assert np.array_equal([r["omega0"] for r in res], w0)


# --------------------------------------------------------------------------- bad inputs

@pytest.mark.parametrize("kw, word", [
    (dict(n_omega=3), "n_omega"), (dict(n_phi=2.5), "n_phi"),
    (dict(omega_lo=5.0, omega_hi=5.0), "omega_lo"), (dict(omega_hi=np.inf), "omega_hi"),
    (dict(rtol=1.0), "rtol")])
def test_bad_grid(kw, word):
    with pytest.raises(ValueError, match=word):
        PublishedGrid(**kw)


def test_bad_inputs(table):
    with pytest.raises(ValueError, match="dw"):
        PublishedTable(GRID, HY51, np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="table"):
        fastmap.walk_many(object(), [0.0], [1.0], 10)
    with pytest.raises(ValueError, match="same length"):
        fastmap.walk_many(table, [0.0, 1.0], [1.0], 10)
    with pytest.raises(ValueError, match="finite"):
        fastmap.walk_many(table, [np.nan], [1.0], 10)
    with pytest.raises(ValueError, match="max_orbits"):
        fastmap.walk_many(table, [0.0], [1.0], 0)
    with pytest.raises(ValueError, match="keep"):
        fastmap.walk_many(table, [0.0], [1.0], 10, keep=2)
    with pytest.raises(ValueError, match="detector"):
        fastmap.walk_many(table, [0.0], [1.0], 10, detector=2.0)
    with pytest.raises(ValueError, match="omega0"):
        fastmap.iterate(table, 0.0, 500.0, 10)
    with pytest.raises(ValueError, match="omega_range"):
        fastmap.run_ensemble(table, 2, 10, 0, omega_range=(0.0, 970.0), progress=False)
    with pytest.raises(ValueError, match="master_seed"):
        fastmap.run_ensemble(table, 2, 10, -1, omega_range=(0.0, 10.0), progress=False)
    with pytest.raises(ValueError, match="grid"):
        published.build("paper")


def test_ensemble_in_stages_is_one_ensemble(table):
    kw = dict(detector=CaptureDetector(quiet_orbits=300), keep=10, omega_range=(0.0, 100.0),
              progress=False)
    whole = fastmap.run_ensemble(table, 6, 5_000, 4, **kw)
    parts = (fastmap.run_ensemble(table, 2, 5_000, 4, **kw)
             + fastmap.run_ensemble(table, 4, 5_000, 4, first_trial=2, **kw))
    assert [r["trial"] for r in parts] == list(range(6))
    assert [(r["omega"], r["n_orbits"]) for r in parts] == [(r["omega"], r["n_orbits"]) for r in whole]
