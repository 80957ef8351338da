"""Keplerian orbit geometry as functions of the eccentric anomaly (numba kernels).

Conventions: perihelion at E = 0 (t = 0 mod T), aphelion at E = +-pi (t = +-T/2).
Mean anomaly M = n t = E - e sin E; distance r/a = 1 - e cos E; true anomaly
f = 2 atan2(sqrt(1+e) sin(E/2), sqrt(1-e) cos(E/2)).
"""
import math

import numpy as np
from numba import njit

__all__ = ["mean_anomaly", "eccentric_anomaly", "true_anomaly", "radius",
           "sun_direction", "time_to_E", "E_to_time"]


@njit(cache=True)
def mean_anomaly(E, e):
    """Kepler's equation M = E - e sin E (rad)."""
    return E - e * math.sin(E)


@njit(cache=True)
def eccentric_anomaly(M, e):
    """Solve Kepler's equation E - e sin E = M for E (rad), any real M.

    Newton's method on the reduced anomaly in [-pi, pi], started from the
    Danby-type guess E0 = M + 0.85 e sign(sin M), which converges for every e < 1.
    """
    k = math.floor((M + math.pi) / (2.0 * math.pi))
    m = M - 2.0 * math.pi * k
    s = 1.0 if math.sin(m) >= 0.0 else -1.0
    E = m + 0.85 * e * s
    for _ in range(50):
        f = E - e * math.sin(E) - m
        fp = 1.0 - e * math.cos(E)
        dE = f / fp
        E -= dE
        if abs(dE) < 1e-15 * max(1.0, abs(E)):
            break
    return E + 2.0 * math.pi * k


@njit(cache=True)
def true_anomaly(E, e):
    """True anomaly f (rad) from E, continuous and equal to E at every apse."""
    k = math.floor((E + math.pi) / (2.0 * math.pi))
    er = E - 2.0 * math.pi * k
    f = 2.0 * math.atan2(math.sqrt(1.0 + e) * math.sin(0.5 * er),
                         math.sqrt(1.0 - e) * math.cos(0.5 * er))
    return f + 2.0 * math.pi * k


@njit(cache=True)
def radius(E, e):
    """Heliocentric distance r/a = 1 - e cos E (dimensionless)."""
    return 1.0 - e * math.cos(E)


@njit(cache=True)
def sun_direction(E, e):
    """(r/a, cos f, sin f) at eccentric anomaly E.

    Uses cos f = (cos E - e)/(1 - e cos E), sin f = sqrt(1-e^2) sin E /(1 - e cos E),
    which avoid the atan2 of ``true_anomaly`` inside right-hand sides.
    """
    cE = math.cos(E)
    sE = math.sin(E)
    rho = 1.0 - e * cE
    return rho, (cE - e) / rho, math.sqrt(1.0 - e * e) * sE / rho


def time_to_E(t, body):
    """Eccentric anomaly (rad) at times ``t`` (days, perihelion at t = 0); array in, array out."""
    t = np.asarray(t, dtype=np.float64)
    out = np.empty(t.shape)
    flat_t, flat_o = t.ravel(), out.ravel()
    for i in range(flat_t.size):
        flat_o[i] = eccentric_anomaly(body.n * flat_t[i], body.e)
    return out


def E_to_time(E, body):
    """Time in days (perihelion at t = 0) at eccentric anomalies ``E``."""
    E = np.asarray(E, dtype=np.float64)
    return (E - body.e * np.sin(E)) / body.n
