"""An atlas of high-spin resonances (beyond the paper): a catalogue of islands.

``compute`` runs the section's experiments by direct integration:

1. a scan of the aphelion section on the lines theta_ap in ``thetas`` (rad) and spins
   ``omega_min .. omega_max`` (n) in steps of ``scan_step`` (``islands.scan_task``, early
   exit for escapes; checkpointed);
2. the catalogue: adjacent stable starts of one line and commensurability grouped into
   islands and named (``catalogue.catalogue_islands``);
3. the symmetric centres of the regular and jumping islands on their own symmetry lines
   (``islands.center_task``), put into the catalogue by ``catalogue.apply_centre``
   (period-doubled centres with jumping members become the jumping resonances);
4. a cross-check of the fast-map captures (``results/paper/captures.json``, through
   ``run.outputs.load_results``): the fraction of their end states on a catalogued
   island (``catalogue.on_catalogue``).

Every integration is memoised under ``run.paths.cache_folder(mode, "atlas")``.
"""
from __future__ import annotations

import csv
import io
import math
import time

import numpy as np

from .. import HY51, catalogue, islands
from ..body import Body, body_from_params, body_params
from .._validate import with_defaults, check_flag, check_int, check_real
from ..core.dop853 import INTEGRATOR_VERSION
from ..run import ensemble, outputs, paths, store

__all__ = ["SECTION", "DEFAULTS", "RESULT_KEYS", "CAPTURES_MODE", "validate", "compute",
           "catalogue_csv"]

SECTION = "atlas"

#: The paper's parameters (the notebook's ``parameters`` cell).
DEFAULTS = dict(
    mode="paper",
    **body_params(HY51),         # name, e, period_days, sigma, a_au: the paper's body
    omega_min=950.0,             # scan range (n)
    omega_max=1100.0,
    scan_step=0.05,              # (n)
    thetas=[0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4],   # scan lines (rad)
    n_orbits=64,                 # orbits a stable start must last
    half_range=0.5,              # aphelion-spin band about the start (n)
    psi_max=math.pi / 4,         # largest resonant-angle excursion (rad)
    max_order=8,                 # largest q of the candidate p/q
    refine_centres=True,         # symmetric periodic points for regular islands
    zooms=[[962.0, 968.0], [1040.0, 1044.0]],   # omega windows of the detail panels (n)
    n_workers=0,                 # 0: all cores
)

#: The captures whose end states are cross-checked: the paper run's (the CI run's few
#: walks rarely end in the scanned range), in every mode.
CAPTURES_MODE = "paper"

#: The statistics of ``results/<mode>/atlas.json``, in the order they are written.
RESULT_KEYS = (
    "body", "n_islands", "n_regular", "n_switching", "n_jumping", "n_regular_aligned",
    "n_regular_sidewise", "n_resonances", "n_single_start_islands", "scan_step_n",
    "scan_range_n", "scan_lines_rad", "n_orbits", "n_starts", "n_stable_starts",
    "n_centres_refined", "n_regular_elliptic", "lowest_regular_aligned_n",
    "lowest_regular_sidewise_n", "lowest_regular_elliptic_aligned_n",
    "lowest_regular_elliptic_sidewise_n", "switching_commensurabilities", "jumping_islands",
    "captures_on_catalogue_fraction", "captures_on_catalogue_fraction_in_range",
    "captures_note", "captures_on_stable_regular", "captures_lowest_stable_regular_n",
    "captures_lowest_stable_regular_commensurability", "catalogue_csv", "orbits_integrated", "compute_wall_seconds",
    "compute_cpu_seconds", "ms_per_orbit", "workers",
)

# the per-start scalars kept from the scan (float arrays, NaN for None)
_SCALARS = ("theta0", "omega0", "n_done", "omega_mean", "omega_min", "omega_max", "theta_dev")


