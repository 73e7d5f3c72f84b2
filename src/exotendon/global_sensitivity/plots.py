"""Figure of a global sensitivity run: first- and total-order Sobol indices with their bootstrap
intervals (docs/population.md).

Examples
--------
>>> import numpy as np, xarray as xr
>>> ds = xr.Dataset({k: (("output", "input"), np.full((2, 3), 0.2)) for k in ("S1", "S1_conf", "ST", "ST_conf")},
...                 coords={"output": ["optimal_stiffness", "saving_at_optimum"], "input": ["a", "b", "c"]})
>>> len(figure_sensitivity(ds).axes)
2
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["figure_sensitivity", "OUTPUT_LABELS"]

#: Axis titles of the outputs.
OUTPUT_LABELS = {"optimal_stiffness": "optimal stiffness J*", "saving_at_optimum": "saving at J* (%)"}


def figure_sensitivity(ds: Any, outputs: tuple[str, ...] = ("optimal_stiffness", "saving_at_optimum")) -> Any:
    """Bars of S1 and ST (± their interval half-widths) per input, one panel per output; and,
    when the Dataset has per-muscle outputs (``energy_change_<muscle>``), a panel of their ST."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = [str(v) for v in ds["input"].values]
    muscle_outputs = [str(o) for o in ds["output"].values if str(o).startswith("energy_change_")]
    panels = len(outputs) + (1 if muscle_outputs else 0)
    fig = Figure(figsize=(10, 3.2 * panels), constrained_layout=True)
    FigureCanvasAgg(fig)  # no pyplot: the figure is freed with its last reference
    axes = fig.subplots(panels, 1)
    axes = np.atleast_1d(axes)
    x = np.arange(len(names))
    for ax, out in zip(axes, outputs):
        sel = ds.sel(output=out)
        ax.bar(x - 0.2, sel["S1"].values, 0.4, yerr=sel["S1_conf"].values, label="first order S1", capsize=2)
        ax.bar(x + 0.2, sel["ST"].values, 0.4, yerr=sel["ST_conf"].values, label="total order ST", capsize=2)
        ax.set_title(f"Sobol indices of {OUTPUT_LABELS.get(out, out)}")
        ax.set_xticks(x, names, rotation=60, ha="right", fontsize=7)
        ax.set_ylabel("index (1)")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.legend(fontsize=7)
    if muscle_outputs:
        ax = axes[-1]
        st = np.array([ds.sel(output=o)["ST"].values for o in muscle_outputs])
        im = ax.imshow(st, aspect="auto", cmap="viridis", vmin=0.0, vmax=max(1.0, float(np.nanmax(st))))
        ax.set_yticks(range(len(muscle_outputs)), [o.removeprefix("energy_change_") for o in muscle_outputs], fontsize=7)
        ax.set_xticks(x, names, rotation=60, ha="right", fontsize=7)
        ax.set_title("total-order index of each muscle's energy change at the fixed stiffness")
        fig.colorbar(im, ax=ax, label="ST (1)")
    n = ds.attrs.get("base_samples")
    if n is not None:
        fig.suptitle(f"Global sensitivity (Saltelli design, N = {n} base samples; seed redistribution)", fontsize=9)
    return fig
