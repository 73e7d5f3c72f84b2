"""Time of the two-step calibration on the built-in default cycle (prints; no assertions).

Target: <= 1.5 s for the default (improved) calibration on 2 cores (issue 13 item 3).

``calibrate(load_gait(), variant=V, seed=0)`` for the improved (default) and the paper variant
(and the degroote2016 rigid-tendon calibration of :data:`MODELS`),
timed in worker processes on this checkout and on the PREVIOUS implementation (``--previous
REV``, default main before the DE / pattern-search / forward-model change of
calibration/kernel.py, extracted with ``git archive``; ``--previous ''`` leaves it out), the
repeats interleaved so that the load of a shared machine hits both alike
(benchmarks/_interleave.py). Each worker calibrates once before the clock starts (imports,
the subject's model, caches); the calibrations are deterministic for a seed, so every repeat
does the same work. CPU time (``time.process_time``, the steadier figure on shared cores) and
wall time, min and median, and the ratio previous / current.

In this process, beside them: one vectorized evaluation of the step-H objective over a whole
DE population (``problem.optimal_scales``, what the differential evolution calls once per
generation) against the same population evaluated member by member, and the calibration's
CPU time in units of that pass; the stage times of one default calibration (Problem.build,
differential evolution, pattern search, step I, results); the current calibration's numbers
(joint R², RMSE, energy at J = 0, step-H objective).

Run: /work/venv/bin/python benchmarks/bench_calibrate.py [--repeats 3] [--previous REV] [--variant paper]
[--variant degroote2016_rigid] [--variant paper_anatomy]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _interleave import load_line, run, serve, stats  # noqa: E402

#: main before the calibration speed-up of this benchmark's change (scipy DE 150 generations,
#: L-BFGS-B, 200 coordinate pattern-search sweeps).
PREVIOUS = "96bb41d"
VARIANTS = ("improved", "paper")
#: Further cases, the default (improved) variant with these ``ModelSettings``: the degroote2016
#: rigid-tendon calibration of tests/validation/test_opensim_static_optimization.py and the paper's
#: lever-arm anatomy (β fitted: the geometry and the EMG delay per candidate).
MODELS = {"degroote2016_rigid": {"curves": "degroote2016", "tendon": "rigid"}, "paper_anatomy": {"anatomy": "paper"}}


def cases() -> dict:
    """name → callable: one seeded calibration per variant (warmed up once here)."""
    from exotendon.calibration import ModelSettings, calibrate
    from exotendon.gait import load_gait

    gait = load_gait()
    out = {}
    for variant in VARIANTS:
        calibrate(gait, variant=variant, seed=0)  # warm-up: imports, the subject's model, caches
        out[variant] = (lambda v=variant: calibrate(gait, variant=v, seed=0))
    for name, options in MODELS.items():
        model = ModelSettings(**options)
        calibrate(gait, model=model, seed=0)
        out[name] = (lambda m=model: calibrate(gait, model=m, seed=0))
    return out


def population_pass(gait, variant: str, repeats: int) -> tuple[float, float, int]:
    """Best CPU time [s] of one vectorized objective pass over a DE population, of the per-member
    loop over the same population, and the population size."""
    from exotendon import calibration as C
    from exotendon.calibration import problem as CP

    settings, _, _ = CP.resolve_model(gait, C.CalibrationSettings(variant=variant))
    problem = CP.Problem.build(gait, settings)
    keep = [i for i in range(problem.bounds.shape[0]) if i not in problem.scale_rows]
    b = problem.bounds[keep]
    size = C.DE_POPSIZE * len(keep)
    z = b[:, :1] + np.random.default_rng(0).random((len(keep), size)) * (b[:, 1:] - b[:, :1])
    vec, loop = [], []
    for _ in range(repeats):
        t0 = time.process_time()
        CP.optimal_scales(problem, z)
        vec.append(time.process_time() - t0)
        t0 = time.process_time()
        for j in range(size):
            CP.optimal_scales(problem, z[:, j:j + 1])
        loop.append(time.process_time() - t0)
    return min(vec), min(loop), size


def stage_times(gait) -> dict[str, float]:
    """CPU time [s] of the stages of one default calibration (the functions wrapped in place)."""
    from exotendon import calibration as C
    from exotendon.calibration import api as A
    from exotendon.calibration import problem as CP

    spent: dict[str, float] = {}

    def wrap(module, name, label):
        fn = getattr(module, name)

        def timed_fn(*args, **kwargs):
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[label] = spent.get(label, 0.0) + time.process_time() - t0
        setattr(module, name, timed_fn)
        return fn

    saved = [(CP, "differential_evolution", wrap(CP, "differential_evolution", "differential evolution")),
             (CP, "pattern_search", wrap(CP, "pattern_search", "pattern search")),
             (A, "solve_step_i", wrap(A, "solve_step_i", "step I")),
             (A, "assemble", wrap(A, "assemble", "results and metrics"))]
    build = A.Problem.__dict__["build"]

    def timed_build(cls, *args, **kwargs):
        t0 = time.process_time()
        try:
            return build.__func__(cls, *args, **kwargs)
        finally:
            spent["Problem.build"] = time.process_time() - t0
    A.Problem.build = classmethod(timed_build)
    try:
        t0 = time.process_time()
        C.calibrate(gait, seed=0)
        spent["total"] = time.process_time() - t0
    finally:
        for module, name, fn in saved:
            setattr(module, name, fn)
        A.Problem.build = build
    return spent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--previous", default=PREVIOUS, help="git revision to compare with ('' = none)")
    parser.add_argument("--variant", choices=VARIANTS + tuple(MODELS), action="append",
                        help="time only these variants (or MODELS cases)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        serve(cases)
        return
    from exotendon import calibration as C
    from exotendon.calibration import problem as CP
    from exotendon.calibration.results import x_of
    from exotendon.gait import load_gait

    names = list(args.variant or VARIANTS + tuple(MODELS))
    print(f"DE popsize={C.DE_POPSIZE} (× unknowns), maxiter={C.DE_MAXITER}, tol={C.DE_TOL}; step I grid "
          f"{C.STEP_I_GRID} × {C.STEP_I_ZOOMS + 1} passes")
    print(load_line(), "(before)")
    result = run(Path(__file__), names, repeats=args.repeats, previous=args.previous or None)
    print(load_line(), "(after the interleaved repeats)")
    gait = load_gait()
    for variant in names:
        cur = result[variant]["current"]
        (c_min, c_med), (w_min, w_med) = stats(cur), stats(cur, "wall")
        call = f"model=ModelSettings(**{MODELS[variant]})" if variant in MODELS else f"variant={variant!r}"
        line = (f"calibrate(load_gait(), {call}, seed=0), {args.repeats} interleaved repeats: "
                f"CPU min {c_min:.2f} s, median {c_med:.2f} s (wall min {w_min:.2f} s, median {w_med:.2f} s)")
        prev = result[variant].get("previous")
        if prev:
            (p_min, p_med), (pw_min, pw_med) = stats(prev), stats(prev, "wall")
            line += (f"; previous ({args.previous}) CPU min {p_min:.2f} s, median {p_med:.2f} s (wall min "
                     f"{pw_min:.2f} s); ratio previous/current CPU {p_min / c_min:.2f}x (min), "
                     f"{p_med / c_med:.2f}x (median)")
        print(line)
        if variant in MODELS:  # the timing only
            continue
        cal = C.calibrate(gait, variant=variant, seed=0)
        m = cal.metrics
        problem = CP.Problem.build(gait, cal.settings)
        z = np.delete(np.asarray(x_of(problem, cal.step_h)), problem.scale_rows)[:, None]
        best = CP.optimal_scales(problem, z)
        print(f"  result: joint R² {m.joint_r2:.4f}, RMSE {m.joint_rmse:.4f} N·m/kg, energy at J = 0 "
              f"{m.metabolic_energy:.1f} J, step-H objective {float(best['rmse'][0] + best['penalty'][0]):.6f} "
              f"({m.n_unknowns_h} step-H unknowns)")
        vec, loop, size = population_pass(gait, variant, args.repeats)
        print(f"  one population pass ({size} members): vectorized {vec * 1e3:.1f} ms CPU, per-member loop "
              f"{loop * 1e3:.1f} ms, ratio loop/vectorized {loop / vec:.1f}x; calibration = "
              f"{c_min / vec:.0f} vectorized passes")
    if "improved" in names:
        spent = stage_times(gait)
        total = spent.pop("total")
        print(f"  stages of one default calibration (CPU, total {total:.2f} s): "
              + ", ".join(f"{k} {v:.3f} s" for k, v in spent.items())
              + f", rest {total - sum(spent.values()):.3f} s")


if __name__ == "__main__":
    main()
