"""The §2 verdict in words, rendered from the data of ``captures.json``.

The study states the verdict as data (``studies.captures.compare.verdict``: per map its
counts, intervals and a label from a stated rule) and the ODE's own walks
(``ode_walks``); this module writes the prose from them, so no sentence can say more
than its numbers:

* ``summary``: at most three sentences, the quotable answer (the captures notebook's
  first output, the README's glance, the book's landing page);
* ``render``: one sentence per map, then the stickiness, the refinement and the
  published nodes.

A results file written before the verdict was data (its ``verdict`` a string) renders
as that string, and has no summary.
"""
from __future__ import annotations

import math

__all__ = ["NAMES", "map_name", "summary", "render", "map_sentence"]

#: How the text names each map kind.
NAMES = {"bspline": "B-spline map", "symplectic": "area-preserving map",
         "published": "authors' map", "halforbit": "half-orbit map"}


def map_name(kind):
    """How the text names a map kind (``NAMES``; another kind: "<kind> map")."""
    return NAMES.get(kind, f"{kind} map")


def _pct(x):
    return "n/a" if x is None else f"{100 * x:.0f} %"


def _is_data(R):
    return isinstance(R.get("verdict"), dict)


def map_sentence(kind, v, split_n=None):
    """One map's entry of the verdict (``compare.verdict``) as a sentence."""
    name = map_name(kind)
    if not v["n"]:
        return f"The {name} captured none of its walks."
    side = ""
    if v.get("n_high") is not None and split_n is not None:
        side = f" ({v['n_high']} above and {v['n_low']} below {split_n:g} n)"
    lo, hi = v["regular_ci"]
    text = (f"The {name}: {v['regular']} of the {v['n']} captures examined{side} are "
            f"regular under the ODE (95 % interval {_pct(lo)}–{_pct(hi)}), so its "
            f"captures are {v['label']}")
    if v.get("entries"):
        text += (f"; of the {v['entries']} entries into an island located on its walks, "
                 f"{_pct(v['entry_map_error_fraction'])} are steps the ODE does not make "
                 f"({_pct(v['entry_map_error_fraction_long'])} by the longer indicator)")
    if v.get("left_again") is not None:
        text += f"; {_pct(v['left_again'])} of its captures leave their band again on the map"
    return text + "."


def _stickiness(R):
    st, g = R.get("stickiness"), R.get("stickiness_exponent")
    if st is None or g is None or not math.isfinite(g):
        return ""
    lo, hi = R["stickiness_exponent_ci"]
    text = (f"On the area-preserving map quiet runs survive as t^-{g:.2f} (95 % interval "
            f"{lo:.2f}–{hi:.2f}, runs of {st['fit_span'][0]:.2g}–{st['fit_span'][1]:.2g} orbits)")
    q = (R.get("ode_walks") or {}).get("quiet",
                                      R.get("_meta", {}).get("parameters", {}).get("quiet_orbits"))
    pq = next((x for x in st["per_quiet"] if x["quiet"] == q), None)
    if pq is not None and pq.get("fraction_left_again") is not None:
        k = round(pq["fraction_declared"] * st["n_walks"])
        text += (f"; of its {k} walks declared captured within {st['orbits']:.0e} orbits "
                 f"{_pct(pq['fraction_left_again'])} leave the band again")
    return text + "."


