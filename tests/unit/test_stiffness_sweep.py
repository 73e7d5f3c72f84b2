"""Unit tests of the stiffness sweep (SPEC §5–6): invariants, schema, exactness at J = 0."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import xarray as xr

from exotendon.calibration import CalibrationSettings, ModelSettings, calibrate
from exotendon.errors import ParameterError
from exotendon.gait import load_gait
from exotendon.names import BIARTICULAR, MUSCLES
from exotendon.numerics import periodic_derivative
from exotendon import stiffness_sweep as S
from exotendon.spring import LinearTorsionalSpring
from exotendon.stiffness_sweep import (
    DEFAULT_STIFFNESS,
    SweepSettings,
    optimal_stiffness,
    sweep,
)

GRID = np.array([0.0, 50.0, 150.0, 300.0, 600.0, 1000.0])

#: Every variable of docs/architecture.md "Sweep result schema" with its dims and units.
SCHEMA = {
    "hip_angle": (("cycle",), "rad"),
    "knee_angle": (("cycle",), "rad"),
    "target_hip_moment": (("cycle",), "N·m"),
    "passive_moment": (("cycle",), "N·m"),
    "assistance_moment": (("stiffness", "cycle"), "N·m"),
    "biological_moment": (("stiffness", "cycle"), "N·m"),
    "muscle_moment": (("stiffness", "muscle", "cycle"), "N·m"),
    "muscle_knee_moment": (("stiffness", "muscle", "cycle"), "N·m"),
    "flexor_moment": (("stiffness", "cycle"), "N·m"),
    "extensor_moment": (("stiffness", "cycle"), "N·m"),
    "mdc": (("stiffness", "muscle", "cycle"), "1"),
    "mdc_window_mean": (("stiffness", "muscle"), "1"),
    "mtu_force": (("stiffness", "muscle", "cycle"), "N"),
    "activation": (("stiffness", "muscle", "cycle"), "1"),
    "fiber_length": (("stiffness", "muscle", "cycle"), "m"),
    "tendon_length": (("stiffness", "muscle", "cycle"), "m"),
    "mtu_length": (("stiffness", "muscle", "cycle"), "m"),
    "fiber_velocity": (("stiffness", "muscle", "cycle"), "m/s"),
    "fiber_power": (("stiffness", "muscle", "cycle"), "W"),
    "tendon_power": (("stiffness", "muscle", "cycle"), "W"),
    "mtu_power": (("stiffness", "muscle", "cycle"), "W"),
    "metabolic_power": (("stiffness", "muscle", "cycle"), "W"),
    "mtu_work": (("stiffness", "muscle", "work"), "J"),
    "fiber_work": (("stiffness", "muscle", "work"), "J"),
    "tendon_work": (("stiffness", "muscle", "work"), "J"),
    "knee_work": (("stiffness", "muscle", "work"), "J"),
    "joint_work": (("stiffness", "work"), "J"),
    "spring_work": (("stiffness", "work"), "J"),
    "metabolic_energy": (("stiffness", "muscle"), "J"),
    "total_metabolic_energy": (("stiffness",), "J"),
    "metabolic_rate": (("stiffness",), "W/kg"),
    "feasible": (("stiffness", "cycle"), "1"),
    "shortfall": (("stiffness", "cycle"), "N·m"),
    "consistency_residual": (("stiffness",), "N"),
    "optimal_stiffness": ((), "N·m/rad"),
    "metabolic_change_percent": (("stiffness",), "%"),
}
ATTRS = (
    "exotendon_version", "redistribution", "engagement_angle", "curves", "tendon", "pennation",
    "model_mass", "stride_time", "provenance", "parameters",
)


@pytest.fixture(scope="module")
def calibration():
    """A real (quickly, coarsely fitted) compliant-tendon calibration of the default cycle.

    Seed 2: a 3-generation fit is a near-random search, so which basin it lands in depends on the
    optimizer's random stream. Since the vectorized DE (issue 13) seed 0 lands at joint R² 0.22,
    where the iliopsoas fiber sits at l̃ = 0.9997 at 44 % GC: switched off, its fiber would cross
    the paper's passive-curve step at l̃ = 1 and its force rise, so the bounded seed rule keeps
    its activation (0.017) and the "flexors off" check below does not apply there. Seed 2
    reaches the R² 0.38 basin this fixture had before (the paper variant's optimum, R² 0.380).
    """
    return calibrate(load_gait(), CalibrationSettings(variant="paper", popsize=4, maxiter=3, seed=2))


@pytest.fixture(scope="module")
def rigid_calibration(calibration):
    """The same parameters evaluated with a rigid tendon (step-H forces are rigid-tendon)."""
    return dataclasses.replace(
        calibration, settings=calibration.settings.replace(tendon="rigid")
    )


@pytest.fixture(scope="module")
def seed_result(calibration):
    return sweep(calibration, GRID, redistribution="seed")


@pytest.fixture(scope="module")
def so_result(calibration):
    return sweep(calibration, GRID, redistribution="static_optimization")


@pytest.fixture(scope="module")
def so_rigid_result(rigid_calibration):
    return sweep(rigid_calibration, GRID, redistribution="static_optimization")


# ------------------------------------------------------------------------------------ schema
@pytest.mark.parametrize("result", ["seed_result", "so_result", "so_rigid_result"])
def test_schema(result, request):
    ds = request.getfixturevalue(result)
    for name, (dims, units) in SCHEMA.items():
        assert name in ds, name
        assert ds[name].dims == dims, name
        assert ds[name].attrs["units"] == units, name
        assert ds[name].attrs["long_name"], name
    for name in ds.data_vars:
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
    for key in ATTRS:
        assert key in ds.attrs, key
    params = json.loads(ds.attrs["parameters"])
    assert {"muscles", "geometry", "settings", "sweep"} <= set(params)
    np.testing.assert_array_equal(ds["stiffness"].values, GRID)
    assert list(ds["muscle"].values) == list(MUSCLES)
    assert list(ds["work"].values) == ["positive", "negative", "net"]
    assert ds["cycle"].values[0] == 0.0 and ds["cycle"].values[-1] < 100.0
    assert ds["time"].dims == ("cycle",)


# ------------------------------------------------------------------------------- seed mode
def test_seed_zero_stiffness_reproduces_calibration_exactly(calibration, seed_result):
    ts = calibration.timeseries
    d0 = seed_result.sel(stiffness=0.0)
    for name in ("muscle_moment", "mtu_force", "activation", "fiber_length", "fiber_velocity",
                 "metabolic_power"):
        np.testing.assert_array_equal(d0[name].values, ts[name].values, err_msg=name)
    assert float(d0["total_metabolic_energy"]) == pytest.approx(calibration.metrics.metabolic_energy, rel=1e-14)
    np.testing.assert_array_equal(d0["assistance_moment"].values, 0.0)
    assert float(d0["metabolic_change_percent"]) == 0.0


def test_seed_moment_invariance(calibration, seed_result):
    model = calibration.timeseries["model_hip_moment"].values * calibration.settings.model_mass
    total = (seed_result["assistance_moment"] + seed_result["muscle_moment"].sum("muscle")
             + seed_result["passive_moment"])
    # bounded rule: what the bounded muscles cannot take is the shortfall (0 where feasible)
    total = total + seed_result["shortfall"]
    np.testing.assert_allclose(total.values, np.broadcast_to(model, total.shape), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(seed_result["shortfall"].values[seed_result["feasible"].values], 0.0)
    # the force really produces the moment: F · arm = M
    arms = calibration.timeseries["muscle_moment"].values / np.where(
        calibration.timeseries["mtu_force"].values != 0, calibration.timeseries["mtu_force"].values, np.nan)
    prod = seed_result["mtu_force"].values * arms
    ok = np.isfinite(prod)
    np.testing.assert_allclose(prod[ok], seed_result["muscle_moment"].values[ok], rtol=1e-9, atol=1e-9)


def _calibration_in_bounds(calibration):
    """(N,) True where every calibrated activation (J = 0) is in [0, 1]: elsewhere the bounded
    rule first clips the baseline into the muscles' range (this coarse fixture has such samples)."""
    a = calibration.timeseries["activation"].values
    return np.all((a >= -1e-6) & (a <= 1 + 1e-6), axis=0)


def test_seed_flexors_unloaded_extensors_resist(calibration, seed_result):
    flex = seed_result["muscle_moment"].sel(muscle=["iliopsoas", "rectus_femoris"]).sum("muscle")
    # the flexor group's moment never grows with J (eq. 21–22) where the baseline is in range
    ok = _calibration_in_bounds(calibration) & seed_result["feasible"].values  # no clipping there
    ok = ok[1:] & ok[:-1]
    assert ok.any() and np.all(np.diff(flex.values, axis=0)[ok] <= 1e-9)
    assert float(seed_result["spring_work"].sel(work="positive").isel(stiffness=-1)) > 0.0


def test_seed_branches(calibration, seed_result):
    # eq. 21–22: where the spring exceeds the flexors' demand M_T, the flexors are off (0 N)
    # and the extensors add M_J − M_T of extension in their baseline proportions
    base = calibration.timeseries["muscle_moment"].values  # (M, N)
    m_t = base[:2].sum(axis=0)
    branch = seed_result["seed_branch"].values
    m_j = seed_result["assistance_moment"].values
    moment = seed_result["muscle_moment"].values
    resist = branch == 1
    assert resist.any() and (branch == 0).any()
    # bounded rule: "off" is zero activation (the flexors keep their passive force), and the
    # extensors add what the flexors' active parts could not take, M_J − (M_T − M_flexors)
    a_flex = seed_result["activation"].values[:, :2].transpose(0, 2, 1)[resist]
    np.testing.assert_allclose(a_flex, 0.0, atol=1e-6)
    ext = moment[:, 2:].sum(axis=1)
    flex = moment[:, :2].sum(axis=1)
    shortfall = seed_result["shortfall"].values
    expected = base[2:].sum(axis=0) - (m_j - (m_t - flex)) - shortfall
    np.testing.assert_allclose(ext[resist], np.broadcast_to(expected, ext.shape)[resist], atol=1e-9)
    absorb = (branch == 0) & seed_result["feasible"].values  # (no clipping) flexors supply M_T − M_J, extensors unchanged
    np.testing.assert_allclose(moment[:, :2].sum(axis=1)[absorb], (m_t - m_j - shortfall)[absorb], atol=1e-9)
    np.testing.assert_allclose(ext[absorb], np.broadcast_to(base[2:].sum(axis=0), ext.shape)[absorb], atol=1e-9)


def test_seed_feasible_means_activation_in_bounds(seed_result):
    a = seed_result["activation"].values
    inside = np.all((a >= -1e-6) & (a <= 1 + 1e-6), axis=1)
    # bounded rule: every activation of J > 0 is inside (J = 0 is the calibration, tested
    # above), so feasible means "no shortfall"
    assert GRID[0] == 0.0 and inside[1:].all()
    shortfall = seed_result["shortfall"].values
    np.testing.assert_array_equal(seed_result["feasible"].values[1:], (inside & (shortfall == 0.0))[1:])
    np.testing.assert_array_equal(shortfall[seed_result["feasible"].values], 0.0)
    # metabolic power uses max(a, 0): zero wherever a < 0
    neg = a < 0
    np.testing.assert_array_equal(seed_result["metabolic_power"].values[neg], 0.0)


# ------------------------------------------------------------------ static optimization
@pytest.mark.parametrize("result", ["so_result", "so_rigid_result"])
def test_static_optimization_balance(result, request):
    ds = request.getfixturevalue(result)
    total = ds["muscle_moment"].sum("muscle") + ds["assistance_moment"] + ds["passive_moment"]
    err = (ds["target_hip_moment"] - total).transpose("stiffness", "cycle").values
    feasible = ds["feasible"].values
    assert feasible.any()
    assert np.max(np.abs(err[feasible])) <= 1e-9
    np.testing.assert_allclose(err[~feasible], ds["shortfall"].values[~feasible], atol=1e-9)
    np.testing.assert_array_equal(ds["shortfall"].values[feasible], 0.0)


def test_static_optimization_rigid_is_consistent(so_rigid_result):
    np.testing.assert_array_equal(so_rigid_result["consistency_residual"].values, 0.0)
    a = so_rigid_result["activation"].values
    assert a.min() >= -1e-9 and a.max() <= 1 + 1e-9
    assert float(so_rigid_result["activation_mismatch"].max()) < 1e-9
    # rigid tendon: tendon length = slack length, no tendon work
    np.testing.assert_allclose(so_rigid_result["tendon_work"].values, 0.0, atol=1e-12)


def test_static_optimization_compliant_iteration_reports_residual(calibration, so_result):
    fmax = calibration.muscles.arrays().max_isometric_force
    res = so_result["consistency_residual"].values
    assert np.all(np.isfinite(res)) and np.all(res >= 0)
    # the luo2022 passive step (0.0238 F_max) bounds what a fixed point can reach; the iteration
    # gets within a few steps of it
    assert np.all(res < 0.0238 * fmax.max() * 5)
    assert so_result.attrs["iterations"] >= 1


def test_compliant_iteration_converges_with_smooth_curves():
    # degroote2016 has no passive step: the pointwise fixed point exists and is reached to any
    # tolerance; the hip balance stays exact at the converged forces
    cal = calibrate(load_gait(), CalibrationSettings(variant="paper", popsize=4, maxiter=3), model=ModelSettings(curves="degroote2016"))
    grid = [0.0, 100.0, 300.0, 1000.0]
    for tol in (1e-2, 1e-8):
        ds = sweep(cal, SweepSettings(redistribution="static_optimization", tolerance=tol, max_iterations=200),
                   stiffness=grid)
        assert np.all(ds["consistency_residual"].values <= tol)
        assert ds.attrs["iterations"] < 200
        total = ds["assistance_moment"] + ds["muscle_moment"].sum("muscle") + ds["passive_moment"]
        err = (ds["target_hip_moment"] - total).transpose("stiffness", "cycle").values
        feasible = ds["feasible"].values
        assert np.max(np.abs(err[feasible])) <= 1e-9


def test_pennated_model(calibration):
    # constant-thickness pennation (cos α varies): both modes balance and keep the identities
    cal = dataclasses.replace(
        calibration, settings=calibration.settings.replace(pennation="constant_thickness")
    )
    for mode in ("seed", "static_optimization"):
        ds = sweep(cal, [0.0, 200.0, 800.0], redistribution=mode)
        assert ds.attrs["pennation"] == "constant_thickness"
        np.testing.assert_allclose(ds["tendon_work"].sel(work="net").values, 0.0, atol=1e-9)
        if mode == "static_optimization":
            total = ds["assistance_moment"] + ds["muscle_moment"].sum("muscle") + ds["passive_moment"]
            err = (ds["target_hip_moment"] - total).transpose("stiffness", "cycle").values
            assert np.max(np.abs(err[ds["feasible"].values])) <= 1e-9
            assert np.all(np.isfinite(ds["consistency_residual"].values))


def test_knee_balance_requires_and_uses_knee(calibration):
    ds = sweep(calibration, [0.0, 200.0], redistribution="static_optimization", knee_balance=True)
    total = ds["muscle_moment"].sum("muscle") + ds["assistance_moment"] + ds["passive_moment"]
    err = (ds["target_hip_moment"] - total).transpose("stiffness", "cycle").values
    # the hip balance has priority: met wherever the hip alone is reachable
    assert np.max(np.abs(err - ds["shortfall"].values)) <= 1e-9
    np.testing.assert_array_equal(ds["muscle_knee_moment"].sel(muscle="iliopsoas").values, 0.0)
    gait = dataclasses.replace(calibration.gait, knee_moment=None)
    with pytest.raises(ParameterError, match="knee_moment"):
        sweep(dataclasses.replace(calibration, gait=gait), [0.0], redistribution="static_optimization",
              knee_balance=True)


# --------------------------------------------------------------------- common invariants
@pytest.mark.parametrize("result", ["seed_result", "so_result", "so_rigid_result"])
def test_mdc_sums_to_one(result, request):
    ds = request.getfixturevalue(result)
    s = ds["mdc"].sum("muscle").values
    active = np.abs(ds["muscle_moment"]).sum("muscle").values > 0
    np.testing.assert_allclose(s[active], 1.0, atol=1e-12)
    np.testing.assert_array_equal(s[~active], 0.0)
    window = (ds["cycle"] >= 35) & (ds["cycle"] <= 65)
    np.testing.assert_allclose(ds["mdc_window_mean"].values,
                               ds["mdc"].where(window, drop=True).mean("cycle").values, atol=1e-12)


@pytest.mark.parametrize("result", ["seed_result", "so_result", "so_rigid_result"])
def test_work_balances(result, request):
    ds = request.getfixturevalue(result)
    net = lambda v: ds[v].sel(work="net").values  # noqa: E731
    # elastic elements are conservative (power = −dE/dt): zero net work to round-off
    np.testing.assert_allclose(net("tendon_work"), 0.0, atol=1e-9)
    np.testing.assert_allclose(net("spring_work"), 0.0, atol=1e-9)
    for name in ("mtu_work", "fiber_work", "tendon_work", "knee_work", "joint_work", "spring_work"):
        pos, neg, tot = np.moveaxis(ds[name].values, -1, 0)
        np.testing.assert_allclose(pos + neg, tot, atol=1e-12)
        assert np.all(pos >= 0) and np.all(neg <= 0)


@pytest.mark.parametrize("result", ["seed_result", "so_result", "so_rigid_result"])
def test_mtu_power_is_joint_power(calibration, result, request):
    # analytic V_MT = −(arm_hip δ̇ + arm_knee η̇): −F_T V_MT = M_hip δ̇ + M_knee η̇ per sample
    ds = request.getfixturevalue(result)
    joint = (ds["muscle_moment"].values * calibration.gait.hip_velocity
             + ds["muscle_knee_moment"].values * calibration.gait.knee_velocity)
    np.testing.assert_allclose(ds["mtu_power"].values, joint, rtol=1e-9, atol=1e-9)


def test_mtu_work_is_fiber_plus_tendon(seed_result):
    # P_MT − P_M = −F_T dL_T/dt exactly per sample (no pennation); the tendon power −dE_T/dt
    # differs from it by the periodic-difference error only. Stated accuracy: with the smooth
    # calibrated forces (seed mode, J = 0) the net works agree to 0.1 % of the MTU's absolute work.
    ds = seed_result.sel(stiffness=0.0)
    net = lambda v: ds[v].sel(work="net").values  # noqa: E731
    scale = ds["mtu_work"].sel(work="positive").values - ds["mtu_work"].sel(work="negative").values
    assert np.all(np.abs(net("mtu_work") - net("fiber_work") - net("tendon_work")) <= 1e-3 * scale)


def test_tendon_energy_matches_analytic_luo2022():
    from exotendon.curves import get_curve_set
    from exotendon.parameters import luo2022_subject
    from exotendon.stiffness_sweep import tendon_energy

    m = luo2022_subject().arrays()
    eps = np.array([0.0, 0.01, 0.049, 0.1])
    lt = np.asarray(m.tendon_slack_length)[:, None] * (1.0 + eps)
    k = np.log(6.0) / 0.049  # luo2022 / DeGroote tendon: f_T = 0.2 (exp(k ε) − 1), f_T(0.049) = 1
    exact = (np.asarray(m.max_isometric_force) * np.asarray(m.tendon_slack_length))[:, None] * 0.2 * (
        (np.exp(k * eps) - 1.0) / k - eps)
    np.testing.assert_allclose(tendon_energy(lt, m, get_curve_set("luo2022")), exact, rtol=1e-8, atol=1e-15)


def test_tendon_energy_derivative_is_force(calibration, seed_result):
    from exotendon.curves import get_curve_set
    from exotendon.stiffness_sweep import tendon_energy

    arrays = calibration.muscles.arrays()
    curves = get_curve_set(calibration.settings.curves)
    lt = seed_result["tendon_length"].values[0]
    force = seed_result["mtu_force"].values[0]
    h = 1e-7
    fd = (tendon_energy(lt + h, arrays, curves) - tendon_energy(lt - h, arrays, curves)) / (2 * h)
    taut = force > 1.0  # away from the slack kink at L_T = L_s
    assert taut.sum() > 100
    np.testing.assert_allclose(fd[taut], force[taut], rtol=1e-5, atol=1e-3)
    np.testing.assert_array_equal(tendon_energy(np.asarray(arrays.tendon_slack_length)[:, None], arrays, curves), 0.0)


def test_spring_power_matches_moment_times_velocity(calibration, seed_result):
    # −dE/dt equals M_J δ̇ up to the periodic-difference error (kink of the one-sided spring)
    hip_velocity = calibration.gait.hip_velocity
    direct = seed_result["assistance_moment"].values * hip_velocity
    direct_pos = np.clip(direct, 0, None).sum(axis=-1) * calibration.gait.stride_time / direct.shape[-1]
    got = seed_result["spring_work"].sel(work="positive").values
    np.testing.assert_allclose(got, direct_pos, rtol=0.05, atol=1e-9)


def test_knee_work_only_biarticular(seed_result):
    for m in MUSCLES:
        w = seed_result["knee_work"].sel(muscle=m).values
        if m not in BIARTICULAR:
            np.testing.assert_array_equal(w, 0.0)


def test_assistance_is_spring_law(calibration, seed_result):
    hip = calibration.gait.hip_angle
    expected = np.multiply.outer(GRID, np.maximum(-hip, 0.0))
    np.testing.assert_allclose(seed_result["assistance_moment"].values, expected, rtol=1e-15, atol=0)
    np.testing.assert_allclose(seed_result["biological_moment"].values,
                               seed_result["target_hip_moment"].values - expected, atol=1e-12)
    ds = sweep(calibration, [100.0], engagement_angle=0.1)
    np.testing.assert_allclose(ds["assistance_moment"].values[0], 100.0 * np.maximum(0.1 - hip, 0.0))


def test_energy_and_optimum(seed_result, calibration):
    e = seed_result["metabolic_energy"].sum("muscle").values
    np.testing.assert_allclose(seed_result["total_metabolic_energy"].values, e, rtol=1e-14)
    rate = e / calibration.gait.stride_time / calibration.settings.model_mass
    np.testing.assert_allclose(seed_result["metabolic_rate"].values, rate, rtol=1e-14)
    opt = optimal_stiffness(GRID, e)
    # the continuous optimum: in the grid minimum's bracket, no worse than the grid minimum, and
    # its energy is that of a one-stiffness sweep at J* (the parabola estimate is opt)
    j_star = float(seed_result["optimal_stiffness"])
    i = opt.grid_index
    assert GRID[max(i - 1, 0)] <= j_star <= GRID[min(i + 1, GRID.size - 1)]
    e_star = seed_result["optimal_stiffness"].attrs["metabolic_energy"]
    assert e_star <= e.min()
    one = sweep(calibration, [0.0, j_star])
    assert float(one["total_metabolic_energy"][1]) == pytest.approx(e_star, rel=1e-12)
    assert GRID[max(opt.grid_index - 1, 0)] <= opt.stiffness <= GRID[min(opt.grid_index + 1, GRID.size - 1)]
    change = 100 * (e - e[0]) / e[0]
    np.testing.assert_allclose(seed_result["metabolic_change_percent"].values, change, rtol=1e-12, atol=1e-12)


def test_reference_computed_when_zero_not_on_grid(calibration, seed_result):
    ds = sweep(calibration, GRID[1:])
    np.testing.assert_allclose(ds["metabolic_change_percent"].values,
                               seed_result["metabolic_change_percent"].values[1:], rtol=1e-12)
    np.testing.assert_array_equal(ds["stiffness"].values, GRID[1:])


def test_optimal_stiffness_parabola():
    j = np.arange(0.0, 1001.0, 100.0)
    r = optimal_stiffness(j, 3e-4 * (j - 237.0) ** 2 + 60.0)
    assert r.refined and r.stiffness == pytest.approx(237.0, abs=1e-9) and r.energy == pytest.approx(60.0)
    r = optimal_stiffness(j, j + 1.0)  # minimum at the boundary: not refined
    assert not r.refined and r.stiffness == 0.0 and r.grid_index == 0


# ---------------------------------------------------------------------------- purity, errors
def test_sweep_does_not_mutate_inputs(calibration):
    gait = calibration.gait
    gait_arrays = {k: np.array(getattr(gait, k)) for k in ("hip_angle", "knee_angle", "hip_moment", "knee_moment")}
    muscles, geometry, settings = calibration.muscles.to_dict(), calibration.geometry.to_dict(), calibration.settings
    timeseries = calibration.timeseries.copy(deep=True)
    grid = np.array([0.0, 100.0, 500.0])
    grid_before = grid.copy()
    sweep(calibration, grid, redistribution="seed")
    sweep(calibration, grid, redistribution="static_optimization")
    np.testing.assert_array_equal(grid, grid_before)
    for k, v in gait_arrays.items():
        np.testing.assert_array_equal(getattr(gait, k), v)
    assert calibration.muscles.to_dict() == muscles
    assert calibration.geometry.to_dict() == geometry
    assert calibration.settings == settings
    assert calibration.timeseries.identical(timeseries)


def test_vectorized_over_stiffness(calibration, seed_result, so_rigid_result, rigid_calibration):
    one = sweep(calibration, [300.0])
    np.testing.assert_allclose(one["activation"].values[0], seed_result["activation"].sel(stiffness=300.0).values,
                               rtol=1e-13, atol=1e-13)
    one = sweep(rigid_calibration, [300.0], redistribution="static_optimization")
    np.testing.assert_allclose(one["activation"].values[0], so_rigid_result["activation"].sel(stiffness=300.0).values,
                               rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"stiffness": [-1.0, 10.0]}, "negative"),
        ({"stiffness": [10.0, 5.0]}, "increasing"),
        ({"stiffness": [[0.0, 1.0]]}, "1-D"),
        ({"redistribution": "magic"}, "redistribution"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"tolerance": -1.0}, "tolerance"),
        ({"spring": object()}, "Spring"),
    ],
)
def test_bad_input(calibration, kwargs, match):
    # the solver knobs are fields of SweepSettings (validated when the settings are built)
    solver = {k: kwargs.pop(k) for k in ("max_iterations", "tolerance") if k in kwargs}
    with pytest.raises(ParameterError, match=match):
        sweep(calibration, SweepSettings(**solver) if solver else None, **kwargs)


