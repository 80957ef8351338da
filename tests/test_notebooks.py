"""The notebooks: each section has one, each runs in CI mode and finds the paper's science,
each is thin (narrative, parameters, one call into its study, plots), and each rejects a
bad parameter before it computes or writes anything."""
import importlib
import json
import math
import shutil

import pytest
import yaml

from hy51lib.publish import pipeline
from hy51lib.run import paths

ROOT = paths.project_root()
NOTEBOOK_DIR = ROOT / "notebooks"

# The keys each section's results must carry (the issues' lists).
REQUIRED = {
    "switching": ["omega_mean_n", "omega_spread_n", "theta_aphelion", "theta_perihelion",
                  "commensurability", "kind"],
    "jumping": ["omega_high_n", "omega_low_n", "theta_aphelion_mean", "theta_aphelion_spread",
                "offset_from_commensurability_n", "kind", "theta_ap_period_orbits",
                "theta_ap_power_share"],
    "island964": ["center_omega_n", "half_width_theta_rad", "half_width_omega_n",
                  "bisection_tolerance", "escape_kick_n_per_orbit", "kind"],
    "chain": ["centers_n", "commensurabilities", "half_widths_omega_n", "half_widths_theta_rad"],
    "atlas": ["n_islands", "n_regular", "n_switching", "n_jumping", "scan_step_n",
              "captures_on_catalogue_fraction"],
    "sigma_e": ["grid_shape", "sigma_range", "e_range", "sigma_crit_at_body_e", "body_stable",
                "transition_width_sigma", "boundary"],
    "euler3d": ["n_orbits", "omega3_libration_n", "pitch_libration_rad", "stable",
                "escape_scale_factor", "escape_orbits", "escape_search", "ms_per_orbit",
                "escape_paper_escapes", "escape_omega3_escapes"],
    "captures": ["n_trials", "max_orbits", "fraction_captured", "capture_orbits_q25",
                 "capture_orbits_q50", "capture_orbits_q90", "regular_fraction",
                 "lowest_regular_state_n", "omega_min_n", "omega_max_n",
                 "ode_confirmed_fraction", "table_rms_error_n", "wall_seconds", "bspline",
                 "symplectic", "published", "halforbit", "ode_arbiter", "verdict", "verdict_rule",
                 "ode_walks", "stickiness_exponent",
                 "stickiness_exponent_ci", "stickiness", "refinement", "refinement_converged"],
    "explore": ["label", "kind", "commensurability", "omega_spread_n"],
    "ground_truth": ["zero", "sea", "body"],
    "eccentricity": ["rows", "n_walks", "n_orbits", "body"],
}


# ------------------------------------------------- what each section must find (CI mode)

def _switching(doc):
    # Even on CI's short run the classifier must find the paper's kind on its own.
    assert doc["kind"] == "switching" and doc["commensurability"] == "4169:4"
    assert doc["omega_spread_n"] < 0.01
    assert sorted(round(t / (math.pi / 4)) for t in doc["theta_aphelion"]) == [1, 3]


def _jumping(doc):
    assert doc["kind"] == "jumping" and doc["orientation"] == "sidewise"
    assert doc["omega_high_n"] - doc["omega_low_n"] > 0.1
    assert doc["omega_low_n"] < 958.5 < doc["omega_high_n"]
    # one frequency of theta_ap dominates (the periodic modulation the paper missed)
    assert 2.0 <= doc["theta_ap_period_orbits"] <= 3.0 and doc["theta_ap_power_share"] > 0.5


def _island964(doc):
    assert doc["kind"] == "regular aligned" and doc["commensurability"] == "964:1"
    assert abs(doc["center_omega_n"] - 964.0) < 0.01 and doc["center_elliptic"]
    assert 0.05 < doc["half_width_omega_n"] < 0.5 and 0.05 < doc["half_width_theta_rad"] < 0.5
    # a kick per orbit below the island's half-width in omega already removes the body
    assert 0 < doc["escape_kick_n_per_orbit"] < doc["half_width_omega_n"]


def _chain(doc):
    assert doc["n_resonances"] == 3 and doc["all_sidewise"]
    assert doc["commensurabilities"] == ["1927:2", "1929:2", "1931:2"]
    centres = doc["centers_n"]
    assert all(abs(b - a - 1.0) < 0.01 for a, b in zip(centres, centres[1:]))
    assert all(0 < w < 0.5 for w in doc["half_widths_omega_n"])


