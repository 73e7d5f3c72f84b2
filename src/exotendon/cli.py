"""The ``exotendon`` command line (typer), a thin shell: it parses the options and the TOML
configuration (:class:`exotendon.config.StudySettings`), calls the API with its settings
objects (``gait.load_gait``/``readers.read_gait`` → ``calibration.calibrate(gait,
settings.calibration, model=settings.model)`` → ``stiffness_sweep.sweep(calibration,
settings.sweep, spring=settings.spring)``, or ``design.design_map``), hands the results to the writers of
:mod:`exotendon.study` (``Study.from_results(...).write``, ``write_calibration``,
``write_design``, ``write_figures``) and prints one line. It holds no science. Progress is the
API's plain ``progress(stage, fraction)`` callback, rendered here with rich bars.

Commands (docs/cli.md has the details)::

    exotendon run [--data PATH] [--config FILE.toml] [--out DIR] [--stiffness START:STOP:STEP]
                  [--redistribution seed|static_optimization] [--seed N] [--quiet] [--force]
    exotendon calibrate [--data PATH] [--config FILE.toml] [--out DIR] [--seed N] [--quiet] [--force]
    exotendon sweep CALIBRATION.json [--config FILE.toml] [--out DIR] [--stiffness ...]
                  [--redistribution ...] [--quiet] [--force]
    exotendon design [--data PATH | --calibration CALIBRATION.json] [--config FILE.toml] [--out DIR]
                  [--stiffness ...] [--engagement-angle-deg START:STOP:STEP] [--redistribution ...]
                  [--seed N] [--quiet] [--force]
    exotendon figures RESULTS.nc [--out DIR] [--force]
    exotendon population [--subjects N] [--scheduler ADDRESS] [--workers N] ...; exotendon sensitivity [--base-samples N] ...
    exotendon design --robust [--population DIR] [--quantile Q]       (docs/population.md)
    exotendon export-osim CALIBRATION.json --out MODEL.osim [--stiffness J] [--force]
    exotendon verify-opensim [--calibration CALIBRATION.json] [--stiffness J ...] --out DIR
    exotendon --version

Every output folder is written to a temporary folder beside ``--out`` and renamed at the end,
so a failed run leaves nothing behind. Bad input (missing or malformed file, bad configuration,
unwritable or existing output folder, bad option) exits with code 2 and exactly one line on
stderr (``exotendon: error: …``); errors are caught here, at the boundary, only.

Examples
--------
>>> from exotendon.cli import main
>>> main(["--version"])  # doctest: +SKIP
exotendon 0.1.0
0
"""

from __future__ import annotations

import json
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence

import typer

from . import __version__
from ._files import StagedFolder, refuse_special_file
from .cli_guards import (
    SIGNAL_EXIT_BASE, CliInputError, Interrupted, check_memory, design_message, in_terms_of, require_replaceable_osim, run_inputs,
    StagedOutput, raise_if_interrupted, signals_interrupt, user_path,
)
from .cli_progress import ProgressDisplay
from .cli_verify import register as register_verify
from .cli_options import (  # the shared options, by their names in this module
    DATA as _DATA, CONFIG as _CONFIG, OUT as _OUT, STIFF as _STIFF, REDIS as _REDIS, SEED as _SEED, QUIET as _QUIET, COORDS as _COORDS, MOMENTS as _MOMENTS, EMG as _EMG, WINDOW as _WINDOW, SIDE as _SIDE, MASS as _MASS, HEIGHT as _HEIGHT, EMG_MAP as _EMG_MAP, FORCE as _FORCE,
    OSIM as _OSIM, ANATOMY as _ANATOMY, data_options as _data_options, model_options as _model_options, click_command,
)
from .cli_population import POPULATION as _POPULATION, QUANTILE as _QUANTILE, ROBUST as _ROBUST, register, robust_design_command
from .errors import ExotendonError
from .study import (  # noqa: F401  (file names and writers, re-exported from where they were)
    CALIBRATION_FILE, CALIBRATION_GROUP, DESIGN_FIGURE, DESIGN_FILE, DESIGN_SUMMARY_JSON, FIGURES_DIR,
    REPORT_FILE, RESULTS_FILE, SUMMARY_CSV, SUMMARY_JSON, TIMESERIES_FILE, write_results,
)
from .study import Study, design_summary, figure_workers, read_results, write_design, write_figures

