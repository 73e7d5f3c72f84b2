"""Draw a list of figures in parallel: the calling process and ``workers - 1`` forked copies of
it take the next undrawn figure from a shared counter until none is left.

Drawing is pure Python (matplotlib's text layout and Agg rasterizing), so threads would not
help; forked processes share the already imported modules and the Datasets without copying
or pickling them. A job that did not finish in a worker (an error, a killed worker) is drawn
again by the caller afterwards, serially, so its error surfaces there as it would without
workers; the files written are the same either way. Forking is used only where it is the
platform's native way to start a process (Linux), and never from a daemonic process.

A run can also start its figure process before it has anything to draw (:class:`Server`):
forked at the start, it imports matplotlib and draws a first small figure while the run
computes on the other core, then draws the batches of figures sent to it (forking more
workers as above) and answers, for each batch, whether every figure of it was written.

Examples
--------
>>> done = []
>>> draw_all([lambda: done.append(1), lambda: done.append(2)], workers=1)
>>> done
[1, 2]
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import signal
import sys
import warnings
from typing import Any, Callable, Optional, Sequence

__all__ = ["default_workers", "usable_cores", "can_fork", "draw_all", "Server", "ServerFailed"]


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
    cores = usable_cores()
    idle = cores - os.getloadavg()[0]
    return max(1, min(cores, n_jobs // 2, 1 + int(idle + 0.5)))


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity).

    Examples
    --------
    >>> usable_cores() >= 1
    True
    """
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def can_fork() -> bool:
    """Worker processes can be forked here: Linux, and not from a daemonic process."""
    return _can_fork()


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

    parent = os.getpid()

    def take_jobs() -> None:
        while True:
            if os.getppid() != parent and os.getpid() != parent:  # the caller is gone: stop
                return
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
                    _CHILDREN.clear()
                    if signal.getsignal(signal.SIGTERM) is _exit_with_workers:  # that of a Server
                        signal.signal(signal.SIGTERM, signal.SIG_DFL)
                    take_jobs()
                    code = 0
                finally:
                    os._exit(code)
            children.append(pid)
            _CHILDREN.append(pid)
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
            if pid in _CHILDREN:
                _CHILDREN.remove(pid)
    for k, job in enumerate(jobs):
        if not done[k]:
            job()


#: The workers draw_all has forked and not reaped yet (for a Server's SIGTERM handler).
_CHILDREN: list[int] = []


def _exit_with_workers(signum: int, frame: Any) -> None:
    """SIGTERM in a :class:`Server`: stop its workers, reap them, leave."""
    _stop(list(_CHILDREN))
    for pid in list(_CHILDREN):
        try:
            os.waitpid(pid, 0)
        except ChildProcessError:
            pass
    os._exit(1)


def _stop(children: list[int]) -> None:
    for pid in children:
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:
            pass


# ----------------------------------------------------------------------------- a process started early


