"""Wall time of the two-step calibration on the built-in default cycle (prints; no assertions).

Target: <= 1.5 s for the default (improved) calibration on 2 cores (issue 13 item 3).  The optimizer settings are
the deterministic defaults of ``exotendon.calibration`` (``DE_POPSIZE``, ``DE_MAXITER``,
``DE_TOL``): the same seed gives the same parameters, so the timing measures a fixed amount
of work (one warm-up run for imports and caches, then ``REPEATS`` timed runs; best and median
of ``time.perf_counter``).

Ratio (measured in the same run): one vectorized evaluation of the step-H objective over a whole
DE population (``problem.optimal_scales``, what ``differential_evolution(vectorized=True)``
calls) against the same population evaluated member by member (the per-member loop a
non-vectorized objective would run); and the calibration's wall time against one such
vectorized population pass (how many passes a calibration costs).  Before/after, in the same
run: step H (the differential evolution and its polish) with the precomputed unknown-independent
inputs (``Problem.fixed``, calibration/kernel.py) and the population in cache-sized blocks
(``problem.CHUNK_ELEMENTS``) against the previous path (``fixed=None``: the geometry and the EMG
transform recomputed for every candidate, the whole population in one block); both give the same
parameters (the difference is printed).  And the whole default calibration with the previous
settings (DE 400 generations, no pattern search, the generic path, one block: what main ran
before issue 13 item 3) against the current one.  Wall and CPU time (``time.process_time``) are printed:
on shared cores the CPU time is the steadier figure.

Run: /work/venv/bin/python benchmarks/bench_calibrate.py [--repeats 3] [--variant paper]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

import numpy as np

from exotendon.gait import load_gait

from exotendon import calibration as C
from exotendon.calibration import problem as CP


def population_pass(gait, variant: str, repeats: int, generic: bool = False) -> tuple[float, float, int]:
    """Best time [s] of one vectorized objective pass over a DE population, of the per-member
    loop over the same population, and the population size (``generic``: without the
    precomputed inputs)."""
    settings, _, _ = CP.resolve_model(gait, C.CalibrationSettings(variant=variant))
    problem = CP.Problem.build(gait, settings)
    if generic:
        problem = dataclasses.replace(problem, fixed=None)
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


def step_h_before_after(gait, variant: str) -> None:
    """Step H with and without the precomputed inputs (one run each, same seed)."""
    settings, _, _ = CP.resolve_model(gait, C.CalibrationSettings(variant=variant))
    problem = CP.Problem.build(gait, settings)
    if problem.fixed is None:
        print("  (no precomputed inputs for this geometry: lever-arm angles are calibrated)")
        return
    times, cpu, xs = {}, {}, {}
    chunk = CP.CHUNK_ELEMENTS
    for label, p, block in (("before", dataclasses.replace(problem, fixed=None), 2**62), ("after", problem, chunk)):
        CP.CHUNK_ELEMENTS = block  # "before": the whole population in one block, as before
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            xs[label] = CP.solve_step_h(p)
            times[label], cpu[label] = time.perf_counter() - t0, time.process_time() - c0
        finally:
            CP.CHUNK_ELEMENTS = chunk
    diff = float(np.max(np.abs(xs["before"] - xs["after"])))
    print(f"  step H before (generic path, one block) / after (precomputed inputs, cache-sized blocks), "
          f"same run: wall {times['before']:.2f} -> {times['after']:.2f} s, ratio "
          f"{times['before'] / times['after']:.2f}x; CPU {cpu['before']:.2f} -> {cpu['after']:.2f} s, ratio "
          f"{cpu['before'] / cpu['after']:.2f}x; max |Δ parameters| {diff:.1e}")


def previous_calibration(gait) -> tuple[float, float, object]:
    """Wall and CPU time [s] of the default calibration as it was before issue 13 item 3 (the
    same objective; DE 400 generations, no pattern search, no precomputed inputs, one block),
    and its result."""
    from exotendon.calibration import kernel as K

    saved = (CP.pattern_search, CP.CHUNK_ELEMENTS, K.FixedInputs.__dict__["build"])
    CP.pattern_search = lambda objective, z, bounds: (z, float("nan"), 0)
    CP.CHUNK_ELEMENTS = 2**62
    K.FixedInputs.build = classmethod(lambda cls, *args, **kwargs: None)
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        cal = C.calibrate(gait, C.CalibrationSettings(maxiter=400), seed=0)
        return time.perf_counter() - t0, time.process_time() - c0, cal
    finally:
        CP.pattern_search, CP.CHUNK_ELEMENTS, K.FixedInputs.build = saved


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--variant", choices=C.VARIANTS, action="append")
    parser.add_argument("--no-before-after", dest="before_after", action="store_false",
                        help="skip the step-H run without the precomputed inputs (slow)")
    args = parser.parse_args()
    variants = args.variant or ["improved", "paper"]
    gait = load_gait()
    print(f"cpus visible: {os.cpu_count()}; DE popsize={C.DE_POPSIZE} (× unknowns), "
          f"maxiter={C.DE_MAXITER}, tol={C.DE_TOL}; step I grid {C.STEP_I_GRID} × "
          f"{C.STEP_I_ZOOMS + 1} passes")
    for variant in variants:
        C.calibrate(gait, variant=variant, seed=0)  # warm-up
        times, cpu = [], []
        for _ in range(args.repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            cal = C.calibrate(gait, variant=variant, seed=0)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        m = cal.metrics
        print(
            f"calibrate(load_gait(), variant={variant!r}, seed=0): best {min(times):.2f} s, "
            f"median {statistics.median(times):.2f} s over {args.repeats} runs (CPU best {min(cpu):.2f} s) "
            f"(joint r² {m.joint_pearson_r2:.3f}, RMSE {m.joint_rmse:.3f} N·m/kg, "
            f"{m.n_unknowns_h} step-H unknowns)"
        )
        vec, loop, size = population_pass(gait, variant, args.repeats)
        print(f"  one population pass ({size} members): vectorized {vec * 1e3:.1f} ms, per-member loop "
              f"{loop * 1e3:.1f} ms, ratio loop/vectorized {loop / vec:.1f}x; calibration = "
              f"{min(times) / vec:.0f} vectorized passes")
        if args.before_after:
            step_h_before_after(gait, variant)
            if variant == "improved":
                wall, cpu_prev, prev = previous_calibration(gait)
                pm = prev.metrics
                print(f"  previous settings (DE 400, no pattern search, generic path), same run: wall "
                      f"{wall:.2f} s, CPU {cpu_prev:.2f} s; ratio previous/now wall {wall / min(times):.2f}x, CPU "
                      f"{cpu_prev / min(cpu):.2f}x (its joint R² {pm.joint_r2:.4f}, energy at J = 0 "
                      f"{pm.metabolic_energy:.1f} J; now {m.joint_r2:.4f}, {m.metabolic_energy:.1f} J)")


if __name__ == "__main__":
    main()
