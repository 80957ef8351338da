"""``make verify``: did a rerun reproduce the committed run?  Key by key, by policy.

Every key of every result (``results/<mode>/<section>.json``, flattened to dotted paths,
list entries as ``key[i]``) gets its policy from one table, ``RULES`` (the first rule
whose section and key patterns match; the last rule makes every other key deterministic, the strictest policy, so that a
new key is compared exactly until it is given another):

``deterministic``
    must be identical (bit for bit: what a rerun on any machine with the lock's
    libraries reproduces);
``close``
    numerical results whose last bits depend on the CPU or on a library's rounding
    (a spline fit, an escape bisection on a sensitive orbit, a regular orbit followed
    for 10⁴–10⁶ steps): within the rule's tolerance, ``|a − b| ≤ atol + rtol·max(|a|,
    |b|)`` (strings, booleans and None still equal).  The tolerances of the direct
    integrations are measured: a CI-mode run with the kernels compiled for a generic
    x86-64 (``NUMBA_CPU_NAME=generic``), glibc's libm without its FMA and AVX2 paths
    and NumPy without its x86-64-v3 loops moved their regular-orbit results by at most
    3.1e-6 relative (a centre's trace, by finite differences of one orbit; an aphelion
    spread 8.8e-7) against this machine's (docs/physics.md, "Reproducible across
    machines");
``statistical``
    a statistic of a chaotic ensemble (a fraction, a quantile, an exponent), which a
    one-ulp difference anywhere redraws.  Both runs are draws, so the question is
    whether they are compatible, not whether one lies in the other's interval (two
    draws of one ensemble fall outside each other's 95 % interval far more often than
    5 %): a fraction over the trials the rule names is compared by Fisher's exact test
    of the two runs' counts; any other statistic by the normal approximation of its two
    ``<key>_ci`` (standard error: the interval's width / 3.92).  The p-values of all
    statistical keys of one ``verify`` are corrected for their number (Holm), at a
    family-wise level ``ALPHA`` = 0.01.  Where the two runs give no such yardstick the
    key is ``undetermined`` (listed, not failed): a fraction of nothing (no capture to
    take it of), an interval of one point, a bootstrap over fewer than ``MIN_UNITS``
    walks.  A rerun's value against a committed one-sided interval (a quantile that may
    lie beyond the horizon) must lie inside it; a null fraction of a positive number of
    trials, or a null against a proper interval, differs;
``sample``
    a draw of a chaotic ensemble that carries no interval (an extreme, a per-capture
    list, the example trial): listed, never compared (its statistics are);
``interval``
    an interval itself (``*_ci``), the yardstick of its statistic;
``timing`` and ``provenance``
    wall and CPU times, speeds, load; ``_meta``: ignored.

``verify(rerun, reference)`` returns the rows and a summary; the command prints a
table of every compared key that is not identical, the summary line, and exits 1 when
anything differs.
"""
from __future__ import annotations

import argparse
import fnmatch
import json
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Rule", "RULES", "flatten", "policy_of", "verify", "main"]

DETERMINISTIC, CLOSE, STATISTICAL, SAMPLE, INTERVAL, TIMING, PROVENANCE = (
    "deterministic", "close", "statistical", "sample", "interval", "timing", "provenance")

#: Family-wise level of the statistical comparisons of one ``verify`` (Holm).
ALPHA = 0.01
#: Fewest resampled units (walks) for a bootstrap interval to be a yardstick.  Measured:
#: CI mode's survival exponent over 4 walks gave 2.60 (2.56-2.63) and 1.41 (0.71-1.52)
#: on two code paths, intervals that do not cover a redraw.
MIN_UNITS = 20
#: Sections of direct integrations of regular orbits (and of the searches on them):
#: every number ``close`` at ``DIRECT_RTOL``, 30x the largest relative move measured on
#: a foreign code path (module notes).
DIRECT = ("switching", "jumping", "explore", "island964", "chain", "euler3d", "atlas",
          "eccentricity", "sigma_e")
DIRECT_RTOL = 1e-4


