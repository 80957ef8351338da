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
    (a spline fit, an escape bisection on a sensitive orbit): within the rule's
    relative tolerance;
``statistical``
    a statistic of a chaotic ensemble (a fraction, a quantile, an exponent), which a
    one-ulp difference anywhere redraws: it must lie inside the committed run's 95 %
    interval — its ``<key>_ci`` (bootstrap or Clopper–Pearson, as the study computed
    it), or, for a fraction without one, the Clopper–Pearson interval of the committed
    fraction over the trials the rule names;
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
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Rule", "RULES", "flatten", "policy_of", "verify", "main"]

DETERMINISTIC, CLOSE, STATISTICAL, SAMPLE, INTERVAL, TIMING, PROVENANCE = (
    "deterministic", "close", "statistical", "sample", "interval", "timing", "provenance")


@dataclass(frozen=True)
class Rule:
    """Keys of ``section`` (glob) matching ``key`` (glob on the dotted path, list
    indices written ``#``) get ``policy``.  ``rtol``: the tolerance of ``close``;
    ``trials``: for a ``statistical`` fraction without ``_ci``, the dotted key of its
    number of trials (``{parent}``: the key's parent, e.g. ``bspline.``)."""

    section: str
    key: str
    policy: str
    rtol: float = 0.0
    trials: str | None = None


_T = ("*seconds*", "*ms_per_orbit*", "*ns_per_orbit*", "*speedup*", "*cost_ratio*",
      "load_average*", "workers", "grid_resumed_batches", "notebook_seconds")

#: The policy of every key (module notes); the first matching rule decides.  Keys are
#: matched with list indices written ``#`` (``convergence.#.rms_n``).
RULES = (
    [Rule("*", "_meta*", PROVENANCE)]
    + [Rule("*", k, TIMING) for k in _T]
    + [Rule("*", "*_ci", INTERVAL), Rule("*", "*_ci.#", INTERVAL)]
    # ---- captures (§2): chaotic ensembles of fast maps and the ODE's verdicts on them
    + [Rule("captures", "verdict_rule", DETERMINISTIC)]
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
        "stickiness.ensemble_checked",
        "stickiness.ensemble_mismatches")]
    + [Rule("captures", k, STATISTICAL, trials=t) for k, t in (
        ("convergence.#.*fraction*", "_meta.parameters.convergence_trials"),
        ("refinement.#.*fraction*", "{parent}n_trials"),
        ("refinement_converged.*", "_meta.parameters.refinement_trials"),
        ("stickiness.per_quiet.#.fraction_declared", "stickiness.n_walks"),
        ("fraction_*", "n_trials"), ("*_fraction", "n_trials"), ("*_fraction_*", "n_trials"),
        ("*.fraction_*", "{parent}n_trials"), ("*.*_fraction", "{parent}n_trials"),
        ("*.*_fraction_*", "{parent}n_trials"))]
    + [Rule("captures", k, STATISTICAL) for k in (
        "capture_orbits_q*", "regular_capture_orbits_*", "*.capture_orbits_q*",
        "*.regular_capture_orbits_*", "stickiness_exponent", "refinement.#.capture_orbits_q*")]
    + [Rule("captures", k, CLOSE, rtol=1e-6) for k in (
        "table_*", "*area_error*", "convergence.#.rms*", "refinement.#.rms*",
        "direct_low_end_*")]
    # ---- the 3D escape searches bisect on sensitive orbits (1e-7 relative across CPUs)
    + [Rule("euler3d", "escape_*", CLOSE, rtol=1e-5)]
    # ---- the atlas's cross-check reads the captures' end states
    + [Rule("atlas", "captures_*", SAMPLE)]
    # ---- the ODE's own walks are chaotic too: their fractions of walks are statistics,
    # the rest (ranges, crossings, shares of orbits) samples
    + [Rule("ground_truth", "*.walks_*", STATISTICAL, trials="{parent}n_walks")]
    + [Rule("ground_truth", k, SAMPLE) for k in (
        "*.omega_*", "*.retrograde_fraction", "*.zero_crossings*", "*.declared_*")]
    # ---- the eccentricity study's walks (chaotic); its scans and islands are direct
    # integrations (deterministic)
    + [Rule("eccentricity", "rows.#.exponent", STATISTICAL)]
    + [Rule("eccentricity", "rows.#.per_quiet.#.fraction_declared", STATISTICAL,
            trials="n_walks")]
    + [Rule("eccentricity", k, SAMPLE) for k in (
        "rows.#.omega_*", "rows.#.left_table", "rows.#.runs", "rows.#.fit_span",
        "rows.#.per_quiet.#.fraction_left_again")]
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
    import re
    return re.sub(r"\[\d+\]", ".#", key)


