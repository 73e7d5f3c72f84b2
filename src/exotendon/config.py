"""Study settings: one frozen :class:`StudySettings` whose TOML tables *are* the API's settings.

Every table of a settings file is the frozen settings dataclass of the module that uses it,
read by :func:`exotendon._fields.from_table` and validated once, from the field metadata
(units, bounds, choices, defaults) of that class; this module restates none of them:

* ``[data]``: :class:`exotendon.readers.DataSettings` (:func:`exotendon.readers.load_data`)
* ``[model]``: :class:`exotendon.calibration.ModelSettings` (``calibrate(..., model=)``)
* ``[calibration]``: :class:`exotendon.calibration.CalibrationSettings` (``calibrate(gait, settings)``)
* ``[sweep]``: :class:`exotendon.stiffness_sweep.SweepSettings` (``sweep(calibration, settings)``)
* ``[spring]``: a class of :data:`exotendon.spring.SPRINGS` (``sweep(..., spring=)``, the design map)
* ``[design]``: :class:`exotendon.design.DesignSettings` (``design_map(calibration, settings)``)
* ``[output]``: :class:`OutputSettings` (:meth:`exotendon.study.Study.save`)
* ``[population]``, ``[sensitivity]``, ``[cluster]``: :class:`exotendon.population.PopulationSettings`,
  :class:`exotendon.global_sensitivity.SensitivitySettings`, :class:`exotendon.cluster.ClusterSettings`
  (``exotendon population``, ``sensitivity``, ``design --robust``; docs/population.md)

Keys are the field names; an angle stored in rad is written in degrees under ``<name>_deg``.
``[spring] kind`` (default ``"linear"``) picks the spring class from ``SPRINGS``; the other
``[spring]`` keys are that class's fields (``engagement_angle_deg`` for the linear spring). The
engagement angle was a ``[sweep]`` key before: ``[sweep] engagement_angle_deg`` is refused with
a one-line error naming its new place. Every path of an input table (``[data] path``, and any
path field a settings class gains, e.g. a model file in ``[model]``) is relative to the settings
file's folder, ``~`` expanded; ``[output] directory`` is relative to the working directory, like
``--out``. A new field of a settings class is a new key, with no change here.

Every problem is a :class:`~exotendon.errors.ConfigError` with one line naming the file, the
table and the key, e.g. ``config.toml: [sweep] stiffness_step = -5: expected > 0 N·m/rad``; a
command-line override names its flag, in the units typed (``--engagement-angle-deg`` in degrees).
The built-in ``data/default_config.toml`` spells out every key with its default.

Examples
--------
>>> settings = StudySettings().with_overrides(stiffness="0:100:50", seed=3)
>>> settings.sweep.stiffness_grid().tolist(), settings.calibration.seed
([0.0, 50.0, 100.0], 3)
>>> settings.to_tables()["spring"]
{'kind': 'linear', 'engagement_angle_deg': 0.0}
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ._design_grid import MAX_ENGAGEMENT_ANGLE_VALUES, DesignSettings
from ._files import refuse_special_file
from ._fields import check_fields, flag, from_table, optional_path, replace_from_table, table_keys, to_table
from .calibration import CalibrationSettings, ModelSettings
from .cluster import ClusterSettings
from .global_sensitivity.settings import SensitivitySettings
from .population.settings import PopulationSettings
from .errors import ConfigError, ExotendonError, ParameterError
from .readers import DataSettings
from .readers.settings import check_data_sources
from .spring import SPRINGS, LinearTorsionalSpring
from .sweep_settings import MAX_STIFFNESS_VALUES, SweepSettings

__all__ = [
    "StudySettings",
    "OutputSettings",
    "TABLES",
    "INPUT_TABLES",
    "load_settings",
    "table_key_names",
    "settings_from_tables",
    "default_config_path",
    "parse_stiffness_spec",
    "parse_engagement_angle_spec",
    "MAX_STIFFNESS_VALUES",
    "MAX_ENGAGEMENT_ANGLE_VALUES",
    # one-release aliases of the names before issue 9
    "RunConfig",
    "load_config",
]


@dataclass(frozen=True)
class OutputSettings:
    """What ``exotendon run`` writes besides results.nc, summary.json and summary.csv: the
    ``[output]`` table.

    Parameters
    ----------
    directory : path
        Output folder, relative to the working directory (``--out`` overrides it).
    figures : bool
        Write figures/ (one PNG per paper figure).
    report : bool
        Write report.html (needs ``figures``).

    Examples
    --------
    >>> OutputSettings(figures=False, report=False).directory
    PosixPath('exotendon-out')
    >>> OutputSettings(figures=False)
    Traceback (most recent call last):
    ...
    exotendon.errors.ParameterError: OutputSettings.report = true: needs figures = true
    """

    directory: Path = optional_path("output folder (relative to the working directory; --out overrides it)",
                                    default=Path("exotendon-out"))
    figures: bool = flag(True, "write figures/ (one PNG per paper figure)")
    report: bool = flag(True, "write report.html (needs figures)")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.directory is None:
            raise ParameterError("OutputSettings.directory = None: expected a folder")
        if self.report and not self.figures:
            raise ParameterError("OutputSettings.report = true: needs figures = true")


#: Settings class of each table (``[spring]``: :data:`exotendon.spring.SPRINGS` by ``kind``).
_CLASSES: Mapping[str, type] = {
    "data": DataSettings, "model": ModelSettings, "calibration": CalibrationSettings, "sweep": SweepSettings,
    "design": DesignSettings, "output": OutputSettings, "population": PopulationSettings,
    "sensitivity": SensitivitySettings, "cluster": ClusterSettings,
}
#: The tables of a settings file, in file order.
TABLES: tuple[str, ...] = ("data", "model", "calibration", "sweep", "spring", "design", "output", "population",
                           "sensitivity", "cluster")
#: Tables whose paths are relative to the settings file (every table but ``[output]``).
INPUT_TABLES: tuple[str, ...] = tuple(t for t in TABLES if t != "output")
#: Keys that moved to another table: ``(table, key) -> new place``.
_MOVED = {("sweep", "engagement_angle_deg"): "[spring] engagement_angle_deg"}


def _spring_kind(spring: Any) -> str:
    return str(getattr(spring, "kind", type(spring).__name__))


@dataclass(frozen=True)
class StudySettings:
    """Every setting of a study: one frozen settings object per TOML table (module docstring).

    ``model`` is the one model of the study: ``calibration.model`` is set to it (a model given
    only as ``calibration.model`` becomes ``model``; two different ones are an error). Pass the parts
    to the API as they are: ``calibrate(gait, s.calibration, model=s.model)``,
    ``sweep(calibration, s.sweep, spring=s.spring)``,
    ``design_map(calibration, s.design, sweep=s.sweep, spring=s.spring)``,
    :func:`exotendon.readers.load_data` ``(s.data)``; :func:`exotendon.study.run_study` does.

    Examples
    --------
    >>> s = StudySettings(model=ModelSettings(tendon="rigid"))
    >>> s.calibration.model.tendon, s.spring.engagement_angle, s.output.directory
    ('rigid', 0.0, PosixPath('exotendon-out'))
    >>> StudySettings(calibration=CalibrationSettings(model=ModelSettings(curves="degroote2016"))).model.curves
    'degroote2016'
    """

    data: DataSettings = field(default_factory=DataSettings)
    model: ModelSettings = field(default_factory=ModelSettings)
    calibration: CalibrationSettings = field(default_factory=CalibrationSettings)
    sweep: SweepSettings = field(default_factory=SweepSettings)
    spring: Any = field(default_factory=LinearTorsionalSpring)
    design: DesignSettings = field(default_factory=DesignSettings)
    output: OutputSettings = field(default_factory=OutputSettings)
    population: PopulationSettings = field(default_factory=PopulationSettings)
    sensitivity: SensitivitySettings = field(default_factory=SensitivitySettings)
    cluster: ClusterSettings = field(default_factory=ClusterSettings)
    #: the file the settings were read from (None: built in code)
    source: Path | None = None

    def __post_init__(self) -> None:
        for name, cls in _CLASSES.items():
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"StudySettings.{name} = {getattr(self, name)!r}; expected a {cls.__name__}")
        if not (callable(getattr(self.spring, "moment", None)) and callable(getattr(self.spring, "energy", None))):
            raise ParameterError(f"StudySettings.spring = {self.spring!r}; expected a Spring (exotendon.spring)")
        if self.calibration.model != self.model:
            if self.model == ModelSettings():  # given through the calibration settings only
                object.__setattr__(self, "model", self.calibration.model)
            elif self.calibration.model == ModelSettings():
                object.__setattr__(self, "calibration", dataclasses.replace(self.calibration, model=self.model))
            else:
                raise ParameterError(f"StudySettings.model = {self.model!r} and calibration.model = "
                                     f"{self.calibration.model!r} differ; expected one model")

    def to_tables(self) -> dict[str, dict[str, Any]]:
        """The settings as TOML tables (:func:`exotendon._fields.to_table` of each part; degrees
        for the ``_deg`` keys; unset optional keys omitted). :func:`settings_from_tables` of it
        gives back equal settings."""
        out = {name: to_table(getattr(self, name)) for name in TABLES if name != "spring"}
        own = to_table(self.spring) if dataclasses.is_dataclass(self.spring) else {}
        out["spring"] = {"kind": _spring_kind(self.spring), **own}
        return {name: out[name] for name in TABLES}

    to_dict = to_tables  # the name before issue 9

    def with_overrides(
        self,
        *,
        data: Path | str | None = None,
        stiffness: str | None = None,
        redistribution: str | None = None,
        seed: int | None = None,
        out: Path | str | None = None,
        engagement_angle_deg: str | None = None,
        data_options: Mapping[str, tuple[str, Any]] | None = None,
        model_options: Mapping[str, tuple[str, Any]] | None = None,
    ) -> "StudySettings":
        """A copy with command-line overrides; a bad value raises ConfigError naming the flag.

        Parameters
        ----------
        data : path, optional
            ``--data``: the gait data (relative to the working directory).
        stiffness : str, optional
            ``--stiffness START:STOP:STEP`` in N·m/rad (one number: a one-value grid).
        redistribution : str, optional
            ``--redistribution``.
        seed : int, optional
            ``--seed`` of the calibration.
        out : path, optional
            ``--out``: the output folder.
        engagement_angle_deg : str, optional
            ``--engagement-angle-deg START:STOP:STEP`` in degrees: the design map's grid.
        data_options : mapping, optional
            More ``[data]`` keys from the command line, ``{flag: (key, value)}``, e.g.
            ``{"--mass": ("mass", 85.07), "--window": ("window", "0.45:1.5945")}`` (a window
            as ``START:STOP`` text, an EMG map as ``muscle=column[+column],…``); messages name
            the flag.
        model_options : mapping, optional
            ``[model]`` keys from the command line, ``{flag: (key, value)}``, e.g.
            ``{"--osim": ("osim", "subject.osim"), "--anatomy": ("anatomy", "paper")}``; the one
            model of the study (``model`` and ``calibration.model``) gets them.

        Examples
        --------
        >>> StudySettings().with_overrides(engagement_angle_deg="-10:10:10").design.engagement_angle_grid_deg()
        array([-10.,   0.,  10.])
        >>> StudySettings().with_overrides(data_options={"--coordinates": ("coordinates", "ik.mot"),
        ...     "--window": ("window", "0.45:1.5945")}).data.window
        (0.45, 1.5945)
        >>> StudySettings().with_overrides(data_options={"--mass": ("mass", 70.0)})
        Traceback (most recent call last):
        ...
        exotendon.errors.ConfigError: --mass 70: no data is given ([data] path or coordinates), and the built-in cycle takes no mass; expected a data file with it, or no mass
        >>> StudySettings().with_overrides(stiffness="0:100:-5")
        Traceback (most recent call last):
        ...
        exotendon.errors.ConfigError: --stiffness 0:100:-5: stiffness_step = -5.0: expected > 0 N·m/rad
        """
        changes: list[tuple[str, dict[str, Any], str]] = []
        if data is not None:
            changes.append(("data", {"path": str(Path(data).expanduser())}, f"--data {data}"))
        if stiffness is not None:
            start, stop, step = parse_stiffness_spec(stiffness)
            changes.append(("sweep", {"stiffness_start": start, "stiffness_stop": stop, "stiffness_step": step},
                            f"--stiffness {stiffness}"))
        if engagement_angle_deg is not None:
            start, stop, step = parse_engagement_angle_spec(engagement_angle_deg)
            changes.append(("design", {"engagement_angle_start_deg": start, "engagement_angle_stop_deg": stop,
                                       "engagement_angle_step_deg": step}, f"--engagement-angle-deg {engagement_angle_deg}"))
        if redistribution is not None:
            changes.append(("sweep", {"redistribution": redistribution}, f"--redistribution {redistribution}"))
        if seed is not None:
            changes.append(("calibration", {"seed": seed}, f"--seed {seed}"))
        if out is not None:
            changes.append(("output", {"directory": str(Path(out).expanduser())}, f"--out {out}"))
        flags = {"path": "--data"} if data is not None else {}
        for option, (key, value) in (data_options or {}).items():
            if value is None:
                continue
            changes.append(("data", {key: _data_option(option, key, value)}, f"{option} {_shown_option(value)}"))
            flags[key] = option
        for option, (key, value) in (model_options or {}).items():
            if value is not None:
                value = str(Path(str(value)).expanduser()) if key == "osim" else value
                changes.append(("model", {key: value}, f"{option} {_shown_option(value)}"))
        settings = self
        for name, table, option in changes:
            try:
                part = replace_from_table(getattr(settings, name), table, section=name)
                if name == "model":  # the one model of the study: both places
                    settings = dataclasses.replace(
                        settings, model=part, calibration=dataclasses.replace(settings.calibration, model=part))
                    continue
            except ConfigError as exc:
                raise ConfigError(f"{option}: {_strip_section(exc)}") from None
            except ParameterError as exc:
                raise ConfigError(f"{option}: {_strip_section(exc)}") from None
            settings = dataclasses.replace(settings, **{name: part})
        if data is not None or data_options:
            try:
                check_data_sources(settings.data)
            except ParameterError as exc:
                raise ConfigError(_in_flags(str(exc), flags, data_options or {})) from None
        return settings


RunConfig = StudySettings  # the name before issue 9 (one release)


def _shown_option(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _data_option(flag: str, key: str, value: Any) -> Any:
    """A ``[data]`` value from the command line: paths with ``~`` expanded, ``START:STOP``
    windows and ``muscle=col[+col],…`` EMG maps parsed."""
    if key in ("path", "coordinates", "moments", "emg"):
        return str(Path(str(value)).expanduser())
    if key == "window" and isinstance(value, str):
        try:
            start, stop = (float(v) for v in value.split(":"))
        except ValueError:
            raise ConfigError(f"{flag} {value}: expected START:STOP in s, e.g. 0.45:1.5945") from None
        return [start, stop]
    if key == "emg_map" and isinstance(value, str):
        table: dict[str, Any] = {}
        for item in value.split(","):
            muscle, sep, cols = item.partition("=")
            if not sep or not muscle.strip() or not cols.strip():
                raise ConfigError(f"{flag} {value}: expected muscle=column[+column],..., e.g. "
                                  "rectus_femoris=RF,hamstrings=ST+BF")
            names = [c.strip() for c in cols.split("+")]
            table[muscle.strip()] = names[0] if len(names) == 1 else names
        return table
    return value


def _in_flags(message: str, flags: Mapping[str, str], options: Mapping[str, tuple[str, Any]]) -> str:
    """``[data] mass = 70: …`` → ``--mass 70: …`` when the key came from a flag."""
    import re

    values = {key: _shown_option(value) for _, (key, value) in options.items()}

    def swap(m: "re.Match[str]") -> str:
        key = m.group(1)
        if key not in flags:
            return m.group(0)
        shown = values.get(key, (m.group(2) or "").strip(chr(34)))
        return f"{flags[key]} {shown}".rstrip()

    return re.sub(r"\[data\] (\w+)(?: = (.*?))?(?=: | and \[data\])", swap, message)


def _strip_section(exc: Exception) -> str:
    """``[sweep] stiffness_step = 0.0: expected > 0`` → ``stiffness_step = 0.0: expected > 0``."""
    text = str(exc)
    return text.split("] ", 1)[1] if text.startswith("[") and "] " in text else text


def _spring_from_table(table: Any) -> Any:
    if not isinstance(table, Mapping):
        return from_table(LinearTorsionalSpring, table, section="spring")  # the error message
    rest = dict(table)
    kind = rest.pop("kind", "linear")
    if not isinstance(kind, str) or kind not in SPRINGS:
        shown = f'"{kind}"' if isinstance(kind, str) else repr(kind)
        raise ConfigError(f"[spring] kind = {shown}: expected one of {', '.join(f'{chr(34)}{k}{chr(34)}' for k in SPRINGS)}")
    try:
        return from_table(SPRINGS[kind], rest, section="spring")
    except ConfigError as exc:
        if "unknown key; expected one of " in str(exc):
            raise ConfigError(f"{exc}, kind") from None
        raise


def _relative_paths(obj: Any, base: Path | None) -> Any:
    """``obj`` with ``~`` expanded in every path field, and every relative one taken relative to
    ``base`` (the settings file's folder; None: left relative)."""
    changes = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if f.metadata.get("kind") == "path" and isinstance(value, Path):
            new = value.expanduser()
            if base is not None and not new.is_absolute():
                new = base / new
            if new != value:
                changes[f.name] = new
    return dataclasses.replace(obj, **changes) if changes else obj


def settings_from_tables(doc: Mapping[str, Any], *, base: Path | None = None,
                         source: Path | None = None) -> StudySettings:
    """Settings from TOML tables (a parsed settings file); every table and key optional.

    Parameters
    ----------
    doc : mapping
        ``{table: {key: value}}`` as :func:`tomllib.loads` returns it.
    base : path, optional
        Folder that relative paths of the input tables (:data:`INPUT_TABLES`) are relative to
        (None: left as they are).
    source : path, optional
        Recorded as :attr:`StudySettings.source`.

    Examples
    --------
    >>> settings_from_tables({"spring": {"engagement_angle_deg": 5.0}}).spring.engagement_angle
    0.08726646259971647
    >>> settings_from_tables({"sweep": {"engagement_angle_deg": 5.0}})
    Traceback (most recent call last):
    ...
    exotendon.errors.ConfigError: [sweep] engagement_angle_deg = 5.0: moved to [spring] engagement_angle_deg (the engagement angle belongs to the spring)
    """
    parts: dict[str, Any] = {}
    known = ", ".join(f"[{n}]" for n in TABLES)
    for name, table in doc.items():
        if name not in TABLES:
            if not isinstance(table, dict):
                raise ConfigError(f"{name} = {table!r}: unknown top-level key; expected one of the tables {known}")
            raise ConfigError(f"[{name}]: unknown table; expected one of {known}")
        if isinstance(table, Mapping):
            for key, value in table.items():
                if (name, key) in _MOVED:
                    raise ConfigError(f"[{name}] {key} = {value!r}: moved to {_MOVED[name, key]} "
                                      "(the engagement angle belongs to the spring)")
        _check_grid_size(name, table)
        part = _spring_from_table(table) if name == "spring" else from_table(_CLASSES[name], table, section=name)
        if dataclasses.is_dataclass(part):
            parts[name] = _relative_paths(part, base if name in INPUT_TABLES else None)
        else:
            parts[name] = part
    if "data" in parts:
        try:
            check_data_sources(parts["data"])
        except ParameterError as exc:
            raise ConfigError(str(exc)) from None
    return StudySettings(**parts, source=source)


#: The grids of a settings file: table -> (start, stop, step keys, their defaults, unit).
_GRIDS = {
    "sweep": (("stiffness_start", "stiffness_stop", "stiffness_step"), (0.0, 1000.0, 10.0), "N·m/rad"),
    "design": (("engagement_angle_start_deg", "engagement_angle_stop_deg", "engagement_angle_step_deg"),
               (-20.0, 20.0, 2.0), "deg"),
}
#: More values than this in one grid axis is refused before any count is computed exactly (a
#: step such as 1e-320 would overflow); the settings classes then apply their own, lower caps.
MAX_GRID_COUNT = 10**7
#: Largest settings file read [bytes] (a link to /dev/zero or a huge file is not read).
MAX_CONFIG_BYTES = 1_000_000


def _grid_count(start: Any, stop: Any, step: Any) -> float | None:
    """(stop − start) / step + 1 for numbers with step > 0, else None (the settings classes
    give the message)."""
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (start, stop, step)):
        return None
    if not (step > 0 and math.isfinite(start) and math.isfinite(stop) and math.isfinite(step)):
        return None
    with np.errstate(over="ignore"):
        return float(np.float64(stop - start) / np.float64(step)) + 1.0