def test_bad_calibration():
    with pytest.raises(ParameterError, match="gait"):
        sweep(object(), [0.0])


def test_default_grid_and_custom_family(calibration):
    assert DEFAULT_STIFFNESS[0] == 0.0 and DEFAULT_STIFFNESS[-1] == 1000.0 and DEFAULT_STIFFNESS.size == 101

    @dataclasses.dataclass(frozen=True)
    class Cubic:
        """A stiffening one-sided spring: M = J δ_d³ / (0.1 rad)², E = J δ_d⁴ / (4 · 0.01)."""

        def moment(self, hip_angle, stiffness):
            d = np.maximum(-np.asarray(hip_angle), 0.0)
            return np.multiply.outer(stiffness, d**3 / 0.01)

        def energy(self, hip_angle, stiffness):
            d = np.maximum(-np.asarray(hip_angle), 0.0)
            return np.multiply.outer(stiffness, d**4 / 0.04)

    ds = sweep(calibration, [0.0, 200.0], spring=Cubic())
    np.testing.assert_allclose(ds["spring_work"].sel(work="net").values, 0.0, atol=1e-9)
    assert ds.attrs["spring"] == "Cubic"
    lin = LinearTorsionalSpring(engagement_angle=0.0)
    hip = calibration.gait.hip_angle
    e = lin.energy(hip, np.array([1.0]))[0]
    # moment = −dE/dδ (finite-difference check of the spring's consistency)
    h = 1e-7
    fd = -(lin.energy(hip + h, np.array([1.0]))[0] - lin.energy(hip - h, np.array([1.0]))[0]) / (2 * h)
    np.testing.assert_allclose(lin.moment(hip, np.array([1.0]))[0], fd, atol=1e-6)
    assert e.min() >= 0
    assert periodic_derivative(e, 1.0).sum() == pytest.approx(0.0, abs=1e-12)