if TYPE_CHECKING:  # pragma: no cover
    from .config import StudySettings

__all__ = ["app", "main", "EXIT_OK", "EXIT_USAGE", "RESULTS_FILE", "CALIBRATION_GROUP"]

#: Exit codes.
EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


DEFAULT_OUT = Path("exotendon-out")
DEFAULT_DESIGN_OUT = Path("exotendon-design")


# ----------------------------------------------------------------------------- API backend


def _design_map(calibration: Any, settings: Any, **kw: Any) -> Any:
    from .design import design_map as f

    return f(calibration, settings, **kw)


@dataclass(frozen=True)
class Backend:
    """The API functions the CLI calls (a seam for tests). ``design_map`` defaults to the real
    :func:`exotendon.design.design_map`, so a five-function Backend still builds."""

    load_gait: Callable[[], Any]
    read_gait: Callable[..., Any]
    calibrate: Callable[..., Any]
    load_calibration: Callable[[Path], Any]
    sweep: Callable[..., Any]
    design_map: Callable[..., Any] = _design_map


def _backend() -> Backend:
    """The real API. Each module is imported when its function is first called, so that
    ``exotendon --version`` stays fast and a bad-input error needs no science module."""

    def load_gait() -> Any:
        from .gait import load_gait as f

        return f()

    def read_gait(path: Path, settings: Any = None) -> Any:
        from .readers import read_gait as f

        return in_terms_of(getattr(path, "coordinates", path), lambda: f(path, settings), "gait data")

    def calibrate(gait: Any, settings: Any, **kw: Any) -> Any:
        from .calibration import calibrate as f

        return f(gait, settings, **kw)

    def load_calibration(path: Path) -> Any:
        from .calibration import Calibration

        return in_terms_of(path, lambda: Calibration.load(path), "calibration.json")

    def sweep(calibration: Any, settings: Any, **kw: Any) -> Any:
        from .stiffness_sweep import sweep as f

        return f(calibration, settings, **kw)

    return Backend(load_gait, read_gait, calibrate, load_calibration, sweep, _design_map)


# ----------------------------------------------------------------------------- progress


def _console() -> Any:
    """The rich console of the progress display (a seam for tests: they force a terminal)."""
    from rich.console import Console

    return Console(file=sys.stdout)


def _Progress(quiet: bool) -> ProgressDisplay:  # noqa: N802  (was a class; the console is this module's seam)
    """The progress display of a command (:class:`exotendon.cli_progress.ProgressDisplay`) on
    :func:`_console`; a signal whose exception was swallowed stops the run at its next stage
    (:func:`~exotendon.cli_guards.raise_if_interrupted`)."""
    return ProgressDisplay(quiet, lambda: _console(), checkpoint=raise_if_interrupted)


# ----------------------------------------------------------------------------- output staging


def _staging(out: Path, force: bool, inputs: Sequence[tuple[str, Any]] = ()) -> StagedFolder:
    """Write into ``.<name>.partial-*`` beside ``out``; rename to ``out`` on success only, never
    after a signal (:class:`exotendon.cli_guards.StagedOutput`, messages naming ``--out``). ``--force``
    replaces only a folder exotendon wrote (its marker file), and never one that holds an input."""
    return StagedOutput(out, force, label="--out", overwrite_hint="use --force to replace it", inputs=inputs)


# ----------------------------------------------------------------------------- helpers


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _config(config: Optional[Path]) -> "StudySettings":
    """The settings of ``--config`` (default: the built-in defaults); imported here, so that
    ``exotendon --version`` needs no science module."""
    from .config import StudySettings, load_settings

    return StudySettings() if config is None else load_settings(config)


