"""Every computed number of docs/anatomy.md, from the current code, as markdown ready to paste.

docs/anatomy.md's path tables (orders, errors, parameters, moment arms) come from
``python scripts/make_muscle_paths.py --tables`` (OpenSim); this script prints the rest, which
depends on the calibration:

* the fit table per anatomy and variant, on the default cycle and on rajagopal2016 (seed 0):
  joint R², Pearson r², RMSE, per-muscle Pearson r² of the step-H activation against the
  processed EMG envelope (``metrics.emg_pearson_r2``, issue 11's muscle-level metric), J at J = 0;
* the default calibration's F_max, l0 and tendon slack over its subject model's (``start_muscles``);
* the spread over seeds 0–4 of the default calibration on both cycles (as
  tests/validation/test_calibration_emg_validation.py computes it; ``--no-seeds`` skips it);
* the passive / active decomposition in 35–65 % GC, the fiber length range (smallest while loaded,
  largest over the cycle), the peak MTU forces and the early-stance (0–15 % GC) muscle moments,
  all at J = 0 with static optimization (``exotendon.moment_decomposition.decompose``, as
  tests/validation/test_anatomical_model.py);
* the paper's model's calibrated moment arms at +30° hip flexion;
* the sweep's optimum (0:10:1000 N·m/rad, both redistribution modes, continuous optimum).

Models: ``calibrate(gait)`` (the default: subject anatomy, improved variant), ``calibrate(gait,
model=ModelSettings(anatomy="paper"))`` (the paper's model, improved) and ``calibrate(gait,
variant="paper")`` (the paper variant, 8 unknowns), for ``load_gait()`` and
``read_gait(EXOTENDON_SHARED_DATA / "rajagopal2016_walk")``.

Run: ``python scripts/anatomy_doc_numbers.py [--no-seeds]`` (≈ 45 s of CPU with the seeds,
≈ 20 s without, on a 2-core machine). Helpers shared with scripts/paper_claims.py (the stamp,
number formatting) are imported from it.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import paper_claims as pc  # noqa: E402  (the script directory, also when imported by path)

MUSCLES = (pc.IL, pc.RF, pc.GM, pc.HA)
#: (key, label) of the three models, in the doc's row order.
MODELS = (("subject", "subject anatomy, improved (default)"),
          ("paper_model", "paper's model, improved"),
          ("paper_variant", "paper variant (paper's model, 8 unknowns)"))
GAITS = (("default", "default cycle"), ("rajagopal2016", "rajagopal2016"))
SEEDS = (0, 1, 2, 3, 4)
#: Fraction of F_max above which a muscle counts as loaded (its fiber length then means something).
LOADED = 0.01
#: Early stance [% GC], where the hip extensors work.
EARLY_STANCE = (0.0, 15.0)
COARSE = np.arange(0.0, pc.J_MAX + pc.COARSE_STEP, pc.COARSE_STEP)

# ---------------------------------------------------------------------------- pure helpers


def percent_change(value: float, reference: float) -> float:
    """100 (value − reference) / reference [%]."""
    return 100.0 * (float(value) - float(reference)) / float(reference)


def share(part: float, whole: float) -> float:
    """``part`` as a percentage of ``whole`` (0 when ``whole`` is 0)."""
    return 100.0 * float(part) / float(whole) if float(whole) != 0.0 else 0.0


def spread_text(values: Sequence[float], fmt: str) -> str:
    """``min–max (mean ± sd, ddof 1)`` of ``values``, e.g. over seeds."""
    v = np.asarray(values, dtype=float)
    sd = float(v.std(ddof=1)) if v.size > 1 else 0.0
    f = lambda x: pc.fmt_value(x, fmt)  # noqa: E731
    return f"{f(v.min())}–{f(v.max())} ({f(v.mean())} ± {f(sd)})"


def optimum_cell(j_opt: float, e_opt: float, e0: float, *, show_e0: bool = False) -> str:
    """``J*, Δ %`` of a sweep's continuous optimum, or ``J = 0`` when no spring saves energy."""
    tail = f" ({e0:.1f} J at J = 0)" if show_e0 else ""
    if float(j_opt) == 0.0:
        return f"J = 0{tail}"
    return f"{j_opt:.1f} N·m/rad, {pc.fmt_value(percent_change(e_opt, e0), '+.2f')} %{tail}"


