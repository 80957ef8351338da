"""Direct integration as the arbiter of a fast map's captures (§2).

In the exact dynamics the aphelion map preserves area, so the chaotic sea and the
interior of an island are disjoint invariant sets: a walk that starts in the sea stays
in it for ever, and a genuine capture is a *sticky episode* — the captured state is
chaotic under the equation of motion, and it leaves the band again, forward in time
and, by the time-reversal symmetry, backward.  A captured state that the equation of
motion finds *regular* (on an invariant curve inside an island) cannot have been reached
from the chaotic sea by any exact trajectory: the map made that capture.

For each capture examined, from the map's state at the capture declaration (the walk's
final aphelion state):

* GALI(2) under the ODE (``gali.gali2``, Taylor tangent kernel) for ``gali_orbits``
  orbits: *regular* if it stays above ``threshold``, with the orbits to the threshold and
  the decay law (``decay_law``: exponential for chaos, ∝ k⁻² for a regular orbit of an
  area-preserving map: a log-log slope of −1.99 to −2.00 over 100–4000 orbits from
  964.05 and 964.1 n, inside the 964:1 island);
* the ODE forward for ``ode_orbits`` orbits and backward as many (time reversal:
  (θ, ω) at an aphelion → (−θ, ω), since the equation is invariant under
  (t, θ, ω) → (−t, −θ, ω) with f → −f): the first orbit at which the aphelion spin
  leaves the capture band (the map's last ``keep`` spins widened by the detector's
  ``band_n``), −1 if it never does;
* controls: the ODE forward from the map's state at the capture *onset* (the orbit the
  quiet run began), and the map itself from the declared state with ω moved by 1e-10 n
  for ``map_orbits`` orbits (does the map keep it in the band?).

* a second, independent indicator of regular motion on the same forward run: the
  drift of the rotation number and of the main frequency between its two halves
  (``frequency.drift``, ``frequency.regular_by_frequency``); a capture is *regular by
  both* when GALI(2) and the drift agree, and the captures where they disagree are
  counted apart (an indicator at its resolution: a state near an island's last
  invariant curve).

Counts are reported with Clopper–Pearson 95 % intervals of the fractions.

The GALI(2) verdicts and the band runs are cached apart (``arbiter-<kind>-gali`` and
``arbiter-<kind>-ode``), each under the inputs it reads: the band runs are most of the
work (3 × ``ode_orbits`` orbits per capture against at most ``gali_orbits`` with
tangents, each ~2.3 plain orbits: at least 86 % with the §2 parameters), and a change
of the tangent kernel (``gali.kernel_version("taylor")``) only reruns GALI(2).
"""
from __future__ import annotations

import math
import time

import numpy as np

from ... import fastmap, frequency, gali, planar
from ..._validate import check_int, check_real
from ...core.dop853 import INTEGRATOR_VERSION
from ...run import ensemble, paths, store
from .params import Run

__all__ = ["VERSION", "leave_orbit", "decay_law", "reverse", "gali_task", "band_task", "select", "regular_by_rule",
           "onset_states", "map_control", "arbiter", "clopper_pearson"]

#: Bumped whenever a change alters the arbiter's verdicts (part of its cache key).
VERSION = 3
#: The spin (units of n) that splits the examined captures into low- and high-spin ones.
SPLIT_N = 200.0

#: What the verdicts read of each examined capture (with its index: its cache key).
_INPUTS = ("theta", "omega", "theta0", "omega0", "capture_orbit", "last_omega")


def leave_orbit(omega, lo, hi):
    """First index at which ``omega`` (units of n) lies outside [lo, hi]; −1 if none."""
    out = np.nonzero((np.asarray(omega) < lo) | (np.asarray(omega) > hi))[0]
    return int(out[0]) if out.size else -1


