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
this module holds the figure registry :data:`FIGURES` and :func:`save_figures`.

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

    Returns
    -------
    FigureFiles
    """
    from matplotlib.backends import backend_agg  # noqa: F401  (imported once, before any worker starts)

    from ._workers import default_workers, draw_all

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    captions: dict[str, str] = {}
    jobs = []
    for spec in FIGURES:
        data = timeseries if spec.needs == "timeseries" else sweep
        if data is None:
            continue
        path = directory / f"{spec.stem}.png"
        jobs.append(partial(_draw, spec.make, data, path, dpi))
        paths[spec.stem] = path
        captions[spec.stem] = spec.caption
    draw_all(jobs, workers=default_workers(len(jobs)) if workers is None else workers)
    return FigureFiles(paths=MappingProxyType(paths), captions=MappingProxyType(captions))


#: zlib level of the PNGs: 1 encodes the figures in 2/3 of the time of Pillow's default 6 for
#: 7 % larger files (the same pixels).
PNG_COMPRESS_LEVEL = 1


def _draw(make: Callable[["xr.Dataset"], "Figure"], data: "xr.Dataset", path: Path, dpi: int) -> None:
    make(data).savefig(path, dpi=dpi, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
