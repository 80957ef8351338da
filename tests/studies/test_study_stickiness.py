"""Stickiness statistics (studies.captures.stickiness): survival, power law, the walks' check."""
import math

import numpy as np
import pytest

from hy51lib import fastmap
from hy51lib.studies.captures import Run
from hy51lib.studies.captures import stickiness as st


def _binned(lengths, per_decade=10, n_bins=90):
    h = np.zeros(n_bins, dtype=np.int64)
    for L in lengths:
        h[min(int(math.floor(per_decade * math.log10(L))), n_bins - 1)] += 1
    return h


def test_survival_of_pareto_runs_recovers_the_exponent():
    """Runs with P(τ >= t) = t^(−1.5) exactly (inverse-transform draws, floored to whole
    orbits): the Kaplan–Meier survival at the bin edges is that law within sampling
    error, and the fitted exponent is 1.5 ± 0.05."""
    rng = np.random.default_rng(0)
    u = rng.uniform(size=400_000)
    runs = np.floor(u ** (-1.0 / 1.5)).astype(np.int64)
    t, s = st.survival(_binned(runs), np.zeros(1), 10)
    assert s[0] == 1.0 and np.all(np.diff(s) <= 0)
    # exact: P(floor(U^(-2/3)) >= t) = P(U^(-2/3) >= ceil t) = ceil(t)^(-1.5)
    for k in (5, 10, 15):
        assert s[k] == pytest.approx(math.ceil(t[k]) ** -1.5, rel=0.05)
    g, c, n = st.power_law_fit(t, s, 10.0, 1e3)
    assert n == 21 and g == pytest.approx(1.5, abs=0.05) and abs(c) < 0.1


def test_kaplan_meier_counts_censored_runs_at_risk():
    """Two events and one censored run: the textbook product."""
    h = _binned([1, 100])               # events in bins 0 and 20
    t, s = st.survival(h, [10], 10)     # censored at 10 (bin 10)
    assert s[1] == pytest.approx(1 - 1 / 3)          # 3 at risk, 1 event
    assert s[11] == pytest.approx(2 / 3)             # censoring does not lower S
    assert s[21] == pytest.approx(2 / 3 * (1 - 1 / 1))
    assert math.isnan(st.power_law_fit(t, s, 1e5, 1e6)[0])


def _ensemble(m, quiet, n):
    """``n`` walks of 4e4 orbits on ``m`` with a detector of ``quiet`` orbits, as the
    arrays ``stickiness`` reads of an ensemble."""
    det = fastmap.CaptureDetector(quiet_orbits=quiet)
    res = fastmap.run_ensemble(m, n, 40_000, 5, detector=det, keep=8, n_workers=2,
                               omega_range=(60.0, 150.0))
    walks = {k: np.array([r[k] for r in res]) for k in
             ("theta0", "omega0", "omega", "n_orbits", "reason")}
    walks["capture_orbit"] = np.array([-1 if r["capture_orbit"] is None else r["capture_orbit"]
                                       for r in res])
    return det, walks


def test_stickiness_checks_its_walks_against_the_ensemble(toy_table):
    """On a synthetic chaotic map the walks from an ensemble's initial states declare
    where that ensemble's walker did and end where its uncaptured walks ended; a tampered
    ensemble is caught."""
    m = toy_table
    det, walks = _ensemble(m, 500, 6)
    kw = dict(n_walks=6, n_orbits=40_000, detector=det, quiets=(50, 500, 5000),
              fit_range=(2.0, 1e3), n_bootstrap=50, ensemble_quiet=500,
              ensemble_orbits=40_000, run=Run(n_workers=2))
    out = st.stickiness(m, walks, **kw)
    assert out["ensemble_checked"] == 6 and out["ensemble_mismatches"] == 0
    assert out["runs"] > 1000 and out["per_quiet"][0]["quiet"] == 50
    fr = [q["fraction_declared"] for q in out["per_quiet"]]
    assert fr[0] >= fr[1] >= fr[2]                  # a longer threshold declares less
    assert out["exponent"] > 0 and out["exponent_ci"][0] <= out["exponent_ci"][1]
    bad = dict(walks, omega=walks["omega"] + 1e-9)
    out2 = st.stickiness(m, bad, **kw)
    n_max = int(np.sum(walks["reason"] == "max_orbits"))
    assert n_max > 0 and out2["ensemble_mismatches"] == n_max


def test_a_longer_ensemble_checks_the_declarations(toy_table):
    """Against an ensemble that walked twice as long, the walks it captured within the
    stickiness orbits are declared where it declared them, and the rest (captured later or
    never) are not declared; moving one capture beyond the stickiness orbits is caught."""
    m = toy_table
    det, walks = _ensemble(m, 100, 8)
    kw = dict(n_walks=8, n_orbits=15_000, detector=det, quiets=(50, 100), fit_range=(2.0, 1e3),
              n_bootstrap=20, ensemble_quiet=100, ensemble_orbits=40_000,
              run=Run(n_workers=2))
    out = st.stickiness(m, walks, **kw)
    cap = walks["reason"] == "captured"
    early = cap & (walks["n_orbits"] <= 15_000)
    # all three cases occur: captured within the walks, captured later, never captured
    assert early.any() and (cap & ~early).any() and (~cap).any()
    assert out["ensemble_checked"] == np.isin(walks["reason"], ["captured", "max_orbits"]).sum()
    assert out["ensemble_mismatches"] == 0
    assert out["per_quiet"][1]["fraction_declared"] == early.mean()
    i = int(np.nonzero(early)[0][0])
    late = dict(walks, n_orbits=walks["n_orbits"].copy())
    late["n_orbits"][i] = 15_001         # as if declared after the stickiness walks end
    assert st.stickiness(m, late, **kw)["ensemble_mismatches"] == 1


def test_bad_input():
    with pytest.raises(ValueError, match="table must be a fast map"):
        st.stickiness(object(), {}, n_walks=1, n_orbits=1, detector=fastmap.CaptureDetector())
