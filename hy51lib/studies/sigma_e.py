"""Where the 964:1 resonance exists: the GALI(2) stability map in (σ, e) (paper §3, Fig. 5).

``compute(params)`` runs every experiment of the section through ``hy51lib.gali`` and
``run/`` (thread-pool ensembles with checkpoints, ``run.ensemble.run_tasks``; results
cached by a hash of every input, ``run.store.memo`` under
``run.paths.cache_folder(mode, "sigma_e")``):

* the map: orbits for GALI(2) to fall below the threshold (at most ``max_orbits``) at
  every point of an ``n_e`` x ``n_sigma`` grid, all starting at θ(0) = θ0, ω(0) = ω0 at
  aphelion;
* fine scans through the body (2006 HY51 in the paper), in σ at its e and in e at its
  σ, each with the crossing
  bisected (``gali.bisect_task``, built on ``hy51lib.bisect.bisect_boundary``) to
  ``bisect_tol`` / ``bisect_tol_e``, the same crossing again at a looser tolerance and
  with another orientation of the deviation vectors, and the chaotic end of the
  transition (where the count falls below ``width_level``);
* the boundary in every row (σ_crit(e)) and every column (e_crit(σ)) of the grid,
  refined by ``boundary_steps`` halvings;
* the cost of one orbit with and without the tangent vectors (when a timer is given);
* GALI(2) histories on both sides of the boundary, and their log-log slopes.

The notebook ``notebooks/sigma_e.py`` plots the result and saves it.
"""
from __future__ import annotations

import math
import numbers
import time

import numpy as np

from .. import HY51, gali, planar
from ..body import body_from_params, body_params
from .._validate import (with_defaults, check_choice, check_int, check_n_orbits, check_real, check_seed,
                         check_start, check_tol)
from ..run import ensemble, paths, store, timing

__all__ = ["SECTION", "DEFAULTS", "GALI_METHODS", "validate", "gali_options", "compute",
           "first_below", "window_count"]

SECTION = "sigma_e"

#: Integrators of the GALI(2) tangent system the study can ask ``hy51lib.gali`` for.
#: Only DOP853 exists today; add a name here once gali implements it.
GALI_METHODS = gali.GALI_METHODS

#: The paper's parameters (those of the notebook's ``parameters`` cell).
DEFAULTS = dict(
    mode="paper",
    **body_params(HY51),         # name, e, period_days, sigma, a_au: the paper's body
    n_sigma=60,                  # grid columns (σ)
    n_e=60,                      # grid rows (e)
    sigma_range=[0.05, 0.40],
    e_range=[0.95, 0.99],
    theta0=math.pi,              # rad: aligned at aphelion, the paper's start
    omega0=964.0,                # units of n
    max_orbits=100,
    threshold=1e-12,
    seed=0,                      # orientation of the initial orthonormal deviation vectors
    rtol=1e-12,
    atol=1e-12,
    check_rtol=1e-10,            # a second tolerance for the sensitivity of σ_crit
    check_seed=1,                # a second orientation for the same check
    n_scan=71,                   # σ (and e) points of the fine scans through the body
    bisect_tol=1e-4,             # σ bracket of the refined σ_crit at the body's e
    bisect_tol_e=1e-5,           # e bracket of the refined e_crit at the body's σ
    boundary_steps=3,            # bisection halvings of the grid boundary in every row
    width_level=20,              # "below ~20 orbits": the chaotic end of the transition
    n_workers=0,                 # threads (0: all cores)
    bench_orbits=20,             # orbits timed for ms per orbit
    gali_method="taylor",        # integrator of the tangent system (GALI_METHODS)
)

#: Names of ``boundary_kind`` / ``boundary_e_kind``: the boundary inside the line, the
#: whole line stable (boundary above its range) or chaotic (below it).
KIND_NAMES = {0: "inside", 1: "above", -1: "below"}

# Whether hy51lib.gali takes a ``method`` (the integrator of the tangent system) yet.


# ------------------------------------------------------------------------- parameters

def _check_range(name, value, lo, hi):
    """A pair [a, b] with lo < a < b < hi (open interval: 0 and 1 are degenerate)."""
    if (isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2
            or not all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                       for v in value)):
        raise ValueError(f"{name} must be a pair [a, b] of reals with {lo:g} < a < b < {hi:g}, "
                         f"got {value!r}")
    a = check_real(f"{name}[0]", value[0], lo, hi, lo_open=True, hi_open=True)
    b = check_real(f"{name}[1]", value[1], lo, hi, lo_open=True, hi_open=True)
    if not a < b:
        raise ValueError(f"{name} must be a pair [a, b] with {lo:g} < a < b < {hi:g}, "
                         f"got {value!r}")
    return [a, b]