def _require_data(data: Any) -> None:
    """Refuse configured data files that do not exist (``[data]`` path, coordinates, moments,
    emg; none given: the built-in cycle)."""
    for path in (data.path, getattr(data, "coordinates", None), getattr(data, "moments", None),
                 getattr(data, "emg", None)):
        if path is not None and not path.exists():
            raise CliInputError(f"{path}: no such data file or folder")


def _require_calibration_file(path: Path) -> None:
    refuse_special_file(path, "calibration.json")
    if not path.is_file():
        raise CliInputError(f"{path}: no such calibration file")


def _load_gait(cfg: "StudySettings", backend: Backend) -> Any:
    if getattr(cfg.data, "coordinates", None) is not None:
        from .readers import opensim_files

        _require_data(cfg.data)
        return backend.read_gait(opensim_files(cfg.data), cfg.data)
    if cfg.data.path is None:
        return backend.load_gait()
    _require_data(cfg.data)
    return backend.read_gait(cfg.data.path, cfg.data)


def _version_callback(value: bool) -> None:
    if value:
        print(f"exotendon {__version__}")
        raise typer.Exit(EXIT_OK)


# ----------------------------------------------------------------------------- the app

app = typer.Typer(
    name="exotendon",
    help="Hill-type hip muscle model under a passive hip exoskeleton spring (Luo et al. 2022): "
    "calibrate on gait data, sweep the spring stiffness (or map stiffness × engagement angle), "
    "write figures and a report.",
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
    pretty_exceptions_enable=False,
)


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", help="Print the version and exit.", callback=_version_callback, is_eager=True
    ),
) -> None:
    """exotendon command line."""


@app.command()
def run(
    data: Optional[Path] = _DATA,
    config: Optional[Path] = _CONFIG,
    out: Optional[Path] = _OUT,
    stiffness: Optional[str] = _STIFF,
    redistribution: Optional[str] = _REDIS,
    seed: Optional[int] = _SEED,
    coordinates: Optional[Path] = _COORDS,
    moments: Optional[Path] = _MOMENTS,
    emg: Optional[Path] = _EMG,
    window: Optional[str] = _WINDOW,
    side: Optional[str] = _SIDE,
    mass: Optional[float] = _MASS,
    height: Optional[float] = _HEIGHT,
    emg_map: Optional[str] = _EMG_MAP,
    osim: Optional[Path] = _OSIM,
    anatomy: Optional[str] = _ANATOMY,
    quiet: bool = _QUIET,
    force: bool = _FORCE,
) -> None:
    """Calibrate, sweep the stiffness and write results.nc, summary.json/csv, figures/, report.html."""
    cfg = _config(config).with_overrides(
        data=data, stiffness=stiffness, redistribution=redistribution, seed=seed, out=out,
        data_options=_data_options(coordinates=coordinates, moments=moments, emg=emg, window=window, side=side,
                                   mass=mass, height=height, emg_map=emg_map),
        model_options=_model_options(osim=osim, anatomy=anatomy),
    )
    target = cfg.output.directory
    _require_data(cfg.data)
    check_memory(cfg)
    backend = _backend()
    t0 = time.perf_counter()
    # figure_workers: the figure process starts now (matplotlib is made ready on the other core
    # while this one calibrates) and draws while the other files are written; same files
    with _staging(target, force, run_inputs(cfg, config)) as tmp, figure_workers(cfg) as figures, \
            _Progress(quiet) as progress:
        with progress.stage("Reading gait data"):
            gait = _load_gait(cfg, backend)
        with progress.stage("Calibrating") as report:
            calibration = backend.calibrate(gait, cfg.calibration, model=cfg.model, **progress.api_kwargs(report))
        if figures is not None:  # figures 4 and 5 need only the calibration: drawn during the sweep
            figures.start(None, getattr(calibration, "timeseries", None), tmp / FIGURES_DIR)
        with progress.stage(f"Sweeping {cfg.sweep.n_stiffness} stiffnesses ({cfg.sweep.redistribution})") as report:
            result = backend.sweep(calibration, cfg.sweep, spring=cfg.spring, **progress.api_kwargs(report))
        the_study = Study.from_results(calibration, result, cfg, gait)
        the_study.write(tmp, progress=progress.stages(), figures=figures)
        summary = the_study.summary
    progress.done(_with_emg_flags(
        f"exotendon: wrote {target} in {time.perf_counter() - t0:.1f} s: optimal stiffness "
        f"{summary['optimal_stiffness_nm_per_rad']:.4g} N·m/rad, metabolic change "
        f"{summary['metabolic_change_percent']:+.2f} % vs J = 0", summary))