def _parent(key):
    return key.rsplit(".", 1)[0] + "." if "." in key else ""


def _clopper_pearson(k, n, level=0.95):
    from scipy.stats import beta
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return [lo, hi]


def _interval(rule, key, ref):
    """The committed interval of a statistical key: its ``_ci`` or, for a fraction, the
    Clopper–Pearson interval over ``rule.trials`` trials; None when there is none."""
    ci = ref.get(key + "_ci")
    if isinstance(ci, list) and len(ci) == 2:
        return ci
    if rule.trials is not None and isinstance(ref.get(key), (int, float)):
        n = ref.get(rule.trials.replace("{parent}", _parent(key)))
        if isinstance(n, (int, float)) and n >= 1:
            n = int(n)
            return _clopper_pearson(int(round(ref[key] * n)), n)
    return None


def _inside(x, ci):
    lo, hi = ci
    return (lo is None or x >= lo - 1e-12 * abs(lo)) and (hi is None or x <= hi + 1e-12 * abs(hi))


def _close(a, b, rtol):
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y, rtol) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return abs(a - b) <= rtol * max(abs(a), abs(b)) or (math.isnan(a) and math.isnan(b))
    return a == b


def compare(section, ours, ref):
    """Rows ``(key, policy, status, ours, reference, interval)`` of one section."""
    a, b = flatten(ours), flatten(ref)
    rows = []
    for key in sorted(set(a) | set(b)):
        rule = policy_of(section, key)
        x, y = a.get(key), b.get(key)
        if rule.policy in (TIMING, PROVENANCE, INTERVAL):
            rows.append((key, rule.policy, "ignored", x, y, None))
            continue
        if key not in a or key not in b:
            rows.append((key, rule.policy, "differs", x, y, None))
            continue
        if x == y:
            rows.append((key, rule.policy, "identical", x, y, None))
        elif rule.policy == SAMPLE:
            rows.append((key, rule.policy, "not compared", x, y, None))
        elif rule.policy == CLOSE and _close(x, y, rule.rtol):
            rows.append((key, rule.policy, f"within {rule.rtol:g}", x, y, None))
        elif rule.policy == STATISTICAL:
            ci = _interval(rule, key, b)
            ok = (ci is not None and isinstance(x, (int, float)) and not isinstance(x, bool)
                  and _inside(x, ci))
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
    summary = {}
    for r in rows:
        summary[r[3]] = summary.get(r[3], 0) + 1
    return rows, summary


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
            extra = "" if ci is None else f"  interval {_short(ci, 30)}"
            print(f"{s:<10} {key:<52} {pol:<13} {status:<16} {_short(x)} / {_short(y)}{extra}")
    order = ("identical", "within interval", "ignored", "not compared", "differs")
    parts = [f"{summary[k]} {k}" for k in order if k in summary]
    parts += [f"{v} {k}" for k, v in sorted(summary.items()) if k not in order]
    print(f"verify {args.rerun} against {'the committed run' if tmp else ref}: "
          + ", ".join(parts))
    if tmp is not None:
        tmp.cleanup()
    return 1 if summary.get("differs") else 0


if __name__ == "__main__":
    sys.exit(main())
