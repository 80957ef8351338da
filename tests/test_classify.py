import math

import numpy as np
import pytest

from hy51lib import classify, planar
from hy51lib.body import HY51

RNG = np.random.default_rng(11)


def synthetic(n=60, rot_half_turns=1928.0, theta_c=0.0, omega=964.0, jitter_th=0.01,
              jitter_om=1e-4, alternate=0.0):
    """theta_ap advancing by rot_half_turns * pi per orbit about theta_c, with jitter."""
    k = np.arange(n + 1)
    th = theta_c + k * rot_half_turns * math.pi + jitter_th * RNG.standard_normal(n + 1)
    om = omega + jitter_om * RNG.standard_normal(n + 1) + alternate * (-1.0) ** k
    return th, om


def test_regular_aligned_integer():
    c = classify.classify(*synthetic())
    assert (c.kind, c.orientation, c.commensurability, c.order) == ("regular", "aligned", "964:1", 1)
    assert c.label == "regular aligned"


def test_regular_sidewise_half_integer():
    c = classify.classify(*synthetic(rot_half_turns=1927.0, theta_c=math.pi / 2, omega=963.5))
    assert (c.kind, c.orientation, c.commensurability) == ("regular", "sidewise", "1927:2")


def test_switching_quarter():
    # 4169:4: 2084.5 half turns per orbit -> theta_ap mod pi alternates theta0, theta0 + pi/2
    c = classify.classify(*synthetic(rot_half_turns=2084.5, theta_c=math.pi / 4, omega=1042.25))
    assert c.kind == "switching" and c.commensurability == "4169:4" and c.order == 4
    assert sorted(c.theta_cycle) == pytest.approx([math.pi / 4, 3 * math.pi / 4], abs=0.02)


def test_jumping_two_levels():
    c = classify.classify(*synthetic(rot_half_turns=1917.0, theta_c=math.pi / 2, omega=958.5,
                                     alternate=0.0794))
    assert c.kind == "jumping" and c.orientation == "sidewise"
    hi, lo = c.omega_levels
    assert hi == pytest.approx(958.5794, abs=1e-3) and lo == pytest.approx(958.4206, abs=1e-3)
    assert c.offset_from_commensurability == pytest.approx(0.0794, abs=1e-3)


def test_chaotic_random_walk_and_scrambled_theta():
    th, om = synthetic()
    om_walk = 500 + np.cumsum(RNG.normal(0, 5, om.size))
    assert classify.classify(th, om_walk).kind == "chaotic"
    th_rand = np.cumsum(RNG.uniform(0, 2000, om.size))
    c = classify.classify(th_rand, om)
    assert c.kind == "chaotic" and c.commensurability is None


def test_bad_input():
    with pytest.raises(ValueError, match="at least 5"):
        classify.classify([0, 1, 2], [1, 2, 3])
    with pytest.raises(ValueError, match="equal length"):
        classify.classify(np.zeros(10), np.zeros(9))
    with pytest.raises(ValueError, match="finite"):
        classify.classify(np.r_[np.zeros(9), np.nan], np.zeros(10))


@pytest.mark.parametrize("theta0, w0, label, comm", [
    (math.pi, 964.0, "regular aligned", "964:1"),
    (math.pi / 4, 1042.25, "switching", "4169:4"),
    (math.pi / 2, 958.57923, "jumping sidewise", "1917:2"),
])
def test_real_integrations(theta0, w0, label, comm):
    th, om, tp, op = planar.aphelion_section(theta0, w0, 24, perihelia=True, body=HY51)
    c = classify.classify(th, om, tp, op)
    assert c.label == label and c.commensurability == comm


def test_real_chaotic_integration():
    th, om = planar.aphelion_section(1.0, 500.0, 24, body=HY51)
    assert classify.classify(th, om).kind == "chaotic"


def test_orientation_helpers():
    assert classify.orientation_of(3.1) == "aligned"
    assert classify.orientation_of(1.6) == "sidewise"
    assert classify.orientation_of(0.8) == "oblique"
    m, r = classify.circular_mean_mod_pi([math.pi - 0.01, 0.01])
    assert min(m, math.pi - m) < 1e-12 and r > 0.999
    assert classify.commensurability(963.5) == (1927, 2)
    assert classify.commensurability(963.5001, tol=1e-5) is None


# --------------------------------------------------------------------- new kinds

def test_an_invariant_curve_without_resonance_is_quasi_periodic():
    """A slowly rotating body on a moderately eccentric orbit (e = 0.5, σ = 0.02) at
    0.11-0.13 n: ω stays within ±0.03 n with no p/q lock; the rotation number and main
    frequency of the two halves agree to ~1e-12 and ~1e-9 (an invariant curve), so it
    is quasi-periodic, not chaotic.  From 3.3 n the same body wanders: chaotic."""
    from hy51lib import Body
    body = Body(e=0.5, period=365.25, sigma=0.02)
    for w0 in (0.11, 0.13):
        th, om = planar.aphelion_section(0.3, w0, 400, body)
        c = classify.classify(th, om, theta_concentration=0.5)
        assert c.kind == "quasi-periodic" and c.commensurability is None
        assert c.details["rotation_drift"] < 1e-10 and c.details["frequency_drift"] < 1e-7
    th, om = planar.aphelion_section(0.3, 3.3, 400, body)
    assert classify.classify(th, om, theta_concentration=0.5).kind == "chaotic"
    th, om = planar.aphelion_section(0.3, 0.13, 400, body)
    assert classify.classify(th, om, theta_concentration=0.5, frequency_check=False).kind == "chaotic"


def test_a_regular_state_around_an_unstable_centre_is_not_regular():
    """The caller's centre decides: elliptic keeps "regular", a trace beyond ±2 makes the
    same sequence "unstable-centre", labelled by the kind of centre."""
    k = np.arange(201)
    th = 2 * np.pi * 963.5 * k + math.pi / 2 + 0.01 * np.sin(0.7 * k)
    om = 963.5 + 0.01 * np.cos(0.7 * k)
    assert classify.classify(th, om).kind == "regular"
    assert classify.classify(th, om, centre_trace=1.2).kind == "regular"
    c = classify.classify(th, om, centre_trace=-2.4)
    assert c.kind == "unstable-centre" and c.commensurability == "1927:2"
    assert c.label == "sidewise around a period-doubled centre"
    assert classify.classify(th, om, centre_trace=3.0).label == "sidewise around a hyperbolic centre"
    assert classify.centre_kind(-2.0) == "period-doubled" and classify.centre_kind(1.999) == "elliptic"