def _atlas(doc):
    assert doc["n_islands"] >= 1
    assert doc["n_regular"] + doc["n_switching"] + doc["n_jumping"] == doc["n_islands"]
    assert 0.0 <= doc["captures_on_catalogue_fraction"] <= 1.0
    lo, hi = doc["scan_range_n"]
    assert lo - 0.5 <= doc["lowest_regular_aligned_n"] <= hi + 0.5     # centres refined off the scan grid


def _sigma_e(doc):
    # HY51 (sigma = 0.2) is stable and the boundary lies just above it
    assert doc["body_stable"] and 0.2 < doc["sigma_crit_at_body_e"] < 0.3
    lo, hi = doc["sigma_crit_bracket"]
    assert lo <= doc["sigma_crit_at_body_e"] <= hi and hi - lo < 0.01
    assert 0.0 < doc["stable_fraction"] < 1.0


def _euler3d(doc):
    assert doc["stable"] and doc["omega3_libration_n"] < 0.1 and doc["pitch_libration_rad"] < 0.1


def _captures(doc):
    parts = doc["fraction_captured"] + doc["fraction_left_table"] + doc["fraction_max_orbits"]
    assert parts == pytest.approx(1.0)
    assert 0.0 <= doc["regular_fraction"] <= doc["fraction_captured"] + 1e-12
    assert doc["omega_max_n"] < 1200 and doc["table_rms_error_high_n"] < 1e-3
    # every kind of map walked with its block of statistics, and the ODE's counts on it
    for kind in ("bspline", "symplectic", "published"):
        b, a = doc[kind], doc["ode_arbiter"][kind]
        assert b["fraction_captured"] + b["fraction_left_table"] + b["fraction_max_orbits"] == \
            pytest.approx(1.0)
        assert a["ode_stays"] + a["leaves_forward"] == a["n"] and a["regular"] <= a["n"]
    assert doc["bspline"]["fraction_captured"] == doc["fraction_captured"]
    assert doc["symplectic"]["area_error_rms"] < 1e-6 < doc["bspline"]["area_error_rms"]
    # the verdict is data, a label per map by the stated rule; the ODE walked with no map
    assert set(doc["verdict"]) == set(doc["ode_arbiter"]) and doc["verdict_rule"]
    assert all(v["label"] in ("map-made", "sticky", "mixed", "undetermined")
               for v in doc["verdict"].values())
    ow = doc["ode_walks"]
    assert set(ow["survival"]) == {"ode", *doc["ode_arbiter"]} and set(ow["p_value"]) == \
        set(doc["ode_arbiter"])
    assert ow["total_orbits"] == ow["n_walks"] * ow["orbits_per_walk"]
    # (det J of a map by central differences of its evaluation: for the half-orbit map
    # the error of its implicit solves over the step, ~1e-6, not an area change)
    assert doc["halforbit"]["area_error_rms_bulk"] < 1e-4 < doc["bspline"]["area_error_rms_bulk"]
    # the stickiness walks are the ensemble's own, bit for bit, and a longer quiet
    # threshold never declares more captures
    st = doc["stickiness"]
    assert st["ensemble_checked"] >= 1 and st["ensemble_mismatches"] == 0
    fr = [q["fraction_declared"] for q in st["per_quiet"]]
    assert fr == sorted(fr, reverse=True) and st["runs"] > 0


def _explore(doc):
    assert doc["kind"] == "regular" and doc["commensurability"] == "964:1"


def _ground_truth(doc):
    z, s = doc["zero"], doc["sea"]
    p = doc["_meta"]["parameters"]
    assert z["n_walks"] == p["zero_walks"] and z["orbits"] == p["zero_walks"] * p["zero_orbits"]
    assert z["omega_min_n"] <= p["zero_range"][1] and z["omega_max_n"] >= p["zero_range"][0]
    assert 0.0 <= z["retrograde_fraction"] <= 1.0
    assert s["n_walks"] == p["sea_walks"] and doc["body"]["e"] == p["e"]


def _eccentricity(doc):
    p = doc["_meta"]["parameters"]
    rows = doc["rows"]
    assert [r["e"] for r in rows] == p["e_values"] and doc["n_walks"] == p["n_walks"]
    for r in rows:
        lo, hi = r["table_range_n"]
        # the walks start in the sea and stay in their table; the sea's top lies inside it
        # (2006 HY51's measured grid ends at -30 or -100 n, above its retrograde sea,
        # which walks from prograde starts do not reach: ground_truth)
        assert r["sea_scan_n"][0] < 0 < r["sea_scan_n"][1] <= hi
        assert r["starts_n"][0] == 0.0 and r["starts_n"][1] < r["sea_scan_n"][1]
        assert lo <= r["omega_min_n"] <= r["omega_max_n"] <= hi and r["left_table"] == 0
        fr = [q["fraction_declared"] for q in r["per_quiet"]]
        assert fr == sorted(fr, reverse=True)         # a longer threshold declares less
    # a more eccentric orbit kicks harder: the sea reaches higher spins
    tops = [r["sea_scan_n"][1] for r in sorted(rows, key=lambda r: r["e"])]
    assert tops == sorted(tops)