#: ``e_range`` "auto": the body's e plus these offsets (2006 HY51's 0.95-0.99 about
#: its 0.9684), clipped to [0.5, 0.995].
AUTO_E_OFFSETS = (-0.0184, 0.0216)


def resolve(p):
    """The parameters with "auto" derived from the body: ``e_range`` (``AUTO_E_OFFSETS``)
    and ``omega0``, the body's lowest stable regular aligned resonance at a whole
    multiple of n in the atlas's range near the top of its sea
    (``eccentricity.first_islands`` over ``atlas.AUTO_RANGE`` of ``maps.grid.spin_range``'s
    sea top; direct integrations, memoised), as 964 n is 2006 HY51's."""
    out = dict(p)
    body = body_from_params(p)
    if p["e_range"] == "auto":
        out["e_range"] = [max(0.5, round(body.e + AUTO_E_OFFSETS[0], 6)),
                          min(0.995, round(body.e + AUTO_E_OFFSETS[1], 6))]
    if p["omega0"] == "auto":
        from ..maps.grid import spin_range
        from .atlas import AUTO_RANGE
        from .captures.params import Run
        from .eccentricity import first_islands
        top = spin_range(body).sea_max
        run = Run(paths.cache_folder(p["mode"], SECTION), p["n_workers"] or
                  ensemble.default_workers())
        isl = first_islands(body, AUTO_RANGE[0] * top, AUTO_RANGE[1] * top, 64, run)
        found = [x for x in (isl["aligned"],) if x is not None and
                 x["commensurability"].endswith(":1")]
        if not found:
            raise RuntimeError(f"no stable regular aligned p:1 resonance of {body} in "
                               f"{AUTO_RANGE[0] * top:.1f}-{AUTO_RANGE[1] * top:.1f} n: "
                               "give omega0")
        out["omega0"] = found[0]["omega_n"]
    return out


def validate(params):
    """Check every parameter of the section; return the completed, normalised dict.

    Parameters
    ----------
    params : dict
        Any subset of ``DEFAULTS`` (missing entries take the paper's values); the body
        as ``body.body_from_params`` reads it (``name``, ``e``, ``period_days``,
        ``sigma``, ``a_au``): the fine scans and the ``body_*`` statistics are through it.

    Returns
    -------
    dict
        Every key of ``DEFAULTS``, with ints, floats and the two ranges normalised.

    Raises
    ------
    ValueError
        Naming the parameter and its allowed range, for an unknown name or a value of
        the wrong type or out of range.  Nothing is computed or written before.
    """
    p = with_defaults(params, DEFAULTS)
    out = {"mode": paths.check_mode(p["mode"])}
    out.update(body_params(body_from_params(p)))
    out["n_sigma"] = check_int("n_sigma", p["n_sigma"], 2, 10_000)
    out["n_e"] = check_int("n_e", p["n_e"], 2, 10_000)
    out["sigma_range"] = _check_range("sigma_range", p["sigma_range"], 0.0, 1.0)
    out["e_range"] = ("auto" if p["e_range"] == "auto" else
                      _check_range("e_range", p["e_range"], 0.0, 1.0))
    if p["omega0"] == "auto":
        out["theta0"] = check_start(p["theta0"], 0.0)[0]
        out["omega0"] = "auto"
    else:
        out["theta0"], out["omega0"] = check_start(p["theta0"], p["omega0"])
    out["max_orbits"] = check_n_orbits(p["max_orbits"], "max_orbits", minimum=1)
    out["threshold"] = check_real("threshold", p["threshold"], 0.0, 1.0, lo_open=True,
                                  hi_open=True)
    out["seed"] = check_seed(p["seed"])
    out["rtol"], out["atol"] = check_tol(p["rtol"], p["atol"])
    # used as both rtol and atol of the check run
    out["check_rtol"] = check_real("check_rtol", p["check_rtol"], 1e-16, 1e-3)
    out["check_seed"] = check_seed(p["check_seed"], "check_seed")
    out["n_scan"] = check_int("n_scan", p["n_scan"], 2, 100_000)
    out["bisect_tol"] = check_real("bisect_tol", p["bisect_tol"], 0.0, 1.0, lo_open=True)
    out["bisect_tol_e"] = check_real("bisect_tol_e", p["bisect_tol_e"], 0.0, 1.0, lo_open=True)
    out["boundary_steps"] = check_int("boundary_steps", p["boundary_steps"], 0, 50)
    out["width_level"] = check_int("width_level", p["width_level"], 1, out["max_orbits"])
    out["n_workers"] = check_int("n_workers", p["n_workers"], 0, 4096)
    out["bench_orbits"] = check_int("bench_orbits", p["bench_orbits"], 1, 100_000)
    out["gali_method"] = check_choice("gali_method", p["gali_method"], GALI_METHODS)
    return {k: out[k] for k in DEFAULTS}