@dataclass(frozen=True)
class Rule:
    """Keys of ``section`` (glob) matching ``key`` (glob on the dotted path, list
    indices written ``#``) get ``policy``.  ``rtol``: the tolerance of ``close``;
    ``trials``: for a ``statistical`` fraction, the dotted key of its number of trials
    (``{parent}``: the key's parent, e.g. ``bspline.``; ``a*b``: the product of two
    keys); ``atol``: the absolute tolerance of ``close``; ``units``: for a statistic
    with a bootstrap interval, the dotted key of the number of units it resamples (its
    walks): below ``MIN_UNITS`` in either run the interval is no yardstick."""

    section: str
    key: str
    policy: str
    rtol: float = 0.0
    trials: str | None = None
    atol: float = 0.0
    units: str | None = None


_T = ("*seconds*", "*ms_per_orbit*", "*ns_per_orbit*", "*speedup*", "*cost_ratio*",
      "*load_average*", "workers", "grid_resumed_batches", "notebook_seconds")

#: The policy of every key (module notes); the first matching rule decides.  Keys are
#: matched with list indices written ``#`` (``convergence.#.rms_n``).
RULES = (
    [Rule("*", "_meta*", PROVENANCE)]
    + [Rule("*", k, TIMING) for k in _T]
    + [Rule("*", "*_ci", INTERVAL), Rule("*", "*_ci.#", INTERVAL)]
    # the body is an input, recorded: exactly as given
    + [Rule("*", "body.*", DETERMINISTIC)]
    # ---- captures (§2): chaotic ensembles of fast maps and the ODE's verdicts on them
    + [Rule("captures", "verdict_rule", DETERMINISTIC)]
    # the share of the orbits of a few ODE walks spent below 2 n: a draw, no interval
    + [Rule("captures", "direct_low_end_*fraction*", SAMPLE)]
    + [Rule("captures", k, STATISTICAL, trials="ode_walks.n_walks") for k in (
        "ode_walks.survival.*.declared_fraction",)]
    + [Rule("captures", k, SAMPLE) for k in (
        "ode_walks.survival.*", "ode_walks.logrank.*", "ode_walks.p_value.*")]
    + [Rule("captures", k, SAMPLE) for k in (
        "end_states.*", "example_*", "*omega_min*", "*omega_max*", "*lowest_regular_*",
        "*highest_regular_*", "*low_end_state_n", "*escaped_after_capture_by_kind*",
        "orbits_simulated", "orbits_simulated_*", "*.orbits_simulated", "ode_arbiter.*", "convergence.#.capture_q*",
        "convergence_fraction_captured_range", "convergence_capture_vs_area_error_spearman",
        "verdict*", "refinement_converged.*.converged", "refinement.#.max_orbits_run",
        "refinement.#.reused", "stickiness.runs", "stickiness.censored_runs",
        "stickiness.fit_span", "stickiness.fit_points", "stickiness.per_quiet.#.declared_q50",
        "stickiness.per_quiet.#.stay_q50", "stickiness.per_quiet.#.fraction_left_again",
        "stickiness.ensemble_checked", "refinement_converged.*.change",
        "stickiness.ensemble_mismatches")]
    + [Rule("captures", k, STATISTICAL, trials=t) for k, t in (
        # fractions of the regular captures and of all captures
        ("regular_kappa1_fraction", "regular_fraction*n_trials"),
        ("regular_aligned_fraction", "regular_fraction*n_trials"),
        ("*.regular_kappa1_fraction", "{parent}regular_fraction*{parent}n_trials"),
        ("*.regular_aligned_fraction", "{parent}regular_fraction*{parent}n_trials"),
        # (a map's keys first: a leading * matches the dots of "bspline." too)
        ("*.*_of_captured", "{parent}fraction_captured*{parent}n_trials"),
        ("*_of_captured", "fraction_captured*n_trials"),
        ("*.escaped_after_capture_fraction", "{parent}fraction_captured*{parent}n_trials"),
        ("escaped_after_capture_fraction", "fraction_captured*n_trials"),
        # the ODE's look at every capture, and at the named ones
        ("ode_*_fraction", "fraction_captured*n_trials"),
        ("ode_confirmed_fraction_of_named",
         "named_fraction_of_captured*fraction_captured*n_trials"),
        ("convergence.#.*fraction*", "_meta.parameters.convergence_trials"),
        ("refinement.#.*fraction*", "{parent}n_trials"),
        ("refinement_converged.*", "_meta.parameters.refinement_trials"),
        ("stickiness.per_quiet.#.fraction_declared", "stickiness.n_walks"),
        # a map's own first: "*_fraction" would match "halforbit.regular_fraction" too
        ("*.fraction_*", "{parent}n_trials"), ("*.*_fraction", "{parent}n_trials"),
        ("*.*_fraction_*", "{parent}n_trials"),
        ("fraction_*", "n_trials"), ("*_fraction", "n_trials"), ("*_fraction_*", "n_trials"))]
    + [Rule("captures", k, STATISTICAL) for k in (
        "capture_orbits_q*", "regular_capture_orbits_*", "*.capture_orbits_q*",
        "*.regular_capture_orbits_*", "refinement.#.capture_orbits_q*")]
    + [Rule("captures", "stickiness_exponent", STATISTICAL, units="stickiness.n_walks")]
    + [Rule("captures", k, CLOSE, rtol=1e-6) for k in (
        "table_*", "convergence.#.rms*", "refinement.#.rms*", "direct_low_end_*")]
    # det J - 1 of a map by finite differences of its step, near their rounding floor:
    # 1 % above 1e-9 (the area-preserving map's 5e-12 moved by 1.5 % of itself), and the
    # half-orbit map's, whose steps are integrations (rms 4.4e-6 in the bulk moved by
    # 0.2 %, its signed mean of 1e-8 changed sign), above 1e-7
    + [Rule("captures", "halforbit.*area_error*", CLOSE, rtol=1e-2, atol=1e-7)]
    + [Rule("captures", "*area_error*", CLOSE, rtol=1e-2, atol=1e-9)]
    # ---- the 3D escape searches bisect on sensitive orbits (1e-7 relative across CPUs)
    # ... but past the orbit where a start leaves 964:1 its extremes are a chaotic draw
    + [Rule("euler3d", "escape_search.families.*.max_*", SAMPLE)]
    + [Rule("euler3d", "escape_*", CLOSE, rtol=1e-5)]
    # ---- the atlas's cross-check reads the captures' end states
    + [Rule("atlas", "captures_*", SAMPLE)]
    # ---- the ODE's own walks are chaotic too: their fractions of walks are statistics,
    # the rest (ranges, crossings, shares of orbits) samples
    + [Rule("ground_truth", k, STATISTICAL, trials="{parent}n_walks") for k in (
        "*.walks_*", "*.other_side_fraction")]
    + [Rule("ground_truth", k, SAMPLE) for k in ("*_crosses", "*.agrees")]
    + [Rule("ground_truth", k, SAMPLE) for k in (
        "*omega_*", "*.retrograde_fraction", "*.zero_crossings*", "*.declared_*")]
    # ---- the eccentricity study's walks (chaotic); its scans and islands are direct
    # integrations (deterministic)
    + [Rule("eccentricity", "rows.#.exponent", STATISTICAL, units="n_walks")]
    + [Rule("eccentricity", "rows.#.per_quiet.#.fraction_declared", STATISTICAL,
            trials="n_walks")]
    + [Rule("eccentricity", k, SAMPLE) for k in (
        "rows.#.omega_*", "rows.#.left_table", "rows.#.runs", "rows.#.fit_span",
        "rows.#.per_quiet.#.fraction_left_again")]
    # ---- the sigma-e map: grid points near the sharp boundary are sticky orbits whose
    # verdict a rounding flips; the share of stable points is the statistic, the
    # boundary's per-row and per-column values are its draws
    + [Rule("sigma_e", "stable_fraction", STATISTICAL, trials="grid_shape[0]*grid_shape[1]")]
    + [Rule("sigma_e", k, SAMPLE) for k in ("boundary", "boundary_*")]
    + [Rule(s, "*", CLOSE, rtol=DIRECT_RTOL) for s in DIRECT]
    + [Rule("*", "*", DETERMINISTIC)]
)


