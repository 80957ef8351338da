"""hy51lib.studies.captures: parameter checks, the statistics of one ensemble, and a
small end-to-end run on a real (direct-integration) table around the 964 n resonances."""
import dataclasses
import re
import math

import os

import numpy as np
import pytest

from hy51lib import HY51, classify
from hy51lib.studies import captures as study
from hy51lib.maps.bspline import Table, build
from hy51lib.maps.grid import Band, GridSpec
from hy51lib.run import paths

# --------------------------------------------------------------------------- validate


@pytest.mark.parametrize("bad, name", [
    (dict(n_trials=-5), "n_trials"),
    (dict(n_trials=2.5), "n_trials"),
    (dict(max_orbits=True), "max_orbits"),
    (dict(sigma=1.5), "sigma"),
    (dict(sigma=0.0), "sigma"),
    (dict(mode="fast"), "mode"),
    (dict(master_seed=-1), "master_seed"),
    (dict(band_n=0.0), "band_n"),
    (dict(keep=3), "keep"),
    (dict(quiet_orbits=0), "quiet_orbits"),
    (dict(omega0_range=[970.0, 0.0]), "omega0_range"),
    (dict(omega0_range=[0.0, 5000.0]), "omega0_range"),
    (dict(fidelity_range=[15.0]), "fidelity_range"),
    (dict(classify_theta_concentration=1.5), "classify_theta_concentration"),
    (dict(confirm_margin_n=float("nan")), "confirm_margin_n"),
    (dict(convergence_levels=[[[0, 1], [1, 1]]]), "convergence_levels"),
    (dict(convergence_levels=[[[1, 1], [1]]]), "convergence_levels"),
    (dict(bootstrap=0), "bootstrap"),
    (dict(n_workers=-1), "n_workers"),
    (dict(n_trails=5), "n_trails"),
    (dict(stickiness_quiets=[]), "stickiness_quiets"),
    (dict(stickiness_quiets=[0, 10]), "stickiness_quiets"),
    (dict(stickiness_fit_range=[0.5, 10.0]), "stickiness_fit_range"),
    (dict(stickiness_orbits=0), "stickiness_orbits"),
    (dict(refinement_grids=["table", "finer"]), "refinement_grids"),
    (dict(refinement_grids=["table", "table"]), "refinement_grids"),
    (dict(refinement_trials=0), "refinement_trials"),
    (dict(map_kinds=["bspline"]), "map_kinds"),
    (dict(map_kinds="symplectic"), "map_kinds"),
])
def test_validate_rejects(bad, name):
    with pytest.raises(ValueError, match=name):
        study.validate(bad)


def test_validate_defaults_and_normalisation():
    p = study.validate({})
    assert p == study.validate(study.DEFAULTS) == study.Params()
    assert p.max_orbits == 250_000_000 and p.n_trials == 512
    q = study.validate(dict(mode="ci", max_orbits=1e7, omega0_range=[0, 970]))
    assert isinstance(q.max_orbits, int) and q.omega0_range == (0.0, 970.0)
    assert all(isinstance(x, float) for x in q.omega0_range)
    assert study.validate(q) is q


def test_params_are_checked_whenever_made():
    """A ``Params`` exists only checked: made directly or replaced, a bad value fails; an
    unknown name given to ``validate`` lists the accepted ones."""
    p = study.Params(mode="ci")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.n_trials = 3
    with pytest.raises(ValueError, match="n_trials"):
        dataclasses.replace(p, n_trials=0)
    with pytest.raises(ValueError, match="refinement_trials"):
        study.Params(refinement_trials=-1)
    with pytest.raises(ValueError, match="allowed: .*'n_trials'"):
        study.validate(dict(n_trails=5))
    assert study.DEFAULTS["convergence_levels"][0] == [[2, 2, 2, 2], [1, 1, 1, 1]]


# --------------------------------------------------------------------------- statistics


