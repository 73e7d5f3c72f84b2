"""Benchmark of a virtual population (issue 15): subjects per minute in this process against a
2-worker dask LocalCluster, the scaling efficiency, the per-task overhead of the scheduler and
the Zarr store, and what that predicts.

Run: ``python benchmarks/bench_population.py [--subjects N] [--data-folder ../shared/data]``.
It prints its figures and the ratio (2-worker rate / serial rate) measured in the same run; no
number here is asserted by a test. The machine's load average is printed with them: on a shared
machine the ratio measures the share of the cores this run got, not only the code.

Model of the wall time of n subjects on W workers (printed for n = 200 and n = 10,000):
``T = startup + n · max(c / W, o)``, with c the CPU time of one subject (serial rate) and o the
per-subject cost the client pays alone (scheduler round trip and the Zarr write of its block),
which bounds the throughput at 1 / o whatever W.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

from exotendon.cluster import ClusterSettings, open_client, run_blocks
from exotendon.population import PopulationSettings, run_population


def _noop(items):
    x = np.asarray(items, dtype=float)
    return xr.Dataset({"y": ("item", x), "error": ("item", np.full(x.size, "", dtype="<U8"))})


def _overhead(settings: ClusterSettings, n: int, folder: Path) -> float:
    """Seconds per one-item task of a trivial evaluation through run_blocks (scheduler + store)."""
    template = xr.Dataset({"y": ("item", np.full(n, np.nan)), "error": ("item", np.full(n, "", dtype="<U8"))})
    start = time.perf_counter()
    run_blocks(folder / f"noop-{time.perf_counter_ns()}.zarr", template, list(range(n)), _noop, block_size=1,
               settings=settings)
    return (time.perf_counter() - start) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--subjects", type=int, default=6, help="subjects per measurement (default 6)")
    parser.add_argument("--data-folder", default=os.environ.get("EXOTENDON_SHARED_DATA"),
                        help="the shared datasets' folder (default: $EXOTENDON_SHARED_DATA, else the built-in cycle)")
    args = parser.parse_args()
    settings = PopulationSettings(subjects=args.subjects, data_folder=args.data_folder)
    folder = Path(tempfile.mkdtemp(prefix="exotendon-bench-population-"))
    try:
        print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; "
              f"{args.subjects} subjects, popsize {settings.popsize}, maxiter {settings.maxiter}, "
              f"templates: {'shared data' if args.data_folder else 'built-in cycle'}")
        start = time.perf_counter()
        run_population(settings, store=folder / "serial.zarr", cluster=ClusterSettings(serial=True))
        serial = time.perf_counter() - start
        per_subject = serial / args.subjects
        print(f"serial (this process):      {60.0 / per_subject:7.2f} subjects/min ({per_subject:.2f} s per subject)")

        two = ClusterSettings(n_workers=2)
        start = time.perf_counter()
        with open_client(two) as client:
            startup = time.perf_counter() - start
            address = ClusterSettings(scheduler=client.scheduler.address)
            marks: list[float] = []
            start = time.perf_counter()
            run_population(settings, store=folder / "two.zarr", cluster=address,
                           progress=lambda done, total: marks.append(time.perf_counter()))
            parallel = time.perf_counter() - start
            overhead = _overhead(address, 50, folder)
        rate2 = args.subjects / parallel
        speedup = per_subject * rate2
        print(f"LocalCluster, 2 workers:    {60.0 * rate2:7.2f} subjects/min (startup {startup:.1f} s, not counted)")
        print(f"ratio 2 workers / serial:   {speedup:7.2f}   scaling efficiency {100.0 * speedup / 2.0:5.1f} %")
        print(f"scheduler + store overhead: {1000.0 * overhead:7.1f} ms per task (client side, serial)")
        c, o, e = per_subject, overhead, min(1.0, speedup / 2.0)
        print(f"predicted 200 subjects on 2 workers: {(startup + 200 / rate2) / 60.0:.1f} min "
              "(startup + 200 / the measured 2-worker rate)")
        for w in (1, 2, 16, 128):
            eff = 1.0 if w == 1 else e
            t = startup + 10_000 * max(c / (w * eff), o)
            print(f"10,000 subjects on {w:3d} workers: {t / 3600.0:6.2f} h  (c = {c:.2f} s/subject, efficiency "
                  f"{100 * eff:.0f} %, o = {1000 * o:.0f} ms/task{'; client-bound' if c / (w * eff) < o else ''})")
        print(f"load average after: {os.getloadavg()[0]:.2f}")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
