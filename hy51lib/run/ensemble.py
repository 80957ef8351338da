"""Running many independent tasks: per-trial seeds, executors, checkpoints, progress.

* Seeds: trial ``i`` of a run with master seed ``s`` draws from
  ``numpy.random.SeedSequence(s, spawn_key=(i,))`` (identical to the i-th child of
  ``SeedSequence(s).spawn(N)``), so a trial's random numbers depend on (s, i) only,
  never on the number of workers or the order of execution.
* Executors: by default an in-process thread pool on all cores (the kernels are
  compiled with ``nogil=True``, so threads run truly in parallel and nothing is
  pickled); any ``concurrent.futures.Executor`` can be passed instead, e.g. a
  ``ProcessPoolExecutor`` or Dask's ``distributed.Client(...).get_executor()``, so a
  cluster runs exactly the same code.
* A cluster for everything: with ``HY51_SCHEDULER`` set to a Dask scheduler's address
  (``tcp://host:8786``; ``make figures SCHEDULER=...``, ``pipeline run --scheduler``),
  every ``run_tasks`` called without an executor sends its batches there
  (``scheduler_executor``), so every study's parallel work runs on the cluster with no
  change to its code.  The tasks and their results are the same, so are the results.
  A cached table travels as its file's path (``maps.cache.process_cached``): each
  worker process loads it once from the cache folder, which must be on a file system
  the workers share.
* Checkpoints: tasks are grouped in batches; each finished batch is written
  atomically to the checkpoint folder (named by a hash of the job), so a killed run
  restarted with the same arguments loses and repeats no finished batch.
"""
from __future__ import annotations

import math
import os
import pickle
import sys
import time
from concurrent.futures import Executor, ThreadPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from .store import atomic_write_bytes, stable_hash

__all__ = ["trial_seed_sequence", "trial_rng", "default_workers", "run_tasks", "Progress",
           "SCHEDULER_ENV", "scheduler_executor", "close_schedulers"]

#: The environment variable naming the Dask scheduler every ``run_tasks`` without an
#: executor of its own uses (unset or empty: the in-process thread pool).
SCHEDULER_ENV = "HY51_SCHEDULER"

_CLIENTS = {}


def trial_seed_sequence(master_seed, i):
    """The SeedSequence of trial ``i`` (int >= 0) under ``master_seed`` (int >= 0)."""
    if int(master_seed) < 0 or int(i) < 0:
        raise ValueError("master_seed and the trial index must be integers >= 0")
    return np.random.SeedSequence(int(master_seed), spawn_key=(int(i),))


def trial_rng(master_seed, i):
    """A ``numpy.random.Generator`` (PCG64) for trial ``i`` under ``master_seed``."""
    return np.random.default_rng(trial_seed_sequence(master_seed, i))


