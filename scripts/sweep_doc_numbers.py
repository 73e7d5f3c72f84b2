"""Every number quoted in docs/sweep.md's results sections, computed from the current code.

The markdown of "Results on the default calibration" / "Results on the paper's model" and of the
two trend tables ("The paper's trend statements (§3.2–3.6), one by one") comes from
``scripts/paper_claims.py`` (the 22 statements as data, evaluated with the rules of
``scripts/verdict_rules.py``; the energy table and the optimum lines); this script prints it first, then the other numbers of those sections and of
the mode sections: the "Why so low" numbers, the capacity of the seed rule at large J (activations
at the samples with a shortfall), the static-optimization iteration and consistency figures, and
the same sweep without the stall test.

Default calibration (``calibrate(load_gait())``: defaults, seed 0, compliant tendon), the sweep
grid 0:10:1000 N·m/rad in both redistribution modes, and a 1-step grid 0:1:1000 for the turning
points and the grid dependence of the optimum. Windows are inclusive, in % of the gait cycle (the
``cycle`` coordinate), as in ``paper_claims``.

Run: ``python scripts/sweep_doc_numbers.py`` for the default model (the subject's anatomy, issue
10), ``python scripts/sweep_doc_numbers.py --anatomy paper`` for the paper's model (about 10 s
each on a 2-core machine).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import paper_claims as pc  # noqa: E402  (the script directory, also when imported by path)

IL, RF, GM, HA = pc.IL, pc.RF, pc.GM, pc.HA


def _unchanged_up_to(ds, values, tol=1e-9):
    changed = np.abs(values - values[0]) > tol * (1.0 + abs(values[0]))
    k = int(np.argmax(changed)) if changed.any() else len(values)
    return float(ds["stiffness"].values[max(k - 1, 0)])


def why_so_low(r: pc.Run) -> None:
    seed, so = r.coarse["seed"], r.coarse["static_optimization"]
    target = seed["target_hip_moment"].values
    hip = seed["hip_angle"].values
    cyc = seed["cycle"].values
    engaged = cyc[hip < 0.0]
    print("\n== Why so low ==")
    print(f"measured hip moment peak flexion {target.max():.1f} N·m at {cyc[target.argmax()]:.0f} % GC; "
          f"peak extension of the hip {-hip.min():.3f} rad ({np.degrees(-hip.min()):.1f}°) at "
          f"{cyc[hip.argmin()]:.0f} % GC; J=100 gives {100 * -hip.min():.1f} N·m there; "
          f"ratio {target.max() / -hip.min():.0f} N·m/rad")
    print(f"spring engaged (δ < 0) from {engaged.min():.0f} % to {engaged.max():.0f} % GC "
          f"(contiguous: {np.all(np.diff(engaged) <= 1.0 + 1e-9)})")
    l0 = dict(zip(r.calibration.muscles.names, r.calibration.muscles.arrays().optimal_fiber_length))
    for mode, ds in r.coarse.items():
        w = pc.window(ds, 35, 65)
        lt = ds["fiber_length"].sel(stiffness=0.0).values[:, w] / np.array([l0[m] for m in ds["muscle"].values])[:, None]
        print(f"{mode} J=0, 35–65 %: max normalized fiber length " +
              ", ".join(f"{pc.SHORT[m]} {x:.2f}" for m, x in zip(ds["muscle"].values, lt.max(axis=-1))))
    f = r.fine["seed"]
    print(f"seed extensor window mean unchanged (35–65 %) up to J = "
          f"{_unchanged_up_to(f, pc.wmean(f, 'extensor_moment', 35, 65)):g} N·m/rad (1-step grid)")
    for mode, ds in r.coarse.items():
        # where the redistribution falls short at J = 1000: how active are the extensors there?
        d = ds.sel(stiffness=pc.J_MAX)
        # (a shortfall below 1e-3 N·m is a round-off clip of the calibration's activation, e.g.
        # −5.9e-7 at 85 % GC on the paper's model, not a capacity limit)
        short = d["shortfall"].values < -1e-3
        a = d["activation"].sel(muscle=[GM, HA]).values[:, short]
        if short.any():
            top = a.max(axis=0)
            print(f"{mode} J=1000: {short.sum()} samples with a shortfall ({d['cycle'].values[short].min():g}–"
                  f"{d['cycle'].values[short].max():g} % GC, mean {-d['shortfall'].values[short].mean():.1f} N·m); "
                  f"there GM a {a[0].min():.3f}–{a[0].max():.3f}, HA a {a[1].min():.3f}–{a[1].max():.3f}; "
                  f"samples whose most active extensor is below a = 0.99: {(top < 0.99).sum()}")


def static_optimization_numbers(r: pc.Run) -> None:
    from exotendon import sweep
    from exotendon import _sweep_kernel as _sweep_module
    from exotendon.stiffness_sweep import SweepSettings

    so = r.coarse["static_optimization"]
    print("\n== Other numbers of docs/sweep.md (mode sections) ==")
    print(f"seed iterations (0:10:1000): {r.coarse['seed'].attrs['iterations']}; every row converged: "
          f"{bool(r.coarse['seed']['converged'].values.all())}")
    for mode, ds in r.coarse.items():
        knee = float(ds["knee_moment_change_window_mean"].sel(stiffness=100.0))
        opt = ds["optimal_stiffness"]
        print(f"{mode}: knee_moment_change_window_mean at J=100 {knee:.1f} N·m; optimum evaluations "
              f"{opt.attrs.get('evaluations')}")
    for mode in pc.MODES:
        js = []
        for step in (50.0, 25.0, 10.0, 5.0, 1.0):
            ds = r.fine[mode] if step == 1.0 else sweep(r.calibration, np.arange(0.0, 1000.0 + step, step),
                                                          redistribution=mode)
            js.append(f"{float(ds['optimal_stiffness']):.2f}")
        print(f"{mode}: optimum on the grids of step 50 / 25 / 10 / 5 / 1 N·m/rad: {' / '.join(js)}")
    print(f"SO iterations (default tolerance {so.attrs['consistency_tolerance']:g} N): {so.attrs['iterations']}")
    res = so["sample_consistency_residual"].values
    bad = np.unique(np.nonzero(res > so.attrs["consistency_tolerance"])[1])
    print(f"SO consistency_residual: max {float(so['consistency_residual'].max()):.1f} N; samples above the "
          f"tolerance: {bad.size} cycle samples ({', '.join(f'{c:g}' for c in so['cycle'].values[bad])} % GC), "
          f"per-sample max [N]: {', '.join(f'{x:.1f}' for x in res[:, bad].max(axis=0))}; "
          f"converged everywhere: {bool(so['converged'].values.all())}")
    fmax = r.calibration.muscles.arrays().max_isometric_force
    print("passive step 0.0238 F_max [N]: " +
          ", ".join(f"{m} {0.0238 * f:.0f}" for m, f in zip(r.calibration.muscles.names, fmax)))
    am = so["activation_mismatch"].values
    print(f"SO activation_mismatch: J=0 {am[0]:.2f}, J=1000 {am[-1]:.2f}")
    # the same sweep without the stall test and with 2000 iterations (module constant patched
    # for this one call, restored afterwards)
    saved = _sweep_module.STALL_WINDOW
    try:
        _sweep_module.STALL_WINDOW = 10**9
        unlimited = sweep(r.calibration, SweepSettings(redistribution="static_optimization", max_iterations=2000))
    finally:
        _sweep_module.STALL_WINDOW = saved
    de = np.abs(unlimited["total_metabolic_energy"].values - so["total_metabolic_energy"].values).max()
    print(f"SO energies vs an unlimited run (no stall test, 2000 iterations): max |ΔE| = {de:.2f} J")


def main() -> None:
    anatomy = sys.argv[sys.argv.index("--anatomy") + 1] if "--anatomy" in sys.argv else "subject"
    r = pc.run(anatomy)
    print(pc.markdown(r, detail="--detail" in sys.argv))
    why_so_low(r)
    static_optimization_numbers(r)


if __name__ == "__main__":
    main()
