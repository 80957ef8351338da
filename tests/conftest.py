import math

import pytest


@pytest.fixture(scope="session")
def heyoka_planar():
    """heyoka.py Taylor integrator of the planar equation in E (the independent reference)."""
    pytest.importorskip("heyoka")

    from hy51lib.testing import peers
    ta = peers.heyoka_planar(0.9684, 0.2, tol=1e-15)

    def run(theta0, w0, n_orbits=1):
        ta.time = -math.pi
        ta.state[:] = [theta0, w0]
        ta.propagate_until(-math.pi + 2 * math.pi * n_orbits)
        return float(ta.state[0]), float(ta.state[1])

    return run


@pytest.fixture(scope="session")
def toy_table():
    """A chaotic-looking synthetic fast map over two bands, 0–200 n (values are not
    physics): walks on it capture and wander within seconds."""
    import numpy as np

    from hy51lib.body import HY51
    from hy51lib.maps.bspline import Table
    from hy51lib.maps.grid import Band, GridSpec
    spec = GridSpec((Band(0.0, 60.0, 0.5, 16), Band(50.0, 200.0, 1.0, 12)))
    return Table.from_function(spec, lambda W, P: (
        3.0 * np.exp(-W / 80.0) * np.sin(2 * P + 0.05 * W) - 0.002 * (W - 100.0),
        0.05 * np.cos(2 * P) * np.exp(-W / 60.0)), body=HY51)
