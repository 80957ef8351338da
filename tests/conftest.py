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
