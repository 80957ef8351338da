import dataclasses
import math

import numpy as np
import pytest

from hy51lib import HY51, classify, fastmap, planar
from hy51lib.maps import bspline, diagnostics
from hy51lib.fastmap import CaptureDetector, capture_update
from hy51lib.maps.bspline import Table
from hy51lib.maps.grid import Band, GridSpec




def synthetic(spec, f, body=HY51):
    """A table of the kicks ``f`` on ``spec`` (synthetic, not physics: 2006 HY51 only
    labels it)."""
    return Table.from_function(spec, f, body)


# A chaotic-looking synthetic map over two bands (values are not physics).
SPEC = GridSpec((Band(0.0, 60.0, 0.5, 16), Band(50.0, 200.0, 1.0, 12)))


def kicks(W, PH):
    return (3.0 * np.exp(-W / 80.0) * np.sin(2 * PH + 0.05 * W) - 0.002 * (W - 100.0),
            0.05 * np.cos(2 * PH) * np.exp(-W / 60.0))


def kernel_phi(th, w):
    """φ = (θ + π w) mod π exactly as the kernel rounds it."""
    phi = th + math.pi * w
    return phi - math.pi * math.floor(phi * (1.0 / math.pi))


@pytest.fixture(scope="module")
def table():
    return synthetic(SPEC, kicks)


# --------------------------------------------------------------------------- detector

def test_capture_update_semantics():
    """The published detector: the centre moves only while the spin is out of the band."""
    band, rate, quiet = 2.0, 0.1, 5
    c, on, cap = capture_update(10.0, 0, 1, 11.5, band, rate, quiet)
    assert (c, on, cap) == (10.0, 0, False)              # inside: the centre stays
    c, on, cap = capture_update(10.0, 0, 3, 12.5, band, rate, quiet)
    assert c == pytest.approx(10.1) and on == 4 and not cap   # outside: step, new run at 4
    c, on, cap = capture_update(10.0, 0, 3, 7.0, band, rate, quiet)
    assert c == pytest.approx(9.9) and on == 4 and not cap
    c, on, cap = capture_update(12.5, 4, 8, 12.0, band, rate, quiet)
    assert not cap and on == 4                           # 8 - 4 < quiet
    c, on, cap = capture_update(12.5, 4, 9, 12.0, band, rate, quiet)
    assert cap and on == 4                               # 9 - 4 >= quiet


def test_slow_drift_is_not_a_capture():
    """A steady drift of 0.01 n per orbit leaves any fixed ±2 n band: never captured,
    although it is slower than the centre's step (0.024 n per orbit)."""
    spec = GridSpec((Band(0.0, 200.0, 1.0, 8),))
    t = synthetic(spec, lambda W, P: (0.01 + 0 * W, 0 * W))
    r = fastmap.walk(t, 0.0, 10.0, 15_000, CaptureDetector(quiet_orbits=1000))
    assert r.reason == "max_orbits"


def test_detector_defaults_follow_physics_md():
    d = CaptureDetector()
    assert d.band_n == 2.0 and d.quiet_orbits == 200_000
    n = 2 * math.pi / (4.17 * 365.25)
    assert d.rate_n(HY51) == pytest.approx(1e-4 / n, rel=1e-12)
    assert d.rate_n(HY51) == pytest.approx(0.024241, rel=1e-4)
    with pytest.raises(ValueError):
        CaptureDetector(band_n=0)
    with pytest.raises(ValueError):
        CaptureDetector(quiet_orbits=0)


def test_free_rotation_is_captured_at_once():
    spec = GridSpec((Band(0.0, 20.0, 1.0, 8),))
    t = synthetic(spec, lambda W, P: (0 * W, 0 * W))
    r = fastmap.walk(t, 0.3, 7.25, 10_000, CaptureDetector(quiet_orbits=500), keep=50)
    assert r.reason == "captured" and r.capture_orbit == 0 and r.n_orbits == 500
    assert r.omega == 7.25 and r.omega_min == r.omega_max == 7.25
    # θ advances by 2π w per orbit; last_theta is unwrapped, of K + 1 aphelia
    assert r.last_theta.size == 51
    assert np.allclose(np.diff(r.last_theta), 2 * math.pi * 7.25, rtol=0, atol=1e-9)
    assert r.theta == pytest.approx((0.3 + 500 * 2 * math.pi * 7.25) % math.pi, abs=1e-8)