def default_workers():
    """Cores available to this process (respects CPU affinity)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


class Progress:
    """Progress of ``n`` tasks: a live tqdm bar on a terminal, else one final line.

    An executed notebook (papermill) or a log keeps only the last state of a bar, which
    would read as a frozen "0/16"; there the only output is a line written when the work
    ends, e.g. ``sigma-e grid: 3600 tasks in 212.4 s (400 from checkpoints)``.
    """

    def __init__(self, n, desc=None, initial=0, stream=None):
        self.n, self.desc, self.initial, self.count = int(n), desc or "tasks", int(initial), int(initial)
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self.bar = None
        if getattr(self.stream, "isatty", lambda: False)():
            from tqdm import tqdm
            self.bar = tqdm(total=self.n, desc=desc, initial=self.initial, file=self.stream)

    def update(self, k):
        self.count += int(k)
        if self.bar is not None:
            self.bar.update(k)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            return
        resumed = f" ({self.initial} from checkpoints)" if self.initial else ""
        print(f"{self.desc}: {self.count}/{self.n} tasks in {time.perf_counter() - self.t0:.1f} s"
              f"{resumed}", file=self.stream, flush=True)


def _run_batch(fn, batch):
    t0 = time.perf_counter()
    vals = [fn(t) for t in batch]
    return vals, time.perf_counter() - t0


def _read_batch(path, size):
    """(values, seconds) of a checkpointed batch; None if unreadable or of another size.

    A batch file holds ``{"results": [...], "seconds": s}`` (the batch's compute time in
    its worker); files of earlier versions hold the bare list (seconds unknown: None).
    """
    try:
        obj = pickle.loads(path.read_bytes())
    except Exception:
        return None
    vals, secs = (obj.get("results"), obj.get("seconds")) if isinstance(obj, dict) else (obj, None)
    if not isinstance(vals, list) or len(vals) != size:
        return None
    return vals, secs


def scheduler_executor(address=None):
    """The executor of the Dask scheduler at ``address`` (default: ``$HY51_SCHEDULER``),
    or None when there is none.  One ``distributed.Client`` per address and process.

    Returns
    -------
    (Executor, int) or None
        The executor and the number of worker threads of the cluster (for batch sizes).
    """
    address = address if address is not None else os.environ.get(SCHEDULER_ENV, "")
    if not address:
        return None
    client = _CLIENTS.get(address)
    if client is None or client.status != "running":
        try:
            from distributed import Client
        except ImportError as err:          # pragma: no cover - the dask extra is missing
            raise RuntimeError(f"{SCHEDULER_ENV}={address} needs the 'dask' extra "
                               "(pip install hy51lib[dask])") from err
        client = _CLIENTS[address] = Client(address)
    return client.get_executor(), max(1, sum(client.nthreads().values()))


def close_schedulers():
    """Close the clients ``scheduler_executor`` opened (before their cluster goes away)."""
    while _CLIENTS:
        _, client = _CLIENTS.popitem()
        client.close()


def run_tasks(fn, tasks, *, executor: Executor | None = None, n_workers=None,
              checkpoint_dir=None, job_key=None, batch_size=None, desc=None,
              progress=True, timing=None):
    """Apply ``fn`` to every task, in parallel, with checkpoints and a progress bar.

    Parameters
    ----------
    fn : callable
        ``fn(task) -> result``.  Results must be small and picklable (no histories,
        no solver objects).  Must be a module-level function when ``executor`` is a
        process pool or Dask.
    tasks : sequence
        The inputs, one per task.
    executor : concurrent.futures.Executor, optional
        Where batches run.  Default: the Dask scheduler of ``$HY51_SCHEDULER``
        (``scheduler_executor``) if set, else a thread pool of ``n_workers`` threads.
    n_workers : int, optional
        Threads of the default pool (default: all cores).  Also sets the default
        batch size.
    checkpoint_dir : path, optional
        Folder for finished batches.  The job's subfolder is named by a hash of
        ``job_key`` (which must capture every input that changes the results),
        ``fn``'s qualified name, the number of tasks and the batch size.
    job_key : object, optional
        Hashable description of the job (see ``run.store.stable_hash``); required with
        ``checkpoint_dir``.
    batch_size : int, optional
        Tasks per batch (default: about 8 batches per worker).
    desc : str, optional
        Progress-bar label.
    progress : bool
        Show progress: a live tqdm bar on a terminal, else (an executed notebook, a
        log) one final line (``Progress``).
    timing : dict, optional
        Filled with what the job cost, so that a resumed run does not report only its
        own share: ``batches``, ``resumed`` (batches read from checkpoints) and
        ``resumed_batches`` (their indices),
        ``task_seconds`` (the summed compute time of every batch, in whichever run it
        was computed; seconds), ``untimed`` (resumed batches written by a version that
        did not record their time: not in ``task_seconds``) and ``wall_seconds`` (this
        call).

    Returns
    -------
    list
        ``[fn(t) for t in tasks]``, in task order.
    """
    tasks = list(tasks)
    n = len(tasks)
    if n == 0:
        if timing is not None:
            timing.update(batches=0, resumed=0, resumed_batches=[], task_seconds=0.0,
                          untimed=0, wall_seconds=0.0)
        return []
    workers = int(n_workers) if n_workers else default_workers()
    if workers < 1:
        raise ValueError(f"n_workers must be >= 1, got {n_workers!r}")
    if executor is None:
        cluster = scheduler_executor()
        if cluster is not None:
            executor = cluster[0]
    if batch_size is None:
        batch_size = max(1, math.ceil(n / (8 * workers)))
    batch_size = int(batch_size)
    if batch_size < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size!r}")
    bounds = [(b, min(b + batch_size, n)) for b in range(0, n, batch_size)]
    results = [None] * n
    done = set()
    secs = {}
    t_start = time.perf_counter()
    ckdir = None
    if checkpoint_dir is not None:
        if job_key is None:
            raise ValueError("job_key is required with checkpoint_dir")
        # A functools.partial has no qualified name and its repr holds a memory address;
        # name it by its function (job_key must capture the bound arguments).
        base = getattr(fn, "func", fn)
        name = getattr(base, "__qualname__", type(base).__qualname__)
        ckdir = Path(checkpoint_dir) / stable_hash(
            {"job": job_key, "fn": f"{getattr(base, '__module__', '')}.{name}", "n": n,
             "batch_size": batch_size})
        ckdir.mkdir(parents=True, exist_ok=True)
        for bi, (lo, hi) in enumerate(bounds):
            f = ckdir / f"batch-{bi:06d}.pkl"
            got = _read_batch(f, hi - lo) if f.exists() else None
            if got is not None:         # else unreadable or foreign: redo this batch
                results[lo:hi], secs[bi] = got
                done.add(bi)
    bar = Progress(n, desc, initial=sum(bounds[b][1] - bounds[b][0] for b in done)) if progress else None
    own = executor is None
    ex = ThreadPoolExecutor(max_workers=workers) if own else executor
    try:
        futures = {}
        for bi, (lo, hi) in enumerate(bounds):
            if bi not in done:
                futures[ex.submit(_run_batch, fn, tasks[lo:hi])] = bi
        for fut in as_completed(futures):
            bi = futures[fut]
            lo, hi = bounds[bi]
            vals, secs[bi] = fut.result()
            results[lo:hi] = vals
            if ckdir is not None:
                atomic_write_bytes(ckdir / f"batch-{bi:06d}.pkl",
                                   pickle.dumps({"results": vals, "seconds": secs[bi]}))
            if bar is not None:
                bar.update(hi - lo)
    finally:
        if own:
            ex.shutdown(wait=True, cancel_futures=True)
        if bar is not None:
            bar.close()
    if timing is not None:
        timing.update(batches=len(bounds), resumed=len(done), resumed_batches=sorted(done),
                      task_seconds=float(sum(v for v in secs.values() if v is not None)),
                      untimed=sum(1 for v in secs.values() if v is None),
                      wall_seconds=time.perf_counter() - t_start)
    return results
