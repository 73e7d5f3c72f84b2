"""Issue 12, items 5-9 beyond the bad-input corpus: files read back through the API (no default
ever used silently), grid memory before allocation, byte-order marks, ``~``, messages in the
user's terms, and the command line's conventions (``-h``, no ``<bool>``, help text intact)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from exotendon import cli
from exotendon.calibration import Calibration
from exotendon.config import StudySettings, load_settings
from exotendon.errors import ExotendonError, ParameterError
from exotendon.readers import read_gait
from exotendon.resources import MEMORY_LIMIT_ENV, ResourceLimitError, check_grid_memory, grid_memory_bytes
from exotendon.schemas import DESIGN_FORMAT, SchemaError, netcdf_format_attrs
from exotendon.study import StudyFileError, read_results
from exotendon.study.files import read_design

from tests.integration.test_cli import FakeAPI, _no_figures, _run, fake  # noqa: F401  (fixture)

DEFAULT_CSV = Path(cli.__file__).with_name("data") / "default_gait.csv"


# ----------------------------------------------------------------------------- item 5


@pytest.fixture(scope="module")
def saved_calibration(tmp_path_factory, default_calibration) -> Path:
    path = tmp_path_factory.mktemp("cal") / "calibration.json"
    default_calibration.save(path)
    return path


def _variant(tmp_path: Path, source: Path, change) -> Path:
    data = json.loads(source.read_text())
    data = change(data)
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("change, match", [
    (lambda d: [1, 2], "holds a JSON list"),
    (lambda d: "text", "holds a JSON string"),
    (lambda d: {**d, "settings": "x"}, "key 'settings' = \"x\" \\(a string\\); expected a table"),
    (lambda d: {**d, "format_version": 99}, "format_version = 99; expected one of 1"),
    (lambda d: {k: v for k, v in d.items() if k != "gait"}, "no 'gait' section"),
    (lambda d: {**d, "settings": {k: v for k, v in d["settings"].items() if k != "tendon"}}, "no key 'settings.tendon'"),
    (lambda d: {**d, "step_h": {**d["step_h"], "beta0": "many"}}, "key 'step_h.beta0'"),
])
def test_calibration_load_refuses_what_does_not_match_the_schema(tmp_path, saved_calibration, change, match):
    path = _variant(tmp_path, saved_calibration, change)
    with pytest.raises(SchemaError, match=match) as info:
        Calibration.load(path)
    assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value)


def test_settings_x_no_longer_falls_back_to_the_defaults(tmp_path, saved_calibration, default_calibration):
    # before issue 12: "settings": "x" loaded with the default settings (r² 0.98 → 0.82)
    path = _variant(tmp_path, saved_calibration, lambda d: {**d, "settings": "x"})
    with pytest.raises(SchemaError):
        Calibration.load(path)
    back = Calibration.load(saved_calibration)
    assert back.settings == default_calibration.settings  # a good file still loads exactly


def test_calibration_with_a_bom_loads(tmp_path, saved_calibration, default_calibration):
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + saved_calibration.read_bytes())
    assert Calibration.load(path).settings == default_calibration.settings


def _design(attrs):
    theta, k = np.array([0.0, 0.1]), np.array([0.0, 10.0])
    tk = ("engagement_angle", "stiffness")
    return xr.Dataset({
        "total_metabolic_energy": (tk, np.ones((2, 2))), "metabolic_change_percent": (tk, np.zeros((2, 2))),
        "optimal_stiffness": ("engagement_angle", k), "optimum_stiffness": ((), 10.0),
        "optimum_engagement_angle": ((), 0.1),
    }, coords={"engagement_angle": theta, "stiffness": k}, attrs=attrs)


def test_design_nc_is_checked_when_read_back(tmp_path, fake, capsys):
    out = tmp_path / "d"
    code, _, err = _run(capsys, "design", "--out", str(out), "--stiffness", "0:100:50",
                        "--engagement-angle-deg", "-10:10:10", "-q", "--config", _no_figures(tmp_path))
    assert code == 0, err
    ds = read_design(out / "design.nc")  # what exotendon design writes passes
    assert ds.attrs["exotendon_format"] == DESIGN_FORMAT
    good = netcdf_format_attrs(DESIGN_FORMAT)
    cases = {
        "no_format.nc": (_design({}), "attribute exotendon_format = missing"),
        "version.nc": (_design({**good, "exotendon_format_version": 2}), "exotendon_format_version = 2"),
        "no_var.nc": (_design(good).drop_vars("optimum_stiffness"), "no variable optimum_stiffness"),
        "dims.nc": (_design(good).assign(total_metabolic_energy=("stiffness", [1.0, 2.0])),
                    "variable total_metabolic_energy has dims \\('stiffness',\\)"),
    }
    for name, (ds, match) in cases.items():
        ds.to_netcdf(tmp_path / name)
        with pytest.raises(StudyFileError, match=match):
            read_design(tmp_path / name)
    with pytest.raises(StudyFileError, match="no such design file"):
        read_design(tmp_path / "missing.nc")


def test_results_nc_written_by_run_carries_its_format(fake, tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = _run(capsys, "run", "--out", str(out), "--stiffness", "0:100:50", "-q", "--config", _no_figures(tmp_path))
    assert code == 0, err
    sweep, _ = read_results(out / "results.nc")
    assert sweep.attrs["exotendon_format"] == "exotendon.results" and sweep.attrs["exotendon_format_version"] == 1


# ----------------------------------------------------------------------------- item 6


def test_grid_memory_is_estimated_and_refused_with_how_to_shrink():
    assert grid_memory_bytes(2001, 100, 4, n_engagement_angle=181) > 11e9  # what died with a MemoryError
    with pytest.raises(ResourceLimitError, match="needs about 17 GB .* expected a coarser grid"):
        check_grid_memory(2001, 100, 4, n_engagement_angle=181, limit_bytes=4e9)
    assert check_grid_memory(101, 100, 4) < 1e8


def test_memory_limit_from_the_environment(monkeypatch, fake, tmp_path, capsys):
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "0.001")
    code, _, err = _run(capsys, "run", "--out", str(tmp_path / "o"), "--stiffness", "0:1000:1")
    assert code == 2 and err.startswith("exotendon: error: the sweep of 1001 stiffnesses") and err.count("\n") == 1
    assert not (tmp_path / "o").exists()
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "lots")
    code, _, err = _run(capsys, "run", "--out", str(tmp_path / "o"))
    assert code == 2 and err == f"exotendon: error: {MEMORY_LIMIT_ENV}=lots: expected a positive number of GB\n"


def test_run_study_refuses_a_grid_too_large(monkeypatch):
    from exotendon.study import run_study

    monkeypatch.setenv(MEMORY_LIMIT_ENV, "0.001")
    with pytest.raises(ResourceLimitError):
        run_study(None, StudySettings().with_overrides(stiffness="0:2000:1"))


def test_a_memory_error_is_one_line(monkeypatch, tmp_path, capsys):
    real = cli._backend()
    api = FakeAPI()

    def sweep(*args, **kwargs):
        raise MemoryError()

    monkeypatch.setattr(cli, "_backend", lambda: cli.Backend(real.load_gait, real.read_gait, api.calibrate,
                                                             api.load_calibration, sweep, api.design_map))
    code, out, err = _run(capsys, "run", "--out", str(tmp_path / "o"), "--stiffness", "0:100:50")
    assert code == 2 and err.startswith("exotendon: error: out of memory") and err.count("\n") == 1
    assert "Traceback" not in err and list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- item 7


def test_a_csv_utf8_with_a_bom_reads_as_without(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + DEFAULT_CSV.read_bytes())
    assert read_gait(path) == read_gait(DEFAULT_CSV)


def test_a_toml_with_a_bom_loads(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[sweep]\nstiffness_step = 25.0\n")
    assert load_settings(path).sweep.stiffness_step == 25.0


def test_an_sto_with_a_bom_reads(tmp_path, shared_data):
    folder = shared_data / "rajagopal2016_walk"
    coords = tmp_path / "coordinates.sto"
    coords.write_bytes(b"\xef\xbb\xbf" + (folder / "coordinates.sto").read_bytes())
    kw = dict(kind="opensim", window=(0.45, 1.5945), mass=85.07)
    a = read_gait({"coordinates": coords, "moments": folder / "id_walk.sto"}, **kw)
    b = read_gait({"coordinates": folder / "coordinates.sto", "moments": folder / "id_walk.sto"}, **kw)
    np.testing.assert_array_equal(a.hip_angle, b.hip_angle)


def test_tilde_is_expanded_everywhere(monkeypatch, fake, tmp_path, capsys):
    monkeypatch.setenv("HOME", str(tmp_path))
    (tmp_path / "walk.csv").write_bytes(DEFAULT_CSV.read_bytes())
    (tmp_path / "study.toml").write_text('[data]\npath = "~/walk.csv"\n[output]\ndirectory = "~/from-config"\n'
                                         "figures = false\nreport = false\n")
    code, _, err = _run(capsys, "run", "--config", "~/study.toml", "--stiffness", "0:100:50", "-q")
    assert code == 0, err
    assert (tmp_path / "from-config" / "summary.json").is_file()
    summary = json.loads((tmp_path / "from-config" / "summary.json").read_text())
    assert summary["data"]["source"] == str(tmp_path / "walk.csv")
    code, _, err = _run(capsys, "calibrate", "--data=~/walk.csv", "--out=~/from-flags", "-q")
    assert code == 0, err
    assert (tmp_path / "from-flags" / "calibration.json").is_file()
    code, _, err = _run(capsys, "figures", "~/nope.nc", "--out", "~/f")
    assert err == f"exotendon: error: {tmp_path / 'nope.nc'}: no such results file\n"


def test_stiffness_step_that_overflows_is_one_line(capsys, tmp_path):
    code, _, err = _run(capsys, "run", "--stiffness", "0:1000:1e-320", "--out", str(tmp_path / "o"))
    assert code == 2
    assert err == "exotendon: error: --stiffness 0:1000:1e-320: the step 1e-320 gives more than 10^7 values; expected a larger step\n"


# ----------------------------------------------------------------------------- item 8


def test_messages_name_the_file_and_the_unit_typed(tmp_path, capsys):
    ms = tmp_path / "walk.csv"
    ms.write_text("\n".join(("# stride_time: 1050" if ln.startswith("# stride_time") else ln)
                            for ln in DEFAULT_CSV.read_text().splitlines()) + "\n")
    code, _, err = _run(capsys, "run", "--data", str(ms), "--out", str(tmp_path / "o"))
    assert code == 2 and err.startswith(f"exotendon: error: {ms}: stride time 1050 s (from '# stride_time: 1050')")
    assert "Gait.stride_time" not in err and "milliseconds (1.05 s)" in err
    cal = tmp_path / "cal.json"
    cal.write_text("{}")
    code, _, err = _run(capsys, "export-osim", str(cal), "--out", str(tmp_path / "m.osim"), "--engagement-angle-deg", "1000")
    assert err == "exotendon: error: --engagement-angle-deg 1000: expected a value in [-90, 90] deg\n"
    assert "rad" not in err.replace("[-90, 90] deg", "")


def test_an_api_message_gets_the_file_in_front(tmp_path, saved_calibration, capsys):
    path = _variant(tmp_path, saved_calibration,
                    lambda d: {**d, "muscles": {**d["muscles"], "muscles": [{**d["muscles"]["muscles"][0], "pcsa": math.nan}]
                                                + d["muscles"]["muscles"][1:]}})
    with pytest.raises(ParameterError, match="MuscleParameters.pcsa = nan"):
        Calibration.load(path)  # the API's message
    code, _, err = _run(capsys, "sweep", str(path), "--out", str(tmp_path / "o"))
    assert code == 2 and err.startswith(f"exotendon: error: {path}: MuscleParameters.pcsa = nan")


# ----------------------------------------------------------------------------- item 9


@pytest.mark.parametrize("command", ["run", "calibrate", "sweep", "design", "figures", "export-osim"])
def test_help_conventions(command, capsys):
    assert cli.main([command, "-h"]) == 0
    text = capsys.readouterr().out
    assert "--help" in text and "-h" in text
    assert "<bool>" not in text
    if command in ("run", "calibrate", "sweep"):
        assert "[output] directory" in " ".join(text.split())
    if command in ("run", "calibrate", "design"):
        for flag in ("--coordinates", "--moments", "--emg", "--window", "--side", "--mass", "--height", "--emg-map"):
            assert flag in text, flag


def test_top_level_dash_h(capsys):
    assert cli.main(["-h"]) == 0
    assert "Commands:" in capsys.readouterr().out


def test_no_error_is_an_exotendon_error_subclass_missing():
    # every refusal of this issue is an ExotendonError (the CLI's one-line boundary)
    for cls in (SchemaError, ResourceLimitError, StudyFileError):
        assert issubclass(cls, ExotendonError)
