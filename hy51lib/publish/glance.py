"""The README's "Results at a glance", rendered from the committed results.

Every number of the glance comes from ``results/paper/*.json`` (ours) or
``reference/paper_values.yaml`` (the paper's); the prose around them is fixed here.
``write_glance`` replaces the text between the README's ``<!-- glance:start -->`` and
``<!-- glance:end -->`` markers (``make report`` does it with REPRODUCTION.md), and
``tests/test_store_report.py`` checks that the committed README is the rendering of the
committed results, so no number of the glance can go stale.
"""
from __future__ import annotations

import re
import textwrap
from pathlib import Path

from ..run.outputs import load_results
from ..run.paths import project_root
from ..run.store import atomic_write_text
from .report import reference_rows
from .verdict import NAMES, map_name, summary

__all__ = ["render", "render_timings", "render_walk_floor", "compute_time", "write_glance",
           "START", "END", "TIMING_START", "TIMING_END", "FLOOR_START", "FLOOR_END"]

START, END = "<!-- glance:start -->", "<!-- glance:end -->"


def _pct(x):
    return f"{100 * x:.0f} %"


def _e(x):
    return f"{float(x):.1e}"


def _paper(rows, section, key):
    for r in rows:
        if r["section"] == section and r["key"] == key:
            return r.get("paper")
    raise KeyError(f"no reference row {section}.{key}")


def _hours(s):
    return f"{s / 3600:.1f} h"


def _slow_end(gt, pub):
    """The ground truth's finding at the slow end, when its walks have run."""
    if gt is None or gt.get("zero") is None or gt.get("slow_end_verdict") is None:
        return ""
    z, v = gt["zero"], gt["slow_end_verdict"]
    lo, hi = gt["_meta"]["parameters"]["zero_range"]
    per = z["orbits"] // z["n_walks"]
    return f"""
    The equation of motion itself (`ground_truth`: {z['n_walks']} walks of {per:.1e} orbits from
    {lo:g} … {hi:+g} n) has two chaotic seas that meet at ω = 0: its {z['prograde_walks']} prograde walks
    reach {z['omega_max_n']:.0f} n and, in {z['prograde_walks'] * per:.1e} orbits together, never go below {z['prograde_omega_min_n']:+.3f} n;
    its {z['retrograde_walks']} retrograde ones reach {z['omega_min_n']:.0f} n and never go above {z['retrograde_omega_max_n']:+.2f} n.  So the
    retrograde sea is real, and on these horizons it is not reached from the prograde
    one, which the B-spline and area-preserving maps' walks agree with (lowest
    {v['bspline_omega_min_n']:+.3f} n); the published map's walks go from prograde starts down to
    {v['published_omega_min_n']:.1f} n (over up to {_e(pub['max_orbits'])} orbits each: a slower leak of the dynamics is
    not excluded yet)."""


def _sea(gt, cap):
    """The ground truth's walks from the paper's starts, when they have run."""
    if gt is None or gt.get("sea") is None:
        return ""
    s = gt["sea"]
    lo, hi = gt["_meta"]["parameters"]["omega0_range"]
    per = s["orbits"] // s["n_walks"]
    dec = ", ".join(f"{_pct(f)} with {_e(q)}" for q, f in zip(s["quiets"], s["declared_fraction"]))
    return f"""
    From the paper's starts ({lo:g} … {hi:g} n), {s['n_walks']} walks of the equation of motion of {_e(per)}
    orbits each reach {s['omega_max_n']:.1f} n and never go below {s['omega_min_n']:+.4f} n; the paper's detector run
    along them declares captured, by quiet runs of that many orbits: {dec}.  A quarter
    of the maps' walks are captured only after {_e(cap['bspline']['capture_orbits_q25'])} (B-spline) and {_e(cap['published']['capture_orbits_q25'])}
    orbits (published): these walks are too short to meet the maps' captures yet."""