def validate(params):
    """Check the section's parameters; return them complete (defaults filled in).

    Parameters
    ----------
    params : dict
        Any subset of ``DEFAULTS``.

    Returns
    -------
    dict
        Every parameter of ``DEFAULTS``: floats (n, rad), ints, a bool, ``thetas`` a list
        of floats, ``zooms`` a list of [lo, hi] float pairs.

    Raises
    ------
    ValueError
        An unknown name, or a value of the wrong type or out of its range (the message
        names the parameter and the range).  Nothing is computed or written before.
    """
    p = with_defaults(params, DEFAULTS)
    out = {"mode": paths.check_mode(p["mode"])}
    out.update(body_params(body_from_params(p)))
    auto = [p["omega_min"] == "auto", p["omega_max"] == "auto"]
    if any(auto) and not all(auto):
        raise ValueError("omega_min and omega_max must both be 'auto' (derived from the "
                         "body's sea) or both spins (n)")
    if all(auto):
        out["omega_min"] = out["omega_max"] = "auto"
    else:
        out["omega_min"] = check_real("omega_min", p["omega_min"], 0.0, 1e5, lo_open=True)
        out["omega_max"] = check_real("omega_max", p["omega_max"], out["omega_min"], 1e5)
    out["scan_step"] = check_real("scan_step", p["scan_step"], 0.0, 10.0, lo_open=True)
    th = p["thetas"]
    if isinstance(th, (str, bytes)) or not hasattr(th, "__len__") or len(th) == 0:
        raise ValueError(f"thetas must be a non-empty list of angles in [0, pi) (rad), got {th!r}")
    out["thetas"] = [check_real(f"thetas[{i}]", t, 0.0, math.pi, hi_open=True)
                     for i, t in enumerate(th)]
    if len(set(out["thetas"])) != len(out["thetas"]):
        raise ValueError(f"thetas must be distinct (rad), got {list(th)!r}")
    out["n_orbits"] = check_int("n_orbits", p["n_orbits"], 4)   # a section to classify
    out["half_range"] = check_real("half_range", p["half_range"], 0.0, 10.0, lo_open=True)
    out["psi_max"] = check_real("psi_max", p["psi_max"], 0.0, math.pi, lo_open=True)
    out["max_order"] = check_int("max_order", p["max_order"], 1, 64)
    out["refine_centres"] = check_flag("refine_centres", p["refine_centres"])
    zs = p["zooms"]
    if zs == "auto":
        zs = []
        out["zooms"] = "auto"
    elif isinstance(zs, (str, bytes)) or not hasattr(zs, "__len__"):
        raise ValueError(f"zooms must be a list of [lo, hi] spin windows (n), got {zs!r}")
    if out.get("zooms") != "auto":
        out["zooms"] = []
    for i, z in enumerate(zs):
        if isinstance(z, (str, bytes)) or not hasattr(z, "__len__") or len(z) != 2:
            raise ValueError(f"zooms[{i}] must be a pair [lo, hi] (n) with lo < hi, got {z!r}")
        lo = check_real(f"zooms[{i}][0]", z[0], 0.0, 1e5)
        hi = check_real(f"zooms[{i}][1]", z[1], lo, 1e5, lo_open=True)
        out["zooms"].append([lo, hi])
    out["n_workers"] = check_int("n_workers", p["n_workers"], 0, 1024)
    return out


#: The scan range "auto": these fractions of the body's sea top (``maps.grid.spin_range``:
#: 1083.7 n for 2006 HY51) give 2006 HY51's 950-1100 n.
AUTO_RANGE = (950.0 / 1083.7, 1100.0 / 1083.7)
#: The detail windows "auto": two, each this fraction of the scan range wide, at the
#: lowest regular island with an elliptic centre and at the lowest switching one (else
#: at the range's middle).
AUTO_ZOOM = 0.04


def resolve(p):
    """The parameters with the scan range "auto" derived from the body (``AUTO_RANGE``
    of its sea top, on the scan step's grid; one-orbit integrations: see
    ``maps.grid.spin_range``)."""
    if p["omega_min"] != "auto":
        return p
    from ..maps.grid import spin_range
    top = spin_range(body_from_params(p)).sea_max
    step = p["scan_step"]
    lo, hi = (round(round(f * top / step) * step, 9) for f in AUTO_RANGE)
    return dict(p, omega_min=float(lo), omega_max=float(hi))


