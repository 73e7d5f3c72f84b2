"""exotendon's stiffness sweep vs OpenSim's StaticOptimization on one problem, like for like (prints only).

The problem: static optimization of the default cycle (``exotendon.load_gait()``) with a rigid
tendon and OpenSim's DeGroote curves (``calibrate(..., ModelSettings(curves="degroote2016",
tendon="rigid"))``, computed once beforehand and not timed) for J = 0:100:1000 N·m/rad.

1. **Worst case (the old figure, kept only as that):** ``opensim_stiffness_sweep`` as a user
   would run it — per J the model built, files written and the AnalyzeTool run with the
   exporter's settings (hip reserve of 0.1 N·m optimal force, 200 IPOPT iterations). Where
   some samples are unreachable IPOPT runs to its limit against the badly scaled reserve.
2. **Solve only:** per J the same model and setup files, by default with the exporter's hip
   reserve and iteration limit, so that the answers are the same. ``--reserve 1 --iterations 50``
   (the issue's suggestion) is faster where the hip is unreachable, but it changes the answers
   there; what each setting does to the answers is printed and recorded at
   RESERVE_OPTIMAL_FORCE. The AnalyzeTool is built (model and states loaded)
   before the clock starts and only ``tool.run()`` — the solve — is timed. The answers are
   shown to be the same as the worst case's (and as ours) to the printed differences.
   exotendon's side is timed as the whole ``sweep()`` (fiber states, work, energies included)
   and as its static-optimization kernel alone. Repeats are interleaved (ours, then each J of
   OpenSim, ``--repeats`` times); min and median are printed for both sides.

Printed: the ratio OpenSim / exotendon for 11 stiffnesses (measured on both sides) and for 1001
stiffnesses (exotendon measured; OpenSim EXTRAPOLATED as 1001 × its median time per stiffness,
and as 1001 × its median on the feasible stiffnesses only, where every sample is reachable).
Runtime ≈ 3 min unloaded, 5 min at load 11 (the worst case is about half of it; ``--no-worst-case``
skips its timing, not its run, which writes the files).

Run: /work/venv/bin/python benchmarks/bench_vs_opensim.py [--repeats 2] [--reserve N·m] [--iterations N]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from exotendon import opensim as oi
from exotendon import _sweep_kernel as kernel
from exotendon.calibration import ModelSettings, calibrate
from exotendon.gait import load_gait
from exotendon.names import MUSCLES
from exotendon.opensim.crosscheck import StaticOptimizationOptions, opensim_static_optimization
from exotendon.spring import LinearTorsionalSpring
from exotendon.stiffness_sweep import sweep

STIFFNESS = np.arange(0.0, 1001.0, 100.0)  # N·m/rad, 11 values
LARGE = np.linspace(0.0, 1000.0, 1001)  # N·m/rad, 1001 values
#: The solve-only OpenSim settings (``--reserve``, ``--iterations``): hip reserve optimal force
#: [N·m] and IPOPT iteration limit; by default the exporter's (0.1 N·m, 200), the only setting found
#: that keeps the answers. Measured 2026-12-16 on the 11 stiffnesses (1100 samples, 250 of them
#: unreachable), max |Δa| against the exporter's settings on the reachable / unreachable samples:
#: 1 N·m, 50 iterations 8e-3 / 0.56; 0.1 N·m, 50 iterations 3e-3 / 0.91 (the exporter's
#: settings match ours to 1e-3 / 4e-5). Where the hip is unreachable the reserve's cost trades
#: against a², and 50 iterations stop IPOPT early. The per-stiffness figure on the feasible
#: stiffnesses (every sample reachable) does not depend on these settings.
RESERVE_OPTIMAL_FORCE = 0.1
MAX_ITERATIONS = 200


def read_sto(path: Path) -> tuple[list[str], np.ndarray]:
    """Column labels and values of an OpenSim .sto file."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader") + 1
    labels = lines[start].split("\t")
    values = np.array([[float(x) for x in line.split("\t")] for line in lines[start + 1:] if line.strip()])
    return labels, values