def _with_emg_flags(line: str, summary: Any) -> str:
    """``line``, then one more line only if an EMG channel of summary ``emg_flags`` is flagged
    (crosstalk or baseline: docs/emg.md)."""
    from .report import emg_flags_line

    flags = emg_flags_line(summary)
    return line + (f"\n{flags}" if flags else "")


@app.command()
def calibrate(
    data: Optional[Path] = _DATA,
    config: Optional[Path] = _CONFIG,
    out: Optional[Path] = _OUT,
    seed: Optional[int] = _SEED,
    coordinates: Optional[Path] = _COORDS,
    moments: Optional[Path] = _MOMENTS,
    emg: Optional[Path] = _EMG,
    window: Optional[str] = _WINDOW,
    side: Optional[str] = _SIDE,
    mass: Optional[float] = _MASS,
    height: Optional[float] = _HEIGHT,
    emg_map: Optional[str] = _EMG_MAP,
    osim: Optional[Path] = _OSIM,
    anatomy: Optional[str] = _ANATOMY,
    quiet: bool = _QUIET,
    force: bool = _FORCE,
) -> None:
    """Calibrate only: write calibration.json, timeseries.nc and calibration_metrics.json."""
    from .study import write_calibration

    cfg = _config(config).with_overrides(data=data, seed=seed, out=out, data_options=_data_options(coordinates=coordinates, moments=moments, emg=emg, window=window, side=side,
        mass=mass, height=height, emg_map=emg_map), model_options=_model_options(osim=osim, anatomy=anatomy))
    target = cfg.output.directory
    _require_data(cfg.data)
    backend = _backend()
    with _staging(target, force, run_inputs(cfg, config)) as tmp, _Progress(quiet) as progress:
        with progress.stage("Reading gait data"):
            gait = _load_gait(cfg, backend)
        with progress.stage("Calibrating") as report:
            calibration = backend.calibrate(gait, cfg.calibration, model=cfg.model, **progress.api_kwargs(report))
        with progress.stage("Writing calibration.json, timeseries.nc"):
            write_calibration(tmp, calibration, gait, cfg)
    from .report import emg_flags_block

    progress.done(_with_emg_flags(f"exotendon: wrote {target}",
                                  {"emg_flags": emg_flags_block(getattr(calibration, "timeseries", None))}))


@app.command()
def sweep(
    calibration_file: Path = typer.Argument(..., metavar="CALIBRATION.json", help="A calibration.json written by run/calibrate."),
    config: Optional[Path] = _CONFIG,
    out: Optional[Path] = _OUT,
    stiffness: Optional[str] = _STIFF,
    redistribution: Optional[str] = _REDIS,
    quiet: bool = _QUIET,
    force: bool = _FORCE,
) -> None:
    """Sweep the stiffness from a saved calibration: same outputs as run."""
    calibration_file = user_path(calibration_file)
    cfg = _config(config).with_overrides(stiffness=stiffness, redistribution=redistribution, out=out)
    _require_calibration_file(calibration_file)
    target = cfg.output.directory
    backend = _backend()
    t0 = time.perf_counter()
    with _staging(target, force, run_inputs(cfg, config, **{"CALIBRATION.json": calibration_file})) as tmp, _Progress(quiet) as progress:
        with progress.stage("Loading the calibration"):
            calibration = backend.load_calibration(calibration_file)
        check_memory(cfg, calibration=calibration)
        with progress.stage(f"Sweeping {cfg.sweep.n_stiffness} stiffnesses ({cfg.sweep.redistribution})") as report:
            result = backend.sweep(calibration, cfg.sweep, spring=cfg.spring, **progress.api_kwargs(report))
        the_study = Study.from_results(calibration, result, cfg)
        the_study.write(tmp, progress=progress.stages())
        summary = the_study.summary
        summary_note = {"calibration_file": str(calibration_file)}
        (tmp / "sweep_source.json").write_text(json.dumps(summary_note) + "\n")
    progress.done(_with_emg_flags(
        f"exotendon: wrote {target} in {time.perf_counter() - t0:.1f} s: optimal stiffness "
        f"{summary['optimal_stiffness_nm_per_rad']:.4g} N·m/rad", summary))


