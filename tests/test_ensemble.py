"""hy51lib.run.ensemble: seeds, executors (threads, Dask), checkpoints — and the fast-map
ensembles that run on it."""
import math
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from hy51lib import fastmap
from hy51lib.run import ensemble
from hy51lib.fastmap import CaptureDetector

TABLE_CODE = """
import numpy as np
from hy51lib import HY51
from hy51lib.maps.bspline import Table
from hy51lib.maps.grid import Band, GridSpec

def make_table():
    spec = GridSpec((Band(0.0, 60.0, 0.5, 16), Band(50.0, 200.0, 1.0, 12)))
    return Table.from_function(spec, lambda W, PH: (
        3.0 * np.exp(-W / 80.0) * np.sin(2 * PH + 0.05 * W) - 0.002 * (W - 100.0),
        0.05 * np.cos(2 * PH) * np.exp(-W / 60.0)), HY51)
"""
_ns = {}
exec(TABLE_CODE, _ns)
make_table = _ns["make_table"]


@pytest.fixture(scope="module")
def table():
    return make_table()


DET = CaptureDetector(band_n=2.0, quiet_orbits=1500)
KW = dict(max_orbits=20_000, master_seed=11, detector=DET, keep=30, omega_range=(0.0, 150.0),
          progress=False)


def same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for k in x:
            if isinstance(x[k], np.ndarray):
                assert np.array_equal(x[k], y[k]), k
            else:
                assert x[k] == y[k], (k, x[k], y[k])


# --------------------------------------------------------------------------- seeds

def test_trial_seeds_depend_on_master_and_index_only():
    kids = np.random.SeedSequence(42).spawn(5)
    for i in range(5):
        a = ensemble.trial_rng(42, i).random(3)
        b = np.random.default_rng(kids[i]).random(3)
        assert np.array_equal(a, b)
    assert not np.array_equal(ensemble.trial_rng(42, 0).random(3), ensemble.trial_rng(43, 0).random(3))
    with pytest.raises(ValueError):
        ensemble.trial_rng(-1, 0)
    th, om = fastmap.initial_states(42, [3, 1], (0.0, 970.0))
    assert (th[0], om[0]) == fastmap.random_initial(ensemble.trial_rng(42, 3), (0.0, 970.0))
    assert np.all((0 <= th) & (th < math.pi)) and np.all((0 <= om) & (om <= 970))


# --------------------------------------------------------------------------- executors

def _square(x):
    return x * x


def test_run_tasks_is_ordered_and_independent_of_workers():
    ref = [x * x for x in range(37)]
    assert ensemble.run_tasks(_square, range(37), n_workers=1, progress=False) == ref
    assert ensemble.run_tasks(_square, range(37), n_workers=2, batch_size=3, progress=False) == ref
    assert ensemble.run_tasks(_square, [], progress=False) == []


def test_ensemble_independent_of_workers_grouping_and_lanes(table):
    a = fastmap.run_ensemble(table, 10, n_workers=1, group_size=1, lanes=1, **KW)
    b = fastmap.run_ensemble(table, 10, n_workers=2, group_size=4, lanes=3, **KW)
    same(a, b)
    assert [r["trial"] for r in a] == list(range(10))
    reasons = {r["reason"] for r in a}
    assert reasons <= {"captured", "max_orbits", "left_table"} and len(a) == 10
    # the same as walking trial i by hand
    th, om = fastmap.initial_states(11, [7], (0.0, 150.0))
    r = fastmap.walk(table, th[0], om[0], 20_000, DET, keep=30)
    assert r.omega == a[7]["omega"] and r.n_orbits == a[7]["n_orbits"]


@pytest.mark.slow
def test_dask_local_cluster_gives_identical_results(table):
    distributed = pytest.importorskip("distributed")
    ref = fastmap.run_ensemble(table, 8, n_workers=2, group_size=2, **KW)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        got = fastmap.run_ensemble(table, 8, executor=client.get_executor(), group_size=2,
                                   **KW)
        pids = client.run(os.getpid)
    assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()
    same(ref, got)


# --------------------------------------------------------------------------- checkpoints

STATE = {"fail_from": None, "ran": []}


def _flaky(x):
    STATE["ran"].append(x)
    if STATE["fail_from"] is not None and x >= STATE["fail_from"]:
        raise RuntimeError(f"task {x} killed")
    return 3 * x + 1


