"""The command line over a fake calibrate/sweep/design_map (the real gait readers): plumbing, the
progress display, output-folder permissions and the bad-input suite (exit 2, one stderr line, no
traceback, no output folder). The runs with the real API are in test_cli_end_to_end.py.

Only the tests about figures draw them (drawing is most of a fake run's time); the others run
with ``[output] figures = false`` (:func:`_no_figures`)."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

from exotendon import __version__, cli
from exotendon.config import StudySettings, load_settings
from exotendon.errors import ParameterError
from exotendon.names import MUSCLES
from exotendon.study import calibration_parameter_rows

from tests.unit.test_plots import synthetic_sweep, synthetic_timeseries
from tests.unit.test_report import SUMMARY_KEYS, JOINT_KEYS, MUSCLE_KEYS, Metrics, _Muscle, _Set

FIGURE_FILES = {
    "fig04_hip_moment_metabolic_power.png",
    "fig05_activations.png",
    "fig06_assistance_biological_moment.png",
    "fig07_flexor_extensor_moment.png",
    "fig08_mdc.png",
    "fig09_muscle_moment.png",
    "fig10_muscle_force.png",
    "fig11_muscle_power.png",
    "fig12_mechanical_work.png",
    "fig13_metabolic_energy_vs_stiffness.png",
}
RUN_FILES = {"results.nc", "summary.json", "summary.csv", "calibration.json", "figures", "report.html", ".exotendon-output.json"}
DESIGN_FILES = {"design.nc", "design_summary.json", "calibration.json", "figures", ".exotendon-output.json"}
#: design_summary.json keys documented in docs/cli.md (top level, and nested blocks).
DESIGN_SUMMARY_KEYS = {
    "exotendon_version", "redistribution", "optimum_stiffness_nm_per_rad", "optimum_engagement_angle_deg",
    "optimum_metabolic_energy_j", "metabolic_change_percent", "optimum_infeasible_fraction",
    "optimum_on_grid_edge", "feasible_optimum", "metabolic_energy_no_spring_j", "per_angle_optimum",
    "stiffness_grid_nm_per_rad", "engagement_angle_grid_deg", "calibration_file", "data", "settings",
}
DESIGN_FEASIBLE_KEYS = {"stiffness_nm_per_rad", "engagement_angle_deg", "metabolic_energy_j", "metabolic_change_percent"}
DESIGN_PER_ANGLE_KEYS = {"engagement_angle_deg", "optimal_stiffness_nm_per_rad", "optimal_metabolic_energy_j",
                         "optimal_change_percent"}


# ------------------------------------------------------------------------------- fake API


@dataclass(frozen=True)
class FakeCalibration:
    gait: Any
    kwargs: dict
    timeseries: xr.Dataset = field(repr=False)
    metrics: Metrics = field(default_factory=Metrics)
    muscles: Any = field(default_factory=lambda: _Set(muscles=tuple(_Muscle(m, 0.003) for m in MUSCLES)))

    def save(self, path):
        Path(path).write_text(json.dumps({"format": "fake-calibration", "kwargs": self.kwargs}))
        return Path(path)


def calibrate_kwargs(settings, model):
    """The calibration settings as the flat keywords the tests compare (settings and model fields)."""
    return {"seed": settings.seed, "variant": settings.variant, "objective": settings.objective,
            "curves": model.curves, "tendon": model.tendon, "pennation": model.pennation,
            "model_mass": model.model_mass}


class FakeAPI:
    """calibrate/sweep stand-ins that record their arguments; results depend on them only.
    A ``progress`` callback, when given, is called as the real API does (monotone to 1.0) and
    recorded in ``progress_calls`` (it is never part of ``calls``)."""

    def __init__(self, fail_in: str | None = None):
        self.calls: list[tuple[str, dict]] = []
        self.models: list[tuple[Any, Any]] = []  # (model, settings.model) of each calibrate call
        self.progress_calls: list[tuple[str, str, float]] = []
        self.fail_in = fail_in

    def _report(self, who, progress, stages):
        if progress is None:
            return
        for k, stage in enumerate(stages, start=1):
            fraction = k / len(stages)
            self.progress_calls.append((who, stage, fraction))
            progress(stage, fraction)

    def calibrate(self, gait, settings, *, model, progress=None):
        kw = calibrate_kwargs(settings, model)
        self.calls.append(("calibrate", kw))
        self.models.append((model, settings.model))
        self._report("calibrate", progress, ("step H: differential evolution", "step I: fiber-length grid search"))
        if self.fail_in == "calibrate":
            raise ParameterError("calibrate: model_mass = 70 kg is out of bounds; expected a test failure")
        return FakeCalibration(gait=gait, kwargs=dict(kw), timeseries=synthetic_timeseries())

    def load_calibration(self, path):
        data = json.loads(Path(path).read_text())
        if data.get("format") != "fake-calibration":
            raise ParameterError(f"{path}: format = {data.get('format')!r}; expected 'fake-calibration'")
        from exotendon.gait import load_gait

        return FakeCalibration(gait=load_gait(), kwargs=data["kwargs"], timeseries=synthetic_timeseries())

    def sweep(self, calibration, settings, *, spring, progress=None):
        stiffness, redistribution = settings.stiffness_grid(), settings.redistribution
        engagement_angle = spring.engagement_angle
        self._report("sweep", progress, ("redistribution", "fiber state", "work and metabolic assembly"))
        self.calls.append(
            ("sweep", {"stiffness": np.asarray(stiffness), "redistribution": redistribution,
                       "engagement_angle": engagement_angle})
        )
        if self.fail_in == "sweep":
            raise ParameterError("sweep: stiffness = -1 N·m/rad; expected >= 0")
        ds = synthetic_sweep(stiffness=stiffness, energy_min_at=min(2, len(stiffness) - 1))
        ds.attrs.update(redistribution=redistribution, engagement_angle=engagement_angle,
                        seed=calibration.kwargs["seed"])
        return ds

    def design_map(self, calibration, settings, *, sweep, spring):
        stiffness, redistribution = sweep.stiffness_grid(), sweep.redistribution
        engagement_angle = settings.engagement_angle_grid()
        # no progress parameter: the real design_map takes none, so the CLI must not pass one
        self.calls.append(("design_map", {"stiffness": np.asarray(stiffness), "engagement_angle": np.asarray(engagement_angle),
                                          "redistribution": redistribution}))
        if self.fail_in == "design_map":
            raise ParameterError("engagement_angle has shape (0,); expected a non-empty 1-D grid")
        return synthetic_design(stiffness, engagement_angle, redistribution=redistribution,
                                seed=calibration.kwargs.get("seed"))


def synthetic_design(stiffness, engagement_angle, *, redistribution="seed", seed=None) -> xr.Dataset:
    """A small Dataset with the design_map variables the CLI reads: a saving that grows with θe,
    the optimum on the last angle at the second stiffness, and no feasible cell but J = 0
    (feasible optimum θe* undefined, NaN)."""
    j = np.asarray(stiffness, dtype=float)
    theta = np.asarray(engagement_angle, dtype=float)
    ref = 60.0
    gain = np.clip(theta - theta[0], 0.0, None)[:, None]
    total = ref - gain * j * np.exp(-j / max(j[1], 1.0))  # (T, K): minimum at J = j[1] on the last angle
    change = 100.0 * (total - ref) / ref
    infeasible = np.where((j > 0)[None, :] & (gain > 0), 0.25, 0.0)
    i, k = np.unravel_index(int(np.argmin(total)), total.shape)
    opt_k = np.argmin(total, axis=1)
    tk = ("engagement_angle", "stiffness")
    var = lambda dims, v, units: xr.Variable(dims, np.asarray(v), {"units": units})  # noqa: E731
    ds = xr.Dataset(
        {
            "total_metabolic_energy": var(tk, total, "J"),
            "metabolic_change_percent": var(tk, change, "%"),
            "infeasible_fraction": var(tk, infeasible, "1"),
            "peak_spring_energy": var(tk, 0.5 * j[None, :] * gain**2, "J"),
            "peak_assistance_moment": var(tk, j[None, :] * gain, "N·m"),
            "optimal_stiffness": var(("engagement_angle",), j[opt_k], "N·m/rad"),
            "optimal_energy": var(("engagement_angle",), total[np.arange(theta.size), opt_k], "J"),
            "optimal_change_percent": var(("engagement_angle",), change[np.arange(theta.size), opt_k], "%"),
            "optimal_refined": var(("engagement_angle",), np.zeros(theta.size, dtype=bool), "1"),
            "optimum_stiffness": xr.Variable((), j[k], {"units": "N·m/rad", "on_grid_edge": 1}),
            "optimum_engagement_angle": var((), theta[i], "rad"),
            "optimum_energy": var((), total[i, k], "J"),
            "optimum_change_percent": var((), change[i, k], "%"),
            "optimum_infeasible_fraction": var((), infeasible[i, k], "1"),
            "feasible_optimum_stiffness": var((), 0.0, "N·m/rad"),
            "feasible_optimum_engagement_angle": var((), np.nan, "rad"),
            "feasible_optimum_energy": var((), ref, "J"),
            "feasible_optimum_change_percent": var((), 0.0, "%"),
            "feasible_optimum_infeasible_fraction": var((), 0.0, "1"),
            "reference_energy": var((), ref, "J"),
        },
        coords={"engagement_angle": ("engagement_angle", theta), "engagement_angle_deg": ("engagement_angle", np.rad2deg(theta)),
                "stiffness": ("stiffness", j)},
        attrs={"study": "design_map", "redistribution": redistribution, "knee_balance": False,
               "parameters": json.dumps({"seed": seed})},
    )
    return ds


@pytest.fixture
def fake(monkeypatch):
    real = cli._backend()
    api = FakeAPI()
    monkeypatch.setattr(
        cli, "_backend",
        lambda: cli.Backend(real.load_gait, real.read_gait, api.calibrate, api.load_calibration, api.sweep,
                            api.design_map),
    )
    return api


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = cli.main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _no_figures(tmp_path: Path) -> str:
    """A configuration that writes no figures and no report (for tests about something else)."""
    path = tmp_path / "no_figures.toml"
    path.write_text("[output]\nfigures = false\nreport = false\n")
    return str(path)


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".partial-" in p.name or ".old-" in p.name)


# ------------------------------------------------------------------------------- plumbing


def test_version(capsys):
    code, out, err = _run(capsys, "--version")
    assert (code, out, err) == (0, f"exotendon {__version__}\n", "")


def test_python_dash_m_and_script_entry_point():
    out = subprocess.run([sys.executable, "-m", "exotendon", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == f"exotendon {__version__}"
    bad = subprocess.run([sys.executable, "-m", "exotendon", "run", "--stiffness", "x"], capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.splitlines() == ["exotendon: error: --stiffness x: expected START:STOP:STEP in N·m/rad, e.g. 0:1000:25"]


def test_run_writes_every_output(fake, tmp_path, capsys, figures_not_drawn):
    out = tmp_path / "out"
    code, stdout, err = _run(capsys, "run", "--out", str(out), "--stiffness", "0:300:100")
    assert code == 0, err
    assert err == ""
    assert set(p.name for p in out.iterdir()) == RUN_FILES
    assert set(p.name for p in (out / "figures").iterdir()) == FIGURE_FILES
    assert _leftovers(tmp_path) == []
    # stdout is not a terminal: no progress display, only the final line; no callback is
    # handed to the API at all
    assert stdout.count("\n") == 1 and stdout.startswith("exotendon: wrote ")
    assert "optimal stiffness 200 N·m/rad" in stdout
    assert "\x1b" not in stdout and "\r" not in stdout and "━" not in stdout and "Calibrating" not in stdout
    assert fake.progress_calls == []

    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == SUMMARY_KEYS
    assert set(summary["joint"]) == JOINT_KEYS
    assert all(set(summary["muscles"][m]) == MUSCLE_KEYS for m in MUSCLES)
    assert summary["exotendon_version"] == __version__
    assert summary["optimal_stiffness_nm_per_rad"] == 200.0
    assert summary["settings"]["sweep"]["stiffness_step"] == 100.0
    assert summary["settings"]["config_file"] == "(built-in defaults)"
    assert summary["data"]["source"] == "built-in default cycle"
    assert "falisse" in summary["data"]["provenance"].lower()
    assert summary["paper"]["joint"]["r2"] == 0.883

    lines = (out / "summary.csv").read_text().splitlines()
    assert len(lines) == 1 + 4 and lines[0].startswith("stiffness_nm_per_rad,total_metabolic_energy_j")

    sweep_ds = xr.load_dataset(out / "results.nc")
    ts = xr.load_dataset(out / "results.nc", group=cli.CALIBRATION_GROUP)
    np.testing.assert_array_equal(sweep_ds["stiffness"].values, [0, 100, 200, 300])
    assert sweep_ds["feasible"].dtype == bool
    assert json.loads(sweep_ds.attrs["summary_json"]) == summary
    assert "test_activation" in ts and "published" in ts["test_activation"].attrs["source"]
    html = (out / "report.html").read_text()
    # issue 16: report.html is the interactive page of results.nc (the ten PNGs stay in figures/,
    # no longer embedded: they alone were 2.9 MB); its data block holds the sweep's grid
    assert html.count("data:image/png;base64,") == 0 and "id='report-data'" in html
    payload = json.loads(html.split("<script type='application/json' id='report-data'>")[1].split("</script>")[0])
    assert payload["stiffness"] == [0.0, 100.0, 200.0, 300.0]


def test_progress_bars_on_a_terminal_follow_the_api_callbacks(fake, tmp_path, capsys, monkeypatch):
    """On a terminal (forced), the calibration and the sweep each get a callback and their bars
    reach 100 %; --quiet on the same terminal prints nothing and passes no callback."""
    import io

    from rich.console import Console

    screen = io.StringIO()
    monkeypatch.setattr(cli, "_console", lambda: Console(file=screen, force_terminal=True, width=120))
    code, _, err = _run(capsys, "run", "--out", str(tmp_path / "o"), "--stiffness", "0:100:50",
                        "--config", _no_figures(tmp_path))
    assert code == 0, err
    assert [who for who, _, _ in fake.progress_calls] == ["calibrate"] * 2 + ["sweep"] * 3
    text = screen.getvalue()
    assert "Calibrating" in text and "Sweeping 3 stiffnesses (seed)" in text and "100%" in text

    fake.progress_calls.clear()
    screen.seek(0)
    screen.truncate()
    code, out, err = _run(capsys, "run", "--out", str(tmp_path / "q"), "--stiffness", "0:100:50", "--quiet",
                          "--config", _no_figures(tmp_path))
    assert (code, out, err, screen.getvalue()) == (0, "", "", "")
    assert fake.progress_calls == []


def test_output_folder_gets_the_umask_mode_not_0700(fake, tmp_path, capsys):
    import os
    import stat

    old = os.umask(0o022)
    try:
        code, _, err = _run(capsys, "run", "--out", str(tmp_path / "o"), "--stiffness", "0:100:50", "-q",
                            "--config", _no_figures(tmp_path))
    finally:
        os.umask(old)
    assert code == 0, err
    assert stat.S_IMODE((tmp_path / "o").stat().st_mode) == 0o755


def test_config_file_and_api_give_identical_results(fake, tmp_path, capsys):
    cfg_path = tmp_path / "study.toml"
    cfg_path.write_text(
        "[calibration]\nseed = 11\nobjective = \"seed\"\n[model]\ntendon = \"rigid\"\nmodel_mass = 62.0\n"
        "[sweep]\nstiffness_start = 50\nstiffness_stop = 250\nstiffness_step = 50\n"
        "redistribution = \"static_optimization\"\n[spring]\nengagement_angle_deg = -5\n"
        "[output]\nfigures = false\nreport = false\n"
    )
    out = tmp_path / "out"
    code, _, err = _run(capsys, "run", "--config", str(cfg_path), "--out", str(out), "--quiet")
    assert code == 0, err
    (cal_name, cal_kw), (sw_name, sw_kw) = fake.calls
    settings = load_settings(cfg_path)
    assert cal_name == "calibrate" and cal_kw == calibrate_kwargs(settings.calibration, settings.model)
    assert cal_kw == {"seed": 11, "variant": "improved", "objective": "seed", "curves": "luo2022",
                      "tendon": "rigid", "pennation": "none", "model_mass": 62.0}
    assert sw_name == "sweep" and sw_kw["redistribution"] == "static_optimization"
    np.testing.assert_array_equal(sw_kw["stiffness"], settings.sweep.stiffness_grid())
    assert sw_kw["engagement_angle"] == pytest.approx(np.deg2rad(-5))

    # the same API calls made directly give the Dataset that results.nc holds
    from exotendon.gait import load_gait

    direct_api = FakeAPI()
    direct = direct_api.sweep(direct_api.calibrate(load_gait(), settings.calibration, model=settings.model),
                              settings.sweep, spring=settings.spring)
    written = xr.load_dataset(out / "results.nc")
    for name in direct.data_vars:
        np.testing.assert_array_equal(written[name].values, direct[name].values, err_msg=name)
        assert written[name].attrs["units"] == direct[name].attrs["units"]
    assert written.attrs["seed"] == 11


def test_command_line_overrides_reach_the_api(fake, tmp_path, capsys):
    code, out, err = _run(capsys, "run", "--out", str(tmp_path / "o"), "--stiffness", "0:50:25", "--seed", "5",
                          "--redistribution", "static_optimization", "--quiet", "--config", _no_figures(tmp_path))
    assert (code, out, err) == (0, "", "")
    (_, cal_kw), (_, sw_kw) = fake.calls
    assert cal_kw["seed"] == 5
    np.testing.assert_array_equal(sw_kw["stiffness"], [0.0, 25.0, 50.0])
    assert sw_kw["redistribution"] == "static_optimization"


def test_model_flags_reach_the_api_as_the_one_model(fake, tmp_path, capsys):
    """--anatomy and --osim are the [model] keys anatomy and osim (issue 10): the calibration gets
    them in the study's one model; a bad value is one line naming the flag."""
    code, out, err = _run(capsys, "run", "--out", str(tmp_path / "o"), "--anatomy", "paper", "--quiet",
                          "--config", _no_figures(tmp_path))
    assert (code, out, err) == (0, "", "")
    model, in_settings = fake.models[-1]
    assert model.anatomy == "paper" and in_settings == model and model.osim is None
    osim = tmp_path / "subject.osim"
    osim.write_text("<OpenSimDocument/>")
    code, out, err = _run(capsys, "calibrate", "--out", str(tmp_path / "c"), "--osim", str(osim), "--quiet")
    assert (code, out, err) == (0, "", "")
    model, in_settings = fake.models[-1]
    assert model.osim == osim and in_settings == model and model.anatomy == "subject"
    code, out, err = _run(capsys, "run", "--out", str(tmp_path / "x"), "--anatomy", "lever")
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert err.startswith('exotendon: error: --anatomy lever: anatomy = "lever": expected one of "subject", "paper"'), err
    assert not (tmp_path / "x").exists()