def _second_body(root):
    """The §2 verdict on another body of ``reference/bodies.yaml`` (3200 Phaethon), when
    its captures and ground truth have run in paper mode."""
    cap = load_results("captures", "paper", root, output="phaethon")
    gt = load_results("ground_truth", "paper", root, output="phaethon")
    if cap is None or gt is None or "symplectic" not in cap:
        return ""
    arb, sym, st = cap["ode_arbiter"], cap["symplectic"], cap["stickiness"]
    z = gt["zero"]
    lo, hi = cap["stickiness_exponent_ci"]
    return f"""
  - **The same verdict on a second body**: on {cap['body']['name']} (e = {cap['body']['e']:g},
    σ = {cap['body']['sigma']:g} assumed; its table, starts and seam derived from its own kicks; {cap['n_trials']} walks
    of {_e(cap['max_orbits'])} orbits, `results/phaethon/paper/`) the B-spline map captures {_pct(cap['fraction_captured'])}
    of its walks and {arb['bspline']['regular']} of {arb['bspline']['n']} captures examined are regular under the ODE
    (map-made), while the area-preserving map's {_pct(sym['fraction_captured'])} are sticky episodes: {arb['symplectic']['regular']} of
    {arb['symplectic']['n']} regular, quiet runs surviving as t^−{cap['stickiness_exponent']:.2f} ({lo:.2f}–{hi:.2f}).  The ODE's own
    walks from its slow end keep to their side of ω = 0 (prograde down to
    {z['prograde_omega_min_n']:+.2f} n, retrograde up to {z['retrograde_omega_max_n']:+.2f} n) and reach {z['omega_max_n']:.0f} n."""


def _summary(cap):
    """§2 in at most three sentences (``verdict.summary``), when the results hold the
    verdict as data."""
    s = summary(cap)
    return "" if s is None else f"* **§2 in three sentences**: {s}\n"


def _low_spin(cap):
    """The control at low spin: the half-orbit map's walks, once they have run."""
    h = cap.get("halforbit")
    if h is None:
        return ("**Open at low spin**: below 800 n the area-preserving map is the plain "
                "B-spline\n    table, and that is where most of the published map's captures "
                "stall, so there the\n    control is no control.  The half-orbit map "
                "(`kind=\"halforbit\"`) is area-preserving at\n    every spin (|det J − 1| ≤ "
                "1e-12); the protocol has not been walked on it yet.")
    v = cap["verdict"]["halforbit"]
    return (f"**the {NAMES['halforbit']}** (`kind=\"halforbit\"`, area-preserving at every spin: "
            f"RMS det J − 1\n    {h['area_error_rms_bulk']:.0e} in the chaotic bulk) declares "
            f"{_pct(h['fraction_captured'])} of its {h['n_trials']} walks captured by "
            f"{_e(h['max_orbits'])} orbits, {_pct(h['low_end_fraction'])} of them\n    at the "
            f"low end; {v['regular']} of the {v['n']} captures examined are regular under the "
            f"ODE: {v['label']}.")


