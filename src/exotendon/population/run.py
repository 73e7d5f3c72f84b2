"""The population run: the Zarr store's template and :func:`run_population` (draw, calibrate and
map every subject on dask; docs/population.md)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

import numpy as np
import xarray as xr

from ..calibration import ModelSettings
from ..cluster import ClusterSettings, run_blocks
from .settings import PopulationSettings
from .sources import gait_templates
from .subjects import ERROR_WIDTH, SCALARS, draw_subjects, evaluate_subjects

__all__ = ["population_template", "run_population"]


def population_template(settings: PopulationSettings, specs: list, template_names: list[str],
                        muscles: tuple[str, ...] = ()) -> xr.Dataset:
    """The empty population Dataset (the Zarr store's layout): inputs filled, results NaN."""
    n = len(specs)
    grid = settings.stiffness_grid()
    theta_deg = settings.engagement_angle_grid_deg()
    data: dict[str, Any] = {name: ("subject", np.full(n, np.nan)) for name in SCALARS}
    data["energy"] = (("subject", "engagement_angle", "stiffness"), np.full((n, theta_deg.size, grid.size), np.nan),
                      {"units": "J", "long_name": "total metabolic energy per cycle (seed rule)"})
    data["error"] = ("subject", np.full(n, "", dtype=f"<U{ERROR_WIDTH}"))
    coords = {
        "subject": np.arange(n),
        "stiffness": ("stiffness", grid, {"units": "N·m/rad"}),
        "engagement_angle": ("engagement_angle", np.deg2rad(theta_deg), {"units": "rad"}),
        "engagement_angle_deg": ("engagement_angle", theta_deg, {"units": "deg"}),
        "height": ("subject", [s.height for s in specs], {"units": "m"}),
        "mass": ("subject", [s.mass for s in specs], {"units": "kg"}),
        "gait_template": ("subject", [template_names[s.template] for s in specs]),
    }
    if muscles:
        coords["muscle"] = list(muscles)
        for key in ("strength", "l0", "slack"):
            coords[f"{key}_factor"] = (("subject", "muscle"), [getattr(s, key) for s in specs], {"units": "1"})
    ds = xr.Dataset(data, coords=coords)
    units = {"optimal_stiffness": "N·m/rad", "saving_at_optimum": "%", "energy_at_zero": "J", "joint_r2": "1",
             "calibration_time": "s"}
    for name, unit in units.items():
        ds[name].attrs["units"] = unit
    return ds


def run_population(settings: PopulationSettings | None = None, *, store: str | Path,
                   cluster: ClusterSettings | None = None, model: ModelSettings | None = None,
                   progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Draw, calibrate and map a virtual population on dask, streamed to the Zarr ``store``.

    Parameters
    ----------
    settings : PopulationSettings, optional
    store : path
        Zarr store; an interrupted run's store is resumed (same settings), a store of other
        settings is refused (:class:`exotendon.cluster.StoreMismatchError`).
    cluster : ClusterSettings, optional
        Where the subjects are evaluated (default: a LocalCluster on every core).
    model : ModelSettings, optional
        The model of every calibration.
    progress : callable, optional
        ``progress(subjects_done, subjects_total)``.

    Returns
    -------
    xarray.Dataset
        Dim ``subject``: inputs (``height``, ``mass``, ``gait_template``, per-muscle factors),
        ``optimal_stiffness`` J* [N·m/rad] and ``saving_at_optimum`` [%] at θe = 0,
        ``energy_at_zero`` [J], ``joint_r2``, ``calibration_time`` [s], ``energy`` (subject,
        engagement_angle, stiffness) [J] and ``error``.
    """
    settings = PopulationSettings() if settings is None else settings
    model = ModelSettings() if model is None else model
    templates = gait_templates(settings.data_folder)
    specs = draw_subjects(settings, len(templates))
    from ..names import MUSCLES

    template = population_template(settings, specs, [t.name for t in templates], MUSCLES)
    template.attrs.update({"study": "population", "redistribution": "seed",
                           "settings": json.dumps({k: str(v) for k, v in settings.__dict__.items()}),
                           "gait_templates": json.dumps([t.name for t in templates])})
    fingerprint = {"settings": {k: str(v) for k, v in settings.__dict__.items()}, "model": str(model),
                   "templates": [t.name for t in templates]}
    return run_blocks(store, template, specs, evaluate_subjects, args=(templates, settings, model), block_size=1,
                      settings=cluster, fingerprint=fingerprint, progress=progress)
