"""Shared drawing helpers of the figures (no science): the Agg figure factory, gait-cycle axes
with the 35–65 % window shaded, one line per stiffness coloured by J, panel titles, units.

matplotlib is imported inside the functions, and only its object API is used (``Figure`` + the
Agg canvas, never ``pyplot``).

Examples
--------
>>> fig, axes = new_figure(1, 2, width=4.0, height=2.0)
>>> len(axes)
2
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from ..names import BIARTICULAR, MUSCLES

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "WINDOW_PERCENT", "MUSCLE_LABELS", "CMAP", "STIFFNESS_LABEL", "GC_LABEL", "PANEL", "TITLE_Y", "Margins", "MARGINS",
    "new_figure", "units_of", "cycle_percent", "closed_cycle", "shade_window", "label_flexion_extension", "stiffness_norm",
    "stiffness_lines", "add_colorbar", "panel_title", "per_muscle_cycle_figure", "muscle_panels", "activation_sources",
    "is_published_pattern", "muscles_of", "biarticular_of", "muscle_label", "count_word",
]

#: The gait-cycle window (% GC) in which Luo et al. (2022, §3.2–3.6) describe the trends.
WINDOW_PERCENT: tuple[float, float] = (35.0, 65.0)

#: Display names of the muscles, in names.MUSCLES order.
MUSCLE_LABELS: Mapping[str, str] = MappingProxyType(
    {
        "iliopsoas": "Iliopsoas",
        "rectus_femoris": "Rectus femoris",
        "gluteus_maximus": "Gluteus maximus",
        "hamstrings": "Hamstrings",
    }
)

CMAP = "viridis"
STIFFNESS_LABEL = "EET stiffness J (N·m/rad)"
GC_LABEL = "Gait cycle (%)"
PANEL = "abcdefghijklmnopqrstuvwxyz"


# --------------------------------------------------------------------------- helpers


@dataclass(frozen=True)
class Margins:
    """Fixed margins of a figure and gaps between its panels, in inches.

    The figures are laid out with these (a plain grid of panels, ``Figure.subplots`` with
    ``gridspec_kw``) instead of matplotlib's constrained layout, which measures every text of
    the figure in an extra drawing pass and took about 40 % of a run's drawing time. The defaults
    hold 10-point tick and axis labels, a 12-point ``suptitle`` over 10-point panel titles;
    a figure with a colorbar leaves it the space ``Figure.colorbar`` takes from the panels.
    """

    left: float = 0.85
    right: float = 0.25
    bottom: float = 0.55
    top: float = 0.7
    wspace: float = 1.0
    hspace: float = 0.85

    def gridspec(self, nrows: int, ncols: int, width: float, height: float) -> dict[str, float]:
        """``gridspec_kw`` of ``Figure.subplots``: these margins as fractions of the figure.

        Examples
        --------
        >>> Margins(left=1.0, right=1.0, bottom=1.0, top=1.0, wspace=1.0).gridspec(1, 2, 5.0, 4.0)["wspace"]
        1.0
        """
        panel_w = (width - self.left - self.right - (ncols - 1) * self.wspace) / ncols
        panel_h = (height - self.bottom - self.top - (nrows - 1) * self.hspace) / nrows
        return {
            "left": self.left / width, "right": 1.0 - self.right / width,
            "bottom": self.bottom / height, "top": 1.0 - self.top / height,
            "wspace": self.wspace / panel_w, "hspace": self.hspace / panel_h,
        }


#: The margins of the figures (inches; see :class:`Margins`).
MARGINS = Margins()


def new_figure(nrows: int, ncols: int, *, width: float, height: float,
               margins: Margins = MARGINS) -> tuple["Figure", np.ndarray]:
    """A ``width`` × ``height`` inch figure on the Agg canvas with ``nrows`` × ``ncols``
    panels laid out with fixed ``margins``; the axes flattened in row order."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)  # the Agg canvas, explicitly: no pyplot, no global backend change
    grid = margins.gridspec(nrows, ncols, width, height)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False, gridspec_kw=grid)).ravel()
    return fig, axes