def decay_law(series, threshold=1e-10, first=10):
    """Which law GALI(2) decays by: ``"exponential"`` (chaos) or ``"power"`` (regular).

    Least-squares fits of log GALI(2) at orbits k ≥ ``first`` (while above
    ``threshold``) to a − λ k and to a − β log k; the law is the one with the smaller
    residual.

    Returns
    -------
    dict
        ``law``, ``rate`` (λ, per orbit), ``exponent`` (β), and the RMS residual of each
        fit (``rms_exp``, ``rms_pow``, in ln units).  ``law`` is ``"undetermined"`` with
        fewer than 5 points.
    """
    g = np.asarray(series, dtype=float)
    k = np.arange(g.size, dtype=float)
    m = (k >= first) & (g > threshold)
    if m.sum() < 5:
        return {"law": "undetermined", "rate": math.nan, "exponent": math.nan,
                "rms_exp": math.nan, "rms_pow": math.nan}
    y = np.log(g[m])
    out = {}
    for name, x in (("exp", k[m]), ("pow", np.log(k[m]))):
        A = np.vstack([np.ones_like(x), x]).T
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        out[name] = (-coef[1], float(np.sqrt(np.mean((A @ coef - y) ** 2))))
    law = "exponential" if out["exp"][1] < out["pow"][1] else "power"
    return {"law": law, "rate": float(out["exp"][0]), "exponent": float(out["pow"][0]),
            "rms_exp": out["exp"][1], "rms_pow": out["pow"][1]}


def reverse(theta, omega, n_orbits, body):
    """The aphelion states of the orbit through (θ, ω) *backward* in time, n orbits.

    By the symmetry (t, θ, ω) → (−t, −θ, ω), the state k orbits back is the state k
    orbits forward from (−θ, ω) with θ negated.  Returns (θ, ω), shape (n + 1,)."""
    th, om = planar.aphelion_section(-float(theta), float(omega), n_orbits, body)
    return -th, om


def gali_task(task):
    """GALI(2) under the ODE from one state (module level: any executor).

    ``task`` = (θ rad, ω n, gali_orbits, threshold, body).  Returns ``gali_count``,
    ``gali_reached``, ``gali_value``, the decay ``law`` and its ``gali_rate``,
    ``gali_exponent`` (``decay_law``)."""
    theta, omega, n_gali, threshold, body = task
    g = gali.gali2(theta, omega, body, max_orbits=n_gali, threshold=threshold, method="taylor")
    law = decay_law(g.series, threshold)
    return {"gali_count": int(g.count), "gali_reached": bool(g.reached),
            "gali_value": float(g.value), "law": law["law"], "gali_rate": law["rate"],
            "gali_exponent": law["exponent"]}


def band_task(task):
    """The ODE forward (and backward) from one state: when does it leave the band?

    ``task`` = (θ rad, ω n, band lo, band hi (n), ode_orbits, body, backward,
    keep_series).  Returns ``leave_forward`` (and ``leave_backward`` with ``backward``):
    the first orbit whose aphelion spin lies outside [lo, hi], −1 if none;
    ``ode_omega_min``, ``ode_omega_max`` (forward); ``rotation_drift`` and
    ``frequency_drift`` of the forward run's two halves and ``regular_frequency``
    (``frequency.regular_by_frequency``; NaN, NaN and None below 32 orbits; NAFF
    resolves the main frequency to its tolerance from about 1000 orbits: on the 964:1
    centre its drift is 8.5e-6 cycles per orbit over 300 orbits, 3e-9 over 1000); with
    ``keep_series`` also ``omega_forward`` (the aphelion spins, every orbit)."""
    theta, omega, lo, hi, n_ode, body, backward, keep_series = task
    th_f, om_f = planar.aphelion_section(theta, omega, n_ode, body)
    out = {"leave_forward": leave_orbit(om_f, lo, hi),
           "ode_omega_min": float(om_f.min()), "ode_omega_max": float(om_f.max()),
           "rotation_drift": math.nan, "frequency_drift": math.nan, "regular_frequency": None}
    if n_ode >= 32:
        d = frequency.drift(th_f, om_f)
        out.update(rotation_drift=float(d.rotation_drift), frequency_drift=float(d.frequency_drift),
                   regular_frequency=frequency.regular_by_frequency(d))
    if backward:
        _, om_b = reverse(theta, omega, n_ode, body)
        out["leave_backward"] = leave_orbit(om_b, lo, hi)
    if keep_series:
        out["omega_forward"] = om_f
    return out