def _auto_zooms(p, rows):
    """The detail windows "auto" (``AUTO_ZOOM``) from the catalogue's rows."""
    w = AUTO_ZOOM * (p["omega_max"] - p["omega_min"])
    mid = 0.5 * (p["omega_min"] + p["omega_max"])
    reg = [r["center_omega_n"] for r in rows if r["kind"] == "regular" and r.get("elliptic")]
    sw = [r["center_omega_n"] for r in rows if r["kind"] == "switching"]
    return [[round(c - w / 2, 6), round(c + w / 2, 6)]
            for c in (min(reg) if reg else mid, min(sw) if sw else mid)]


def _none_if_nan(x):
    return None if (isinstance(x, float) and math.isnan(x)) else x


def _none_if_str(x):
    # the memoised scan stores None verdicts as the string "None"
    return None if x == "None" else x


def _scan(p, cache, workers):
    """Stage 1 (memoised, checkpointed): per-start scalars and verdicts, arrays (n_starts,),
    and the sections of the stable starts, ``sec_theta``/``sec_omega`` (n_stable, n_orbits+1)."""
    n_w = int(round((p["omega_max"] - p["omega_min"]) / p["scan_step"])) + 1
    omegas = p["omega_min"] + p["scan_step"] * np.arange(n_w)
    body = body_from_params(p)
    starts = [dict(theta0=float(t), omega0=float(w), n_orbits=p["n_orbits"],
                   half_range=p["half_range"], psi_max=p["psi_max"], max_order=p["max_order"],
                   keep_section=True, body=body)
              for t in p["thetas"] for w in omegas]
    key = dict(section=SECTION + "-scan", omega_min=p["omega_min"], omega_max=p["omega_max"],
               step=p["scan_step"], thetas=list(p["thetas"]), n_orbits=p["n_orbits"],
               half_range=p["half_range"], psi_max=p["psi_max"], max_order=p["max_order"],
               body=body, integrator=INTEGRATOR_VERSION, islands=islands.ISLANDS_VERSION)

    def run():
        w0, c0 = time.perf_counter(), time.process_time()
        res = ensemble.run_tasks(islands.scan_task, starts, n_workers=workers,
                                 checkpoint_dir=paths.checkpoint_folder(cache), job_key=key,
                                 batch_size=40, desc="atlas scan")
        out = {k: np.array([np.nan if r[k] is None else r[k] for r in res], dtype=float)
               for k in _SCALARS}
        for k in ("kind", "orientation", "label", "commensurability", "reason"):
            out[k] = np.array([str(r[k]) for r in res])
        out["stable"] = np.array([r["stable"] for r in res])
        out["survived"] = np.array([r["survived"] for r in res])
        out["theta_cycle0"] = np.array([r["theta_cycle"][0] if r["theta_cycle"] else np.nan
                                        for r in res])
        out["level_hi"] = np.array([r["omega_levels"][0] if r["omega_levels"] else np.nan
                                    for r in res])
        out["level_lo"] = np.array([r["omega_levels"][1] if r["omega_levels"] else np.nan
                                    for r in res])
        st = [i for i, r in enumerate(res) if r["stable"]]
        out["sec_index"] = np.array(st, dtype=int)
        out["sec_theta"] = np.array([res[i]["theta_ap"] for i in st]).reshape(
            len(st), p["n_orbits"] + 1)
        out["sec_omega"] = np.array([res[i]["omega_ap"] for i in st]).reshape(
            len(st), p["n_orbits"] + 1)
        out["orbits"] = int(sum(r["orbits"] for r in res))
        out["wall_seconds"] = time.perf_counter() - w0
        out["cpu_seconds"] = time.process_time() - c0
        return out

    return key, len(starts), store.memo(cache, SECTION + "-scan", key, run)


