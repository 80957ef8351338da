"""Island mapping: stay test, centres, bisection, scans, grouping (hy51lib.islands)."""
import math

import numpy as np
import pytest

from hy51lib import HY51, catalogue, islands, planar


@pytest.fixture(scope="module")
def centre964():
    return islands.symmetric_center(0.0, 964.0, body=HY51)


@pytest.fixture(scope="module")
def isl964(centre964):
    return islands.Island("964:1", 0.0, centre964["omega"], kind="regular", orientation="aligned")


# ----------------------------------------------------------------------------- centres

def test_symmetric_center_is_a_periodic_point(centre964):
    c = centre964
    assert c["commensurability"] == "964:1"
    assert c["elliptic"] and -2 < c["trace"] < -1.9        # close to period doubling
    assert abs(c["omega"] - 964.0) < 1e-3
    assert min(c["theta_peri"], math.pi - c["theta_peri"]) < 1e-6   # aligned at perihelion
    th, w, status = planar.one_orbit(0.0, c["omega"], planar.kernel_params(HY51), 1e-12, 1e-12,
                                     2_000_000)
    assert status == 0
    assert abs(th - 2 * math.pi * 964) < 1e-6                # back to theta = 0 mod pi
    assert abs(w - c["omega"]) < 1e-6


def test_symmetric_center_sidewise_half_integer():
    c = islands.symmetric_center(math.pi / 2, 963.5, body=HY51)
    assert c["commensurability"] == "1927:2" and c["elliptic"]
    assert abs(c["omega"] - 963.5) < 1e-3


def test_symmetric_center_validation():
    with pytest.raises(ValueError, match="0 or pi/2"):
        islands.symmetric_center(0.3, 964.0, body=HY51)
    with pytest.raises(ValueError, match="half_range"):
        islands.symmetric_center(0.0, 964.0, half_range=0.3, body=HY51)


# ----------------------------------------------------------------------------- tracking

def test_track_matches_aphelion_section():
    th, om = planar.aphelion_section(0.1, 964.05, 5, body=HY51)
    tr = islands.track(0.1, 964.05, 5, ["964:1"], omega_band=(960.0, 970.0), psi_max=math.pi, body=HY51)
    assert tr.survived and tr.n_done == 5 and tr.alive == ("964:1",)
    np.testing.assert_allclose(tr.theta_ap, th, rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr.omega_ap, om, rtol=0, atol=1e-9)
    # The kicked path (two integrations per orbit) with a negligible kick agrees too.
    tk = islands.track(0.1, 964.05, 5, ["964:1"], omega_band=(960.0, 970.0), psi_max=math.pi,
                       kick=1e-300, body=HY51)
    np.testing.assert_allclose(tk.omega_ap, om, rtol=0, atol=1e-8)
    np.testing.assert_allclose(tk.theta_ap, th, rtol=0, atol=1e-6)


def test_track_early_exit_reasons():
    tr = islands.track(math.pi / 2, 964.0, 50, ["964:1"], theta_ref=0.0, body=HY51)
    assert not tr.survived and tr.n_done < 5 and "slipped" in tr.reason
    tr = islands.track(0.0, 964.0, 50, ["964:1"], omega_band=(964.5, 965.0), body=HY51)
    assert not tr.survived and tr.n_done == 0 and "band" in tr.reason


def test_kick_changes_the_spin_at_perihelion():
    # One orbit, kick only at the first perihelion: the perihelion record shows it.
    a = islands.track(0.0, 964.0, 1, ["964:1"], psi_max=math.pi, body=HY51)
    b = islands.track(0.0, 964.0, 1, ["964:1"], psi_max=math.pi, kick=0.01, body=HY51)
    assert b.omega_peri[0] - a.omega_peri[0] == pytest.approx(0.01, abs=1e-9)
    assert b.omega_ap[1] != pytest.approx(a.omega_ap[1], abs=1e-6)


# ----------------------------------------------------------------------------- stay test

