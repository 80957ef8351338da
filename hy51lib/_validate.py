"""The one set of input checks of the package.

Every public function validates its arguments with these before any compiled code runs,
and raises ``ValueError`` naming the parameter and its allowed range.
"""
from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["check_finite", "check_n_orbits", "check_tol", "check_flag",
           "check_vec3", "check_choice", "check_seed", "check_threshold", "check_start",
           "check_int", "check_real", "with_defaults"]


def _is_real(x):
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def check_finite(name, value):
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name``."""
    if not _is_real(value) and not (isinstance(value, np.ndarray) and value.ndim == 0):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite (in (-inf, inf)), got {value!r}")
    return v


def check_n_orbits(n_orbits, name="n_orbits", minimum=0):
    """Return ``n_orbits`` as an int, or raise ``ValueError`` (allowed: integer >= minimum)."""
    if isinstance(n_orbits, bool) or not isinstance(n_orbits, numbers.Integral):
        if isinstance(n_orbits, float) and n_orbits.is_integer():
            n_orbits = int(n_orbits)
        else:
            raise ValueError(f"{name} must be an integer >= {minimum}, got {n_orbits!r}")
    n_orbits = int(n_orbits)
    if n_orbits < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {n_orbits}")
    return n_orbits


def check_tol(rtol, atol):
    """Integrator tolerances: rtol in [1e-16, 1e-3], atol in [0, 1e-3]; returns floats."""
    rtol = check_finite("rtol", rtol)
    atol = check_finite("atol", atol)
    if not 1e-16 <= rtol <= 1e-3:
        raise ValueError(f"rtol must be in [1e-16, 1e-3], got {rtol!r}")
    if not 0.0 <= atol <= 1e-3:
        raise ValueError(f"atol must be in [0, 1e-3], got {atol!r}")
    return rtol, atol


def check_flag(name, value):
    """Return ``value`` as a bool if it is one (Python or numpy), else raise."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_vec3(name, value, unit):
    """Return ``value`` as a float64 array of shape (3,) with finite entries, else raise."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 finite real numbers ({unit}), got {value!r}") from None
    if a.shape != (3,):
        raise ValueError(f"{name} must have shape (3,) ({unit}), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (in (-inf, inf)) ({unit}), got {a.tolist()}")
    return a


def check_choice(name, value, choices):
    """Return ``value`` if it is one of ``choices``, else raise."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {tuple(choices)}, got {value!r}")
    return value


def check_names(name, value, choices, *, nonempty=False):
    """Return ``value`` as a list if it is a list or tuple of distinct members of
    ``choices`` (non-empty if ``nonempty``), else raise naming ``name``."""
    ok = (isinstance(value, (list, tuple)) and (value or not nonempty)
          and len(set(value)) == len(value) and all(v in choices for v in value))
    if not ok:
        what = "a non-empty list" if nonempty else "a list"
        raise ValueError(f"{name} must be {what} of distinct names from {tuple(choices)}, "
                         f"got {value!r}")
    return list(value)


def check_seed(seed, name="seed"):
    """Return ``seed`` as an int >= 0, else raise."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or int(seed) < 0:
        raise ValueError(f"{name} must be an integer >= 0, got {seed!r}")
    return int(seed)


def check_threshold(threshold):
    """A GALI threshold in [0, 1)."""
    threshold = check_finite("threshold", threshold)
    if not 0.0 <= threshold < 1.0:
        raise ValueError(f"threshold must be in [0, 1), got {threshold!r}")
    return threshold


def check_start(theta0, omega0, max_omega=1e5):
    """A planar start: finite theta0 (rad) and omega0 in [-max_omega, max_omega] (units of n)."""
    theta0 = check_finite("theta0", theta0)
    omega0 = check_finite("omega0", omega0)
    if abs(omega0) > max_omega:
        raise ValueError(f"omega0 must be in [-{max_omega:g}, {max_omega:g}] (units of n), "
                         f"got {omega0!r}")
    return theta0, omega0


def check_int(name, value, minimum=None, maximum=None):
    """Return ``value`` as an int (an integral float is accepted), else raise ``ValueError``
    naming ``name`` and its range [minimum, maximum]."""
    rng = (f"an integer in [{minimum if minimum is not None else '-inf'}, "
           f"{maximum if maximum is not None else 'inf'}]")
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, float)):
        raise ValueError(f"{name} must be {rng}, got {value!r}")
    if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
        raise ValueError(f"{name} must be {rng}, got {value!r}")
    v = int(value)
    if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
        raise ValueError(f"{name} must be {rng}, got {value!r}")
    return v


def check_real(name, value, lo=-math.inf, hi=math.inf, *, lo_open=False, hi_open=False):
    """Return ``value`` as a finite float in the interval from ``lo`` to ``hi`` (closed
    unless ``lo_open``/``hi_open``), else raise ``ValueError`` naming ``name`` and it."""
    v = check_finite(name, value)
    rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if (v < lo or (lo_open and v == lo)) or (v > hi or (hi_open and v == hi)):
        raise ValueError(f"{name} must be in {rng}, got {value!r}")
    return v


def with_defaults(params, defaults):
    """``params`` completed by ``defaults``; ``ValueError`` naming any unknown key.

    The first step of every study's ``validate``: a misspelt parameter must fail loudly
    rather than silently take its default.
    """
    unknown = sorted(set(params) - set(defaults))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}; allowed: {sorted(defaults)}")
    return {**defaults, **params}
