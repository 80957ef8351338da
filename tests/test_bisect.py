"""The one bisection of the package (``hy51lib.bisect``), on predicates with known answers."""
import math

import pytest

from hy51lib.bisect import bisect_boundary, ray_boundary


def test_bisect_finds_a_known_boundary():
    edge = 0.31370
    b = bisect_boundary(lambda x: x < edge, 0.0, 1.0, 1e-4)
    assert b.found and b.inside < edge <= b.outside
    assert b.tolerance <= 1e-4 and b.outside - b.inside == pytest.approx(b.tolerance)
    # Works in the other direction too (inside above outside).
    b = bisect_boundary(lambda x: x > -edge, 0.0, -1.0, 1e-4)
    assert b.outside <= -edge < b.inside


def test_ray_boundary_is_the_innermost():
    pred = lambda d: d < 0.3 or 0.5 <= d < 0.6                       # noqa: E731
    b = ray_boundary(pred, 0.05, 2.0, 1e-3)
    assert b.found and b.inside < 0.3 <= b.outside and b.tolerance <= 1e-3
    b = ray_boundary(lambda d: True, 0.1, 0.35, 1e-3)
    assert not b.found and b.outside is None and b.inside == pytest.approx(0.35)
    assert math.isinf(b.tolerance)


def test_bisect_validation():
    with pytest.raises(ValueError, match="tol"):
        bisect_boundary(lambda x: True, 0.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="differ"):
        bisect_boundary(lambda x: True, 1.0, 1.0, 0.1)
    with pytest.raises(ValueError, match="not a bracket"):
        bisect_boundary(lambda x: True, 0.0, 1.0, 0.1, check_ends=True)
    with pytest.raises(ValueError, match="step"):
        ray_boundary(lambda d: True, -0.1, 1.0, 0.01)
    with pytest.raises(ValueError, match="max_distance"):
        ray_boundary(lambda d: True, 0.1, 0.0, 0.01)


def test_fixed_halvings_and_infos():
    # n_halvings: exactly that many evaluations; the infos are those of the final ends.
    calls = []

    def pred(x):
        calls.append(x)
        return x < 0.3, round(x, 6)

    b = bisect_boundary(pred, 0.0, 1.0, n_halvings=5, inside_info="lo", outside_info="hi")
    assert b.n_evals == 5 == len(calls)
    assert b.tolerance == pytest.approx(1 / 32)
    assert b.inside < 0.3 <= b.outside
    assert b.inside_info == round(b.inside, 6) and b.outside_info == round(b.outside, 6)
    # An end that never moved keeps the info passed in.
    b = bisect_boundary(lambda x: (False, x), 0.0, 1.0, n_halvings=3, inside_info="lo")
    assert b.inside == 0.0 and b.inside_info == "lo" and b.outside == 0.125
    with pytest.raises(ValueError, match="exactly one"):
        bisect_boundary(pred, 0.0, 1.0)
    with pytest.raises(ValueError, match="exactly one"):
        bisect_boundary(pred, 0.0, 1.0, 0.1, n_halvings=2)
    with pytest.raises(ValueError, match="n_halvings"):
        bisect_boundary(pred, 0.0, 1.0, n_halvings=-1)
    with pytest.raises(RuntimeError, match="evaluations"):
        bisect_boundary(pred, 0.0, 1.0, 1e-9, max_evals=5)


def test_halvings_match_the_tolerance_count():
    # ceil(log2(width / tol)) halvings reach the same bracket as the tolerance form.
    edge = 0.123456789
    a = bisect_boundary(lambda x: x < edge, 0.01, 0.9, 1e-5)
    b = bisect_boundary(lambda x: x < edge, 0.01, 0.9,
                        n_halvings=math.ceil(math.log2(0.89 / 1e-5)))
    assert (a.inside, a.outside) == (b.inside, b.outside)