def units_of(da: "xr.DataArray", default: str) -> str:
    return str(da.attrs.get("units", default))


def cycle_percent(ds: "xr.Dataset") -> np.ndarray:
    return np.asarray(ds["cycle"].values, dtype=float)


def closed_cycle(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Close a periodic cycle: repeat sample 0 one period later (x in %, samples last)."""
    x_c = np.append(x, x[0] + 100.0)
    y_c = np.concatenate([y, y[..., :1]], axis=-1)
    return x_c, y_c


def shade_window(ax: "Axes") -> None:
    lo, hi = WINDOW_PERCENT
    ax.axvspan(lo, hi, color="0.9", zorder=0, lw=0, label=f"{lo:g}–{hi:g} % GC")
    ax.set_xlim(0.0, 100.0)
    ax.set_xlabel(GC_LABEL)


def label_flexion_extension(ax: "Axes") -> None:
    """Zero line and "flexion ↑ / extension ↓" labels on a flexion-positive moment axis."""
    ax.axhline(0.0, color="k", lw=0.6, zorder=1)
    ax.text(0.99, 0.97, "flexion ↑", transform=ax.transAxes, ha="right", va="top", fontsize=8)
    ax.text(0.99, 0.03, "extension ↓", transform=ax.transAxes, ha="right", va="bottom", fontsize=8)


def stiffness_norm(stiffness: np.ndarray) -> Any:
    from matplotlib.colors import Normalize

    lo, hi = float(np.min(stiffness)), float(np.max(stiffness))
    if hi <= lo:
        hi = lo + 1.0
    return Normalize(vmin=lo, vmax=hi)


def stiffness_lines(ax: "Axes", x: np.ndarray, y: np.ndarray, stiffness: np.ndarray, norm: Any) -> Any:
    """One line per stiffness (rows of ``y``, shape (K, N)), coloured by stiffness."""
    from matplotlib.collections import LineCollection

    xc, yc = closed_cycle(x, np.atleast_2d(y))
    segments = np.stack([np.broadcast_to(xc, yc.shape), yc], axis=-1)
    lc = LineCollection(segments, cmap=CMAP, norm=norm, linewidths=1.0)
    lc.set_array(np.asarray(stiffness, dtype=float))
    ax.add_collection(lc)
    ymin, ymax = float(np.nanmin(yc)), float(np.nanmax(yc))
    pad = 0.05 * (ymax - ymin) if ymax > ymin else 1.0
    ax.set_ylim(ymin - pad, ymax + pad)
    return lc


def add_colorbar(fig: "Figure", axes: Any, norm: Any) -> Any:
    from matplotlib.cm import ScalarMappable

    sm = ScalarMappable(norm=norm, cmap=CMAP)
    return fig.colorbar(sm, ax=list(np.ravel(axes)), label=STIFFNESS_LABEL, shrink=0.9)


#: Height of the panel titles in axes coordinates: just above the frame. Given explicitly, so
#: that matplotlib does not measure the x axis of every panel at each drawing to find out
#: whether tick labels on top push the title up (no panel has any; 20 % of the drawing time).
TITLE_Y = 1.0


def panel_title(ax: "Axes", letter: str, text: str) -> None:
    ax.set_title(f"({letter}) {text}", loc="left", fontsize=10, y=TITLE_Y)


def per_muscle_cycle_figure(
    sweep: "xr.Dataset",
    variable: str,
    ylabel: str,
    suptitle: str,
    *,
    moment: bool = False,
    muscles: tuple[str, ...] | None = None,
) -> "Figure":
    """One panel per muscle (two columns; default: the muscles of ``sweep``), one line per
    stiffness of ``sweep[variable]`` over the gait cycle, one colorbar."""
    da = sweep[variable]
    muscles = muscles_of(sweep) if muscles is None else tuple(muscles)
    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    x = cycle_percent(sweep)
    norm = stiffness_norm(stiffness)
    fig, axes = muscle_panels(len(muscles))
    for k, (ax, muscle) in enumerate(zip(axes, muscles)):
        y = np.asarray(da.sel(muscle=muscle).transpose("stiffness", "cycle").values, dtype=float)
        shade_window(ax)
        stiffness_lines(ax, x, y, stiffness, norm)
        if moment:
            label_flexion_extension(ax)
        panel_title(ax, PANEL[k], muscle_label(muscle))
        ax.set_ylabel(ylabel)
    add_colorbar(fig, axes, norm)
    fig.suptitle(suptitle)
    return fig


# --------------------------------------------------------------------------- test activations


def muscle_panels(n: int) -> tuple["Figure", np.ndarray]:
    """A figure with ``n`` panels in two columns (10 in × 3.5 in per row; 2 × 2 for four
    muscles); the unused last panel of an odd ``n`` is hidden."""
    rows = max(1, -(-n // 2))
    fig, axes = new_figure(rows, 2, width=10.0, height=3.5 * rows)
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n] if n else axes


def activation_sources(timeseries: "xr.Dataset") -> dict[str, str]:
    """Where each muscle's test activation comes from (e.g. "measured: …", "published timing
    pattern: …"), read from ``test_activation.attrs["source"]`` (a mapping by muscle, a JSON
    text of one, or one string for all) or a ``source`` coordinate along ``muscle``."""
    import json

    da = timeseries["test_activation"]
    muscles = [str(m) for m in da["muscle"].values]
    if "source" in da.coords and da.coords["source"].dims == ("muscle",):
        return {m: str(s) for m, s in zip(muscles, da.coords["source"].values)}
    src = da.attrs.get("source", "")
    if isinstance(src, str):
        try:
            parsed = json.loads(src)
        except ValueError:
            parsed = src
        src = parsed
    if isinstance(src, Mapping):
        return {m: str(src.get(m, "")) for m in muscles}
    return {m: str(src) for m in muscles}


def is_published_pattern(source: str) -> bool:
    return "published" in source.lower() or "pattern" in source.lower()


def muscles_of(ds: "xr.Dataset") -> tuple[str, ...]:
    """The muscles of a result Dataset, in its ``muscle`` order (default: names.MUSCLES).

    Examples
    --------
    >>> import xarray as xr
    >>> muscles_of(xr.Dataset(coords={"muscle": ["a", "b"]}))
    ('a', 'b')
    """
    if "muscle" in ds.coords:
        return tuple(str(m) for m in ds["muscle"].values)
    return tuple(MUSCLES)


def biarticular_of(ds: "xr.Dataset") -> tuple[str, ...]:
    """The muscles of ``ds`` that cross the knee: its ``crosses_knee`` coordinate on ``muscle``
    when it has one, else the default set's biarticular muscles (names.BIARTICULAR)."""
    muscles = muscles_of(ds)
    if "crosses_knee" in ds.coords:
        return tuple(m for m, k in zip(muscles, np.asarray(ds["crosses_knee"].values, dtype=bool)) if k)
    return tuple(m for m in muscles if m in BIARTICULAR)


def muscle_label(muscle: str) -> str:
    """Display name of a muscle (:data:`MUSCLE_LABELS`, else the name with spaces).

    Examples
    --------
    >>> muscle_label("rectus_femoris"), muscle_label("vastus_lateralis")
    ('Rectus femoris', 'Vastus lateralis')
    """
    return MUSCLE_LABELS.get(muscle, muscle.replace("_", " ").capitalize())


def count_word(n: int) -> str:
    """``"four"`` for 4 (numbers up to ten in words, as in the figure titles), else digits."""
    words = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
    return words[n] if 0 <= n < len(words) else str(n)
