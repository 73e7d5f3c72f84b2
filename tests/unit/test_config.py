"""StudySettings: TOML loading (the tables are the API settings objects), validation messages naming
the key, overrides naming the flag, the settings objects passed to the API as they are."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from exotendon.calibration import CalibrationSettings, ModelSettings
from exotendon.config import (
    MAX_ENGAGEMENT_ANGLE_VALUES,
    StudySettings,
    default_config_path,
    load_settings,
    parse_engagement_angle_spec,
    parse_stiffness_spec,
    table_key_names,
)
from exotendon.design import DesignSettings
from exotendon.readers import DataSettings
from exotendon.spring import LinearTorsionalSpring
from exotendon.stiffness_sweep import SweepSettings

RunConfig, load_config, DesignConfig, SweepConfig = StudySettings, load_settings, DesignSettings, SweepSettings
from exotendon.errors import ConfigError, ExotendonError


def _write(tmp_path: Path, text: str, name: str = "config.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_default_file_equals_code_defaults():
    cfg = load_config(default_config_path())
    assert dataclasses.replace(cfg, source=None) == RunConfig()
    # every key of the file is a documented key (the file is the example of docs/cli.md)
    doc = tomllib.loads(default_config_path().read_text())
    # (issue 15 added [population], [sensitivity] and [cluster])
    assert set(doc) == {"data", "model", "calibration", "sweep", "spring", "design", "output", "population",
                        "sensitivity", "cluster"}
    # and it spells out every key the settings classes declare (the optional [data] keys, and the
    # [model] keys whose default is "not given" — model_mass, osim, issue 10 — as comments)
    optional = {"data": set(table_key_names()["data"]), "model": {"model_mass", "osim"},
                "population": {"data_folder"}}
    for table, keys in table_key_names().items():
        missing = set(keys) - set(doc[table])
        assert missing == optional.get(table, set()), (table, missing)
        assert all(f"# {k} = " in default_config_path().read_text() for k in missing)


def test_default_stiffness_grid_is_0_to_1000_step_10():
    grid = RunConfig().sweep.stiffness_grid()
    assert grid[0] == 0.0 and grid[-1] == 1000.0
    np.testing.assert_allclose(np.diff(grid), 10.0)
    assert grid.size == 101


def test_default_grid_is_the_sweep_api_default():
    sweep = pytest.importorskip("exotendon.stiffness_sweep")
    np.testing.assert_array_equal(RunConfig().sweep.stiffness_grid(), sweep.DEFAULT_STIFFNESS)


def test_default_engagement_angle_grid_is_the_design_map_default():
    design = pytest.importorskip("exotendon.design")
    cfg = RunConfig()
    np.testing.assert_array_equal(cfg.design.engagement_angle_grid(), design.DEFAULT_ENGAGEMENT_ANGLE)
    assert cfg.design.engagement_angle_grid_deg().tolist() == list(np.arange(-20.0, 21.0, 2.0))
    # design_map(calibration, cfg.design, sweep=cfg.sweep, spring=cfg.spring): the [sweep] grid and rule
    np.testing.assert_array_equal(cfg.sweep.stiffness_grid(), np.arange(0.0, 1001.0, 10.0))
    assert cfg.sweep.redistribution == "seed"


def test_design_table_degrees_in_file_radians_inside(tmp_path):
    cfg = load_config(_write(tmp_path, "[design]\nengagement_angle_start_deg = -5\nengagement_angle_stop_deg = 7.5\n"
                                       "engagement_angle_step_deg = 2.5\n[sweep]\nredistribution = \"static_optimization\"\n"))
    assert cfg.design.engagement_angle_start == pytest.approx(math.radians(-5))
    assert cfg.design.engagement_angle_grid_deg().tolist() == [-5.0, -2.5, 0.0, 2.5, 5.0, 7.5]
    np.testing.assert_array_equal(cfg.design.engagement_angle_grid(), np.deg2rad([-5.0, -2.5, 0.0, 2.5, 5.0, 7.5]))
    assert cfg.sweep.redistribution == "static_optimization"
    assert cfg.to_dict()["design"] == {"engagement_angle_start_deg": -5.0, "engagement_angle_stop_deg": 7.5,
                                       "engagement_angle_step_deg": 2.5}
    # stop off the grid is excluded; start = stop is a one-value grid
    assert DesignConfig(engagement_angle_start=0.0, engagement_angle_stop=math.radians(5),
                        engagement_angle_step=math.radians(2)).engagement_angle_grid_deg().tolist() == [0.0, 2.0, 4.0]
    assert RunConfig().with_overrides(engagement_angle_deg="3").design.engagement_angle_grid_deg().tolist() == [3.0]


def test_engagement_angle_spec_and_override():
    assert parse_engagement_angle_spec("-20:20:2") == (-20.0, 20.0, 2.0)
    assert parse_engagement_angle_spec("10") == (10.0, 10.0, 1.0)
    cfg = RunConfig().with_overrides(engagement_angle_deg="-10:10:10")
    assert cfg.design.engagement_angle_grid_deg().tolist() == [-10.0, 0.0, 10.0]
    assert cfg.sweep == RunConfig().sweep and cfg.spring == RunConfig().spring  # the spring's angle is untouched


@pytest.mark.parametrize(
    "spec, message",
    [
        ("-20:20", "--engagement-angle-deg -20:20: expected START:STOP:STEP in degrees, e.g. -20:20:2"),
        ("a:b:c", "--engagement-angle-deg a:b:c: expected START:STOP:STEP in degrees"),
        ("0:nan:1", "--engagement-angle-deg 0:nan:1: expected START:STOP:STEP in degrees, e.g. -20:20:2 (finite numbers)"),
        ("-100:20:2", "--engagement-angle-deg -100:20:2: engagement_angle_start_deg = -100.0: expected in [-90, 90] deg"),
        ("0:-10:2", "--engagement-angle-deg 0:-10:2: engagement_angle_stop_deg = -10: expected >= engagement_angle_start_deg (0 deg)"),
        ("0:10:-1", "--engagement-angle-deg 0:10:-1: engagement_angle_step_deg = -1.0: expected > 0 deg"),
        ("-90:90:0.5", f"--engagement-angle-deg -90:90:0.5: engagement_angle_step_deg = 0.5: gives 361 engagement angles; expected at most {MAX_ENGAGEMENT_ANGLE_VALUES}"),
    ],
)
def test_bad_engagement_angle_spec(spec, message):
    with pytest.raises(ConfigError) as info:
        RunConfig().with_overrides(engagement_angle_deg=spec)
    assert str(info.value).startswith(message), str(info.value)


def test_grid_includes_stop_on_grid_and_excludes_off_grid():
    assert SweepConfig(stiffness_start=0, stiffness_stop=0.3, stiffness_step=0.1).stiffness_grid().size == 4
    np.testing.assert_allclose(
        SweepConfig(stiffness_start=10, stiffness_stop=35, stiffness_step=10).stiffness_grid(), [10, 20, 30]
    )
    assert SweepConfig(stiffness_start=200, stiffness_stop=200, stiffness_step=1).stiffness_grid().tolist() == [200.0]


def test_engagement_angle_degrees_in_file_radians_inside(tmp_path):
    cfg = load_config(_write(tmp_path, "[spring]\nengagement_angle_deg = -10\n"))
    assert cfg.spring == LinearTorsionalSpring(engagement_angle=math.radians(-10))
    assert cfg.spring.engagement_angle == pytest.approx(-0.17453292519943295)
    assert cfg.to_dict()["spring"] == {"kind": "linear", "engagement_angle_deg": pytest.approx(-10.0)}


def test_spring_table_kind_and_the_moved_sweep_key(tmp_path):
    assert load_config(_write(tmp_path, '[spring]\nkind = "linear"\n')).spring == LinearTorsionalSpring()
    with pytest.raises(ConfigError, match=r'^[^\n]*x.toml: \[spring\] kind = "cubic": expected one of "linear"$'):
        load_config(_write(tmp_path, '[spring]\nkind = "cubic"\n', "x.toml"))
    with pytest.raises(ConfigError, match=r"\[spring\] stiffness = 5: unknown key; expected one of engagement_angle_deg, kind$"):
        load_config(_write(tmp_path, "[spring]\nstiffness = 5\n", "y.toml"))
    # [sweep] engagement_angle_deg (before issue 9) is refused, naming its new place
    with pytest.raises(ConfigError) as info:
        load_config(_write(tmp_path, "[sweep]\nengagement_angle_deg = 5\n", "old.toml"))
    assert str(info.value).endswith("old.toml: [sweep] engagement_angle_deg = 5: moved to [spring] engagement_angle_deg "
                                    "(the engagement angle belongs to the spring)")


def test_new_fields_of_a_settings_class_are_new_keys(tmp_path):
    """The solver knobs of the settings classes are keys too, with no code in config.py."""
    cfg = load_config(_write(tmp_path, "[calibration]\npopsize = 5\nmaxiter = 7\n[sweep]\nknee_balance = true\n"
                                       'redistribution = "static_optimization"\nmax_iterations = 9\n'))
    assert cfg.calibration == CalibrationSettings(popsize=5, maxiter=7)
    assert (cfg.sweep.knee_balance, cfg.sweep.max_iterations) == (True, 9)
    with pytest.raises(ConfigError, match=r"\[calibration\] popsize = 2: expected an integer >= 4$"):
        load_config(_write(tmp_path, "[calibration]\npopsize = 2\n", "p.toml"))


def test_every_path_of_an_input_table_is_relative_to_the_file(tmp_path, monkeypatch):
    """A path field of any input table (not [output]) is taken relative to the settings file:
    the rule is generic, so a path field a settings class gains (e.g. a model file) follows it."""
    import dataclasses as dc

    from exotendon import config
    from exotendon._fields import check_fields, optional_path

    @dc.dataclass(frozen=True)
    class Model(ModelSettings):
        osim: Path | None = optional_path("a model file")

        def __post_init__(self):
            check_fields(self)

    monkeypatch.setitem(config._CLASSES, "model", Model)
    sub = tmp_path / "sub"
    sub.mkdir()
    cfg = config.settings_from_tables({"model": {"osim": "m.osim"}, "data": {"path": "~/w.csv"}}, base=sub)
    assert cfg.model.osim == sub / "m.osim" and cfg.calibration.model.osim == sub / "m.osim"
    assert cfg.data.path == Path("~/w.csv").expanduser()


def test_to_dict_round_trips_through_toml(tmp_path):
    cfg = load_config(
        _write(
            tmp_path,
            '[data]\npath = "gait.csv"\nmass = 62.0\n[model]\ntendon = "rigid"\n'
            '[sweep]\nstiffness_step = 50\nredistribution = "static_optimization"\n[spring]\nengagement_angle_deg = 5\n'
            "[calibration]\nseed = 7\n[design]\nengagement_angle_start_deg = -7.3\nengagement_angle_step_deg = 0.7\n",
        )
    )
    lines = []
    for section, table in cfg.to_dict().items():
        lines.append(f"[{section}]")
        for key, value in table.items():
            if isinstance(value, str):
                lines.append(f'{key} = "{value}"')
            elif isinstance(value, bool):
                lines.append(f"{key} = {'true' if value else 'false'}")
            else:
                lines.append(f"{key} = {value!r}")
    again = load_config(_write(tmp_path, "\n".join(lines) + "\n", "again.toml"))
    assert dataclasses.replace(again, source=None) == dataclasses.replace(cfg, source=None)


def test_data_path_relative_to_config_file_output_relative_to_cwd(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    cfg = load_config(_write(sub, '[data]\npath = "walk.csv"\n[output]\ndirectory = "out"\n'))
    assert cfg.data.path == sub / "walk.csv"
    assert cfg.output.directory == Path("out")


def test_settings_are_the_api_settings_objects():
    cfg = RunConfig().with_overrides(seed=4, stiffness="0:100:50", redistribution="static_optimization")
    assert cfg.data == DataSettings() and cfg.data.path is None
    assert cfg.calibration == CalibrationSettings(seed=4) and cfg.model == ModelSettings()
    flat = {k: getattr(cfg.calibration, k) for k in ("seed", "variant", "objective")}
    flat.update({k: getattr(cfg.model, k) for k in ("curves", "tendon", "pennation", "model_mass")})
    assert flat == {
        "seed": 4,
        "variant": "improved",
        "objective": "metabolic",
        "curves": "luo2022",
        "tendon": "compliant",
        "pennation": "none",
        "model_mass": None,  # issue 10: the muscles' subject's mass, filled in by calibrate
    }
    assert cfg.sweep.redistribution == "static_optimization"
    assert cfg.spring.engagement_angle == 0.0
    np.testing.assert_array_equal(cfg.sweep.stiffness_grid(), [0.0, 50.0, 100.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.calibration.seed = 1  # type: ignore[misc]  # frozen settings

    with_data = RunConfig().with_overrides(data="x.csv")
    assert with_data.data.path == Path("x.csv")
    assert (with_data.data.kind, with_data.data.window, with_data.data.mass, with_data.data.emg_map) == (None,) * 4


def test_emg_map_table(tmp_path):
    cfg = load_config(_write(tmp_path, '[data]\npath = "x.mat"\n'
                             'emg_map = { hamstrings = ["Hamstrings-medialis", "Hamstrings-lateralis"], '
                             'gluteus_maximus = "Gluteus-medialis" }\n'))
    # DataSettings keeps the file's order (readers.parse_emg_map)
    assert cfg.data.emg_map == (("hamstrings", ("Hamstrings-medialis", "Hamstrings-lateralis")),
                                ("gluteus_maximus", ("Gluteus-medialis",)))
    assert cfg.to_dict()["data"]["emg_map"] == {
        "gluteus_maximus": "Gluteus-medialis", "hamstrings": ["Hamstrings-medialis", "Hamstrings-lateralis"]}
    with pytest.raises(ConfigError, match=r"x.toml: \[data\] emg_map = \{\.\.\.\}: unknown muscle 'glute'"):
        load_config(_write(tmp_path, '[data]\nemg_map = { glute = "G" }\n', "x.toml"))
    with pytest.raises(ConfigError, match=r"hamstrings = \[\]: expected a column name or a list"):
        load_config(_write(tmp_path, '[data]\nemg_map = { hamstrings = [] }\n', "y.toml"))


def test_the_settings_objects_fit_the_real_api_signatures():
    inspect = pytest.importorskip("inspect")
    from exotendon.calibration import calibrate
    from exotendon.design import design_map
    from exotendon.readers import load_data
    from exotendon.stiffness_sweep import sweep

    s = RunConfig()
    inspect.signature(calibrate).bind(None, s.calibration, model=s.model)
    inspect.signature(sweep).bind(None, s.sweep, spring=s.spring)
    inspect.signature(design_map).bind(None, s.design, sweep=s.sweep, spring=s.spring)
    inspect.signature(load_data).bind(s.data)
    assert s.calibration.model == s.model  # one model: [model] is the calibration's


def test_config_is_frozen():
    cfg = RunConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.sweep.stiffness_step = 1.0  # type: ignore[misc]


# --------------------------------------------------------------------- bad files, one line each

BAD = [
    ("[sweep]\nstiffness_step = -5\n", "config.toml: [sweep] stiffness_step = -5: expected > 0 N·m/rad"),
    ("[sweep]\nstiffness_step = 0\n", "config.toml: [sweep] stiffness_step = 0: expected > 0 N·m/rad"),
    ("[sweep]\nstifness_step = 5\n", "config.toml: [sweep] stifness_step = 5: unknown key; expected one of"),
    ("[sweeep]\nstiffness_step = 5\n", "config.toml: [sweeep]: unknown table; expected one of [data]"),
    ('[sweep]\nstiffness_step = "5"\n', 'config.toml: [sweep] stiffness_step = "5": expected a number in N·m/rad'),
    ("[sweep]\nstiffness_start = 500\nstiffness_stop = 100\n", "config.toml: [sweep] stiffness_stop = 100: expected >= stiffness_start"),
    ("[sweep]\nstiffness_step = 0.001\n", "config.toml: [sweep] stiffness_step = 0.001: gives 1000001 stiffness values"),
    ('[sweep]\nredistribution = "optimal"\n', 'config.toml: [sweep] redistribution = "optimal": expected one of "seed", "static_optimization"'),
    ("[spring]\nengagement_angle_deg = 120\n", "config.toml: [spring] engagement_angle_deg = 120: expected in [-90, 90] deg"),
    ('[spring]\nengagement_angle_deg = "0"\n', 'config.toml: [spring] engagement_angle_deg = "0": expected a number in degrees'),
    ("[sweep]\nengagement_angle_deg = 5\n", "config.toml: [sweep] engagement_angle_deg = 5: moved to [spring] engagement_angle_deg"),
    ("[design]\nengagement_angle_start_deg = -95\n", "config.toml: [design] engagement_angle_start_deg = -95: expected in [-90, 90] deg"),
    ("[design]\nengagement_angle_step_deg = 0\n", "config.toml: [design] engagement_angle_step_deg = 0: expected > 0 deg"),
    ('[design]\nengagement_angle_stop_deg = "20"\n', 'config.toml: [design] engagement_angle_stop_deg = "20": expected a number in degrees'),
    ("[design]\nengagement_angle_stop_deg = true\n", "config.toml: [design] engagement_angle_stop_deg = true: expected a number in degrees"),
    ("[design]\nengagement_angle_start_deg = 10\nengagement_angle_stop_deg = 0\n", "config.toml: [design] engagement_angle_stop_deg = 0: expected >= engagement_angle_start_deg (10 deg)"),
    ("[design]\nengagement_angle_step_deg = 0.1\n", "config.toml: [design] engagement_angle_step_deg = 0.1: gives 401 engagement angles; expected at most 181"),
    ("[design]\nengagement_angle_deg = 5\n", "config.toml: [design] engagement_angle_deg = 5: unknown key; expected one of engagement_angle_start_deg, engagement_angle_stop_deg, engagement_angle_step_deg"),
    ("[design]\nstiffness_step = 5\n", "config.toml: [design] stiffness_step = 5: unknown key; expected one of engagement_angle_start_deg"),
    ("[calibration]\nseed = 1.5\n", "config.toml: [calibration] seed = 1.5: expected an integer"),
    ("[calibration]\nseed = true\n", "config.toml: [calibration] seed = true: expected an integer"),
    ("[calibration]\nseed = -1\n", "config.toml: [calibration] seed = -1: expected an integer in [0, 4294967295]"),
    ('[calibration]\nvariant = "best"\n', 'config.toml: [calibration] variant = "best": expected one of "paper", "improved"'),
    ('[model]\ncurves = "hill1938"\n', 'config.toml: [model] curves = "hill1938": expected one of "luo2022", "degroote2016"'),
    ("[model]\nmodel_mass = 5\n", "config.toml: [model] model_mass = 5: expected in [20, 300] kg"),
    ("[model]\nmodel_mass = nan\n", "config.toml: [model] model_mass = nan: expected a finite number"),
    ("[data]\nwindow = [1.0, 0.5]\n", "config.toml: [data] window = [1.0, 0.5]: expected [start, stop] in s with 0 <= start < stop"),
    ("[data]\nwindow = 1.0\n", "config.toml: [data] window = 1.0: expected [start, stop] in s"),
    ("[data]\npath = 3\n", "config.toml: [data] path = 3: expected a non-empty path string"),
    ("[data]\nmass = -62\n", "config.toml: [data] mass = -62: expected in [1, 500] kg"),
    ("[output]\nfigures = 1\n", "config.toml: [output] figures = 1: expected true or false"),
    ("[output]\nfigures = false\n", "config.toml: [output] report = true: needs figures = true"),
    ("stiffness_step = 5\n", "config.toml: stiffness_step = 5: unknown top-level key; expected one of the tables"),
    ("sweep = 5\n", "config.toml: sweep = 5: expected a table [sweep]"),
    ("[sweep\nstiffness_step = 5\n", "config.toml: invalid TOML:"),
]


@pytest.mark.parametrize("text, message", BAD, ids=[b[1].split(":")[1].strip()[:40] for b in BAD])
def test_bad_config_one_line_naming_the_key(tmp_path, monkeypatch, text, message):
    monkeypatch.chdir(tmp_path)
    _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_config("config.toml")
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(message), msg
    assert isinstance(info.value, ExotendonError)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(ConfigError, match=r"nope.toml: no such configuration file$"):
        load_config(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match="is a folder; expected a TOML file"):
        load_config(tmp_path)
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"# \xe9\n")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_config(bad)


@pytest.mark.parametrize(
    "spec, message",
    [
        ("0:1000", "--stiffness 0:1000: expected START:STOP:STEP"),
        ("a:b:c", "--stiffness a:b:c: expected START:STOP:STEP"),
        ("0:inf:1", "--stiffness 0:inf:1: expected START:STOP:STEP in N·m/rad, e.g. 0:1000:25 (finite numbers)"),
        ("0:100:-5", "--stiffness 0:100:-5: stiffness_step = -5.0: expected > 0 N·m/rad"),
        ("-10:100:5", "--stiffness -10:100:5: stiffness_start = -10.0: expected in [0, 100000] N·m/rad"),
        ("100:0:5", "--stiffness 100:0:5: stiffness_stop = 0: expected >= stiffness_start (100 N·m/rad)"),
    ],
)
def test_bad_stiffness_spec(spec, message):
    with pytest.raises(ConfigError) as info:
        RunConfig().with_overrides(stiffness=spec)
    assert str(info.value).startswith(message), str(info.value)


def test_stiffness_spec_single_value_and_overrides():
    assert parse_stiffness_spec("200") == (200.0, 200.0, 1.0)
    cfg = RunConfig().with_overrides(stiffness="200")
    assert cfg.sweep.stiffness_grid().tolist() == [200.0]
    with pytest.raises(ConfigError, match=r'^--redistribution x: redistribution = "x": expected one of'):
        RunConfig().with_overrides(redistribution="x")
    with pytest.raises(ConfigError, match=r"^--seed -3: seed = -3: expected an integer"):
        RunConfig().with_overrides(seed=-3)


def test_docs_show_the_default_config_verbatim():
    docs = Path(__file__).resolve().parents[2] / "docs" / "cli.md"
    if not docs.exists():
        pytest.skip("docs/cli.md not in this checkout")
    assert "```toml\n" + default_config_path().read_text() + "```" in docs.read_text()


def test_one_model_per_study():
    """[model] is the calibration's model: given once (either place) it is both; two are an error."""
    rigid = ModelSettings(tendon="rigid")
    assert StudySettings(model=rigid).calibration.model == rigid
    assert StudySettings(calibration=CalibrationSettings(model=rigid)).model == rigid
    from exotendon.errors import ParameterError

    with pytest.raises(ParameterError, match="differ; expected one model"):
        StudySettings(model=rigid, calibration=CalibrationSettings(model=ModelSettings(curves="degroote2016")))
    with pytest.raises(ParameterError, match=r"StudySettings.sweep = .*expected a SweepSettings"):
        StudySettings(sweep=DesignSettings())