@app.command()
def design(
    data: Optional[Path] = _DATA,
    config: Optional[Path] = _CONFIG,
    calibration_file: Optional[Path] = typer.Option(
        None, "--calibration", metavar="CALIBRATION.json",
        help="A calibration.json written by run/calibrate (instead of calibrating on --data).",
    ),
    out: Path = typer.Option(DEFAULT_DESIGN_OUT, "--out", help="Output folder (not [output] directory)."),
    stiffness: Optional[str] = _STIFF,
    engagement_angle_deg: Optional[str] = typer.Option(
        None, "--engagement-angle-deg", metavar="START:STOP:STEP",
        help="Engagement-angle grid in degrees (default -20:20:2).",
    ),
    redistribution: Optional[str] = _REDIS,
    seed: Optional[int] = _SEED,
    coordinates: Optional[Path] = _COORDS,
    moments: Optional[Path] = _MOMENTS,
    emg: Optional[Path] = _EMG,
    window: Optional[str] = _WINDOW,
    side: Optional[str] = _SIDE,
    mass: Optional[float] = _MASS,
    height: Optional[float] = _HEIGHT,
    emg_map: Optional[str] = _EMG_MAP,
    osim: Optional[Path] = _OSIM,
    anatomy: Optional[str] = _ANATOMY,
    quiet: bool = _QUIET,
    force: bool = _FORCE,
    robust: bool = _ROBUST,
    population: Optional[Path] = _POPULATION,
    quantile: Optional[float] = _QUANTILE,
) -> None:
    """Map stiffness × engagement angle (design.design_map): design.nc, design_summary.json, figures/design_map.png;
    with --robust, the design of largest expected saving over a virtual population (docs/population.md)."""
    if robust or population is not None or quantile is not None:
        return robust_design_command(population=population, quantile=quantile, out=out, config=config, quiet=quiet,
                                     force=force)
    calibration_file = user_path(calibration_file)
    if calibration_file is not None:
        for option, value in (("--data", data), ("--seed", seed), *_data_options(
                coordinates=coordinates, moments=moments, emg=emg, window=window, side=side, mass=mass,
                height=height, emg_map=emg_map).items(), *_model_options(osim=osim, anatomy=anatomy).items()):
            value = value[1] if isinstance(value, tuple) else value
            value = f"{value:g}" if isinstance(value, float) else value
            if value is not None:
                raise CliInputError(
                    f"{option} {value}: not with --calibration (the saved calibration is used as it is); "
                    "expected either --data/--seed or --calibration"
                )
    cfg = _config(config).with_overrides(
        data=data, stiffness=stiffness, engagement_angle_deg=engagement_angle_deg,
        redistribution=redistribution, seed=seed, out=out,
        data_options=_data_options(coordinates=coordinates, moments=moments, emg=emg, window=window, side=side,
                                   mass=mass, height=height, emg_map=emg_map),
        model_options=_model_options(osim=osim, anatomy=anatomy),
    )
    n_theta, n_j = cfg.design.n_engagement_angle, cfg.sweep.n_stiffness
    if n_theta < 2:
        where = f"--engagement-angle-deg {engagement_angle_deg}" if engagement_angle_deg is not None else "[design] engagement_angle_*"
        raise CliInputError(f"{where}: gives 1 engagement angle; expected at least 2 for a map (exotendon sweep maps one)")
    if n_j < 2:
        where = f"--stiffness {stiffness}" if stiffness is not None else "[sweep] stiffness_*"
        raise CliInputError(f"{where}: gives 1 stiffness; expected at least 2 for a map")
    target = cfg.output.directory
    if calibration_file is not None:
        _require_calibration_file(calibration_file)
    else:
        _require_data(cfg.data)
    check_memory(cfg, n_engagement_angle=n_theta)
    backend = _backend()
    t0 = time.perf_counter()
    inputs = run_inputs(cfg, config, **{"--calibration": calibration_file})
    with _staging(target, force, inputs) as tmp, _Progress(quiet) as progress:
        if calibration_file is not None:
            with progress.stage("Loading the calibration"):
                calibration = backend.load_calibration(calibration_file)
            gait = getattr(calibration, "gait", None)
        else:
            with progress.stage("Reading gait data"):
                gait = _load_gait(cfg, backend)
            with progress.stage("Calibrating") as report:
                calibration = backend.calibrate(gait, cfg.calibration, model=cfg.model, **progress.api_kwargs(report))
        check_memory(cfg, n_engagement_angle=n_theta, calibration=calibration)
        # design_map takes no progress callback: its bar fills when the map is done
        with progress.stage(
            f"Mapping {n_theta} engagement angles × {n_j} stiffnesses ({cfg.sweep.redistribution})"
        ):
            dm = backend.design_map(calibration, cfg.design, sweep=cfg.sweep, spring=cfg.spring)
        summary = design_summary(dm, settings=cfg, gait=gait, calibration_file=calibration_file)
        write_design(tmp, calibration=calibration, design=dm, summary=summary, figures=cfg.output.figures,
                     progress=progress.stages())
    progress.done(design_message(target, time.perf_counter() - t0, summary))


