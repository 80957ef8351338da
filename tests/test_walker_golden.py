"""Every kind's walker against committed walks (``tests/data/walker-golden.npz``).

The file holds, for the B-spline, area-preserving and published maps, the maps' own
packed coefficients (so no FFT, banded solve or FITPACK fit runs here: the walks depend
on the walker's IEEE arithmetic alone, the same on any x86-64 machine) and 40 walks of
each made by the walkers that preceded ``core.walker`` (commit a53736a; starts inside and outside the
table, θ0 not reduced, a detector of 300 quiet orbits, 20 000 orbits at most), with one
replay each.  The one walker must give every output bit for bit, whatever its lanes.
"""
from pathlib import Path

import numpy as np
import pytest

from hy51lib import HY51
from hy51lib.core.bspline import bspline_replay, bspline_walk
from hy51lib.core.detector import phis_of
from hy51lib.core.published import fitpack_replay, fitpack_walk
from hy51lib.core.symplectic import gf_replay, gf_walk
from hy51lib.fastmap import CaptureDetector
from hy51lib.maps.base import reduce_thetas

GOLDEN = Path(__file__).parent / "data" / "walker-golden.npz"


def _case(g, name):
    G = {k.split("__", 1)[1]: g[k] for k in g.files if k.startswith(name + "__")}
    if name == "bspline":
        args, walk, rep = (G["packed"], G["ipacked"]), bspline_walk, bspline_replay
        lim, ph0 = G["lim"], phis_of(reduce_thetas(G["th0"]), G["w0"])
    elif name == "symplectic":
        args = (G["packed"], G["ipacked"], G["gp"], float(G["lim"][2]))
        walk, rep = gf_walk, gf_replay
        lim, ph0 = G["lim"][:2], phis_of(reduce_thetas(G["th0"]), G["w0"])
    else:   # the published map forms φ0 from the raw θ0 (its notebook's rule)
        args = (G["cc"], G["tx"], G["ty"], G["rx"], G["ry"], int(G["ints"][0]),
                float(G["lim"][0]), float(G["lim"][1]))
        walk, rep = fitpack_walk, fitpack_replay
        lim, ph0 = G["lim"][2:], phis_of(G["th0"], G["w0"])
    return G, args, walk, rep, float(lim[0]), float(lim[1]), ph0


@pytest.mark.parametrize("name", ["bspline", "symplectic", "published"])
@pytest.mark.parametrize("lanes", [1, 8])
def test_walks_are_the_committed_ones(name, lanes):
    with np.load(GOLDEN) as g:
        G, args, walk, rep, wmin, wmax, ph0 = _case(g, name)
    det = CaptureDetector(quiet_orbits=300)
    n = ph0.size
    snap, oi, of = np.zeros((n, 3)), np.zeros((n, 3), np.int64), np.zeros((n, 4))
    e = np.empty(0)
    walk(args, wmin, wmax, ph0, G["w0"], 20_000, det.band_n, det.rate_n(HY51), det.quiet_orbits,
         lanes, 20, snap, oi, of, 0, 1, e, e)
    assert np.array_equal(oi, G["out_i"])
    assert np.array_equal(of, G["out_f"]) and np.array_equal(snap, G["snap"])
    assert len(set(oi[:, 1])) >= 2            # the fixture exercises more than one ending
    inside = np.nonzero((G["w0"] >= wmin) & (G["w0"] <= wmax))[0]
    ring = [np.zeros(60) for _ in range(3)]
    m = rep(args, 0.7, float(G["w0"][inside[2]]), 500, *ring)
    assert m == int(G["replay_m"]) and np.array_equal(np.stack(ring), G["replay"])