CHECKS = {"switching": _switching, "jumping": _jumping, "island964": _island964,
          "chain": _chain, "atlas": _atlas, "sigma_e": _sigma_e, "euler3d": _euler3d,
          "captures": _captures, "explore": _explore, "ground_truth": _ground_truth,
          "eccentricity": _eccentricity}


# ------------------------------------------------------------------------------ tests

def test_every_section_has_a_notebook_a_study_and_checks():
    notebooks = {p.stem for p in NOTEBOOK_DIR.glob("*.py")}
    assert notebooks == set(pipeline.NOTEBOOKS), "a notebook the pipeline does not run"
    for s in pipeline.NOTEBOOKS:
        study = importlib.import_module(f"hy51lib.studies.{s}")
        assert callable(study.compute) and callable(study.validate), s
        assert (ROOT / "tests" / "studies" / f"test_study_{s}.py").exists(), s
        assert s in yaml.safe_load((NOTEBOOK_DIR / "ci.yaml").read_text()), \
            f"{s} has no CI parameters"
        assert s in REQUIRED and s in CHECKS, s


@pytest.mark.parametrize("section", pipeline.NOTEBOOKS)
def test_the_parameters_cell_is_the_studys_defaults(section):
    # The cell is what a reader edits and what -p overrides; DEFAULTS is what compute()
    # takes: the same names and the same values, the body's among them.
    study = importlib.import_module(f"hy51lib.studies.{section}")
    cell = pipeline.notebook_parameters(section)
    assert cell == study.DEFAULTS
    assert set(pipeline.parameter_names(section)) == set(study.DEFAULTS)
    assert {"name", "e", "period_days", "a_au"} <= set(cell)
    assert ("moments" in cell) != ("sigma" in cell)


@pytest.mark.parametrize("section", pipeline.NOTEBOOKS)
def test_every_section_refuses_a_bad_body_before_computing(section):
    study = importlib.import_module(f"hy51lib.studies.{section}")
    for name, value in (("e", 1.0), ("period_days", -1.0), ("name", ""), ("a_au", 0.0)):
        with pytest.raises(ValueError, match=name):
            study.validate({name: value})
    with pytest.raises(ValueError, match="eccentricity"):
        study.validate({"eccentricity": 0.9})


def _code_lines(path):
    """Lines of code in the code cells of a jupytext percent notebook (no blanks, no
    comments, not the ``parameters`` cell, which is data)."""
    n, in_code = 0, False
    for line in path.read_text().splitlines():
        if line.startswith("# %%"):
            in_code = "[markdown]" not in line and "parameters" not in line
            continue
        s = line.strip()
        if in_code and s and not s.startswith("#"):
            n += 1
    return n


@pytest.mark.parametrize("section", pipeline.NOTEBOOKS)
def test_notebook_is_thin(section):
    # narrative, parameters, one call into the study, plots, save
    src = (NOTEBOOK_DIR / f"{section}.py").read_text()
    assert _code_lines(NOTEBOOK_DIR / f"{section}.py") <= 165
    assert "study.validate(" in src or f"{section}.validate(" in src
    assert src.count(".compute(") == 1 or section == "explore"
    assert "/work/" not in src and "..".__add__("/shared") not in src


@pytest.mark.parametrize("section", pipeline.NOTEBOOKS)
def test_no_cell_rebinds_a_parameter(section):
    # a parameter is the run's input, read by every later cell: a loop variable of the
    # same name (sigma_e's `for name, key in ...`) silently relabelled the body as
    # "ratio to plain Taylor" in the legends below it
    import ast

    import jupytext
    params = set(pipeline.parameter_names(section))
    nb = jupytext.read(NOTEBOOK_DIR / f"{section}.py")
    later = [c.source for c in nb.cells if c.cell_type == "code"
             and "parameters" not in c.metadata.get("tags", [])]
    bound = []
    for src in later:
        tree = ast.parse("\n".join(l for l in src.splitlines() if not l.startswith(("%", "!"))))
        scoped = {id(n) for c in ast.walk(tree)
                  if isinstance(c, (ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp,
                                    ast.FunctionDef, ast.Lambda))
                  for n in ast.walk(c) if n is not c}
        bound += [n.id for n in ast.walk(tree) if isinstance(n, ast.Name)
                  and isinstance(n.ctx, ast.Store) and n.id in params and id(n) not in scoped]
    assert not bound, f"notebooks/{section}.py rebinds its parameters {sorted(set(bound))}"