def _check_grid_size(name: str, table: Any) -> None:
    """Refuse a ``[sweep]``/``[design]`` grid whose step makes a count that overflows."""
    if name not in _GRIDS or not isinstance(table, Mapping):
        return
    keys, defaults, unit = _GRIDS[name]
    start, stop, step = (table.get(k, d) for k, d in zip(keys, defaults))
    n = _grid_count(start, stop, step)
    if n is not None and not n <= MAX_GRID_COUNT:
        raise ConfigError(f"[{name}] {keys[2]} = {step!r}: gives {'more than 10^7' if not math.isfinite(n) else f'{n:.3g}'} "
                          f"values from {start!r} to {stop!r} {unit}; expected a larger step")


def default_config_path() -> Path:
    """Path of the built-in ``data/default_config.toml`` (every key with its default)."""
    return Path(__file__).with_name("data") / "default_config.toml"


def parse_stiffness_spec(spec: str) -> tuple[float, float, float]:
    """Parse ``START:STOP:STEP`` (N·m/rad) as given to ``--stiffness``; one number ``J`` is
    the one-value grid ``J:J:1``.

    Examples
    --------
    >>> parse_stiffness_spec("0:1000:25")
    (0.0, 1000.0, 25.0)
    """
    return _parse_range_spec(spec, "--stiffness", "expected START:STOP:STEP in N·m/rad, e.g. 0:1000:25")


