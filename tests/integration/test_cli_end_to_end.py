"""The command line end to end with the real API on coarse grids: ``run`` on the default data equals
the API calls (the session's ``default_calibration``), ``export-osim`` from a saved calibration, and
``design`` from a quick saved calibration equals ``design_map``."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest
import xarray as xr

from exotendon import cli
from exotendon.config import StudySettings, load_settings
from exotendon.names import MUSCLES
from tests.integration.test_cli import DESIGN_FEASIBLE_KEYS, DESIGN_FILES, DESIGN_SUMMARY_KEYS, FIGURE_FILES, RUN_FILES, _run
from tests.unit.test_report import JOINT_KEYS, MUSCLE_KEYS, SUMMARY_KEYS

needs_science = pytest.mark.skipif(
    importlib.util.find_spec("exotendon.stiffness_sweep") is None or importlib.util.find_spec("exotendon.calibration") is None,
    reason="exotendon.calibration / exotendon.stiffness_sweep not written yet",
)


@needs_science
def test_run_on_default_data_matches_the_api(tmp_path, capsys, default_calibration, figures_drawn_small):
    # figures_drawn_small: the run draws its figures for real, at 20 dpi (their names are checked)
    cfg_path = tmp_path / "study.toml"
    cfg_path.write_text("[sweep]\nstiffness_step = 100.0\n")  # 0 … 1000 N·m/rad, 11 values
    out = tmp_path / "exotendon-out"
    code, stdout, err = _run(capsys, "run", "--config", str(cfg_path), "--out", str(out), "--quiet")
    assert code == 0, err
    assert RUN_FILES <= {p.name for p in out.iterdir()}
    assert {p.name for p in (out / "figures").iterdir()} == FIGURE_FILES
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == SUMMARY_KEYS
    assert set(summary["joint"]) == JOINT_KEYS
    for m in MUSCLES:
        assert set(summary["muscles"][m]) == MUSCLE_KEYS
    for key in ("r2", "pearson_r2", "rmse_nm_per_kg"):
        assert isinstance(summary["joint"][key], float)
    assert summary["joint"]["rmse_nm_per_kg"] > 0
    assert summary["stiffness_grid_nm_per_rad"] == {"start": 0.0, "stop": 1000.0, "step": 100.0, "n": 11}
    assert 0 <= summary["optimal_stiffness_nm_per_rad"] <= 1000
    assert summary["metabolic_energy_j"] > 0
    assert summary["metabolic_change_percent"] <= 0  # the optimum is the minimum, J = 0 included
    assert "published timing pattern" in summary["muscles"]["iliopsoas"]["test_activation_source"]

    # the same calls through the API, with the configuration's keyword arguments, give the same numbers
    # (the configuration's calibration settings are those of the session's default calibration)
    from exotendon.stiffness_sweep import sweep

    settings = load_settings(cfg_path)
    # the settings object, model included; calibrate fills in the model mass (issue 10: the mass
    # of the muscles' subject when not given)
    from exotendon.calibration.problem import resolve_model

    assert settings.calibration.model_mass is None
    assert default_calibration.settings == resolve_model(default_calibration.gait, settings.calibration)[0]
    calibration = default_calibration
    direct = sweep(calibration, settings.sweep, spring=settings.spring)
    written = xr.load_dataset(out / "results.nc")
    for name in ("total_metabolic_energy", "muscle_moment", "activation", "mdc_window_mean", "joint_work"):
        np.testing.assert_array_equal(written[name].values, direct[name].values, err_msg=name)
    assert summary["optimal_stiffness_nm_per_rad"] == float(direct["optimal_stiffness"])
    assert summary["joint"]["r2"] == calibration.metrics.joint_r2
    ts = xr.load_dataset(out / "results.nc", group=cli.CALIBRATION_GROUP)
    np.testing.assert_array_equal(ts["model_hip_moment"].values, calibration.timeseries["model_hip_moment"].values)

    # sweeping the saved calibration again reproduces the run's sweep (same [sweep]; no figures this time)
    again_cfg = tmp_path / "again.toml"
    again_cfg.write_text(cfg_path.read_text() + "[output]\nfigures = false\nreport = false\n")
    again = tmp_path / "again"
    code, _, err = _run(capsys, "sweep", str(out / "calibration.json"), "--config", str(again_cfg), "--out", str(again), "-q")
    assert code == 0, err
    np.testing.assert_allclose(
        xr.load_dataset(again / "results.nc")["total_metabolic_energy"].values,
        written["total_metabolic_energy"].values, rtol=1e-9,
    )


@needs_science
def test_export_osim_from_a_saved_calibration(tmp_path, capsys, default_calibration):
    pytest.importorskip("opensim")
    cal_dir = tmp_path / "cal"
    cal_dir.mkdir()
    default_calibration.save(cal_dir / "calibration.json")  # what `exotendon calibrate` writes
    model = tmp_path / "hip.osim"
    code, _, err = _run(capsys, "export-osim", str(cal_dir / "calibration.json"), "--out", str(model),
                        "--stiffness", "200", "-q")
    assert code == 0, err
    text = model.read_text()
    assert "<OpenSimDocument" in text
    code, _, err = _run(capsys, "export-osim", str(cal_dir / "calibration.json"), "--out", str(model))
    assert code == 2 and err.count("\n") == 1 and "already exists; use --force" in err


@needs_science
def test_design_from_a_saved_calibration_equals_design_map(tmp_path, capsys, quick_calibration):
    """A quick real calibration (tiny DE budget: the session's ``quick_calibration``, root
    conftest.py, ``calibrate(load_gait(), CalibrationSettings(popsize=4, maxiter=3))``), saved;
    `exotendon design --calibration` on a 3 × 3 grid writes design.nc equal to design_map on the
    loaded calibration with the same settings."""
    from exotendon.calibration import Calibration
    from exotendon.design import design_map

    cal_file = quick_calibration.save(tmp_path / "calibration.json")
    out = tmp_path / "design"
    code, stdout, err = _run(capsys, "design", "--calibration", str(cal_file), "--out", str(out),
                             "--stiffness", "0:100:50", "--engagement-angle-deg", "-10:10:10")
    assert code == 0, err
    assert {p.name for p in out.iterdir()} == DESIGN_FILES
    png = out / "figures" / "design_map.png"
    assert [p.name for p in (out / "figures").iterdir()] == ["design_map.png"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert stdout.count("\n") == 1 and "optimum J* = " in stdout

    s = StudySettings().with_overrides(stiffness="0:100:50", engagement_angle_deg="-10:10:10")
    direct = design_map(Calibration.load(cal_file), s.design, sweep=s.sweep, spring=s.spring)
    written = xr.load_dataset(out / "design.nc")
    assert set(written.data_vars) == set(direct.data_vars)
    for name in list(direct.data_vars) + list(direct.coords):
        np.testing.assert_array_equal(written[name].values, direct[name].values, err_msg=name)
    assert written.attrs["parameters"] == direct.attrs["parameters"]

    summary = json.loads((out / "design_summary.json").read_text())
    assert set(summary) == DESIGN_SUMMARY_KEYS
    assert set(summary["feasible_optimum"]) == DESIGN_FEASIBLE_KEYS
    assert summary["optimum_stiffness_nm_per_rad"] == float(direct["optimum_stiffness"])
    theta = float(direct["optimum_engagement_angle"])
    assert summary["optimum_engagement_angle_deg"] == (None if np.isnan(theta) else pytest.approx(np.rad2deg(theta)))
    assert summary["metabolic_change_percent"] == float(direct["optimum_change_percent"])
    assert summary["metabolic_energy_no_spring_j"] == float(direct["reference_energy"])
    assert [r["optimal_stiffness_nm_per_rad"] for r in summary["per_angle_optimum"]] == direct["optimal_stiffness"].values.tolist()