@app.command()
def figures(
    results_file: Path = typer.Argument(..., metavar="RESULTS.nc", help="A results.nc written by run/sweep."),
    out: Path = typer.Option(Path("exotendon-figures"), "--out", help="Output folder (figures/ and report.html)."),
    quiet: bool = _QUIET,
    force: bool = _FORCE,
) -> None:
    """Redraw figures/ and report.html from a saved results.nc."""
    results_file, out = user_path(results_file), user_path(out)
    staging = _staging(out, force, [("RESULTS.nc", results_file)])
    staging.check()  # before reading: a refused --out costs nothing
    sweep_ds, timeseries = read_results(results_file)
    try:
        summary = json.loads(sweep_ds.attrs.get("summary_json", "{}"))
        params = json.loads(sweep_ds.attrs.get("parameter_table_json", "[]"))
    except ValueError:
        raise CliInputError(f"{results_file}: attribute summary_json is not valid JSON") from None
    if not summary:
        from .report import build_summary

        summary = build_summary(sweep_ds, timeseries=timeseries)
    with staging as tmp, _Progress(quiet) as progress:
        write_figures(tmp, sweep_ds, timeseries, summary, params, report=True, progress=progress.stages())
    progress.done(_with_emg_flags(f"exotendon: wrote {out}", summary))