@pytest.mark.notebook
@pytest.mark.parametrize("section", pipeline.NOTEBOOKS)
def test_notebook_runs_in_ci_mode(section):
    out = pipeline.execute(section, "ci", root=ROOT)
    assert out.exists()
    doc = json.loads((ROOT / "results" / "ci" / f"{section}.json").read_text())
    assert doc["mode"] == "ci"
    missing = [k for k in REQUIRED[section] + ["body"] if k not in doc]
    assert not missing, f"{section}.json lacks {missing}"
    # the result records the body it was computed for: the notebook's
    cell = pipeline.notebook_parameters(section)
    assert doc["body"]["name"] == cell["name"] and doc["body"]["e"] == cell["e"]
    assert doc["body"]["period"] == cell["period_days"]
    figs = list((ROOT / "results" / "ci" / "figures").glob(f"{section}-*.png"))
    assert figs, f"no figure written by {section}"
    CHECKS[section](doc)
    # output hygiene: no absolute paths of this machine, no frozen progress bars, no reprs
    text = out.read_text()
    assert str(ROOT) not in text and "/tmp/" not in text
    streams = "".join(str(o.get("text", "")) for c in json.loads(text)["cells"]
                      for o in c.get("outputs", []))
    assert "\r" not in streams and "it/s]" not in streams, "a progress bar in the outputs"
    # a figure is shown as an image (its text/plain fallback rides along); what must not
    # appear is a repr standing alone as a cell's result
    cells = json.loads(text)["cells"]
    lone = [str(o.get("data", {}).get("text/plain", "")) + str(o.get("text", ""))
            for c in cells for o in c.get("outputs", []) if "image/png" not in o.get("data", {})]
    for bad in ("<Figure size", "PosixPath(", "np.float64(", "<matplotlib."):
        assert not any(bad in s for s in lone), f"{section}: {bad} in an output"
    # every figure the notebook saves is also shown in it (the book and GitHub show these)
    n_images = sum("image/png" in o.get("data", {}) for c in cells for o in c.get("outputs", []))
    assert n_images >= 1, f"{section} shows no figure"


#: One wrong parameter per notebook (type or range), and the name the error must carry.
BAD = {"switching": ("n_orbits", 2.5), "jumping": ("n_orbits", -5), "island964": ("n_trials", -5),
       "chain": ("n_orbits", "many"), "atlas": ("scan_step", 0.0), "sigma_e": ("n_sigma", 1.5),
       "euler3d": ("n_orbits", 0.5), "captures": ("n_trials", -5), "explore": ("sigma", 1.5),
       "ground_truth": ("zero_range", [5.0, -5.0]), "eccentricity": ("e_values", [0.2])}


@pytest.mark.notebook
@pytest.mark.parametrize("section", pipeline.NOTEBOOKS)
def test_bad_parameter_stops_before_anything_is_written(section, tmp_path, monkeypatch):
    # A copy of the project's notebooks in an empty root: after the failed run nothing
    # may exist there but the executed (failed) notebook itself.
    shutil.copytree(NOTEBOOK_DIR, tmp_path / "notebooks")
    shutil.copytree(ROOT / "reference", tmp_path / "reference")
    monkeypatch.setenv("HY51_ROOT", str(tmp_path))
    name, value = BAD[section]
    with pytest.raises(Exception) as exc:
        pipeline.execute(section, "ci", extra={name: value}, root=tmp_path)
    assert "ValueError" in str(exc.value) and name in str(exc.value)
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")
                     if p.is_file() and not p.is_relative_to(tmp_path / "notebooks")
                     and not p.is_relative_to(tmp_path / "reference")
                     and p.suffix != ".ipynb")
    assert not written, f"{section} wrote {written} before validating"
    assert not (tmp_path / ".cache").exists() or not any((tmp_path / ".cache").rglob("*.*"))


def test_code_line_counter(tmp_path):
    # The counter behind test_notebook_is_thin, on a known text.
    p = tmp_path / "sample.py"
    p.write_text("# %% [markdown]\n# text\nx = 1\n# %% tags=[\"parameters\"]\nn = 5\n"
                 "# %%\n# comment\n\nx = 1\ny = 2\n# %%\nz = 3\n")
    assert _code_lines(p) == 3


