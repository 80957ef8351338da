import math

import numpy as np
import pytest


@pytest.fixture(scope="session")
def heyoka_planar():
    """heyoka.py Taylor integrator of the planar equation in E (the independent reference)."""
    hy = pytest.importorskip("heyoka")

    def build(e=0.9684, sigma=0.2, tol=1e-15):
        sq = math.sqrt(1 - e * e)
        th, w = hy.make_vars("th", "w")
        E = hy.time
        cE, sE = hy.cos(E), hy.sin(E)
        rho = 1 - e * cE
        x, s = cE - e, sq * sE
        dw = -1.5 * sigma * (hy.sin(2 * th) * (x * x - s * s) - hy.cos(2 * th) * (2 * x * s)) / rho**4
        return hy.taylor_adaptive([(th, w * rho), (w, dw)], [0.0, 0.0], time=-math.pi, tol=tol,
                                  compact_mode=False)

    ta = build()

    def run(theta0, w0, n_orbits=1):
        ta.time = -math.pi
        ta.state[:] = [theta0, w0]
        ta.propagate_until(-math.pi + 2 * math.pi * n_orbits)
        return float(ta.state[0]), float(ta.state[1])

    return run