def flatten(doc, prefix=""):
    """``{dotted key: value}`` of a result: dicts open into ``a.b``, lists of dicts into
    ``a[i].b``; other lists are values."""
    out = {}
    if isinstance(doc, dict):
        for k, v in doc.items():
            out.update(flatten(v, f"{prefix}{k}" if not prefix else f"{prefix}.{k}"))
    elif isinstance(doc, list) and doc and all(isinstance(x, dict) for x in doc):
        for i, v in enumerate(doc):
            out.update(flatten(v, f"{prefix}[{i}]"))
    else:
        out[prefix] = doc
    return out


def policy_of(section, key):
    """The first rule of ``RULES`` that matches (its policy is ``rule.policy``)."""
    pat = _pattern_key(key)
    for r in RULES:
        if fnmatch.fnmatchcase(section, r.section) and fnmatch.fnmatchcase(pat, r.key):
            return r
    raise AssertionError("the last rule matches every key")


def _pattern_key(key):
    """``a[3].b`` -> ``a.#.b`` (rules name list entries with ``#``)."""
    return re.sub(r"\[\d+\]", ".#", key)


def _parent(key):
    return key.rsplit(".", 1)[0] + "." if "." in key else ""


def _clopper_pearson(k, n, level=0.95):
    from scipy.stats import beta
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return [lo, hi]