def select(walks, n, split_n=SPLIT_N):
    """The captures examined: as many high-spin as low-spin ones, in trial order.

    The rule: the first ``n // 2`` captured trials (in trial order) whose declared spin
    is above ``split_n`` (units of n) and the first ``n - n // 2`` at or below it; a
    side with fewer captures gives all it has, and the other side is not filled up, so
    the two sides stay as alike in size as the map allows.  Returns the indices sorted
    (trial order)."""
    cap = np.nonzero(walks["reason"] == "captured")[0]
    high = cap[np.asarray(walks["omega"])[cap] > split_n]
    low = cap[np.asarray(walks["omega"])[cap] <= split_n]
    return np.sort(np.concatenate([high[:n // 2], low[:n - n // 2]])).astype(np.int64)


def onset_states(table, walks, idx):
    """The map's aphelion state at the capture onset of each walk in ``idx`` (θ, ω
    arrays; the walker's own kernel, ``fastmap.iterate``)."""
    th, om = np.empty(idx.size), np.empty(idx.size)
    for j, i in enumerate(idx):
        k = int(walks["capture_orbit"][i])
        t, w, _ = fastmap.iterate(table, float(walks["theta0"][i]), float(walks["omega0"][i]),
                                  k, stride=max(k, 1), start=k)
        th[j], om[j] = t[-1], w[-1]
    return th, om


def map_control(table, theta, omega, lo, hi, n_orbits, delta=1e-10):
    """Does the map keep the declared states, ω moved by ``delta`` n, inside their bands
    for ``n_orbits`` orbits?  Returns a bool array."""
    det = fastmap.CaptureDetector(quiet_orbits=10 ** 15)
    res = fastmap.walk_many(table, theta, np.asarray(omega) + delta, n_orbits, det, keep=4)
    return np.array([r.omega_min >= a and r.omega_max <= b and r.reason == "max_orbits"
                     for r, a, b in zip(res, lo, hi)])


def clopper_pearson(k, n, level=0.95):
    """Exact two-sided interval of a binomial fraction k/n (``[0, 1]`` when n = 0)."""
    from scipy.stats import beta
    if n == 0:
        return [0.0, 1.0]
    a = (1.0 - level) / 2.0
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1.0 - a, k + 1, n - k))
    return [lo, hi]


def arbiter(table, walks, body, *, n_captures=48, ode_orbits=10_000, gali_orbits=2000,
            threshold=1e-10, map_orbits=1_000_000, band_n=2.0, n_examples=3, run=Run(),
            split_n=SPLIT_N):
    """The ODE's verdict on the first ``n_captures`` captures of an ensemble on ``table``.

    Parameters
    ----------
    table : fast map (``fastmap.KINDS``)
    walks : dict of ndarray
        A packed ensemble (``walks.pack``): ``reason``, ``theta``, ``omega``,
        ``theta0``, ``omega0``, ``capture_orbit``, ``last_omega``.
    body : Body
    n_captures : int
        Captures examined (>= 1): half above ``split_n`` and half below (``select``).
    split_n : float
        The spin splitting high-spin from low-spin captures (units of n).
    ode_orbits, gali_orbits : int
        Orbits of the forward / backward runs and of GALI(2) (>= 1).
    threshold : float
        GALI(2) below it: chaotic (in (0, 1)).
    map_orbits : int
        Orbits of the map control (>= 1).
    band_n : float
        The detector's half-width (n): the band is the map's last spins ± this.
    n_examples : int
        Captures whose forward ODE spins are returned for the figure.
    run : Run
        Workers and executor of the integrations; with ``run.cache``, memoise there
        (``run.store.memo``: the band runs and GALI(2) apart, each keyed by what it
        reads), and checkpoint every finished capture in its ``checkpoints/`` folder
        meanwhile (an interrupted run resumes).

    Returns
    -------
    dict
        Counts ``n``, ``regular`` (GALI(2)), ``regular_frequency``, ``regular_both``,
        ``regular_gali_only``, ``regular_frequency_only`` (the second indicator, when
        ``ode_orbits`` >= 32), ``leaves_forward``, ``leaves_backward``, ``ode_stays``
        (stays in the band forward for all ``orbits``), ``control_stays`` (the same from
        the onset state), ``map_control_stays``; ``orbits``, ``gali_orbits``; fractions'
        intervals ``*_ci``; per capture (arrays in trial order) ``trial``,
        ``gali_count``, ``law``, ``leave_forward``, ``leave_backward``,
        ``control_leave``, ``ode_omega_min`` / ``ode_omega_max`` (n, the forward run);
        ``examples`` (trial, map's last spins, ODE spins); ``n_high`` / ``n_low`` and
        ``regular_high`` / ``regular_low`` (the two sides of ``split_n``);
        ``seconds`` and ``task_seconds`` (both parts; a part migrated from a combined run
        has NaN times, counted in the other's).
    """
    n_captures = check_int("n_captures", n_captures, 1)
    ode_orbits = check_int("ode_orbits", ode_orbits, 1)
    gali_orbits = check_int("gali_orbits", gali_orbits, 1)
    map_orbits = check_int("map_orbits", map_orbits, 1)
    threshold = check_real("threshold", threshold, 0.0, 1.0, lo_open=True, hi_open=True)
    band_n = check_real("band_n", band_n, 0.0, math.inf, lo_open=True)
    fastmap.check_map(table)
    split_n = check_real("split_n", split_n, -1e5, 1e5)
    idx = select(walks, n_captures, split_n)
    # the verdicts depend on the examined captures only (not on the rest of the ensemble);
    # each part is keyed by what it reads (the module notes)
    common = dict(version=VERSION, map=table.key(), body=body, split_n=split_n,
                  captures=store.stable_hash([np.asarray(walks[k])[idx] for k in _INPUTS]),
                  idx=idx)
    key_ode = dict(kind="arbiter-ode", **common, ode_orbits=ode_orbits, map_orbits=map_orbits,
                   band_n=band_n, n_examples=n_examples, integrator=INTEGRATOR_VERSION)
    key_gali = dict(kind="arbiter-gali", **common, gali_orbits=gali_orbits, threshold=threshold,
                    gali_kernel=gali.kernel_version("taylor"))
    lw = walks["last_omega"][idx]
    lo = np.nanmin(lw, axis=1) - band_n
    hi = np.nanmax(lw, axis=1) + band_n
    th, om = walks["theta"][idx].astype(float), walks["omega"][idx].astype(float)

    # one capture per batch, checkpointed beside the memo: a killed run (hours for 48
    # high-spin captures) resumes with every finished capture
    def ck(key, part):
        return {} if run.cache is None else dict(
            checkpoint_dir=paths.checkpoint_folder(run.cache), batch_size=1,
            job_key=dict(key, part=part))

    def run_ode():
        t0 = time.perf_counter()
        tm, tm_on = {}, {}
        res = ensemble.run_tasks(
            band_task, [(float(th[j]), float(om[j]), float(lo[j]), float(hi[j]), ode_orbits,
                         body, True, j < n_examples) for j in range(idx.size)],
            executor=run.executor, n_workers=run.n_workers,
            desc=f"ODE band runs of {idx.size} {table.kind} captures", timing=tm,
            **ck(key_ode, "captures"))
        th_on, om_on = onset_states(table, walks, idx)
        ctl = ensemble.run_tasks(
            band_task, [(float(th_on[j]), float(om_on[j]), float(lo[j]), float(hi[j]),
                         ode_orbits, body, False, False) for j in range(idx.size)],
            executor=run.executor, n_workers=run.n_workers,
            desc="ODE from the capture onsets", timing=tm_on, **ck(key_ode, "onsets"))
        mc = map_control(table, th, om, lo, hi, map_orbits) if idx.size else np.zeros(0, bool)
        return {"trial": walks["trial"][idx] if "trial" in walks else idx,
                "leave_forward": np.array([r["leave_forward"] for r in res], dtype=np.int64),
                "leave_backward": np.array([r["leave_backward"] for r in res], dtype=np.int64),
                "control_leave": np.array([r["leave_forward"] for r in ctl], dtype=np.int64),
                "ode_omega_min": np.array([r["ode_omega_min"] for r in res], dtype=float),
                "ode_omega_max": np.array([r["ode_omega_max"] for r in res], dtype=float),
                "rotation_drift": np.array([r["rotation_drift"] for r in res], dtype=float),
                "frequency_drift": np.array([r["frequency_drift"] for r in res], dtype=float),
                # 1 regular, 0 not, -1 not tested (a run shorter than 32 orbits)
                "regular_frequency": np.array([-1 if r["regular_frequency"] is None else
                                               int(r["regular_frequency"]) for r in res],
                                              dtype=np.int64),
                "map_control": mc, "band_lo": lo, "band_hi": hi,
                "example_trial": idx[:n_examples],
                "example_map_omega": lw[:n_examples],
                "example_ode_omega": np.array([r["omega_forward"] for r in res[:n_examples]])
                if idx.size else np.zeros((0, ode_orbits + 1)),
                "seconds": time.perf_counter() - t0,
                # the work of every capture, in whichever run it was done (seconds above
                # is this run's share when it resumed from checkpoints)
                "task_seconds": tm.get("task_seconds", 0.0) + tm_on.get("task_seconds", 0.0),
                "resumed": tm.get("resumed", 0) + tm_on.get("resumed", 0)}

    def run_gali():
        t0 = time.perf_counter()
        tm = {}
        res = ensemble.run_tasks(
            gali_task, [(float(th[j]), float(om[j]), gali_orbits, threshold, body)
                        for j in range(idx.size)],
            executor=run.executor, n_workers=run.n_workers,
            desc=f"GALI(2) of {idx.size} {table.kind} captures", timing=tm,
            **ck(key_gali, "gali"))
        return {"gali_count": np.array([r["gali_count"] for r in res], dtype=np.int64),
                "gali_reached": np.array([r["gali_reached"] for r in res], dtype=bool),
                "law": np.array([r["law"] for r in res]),
                "gali_rate": np.array([r["gali_rate"] for r in res]),
                "seconds": time.perf_counter() - t0,
                "task_seconds": tm.get("task_seconds", 0.0), "resumed": tm.get("resumed", 0)}

    if run.cache is None:
        d_ode, d_gali = run_ode(), run_gali()
    else:
        d_ode = store.memo(run.cache, f"arbiter-{table.kind}-ode", key_ode, run_ode)
        d_gali = store.memo(run.cache, f"arbiter-{table.kind}-gali", key_gali, run_gali)
    d = {**d_gali, **d_ode}
    # both parts' times; NaN in a part means "not timed apart" (its time is in the
    # other's), and memos older than a field lack it
    for k in ("seconds", "task_seconds", "resumed"):
        v = [float(x[k]) for x in (d_ode, d_gali) if k in x]
        if v:
            finite = [a for a in v if math.isfinite(a)]
            d[k] = float(sum(finite)) if finite else math.nan
    if "resumed" in d:
        d["resumed"] = int(d["resumed"])
    n = int(idx.size)
    high = np.asarray(walks["omega"])[idx] > split_n
    counts = {"n": n, "regular": int(np.sum(~d["gali_reached"])),
              "n_high": int(high.sum()), "n_low": int((~high).sum()),
              "regular_high": int(np.sum(~d["gali_reached"] & high)),
              "regular_low": int(np.sum(~d["gali_reached"] & ~high)),
              "leaves_forward": int(np.sum(d["leave_forward"] >= 0)),
              "leaves_backward": int(np.sum(d["leave_backward"] >= 0)),
              "ode_stays": int(np.sum(d["leave_forward"] < 0)),
              "control_stays": int(np.sum(d["control_leave"] < 0)),
              "map_control_stays": int(np.sum(d["map_control"]))}
    if "regular_frequency" in d and idx.size and np.all(d["regular_frequency"] >= 0):
        # the rule for "regular" (docs/physics.md): both indicators say so
        by_gali = ~d["gali_reached"]
        by_freq = d["regular_frequency"] == 1
        counts.update(regular_frequency=int(np.sum(by_freq)),
                      regular_both=int(np.sum(by_gali & by_freq)),
                      regular_gali_only=int(np.sum(by_gali & ~by_freq)),
                      regular_frequency_only=int(np.sum(~by_gali & by_freq)))
    out = dict(counts)
    for k, v in counts.items():
        if k != "n":
            out[k + "_ci"] = clopper_pearson(v, n)
    out.update({"orbits": ode_orbits, "gali_orbits": gali_orbits, "threshold": threshold,
                "map_orbits": map_orbits, "split_n": split_n, "per_capture": d})
    return out


def regular_by_rule(per_capture):
    """Per examined capture: regular under the ODE by the rule of ``docs/physics.md``
    (GALI(2) above its threshold and, where the frequency analysis ran, regular by its
    drift too)."""
    reg = ~np.asarray(per_capture["gali_reached"], dtype=bool)
    rf = per_capture.get("regular_frequency")
    if rf is not None and np.size(rf) and np.all(np.asarray(rf) >= 0):
        reg = reg & (np.asarray(rf) == 1)
    return reg
