"""Figures of a run: one PNG per figure 4–12 of Luo et al. (2022), plus metabolic energy vs
stiffness with the optimum marked.

Every function takes the result Datasets of docs/architecture.md ("Sweep result schema" and
"Calibration time series schema") and returns a :class:`matplotlib.figure.Figure`;
:func:`save_figures` writes them all. matplotlib is imported lazily and only its object API is
used (``Figure`` + the Agg canvas, never ``pyplot``), so importing :mod:`exotendon` or this module
changes no global matplotlib state.

Conventions in every figure: the x axis of cycle plots is the gait cycle in % (the periodic
cycle is closed by repeating sample 0 at 100 %); moments in N·m (N·m/kg where the paper uses
it), flexion positive, with "flexion"/"extension" written on the axis; the 35–65 % window the
paper analyses (Luo et al. 2022, §3.2–3.6) is shaded; one line per stiffness J, coloured by J
with a colorbar.

The package: :mod:`~exotendon.plots.paper` (figures 4–13 and :func:`optimum`),
:mod:`~exotendon.plots.design_map` (the design-map figure), ``_axes`` (shared drawing helpers);
this module holds the figure registry :data:`FIGURES`, :func:`save_figures` and
:class:`FigureWorkers` (the figure process a run starts before its results exist).

Examples
--------
>>> from exotendon import plots
>>> # files = plots.save_figures(sweep_ds, calibration.timeseries, "out/figures")
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Callable, Mapping

from ._axes import MUSCLE_LABELS, WINDOW_PERCENT, activation_sources
from .design_map import figure_design_map
from .paper import (
    Optimum,
    figure_activations,
    figure_assistance_biological,
    figure_flexor_extensor,
    figure_hip_moment_metabolic,
    figure_mdc,
    figure_mechanical_work,
    figure_metabolic_energy,
    figure_muscle_forces,
    figure_muscle_moments,
    figure_muscle_powers,
    optimum,
)

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = [
    "WINDOW_PERCENT",
    "MUSCLE_LABELS",
    "FigureSpec",
    "FIGURES",
    "FigureFiles",
    "figure_hip_moment_metabolic",
    "figure_activations",
    "figure_assistance_biological",
    "figure_flexor_extensor",
    "figure_mdc",
    "figure_muscle_moments",
    "figure_muscle_forces",
    "figure_muscle_powers",
    "figure_mechanical_work",
    "figure_metabolic_energy",
    "save_figures",
    "activation_sources",
    "Optimum",
    "optimum",
    "figure_design_map",
    "FigureWorkers",
]


# --------------------------------------------------------------------------- registry and writer


@dataclass(frozen=True)
class FigureSpec:
    """One output figure: file stem, the paper's figure number, caption, and its maker."""

    stem: str
    paper_figure: str
    caption: str
    needs: str  # "timeseries" or "sweep"
    make: Callable[["xr.Dataset"], "Figure"]


#: The figures, in order. Captions paraphrase the paper's (Luo et al. 2022) and say what we plot.
FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("fig04_hip_moment_metabolic_power", "4",
               "(a) Hip moment of the calibrated model vs the measured moment (N·m/kg); "
               "(b) total metabolic power over the gait cycle (W).",
               "timeseries", figure_hip_moment_metabolic),
    FigureSpec("fig05_activations", "5",
               "(a–d) Model activation b(t) vs the test activation curve for iliopsoas, rectus femoris, "
               "gluteus maximus and hamstrings.",
               "timeseries", figure_activations),
    FigureSpec("fig06_assistance_biological_moment", "6",
               "(a) Assistance moment of the elastic external tendon and (b) biological hip moment, "
               "for each stiffness.", "sweep", figure_assistance_biological),
    FigureSpec("fig07_flexor_extensor_moment", "7",
               "(a) Total flexor and (b) total extensor muscle moment, for each stiffness.",
               "sweep", figure_flexor_extensor),
    FigureSpec("fig08_mdc", "8", "(a–d) Muscle moment distribution coefficient of each muscle, for each stiffness.",
               "sweep", figure_mdc),
    FigureSpec("fig09_muscle_moment", "9", "(a–d) Hip moment of each muscle, for each stiffness.",
               "sweep", figure_muscle_moments),
    FigureSpec("fig10_muscle_force", "10", "(a–d) Force of each muscle-tendon unit, for each stiffness.",
               "sweep", figure_muscle_forces),
    FigureSpec("fig11_muscle_power", "11", "(a–h) MTU power (top) and fiber power (bottom) of each muscle, for each stiffness.",
               "sweep", figure_muscle_powers),
    FigureSpec("fig12_mechanical_work", "12",
               "Mechanical work per cycle vs stiffness: hip joint, MTU, fiber, tendon and knee work.",
               "sweep", figure_mechanical_work),
    FigureSpec("fig13_metabolic_energy_vs_stiffness", "—",
               "Metabolic energy per cycle vs stiffness (not a figure of the paper); the optimum marked.",
               "sweep", figure_metabolic_energy),
)


