"""The 964:1 resonance in full 3D (paper §5, Fig. 8) and the paper's escape claim, tested.

* Fig. 8: Euler's equations with the gravity-gradient torque from the paper's aphelion
  start, ``n_orbits`` orbits (``euler3d.aphelion_section_3d``), and the libration of
  Ω3, of the rate of the spin angle, of the two tilts and of the obliquity.
* The escape experiment: the deviation (y1, y2, Ω1, Ω2, Ω3 − 964 n) of a start from
  the pure planar resonant state, partly scaled by a factor s in four families
  (``FAMILIES``), on a geometric grid of s and then by a geometric bisection of the
  first escaping interval (``bisect.bisect_boundary`` on log s); the same Ω3 offsets in
  the planar model for comparison; and the growth of the resonant phase before the
  escape.

The notebook ``notebooks/euler3d.py`` plots and saves what ``compute`` returns.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .. import HY51_3D, euler3d, planar
from ..body import body_from_params, body_params
from .._validate import (with_defaults, check_names, check_int, check_n_orbits, check_real, check_tol,
                         check_vec3)
from ..bisect import bisect_boundary
from ..core.dop853 import INTEGRATOR_VERSION
from ..run import ensemble, paths, store

__all__ = ["SECTION", "DEFAULTS", "FAMILIES", "UNIT", "BASE", "VARIED", "UNSAVED", "validate",
           "compute", "start", "phase", "geometric_bisection"]

SECTION = "euler3d"
_MODEL = "euler3d-1"
#: Windows (orbits) of the phase envelope whose growth is fitted.
WIN = 20

#: The paper's parameters (the notebook's ``parameters`` cell).
DEFAULTS = dict(
    mode="paper",
    # name, e, period_days, moments [A, B, C] (the least-squares solution of the paper's
    # three ratios, body.moments_from_ratios), a_au: the paper's body
    **body_params(HY51_3D, moments=True),
    angles0=[-0.01, -0.01, 3.141592653589793],   # (y1, y2, y3) at aphelion, rad
    omega0=[0.01, -0.005, 964.0],                # (Ω1, Ω2, Ω3), units of n
    n_orbits=300,
    rtol=1e-12,
    atol=1e-12,
    escape_orbits_max=300,
    escape_grid_points=8,
    escape_families=["paper", "rates", "tilts", "omega3"],
    escape_scale_max={"paper": 30.0, "rates": 500.0, "tilts": 30.0, "omega3": 50.0},
    escape_bisect_steps=3,
    spin_out_omega3_n=1.0,
    spin_out_obliquity_rad=0.5,
    leave_phase_rad=0.7853981633974483,
    n_workers=0,
)

FAMILIES = ("paper", "rates", "tilts", "omega3")
#: Per family, the part of the 5-vector (y1, y2, Ω1, Ω2, Ω3 − 964 n) (rad, units of n)
#: multiplied by the scale s, and the part held fixed.
UNIT = {"paper": np.array([-0.01, -0.01, 0.01, -0.005, 0.0]),
        "rates": np.array([0.0, 0.0, 0.01, -0.005, 0.0]),
        "tilts": np.array([-0.01, -0.01, 0.0, 0.0, 0.0]),
        "omega3": np.array([0.0, 0.0, 0.0, 0.0, 0.01])}
BASE = {"paper": np.zeros(5),
        "rates": np.array([-0.01, -0.01, 0.0, 0.0, 0.0]),
        "tilts": np.array([0.0, 0.0, 0.01, -0.005, 0.0]),
        "omega3": np.array([-0.01, -0.01, 0.01, -0.005, 0.0])}
VARIED = {"paper": "(y1, y2, Ω1, Ω2) = s × (−0.01 rad, −0.01 rad, 0.01 n, −0.005 n), Ω3 = 964 n",
          "rates": "(Ω1, Ω2) = s × (0.01, −0.005) n; y1 = y2 = −0.01 rad, Ω3 = 964 n",
          "tilts": "(y1, y2) = s × (−0.01, −0.01) rad; Ω1 = 0.01 n, Ω2 = −0.005 n, Ω3 = 964 n",
          "omega3": "Ω3 = 964 n + s × 0.01 n; the paper's tilts and transverse rates"}


def validate(params):
    """Check the parameters of the section; return them complete and typed.

    Parameters
    ----------
    params : dict
        Any of the keys of ``DEFAULTS`` (missing ones take the paper's values):
        ``mode`` ("paper" or "ci"); the body (``name``, ``e`` in [0, 1),
        ``period_days`` > 0, ``moments`` [A, B, C] with A <= B <= C <= A + B, ``a_au`` > 0
        or None: ``body.body_from_params``); ``angles0`` (3 finite angles, rad), ``omega0`` (3
        finite body rates, units of n, Ω3 in (0, 1e5]); ``n_orbits``,
        ``escape_orbits_max`` (integers >= 1); ``rtol`` in [1e-16, 1e-3], ``atol`` in
        [0, 1e-3]; ``escape_grid_points`` (integer in [2, 1000]); ``escape_families``
        (a non-empty list of distinct names of ``FAMILIES``); ``escape_scale_max`` (a
        dict with a real number in (1, 1e6] for each family searched);
        ``escape_bisect_steps`` (integer in [0, 50]); ``spin_out_omega3_n`` in (0, 1e3]
        (units of n); ``spin_out_obliquity_rad`` in (0, π]; ``leave_phase_rad`` in
        (0, π/2]; ``n_workers`` (integer >= 0, 0: all cores).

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
    p.update(body_params(body_from_params(p, moments=True), moments=True))
    p["angles0"] = check_vec3("angles0", p["angles0"], "rad").tolist()
    p["omega0"] = check_vec3("omega0", p["omega0"], "units of n").tolist()
    check_real("omega0[2]", p["omega0"][2], 0.0, 1e5, lo_open=True)
    p["n_orbits"] = check_n_orbits(p["n_orbits"], minimum=1)
    p["rtol"], p["atol"] = check_tol(p["rtol"], p["atol"])
    p["escape_orbits_max"] = check_n_orbits(p["escape_orbits_max"], "escape_orbits_max", minimum=1)
    p["escape_grid_points"] = check_int("escape_grid_points", p["escape_grid_points"], 2, 1000)
    p["escape_families"] = check_names("escape_families", p["escape_families"], FAMILIES,
                                       nonempty=True)
    smax = p["escape_scale_max"]
    if not isinstance(smax, dict):
        raise ValueError(f"escape_scale_max must be a dict family -> scale, got {smax!r}")
    missing = [f for f in p["escape_families"] if f not in smax]
    if missing:
        raise ValueError(f"escape_scale_max must give a scale for every family searched; "
                         f"missing {missing}")
    p["escape_scale_max"] = {f: check_real(f"escape_scale_max[{f!r}]", v, 1.0, 1e6, lo_open=True)
                             for f, v in smax.items()}
    p["escape_bisect_steps"] = check_int("escape_bisect_steps", p["escape_bisect_steps"], 0, 50)
    p["spin_out_omega3_n"] = check_real("spin_out_omega3_n", p["spin_out_omega3_n"], 0.0, 1e3,
                                        lo_open=True)
    p["spin_out_obliquity_rad"] = check_real("spin_out_obliquity_rad", p["spin_out_obliquity_rad"],
                                             0.0, math.pi, lo_open=True)
    p["leave_phase_rad"] = check_real("leave_phase_rad", p["leave_phase_rad"], 0.0, math.pi / 2,
                                      lo_open=True)
    p["n_workers"] = check_int("n_workers", p["n_workers"], 0)
    return p


def phase(y3):
    """The resonant phase: y3 mod π, centred on 0 (the aligned island at aphelion).

    Parameters
    ----------
    y3 : array_like
        Spin angle about C at aphelia, rad.

    Returns
    -------
    ndarray
        In [−π/2, π/2), rad.
    """
    return np.mod(np.asarray(y3) + math.pi / 2, math.pi) - math.pi / 2


def start(family, s):
    """The start of ``family`` at scale ``s``: (angles0 in rad, omega0 in units of n)."""
    d = BASE[family] + s * UNIT[family]
    return [d[0], d[1], math.pi], [d[2], d[3], 964.0 + d[4]]


def geometric_bisection(pred, lo, hi, n_halvings):
    """Bisect ``pred`` between scales ``lo`` (holds) and ``hi`` (fails) in log scale.

    ``bisect_boundary`` halves the bracket of u = log s; each midpoint is evaluated at
    the geometric mean sqrt(s_in s_out) of the current bracket's scales, which is
    exp(u) up to the last bits: sqrt keeps the trial scales (and so every result and
    cache) what the grid search has always used.  Every point evaluated earlier lies
    outside the current bracket, so its ends are the nearest known points either side.

    Parameters
    ----------
    pred : callable
        ``pred(s) -> (bool, info)``: True where the start stays (does not escape).
    lo, hi : float
        Scales > 0 with ``pred(lo)`` True and ``pred(hi)`` False (not re-evaluated).
    n_halvings : int
        Halvings (>= 0): the final bracket is (hi / lo) ** (2 ** -n_halvings) wide in ratio.

    Returns
    -------
    boundary : bisect.Boundary
        In log scale (``inside``, ``outside`` are log s).
    infos : list
        The ``info`` of every evaluation, in evaluation order.
    """
    known = {math.log(lo): lo, math.log(hi): hi}
    infos = []

    def on_log(u):
        s = math.sqrt(known[max(v for v in known if v < u)] * known[min(v for v in known if v > u)])
        known[u] = s
        ok, info = pred(s)
        infos.append(info)
        return ok, info

    b = bisect_boundary(on_log, math.log(lo), math.log(hi), n_halvings=n_halvings)
    return b, infos


def _half_p2p(x):
    return 0.5 * float(np.max(x) - np.min(x))


def _max_dev(x, ref):
    return float(np.max(np.abs(np.asarray(x) - ref)))


def _first(mask):
    """Index of the first True (an aphelion), -1 if none."""
    return int(np.argmax(mask)) if mask.any() else -1


def _libration(ang, om, w3_ref):
    """The libration measures of one section (rad, units of n) and their arrays."""
    rates = euler3d.angle_rates(ang, om)
    obl = euler3d.obliquity(ang)
    phi = phase(ang[:, 2])
    lib = {
        "omega3_half_p2p_n": _half_p2p(om[:, 2]),
        "omega3_max_deviation_n": _max_dev(om[:, 2], w3_ref),
        "spin_rate_half_p2p_n": _half_p2p(rates[:, 2]),
        "spin_rate_max_deviation_n": _max_dev(rates[:, 2], w3_ref),
        "pitch_half_p2p_rad": _half_p2p(ang[:, 1]),
        "pitch_max_abs_rad": _max_dev(ang[:, 1], 0.0),
        "roll_half_p2p_rad": _half_p2p(ang[:, 0]),
        "roll_max_abs_rad": _max_dev(ang[:, 0], 0.0),
        "obliquity_min_rad": float(obl.min()),
        "obliquity_max_rad": float(obl.max()),
        "phase_max_abs_rad": float(np.max(np.abs(phi))),
        "transverse_rate_max_n": float(np.max(np.hypot(om[:, 0], om[:, 1]))),
        "omega3_mean_n": float(np.mean(om[:, 2])),
    }
    return lib, dict(rates=rates, obliquity=obl, phase=phi)


def _paper_measures(lib, paper_omega3=0.024, paper_pitch=0.02):
    """Which of our measures is closest (in log ratio) to the paper's 0.024 n and 0.02 rad."""
    cand_w = {"half the peak-to-peak of Ω3": lib["omega3_half_p2p_n"],
              "the largest deviation of Ω3 from 964 n": lib["omega3_max_deviation_n"],
              "half the peak-to-peak of dy3/dt": lib["spin_rate_half_p2p_n"],
              "the largest deviation of dy3/dt from 964 n": lib["spin_rate_max_deviation_n"]}
    cand_p = {"half the peak-to-peak of the pitch y2": lib["pitch_half_p2p_rad"],
              "the largest |y2|": lib["pitch_max_abs_rad"],
              "half the peak-to-peak of the roll y1": lib["roll_half_p2p_rad"],
              "the largest |y1|": lib["roll_max_abs_rad"],
              "the largest obliquity": lib["obliquity_max_rad"]}
    best_w = min(cand_w, key=lambda k: abs(math.log(cand_w[k] / paper_omega3)))
    best_p = min(cand_p, key=lambda k: abs(math.log(cand_p[k] / paper_pitch)))
    return cand_w, cand_p, best_w, best_p


def _pack(results, families, n_orbits):
    fam = np.array([families.index(r["family"]) for r in results], dtype=np.int64)
    d = dict(family=fam, **{f: np.array([r[f] for r in results])
                            for f in ("scale", "spin_out", "leave", "max_dev", "max_dobl")})
    for f in ("omega3", "obl", "phase"):
        d[f] = np.stack([r[f] for r in results]) if results else np.empty((0, n_orbits + 1))
    return d


def _unpack(d, families):
    return [dict(family=families[int(d["family"][i])], scale=float(d["scale"][i]),
                 spin_out=int(d["spin_out"][i]), leave=int(d["leave"][i]),
                 max_dev=float(d["max_dev"][i]), max_dobl=float(d["max_dobl"][i]),
                 omega3=d["omega3"][i], obl=d["obl"][i], phase=d["phase"][i])
            for i in range(d["scale"].size)]


def _phase_envelope(row):
    """max |phase| over consecutive windows of ``WIN`` orbits, shape (n_orbits // WIN,)."""
    ph = np.abs(np.asarray(row["phase"], dtype=float))
    nw = ph.size // WIN
    return np.array([ph[j * WIN:(j + 1) * WIN].max() for j in range(nw)])


def _growth(row):
    """The e-folding of the phase envelope up to the window where the phase leaves 964:1
    (None when the run is shorter than one window)."""
    env = _phase_envelope(row)
    if env.size == 0:
        return None, None, env
    jl = min(env.size - 1, row["leave"] // WIN) if row["leave"] >= 0 else env.size - 1
    kc = (np.arange(env.size) + 0.5) * WIN
    g = {"window_orbits": WIN, "phase_envelope_first_rad": float(env[0]),
         "phase_envelope_at_leave_rad": float(env[jl]), "leave_orbit": row["leave"]}
    if jl >= 2:
        coef = np.polyfit(kc[:jl + 1], np.log(env[:jl + 1]), 1)
        fit = np.polyval(coef, kc[:jl + 1])
        resid = np.log(env[:jl + 1]) - fit
        tot = np.log(env[:jl + 1]) - np.log(env[:jl + 1]).mean()
        g["efold_orbits"] = float(1.0 / coef[0]) if coef[0] > 0 else None
        g["r2"] = float(1.0 - np.sum(resid ** 2) / np.sum(tot ** 2)) if np.sum(tot ** 2) > 0 else None
    return g, kc, env


def _family_summary(family, rows, grid):
    rows = sorted([r for r in rows if r["family"] == family], key=lambda r: r["scale"])
    esc = [r for r in rows if r["spin_out"] >= 0]
    first = esc[0] if esc else None
    stable_above = [r["scale"] for r in rows if first and r["scale"] > first["scale"] and r["spin_out"] < 0]
    below = [r["scale"] for r in rows if first and r["scale"] < first["scale"]]
    d0 = UNIT[family]
    return {
        "varied": VARIED[family],
        "unit_deviation": {"y1_rad": d0[0], "y2_rad": d0[1], "omega1_n": d0[2], "omega2_n": d0[3],
                           "omega3_minus_964_n": d0[4]},
        "scale_range": [float(grid[0]), float(grid[-1])],
        "scales": [r["scale"] for r in rows],
        "spin_out_orbit": [r["spin_out"] if r["spin_out"] >= 0 else None for r in rows],
        "leave_resonance_orbit": [r["leave"] if r["leave"] >= 0 else None for r in rows],
        "max_omega3_deviation_n": [r["max_dev"] for r in rows],
        "max_obliquity_change_rad": [r["max_dobl"] for r in rows],
        "escape_scale_factor": first["scale"] if first else None,
        "escape_orbits": first["spin_out"] if first else None,
        "escape_bracket": [max(below) if below else None, first["scale"]] if first else None,
        "stable_above_threshold": stable_above,
    }


def compute(params):
    """Run the section: Fig. 8, its libration measures, and the escape experiment.

    Parameters
    ----------
    params : dict
        Validated parameters (``validate``).

    Returns
    -------
    dict
        The statistics saved in ``results/<mode>/euler3d.json`` (all but ``UNSAVED``):
        ``n_orbits``; ``omega3_libration_n``, ``spin_rate_libration_n`` (half
        peak-to-peak, units of n), ``omega3_max_deviation_n``,
        ``spin_rate_max_deviation_n`` (largest |x − Ω3(0)|, units of n);
        ``pitch_libration_rad``, ``roll_libration_rad`` (half peak-to-peak, rad),
        ``pitch_max_abs_rad``; ``stable`` (the phase stays within ``leave_phase_rad``
        and Ω3 within ``spin_out_omega3_n``); ``libration`` (every measure);
        ``paper_measure_omega3``, ``paper_measure_pitch`` (our measure closest to the
        paper's); ``escape_scale_factor``, ``escape_orbits`` (the paper family's
        smallest spun-out scale and its spin-out orbit, None if none); per family
        searched ``escape_<family>_scale``, ``escape_<family>_orbits`` (the same, None
        if none), ``escape_<family>_escapes`` (bool), ``escape_<family>_scale_max``;
        ``escape_spin_rates_escapes`` (does a family of spin rates, ``rates`` or
        ``omega3``, spin out; None when neither is searched), ``escape_spin_rates_family``
        and ``escape_spin_rates_orbits`` (the soonest of those that do),
        ``escape_spin_rates_families``;
        ``escape_search`` (criterion, every trial per family, the growth fits, the
        planar comparison: empty unless "omega3" is searched); ``angle_sequence``, ``rtol``, ``atol``; timings
        ``ms_per_orbit``, ``compute_seconds``, ``wall_seconds``.
        For the plots and the text (not saved): ``angles``, ``omega`` (shape
        (n_orbits + 1, 3), rad and units of n), ``rates`` (dy/dt, units of n),
        ``obliquity``, ``phase`` (shape (n_orbits + 1,), rad); ``candidates_omega3``,
        ``candidates_pitch`` (measure name -> value); ``moments`` (A, B, C);
        ``trials`` (every escape trial: family, scale, spin_out and leave orbits (-1:
        never), omega3, obl, phase series); ``envelopes`` (family -> dict of the phase
        envelopes of the smallest escaping and largest staying scale).
    """
    p = validate(params)
    t_start = time.perf_counter()
    body = body_from_params(p, moments=True)
    cache = paths.cache_folder(p["mode"], SECTION)
    workers = p["n_workers"] or ensemble.default_workers()
    rtol, atol = p["rtol"], p["atol"]
    families = list(p["escape_families"])
    n_esc = p["escape_orbits_max"]

    # --- Fig. 8 -----------------------------------------------------------------------
    key = dict(section=SECTION, part="fig8", angles0=p["angles0"], omega0=p["omega0"],
               n_orbits=p["n_orbits"], rtol=rtol, atol=atol, body=body,
               integrator=INTEGRATOR_VERSION, model=_MODEL)

    def fig8():
        t0 = time.perf_counter()
        ang, om = euler3d.aphelion_section_3d(p["angles0"], p["omega0"], p["n_orbits"], body,
                                              rtol=rtol, atol=atol)
        return dict(angles=ang, omega=om, seconds=time.perf_counter() - t0)

    f8 = store.memo(cache, SECTION, key, fig8)
    ang, om = f8["angles"], f8["omega"]
    w3_ref = float(p["omega0"][2])
    lib, series = _libration(ang, om, w3_ref)
    cand_w, cand_p, best_w, best_p = _paper_measures(lib)
    stable = bool(lib["phase_max_abs_rad"] < p["leave_phase_rad"]
                  and lib["omega3_max_deviation_n"] < p["spin_out_omega3_n"])

    # --- escape: grid scan --------------------------------------------------------------
    def probe(task):
        """One trial: (family, scale) -> spin-out and leave-resonance orbits (-1: never)."""
        family, s = task
        y0, w0 = start(family, s)
        a, w = euler3d.aphelion_section_3d(y0, w0, n_esc, body, rtol=rtol, atol=atol)
        ob = euler3d.obliquity(a)
        ph = phase(a[:, 2])
        out = ((np.abs(w[:, 2] - 964.0) > p["spin_out_omega3_n"])
               | (np.abs(ob - ob[0]) > p["spin_out_obliquity_rad"]))
        return dict(family=family, scale=float(s), spin_out=_first(out),
                    leave=_first(np.abs(ph) > p["leave_phase_rad"]),
                    max_dev=float(np.max(np.abs(w[:, 2] - 964.0))),
                    max_dobl=float(np.max(np.abs(ob - ob[0]))),
                    omega3=w[:, 2].astype(np.float32), obl=ob.astype(np.float32),
                    phase=ph.astype(np.float32))

    grids = {f: np.geomspace(1.0, float(p["escape_scale_max"][f]), p["escape_grid_points"])
             for f in families}
    esc_key = dict(section=SECTION, part="escape-scan", grids=grids,
                   unit={f: UNIT[f] for f in families}, base={f: BASE[f] for f in families},
                   n_orbits=n_esc, rtol=rtol, atol=atol, body=body,
                   criteria=[p["spin_out_omega3_n"], p["spin_out_obliquity_rad"],
                             p["leave_phase_rad"]],
                   integrator=INTEGRATOR_VERSION, model=_MODEL)

    def scan():
        t0 = time.perf_counter()
        tasks = [(f, s) for f in families for s in grids[f]]
        d = _pack(ensemble.run_tasks(probe, tasks, n_workers=workers, batch_size=1,
                                     desc="escape scan"), families, n_esc)
        d["seconds"] = time.perf_counter() - t0
        return d

    sc = store.memo(cache, SECTION + "-scan", esc_key, scan)
    scan_rows = _unpack(sc, families)

    # --- escape: geometric bisection of each family's first escaping grid interval -----
    def first_bracket(scales, escaped):
        """(lo, hi) around the first escaping grid scale, or None (none, or the first)."""
        i = next((i for i, e in enumerate(escaped) if e), None)
        return (scales[i - 1], scales[i]) if i else None

    def bisect_family(family):
        rows = sorted([r for r in scan_rows if r["family"] == family], key=lambda r: r["scale"])
        br = first_bracket([r["scale"] for r in rows], [r["spin_out"] >= 0 for r in rows])
        if br is None:
            return []

        def stays(s):
            r = probe((family, s))
            return r["spin_out"] < 0, r

        return geometric_bisection(stays, *br, p["escape_bisect_steps"])[1]

    def bisection():
        t0 = time.perf_counter()
        res = ensemble.run_tasks(bisect_family, families, n_workers=workers, batch_size=1,
                                 desc="bisection")
        d = _pack([r for fam in res for r in fam], families, n_esc)
        d["seconds"] = time.perf_counter() - t0
        return d

    bis = store.memo(cache, SECTION + "-bisect",
                     dict(esc_key, part="escape-bisect", steps=p["escape_bisect_steps"]), bisection)
    all_rows = scan_rows + _unpack(bis, families)

    # --- the same Ω3 offsets in the planar model ----------------------------------------
    flat = body.replace(moments=None, sigma=body.sigma)

    def planar_probe(s):
        th, w = planar.aphelion_section(math.pi, 964.0 + 0.01 * s, n_esc, flat, rtol=rtol, atol=atol)
        return (_first(np.abs(w - 964.0) > p["spin_out_omega3_n"]),
                _first(np.abs(phase(th)) > p["leave_phase_rad"]))

    def planar_cmp():
        g = grids["omega3"]
        res = ensemble.run_tasks(planar_probe, list(g), n_workers=workers, progress=False)
        scales = [float(x) for x in g]
        br = first_bracket(scales, [r[0] >= 0 for r in res])
        if br is not None:
            def stays(s):
                r = planar_probe(s)
                return r[0] < 0, (s, r)

            for s, r in geometric_bisection(stays, *br, p["escape_bisect_steps"])[1]:
                scales.append(s)
                res.append(r)
        return dict(scale=np.array(scales), res=np.array(res, dtype=np.int64).reshape(-1, 2))

    planar_rows = []
    if "omega3" in families:
        pc = store.memo(cache, SECTION + "-planar",
                        dict(esc_key, part="planar-omega3-bisect", steps=p["escape_bisect_steps"]),
                        planar_cmp)
        planar_rows = sorted([dict(scale=float(x), spin_out=int(r[0]), leave=int(r[1]))
                              for x, r in zip(pc["scale"], pc["res"])], key=lambda r: r["scale"])

    # --- per family: threshold, growth before the escape ------------------------------
    summ = {f: _family_summary(f, all_rows, grids[f]) for f in families}
    growth, envelopes = {}, {}
    for f in families:
        s = summ[f]
        if not s["escape_scale_factor"]:
            continue
        r = next(r for r in all_rows if r["family"] == f and r["scale"] == s["escape_scale_factor"])
        g, kc, env = _growth(r)
        if g is None:
            continue
        growth[f] = g
        envelopes[f] = dict(orbit=kc, leaves=env, leaves_scale=r["scale"])
        lo = s["escape_bracket"][0]
        if lo:
            r_in = next(r for r in all_rows if r["family"] == f and r["scale"] == lo)
            envelopes[f].update(stays=_phase_envelope(r_in), stays_scale=lo)

    head = summ.get("paper") or next(iter(summ.values()))
    ms_per_orbit = 1e3 * float(f8["seconds"]) / max(p["n_orbits"], 1)
    res = {
        "body": body.as_dict(),
        "n_orbits": int(p["n_orbits"]),
        "omega3_libration_n": lib["omega3_half_p2p_n"],
        "pitch_libration_rad": lib["pitch_half_p2p_rad"],
        "stable": stable,
        "escape_scale_factor": head["escape_scale_factor"],
        "escape_orbits": head["escape_orbits"],
        "escape_search": {
            "criterion": (f"spun out: first aphelion with |Omega3 - 964 n| > {p['spin_out_omega3_n']} n or "
                          f"|obliquity - obliquity(0)| > {p['spin_out_obliquity_rad']} rad; left 964:1: "
                          f"|y3 mod pi (centred)| > {p['leave_phase_rad']:.4f} rad"),
            "headline_family": "paper",
            "n_orbits_per_trial": int(n_esc),
            "n_trials": len(all_rows),
            "families": summ,
            "growth": growth,
            "planar_omega3": planar_rows,
            "wall_seconds": float(sc["seconds"]) + float(bis["seconds"]),
        },
        "ms_per_orbit": ms_per_orbit,
        "libration": lib,
        "omega3_max_deviation_n": lib["omega3_max_deviation_n"],
        "spin_rate_libration_n": lib["spin_rate_half_p2p_n"],
        "spin_rate_max_deviation_n": lib["spin_rate_max_deviation_n"],
        "pitch_max_abs_rad": lib["pitch_max_abs_rad"],
        "roll_libration_rad": lib["roll_half_p2p_rad"],
        "paper_measure_omega3": best_w,
        "paper_measure_pitch": best_p,
        "angle_sequence": "R = R_x(y1) R_y(y2) R_z(y3) (x-y'-z'', body to orbit frame); pitch = y2",
        "rtol": rtol,
        "atol": atol,
    }
    # One row per family for the reproduction table: the paper's escape
    # claim holds for some families and not for others.
    for f in families:
        res[f"escape_{f}_scale"] = summ[f]["escape_scale_factor"]
        res[f"escape_{f}_orbits"] = summ[f]["escape_orbits"]
        res[f"escape_{f}_escapes"] = summ[f]["escape_scale_factor"] is not None
        res[f"escape_{f}_scale_max"] = summ[f]["scale_range"][1]
    # The paper's claim names "the spin rates": the transverse rates (Omega1, Omega2) and
    # the offset of Omega3 are both rates, so the claim holds when either family spins
    # out; the soonest of those that do is the row's number of orbits.
    spin = [f for f in ("rates", "omega3") if f in families]
    out = [f for f in spin if res[f"escape_{f}_escapes"]]
    res["escape_spin_rates_families"] = spin
    res["escape_spin_rates_escapes"] = bool(out) if spin else None
    res["escape_spin_rates_family"] = (min(out, key=lambda f: res[f"escape_{f}_orbits"])
                                       if out else None)
    res["escape_spin_rates_orbits"] = (res[f"escape_{res['escape_spin_rates_family']}_orbits"]
                                       if out else None)
    res["compute_seconds"] = float(f8["seconds"]) + float(sc["seconds"]) + float(bis["seconds"])
    res["wall_seconds"] = time.perf_counter() - t_start   # this call (cached parts load)
    res.update(angles=ang, omega=om, **series, candidates_omega3=cand_w,
               candidates_pitch=cand_p, moments=body.moments, trials=all_rows,
               envelopes=envelopes)
    return res


#: Keys of ``compute``'s result that are not saved (arrays and helpers of the plots); the
#: saved ones depend on the families searched (``escape_<family>_*``).
UNSAVED = ("angles", "omega", "rates", "obliquity", "phase", "candidates_omega3",
           "candidates_pitch", "moments", "trials", "envelopes")
