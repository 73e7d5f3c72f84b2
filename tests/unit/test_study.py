"""The study object: run_study calls the API with the settings, Study.save writes what the command
line writes (atomically), Study.load reads it back. Uses the session's ``default_calibration``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import exotendon
from exotendon import cli
from exotendon._files import OutputFolderError
from exotendon.calibration import Calibration
from exotendon.config import StudySettings, load_settings
from exotendon.stiffness_sweep import sweep
from exotendon.study import RESULTS_FILE, Study, StudyFileError, read_results, run_study

GRID = "0:300:100"


def _no_figures(folder: Path) -> Path:
    path = folder / "no_figures.toml"
    path.write_text("[output]\nfigures = false\nreport = false\n")
    return path


def test_run_study_and_study_are_exported_lazily():
    assert exotendon.run_study is run_study and exotendon.Study is Study
    assert {"run_study", "Study"} <= set(dir(exotendon))


def test_run_study_calls_the_api_with_the_settings(monkeypatch, default_gait, default_calibration):
    import exotendon.calibration as calibration_module

    calls = []

    def calibrate(gait, settings, **kw):
        calls.append(dict(kw, settings=settings))
        if "progress" in kw:
            kw["progress"]("step H", 1.0)
        return default_calibration

    monkeypatch.setattr(calibration_module, "calibrate", calibrate)
    settings = StudySettings().with_overrides(stiffness=GRID, seed=0)
    seen = []
    study = run_study(default_gait, settings, progress=lambda stage, fraction: seen.append((stage, fraction)))
    assert [{k: v for k, v in c.items() if k != "progress"} for c in calls] == [
        {"settings": settings.calibration, "model": settings.model}]
    assert ("calibrating: step H", 1.0) in seen and any(s.startswith("sweeping: ") for s, _ in seen)
    assert seen[-1][1] == 1.0
    direct = sweep(default_calibration, settings.sweep, spring=settings.spring)
    # issue 14: the study adds the energy of every metabolic model (energy_comparison); the
    # sweep's own variables are those of the direct sweep, unchanged
    from exotendon.energy_comparison import study_comparison
    xr.testing.assert_identical(study.sweep, study_comparison(direct, default_calibration, settings))
    for name in direct.data_vars:
        xr.testing.assert_identical(study.sweep[name], direct[name])
    assert study.summary["metabolic_models"]["selected"] == "luo2022"
    assert study.calibration is default_calibration and study.settings is settings and study.gait is default_gait
    assert study.summary["optimal_stiffness_nm_per_rad"] == float(direct["optimal_stiffness"])
    assert study.summary["settings"]["sweep"]["stiffness_step"] == 100.0
    assert study.folder == Path("exotendon-out")
    assert repr(study).startswith("Study: 4 stiffnesses, optimum J* = ") and "built-in default cycle" in repr(study)
    # without a callback none is passed to the API
    calls.clear()
    run_study(default_gait, settings)
    assert "progress" not in calls[0]


def test_save_writes_what_the_command_line_writes_and_load_reads_it_back(tmp_path, monkeypatch, capsys,
                                                                       default_calibration):
    """``exotendon sweep`` of a saved calibration and Study.save of the same calibration and
    settings write the same files; Study.load gives the study back."""
    cal_file = default_calibration.save(tmp_path / "calibration.json")
    config = _no_figures(tmp_path)
    (tmp_path / "cli").mkdir()
    (tmp_path / "api").mkdir()
    monkeypatch.chdir(tmp_path / "cli")
    assert cli.main(["sweep", str(cal_file), "--config", str(config), "--out", "out", "--stiffness", GRID, "-q"]) == 0
    assert capsys.readouterr() == ("", "")

    monkeypatch.chdir(tmp_path / "api")
    settings = load_settings(config).with_overrides(stiffness=GRID, out="out")
    calibration = Calibration.load(cal_file)
    study = Study.from_results(calibration, sweep(calibration, settings.sweep, spring=settings.spring), settings)
    assert study.save() == Path("out")

    cli_out, api_out = tmp_path / "cli" / "out", tmp_path / "api" / "out"
    assert {p.name for p in api_out.iterdir()} == {p.name for p in cli_out.iterdir()} - {"sweep_source.json"}
    for name in ("calibration.json", "summary.json", "summary.csv"):
        assert (api_out / name).read_text() == (cli_out / name).read_text(), name
    xr.testing.assert_identical(xr.load_dataset(api_out / RESULTS_FILE), xr.load_dataset(cli_out / RESULTS_FILE))
    a, b = read_results(api_out / RESULTS_FILE)[1], read_results(cli_out / RESULTS_FILE)[1]
    xr.testing.assert_identical(a, b)

    loaded = Study.load(api_out)
    assert loaded.summary == json.loads(json.dumps(study.summary))
    assert loaded.parameters == json.loads(json.dumps(study.parameters))
    assert loaded.settings is None and loaded.gait is not None
    for name in study.sweep.data_vars:
        np.testing.assert_array_equal(loaded.sweep[name].values, study.sweep[name].values, err_msg=name)
    np.testing.assert_array_equal(loaded.timeseries["model_hip_moment"].values,
                                  study.timeseries["model_hip_moment"].values)
    assert loaded.calibration.metrics == calibration.metrics

    # the loaded study saves the same files again
    loaded.save(tmp_path / "again")
    for name in ("summary.json", "summary.csv", "calibration.json"):
        assert (tmp_path / "again" / name).read_text() == (api_out / name).read_text(), name


def test_save_is_atomic_and_refuses_an_existing_folder(tmp_path, monkeypatch, default_calibration):
    settings = load_settings(_no_figures(tmp_path)).with_overrides(stiffness="0:100:100", out=tmp_path / "out")
    study = Study.from_results(default_calibration, sweep(default_calibration, [0.0, 100.0]), settings)
    study.save()
    with pytest.raises(OutputFolderError, match="already exists; pass overwrite=True"):
        study.save()
    (tmp_path / "out" / "extra.txt").write_text("x")
    study.save(overwrite=True)
    assert not (tmp_path / "out" / "extra.txt").exists()

    def broken(self, folder, *, progress=None):
        (Path(folder) / "half.txt").write_text("half")
        raise RuntimeError("disk full")

    monkeypatch.setattr(Study, "write", broken)
    with pytest.raises(RuntimeError):
        study.save(tmp_path / "new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["no_figures.toml", "out"]


def test_read_results_names_a_file_that_is_not_a_results_file(tmp_path):
    with pytest.raises(StudyFileError, match="no such results file"):
        read_results(tmp_path / "missing.nc")
    xr.Dataset({"x": ("a", [1.0])}).to_netcdf(tmp_path / "other.nc")
    with pytest.raises(StudyFileError, match="no variable total_metabolic_energy"):
        read_results(tmp_path / "other.nc")


# ----------------------------------------------------------------------------- EMG channel flags (issue 11)
#: docs/emg.md, "Findings on the shared datasets": falisse2019 subject1 rectus femoris against its
#: neighbours (r over the cycle and over stance 0-60 % GC) and the floors (min/peak), to ±0.01 (the
#: table's two decimals; the default cycle stores the envelopes to 1e-8).
RF_VL_R = {"cycle": 0.81, "stance": 0.92}
RF_VM_STANCE_R = 0.90
FLOORS = {"rectus_femoris": 0.15, "gluteus_maximus": 0.40}
R_TOL = 0.01


def test_default_calibration_flags_rectus_femoris_as_vastus_crosstalk(default_calibration):
    from exotendon.emg import crosstalk_report

    record = json.loads(default_calibration.timeseries.attrs["emg_crosstalk"])
    assert record["checked"] == ["rectus_femoris", "gluteus_maximus", "hamstrings"]  # not the iliopsoas pattern
    assert record["crosstalk"] == ["rectus_femoris"] and record["baseline"] == ["gluteus_maximus"]
    r = {(p["neighbour"], p["window"]): p["r"] for p in record["pairs"] if p["channel"] == "rectus_femoris"}
    for window, expected in RF_VL_R.items():
        assert r[("vastus_lateralis", window)] == pytest.approx(expected, abs=R_TOL)
    assert r[("vastus_medialis", "stance")] == pytest.approx(RF_VM_STANCE_R, abs=R_TOL)
    assert r[("tensor_fasciae_latae", "stance")] < 0.8  # not every neighbour follows it
    for channel, floor in FLOORS.items():
        assert record["floors"][channel] == pytest.approx(floor, abs=R_TOL)
    # the record is the check of the gait's own channels (model + auxiliary), nothing else
    gait = default_calibration.gait
    again = crosstalk_report({**gait.emg_auxiliary, **gait.emg}, checked=record["checked"]).to_dict()
    assert again == record


def test_study_summary_and_report_carry_the_flags(default_calibration, default_sweep, tmp_path, figures_not_drawn):
    # figures_not_drawn: this is about summary.json and report.html; the default study's figures
    # are drawn for real by test_cli_end_to_end.py and test_plots.py (~2.4 CPU-s spared here)
    from exotendon.report import emg_flags_line

    settings = StudySettings().with_overrides(out=str(tmp_path / "out"))
    study = Study.from_results(default_calibration, default_sweep, settings)
    flags = study.summary["emg_flags"]
    assert flags["flagged"] == ["rectus_femoris", "gluteus_maximus"]
    pair = flags["crosstalk"]["rectus_femoris"]
    assert pair["neighbour"] == "vastus_lateralis" and pair["window"] == "stance"
    assert pair["r"] == pytest.approx(RF_VL_R["stance"], abs=R_TOL)
    assert flags["baseline"]["gluteus_maximus"] == pytest.approx(FLOORS["gluteus_maximus"], abs=R_TOL)
    assert flags["neighbours"]["rectus_femoris"] == ["vastus_lateralis", "vastus_medialis", "tensor_fasciae_latae"]
    assert emg_flags_line(study.summary).startswith("EMG flags: rectus_femoris follows vastus_lateralis (r = 0.92")
    study.save()
    on_disk = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert on_disk["emg_flags"] == json.loads(json.dumps(flags))
    page = (tmp_path / "out" / "report.html").read_text()
    assert "EMG channel flags: crosstalk and baseline" in page and "yes: vastus_lateralis, r = 0.92" in page


def test_a_trial_without_neighbour_channels_has_an_empty_crosstalk_set_and_the_same_model(default_gait,
                                                                                          quick_calibration):
    import dataclasses

    from exotendon.calibration import CalibrationSettings, calibrate
    from exotendon.report.emg_flags import flags_from_record

    bare = dataclasses.replace(default_gait, emg_auxiliary={})
    # with the auxiliary channels: the session's quick_calibration, calibrate(load_gait(),
    # CalibrationSettings(popsize=4, maxiter=3)) (root conftest.py); without them, the same call
    with_aux, without = quick_calibration, calibrate(bare, CalibrationSettings(popsize=4, maxiter=3))
    record = json.loads(without.timeseries.attrs["emg_crosstalk"])
    assert record["crosstalk"] == [] and record["pairs"] == []
    assert record["neighbours"] == {c: [] for c in record["checked"]}
    block = flags_from_record(record)
    assert block["crosstalk"] == {} and block["flagged"] == ["gluteus_maximus"]  # its floor still shows
    # the auxiliary channels feed the check only: the calibration is the same to the last bit
    assert with_aux.step_h == without.step_h and with_aux.metrics == without.metrics
    for name in with_aux.timeseries.data_vars:
        np.testing.assert_array_equal(with_aux.timeseries[name].values, without.timeseries[name].values, err_msg=name)
    assert json.loads(with_aux.timeseries.attrs["emg_crosstalk"])["crosstalk"] == ["rectus_femoris"]
