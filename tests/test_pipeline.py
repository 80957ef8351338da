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
