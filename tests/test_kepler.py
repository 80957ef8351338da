import math

import numpy as np
import pytest

from hy51lib import HY51
from hy51lib.core import kepler


@pytest.mark.parametrize("e", [0.0, 0.3, 0.9684, 0.999])
def test_kepler_equation_solved(e):
    rng = np.random.default_rng(3)
    for M in np.concatenate([rng.uniform(-20, 20, 200), [0.0, math.pi, -math.pi, 1e-9]]):
        E = kepler.eccentric_anomaly(M, e)
        assert abs(E - e * math.sin(E) - M) < 1e-13 * max(1.0, abs(M))


def test_true_anomaly_matches_sun_direction_and_apses():
    e = 0.9684
    for E in np.linspace(-7, 7, 101):
        f = kepler.true_anomaly(E, e)
        rho, cf, sf = kepler.sun_direction(E, e)
        assert math.cos(f) == pytest.approx(cf, abs=1e-12)
        assert math.sin(f) == pytest.approx(sf, abs=1e-12)
        # r = a (1 - e^2) / (1 + e cos f)
        assert rho == pytest.approx((1 - e * e) / (1 + e * cf), rel=1e-12)
    assert kepler.true_anomaly(math.pi - 1e-12, e) == pytest.approx(math.pi, abs=1e-9)
    assert kepler.true_anomaly(0.0, e) == 0.0


def test_time_E_roundtrip():
    t = np.linspace(-HY51.T, HY51.T, 41)
    E = kepler.time_to_E(t, HY51)
    assert np.allclose(kepler.E_to_time(E, HY51), t, atol=1e-9)
    assert kepler.time_to_E(np.array([HY51.T / 2]), HY51)[0] == pytest.approx(math.pi)