def gali_options(params):
    """Keyword arguments selecting the GALI(2) integrator, for every gali call of the study.

    The ONE place where ``gali_method`` reaches ``hy51lib.gali``: every task dict
    (``gali.count_task``, ``gali.bisect_task``) and every direct call (``gali2_count``,
    ``gali2``) of this module gets these.  ``"taylor"`` (the default) is the Taylor series
    of the state and tangent vectors, ``"dop853"`` the DOP853 tangent integration; on a
    10 × 10 subgrid of the paper's σ–e grid their orbit counts are identical
    (``benchmarks/bench_gali_verdicts.py``).

    Returns
    -------
    dict
        ``{"method": params["gali_method"]}``.
    """
    return {"method": params["gali_method"]}


# ------------------------------------------------------------------------- helpers

def first_below(c, level, start=0):
    """Index of the first entry of ``c[start:]`` below ``level`` (as an index of ``c``), or None."""
    idx = np.nonzero(np.asarray(c)[start:] < level)[0]
    return None if idx.size == 0 else int(start + idx[0])


def window_count(c, level):
    """Entries at or above ``level`` after the first one below it (stable windows past
    the first loss of stability; 0 when ``c`` never falls below ``level``)."""
    i = first_below(c, level)
    return 0 if i is None else int(np.sum(np.asarray(c)[i:] >= level))


def _finite_or_nan(x):
    return float(x) if np.isfinite(x) else math.nan


class _Setup:
    """What every part of the study shares: the grid, the base task and the cache key."""

    def __init__(self, p):
        self.p = p
        self.workers = p["n_workers"] or ensemble.default_workers()
        self.body = body_from_params(p)
        self.phi = gali.orientation_from_seed(p["seed"])
        self.sig = np.linspace(p["sigma_range"][0], p["sigma_range"][1], p["n_sigma"])
        self.ecc = np.linspace(p["e_range"][0], p["e_range"][1], p["n_e"])
        self.base = dict(period=self.body.period, theta0=p["theta0"], omega0=p["omega0"],
                         max_orbits=p["max_orbits"], threshold=p["threshold"], phi=self.phi,
                         rtol=p["rtol"], atol=p["atol"], **gali_options(p))
        # the version of the tangent integrator in use (DOP853 or Taylor)
        self.key = dict(section=SECTION, sigma=self.sig, e=self.ecc, **self.base,
                        integrator=gali.kernel_version(p["gali_method"]), gali=gali.GALI_VERSION)
        self.cache = paths.cache_folder(p["mode"], SECTION)
        self.ck = self.cache / "ck"

    def counts(self, tasks, job_key, desc, timing=None):
        """Orbit counts of ``tasks`` (dicts overriding ``base``), checkpointed
        (``timing``: see ``run.ensemble.run_tasks``)."""
        return ensemble.run_tasks(gali.count_task, [dict(self.base, **t) for t in tasks],
                                  n_workers=self.workers, checkpoint_dir=self.ck,
                                  job_key=job_key, desc=desc, timing=timing)

    def bisections(self, jobs, **kw):
        """``gali.bisect_task`` of each job, one job per batch (their costs differ widely)."""
        return ensemble.run_tasks(gali.bisect_task, jobs, n_workers=self.workers,
                                  batch_size=1, **kw)


# ------------------------------------------------------------------------- the map

