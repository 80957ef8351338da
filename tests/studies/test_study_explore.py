"""The explorer's callback (``hy51lib.studies.explore``)."""
import math

import numpy as np
import pytest

from hy51lib import HY51, fastmap, planar
from hy51lib.maps import bspline, grid
from hy51lib.studies import explore


@pytest.mark.parametrize("bad, name", [({"sigma": 1.5}, "sigma"), ({"e": 1.0}, "e"),
                                       ({"n_orbits": 2.5}, "n_orbits"),
                                       ({"n_orbits": -5}, "n_orbits"),
                                       ({"omega0": float("nan")}, "omega0"),
                                       ({"mode": "fast"}, "mode"), ({"sigmaa": 0.2}, "unknown")])
def test_bad_parameters_are_named(bad, name):
    with pytest.raises(ValueError, match=name):
        explore.validate(bad)


def test_island_centre_is_regular_and_agrees_with_direct_integration():
    p = explore.validate({"n_orbits": 12, "mode": "ci"})
    r = explore.compute(p)
    assert r["kind"] == "regular" and r["commensurability"] == "964:1"
    th, om = planar.aphelion_section(math.pi, 964.0, 12, HY51)
    # the explorer also stops at perihelia, so its steps differ: equal to the tolerance
    assert np.max(np.abs(r["omega_ap"] - om)) < 1e-8
    assert r["omega_spread_n"] < 0.01                     # the island's centre barely moves


def test_chaotic_start_and_another_body():
    r = explore.compute(explore.validate({"omega0": 300.0, "n_orbits": 30, "mode": "ci"}))
    assert r["kind"] == "chaotic" and r["omega_spread_n"] > 1.0
    r = explore.compute(explore.validate({"sigma": 0.05, "e": 0.9, "omega0": 500.0,
                                          "n_orbits": 10, "mode": "ci"}))
    assert r["map_theta_ap"] is None and "no fast-map table" in r["map_note"]


def test_fast_map_beside_direct(tmp_path):
    # A small table of HY51 around 964 n: the map follows the direct section closely.
    spec = grid.GridSpec((grid.Band(950.0, 980.0, 0.5, 16),), rtol=1e-10, atol=1e-10)
    tab = bspline.load_or_build(HY51, "ci", spec=spec, cache_dir=tmp_path, progress=False,
                               verbose=False)
    p = explore.validate({"n_orbits": 10, "mode": "ci"})
    r = explore.compute(p, table=tab)
    assert r["map_omega_ap"] is not None and len(r["map_omega_ap"]) == 11
    assert np.max(np.abs(r["map_omega_ap"] - r["omega_ap"])) < 0.01
    mt, mo, _ = fastmap.iterate(tab, math.pi, 964.0, 10)
    assert np.array_equal(mo, r["map_omega_ap"])
    r = explore.compute(explore.validate({"omega0": 1200.0, "n_orbits": 5, "mode": "ci"}),
                        table=tab)
    assert r["map_omega_ap"] is None and "outside" in r["map_note"]
