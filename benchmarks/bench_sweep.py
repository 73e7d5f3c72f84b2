"""Benchmark of the stiffness sweep (issue 13): its kernels and :func:`exotendon.stiffness_sweep.sweep`.

For 101 and 1001 stiffnesses (0–1000 N·m/rad) in the three redistributions (``seed``,
``static_optimization`` with the compliant tendon, and the same with ``knee_balance``) it times

* the kernel alone (``_sweep_kernel.seed_kernel`` / ``static_optimization_kernel``: the
  redistribution, the compliant fixed point and the final inverse dynamics, all compiled:
  ``_sweep_jit``, ``_qp_jit``, the fused fixed-point step of ``_so_jit``, the linearization of
  ``_so_linear`` and the fiber-state passes of ``_fiber_jit``), and
* the whole ``sweep()`` (kernel + continuous optimum + Dataset assembly),

on a FIXED calibration (tests/data/sweep_calibration.json, the default calibration of main
3269cb8, so the figures do not move with calibration changes; ``--calibrate`` uses a fresh
``calibrate(load_gait())`` instead). The model is built once per process; only the solve is timed.

Beside each figure, measured in the same run with the repeats interleaved:

* the PREVIOUS implementation (``--previous REV``, default main before issue 13, extracted with
  ``git archive`` and run in its own worker process; ``--previous ''`` leaves it out) and the
  ratio previous / current;
* a plain NumPy pass over the same arrays: one compliant inverse dynamics
  (:func:`exotendon.muscle.inverse_dynamics`, the reference of the kernels' compiled final pass)
  of the (K, M, N) block, and the ratio sweep / pass (what the sweep costs in units of one pass
  over its result).

Each kernel and sweep runs with one thread (``threads=1``) and with the automatic count
(``threads=0``: the cores this process may use, ``os.sched_getaffinity``); every case prints its
WALL time and its CPU time (all threads), min and median of ``--repeats``. Threads cut the wall
time only: their CPU time is never lower than one thread's (it adds each part's fixed cost), so
the table shows both, and the target column says which figure it judges. A previous revision
without a thread setting runs its one mode in both rows. The compiled (numba) kernels are called
once on a 2-stiffness grid before the clock starts; what that first call costs is printed
separately (``compile``: in a fresh process, with an empty numba cache and then with the cache
it wrote; ``--no-compile`` skips it). Targets (issue 13, 1001 stiffnesses, "on 2 cores": the WALL
time with the automatic thread count on the 2-core machine): kernel ≤ 20 ms (seed), ≤ 50 ms
(static optimization), ≤ 100 ms (knee-balanced). Wall times with threads mean something only on
a quiet machine: the load average is printed first.

Run: ``python benchmarks/bench_sweep.py [--repeats 5] [--previous REV] [--kernels-only] [--warm] [--no-compile] [--profile]``
(``--warm``: each timed call right after an untimed call of the same case, on both sides; a call
after the cores idled runs slower on this virtual machine, see ``_interleave.serve``).
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import json
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _interleave import DEFAULT_PREVIOUS, ROOT, load_line, run, serve, stats  # noqa: E402

SIZES = (101, 1001)
MODES = {"seed": {"redistribution": "seed"},
         "static_optimization": {"redistribution": "static_optimization"},
         "knee_balance": {"redistribution": "static_optimization", "knee_balance": True}}
TARGETS = {"seed": 0.020, "static_optimization": 0.050, "knee_balance": 0.100}  # s, kernel, K = 1001
DATA = ROOT / "tests" / "data"


def fixed_calibration():
    """The stored calibration with its stored time series (the sweep's only inputs)."""
    import xarray as xr

    from exotendon.calibration.results import Calibration

    cal = Calibration.load(DATA / "sweep_calibration.json")
    ts = json.loads((DATA / "sweep_calibration_timeseries.json").read_text())
    stored = xr.Dataset({k: (("muscle", "cycle"), v) for k, v in ts.items()})
    return dataclasses.replace(cal, timeseries=stored)


def bench_calibration(calibrate_fresh: bool = False):
    """The benchmarks' calibration: the stored one, or (``--calibrate``) the default calibration."""
    if not calibrate_fresh:
        return fixed_calibration()
    from exotendon.calibration import calibrate
    from exotendon.gait import load_gait

    return calibrate(load_gait())


THREADS = (1, 0)  # one thread, automatic


def _label(threads: int) -> str:
    return "1" if threads == 1 else "auto"


def cases(calibrate_fresh: bool = False) -> dict:
    """name → callable; the calibration and the sweep model are built here, once."""
    import inspect

    from exotendon import _sweep_kernel as kernel
    from exotendon import muscle
    from exotendon.spring import LinearTorsionalSpring
    from exotendon.stiffness_sweep import SweepSettings, sweep

    cal = bench_calibration(calibrate_fresh)
    model = kernel.sweep_model(cal)
    warm = np.asarray(LinearTorsionalSpring().moment(model.hip, np.array([0.0, 100.0])), dtype=float)
    kernel.seed_kernel(model, warm)  # compiled kernels: compile / load them before any timing
    for kb in (False, True):
        kernel.static_optimization_kernel(model, warm, knee_balance=kb, max_iterations=50, tolerance=1e-2)
    # a previous revision without a thread setting: its one mode under both names
    threaded = "threads" in inspect.signature(kernel.seed_kernel).parameters
    has_field = "threads" in {f.name for f in dataclasses.fields(SweepSettings)}
    out = {}
    for n in SIZES:
        grid = np.linspace(0.0, 1000.0, n)
        m_j = np.asarray(LinearTorsionalSpring().moment(model.hip, grid), dtype=float)  # eq. 20, θe = 0
        force = np.broadcast_to(model.base_force, (n,) + model.base_force.shape)
        out[f"numpy:{n}"] = (lambda f=force: muscle.inverse_dynamics(
            model.lmt, f, model.arrays, stride_time=model.stride_time, curves=model.curves,
            tendon=model.tendon, pennation=model.pennation, mtu_velocity=model.vmt))
        for mode, kw in MODES.items():
            for t in THREADS:
                tk = {"threads": t} if threaded else {}
                if mode == "seed":
                    out[f"{mode}:{n}:kernel:{_label(t)}"] = lambda m=m_j, tk=tk: kernel.seed_kernel(model, m, **tk)
                else:
                    out[f"{mode}:{n}:kernel:{_label(t)}"] = (
                        lambda m=m_j, kb=kw.get("knee_balance", False), tk=tk: kernel.static_optimization_kernel(
                            model, m, knee_balance=kb, max_iterations=50, tolerance=1e-2, **tk))
                settings = SweepSettings(**kw, **({"threads": t} if has_field else {}))
                out[f"{mode}:{n}:sweep:{_label(t)}"] = lambda g=grid, s=settings: sweep(cal, s, stiffness=g)
    return out


_COMPILE_PROBE = """
import json, sys, time
sys.path.insert(0, {bench!r})
import numpy as np
clock = time.process_time  # CPU time: the compilation is single-threaded, the machine shared
t = clock()
from bench_sweep import fixed_calibration
from exotendon import _sweep_kernel as kernel
from exotendon.spring import LinearTorsionalSpring
out = {{"import": clock() - t}}
model = kernel.sweep_model(fixed_calibration())
m = np.asarray(LinearTorsionalSpring().moment(model.hip, np.array([0.0, 100.0])), dtype=float)
for name, call in (("seed", lambda: kernel.seed_kernel(model, m)),
                   ("static_optimization", lambda: kernel.static_optimization_kernel(
                       model, m, knee_balance=False, max_iterations=50, tolerance=1e-2)),
                   ("knee_balance", lambda: kernel.static_optimization_kernel(
                       model, m, knee_balance=True, max_iterations=50, tolerance=1e-2))):
    t = clock()
    call()
    first = clock() - t
    t = clock()
    call()
    out[name] = first - (clock() - t)
print(json.dumps(out))
"""


def compile_cost(src: Path = ROOT / "src") -> None:
    """The compiled kernels' first-call cost [s, CPU] in fresh processes: numba cache empty, then
    with the cache the first process wrote (NUMBA_CACHE_DIR = a temporary folder)."""
    import os
    import subprocess
    import tempfile

    probe = _COMPILE_PROBE.format(bench=str(Path(__file__).resolve().parent))
    with tempfile.TemporaryDirectory(prefix="exotendon-numba-") as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp, PYTHONPATH=str(src))
        rows = []
        for label in ("cache empty", "from the cache"):
            res = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True)
            if res.returncode != 0:
                print(f"compile probe failed: {res.stderr.strip().splitlines()[-1:]}")
                return
            rows.append((label, json.loads(res.stdout.strip().splitlines()[-1])))
    print("first call of the compiled kernels, 2 stiffnesses, fresh process [s CPU] "
          "(first call − second call; the module import includes numba's):")
    for label, r in rows:
        print(f"  {label:15s} " + "  ".join(f"{k} {v:6.2f}" for k, v in r.items())
              + f"  total {sum(r.values()):6.2f}")


