"""The half-orbit map (kind "halforbit"): exactly area-preserving at every spin.

References: a closed form (the standard map a known generating function makes), the
time-reversal symmetry of the planar equation (M⁻¹ = C M C, C: θ → −θ), finite
differences of the walker's own step, and fresh direct integrations of the equation of
motion, against which the B-spline table on the same grid is measured too.
"""
import math

import numpy as np
import pytest

from hy51lib import HY51, fastmap, maps
from hy51lib.maps import bspline, diagnostics, halforbit
from hy51lib.maps.grid import Band, GridSpec

#: Two bands of the real dynamics of 2006 HY51: the slow end, where the B-spline map's
#: det J is furthest from 1 and most of the published map's captures stall, and the
#: high-spin band of the 964:1 island.
LOW = GridSpec((Band(-2.0, 12.0, 0.1, 32),), rtol=1e-12, atol=1e-12)
HIGH = GridSpec((Band(955.0, 975.0, 0.25, 32),), rtol=1e-12, atol=1e-12)


def _map(spec):
    half = halforbit.build_half_table(spec, HY51, n_workers=2, progress=False)
    packed, info = halforbit.fit(half)
    return halforbit.HalfOrbitMap(half, packed, info)


@pytest.fixture(scope="module")
def low():
    return _map(LOW), bspline.build(LOW, HY51, n_workers=2, progress=False)


@pytest.fixture(scope="module")
def high():
    return _map(HIGH), bspline.build(HIGH, HY51, n_workers=2, progress=False)


def _points(m, n, seed, margin):
    rng = np.random.default_rng(seed)
    return (rng.uniform(m.omega_min + margin, m.omega_max - margin, n),
            rng.uniform(0.0, math.pi, n))


# --------------------------------------------------------------------------- closed form

def test_a_known_generating_function_gives_its_standard_map():
    """g = −(K/2) cos 2θ_p generates H1: θ_p = φ, w_p = w + K sin 2φ; with H2 = C H1⁻¹ C
    the orbit is the standard map w' = w + 2K sin 2φ, δφ = 0.  The fit of g to that
    table reproduces it to its interpolation error, and every kernel agrees."""
    K = 0.8
    spec = GridSpec((Band(0.0, 60.0, 0.5, 32), Band(50.0, 200.0, 1.0, 32)))
    half = halforbit.HalfTable.from_function(spec, lambda x, w: (K * np.sin(2 * x), 0 * w))
    m = halforbit.HalfOrbitMap(half, *halforbit.fit(half))
    w, ph = _points(m, 500, 0, 5.0)
    dw, dphi = m.evaluate(w, ph)
    assert np.max(np.abs(dw - 2 * K * np.sin(2 * ph))) < 1e-5
    assert np.max(np.abs(dphi)) < 1e-5
    thp, kick, lag, st = m.half_map(w, ph)
    assert np.all(st == 0)
    assert np.max(np.abs(np.angle(np.exp(2j * (thp - ph))))) < 1e-5
    assert np.max(np.abs(kick - K * np.sin(2 * ph))) < 1e-5
    # the blended bands stay one generating function: det J = 1 across the blend zone
    wz = np.linspace(50.5, 59.5, 200)
    _, det = m.jacobian(wz, np.linspace(0.1, 3.0, 200))
    assert np.max(np.abs(det - 1.0)) < 1e-12


def test_from_function_rejects_a_half_map_it_cannot_invert():
    spec = GridSpec((Band(0.0, 10.0, 1.0, 8),))
    with pytest.raises(ValueError, match="did not settle"):
        halforbit.HalfTable.from_function(spec, lambda x, w: (0 * x, 3.0 * np.sin(2 * x)))


# --------------------------------------------------------------------------- area