def _walks(onsets, reasons, omegas):
    n = len(onsets)
    return {"trial": np.arange(n), "reason": np.array(reasons),
            "capture_orbit": np.array(onsets, dtype=np.int64),
            "theta": np.linspace(0.1, 4.0, n), "omega": np.array(omegas, dtype=float),
            "omega_min": np.array(omegas) - 1.0, "omega_max": np.array(omegas) + 1.0}


def _row(kind, w, order=1, orientation="aligned"):
    return {"kind": kind, "classified": kind, "orientation": orientation,
            "commensurability": f"{int(round(w * order))}:{order}", "order": order,
            "omega_mean": w, "omega_spread": 0.01, "mean_spin": w, "label": kind}


def test_statistics_against_hand_computation():
    # 5 trials: captured at 100, 300 (regular), 200 (low end), two not captured
    walks = _walks([100, 300, 200, -1, -1],
                   ["captured", "captured", "captured", "max_orbits", "left_table"],
                   [992.0, 963.5, 0.2, 500.0, 1200.0])
    rows = [_row("regular", 992.0), _row("regular", 963.5, order=2, orientation="sidewise"),
            _row("low_end", 0.2), None, None]
    st = study.statistics(walks, rows, n_bootstrap=200)
    assert st["fraction_captured"] == 0.6
    assert st["fraction_left_table"] == st["fraction_max_orbits"] == 0.2
    # inverted CDF over [100, 200, 300, inf, inf]: observed values, None among the uncaptured
    assert st["capture_orbits_q25"] == 200.0 and st["capture_orbits_q50"] == 300.0
    assert st["capture_orbits_q90"] is None
    assert st["regular_fraction"] == 0.4 and st["low_end_fraction"] == 0.2
    assert st["regular_capture_orbits_median"] == 100.0
    assert st["regular_kappa1_fraction"] == 0.5 and st["regular_aligned_fraction"] == 0.5
    assert st["lowest_regular_state_n"] == 963.5
    assert st["lowest_regular_commensurability"] == "1927:2"
    assert st["regular_fraction_of_captured"] == pytest.approx(2 / 3)
    assert st["end_states"]["omega_ap_n"] == [992.0, 963.5, 0.2]
    assert all(0 <= t < math.pi for t in st["end_states"]["theta_ap_rad"])
    lo, hi = st["capture_orbits_q25_ci"]
    assert lo <= st["capture_orbits_q25"] and (hi is None or hi >= st["capture_orbits_q25"])
    # the same seed gives the same intervals; without checks no ode_/escape keys
    assert study.statistics(walks, rows, n_bootstrap=200) == st
    assert "ode_confirmed_fraction" not in st


def test_bootstrap_interval_covers_the_quantile():
    rng = np.random.default_rng(5)
    x = rng.exponential(1e6, 400)
    lo, hi = study.quantile_ci(x, 0.5, 500, np.random.default_rng(1))
    med = study.quantile(x, 0.5)
    assert lo < med < hi
    # half-width of a median of an exponential sample: ~ 1.96 * 1e6 / sqrt(400) ≈ 1e5
    assert 2e4 < (hi - lo) / 2 < 3e5
    assert study.quantile_ci(np.zeros(0), 0.5, 10, np.random.default_rng(1)) == [None, None]


def test_one_bootstrap_for_every_interval():
    """The intervals of a quantile and of several statistics at once are one resampling:
    the same generator state gives the same draws, in the same order."""
    x = np.random.default_rng(2).exponential(1.0, 50)
    both = study.bootstrap(lambda i: [np.quantile(x[i], 0.5, method="inverted_cdf"),
                                      np.mean(x[i] > 1.0)], x.size, 300,
                           np.random.default_rng(4))
    assert both[0] == study.quantile_ci(x, 0.5, 300, np.random.default_rng(4))
    lo, hi = both[1]
    assert lo < np.mean(x > 1.0) < hi


# --------------------------------------------------------------------------- end to end