def _grid(s):
    def run():
        t0 = time.perf_counter()
        tm = {}
        res = s.counts([dict(sigma=float(x), e=float(y)) for y in s.ecc for x in s.sig],
                       s.key, "σ–e grid", timing=tm)
        shape = (s.p["n_e"], s.p["n_sigma"])
        # a resumed grid's own wall time is only its share: keep the whole job's compute
        return dict(count=np.array([r[0] for r in res]).reshape(shape),
                    value=np.array([r[1] for r in res]).reshape(shape),
                    seconds=time.perf_counter() - t0, task_seconds=tm["task_seconds"],
                    resumed=tm["resumed"], untimed=tm["untimed"])
    return store.memo(s.cache, f"{SECTION}-map", s.key, run)


# ------------------------------------------------------------------------- scans through the body

def _scan_key(s):
    p = s.p
    return dict(s.key, what="body-scans", e_body=s.body.e, sigma_body=s.body.sigma,
                n_scan=p["n_scan"], bisect_tol=p["bisect_tol"], bisect_tol_e=p["bisect_tol_e"],
                width_level=p["width_level"], check_rtol=p["check_rtol"],
                check_seed=p["check_seed"])


def scan_and_bisect(s, param, fixed, values, tol, checks=True):
    """Counts along ``values`` of ``param`` (the other parameter at ``fixed``) and the crossings.

    Parameters
    ----------
    s : _Setup
    param : {"sigma", "e"}
    fixed : float
        Value of the other parameter.
    values : ndarray, shape (n,)
        Scan points, increasing.
    tol : float
        Bracket width of the bisected crossing (units of ``param``).
    checks : bool
        Bisect the crossing again at ``check_rtol`` and with ``check_seed``.

    Returns
    -------
    dict
        ``values``, ``count`` (shape (n,)); ``crit`` (the bisected bracket of the first
        drop below ``max_orbits``, shape (2,)), ``checks`` (shape (2, 2): the brackets at
        ``check_rtol`` and with ``check_seed``), ``low`` (shape (2,): bracket of the
        first drop below ``width_level`` past ``crit``); NaN where there is no crossing.
    """
    p = s.p
    other = "e" if param == "sigma" else "sigma"
    c = np.array([r[0] for r in s.counts([{param: float(v), other: fixed} for v in values],
                                         dict(_scan_key(s), param=param), f"scan in {param}")])
    nan2 = np.array([np.nan, np.nan])
    out = {"values": values, "count": c, "crit": nan2, "checks": np.full((2, 2), np.nan),
           "low": nan2}
    i = first_below(c, p["max_orbits"])
    if i is None or i == 0:
        return out
    br = dict(s.base, **{other: fixed}, param=param, lo=float(values[i - 1]),
              hi=float(values[i]), tol=tol)
    jobs = [br]
    if checks:
        jobs += [dict(br, rtol=p["check_rtol"], atol=p["check_rtol"]),
                 dict(br, phi=gali.orientation_from_seed(p["check_seed"]))]
    b = s.bisections(jobs, progress=False)
    out["crit"] = np.array([b[0]["lo"], b[0]["hi"]])
    if checks:
        out["checks"] = np.array([[x["lo"], x["hi"]] for x in b[1:]])
    j = first_below(c, p["width_level"], i)
    if j is not None:
        # the chaotic end: between the crossing (or the last scan point above the
        # level, if later) and the first scan point below the level
        lo = max(float(out["crit"][1]), float(values[j - 1]))
        if lo < values[j]:
            w = gali.bisect_task(dict(br, lo=lo, hi=float(values[j]), level=p["width_level"]))
            out["low"] = np.array([w["lo"], w["hi"]])
        else:
            out["low"] = np.array([lo, lo])
    return out


def _scans(s):
    p = s.p

    def run():
        t0 = time.perf_counter()
        out = {}
        for name, x in scan_and_bisect(s, "sigma", s.body.e,
                                       np.linspace(p["sigma_range"][0], p["sigma_range"][1],
                                                   p["n_scan"]), p["bisect_tol"]).items():
            out["s_" + name] = x
        for name, x in scan_and_bisect(s, "e", s.body.sigma,
                                       np.linspace(p["e_range"][0], p["e_range"][1],
                                                   p["n_scan"]), p["bisect_tol_e"]).items():
            out["e_" + name] = x
        out["c_body"] = np.array(gali.gali2_count(
            p["theta0"], p["omega0"], s.body, p["max_orbits"], p["threshold"], phi=s.phi,
            rtol=p["rtol"], atol=p["atol"], **gali_options(p))[0])
        out["seconds"] = np.array(time.perf_counter() - t0)
        return out
    return store.memo(s.cache, f"{SECTION}-scans", _scan_key(s), run)