def _ms(x: float) -> str:
    return f"{x * 1e3:7.1f}" if np.isfinite(x) else "      –"


def _pair(times: list, key: str) -> str:
    lo, med = stats(times, key)
    return f"{_ms(lo)} {_ms(med)}"


def _target(result: dict, mode: str, n: int) -> str:
    """The target verdict of a K = 1001 kernel: the WALL time (median) with the automatic thread
    count, beside the one-thread CPU time (median)."""
    wall = stats(result[f"{mode}:{n}:kernel:auto"]["current"], "wall")[1]
    cpu1 = stats(result[f"{mode}:{n}:kernel:1"]["current"], "cpu")[1]
    limit = TARGETS[mode]
    return (f"wall (auto threads) {wall * 1e3:.1f} ≤ {limit * 1e3:.0f} ms: {'met' if wall <= limit else 'NOT met'}; "
            f"1-thread CPU {cpu1 * 1e3:.1f} ms{'' if cpu1 <= limit else ' (above it)'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--previous", default=DEFAULT_PREVIOUS, help="git revision to compare with ('' = none)")
    parser.add_argument("--calibrate", action="store_true", help="a fresh default calibration, not the stored one")
    parser.add_argument("--profile", action="store_true", help="cProfile of the current kernels at K = 1001")
    parser.add_argument("--no-compile", action="store_true", help="skip the first-call (compile) measurement")
    parser.add_argument("--kernels-only", action="store_true",
                        help="the kernels and the NumPy pass only (no sweep(): a short run for a quiet moment)")
    parser.add_argument("--warm", action="store_true",
                        help="time each call right after an untimed call of the same case (both sides alike): "
                             "busy cores, not cores waking from idle (see _interleave.serve)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    extra = (["--calibrate"] if args.calibrate else []) + (["--warm"] if args.warm else [])
    if args.worker:
        serve(lambda: cases(args.calibrate), warm=args.warm)
        return
    from exotendon._sweep_kernel import usable_cores

    print(load_line())
    names = [f"numpy:{n}" for n in SIZES]
    parts = ("kernel",) if args.kernels_only else ("kernel", "sweep")
    names += [f"{m}:{n}:{part}:{_label(t)}" for m in MODES for n in SIZES for part in parts for t in THREADS]
    result = run(Path(__file__), names, repeats=args.repeats, previous=args.previous or None, extra=extra)
    has_prev = any("previous" in v for v in result.values())
    print(f"min / median of {args.repeats} interleaved repeats [ms]; WALL = elapsed, CPU = all threads of the "
          f"process; threads: 1, or auto = {usable_cores()} (the cores this process may use); calibration: "
          f"{'fresh default' if args.calibrate else 'stored (tests/data)'}"
          + ("; --warm: each timed call right after an untimed one of the same case, both sides" if args.warm else "")
          + (f"; previous = {args.previous} (without a thread setting: its one mode in both rows)" if has_prev else ""))
    print(f"{'case':34s} {'thr':>4s}  {'wall':>15s}  {'CPU':>15s}  {'previous wall':>15s}  {'previous CPU':>15s}  "
          f"{'prev/cur':>8s}  {'÷ NumPy':>7s}  target: WALL time of 'auto' on this machine (issue 13: 2 cores)")
    for n in SIZES:
        numpy_case = result[f"numpy:{n}"]["current"]
        print(f"{'NumPy pass (inverse dynamics) K=' + str(n):34s} {'1':>4s}  {_pair(numpy_case, 'wall')}  "
              f"{_pair(numpy_case, 'cpu')}")
        pass_med = stats(numpy_case, "wall")[1]
        for mode in MODES:
            for part in parts:
                for t in THREADS:
                    name = f"{mode}:{n}:{part}:{_label(t)}"
                    cur, prev = result[name]["current"], result[name].get("previous", [])
                    ratio = stats(prev, "wall")[1] / stats(cur, "wall")[1] if prev else float("nan")
                    target = _target(result, mode, n) if (part == "kernel" and n == 1001 and t == 0) else ""
                    print(f"{mode + ' ' + part + ' K=' + str(n):34s} {_label(t):>4s}  {_pair(cur, 'wall')}  "
                          f"{_pair(cur, 'cpu')}  {_pair(prev, 'wall')}  {_pair(prev, 'cpu')}  {ratio:7.2f}x  "
                          f"{stats(cur, 'wall')[1] / pass_med:6.1f}x  {target}")
    print("prev/cur: median wall times; ÷ NumPy: median wall time ÷ the NumPy pass's. Threads lower the wall time "
          "only: the CPU columns of 'auto' are the work of all its threads, never below one thread's.")
    print(load_line() + " (at the end of the timings)")
    if not args.no_compile:
        compile_cost()
    if args.profile:
        table = cases(args.calibrate)
        for mode in MODES:
            prof = cProfile.Profile(time.process_time)  # CPU time of the calling thread's calls
            prof.enable()
            table[f"{mode}:1001:kernel:1"]()
            prof.disable()
            print(f"--- profile: {mode} kernel, K = 1001, one thread")
            pstats.Stats(prof).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()