def test_checkpoint_resume_after_a_failure(tmp_path):
    tasks = list(range(24))
    STATE.update(fail_from=10, ran=[])
    with pytest.raises(RuntimeError, match="killed"):
        ensemble.run_tasks(_flaky, tasks, n_workers=2, batch_size=2, checkpoint_dir=tmp_path,
                           job_key={"test": 1}, progress=False)
    (job,) = list(tmp_path.iterdir())
    saved = sorted(int(p.stem.split("-")[1]) for p in job.glob("batch-*.pkl"))
    assert saved and max(saved) <= 4                  # only batches of tasks < 10
    STATE.update(fail_from=None, ran=[])
    out = ensemble.run_tasks(_flaky, tasks, n_workers=2, batch_size=2, checkpoint_dir=tmp_path,
                             job_key={"test": 1}, progress=False)
    assert out == [3 * x + 1 for x in tasks]            # nothing lost, nothing twice
    redone = sorted(STATE["ran"])
    expect = sorted(x for x in tasks if x // 2 not in saved)
    assert redone == expect                             # saved batches were not rerun
    # a different job key does not reuse them
    STATE.update(ran=[])
    ensemble.run_tasks(_flaky, tasks, n_workers=2, batch_size=2, checkpoint_dir=tmp_path,
                       job_key={"test": 2}, progress=False)
    assert sorted(STATE["ran"]) == tasks


def _nap(x):
    time.sleep(0.02)
    return x


def test_resumed_run_reports_the_whole_jobs_compute_time(tmp_path):
    """A resumed job's ``timing`` counts the batches done by the earlier run (their
    recorded seconds), not only its own wall time; bare-list batch files of earlier
    versions are still read, and reported as untimed."""
    tasks = list(range(8))
    kw = dict(n_workers=1, batch_size=2, checkpoint_dir=tmp_path, job_key={"nap": 1},
              progress=False)
    first = {}
    assert ensemble.run_tasks(_nap, tasks, timing=first, **kw) == tasks
    assert first["batches"] == 4 and first["resumed"] == 0 and first["untimed"] == 0
    assert first["task_seconds"] >= 8 * 0.02
    (job,) = list(tmp_path.iterdir())
    (job / "batch-000003.pkl").unlink()                 # one batch lost: rerun only it
    (job / "batch-000002.pkl").write_bytes(pickle.dumps([4, 5]))   # an old-format file
    again = {}
    assert ensemble.run_tasks(_nap, tasks, timing=again, **kw) == tasks
    assert again["resumed"] == 3 and again["untimed"] == 1
    # this run slept 2 x 0.02 s; the job's three timed batches (two read back) at least 6 x
    assert 6 * 0.02 <= again["task_seconds"] <= first["task_seconds"] + 0.5
    empty = {}
    assert ensemble.run_tasks(_nap, [], timing=empty) == [] and empty["batches"] == 0


@pytest.mark.slow
def test_killed_ensemble_resumes_without_loss_or_duplication(tmp_path, table):
    """A run in a subprocess is SIGKILLed midway; the restarted run reuses every
    finished group, recomputes the rest, and equals an uninterrupted run."""
    ck = tmp_path / "ck"
    n_trials, group = 24, 2
    kw = dict(max_orbits=4_000_000, master_seed=3, detector=CaptureDetector(quiet_orbits=10**7),
              keep=10, omega_range=(0.0, 150.0), group_size=group, progress=False)
    script = tmp_path / "run.py"
    script.write_text(TABLE_CODE + textwrap.dedent(f"""
        from hy51lib import fastmap
        from hy51lib.fastmap import CaptureDetector
        fastmap.run_ensemble(make_table(), {n_trials}, n_workers=1, checkpoint_dir={str(ck)!r},
                             max_orbits=4_000_000, master_seed=3,
                             detector=CaptureDetector(quiet_orbits=10**7), keep=10,
                             omega_range=(0.0, 150.0), group_size={group}, progress=False)
        """))
    proc = subprocess.Popen([sys.executable, str(script)])
    try:
        t0 = time.time()
        while time.time() - t0 < 120:
            files = list(ck.rglob("batch-*.pkl")) if ck.exists() else []
            if len(files) >= 3:
                break
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    files = sorted(ck.rglob("batch-*.pkl"))
    n_groups = n_trials // group
    assert 3 <= len(files) < n_groups, "the subprocess should be killed midway"
    before = {f: f.stat().st_mtime_ns for f in files}
    got = fastmap.run_ensemble(table, n_trials, n_workers=2, checkpoint_dir=ck, **kw)
    ref = fastmap.run_ensemble(table, n_trials, n_workers=2, **kw)
    same(ref, got)
    assert [r["trial"] for r in got] == list(range(n_trials))
    after = sorted(ck.rglob("batch-*.pkl"))
    assert len(after) == n_groups
    for f, m in before.items():
        assert f.stat().st_mtime_ns == m                 # finished groups were not redone