@pytest.mark.parametrize("which", ["low", "high"])
def test_every_step_preserves_area(which, request):
    """Analytic det J − 1 at 1000 random points is round-off, and the analytic J is the
    derivative of the walker's own step (central differences); the B-spline table on the
    same grid, measured the same way, is not area-preserving."""
    m, tab = request.getfixturevalue(which)
    w, ph = _points(m, 1000, 11, 0.6)
    J, det = m.jacobian(w, ph)
    ok = np.isfinite(det)
    assert ok.mean() > 0.95
    assert np.max(np.abs(det[ok] - 1.0)) < 1e-12
    # central differences of one walker step, in (phi, w) (unimodular change from (theta, w))
    h = 1e-5
    k = np.flatnonzero(ok)[:100]
    th = np.mod(ph[k] - math.pi * w[k], math.pi)

    def step(kind_map, t, x):
        thv, omv, _ = fastmap.iterate(kind_map, t, x, 1)
        return np.mod(thv[1] + math.pi * omv[1], math.pi), omv[1]

    def fd_det(kind_map, i):
        cols = []
        for dt, dx in ((h, 0.0), (0.0, h)):
            # perturb phi by dt at fixed w (theta moves with it), or w at fixed phi
            p1 = step(kind_map, th[i] + dt - math.pi * dx, w[k[i]] + dx)
            p0 = step(kind_map, th[i] - dt + math.pi * dx, w[k[i]] - dx)
            dphi = math.remainder(p1[0] - p0[0], math.pi)
            cols.append((dphi / (2 * h), (p1[1] - p0[1]) / (2 * h)))
        (a, c), (b, d) = cols
        return np.array([[a, b], [c, d]])

    err_map = max(np.max(np.abs(fd_det(m, i) - J[k[i]])) / np.max(np.abs(J[k[i]]))
                  for i in range(len(k)))
    assert err_map < 1e-5
    det_tab = np.array([np.linalg.det(fd_det(tab, i)) for i in range(len(k))])
    det_map = np.array([np.linalg.det(fd_det(m, i)) for i in range(len(k))])
    assert np.max(np.abs(det_map - 1.0)) < 1e-5
    assert np.max(np.abs(det_tab - 1.0)) > 10 * np.max(np.abs(det_map - 1.0))


def test_the_inverse_is_the_time_reversed_map(low):
    """M⁻¹ = C M C by construction (H2 = C H1⁻¹ C): one step from (−θ', ω') lands on
    (−θ, ω), to the solves' round-off."""
    m, _ = low
    rng = np.random.default_rng(3)
    n = 0
    for th, w in zip(rng.uniform(0, math.pi, 300), rng.uniform(0.0, 10.0, 300)):
        try:
            th1, w1 = halforbit.step(m, th, w)
            th2, w2 = halforbit.step(m, -th1, w1)
        except ValueError:            # the image left the band
            continue
        n += 1
        assert abs(math.remainder(th2 + th, math.pi)) < 1e-10
        assert abs(w2 - w) < 1e-10
    assert n > 250


# --------------------------------------------------------------------------- accuracy

def test_accuracy_against_direct_integration(low, high):
    """dω against fresh direct integrations (``diagnostics.fidelity``), beside the
    B-spline table on the same grid: at the slow end the half-orbit map is the more
    accurate (measured 5.7e-4 n RMS against 2.9e-3 n), in the 964:1 band within a
    factor 2 of it (1.2e-6 n against 0.8e-6 n)."""
    for (m, tab), rng, bound, factor in ((low, (0.0, 10.0), 2e-3, 1.0),
                                         (high, (957.0, 973.0), 4e-6, 2.0)):
        f_map = diagnostics.fidelity(m, n_points=200, omega_range=rng, high=rng[0])
        f_tab = diagnostics.fidelity(tab, reference=f_map)
        ok = np.isfinite(f_map["dw_table"])          # images inside the band
        assert ok.mean() > 0.95
        e_map = f_map["dw_table"][ok] - f_map["dw_direct"][ok]
        e_tab = f_tab["dw_table"][ok] - f_tab["dw_direct"][ok]
        rms_map, rms_tab = (float(np.sqrt(np.mean(e ** 2))) for e in (e_map, e_tab))
        assert rms_map < bound
        assert rms_map < factor * rms_tab


# --------------------------------------------------------------------------- walker, API

def test_the_walker_follows_the_step(high):
    """50 orbits in the 964:1 island: the walker (seeded solves) and ``step`` (unseeded)
    solve the same equations to round-off."""
    m, _ = high
    th, om, _ = fastmap.iterate(m, 0.0, 964.02, 50)
    t, w = 0.0, 964.02
    for k in range(1, 51):
        t, w = halforbit.step(m, t, w)
        assert abs(w - om[k]) < 1e-9 and abs(math.remainder(t - th[k], math.pi)) < 1e-9
    assert 963.5 < om.min() and om.max() < 964.5                 # stays in the island


def test_bad_input(low):
    m, tab = low
    with pytest.raises(ValueError, match="HalfOrbitMap"):
        halforbit.step(tab, 0.0, 1.0)
    with pytest.raises(ValueError, match="omega"):
        halforbit.step(m, 0.0, 50.0)
    with pytest.raises(ValueError, match="theta"):
        halforbit.step(m, float("nan"), 1.0)
    with pytest.raises(ValueError, match="lam"):
        halforbit.fit(m.half, lam=0.0)
    with pytest.raises(ValueError, match="half must be"):
        halforbit.fit(tab)
    with pytest.raises(ValueError, match="seam"):
        maps.load("halforbit", HY51, "ci", seam=800.0)
    with pytest.raises(ValueError, match="shape"):
        halforbit.HalfTable(LOW, HY51, [(np.zeros((3, 3)),) * 3])