def test_leaving_the_table_stops_never_extrapolates():
    spec = GridSpec((Band(0.0, 20.0, 1.0, 8),))
    t = synthetic(spec, lambda W, P: (0.7 + 0 * W, 0 * W))
    r = fastmap.walk(t, 0.0, 1.0, 10_000, CaptureDetector(band_n=0.1, quiet_orbits=10**6))
    assert r.reason == "left_table" and r.n_orbits == 28 and r.omega > 20.0
    assert r.omega_max == r.omega                       # the last state, just outside
    with pytest.warns(UserWarning, match="left the table"):
        th, om, k = fastmap.iterate(t, 0.0, 1.0, 100)
    assert om.size == 28 and np.all(om <= 20.0)
    r0 = fastmap.walk(t, 0.0, 25.0, 10)                 # starts outside
    assert r0.reason == "left_table" and r0.n_orbits == 0


# --------------------------------------------------------------------------- the map itself

def test_one_step_is_the_map_of_physics_md(table):
    rng = np.random.default_rng(2)
    for _ in range(50):
        th, w = rng.uniform(0, math.pi), rng.uniform(10, 190)
        thv, omv, _ = fastmap.iterate(table, th, w, 1)
        phi = kernel_phi(th, w)
        dw, dphi = table.evaluate(w, phi)
        assert omv[1] == w + dw                          # bit for bit (same arithmetic)
        expect = (th + math.pi * (w + omv[1]) + dphi) % math.pi
        assert abs(thv[1] - expect) < 1e-9


def test_iterate_walk_and_lanes_are_the_same_trajectory(table):
    det = CaptureDetector(quiet_orbits=10**9)
    th0, w0 = 1.234, 37.5
    th, om, k = fastmap.iterate(table, th0, w0, 20_000)
    r = fastmap.walk(table, th0, w0, 20_000, det, keep=100)
    assert r.reason == "max_orbits" and r.n_orbits == 20_000
    assert r.omega == om[-1] and r.theta == th[-1]
    assert np.array_equal(r.last_omega, om[-101:])
    assert np.allclose(np.mod(r.last_theta, math.pi), th[-101:], atol=1e-6)
    assert r.omega_min == om.min() and r.omega_max == om.max()
    # decimated recording: the same states
    th2, om2, k2 = fastmap.iterate(table, th0, w0, 20_000, stride=7, start=3)
    assert np.array_equal(k2, np.arange(3, 20_001, 7)) and np.array_equal(om2, om[3::7])
    # lanes: interleaving does not change any trajectory
    rng = np.random.default_rng(0)
    ths, ws = rng.uniform(0, math.pi, 9), rng.uniform(0, 150, 9)
    one = [fastmap.walk(table, a, b, 5_000, CaptureDetector(quiet_orbits=300), keep=20)
           for a, b in zip(ths, ws)]
    for lanes in (1, 3, 4, 16):
        many = fastmap.walk_many(table, ths, ws, 5_000, CaptureDetector(quiet_orbits=300),
                                 keep=20, lanes=lanes)
        for a, b in zip(one, many):
            assert (a.omega, a.theta, a.n_orbits, a.reason, a.capture_orbit) == \
                   (b.omega, b.theta, b.n_orbits, b.reason, b.capture_orbit)
            assert np.array_equal(a.last_omega, b.last_omega)


@pytest.mark.parametrize("n", [1, 3, 49, 50, 51, 99, 100, 101, 149, 150, 333])
def test_last_states_are_replayed_exactly_at_every_snapshot_phase(table, n):
    """The kernel keeps a snapshot every `keep` orbits and walk_many replays the last
    `keep` orbits from one; whatever the phase of the stop against the snapshots, the
    last states must be those the recording loop sees (an independent path)."""
    th0, w0, keep = 0.3, 120.0, 50
    th, om, _ = fastmap.iterate(table, th0, w0, n)
    r = fastmap.walk(table, th0, w0, n, CaptureDetector(quiet_orbits=10**9), keep=keep)
    m = min(n, keep)
    assert r.n_orbits == n and r.last_omega.size == m + 1
    assert np.array_equal(r.last_omega, om[-(m + 1):])
    assert np.allclose(np.mod(r.last_theta, math.pi), th[-(m + 1):], atol=1e-9)
    # the unwrapped rotation adds up the per-orbit turns: ≈ π (w + w') per orbit
    turns = np.diff(r.last_theta)
    assert np.all(np.abs(turns - math.pi * (om[-(m + 1):-1] + om[-m:])) < 1.0)