# ------------------------------------------------------------------------------------ progress
@pytest.mark.parametrize("mode, reference", [("seed", "seed_result"), ("static_optimization", "so_result")])
def test_progress_is_monotone_to_one_and_changes_nothing(calibration, mode, reference, request):
    calls: list[tuple[str, float]] = []
    ds = sweep(calibration, GRID, redistribution=mode, progress=lambda s, f: calls.append((s, f)))
    xr.testing.assert_identical(ds, request.getfixturevalue(reference))
    stages = [s for s, _ in calls]
    names = [name for name, _ in S.SWEEP_STAGES[mode]]
    assert set(stages) == set(names)
    assert [names.index(s) for s in stages] == sorted(names.index(s) for s in stages)
    fractions = np.array([f for _, f in calls])
    assert np.all((fractions >= 0.0) & (fractions <= 1.0))
    assert np.all(np.diff(fractions) >= 0.0)
    assert fractions[-1] == 1.0 and fractions[0] < 0.5
    if mode == "static_optimization":
        # one call per compliant fixed-point iteration that did not end the loop, then the
        # closing fiber-state call
        assert stages.count("fiber state") == ds.attrs["iterations"]


def test_progress_must_be_callable(calibration):
    with pytest.raises(ParameterError, match="progress"):
        sweep(calibration, GRID, progress=3)


