"""Every study's parallel work on a Dask cluster (``HY51_SCHEDULER``): results identical to a
local run, checkpoints shared both ways, and a clear error when no scheduler answers."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from hy51lib.run import ensemble

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as c:
        yield c
        ensemble.close_schedulers()


def _plain(res, keys):
    """The statistics of a study's result, without its timings (JSON text, comparable)."""
    timing = ("seconds", "ms_per_orbit", "ns_per_orbit", "cpu", "wall")
    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if not any(t in k for t in timing)}
        if isinstance(v, np.ndarray):
            return v.tolist()
        return v
    return json.dumps(strip({k: res[k] for k in keys}), sort_keys=True, default=float)


def _studies():
    from hy51lib.studies import atlas, ground_truth
    return [
        (ground_truth, dict(mode="ci", zero_walks=3, zero_orbits=40, zero_stage=20,
                            sea_walks=2, sea_orbits=10, sea_stage=5, quiet_orbits=5,
                            stickiness_quiets=[3, 5]), ground_truth.SAVED),
        (atlas, dict(mode="ci", omega_min=963.5, omega_max=964.6, scan_step=0.1, n_orbits=16,
                     zooms=[[963.5, 964.6]]), [k for k in atlas.RESULT_KEYS
                                               if not k.startswith("captures")]),
    ]


@pytest.mark.parametrize("i", [0, 1])
def test_a_study_on_the_cluster_is_the_study_run_locally(i, cluster, tmp_path, monkeypatch):
    study, params, keys = _studies()[i]
    monkeypatch.delenv(ensemble.SCHEDULER_ENV, raising=False)
    monkeypatch.setenv("HY51_ROOT", str(tmp_path / "local"))
    local = study.compute(study.validate(params))
    monkeypatch.setenv("HY51_ROOT", str(tmp_path / "cluster"))
    monkeypatch.setenv(ensemble.SCHEDULER_ENV, cluster.scheduler_address)
    with distributed.Client(cluster.scheduler_address) as client:
        before = sum(client.run(lambda: 1).values())
        remote = study.compute(study.validate(params))
        # the tasks ran in the workers' processes, not here
        assert before == 2 and ensemble.scheduler_executor()[1] == 2
    assert _plain(local, keys) == _plain(remote, keys)


_SQUARE_JOB = {"job": "square"}


def _square(x):
    return x * x


def test_checkpoints_written_on_the_cluster_resume_locally(cluster, tmp_path, monkeypatch):
    monkeypatch.setenv(ensemble.SCHEDULER_ENV, cluster.scheduler_address)
    kw = dict(n_workers=2, batch_size=3, checkpoint_dir=tmp_path, job_key=_SQUARE_JOB,
              progress=False)
    got = ensemble.run_tasks(_square, range(12), **kw)
    monkeypatch.delenv(ensemble.SCHEDULER_ENV)
    t = {}
    again = ensemble.run_tasks(_square, range(12), timing=t, **kw)
    assert got == again == [x * x for x in range(12)]
    assert t["resumed"] == t["batches"] == 4


def test_pipeline_refuses_a_scheduler_that_does_not_answer(tmp_path):
    import shutil
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    shutil.copytree(root / "notebooks", tmp_path / "notebooks")
    env = dict(os.environ, HY51_ROOT=str(tmp_path), DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="2s")
    r = subprocess.run([sys.executable, "-m", "hy51lib.publish.pipeline", "run", "--mode", "ci",
                        "switching", "--scheduler", "tcp://127.0.0.1:9"], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "no Dask scheduler answers at tcp://127.0.0.1:9" in r.stderr
    bad = subprocess.run([sys.executable, "-m", "hy51lib.publish.pipeline", "run", "--mode",
                          "ci", "switching", "--scheduler", "localhost"], env=env,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "tcp://host:8786" in bad.stderr
    assert not (tmp_path / "results").exists()


def test_the_captures_study_on_the_cluster_is_the_study_run_locally(cluster, tmp_path,
                                                                     monkeypatch):
    """The §2 study (ensembles of two maps, the ODE arbiter and its entry test, the
    ODE's own walks, stickiness, refinement) gives the same statistics through the
    cluster as locally, on a small table (the maps travel to the workers)."""
    from hy51lib import HY51
    from hy51lib.maps import symplectic
    from hy51lib.maps.bspline import build
    from hy51lib.maps.grid import Band, GridSpec
    from hy51lib.studies import captures
    table = build(GridSpec((Band(955.0, 975.0, 1.0, 12),), rtol=1e-10, atol=1e-10), HY51,
                  n_workers=2, progress=False)
    maps = {"symplectic": symplectic.build(table, seam=956.0)}
    params = dict(mode="ci", n_trials=6, max_orbits=200_000, omega0_range=[956.0, 974.0],
                  quiet_orbits=20_000, keep=200, group_size=2, confirm_orbits=20,
                  continue_orbits=20_000, low_end_runs=1, low_end_orbits=20,
                  fidelity_points=4, fidelity_range=[957.0, 973.0], convergence_trials=2,
                  convergence_max_orbits=100_000, convergence_levels=[[[1], [2]]],
                  bootstrap=50, map_kinds=["symplectic"], symplectic_trials=4,
                  symplectic_max_orbits=200_000, arbiter_captures=2, arbiter_ode_orbits=60,
                  arbiter_gali_orbits=40, arbiter_map_orbits=2000, entry_gali_orbits=20,
                  stickiness_trials=2, stickiness_orbits=100_000,
                  stickiness_quiets=[2000, 20_000], stickiness_fit_range=[10.0, 1e4],
                  refinement_grids=["coarse", "table"], refinement_trials=2,
                  refinement_max_orbits=100_000, ode_walks=2, ode_walks_orbits=40,
                  ode_walks_stage=20, n_workers=2)
    keys = [k for k, _ in captures.RESULTS if k != "*"] + ["bspline", "symplectic"]
    monkeypatch.delenv(ensemble.SCHEDULER_ENV, raising=False)
    monkeypatch.setenv("HY51_ROOT", str(tmp_path / "local"))
    local = captures.compute(params, table=table, maps=maps)["results"]
    monkeypatch.setenv("HY51_ROOT", str(tmp_path / "cluster"))
    monkeypatch.setenv(ensemble.SCHEDULER_ENV, cluster.scheduler_address)
    remote = captures.compute(params, table=table, maps=maps)["results"]
    assert _plain(local, keys) == _plain(remote, keys)
