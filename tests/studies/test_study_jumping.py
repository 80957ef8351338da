"""hy51lib.studies.jumping: validation, the periodogram, and the science of a short run."""
import math

import numpy as np
import pytest

from hy51lib.studies import jumping as study


@pytest.mark.parametrize("bad, name", [
    (dict(n_orbits=-5), "n_orbits"), (dict(n_orbits=2.5), "n_orbits"),
    (dict(mode="fast"), "mode"), (dict(rtol=1.5), "rtol"),
    (dict(periodogram_orbits=4), "periodogram_orbits"),
    (dict(periodogram_orbits=400.5), "periodogram_orbits"),
    (dict(omega0="958"), "omega0"), (dict(sigma=1.5), "sigma"), (dict(sigmaa=0.2), "sigmaa"),
])
def test_validate_rejects(bad, name):
    with pytest.raises(ValueError, match=name):
        study.validate(bad)


def test_periodogram_finds_a_known_sinusoid_in_noise():
    rng = np.random.default_rng(12)
    k = np.arange(400)
    # period 2.5 orbits (0.4 cycles per orbit, on a frequency bin), amplitude 1: variance
    # 1/2 against 0.1² of noise, so the peak holds 0.5 / 0.51 of the variance
    x = 3.0 + np.cos(2 * math.pi * k / 2.5 + 0.3) + rng.normal(0, 0.1, k.size)
    pg = study.periodogram(x)
    assert pg["period_orbits"] == pytest.approx(2.5, abs=pg["resolution_orbits"])
    assert pg["power_share"] == pytest.approx(0.5 / 0.51, abs=0.01)
    assert pg["amplitude"] == pytest.approx(1.0, abs=0.03)
    assert pg["phase"] == pytest.approx(0.3, abs=0.03)
    assert pg["mean"] == pytest.approx(3.0, abs=0.01)
    assert pg["share"].sum() == pytest.approx(1.0)           # Parseval


def test_periodogram_off_bin_period_and_white_noise():
    k = np.arange(401)
    pg = study.periodogram(np.sin(2 * math.pi * k / 7.3))
    assert abs(pg["period_orbits"] - 7.3) <= pg["resolution_orbits"]
    assert 0.5 < pg["power_share"] < 1.0                      # leakage to the neighbours
    noise = study.periodogram(np.random.default_rng(3).normal(size=400))
    assert noise["power_share"] < 0.05                        # no line: spread over 200 bins
    with pytest.raises(ValueError, match="x must be"):
        study.periodogram([1.0, np.nan, 2.0, 3.0])


@pytest.fixture
def short(tmp_path, monkeypatch):
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    return study.compute(study.validate(dict(mode="ci", n_orbits=12, periodogram_orbits=100)))


def test_a_short_run_jumps_between_the_papers_levels(short):
    assert short["kind"] == "jumping" and short["orientation"] == "sidewise"
    assert short["nearest_commensurability"] == "1917:2"
    assert short["omega_high_n"] == pytest.approx(958.57923, abs=1e-3)
    assert short["omega_low_n"] == pytest.approx(958.42041, abs=1e-3)
    # the two levels sit on either side of 958.5 n, about equally far
    assert short["offset_from_commensurability_n"] > 0.07
    assert short["offset_low_from_commensurability_n"] < -0.07
    assert short["theta_aphelion_mean"] == pytest.approx(math.pi / 2, abs=1e-3)


def test_theta_ap_is_periodic_not_random(short):
    # a separate 100-orbit run (longer than the 12-orbit Fig. 7 run)
    assert short["periodogram_orbits"] == 100 and short["theta_ap_long"].size == 101
    assert short["theta_ap_period_orbits"] == pytest.approx(2.46, abs=0.1)
    assert short["theta_ap_power_share"] > 0.9
    # the first 12 orbits of the long run are the Fig. 7 run
    np.testing.assert_array_equal(short["theta_ap_long"][:13], short["theta_ap"])
