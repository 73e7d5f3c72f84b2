"""The design-map figure (stiffness × engagement angle) of :func:`exotendon.design.design_map`.

Examples
--------
>>> from exotendon.plots.design_map import figure_design_map
>>> # figure_design_map(design_ds).savefig("design_map.png")
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ._axes import CMAP, MARGINS, STIFFNESS_LABEL, new_figure, panel_title, units_of

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["figure_design_map"]


def figure_design_map(design: "xr.Dataset") -> "Figure":
    """Design map of :func:`exotendon.design.design_map`: stiffness J × engagement angle θe.

    (a) Change of total metabolic energy vs J = 0 (%; blue = saving, red = cost; the colour
    scale is capped at five times the largest saving, or at the 90th percentile when no spring
    saves energy; higher costs share the top colour), with
    contours of the fraction of infeasible samples, the per-θe optimum stiffness (black line)
    and the map's optimum (J*, θe*) (star). (b) Along that curve: the optimal stiffness and its
    metabolic change vs θe. (c) Peak elastic energy stored by the spring per cycle (J), with
    contours of the peak assistance moment (N·m).
    """
    from matplotlib.colors import TwoSlopeNorm

    j = np.asarray(design["stiffness"].values, dtype=float)
    theta = np.rad2deg(np.asarray(design["engagement_angle"].values, dtype=float))
    change = np.asarray(design["metabolic_change_percent"].values, dtype=float)
    # wide gaps: (a)'s colorbar, then (b)'s right-hand axis, sit between the panels
    fig, axes = new_figure(1, 3, width=17.0, height=5.2, margins=replace(MARGINS, wspace=1.6))
    ax = axes[0]
    if j.size < 2 or theta.size < 2:
        raise ValueError(
            f"design map has {theta.size} engagement angles × {j.size} stiffnesses; expected at least 2 × 2"
        )
    low = float(np.nanmin(change))
    if low < 0.0:  # savings exist: diverging scale centred at 0, costs capped at 5 × the best saving
        high = max(min(float(np.nanmax(change)), 5.0 * abs(low)), 1e-3)
        levels = np.concatenate([np.linspace(low, 0.0, 9), np.linspace(0.0, high, 9)[1:]])
        cs = ax.contourf(j, theta, np.clip(change, low, high), levels=levels, cmap="RdBu_r",
                         norm=TwoSlopeNorm(vmin=low, vcenter=0.0, vmax=high))
    else:  # every spring costs energy: sequential scale of the cost up to its 90th percentile
        high = max(float(np.nanpercentile(change, 90.0)), 1e-3)
        low = 0.0
        cs = ax.contourf(j, theta, np.clip(change, low, high), levels=np.linspace(0.0, high, 13), cmap="Reds")
    fig.colorbar(cs, ax=ax, label=f"Metabolic change vs J = 0 ({units_of(design['metabolic_change_percent'], '%')})"
                 + (f"; ≥ {high:.3g} shown as {high:.3g}" if np.nanmax(change) > high else ""))
    if "infeasible_fraction" in design:
        frac = np.asarray(design["infeasible_fraction"].values, dtype=float)
        if np.nanmax(frac) > 0.0:
            lines = ax.contour(j, theta, frac, levels=[0.1, 0.25, 0.5], colors="k", linewidths=0.7,
                               linestyles=["dotted", "dashed", "solid"])
            ax.clabel(lines, fmt=lambda v: f"{100 * v:.0f} % infeasible", fontsize=7)
    if "optimal_stiffness" in design:
        ax.plot(design["optimal_stiffness"].values, theta, color="k", lw=1.2, marker=".", ms=4,
                label="optimal J at each θe")
    if "optimum_stiffness" in design:
        j_star = float(design["optimum_stiffness"])
        t_star = float(design["optimum_engagement_angle"])
        c_star = float(design["optimum_change_percent"])
        if np.isfinite(t_star):
            ax.plot([j_star], [np.rad2deg(t_star)], marker="*", ms=15, color="gold", mec="k", ls="none", clip_on=False,
                    zorder=5,
                    label=f"optimum J* = {j_star:.4g} N·m/rad, θe* = {np.rad2deg(t_star):.3g}° ({c_star:+.2f} %)")
        else:
            ax.plot([], [], ls="none", label="optimum: J* = 0 (no spring lowers the energy)")
    ax.set_xlabel(STIFFNESS_LABEL)
    ax.set_ylabel("Engagement angle θe (°; spring engaged for hip angle < θe)")
    ax.legend(fontsize=7, loc="lower right")
    panel_title(ax, "a", f"Metabolic energy ({design.attrs.get('redistribution', '?')} redistribution)")

    ax = axes[1]
    if "optimal_stiffness" in design and "optimal_change_percent" in design:
        ax.plot(theta, design["optimal_change_percent"].values, color="C0", marker=".",
                label="metabolic change at the optimal J")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(f"Metabolic change vs J = 0 ({units_of(design['optimal_change_percent'], '%')})", color="C0")
        twin = ax.twinx()
        twin.plot(theta, design["optimal_stiffness"].values, color="C1", marker=".", label="optimal J")
        twin.set_ylabel(f"Optimal stiffness J ({units_of(design['optimal_stiffness'], 'N·m/rad')})", color="C1")
        twin.set_ylim(bottom=0.0)
    ax.set_xlabel("Engagement angle θe (°)")
    panel_title(ax, "b", "Optimum at each engagement angle")

    ax = axes[2]
    energy = np.asarray(design["peak_spring_energy"].values, dtype=float)
    cs = ax.contourf(j, theta, energy, levels=12, cmap=CMAP)
    fig.colorbar(cs, ax=ax, label=f"Peak spring energy per cycle ({units_of(design['peak_spring_energy'], 'J')})")
    moment = np.asarray(design["peak_assistance_moment"].values, dtype=float)
    if np.nanmax(moment) > 0.0:
        from matplotlib.ticker import MaxNLocator

        levels_m = [v for v in MaxNLocator(6).tick_values(0.0, float(np.nanmax(moment))) if 0.0 < v < np.nanmax(moment)]
        lines = ax.contour(j, theta, moment, levels=levels_m, colors="w", linewidths=0.8)
        ax.clabel(lines, fmt=lambda v: f"{v:.0f} N·m", fontsize=7)
    ax.set_xlabel(STIFFNESS_LABEL)
    ax.set_ylabel("Engagement angle θe (°)")
    panel_title(ax, "c", "Spring: peak stored energy (colour), peak moment (lines)")
    fig.suptitle("EET design map: stiffness × engagement angle")
    return fig


__all__ += ["figure_design_map"]
