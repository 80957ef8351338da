import math

import numpy as np
import pytest

from hy51lib import direct, planar
from hy51lib.body import HY51


def test_apse_run_matches_planar_and_caches(tmp_path):
    a = direct.apse_run(math.pi, 964.0, 3, cache_dir=tmp_path, name="x", body=HY51)
    th, om, tp, op = planar.aphelion_section(math.pi, 964.0, 3, perihelia=True, body=HY51)
    assert np.array_equal(a["omega_ap"], om) and np.array_equal(a["theta_peri"], tp)
    assert a["seconds"] > 0
    b = direct.apse_run(math.pi, 964.0, 3, cache_dir=tmp_path, name="x", body=HY51)
    assert float(b["seconds"]) == float(a["seconds"])  # loaded, not recomputed
    c = direct.apse_run(math.pi, 964.0, 4, cache_dir=tmp_path, name="x", body=HY51)
    assert c["omega_ap"].shape == (5,)


def test_apse_run_validates():
    with pytest.raises(ValueError, match="n_orbits"):
        direct.apse_run(0.0, 964.0, -2, body=HY51)
