"""Why rajagopal2016 reaches joint R² 0.80 with the default calibration: the numbers of
docs/calibration.md, "Why rajagopal2016 falls short of R² 0.90", computed from the current code.

Every calibration is ``calibrate(gait)`` with the defaults (seed 0) on the default cycle
(``load_gait()``) or the rajagopal2016 walk (``read_gait(shared/rajagopal2016_walk)``), changed
in exactly one way per row:

* **ablation** of the objective's knee-share and EMG terms (off, ×0.5, ×2). The weights are
  module constants (``calibration/objective.py``); this script sets the names the step-H
  objective reads (``exotendon.calibration.problem.W_KNEE`` / ``W_EMG``) for one calibration and
  restores them. It is a diagnostic only: no setting of the package changes them;
* **experiments** on the test curves: the iliopsoas curve (a published timing pattern, not
  measured) replaced by the static-optimization curve of the starting model
  (``calibration.no_emg.so_test_activations``, the EMG-free scheme) or by the same pattern with an
  earlier onset; the rectus femoris / gluteus maximus / hamstrings curves replaced by the
  static-optimization ones; the hamstrings from medial_hamstrings alone (rajagopal2016's
  biceps_femoris has a burst at 46–52 % GC, data README); the Riener & Edrich (1999) passive
  joint moment added on top of the muscles.

Run: ``EXOTENDON_SHARED_DATA=/path/to/shared/data python scripts/calibration_diagnosis.py``
(about 2–3 min on a 2-core machine; serial).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import sys
from pathlib import Path

import numpy as np

import exotendon.calibration.problem as problem_module
from exotendon.activation import iliopsoas_timing_pattern
from exotendon.anatomical_model import anatomical_model
from exotendon.calibration import CalibrationSettings, calibrate
from exotendon.calibration.no_emg import so_test_activations
from exotendon.calibration.problem import Problem, optimal_scales, resolve_model, step_h_forward
from exotendon.calibration.results import x_of
from exotendon.curves import get_curve_set
from exotendon.gait import load_gait
from exotendon.readers import read_gait

SHORT = {"iliopsoas": "IL", "rectus_femoris": "RF", "gluteus_maximus": "GM", "hamstrings": "HAM"}


@contextlib.contextmanager
def weights(**values: float):
    """Set the step-H objective's weights (names read by calibration.problem) for one block."""
    old = {k: getattr(problem_module, k) for k in values}
    try:
        for k, v in values.items():
            setattr(problem_module, k, v)
        yield
    finally:
        for k, v in old.items():
            setattr(problem_module, k, v)


def unknown_names(problem: Problem) -> list[str]:
    """Names of the step-H unknowns in the layout of ``problem_module.unpack``."""
    mus = [SHORT.get(n, n) for n in problem.muscles_h.names]
    names = [f"beta{i}" for i in range(problem.n_beta)] + ["m", "n"]
    names += [f"d_{k}" for k in mus] if problem.n_delays > 1 else ["d"]
    names += [f"g_{k}" for k in mus] + [f"o_{k}" for k in mus] + [f"A_{k}" for k in mus][:problem.n_shape]
    if problem.n_subject_factors:
        names += [f"s_{k}" for k in mus] + [f"l0_{k}" for k in mus] + [f"Ls_{k}" for k in mus]
    return names


def on_bounds(problem: Problem, x: np.ndarray, tol: float = 1e-3) -> str:
    lo, hi = problem.bounds[:, 0], problem.bounds[:, 1]
    w = hi - lo
    out = []
    for name, v, a, b, s in zip(unknown_names(problem), x, lo, hi, w):
        if v <= a + tol * s:
            out.append(f"{name}↓")
        elif v >= b - tol * s:
            out.append(f"{name}↑")
    return " ".join(out)


def row(label: str, gait, **kwargs) -> tuple:
    cal = calibrate(gait, **kwargs)
    m = cal.metrics
    problem = Problem.build(gait, cal.settings, muscles_h=kwargs.get("muscles"), geometry=kwargs.get("geometry"))
    x = x_of(problem, cal.step_h)
    keep = [i for i in range(x.size) if i not in problem.scale_rows]
    terms = optimal_scales(problem, x[keep][:, None])
    r2 = " / ".join(f"{m.emg_pearson_r2[k]:.2f}" for k in ("rectus_femoris", "gluteus_maximus", "hamstrings"))
    a_max = max(float(cal.timeseries.step_h_activation.max()), float(cal.timeseries.activation.max()))
    print(f"| {label} | {m.joint_r2:.3f} | {m.joint_rmse:.3f} | {r2} | {float(terms['knee'][0]):.3f} | "
          f"{a_max:.2f} | {m.metabolic_energy:.0f} | {on_bounds(problem, x)} |", flush=True)
    return cal, problem, x


def header() -> None:
    print("| case | joint R² | RMSE (N·m/kg) | r² RF / GM / HAM | E_knee (N·m/kg) | max a | E(J=0) (J) | on a bound |")
    print("|---|---|---|---|---|---|---|---|")


def with_curve(gait, muscle: str, values: np.ndarray, label: str):
    emg, source = dict(gait.emg), dict(gait.emg_source)
    emg[muscle], source[muscle] = np.asarray(values, dtype=float), label
    return dataclasses.replace(gait, emg=emg, emg_source=source)


def so_curves(gait) -> dict[str, np.ndarray]:
    s, muscles, geometry = resolve_model(gait, CalibrationSettings())
    so = so_test_activations(gait, muscles, geometry, curves=get_curve_set(s.curves), pennation=s.pennation,
                             model_mass=s.model_mass)
    return {k: np.asarray(so.sel(muscle=k).values) for k in muscles.names}


