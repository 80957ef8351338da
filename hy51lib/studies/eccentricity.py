"""How the chaotic sea and the stickiness scale with the eccentricity (beyond the paper).

For each eccentricity of ``e_values`` (the body's period and σ otherwise), on the
body's area-preserving map (``maps.load("symplectic", ...)``: its B-spline table on the
grid derived from the body, ``maps.grid.grid_for``, exact above ``symplectic.seam_for``):

* **the sea**: its extent by the one-orbit scan (``maps.grid.spin_range``: kicks of at
  least 0.1 n) and the lowest and highest spins the walks reach;
* **stickiness**: ``n_walks`` walks of ``n_orbits`` from starts in the sea
  (``maps.grid.sea_starts``, seeded per walk from ``master_seed``), the capture detector
  running along and never stopping them (``studies.captures.stickiness``): the
  survival exponent γ of the quiet runs with its bootstrap interval, and per detector
  threshold the fraction of walks it declares captured and the fraction of those that
  leave the band again;
* **the first regular islands**: starts on the symmetry lines θ_ap = 0 and π/2 at every
  commensurate spin p/q (q = 1, 2) from ``island_from`` to ``island_to`` of the sea's
  top, each followed by direct integration (``islands.scan_task``, ``island_orbits``
  orbits); per line, the lowest start that ``islands.scan_start`` calls stable and
  regular (it stays locked to its p/q) and whose centre, the symmetric periodic point
  near it (``islands.symmetric_center``), is elliptic (|trace| < 2 of its one-orbit
  Jacobian).  A start locked around a period-doubled centre is no stable resonance:
  at e = 0.98 the aligned p:1 centres are period-doubled from 1997 n up to about
  2070 n (the body's atlas); 2006 HY51 has 14 locked aligned starts from 950 n below
  its 964:1 (``tests/studies/test_study_eccentricity.py``).

Everything is memoised by a hash of its inputs (``run.store.memo``) and the walks are
checkpointed.  The notebook ``notebooks/eccentricity.py`` plots what ``compute``
returns.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .. import HY51, fastmap, islands, maps, planar
from .._validate import check_int, check_n_orbits, check_real, check_seed, with_defaults
from ..body import body_from_params, body_params
from ..core.dop853 import INTEGRATOR_VERSION
from ..maps import grid
from ..run import ensemble, paths, store
from .captures.params import Run
from .captures.stickiness import stickiness

__all__ = ["SECTION", "DEFAULTS", "SAVED", "validate", "compute", "first_islands"]

SECTION = "eccentricity"

#: The parameters of the section (the notebook's ``parameters`` cell).
DEFAULTS = dict(
    mode="paper",
    **body_params(HY51),          # name, e (unused: e_values), period_days, sigma, a_au
    e_values=[0.90, 0.95, 0.9684, 0.98],
    n_walks=128,                  # walks per eccentricity ...
    n_orbits=50_000_000,          # ... of this many orbits each
    master_seed=2006,
    band_n=2.0,                   # the capture detector (the paper's)
    rate_rad_per_day=1e-4,
    quiets=[20_000, 200_000, 2_000_000],   # detector thresholds compared (orbits)
    fit_range=[100.0, 10_000_000.0],       # run lengths of the power-law fit (orbits)
    bootstrap=2000,               # resamples of the exponent's interval
    island_from=0.8,              # first regular islands: commensurate starts from ...
    island_to=1.0,                # ... to this fraction of the sea's top
    island_orbits=64,             # ... each followed this many orbits
    n_workers=0,                  # 0: all cores
)


def validate(params):
    """Check the parameters of the section; return them complete and typed.

    Parameters
    ----------
    params : dict
        Any of the keys of ``DEFAULTS``: ``mode`` ("paper" or "ci"); the body
        (``body.body_from_params``; its ``e`` is replaced by each of ``e_values``);
        ``e_values`` (a non-empty list of distinct eccentricities in [0.5, 0.995]);
        ``n_walks`` (>= 2), ``n_orbits`` (>= 100); ``master_seed`` (>= 0); ``band_n``
        > 0 (n), ``rate_rad_per_day`` >= 0; ``quiets`` (orbit counts >= 1); ``fit_range``
        ([lo, hi] orbits, 1 <= lo < hi); ``bootstrap`` >= 1; ``island_from`` <
        ``island_to`` in (0, 1.5]; ``island_orbits`` >= 8; ``n_workers`` >= 0.

    Raises
    ------
    ValueError
        Naming the parameter and its range (also for unknown names), before anything
        is computed or written.
    """
    p = with_defaults(params, DEFAULTS)
    p["mode"] = paths.check_mode(p["mode"])
    p.update(body_params(body_from_params(p)))
    ev = p["e_values"]
    if not isinstance(ev, (list, tuple)) or not ev:
        raise ValueError(f"e_values must be a non-empty list of eccentricities, got {ev!r}")
    ev = [check_real(f"e_values[{i}]", x, 0.5, 0.995) for i, x in enumerate(ev)]
    if len(set(ev)) != len(ev):
        raise ValueError(f"e_values must be distinct, got {ev!r}")
    p["e_values"] = ev
    p["n_walks"] = check_int("n_walks", p["n_walks"], 2)
    p["n_orbits"] = check_n_orbits(p["n_orbits"], "n_orbits", 100)
    p["master_seed"] = check_seed(p["master_seed"], "master_seed")
    p["band_n"] = check_real("band_n", p["band_n"], 0.0, lo_open=True)
    p["rate_rad_per_day"] = check_real("rate_rad_per_day", p["rate_rad_per_day"], 0.0)
    q = p["quiets"]
    if not isinstance(q, (list, tuple)) or not q:
        raise ValueError(f"quiets must be a non-empty list of orbit counts >= 1, got {q!r}")
    p["quiets"] = [check_n_orbits(x, "quiets", 1) for x in q]
    fr = p["fit_range"]
    if not isinstance(fr, (list, tuple)) or len(fr) != 2:
        raise ValueError(f"fit_range must be [lo, hi] (orbits), got {fr!r}")
    lo = check_real("fit_range[0]", fr[0], 1.0)
    p["fit_range"] = [lo, check_real("fit_range[1]", fr[1], lo, lo_open=True)]
    p["bootstrap"] = check_int("bootstrap", p["bootstrap"], 1)
    p["island_from"] = check_real("island_from", p["island_from"], 0.0, 1.5, lo_open=True)
    p["island_to"] = check_real("island_to", p["island_to"], p["island_from"], 1.5,
                                lo_open=True)
    p["island_orbits"] = check_n_orbits(p["island_orbits"], "island_orbits", 8)
    p["n_workers"] = check_int("n_workers", p["n_workers"], 0)
    return p


#: How ``first_islands`` finds a start's centre (``islands.symmetric_center``): within
#: 0.2 n of the start (a p/q resonance's centre lies within about 1e-3 n of p/q n; the
#: next one is 0.5 n away), at the integrator's default tolerances.
CENTRE_SEARCH = dict(half_range=0.2, xtol=1e-10, rtol=planar.DEFAULT_RTOL,
                     atol=planar.DEFAULT_ATOL)


def first_islands(body, lo, hi, n_orbits, run):
    """The lowest stable regular resonance at a commensurate spin p/q (q = 1, 2) in
    [lo, hi] n on each symmetry line θ_ap = 0 (aligned) and π/2 (sidewise): the lowest
    start at p/q on the line that direct integration keeps locked (``islands.scan_task``)
    and whose centre is elliptic (``islands.symmetric_center``, ``CENTRE_SEARCH``),
    memoised.

    Parameters
    ----------
    body : Body
    lo, hi : float
        The spin range of the starts, units of n.
    n_orbits : int
        Orbits each start is followed (``islands.scan_start``).
    run : captures.params.Run
        Its cache folder (None: no memo), workers and executor.

    Returns
    -------
    dict
        ``aligned`` and ``sidewise``: None, or of the lowest such start ``{"omega_n",
        "commensurability", "label", "centre_omega_n", "centre_trace",
        "unstable_below"}`` (``unstable_below``: the locked starts below it whose centre
        is not elliptic or not found within 0.2 n); ``starts`` (their number),
        ``orbits`` (integrated in the scan).
    """
    spins = np.arange(math.ceil(2 * lo), math.floor(2 * hi) + 1) / 2.0
    key = dict(kind="first-islands", body=body, spins=spins, n_orbits=n_orbits,
               integrator=INTEGRATOR_VERSION, islands=islands.ISLANDS_VERSION)

    def scan():
        tasks = [dict(theta0=th, omega0=float(w), n_orbits=n_orbits, body=body)
                 for th in (0.0, math.pi / 2) for w in spins]
        res = ensemble.run_tasks(islands.scan_task, tasks, n_workers=run.n_workers,
                                 executor=run.executor, desc=f"islands at e = {body.e}")
        return dict(theta=np.array([r["theta0"] for r in res]),
                    omega=np.array([r["omega0"] for r in res]),
                    regular=np.array([bool(r["stable"]) and r["kind"] == "regular"
                                      for r in res]),
                    label=np.array([str(r["label"]) for r in res]),
                    comm=np.array([str(r["commensurability"]) for r in res]),
                    orbits=int(sum(r["orbits"] for r in res)))

    d = scan() if run.cache is None else store.memo(run.cache, "eccentricity-islands", key, scan)
    out = {"starts": int(d["omega"].size), "orbits": int(d["orbits"])}
    for name, th in (("aligned", 0.0), ("sidewise", math.pi / 2)):
        sel = np.flatnonzero((d["theta"] == th) & d["regular"])
        candidates = [float(w) for w in d["omega"][sel]]

        def centres(th=th, candidates=candidates):
            # the centres in ascending spin, up to the first elliptic one; -1 (and NaN):
            # none (the memo stores arrays, so no None)
            for k, w in enumerate(candidates):
                try:
                    c = islands.symmetric_center(th, w, body, **CENTRE_SEARCH)
                except RuntimeError:        # no symmetric periodic point that close
                    continue
                if c["elliptic"]:
                    return {"index": k, "omega": c["omega"], "trace": c["trace"]}
            return {"index": -1, "omega": math.nan, "trace": math.nan}

        ckey = dict(key, kind="first-islands-centres", theta=th, candidates=candidates,
                    search=CENTRE_SEARCH, elliptic="|trace| < 2")
        c = centres() if run.cache is None else store.memo(
            run.cache, "eccentricity-centres", ckey, centres)
        i = None if int(c["index"]) < 0 else sel[int(c["index"])]
        out[name] = (None if i is None else
                     {"omega_n": float(d["omega"][i]), "commensurability": str(d["comm"][i]),
                      "label": str(d["label"][i]), "centre_omega_n": float(c["omega"]),
                      "centre_trace": float(c["trace"]), "unstable_below": int(c["index"])})
    return out


def compute(params):
    """Run the section for every eccentricity (module notes).

    Parameters
    ----------
    params : dict
        Validated parameters (``validate``).

    Returns
    -------
    dict
        ``rows``: one dict per eccentricity: ``e``, ``table_range_n`` ([min, max] of its
        table, n), ``table_points``, ``table_seconds``, ``seam_n``, ``sea_scan_n`` ([min,
        max], the one-orbit scan's sea), ``starts_n`` (the walks' initial spins),
        ``omega_min_n`` / ``omega_max_n`` (over all walks) and their per-walk medians,
        ``left_table`` (walks that left the table), ``exponent``, ``exponent_ci``,
        ``fit_span``, ``runs``, ``per_quiet`` (per threshold: ``quiet``,
        ``fraction_declared``, ``fraction_left_again``), ``first_islands``
        (``first_islands``), ``seconds``; ``body`` (the base body); ``wall_seconds``.
        For the plots (not saved): ``survival`` (per e: ``t``, ``S``).
    """
    p = validate(params)
    t0 = time.perf_counter()
    base = body_from_params(p)
    run = Run(paths.cache_folder(p["mode"], SECTION), p["n_workers"] or ensemble.default_workers())
    det = fastmap.CaptureDetector(band_n=p["band_n"], rate_rad_per_day=p["rate_rad_per_day"],
                                  quiet_orbits=max(p["quiets"]))
    rows, curves = [], {}
    for e in p["e_values"]:
        t_e = time.perf_counter()
        body = base.replace(e=e, name=f"{base.name} at e = {e:g}")
        r = grid.spin_range(body)
        m = maps.load("symplectic", body, p["mode"], n_workers=run.n_workers,
                      executor=run.executor, progress=False, verbose=False)
        starts = grid.sea_starts(body)
        th0, w0 = fastmap.initial_states(p["master_seed"], range(p["n_walks"]), tuple(starts))
        st = stickiness(m, {"theta0": th0, "omega0": w0}, n_walks=p["n_walks"],
                        n_orbits=p["n_orbits"], detector=det, quiets=p["quiets"],
                        fit_range=tuple(p["fit_range"]), n_bootstrap=p["bootstrap"], run=run)
        pw = st["per_walk"]
        isl = first_islands(body, p["island_from"] * r.sea_max, p["island_to"] * r.sea_max,
                            p["island_orbits"], run)
        rows.append({
            "e": e, "table_range_n": [m.table.omega_min, m.table.omega_max],
            "table_points": int(m.table.spec.n_points),
            "table_seconds": float(m.table.info.get("build_seconds") or math.nan),
            "seam_n": m.seam, "sea_scan_n": [r.sea_min, r.sea_max], "starts_n": starts,
            "omega_min_n": float(np.min(pw["omega_min"])),
            "omega_max_n": float(np.max(pw["omega_max"])),
            "omega_min_median_n": float(np.median(pw["omega_min"])),
            "omega_max_median_n": float(np.median(pw["omega_max"])),
            "left_table": int(np.sum(pw["left_table"])),
            "exponent": st["exponent"], "exponent_ci": st["exponent_ci"],
            "fit_span": st["fit_span"], "runs": st["runs"],
            "per_quiet": [{k: q[k] for k in ("quiet", "fraction_declared",
                                             "fraction_left_again")} for q in st["per_quiet"]],
            "first_islands": isl, "seconds": time.perf_counter() - t_e})
        curves[e] = {"t": st["survival_t"], "S": st["survival"]}
        print(f"e = {e:g}: sea {r.sea_min:.1f} … {r.sea_max:.1f} n, walks "
              f"{rows[-1]['omega_min_n']:.1f} … {rows[-1]['omega_max_n']:.1f} n, "
              f"γ = {st['exponent']:.2f}", flush=True)
    return {"body": base.as_dict(), "rows": rows, "n_walks": p["n_walks"],
            "n_orbits": p["n_orbits"], "wall_seconds": time.perf_counter() - t0,
            "survival": curves}


#: Keys of ``compute``'s result that go into the saved JSON (the rest are for plots).
SAVED = ("body", "rows", "n_walks", "n_orbits", "wall_seconds")
