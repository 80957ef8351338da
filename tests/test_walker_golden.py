"""Every kind's walker against committed walks (``tests/data/walker-golden.npz``).

The file holds, for the B-spline, area-preserving and published maps, the maps' own
packed coefficients (so no FFT, banded solve or FITPACK fit runs here: the walks depend
on the walker's IEEE arithmetic alone, the same on any x86-64 machine) and 40 walks of
each made by the walkers that preceded ``core.walker`` (commit a53736a; starts inside and outside the
table, θ0 not reduced, a detector of 300 quiet orbits, 20 000 orbits at most), with one
replay each.  The one walker must give every output bit for bit, whatever its lanes.

The half-orbit map, a kind younger than the one walker, has its own file
(``tests/data/halforbit-golden.npz``, written by running this module as a script): its
generating function's coefficients and seed table for a standard-map-like g on two
bands, and 40 walks and a replay of the walker at the time it was added.
"""
from pathlib import Path

import numpy as np
import pytest

from hy51lib import HY51
from hy51lib.core.bspline import bspline_replay, bspline_walk
from hy51lib.core.detector import phis_of
from hy51lib.core.published import fitpack_replay, fitpack_walk
from hy51lib.core.halforbit import hg_replay, hg_walk
from hy51lib.core.symplectic import gf_replay, gf_walk
from hy51lib.fastmap import CaptureDetector
from hy51lib.maps.base import reduce_thetas

GOLDEN = Path(__file__).parent / "data" / "walker-golden.npz"
GOLDEN_HALF = Path(__file__).parent / "data" / "halforbit-golden.npz"


def _case(g, name):
    G = {k.split("__", 1)[1]: g[k] for k in g.files if k.startswith(name + "__")}
    if name == "halforbit":
        args = (G["gp"], float(G["lim"][2]), G["tab"], G["itab"])
        walk, rep = hg_walk, hg_replay
        lim, ph0 = G["lim"][:2], phis_of(reduce_thetas(G["th0"]), G["w0"])
    elif name == "bspline":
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


def _walk(G, args, walk, wmin, wmax, ph0, lanes):
    det = CaptureDetector(quiet_orbits=300)
    n = ph0.size
    snap, oi, of = np.zeros((n, 3)), np.zeros((n, 3), np.int64), np.zeros((n, 4))
    e = np.empty(0)
    walk(args, wmin, wmax, ph0, G["w0"], 20_000, det.band_n, det.rate_n(HY51), det.quiet_orbits,
         lanes, 20, snap, oi, of, 0, 1, e, e)
    return snap, oi, of


def _replay(G, args, rep, wmin, wmax):
    inside = np.nonzero((G["w0"] >= wmin) & (G["w0"] <= wmax))[0]
    ring = [np.zeros(60) for _ in range(3)]
    m = rep(args, 0.7, float(G["w0"][inside[2]]), 500, *ring)
    return m, np.stack(ring)


@pytest.mark.parametrize("name", ["bspline", "symplectic", "published", "halforbit"])
@pytest.mark.parametrize("lanes", [1, 8])
def test_walks_are_the_committed_ones(name, lanes):
    with np.load(GOLDEN_HALF if name == "halforbit" else GOLDEN) as g:
        G, args, walk, rep, wmin, wmax, ph0 = _case(g, name)
    snap, oi, of = _walk(G, args, walk, wmin, wmax, ph0, lanes)
    assert np.array_equal(oi, G["out_i"])
    assert np.array_equal(of, G["out_f"]) and np.array_equal(snap, G["snap"])
    assert len(set(oi[:, 1])) >= 2            # the fixture exercises more than one ending
    m, ring = _replay(G, args, rep, wmin, wmax)
    assert m == int(G["replay_m"]) and np.array_equal(ring, G["replay"])


def _write_halforbit_golden():
    """The half-orbit map's golden file: g of a standard-map-like generating function on
    two bands (fitted here, stored as coefficients), 40 starts inside and outside."""
    from hy51lib.maps import halforbit
    from hy51lib.maps.grid import Band, GridSpec
    spec = GridSpec((Band(0.0, 60.0, 0.5, 16), Band(50.0, 200.0, 1.0, 12)))
    half = halforbit.HalfTable.from_function(
        spec, lambda x, w: (1.5 * np.exp(-w / 80.0) * np.sin(2 * x),
                            0.009375 * np.exp(-w / 80.0) * np.cos(2 * x)))
    m = halforbit.HalfOrbitMap(half, *halforbit.fit(half))
    gp, tol, tab, itab = m.kernel_args
    rng = np.random.default_rng(2024)
    G = dict(gp=gp, tab=tab, itab=itab, lim=np.array([m.omega_min, m.omega_max, tol]),
             th0=rng.uniform(-4.0, 7.0, 40), w0=rng.uniform(-10.0, 210.0, 40))
    args = (gp, tol, tab, itab)
    ph0 = phis_of(reduce_thetas(G["th0"]), G["w0"])
    G["snap"], G["out_i"], G["out_f"] = _walk(G, args, hg_walk, m.omega_min, m.omega_max, ph0, 8)
    G["replay_m"], G["replay"] = _replay(G, args, hg_replay, m.omega_min, m.omega_max)
    np.savez_compressed(GOLDEN_HALF, **{f"halforbit__{k}": np.asarray(v) for k, v in G.items()})


if __name__ == "__main__":
    _write_halforbit_golden()
