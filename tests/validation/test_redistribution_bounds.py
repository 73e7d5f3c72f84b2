"""Issue 11, sweep side, on real data: the bounded seed rule never leaves [0, 1]; static
optimization's ``feasible`` means balanced and in bounds, and every sample converges or is
flagged; the continuous optimum with its feasible fraction; the knee-moment change is reported.

The default cycle (``default_calibration``) and the held-out rajagopal2016 walk (its reader's
defaults, nothing tuned).
"""

from __future__ import annotations

import numpy as np
import pytest

from exotendon.stiffness_sweep import DEFAULT_CONSISTENCY_TOLERANCE, sweep

GRID = np.arange(0.0, 1001.0, 50.0)


@pytest.fixture(scope="module", params=["default", "rajagopal2016"])
def calibration(request, default_calibration):
    if request.param == "default":
        return default_calibration
    # root conftest.py: calibrate(read_gait(shared_data / "rajagopal2016_walk")), once per session
    return request.getfixturevalue("rajagopal2016_calibration")


def test_seed_sweep_0_to_1000_stays_in_bounds_with_flagged_shortfall(calibration):
    ds = sweep(calibration, GRID)
    a = ds["activation"].values
    a0 = calibration.timeseries["activation"].values
    ok0 = np.all((a0 >= -1e-6) & (a0 <= 1 + 1e-6))
    rows = slice(0, None) if ok0 else slice(1, None)  # J = 0 is the calibration itself
    assert a[rows].min() >= -1e-6 and a[rows].max() <= 1 + 1e-6
    feasible, shortfall = ds["feasible"].values, ds["shortfall"].values
    assert np.all(shortfall[1:][~feasible[1:]] != 0.0)
    np.testing.assert_array_equal(shortfall[feasible], 0.0)
    total = (ds["assistance_moment"] + ds["muscle_moment"].sum("muscle") + ds["passive_moment"]
             + ds["shortfall"]).transpose("stiffness", "cycle").values
    np.testing.assert_allclose(total, np.broadcast_to(ds["calibrated_hip_moment"].values, total.shape), atol=1e-9)
    assert ds["converged"].values.all()


def test_static_optimization_feasible_means_balanced_and_in_bounds(calibration):
    ds = sweep(calibration, GRID, redistribution="static_optimization")
    a = ds["activation"].values
    feasible = ds["feasible"].values
    inside = np.all((a >= -1e-6) & (a <= 1 + 1e-6), axis=1)
    assert not np.any(feasible & ~inside)
    err = (ds["target_hip_moment"] - ds["muscle_moment"].sum("muscle") - ds["assistance_moment"]
           - ds["passive_moment"]).transpose("stiffness", "cycle").values
    assert np.max(np.abs(err[feasible])) <= 1e-9
    # every sample converges to the tolerance or is flagged; with the pin of a fiber stalled on
    # luo2022's passive step, every sample of both datasets converges; any unconverged one
    # would sit on the step (l̃ within 1 % of 1)
    residual = ds["sample_consistency_residual"].values
    converged = ds["converged"].values
    np.testing.assert_array_equal(converged, residual <= DEFAULT_CONSISTENCY_TOLERANCE)
    assert converged.all(), int((~converged).sum())
    l0 = np.asarray(calibration.muscles.arrays().optimal_fiber_length)[None, :, None]
    at_step = np.any(np.abs(ds["fiber_length"].values / l0 - 1.0) <= 1e-2, axis=1)
    assert np.all(at_step[~converged])


def test_optimum_reported_with_feasible_fraction_and_knee_change(calibration):
    for mode in ("seed", "static_optimization"):
        ds = sweep(calibration, GRID, redistribution=mode)
        j_star = float(ds["optimal_stiffness"])
        frac = float(ds["optimal_feasible_fraction"])
        one = ds if j_star == 0.0 else sweep(calibration, [0.0, j_star], redistribution=mode)
        assert frac == pytest.approx(float(one["feasible"].sel(stiffness=j_star).mean()))
        change = ds["knee_moment_change"]
        np.testing.assert_array_equal(change.sel(stiffness=0.0).values, 0.0)
        knee = ds["muscle_knee_moment"].sum("muscle") - ds["muscle_knee_moment"].sum("muscle").sel(stiffness=0.0)
        np.testing.assert_allclose(change.values, knee.transpose("stiffness", "cycle").values, atol=1e-12)