class Server:
    """A forked process, started now, that gets ready to draw (``prepare()``) while this one
    goes on, then runs the batches sent to it with ``run(batch)``, one after the other.

    ``send(batch)`` hands one batch over (pickled through a pipe) and returns at once;
    ``receive()`` waits for the oldest batch sent and returns what ``run`` returned for it,
    or raises :class:`ServerFailed` when ``run`` raised or the process is gone (the caller
    then does the work itself, where an error surfaces as usual). ``close()`` stops the
    process: at once when it is idle, by SIGTERM when a batch is still running (an
    interrupted run does not wait for its figures; the process then stops and reaps the workers
    it forked before it leaves). The process never runs this one's exit code (``os._exit``),
    ignores SIGINT (the caller, which gets it too, closes it) and takes nothing from this one
    but what a fork copies. The objects alive at the fork are frozen for the garbage collector
    (``gc.freeze``) until :meth:`close`, so that its collections do not copy the pages the two
    processes share.

    Parameters
    ----------
    prepare : callable
        Run first in the new process (imports, a first drawing); its errors are ignored there
        (a batch then fails or succeeds on its own).
    run : callable
        ``run(batch)`` in the new process; its return value (picklable) goes back.
    """

    def __init__(self, prepare: Callable[[], None], run: Callable[[Any], Any]) -> None:
        from multiprocessing.connection import Pipe

        if not _can_fork():
            raise OSError("cannot fork a figure process on this platform")
        here, there = Pipe(duplex=True)
        for stream in (sys.stdout, sys.stderr):  # nothing buffered that the child could write again
            try:
                stream.flush()
            except (AttributeError, OSError, ValueError):
                pass
        # The objects alive now go to the garbage collector's permanent generation until close():
        # its collections then leave them alone, here and in the child, instead of writing to
        # every page of the two processes' shared memory (each write copies the page).
        self._froze = gc.get_freeze_count() == 0
        gc.freeze()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)  # Python ≥ 3.12 on fork with threads
                pid = os.fork()
        except OSError:
            if self._froze:
                gc.unfreeze()
            here.close()
            there.close()
            raise
        if pid == 0:  # the server: never returns
            here.close()
            _serve(there, prepare, run)
        there.close()
        self.pid: Optional[int] = pid
        self._conn = here
        self._pending = 0
        self._sending: Any = None  # the thread handing over the last batch
        self._send_error: Optional[BaseException] = None

    @property
    def alive(self) -> bool:
        """The process is running and its pipe open."""
        return self.pid is not None and not self._conn.closed

    def send(self, batch: Any) -> None:
        """Hand ``batch`` to the process; returns at once (the bytes go through the pipe from a
        thread, which waits while the process is still busy with an earlier batch). Raises
        :class:`ServerFailed` if the process is gone."""
        import threading
        from multiprocessing.reduction import ForkingPickler

        if not self.alive or self._send_error is not None:
            raise ServerFailed("the figure process is not running")
        data = bytes(ForkingPickler.dumps(batch))
        previous = self._sending

        def hand_over() -> None:
            if previous is not None:
                previous.join()
            try:
                if self._send_error is None:
                    self._conn.send_bytes(data)
            except (OSError, ValueError) as exc:
                self._send_error = exc

        self._sending = threading.Thread(target=hand_over, name="exotendon-figure-batch", daemon=True)
        self._sending.start()
        self._pending += 1

    def receive(self) -> Any:
        """What ``run`` returned for the oldest batch sent (waits for it)."""
        if self._pending <= 0 or not self.alive:
            raise ServerFailed("no batch is running in the figure process")
        if self._sending is not None:
            self._sending.join()
        if self._send_error is not None:
            error = self._send_error
            self.close()
            raise ServerFailed(f"the figure process is gone ({error})")
        try:
            status, value = self._conn.recv()
        except (OSError, EOFError, ValueError) as exc:
            self.close()
            raise ServerFailed(f"the figure process is gone ({exc or type(exc).__name__})") from None
        self._pending -= 1
        if status != "ok":
            raise ServerFailed(str(value))
        return value

    def close(self) -> None:
        """Stop the process (SIGTERM if a batch is still running) and reap it."""
        if self.pid is None:
            return
        pid, self.pid = self.pid, None
        try:
            if self._pending > 0:
                _stop([pid])
            else:
                self._conn.send(None)  # (every batch was answered: none is being handed over)
        except (OSError, ValueError):
            _stop([pid])
        finally:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass
            if self._sending is not None:  # fails now if it was still handing a batch over
                self._sending.join()
            self._conn.close()
            if self._froze:
                gc.unfreeze()


class ServerFailed(RuntimeError):
    """A batch did not run in the :class:`Server` (an error there, or the process is gone)."""


def _serve(conn: Any, prepare: Callable[[], None], run: Callable[[Any], Any]) -> None:
    """The body of a :class:`Server` process: prepare, then run batches until told to stop."""
    import traceback

    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, _exit_with_workers)
        if hasattr(signal, "SIGHUP"):
            signal.signal(signal.SIGHUP, signal.SIG_DFL)
        try:
            prepare()
        except Exception:  # a failing batch reports its own error
            pass
        while True:
            try:
                batch = conn.recv()
            except (OSError, EOFError):  # the caller is gone
                break
            if batch is None:
                code = 0
                break
            try:
                answer = ("ok", run(batch))
            except Exception:
                answer = ("error", traceback.format_exc(limit=4))
            conn.send(answer)
    except BaseException:
        pass
    finally:
        os._exit(code)