SMALL = dict(mode="ci", n_trials=10, max_orbits=300_000, omega0_range=[956.0, 974.0],
             quiet_orbits=20_000, keep=400, group_size=4, confirm_orbits=40,
             continue_orbits=50_000, low_end_runs=1, low_end_orbits=30, fidelity_points=4,
             fidelity_range=[957.0, 973.0], convergence_trials=4, convergence_max_orbits=300_000,
             convergence_levels=[[[1], [2]]], bootstrap=100, n_workers=2,
             symplectic_trials=6, symplectic_max_orbits=300_000, published_trials=6,
             published_max_orbits=300_000, arbiter_captures=3, arbiter_ode_orbits=200,
             arbiter_gali_orbits=100, arbiter_map_orbits=10_000, stickiness_trials=3,
             stickiness_orbits=300_000, stickiness_quiets=[2000, 20_000, 200_000],
             stickiness_fit_range=[10.0, 1e5], refinement_trials=4,
             refinement_max_orbits=300_000, map_kinds=["symplectic", "published"],
             ode_walks=2, ode_walks_orbits=400, ode_walks_stage=200, entry_gali_orbits=50)


@pytest.fixture(scope="module")
def small_table():
    """A real table of the one-orbit map, 955–975 n (1 n × 12 φ, 252 direct orbits)."""
    spec = GridSpec((Band(955.0, 975.0, 1.0, 12),), rtol=1e-10, atol=1e-10)
    return build(spec, HY51, n_workers=2, progress=False)


@pytest.fixture(scope="module")
def small_maps(small_table):
    """The other kinds on the same spins: the area-preserving map fitted to the table
    (seam 956 n) and a published-style table (1 n × π/12, 273 direct orbits)."""
    from hy51lib.maps import published, symplectic
    pt = published.build(published.PublishedGrid(955.0, 975.0, 21, 13, 1e-10), HY51,
                         n_workers=2, progress=False)
    return {"symplectic": symplectic.build(small_table, seam=956.0), "published": pt}