def render(root=None):
    """The glance's text (between the markers), from the results of ``root``."""
    root = Path(root) if root is not None else project_root()
    R = {s: load_results(s, "paper", root) for s in
         ("island964", "jumping", "switching", "euler3d", "captures", "atlas", "ground_truth")}
    ref = reference_rows(root)
    isl, jum, sw, e3, cap, atl = (R[k] for k in
                                  ("island964", "jumping", "switching", "euler3d", "captures",
                                   "atlas"))
    pub, sym, bsp = cap["published"], cap["symplectic"], cap["bspline"]
    arb = cap["ode_arbiter"]
    ref_c = cap["refinement_converged"]
    cs = cap["compute_seconds"]
    pq = lambda m: ("> " + _e(m["max_orbits"])) if m["capture_orbits_q50"] is None \
        else _e(m["capture_orbits_q50"])  # noqa: E731
    lo_b, hi_b = (100 * x for x in ref_c["bspline"]["change_ci"])
    lo_s, hi_s = (100 * x for x in ref_c["symplectic"]["change_ci"])
    lowest = atl["lowest_regular_elliptic_sidewise_n"]
    return f"""{_summary(cap)}* **Reproduces (§3–§5, Figs. 3–8)**: the 964:1 island (centre {isl['center_omega_n']:.4f} n, half-widths
  {isl['half_width_theta_rad']:.3f} rad and {isl['half_width_omega_n']:.3f} n against the paper's {_paper(ref, 'island964', 'half_width_theta_rad')} rad and {_paper(ref, 'island964', 'half_width_omega_n')} n), the sidewise chain of
  three κ:2 resonances, the σ–e stability boundary just above σ = 0.2, the switching
  resonance at {sw['omega_mean_n']:.2f} n ({sw['commensurability']}) and the jumping resonance ({jum['omega_high_n']:.5f} / {jum['omega_low_n']:.5f} n), the
  3D stability of 964:1 with Ω3 librating by {e3['omega3_libration_n']:.3f} n.
* **Does not reproduce (§2, the captures), and why**: the paper's {cap['n_trials']} walks, all captured
  (25 % within {_e(_paper(ref, 'captures', 'capture_orbits_q25'))} orbits, 50 % within {_e(_paper(ref, 'captures', 'capture_orbits_q50'))}, two thirds into regular states), are made by
  its interpolated map, at least at high spin.  Three maps walk the paper's protocol
  ({cap['n_trials']} trials × {_e(cap['max_orbits'])} orbits, its detector and seeds drawn alike), and the equation
  of motion judges their captures (captures notebook §6–8):
  - **the authors' own map**, ported from their notebook (`hy51lib.maps.load("published", HY51)`),
    captures {_pct(pub['fraction_captured'])} of its {pub['n_trials']} walks (q25 {_e(pub['capture_orbits_q25'])}, q50 {pq(pub)} orbits),
    {_pct(pub['low_end_fraction'])} of them in low-spin stalls at a few spins that repeat to four digits
    across unrelated walks; {arb['published']['regular']} of its first {arb['published']['n']} captures are *regular* under the
    equation of motion (GALI(2) above 1e-10 for {arb['published']['gali_orbits']} orbits; {arb['published']['ode_stays']} stay in their band
    for {_e(arb['published']['orbits'])} orbits forward), states no trajectory from the chaotic sea can reach, and
    continued on the map for {_e(cap['continue_orbits'])} more orbits only {_pct(pub['escaped_after_capture_fraction'])} of its captures leave
    their band: attractors of the interpolated map;
  - **the area-preserving map** (`kind="symplectic"`, det J = 1 to round-off above 800 n)
    declares {_pct(sym['fraction_captured'])} of its {sym['n_trials']} walks captured by {_e(sym['max_orbits'])} orbits (q25
    {_e(sym['capture_orbits_q25'])}, q50 {pq(sym)} orbits; {_pct(sym['regular_fraction'])} of the walks in states the
    classifier calls regular); {arb['symplectic']['n'] - arb['symplectic']['regular']} of its first {arb['symplectic']['n']} captures are *chaotic* under the
    equation of motion, and continued on the map {_pct(sym['escaped_after_capture_fraction'])} of its captures leave their
    band again.  Its quiet runs survive as P(τ ≥ t) ∝ t^-{cap['stickiness_exponent']:.2f} (95 % interval
    {cap['stickiness_exponent_ci'][0]:.2f}–{cap['stickiness_exponent_ci'][1]:.2f}) over runs of {cap['stickiness']['fit_span'][0]:.0e}–{cap['stickiness']['fit_span'][1]:.1e} orbits, the power law of
    stickiness in area-preserving maps (1.4–2 in the literature): sticky episodes of the
    chaotic sea, not traps;
  - **our B-spline map** lies between: {_pct(bsp['fraction_captured'])} captured (q50 {pq(bsp)} orbits), {arb['bspline']['regular']} of its
    first {arb['bspline']['n']} captures regular under the ODE, {_pct(bsp['escaped_after_capture_fraction'])} of its captures leave again;
    refining its grid twice in ω moves its fraction captured by 5e7 orbits from
    {_pct(ref_c['bspline']['table'])} to {_pct(ref_c['bspline']['fine'])} (paired 95 % interval of the change {lo_b:+.0f} to {hi_b:+.0f} points), while the
    area-preserving map's stays put ({_pct(ref_c['symplectic']['table'])} → {_pct(ref_c['symplectic']['fine'])}, {lo_s:+.0f} to {hi_s:+.0f} points).
    On the *published* nodes both our interpolants capture as the published map does
    ({_pct(ref_c['bspline']['published'])} and {_pct(ref_c['symplectic']['published'])} by 5e7, against its {_pct(pub['fraction_captured_by_5e7'])}): the published grid's 0.26 n step
    at the slow end, where dω has structure on 0.1 n scales, makes most of them.
  - {_low_spin(cap)}{_slow_end(R['ground_truth'], pub)}{_sea(R['ground_truth'], cap)}{_second_body(root)}
  What dominates the captures section: its stages took {_hours(sum(cs.values()))} of compute on a shared
  2-core 2.0 GHz Xeon (`compute_seconds` in `results/paper/captures.json`): the ODE arbiter
  of the area-preserving captures {_hours(cs['arbiter_symplectic'])} and of the B-spline ones {_hours(cs['arbiter_bspline'])}, the
  area-preserving ensemble ({_e(sym['orbits_simulated'])} map orbits at {sym['ns_per_orbit_core']:.0f} ns per orbit and core)
  {_hours(cs['ensemble_symplectic'])}, the refinement sequence {_hours(cs['refinement'])}.
* **Corrected readings**: the §3 island lies at 964 n (the text's "966.5 n" contradicts
  Fig. 3); the jumping resonance is commensurate on average: its two levels' mean is
  {jum['centre_commensurability']} to {abs(jum['mean_spin_offset_n']):.0e} n, a period-2 orbit around the {jum['centre_commensurability']} centre, which has
  {jum['centre_kind']} (trace {jum['centre_trace']:.2f}), not a "non-commensurate" spin; θ_ap of it is periodic
  (one frequency holds {_pct(jum['theta_ap_power_share'])} of its variance), not "random process-like".  The 3D
  escape in ≈ 200 orbits holds for a larger deviation of a spin rate, an offset of Ω3
  ({e3['escape_spin_rates_orbits']} orbits); the transverse rates alone never spin the body out (up to
  {e3['escape_rates_scale_max']:.0f}× the paper's), and tilts do ({e3['escape_tilts_orbits']} orbits).  No regular island from
  {atl['scan_range_n'][0]:.0f} n up to {lowest:.1f} n has a stable centre (the atlas), so the paper's lowest
  resonance end point, {lowest:.1f} n ({round(2 * lowest)}:2), is the lowest stable island there is.
"""