@app.command("export-osim")
def export_osim(
    calibration_file: Path = typer.Argument(..., metavar="CALIBRATION.json", help="A calibration.json written by run/calibrate."),
    out: Path = typer.Option(..., "--out", help="The .osim file to write."),
    stiffness: float = typer.Option(0.0, "--stiffness", help="EET stiffness J of the exported spring (N·m/rad)."),
    engagement_angle_deg: float = typer.Option(0.0, "--engagement-angle-deg", help="EET engagement angle (deg)."),
    force: bool = typer.Option(False, "--force", help="Replace an existing .osim file."),
    quiet: bool = _QUIET,
) -> None:
    """Export the calibrated model (with an EET of stiffness J) as an OpenSim .osim file."""
    import math

    calibration_file, out = user_path(calibration_file), user_path(out)

    _require_calibration_file(calibration_file)
    if not (math.isfinite(stiffness) and stiffness >= 0):
        raise CliInputError(f"--stiffness {stiffness:g}: expected a finite value >= 0 N·m/rad")
    if not (math.isfinite(engagement_angle_deg) and -90.0 <= engagement_angle_deg <= 90.0):
        raise CliInputError(f"--engagement-angle-deg {engagement_angle_deg:g}: expected a value in [-90, 90] deg")
    if out.exists() or out.is_symlink():
        if not force:
            raise CliInputError(f"--out {out}: already exists; use --force to replace the file")
        require_replaceable_osim(out, calibration_file)
    if not out.parent.is_dir():
        raise CliInputError(f"--out {out}: parent folder {out.parent} does not exist")
    try:
        from .opensim_io import to_osim
    except ImportError as exc:
        raise CliInputError(f"export-osim: exotendon.opensim_io is not available ({_one_line(exc)})") from None
    calibration = _backend().load_calibration(calibration_file)
    path = to_osim(
        calibration, out, stiffness=stiffness, engagement_angle=math.radians(engagement_angle_deg), overwrite=force
    )
    if not quiet:
        print(f"exotendon: wrote {path}")


register(app)  # exotendon population, exotendon sensitivity (cli_population)
register_verify(app)  # `exotendon verify-opensim` (cli_verify.py)


# ----------------------------------------------------------------------------- entry point


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; return the exit code (0 ok, 2 bad input; interrupted by a signal:
    128 + its number, i.e. SIGINT 130, SIGHUP 129, SIGTERM 143).

    User errors (:class:`~exotendon.errors.ExotendonError`, OSError from file I/O, bad
    options) become one line on stderr, ``exotendon: error: <message>``, and exit code 2.
    Warnings raised during a successful command are printed afterwards, one line each
    (``exotendon: warning: …``); after an error only the error line is printed.
    """
    try:
        return _main(argv)
    finally:
        if argv is None:  # the program itself, which exits now (after an error or a signal too): the garbage
            import gc  # collections of its exit leave the objects alive now alone (~0.3 s CPU; the memory goes with it)
            gc.freeze()


def _main(argv: Sequence[str] | None) -> int:
    from typer._click import exceptions as click_exc  # typer's vendored click

    command = click_command(app)  # built once per process (cli_options)
    args = list(sys.argv[1:] if argv is None else argv)
    with warnings.catch_warnings(record=True) as caught:
        try:
            with signals_interrupt():
                rv = command.main(args=args, prog_name="exotendon", standalone_mode=False)
        except Interrupted as exc:
            import signal

            _error(f"interrupted by {signal.Signals(exc.signum).name}; no output was written")
            return SIGNAL_EXIT_BASE + exc.signum
        except click_exc.NoArgsIsHelpError:
            return EXIT_OK  # typer has printed the help while raising this
        except click_exc.ClickException as exc:
            _error(exc.format_message())
            return EXIT_USAGE
        except (typer.Abort, KeyboardInterrupt):
            _error("interrupted")
            return EXIT_INTERRUPTED
        except ExotendonError as exc:
            _error(str(exc))
            return EXIT_USAGE
        except MemoryError:
            _error("out of memory; expected a smaller grid (a larger --stiffness step, a coarser "
                   "--engagement-angle-deg) or fewer samples")
            return EXIT_USAGE
        except OSError as exc:
            where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
            _error(f"{where}{exc.strerror or _one_line(exc)}")
            return EXIT_USAGE
    seen = set()
    for w in caught:
        text = f"exotendon: warning: {_one_line(Exception(str(w.message)))} ({w.category.__name__})"
        if text not in seen:
            seen.add(text)
            print(text, file=sys.stderr)
    return int(rv) if isinstance(rv, int) else EXIT_OK


def _error(message: str) -> None:
    print(f"exotendon: error: {' '.join(str(message).split())}", file=sys.stderr)
