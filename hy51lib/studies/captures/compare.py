"""The fast maps compared (§2): the same protocol on every map, and the ODE's verdict.

``other_maps`` walks the maps of ``map_kinds`` (the area-preserving map fitted to our
table, the authors' published map) exactly as the main ensemble (seeds, detector, census,
continued walks); ``map_block`` is the statistics block of any map's ensemble;
``ode_arbiter`` asks the equation of motion about every map's captures (``arbiter``),
``sticky`` measures how long the area-preserving map's quiet runs last
(``stickiness``); ``verdict`` writes the one-sentence answer from those numbers.
"""
from __future__ import annotations

import math

from ...maps import load as load_map
from ...maps import symplectic
from . import arbiter, stickiness
from .stats import captured_by, statistics
from .table import area_error, ranges
from .walks import census, example_walk, onsets, permanence, regular_states, run_walks, \
    walker_ns_per_orbit

__all__ = ["map_block", "other_maps", "ode_arbiter", "sticky", "verdict"]

#: Keys of ``statistics`` left out of a map's block (the per-capture lists).
_BLOCK_SKIP = ("end_states",)


def map_block(m, walks, rows, p, n_trials, max_orbits, escape=None):
    """The statistics block of one map's ensemble.

    Parameters
    ----------
    m : fast map
    walks, rows : the ensemble (``walks.run_walks``) and its census
    p : Params
        The bootstrap's resamples.
    n_trials, max_orbits : int
        The ensemble's trials and orbits per trial.
    escape : dict of ndarray, optional
        ``walks.permanence`` of these walks.

    Returns
    -------
    dict
        ``kind``, ``n_trials``, ``max_orbits``, ``statistics``'s keys but the end
        states, ``fraction_captured_by_5e7``, the map's area errors (``area_error_rms`` /
        ``_mean`` at high spin, ``_bulk`` in the chaotic bulk; dimensionless),
        ``orbits_simulated``, ``ensemble_seconds`` and its walker's ``ns_per_orbit_core``.
    """
    st = statistics(walks, rows, escape=escape, n_bootstrap=p.bootstrap)
    out = {"kind": m.kind, "n_trials": n_trials, "max_orbits": float(max_orbits)}
    out.update({k: v for k, v in st.items() if k not in _BLOCK_SKIP})
    out["fraction_captured_by_5e7"] = float(
        captured_by(walks, n_trials, min(50_000_000, max_orbits)).mean())
    # a map not periodic in φ (the published one) has no derivative across φ = 0 ≡ π
    margin = 1e-4 if m.kind == "published" else 0.0
    rg = ranges(p.body())
    out["area_error_rms"], out["area_error_mean"] = area_error(m, rg.area, phi_margin=margin)
    out["area_error_rms_bulk"], out["area_error_mean_bulk"] = area_error(
        m, rg.area_bulk, phi_margin=margin)
    out["orbits_simulated"] = float(walks["n_orbits"].sum())
    out["ensemble_seconds"] = float(walks["seconds"])
    out["ns_per_orbit_core"] = walker_ns_per_orbit(walks)
    return out


def other_maps(table, body, p, run, maps=None):
    """The ensembles of the other fast maps (``map_kinds``), walked like the main one
    (memoised as ``captures-<kind>``).

    Parameters
    ----------
    table : maps.bspline.Table
        The main (B-spline) table; the area-preserving map is fitted to it.
    body : Body
    p : Params
    run : Run
    maps : dict, optional
        ``{kind: map}`` to use instead of building them (tests).

    Returns
    -------
    dict
        ``{kind: {"map", "walks", "rows", "escape", "block", "example",
        "regular_states", "regular_order"}}``: ``escape`` its captures continued
        (``walks.permanence``), ``block`` (``map_block``), ``example`` that map's walk
        for Fig. 1 (``walks.example_walk``), the regular states (n) and their q those of
        Fig. 2.
    """
    out = {}
    for kind in p.map_kinds:
        if maps is not None and kind in maps:
            m = maps[kind]
        elif kind == "symplectic":
            m = symplectic.build(table)
        else:
            m = load_map(kind, body, p.mode, n_workers=run.n_workers, executor=run.executor)
        n, orbits = p.trials(kind)
        w = run_walks(m, n, orbits, p, run, name=f"captures-{kind}")
        rows = census(w, p.classify_theta_concentration, p.low_end_max_n)
        states, order = regular_states(rows)
        # its captures continued as the main ensemble's are: do they leave again?
        esc = permanence(m, w, p, run)
        out[kind] = {"map": m, "walks": w, "rows": rows, "escape": esc,
                     "block": map_block(m, w, rows, p, n, orbits, escape=esc),
                     "example": example_walk(m, w, rows, onsets(w, rows)[1]),
                     "regular_states": states, "regular_order": order}
    return out


def ode_arbiter(ensembles, body, p, run):
    """``arbiter.arbiter`` on the captures of every map: ``{kind: verdict}``.

    ``ensembles``: ``{kind: {"map": fast map, "walks": its ensemble}}``."""
    return {kind: arbiter.arbiter(
        d["map"], d["walks"], body, n_captures=p.arbiter_captures,
        ode_orbits=p.arbiter_ode_orbits, gali_orbits=p.arbiter_gali_orbits,
        map_orbits=p.arbiter_map_orbits, band_n=p.band_n, run=run)
        for kind, d in ensembles.items()}


