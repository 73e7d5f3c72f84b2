"""Wall time of the two-step calibration on the built-in default cycle (prints; no assertions).

Target: < 10 s for the default (improved) calibration on 2 cores.  The optimizer settings are
the deterministic defaults of ``exotendon.calibration`` (``DE_POPSIZE``, ``DE_MAXITER``,
``DE_TOL``): the same seed gives the same parameters, so the timing measures a fixed amount
of work (one warm-up run for imports and caches, then ``REPEATS`` timed runs; best and median
of ``time.perf_counter``).

Ratio (measured in the same run): one vectorized evaluation of the step-H objective over a whole
DE population (``problem.optimal_scales``, what ``differential_evolution(vectorized=True)``
calls) against the same population evaluated member by member (the per-member loop a
non-vectorized objective would run); and the calibration's wall time against one such
vectorized population pass (how many passes a calibration costs).

Run: /work/venv/bin/python benchmarks/bench_calibrate.py [--repeats 3] [--variant paper]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from exotendon.gait import load_gait

from exotendon import calibration as C
from exotendon.calibration import problem as CP


def population_pass(gait, variant: str, repeats: int) -> tuple[float, float, int]:
    """Best time [s] of one vectorized objective pass over a DE population, of the per-member
    loop over the same population, and the population size."""
    settings, _, _ = CP.resolve_model(gait, C.CalibrationSettings(variant=variant))
    problem = CP.Problem.build(gait, settings)
    keep = [i for i in range(problem.bounds.shape[0]) if i not in problem.scale_rows]
    b = problem.bounds[keep]
    size = C.DE_POPSIZE * len(keep)
    z = b[:, :1] + np.random.default_rng(0).random((len(keep), size)) * (b[:, 1:] - b[:, :1])
    vec, loop = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        CP.optimal_scales(problem, z)
        vec.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for j in range(size):
            CP.optimal_scales(problem, z[:, j:j + 1])
        loop.append(time.perf_counter() - t0)
    return min(vec), min(loop), size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--variant", choices=C.VARIANTS, action="append")
    args = parser.parse_args()
    variants = args.variant or ["improved", "paper"]
    gait = load_gait()
    print(f"cpus visible: {os.cpu_count()}; DE popsize={C.DE_POPSIZE} (× unknowns), "
          f"maxiter={C.DE_MAXITER}, tol={C.DE_TOL}; step I grid {C.STEP_I_GRID} × "
          f"{C.STEP_I_ZOOMS + 1} passes")
    for variant in variants:
        C.calibrate(gait, variant=variant, seed=0)  # warm-up
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            cal = C.calibrate(gait, variant=variant, seed=0)
            times.append(time.perf_counter() - t0)
        m = cal.metrics
        print(
            f"calibrate(load_gait(), variant={variant!r}, seed=0): best {min(times):.2f} s, "
            f"median {statistics.median(times):.2f} s over {args.repeats} runs "
            f"(joint r² {m.joint_pearson_r2:.3f}, RMSE {m.joint_rmse:.3f} N·m/kg, "
            f"{m.n_unknowns_h} step-H unknowns)"
        )
        vec, loop, size = population_pass(gait, variant, args.repeats)
        print(f"  one population pass ({size} members): vectorized {vec * 1e3:.1f} ms, per-member loop "
              f"{loop * 1e3:.1f} ms, ratio loop/vectorized {loop / vec:.1f}x; calibration = "
              f"{min(times) / vec:.0f} vectorized passes")


if __name__ == "__main__":
    main()