@pytest.fixture(scope="module")
def run(small_table, small_maps, tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HY51_ROOT", str(tmp_path_factory.mktemp("root")))
        yield study.compute(SMALL, table=small_table, maps=small_maps), small_table


def test_small_run_three_maps_and_the_arbiter(run):
    res, table = run
    R = res["results"]
    assert set(R["ode_arbiter"]) == {"bspline", "symplectic", "published"}
    for kind in ("bspline", "symplectic", "published"):
        b = R[kind]
        assert b["kind"] == kind
        assert b["fraction_captured"] + b["fraction_left_table"] + b["fraction_max_orbits"] == 1.0
        assert b["fraction_captured_by_5e7"] == b["fraction_captured"]   # runs shorter than 5e7
        a = R["ode_arbiter"][kind]
        w = res["walks"] if kind == "bspline" else res["maps"][kind]["walks"]
        cap = w["omega"][w["reason"] == "captured"]
        assert round(b["fraction_captured"] * b["n_trials"]) == cap.size
        # half the examined captures above 200 n, half below, as far as there are some
        assert a["n"] == min(1, np.sum(cap > 200.0)) + min(2, np.sum(cap <= 200.0))
        assert (a["n_high"], a["n_low"]) == (min(1, np.sum(cap > 200.0)),
                                             min(2, np.sum(cap <= 200.0)))
        assert a["ode_stays"] + a["leaves_forward"] == a["n"]
        assert 0 <= a["regular"] <= a["n"] and a["orbits"] == 200
        lo, hi = a["regular_ci"]
        assert lo <= a["regular"] / max(a["n"], 1) <= hi
    assert R["bspline"]["fraction_captured"] == R["fraction_captured"]
    # every map's captures are continued as the main ensemble's are, one verdict per capture
    for kind in ("symplectic", "published"):
        e, b = res["maps"][kind]["escape"], R[kind]
        n_cap = round(b["fraction_captured"] * b["n_trials"])
        assert e["escaped"].size == n_cap and np.all(e["excursion"] >= 0)
        if n_cap:
            assert b["escaped_after_capture_fraction"] == e["escaped"].mean()
            assert sum(v[1] for v in b["escaped_after_capture_by_kind"].values()) == n_cap
            assert np.array_equal(e["escaped"], e["excursion"] > study.DEFAULTS["band_n"])
    # the symplectic map is area-preserving above its seam (956 n; the 5 % of the test
    # points below it see the plain table)
    assert R["symplectic"]["area_error_rms"] < 0.3 * R["bspline"]["area_error_rms"]
    # two independent ODE tests agree: a regular map state confirmed by direct
    # integration is regular under GALI(2) and stays in its band
    d = res["arbiter"]["bspline"]["per_capture"]
    cap = np.nonzero(res["walks"]["reason"] == "captured")[0]
    for j, i in enumerate(cap[:d["trial"].size]):
        if res["kinds"][i] == "regular" and res["confirm"]["confirmed"][j]:
            assert not d["gali_reached"][j] and d["leave_forward"][j] == -1
    # the verdict is data: one entry per map, its label by the stated rule
    assert set(R["verdict"]) == {"bspline", "symplectic", "published"}
    for kind, v in R["verdict"].items():
        a = R["ode_arbiter"][kind]
        assert v["n"] == a["n"] and v["label"] == "undetermined"     # n < MIN_N
        assert v["regular"] == a.get("regular_both", a["regular"])
        e = a["entry"]
        assert e["n"] == int(np.sum(study.arbiter.regular_by_rule(
            res["arbiter"][kind]["per_capture"])))
        assert e["entries"] + e["before_onset"] == e["n"]
        assert e["map_error"] + e["boundary"] == e["entries"]
        assert e["map_error_long"] >= e["map_error"]     # a longer GALI(2) finds more chaos
    # the ODE's own walks beside every map's, on the same starts and horizon
    ow = R["ode_walks"]
    assert ow["n_walks"] == 2 and ow["total_orbits"] == 800.0
    assert set(ow["survival"]) == {"ode", "bspline", "symplectic", "published"}
    assert set(ow["p_value"]) == {"bspline", "symplectic", "published"}
    assert all(0.0 <= x <= 1.0 for x in ow["p_value"].values())
    for s in ow["survival"].values():
        assert s["s"][0] == 1.0 and np.all(np.diff(s["s"]) <= 0)
    from hy51lib.publish import verdict as words
    assert "B-spline map" in words.render(R) and words.summary(R) is not None


def test_small_run_stickiness(run):
    """The stickiness walks repeat the area-preserving map's first walks bit for bit (its
    declarations at the ensemble's threshold are the ensemble's captures)."""
    res, _ = run
    R, S = res["results"], res["stickiness"]
    w = res["maps"]["symplectic"]["walks"]
    done = np.isin(w["reason"][:3], ["captured", "max_orbits"])    # not left_table
    assert S["ensemble_checked"] == done.sum() >= 1 and S["ensemble_mismatches"] == 0
    pq = {q["quiet"]: q for q in S["per_quiet"]}
    assert pq[20_000]["fraction_declared"] == np.mean(w["reason"][:3] == "captured")
    assert pq[2000]["fraction_declared"] >= pq[20_000]["fraction_declared"] \
        >= pq[200_000]["fraction_declared"]
    assert S["survival"][0] == 1.0 and np.all(np.diff(S["survival"]) <= 0)
    assert R["stickiness_exponent"] == S["exponent"]
    assert R["stickiness"]["ensemble_mismatches"] == 0


def test_small_run_science(run):
    res, table = run
    R = res["results"]
    assert R["n_trials"] == 10
    assert R["fraction_captured"] + R["fraction_left_table"] + R["fraction_max_orbits"] == 1.0
    assert R["fraction_captured"] > 0                 # walks near 964 n find the islands
    named = R["regular_fraction"] + R["switching_fraction"] + R["jumping_fraction"]
    assert named + R["unclassified_fraction"] + R["low_end_fraction"] == pytest.approx(
        R["fraction_captured"])
    # every captured state is a genuine resonance: its mean spin is its p:q
    for r in res["census"]:
        if r and r["kind"] == "regular":
            p, q = map(int, r["commensurability"].split(":"))
            assert abs(r["omega_mean"] - p / q) < 0.05
            assert q == r["order"] and 955.0 < r["omega_mean"] < 975.0
    # ... named alike by the classifier called directly on the stored last states
    w = res["walks"]
    for i, r in enumerate(res["census"]):
        if r:
            ok = np.isfinite(w["last_theta"][i])
            c = classify.classify(w["last_theta"][i][ok], w["last_omega"][i][ok],
                                  theta_concentration=0.5)
            assert (c.kind, c.commensurability) == (r["classified"], r["commensurability"])
    # regular states of the map are regular states of the ODE (direct integration)
    cap = np.nonzero(w["reason"] == "captured")[0]
    for j, i in enumerate(cap):
        if res["kinds"][i] == "regular":
            assert res["confirm"]["confirmed"][j]
    if R["regular_fraction"]:
        assert R["ode_confirmed_fraction_of_named"] == 1.0
    # capture onset before the end of the walk; quantile intervals hold the estimate
    for i in cap:
        assert 0 <= w["capture_orbit"][i] <= w["n_orbits"][i] - SMALL["quiet_orbits"]
    med, (lo, hi) = R["regular_capture_orbits_median"], R["regular_capture_orbits_median_ci"]
    if med is not None:
        assert lo <= med <= hi
    # Fig. 1: the example is captured, its replay is strided and ends at the walk's end
    ex = res["example"]
    assert ex["captured"] and ex["k"][-1] <= ex["end"] and ex["k_zoom"][0] <= ex["onset"]
    assert R["example_capture_orbits"] == ex["onset"]
    # the table is accurate at these spins and nearly area-preserving
    assert R["table_rms_error_n"] < 1e-2
    conv = res["convergence"]
    assert conv[0]["area_error_rms_high"] < 1e-2
    assert conv[1]["n_points"] == 21 * 6 and conv[1]["rms_n"] > conv[0]["rms_n"]
    assert R["escaped_after_capture_fraction"] is not None
    assert R["direct_low_end_omega_min_n"] < 14.0


def test_walks_independent_of_workers_and_cache(run, tmp_path):
    res, table = run
    p = study.validate(SMALL)
    a = study.run_walks(table, 4, 300_000, p, study.Run(tmp_path / "a", 1))
    b = study.run_walks(table, 4, 300_000, p, study.Run(tmp_path / "b", 2))
    for k in ("theta", "omega", "n_orbits", "capture_orbit", "last_omega"):
        np.testing.assert_array_equal(a[k], b[k])
        np.testing.assert_array_equal(a[k], res["walks"][k][:4])


def test_compute_rejects_a_foreign_table(tmp_path, monkeypatch):
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    spec = GridSpec((Band(955.0, 975.0, 1.0, 8),))
    t = Table.from_function(spec, lambda W, P: (0 * W, 0 * W), HY51.replace(sigma=0.3))
    with pytest.raises(ValueError, match="sigma"):
        study.compute(SMALL, table=t)
    with pytest.raises(ValueError, match="n_trials"):
        study.compute(dict(SMALL, n_trials=0), table=t)


def test_small_run_refinement(run):
    """The refinement sequence: every (grid, map) row; the rows of the table reuse the
    ensembles (the same statistics as their ``cut``); the dω error falls
    with the ω step and the area-preserving maps keep det J = 1 above their
    seam on every grid (measured RMS of det J − 1: 2e-4 on the B-spline maps, 5e-5 to
    7e-5 on the area-preserving ones, from the 5 % of the points below the seam)."""
    res, table = run
    rows = res["results"]["refinement"]
    assert [(r["grid"], r["kind"]) for r in rows] == [
        (g, k) for g in ("published", "coarse", "table", "fine") for k in ("bspline", "symplectic")]
    by = {(r["grid"], r["kind"]): r for r in rows}
    p = study.validate(SMALL)
    ref = study.cut(res["walks"], 4, 300_000, p)
    t = by[("table", "bspline")]
    assert t["reused"] and not by[("coarse", "bspline")]["reused"]
    assert t["fraction_captured"] == ref["captured"].mean()
    assert t["capture_orbits_q50"] == study.quantile(ref["onset"], 0.5)
    assert t["regular_fraction"] == np.mean(ref["kind"] == "regular")
    assert by[("table", "symplectic")]["fraction_captured"] == study.cut(
        res["maps"]["symplectic"]["walks"], 4, 300_000, p)["captured"].mean()
    for r in rows:
        lo, hi = r["fraction_captured_ci"]
        assert lo <= r["fraction_captured"] <= hi
        assert r["fraction_captured_by_2p5e8"] is None      # the walks ran 3e5 orbits
    # 12 phases: the φ error dominates at 1-2 n steps, so halving the step to 0.5 n
    # shows (measured: 4.39e-5, 4.38e-5, 1.83e-5 n)
    e = [by[(g, "bspline")]["rms_n"] for g in ("coarse", "table", "fine")]
    assert e[0] >= e[1] > 1.5 * e[2]
    # the published-style grid is the table's, integrated by the other kernel
    assert by[("published", "bspline")]["rms_n"] == pytest.approx(e[1], rel=0.01)
    assert by[("fine", "bspline")]["n_points"] == 41 * 12
    for g in ("published", "coarse", "table", "fine"):   # 5 % of the points below the seam
        assert by[(g, "symplectic")]["area_error_rms_high"] < \
            0.5 * by[(g, "bspline")]["area_error_rms_high"]
    c = res["results"]["refinement_converged"]
    assert set(c) == {"bspline", "symplectic"} and c["bspline"]["table"] == t["fraction_captured"]
    assert c["symplectic"]["fine"] == by[("fine", "symplectic")]["fraction_captured"]
    assert c["bspline"]["change"] == by[("fine", "bspline")]["fraction_captured"] - \
        t["fraction_captured"]
    assert not any(k.startswith("_") for r in rows for k in r)     # no per-trial dumps
    from hy51lib.publish import verdict as words
    v = words.render(res["results"])
    assert "Refining our grid twice in ω" in v and "On the published nodes" in v


def test_a_resumed_ensemble_times_only_the_trials_it_walked(tmp_path, toy_table):
    """run_walks records which trials it walked itself: a run resumed from checkpoints
    has the same walks bit for bit, marks the resumed groups, and divides its CPU time by
    the orbits of the walked trials only (its speed is not diluted by resumed work)."""
    m = toy_table
    p = study.validate(dict(mode="ci", group_size=2, quiet_orbits=100, omega0_range=[60.0, 150.0],
                            keep=8))
    first = study.run_walks(m, 6, 20_000, p, study.Run(tmp_path, 2))
    assert first["walked_here"].all() and first["untimed_groups"] == 0
    assert first["task_seconds"] > 0
    (memo,) = tmp_path.glob("captures-ensemble-*.npz")
    memo.unlink()
    (ck,) = [d for d in (tmp_path / "checkpoints").iterdir()]
    (ck / "batch-000001.pkl").unlink()              # group 1 (trials 2, 3) is walked again
    again = study.run_walks(m, 6, 20_000, p, study.Run(tmp_path, 2))
    assert again["walked_here"].tolist() == [False, False, True, True, False, False]
    for k in ("theta", "omega", "n_orbits", "capture_orbit"):
        assert np.array_equal(again[k], first[k])
    ns = study.walker_ns_per_orbit(again)
    assert ns == pytest.approx(1e9 * float(again["cpu_seconds"]) / again["n_orbits"][2:4].sum())
    old = {k: v for k, v in again.items() if k != "walked_here"}   # a cache from before
    assert study.walker_ns_per_orbit(old) < ns
    # beside its CPU time, the machine's load at the start and end of the walks that ran
    # (runnable processes: >= 0 on a Unix machine); none from a cache written before
    la = study.load_average(again)
    assert la == [float(x) for x in again["load_average_1min"]] and len(la) == 2
    assert all(x >= 0.0 for x in la)
    assert study.load_average({k: v for k, v in again.items() if k != "load_average_1min"}) is None


def test_the_verdict_labels_by_its_stated_rule():
    """The label of a map comes from the interval of its share regular under the ODE:
    map-made above 1/2, sticky below, mixed across, undetermined with too few
    captures; the entry test and the continued walks are carried beside it."""
    from hy51lib.studies.captures import compare
    blocks = {k: {"fraction_captured": 0.5, "escaped_after_capture_fraction": 0.1,
                  "low_end_fraction": 0.2} for k in ("a", "b", "c", "d", "e")}
    arb = {"a": {"n": 48, "regular": 48, "regular_both": 40,
                 "entry": {"entries": 30, "map_error_fraction": 0.9,
                           "map_error_fraction_ci": [0.7, 1.0], "map_error_fraction_long": 0.95}},
           "b": {"n": 48, "regular": 5},
           "c": {"n": 48, "regular": 24},
           "d": {"n": compare.MIN_N - 1, "regular": compare.MIN_N - 1},
           "e": {"n": 0, "regular": 0}}
    v = compare.verdict(blocks, arb)
    assert [v[k]["label"] for k in "abcde"] == ["map-made", "sticky", "mixed", "undetermined",
                                                "undetermined"]
    assert v["a"]["regular"] == 40 and v["a"]["entry_map_error_fraction"] == 0.9
    assert v["b"]["entry_map_error_fraction"] is None and v["b"]["left_again"] == 0.1
    # the boundary of the rule: the interval, not the share, decides
    assert compare.label(20, [0.51, 0.9]) == "map-made"
    assert compare.label(20, [0.5, 0.9]) == "mixed"
    assert compare.label(20, [0.1, 0.49]) == "sticky"


def test_the_summary_draws_the_conclusion_only_when_the_numbers_allow():
    """Three sentences at most; the closing claim only when the ODE's walks keep no
    capture and every map's label is settled."""
    from hy51lib.publish import verdict as words
    ow = {"n_walks": 32, "orbits_per_walk": 6.25e5, "total_orbits": 2e7, "quiet": 200_000,
          "survival": {"ode": {"declared_fraction": 0.0, "declared_left_fraction": None}}}
    v = {"bspline": {"label": "map-made"}, "symplectic": {"label": "sticky"}}
    s = words.summary({"verdict": v, "ode_walks": ow})
    assert len(re.findall(r"\.(?:\s+[A-Z]|$)", s)) <= 3 and "takes dissipation" in s
    assert "B-spline map are made by the map" in s and "area-preserving map are sticky" in s
    v["symplectic"]["label"] = "mixed"
    s = words.summary({"verdict": v, "ode_walks": ow})
    assert "dissipation" not in s and "area-preserving map (mixed)" in s
    v["symplectic"]["label"] = "sticky"
    ow["survival"]["ode"].update(declared_fraction=0.25, declared_left_fraction=0.5)
    s = words.summary({"verdict": v, "ode_walks": ow})
    assert "dissipation" not in s and "25 % of the walks" in s
    # a results file from before the verdict was data has no summary, and renders as is
    assert words.summary({"verdict": "old words."}) is None
    assert words.render({"verdict": "old words."}) == "old words."