def _records(scan):
    """The memoised scan as ``scan_start``-like records for ``catalogue``."""
    records = []
    for i in range(scan["stable"].size):
        lvl = (None if math.isnan(scan["level_hi"][i]) else
               (float(scan["level_hi"][i]), float(scan["level_lo"][i])))
        records.append(dict(
            theta0=float(scan["theta0"][i]), omega0=float(scan["omega0"][i]),
            stable=bool(scan["stable"][i]), kind=_none_if_str(str(scan["kind"][i])),
            orientation=_none_if_str(str(scan["orientation"][i])),
            label=_none_if_str(str(scan["label"][i])),
            commensurability=_none_if_str(str(scan["commensurability"][i])),
            omega_mean=float(scan["omega_mean"][i]),
            theta_dev=_none_if_nan(float(scan["theta_dev"][i])), omega_levels=lvl,
            theta_cycle=(None if math.isnan(scan["theta_cycle0"][i])
                         else (float(scan["theta_cycle0"][i]),))))
    return records


def _centres(p, cache, workers, scan_key, rows, ref_idx):
    """Stage 3 (memoised): the symmetric periodic points of the rows ``ref_idx``."""
    if not ref_idx:
        return dict(ok=np.zeros(0, bool), omega=np.zeros(0), trace=np.zeros(0),
                    comm=np.zeros(0, str), orbits=0, wall_seconds=0.0, cpu_seconds=0.0)
    key = dict(section=SECTION + "-centres", scan=scan_key,
               guesses=[[rows[j]["line_theta_rad"], rows[j]["center_omega_n"]] for j in ref_idx])

    def run():
        w0, c0 = time.perf_counter(), time.process_time()
        res = ensemble.run_tasks(islands.center_task,
                                 [dict(theta_a=rows[j]["line_theta_rad"] % math.pi,
                                       omega_guess=rows[j]["center_omega_n"], half_range=0.2,
                                       body=body_from_params(p))
                                  for j in ref_idx], n_workers=workers, desc="centres")
        return dict(ok=np.array(["error" not in r for r in res]),
                    omega=np.array([r.get("omega", np.nan) for r in res]),
                    trace=np.array([r.get("trace", np.nan) for r in res]),
                    comm=np.array([str(r.get("commensurability")) for r in res]),
                    orbits=40 * len(res),   # a centre search integrates about 40 orbits
                    wall_seconds=time.perf_counter() - w0, cpu_seconds=time.process_time() - c0)

    return store.memo(cache, SECTION + "-centres", key, run)


def catalogue_csv(rows):
    """The catalogue as CSV text (``catalogue.CATALOGUE_COLUMNS``; floats to 10 digits)."""
    buf = io.StringIO()
    wr = csv.DictWriter(buf, fieldnames=list(catalogue.CATALOGUE_COLUMNS),
                        extrasaction="ignore", lineterminator="\n")
    wr.writeheader()
    for r in rows:
        wr.writerow({k: ("" if r[k] is None else (f"{r[k]:.10g}" if isinstance(r[k], float)
                                                  else r[k]))
                     for k in catalogue.CATALOGUE_COLUMNS})
    return buf.getvalue()


def _capture_end_states(doc):
    """(theta_ap, omega_ap) arrays (rad, n) of the captured walks' end states, or None.

    Accepts the layouts the captures section has used: ``end_states`` as a dict of
    arrays or a list of dicts, or top-level ``end_*`` arrays.
    """
    if doc is None:
        return None
    cands = [("end_states", "theta_ap_rad", "omega_ap_n"), ("end_states", "theta_rad", "omega_n"),
             ("end_states", "theta", "omega")]
    for k, kt, kw in cands:
        es = doc.get(k)
        if isinstance(es, dict) and kt in es and kw in es:
            return np.asarray(es[kt], float), np.asarray(es[kw], float)
        if isinstance(es, list) and es and isinstance(es[0], dict) and kt in es[0] and kw in es[0]:
            return (np.array([e[kt] for e in es], float), np.array([e[kw] for e in es], float))
    for kt, kw in (("end_theta_ap_rad", "end_omega_ap_n"), ("end_theta_rad", "end_omega_n")):
        if kt in doc and kw in doc:
            return np.asarray(doc[kt], float), np.asarray(doc[kw], float)
    return None


