import math

import pytest

from hy51lib import HY51, HY51_3D, Body, moments_from_ratios


def test_hy51_derived():
    assert HY51.e == 0.9684 and HY51.sigma == 0.2
    assert HY51.T == pytest.approx(4.17 * 365.25)
    assert HY51.n == pytest.approx(0.00412528, rel=1e-5)
    assert HY51.q == pytest.approx(2.59 * (1 - 0.9684))


def test_moments_from_ratios_reproduce_the_paper_ratios():
    A, B, C = HY51_3D.moments
    assert (B - A) / C == pytest.approx(0.1611, abs=2e-4)
    assert (C - A) / B == pytest.approx(0.3423, abs=2e-4)
    assert (C - B) / A == pytest.approx(0.1918, abs=2e-4)
    assert HY51_3D.sigma == pytest.approx((B - A) / C)


def test_moments_from_exact_ratios_are_exact():
    A, B, C = 0.5, 0.8, 1.0
    got = moments_from_ratios((B - A) / C, (C - A) / B, (C - B) / A)
    assert got == pytest.approx((A, B, C), abs=1e-12)


@pytest.mark.parametrize("kw, word", [
    (dict(e=1.0), "e must be in [0, 1)"),
    (dict(e=1.5), "e must be in [0, 1)"),
    (dict(e=-0.1), "e must be in [0, 1)"),
    (dict(e=float("nan")), "e must be finite"),
    (dict(period=0.0), "period must be > 0"),
    (dict(period=-3.0), "period must be > 0"),
    (dict(sigma=0.0), "sigma must be in (0, 1)"),
    (dict(sigma=-0.2), "sigma must be in (0, 1)"),
    (dict(sigma=1.0), "sigma must be in (0, 1)"),
    (dict(sigma="0.2"), "sigma must be a finite real"),
])
def test_bad_parameters(kw, word):
    args = dict(e=0.9684, period=1523.0, sigma=0.2)
    args.update(kw)
    with pytest.raises(ValueError) as exc:
        Body(**args)
    assert word in str(exc.value)


@pytest.mark.parametrize("moments, word", [
    ((0.9, 0.8, 1.0), "ordered A <= B <= C"),
    ((0.2, 0.3, 1.0), "C <= A + B"),
    ((-0.1, 0.8, 1.0), "positive"),
    ((0.5, 0.8), "3 entries"),
])
def test_bad_moments(moments, word):
    with pytest.raises(ValueError) as exc:
        Body(e=0.5, period=100.0, moments=moments)
    assert word in str(exc.value)


def test_sigma_must_agree_with_moments():
    with pytest.raises(ValueError, match="disagrees"):
        Body(e=0.5, period=100.0, sigma=0.25, moments=(0.5, 0.8, 1.0))
    b = Body(e=0.5, period=100.0, moments=(0.5, 0.8, 1.0))
    assert b.sigma == pytest.approx(0.3)


def test_body_is_immutable_and_replace_revalidates():
    with pytest.raises(Exception):
        HY51.e = 0.5
    b = HY51.replace(sigma=0.3)
    assert b.sigma == 0.3 and b.e == HY51.e
    with pytest.raises(ValueError):
        HY51.replace(e=2.0)
    assert math.isclose(HY51_3D.replace(e=0.9).sigma, HY51_3D.sigma)


def test_no_function_takes_2006_hy51_as_a_hidden_default():
    # The body is a parameter: every function of the package that depends on it takes it
    # without a default.  Only the two maps built for 2006 HY51 alone keep it: the
    # authors' map (their grid and FITPACK fit are of that body) and the half-orbit map
    # (its grids, maps.halforbit.GRIDS, are that body's).
    import importlib
    import inspect
    import pkgutil

    import hy51lib
    from hy51lib.body import Body
    own = ("hy51lib.maps.published", "hy51lib.maps.halforbit")
    found, inside = [], []
    for info in pkgutil.walk_packages(hy51lib.__path__, "hy51lib."):
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            members = [(name, obj)]
            if inspect.isclass(obj):
                members += [(f"{name}.{k}", getattr(obj, k)) for k, v in vars(obj).items()
                            if isinstance(v, (classmethod, staticmethod)) or callable(v)]
            for qual, f in members:
                if not callable(f) or getattr(f, "__module__", None) != info.name:
                    continue
                try:
                    params = inspect.signature(f).parameters.values()
                except (TypeError, ValueError):
                    continue
                if any(isinstance(p.default, Body) for p in params):
                    found.append((info.name, qual))
        # nor a fallback inside a function (``task.get("period", HY51.period)``); the
        # grid derivation scales 2006 HY51's measured grid to the body, by name
        import ast
        tree = ast.parse(inspect.getsource(mod))
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if any(isinstance(n, ast.Name) and n.id in ("HY51", "HY51_3D")
                       for n in ast.walk(fn)) and info.name not in own and \
                        (info.name, fn.name) != ("hy51lib.maps.grid", "derive_grid"):
                    inside.append((info.name, fn.name))
    assert found and all(m in own for m, _ in found), found
    assert not inside, inside
