"""Figures of a virtual population: distributions of J* and of the saving, the probability
that a stiffness saves energy, the expected saving and the robust-design map (docs/population.md).

Examples
--------
>>> import numpy as np, xarray as xr
>>> rng = np.random.default_rng(0)
>>> j = np.arange(0.0, 101.0, 10.0)
>>> e = 100.0 - 5.0 * np.sin(np.pi * j / 100.0)[None, None, :] * rng.uniform(0.5, 1.5, (6, 1, 1))
>>> ds = xr.Dataset({"energy": (("subject", "engagement_angle", "stiffness"), e), "error": ("subject", [""] * 6),
...                  "optimal_stiffness": ("subject", np.full(6, 50.0)),
...                  "saving_at_optimum": ("subject", np.full(6, 5.0))},
...                 coords={"stiffness": j, "engagement_angle": [0.0]})
>>> len(figure_population(ds).axes)
4
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .aggregate import expected_saving_optimum, robust_design, saving_probability, savings

__all__ = ["figure_population"]


def figure_population(ds: Any, quantile: float | None = None) -> Any:
    """Four panels: histograms of J* and of the saving at J*; probability of saving and mean
    saving (with its 10–90 % band) against J at θe = 0; the mean-saving map over (θe, J) with
    the robust design (a fifth panel when the map has more than one θe)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    s = savings(ds)
    theta = np.asarray(s["engagement_angle"].values, dtype=float)
    t0 = int(np.argmin(np.abs(theta)))
    grid = np.asarray(s["stiffness"].values, dtype=float)
    ok = np.asarray(ds["error"].values) == ""
    panels = 4 + (1 if theta.size > 1 else 0)
    fig = Figure(figsize=(4.0 * panels, 3.6), constrained_layout=True)
    FigureCanvasAgg(fig)  # no pyplot: the figure is freed with its last reference
    axes = fig.subplots(1, panels)
    j = np.asarray(ds["optimal_stiffness"].values, dtype=float)[ok]
    axes[0].hist(j[np.isfinite(j)], bins=20, color="tab:blue")
    axes[0].set_xlabel("J* at θe = 0 (N·m/rad)")
    axes[0].set_ylabel("subjects")
    saving = np.asarray(ds["saving_at_optimum"].values, dtype=float)[ok]
    axes[1].hist(saving[np.isfinite(saving)], bins=20, color="tab:green")
    axes[1].set_xlabel("saving at J* (%)")
    p = saving_probability(ds)
    axes[2].plot(grid, p.values, color="tab:purple")
    axes[2].set_ylim(-0.02, 1.02)
    axes[2].set_xlabel("J (N·m/rad), θe = 0")
    axes[2].set_ylabel("P(the stiffness saves energy)")
    at0 = np.asarray(s.isel(engagement_angle=t0).values, dtype=float)
    axes[3].fill_between(grid, np.quantile(at0, 0.1, axis=0), np.quantile(at0, 0.9, axis=0), alpha=0.3,
                         color="tab:orange", label="10–90 % of subjects")
    axes[3].plot(grid, at0.mean(axis=0), color="tab:orange", label="mean")
    best = expected_saving_optimum(ds, resamples=200)
    axes[3].axvline(best["stiffness"], color="k", lw=0.8)
    axes[3].axvspan(best["stiffness_low"], best["stiffness_high"], color="k", alpha=0.1,
                    label=f"best mean: {best['stiffness']:.0f} N·m/rad (95 % CI)")
    axes[3].axhline(0.0, color="k", lw=0.5)
    top = max(float(np.quantile(at0, 0.9, axis=0).max()), 1.0)
    axes[3].set_ylim(-3.0 * top, 1.5 * top)  # the favourable range; the stiff end falls far below
    axes[3].set_xlabel("J (N·m/rad), θe = 0")
    axes[3].set_ylabel("saving (%)")
    axes[3].legend(fontsize=7)
    if theta.size > 1:
        design = robust_design(ds, quantile, resamples=200)
        values = np.asarray(s.values, dtype=float)
        obj = values.mean(axis=0) if quantile is None else np.quantile(values, quantile, axis=0)
        im = axes[4].pcolormesh(grid, np.degrees(theta), obj, shading="nearest", cmap="RdBu")
        vmax = max(float(np.nanmax(obj)), 0.5)
        im.set_clim(-vmax, vmax)  # colours resolve the saving; costs beyond −vmax saturate
        axes[4].plot(design.stiffness, math.degrees(design.engagement_angle), "k*", ms=12)
        axes[4].set_xlabel("J (N·m/rad)")
        axes[4].set_ylabel("θe (deg)")
        axes[4].set_title(f"{design.objective} saving; design risk {100 * design.risk:.0f} %", fontsize=8)
        fig.colorbar(im, ax=axes[4], label="saving (%)")
    fig.suptitle(f"Virtual population: {int(ok.sum())} subjects (seed redistribution)", fontsize=9)
    return fig
