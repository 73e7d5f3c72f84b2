"""Unit tests of the design studies (:mod:`exotendon.design`): the stiffness × engagement-angle
map and the modelling-choice sensitivity study.

The calibrations here are real but coarse (tiny differential-evolution budgets) so that the
module runs in a few seconds; the physics and contracts tested do not depend on fit quality.
The "improved" quick calibration of the paper's model (``anatomy="paper"``) below is feasible at J = 0 and has, in seed mode, an optimum
among infeasible cells and a different feasible optimum: both branches of the optimum rule are
exercised on real data.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

import exotendon
from exotendon import design as D
from exotendon.calibration import CalibrationSettings, calibrate
from exotendon.design import design_map, sensitivity
from exotendon.errors import ParameterError
from exotendon.gait import load_gait
from exotendon.names import MUSCLES
from exotendon.plots import figure_design_map
from exotendon.stiffness_sweep import sweep

#: Coarse grids: stiffness [N·m/rad] and engagement angle [rad]. −25° is below the default
#: cycle's peak extension (−17.5°), so the spring never engages on that row.
GRID_J = np.array([0.0, 20.0, 40.0, 100.0, 250.0, 500.0])
GRID_T = np.deg2rad([-25.0, -10.0, 0.0, 10.0, 20.0])
QUICK = {"popsize": 4, "maxiter": 3}
MODES = ("seed", "static_optimization")


@pytest.fixture(scope="module")
def gait():
    return load_gait()


@pytest.fixture(scope="module")
def calibration(gait):
    # the paper's model (the default before issue 10): its optimum rules are exercised here.
    # Seed 10: the rules below need a coarse fit whose unconstrained seed-rule optimum is
    # infeasible and where no spring helps static optimization, as this fixture's fit had; with
    # the vectorized DE (issue 13) the 3-generation fits of seeds 0-11 meet both only for seed 10
    # (seed 0: R² 0.986, its seed-rule optimum feasible)
    return calibrate(gait, CalibrationSettings(**QUICK, seed=10).replace(anatomy="paper"), variant="improved")


@pytest.fixture(scope="module")
def subject_calibration(quick_calibration):
    # the default since issue 10: the subject's anatomy; calibrate(load_gait(),
    # CalibrationSettings(**QUICK)) (improved variant), the session's quick_calibration (root conftest.py)
    assert (quick_calibration.settings.popsize, quick_calibration.settings.maxiter) == (QUICK["popsize"], QUICK["maxiter"])
    assert quick_calibration.settings.variant == "improved"
    return quick_calibration


@pytest.fixture(scope="module")
def maps(calibration):
    return {mode: design_map(calibration, GRID_J, GRID_T, redistribution=mode) for mode in MODES}


# ------------------------------------------------------------------------ cells = sweeps
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("theta_deg", [-10.0, 10.0])
def test_every_cell_equals_the_sweep_at_that_engagement_angle(calibration, maps, mode, theta_deg):
    dm = maps[mode]
    theta = float(np.deg2rad(theta_deg))
    ref = sweep(calibration, stiffness=GRID_J, redistribution=mode, engagement_angle=theta)
    row = dm.sel(engagement_angle=theta)
    for name in ("total_metabolic_energy", "metabolic_energy", "metabolic_rate", "metabolic_change_percent",
                 "joint_work"):
        assert np.array_equal(row[name].values, ref[name].values), name
    assert np.array_equal(row["peak_assistance_moment"].values, ref["assistance_moment"].max("cycle").values)
    assert np.array_equal(row["infeasible_fraction"].values, 1.0 - ref["feasible"].mean("cycle").values)
    assert np.array_equal(row["min_activation"].values, ref["activation"].min(("muscle", "cycle")).values)
    assert np.array_equal(row["max_activation"].values, ref["activation"].max(("muscle", "cycle")).values)
    assert np.array_equal(row["spring_positive_work"].values, ref["spring_work"].sel(work="positive").values)
    assert np.array_equal(row["biological_hip_positive_work"].values, ref["joint_work"].sel(work="positive").values)
    assert float(row["optimal_stiffness"]) == float(ref["optimal_stiffness"])
    assert float(row["optimal_energy"]) == ref["optimal_stiffness"].attrs["metabolic_energy"]


# ------------------------------------------------------------------------ physics of the map
@pytest.mark.parametrize("mode", MODES)
def test_zero_stiffness_column_of_the_default_model_is_its_no_spring_energy(subject_calibration, mode):
    dm = design_map(subject_calibration, GRID_J, GRID_T, redistribution=mode)
    e0 = float(sweep(subject_calibration, [0.0], redistribution=mode)["total_metabolic_energy"][0])
    assert np.all(dm["total_metabolic_energy"].sel(stiffness=0.0).values == e0)
    assert float(dm["reference_energy"]) == e0


@pytest.mark.parametrize("mode", MODES)
def test_zero_stiffness_column_is_the_no_spring_energy_for_every_angle(calibration, maps, mode):
    dm = maps[mode]
    e0 = float(sweep(calibration, [0.0], redistribution=mode)["total_metabolic_energy"][0])
    column = dm["total_metabolic_energy"].sel(stiffness=0.0).values
    assert np.all(column == e0)
    assert float(dm["reference_energy"]) == e0
    assert np.all(dm["metabolic_change_percent"].sel(stiffness=0.0).values == 0.0)
    assert np.all(dm["peak_assistance_moment"].sel(stiffness=0.0).values == 0.0)
    assert np.all(dm["peak_spring_energy"].sel(stiffness=0.0).values == 0.0)


@pytest.mark.parametrize("mode", MODES)
def test_engagement_below_the_cycle_minimum_hip_angle_never_engages(calibration, maps, mode):
    dm = maps[mode]
    theta = float(GRID_T[0])
    assert theta < float(np.min(calibration.gait.hip_angle))
    row = dm.sel(engagement_angle=theta)
    assert np.all(row["total_metabolic_energy"].values == float(dm["reference_energy"]))
    assert np.all(row["metabolic_change_percent"].values == 0.0)
    assert np.all(row["peak_assistance_moment"].values == 0.0)
    assert np.all(row["peak_spring_energy"].values == 0.0)
    # a flat row: the per-θe optimum is "no spring", not a refined vertex
    assert float(row["optimal_stiffness"]) == 0.0 and not bool(row["optimal_refined"])


def test_peak_spring_energy_and_moment_follow_the_spring_law(calibration, maps):
    dm = maps["seed"]
    hip = np.asarray(calibration.gait.hip_angle, dtype=float)
    J, T = GRID_J[None, :, None], GRID_T[:, None, None]
    deflection = np.clip(T - hip[None, None, :], 0.0, None)  # (T, 1, N)
    expected_energy = (0.5 * J * deflection**2).max(axis=-1)
    expected_moment = J[..., 0] * np.clip(GRID_T[:, None] - hip.min(), 0.0, None)
    np.testing.assert_allclose(dm["peak_spring_energy"].values, expected_energy, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(dm["peak_assistance_moment"].values, expected_moment, rtol=1e-12, atol=1e-12)
    # stores more with a stiffer spring and with a later (larger) engagement angle
    e = dm["peak_spring_energy"].values
    assert np.all(np.diff(e, axis=1)[1:] > 0.0) and np.all(np.diff(e, axis=0)[:, 1:] > 0.0)


def test_energy_rate_and_change_are_consistent(calibration, maps):
    for dm in maps.values():
        total = dm["total_metabolic_energy"].values
        ref = float(dm["reference_energy"])
        np.testing.assert_allclose(dm["metabolic_energy"].sum("muscle").values, total, rtol=1e-12)
        np.testing.assert_allclose(dm["metabolic_change_percent"].values, 100.0 * (total - ref) / ref, rtol=1e-10,
                                   atol=1e-10)
        rate = total / calibration.gait.stride_time / calibration.settings.model_mass
        np.testing.assert_allclose(dm["metabolic_rate"].values, rate, rtol=1e-12)
        np.testing.assert_allclose(dm["optimal_change_percent"].values,
                                   100.0 * (dm["optimal_energy"].values - ref) / ref, rtol=1e-12, atol=1e-12)


# ------------------------------------------------------------------------ the optimum
def test_seed_optimum_is_the_grid_minimum_of_the_map(maps):
    dm = maps["seed"]
    total = dm["total_metabolic_energy"].values
    i, k = np.unravel_index(np.argmin(total), total.shape)
    assert total[i, k] < float(dm["reference_energy"])  # a spring helps on this calibration
    assert float(dm["optimum_energy"]) == total.min()
    assert float(dm["optimum_stiffness"]) == GRID_J[k]
    assert float(dm["optimum_engagement_angle"]) == GRID_T[i]
    assert float(dm["optimum_change_percent"]) == dm["metabolic_change_percent"].values[i, k]
    assert float(dm["optimum_infeasible_fraction"]) == dm["infeasible_fraction"].values[i, k]
    # the map's optimum is not parabola-refined: the per-θe refined optimum at θe* can only be
    # lower (by at most the refinement), never higher
    assert float(dm["optimal_energy"][i]) <= float(dm["optimum_energy"])
    assert float(dm["optimal_stiffness"][i]) == pytest.approx(GRID_J[k], abs=np.diff(GRID_J).max())
    assert dm["optimum_stiffness"].attrs["on_grid_edge"] == int(i in (0, GRID_T.size - 1) or k == GRID_J.size - 1)


def test_feasible_optimum_is_restricted_to_feasible_cells(maps):
    dm = maps["seed"]
    total = dm["total_metabolic_energy"].values
    frac = dm["infeasible_fraction"].values
    assert np.any(frac == 0.0) and np.any(frac > 0.0)
    # on this calibration (seed 10, see the fixture) the unconstrained optimum is in an
    # infeasible cell, so the restriction binds on a real map; a synthetic map checks the rule
    # itself (test_feasible_optimum_skips_a_better_infeasible_cell)
    assert float(dm["optimum_infeasible_fraction"]) > 0.0
    assert float(dm["feasible_optimum_infeasible_fraction"]) == 0.0
    best = np.where(frac == 0.0, total, np.inf)
    i, k = np.unravel_index(np.argmin(best), best.shape)
    # bounded seed rule: no saving comes from an activation outside [0, 1], so on this
    # calibration the best feasible cell may be the reference itself (J = 0)
    assert float(dm["feasible_optimum_energy"]) == best[i, k] <= float(dm["reference_energy"])
    assert float(dm["feasible_optimum_stiffness"]) == GRID_J[k]
    if GRID_J[k] == 0.0:  # no spring: the engagement angle is undefined (NaN), as for every J = 0 cell
        assert np.isnan(float(dm["feasible_optimum_engagement_angle"]))
    else:
        assert float(dm["feasible_optimum_engagement_angle"]) == GRID_T[i]
    assert float(dm["feasible_optimum_energy"]) >= float(dm["optimum_energy"])


def test_feasible_optimum_skips_a_better_infeasible_cell():
    """The grid minimum over allowed cells (design_map's optimum rule) skips a lower cell that is
    not allowed, and falls back to "no spring" (J = 0, angle undefined) when no allowed cell
    beats the reference."""
    stiffness = np.array([0.0, 20.0, 40.0])
    energy = np.array([[50.0, 48.0, 40.0],    # 40 at J = 40: the lowest, but not allowed
                       [50.0, 45.0, 47.0]])
    allowed = np.array([[True, True, False], [True, True, True]])
    assert D._grid_minimum(energy, stiffness, np.ones_like(allowed), 50.0) == (0, 2)
    assert D._grid_minimum(energy, stiffness, allowed, 50.0) == (1, 1)
    assert D._grid_minimum(energy, stiffness, allowed, 44.0) == (None, 0)
    assert D._grid_minimum(energy, stiffness, np.zeros_like(allowed), 50.0) is None


def test_no_spring_helps_gives_zero_stiffness_and_undefined_angle(maps):
    dm = maps["static_optimization"]
    total = dm["total_metabolic_energy"].values
    assert total.min() == float(dm["reference_energy"])  # every spring costs energy here
    assert float(dm["optimum_stiffness"]) == 0.0
    assert np.isnan(float(dm["optimum_engagement_angle"]))
    assert float(dm["optimum_energy"]) == float(dm["reference_energy"])
    assert float(dm["optimum_change_percent"]) == 0.0
    assert dm["optimum_stiffness"].attrs["on_grid_edge"] == 0


def test_grid_minimum_rules_on_synthetic_maps():
    j = np.array([0.0, 10.0, 20.0])
    energy = np.array([[5.0, 5.0, 5.0], [5.0, 4.0, 3.0], [5.0, 2.0, 6.0]])
    everywhere = np.ones_like(energy, dtype=bool)
    assert D._grid_minimum(energy, j, everywhere, 5.0) == (2, 1)
    allowed = everywhere.copy()
    allowed[2, 1] = False
    assert D._grid_minimum(energy, j, allowed, 5.0) == (1, 2)
    # nothing below the reference: "no spring" (J = 0 column, θe undefined)
    flat = np.full_like(energy, 5.0)
    assert D._grid_minimum(flat, j, everywhere, 5.0) == (None, 0)
    assert D._grid_minimum(energy + 10.0, j, everywhere, 5.0) == (None, 0)
    assert D._grid_minimum(energy, j, np.zeros_like(allowed), 5.0) is None


# ------------------------------------------------------------------------ schema and provenance
def test_schema_units_and_recorded_settings(calibration, maps):
    dm = maps["static_optimization"]
    assert dm["total_metabolic_energy"].dims == ("engagement_angle", "stiffness")
    assert dm["metabolic_energy"].dims == ("engagement_angle", "stiffness", "muscle")
    assert dm["joint_work"].dims == ("engagement_angle", "stiffness", "work")
    assert dm["optimal_stiffness"].dims == ("engagement_angle",)
    assert dm["optimum_stiffness"].dims == ()
    assert list(dm["muscle"].values) == list(MUSCLES)
    np.testing.assert_array_equal(dm["stiffness"].values, GRID_J)
    np.testing.assert_array_equal(dm["engagement_angle"].values, GRID_T)
    np.testing.assert_allclose(dm["engagement_angle_deg"].values, [-25.0, -10.0, 0.0, 10.0, 20.0])
    for name in dm.data_vars:
        assert dm[name].attrs.get("units"), name
        assert dm[name].attrs.get("long_name"), name
    assert dm["stiffness"].attrs["units"] == "N·m/rad"
    assert dm["engagement_angle"].attrs["units"] == "rad"
    assert dm["engagement_angle_deg"].attrs["units"] == "deg"
    units = {"total_metabolic_energy": "J", "metabolic_rate": "W/kg", "metabolic_change_percent": "%",
             "peak_assistance_moment": "N·m", "peak_spring_energy": "J", "infeasible_fraction": "1",
             "optimum_stiffness": "N·m/rad", "optimum_engagement_angle": "rad", "optimum_change_percent": "%"}
    for name, unit in units.items():
        assert dm[name].attrs["units"] == unit, name
    assert dm.attrs["exotendon_version"] == exotendon.__version__
    assert dm.attrs["study"] == "design_map"
    assert dm.attrs["redistribution"] == "static_optimization"
    ref = sweep(calibration, [0.0], redistribution="static_optimization")
    for key in ("tendon", "curves", "pennation", "model_mass", "stride_time", "knee_balance", "provenance"):
        assert dm.attrs[key] == ref.attrs[key], key
    params = json.loads(dm.attrs["parameters"])
    assert params["design"]["stiffness"] == GRID_J.tolist()
    assert params["design"]["engagement_angle"] == GRID_T.tolist()
    assert params["sweep"]["redistribution"] == "static_optimization"
    assert params["muscles"] == json.loads(ref.attrs["parameters"])["muscles"]
    assert all(isinstance(v, (str, int, float)) for v in dm.attrs.values())


def test_calibration_is_not_modified_and_scalar_angle_is_accepted(calibration):
    before = calibration.timeseries["mtu_force"].values.copy()
    dm = design_map(calibration, [0.0, 50.0], 0.0)
    assert dm.sizes["engagement_angle"] == 1
    assert np.array_equal(calibration.timeseries["mtu_force"].values, before)
    ref = sweep(calibration, [0.0, 50.0])
    assert np.array_equal(dm["total_metabolic_energy"].values[0], ref["total_metabolic_energy"].values)


# ------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "angles",
    [
        [0.0, np.nan],
        [-np.inf, 0.0],
        [0.0, 2.0],  # beyond π/2 rad
        [0.0, 10.0, 20.0],  # degrees passed as radians
        [0.1, 0.0],  # decreasing
        [0.0, 0.1, 0.1],  # repeat
        [[0.0, 0.1]],  # 2-D
        [],
        "ten degrees",
    ],
)
def test_bad_engagement_angles_raise_naming_the_parameter(calibration, angles):
    with pytest.raises(ParameterError, match="engagement_angle"):
        design_map(calibration, GRID_J, angles)


@pytest.mark.parametrize("stiffness", [[0.0, -10.0], [0.0, 50.0, 20.0], [0.0, np.nan]])
def test_bad_stiffness_raises_naming_the_parameter(calibration, stiffness):
    with pytest.raises(ParameterError, match="stiffness"):
        design_map(calibration, stiffness, GRID_T)


def test_bad_redistribution_raises(calibration):
    with pytest.raises(ParameterError, match="redistribution"):
        design_map(calibration, GRID_J, GRID_T, redistribution="optimal")


# ------------------------------------------------------------------------ sensitivity
@pytest.fixture(scope="module")
def study(gait):
    return sensitivity(gait, passive_moment_law=("riener_edrich1999", "none"), objectives=("metabolic",),
                       variants=("paper",), stiffness=[0.0, 50.0, 100.0], calibration_options=QUICK)


def test_sensitivity_dims_coords_and_units(study):
    assert dict(study.sizes) == {"passive_moment_law": 2, "objective": 1, "variant": 1, "redistribution": 2,
                                 "muscle": 4, "stiffness": 3}
    assert list(study["passive_moment_law"].values) == ["riener_edrich1999", "none"]
    assert list(study["redistribution"].values) == ["seed", "static_optimization"]
    assert study["optimal_stiffness"].dims == ("passive_moment_law", "objective", "variant", "redistribution")
    assert study["total_metabolic_energy"].dims[-1] == "stiffness"
    assert study["optimal_fiber_length"].dims[-1] == "muscle"
    for name in study.data_vars:
        assert study[name].attrs.get("units"), name
        assert study[name].attrs.get("long_name"), name
    assert study.attrs["exotendon_version"] == exotendon.__version__
    assert study.attrs["study"] == "sensitivity"
    params = json.loads(study.attrs["parameters"])
    assert params["passive_moment_law"] == ["riener_edrich1999", "none"]
    assert (params["popsize"], params["maxiter"]) == (QUICK["popsize"], QUICK["maxiter"])
    assert np.all(np.isfinite(study["metabolic_energy_at_zero"].values))


@pytest.mark.parametrize("law", ["riener_edrich1999", "none"])
def test_sensitivity_matches_a_direct_calibrate_and_sweep(gait, study, law):
    import dataclasses

    from exotendon.geometry import HipGeometry

    cal = calibrate(gait, CalibrationSettings(objective="metabolic", **QUICK), variant="paper",
                    geometry=dataclasses.replace(HipGeometry(), passive_moment_law=law))
    cell = study.sel(passive_moment_law=law, objective="metabolic", variant="paper")
    assert float(cell["joint_r2"]) == cal.metrics.joint_r2
    assert float(cell["calibration_metabolic_energy"]) == cal.metrics.metabolic_energy
    for mode in MODES:
        ref = sweep(cal, [0.0, 50.0, 100.0], redistribution=mode)
        c = cell.sel(redistribution=mode)
        assert float(c["metabolic_energy_at_zero"]) == float(ref["total_metabolic_energy"][0])
        assert np.array_equal(c["total_metabolic_energy"].values, ref["total_metabolic_energy"].values)
        assert float(c["optimal_stiffness"]) == float(ref["optimal_stiffness"])
    # seed mode at J = 0 is the calibration itself
    assert float(cell.sel(redistribution="seed")["metabolic_energy_at_zero"]) == pytest.approx(
        cal.metrics.metabolic_energy, rel=1e-9)


def test_sensitivity_passive_law_changes_the_model(study):
    a, b = (study.sel(passive_moment_law=law, objective="metabolic", variant="paper") for law in
            ("riener_edrich1999", "none"))
    assert float(a["joint_rmse"]) != float(b["joint_rmse"])


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"passive_moment_law": ("hooke",)}, "passive_moment_law"),
        ({"objectives": ()}, "objectives"),
        ({"objectives": ("metabolic", "metabolic")}, "objectives"),
        ({"variants": ("best",)}, "variants"),
        ({"stiffness": [0.0, -1.0]}, "stiffness"),
        ({"engagement_angle": 20.0}, "engagement_angle"),  # degrees passed as radians
        ({"engagement_angle": [0.0, 0.1]}, "engagement_angle"),
        ({"geometry": "riener"}, "geometry"),
    ],
)
def test_sensitivity_rejects_bad_choices_before_calibrating(gait, monkeypatch, kwargs, name):
    def no_calibration(*args, **kw):
        raise AssertionError("calibrate ran before the inputs were checked")

    monkeypatch.setattr(D, "calibrate", no_calibration)
    with pytest.raises(ParameterError, match=name):
        sensitivity(gait, **kwargs)


# ------------------------------------------------------------------------ figure and exports
@pytest.mark.parametrize("mode", MODES)
def test_figure_design_map_draws_to_png_with_unit_labels(maps, tmp_path, mode):
    fig = figure_design_map(maps[mode])
    path = tmp_path / f"design_{mode}.png"
    fig.savefig(path, dpi=50)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    labels = [ax.get_xlabel() + " | " + ax.get_ylabel() for ax in fig.axes]
    text = " ".join(labels)
    assert "N·m/rad" in text and "°" in text and "(%)" in text and "(J)" in text
    main = fig.axes[0]
    assert "N·m/rad" in main.get_xlabel() and "°" in main.get_ylabel()
    legend = " ".join(t.get_text() for t in main.get_legend().get_texts())
    assert ("J* =" in legend) if mode == "seed" else ("J* = 0" in legend)


def test_lazy_exports():
    assert exotendon.design_map is design_map
    assert exotendon.sensitivity is sensitivity
    assert {"design_map", "sensitivity"} <= set(exotendon.__all__)


def test_design_imports_only_from_its_layer_and_below():
    import ast
    from pathlib import Path

    tree = ast.parse(Path(D.__file__).read_text(encoding="utf-8"))
    allowed = {"calibration", "stiffness_sweep", "spring", "geometry", "names", "errors", "numerics", "_design_grid", ""}
    relative = {node.module or "" for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.level}
    assert relative <= allowed, relative - allowed


def test_design_settings_grid_bounds_and_toml_units():
    from exotendon._fields import from_table, to_table
    from exotendon.design import DesignSettings

    d = DesignSettings()
    np.testing.assert_array_equal(d.engagement_angle_grid(), D.DEFAULT_ENGAGEMENT_ANGLE)
    assert d.n_engagement_angle == 21
    t = from_table(DesignSettings, {"engagement_angle_start_deg": -4, "engagement_angle_stop_deg": 4,
                                    "engagement_angle_step_deg": 2}, section="design")
    assert t.engagement_angle_grid_deg().tolist() == [-4.0, -2.0, 0.0, 2.0, 4.0]
    assert to_table(t)["engagement_angle_step_deg"] == pytest.approx(2.0)
    with pytest.raises(ParameterError, match="engagement_angle_stop"):
        DesignSettings(engagement_angle_start=0.1, engagement_angle_stop=0.0)
    with pytest.raises(ParameterError, match="181"):
        DesignSettings(engagement_angle_step=np.deg2rad(0.1))


def test_design_map_takes_settings_objects(calibration):
    from exotendon.design import DesignSettings
    from exotendon.spring import LinearTorsionalSpring
    from exotendon.stiffness_sweep import SweepSettings

    settings = DesignSettings(0.0, np.deg2rad(10.0), np.deg2rad(10.0))
    a = design_map(calibration, settings, sweep=SweepSettings(stiffness_stop=100.0, stiffness_step=100.0),
                   spring=LinearTorsionalSpring())
    b = design_map(calibration, [0.0, 100.0], np.deg2rad([0.0, 10.0]))
    xr.testing.assert_identical(a, b)
