"""studies.captures.grids (the refinement sequence): the bootstrap summary, the
published-grid table, convergence."""
import math

import numpy as np
import pytest

from hy51lib import HY51
from hy51lib.maps import grid, published
from hy51lib.studies import captures
from hy51lib.studies.captures import grids as rf

P = captures.validate({})


def _walks(onsets, n_orbits, regular=()):
    """Walks with given captures; the last states of trials in ``regular`` sit on the
    964:1 resonance (θ_ap fixed), the others' are scattered (unclassified)."""
    n = len(onsets)
    rng = np.random.default_rng(0)
    reason = np.where(np.array(onsets) >= 0, "captured", "max_orbits")
    lt = rng.uniform(0, 2 * math.pi, (n, 60))
    lw = 500.0 + rng.normal(0, 1.0, (n, 60))
    for i in regular:
        lt[i] = 0.3 + 1e-3 * np.sin(np.arange(60))
        lw[i] = 964.0 + 1e-3 * np.cos(np.arange(60))
    return {"trial": np.arange(n), "reason": reason,
            "capture_orbit": np.array(onsets, dtype=np.int64),
            "n_orbits": np.array(n_orbits, dtype=np.int64),
            "theta": lt[:, -1], "omega": lw[:, -1], "omega_min": lw.min(1),
            "omega_max": lw.max(1), "last_theta": lt, "last_omega": lw}


def test_summary_against_hand_computation():
    # 8 trials run 2.5e8 orbits: captures declared (200 001 orbits after onset) at
    # 1e6, 3e6, 6e7 and 2e8; four never
    on = [1_000_000, 3_000_000, 60_000_000, 200_000_000, -1, -1, -1, -1]
    done = [o + 200_001 if o >= 0 else 250_000_000 for o in on]
    s = rf.summary(_walks(on, done, regular=(1, 3)), 8, 50_000_000, 250_000_000, P, 400)
    assert s["fraction_captured"] == s["fraction_captured_by_5e7"] == 2 / 8
    assert s["fraction_captured_by_2p5e8"] == 4 / 8
    assert s["capture_orbits_q25"] == 3_000_000      # inverted CDF: the 2nd of 8
    assert s["capture_orbits_q50"] is None          # among the uncaptured by 5e7
    # trial 1's regular state counts; trial 3 is captured only after the cut
    assert s["regular_fraction"] == 1 / 8 and s["regular_fraction_ci"][0] == 0.0
    lo, hi = s["fraction_captured_ci"]
    # binomial sd sqrt(.25 .75 / 8) = 0.15: the 95 % interval spans about ±0.3
    assert 0.0 <= lo < 0.25 < hi <= 0.625 and hi - lo >= 0.3
    assert s["capture_orbits_q50_ci"][1] is None
    # walks of 5e7 orbits have no statistic at 2.5e8
    s2 = rf.summary(_walks(on[:2] + [-1] * 6, [o + 200_001 for o in on[:2]] + [50_000_000] * 6),
                    8, 50_000_000, 50_000_000, P, 50)
    assert s2["fraction_captured_by_2p5e8"] is None and s2["fraction_captured_by_2p5e8_ci"] == [None, None]
    assert s2["fraction_captured"] == s["fraction_captured"]


def test_summary_is_reproducible_and_resamples_trials():
    on = list(range(100_000, 1_700_000, 100_000))           # 16 captures
    w = _walks(on, [o + 200_001 for o in on])
    a = rf.summary(w, 16, 50_000_000, 50_000_000, P, 300)
    b = rf.summary(w, 16, 50_000_000, 50_000_000, P, 300)
    assert np.array_equal(a.pop("_captured"), b.pop("_captured")) and a == b
    assert a["fraction_captured_ci"] == [1.0, 1.0]          # every resample all captured
    lo, hi = a["capture_orbits_q50_ci"]
    assert lo < a["capture_orbits_q50"] < hi and hi - lo <= 800_000


def test_published_grid_table_drops_the_repeated_phase():
    """Our periodic spline through the published samples: it reproduces them at the
    nodes, and the dropped column φ = π equals the column φ = 0 (one orientation)."""
    f = lambda W, PH: (np.sin(2 * PH) * (1 + W / 1000), 0.01 * np.cos(2 * PH))
    g = published.PublishedGrid(900.0, 1000.0, 51, 13, 1e-10)
    pub = published.PublishedTable.from_function(g, f, HY51)
    t = rf.published_grid_table(pub)
    b = t.spec.bands[0]
    assert (b.step, b.n_phi, b.n_omega) == (2.0, 12, 51)
    W, PH = np.meshgrid(g.omegas(), g.phis()[:-1], indexing="ij")
    dw, dp = t.evaluate(W, PH)
    assert np.allclose(dw, f(W, PH)[0], atol=1e-12) and np.allclose(dp, f(W, PH)[1], atol=1e-12)
    assert t.evaluate(950.0, math.pi)[0] == pytest.approx(t.evaluate(950.0, 0.0)[0], abs=1e-12)


def test_converged_is_a_paired_comparison():
    """The same trials on two grids: a change of 12 of 64 captures is significant, a
    swap of 2 captured trials for 2 others is none (paired, it is 0 ± a few points)."""
    base = np.zeros(64, dtype=bool)
    base[:16] = True
    fewer = base.copy()
    fewer[:12] = False
    swapped = base.copy()
    swapped[:2] = False
    swapped[40:42] = True
    row = lambda g, k, f: {"grid": g, "kind": k, "fraction_captured": f.mean(),
                           "fraction_captured_ci": [0.0, 1.0], "_captured": f}
    rows = [row("table", "bspline", base), row("fine", "bspline", fewer),
            row("table", "symplectic", base), row("fine", "symplectic", swapped),
            row("coarse", "x", base)]
    c = rf.converged(rows, 1000)
    assert set(c) == {"bspline", "symplectic", "x"}
    assert c["bspline"]["change"] == -12 / 64 and not c["bspline"]["converged"]
    assert c["bspline"]["change_ci"][1] < 0
    assert c["symplectic"]["change"] == 0.0 and c["symplectic"]["converged"]
    assert c["x"]["converged"] is None and c["x"]["coarse"] == 0.25
    assert [set(r) for r in rf.public(rows)][0] == {"grid", "kind", "fraction_captured",
                                                   "fraction_captured_ci"}


def test_coarse_factors_keep_the_band_overlaps():
    assert rf.coarse_factors(grid.GRIDS["paper"]) == [2, 2, 2, 2]
    # the CI bands overlap by 4 n: only the top band (overlap 20 n) can double its step
    assert rf.coarse_factors(grid.GRIDS["ci"]) == [1, 1, 1, 2]
