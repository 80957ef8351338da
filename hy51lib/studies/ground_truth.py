"""The equation of motion as ground truth for §2: walks of the ODE itself, with no map.

Two sets of walks of the planar equation (``maps.ode.OdeMap``: one direct integration
per orbit, the Taylor kernel), each run by ``studies.captures.walks.ode_walks``: staged,
checkpointed per walk and stage, resumable, and memoised by a hash of every input.

* **The slow end** (``zero_*``): walks started at uniform spins in ``zero_range``
  (−5 … +5 n) with the captures' seeds.  Whether the chaotic sea continues into
  retrograde spins, how far, and how often a walk crosses ω = 0 decide which fast map
  is right about the slow end: the B-spline map's walks of the paper's protocol never
  went below −0.012 n, the published map's reached −301.9 n
  (``results/paper/captures.json``).
* **The sea** (``sea_*``): walks from the paper's starts (the first ``sea_walks``
  trials of the captures' master seed, uniform in ``omega0_range``), with the capture
  detector run along and never stopping them (``fastmap.quiet_runs``): the quiet runs
  of the exact dynamics and the walks the paper's detector would declare captured.

The notebook ``notebooks/ground_truth.py`` plots and saves what ``compute`` returns.
"""
from __future__ import annotations

import time

import numpy as np

from .. import HY51, fastmap
from .._validate import check_int, check_n_orbits, check_real, check_seed, check_tol, \
    with_defaults
from ..body import body_from_params, body_params
from ..run import ensemble, outputs, paths
from .captures import params as cparams
from .captures.walks import ode_walks

__all__ = ["SECTION", "DEFAULTS", "SAVED", "SIDE_MARGIN_N", "validate", "compute", "summarize",
           "slow_end_verdict"]

SECTION = "ground_truth"

#: The parameters of the section (the notebook's ``parameters`` cell): the paper's body
#: and detector, the captures' master seed and starts.
DEFAULTS = dict(
    mode="paper",
    **body_params(HY51),        # name, e, period_days, sigma, a_au: the paper's body
    master_seed=2006,
    omega0_range=[0.0, 970.0],  # the paper's starts (units of n)
    band_n=2.0,                 # capture detector: half-width of the band (n)
    rate_rad_per_day=1e-4,      # ... largest move of its centre per orbit
    quiet_orbits=200_000,       # ... orbits in the band that make a capture
    stickiness_quiets=[20_000, 200_000, 2_000_000],   # thresholds recorded as well
    zero_walks=16,              # walks from the slow end ...
    zero_orbits=200_000,        # ... of this many orbits each
    zero_stage=20_000,          # ... checkpointed every this many orbits
    zero_range=[-5.0, 5.0],     # ... started uniform in this range (n)
    sea_walks=32,               # walks from the paper's starts ...
    sea_orbits=625_000,         # ... of this many orbits each
    sea_stage=31_250,           # ... checkpointed every this many orbits
    rtol=1e-12,                 # the Taylor kernel's tolerance (the paper tables')
    n_workers=0,                # 0: all cores
)


def _range(p, name, lo=-1e5, hi=1e5):
    v = p[name]
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ValueError(f"{name} must be a pair [low, high] of spins (units of n), got {v!r}")
    a, b = (check_real(f"{name}[{i}]", x, lo, hi) for i, x in enumerate(v))
    if not a < b:
        raise ValueError(f"{name} must have low < high, got {v!r}")
    return [a, b]


def validate(params):
    """Check the parameters of the section; return them complete and typed.

    Parameters
    ----------
    params : dict
        Any of the keys of ``DEFAULTS``: ``mode`` ("paper" or "ci"); the body (``name``,
        ``e`` in [0, 1), ``period_days`` > 0, ``sigma`` in (0, 1), ``a_au`` > 0);
        ``master_seed`` (integer >= 0); ``omega0_range`` and ``zero_range`` (pairs low <
        high, units of n; ``omega0_range`` may be ``"auto"``: the body's sea,
        ``maps.grid.sea_starts``); the detector (``band_n`` > 0, ``rate_rad_per_day`` >=
        0, ``quiet_orbits`` >= 1, ``stickiness_quiets``: orbit counts >= 1); ``zero_walks`` and
        ``sea_walks`` (integers >= 0), ``zero_orbits``, ``zero_stage``, ``sea_orbits``,
        ``sea_stage`` (integers >= 1); ``rtol`` in [1e-16, 1e-3]; ``n_workers`` >= 0.

    Raises
    ------
    ValueError
        Naming the offending parameter and its allowed range (also for unknown keys),
        before anything is computed or written.
    """
    p = with_defaults(params, DEFAULTS)
    p["mode"] = paths.check_mode(p["mode"])
    p.update(body_params(body_from_params(p)))
    p["master_seed"] = check_seed(p["master_seed"], "master_seed")
    if p["omega0_range"] != "auto":         # "auto": the body's sea (maps.grid.sea_starts)
        p["omega0_range"] = _range(p, "omega0_range")
    p["zero_range"] = _range(p, "zero_range")
    p["band_n"] = check_real("band_n", p["band_n"], 0.0, lo_open=True)
    p["rate_rad_per_day"] = check_real("rate_rad_per_day", p["rate_rad_per_day"], 0.0)
    p["quiet_orbits"] = check_n_orbits(p["quiet_orbits"], "quiet_orbits", 1)
    sq = p["stickiness_quiets"]
    if not isinstance(sq, (list, tuple)) or not sq:
        raise ValueError(f"stickiness_quiets must be a non-empty list of orbit counts >= 1, "
                         f"got {sq!r}")
    p["stickiness_quiets"] = [check_n_orbits(x, "stickiness_quiets", 1) for x in sq]
    for k in ("zero_walks", "sea_walks"):
        p[k] = check_int(k, p[k], 0)
    for k in ("zero_orbits", "zero_stage", "sea_orbits", "sea_stage"):
        p[k] = check_n_orbits(p[k], k, 1)
    p["rtol"], _ = check_tol(p["rtol"], 0.0)
    p["n_workers"] = check_int("n_workers", p["n_workers"], 0)
    return p


