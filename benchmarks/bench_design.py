"""Benchmark of :func:`exotendon.design.design_map` (prints; no assertions).

Grid of docs/design.md: J = 0–500 N·m/rad in steps of 10 (51 stiffnesses) × θe = −20°–20° in
steps of 2° (21 engagement angles), i.e. 21 vectorized sweeps of 51 stiffnesses, on the stored
calibration of tests/data (``--calibrate``: a fresh default calibration). CPU time, min and
median of ``--repeats``, beside the previous implementation (``--previous REV``, default main
before issue 13, in its own worker process, repeats interleaved) and a plain NumPy pass over
arrays of the same size (one compliant inverse dynamics of the 51 × 21 stiffness-angle block),
with the ratios.

Run: ``python benchmarks/bench_design.py [--repeats 5] [--previous REV] [--profile]``.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _interleave import DEFAULT_PREVIOUS, load_line, run, serve, stats  # noqa: E402
from bench_sweep import bench_calibration  # noqa: E402

STIFFNESS = np.arange(0.0, 501.0, 10.0)  # N·m/rad, 51 values
MODES = ("seed", "static_optimization")


def cases(calibrate_fresh: bool = False) -> dict:
    from exotendon import _sweep_kernel as kernel
    from exotendon import muscle
    from exotendon.design import DEFAULT_ENGAGEMENT_ANGLE, design_map

    cal = bench_calibration(calibrate_fresh)
    model = kernel.sweep_model(cal)
    n = STIFFNESS.size * DEFAULT_ENGAGEMENT_ANGLE.size
    force = np.broadcast_to(model.base_force, (n,) + model.base_force.shape)
    out = {"numpy": lambda: muscle.inverse_dynamics(
        model.lmt, force, model.arrays, stride_time=model.stride_time, curves=model.curves,
        tendon=model.tendon, pennation=model.pennation, mtu_velocity=model.vmt)}
    for mode in MODES:
        out[mode] = lambda m=mode: design_map(cal, STIFFNESS, DEFAULT_ENGAGEMENT_ANGLE, redistribution=m)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--previous", default=DEFAULT_PREVIOUS, help="git revision to compare with ('' = none)")
    parser.add_argument("--calibrate", action="store_true")
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    extra = ["--calibrate"] if args.calibrate else []
    if args.worker:
        serve(lambda: cases(args.calibrate))
        return
    print(load_line())
    names = ["numpy", *MODES]
    result = run(Path(__file__), names, repeats=args.repeats, previous=args.previous or None, extra=extra)
    _, pass_med = stats(result["numpy"]["current"])
    print(f"grid: {STIFFNESS.size} stiffnesses × 21 engagement angles; CPU time, min / median of "
          f"{args.repeats} interleaved repeats")
    print(f"{'':38s} {'current [s]':>17s} {'previous [s]':>17s} {'prev/cur':>9s} {'÷ NumPy pass':>13s}")
    for name in names:
        cur = stats(result[name]["current"])
        prev = stats(result[name].get("previous", []))
        label = "NumPy pass (inverse dynamics)" if name == "numpy" else f"design_map {name}"
        print(f"{label:38s} {cur[0]:8.3f} {cur[1]:8.3f} {prev[0]:8.3f} {prev[1]:8.3f} "
              f"{prev[1] / cur[1]:8.1f}x {cur[1] / pass_med:12.1f}x")
    if args.profile:
        table = cases(args.calibrate)
        for mode in MODES:
            prof = cProfile.Profile()
            prof.enable()
            table[mode]()
            prof.disable()
            pstats.Stats(prof).sort_stats("cumulative").print_stats(15)


if __name__ == "__main__":
    main()