# ------------------------------------------------------------------------ a non-linear spring
@dataclasses.dataclass(frozen=True)
class PreloadedQuadraticSpring:
    """A spring that is not the linear one: preloaded and progressive, one-sided.

    With the deflection d = max(θe − δ, 0) [rad]: M = J (d0 d + d²/(2 d1)) for d > 0, else 0
    (a preload J d0 · d builds on top of a quadratic stiffening), E = J (d0 d²/2 + d³/(6 d1)).
    """

    engagement_angle: float = 0.05
    d0: float = 0.1  # rad
    d1: float = 0.2  # rad

    def moment(self, hip_angle, stiffness):
        d = np.maximum(self.engagement_angle - np.asarray(hip_angle, dtype=float), 0.0)
        return np.multiply.outer(np.asarray(stiffness, dtype=float), self.d0 * d + d**2 / (2 * self.d1))

    def energy(self, hip_angle, stiffness):
        d = np.maximum(self.engagement_angle - np.asarray(hip_angle, dtype=float), 0.0)
        return np.multiply.outer(np.asarray(stiffness, dtype=float), self.d0 * d**2 / 2 + d**3 / (6 * self.d1))

    def opensim_expression(self, stiffness, coordinate="q"):
        d = f"max(0,{self.engagement_angle!r}-{coordinate})"
        return f"{float(stiffness)!r}*({self.d0!r}*{d}+{d}^2/{2 * self.d1!r})"


