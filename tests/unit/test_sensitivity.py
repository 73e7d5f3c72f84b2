"""Global sensitivity (issue 15): the inputs and their sampled space, the perturbed model (the
nominal values give back the nominal model; each muscle keeps its moment), the Sobol machinery
on a function with known indices, and the J* of a sample against the sweep's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exotendon.errors import ParameterError
from exotendon.global_sensitivity import SensitivitySettings, sample_inputs, sobol_indices, top_inputs
from exotendon.global_sensitivity.evaluate import evaluate_rows, perturbed_calibration
from exotendon.global_sensitivity.inputs import SensitivityInput, default_inputs, problem, to_values
from exotendon.population.energy_map import energy_map


def test_inputs_have_ranges_and_sources():
    inputs = default_inputs()
    assert len(inputs) == 16 and len({i.name for i in inputs}) == 16
    assert all(i.low < i.high and i.source for i in inputs)
    p = problem(inputs)
    factors = [i for i in inputs if i.log]
    assert all(b == [math.log(i.low), math.log(i.high)] for i, b in zip(inputs, p["bounds"]) if i.log)
    assert all(b == [i.low, i.high] for i, b in zip(inputs, p["bounds"]) if not i.log)
    assert all(i.low * i.high == pytest.approx(1.0) for i in factors if i.kind == "strength")  # ×2/3 … ×1.5
    x = sample_inputs(SensitivitySettings(base_samples=16), inputs)
    assert x.shape == (16 * 18, 16)
    v = to_values(inputs, x)
    lows = np.array([i.low for i in inputs])
    highs = np.array([i.high for i in inputs])
    assert np.all(v >= lows - 1e-12) and np.all(v <= highs + 1e-12)
    with pytest.raises(ParameterError):
        SensitivitySettings(base_samples=1000)  # not a power of 2


def test_sobol_indices_of_a_known_function():
    # y = 2 x1 + x2 with x1, x2, x3 ~ U(0, 1): S1 = ST = 4/5, 1/5, 0
    inputs = tuple(SensitivityInput(f"x{k}", "engagement_angle", None, 0.0, 1.0, "1", False, "test")
                   for k in (1, 2, 3))
    settings = SensitivitySettings(base_samples=1024, resamples=200)
    x = sample_inputs(settings, inputs)
    r = sobol_indices(2.0 * x[:, 0] + x[:, 1], inputs, settings)
    np.testing.assert_allclose(r["S1"], [0.8, 0.2, 0.0], atol=0.05)
    np.testing.assert_allclose(r["ST"], [0.8, 0.2, 0.0], atol=0.05)
    assert np.all(r["S1"] - r["S1_conf"] <= r["ST"] + r["ST_conf"])
    # an interaction x1·x3 only: its first-order index is ~0, its total is not
    r = sobol_indices((x[:, 0] - 0.5) * (x[:, 2] - 0.5), inputs, settings)
    assert r["S1"][0] < 0.05 and r["ST"][0] > 0.9 and r["ST"][2] > 0.9
    with pytest.raises(ParameterError):
        sobol_indices(np.full(x.shape[0], np.nan), inputs, settings)


def _nominal_values(cal, inputs):
    return np.array([1.0 if i.log else {"tendon_strain": 0.049, "electromechanical_delay": cal.step_h.delay,
                                         "engagement_angle": 0.0}[i.kind] for i in inputs])


def test_nominal_values_give_the_nominal_model(default_calibration):
    # every input but the delay (applied on a 1 ms grid, so not exactly the calibrated 98.95 ms)
    inputs = tuple(i for i in default_inputs() if i.kind != "electromechanical_delay")
    values = _nominal_values(default_calibration, inputs)
    cal = perturbed_calibration(default_calibration.to_dict(), inputs, values)
    grid = np.arange(0.0, 201.0, 20.0)
    a = energy_map(default_calibration, grid, [0.0])
    b = energy_map(cal, grid, [0.0])
    np.testing.assert_allclose(b.total, a.total, rtol=1e-9)
    assert abs(b.optimum_stiffness[0] - a.optimum_stiffness[0]) < 1e-6


def test_the_delay_shifts_the_step_h_activation(default_calibration):
    from exotendon.emg import delay_envelopes

    inputs = tuple(i for i in default_inputs() if i.kind == "electromechanical_delay")
    d, period = default_calibration.step_h.delay, default_calibration.gait.stride_time
    cal = perturbed_calibration(default_calibration.to_dict(), inputs, [0.060])
    shift = (round(0.060 / 0.001) * 0.001 - d) % period  # 38.95 ms earlier = (T − 38.95 ms) later
    a0 = default_calibration.timeseries["step_h_activation"].values
    expected = delay_envelopes(a0, shift, period)  # a = o + (1 − o) g e(t − d) is affine in e
    # two linear interpolations (d, then the shift) against one: within 2 % of the peak
    assert np.max(np.abs(cal.timeseries["step_h_activation"].values - expected)) < 0.02 * a0.max()
    assert np.max(np.abs(cal.timeseries["step_h_activation"].values - a0)) > 0.1 * a0.max()


def test_each_muscle_keeps_its_moment(default_calibration):
    inputs = tuple(i for i in default_inputs() if i.kind != "electromechanical_delay")  # the calibrated delay
    names = [i.name for i in inputs]
    values = _nominal_values(default_calibration, inputs)
    values[names.index("moment_arm_scale")] = 1.1
    values[names.index("strength_gluteus_maximus")] = 1.3
    cal = perturbed_calibration(default_calibration.to_dict(), inputs, values)
    nominal_arm = default_calibration.geometry.moment_arms(default_calibration.gait.hip_angle,
                                                           default_calibration.gait.knee_angle)[0]
    arm = cal.geometry.moment_arms(cal.gait.hip_angle, cal.gait.knee_angle)[0]
    np.testing.assert_allclose(arm, 1.1 * nominal_arm, rtol=1e-12)  # every moment arm × 1.1
    np.testing.assert_allclose(cal.timeseries["mtu_force"].values * arm,
                               default_calibration.timeseries["muscle_moment"].values, rtol=1e-12)
    ratio = cal.muscles["gluteus_maximus"].max_isometric_force / default_calibration.muscles["gluteus_maximus"].max_isometric_force
    assert math.isclose(ratio, 1.3, rel_tol=1e-12)
    assert cal.muscles["hamstrings"] == default_calibration.muscles["hamstrings"]


def test_sample_optimum_against_the_sweep(default_calibration):
    from exotendon.stiffness_sweep import sweep

    inputs = default_inputs()
    x = to_values(inputs, sample_inputs(SensitivitySettings(base_samples=4), inputs))
    grid = np.arange(0.0, 401.0, 20.0)
    rows = [x[0], x[-1]]
    ds = evaluate_rows(rows, default_calibration.to_dict(), inputs, grid, 20.0)
    assert (ds["error"].values == "").all()
    for s, row in enumerate(rows):
        cal = perturbed_calibration(default_calibration.to_dict(), inputs, row)
        ref = sweep(cal, stiffness=grid, engagement_angle=float(row[-1]))
        # the sensitivity's one-pass zoom (1 N·m/rad, then the parabola) vs the bounded scalar search
        assert abs(float(ds["optimal_stiffness"][s]) - float(ref["optimal_stiffness"])) < 1.0
        e = ref["metabolic_energy"].values
        np.testing.assert_allclose(ds["muscle_energy_change"].values[s], e[1] - e[0], rtol=1e-9)


def test_top_inputs_orders_by_total_index():
    import xarray as xr

    ds = xr.Dataset({k: (("output", "input"), [[0.1, 0.5, 0.3]]) for k in ("S1", "S1_conf", "ST", "ST_conf")},
                    coords={"output": ["optimal_stiffness"], "input": ["a", "b", "c"]})
    assert [r["input"] for r in top_inputs(ds)] == ["b", "c", "a"]
