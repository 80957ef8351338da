"""hy51lib.studies.switching: validation and the science of a short run."""
import math

import pytest

from hy51lib.studies import switching as study


@pytest.mark.parametrize("bad, name", [
    (dict(n_orbits=-5), "n_orbits"), (dict(n_orbits=2.5), "n_orbits"),
    (dict(mode="fast"), "mode"), (dict(rtol=1.5), "rtol"), (dict(atol=-1.0), "atol"),
    (dict(theta0=float("nan")), "theta0"), (dict(omega0=1e9), "omega0"),
    (dict(n_orbit=10), "n_orbit"),
])
def test_validate_rejects(bad, name):
    with pytest.raises(ValueError, match=name):
        study.validate(bad)


def test_validate_fills_the_paper_values():
    p = study.validate({"mode": "ci", "n_orbits": 12.0})
    assert p["n_orbits"] == 12 and isinstance(p["n_orbits"], int)
    assert p["omega0"] == 1042.25 and p["theta0"] == math.pi / 4


@pytest.fixture
def short(tmp_path, monkeypatch):
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    return study.compute(study.validate(dict(mode="ci", n_orbits=12)))


def test_a_short_run_is_the_papers_switching_resonance(short):
    assert short["kind"] == "switching" and short["commensurability"] == "4169:4"
    assert short["order"] == 4
    # ⟨ω⟩ = 4169/4 n: θ turns by 4169 half turns in 4 orbits
    assert abs(short["mean_spin_n"] - 4169 / 4) < 1e-4
    assert short["theta_aphelion"] == pytest.approx([math.pi / 4, 3 * math.pi / 4], abs=0.01)
    assert short["theta_perihelion"] == pytest.approx([math.pi / 2, math.pi], abs=0.01)
    assert 0 < short["omega_spread_n"] < 0.01
    lo, hi = short["burst_omega_range_n"]
    # the perihelion burst swings ω by several n around the nearly constant aphelion spin
    assert lo < short["omega_mean_n"] < hi and hi - lo > 5
    assert set(study.SAVED) <= set(short)


def test_reproducible(short, tmp_path, monkeypatch):
    monkeypatch.setenv("HY51_ROOT", str(tmp_path / "again"))
    again = study.compute(study.validate(dict(mode="ci", n_orbits=12)))
    same = [k for k in study.SAVED if k not in ("ms_per_orbit", "wall_seconds")]
    assert {k: again[k] for k in same} == {k: short[k] for k in same}