# ------------------------------------------------------------------------- grid boundary

def _boundary_jobs(s, count, axis):
    """Bisection jobs of every row (``axis="sigma"``) or column (``"e"``) of the grid."""
    jobs, where, kinds = [], [], []
    lines = count if axis == "sigma" else count.T
    vals, fixed = (s.sig, s.ecc) if axis == "sigma" else (s.ecc, s.sig)
    other = "e" if axis == "sigma" else "sigma"
    for r, line in enumerate(lines):
        i = first_below(line, s.p["max_orbits"])
        kinds.append(1 if i is None else (-1 if i == 0 else 0))
        if i:
            where.append(r)
            jobs.append(dict(s.base, **{other: float(fixed[r])}, param=axis,
                             lo=float(vals[i - 1]), hi=float(vals[i]),
                             count_lo=int(line[i - 1]), count_hi=int(line[i]),
                             n_steps=s.p["boundary_steps"]))
    return jobs, where, np.array(kinds)


def _boundary(s, count):
    key = dict(s.key, what="boundary-rows-columns", boundary_steps=s.p["boundary_steps"])

    def run():
        t0 = time.perf_counter()
        js, ws, ks = _boundary_jobs(s, count, "sigma")
        je, we, ke = _boundary_jobs(s, count, "e")
        res = s.bisections(js + je, checkpoint_dir=s.ck, job_key=key,
                           desc="boundary rows and columns") if js + je else []
        bs = np.full((s.p["n_e"], 2), np.nan)
        be = np.full((s.p["n_sigma"], 2), np.nan)
        for r, x in zip(ws, res[:len(js)]):
            bs[r] = (x["lo"], x["hi"])
        for r, x in zip(we, res[len(js):]):
            be[r] = (x["lo"], x["hi"])
        return dict(sigma_bracket=bs, sigma_kind=ks, e_bracket=be, e_kind=ke,
                    seconds=time.perf_counter() - t0)
    return store.memo(s.cache, f"{SECTION}-boundary", key, run)


# ------------------------------------------------------------------------- cost

def _bench(s, timer):
    """ms per orbit at the body and the start (964 n for 2006 HY51): the tangent system
    against the plain kernels.

    The tangent system takes exactly the steps of the plain DOP853 kernel (its step
    control sees only the reference trajectory), so that ratio is the cost of six
    components against two per step.  Both tangent kernels are timed whatever
    ``gali_method``; ``ms_per_orbit_tangent`` is the one in use.
    """
    p, n = s.p, s.p["bench_orbits"]
    p_hy = gali.kernel_params(s.body)
    stops = 2 * math.pi * np.arange(n) + math.pi
    buf = np.empty((n, 2))
    tol_plain = planar.DEFAULT_RTOL

    def run_plain():
        assert planar.integrate_stops(p["theta0"], p["omega0"], -math.pi, stops, p_hy,
                                      tol_plain, p["atol"], 10**9, buf)[0] == 0

    def run_plain_dop853():
        assert planar.integrate_stops_dop853(p["theta0"], p["omega0"], -math.pi, stops, p_hy,
                                             p["rtol"], p["atol"], 10**9, buf)[0] == 0

    def run_tangent():
        assert gali.gali2_orbits(p["theta0"], p["omega0"], p_hy, n, 0.0, s.phi, p["rtol"],
                                 p["atol"])[0] == 0

    def run_tangent_taylor():
        assert gali.gali2_orbits_taylor(p["theta0"], p["omega0"], p_hy, n, 0.0, s.phi,
                                        p["rtol"], p["atol"])[0] == 0

    fns = (run_plain, run_plain_dop853, run_tangent, run_tangent_taylor)
    for fn in fns:
        fn()   # compile or load from the cache
    ms_plain, ms_dop, ms_tan_dop, ms_tan_tay = (1e3 * t / n for t in timer(fns))
    ms_tan = ms_tan_tay if p["gali_method"] == "taylor" else ms_tan_dop
    return {"ms_per_orbit_tangent": ms_tan,
            "ms_per_orbit_tangent_dop853": ms_tan_dop,
            "ms_per_orbit_tangent_taylor": ms_tan_tay,
            "tangent_taylor_speedup_over_dop853": ms_tan_dop / ms_tan_tay,
            "ms_per_orbit_plain": ms_plain,
            "ms_per_orbit_plain_kernel": "planar.integrate_stops (Taylor)",
            "ms_per_orbit_plain_dop853": ms_dop,
            "tangent_cost_ratio": ms_tan / ms_plain,
            "tangent_cost_ratio_dop853": ms_tan / ms_dop,
            "plain_kernel_tolerance": tol_plain}