def _trials(rule, key, flat):
    """The number of trials of a fraction (``rule.trials`` resolved in ``flat``), or
    None."""
    if rule.trials is None:
        return None
    n = 1.0
    for part in (q.strip() for q in rule.trials.replace("{parent}", _parent(key)).split("*")):
        m = re.fullmatch(r"(.+)\[(\d+)\]", part)
        v = flat.get(m.group(1)) if m else flat.get(part)
        if m and isinstance(v, list) and int(m.group(2)) < len(v):
            v = v[int(m.group(2))]
        if not _number(v):
            return None
        n *= v
    if n < 0 or abs(n - round(n)) > 1e-6 * max(abs(n), 1.0):
        return None                     # no whole number of trials: a wrong rule
    return int(round(n))


def counts_of(rule, key, flat):
    """``(k, n)``: a fraction's count and trials, or None when the rule names no trials
    or the fraction is no whole count of them (a wrong denominator in ``RULES``:
    ``test_every_fraction_is_a_count_of_its_trials``)."""
    x, n = flat.get(key), _trials(rule, key, flat)
    if (not n or not _number(x) or not 0 <= x <= 1
            or abs(x * n - round(x * n)) > 1e-6 * max(n, 1)):
        return None
    return int(round(x * n)), n


def _number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _interval(rule, key, ref):
    """The committed interval of a statistical key: its ``_ci`` or, for a fraction, the
    Clopper–Pearson interval over ``rule.trials`` trials; None when there is none."""
    ci = ref.get(key + "_ci")
    if isinstance(ci, list) and len(ci) == 2:
        return ci
    c = counts_of(rule, key, ref)
    return None if c is None else _clopper_pearson(*c)


def _p_value(rule, key, ours, ref):
    """The p-value of "both runs draw ``key`` from one ensemble" (module notes), or None
    when the two runs carry no yardstick for it (then the committed interval decides)."""
    from scipy.stats import fisher_exact, norm
    x, y = ours.get(key), ref.get(key)
    if not (_number(x) and _number(y)):
        return None
    if not (math.isfinite(x) and math.isfinite(y)):
        return 1.0 if repr(x) == repr(y) else 0.0   # a NaN or inf where there was none
    c1, c2 = counts_of(rule, key, ours), counts_of(rule, key, ref)
    if c1 is not None and c2 is not None:
        (k1, n1), (k2, n2) = c1, c2
        return float(fisher_exact([[k1, n1 - k1], [k2, n2 - k2]])[1])
    if _few_units(rule, ours, ref):
        return None
    ses = []
    for d in (ours, ref):
        ci = _yardstick(d.get(key + "_ci"))
        if ci is None:
            return None
        ses.append((ci[1] - ci[0]) / (2 * norm.ppf(0.975)))
    return float(2 * norm.sf(abs(x - y) / math.hypot(*ses)))


def _undetermined(rule, key, ours, ref):
    """True when the two runs give no yardstick for a statistical key: a fraction of
    nothing (no capture to take it of) in either run, or a statistic that one run has
    no value for (no regular capture for its q90, too few quiet runs for a fit) while
    the other's interval measures nothing either (``_yardstick``).  Whether such samples
    exist is a count, compared as a fraction of its own.  A fraction of a positive
    number of trials that is null, or a null against a proper interval, differs."""
    if rule.trials is not None and 0 in (_trials(rule, key, ours), _trials(rule, key, ref)):
        return True
    if _few_units(rule, ours, ref):
        return True
    x, y = ours.get(key), ref.get(key)
    if rule.trials is not None:
        return False
    if (x is None) == (y is None):
        # both estimated: undetermined when the committed interval has no width (a
        # one-sided interval, a quantile beyond the horizon, still bounds it)
        ci = ref.get(key + "_ci")
        return not (isinstance(ci, list) and len(ci) == 2 and None in ci) and \
            _yardstick(ci) is None and _yardstick(ours.get(key + "_ci")) is None
    other = ref if x is None else ours
    return _yardstick(other.get(key + "_ci")) is None