@dataclass(frozen=True)
class FigureFiles:
    """The PNGs written by :func:`save_figures`: file stem → path, and stem → caption."""

    paths: Mapping[str, Path]
    captions: Mapping[str, str]


def save_figures(
    sweep: "xr.Dataset",
    timeseries: "xr.Dataset | None",
    directory: str | Path,
    *,
    dpi: int = 110,
    workers: int | None = None,
    pool: "FigureWorkers | None" = None,
) -> FigureFiles:
    """Write every figure of :data:`FIGURES` as ``directory/<stem>.png``.

    Parameters
    ----------
    sweep : xarray.Dataset
        Sweep result (docs/architecture.md, "Sweep result schema").
    timeseries : xarray.Dataset or None
        Calibration time series; figures 4 and 5 are skipped when None.
    directory : path
        Folder to write into (created if missing).
    dpi : int
        Resolution of the PNGs.
    workers : int, optional
        Processes drawing the figures at the same time, this one included (default: this one
        plus one per idle core, at most one per two figures; 1 draws them here, one after the
        other). The files are the same for any number (:mod:`~exotendon.plots._workers`).
    pool : FigureWorkers, optional
        The run's figure process (started before the results existed): it draws the figures
        (those :meth:`FigureWorkers.start` gave it already are not drawn again) and this
        process waits; whatever it did not write is drawn here, as without it.

    Returns
    -------
    FigureFiles
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    captions: dict[str, str] = {}
    jobs = []
    written = set()
    if pool is not None:
        pool.start(sweep, timeseries, directory, dpi=dpi)
        written = pool.wait(sweep, timeseries, directory, dpi=dpi)
    for spec in FIGURES:
        data = timeseries if spec.needs == "timeseries" else sweep
        if data is None:
            continue
        path = directory / f"{spec.stem}.png"
        paths[spec.stem] = path
        captions[spec.stem] = spec.caption
        if spec.stem not in written:
            jobs.append(partial(_draw, spec.make, data, path, dpi))
    if jobs:
        from matplotlib.backends import backend_agg  # noqa: F401  (imported once, before any worker starts)

        from ._workers import default_workers, draw_all

        draw_all(jobs, workers=default_workers(len(jobs)) if workers is None else workers)
    return FigureFiles(paths=MappingProxyType(paths), captions=MappingProxyType(captions))


#: zlib level of the PNGs: 1 encodes the figures in 2/3 of the time of Pillow's default 6 for
#: 7 % larger files (the same pixels).
PNG_COMPRESS_LEVEL = 1


def _draw(make: Callable[["xr.Dataset"], "Figure"], data: "xr.Dataset", path: Path, dpi: int) -> None:
    make(data).savefig(path, dpi=dpi, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})


# --------------------------------------------------------------------------- the figure process of a run


class FigureWorkers:
    """The figure process of a run, started at its beginning (issue 13: a cold run ≤ 5 s).

    Forked when it is made, the process imports matplotlib and draws a small figure (fonts,
    the PNG writer) while the run calibrates on the other core. :meth:`start` hands it the
    Datasets (pickled through a pipe) and it draws their figures of :data:`FIGURES`, with one
    more forked worker per idle core as :func:`save_figures` does, while this process goes on
    (writes results.nc, the report); :func:`save_figures` with ``pool=`` waits for them and
    draws here whatever was not written (an error in the figure process, or no process), so
    that the files and the errors are those of drawing here. Warnings raised while drawing
    are raised again here. The process is started by default wherever it can be forked and
    this process may use more than one core, busy or not: the figures then take the same CPU
    time as drawn here (the matplotlib import and the drawing move to the process; measured by
    benchmarks/bench_run.py), and only the workers it forks follow the cores' load. The
    Datasets given must not change afterwards: the figures are those of the Datasets as given.

    Use it as a context manager (or call :meth:`close`): leaving stops the process, at once
    when a batch is still being drawn (an interrupted run does not wait for its figures).

    Parameters
    ----------
    start : bool, optional
        Start the process (default: where it can be forked and more than one core is usable).

    Examples
    --------
    >>> with FigureWorkers(start=False) as pool:
    ...     pool.running
    False
    """

    def __init__(self, *, start: bool | None = None) -> None:
        from ._workers import Server, can_fork, usable_cores

        if start is None:
            start = can_fork() and usable_cores() > 1
        self._server = None
        if start:
            try:
                self._server = Server(_prepare_drawing, _draw_batch)
            except OSError:
                self._server = None
        self._given: dict[tuple, int] = {}  # (stem, directory, dpi, id of its data) -> batch number
        self._data: list = []  # the Datasets given (their ids are keys of _given)
        self._sent = 0
        self._answers: dict[int, bool] = {}

    @property
    def running(self) -> bool:
        """The figure process is running."""
        return self._server is not None and self._server.alive

    @property
    def pid(self) -> int | None:
        """The process id of the figure process (None when none was started or it was closed)."""
        return None if self._server is None else self._server.pid

    def start(self, sweep: "xr.Dataset | None", timeseries: "xr.Dataset | None", directory: str | Path,
              *, dpi: int = 110) -> None:
        """Start drawing ``directory/<stem>.png`` of every figure whose Dataset is given (not
        None) and that was not given already (the same Dataset object, folder and ``dpi``);
        returns at once. ``directory`` is created."""
        if not self.running:
            return
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        figures, data = [], {}
        for k, spec in enumerate(FIGURES):
            ds = timeseries if spec.needs == "timeseries" else sweep
            if ds is None or self._key(spec.stem, ds, directory, dpi) in self._given:
                continue
            figures.append((k, spec.stem))
            data[spec.needs] = ds
        if not figures:
            return
        from ._workers import ServerFailed

        try:
            self._server.send({"figures": figures, "data": data, "directory": directory, "dpi": dpi})
        except ServerFailed:
            return
        self._data.extend(data.values())
        for k, stem in figures:
            ds = data[FIGURES[k].needs]
            self._given[self._key(stem, ds, directory, dpi)] = self._sent
        self._sent += 1

    def wait(self, sweep: "xr.Dataset | None", timeseries: "xr.Dataset | None", directory: str | Path,
             *, dpi: int = 110) -> frozenset[str]:
        """Wait until the figures given for these Datasets, ``directory`` and ``dpi`` are
        drawn; the stems of those written (none if the process failed or is not running)."""
        directory = Path(directory)
        wanted: dict[str, int] = {}
        for spec in FIGURES:
            ds = timeseries if spec.needs == "timeseries" else sweep
            batch = None if ds is None else self._given.get(self._key(spec.stem, ds, directory, dpi))
            if batch is not None:
                wanted[spec.stem] = batch
        if wanted:
            self._receive(max(wanted.values()))
        return frozenset(stem for stem, batch in wanted.items() if self._answers.get(batch))

    def _receive(self, batch: int) -> None:
        """Collect the answers of every batch up to ``batch`` (re-raising their warnings)."""
        import warnings

        from ._workers import ServerFailed

        while len(self._answers) <= batch:
            number = len(self._answers)
            try:
                caught = self._server.receive() if self._server is not None else None
            except ServerFailed:
                caught = None
            self._answers[number] = caught is not None
            for category, message in caught or ():
                warnings.warn(message, category, stacklevel=3)

    @staticmethod
    def _key(stem: str, data: "xr.Dataset", directory: Path, dpi: int) -> tuple:
        return (stem, str(directory), int(dpi), id(data))

    def close(self) -> None:
        """Stop the figure process (at once if it is still drawing)."""
        if self._server is not None:
            self._server.close()
            self._server = None

    def __enter__(self) -> "FigureWorkers":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _prepare_drawing() -> None:
    """What the figure process does before it has data: import matplotlib and the figure
    modules, and draw a small figure with the artists of the real ones (a line collection with
    a colorbar, a legend, a shaded window, texts with the figures' glyphs) to a PNG in memory."""
    import io

    import numpy as np

    from ._axes import add_colorbar, label_flexion_extension, new_figure, panel_title, shade_window, stiffness_lines
    from ._axes import stiffness_norm

    stiffness = np.array([0.0, 1.0])
    norm = stiffness_norm(stiffness)
    fig, axes = new_figure(1, 1, width=3.0, height=2.0)
    shade_window(axes[0])
    stiffness_lines(axes[0], np.array([0.0, 50.0]), np.array([[0.0, 1.0], [1.0, 0.0]]), stiffness, norm)
    label_flexion_extension(axes[0])
    axes[0].plot([0.0, 100.0], [0.5, 0.5], label="line")
    axes[0].legend(fontsize=7)
    panel_title(axes[0], "a", "Figure — (N·m/rad)")
    add_colorbar(fig, axes, norm)
    fig.savefig(io.BytesIO(), format="png", dpi=20, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})


def _draw_batch(batch: dict) -> list[tuple[type, str]]:
    """Draw one batch given by :meth:`FigureWorkers.start` (in the figure process); the
    warnings raised, as ``(category, message)``."""
    import pickle
    import warnings

    from ._workers import default_workers, draw_all

    jobs = []
    for k, stem in batch["figures"]:
        spec = FIGURES[k]
        if spec.stem != stem:
            raise RuntimeError(f"figure {k} is {spec.stem} here, {stem} in the caller")
        jobs.append(partial(_draw, spec.make, batch["data"][spec.needs], batch["directory"] / f"{stem}.png",
                            batch["dpi"]))
    with warnings.catch_warnings(record=True) as caught:
        draw_all(jobs, workers=default_workers(len(jobs)))
    out = []
    for w in caught:
        category = w.category
        try:
            pickle.dumps(category)
        except Exception:
            category = UserWarning
        out.append((category, str(w.message)))
    return out
