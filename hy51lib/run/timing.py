"""Fair timings in one process (a kernel and its peers, interleaved, best of rounds) and
the machine's load beside a timing."""
import math
import os
import time

__all__ = ["best_of_interleaved", "load_average_1min"]


def load_average_1min() -> float:
    """The machine's 1-min load average (runnable processes), recorded beside a timing:
    above the number of workers, other work shared the cores.  NaN where the system has
    none (``os.getloadavg`` is Unix only)."""
    try:
        return float(os.getloadavg()[0])
    except (AttributeError, OSError):
        return math.nan


def best_of_interleaved(fns, repeat=7, clock=time.perf_counter):
    """Best wall time (s) of each function over ``repeat`` rounds that run them in turn.

    Interleaving makes a burst of other load on a shared machine hit every contender
    alike, and the best of the rounds is the least disturbed one.

    Parameters
    ----------
    fns : sequence of callables taking no argument
    repeat : int
        Rounds (>= 1).
    clock : callable, optional
        The clock (s); ``time.thread_time`` measures the calling thread's CPU time
        instead of the wall clock (every kernel timed here runs in the calling thread),
        which an overloaded machine inflates far less.

    Returns
    -------
    list of float, one per function.
    """
    best = [math.inf] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = clock()
            fn()
            best[i] = min(best[i], clock() - t0)
    return best