def _refinement(R):
    names = {"bspline": "B-spline", "symplectic": "area-preserving"}
    by = {(r["grid"], r["kind"]): r for r in R.get("refinement") or ()}
    out = []
    moves = [f"from {_pct(d['table'])} to {_pct(d['fine'])} on the {names.get(k, k)} map "
             f"(paired 95 % interval of the change {100 * d['change_ci'][0]:+.0f} to "
             f"{100 * d['change_ci'][1]:+.0f} points: "
             f"{'converged' if d['converged'] else 'not converged'})"
             for k, d in (R.get("refinement_converged") or {}).items()
             if d.get("converged") is not None]
    if moves:
        cut = next(iter(by.values()))["cut_orbits"] if by else 0.0
        out.append(f"Refining our grid twice in ω changes the fraction captured by {cut:.0e} "
                   f"orbits " + " and ".join(moves) + ".")
    pub = [(k, by[("published", k)]) for k in names if ("published", k) in by]
    if pub:
        text = "On the published nodes our interpolants capture " + " and ".join(
            f"{_pct(r['fraction_captured'])} ({names[k]}; {_pct(r['low_end_fraction'])} "
            f"low-end stalls)" for k, r in pub)
        ours = [by[("table", k)]["fraction_captured"] for k, _ in pub if ("table", k) in by]
        if ours and min(r["fraction_captured"] for _, r in pub) > 2 * max(ours):
            text += (f" against at most {_pct(max(ours))} on ours: the published grid, not "
                     "its FITPACK interpolant, makes most of the published map's captures")
        out.append(text + ".")
    return " ".join(out)


def render(R):
    """The whole verdict of a ``captures.json`` (its dict ``R``) in words."""
    if not _is_data(R):
        return str(R.get("verdict", ""))
    split = R.get("ode_arbiter", {}).get("bspline", {}).get("split_n")
    parts = [map_sentence(k, v, split) for k, v in R["verdict"].items()]
    parts += [_stickiness(R), _refinement(R)]
    return " ".join(p for p in parts if p)


def summary(R):
    """The quotable answer of §2 in at most three sentences, or None (a results file
    without the verdict as data, or without the ODE's own walks).

    The rule of the last sentence: the conclusion that no walk from the chaotic sea
    enters an island is drawn only when the ODE's walks have no quiet run the detector
    would keep (none declared captured, or every declared one left again) and every
    map's label is ``map-made`` or ``sticky``; otherwise the sentence names the maps the
    evidence does not settle.
    """
    ow = R.get("ode_walks")
    if not _is_data(R) or not ow:
        return None
    ode = ow["survival"]["ode"]
    dec, left = ode["declared_fraction"], ode["declared_left_fraction"]
    walks = (f"{ow['n_walks']} walks of {ow['orbits_per_walk']:.2g} orbits from the paper's "
             f"starts, {ow['total_orbits']:.2g} in all")
    if dec == 0:
        s1 = (f"Walked with no map at all, the equation of motion ({walks}) is never "
              f"declared captured by the paper's detector.")
    else:
        s1 = (f"Walked with no map at all, the equation of motion ({walks}) is declared "
              f"captured in {_pct(dec)} of the walks, and {_pct(left)} of those leave the "
              f"band again.")
    v = R["verdict"]
    made = [NAMES.get(k, k) for k, x in v.items() if x["label"] == "map-made"]
    sticky = [NAMES.get(k, k) for k, x in v.items() if x["label"] == "sticky"]
    open_ = [f"{NAMES.get(k, k)} ({x['label']})" for k, x in v.items()
             if x["label"] not in ("map-made", "sticky")]
    bits = []
    if made:
        bits.append(f"the captures of the {', '.join(made)} are made by the map (most "
                    f"captured states are regular under the ODE, where no exact trajectory "
                    f"from the chaotic sea can go)")
    if sticky:
        bits.append(f"those of the {', '.join(sticky)} are sticky episodes of the chaotic "
                    f"sea that end")
    s2 = "Of the fast maps, " + "; ".join(bits) + "." if bits else ""
    if not open_ and (dec == 0 or left == 1.0):
        s3 = ("So in the conservative planar model the paper's captures are either temporary "
              "sticking or made by a map that does not preserve area: the islands of Figs. "
              "3–7 are real, and reaching them from the chaotic sea takes dissipation "
              "(tides or YORP).")
    else:
        what = ", ".join(open_) if open_ else "the equation of motion's own quiet runs"
        s3 = f"The evidence does not yet settle: {what}."
    return " ".join(s for s in (s1, s2, s3) if s)