def loaded_minimum(stretch: np.ndarray, force: np.ndarray, max_force: np.ndarray) -> np.ndarray:
    """Per muscle (rows), the smallest ``stretch`` over the samples whose ``force`` ≥ ``LOADED`` F_max.

    A slack MTU (no force) leaves the compliant fiber's length undetermined, so those samples do
    not count; NaN for a muscle never loaded.
    """
    loaded = np.asarray(force) >= LOADED * np.asarray(max_force, dtype=float)[:, None]
    return np.where(loaded.any(axis=1), np.where(loaded, np.asarray(stretch, dtype=float), np.inf).min(axis=1), np.nan)


def window_mask(cycle: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Inclusive window of the ``cycle`` coordinate [% GC], as ``paper_claims.window``."""
    cycle = np.asarray(cycle, dtype=float)
    return (cycle >= lo) & (cycle <= hi)


def slashed(values: Mapping[str, float], fmt: str = ".2f") -> str:
    """Per-muscle values in the doc's IL / RF / GM / HA order, slash-separated."""
    return " / ".join(pc.fmt_value(values[m], fmt) for m in MUSCLES)


# ---------------------------------------------------------------------------- computation


def gaits() -> dict:
    from exotendon import load_gait
    from exotendon.readers import read_gait

    shared = Path(os.environ.get("EXOTENDON_SHARED_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
    return {"default": load_gait(), "rajagopal2016": read_gait(shared / "rajagopal2016_walk")}


def calibrations(cycles: Mapping) -> dict:
    """(gait key, model key) -> calibration, seed 0."""
    from exotendon import calibrate
    from exotendon.calibration import ModelSettings

    kwargs = {"subject": {}, "paper_model": {"model": ModelSettings(anatomy="paper")},
              "paper_variant": {"variant": "paper"}}
    return {(g, m): calibrate(cycles[g], seed=0, **kwargs[m]) for g in cycles for m, _ in MODELS}


# ---------------------------------------------------------------------------- markdown


def fit_tables(cals: Mapping) -> list[str]:
    out = []
    for g, glabel in GAITS:
        out += ["", f"| {glabel}, seed 0 | unknowns | joint R² | joint r² | RMSE [N·m/kg] | "
                "r² vs EMG IL / RF / GM / HA | J at J = 0 |", "|---|---|---|---|---|---|---|"]
        for m, mlabel in MODELS:
            c = cals[g, m]
            x = c.metrics
            out.append(f"| {mlabel} | {x.n_unknowns_h} | {x.joint_r2:.3f} | {x.joint_pearson_r2:.3f} | "
                       f"{x.joint_rmse:.3f} | {slashed(x.emg_pearson_r2)} | {x.metabolic_energy:.1f} |")
    return out


def factor_lines(cals: Mapping) -> list[str]:
    """The default calibration's muscle parameters over its subject model's (``start_muscles``):
    F_max (strength factor × m or n), l0 and tendon slack after step I."""
    out = [""]
    for g, glabel in GAITS:
        c = cals[g, "subject"]
        now, start = c.muscles.arrays(), c.start_muscles.arrays()
        ratio = {k: dict(zip(c.muscles.names, np.asarray(getattr(now, k), float) / np.asarray(getattr(start, k), float)))
                 for k in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length")}
        out.append(f"* {glabel}, default calibration / subject model, IL / RF / GM / HA: F_max ×"
                   f"{slashed(ratio['max_isometric_force'])}, l0 ×{slashed(ratio['optimal_fiber_length'])}, "
                   f"tendon slack ×{slashed(ratio['tendon_slack_length'])}")
    return out


def seed_lines(cycles: Mapping, cals: Mapping) -> list[str]:
    from exotendon import calibrate

    out = [""]
    for g, glabel in GAITS:
        runs = [cals[g, "subject"]] + [calibrate(cycles[g], seed=s) for s in SEEDS[1:]]
        met = [c.metrics for c in runs]
        out.append(f"* {glabel}, default calibration, seeds {SEEDS[0]}–{SEEDS[-1]}: joint R² "
                   f"{spread_text([x.joint_r2 for x in met], '.4f')}, RMSE "
                   f"{spread_text([x.joint_rmse for x in met], '.4f')} N·m/kg, J at J = 0 "
                   f"{spread_text([x.metabolic_energy for x in met], '.1f')} J (spread "
                   f"{100 * np.ptp([x.metabolic_energy for x in met]) / np.mean([x.metabolic_energy for x in met]):.1f} %)")
    return out


def decompositions(cals: Mapping) -> dict:
    """(gait, model) -> ``decompose`` at J = 0 (static optimization), plus ``min_fiber_stretch``."""
    from exotendon import sweep
    from exotendon.moment_decomposition import decompose

    out = {}
    for g, _ in GAITS:
        for m in ("subject", "paper_model"):
            one = sweep(cals[g, m], np.array([0.0]), redistribution="static_optimization")
            d = decompose(cals[g, m], one, stiffness=0.0)
            arrays = cals[g, m].muscles.arrays()
            names = cals[g, m].muscles.names
            row = one.isel(stiffness=0)
            stretch = row["fiber_length"].transpose("muscle", ...).values / np.asarray(arrays.optimal_fiber_length)[:, None]
            force = row["mtu_force"].transpose("muscle", ...).values
            d["min_loaded_stretch"] = dict(zip(names, map(float, loaded_minimum(
                stretch, force, np.asarray(arrays.max_isometric_force, dtype=float)))))
            early = window_mask(row["cycle"].values, *EARLY_STANCE)
            d["early_stance_moment"] = dict(zip(names, map(float, row["muscle_moment"].transpose("muscle", ...).values[:, early].mean(axis=1))))
            d["early_stance_measured"] = float(np.asarray(cals[g, m].gait.hip_moment)[early].mean() * d["mass"])
            out[g, m] = d
    return out


def decomposition_lines(decs: Mapping) -> list[str]:
    rows = (("default", "subject", "default cycle, subject anatomy"),
            ("default", "paper_model", "default cycle, paper's model"),
            ("rajagopal2016", "subject", "rajagopal2016, subject anatomy"),
            ("rajagopal2016", "paper_model", "rajagopal2016, paper's model"))
    out = ["", "| | measured | passive (muscles + joint) | active flexors | active extensors |",
           "|---|---|---|---|---|"]
    for g, m, label in rows:
        d = decs[g, m]
        w = d["window_mean"]
        out.append(f"| {label} ({d['mass']:.4g} kg) | {w['measured']:.2f} | {w['passive']:.2f} "
                   f"({w['passive_muscle']:.2f} + {w['passive_joint']:.2f}) | {pc.fmt_value(w['active_flexor'], '.2f')} "
                   f"({share(w['active_flexor'], w['measured']):.0f} %) | {pc.fmt_value(w['active_extensor'], '.2f')} |")
    out.append("")
    for g, m, label in rows:
        lo, hi = decs[g, m]["min_loaded_stretch"], decs[g, m]["max_fiber_stretch"]
        out.append(f"* fiber length [l0], smallest while loaded (MTU force ≥ {LOADED:g} F_max) – largest over the cycle, {label}: " +
                   ", ".join(f"{pc.SHORT[k]} {lo[k]:.2f}–{hi[k]:.2f}" for k in MUSCLES))
    return out


def peak_force_lines(decs: Mapping) -> list[str]:
    cols = (("default", "subject"), ("rajagopal2016", "subject"), ("default", "paper_model"))
    out = ["", "| muscle | default cycle (falisse2019 subject 1, 62 kg) | rajagopal2016 (85.27 kg) | "
           "paper's model, default cycle |", "|---|---|---|---|"]
    for k in MUSCLES:
        out.append(f"| {k.replace('_', ' ')} | " + " | ".join(
            f"{decs[c]['peak_force'][k]:.0f} N at {decs[c]['peak_phase'][k]:.0f} %" for c in cols) + " |")
    out.append("")
    for c in cols:
        d = decs[c]
        out.append(f"* {c[0]}, {c[1]}: hip moment in {EARLY_STANCE[0]:g}–{EARLY_STANCE[1]:g} % GC, mean [N·m]: measured "
                   f"{pc.fmt_value(d['early_stance_measured'], '.1f')}; " +
                   ", ".join(f"{pc.SHORT[k]} {pc.fmt_value(d['early_stance_moment'][k], '.1f')}" for k in MUSCLES))
    return out


def paper_arm_lines(cals: Mapping) -> list[str]:
    """The calibrated paper's model's hip moment arms at +30° hip flexion, knee 0° and 60° [mm]."""
    from exotendon import geometry

    out = [""]
    for g, glabel in GAITS:
        c = cals[g, "paper_model"]
        arms = geometry.moment_arms(np.radians([30.0, 30.0]), np.radians([0.0, 60.0]), c.geometry).hip
        a = 1000.0 * np.abs(np.asarray(arms, dtype=float))
        names = list(c.muscles.names)
        out.append(f"* calibrated paper's model ({glabel}), |hip moment arm| at +30° hip / knee 0°, 60° [mm]: " +
                   ", ".join(f"{pc.SHORT[k]} {a[names.index(k), 0]:.1f}, {a[names.index(k), 1]:.1f}" for k in MUSCLES))
    return out


def optimum_lines(cals: Mapping) -> list[str]:
    from exotendon import sweep

    rows = (("default", "subject", "default cycle, subject anatomy"),
            ("default", "paper_model", "default cycle, paper's model"),
            ("rajagopal2016", "subject", "rajagopal2016, subject anatomy"))
    out = ["", "| | `seed` (the paper's rule, bounded) | `static_optimization` (0 ≤ a ≤ 1) |", "|---|---|---|"]
    notes = []
    for g, m, label in rows:
        cells = []
        for mode in pc.MODES:
            ds = sweep(cals[g, m], COARSE, redistribution=mode)
            opt = ds["optimal_stiffness"]
            e0 = float(ds["total_metabolic_energy"].values[0])
            cells.append(optimum_cell(float(opt), float(opt.attrs["metabolic_energy"]), e0,
                                      show_e0=mode == "static_optimization"))
            notes.append(f"{label}, {mode}: {100 * float(ds['optimal_feasible_fraction']):.0f} % of the samples "
                         f"feasible at J*; J = 0 energy {e0:.2f} J")
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return out + [""] + [f"* {n}" for n in notes]


def main(argv: Sequence[str] | None = None) -> None:
    """``[--no-seeds]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    t0 = time.process_time()
    cycles = gaits()
    cals = calibrations(cycles)
    decs = decompositions(cals)
    lines = [f"Run {pc.stamp()}: `python scripts/anatomy_doc_numbers.py{' --no-seeds' if '--no-seeds' in argv else ''}`.",
             "", "## Fits (calibrate, seed 0)", *fit_tables(cals), *factor_lines(cals)]
    if "--no-seeds" not in argv:
        lines += ["", "## Seed spread (min–max (mean ± sd))", *seed_lines(cycles, cals)]
    lines += ["", "## Passive / active decomposition, 35–65 % GC, static optimization, J = 0 [N·m]",
              *decomposition_lines(decs),
              "", "## Peak MTU forces at J = 0 (static optimization, seed 0)", *peak_force_lines(decs),
              "", "## The paper's model's calibrated moment arms", *paper_arm_lines(cals),
              "", "## The sweep's optimum (0:10:1000 N·m/rad, θ_e = 0, continuous optimum)", *optimum_lines(cals),
              "", f"(CPU {time.process_time() - t0:.0f} s)"]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
