"""Benchmark of the vectorized redistribution solvers (prints figures; no assertions).

A stiffness sweep of K = 1001 stiffnesses × N = 100 cycle samples, M = 4 muscles, with
synthetic but physiological arrays (forces ~ F_max of SPEC §3, moment arms 1–8 cm): the
muscle arrays are (N, M) and broadcast against the (K, N) hip (and knee) targets, as in the
sweep. CPU times, min and median of ``--repeats``, each beside the previous implementation
(``--previous REV``, default main before issue 13, in its own worker process, repeats
interleaved) and a plain NumPy pass over the same arrays, with the ratios.

Run: /work/venv/bin/python benchmarks/bench_redistribution.py [--repeats 5] [--previous REV]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from exotendon.redistribution import KneeBalance, redistribute_seed, static_optimization
from exotendon.spring import spring_moments

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _interleave import DEFAULT_PREVIOUS, load_line, run, serve, stats  # noqa: E402

K, N, M = 1001, 100, 4
REPEATS = 5


def _problem(seed: int = 0):
    rng = np.random.default_rng(seed)
    phase = np.arange(N) / N
    f_max = np.array([1763.0, 2123.0, 2855.0, 4453.0])  # 61 N/cm² × PCSA (SPEC §3) [N]
    active = f_max * rng.uniform(0.6, 1.0, (N, M))
    passive = f_max * rng.uniform(0.0, 0.05, (N, M))
    arm = np.array([0.028, 0.050, -0.060, -0.028]) * rng.uniform(0.8, 1.2, (N, M))
    knee_arm = np.array([0.0, -0.040, 0.0, 0.028]) * rng.uniform(0.8, 1.2, (N, M))
    hip_angle = 0.1 + 0.35 * np.sin(2 * np.pi * phase)
    hip_moment = 40.0 * np.sin(2 * np.pi * phase + 1.0)  # N·m
    knee_moment = 15.0 * np.sin(4 * np.pi * phase)
    stiffness = np.linspace(0.0, 1000.0, K)
    spring = spring_moments(stiffness, hip_angle)  # (K, N)
    target = hip_moment[None, :] - spring
    knee_target = np.broadcast_to(knee_moment, (K, N))
    return f_max, active, passive, arm, knee_arm, target, knee_target, spring


def cases() -> dict:
    """name → callable on the arrays built once here (the worker side of _interleave)."""
    f_max, active, passive, arm, knee_arm, target, knee_target, spring = _problem()
    knee = KneeBalance(knee_arm, knee_target)
    baseline = np.stack(
        [np.full(N, 20.0), np.full(N, 10.0), np.full(N, -15.0), np.full(N, -10.0)], axis=-1
    )
    low = np.where([True, True, False, False], 2.0, -1.0) * np.ones((N, M))
    high = np.array([60.0, 40.0, -80.0, -90.0]) * np.ones((N, M))

    def numpy_pass():  # one pass over the (K, N, M) block: F = A a + P at a = target / 100, Σ arm F
        force = active * (1e-2 * target[..., None]) + passive
        return np.sum(arm * force, axis=-1)

    # the compiled solvers (numba): compile / load them before any timing
    static_optimization(active[:2], passive[:2], arm[:2], target[0, :2], knee=KneeBalance(knee_arm[:2], knee_target[0, :2]))
    static_optimization(active[:2], passive[:2], arm[:2], target[0, :2])
    redistribute_seed(baseline, spring[:1], max_isometric_force=f_max, moment_range=(low, high))
    return {
        "NumPy pass (Σ arm (A a + P), (K, N, M))": numpy_pass,
        "static_optimization, hip (1 equality)": lambda: static_optimization(active, passive, arm, target),
        "static_optimization, hip + knee (2 equalities)":
            lambda: static_optimization(active, passive, arm, target, knee=knee),
        "redistribute_seed": lambda: redistribute_seed(baseline, spring, max_isometric_force=f_max),
        "redistribute_seed, bounded": lambda: redistribute_seed(baseline, spring, max_isometric_force=f_max,
                                                                moment_range=(low, high)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=REPEATS)
    parser.add_argument("--previous", default=DEFAULT_PREVIOUS, help="git revision to compare with ('' = none)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        serve(cases)
        return
    print(load_line())
    f_max, active, passive, arm, knee_arm, target, knee_target, spring = _problem()
    r1 = static_optimization(active, passive, arm, target)
    r2 = static_optimization(active, passive, arm, target, knee=KneeBalance(knee_arm, knee_target))
    print(f"{K} stiffnesses x {N} samples = {K * N} QPs over {M} muscles; CPU time, min / median of "
          f"{args.repeats} interleaved repeats")
    print(f"feasible samples: hip {r1.feasible.mean():.3f}, hip+knee {r2.feasible.mean():.3f}")
    names = list(cases())
    result = run(Path(__file__), names, repeats=args.repeats, previous=args.previous or None)
    _, pass_med = stats(result[names[0]]["current"])
    print(f"{'':48s} {'current [ms]':>19s} {'previous [ms]':>19s} {'prev/cur':>9s} {'÷ NumPy pass':>13s}")
    for name in names:
        cur = stats(result[name]["current"])
        prev = stats(result[name].get("previous", []))
        print(f"{name:48s} {cur[0] * 1e3:9.1f} {cur[1] * 1e3:9.1f} {prev[0] * 1e3:9.1f} {prev[1] * 1e3:9.1f} "
              f"{prev[1] / cur[1]:8.1f}x {cur[1] / pass_med:12.1f}x  ({cur[1] / (K * N) * 1e6:.2f} us/sample)")


if __name__ == "__main__":
    main()