def _captures_check(p, rows):
    """Stage 4: fraction of the captures' end states on a catalogued island, and the
    lowest end state on a regular island whose centre is stable.

    An end state is in a regular resonance when it lies inside a catalogued island
    (``catalogue.on_catalogue``) of kind regular whose refined centre is elliptic: an
    island around a hyperbolic or period-doubled centre is no resonance of that p:q,
    whatever a short window of the walk looks like.

    Returns
    -------
    dict
        ``frac``, ``frac_in_range``, ``note`` and ``lowest_stable`` (spin of the lowest
        such end state, units of n, or None), ``lowest_stable_comm`` ("p:q" or None),
        ``n_stable`` (end states on such islands).
    """
    doc = outputs.load_results("captures", CAPTURES_MODE,
                               output=outputs.output_of(body_from_params(p)))
    theirs = None if doc is None else outputs.recorded_body(doc)
    other = theirs is not None and Body.from_dict(theirs).key() != body_from_params(p).key()
    ends = None if other else _capture_end_states(doc)
    frac = frac_in_range = None
    lowest = comm = None
    n_stable = 0
    note = (f"results/{CAPTURES_MODE}/captures.json does not exist yet" if doc is None else
            f"results/{CAPTURES_MODE}/captures.json is of another body ({theirs['name']})"
            if other else
            "captures.json has no end-state list (end_states.theta_ap_rad/omega_ap_n)"
            if ends is None else None)
    if ends is not None:
        th_e, om_e = ends
        in_range = (om_e >= p["omega_min"]) & (om_e <= p["omega_max"])
        on, which = catalogue.on_catalogue(th_e, om_e, rows)
        frac = float(on.sum() / max(1, on.size))
        frac_in_range = float(on.sum() / max(1, in_range.sum()))
        note = (f"{int(on.sum())} of {int(in_range.sum())} end states in "
                f"{p['omega_min']}..{p['omega_max']} n ({om_e.size} in all) on a catalogued island")
        by_island = {r["island"]: r for r in rows}
        stable = np.array([i >= 0 and by_island[i]["kind"] == "regular"
                           and bool(by_island[i]["elliptic"]) for i in which])
        n_stable = int(stable.sum())
        if n_stable:
            j = int(np.flatnonzero(stable)[np.argmin(om_e[stable])])
            lowest = float(om_e[j])
            comm = by_island[int(which[j])]["commensurability"]
    return dict(frac=frac, frac_in_range=frac_in_range, note=note, lowest_stable=lowest,
                lowest_stable_comm=comm, n_stable=n_stable)


