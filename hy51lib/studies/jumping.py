"""The jumping resonance near 958.5 n (paper §4, Fig. 7).

One direct integration of the planar equation from θ_ap = π/2, ω = 958.57923 n: the
two aphelion spin levels, their offsets from the half-integer commensurability, the
aphelion orientation and the classifier's verdict; and a periodogram of the aphelion
orientation over a longer run (>= 400 orbits), which measures whether θ_ap moves
"random process-like" (the paper) or periodically.  The notebook
``notebooks/jumping.py`` plots and saves what ``compute`` returns.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .. import HY51, classify, direct, islands
from ..body import body_from_params, body_params
from .._validate import with_defaults, check_int, check_n_orbits, check_start, check_tol
from ..run import paths

__all__ = ["SECTION", "COMMENSURATE_TOL_N", "DEFAULTS", "SAVED", "validate", "compute", "periodogram"]

SECTION = "jumping"

#: The paper's parameters (the notebook's ``parameters`` cell).
#: The mean aphelion spin counts as commensurate when it lies this close to p/q (units
#: of n): far below the levels' offsets (0.079 n) and above the section's own error.
COMMENSURATE_TOL_N = 1e-6

DEFAULTS = dict(
    mode="paper",
    **body_params(HY51),         # name, e, period_days, sigma, a_au: the paper's body
    theta0=1.5707963267948966,   # π/2, rad
    omega0=958.57923,            # units of n
    n_orbits=80,
    rtol=1e-13,                  # the Taylor kernel's tolerance (its default)
    atol=1e-12,
    periodogram_orbits=400,      # orbits of the run whose θ_ap periodogram is taken
)


def validate(params):
    """Check the parameters of the section; return them complete and typed.

    Parameters
    ----------
    params : dict
        Any of the keys of ``DEFAULTS`` (missing ones take the paper's values):
        ``mode`` ("paper" or "ci"), the body (``name``, ``e`` in [0, 1), ``period_days``
        > 0, ``sigma`` in (0, 1), ``a_au`` > 0 or None: ``body.body_from_params``),
        ``theta0`` (rad, finite), ``omega0`` (units of n, in [-1e5, 1e5]), ``n_orbits`` (integer >= 1), ``rtol`` in [1e-16, 1e-3], ``atol`` in
        [0, 1e-3], ``periodogram_orbits`` (integer in [16, 10^6]).

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        Naming the offending parameter and its allowed range (also for unknown keys).
    """
    p = with_defaults(params, DEFAULTS)
    p["mode"] = paths.check_mode(p["mode"])
    body_from_params(p)
    p["theta0"], p["omega0"] = check_start(p["theta0"], p["omega0"])
    p["n_orbits"] = check_n_orbits(p["n_orbits"], minimum=1)
    p["rtol"], p["atol"] = check_tol(p["rtol"], p["atol"])
    p["periodogram_orbits"] = check_int("periodogram_orbits", p["periodogram_orbits"], 16, 10**6)
    return p


def periodogram(x):
    """One-sided periodogram of a series sampled once per orbit, as shares of its variance.

    Parameters
    ----------
    x : array_like, shape (N,)
        The series (any unit); its mean is removed.  N >= 4.

    Returns
    -------
    dict
        ``frequency`` (cycles per orbit, 1/N ... 1/2; shape (m,)), ``share`` (fraction
        of the variance of ``x`` at each frequency; they sum to 1 by Parseval's theorem,
        shape (m,)), ``peak_frequency`` (cycles per orbit), ``period_orbits`` (1 /
        peak_frequency: the *apparent* period at this sampling; a true period shorter
        than 2 orbits is aliased), ``power_share`` (the share at the peak),
        ``resolution_orbits`` (period change between neighbouring frequency bins at
        the peak, period² / N), ``mean``, ``amplitude`` and ``phase`` (rad) of the
        peak's sinusoid: x ≈ mean + amplitude cos(2π peak_frequency k + phase) at sample
        k = 0, 1, ... (amplitude in the unit of ``x``).

    Notes
    -----
    No window and no zero padding, so the shares are exact fractions of the variance;
    a sinusoid whose frequency falls between two bins leaks part of its power to the
    neighbours, which lowers ``power_share`` below 1 even without noise.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 4 or not np.all(np.isfinite(x)):
        raise ValueError(f"x must be a finite 1-D series of >= 4 samples, got shape {x.shape}")
    n = x.size
    y = x - x.mean()
    spec = np.fft.rfft(y)
    power = np.abs(spec) ** 2
    # one-sided: every bin but 0 and (for even N) N/2 stands for a ± pair of frequencies
    weight = np.full(power.size, 2.0)
    weight[0] = 1.0
    if n % 2 == 0:
        weight[-1] = 1.0
    power = (power * weight)[1:]
    total = power.sum()
    share = power / total if total > 0 else np.zeros_like(power)
    freq = np.fft.rfftfreq(n)[1:]
    k = int(np.argmax(share))
    period = 1.0 / freq[k]
    c = spec[k + 1]
    return dict(frequency=freq, share=share, peak_frequency=float(freq[k]),
                period_orbits=float(period), power_share=float(share[k]),
                resolution_orbits=float(period ** 2 / n), mean=float(x.mean()),
                amplitude=float(weight[k + 1] * abs(c) / n),
                phase=float(np.angle(c)))


def compute(params):
    """Run the section: the aphelion/perihelion section, its classification, the levels,
    and the periodogram of θ_ap over ``max(n_orbits, periodogram_orbits)`` orbits.

    Parameters
    ----------
    params : dict
        Validated parameters (``validate``).

    Returns
    -------
    dict
        The statistics saved in ``results/<mode>/jumping.json``: ``omega_high_n``,
        ``omega_low_n`` (the two aphelion spin levels), ``omega_level_gap_n``,
        ``omega_level_spread_n`` (max − min within a level), ``theta_aphelion_mean``
        (circular mean of θ_ap mod π, rad), ``theta_aphelion_spread`` (its range, rad),
        ``theta_perihelion_mean`` (rad), ``mean_spin_n``, ``nearest_commensurability``
        ("p:q"), ``offset_from_commensurability_n``,
        ``offset_low_from_commensurability_n`` (each level minus p/q, units of n),
        ``mean_spin_offset_n`` (the mean spin minus p/q, units of n),
        ``mean_spin_commensurate`` (within ``COMMENSURATE_TOL_N``), ``centre_omega_n``,
        ``centre_commensurability``, ``centre_trace``, ``centre_kind`` (the symmetric
        periodic point near the mean spin, ``islands.resonance_centre``; None if none),
        ``kind``, ``orientation``, ``n_orbits``, ``ms_per_orbit``, ``wall_seconds``; and
        from the periodogram of θ_ap mod π − π/2: ``theta_ap_period_orbits`` (apparent
        period at aphelion sampling, orbits), ``theta_ap_power_share`` (fraction of the
        variance at the strongest frequency), ``theta_ap_peak_frequency`` (cycles per
        orbit), ``theta_ap_period_resolution_orbits``, ``periodogram_orbits``.
        For the plots (not saved): ``verdict``, ``theta_ap``, ``omega_ap`` (shape
        (n_orbits + 1,), rad and units of n), ``theta_ap_long`` (shape
        (periodogram_orbits + 1,), rad), ``periodogram`` (``periodogram``'s dict).
    """
    p = validate(params)
    body = body_from_params(p)
    t_start = time.perf_counter()
    cache = paths.cache_folder(p["mode"], SECTION)
    n = p["n_orbits"]
    data = direct.apse_run(p["theta0"], p["omega0"], n, body, rtol=p["rtol"], atol=p["atol"],
                           cache_dir=cache, name=SECTION)
    verdict = classify.classify(data["theta_ap"], data["omega_ap"], data["theta_peri"],
                                data["omega_peri"])
    om = data["omega_ap"]
    th_ap = np.mod(data["theta_ap"], math.pi)
    mean_dir, _ = classify.circular_mean_mod_pi(th_ap)
    q_p, q = ((int(x) for x in verdict.commensurability.split(":"))
              if verdict.commensurability else (None, None))
    hi, lo = verdict.omega_levels if verdict.omega_levels else (float("nan"), float("nan"))
    res = {
        "body": body.as_dict(),
        "omega_high_n": hi,
        "omega_low_n": lo,
        "omega_level_gap_n": hi - lo,
        "omega_level_spread_n": verdict.omega_spread,
        "theta_aphelion_mean": mean_dir,
        "theta_aphelion_spread": float(np.ptp(np.angle(np.exp(2j * (th_ap - mean_dir))) / 2)),
        "theta_perihelion_mean": classify.circular_mean_mod_pi(data["theta_peri"])[0],
        "mean_spin_n": verdict.mean_spin_n,
        "nearest_commensurability": verdict.commensurability,
        "offset_from_commensurability_n": (hi - q_p / q) if q else None,
        "offset_low_from_commensurability_n": (lo - q_p / q) if q else None,
        "mean_spin_offset_n": (verdict.mean_spin_n - q_p / q) if q else None,
        "kind": verdict.kind,
        "orientation": verdict.orientation,
        "n_orbits": int(n),
        "ms_per_orbit": 1e3 * float(data["seconds"]) / n,
    }
    # Is the mean spin commensurate, and what is the centre the two levels circle?  The
    # symmetric periodic point of the orientation's line near the mean spin, and its
    # trace: a period-doubled centre (trace < -2) has a period-2 orbit around it.
    res["mean_spin_commensurate"] = (bool(abs(res["mean_spin_offset_n"]) < COMMENSURATE_TOL_N)
                                     if q else False)
    centre = islands.resonance_centre(verdict, body, rtol=p["rtol"], atol=p["atol"])
    res["centre_omega_n"] = centre["omega"] if centre else None
    res["centre_commensurability"] = centre["commensurability"] if centre else None
    res["centre_trace"] = centre["trace"] if centre else None
    res["centre_kind"] = centre["centre"] if centre else None
    # The periodogram needs many orbits; the Fig. 7 run is short (80 orbits in the paper),
    # so it is taken on its own run (the same start), unless the main run is long enough.
    n_long = max(n, p["periodogram_orbits"])
    long = data if n_long == n else direct.apse_run(
        p["theta0"], p["omega0"], n_long, body, rtol=p["rtol"], atol=p["atol"],
        cache_dir=cache, name=SECTION + "-long")
    th_long = np.mod(long["theta_ap"], math.pi)
    pg = periodogram(th_long - math.pi / 2)
    res.update({
        "theta_ap_period_orbits": pg["period_orbits"],
        "theta_ap_power_share": pg["power_share"],
        "theta_ap_peak_frequency": pg["peak_frequency"],
        "theta_ap_period_resolution_orbits": pg["resolution_orbits"],
        "periodogram_orbits": int(n_long),
        "wall_seconds": time.perf_counter() - t_start,
    })
    arrays = dict(verdict=verdict, theta_ap=data["theta_ap"], omega_ap=om,
                  theta_ap_long=long["theta_ap"], periodogram=pg)
    return {**res, **arrays}


#: Keys of ``compute``'s result that go into the saved JSON (the rest are for plots).
SAVED = ("body", "omega_high_n", "omega_low_n", "omega_level_gap_n", "omega_level_spread_n",
         "theta_aphelion_mean", "theta_aphelion_spread", "theta_perihelion_mean", "mean_spin_n",
         "nearest_commensurability", "offset_from_commensurability_n",
         "offset_low_from_commensurability_n", "mean_spin_offset_n", "mean_spin_commensurate",
         "centre_omega_n", "centre_commensurability", "centre_trace", "centre_kind",
         "kind", "orientation", "n_orbits", "ms_per_orbit",
         "theta_ap_period_orbits", "theta_ap_power_share", "theta_ap_peak_frequency",
         "theta_ap_period_resolution_orbits", "periodogram_orbits", "wall_seconds")