def sticky(others, p, run):
    """``stickiness.stickiness`` on the area-preserving map's ensemble (None when
    ``map_kinds`` leaves that map out), checked against it where the detector and orbits
    coincide."""
    if "symplectic" not in others:
        return None
    d = others["symplectic"]
    return stickiness.stickiness(
        d["map"], d["walks"], n_walks=p.stickiness_trials, n_orbits=p.stickiness_orbits,
        detector=p.detector(), quiets=p.stickiness_quiets,
        fit_range=p.stickiness_fit_range, n_bootstrap=p.bootstrap,
        ensemble_quiet=p.quiet_orbits, ensemble_orbits=p.symplectic_max_orbits, run=run)


def verdict(blocks, arbiter_counts, stick=None, quiet=None, refined=None, rows=None,
            continued=None):
    """The one-sentence answer, written from the numbers (no number is typed in).

    The claim made depends on the evidence: a map whose captures the ODE finds mostly
    regular (on invariant curves no trajectory from the chaotic sea can reach) made
    them; captures the ODE finds chaotic and leaving the band are sticky episodes.
    ``stick`` (``sticky``'s result) adds the survival exponent of the area-preserving
    map's quiet runs and whether the walks its detector (threshold ``quiet``) declares
    captured leave again; ``refined`` (``grids.converged``) and ``rows`` (its rows) how
    the fraction captured moves from our grid to the grid twice as fine in ω, and what
    the published nodes do under our interpolants; ``continued`` (orbits) how many of
    each map's captures leave their band when the map goes on that long (its block's
    ``escaped_after_capture_fraction``)."""
    parts = []
    for kind, a in arbiter_counts.items():
        n = a["n"]
        b = blocks.get(kind, {})
        if not n:
            parts.append(f"the {kind} map captured none of its "
                         f"{b.get('n_trials', 0)} walks")
            continue
        share = a["regular"] / n
        what = ("map-made (regular under the ODE, unreachable from the chaotic sea)"
                if share > 0.5 else "sticky episodes of the chaotic sea (chaotic under the ODE)")
        esc = b.get("escaped_after_capture_fraction")
        again = ("" if continued is None or esc is None else
                 f", and continued on the map for {continued:.0e} orbits "
                 f"{100 * esc:.0f} % of its captures leave their band")
        parts.append(f"{a['regular']} of {n} captures of the {kind} map "
                     f"({100 * b.get('fraction_captured', 0):.0f} % of its walks captured) "
                     f"are regular under the ODE and {a['leaves_forward']} leave their band "
                     f"within {a['orbits']} orbits{again}: {what}")
    if stick is not None and math.isfinite(stick["exponent"]):
        pq = next((x for x in stick["per_quiet"] if x["quiet"] == quiet), None)
        text = (f"on the area-preserving map quiet runs survive as t^-{stick['exponent']:.2f} "
                f"(95 % interval {stick['exponent_ci'][0]:.2f}-{stick['exponent_ci'][1]:.2f}, "
                f"runs of {stick['fit_span'][0]:.2g}-{stick['fit_span'][1]:.2g} orbits)")
        if pq is not None and pq["fraction_left_again"] is not None:
            k = round(pq["fraction_declared"] * stick["n_walks"])
            text += (f", and of its {k} walks declared captured within {stick['orbits']:.0e} "
                     f"orbits {100 * pq['fraction_left_again']:.0f} % leave the band again")
        parts.append(text)
    names = {"bspline": "B-spline", "symplectic": "area-preserving"}
    by = {(r["grid"], r["kind"]): r for r in rows or ()}
    cut = next(iter(by.values()))["cut_orbits"] if by else 0.0
    moves = [f"from {100 * d['table']:.0f} % to {100 * d['fine']:.0f} % on the "
             f"{names.get(k, k)} map (paired 95 % interval of the change "
             f"{100 * d['change_ci'][0]:+.0f} to {100 * d['change_ci'][1]:+.0f} points: "
             f"{'converged' if d['converged'] else 'not converged'})"
             for k, d in (refined or {}).items() if d.get("converged") is not None]
    if moves:
        parts.append(f"refining our grid twice in ω changes the fraction captured by "
                     f"{cut:.0e} orbits " + " and ".join(moves))
    pub = [(k, by[("published", k)]) for k in names if ("published", k) in by]
    if pub:
        text = "on the published nodes our interpolants capture " + " and ".join(
            f"{100 * r['fraction_captured']:.0f} % ({names[k]}; "
            f"{100 * r['low_end_fraction']:.0f} % low-end stalls)" for k, r in pub)
        ours = [by[("table", k)]["fraction_captured"] for k, _ in pub if ("table", k) in by]
        if ours and min(r["fraction_captured"] for _, r in pub) > 2 * max(ours):
            text += (f" against at most {100 * max(ours):.0f} % on ours: the published grid, "
                     "not its FITPACK interpolant, makes most of the published map's captures")
        parts.append(text)
    return "; ".join(parts) + "."