def compute(params):
    """Run the atlas: scan, catalogue, symmetric centres, captures cross-check.

    Parameters
    ----------
    params : dict
        As returned by :func:`validate` (validated again here).

    Returns
    -------
    dict
        The statistics of ``RESULT_KEYS`` (counts, lowest centres in n, the jumping
        islands, the captures' fractions, costs; ``catalogue_csv`` is the path, relative
        to the project root, where the notebook writes ``catalogue_csv_text``) and, for
        the plots and the narrative:

        ``rows`` : list of dict
            The catalogue, one row per island (``catalogue.CATALOGUE_COLUMNS`` and
            ``members``).
        ``catalogue_csv_text`` : str
            The catalogue as CSV (:func:`catalogue_csv`).
        ``omega0``, ``kind`` : ndarray, shape (n_starts,)
            Start spin (n) and verdict kind ("regular", ..., "None") of every start.
        ``sec_index`` : ndarray of int, shape (n_stable,)
            The stable starts.
        ``sec_theta``, ``sec_omega`` : ndarray, shape (n_stable, n_orbits + 1)
            Their aphelion sections (rad, unwrapped; n).
        ``zooms`` : list of [lo, hi]
            The detail windows (n; ``AUTO_ZOOM`` when "auto").
    """
    p = resolve(validate(params))
    cache = paths.cache_folder(p["mode"], SECTION)
    workers = p["n_workers"] or ensemble.default_workers()

    scan_key, n_starts, scan = _scan(p, cache, workers)
    records = _records(scan)
    rows = catalogue.catalogue_islands(records, p["scan_step"])

    ref_idx = [j for j, r in enumerate(rows)
               if p["refine_centres"] and catalogue.on_symmetry_line(r)]
    cent = _centres(p, cache, workers, scan_key, rows, ref_idx)
    n_moved = 0
    for m, j in enumerate(ref_idx):
        c = ({"error": "not found"} if not cent["ok"][m] else
             dict(omega=float(cent["omega"][m]), trace=float(cent["trace"][m]),
                  commensurability=str(cent["comm"][m]), theta_a=rows[j]["line_theta_rad"]))
        # kept only if it is this island's (same p:q, within its extent)
        if not catalogue.apply_centre(rows[j], c, records, p["scan_step"]):
            n_moved += 1

    cap = _captures_check(p, rows)

    kinds = [r["kind"] for r in rows]
    reg = [r for r in rows if r["kind"] == "regular"]

    def lowest(orientation, elliptic=False):
        # lowest centre spin of the regular islands of an orientation (stable centre only)
        return min((r["center_omega_n"] for r in reg if r["orientation"] == orientation
                    and (r["elliptic"] or not elliptic)), default=None)

    orbits = int(scan["orbits"]) + int(cent["orbits"])
    cpu = float(scan["cpu_seconds"]) + float(cent["cpu_seconds"])
    return {
        "body": body_from_params(p).as_dict(),
        "n_islands": len(rows),
        "n_regular": kinds.count("regular"),
        "n_switching": kinds.count("switching"),
        "n_jumping": kinds.count("jumping"),
        "n_regular_aligned": sum(r["orientation"] == "aligned" for r in reg),
        "n_regular_sidewise": sum(r["orientation"] == "sidewise" for r in reg),
        "n_resonances": len({(r["kind"], r["orientation"], r["commensurability"])
                             for r in rows}),
        "n_single_start_islands": sum(r["n_starts"] == 1 for r in rows),
        "scan_step_n": p["scan_step"],
        "scan_range_n": [p["omega_min"], p["omega_max"]],
        "scan_lines_rad": list(p["thetas"]),
        "n_orbits": p["n_orbits"],
        "n_starts": n_starts,
        "n_stable_starts": int(scan["stable"].sum()),
        "n_centres_refined": len(ref_idx) - n_moved,
        "n_regular_elliptic": sum(bool(r["elliptic"]) for r in reg),
        "lowest_regular_aligned_n": lowest("aligned"),
        "lowest_regular_sidewise_n": lowest("sidewise"),
        "lowest_regular_elliptic_aligned_n": lowest("aligned", elliptic=True),
        "lowest_regular_elliptic_sidewise_n": lowest("sidewise", elliptic=True),
        "switching_commensurabilities": sorted({r["commensurability"] for r in rows
                                                if r["kind"] == "switching"}),
        "jumping_islands": [dict(commensurability=r["commensurability"],
                                 center_omega_n=r["center_omega_n"],
                                 levels=[r["omega_level_high_n"], r["omega_level_low_n"]],
                                 line_theta_rad=r["line_theta_rad"])
                            for r in rows if r["kind"] == "jumping"],
        "captures_on_catalogue_fraction": cap["frac"],
        "captures_on_catalogue_fraction_in_range": cap["frac_in_range"],
        "captures_note": cap["note"],
        "captures_on_stable_regular": cap["n_stable"],
        "captures_lowest_stable_regular_n": cap["lowest_stable"],
        "captures_lowest_stable_regular_commensurability": cap["lowest_stable_comm"],
        "catalogue_csv": paths.relative(paths.folders(
            p["mode"], output=outputs.output_of(body_from_params(p)))["results"] / "atlas.csv"),
        "orbits_integrated": orbits,
        "compute_wall_seconds": float(scan["wall_seconds"]) + float(cent["wall_seconds"]),
        "compute_cpu_seconds": cpu,
        "ms_per_orbit": 1e3 * cpu / max(1, orbits),
        "workers": workers,
        # for the plots and the narrative (not saved)
        "rows": rows,
        "zooms": _auto_zooms(p, rows) if p["zooms"] == "auto" else p["zooms"],
        "catalogue_csv_text": catalogue_csv(rows),
        "omega0": scan["omega0"],
        "kind": scan["kind"],
        "sec_index": scan["sec_index"],
        "sec_theta": scan["sec_theta"],
        "sec_omega": scan["sec_omega"],
    }
