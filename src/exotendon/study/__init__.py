"""One study from gait data to its output folder: calibration → stiffness sweep → summary, and
the files ``exotendon run`` writes (docs/cli.md, docs/architecture.md).

:func:`run_study` runs the pipeline and returns a frozen :class:`Study`; :meth:`Study.save`
writes exactly what ``exotendon run`` writes (calibration.json, results.nc, summary.json,
summary.csv, figures/, report.html), atomically; :meth:`Study.load` reads it back. The writers
are public (:func:`write_results`, :func:`read_results`, :func:`write_figures`,
:func:`write_calibration`, :func:`design_summary`, :func:`write_design`), so the command line is
a thin shell over this package: :mod:`~exotendon.study.files` (the files of a study folder) and
:mod:`~exotendon.study.settings` (what a study reads from its settings).

The settings are a :class:`exotendon.config.StudySettings`: one frozen settings object per TOML
table, passed to the API as they are (``calibrate(gait, settings.calibration,
model=settings.model)``, ``sweep(calibration, settings.sweep, spring=settings.spring)``).

Examples
--------
>>> from exotendon.config import StudySettings
>>> from exotendon.study import run_study
>>> settings = StudySettings().with_overrides(stiffness="0:300:100")
>>> study = run_study(None, settings)  # doctest: +SKIP
>>> study.save("my-study")  # doctest: +SKIP
PosixPath('my-study')
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional

from .._files import StagedFolder
from .files import (
    CALIBRATION_FILE, CALIBRATION_GROUP, DESIGN_FIGURE, DESIGN_FILE, DESIGN_SUMMARY_JSON, FIGURES_DIR,
    REPORT_FILE, RESULTS_FILE, SUMMARY_CSV, SUMMARY_JSON, TIMESERIES_FILE, Progress, StudyFileError,
    calibration_parameter_rows, netcdf_ready, read_results, report_stage, write_csv, write_figures,
    write_results,
)
from .settings import data_block, data_source, design_summary, load_data, settings_block, write_calibration, write_design

if TYPE_CHECKING:  # pragma: no cover
    import contextlib

    import xarray as xr

    from ..config import StudySettings
    from ..plots import FigureWorkers

__all__ = [
    "Study", "run_study", "figure_workers", "StudyFileError", "netcdf_ready", "write_results", "read_results",
    "calibration_parameter_rows", "data_block", "data_source", "settings_block", "load_data", "write_figures", "write_calibration",
    "design_summary", "write_design", "RESULTS_FILE", "SUMMARY_JSON", "SUMMARY_CSV", "CALIBRATION_FILE",
    "TIMESERIES_FILE", "FIGURES_DIR", "REPORT_FILE", "CALIBRATION_GROUP", "DESIGN_FILE",
    "DESIGN_SUMMARY_JSON", "DESIGN_FIGURE",
]

# ----------------------------------------------------------------------------- the study


@dataclass(frozen=True)
class Study:
    """A finished study: the calibration, the stiffness sweep and their summary.

    Attributes
    ----------
    calibration : Calibration
        The calibrated model (``calibration.json``).
    sweep : xarray.Dataset
        The stiffness sweep (root group of results.nc; docs/architecture.md).
    summary : dict
        summary.json (JSON-ready; numbers in the units of its key names).
    parameters : list of dict
        The parameter table of the report (``parameter_table_json`` of results.nc).
    timeseries : xarray.Dataset or None
        The calibration time series (group ``calibration`` of results.nc).
    settings : StudySettings or None
        The settings of the run (None for a study read by :meth:`load`; summary["settings"]
        keeps them as tables).
    gait : Gait or None
        The gait data the study was calibrated on.

    Examples
    --------
    >>> from exotendon.study import Study
    >>> study = Study.load("exotendon-out")  # doctest: +SKIP
    >>> study.summary["optimal_stiffness_nm_per_rad"], study.sweep["total_metabolic_energy"].attrs["units"]  # doctest: +SKIP
    (59.5..., 'J')
    """

    calibration: Any
    sweep: "xr.Dataset" = field(repr=False)
    summary: dict = field(repr=False)
    parameters: list = field(repr=False, default_factory=list)
    timeseries: "xr.Dataset | None" = field(repr=False, default=None)
    settings: Any = None
    gait: Any = field(repr=False, default=None)

    @classmethod
    def from_results(cls, calibration: Any, sweep: "xr.Dataset", settings: "StudySettings", gait: Any = None) -> "Study":
        """The study of a calibration and its sweep (builds the summary and parameter table).
        ``gait`` defaults to ``calibration.gait``."""
        from .. import __version__
        from ..energy_comparison import study_comparison
        from ..report import build_summary

        sweep = study_comparison(sweep, calibration, settings)  # issue 14: every metabolic model
        gait = getattr(calibration, "gait", None) if gait is None else gait
        timeseries = getattr(calibration, "timeseries", None)
        summary = build_summary(
            sweep,
            metrics=getattr(calibration, "metrics", None),
            timeseries=timeseries,
            settings=settings_block(settings),
            data=data_block(gait, settings),
            version=__version__,
        )
        return cls(calibration=calibration, sweep=sweep, summary=summary,
                   parameters=calibration_parameter_rows(calibration), timeseries=timeseries,
                   settings=settings, gait=gait)

    def __repr__(self) -> str:
        s = self.summary
        j, change = s.get("optimal_stiffness_nm_per_rad"), s.get("metabolic_change_percent")
        head = f"Study: {self.sweep.sizes.get('stiffness', 0)} stiffnesses"
        if j is not None and change is not None:
            head += f", optimum J* = {j:.4g} N·m/rad ({change:+.2f} % metabolic energy vs J = 0)"
        return f"{head}; data: {s.get('data', {}).get('source', '?')}"

    @property
    def folder(self) -> Path:
        """The output folder of the settings (summary ``settings.output.directory``)."""
        return Path(self.summary.get("settings", {}).get("output", {}).get("directory", "exotendon-out"))

    def write(self, folder: Path, *, progress: Optional[Progress] = None,
              figures: "FigureWorkers | None" = None) -> None:
        """Write the study's files into the existing, empty ``folder`` (not atomic: see
        :meth:`save`); figures/ and report.html as summary ``settings.output`` says.

        ``figures`` (the run's :func:`figure_workers`) draws the figures in its process, from
        the start of this call, while the other files are written here."""
        from ..report import summary_csv_columns, summary_json_text, summary_rows

        folder = Path(folder)
        output = self.summary.get("settings", {}).get("output", {})
        if figures is not None and output.get("figures", True):
            figures.start(self.sweep, self.timeseries, folder / FIGURES_DIR)
        stage = "Writing results.nc, summary.json, summary.csv"
        report_stage(progress, stage, 0.0)
        self.calibration.save(folder / CALIBRATION_FILE)
        write_results(folder / RESULTS_FILE, self.sweep, self.timeseries, extra_attrs={
            "summary_json": json.dumps(self.summary),
            "parameter_table_json": json.dumps(self.parameters),
        })
        (folder / SUMMARY_JSON).write_text(summary_json_text(self.summary))
        muscles = [str(m) for m in self.sweep["muscle"].values]
        write_csv(folder / SUMMARY_CSV, summary_rows(self.sweep), summary_csv_columns(muscles))
        report_stage(progress, stage, 1.0)
        if output.get("figures", True):
            write_figures(folder, self.sweep, self.timeseries, self.summary, self.parameters,
                          report=bool(output.get("report", True)), progress=progress, pool=figures)

    def save(self, folder: Optional[Path] = None, *, overwrite: bool = False,
             progress: Optional[Progress] = None, figures: "FigureWorkers | None" = None) -> Path:
        """Write what ``exotendon run`` writes into ``folder`` (default :attr:`folder`),
        atomically: into a temporary folder beside it, renamed at the end.

        Parameters
        ----------
        folder : path, optional
            The folder to create (default: the settings' ``[output] directory``).
        overwrite : bool
            Replace an existing ``folder``.
        progress : callable, optional
            ``progress(stage, fraction)`` per writing stage.
        figures : FigureWorkers, optional
            The run's figure process (:func:`figure_workers`, started before the study ran);
            the files are the same with or without it.

        Returns
        -------
        pathlib.Path
            ``folder``.

        Raises
        ------
        exotendon._files.OutputFolderError
            ``folder`` exists (without ``overwrite``) or cannot be created.
        """
        folder = self.folder if folder is None else Path(folder)
        with StagedFolder(folder, overwrite) as tmp:
            self.write(tmp, progress=progress, **({} if figures is None else {"figures": figures}))
        return folder

    @classmethod
    def load(cls, folder: Path) -> "Study":
        """Read a study folder written by :meth:`save` or ``exotendon run``."""
        from ..calibration import Calibration

        folder = Path(folder)
        calibration = Calibration.load(folder / CALIBRATION_FILE)
        sweep, timeseries = read_results(folder / RESULTS_FILE)
        parameters = json.loads(sweep.attrs.pop("parameter_table_json", "[]"))
        sweep.attrs.pop("summary_json", None)
        summary = json.loads((folder / SUMMARY_JSON).read_text())
        return cls(calibration=calibration, sweep=sweep, summary=summary, parameters=parameters,
                   timeseries=timeseries, settings=None, gait=getattr(calibration, "gait", None))


def _prefixed(progress: Optional[Progress], prefix: str) -> dict[str, Any]:
    if progress is None:
        return {}
    return {"progress": lambda stage, fraction: progress(f"{prefix}: {stage}", fraction)}


def figure_workers(settings: "StudySettings | None" = None) -> "contextlib.AbstractContextManager":
    """The figure process of a run, to enter at its beginning: it gets matplotlib ready while
    the study computes, then draws the figures while :meth:`Study.write` writes the other
    files (:class:`exotendon.plots.FigureWorkers`, started where it can be forked: see there).

    Returns
    -------
    context manager
        Gives the :class:`~exotendon.plots.FigureWorkers` (pass it to :meth:`Study.save` /
        :meth:`Study.write` as ``figures=``), or None when the settings write no figures;
        leaving it stops the process.

    Examples
    --------
    >>> from exotendon.config import StudySettings
    >>> from exotendon.study import figure_workers, run_study
    >>> with figure_workers(StudySettings()) as figures:  # doctest: +SKIP
    ...     run_study(None).save("my-study", figures=figures)
    PosixPath('my-study')
    """
    import contextlib

    output = getattr(settings, "output", None)
    if output is not None and not getattr(output, "figures", True):
        return contextlib.nullcontext()
    from ..plots import FigureWorkers

    return FigureWorkers()


def run_study(gait: Any, settings: "StudySettings | None" = None, progress: Optional[Progress] = None) -> Study:
    """Calibrate on ``gait``, sweep the spring stiffness and summarize: what ``exotendon run``
    computes.

    Parameters
    ----------
    gait : Gait or None
        The gait cycle; None reads the data the settings name (``[data] path``, default the
        built-in cycle).
    settings : StudySettings, optional
        The study settings (default: ``StudySettings()``, the defaults of ``exotendon run``).
    progress : callable, optional
        ``progress(stage, fraction)``: ``stage`` is ``"calibrating: <step>"`` or
        ``"sweeping: <step>"``, ``fraction`` in [0, 1] of that stage.

    Returns
    -------
    Study

    Examples
    --------
    >>> from exotendon.config import StudySettings
    >>> study = run_study(None, StudySettings().with_overrides(stiffness="0:200:100"))  # doctest: +SKIP
    >>> study.summary["optimal_stiffness_nm_per_rad"]  # doctest: +SKIP
    """
    from ..calibration import calibrate
    from ..config import StudySettings
    from ..stiffness_sweep import sweep

    settings = StudySettings() if settings is None else settings
    gait = load_data(settings) if gait is None else gait
    from ..names import MUSCLES
    from ..resources import check_grid_memory

    check_grid_memory(settings.sweep.n_stiffness, int(getattr(gait, "n_samples", 100)), len(MUSCLES))
    calibration = calibrate(gait, settings.calibration, model=settings.model, **_prefixed(progress, "calibrating"))
    result = sweep(calibration, settings.sweep, spring=settings.spring, **_prefixed(progress, "sweeping"))
    return Study.from_results(calibration, result, settings, gait)