def test_stays_true_in_the_964_island(isl964):
    ok, tr, cl = islands.stays_in_island(0.0, 964.0, isl964, 200, return_track=True, body=HY51)
    assert ok and tr.n_done == 200
    assert cl.label == "regular aligned" and cl.commensurability == "964:1"
    # The same verdict from the section alone.
    assert islands.section_in_island(tr.theta_ap, tr.omega_ap, isl964, tr.theta_peri,
                                     tr.omega_peri)


def test_stays_false_outside(isl964):
    assert not islands.stays_in_island(0.0, 965.5, isl964, 200, body=HY51)          # another spin
    ok, tr, _ = islands.stays_in_island(math.pi / 2, 964.0, isl964, 200, return_track=True, body=HY51)
    assert not ok and tr.n_done < 10                                     # early exit
    # An island wrongly declared sidewise rejects the aligned orbit.
    wrong = islands.Island("964:1", 0.0, isl964.omega_c, orientation="sidewise")
    assert not islands.stays_in_island(0.0, 964.0, wrong, 40, body=HY51)


def test_zero_kick_stays_big_kick_escapes(isl964):
    assert islands.stays_in_island(0.0, isl964.omega_c, isl964, 60, kick=0.0,
                                   check_orientation=False, body=HY51)
    ok, tr, _ = islands.stays_in_island(0.0, isl964.omega_c, isl964, 60, kick=0.5,
                                        check_orientation=False, return_track=True, body=HY51)
    assert not ok and tr.n_done < 10


def test_section_in_island_rejects_a_slip(isl964):
    th, om = planar.aphelion_section(0.0, isl964.omega_c, 10, body=HY51)
    assert islands.section_in_island(th, om, isl964)
    # Half a turn ahead during orbits 5-6 only: invisible mod pi and in the mean spin,
    # so only the resonant-angle test can catch it.
    k = np.arange(th.size)
    slipped = th + np.pi * ((k >= 5) & (k < 7))
    assert not islands.section_in_island(slipped, om, isl964)
    assert not islands.section_in_island(th, om + 0.6, isl964)      # out of the band


# ----------------------------------------------------------------------------- scans

def test_candidate_rotations():
    c = islands.candidate_rotations(964.0, 0.5, 4)
    assert "964:1" in c and "1927:2" in c and "3857:4" in c
    for s in c:
        p, q = map(int, s.split(":"))
        assert q <= 4 and abs(p / q - 964.0) <= 0.5
    assert len(c) == len(set(c))


def test_scan_start_names_the_resonances():
    r = islands.scan_start(0.0, 964.0, 24, body=HY51)
    assert r["stable"] and r["label"] == "regular aligned" and r["commensurability"] == "964:1"
    r = islands.scan_start(math.pi / 2, 964.0, 24, body=HY51)                   # the 964:1 saddle
    assert not r["stable"] and r["n_done"] < 24


def test_group_islands_merges_and_splits():
    w = np.array([1.0, 1.05, 1.10, 1.15, 1.20, 1.25, 1.30, 1.60, 1.65])
    st = np.array([1, 1, 1, 0, 1, 1, 1, 1, 1], bool)
    keys = ["a", "a", "a", "a", "a", "b", "b", "b", "b"]
    # shuffled input order must not matter
    perm = np.array([4, 0, 8, 2, 6, 1, 3, 7, 5])
    g = catalogue.group_islands(w[perm], [keys[i] for i in perm], st[perm], 0.05)
    got = [sorted(float(w[perm][i]) for i in grp) for grp in g]
    assert got == [[1.0, 1.05, 1.10], [1.20], [1.25, 1.30], [1.60, 1.65]]
    with pytest.raises(ValueError, match="same length"):
        catalogue.group_islands(w, keys[:-1], st, 0.05)
    with pytest.raises(ValueError, match="step"):
        catalogue.group_islands(w, keys, st, 0.0)


