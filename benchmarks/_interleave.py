"""Interleaved timing of benchmark cases in worker processes, on this checkout and on a previous
revision of the package (the issue 13 rule: every figure beside a reference measured in the
same run, repeats interleaved, so that the load of a shared machine hits both alike).

A benchmark script calls :func:`serve` when started with ``--worker`` (it then answers one
case name per line of stdin with one JSON line of timings) and :func:`run` otherwise.
The previous revision is extracted with ``git archive`` into a temporary folder; when that
fails (no git, unknown revision) it is reported and left out.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: main before issue 13 (the implementation these benchmarks compare against by default).
DEFAULT_PREVIOUS = "3269cb8"


def timed(fn: Callable[[], object]) -> dict[str, float]:
    """CPU and wall time [s] of one call."""
    c, t = time.process_time(), time.perf_counter()
    fn()
    return {"cpu": time.process_time() - c, "wall": time.perf_counter() - t}


def serve(setup: Callable[[], Mapping[str, Callable[[], object]]], warm: bool = False) -> None:
    """Worker loop: ``setup()`` builds the cases once (model built once, only the solve timed).

    ``warm``: each timed call follows one untimed call of the same case in this worker, so that
    the call is timed on cores that are busy, not waking up. On this project's shared 2-core
    virtual machine a call made after the cores idled (while the other worker ran) is slower,
    and more so when it needs the second core: with a 50-ms pause before each call, the median of
    the 1001-stiffness seed kernel on 2 threads went from 17.8 to 26.2 ms, and the static
    optimization's on 1 thread from 62 to 86 ms (2026-12-17). Both sides of a comparison get it
    alike (they are served by this same loop)."""
    try:
        cases = setup()
        print(json.dumps({"ready": True}), flush=True)
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which leaves this side out
        print(json.dumps({"ready": False, "error": f"{type(exc).__name__}: {exc}"}), flush=True)
        return
    for line in sys.stdin:
        name = line.strip()
        if not name:
            continue
        if name not in cases:
            print(json.dumps({"error": f"no case {name}"}), flush=True)
            continue
        try:
            if warm:
                cases[name]()
            print(json.dumps(timed(cases[name])), flush=True)
        except Exception as exc:  # noqa: BLE001
            print(json.dumps({"error": f"{type(exc).__name__}: {exc}"}), flush=True)


class Worker:
    """One worker process of ``script --worker`` with ``src`` first on PYTHONPATH."""

    def __init__(self, label: str, script: Path, src: Path, extra: Iterable[str] = ()) -> None:
        self.label = label
        env = dict(os.environ, PYTHONPATH=str(src), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
        self.proc = subprocess.Popen([sys.executable, str(script), "--worker", *extra], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        hello = json.loads(self.proc.stdout.readline() or '{"ready": false, "error": "no answer"}')
        self.error = None if hello.get("ready") else hello.get("error", "failed")

    def __call__(self, case: str) -> dict[str, float]:
        self.proc.stdin.write(case + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=60)


def previous_source(revision: str, folder: Path) -> Path | None:
    """``src/`` of ``revision`` extracted under ``folder`` (None if git cannot)."""
    try:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "src"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True, capture_output=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return folder / "src"


def run(script: Path, cases: list[str], *, repeats: int, previous: str | None,
        extra: Iterable[str] = ()) -> dict[str, dict[str, list[dict[str, float]]]]:
    """Time every case ``repeats`` times, interleaved across this checkout and ``previous``.

    Returns ``{case: {label: [timings]}}`` (labels "current" and, if it ran, "previous").
    """
    with tempfile.TemporaryDirectory(prefix="exotendon-prev-") as tmp:
        workers = [Worker("current", script, ROOT / "src", extra)]
        if previous:
            src = previous_source(previous, Path(tmp))
            if src is None:
                print(f"previous implementation ({previous}): git archive failed; left out")
            else:
                w = Worker("previous", script, src, extra)
                if w.error:
                    print(f"previous implementation ({previous}): {w.error}; left out")
                    w.close()
                else:
                    workers.append(w)
        for w in workers:
            if w.error:
                raise SystemExit(f"{w.label} worker failed: {w.error}")
        out: dict[str, dict[str, list[dict[str, float]]]] = {c: {w.label: [] for w in workers} for c in cases}
        try:
            for _ in range(repeats):
                for case in cases:
                    for w in workers:  # interleaved: the same moment of load for both sides
                        r = w(case)
                        if "error" not in r:
                            out[case][w.label].append(r)
        finally:
            for w in workers:
                w.close()
    return out


def stats(times: list[dict[str, float]], key: str = "cpu") -> tuple[float, float]:
    """(min, median) of the ``key`` times [s] (NaN when none)."""
    values = [t[key] for t in times]
    if not values:
        return float("nan"), float("nan")
    return min(values), statistics.median(values)


def load_line() -> str:
    return "load average (1, 5, 15 min): " + " ".join(f"{x:.2f}" for x in os.getloadavg())