def residual_table(cal, problem, x) -> None:
    fwd = step_h_forward(problem, x[:, None])
    mass = problem.settings.model_mass
    mm = fwd["muscle_moment"][0] / mass
    knee = (fwd["knee_moment"][0] / mass)[problem.biarticular].sum(axis=0)
    measured, model = cal.timeseries.measured_hip_moment.values, cal.timeseries.model_hip_moment.values
    print("| % GC | measured | model | residual | IL | RF | GM | HAM | RF + HAM knee | measured knee |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for b in range(0, 100, 10):
        s = slice(b, b + 10)
        cells = [measured[s].mean(), model[s].mean(), (model - measured)[s].mean(), *mm[:, s].mean(axis=1),
                 knee[s].mean(), problem.knee_target[s].mean()]
        print(f"| {b}–{b + 9} | " + " | ".join(f"{v:+.2f}" for v in cells) + " |")
    sse = (model - measured) ** 2
    print(f"\nshare of the squared residual in 30–59 % GC: {sse[30:60].sum() / sse.sum():.2f}")


def iliopsoas_timing(gait, label: str) -> None:
    problem = Problem.build(gait, CalibrationSettings())
    e = problem.emg[list(problem.muscles_h.names).index("iliopsoas")]  # processed + dynamics, no delay
    need = so_curves(gait)["iliopsoas"]
    lags = np.arange(-30, 31)
    r = np.array([np.corrcoef(np.roll(e, -k), need)[0, 1] for k in lags])
    best = int(lags[np.argmax(r)])
    hm = np.clip(np.asarray(gait.hip_moment), 0.0, None)
    f = problem.fixed
    capacity = float(f.fmax[0, 0] * f.hip_arm[0, 50]) / problem.settings.model_mass
    print(f"{label}: hip flexion moment peak {gait.hip_moment.max():.2f} N·m/kg at {int(np.argmax(gait.hip_moment))} % GC, "
          f"{hm[:50].sum() / hm.sum():.0%} of its impulse before 50 % GC; iliopsoas pattern (with dynamics) peaks "
          f"at {int(np.argmax(e))} %, the static-optimization iliopsoas at {int(np.argmax(need))} %: the pattern "
          f"would have to move {best} % GC = {best / 100 * gait.stride_time * 1000:.0f} ms earlier "
          f"(r {r[30]:.2f} -> {r.max():.2f}); iliopsoas F_max·r(50 % GC)/mass = {capacity:.2f} N·m/kg")


def main() -> None:
    shared = Path(os.environ.get("EXOTENDON_SHARED_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
    gaits = {"default cycle": load_gait(), "rajagopal2016": read_gait(shared / "rajagopal2016_walk")}
    w_knee, w_emg = problem_module.W_KNEE, problem_module.W_EMG
    print("## Ablation of the knee-share and EMG terms\n")
    header()
    base = {}
    for name, gait in gaits.items():
        for label, change in (("defaults", {}), ("knee term off", {"W_KNEE": 0.0}), ("EMG term off", {"W_EMG": 0.0}),
                              ("both off", {"W_KNEE": 0.0, "W_EMG": 0.0}), ("knee ×0.5", {"W_KNEE": 0.5 * w_knee}),
                              ("knee ×2", {"W_KNEE": 2 * w_knee}), ("EMG ×0.5", {"W_EMG": 0.5 * w_emg}),
                              ("EMG ×2", {"W_EMG": 2 * w_emg})):
            with weights(**change):
                out = row(f"{name}, {label}", gait)
            if not change:
                base[name] = out
    print("\n## rajagopal2016, defaults: where the hip residual is (N·m/kg, 10 % bins)\n")
    residual_table(*base["rajagopal2016"])
    print("\n## The iliopsoas timing\n")
    for name, gait in gaits.items():
        iliopsoas_timing(gait, name)
    print("\n## Experiments on the test curves (one change each, defaults otherwise)\n")
    header()
    for name, gait in gaits.items():
        so = so_curves(gait)
        row(f"{name}, iliopsoas curve from static optimization", with_curve(gait, "iliopsoas", so["iliopsoas"],
                                                                        "static optimization (diagnostic)"))
        for onset in (0.40, 0.45):
            row(f"{name}, iliopsoas pattern onset {onset:.0%}", with_curve(
                gait, "iliopsoas", iliopsoas_timing_pattern(gait.phase, onset=onset), "pattern (diagnostic)"))
        muscles, geometry, _ = anatomical_model(gait, passive_moment_law="riener_edrich1999")
        row(f"{name}, + Riener & Edrich 1999 passive moment", gait, muscles=muscles, geometry=geometry)
    raj = gaits["rajagopal2016"]
    so = so_curves(raj)
    measured_so = raj
    for k in ("rectus_femoris", "gluteus_maximus", "hamstrings"):
        measured_so = with_curve(measured_so, k, so[k], "static optimization (diagnostic)")
    if "iliopsoas" not in measured_so.emg:
        measured_so = with_curve(measured_so, "iliopsoas", iliopsoas_timing_pattern(raj.phase), "pattern")
    row("rajagopal2016, RF / GM / HAM curves from static optimization (r² columns: against those)", measured_so)
    medial = read_gait(shared / "rajagopal2016_walk", emg_map={"rectus_femoris": "rectus_femoris",
                                                                "gluteus_maximus": "gluteus_maximus",
                                                                "hamstrings": "medial_hamstrings"})
    row("rajagopal2016, hamstrings = medial_hamstrings only", medial)


if __name__ == "__main__":
    sys.exit(main())