def parse_engagement_angle_spec(spec: str) -> tuple[float, float, float]:
    """Parse ``START:STOP:STEP`` (degrees) as given to ``--engagement-angle-deg``; one number
    ``θ`` is the one-value grid ``θ:θ:1``.

    Examples
    --------
    >>> parse_engagement_angle_spec("-20:20:2")
    (-20.0, 20.0, 2.0)
    """
    return _parse_range_spec(spec, "--engagement-angle-deg", "expected START:STOP:STEP in degrees, e.g. -20:20:2")


def _parse_range_spec(spec: str, option: str, expected: str) -> tuple[float, float, float]:
    parts = spec.strip().split(":")
    if len(parts) == 1:
        parts = [parts[0], parts[0], "1"]
    if len(parts) != 3:
        raise ConfigError(f"{option} {spec}: {expected}")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ConfigError(f"{option} {spec}: {expected}") from None
    if not all(math.isfinite(v) for v in values):
        raise ConfigError(f"{option} {spec}: {expected} (finite numbers)")
    n = _grid_count(*values)
    if n is not None and not n <= MAX_GRID_COUNT:
        shown = "more than 10^7" if not math.isfinite(n) else f"{n:.3g}"
        raise ConfigError(f"{option} {spec}: the step {parts[2]} gives {shown} values; expected a larger step")
    return values  # type: ignore[return-value]