def test_one_step_is_the_tables_evaluation(table):
    """The walker's step is the table's evaluation (``core.bspline.eval_packed``), bit for
    bit, including inside the blend zone of two bands."""
    rng = np.random.default_rng(5)
    w = np.concatenate([rng.uniform(10, 190, 300), rng.uniform(50, 60, 300)])
    th = rng.uniform(0, math.pi, w.size)
    for a, b in zip(th, w):
        _, om, _ = fastmap.iterate(table, a, b, 1)
        d, _ = table.evaluate(b, kernel_phi(a, b))
        assert om[1] == b + d


# --------------------------------------------------------------------------- every kind

@pytest.fixture(scope="module")
def maps(table):
    """The same synthetic dynamics as each kind of fast map: the B-spline table, the
    area-preserving map fitted to it (seam 60 n) and a published-style FITPACK table;
    and the equation of motion of 2006 HY51 on the same domain (other dynamics: the
    walker's protocol is what is tested); and a half-orbit map of a standard-map-like
    generating function on the same bands (g = −0.75 exp(−w/80) cos 2θ_p)."""
    from hy51lib.maps import halforbit, ode, published, symplectic
    g = published.PublishedGrid(0.0, 200.0, 401, 33)
    half = halforbit.HalfTable.from_function(
        SPEC, lambda x, w: (1.5 * np.exp(-w / 80.0) * np.sin(2 * x),
                            0.009375 * np.exp(-w / 80.0) * np.cos(2 * x)))
    return {"bspline": table, "symplectic": symplectic.build(table, seam=60.0),
            "published": published.PublishedTable.from_function(g, kicks),
            "ode": ode.OdeMap(HY51, 1e-10, (0.0, 200.0)),
            "halforbit": halforbit.HalfOrbitMap(half, *halforbit.fit(half))}


@pytest.mark.parametrize("kind", fastmap.KINDS)
def test_every_kind_walks_through_the_one_walker(maps, kind):
    """Each kind: lanes change nothing, ``iterate`` is the walk's trajectory, the last
    states are the walk's, and an ensemble's trials start where the B-spline ones do
    whatever the workers."""
    m = maps[kind]
    assert m.kind == kind
    rng = np.random.default_rng(5)
    th0, w0 = rng.uniform(0, math.pi, 9), rng.uniform(70.0, 190.0, 9)
    w0[4] = 250.0                                      # starts outside: stops at once
    det = CaptureDetector(quiet_orbits=400)
    a = fastmap.walk_many(m, th0, w0, 3000, det, keep=40, lanes=1)
    b = fastmap.walk_many(m, th0, w0, 3000, det, keep=40, lanes=8)
    assert [(x.omega, x.theta, x.n_orbits, x.reason) for x in a] == \
           [(x.omega, x.theta, x.n_orbits, x.reason) for x in b]
    assert a[4].reason == "left_table" and a[4].n_orbits == 0 and a[4].omega == 250.0
    for q in range(9):
        r = a[q]
        if r.reason == "left_table":
            continue
        _, om, orb = fastmap.iterate(m, th0[q], w0[q], r.n_orbits)
        assert orb[-1] == r.n_orbits and om[-1] == r.omega
        np.testing.assert_array_equal(om[-r.last_omega.size:], r.last_omega)
    kw = dict(detector=det, keep=10, omega_range=(70.0, 190.0), progress=False)
    e1 = fastmap.run_ensemble(m, 6, 2000, 7, n_workers=1, group_size=6, lanes=2, **kw)
    e2 = fastmap.run_ensemble(m, 6, 2000, 7, n_workers=2, group_size=2, lanes=3, **kw)
    assert [(x["omega"], x["n_orbits"]) for x in e1] == [(x["omega"], x["n_orbits"]) for x in e2]
    ref = fastmap.initial_states(7, range(6), (70.0, 190.0))
    assert np.array_equal([x["omega0"] for x in e1], ref[1])