@pytest.mark.parametrize("mode", ["seed", "static_optimization"])
def test_non_linear_spring_swept_end_to_end(calibration, mode):
    from exotendon.spring import Spring

    spring = PreloadedQuadraticSpring()
    assert isinstance(spring, Spring)
    grid = np.array([0.0, 500.0, 2000.0])
    ds = sweep(calibration, grid, spring=spring, redistribution=mode)
    hip = ds["hip_angle"].values
    # the sweep applies this spring's moment, and the moment balance holds with it
    np.testing.assert_array_equal(ds["assistance_moment"].values, spring.moment(hip, grid))
    total = ds["assistance_moment"] + ds["muscle_moment"].sum("muscle") + ds["passive_moment"]
    target = ds["target_hip_moment"] if mode == "static_optimization" else ds["calibrated_hip_moment"]
    err = (target - total).transpose("stiffness", "cycle").values
    feasible = ds["feasible"].values  # the bounded seed rule too: the balance holds where feasible
    assert feasible.any()
    np.testing.assert_allclose(err[~feasible], ds["shortfall"].values[~feasible], atol=1e-9)
    assert np.max(np.abs(err[feasible])) <= 1e-9 * (1.0 + np.abs(target.values).max())
    # conservative: zero net spring work over the cycle, and energy = −∫ moment dδ
    np.testing.assert_allclose(ds["spring_work"].sel(work="net").values, 0.0, atol=1e-9)
    assert ds["spring_work"].sel(work="positive").values[-1] > 0.0
    h = 1e-7
    fd = -(spring.energy(hip + h, grid) - spring.energy(hip - h, grid)) / (2 * h)
    np.testing.assert_allclose(spring.moment(hip, grid), fd, rtol=1e-6, atol=1e-6)
    deltas = np.linspace(-0.4, 0.05, 2001)
    m = spring.moment(deltas, np.array([1.0]))[0]
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (m[1:] + m[:-1]) * np.diff(deltas))])
    # E(δ) − E(θe) = −∫_{θe}^{δ} M dδ' = ∫_{δ}^{θe} M
    np.testing.assert_allclose(spring.energy(deltas, np.array([1.0]))[0], integral[-1] - integral, atol=1e-7)
    assert ds.attrs["spring"] == "PreloadedQuadraticSpring"
    assert ds.attrs["engagement_angle"] == spring.engagement_angle
    assert spring.opensim_expression(100.0) == "100.0*(0.1*max(0,0.05-q)+max(0,0.05-q)^2/0.4)"


