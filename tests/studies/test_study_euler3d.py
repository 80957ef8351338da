"""hy51lib.studies.euler3d: validation, the geometric bisection, and a tiny escape search."""
import math

import numpy as np
import pytest

from hy51lib.studies import euler3d as study


@pytest.mark.parametrize("bad, name", [
    (dict(n_orbits=-5), "n_orbits"), (dict(escape_orbits_max=2.5), "escape_orbits_max"),
    (dict(mode="fast"), "mode"), (dict(rtol=1.5), "rtol"),
    (dict(angles0=[0.0, 0.0]), "angles0"), (dict(omega0=[0.0, 0.0, float("inf")]), "omega0"),
    (dict(escape_families=["spins"]), "escape_families"),
    (dict(escape_families=[]), "escape_families"),
    (dict(escape_families=["paper", "paper"]), "escape_families"),
    (dict(escape_scale_max={"paper": 30.0}), "escape_scale_max"),
    (dict(escape_scale_max={"paper": 0.5, "rates": 5.0, "tilts": 5.0, "omega3": 5.0}),
     "escape_scale_max"),
    (dict(escape_grid_points=1), "escape_grid_points"),
    (dict(escape_bisect_steps=1.5), "escape_bisect_steps"),
    (dict(spin_out_omega3_n=0.0), "spin_out_omega3_n"),
    (dict(leave_phase_rad=2.0), "leave_phase_rad"),
    (dict(n_workers=-1), "n_workers"), (dict(kick=1), "kick"),
])
def test_validate_rejects(bad, name):
    with pytest.raises(ValueError, match=name):
        study.validate(bad)


def test_geometric_bisection_evaluates_the_geometric_means():
    threshold = 7.0
    got, infos = study.geometric_bisection(lambda s: (s < threshold, s), 1.0, 100.0, 4)
    lo, hi, want = 1.0, 100.0, []                 # the hand-written loop it replaces
    for _ in range(4):
        mid = math.sqrt(lo * hi)
        want.append(mid)
        lo, hi = (mid, hi) if mid < threshold else (lo, mid)
    assert infos == want                          # bit for bit, in evaluation order
    assert math.exp(got.inside) < threshold <= math.exp(got.outside)
    assert got.tolerance == pytest.approx(math.log(100.0) / 16)
    assert got.n_evals == 4


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("HY51_ROOT", str(tmp_path_factory.mktemp("root")))
    # Ω3 offsets 0.01 s n up to s = 200 (2 n): on 2-orbit runs only an offset beyond the
    # 1 n spin-out criterion itself escapes, so the threshold must bracket s = 100.
    res = study.compute(study.validate(dict(
        mode="ci", n_orbits=3, escape_orbits_max=2, escape_grid_points=2,
        escape_families=["omega3"], escape_scale_max={"omega3": 200.0}, escape_bisect_steps=3,
        n_workers=2)))
    mp.undo()
    return res


def test_the_papers_start_stays_in_964_to_1(tiny):
    assert tiny["stable"]
    lib = tiny["libration"]
    assert lib["phase_max_abs_rad"] < 0.01 and lib["omega3_max_deviation_n"] < 0.01
    # an independent reading of the same section
    assert tiny["omega3_libration_n"] == 0.5 * np.ptp(tiny["omega"][:, 2])
    assert tiny["pitch_libration_rad"] == 0.5 * np.ptp(tiny["angles"][:, 1])
    assert tiny["angles"].shape == (4, 3)


def test_the_omega3_threshold_brackets_the_criterion(tiny):
    fam = tiny["escape_search"]["families"]["omega3"]
    lo, hi = fam["escape_bracket"]
    assert lo < 100.0 < hi                                    # Ω3 − 964 n = 1 n at s = 100
    assert hi / lo == pytest.approx(200.0 ** (1 / 8))         # 3 halvings of log s
    assert tiny["escape_omega3_escapes"] is True
    assert tiny["escape_omega3_scale"] == hi and tiny["escape_omega3_orbits"] == 0
    assert tiny["escape_omega3_scale_max"] == 200.0
    assert tiny["escape_search"]["n_trials"] == 2 + 3
    assert "escape_paper_orbits" not in tiny                  # not searched: no row
    assert tiny["escape_scale_factor"] == hi                  # headline: the only family
    # the planar model sees the same immediate spin-out
    planar = tiny["escape_search"]["planar_omega3"]
    p_lo = max(r["scale"] for r in planar if r["spin_out"] < 0)
    p_hi = min(r["scale"] for r in planar if r["spin_out"] >= 0)
    assert p_lo < 100.0 < p_hi