#: How far beyond ω = 0 (units of n) a walk must go, on the side opposite its start, to
#: count as having changed sides (the slow end's own excursions stay within ±0.11 n).
SIDE_MARGIN_N = 1.0


def summarize(q, omega0=None):
    """The statistics of a set of ODE walks (``studies.captures.walks.pack_quiet``'s
    arrays): the range of ω, the retrograde share, the crossings of ω = 0, and the walks
    each detector threshold would declare captured; with the walks' initial spins
    ``omega0`` (units of n) also which side of ω = 0 each walk kept.

    Returns
    -------
    dict
        ``n_walks``, ``orbits`` (all walks), ``omega_min_n`` / ``omega_max_n`` (over all
        walks), ``omega_min_median_n`` (per walk, median), ``walks_below_minus_1n`` and
        ``walks_below_minus_10n`` (fractions of walks whose ω went below), ``retrograde_
        fraction`` (of all orbits, those with ω in a bin below 0: ``OCCUPANCY_EDGES``),
        ``zero_crossings`` (all walks), ``zero_crossings_per_1e5_orbits``,
        ``walks_crossing_fraction``; per threshold of ``quiets``: ``declared_fraction``
        (walks a detector with that threshold would declare captured within the walk)
        and ``declared_left_fraction`` (of those, the share whose quiet run then ended).
        With ``omega0``: ``prograde_walks`` and ``retrograde_walks`` (started at ω0 > 0
        and < 0), ``prograde_omega_min_n`` (the lowest spin any prograde walk reached)
        and ``retrograde_omega_max_n`` (the highest of a retrograde one), and
        ``other_side_fraction`` (walks that went more than ``SIDE_MARGIN_N`` beyond 0 on
        the side opposite their start).
    """
    n = int(q["n_orbits"].size)
    orbits = int(q["n_orbits"].sum())
    occ = np.asarray(q["occupancy"], dtype=float).sum(axis=0)
    edges = np.asarray(q["occupancy_edges"], dtype=float)
    retro = float(occ[edges[1:] <= 0.0].sum() / max(occ.sum(), 1.0))
    dec = np.asarray(q["declared"]) >= 0
    left = np.asarray(q["left"]) >= 0
    sides = {}
    if omega0 is not None:
        w0 = np.asarray(omega0, dtype=float)
        pro, ret = w0 > 0, w0 < 0
        other = (pro & (q["omega_min"] < -SIDE_MARGIN_N)) | (ret & (q["omega_max"] > SIDE_MARGIN_N))
        sides = {"prograde_walks": int(pro.sum()), "retrograde_walks": int(ret.sum()),
                 "prograde_omega_min_n": float(q["omega_min"][pro].min()) if pro.any() else None,
                 "retrograde_omega_max_n": float(q["omega_max"][ret].max()) if ret.any() else None,
                 "other_side_fraction": float(other.mean())}
    return {
        **sides,
        "n_walks": n,
        "orbits": orbits,
        "omega_min_n": float(q["omega_min"].min()),
        "omega_max_n": float(q["omega_max"].max()),
        "omega_min_median_n": float(np.median(q["omega_min"])),
        "walks_below_minus_1n": float(np.mean(q["omega_min"] < -1.0)),
        "walks_below_minus_10n": float(np.mean(q["omega_min"] < -10.0)),
        "retrograde_fraction": retro,
        "zero_crossings": int(q["zero_crossings"].sum()),
        "zero_crossings_per_1e5_orbits": float(1e5 * q["zero_crossings"].sum() / max(orbits, 1)),
        "walks_crossing_fraction": float(np.mean(q["zero_crossings"] > 0)),
        "quiets": [int(x) for x in q["quiets"]],
        "declared_fraction": [float(x) for x in dec.mean(axis=0)],
        "declared_left_fraction": [float(left[:, j][dec[:, j]].mean()) if dec[:, j].any()
                                   else None for j in range(dec.shape[1])],
    }