def test_kinds_differ_where_their_maps_do(maps):
    """Above the seam the symplectic map is its own map (not the table's), below it is
    the table's, bit for bit; the published interpolant differs from both."""
    t, s = maps["bspline"], maps["symplectic"]
    run = {k: fastmap.iterate(maps[k], 0.4, 120.0, 200)[1] for k in maps if k != "ode"}
    assert not np.array_equal(run["bspline"], run["symplectic"])
    assert not np.array_equal(run["bspline"], run["published"])
    low = [fastmap.iterate(m, 0.4, 20.0, 50)[1] for m in (t, s)]
    np.testing.assert_array_equal(low[0][:10], low[1][:10])


def test_load_kind_is_validated():
    from hy51lib import maps
    with pytest.raises(ValueError, match="kind"):
        maps.load("cubic", HY51, "ci")
    with pytest.raises(ValueError, match="fast map of kind"):
        fastmap.walk_many(object(), [0.0], [1.0], 10)


def test_inputs_are_validated(table):
    with pytest.raises(ValueError):
        fastmap.iterate(table, 0.0, 500.0, 10)
    with pytest.raises(ValueError):
        fastmap.walk(table, float("nan"), 10.0, 10)
    with pytest.raises(ValueError):
        fastmap.walk(table, 0.0, 10.0, 0)
    with pytest.raises(ValueError):
        fastmap.walk("table", 0.0, 10.0, 10)
    with pytest.raises(ValueError):
        fastmap.run_ensemble(table, 4, 10, omega_range=(0, 500))


# --------------------------------------------------------------------------- against the ODE

@pytest.fixture(scope="module")
def table964(tmp_path_factory):
    spec = GridSpec((Band(958.0, 970.0, 0.25, 16),), rtol=1e-12, atol=1e-12)
    return bspline.load_or_build(HY51, "ci", spec=spec, cache_dir=tmp_path_factory.mktemp("t"),
                                progress=False, verbose=False)


def test_map_step_against_direct_integration(table964):
    rng = np.random.default_rng(7)
    p = planar.kernel_params(HY51)
    for _ in range(20):
        th, w = rng.uniform(0, math.pi), rng.uniform(959, 969)
        thv, omv, _ = fastmap.iterate(table964, th, w, 1)
        th1, w1, st = planar.one_orbit(th, w, p, 1e-12, 1e-12, 10_000_000)
        assert abs(omv[1] - w1) < 2e-5
        d = (thv[1] - th1) % math.pi
        assert min(d, math.pi - d) < 2e-4


def test_964_resonance_is_captured_and_classified(table964):
    # aligned 964:1: θ_ap ≈ 0, ω_ap ≈ 964 n is inside the island (paper Fig. 3)
    r = fastmap.walk(table964, 0.0, 964.0, 50_000, CaptureDetector(quiet_orbits=20_000),
                     keep=400)
    assert r.reason == "captured" and r.capture_orbit == 0
    assert 963.5 < r.omega_min and r.omega_max < 964.5
    c = classify.classify(r.last_theta, r.last_omega)
    assert c.kind == "regular" and c.commensurability == "964:1"
    assert c.orientation == "aligned"


def test_area_preservation_of_the_tabulated_map(table964):
    """The exact aphelion map preserves area; the table's does to its accuracy."""
    spec = GridSpec((Band(0.0, 20.0, 0.25, 32),))
    std = synthetic(spec, lambda W, P: (0.3 * np.sin(2 * P) + 0 * W, 0 * W))   # standard-map form
    rng = np.random.default_rng(4)
    w, ph = rng.uniform(2, 18, 200), rng.uniform(0, math.pi, 200)
    assert np.max(np.abs(diagnostics.map_jacobian_det(std, w, ph) - 1)) < 1e-4
    w, ph = rng.uniform(959, 969, 200), rng.uniform(0, math.pi, 200)
    d = diagnostics.map_jacobian_det(table964, w, ph) - 1
    assert np.sqrt(np.mean(d ** 2)) < 1e-3


# --------------------------------------------------------------------------- quiet runs