def write_glance(root=None, readme=None):
    """Replace the README's glance by ``render``, its table of computing times by
    ``render_timings`` and the floor of the captures' walks by ``render_walk_floor``;
    return the README's path."""
    root = Path(root) if root is not None else project_root()
    path = Path(readme) if readme is not None else root / "README.md"
    text = new = path.read_text(encoding="utf-8")
    for start, end, body in ((START, END, render), (TIMING_START, TIMING_END, render_timings),
                             (FLOOR_START, FLOOR_END, render_walk_floor)):
        pat = re.compile(re.escape(start) + r"\n.*?" + re.escape(end), re.S)
        if not pat.search(new):
            raise ValueError(f"{path.name} has no {start} … {end} block")
        new = pat.sub(lambda _, s=start, e=end, f=body: f"{s}\n{f(root)}{e}", new)
    if new != text:
        atomic_write_text(path, new)
    return path


#: The README's table of computing times, between these markers (``render_timings``).
TIMING_START, TIMING_END = "<!-- timing-table:start -->", "<!-- timing-table:end -->"
#: Each section's paper figure, in the table's order.
_FIGURES = (("switching", "Fig. 6"), ("jumping", "Fig. 7"), ("island964", "Fig. 3"),
            ("chain", "Fig. 4"), ("atlas", "—"), ("sigma_e", "Fig. 5"), ("euler3d", "Fig. 8"),
            ("captures", "Figs. 1–2"), ("ground_truth", "—"), ("eccentricity", "—"))


def _duration(s):
    if s is None:
        return "—"
    if s < 60:
        return f"{s:.0f} s"
    if s < 3600:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.1f} h"


def compute_time(doc):
    """The time of the computation behind a result and what it counts: (seconds, what).

    ``compute_seconds_total`` (the stages' wall times, whichever run did them), else
    ``compute_wall_seconds`` (this run's computation), else the core time of the walks
    (``task_seconds`` of the blocks that record it), else ``wall_seconds`` (the last
    notebook run, which reloads what is cached)."""
    if doc.get("compute_seconds_total") is not None:
        return float(doc["compute_seconds_total"]), "wall, all stages"
    if doc.get("compute_wall_seconds") is not None:
        return float(doc["compute_wall_seconds"]), "wall"
    tasks = [b["task_seconds"] for b in doc.values()
             if isinstance(b, dict) and b.get("task_seconds") is not None]
    if tasks:
        return float(sum(tasks)), "core time of the walks"
    if doc.get("wall_seconds") is not None:
        return float(doc["wall_seconds"]), "wall of the last run"
    return None, ""


