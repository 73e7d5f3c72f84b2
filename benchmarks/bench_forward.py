"""OpenSim forward simulation (``exotendon.opensim.forward``): CPodes vs Runge-Kutta-Merson (prints only).

The problem: :func:`~exotendon.opensim.forward.forward_simulation` of one cycle of the
default gait at J = 30 N·m/rad, on the short calibration with OpenSim's curves that
tests/validation/test_opensim_forward.py uses (``calibrate(load_gait(),
CalibrationSettings(maxiter=20), model=ModelSettings(curves="degroote2016"))``, computed once
and not timed), with exotendon's activations and, as the negative control of that test, half
of them. Each run is timed in CPU seconds of this process (the same code path, only
``ForwardOptions.integrator`` / ``accuracy`` differ):

* ``cpodes`` at 1e-8 (the default since issue 9);
* ``runge_kutta_merson`` at 1e-6 (the default before, OpenSim's Manager default method);
* ``runge_kutta_merson`` at 1e-8, the reference the other two are compared with.

Printed per run: CPU seconds, the ratio to the default's, and per output variable over the
cycle max |x − x_ref| / max |x_ref|, and the checks the test reads (hip angle RMS error, max force
error, feedback share). Runtime ≈ 40 CPU s (the two explicit runs take most of it).

Run: /work/venv/bin/python benchmarks/bench_forward.py
"""

from __future__ import annotations

import math
import time

import numpy as np


def main() -> None:
    import opensim as osim

    from exotendon.calibration import CalibrationSettings, ModelSettings, calibrate
    from exotendon.gait import load_gait
    from exotendon.opensim import forward
    from exotendon.stiffness_sweep import sweep

    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    calibration = calibrate(load_gait(), CalibrationSettings(maxiter=20), model=ModelSettings(curves="degroote2016"))
    states = sweep(calibration, [0.0, 30.0])
    halved = states.copy()
    halved["activation"] = 0.5 * states["activation"]
    runs = {"cpodes 1e-8 (default)": forward.ForwardOptions(),
            "runge_kutta_merson 1e-6 (before)": forward.ForwardOptions(integrator="runge_kutta_merson", accuracy=1e-6),
            "runge_kutta_merson 1e-8 (reference)": forward.ForwardOptions(integrator="runge_kutta_merson", accuracy=1e-8)}
    variables = ("hip_angle", "knee_angle", "mtu_force", "hip_feedback_moment", "knee_feedback_moment", "hip_muscle_moment")
    for label, data in (("activations", states), ("halved activations (control)", halved)):
        results, cpu = {}, {}
        for name, options in runs.items():
            start = time.process_time()
            results[name] = forward.forward_simulation(calibration, data, 30.0, options)
            cpu[name] = time.process_time() - start
        reference = results["runge_kutta_merson 1e-8 (reference)"]
        default = cpu["cpodes 1e-8 (default)"]
        print(f"\n{label}: J = 30 N·m/rad")
        for name, ds in results.items():
            moved = {v: float(np.max(np.abs(ds[v].values - reference[v].values)) / np.max(np.abs(reference[v].values)))
                     for v in variables}
            print(f"  {name:36s} {cpu[name]:6.2f} CPU-s ({cpu[name] / default:5.2f} × default)  "
                  f"hip RMS {math.degrees(float(ds['hip_angle_rms_error'])):.5f}°, "
                  f"max force error {float(ds['force_error_percent'].max()):.4f} %, "
                  f"feedback share {float(ds['hip_feedback_share']):.5f}")
            print("    max |Δ| / peak vs reference: " + ", ".join(f"{v} {m:.1e}" for v, m in moved.items()))


if __name__ == "__main__":
    main()
