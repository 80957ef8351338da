"""The notebook pipeline: parameters checked before anything runs, runs side by side safe."""
import json
import os
import subprocess
import sys
import textwrap
import time

import pytest

from hy51lib.publish import pipeline

DEMO = textwrap.dedent('''\
    # ---
    # jupyter:
    #   jupytext:
    #     formats: py:percent
    #     text_representation:
    #       extension: .py
    #       format_name: percent
    #   kernelspec:
    #     display_name: Python 3
    #     language: python
    #     name: python3
    # ---

    # %% tags=["parameters"]
    mode = "paper"
    pause = 1.0

    # %%
    import os, time
    t0 = time.time()
    time.sleep(pause)
    with open("runs.log", "a") as fh:
        fh.write(f"{os.getpid()} {t0} {time.time()}\\n")
    ''')


#: The demo stands in for a section of that name in a project root of its own.
NAME = "switching"


@pytest.fixture
def root(tmp_path):
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "notebooks" / f"{NAME}.py").write_text(DEMO)
    (tmp_path / "reference").mkdir()
    (tmp_path / "reference" / "paper_values.yaml").write_text("rows: []\n")
    return tmp_path


def _run(root, *args):
    env = {**os.environ, "HY51_ROOT": str(root), "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, "-m", "hy51lib.publish.pipeline", "run", "--mode",
                             "ci", NAME, *args], cwd=root, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def test_unknown_parameter_stops_before_anything_runs(root):
    assert pipeline.parameter_names(NAME, root) == ["mode", "pause"]
    with pytest.raises(ValueError, match="paus.*accepted names: mode, pause"):
        pipeline.check_parameters(NAME, {"mode": "ci", "paus": 2}, root)
    p = _run(root, "-p", "paus=2")
    out, err = p.communicate(timeout=120)
    assert p.returncode == 2 and "unknown parameter paus" in err and "mode, pause" in err
    assert not (root / "runs.log").exists() and not (root / "results").exists()


@pytest.mark.slow
def test_runs_side_by_side_serialise_on_the_section(root):
    """Three runs of one section started at once all succeed, one after the other (the
    later ones say whom they wait for); no run reads another's half-written file, and
    the executed notebook is complete JSON with no absolute path."""
    procs = [_run(root) for _ in range(3)]
    res = [p.communicate(timeout=600) for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0], res
    spans = sorted(tuple(map(float, line.split()[1:])) for line in
                   (root / "runs.log").read_text().splitlines())
    assert len(spans) == 3
    assert all(a[1] <= b[0] for a, b in zip(spans, spans[1:]))     # never two at once
    assert sum("waiting for pid" in err for _, err in res) >= 2
    nb = json.loads((root / "results" / "ci" / "notebooks" / f"{NAME}.ipynb").read_text())
    assert nb["metadata"]["papermill"]["input_path"] == f"notebooks/{NAME}.py"
    assert str(root) not in json.dumps(nb)
    leftovers = [f.name for f in (root / "results" / "ci" / "notebooks").iterdir()
                 if f.name.startswith(f".{NAME}.")]
    assert leftovers == []


@pytest.mark.slow
def test_a_run_that_may_not_wait_names_the_holder(root):
    first = _run(root, "-p", "pause=20")
    lock = pipeline.lock_path(NAME, "ci", root)
    t0 = time.time()
    while not (lock.exists() and lock.read_text().startswith("pid")) and time.time() - t0 < 60:
        time.sleep(0.2)
    second = _run(root, "--no-wait")
    out, err = second.communicate(timeout=120)
    assert second.returncode == 1 and f"being run by pid {first.pid}" in err
    first.communicate(timeout=600)
    assert first.returncode == 0


def test_a_body_runs_the_sections_that_apply_to_it():
    from hy51lib.run import paths
    root = paths.project_root()
    run, given, skipped = pipeline.body_sections("phaethon", pipeline.NOTEBOOKS, root, "ci")
    assert run == ["atlas", "sigma_e", "captures", "ground_truth", "explore"]
    assert set(skipped) == set(pipeline.NOTEBOOKS) - set(run)
    assert "964:1" in skipped["island964"] and "moments" in skipped["euler3d"]
    # the body's parameters, and ranges of its own instead of 2006 HY51's
    assert given["explore"] == {"name": "3200 Phaethon", "e": 0.89, "period_days": 523.5,
                                "sigma": 0.1, "a_au": 1.271}
    assert given["ground_truth"]["omega0_range"] == "auto"
    assert given["atlas"]["omega_min"] == given["atlas"]["omega_max"] == "auto"
    assert given["sigma_e"]["omega0"] == given["sigma_e"]["e_range"] == "auto"
    cap = given["captures"]
    assert cap["fidelity_range"] == cap["omega0_range"] == cap["low_end_max_n"] == "auto"
    assert "published" not in cap["map_kinds"] and "published" not in cap["refinement_grids"]
    assert "halforbit" not in cap["map_kinds"]      # its grids are 2006 HY51's
    assert cap["refinement_grids"] == [g for g in pipeline.ci_parameters("captures", root)
                                       ["refinement_grids"] if g != "published"]
    # the paper's bodies: every section of their model, nothing derived
    run, given, skipped = pipeline.body_sections("hy51", pipeline.NOTEBOOKS, root)
    assert set(run) == set(pipeline.NOTEBOOKS) - {"euler3d"} and list(skipped) == ["euler3d"]
    assert given["captures"] == {"name": "2006 HY51", "e": 0.9684, "period_days": 1523.0925,
                                 "sigma": 0.2, "a_au": 2.59}
    assert pipeline.body_sections("hy51-3d", pipeline.NOTEBOOKS, root)[0] == ["euler3d"]
    with pytest.raises(ValueError, match="phaethon"):
        pipeline.body_sections("Phaethon", pipeline.NOTEBOOKS, root)
    # where a run writes: the body's own folder, or the paper's
    assert pipeline.output_for("explore", given["explore"], root) is None
    assert pipeline.output_for("explore", {"e": 0.98, "name": "2006 HY51 at e = 0.98"},
                               root) == "hy51-e098"
    assert pipeline.output_for("explore", {"e": 1.5}, root) is None   # refused later, by the notebook


def test_a_body_and_its_parameters_by_hand_are_refused_together():
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for args, msg in ((["--body", "pluto"], "body must be a key"),
                      (["--body", "phaethon", "-p", "e=0.5"], "do not set them with -p")):
        p = subprocess.run([sys.executable, "-m", "hy51lib.publish.pipeline", "run", "--mode",
                            "ci", "explore", *args], env=env, capture_output=True, text=True,
                           timeout=120)
        assert p.returncode == 2 and msg in p.stderr
