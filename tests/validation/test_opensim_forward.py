"""Forward simulation of the exported, assisted model in OpenSim (issue 14, exotendon.opensim.forward).

One short calibration of the built-in cycle with OpenSim's muscle curves (``curves="degroote2016"``,
so the exported muscles are exotendon's), the sweep's activations at one stiffness drive
OpenSim's muscles over one cycle, and the run must reproduce the measured hip angle and
exotendon's muscle forces. A control run with halved activations must fail the same checks (the
checks can fail). ``exotendon verify-opensim`` runs the same from the command line.

Needs the optional ``opensim`` package (CI has it): the module is skipped without it.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

osim = pytest.importorskip("opensim")

from exotendon.cli import main  # noqa: E402
from exotendon.opensim import forward  # noqa: E402
from exotendon.opensim.export import spec_from_calibration  # noqa: E402
from tests.session_cache import fingerprint  # noqa: E402

#: Near the default cycle's optimum J* (≈ 30 N·m/rad), where the seed rule unloads the flexors.
STIFFNESS = 30.0
#: The PD feedback only corrects the integration's drift: measured ~2 % of the RMS hip moment.
FEEDBACK_SHARE_BOUND = 0.10


@pytest.fixture(scope="module")
def calibration(degroote2016_short_calibration):
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString("error")
    # a short optimizer run: the check is OpenSim vs exotendon on the same parameters, not the fit
    # (root conftest.py, once per session: calibrate(load_gait(), CalibrationSettings(maxiter=20),
    # model=ModelSettings(curves="degroote2016")), also used by test_opensim_metabolics.py)
    return degroote2016_short_calibration


@pytest.fixture(scope="module")
def states(degroote2016_short_states):
    # root conftest.py: sweep(degroote2016_short_calibration, [0.0, 30.0])
    assert STIFFNESS == 30.0 and degroote2016_short_states["stiffness"].values.tolist() == [0.0, STIFFNESS]
    return degroote2016_short_states


@pytest.fixture(scope="module")
def run(calibration, states):
    return forward.forward_simulation(calibration, states, STIFFNESS)


def forward_inputs(calibration, sweep, stiffness, options=None):
    """Fingerprint of everything ``forward.forward_simulation(calibration, sweep, stiffness,
    options)`` reads (the export spec, the gait's angles and stride time, the sweep's row at
    ``stiffness``: forces, moments, activations, times and the attrs it uses; the options), or
    None where that is not one row of the sweep's grid. Two calls with the same fingerprint
    integrate the same model with the same inputs: the same run, bit for bit."""
    grid = np.asarray(sweep["stiffness"].values, dtype=float)
    k = np.flatnonzero(np.isclose(grid, float(stiffness), rtol=0.0, atol=1e-9))
    if k.size != 1:
        return None
    row = sweep.isel(stiffness=int(k[0]))
    gait = calibration.gait
    try:
        return fingerprint(
            spec_from_calibration(calibration), float(stiffness), forward.ForwardOptions() if options is None else options,
            np.asarray(gait.hip_angle), np.asarray(gait.knee_angle), float(gait.stride_time),
            {name: np.asarray(row[name].values) for name in
             ("mtu_force", "assistance_moment", "biological_moment", "activation", "time", "cycle")},
            {name: sweep.attrs.get(name) for name in ("engagement_angle", "stride_time", "curves")})
    except TypeError:  # something the fingerprint cannot read: not shared
        return None


def test_forward_run_reproduces_the_hip_angle_and_the_forces(run):
    assert float(run["hip_angle_rms_error"]) < forward.HIP_ANGLE_RMS_BOUND
    assert float(run["force_error_percent"].max()) < forward.FORCE_BOUND_PERCENT, run["force_error_percent"].values
    assert float(run["hip_feedback_share"]) < FEEDBACK_SHARE_BOUND


def test_the_spring_acts_in_the_forward_run(run, states):
    """The EET moment along the run is eq. (20) at the run's hip angle, and it is not zero."""
    q = run["hip_angle"].values
    np.testing.assert_allclose(run["spring_moment"].values, STIFFNESS * np.maximum(0.0 - q, 0.0), rtol=1e-12)
    assert float(run["spring_moment"].max()) > 5.0


