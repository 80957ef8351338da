"""The entry test (§2): is a map's step into an island a map error?

The detector's band (±2 n) is far wider than an island (≈ 0.2 n), so the onset of a
quiet run is not the entry into the island.  For a capture whose declared state the
ODE calls regular (``arbiter``), the map's walk is replayed over its quiet run (the
walker's own kernel: the same states bit for bit) and:

* **the entry** k* is located by bisection (``bisect.bisect_boundary``) over the orbits
  from the state before the onset to the declaration: the first map state from which
  the ODE is regular, by GALI(2) for ``gali_orbits`` orbits (the short indicator).
  The bisection assumes one transition (chaotic, then regular); it finds *a*
  transition where the walk went in and out;
* **the two images** of the map's state at k* − 1 over one orbit: the map's own (its
  state at k*) and the equation of motion's (``planar.aphelion_section``): their
  distance in ω (n) and in θ (rad, mod π), set against the island's width (the ω spread
  of the ODE's orbit from the declared state, ``arbiter``'s forward run);
* **is the ODE's image regular?**  GALI(2) for ``gali_orbits`` (short) and for
  ``long_orbits`` (long), and the band forward and backward (``arbiter.band_task``, with
  the frequency drift as second indicator).

Under the exact flow a chaotic state cannot map onto a regular one, so each entry is
one of two things:

* a **map error**: the ODE's image of k* − 1 is chaotic while the map put the walk on a
  regular state — the exact dynamics do not make that entry;
* a **boundary case**: the ODE's image comes out regular too, so the indicator called a
  regular state chaotic (it is at its resolution: a state 1e-7 n from an island's last
  invariant curve can look either way in a few thousand orbits).  Those are counted
  apart, and the long indicator decides them: the fractions are reported with the
  short and with the long indicator.

For every examined capture (regular or not) the same one-step distance is measured at
the onset (the state before the quiet run began), for comparison.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ... import fastmap, gali, planar
from ...bisect import bisect_boundary
from ...core.dop853 import INTEGRATOR_VERSION
from ...run import ensemble, paths, store
from .arbiter import band_task, clopper_pearson

__all__ = ["VERSION", "replay", "entry_task", "one_step", "entry"]

#: Bumped whenever a change alters the entry test's results (part of its cache key).
VERSION = 1


def _wrap_pi(x):
    """|x| reduced to the distance mod π (rad), in [0, π/2]."""
    r = math.fmod(abs(x), math.pi)
    return min(r, math.pi - r)


def one_step(theta, omega, theta_map, omega_map, body):
    """The distance between the map's and the ODE's image of one state over one orbit.

    ``theta_map, omega_map``: the map's image of (``theta``, ``omega``).  Returns
    ``(dw, dtheta, theta_ode, omega_ode)``: |Δω| (n), |Δθ| mod π (rad) and the ODE's
    image."""
    th, om = planar.aphelion_section(float(theta), float(omega), 1, body)
    return (abs(float(om[1]) - float(omega_map)), _wrap_pi(float(th[1]) - float(theta_map)),
            float(th[1]), float(om[1]))


def _regular(theta, omega, body, orbits, threshold):
    """GALI(2) under the ODE stays above ``threshold`` for ``orbits`` orbits."""
    g = gali.gali2(float(theta), float(omega), body, max_orbits=orbits, threshold=threshold,
                   method="taylor")
    return (not g.reached), int(g.count)


def entry_task(task):
    """The entry test of one regular capture (module level: any executor).

    ``task`` = (θ, ω arrays of the map's states from the orbit before the onset to the
    declaration (rad, n), the orbit of the first, body, gali_orbits, long_orbits,
    threshold, band lo, band hi (n), ode_orbits).

    Returns a dict: ``before_onset`` (the state before the onset is already regular:
    no entry inside the quiet run), ``k_star`` (orbit of the entry; −1 then),
    ``n_evals``; ``dw_n``, ``dtheta_rad`` (the two images' distance); ``ode_regular``
    (short GALI(2) of the ODE's image), ``ode_gali_count``, ``ode_regular_long``,
    ``ode_regular_frequency`` (1, 0, −1 untested), ``ode_leave_forward``,
    ``ode_leave_backward``."""
    th, om, k0, body, n_short, n_long, threshold, lo, hi, n_ode = task
    th, om = np.asarray(th, dtype=float), np.asarray(om, dtype=float)
    seen = {}

    def pred(x):
        j = int(math.floor(x))
        if j not in seen:
            seen[j] = _regular(th[j], om[j], body, n_short, threshold)
        return seen[j][0], j

    out = {"before_onset": False, "k_star": -1, "n_evals": 0, "dw_n": math.nan,
           "dtheta_rad": math.nan, "ode_regular": False, "ode_gali_count": -1,
           "ode_regular_long": False, "ode_regular_frequency": -1,
           "ode_leave_forward": -1, "ode_leave_backward": -1}
    if pred(0.0)[0]:
        out.update(before_onset=True, n_evals=len(seen))
        return out
    b = bisect_boundary(pred, float(th.size - 1), 0.0, tol=1.0)
    j = int(math.floor(b.inside))           # first regular state (floor(outside) = j - 1)
    dw, dth, th1, om1 = one_step(th[j - 1], om[j - 1], th[j], om[j], body)
    reg, count = _regular(th1, om1, body, n_short, threshold)
    reg_long = _regular(th1, om1, body, n_long, threshold)[0] if reg else False
    band = band_task((th1, om1, float(lo), float(hi), n_ode, body, True, False))
    rf = band["regular_frequency"]
    out.update(k_star=int(k0) + j, n_evals=len(seen), dw_n=dw, dtheta_rad=dth,
               ode_regular=bool(reg), ode_gali_count=count, ode_regular_long=bool(reg_long),
               ode_regular_frequency=-1 if rf is None else int(rf),
               ode_leave_forward=int(band["leave_forward"]),
               ode_leave_backward=int(band["leave_backward"]))
    return out


def replay(m, walks, i):
    """The map's states of trial ``i`` from the orbit before its capture onset to its
    declaration (θ, ω arrays; the walker's kernel), checked against the walk's final
    state bit for bit.  Returns (θ, ω, first orbit)."""
    k0 = max(int(walks["capture_orbit"][i]) - 1, 0)
    n = int(walks["n_orbits"][i])
    th, om, _ = fastmap.iterate(m, float(walks["theta0"][i]), float(walks["omega0"][i]), n,
                                start=k0)
    if om.size != n - k0 + 1 or om[-1] != walks["omega"][i]:
        raise RuntimeError(f"the replay of trial {i} does not reproduce its walk")
    return th, om, k0


def entry(m, walks, idx, regular, width_n, band_lo, band_hi, body, *, gali_orbits=2000,
          long_orbits=10_000, ode_orbits=10_000, threshold=1e-10, run=None):
    """The entry test on the examined captures ``idx`` of an ensemble on the map ``m``.

    Parameters
    ----------
    m : fast map
    walks : dict of ndarray
        The packed ensemble (``walks.pack``).
    idx : ndarray of int
        The examined captures (``arbiter.select``).
    regular : ndarray of bool
        Per examined capture: the ODE calls its declared state regular (the entry test
        runs on those).
    width_n : ndarray
        Per examined capture: the island's width, n (the ω spread of the ODE's orbit
        from the declared state).
    band_lo, band_hi : ndarray
        Per examined capture: its band (n).
    body : Body
    gali_orbits, long_orbits : int
        The short and the long indicator (GALI(2) orbits).
    ode_orbits : int
        Orbits of the band runs forward and backward from the ODE's image.
    threshold : float
        GALI(2) below it: chaotic.
    run : Run
        Workers, executor; with ``run.cache`` memoised (``arbiter-<kind>-entry``) and
        checkpointed per capture.

    Returns
    -------
    dict
        Counts over the regular captures: ``n`` (examined), ``before_onset`` (regular
        already before the quiet run), ``entries`` (an entry located), ``map_error`` and
        ``boundary`` (ODE image chaotic / regular by the short indicator),
        ``map_error_long`` and ``boundary_long`` (by the long one),
        ``map_error_fraction`` and ``map_error_fraction_long`` (of the entries, with
        their Clopper–Pearson ``_ci``); ``dw_median_n``, ``dw_max_n``,
        ``dw_over_width_median`` (the one-step distance of the entries against the
        island's width); ``onset_dw_median_n`` of the chaotic captures (the same
        distance at their onsets) and ``onset_dw_median_regular_n``; the indicators'
        orbits; ``per_capture`` (arrays over ``idx``, NaN / −1 where untested) and
        ``seconds``, ``task_seconds``.
    """
    idx = np.asarray(idx, dtype=np.int64)
    regular = np.asarray(regular, dtype=bool)
    key = dict(kind="arbiter-entry", version=VERSION, map=m.key(), body=body,
               captures=store.stable_hash([np.asarray(walks[k])[idx] for k in
                                           ("theta", "omega", "theta0", "omega0",
                                            "capture_orbit", "n_orbits")]),
               idx=idx, regular=regular, lo=np.asarray(band_lo), hi=np.asarray(band_hi),
               gali_orbits=gali_orbits, long_orbits=long_orbits, ode_orbits=ode_orbits,
               threshold=threshold, gali_kernel=gali.kernel_version("taylor"),
               integrator=INTEGRATOR_VERSION)

    def compute():
        t0 = time.perf_counter()
        onset_dw = np.full(idx.size, np.nan)
        tasks, where = [], []
        for j, i in enumerate(idx):
            th, om, k0 = replay(m, walks, int(i))
            # the onset: the map's and the ODE's image of the state before the quiet run
            onset_dw[j] = one_step(th[0], om[0], th[1], om[1], body)[0]
            if regular[j]:
                tasks.append((th, om, k0, body, gali_orbits, long_orbits, threshold,
                              float(band_lo[j]), float(band_hi[j]), ode_orbits))
                where.append(j)
        tm = {}
        ck = {} if run is None or run.cache is None else dict(
            checkpoint_dir=paths.checkpoint_folder(run.cache), batch_size=1, job_key=key)
        res = ensemble.run_tasks(
            entry_task, tasks, executor=None if run is None else run.executor,
            n_workers=None if run is None else run.n_workers,
            desc=f"entry test of {len(tasks)} regular {m.kind} captures", timing=tm, **ck)
        out = {"onset_dw_n": onset_dw, "examined": regular.copy()}
        names = ("before_onset", "k_star", "n_evals", "dw_n", "dtheta_rad", "ode_regular",
                 "ode_gali_count", "ode_regular_long", "ode_regular_frequency",
                 "ode_leave_forward", "ode_leave_backward")
        fill = {"before_onset": False, "ode_regular": False, "ode_regular_long": False,
                "dw_n": np.nan, "dtheta_rad": np.nan}
        for name in names:
            v = fill.get(name, -1)
            arr = np.full(idx.size, v, dtype=type(v) if not isinstance(v, float) else float)
            for j, r in zip(where, res):
                arr[j] = r[name]
            out[name] = arr
        out["seconds"] = time.perf_counter() - t0
        out["task_seconds"] = float(tm.get("task_seconds", 0.0))
        return out

    d = compute() if run is None or run.cache is None else store.memo(
        run.cache, f"arbiter-{m.kind}-entry", key, compute)
    return summarize(d, np.asarray(width_n, dtype=float), gali_orbits, long_orbits)


def summarize(d, width_n, gali_orbits, long_orbits):
    """The counts and distances of ``entry`` from its per-capture arrays ``d``."""
    ex = np.asarray(d["examined"], dtype=bool)
    located = ex & (np.asarray(d["k_star"]) >= 0)
    err = located & ~np.asarray(d["ode_regular"], dtype=bool)
    err_long = located & ~np.asarray(d["ode_regular_long"], dtype=bool)
    n_in = int(located.sum())

    def med(x):
        x = np.asarray(x, dtype=float)
        x = x[np.isfinite(x)]
        return float(np.median(x)) if x.size else None

    dw = np.asarray(d["dw_n"], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = dw / np.where(width_n > 0, width_n, np.nan)
    onset = np.asarray(d["onset_dw_n"], dtype=float)
    out = {"n": int(ex.sum()), "before_onset": int(np.sum(ex & d["before_onset"])),
           "entries": n_in, "map_error": int(err.sum()),
           "boundary": int(n_in - err.sum()), "map_error_long": int(err_long.sum()),
           "boundary_long": int(n_in - err_long.sum()),
           "map_error_fraction": float(err.sum() / n_in) if n_in else None,
           "map_error_fraction_ci": clopper_pearson(int(err.sum()), n_in),
           "map_error_fraction_long": float(err_long.sum() / n_in) if n_in else None,
           "map_error_fraction_long_ci": clopper_pearson(int(err_long.sum()), n_in),
           "dw_median_n": med(dw[located]),
           "dw_max_n": float(np.nanmax(dw[located])) if n_in else None,
           "dw_over_width_median": med(ratio[located]),
           "onset_dw_median_n": med(onset[~ex]),
           "onset_dw_median_regular_n": med(onset[ex]),
           "gali_orbits": int(gali_orbits), "long_orbits": int(long_orbits),
           "per_capture": d}
    return out