def test_per_muscle_coordinates(seed_result, calibration):
    assert list(seed_result["hip_action"].values) == [
        "flexor" if name in ("iliopsoas", "rectus_femoris") else "extensor" for name in MUSCLES
    ]
    np.testing.assert_array_equal(seed_result["crosses_knee"].values, [n in BIARTICULAR for n in MUSCLES])
    np.testing.assert_array_equal(seed_result["crosses_knee"].values, seed_result["biarticular"].values)
    assert list(seed_result["muscle"].values) == list(calibration.muscles.names)


def test_sweep_settings_grid_and_bounds():
    s = SweepSettings()
    np.testing.assert_array_equal(s.stiffness_grid(), DEFAULT_STIFFNESS)
    assert s.n_stiffness == 101
    with pytest.raises(ParameterError, match="stiffness_stop"):
        SweepSettings(stiffness_start=100.0, stiffness_stop=50.0)
    with pytest.raises(ParameterError, match="2001"):
        SweepSettings(stiffness_step=0.001)
    with pytest.raises(ParameterError, match="stiffness_step"):
        SweepSettings(stiffness_step=0.0)
    with pytest.raises(ParameterError, match="stiffness given twice"):
        sweep(object(), [0.0], stiffness=[0.0])


def test_settings_object_equals_keywords(calibration, so_result):
    ds = sweep(calibration, SweepSettings(redistribution="static_optimization"), stiffness=GRID)
    xr.testing.assert_identical(ds, so_result)