def test_opensim_muscles_supply_what_exotendons_muscles_supply(run):
    """OpenSim's muscles + EET in the forward run give the hip moment exotendon's muscles + spring
    supply (target − residual), within 5 % of its peak: the prescribed residual is all that the
    run adds besides the external load and the small feedback."""
    supplied = run["hip_target_moment"] - run["hip_residual_moment"]
    peak = float(np.abs(supplied).max())
    assert float(np.abs(run["hip_muscle_moment"] + run["spring_moment"] - supplied).max()) < 0.05 * peak


def test_the_run_records_its_integrator_and_refuses_unknown_ones(run):
    """The default integration is CPodes at 1e-8 (docs/opensim.md, 'Why CPodes'), recorded in the
    run's attrs; an unknown method is a ParameterError before anything is integrated."""
    from exotendon.errors import ParameterError

    assert (run.attrs["integrator"], run.attrs["integrator_accuracy"]) == ("cpodes", 1e-8)
    assert set(forward.INTEGRATORS) == {"cpodes", "runge_kutta_merson"}
    for name, method in forward.INTEGRATORS.items():  # each choice names a Manager method of OpenSim 4.6
        assert isinstance(getattr(osim.Manager, f"IntegratorMethod_{method}"), int), name
    with pytest.raises(ParameterError, match="integrator"):
        forward.ForwardOptions(integrator="euler")


def test_halved_activations_fail_the_checks(calibration, states):
    """Control: OpenSim driven by half of exotendon's activations misses the forces by far more
    than 5 % and the feedback has to carry a large share of the hip moment."""
    wrong = states.copy()
    wrong["activation"] = 0.5 * states["activation"]
    bad = forward.forward_simulation(calibration, wrong, STIFFNESS)
    assert float(bad["force_error_percent"].max()) > 4 * forward.FORCE_BOUND_PERCENT
    assert float(bad["hip_feedback_share"]) > 3 * FEEDBACK_SHARE_BOUND


def test_verify_opensim_command_writes_its_outputs(calibration, states, run, tmp_path, capsys, monkeypatch,
                                                  record_property, figures_drawn_small):
    # The command simulates J = 30 on the saved calibration: the same run as ``run`` (the same
    # calibration after its JSON round trip, the same sweep row at 30 N·m/rad). Its
    # forward_simulation call is given ``run`` where its inputs are bit-identical to ``run``'s
    # (forward_inputs) instead of integrating the same ~1 CPU-s cycle a second time; any other
    # call integrates as usual. Everything else of the command runs as it is (its figure drawn in
    # full at a small dpi: the test reads which files were written, not their pixels).
    shared = {forward_inputs(calibration, states, STIFFNESS): run}
    real = forward.forward_simulation
    reused = []

    def forward_simulation(cal, sweep, stiffness=0.0, options=None):
        key = forward_inputs(cal, sweep, stiffness, options)
        if key is not None and key in shared:
            reused.append(float(stiffness))
            return shared[key].copy(deep=True)
        return real(cal, sweep, stiffness, options)

    monkeypatch.setattr(forward, "forward_simulation", forward_simulation)
    cal_file = tmp_path / "calibration.json"
    calibration.save(cal_file)
    out = tmp_path / "verify"
    assert main(["verify-opensim", "--calibration", str(cal_file), "--stiffness", str(STIFFNESS), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == sorted(
        ["verify_opensim.json", "verify_opensim.nc", "verify_opensim.png"])
    summary = json.loads((out / "verify_opensim.json").read_text())
    (row,) = summary["runs"]
    assert row["stiffness_nm_per_rad"] == STIFFNESS and row["within_bounds"]
    assert row["hip_angle_rms_error_deg"] < math.degrees(forward.HIP_ANGLE_RMS_BOUND)
    assert "hip RMS" in capsys.readouterr().out
    record_property("forward_run_shared_with_the_run_fixture", reused == [STIFFNESS])
    # bad input: one line, exit 2, nothing written
    assert main(["verify-opensim", "--stiffness", "-1", "--out", str(tmp_path / "no")]) == 2
    assert not (tmp_path / "no").exists()
