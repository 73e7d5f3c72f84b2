"""The numbers of docs/energy.md's "Energy against stiffness under each model", from the current code.

For the default calibration (``calibrate(gait)``, seed 0) of the built-in cycle and of
rajagopal2016 (``read_gait(EXOTENDON_SHARED_DATA / "rajagopal2016_walk")``), the default sweep grid
(0:10:1000 N·m/rad) in both redistribution modes, compared under every metabolic model as
``exotendon run`` does (``energy_comparison.study_comparison``: each model's optimum searched
again on a fine grid between the grid minimum's neighbours). Prints the markdown table, the
static-optimization line and the kernel's continuous luo2022 optimum beside the comparison's.

With ``--probes`` (needs the ``opensim`` package) also the table "With the paper's curves": OpenSim
4.6's metabolics probes at the states of the default calibration's sweep at J = 0, term by term.

Run: ``python scripts/energy_doc_numbers.py [--probes]`` (≈ 10 s of CPU without the probes). Helpers from
scripts/anatomy_doc_numbers.py (the gaits) and scripts/paper_claims.py (stamp, formatting).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import anatomy_doc_numbers as adn  # noqa: E402  (the script directory, also when imported by path)
import paper_claims as pc  # noqa: E402

LABELS = {"default": "default cycle (Falisse 2019 subject 1)", "rajagopal2016": "rajagopal2016_walk"}


def compared(cal, mode: str):
    """The sweep of ``cal`` on the default grid in ``mode``, with every metabolic model."""
    from exotendon import sweep
    from exotendon.energy_comparison import study_comparison

    return study_comparison(sweep(cal, adn.COARSE, redistribution=mode), cal)


def probe_lines(cal) -> list[str]:
    """docs/energy.md "With the paper's curves": OpenSim's probes at the states of ``cal``'s sweep
    at J = 0 (seed rule), max |OpenSim − exotendon| in % of each muscle's peak total power."""
    from exotendon import sweep
    from exotendon import opensim as oi
    from exotendon.opensim.metabolics import PROBE_TERMS, compare_metabolic_probes, sweep_states

    import opensim as osim

    osim.Logger.removeFileSink()  # no opensim.log in the working folder
    ds = sweep(cal, [0.0])
    c = compare_metabolic_probes(oi.spec_from_calibration(cal), sweep_states(ds, cal, 0.0), cal.muscles)
    d = c["max_difference_percent"]
    out = [f"curves {cal.settings.curves!r}, J = 0, seed rule:", "",
           "| model | term | " + " | ".join(m.replace("_", " ") for m in adn.MUSCLES) + " |",
           "|---|---|" + "---|" * len(adn.MUSCLES)]
    for model in d["metabolic_model"].values:
        first = True
        for term in [*(t for t in PROBE_TERMS[str(model)] if t != "total"), "minimum_heat", "total"]:
            row = d.sel(metabolic_model=model, term=term)
            if np.isnan(row.values).all():
                continue
            out.append(f"| {model if first else ''} | {term} | " +
                       " | ".join(_pct(float(row.sel(muscle=m))) for m in adn.MUSCLES) + " |")
            first = False
    return out


def _pct(x: float) -> str:
    return "0" if x == 0.0 else (f"{x:.2g}" if x < 0.01 else f"{x:.3g}" if x < 1 else f"{x:.1f}")


def main() -> None:
    from exotendon import calibrate

    t0 = time.process_time()
    cycles = adn.gaits()
    cals = {g: calibrate(cycles[g], seed=0) for g in cycles}
    lines = [f"Run {pc.stamp()}: `python scripts/energy_doc_numbers.py{' --probes' if '--probes' in sys.argv else ''}`.", "",
             "| subject | model | energy at J = 0 (J) | J* (N·m/rad) | energy at J* (J) | change at J* |",
             "|---|---|---|---|---|---|"]
    so_lines, kernel_lines = [], []
    for g, cal in cals.items():
        for mode in pc.MODES:
            ds = compared(cal, mode)
            models = [str(m) for m in ds["metabolic_model"].values]
            if mode == "seed":
                for i, m in enumerate(models):
                    row = ds.sel(metabolic_model=m)
                    lines.append(f"| {LABELS[g] if i == 0 else ''} | {m} | "
                                 f"{float(row['metabolic_energy_at_zero_by_model']):.2f} | "
                                 f"{float(row['optimal_stiffness_by_model']):.2f} | "
                                 f"{float(row['optimal_metabolic_energy_by_model']):.2f} | "
                                 f"{pc.fmt_value(float(row['optimal_change_percent_by_model']), '+.2f')} % |")
            else:
                js = " / ".join(f"{float(ds['optimal_stiffness_by_model'].sel(metabolic_model=m)):.2f}" for m in models)
                ch = " / ".join(pc.fmt_value(float(ds["optimal_change_percent_by_model"].sel(metabolic_model=m)), "+.2f")
                                for m in models)
                so_lines.append(f"* {LABELS[g]}, static_optimization: J* = {js} N·m/rad, {ch} % ({' / '.join(models)})")
            kernel_lines.append(f"* {LABELS[g]}, {mode}: luo2022 J* {float(ds['optimal_stiffness_by_model'].sel(metabolic_model='luo2022')):.2f} "
                                f"(comparison, fine grid) vs the kernel's continuous {float(ds['optimal_stiffness']):.2f} N·m/rad")
    if "--probes" in sys.argv:
        kernel_lines += ["", "## OpenSim's probes at the default sweep's states (needs opensim)", "",
                         *probe_lines(cals["default"])]
    print("\n".join(lines + [""] + so_lines + [""] + kernel_lines + ["", f"(CPU {time.process_time() - t0:.0f} s)"]))


if __name__ == "__main__":
    main()
