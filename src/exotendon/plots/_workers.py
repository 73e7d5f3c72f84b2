"""Draw a list of figures in parallel: the calling process and ``workers - 1`` forked copies of
it take the next undrawn figure from a shared counter until none is left.

Drawing is pure Python (matplotlib's text layout and Agg rasterizing), so threads would not
help; forked processes share the already imported modules and the Datasets without copying
or pickling them. A job that did not finish in a worker (an error, a killed worker) is drawn
again by the caller afterwards, serially, so its error surfaces there as it would without
workers; the files written are the same either way. Forking is used only where it is the
platform's native way to start a process (Linux), and never from a daemonic process.

Examples
--------
>>> done = []
>>> draw_all([lambda: done.append(1), lambda: done.append(2)], workers=1)
>>> done
[1, 2]
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import warnings
from typing import Callable, Sequence

__all__ = ["default_workers", "draw_all"]


def default_workers(n_jobs: int) -> int:
    """Processes worth using for ``n_jobs`` figures: this one plus one per idle core (usable
    cores minus the 1-minute load average, which counts this process), at most one per two
    figures; 1 where forking is not available. On busy cores a forked worker only adds its
    fork's cost (about 15 % more CPU time in all), so the figures are then drawn here.

    Examples
    --------
    >>> default_workers(1)
    1
    """
    if not _can_fork():
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    idle = cores - os.getloadavg()[0]
    return max(1, min(cores, n_jobs // 2, 1 + int(idle + 0.5)))


def _can_fork() -> bool:
    return (sys.platform.startswith("linux") and hasattr(os, "fork")
            and not multiprocessing.current_process().daemon)


def draw_all(jobs: Sequence[Callable[[], None]], *, workers: int) -> None:
    """Run every job of ``jobs`` (each draws and saves one figure) on ``workers`` processes.

    Parameters
    ----------
    jobs : sequence of callables
        Zero-argument callables; each must be independent of the others.
    workers : int
        Processes to use, the calling one included (1: serially, here).
    """
    workers = min(int(workers), len(jobs))
    if workers <= 1 or not _can_fork():
        for job in jobs:
            job()
        return
    counter = multiprocessing.Value("i", 0)
    done = multiprocessing.Array("b", len(jobs))

    def take_jobs() -> None:
        while True:
            with counter.get_lock():
                k = counter.value
                counter.value += 1
            if k >= len(jobs):
                return
            jobs[k]()
            done[k] = 1

    for stream in (sys.stdout, sys.stderr):  # nothing buffered that a child could write again
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass
    children = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # Python ≥ 3.12 on fork with threads
        for _ in range(workers - 1):
            pid = os.fork()
            if pid == 0:  # the worker: draw, then leave without running the caller's exit code
                code = 1
                try:
                    take_jobs()
                    code = 0
                finally:
                    os._exit(code)
            children.append(pid)
    try:
        take_jobs()
    except Exception:  # drawn again below, serially, where it raises as usual
        pass
    except BaseException:  # interrupted: stop the workers too
        _stop(children)
        raise
    finally:
        for pid in children:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass
    for k, job in enumerate(jobs):
        if not done[k]:
            job()


def _stop(children: list[int]) -> None:
    import signal

    for pid in children:
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:
            pass