# ------------------------------------------------------------------------- histories

HISTORY_CASES = ("body", "body_off_centre", "above_crit", "chaotic")


def _histories(s, sigma_crit):
    p = s.p
    key = dict(s.key, what="histories", sigma_crit=sigma_crit, body=s.body,
               cases=list(HISTORY_CASES))

    def run():
        b = s.body
        sc = sigma_crit if math.isfinite(sigma_crit) else b.sigma
        cases = {"body": (b, p["theta0"]), "body_off_centre": (b, p["theta0"] + 0.1),
                 "above_crit": (b.replace(sigma=min(0.99, sc + 0.01)), p["theta0"]),
                 "chaotic": (b.replace(sigma=min(0.99, sc + 0.1)), p["theta0"])}
        out = {}
        for name, (body, th0) in cases.items():
            r = gali.gali2(th0, p["omega0"], body, max_orbits=p["max_orbits"], threshold=0.0,
                           seed=p["seed"], rtol=p["rtol"], atol=p["atol"], **gali_options(p))
            out[name] = r.series
            out[name + "_sigma"] = np.array(body.sigma)
        return out
    return store.memo(s.cache, f"{SECTION}-histories", key, run)


def _loglog_slope(series, k_min=10):
    """Least-squares slope of log GALI(2) against log k over orbits k >= k_min (NaN when
    fewer than two such orbits: ``max_orbits`` < k_min + 1)."""
    k = np.arange(len(series))
    sel = k >= k_min
    if sel.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(k[sel]), np.log(series[sel]), 1)[0])


# ------------------------------------------------------------------------- the study