def _few_units(rule, ours, ref):
    """True when either run's bootstrap resampled fewer than ``MIN_UNITS`` units."""
    if rule.units is None:
        return False
    n = [d.get(rule.units) for d in (ours, ref)]
    return any(not _number(k) or k < MIN_UNITS for k in n)


def _yardstick(ci):
    """``ci`` if it is a finite interval of positive width, else None (an interval of
    one point, from a fit of too few runs, or one open at an end measures nothing)."""
    if not (isinstance(ci, list) and len(ci) == 2 and all(_number(c) for c in ci)):
        return None
    if not all(math.isfinite(c) for c in ci) or not ci[1] - ci[0] > 1e-12 * max(map(abs, ci)):
        return None
    return ci


def _inside(x, ci):
    lo, hi = ci
    return (lo is None or x >= lo - 1e-12 * abs(lo)) and (hi is None or x <= hi + 1e-12 * abs(hi))


def _close(a, b, rtol, atol=0.0):
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y, rtol, atol) for x, y in zip(a, b))
    if isinstance(a, int) and isinstance(b, int):
        return a == b                   # a count or a setting: exactly
    if _number(a) and _number(b):
        return (abs(a - b) <= atol + rtol * max(abs(a), abs(b))
                or (math.isnan(a) and math.isnan(b)))
    return a == b


def _tolerance(rule):
    return f"within {rule.rtol:g}" + (f" + {rule.atol:g}" if rule.atol else "")


def compare(section, ours, ref):
    """Rows ``(key, policy, status, ours, reference, interval)`` of one section.

    A statistical key that differs gets the status ``p = <its p-value>`` here; ``verify``
    turns it into ``compatible`` or ``differs`` over all sections at once (Holm)."""
    a, b = flatten(ours), flatten(ref)
    rows = []
    for key in sorted(set(a) | set(b)):
        rule = policy_of(section, key)
        x, y = a.get(key), b.get(key)
        if rule.policy in (TIMING, PROVENANCE, INTERVAL):
            rows.append((key, rule.policy, "ignored", x, y, None))
            continue
        if (key not in a or key not in b) and rule.policy != SAMPLE:
            rows.append((key, rule.policy, "differs", x, y, None))
            continue
        if x == y:
            rows.append((key, rule.policy, "identical", x, y, None))
        elif rule.policy == SAMPLE:
            rows.append((key, rule.policy, "not compared", x, y, None))
        elif rule.policy == CLOSE and _close(x, y, rule.rtol, rule.atol):
            rows.append((key, rule.policy, _tolerance(rule), x, y, None))
        elif rule.policy == STATISTICAL:
            ci = _interval(rule, key, b)
            p = _p_value(rule, key, a, b)
            if p is not None:
                rows.append((key, rule.policy, p, x, y, ci))
                continue
            if _undetermined(rule, key, a, b):
                rows.append((key, rule.policy, "undetermined", x, y, ci))
                continue
            ok = ci is not None and _number(x) and _inside(x, ci)
            rows.append((key, rule.policy, "within interval" if ok else "differs", x, y, ci))
        else:
            rows.append((key, rule.policy, "differs", x, y, None))
    return rows


def verify(rerun, reference, sections=None):
    """Compare every section's JSON in the folder ``rerun`` with ``reference``.

    Returns
    -------
    (rows, summary)
        ``rows``: ``(section, key, policy, status, ours, reference, interval)``;
        ``summary``: ``{status: count}`` (a section missing on one side counts as one
        ``differs``).
    """
    rerun, reference = Path(rerun), Path(reference)
    names = sorted({f.stem for d in (rerun, reference) for f in d.glob("*.json")})
    if sections:
        names = [s for s in names if s in sections]
    rows = []
    for s in names:
        fa, fb = rerun / f"{s}.json", reference / f"{s}.json"
        if not (fa.exists() and fb.exists()):
            rows.append((s, "<section>", "-", "differs", fa.exists(), fb.exists(), None))
            continue
        rows += [(s, *r) for r in compare(s, json.loads(fa.read_text()),
                                          json.loads(fb.read_text()))]
    rows = _holm(rows)
    summary = {}
    for r in rows:
        summary[r[3]] = summary.get(r[3], 0) + 1
    return rows, summary