def _rec(theta0, omega0, stable, label="regular aligned", comm="964:1", dev=0.1, mean=None,
         levels=None):
    kind = label.split()[0] if label else None
    return dict(theta0=theta0, omega0=omega0, stable=stable, kind=kind if stable else None,
                orientation=(label.split()[1] if stable and " " in label else None),
                label=label if stable else None, commensurability=comm if stable else None,
                omega_mean=omega0 if mean is None else mean, theta_dev=dev if stable else None,
                omega_levels=levels, theta_cycle=(theta0,) if stable else None)


def test_catalogue_islands_rows():
    recs = [_rec(0.0, 963.8, False), _rec(0.0, 963.85, True, dev=0.2),
            _rec(0.0, 963.9, True, dev=0.1), _rec(0.0, 963.95, True, dev=0.01, mean=963.9998),
            _rec(0.0, 964.0, True, dev=0.05), _rec(0.0, 964.05, False),
            _rec(1.0, 964.0, True, label="switching", comm="3857:4", dev=0.0)]
    rows = catalogue.catalogue_islands(recs, 0.05)
    assert len(rows) == 2
    r = rows[0]
    assert r["label"] == "regular aligned" and r["commensurability"] == "964:1"
    assert r["n_starts"] == 4 and r["center_omega_n"] == pytest.approx(963.9998)
    assert r["half_width_omega_n"] == pytest.approx(0.5 * 0.15 + 0.025)
    assert r["half_width_theta_rad"] == pytest.approx(0.2)
    assert rows[1]["kind"] == "switching" and rows[1]["line_theta_rad"] == 1.0
    on, which = catalogue.on_catalogue([0.01, 0.01, 1.5], [963.95, 964.5, 963.95], rows)
    assert list(on) == [True, False, False] and which[0] == 0


def test_catalogue_majority_label_and_levels():
    lv = (958.579, 958.420)
    recs = [_rec(1.57, 958.35, True, "regular sidewise", "1917:2", dev=0.11),
            _rec(1.57, 958.40, True, "jumping sidewise", "1917:2", dev=0.02, levels=lv),
            _rec(1.57, 958.45, True, "jumping sidewise", "1917:2", dev=0.03, levels=lv),
            _rec(1.57, 958.50, True, "regular sidewise", "1917:2", dev=0.04)]
    rows = catalogue.catalogue_islands(recs, 0.05)
    assert len(rows) == 1
    r = rows[0]
    assert r["kind"] == "jumping"          # tie 2:2 -> the most central member's label
    assert r["center_omega_n"] == pytest.approx(958.420)   # level nearest that member
    assert r["member_labels"].count(":2") == 2


# ----------------------------------------------------------------------------- validation

def test_validation_errors(isl964):
    with pytest.raises(ValueError, match="p:q"):
        islands.Island("964/1", 0.0, 964.0)
    with pytest.raises(ValueError, match="kind"):
        islands.Island("964:1", 0.0, 964.0, kind="chaotic")
    with pytest.raises(ValueError, match="omega_band"):
        islands.Island("964:1", 0.0, 964.0, omega_band=0.0)
    with pytest.raises(ValueError, match="n_orbits"):
        islands.track(0.0, 964.0, 0, ["964:1"], body=HY51)
    with pytest.raises(ValueError, match="psi_max"):
        islands.track(0.0, 964.0, 5, ["964:1"], psi_max=4.0, body=HY51)
    with pytest.raises(ValueError, match="omega_band"):
        islands.track(0.0, 964.0, 5, ["964:1"], omega_band=(965.0, 963.0), body=HY51)
    with pytest.raises(ValueError, match="commensurability"):
        islands.track(0.0, 964.0, 5, [], body=HY51)
    with pytest.raises(ValueError, match="finite"):
        islands.track(float("nan"), 964.0, 5, ["964:1"], body=HY51)
    with pytest.raises(ValueError, match="n_orbits"):
        islands.stays_in_island(0.0, 964.0, isl964, 3, body=HY51)
    with pytest.raises(ValueError, match="Island"):
        islands.stays_in_island(0.0, 964.0, "964:1", 10, body=HY51)
    with pytest.raises(ValueError, match="half_range"):
        islands.candidate_rotations(964.0, 0.0)
    with pytest.raises(ValueError, match="axis"):
        islands.measure_side(dict(island=isl964, axis="phi", sign=1, step=0.1, tol=0.01,
                                  max_distance=1.0, n_orbits=10))
    with pytest.raises(ValueError, match="body"):
        islands.track(0.0, 964.0, 5, ["964:1"], body="HY51")