def compute(params):
    """Walk the equation of motion (module notes) and summarise the walks.

    Parameters
    ----------
    params : dict
        Validated parameters (``validate``).

    Returns
    -------
    dict
        ``zero`` and ``sea``: ``summarize``'s statistics of each set (None when its
        number of walks is 0), with ``seconds`` (wall time of this call) and
        ``task_seconds`` (the compute of every walk and stage, whichever run did it),
        ``ms_per_orbit`` (task seconds per orbit); ``slow_end_verdict``
        (``slow_end_verdict`` against ``results/<mode>/captures.json``); ``body`` (its
        parameters),
        ``wall_seconds``.  For the plots (not saved): ``zero_walks_data`` and
        ``sea_walks_data``, the walks' arrays.
    """
    p = validate(params)
    t0 = time.perf_counter()
    body = body_from_params(p)
    cp = cparams.validate(dict(mode=p["mode"], **body_params(body), master_seed=p["master_seed"],
                               omega0_range=p["omega0_range"], band_n=p["band_n"],
                               rate_rad_per_day=p["rate_rad_per_day"],
                               quiet_orbits=p["quiet_orbits"],
                               stickiness_quiets=p["stickiness_quiets"])).resolved()
    p = dict(p, omega0_range=list(cp.omega0_range))
    # the captures' cache folder: the same walks, whichever section asks for them
    run = cparams.Run(paths.cache_folder(p["mode"], "captures"),
                      p["n_workers"] or ensemble.default_workers())
    out = {"body": body.as_dict(), "omega0_range_n": list(cp.omega0_range)}
    for which, rng, name in (("zero", p["zero_range"], "captures-ode-walks-zero"),
                             ("sea", None, "captures-ode-walks")):
        n_walks = p[f"{which}_walks"]
        if n_walks == 0:
            out[which] = None
            continue
        q = ode_walks(body, cp, run, n_walks=n_walks, n_orbits=p[f"{which}_orbits"],
                      stage=p[f"{which}_stage"], rtol=p["rtol"],
                      omega_range=None if rng is None else tuple(rng), name=name)
        _, w0 = fastmap.initial_states(p["master_seed"], range(n_walks),
                                       tuple(rng) if rng is not None else tuple(p["omega0_range"]))
        s = summarize(q, w0)
        s["task_seconds"] = float(q["task_seconds"])
        s["ms_per_orbit"] = 1e3 * s["task_seconds"] / max(s["orbits"], 1)
        out[which] = s
        out[f"{which}_walks_data"] = q
    out["slow_end_verdict"] = slow_end_verdict(out["zero"], outputs.load_results(
        "captures", p["mode"], output=outputs.output_of(body)))
    out["wall_seconds"] = time.perf_counter() - t0
    return out


def slow_end_verdict(zero, captures):
    """Which fast map is right about crossing ω = 0, by a stated rule.

    The ODE's prograde walks from the slow end either reach the retrograde side (more
    than ``SIDE_MARGIN_N`` below 0) or not; a map's walks of the paper's protocol (all
    started prograde, ``captures.json``: its ``omega_min_n``) either do or not.  A map
    agrees with the ODE when both say the same.

    Returns
    -------
    dict or None
        ``ode_prograde_crosses`` (bool), per map kind found ``<kind>_omega_min_n`` and
        ``<kind>_crosses``, and ``agrees`` (the kinds that agree); None without the
        slow-end walks or without prograde ones among them.
    """
    if zero is None or not zero.get("prograde_walks"):
        return None
    ode = bool(zero["prograde_omega_min_n"] < -SIDE_MARGIN_N)
    out = {"ode_prograde_crosses": ode, "ode_prograde_omega_min_n": zero["prograde_omega_min_n"],
           "margin_n": SIDE_MARGIN_N, "agrees": []}
    if captures is not None:
        for kind in ("bspline", "symplectic", "published", "halforbit"):
            w = (captures.get(kind) or {}).get("omega_min_n")
            if w is None:
                continue
            crosses = bool(w < -SIDE_MARGIN_N)
            out[f"{kind}_omega_min_n"] = float(w)
            out[f"{kind}_crosses"] = crosses
            if crosses == ode:
                out["agrees"].append(kind)
    return out


#: Keys of ``compute``'s result that go into the saved JSON.
SAVED = ("zero", "sea", "slow_end_verdict", "body", "omega0_range_n", "wall_seconds")