def _holm(rows, alpha=None):
    """Statistical rows with a p-value become ``compatible`` or ``differs`` by Holm's
    step-down correction over every statistical hypothesis compared (identical ones
    count with p = 1, each its own).  A statistic written twice (the captures' headline
    keys repeat the B-spline map's) is one hypothesis: rows of one section that moved,
    with the same name (its last part) and the same two values, count once."""
    alpha = ALPHA if alpha is None else alpha

    def hypothesis(r):
        if not isinstance(r[3], float):
            return (r[0], r[1])
        return (r[0], re.sub(r"\[\d+\]", "", r[1]).rsplit(".", 1)[-1],
                json.dumps(r[4]), json.dumps(r[5]))

    stat = [r for r in rows if r[2] == STATISTICAL and r[3] != "not compared"]
    m = len({hypothesis(r) for r in stat})
    p_of = {}
    for r in rows:
        if isinstance(r[3], float):
            p_of[hypothesis(r)] = min(r[3], p_of.get(hypothesis(r), 1.0))
    status, rejecting = {}, True
    for rank, (p, h) in enumerate(sorted((p, h) for h, p in p_of.items())):
        rejecting = rejecting and p <= alpha / (m - rank)
        status[h] = ("differs" if rejecting else "compatible", p)
    out = []
    for r in rows:
        if isinstance(r[3], float):
            st, p = status[hypothesis(r)]
            r = (*r[:3], st, r[4], r[5], ("p", p))
        out.append(r)
    return out


def _short(v, width=28):
    t = json.dumps(v) if not isinstance(v, str) else v
    return t if len(t) <= width else t[:width - 1] + "…"


def main(argv=None):
    from ..run.paths import project_root
    root = project_root()
    ap = argparse.ArgumentParser(prog="python -m hy51lib.publish.verify", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rerun", nargs="?", default=str(root / "results" / "paper"),
                    help="folder of the rerun's JSON results (default results/paper)")
    ap.add_argument("--reference", default=None,
                    help="folder of the committed results (default: the rerun folder as "
                         "committed, read from git HEAD)")
    ap.add_argument("--all", action="store_true", help="list identical keys too")
    args = ap.parse_args(argv)
    ref = args.reference
    tmp = None
    if ref is None:
        import subprocess
        import tempfile
        rel = Path(args.rerun).resolve().relative_to(root)
        tmp = tempfile.TemporaryDirectory()
        listing = subprocess.run(["git", "ls-tree", "--name-only", "HEAD", f"{rel}/"], cwd=root,
                                 capture_output=True, text=True, check=True).stdout.split()
        for f in listing:
            if f.endswith(".json"):
                blob = subprocess.run(["git", "show", f"HEAD:{f}"], cwd=root,
                                      capture_output=True, text=True, check=True).stdout
                (Path(tmp.name) / Path(f).name).write_text(blob)
        ref = tmp.name
    rows, summary = verify(args.rerun, ref)
    shown = [r for r in rows if args.all or r[3] not in ("identical", "ignored")]
    if shown:
        print(f"{'section':<10} {'key':<52} {'policy':<13} {'status':<16} ours / committed")
        for s, key, pol, status, x, y, ci in shown:
            extra = ("" if ci is None else f"  p = {ci[1]:.2g}" if ci[0] == "p"
                     else f"  interval {_short(ci, 30)}")
            print(f"{s:<10} {key:<52} {pol:<13} {status:<16} {_short(x)} / {_short(y)}{extra}")
    order = ("identical", "compatible", "within interval", "ignored", "not compared",
             "undetermined", "differs")
    parts = [f"{summary[k]} {k}" for k in order if k in summary]
    parts += [f"{v} {k}" for k, v in sorted(summary.items()) if k not in order]
    print(f"verify {args.rerun} against {'the committed run' if tmp else ref}: "
          + ", ".join(parts))
    if tmp is not None:
        tmp.cleanup()
    return 1 if summary.get("differs") else 0


if __name__ == "__main__":
    sys.exit(main())