def test_quiet_runs_follow_the_walker_and_its_detector(table):
    """Chained chunks of the reference step end where the walker ends, bit for bit, and a
    drift of 1e-4 n per orbit makes a first run of 2e4 orbits (±2 n band, a centre that
    stays while the spin is inside): thresholds below that declare at the walker's orbit
    and onset, and the walk then leaves; the threshold above never declares."""
    det = CaptureDetector(quiet_orbits=2000)
    for th0, w0 in ((0.3, 150.0), (2.0, 180.0)):
        r = fastmap.walk(table, th0, w0, 50_000, det, keep=4)
        q = fastmap.quiet_runs(table, th0, w0, 50_000, det, quiets=(2000,), chunk=777)
        assert r.reason == "max_orbits" and q.reason == "max_orbits"
        assert (q.omega, q.n_orbits) == (r.omega, 50_000) and q.declared[0] == -1
        assert q.hist.sum() > 1000                      # a chaotic walk: many short runs
    drift = synthetic(GridSpec((Band(0.0, 200.0, 1.0, 8),)),
                      lambda W, P: (1e-4 + 0 * W, 0 * W))
    q = fastmap.quiet_runs(drift, 0.0, 10.0, 100_000, det, quiets=(500, 5000, 50_000),
                           per_decade=10, chunk=3001)
    for quiet, dec, on in zip((500, 5000), q.declared, q.declared_onset):
        r = fastmap.walk(drift, 0.0, 10.0, 100_000, CaptureDetector(quiet_orbits=quiet))
        assert r.reason == "captured" and (dec, on) == (r.n_orbits, r.capture_orbit)
    assert q.declared[2] == -1 and q.left[2] == -1
    # the first run: states 0 … 19999 inside (ω = 10 + k·1e-4 leaves 10 ± 2 at k = 20001)
    first = 20_001
    assert q.left[0] == q.left[1] == first
    assert q.hist[int(10 * math.log10(first - 1))] == 1
    # then the centre (0.0242 n per orbit while the spin is out) steps past the spin,
    # which re-enters and stays for 0.0242 / 1e-4 ≈ 242 orbits: runs of 10^2.38
    assert q.hist[23] == q.hist.sum() - 1 > 300
    assert 0 < q.open_run < 250 and q.n_orbits == 100_000


def test_quiet_runs_stop_at_the_table_edge_and_validate(table):
    drift = synthetic(GridSpec((Band(0.0, 20.0, 1.0, 8),)), lambda W, P: (0.01 + 0 * W, 0 * W))
    q = fastmap.quiet_runs(drift, 0.0, 19.0, 10_000, CaptureDetector(), chunk=64)
    r = fastmap.walk(drift, 0.0, 19.0, 10_000)        # ends at the first state outside
    assert r.reason == "left_table" and r.n_orbits in (100, 101)
    assert q.reason == "left_table" and q.n_orbits == r.n_orbits - 1 and q.omega <= 20.0
    for kw, name in ((dict(quiets=()), "quiets"), (dict(quiets=(0,)), "quiets"),
                     (dict(per_decade=0), "per_decade"), (dict(chunk=0), "chunk")):
        with pytest.raises(ValueError, match=name):
            fastmap.quiet_runs(table, 0.1, 50.0, 10, **kw)
    with pytest.raises(ValueError, match="omega0"):
        fastmap.quiet_runs(table, 0.1, 500.0, 10)


def test_quiet_runs_continue_in_stages_as_one_walk(table):
    """A walk continued from its own result (``start=``) is the walk run at once, whatever
    the stages and chunks: every field, the detector's state and the occupancy included;
    the occupancy counts every state after the first, and sign changes of ω are counted
    (a map that drifts from +1 n down through 0 crosses exactly once)."""
    det = CaptureDetector()
    kw = dict(quiets=(50, 500, 5000), occupancy_edges=np.linspace(0.0, 200.0, 41))
    once = fastmap.quiet_runs(table, 0.3, 150.0, 30_000, det, chunk=7_000, **kw)
    st = fastmap.quiet_runs(table, 0.3, 150.0, 9_999, det, chunk=1_000, **kw)
    st = fastmap.quiet_runs(table, 0, 0, 20_000, det, chunk=4_096, start=st)
    st = fastmap.quiet_runs(table, 0, 0, 30_000, det, chunk=30_000, start=st)
    a, b = dataclasses.asdict(once), dataclasses.asdict(st)
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    assert once.occupancy.sum() == once.n_orbits == 30_000
    assert once.omega_min <= once.omega <= once.omega_max
    down = synthetic(GridSpec((Band(-20.0, 20.0, 1.0, 8),)), lambda W, P: (-0.25 + 0 * W, 0 * W))
    q = fastmap.quiet_runs(down, 0.0, 1.0, 60, det, chunk=16)
    assert q.zero_crossings == 1 and q.omega < 0 < q.omega_max
    with pytest.raises(ValueError, match="n_orbits"):
        fastmap.quiet_runs(table, 0, 0, 10, det, start=once)