def load_settings(path: str | Path) -> StudySettings:
    """Read and validate study settings from a TOML file.

    Parameters
    ----------
    path : str or Path
        The TOML file: tables ``[data]``, ``[model]``, ``[calibration]``, ``[sweep]``,
        ``[spring]``, ``[design]`` and ``[output]``, all optional; keys as in
        ``data/default_config.toml``.

    Returns
    -------
    StudySettings

    Raises
    ------
    ConfigError
        Missing or unreadable file, invalid TOML, unknown table or key, wrong type or a value
        out of bounds; one line starting with the file name, e.g.
        ``config.toml: [sweep] stiffness_step = -5: expected > 0 N·m/rad``.

    Examples
    --------
    >>> s = load_settings(default_config_path())
    >>> s.sweep.stiffness_step, s.sweep.redistribution, s.spring.kind
    (10.0, 'seed', 'linear')
    """
    path = Path(path).expanduser()
    where = str(path)
    try:
        refuse_special_file(path, "TOML configuration file")
    except ExotendonError as exc:
        raise ConfigError(str(exc)) from None
    if path.is_file() and path.stat().st_size > MAX_CONFIG_BYTES:
        raise ConfigError(f"{where}: is {path.stat().st_size} bytes; expected a TOML file of at most "
                          f"{MAX_CONFIG_BYTES // 1000} kB")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{where}: no such configuration file") from None
    except IsADirectoryError:
        raise ConfigError(f"{where}: is a folder; expected a TOML file") from None
    except OSError as exc:
        raise ConfigError(f"{where}: cannot read ({exc.strerror or exc})") from None
    try:
        doc = tomllib.loads(raw.decode("utf-8-sig"))  # a byte-order mark is accepted
    except UnicodeDecodeError:
        raise ConfigError(f"{where}: not UTF-8 text; expected a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: invalid TOML: {' '.join(str(exc).split())}") from None
    try:
        return settings_from_tables(doc, base=path.parent, source=path)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


load_config = load_settings  # the name before issue 9 (one release)


def table_key_names() -> dict[str, tuple[str, ...]]:
    """The keys of every table (``[spring]``: ``kind`` and the keys of each spring class), as the
    settings classes declare them.

    Examples
    --------
    >>> table_key_names()["spring"]
    ('kind', 'engagement_angle_deg')
    """
    keys = {name: table_keys(cls) for name, cls in _CLASSES.items()}
    keys["spring"] = ("kind",) + tuple(dict.fromkeys(k for cls in SPRINGS.values() for k in table_keys(cls)))
    return {name: keys[name] for name in TABLES}