def test_apply_centre_names_a_period_doubled_island_jumping():
    lv = (958.579, 958.420)
    recs = [_rec(math.pi / 2, 958.35, True, "regular sidewise", "1917:2", dev=0.11),
            _rec(math.pi / 2, 958.40, True, "jumping sidewise", "1917:2", dev=0.02, levels=lv),
            _rec(math.pi / 2, 958.45, True, "regular sidewise", "1917:2", dev=0.04),
            _rec(math.pi / 2, 958.50, True, "regular sidewise", "1917:2", dev=0.05)]
    rows = catalogue.catalogue_islands(recs, 0.05)
    assert rows[0]["kind"] == "regular" and catalogue.on_symmetry_line(rows[0])
    centre = dict(omega=958.4998, trace=-2.17, commensurability="1917:2", theta_a=math.pi / 2)
    assert catalogue.apply_centre(rows[0], centre, recs, 0.05)
    assert rows[0]["kind"] == "jumping" and rows[0]["elliptic"] is False
    assert rows[0]["center_omega_n"] == 958.4998 and rows[0]["omega_level_high_n"] == 958.579
    # another resonance's periodic point, or one far away, is not used
    rows = catalogue.catalogue_islands(recs, 0.05)
    assert not catalogue.apply_centre(rows[0], dict(centre, commensurability="959:1"), recs, 0.05)
    assert not catalogue.apply_centre(rows[0], dict(centre, omega=959.5), recs, 0.05)
    assert rows[0]["kind"] == "regular" and rows[0]["trace"] is None


def test_resonance_centre_tells_stable_from_period_doubled():
    """Of the sidewise κ:2 resonances of Figs. 2 and 7: 963.5 n (1927:2, the paper's
    lowest high-spin end state) has an elliptic centre (trace −1.985); the jumping
    resonance's levels straddle the period-doubled centre 958.4998 n (1917:2, trace
    −2.17); a state the sequence calls regular at 955.5 n sits on a period-doubled
    centre too (trace −2.29), so it is no island.  A chaotic state has no centre."""
    from hy51lib import classify as cl
    got = {}
    for w0 in (963.5, 958.57923, 955.5):
        th, om = planar.aphelion_section(math.pi / 2, w0, 200, HY51)
        c = cl.classify(th, om, theta_concentration=0.5)
        r = islands.resonance_centre(c, HY51)
        got[w0] = (c.kind, r["commensurability"], round(r["omega"], 3), r["trace"], r["centre"])
    assert got[963.5][:3] == ("regular", "1927:2", 963.5) and got[963.5][4] == "elliptic"
    assert -1.999 < got[963.5][3] < -1.95
    assert got[958.57923][:3] == ("jumping", "1917:2", 958.5)
    assert got[958.57923][4] == "period-doubled" and got[958.57923][3] < -2.1
    assert got[955.5][4] == "period-doubled" and got[955.5][3] < -2.2
    th, om = planar.aphelion_section(0.3, 300.0, 50, HY51)
    assert islands.resonance_centre(cl.classify(th, om), HY51) is None


def test_a_quasi_periodic_start_is_no_island():
    """A start that survives tracking near 1010:1 with no p/q lock (mean spin 1009.9969 n,
    3e-3 n off) and an invariant curve by frequency analysis is quasi-periodic: regular
    motion, but no resonance's island, so a scan does not catalogue it."""
    r = islands.scan_start(0.0, 1009.8, 64, body=HY51)
    assert r["survived"] and r["kind"] == "quasi-periodic" and not r["stable"]
    r = islands.scan_start(0.0, 1010.0, 64, body=HY51)              # the 1010:1 centre itself
    assert r["kind"] == "regular" and r["stable"] and r["commensurability"] == "1010:1"