# --------------------------------------------------------- bounded seed rule, continuous optimum
def test_bounded_seed_sweep_0_to_1000_stays_in_bounds(calibration):
    """Issue 11: a seed sweep over 0–1000 N·m/rad has no activation outside [0, 1] (J > 0; J = 0
    is the calibration), every infeasible sample carries its shortfall, and the balance holds
    with it (target − achieved = shortfall) and exactly where feasible."""
    grid = np.arange(0.0, 1001.0, 100.0)
    ds = sweep(calibration, grid)
    a = ds["activation"].values[1:]
    assert a.min() >= -1e-6 and a.max() <= 1.0 + 1e-6
    feasible, shortfall = ds["feasible"].values, ds["shortfall"].values
    assert (~feasible).any()
    assert np.all(shortfall[1:][~feasible[1:]] != 0.0)
    np.testing.assert_array_equal(shortfall[feasible], 0.0)
    total = (ds["assistance_moment"] + ds["muscle_moment"].sum("muscle") + ds["passive_moment"]
             + ds["shortfall"]).transpose("stiffness", "cycle").values
    np.testing.assert_allclose(total, np.broadcast_to(ds["calibrated_hip_moment"].values, total.shape), atol=1e-9)
    np.testing.assert_allclose(ds["spring_work"].sel(work="net").values, 0.0, atol=1e-9)
    # no energy saving from an activation outside [0, 1]: none is outside
    assert not ds["activation_out_of_bounds"].values[1:].any()