def compute(params, *, timer=None):
    """Run every experiment of the section.

    Parameters
    ----------
    params : dict
        Parameters (see ``DEFAULTS``; validated here again).
    timer : callable, optional
        ``timer(fns) -> list of seconds`` (best wall time of each no-argument callable),
        e.g. ``hy51lib.run.timing.best_of_interleaved`` (passed in, so that tests can run
        the science without paying for timings).  Without it the cost is not measured and the
        ``ms_per_orbit_*`` / ``tangent_cost_ratio*`` statistics are absent.

    Returns
    -------
    dict
        ``stats``: every statistic of ``results/<mode>/sigma_e.json``: σ_crit and e_crit
        through HY51 with their brackets and checks (σ, e dimensionless), HY51's count
        and margins, transition widths, the fine scans (``scan_sigma``, ``scan_e``,
        shape (n_scan,), and their counts), the grid boundary (``boundary`` σ_crit(e),
        shape (n_e,); ``boundary_e_crit`` e_crit(σ), shape (n_sigma,); NaN / "above" /
        "below" where the line has no crossing), ``stable_fraction``, costs (ms per
        orbit), GALI(2) log-log slopes.
        ``parameters``: the parameter record saved beside them (with ``phi``, rad).
        ``plot``: what the figures need: ``count`` (shape (n_e, n_sigma), orbits),
        ``sigma`` (n_sigma,), ``e`` (n_e,), ``sigma_crit``, ``sigma_low``, ``e_crit``,
        ``e_low``, ``histories`` (name -> GALI(2) at aphelia 0..max_orbits, shape
        (max_orbits + 1,)) and ``history_sigma`` (name -> σ of that history).
    """
    p = resolve(validate(params))
    s = _Setup(p)
    print(f"{p['n_e']} x {p['n_sigma']} grid, {s.workers} workers, initial pair orientation "
          f"φ = {s.phi:.4f} rad")
    grid = _grid(s)
    count = grid["count"]
    scan = _scans(s)
    bnd = _boundary(s, count)
    cost = _bench(s, timer) if timer is not None else {}
    sigma_crit = float(np.mean(scan["s_crit"]))
    e_crit = float(np.mean(scan["e_crit"]))
    checks = scan["s_checks"].mean(axis=1)
    e_checks = scan["e_checks"].mean(axis=1)
    sigma_low = float(np.mean(scan["s_low"]))
    e_low = float(np.mean(scan["e_low"]))
    all_crit = np.r_[sigma_crit, checks]
    all_crit = all_crit[np.isfinite(all_crit)]      # NaN where a scan has no crossing
    mo = p["max_orbits"]
    stats = {
        "body": s.body.as_dict(),
        "grid_shape": [int(p["n_e"]), int(p["n_sigma"])],
        "grid_axes": ["e", "sigma"],
        "sigma_range": [float(s.sig[0]), float(s.sig[-1])],
        "e_range": [float(s.ecc[0]), float(s.ecc[-1])],
        "theta0": p["theta0"], "omega0_n": p["omega0"], "max_orbits": int(mo),
        "threshold": p["threshold"],
        "sigma_crit_at_body_e": sigma_crit,
        "sigma_crit_bracket": scan["s_crit"],
        "sigma_crit_at_check_rtol": _finite_or_nan(checks[0]),
        "sigma_crit_at_check_seed": _finite_or_nan(checks[1]),
        "sigma_crit_spread": float(np.ptp(all_crit)) if all_crit.size else math.nan,
        "body_count": int(scan["c_body"]),
        "body_stable": bool(int(scan["c_body"]) >= mo),
        "body_margin_sigma": sigma_crit - s.body.sigma,
        "width_level_orbits": int(p["width_level"]),
        "sigma_below_width_level": sigma_low,
        "transition_width_sigma": sigma_low - sigma_crit,
        "stable_windows_above_sigma_crit": window_count(scan["s_count"], mo),
        "e_crit_at_body_sigma": e_crit,
        "e_crit_bracket": scan["e_crit"],
        "e_crit_at_check_rtol": _finite_or_nan(e_checks[0]),
        "e_crit_at_check_seed": _finite_or_nan(e_checks[1]),
        "body_margin_e": e_crit - s.body.e,
        "e_below_width_level": e_low,
        "transition_width_e": e_low - e_crit,
        "stable_windows_above_e_crit": window_count(scan["e_count"], mo),
        "scan_sigma": scan["s_values"], "scan_sigma_count": scan["s_count"],
        "scan_e": scan["e_values"], "scan_e_count": scan["e_count"],
        "boundary_e": s.ecc,
        "boundary": bnd["sigma_bracket"].mean(axis=1),
        "boundary_kind": [KIND_NAMES[int(k)] for k in bnd["sigma_kind"]],
        "boundary_sigma": s.sig,
        "boundary_e_crit": bnd["e_bracket"].mean(axis=1),
        "boundary_e_kind": [KIND_NAMES[int(k)] for k in bnd["e_kind"]],
        "stable_fraction": float(np.mean(count >= mo)),
        **cost,
        "load_average_1min": timing.load_average_1min(),
        "wall_seconds": float(grid["seconds"] + scan["seconds"] + bnd["seconds"]),
        "wall_seconds_grid": float(grid["seconds"]),
        # the grid's compute summed over its batches, in whichever run each was done
        # (a resumed run's wall time is only its own share); NaN where some batches'
        # times are unknown (checkpoints or caches of earlier versions)
        "grid_task_seconds": (float(grid["task_seconds"])
                              if "task_seconds" in grid and int(grid["untimed"]) == 0
                              else math.nan),
        "grid_resumed_batches": int(grid["resumed"]) if "resumed" in grid else -1,
        "workers": int(s.workers),
    }
    hist = _histories(s, sigma_crit)
    stats["body_off_centre_loglog_slope"] = _loglog_slope(hist["body_off_centre"])
    stats["body_loglog_slope"] = _loglog_slope(hist["body"])
    stats["body_gali_min"] = float(np.min(hist["body"]))
    parameters = dict(
        {k: p[k] for k in ("name", "e", "period_days", "sigma", "a_au", "n_sigma", "n_e", "sigma_range", "e_range", "theta0", "omega0",
                           "max_orbits", "threshold", "seed")},
        phi=s.phi,
        **{k: p[k] for k in ("rtol", "atol", "check_rtol", "check_seed", "n_scan",
                             "bisect_tol", "bisect_tol_e", "boundary_steps", "width_level")},
        workers=s.workers, gali_method=p["gali_method"])
    plot = dict(count=count, sigma=s.sig, e=s.ecc, sigma_crit=sigma_crit, sigma_low=sigma_low,
                e_crit=e_crit, e_low=e_low,
                histories={k: hist[k] for k in HISTORY_CASES},
                history_sigma={k: float(hist[k + "_sigma"]) for k in HISTORY_CASES})
    return {"stats": stats, "parameters": parameters, "plot": plot}