def rescale(osim, folder: Path, name: str, reserve: float, iterations: int) -> Path:
    """Set the hip reserve and iteration limit of the run ``name`` in ``folder``; its setup path."""
    model_path = folder / f"{name}.osim"
    model = osim.Model(str(model_path))
    forces = model.updForceSet()
    for i in range(forces.getSize()):
        if forces.get(i).getName().startswith("reserve_hip"):
            osim.CoordinateActuator.safeDownCast(forces.get(i)).setOptimalForce(reserve)
    model.printToXML(str(model_path))
    setup = folder / f"{name}_setup.xml"
    text, count = re.subn(r"<optimizer_max_iterations>\s*\d+\s*</optimizer_max_iterations>",
                          f"<optimizer_max_iterations>{iterations}</optimizer_max_iterations>", setup.read_text())
    if count != 1:
        raise SystemExit(f"{setup}: no optimizer_max_iterations to set")
    setup.write_text(text)
    return setup


def osim_answers(folder: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(activation, active force a F_opt) (M, N) of the last run ``name``."""
    results = folder / f"{name}_results"
    la, act = read_sto(results / f"{name}_StaticOptimization_activation.sto")
    lf, force = read_sto(results / f"{name}_StaticOptimization_force.sto")
    a = np.stack([act[:, la.index(m)] for m in MUSCLES])
    f = np.stack([force[:, lf.index(m)] for m in MUSCLES])
    return a, f


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--no-worst-case", action="store_true")
    parser.add_argument("--reserve", type=float, default=RESERVE_OPTIMAL_FORCE, help="hip reserve optimal force [N·m]")
    parser.add_argument("--iterations", type=int, default=MAX_ITERATIONS, help="IPOPT iteration limit")
    args = parser.parse_args()
    osim = oi.import_opensim()
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")  # "optimization failed" where the hip is unreachable
    print("load average (1, 5, 15 min):", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    cal = calibrate(load_gait(), model=ModelSettings(curves="degroote2016", tendon="rigid"), seed=0)
    model = kernel.sweep_model(cal)
    m_j = {k.size: np.asarray(LinearTorsionalSpring().moment(model.hip, k), dtype=float) for k in (STIFFNESS, LARGE)}
    ours11 = sweep(cal, STIFFNESS, redistribution="static_optimization")
    feasible_j = np.all(ours11["feasible"].values, axis=-1)

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        gait = cal.gait
        worst = None
        if not args.no_worst_case:
            t0 = time.perf_counter()
            worst = oi.opensim_stiffness_sweep(cal, STIFFNESS, directory=folder)
            t_worst = time.perf_counter() - t0
        else:  # the files only (one plain run per J)
            oi.opensim_stiffness_sweep(cal, STIFFNESS, directory=folder)
        setups = [rescale(osim, folder, f"so_{k}", args.reserve, args.iterations) for k in range(STIFFNESS.size)]  # like-for-like files
        ours_sweep = {11: [], 1001: []}
        ours_kernel = {11: [], 1001: []}
        theirs = [[] for _ in STIFFNESS]
        for _ in range(args.repeats):  # interleaved
            for n, grid in ((11, STIFFNESS), (1001, LARGE)):
                c = time.perf_counter()
                sweep(cal, grid, redistribution="static_optimization")
                ours_sweep[n].append(time.perf_counter() - c)
                c = time.perf_counter()
                kernel.static_optimization_kernel(model, m_j[grid.size], knee_balance=False,
                                                  max_iterations=50, tolerance=1e-2)
                ours_kernel[n].append(time.perf_counter() - c)
            for k, setup in enumerate(setups):
                tool = osim.AnalyzeTool(str(setup))  # model and states loaded here: not timed
                c = time.perf_counter()
                if not tool.run():
                    raise SystemExit(f"OpenSim AnalyzeTool so_{k} failed")
                theirs[k].append(time.perf_counter() - c)
                del tool  # one OpenSim model alive at a time
        answers = [osim_answers(folder, f"so_{k}") for k in range(STIFFNESS.size)]

    a_fair = np.stack([a for a, _ in answers])  # (K, M, N)
    f_fair = np.stack([f for _, f in answers])
    a_ours = ours11["activation"].transpose("stiffness", "muscle", "cycle").values
    ok = ours11["feasible"].transpose("stiffness", "cycle").values  # (K, N) reachable samples (ours)
    a_fair, a_ours = a_fair.transpose(0, 2, 1), a_ours.transpose(0, 2, 1)  # (K, N, M): [ok] selects samples
    per_j_min = np.array([min(t) for t in theirs])
    per_j_med = np.array([statistics.median(t) for t in theirs])
    n = ours11.sizes["cycle"]
    print(f"{STIFFNESS.size} stiffnesses {STIFFNESS[0]:g}..{STIFFNESS[-1]:g} N·m/rad x {n} samples, "
          f"4 muscles, default cycle, rigid tendon, DeGroote curves (OpenSim {osim.GetVersion()})")
    print(f"wall time, min / median of {args.repeats} interleaved repeats; OpenSim: solve only "
          f"(AnalyzeTool built before the clock), hip reserve {args.reserve:g} N·m, "
          f"{args.iterations} IPOPT iterations")
    print("  OpenSim per J [s] (median): " + " ".join(f"{t:.2f}" for t in per_j_med))
    print(f"  stiffnesses where every sample is reachable (ours): {int(feasible_j.sum())} of {STIFFNESS.size}")
    osim11_min, osim11_med = per_j_min.sum(), float(np.sum(per_j_med))
    per_j = float(np.median(per_j_med))
    per_j_feasible = float(np.median(per_j_med[feasible_j])) if feasible_j.any() else float("nan")
    for n_j in (11, 1001):
        s_min, s_med = min(ours_sweep[n_j]), statistics.median(ours_sweep[n_j])
        k_min, k_med = min(ours_kernel[n_j]), statistics.median(ours_kernel[n_j])
        print(f"exotendon K={n_j:5d}: sweep() {s_min * 1e3:8.1f} / {s_med * 1e3:8.1f} ms   "
              f"kernel {k_min * 1e3:8.1f} / {k_med * 1e3:8.1f} ms")
    print(f"OpenSim   K=   11: {osim11_min:8.2f} / {osim11_med:8.2f} s (measured, sum over the J)")
    s11 = statistics.median(ours_sweep[11])
    k11 = statistics.median(ours_kernel[11])
    print(f"ratio OpenSim / exotendon, 11 stiffnesses (measured):  {osim11_med / s11:9,.0f} x vs sweep()"
          f"   {osim11_med / k11:9,.0f} x vs kernel")
    s1001 = statistics.median(ours_sweep[1001])
    k1001 = statistics.median(ours_kernel[1001])
    for label, per in (("all J", per_j), ("feasible J only", per_j_feasible)):
        t = 1001 * per
        print(f"ratio OpenSim / exotendon, 1001 stiffnesses, OpenSim EXTRAPOLATED as 1001 x {per:.3f} s "
              f"({label}) = {t:.0f} s:  {t / s1001:9,.0f} x vs sweep()   {t / k1001:9,.0f} x vs kernel")
    if worst is not None:
        f_worst = worst["active_force"].transpose("stiffness", "muscle", "cycle").values  # (K, M, N)
        a_worst = worst["activation"].transpose("stiffness", "cycle", "muscle").values
        print(f"WORST CASE (the old figure; per J: model build + files + IPOPT at 200 iterations against a "
              f"0.1 N·m reserve): {t_worst:.1f} s, {t_worst / s11:,.0f} x our sweep() at 11 stiffnesses")
        print("  worst case per J [s]: " + " ".join(f"{t:.2f}" for t in worst["wall_time"].values))
        print(f"same answers (solve only vs worst case): max |Δa| = {np.max(np.abs(a_fair - a_worst)[ok]):.2e}, "
              f"max |ΔF| = {np.max(np.abs(f_fair - f_worst).transpose(0, 2, 1)[ok]):.3f} N on the "
              f"{int(ok.sum())} reachable samples; {np.max(np.abs(a_fair - a_worst)[~ok]) if (~ok).any() else 0:.2e} "
              f"on the {int((~ok).sum())} unreachable ones")
    if worst is not None:
        print(f"worst case vs exotendon: max |Δa| = {np.max(np.abs(a_worst - a_ours)[ok]):.2e} on the reachable "
              f"samples, {np.max(np.abs(a_worst - a_ours)[~ok]) if (~ok).any() else 0:.2e} on the unreachable")
    print(f"vs exotendon: max |a_OpenSim - a_exotendon| = {np.max(np.abs(a_fair - a_ours)[ok]):.2e} on the "
          f"reachable samples, {np.max(np.abs(a_fair - a_ours)[~ok]) if (~ok).any() else 0:.2e} on the unreachable")

if __name__ == "__main__":
    main()