@pytest.mark.parametrize("mode", ["seed", "static_optimization"])
def test_optimum_is_grid_independent(calibration, mode):
    """J* from grids with steps 50, 25, 10 and 5 N·m/rad agrees within 0.5 N·m/rad."""
    found = []
    for step in (50.0, 25.0, 10.0, 5.0):
        ds = sweep(calibration, np.arange(0.0, 301.0, step), redistribution=mode)
        found.append(float(ds["optimal_stiffness"]))
        assert 0.0 <= float(ds["optimal_feasible_fraction"]) <= 1.0
        assert ds["optimal_stiffness"].attrs["continuous"] == 1
    assert max(found) - min(found) <= 0.5, found


def test_static_optimization_converged_flag_is_the_residual_test(so_result, so_rigid_result):
    """Every sample converges to the tolerance or is flagged (issue 11); the rigid tendon is exact."""
    tol = so_result.attrs["consistency_tolerance"]
    np.testing.assert_array_equal(so_result["converged"].values,
                                  so_result["sample_consistency_residual"].values <= tol)
    assert so_rigid_result["converged"].values.all()
    # feasible means balanced AND every reported activation in [0, 1]
    a = so_result["activation"].values
    inside = np.all((a >= -1e-6) & (a <= 1 + 1e-6), axis=1)
    assert not np.any(so_result["feasible"].values & ~inside)