@pytest.mark.notebook
def test_another_body_end_to_end_in_ci_mode():
    # 3200 Phaethon through the pipeline: the sections that apply to it, in folders of
    # its own, on a table and starts derived from it; the paper's CI results untouched.
    from hy51lib.maps import grid
    from hy51lib.run import outputs
    paper_ci = {p: p.stat().st_mtime_ns for p in (ROOT / "results" / "ci").glob("*.json")}
    # the captures on fewer and shorter walks than CI's own (this test's time)
    short = ["-p", "n_trials=16", "-p", "max_orbits=2000000", "-p", "continue_orbits=200000",
             "-p", "convergence_max_orbits=2000000", "-p", "symplectic_max_orbits=2000000",
             "-p", "stickiness_orbits=1000000", "-p", "refinement_max_orbits=1000000"]
    assert pipeline.main(["run", "--mode", "ci", "--body", "phaethon", "captures", *short]) == 0
    assert pipeline.main(["run", "--mode", "ci", "--body", "phaethon", "ground_truth",
                          "explore", "atlas", "sigma_e"]) == 0
    assert paper_ci == {p: p.stat().st_mtime_ns for p in paper_ci}
    sea = grid.spin_range(outputs.bodies(ROOT)["phaethon"]["body"])
    docs = {s: json.loads((ROOT / "results" / "phaethon" / "ci" / f"{s}.json").read_text())
            for s in ("captures", "ground_truth", "explore", "atlas", "sigma_e")}
    for s, doc in docs.items():
        assert doc["body"]["name"] == "3200 Phaethon" and doc["body"]["e"] == 0.89, s
    cap = docs["captures"]
    lo, hi = cap["_meta"]["parameters"]["omega0_range"]
    assert lo == 0.0 and sea.sea_max * 0.8 < hi < sea.sea_max       # starts in its sea
    bands = cap["_meta"]["parameters"]["table_grid"]["bands"]
    assert bands[0][0] <= sea.omega_min and bands[-1][1] >= sea.omega_max
    # the walks stay between the invariant curves above and below the sea, inside the table
    assert cap["fraction_left_table"] == 0.0 and cap["omega_max_n"] < bands[-1][1]
    assert "published" not in cap and "symplectic" in cap
    assert docs["ground_truth"]["omega0_range_n"] == [lo, hi]
    # the atlas near the top of its own sea, the sigma-e map of its own resonance there
    from hy51lib.studies import atlas, sigma_e
    a_lo, a_hi = docs["atlas"]["scan_range_n"]
    assert a_lo == pytest.approx(atlas.AUTO_RANGE[0] * sea.sea_max, abs=0.1)
    assert a_hi == pytest.approx(atlas.AUTO_RANGE[1] * sea.sea_max, abs=0.1)
    w0 = docs["sigma_e"]["omega0_n"]
    assert a_lo <= w0 <= a_hi and w0 == round(w0)              # a p:1 resonance of its own
    assert docs["sigma_e"]["e_range"] == pytest.approx(
        [0.89 + sigma_e.AUTO_E_OFFSETS[0], 0.89 + sigma_e.AUTO_E_OFFSETS[1]])
    figs = list((ROOT / "results" / "phaethon" / "ci" / "figures").glob("captures-*.png"))
    assert figs


@pytest.mark.notebook
def test_a_paper_section_takes_another_eccentricity():
    # The switching and jumping notebooks on 2006 HY51 at e = 0.98 (the body of
    # reference/bodies.yaml of that name and elements): computed for that body, recorded
    # with it, in its own folder; the paper's CI results untouched.  At this eccentricity
    # the paper's starts need not lie on a resonance, and the notebooks must still run.
    paper_ci = {p: p.stat().st_mtime_ns for p in (ROOT / "results" / "ci").glob("*.json")}
    body = ["-p", "e=0.98", "-p", "name=2006 HY51 at e = 0.98"]
    assert pipeline.main(["run", "--mode", "ci", "switching", "jumping", *body]) == 0
    assert paper_ci == {p: p.stat().st_mtime_ns for p in paper_ci}
    for s in ("switching", "jumping"):
        doc = json.loads((ROOT / "results" / "hy51-e098" / "ci" / f"{s}.json").read_text())
        assert doc["body"]["e"] == 0.98 and doc["body"]["name"] == "2006 HY51 at e = 0.98", s
        assert doc["_meta"]["parameters"]["e"] == 0.98 and doc["n_orbits"] == 40, s
