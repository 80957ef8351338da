"""hy51lib.studies.ground_truth: validation, the summary on known walks, and the walks of
the equation of motion against a step-by-step iteration of the same dynamics."""
import numpy as np
import pytest

from hy51lib import HY51, fastmap
from hy51lib.body import body_from_params
from hy51lib.maps.ode import OdeMap
from hy51lib.studies import ground_truth as study


@pytest.mark.parametrize("bad, name", [
    (dict(e=1.0), "e"), (dict(sigma=0.0), "sigma"), (dict(period_days=-1.0), "period"),
    (dict(zero_range=[5.0, -5.0]), "zero_range"), (dict(zero_range=[1.0]), "zero_range"),
    (dict(omega0_range="0..970"), "omega0_range"), (dict(sea_walks=-1), "sea_walks"),
    (dict(zero_orbits=0), "zero_orbits"), (dict(sea_stage=2.5), "sea_stage"),
    (dict(stickiness_quiets=[]), "stickiness_quiets"), (dict(band_n=0.0), "band_n"),
    (dict(rtol=1.0), "rtol"), (dict(n_walks=3), "n_walks"), (dict(mode="fast"), "mode"),
])
def test_validate_rejects_bad_input(bad, name, tmp_path, monkeypatch):
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    with pytest.raises(ValueError, match=name):
        study.validate(bad)
    assert not any(tmp_path.iterdir()), "validate wrote a file"


def test_the_default_body_is_the_papers():
    p = study.validate({})
    assert body_from_params(p) == HY51 and body_from_params(p).key() == HY51.key()
    assert p == study.DEFAULTS


def test_summary_of_known_walks():
    """Three hand-made walks: every statistic by hand."""
    edges = np.array([-20.0, -10.0, 0.0, 10.0, 20.0])
    q = {"n_orbits": np.array([100, 100, 200]),
         "omega_min": np.array([-15.0, -0.5, 2.0]),
         "omega_max": np.array([5.0, 3.0, 19.0]),
         "zero_crossings": np.array([4, 1, 0]),
         "occupancy": np.array([[30, 20, 50, 0], [0, 10, 90, 0], [0, 0, 150, 50]]),
         "occupancy_edges": edges, "quiets": np.array([10, 100]),
         "declared": np.array([[5, -1], [7, 60], [-1, -1]]),
         "left": np.array([[9, -1], [-1, -1], [-1, -1]])}
    s = study.summarize(q)
    assert s["n_walks"] == 3 and s["orbits"] == 400
    assert s["omega_min_n"] == -15.0 and s["omega_max_n"] == 19.0
    assert s["omega_min_median_n"] == -0.5
    assert s["walks_below_minus_1n"] == pytest.approx(1 / 3)
    assert s["walks_below_minus_10n"] == pytest.approx(1 / 3)
    assert s["retrograde_fraction"] == pytest.approx(60 / 400)
    assert s["zero_crossings"] == 5 and s["zero_crossings_per_1e5_orbits"] == pytest.approx(1250.0)
    assert s["walks_crossing_fraction"] == pytest.approx(2 / 3)
    assert s["declared_fraction"] == pytest.approx([2 / 3, 1 / 3])
    assert s["declared_left_fraction"][0] == pytest.approx(0.5)
    assert s["declared_left_fraction"][1] == 0.0
    assert "other_side_fraction" not in s
    # with the starts: walk 0 (from +2 n) went to -15 n, the other side; walk 1 (from
    # -3 n) reached +3 n; walk 2 (from +1 n) stayed prograde
    s = study.summarize(q, omega0=[2.0, -3.0, 1.0])
    assert s["prograde_walks"] == 2 and s["retrograde_walks"] == 1
    assert s["prograde_omega_min_n"] == -15.0 and s["retrograde_omega_max_n"] == 3.0
    assert s["other_side_fraction"] == pytest.approx(2 / 3)


def test_walks_are_the_equation_of_motion_step_by_step(tmp_path, monkeypatch):
    """The staged, checkpointed walks from the slow end: each walk's range of ω and its
    crossings of 0 are those of the same ODE iterated orbit by orbit from the same
    start (the captures' seeds); a second call loads the memo."""
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    p = study.validate(dict(mode="ci", zero_walks=3, zero_orbits=40, zero_stage=15,
                            sea_walks=1, sea_orbits=12, sea_stage=5, quiet_orbits=5,
                            stickiness_quiets=[3, 5], n_workers=2))
    res = study.compute(p)
    z = res["zero_walks_data"]
    th0, w0 = fastmap.initial_states(p["master_seed"], range(3), tuple(p["zero_range"]))
    m = OdeMap(HY51, p["rtol"])
    for i in range(3):
        _, om, _ = fastmap.iterate(m, th0[i], w0[i], 40)
        assert z["omega_min"][i] == om.min() and z["omega_max"][i] == om.max()
        assert z["zero_crossings"][i] == int(np.sum(np.sign(om[1:]) != np.sign(om[:-1])))
        assert z["n_orbits"][i] == 40
    assert res["zero"]["omega_min_n"] == float(z["omega_min"].min())
    assert res["sea"]["n_walks"] == 1 and res["sea"]["orbits"] == 12
    again = study.compute(p)
    assert again["zero"] == {**res["zero"], "task_seconds": again["zero"]["task_seconds"],
                             "ms_per_orbit": again["zero"]["ms_per_orbit"]}


def test_the_slow_end_verdict_follows_its_rule():
    zero = {"prograde_walks": 10, "prograde_omega_min_n": -0.004}
    caps = {"bspline": {"omega_min_n": -0.012}, "published": {"omega_min_n": -301.9}}
    v = study.slow_end_verdict(zero, caps)
    assert v["ode_prograde_crosses"] is False and v["agrees"] == ["bspline"]
    assert v["published_crosses"] and not v["bspline_crosses"]
    v = study.slow_end_verdict({"prograde_walks": 3, "prograde_omega_min_n": -50.0}, caps)
    assert v["agrees"] == ["published"]
    assert study.slow_end_verdict({"prograde_walks": 0}, caps) is None
    assert study.slow_end_verdict(zero, None)["agrees"] == []