def render_timings(root=None):
    """The README's table of computing times, from ``results/paper/*.json``."""
    root = Path(root) if root is not None else project_root()
    lines = ["Computed from the committed results (`make report`): the time of the computation "
             "behind each section's `results/paper/<section>.json` (`compute_time`: its "
             "stages' wall times where it records them, whichever run did them), and the "
             "machine of its last run (`_meta`). Runs on a shared machine are upper bounds.",
             "", "| section (notebook) | paper figure | computation | what it counts | "
             "machine | date |", "|---|---|---|---|---|---|"]
    total = 0.0
    for sec, fig in _FIGURES:
        doc = load_results(sec, "paper", root)
        if doc is None:
            lines.append(f"| `{sec}` | {fig} | not run | — | — | — |")
            continue
        t, what = compute_time(doc)
        total += t or 0.0
        m = doc.get("_meta", {})
        lines.append(f"| `{sec}` | {fig} | {_duration(t)} | {what} | {m.get('cores', '?')} "
                     f"cores, {m.get('cpu') or '?'} | {str(m.get('date', '—'))[:10]} |")
    lines += ["", f"In all {_duration(total)} of computation behind the committed results."]
    return "\n".join(lines) + "\n"


#: The README's floor of the captures' walks, between these markers (``render_walk_floor``).
FLOOR_START, FLOOR_END = "<!-- walk-floor:start -->", "<!-- walk-floor:end -->"


def _plural(n, word):
    return f"{n} {word}" + ("" if n == 1 else "s")


def render_walk_floor(root=None):
    """The time the captures' map walks take at their recorded speeds, from
    ``results/paper/captures.json``: each map block's (an entry with a ``kind``)
    ``orbits_simulated`` at its ``ns_per_orbit_core`` (the ensemble's CPU time over the
    orbits it walked itself), on the run's cores, with the machine's load average at the
    start and end of each ensemble where recorded.  A map without a recorded speed (a
    run resumed wholly from checkpoints) is named, and its orbits are left out of the
    time."""
    root = Path(root) if root is not None else project_root()
    cap = load_results("captures", "paper", root)
    blocks = {} if cap is None else {k: v for k, v in cap.items() if isinstance(v, dict)
                                     and "kind" in v and v.get("orbits_simulated") is not None}
    if not blocks:
        return "- The captures section has no paper run with map blocks yet.\n"
    cores = int(cap.get("_meta", {}).get("cores") or 1)
    timed = {k: b for k, b in blocks.items() if b.get("ns_per_orbit_core")}
    orbits = sum(b["orbits_simulated"] for b in blocks.values())
    spent = sum(b["orbits_simulated"] * b["ns_per_orbit_core"] * 1e-9 for b in timed.values())
    name = {k: map_name(k) for k in blocks}
    speeds = ", ".join(f"{name[k]} {b['ns_per_orbit_core']:.0f}" for k, b in timed.items())
    loads = ", ".join(
        f"{name[k]} " + (f"{b['load_average_1min'][0]:.1f} → {b['load_average_1min'][1]:.1f}"
                         if b.get("load_average_1min") else "none recorded")
        for k, b in timed.items())
    trials = sorted({(int(b["n_trials"]), float(b["max_orbits"])) for b in blocks.values()
                     if b.get("n_trials") is not None and b.get("max_orbits") is not None})
    per = " and ".join(f"{n} × {_e(m)}" for n, m in trials)
    text = (f"The captures section walks {_plural(len(blocks), 'map')}"
            + (f" through {per} orbits each" if per else "")
            + f". That came to {_e(orbits)} map orbits (the maps' `orbits_simulated` in "
            f"`results/paper/captures.json`: {', '.join(f'`{k}`' for k in blocks)})")
    if timed:
        text += (f", which is {_duration(spent / cores)} on {_plural(cores, 'core')} at the "
                 f"walkers' recorded speeds ({speeds} ns per orbit and core: each ensemble's "
                 f"CPU time over the orbits it walked itself, or over all its orbits where "
                 f"its cache predates that record; the machine's 1-min load "
                 f"average at its start and end: {loads})")
    untimed = [name[k] for k in blocks if k not in timed]
    if untimed:
        text += (f"; {', '.join(untimed)}: no speed recorded (walked wholly from "
                 f"checkpoints), not in that time")
    text += "."
    if "bspline" in timed:
        fast = orbits * timed["bspline"]["ns_per_orbit_core"] * 1e-9 / cores
        text += (f" It would still be {_duration(fast)} if every map ran at the B-spline "
                 f"walker's speed.")
    return textwrap.fill(text, width=90, initial_indent="- ", subsequent_indent="  ",
                         break_on_hyphens=False) + "\n"
