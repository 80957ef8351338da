"""Frequency analysis (``hy51lib.frequency``) on the standard map and known signals."""
import math

import numpy as np
import pytest

from hy51lib import frequency as F


def standard_map(x, p, K, n):
    """Chirikov's map p' = p + K sin x, x' = x + p' (x unwrapped)."""
    xs, ps = [x], [p]
    for _ in range(n):
        p = p + K * math.sin(x)
        x = x + p
        xs.append(x)
        ps.append(p)
    return np.array(xs), np.array(ps)


@pytest.mark.parametrize("K, x0, p0", [(0.5, 0.1, 1.5), (0.5, 3.0, 0.3), (1.5, 3.1, 0.2)])
def test_invariant_curves_are_regular(K, x0, p0):
    """A rotational KAM curve (K = 0.5) and two librations about the stable fixed point
    (x = π): the two halves of 2 × 500 iterates agree to ~1e-12 in rotation number and
    ~1e-9 in main frequency, far inside the tolerances."""
    d = F.drift(*standard_map(x0, p0, K, 1000))
    assert d.rotation_drift < 1e-11 and d.frequency_drift < 1e-8
    assert F.regular_by_frequency(d)


@pytest.mark.parametrize("K, x0, p0", [(0.97, 0.0, 2.4), (1.5, 0.5, 2.5), (5.0, 0.1, 1.5)])
def test_chaotic_orbits_are_not(K, x0, p0):
    """The chaotic layer of the golden curve at K = 0.97 (critical K_c = 0.9716) and the
    chaotic sea at K = 1.5 and 5: drifts of 1e-5 and more."""
    d = F.drift(*standard_map(x0, p0, K, 10_000))
    assert max(d.rotation_drift, d.frequency_drift) > 1e-5
    assert not F.regular_by_frequency(d)


def test_rotation_number_of_a_twist_and_the_weights():
    w = F.bump_weights(1000)
    assert w.sum() == pytest.approx(1.0) and w[0] < 1e-100 and w.argmax() in (499, 500)
    # free rotation by a golden turn: the weighted average is exact to rounding
    g = (math.sqrt(5) - 1) / 2
    theta = 2 * math.pi * g * np.arange(501) + 0.3
    assert F.rotation_number(theta) == pytest.approx(g, abs=1e-14)


def test_main_frequency_converges_on_known_signals():
    k = np.arange(4001)
    nu = 0.123456789
    x = np.cos(2 * math.pi * nu * k) + 0.3 * np.cos(2 * math.pi * 0.31 * k + 1.0)
    assert abs(F.main_frequency(x) - nu) < 5e-9
    z = np.exp(2j * math.pi * 0.7071 * k[:2001])               # complex: full band
    assert abs(F.main_frequency(z) - 0.7071) < 1e-9


def test_bad_input():
    with pytest.raises(ValueError, match="32 orbits"):
        F.drift(np.zeros(10), np.zeros(10))
    with pytest.raises(ValueError, match="equal length"):
        F.drift(np.zeros(100), np.zeros(99))
    with pytest.raises(ValueError, match="finite"):
        F.drift(np.full(100, np.nan), np.zeros(100))
