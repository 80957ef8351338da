"""The entry test of §2 (``studies.captures.entry``) and the log-rank test of the ODE's
walks against a map's (``studies.captures.stats.logrank_binned``)."""
import math

import numpy as np
import pytest

from hy51lib import HY51, planar
from hy51lib.studies.captures import entry, stats


def _states(n_chaotic, n_regular):
    """A synthetic walk: states of the chaotic sea near 300 n, then states on the ODE's
    orbit through the 964:1 centre (regular)."""
    th_c = 0.3 + 0.01 * np.arange(n_chaotic)
    om_c = 300.0 + 0.1 * np.arange(n_chaotic)
    th_r, om_r = planar.aphelion_section(0.0, 964.0, n_regular - 1, HY51)
    return np.concatenate([th_c, th_r]), np.concatenate([om_c, om_r])


def test_entry_located_and_a_jump_the_ode_does_not_make_is_a_map_error():
    """The bisection finds the first regular state; the ODE's image of the state before
    it is chaotic (it lies in the sea, 660 n away): a map error."""
    th, om = _states(5, 11)
    r = entry.entry_task((th, om, 1000, HY51, 60, 120, 1e-10, 960.0, 968.0, 50))
    assert not r["before_onset"] and r["k_star"] == 1005
    assert r["n_evals"] <= 2 + math.ceil(math.log2(th.size))
    # the two images of state 4: the map's is state 5, the ODE's one orbit of the sea
    dw, dth, _, om1 = entry.one_step(th[4], om[4], th[5], om[5], HY51)
    assert r["dw_n"] == dw and abs(om1 - om[4]) < 100 and dw > 500
    assert not r["ode_regular"] and not r["ode_regular_long"]
    assert r["ode_leave_forward"] >= 0           # the ODE's image is outside the band


def test_a_walk_regular_from_the_start_has_no_entry_in_its_quiet_run():
    th, om = _states(0, 8)
    r = entry.entry_task((th, om, 0, HY51, 60, 120, 1e-10, 960.0, 968.0, 50))
    assert r["before_onset"] and r["k_star"] == -1 and r["n_evals"] == 1


def test_the_one_step_distance_of_the_odes_own_image_is_zero():
    th, om = planar.aphelion_section(0.4, 500.0, 1, HY51)
    dw, dth, _, _ = entry.one_step(th[0], om[0], th[1], om[1], HY51)
    assert dw == 0.0 and dth == 0.0
    # θ is compared mod π
    dw, dth, _, _ = entry.one_step(th[0], om[0], th[1] + math.pi, om[1], HY51)
    assert dth < 1e-12


def test_summary_counts_entries_errors_and_boundaries():
    d = {"examined": np.array([True, True, True, False]),
         "before_onset": np.array([False, False, True, False]),
         "k_star": np.array([10, 20, -1, -1]),
         "ode_regular": np.array([False, True, False, False]),
         "ode_regular_long": np.array([False, False, False, False]),
         "dw_n": np.array([1e-7, 3e-7, np.nan, np.nan]),
         "onset_dw_n": np.array([0.1, 0.2, 0.3, 0.4])}
    s = entry.summarize(d, np.array([0.2, 0.2, 0.2, np.nan]), 2000, 10_000)
    assert (s["n"], s["before_onset"], s["entries"]) == (3, 1, 2)
    assert (s["map_error"], s["boundary"]) == (1, 1)
    assert (s["map_error_long"], s["boundary_long"]) == (2, 0)
    assert s["map_error_fraction"] == 0.5 and s["map_error_fraction_long"] == 1.0
    assert s["dw_median_n"] == pytest.approx(2e-7) and s["dw_max_n"] == 3e-7
    assert s["dw_over_width_median"] == pytest.approx(1e-6)
    assert s["onset_dw_median_n"] == 0.4 and s["onset_dw_median_regular_n"] == 0.2


def _binned(lengths, censored, per_decade=10, n_bins=40):
    h = np.zeros(n_bins, dtype=np.int64)
    for L in lengths:
        h[min(int(math.floor(per_decade * math.log10(L) + 1e-12)), n_bins - 1)] += 1
    return h, np.asarray(censored)


def test_logrank_binned_equals_scipys_on_lengths_at_bin_edges():
    """Lengths on the bins' lower edges (1, 10, 100, 1000 orbits) lose nothing by the
    binning, so the binned test is the exact log-rank test (scipy's)."""
    from scipy.stats import CensoredData, logrank
    rng = np.random.default_rng(3)
    a = 10.0 ** rng.integers(0, 4, 60)
    b = 10.0 ** rng.integers(0, 3, 50)
    ca, cb = [1000.0, 100.0], [10.0]
    ha, oa = _binned(a, ca)
    hb, ob = _binned(b, cb)
    got = stats.logrank_binned(ha, oa, hb, ob, 10)
    ref = logrank(CensoredData(uncensored=a, right=ca), CensoredData(uncensored=b, right=cb))
    assert got["p_value"] == pytest.approx(ref.pvalue, rel=1e-9)
    assert got["events_a"] == 60 and got["events_b"] == 50
    # one law: the test of a sample against itself finds nothing
    same = stats.logrank_binned(ha, oa, ha, oa, 10)
    assert same["statistic"] == pytest.approx(0.0, abs=1e-12) and same["p_value"] == 1.0
    with pytest.raises(ValueError, match="bins"):
        stats.logrank_binned(ha, oa, hb[:10], ob, 10)