def test_data_option_reads_the_file(fake, tmp_path, capsys):
    from exotendon.gait import load_gait

    csv = load_gait().to_csv(tmp_path / "walk.csv")
    code, _, err = _run(capsys, "run", "--data", str(csv), "--out", str(tmp_path / "o"), "--stiffness", "0:100:50", "-q",
                        "--config", _no_figures(tmp_path))
    assert code == 0, err
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["data"]["source"] == str(csv)


def test_force_replaces_an_existing_output_folder(fake, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.txt").write_text("old")
    from exotendon._files import MARKER_FILE, marker_text

    (out / MARKER_FILE).write_text(marker_text())  # exotendon wrote it: --force may replace it
    code, _, err = _run(capsys, "run", "--out", str(out), "--stiffness", "0:100:50", "--force", "-q",
                        "--config", _no_figures(tmp_path))
    assert code == 0, err
    assert not (out / "old.txt").exists() and (out / "summary.json").exists()
    assert _leftovers(tmp_path) == []


def test_failure_inside_the_api_leaves_no_folder(monkeypatch, tmp_path, capsys):
    real = cli._backend()
    for stage in ("calibrate", "sweep"):
        api = FakeAPI(fail_in=stage)
        monkeypatch.setattr(cli, "_backend", lambda api=api: cli.Backend(
            real.load_gait, real.read_gait, api.calibrate, api.load_calibration, api.sweep))
        code, _, err = _run(capsys, "run", "--out", str(tmp_path / "out"), "--stiffness", "0:100:50")
        assert code == 2
        assert err.count("\n") == 1 and err.startswith(f"exotendon: error: {stage}:")
        assert not (tmp_path / "out").exists() and _leftovers(tmp_path) == []


def test_calibrate_then_sweep_then_figures(fake, tmp_path, capsys, figures_not_drawn):
    cal_dir = tmp_path / "cal"
    code, _, err = _run(capsys, "calibrate", "--out", str(cal_dir), "--seed", "3", "-q")
    assert code == 0, err
    assert {p.name for p in cal_dir.iterdir()} == {"calibration.json", "timeseries.nc", "calibration_metrics.json", ".exotendon-output.json"}
    metrics = json.loads((cal_dir / "calibration_metrics.json").read_text())
    assert metrics["metrics"]["joint_r2"] == 0.91
    ts = xr.load_dataset(cal_dir / "timeseries.nc")
    assert set(ts.data_vars) >= {"measured_hip_moment", "model_hip_moment", "test_activation"}

    sw_dir = tmp_path / "sw"
    code, _, err = _run(capsys, "sweep", str(cal_dir / "calibration.json"), "--out", str(sw_dir),
                        "--stiffness", "0:200:100", "-q", "--config", _no_figures(tmp_path))
    assert code == 0, err
    assert {p.name for p in sw_dir.iterdir()} == RUN_FILES - {"figures", "report.html"} | {"sweep_source.json"}
    assert xr.load_dataset(sw_dir / "results.nc").attrs["seed"] == 3  # the calibration was the saved one

    fig_dir = tmp_path / "fig"
    code, _, err = _run(capsys, "figures", str(sw_dir / "results.nc"), "--out", str(fig_dir), "-q")
    assert code == 0, err
    assert {p.name for p in (fig_dir / "figures").iterdir()} == FIGURE_FILES
    html = (fig_dir / "report.html").read_text()
    assert "J* = 200 N·m/rad" in html and "0.883" in html  # summary restored from results.nc


def test_output_toggles(fake, tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[output]\nfigures = false\nreport = false\n")
    code, _, err = _run(capsys, "run", "--config", str(cfg), "--out", str(tmp_path / "o"), "--stiffness", "0:100:50", "-q")
    assert code == 0, err
    assert {p.name for p in (tmp_path / "o").iterdir()} == RUN_FILES - {"figures", "report.html"}


def test_api_warnings_are_printed_once_after_a_successful_run(monkeypatch, tmp_path, capsys):
    import warnings

    real = cli._backend()
    api = FakeAPI()

    def noisy_sweep(calibration, settings, **kw):
        for _ in range(3):
            warnings.warn("sweep: 2 samples reached the activation bound", RuntimeWarning, stacklevel=1)
        return api.sweep(calibration, settings, **kw)

    monkeypatch.setattr(cli, "_backend", lambda: cli.Backend(
        real.load_gait, real.read_gait, api.calibrate, api.load_calibration, noisy_sweep))
    code, _, err = _run(capsys, "run", "--out", str(tmp_path / "o"), "--stiffness", "0:100:50", "-q",
                        "--config", _no_figures(tmp_path))
    assert code == 0
    assert err.splitlines() == [
        "exotendon: warning: sweep: 2 samples reached the activation bound (RuntimeWarning)"
    ]


def test_parameter_rows_mark_fitted_values_with_their_start_value():
    start = _Set(muscles=tuple(_Muscle(m, 0.003) for m in MUSCLES))
    fitted = _Set(muscles=(_Muscle("iliopsoas", 0.004),) + start.muscles[1:])
    cal = FakeCalibration(gait=None, kwargs={}, timeseries=synthetic_timeseries(), muscles=fitted)
    object.__setattr__(cal, "start_muscles", start)
    rows = {(r["group"], r["name"]): r for r in calibration_parameter_rows(cal)}
    il = rows[("muscles.iliopsoas", "pcsa")]
    assert il["value"] == 0.004
    assert il["source"] == "fitted by the calibration (start value 0.003 m²); Rajagopal et al. 2016 (lumped)"
    assert rows[("muscles.hamstrings", "pcsa")]["source"] == "Rajagopal et al. 2016 (lumped)"


def test_design_calibrates_maps_and_writes_its_outputs(fake, tmp_path, capsys):
    """design = calibrate (with [calibration]/--seed) + design_map on the [sweep] stiffness grid,
    the [design] engagement-angle grid (in rad) and [sweep] redistribution; --options win."""
    cfg_path = tmp_path / "study.toml"
    cfg_path.write_text(
        "[sweep]\nstiffness_step = 50\nstiffness_stop = 100\nredistribution = \"static_optimization\"\n"
        "[design]\nengagement_angle_start_deg = -10\nengagement_angle_stop_deg = 10\nengagement_angle_step_deg = 10\n"
        "[output]\nfigures = false\nreport = false\n"
    )
    out = tmp_path / "o"
    code, stdout, err = _run(capsys, "design", "--config", str(cfg_path), "--out", str(out), "--seed", "4")
    assert code == 0, err
    assert err == ""
    assert {p.name for p in out.iterdir()} == DESIGN_FILES - {"figures"}
    assert _leftovers(tmp_path) == []
    (_, cal_kw), (name, dm_kw) = fake.calls
    assert name == "design_map" and cal_kw["seed"] == 4
    np.testing.assert_array_equal(dm_kw["stiffness"], [0.0, 50.0, 100.0])
    np.testing.assert_array_equal(dm_kw["engagement_angle"], np.deg2rad([-10.0, 0.0, 10.0]))
    assert dm_kw["redistribution"] == "static_optimization"
    assert fake.progress_calls == []  # not a terminal: no callbacks

    summary = json.loads((out / "design_summary.json").read_text())
    assert set(summary) == DESIGN_SUMMARY_KEYS
    assert set(summary["feasible_optimum"]) == DESIGN_FEASIBLE_KEYS
    assert [set(row) for row in summary["per_angle_optimum"]] == [DESIGN_PER_ANGLE_KEYS] * 3
    assert summary["optimum_stiffness_nm_per_rad"] == 50.0
    assert summary["optimum_engagement_angle_deg"] == pytest.approx(10.0)
    assert summary["feasible_optimum"]["engagement_angle_deg"] is None  # NaN → null
    assert summary["metabolic_energy_no_spring_j"] == 60.0
    assert summary["optimum_on_grid_edge"] is True
    assert [row["engagement_angle_deg"] for row in summary["per_angle_optimum"]] == pytest.approx([-10.0, 0.0, 10.0])
    assert summary["engagement_angle_grid_deg"] == {"start": -10.0, "stop": 10.0, "step": 10.0, "n": 3}
    assert summary["stiffness_grid_nm_per_rad"] == {"start": 0.0, "stop": 100.0, "step": 50.0, "n": 3}
    assert summary["redistribution"] == "static_optimization"
    assert summary["calibration_file"] is None
    assert summary["data"]["source"] == "built-in default cycle" and "falisse" in summary["data"]["provenance"].lower()
    assert summary["settings"]["design"] == {"engagement_angle_start_deg": -10.0, "engagement_angle_stop_deg": 10.0,
                                             "engagement_angle_step_deg": 10.0}
    assert summary["settings"]["config_file"] == str(cfg_path) and summary["exotendon_version"] == __version__
    written = xr.load_dataset(out / "design.nc")
    assert json.loads(written.attrs["summary_json"]) == summary
    np.testing.assert_array_equal(written["engagement_angle"].values, np.deg2rad([-10.0, 0.0, 10.0]))
    assert stdout.count("\n") == 1 and stdout.startswith(f"exotendon: wrote {out} in ")
    assert "optimum J* = 50 N·m/rad, θe* = 10° (on the grid edge): metabolic change" in stdout

    # --engagement-angle-deg / --stiffness / --redistribution override the file
    fake.calls.clear()
    code, _, err = _run(capsys, "design", "--config", str(cfg_path), "--out", str(tmp_path / "o2"), "-q",
                        "--engagement-angle-deg", "0:5:5", "--stiffness", "0:10:10", "--redistribution", "seed")
    assert code == 0, err
    _, (_, dm_kw) = fake.calls
    np.testing.assert_array_equal(dm_kw["engagement_angle"], np.deg2rad([0.0, 5.0]))
    np.testing.assert_array_equal(dm_kw["stiffness"], [0.0, 10.0])
    assert dm_kw["redistribution"] == "seed"


def test_design_defaults_are_the_design_map_defaults(fake, tmp_path, capsys):
    design = pytest.importorskip("exotendon.design")
    stiffness_sweep = pytest.importorskip("exotendon.stiffness_sweep")
    code, _, err = _run(capsys, "design", "--out", str(tmp_path / "o"), "-q", "--config", _no_figures(tmp_path))
    assert code == 0, err
    _, (_, dm_kw) = fake.calls
    np.testing.assert_array_equal(dm_kw["engagement_angle"], design.DEFAULT_ENGAGEMENT_ANGLE)
    np.testing.assert_array_equal(dm_kw["stiffness"], stiffness_sweep.DEFAULT_STIFFNESS)
    assert dm_kw["redistribution"] == "seed"


def test_design_from_a_saved_calibration_does_not_calibrate(fake, tmp_path, capsys):
    cal_dir = tmp_path / "cal"
    code, _, err = _run(capsys, "calibrate", "--out", str(cal_dir), "--seed", "3", "-q")
    assert code == 0, err
    fake.calls.clear()
    out = tmp_path / "d"
    code, _, err = _run(capsys, "design", "--calibration", str(cal_dir / "calibration.json"), "--out", str(out),
                        "--stiffness", "0:100:50", "--engagement-angle-deg", "-5:5:5", "-q", "--config", _no_figures(tmp_path))
    assert code == 0, err
    assert [name for name, _ in fake.calls] == ["design_map"]
    assert json.loads(xr.load_dataset(out / "design.nc").attrs["parameters"])["seed"] == 3  # the saved calibration
    summary = json.loads((out / "design_summary.json").read_text())
    assert summary["calibration_file"] == str(cal_dir / "calibration.json")
    assert summary["data"]["source"] == f"{cal_dir / 'calibration.json'} (saved calibration)"


def test_design_progress_bars_on_a_terminal(fake, tmp_path, capsys, monkeypatch):
    """The calibration bar follows its callback; the map (no callback in design_map) is one stage bar."""
    import io

    from rich.console import Console

    screen = io.StringIO()
    monkeypatch.setattr(cli, "_console", lambda: Console(file=screen, force_terminal=True, width=120))
    code, _, err = _run(capsys, "design", "--out", str(tmp_path / "o"), "--stiffness", "0:100:50",
                        "--engagement-angle-deg", "0:10:10", "--config", _no_figures(tmp_path))
    assert code == 0, err
    assert [who for who, _, _ in fake.progress_calls] == ["calibrate"] * 2
    text = screen.getvalue()
    assert "Calibrating" in text and "Mapping 2 engagement angles × 3 stiffnesses (seed)" in text and "100%" in text


def test_design_failure_inside_the_api_leaves_no_folder(monkeypatch, tmp_path, capsys):
    real = cli._backend()
    api = FakeAPI(fail_in="design_map")
    monkeypatch.setattr(cli, "_backend", lambda: cli.Backend(
        real.load_gait, real.read_gait, api.calibrate, api.load_calibration, api.sweep, api.design_map))
    code, _, err = _run(capsys, "design", "--out", str(tmp_path / "out"), "--stiffness", "0:100:50")
    assert code == 2
    assert err.splitlines() == ["exotendon: error: engagement_angle has shape (0,); expected a non-empty 1-D grid"]
    assert not (tmp_path / "out").exists() and _leftovers(tmp_path) == []


def test_backend_defaults_design_map_to_the_real_api():
    real = cli._backend()
    five = cli.Backend(real.load_gait, real.read_gait, real.calibrate, real.load_calibration, real.sweep)
    assert five.design_map is cli._design_map is real.design_map


def test_design_summary_keys_are_documented():
    docs = Path(__file__).resolve().parents[2] / "docs" / "cli.md"
    if not docs.exists():
        pytest.skip("docs/cli.md not in this checkout")
    text = docs.read_text()
    section = text[text.index("### design_summary.json keys"):]
    for key in DESIGN_SUMMARY_KEYS | {f"feasible_optimum.{{{', '.join(sorted(DESIGN_FEASIBLE_KEYS))}}}"}:
        assert f"`{key}" in section, key


# ------------------------------------------------------------------------------- bad input


def _bad_cases(tmp: Path) -> dict[str, tuple[list[str], str]]:
    """name → (argv, expected start of the error message after 'exotendon: error: ')."""
    (tmp / "garbage.csv").write_text("hello,world\n1,2\n")
    (tmp / "empty.csv").write_text("")
    (tmp / "walk.xyz").write_text("xx")
    (tmp / "bad.mat").write_text("garbage")
    (tmp / "bad.toml").write_text("[sweep\n")
    (tmp / "unknown.toml").write_text("[sweep]\nstifness = 5\n")
    (tmp / "bounds.toml").write_text("[sweep]\nstiffness_step = -5\n")
    (tmp / "exists").mkdir()
    (tmp / "afile").write_text("x")
    (tmp / "notnetcdf.nc").write_text("not netcdf")
    (tmp / "cal.json").write_text("{not json")
    (tmp / "emptydir").mkdir()
    (tmp / "design_unknown.toml").write_text("[design]\nengagement_angle_deg = 5\n")
    (tmp / "design_type.toml").write_text('[design]\nengagement_angle_step_deg = "2"\n')
    (tmp / "design_bounds.toml").write_text("[design]\nengagement_angle_stop_deg = 120\n")
    out = str(tmp / "out")
    return {
        "missing data file": (["run", "--data", str(tmp / "nope.csv"), "--out", out], f"{tmp / 'nope.csv'}: no such data file"),
        "malformed csv": (["run", "--data", str(tmp / "garbage.csv"), "--out", out], f"{tmp / 'garbage.csv'}: no 'percent_gc"),
        "empty csv": (["run", "--data", str(tmp / "empty.csv"), "--out", out], f"{tmp / 'empty.csv'}:"),
        "unknown data suffix": (["run", "--data", str(tmp / "walk.xyz"), "--out", out], f"{tmp / 'walk.xyz'}: unknown gait file kind"),
        "malformed mat": (["run", "--data", str(tmp / "bad.mat"), "--out", out], f"{tmp / 'bad.mat'}:"),
        "data folder not a dataset": (["run", "--data", str(tmp / "emptydir"), "--out", out], ""),
        "missing config": (["run", "--config", str(tmp / "nope.toml"), "--out", out], f"{tmp / 'nope.toml'}: no such configuration file"),
        "invalid toml": (["run", "--config", str(tmp / "bad.toml"), "--out", out], f"{tmp / 'bad.toml'}: invalid TOML"),
        "unknown config key": (["run", "--config", str(tmp / "unknown.toml"), "--out", out], f"{tmp / 'unknown.toml'}: [sweep] stifness = 5: unknown key"),
        "config value out of bounds": (["run", "--config", str(tmp / "bounds.toml"), "--out", out], f"{tmp / 'bounds.toml'}: [sweep] stiffness_step = -5: expected > 0"),
        "bad stiffness spec": (["run", "--stiffness", "0-1000", "--out", out], "--stiffness 0-1000: expected START:STOP:STEP"),
        "zero stiffness step": (["run", "--stiffness", "0:1000:0", "--out", out], "--stiffness 0:1000:0: stiffness_step = 0.0: expected > 0"),
        "bad redistribution": (["run", "--redistribution", "greedy", "--out", out], "--redistribution greedy: redistribution = \"greedy\""),
        "non-integer seed": (["run", "--seed", "one", "--out", out], "Invalid value for '--seed'"),
        "unknown option": (["run", "--stiffnes", "0:10:1", "--out", out], "No such option: --stiffnes"),
        "unknown command": (["runn"], "No such command 'runn'"),
        "existing out without force": (["run", "--out", str(tmp / "exists")], f"--out {tmp / 'exists'}: already exists; use --force"),
        "out parent missing": (["run", "--out", str(tmp / "no" / "such" / "out")], f"--out {tmp / 'no' / 'such' / 'out'}: parent folder"),
        "out under a file": (["run", "--out", str(tmp / "afile" / "out")], f"--out {tmp / 'afile' / 'out'}: {tmp / 'afile'} is not a folder"),
        "out is the working folder": (["run", "--out", str(tmp), "--force"], f"--out {tmp}: is the working folder or contains it"),
        "unwritable out": (["run", "--out", "/proc/exotendon-out"], "--out /proc/exotendon-out: cannot create a folder in /proc"),
        "figures from a non-netcdf": (["figures", str(tmp / "notnetcdf.nc"), "--out", out], f"{tmp / 'notnetcdf.nc'}: cannot read as NetCDF"),
        "figures from a missing file": (["figures", str(tmp / "nope.nc"), "--out", out], f"{tmp / 'nope.nc'}: no such results file"),
        "sweep from a missing calibration": (["sweep", str(tmp / "nope.json"), "--out", out], f"{tmp / 'nope.json'}: no such calibration file"),
        "export-osim missing calibration": (["export-osim", str(tmp / "nope.json"), "--out", str(tmp / "m.osim")], f"{tmp / 'nope.json'}: no such calibration file"),
        "export-osim negative stiffness": (["export-osim", str(tmp / "cal.json"), "--out", str(tmp / "m.osim"), "--stiffness", "-5"], "--stiffness -5: expected a finite value >= 0"),
        "design bad engagement-angle spec": (["design", "--engagement-angle-deg", "-20-20", "--out", out], "--engagement-angle-deg -20-20: expected START:STOP:STEP in degrees"),
        "design engagement angle out of range": (["design", "--engagement-angle-deg", "-100:20:2", "--out", out], "--engagement-angle-deg -100:20:2: engagement_angle_start_deg = -100.0: expected in [-90, 90] deg"),
        "design engagement-angle step zero": (["design", "--engagement-angle-deg", "0:10:0", "--out", out], "--engagement-angle-deg 0:10:0: engagement_angle_step_deg = 0.0: expected > 0 deg"),
        "design one engagement angle": (["design", "--engagement-angle-deg", "5", "--out", out], "--engagement-angle-deg 5: gives 1 engagement angle; expected at least 2"),
        "design one stiffness": (["design", "--stiffness", "200", "--out", out], "--stiffness 200: gives 1 stiffness; expected at least 2"),
        "design unknown [design] key": (["design", "--config", str(tmp / "design_unknown.toml"), "--out", out], f"{tmp / 'design_unknown.toml'}: [design] engagement_angle_deg = 5: unknown key; expected one of engagement_angle_start_deg"),
        "design [design] wrong type": (["design", "--config", str(tmp / "design_type.toml"), "--out", out], f"{tmp / 'design_type.toml'}: [design] engagement_angle_step_deg = \"2\": expected a number in degrees"),
        "design [design] out of bounds": (["design", "--config", str(tmp / "design_bounds.toml"), "--out", out], f"{tmp / 'design_bounds.toml'}: [design] engagement_angle_stop_deg = 120: expected in [-90, 90] deg"),
        "design from a missing calibration": (["design", "--calibration", str(tmp / "nope.json"), "--out", out], f"{tmp / 'nope.json'}: no such calibration file"),
        "design from a malformed calibration": (["design", "--calibration", str(tmp / "cal.json"), "--out", out], f"{tmp / 'cal.json'}: cannot read a calibration"),
        "design --data with --calibration": (["design", "--calibration", str(tmp / "cal.json"), "--data", str(tmp / "garbage.csv"), "--out", out], f"--data {tmp / 'garbage.csv'}: not with --calibration"),
        "design missing data file": (["design", "--data", str(tmp / "nope.csv"), "--out", out], f"{tmp / 'nope.csv'}: no such data file"),
        "design existing out without force": (["design", "--out", str(tmp / "exists")], f"--out {tmp / 'exists'}: already exists; use --force"),
    }



def _case_names() -> list[str]:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        return list(_bad_cases(Path(d)))


@pytest.mark.parametrize("name", _case_names())
def test_bad_input_exit_2_one_line_no_traceback_no_folder(name, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv, expected = _bad_cases(tmp_path)[name]
    before = {p.name for p in tmp_path.iterdir()}
    code, out, err = _run(capsys, *argv)
    assert code == 2, (name, out, err)
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err.startswith("exotendon: error: " + expected), err
    assert "Traceback" not in err + out
    assert {p.name for p in tmp_path.iterdir()} == before  # no output folder, no partial folder
    assert not Path("/proc/exotendon-out").exists()


def test_bad_input_suite_is_large_enough():
    assert len(_case_names()) >= 10


def test_bad_input_through_the_installed_script(tmp_path):
    exe = Path(sys.executable).with_name("exotendon")
    if not exe.exists():
        pytest.skip("the exotendon script is not installed beside this Python")
    res = subprocess.run([str(exe), "run", "--data", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert res.returncode == 2
    assert res.stderr.splitlines() == [f"exotendon: error: {tmp_path / 'nope.csv'}: no such data file or folder"]
    assert not (tmp_path / "o").exists()