def test_quiet_ensemble_is_stage_and_worker_independent(table, tmp_path):
    """Walks advanced in stages on 2 threads, checkpointed, equal the walks run at once
    on one; they start where ``run_ensemble``'s trials do; a rerun reads every
    walk-stage back from its checkpoints."""
    kw = dict(detector=CaptureDetector(), quiets=(100, 1000), omega_range=(20.0, 180.0),
              occupancy_edges=np.linspace(0.0, 200.0, 11), progress=False)
    once = fastmap.run_quiet_ensemble(table, 5, 6_000, 3, n_workers=1, **kw)
    tm = {}
    staged = fastmap.run_quiet_ensemble(table, 5, 6_000, 3, n_workers=2, stage=2_500,
                                        chunk=999, checkpoint_dir=tmp_path, timing=tm, **kw)
    assert tm["stages"] == 3 and tm["resumed"] == 0
    for a, b in zip(once, staged):
        for k, v in dataclasses.asdict(a).items():
            assert np.array_equal(v, getattr(b, k)), k
    e = fastmap.run_ensemble(table, 5, 10, 3, omega_range=(20.0, 180.0), progress=False,
                             keep=4, detector=CaptureDetector(quiet_orbits=10**9))
    first = [fastmap.iterate(table, r["theta0"], r["omega0"], 6_000, stride=6_000)[1][-1]
             for r in e]
    assert [q.omega for q in once] == first
    again = {}
    fastmap.run_quiet_ensemble(table, 5, 6_000, 3, n_workers=2, stage=2_500, chunk=999,
                               checkpoint_dir=tmp_path, timing=again, **kw)
    assert again["resumed"] == 15


def test_log_bin_edges():
    """At 10 bins per decade a run of L orbits goes to bin floor(10 log10 L): 1 -> 0,
    9 -> 9, 10 -> 10 (a new decade), 100 -> 20; longer runs than the histogram spans go
    to its last bin.  The stickiness survival bins its censored runs with the same
    function as the kernel bins the finished ones."""
    assert [fastmap.log_bin(L, 10, 91) for L in (1, 2, 9, 10, 11, 99, 100)] == \
        [0, 3, 9, 10, 10, 19, 20]
    assert fastmap.log_bin(10 ** 12, 10, 91) == 90
    assert fastmap.log_bin(1000.0, 10, 91) == 30           # a float length (censored runs)



def test_walks_that_leave_the_map_or_start_captured_are_warned():
    # Free rotation: every walk is captured where it starts; a steady kick of +1 n per
    # orbit: every walk leaves the map at its top.  Both are warned, with the count.
    import warnings
    spec = GridSpec((Band(0.0, 20.0, 1.0, 8),))
    free = synthetic(spec, lambda W, P: (0 * W, 0 * W))
    with pytest.warns(fastmap.EdgeWarning, match="2 of 2 walks were captured at orbit 0"):
        res = fastmap.walk_many(free, [0.1, 0.2], [5.0, 6.0], 1000,
                                CaptureDetector(quiet_orbits=50), keep=10)
    assert [r.capture_orbit for r in res] == [0, 0]
    kick = synthetic(spec, lambda W, P: (0 * W + 1.0, 0 * W))
    with pytest.warns(fastmap.EdgeWarning, match=r"3 of 3 walks left the map's spin range "
                                                 r"\[0, 20\] n"):
        res = fastmap.walk_many(kick, [0.1, 0.2, 0.3], [5.0, 6.0, 7.0], 1000, keep=10)
    assert {r.reason for r in res} == {"left_table"}
    assert fastmap.warn_edges(free, ["max_orbits", "captured"], [None, 7]) == \
        {"n": 2, "left_table": 0, "captured_at_start": 0}
    with warnings.catch_warnings():
        warnings.simplefilter("error")               # nothing to say: no warning
        fastmap.walk_many(kick, [0.1], [5.0], 3, keep=4)
