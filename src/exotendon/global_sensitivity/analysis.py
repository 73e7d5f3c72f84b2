"""The global sensitivity analysis: the Saltelli sample, the run on dask streamed to Zarr, and the
Sobol indices (the package docstring, :mod:`exotendon.global_sensitivity`, describes the method)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Callable

import numpy as np
import xarray as xr

from ..cluster import ClusterSettings, run_blocks
from ..errors import ParameterError
from ..population.energy_map import energy_map
from .evaluate import ERROR_WIDTH, OUTPUTS, evaluate_rows
from .inputs import SensitivityInput, default_inputs, problem, to_values
from .settings import SensitivitySettings

__all__ = ["sample_inputs", "sobol_indices", "run_sensitivity", "top_inputs"]


def sample_inputs(settings: SensitivitySettings, inputs: tuple[SensitivityInput, ...] | None = None) -> np.ndarray:
    """The Saltelli sample in the sampled space, (N (D + 2), D) (SALib, scrambled, seeded)."""
    from SALib.sample import sobol

    inputs = default_inputs() if inputs is None else inputs
    return np.asarray(sobol.sample(problem(inputs), settings.base_samples, calc_second_order=False,
                                   scramble=True, seed=settings.seed), dtype=float)


def sobol_indices(y: Any, inputs: tuple[SensitivityInput, ...], settings: SensitivitySettings) -> dict[str, np.ndarray]:
    """First- and total-order indices with bootstrap intervals of one output ``y`` (N (D + 2),).

    Returns ``{"S1", "S1_conf", "ST", "ST_conf"}`` (D,) each; ``*_conf`` is the half-width of the
    ``settings.confidence`` interval (SALib's bootstrap).
    """
    from SALib.analyze import sobol

    y = np.asarray(y, dtype=float)
    if not np.all(np.isfinite(y)):
        raise ParameterError("an output has NaN samples; expected every sample evaluated")
    if np.ptp(y) == 0.0:
        zero = np.zeros(len(inputs))
        return {"S1": zero, "S1_conf": zero, "ST": zero, "ST_conf": zero}
    r = sobol.analyze(problem(inputs), y, calc_second_order=False, num_resamples=settings.resamples,
                      conf_level=settings.confidence, seed=settings.seed)
    return {k: np.asarray(r[k], dtype=float) for k in ("S1", "S1_conf", "ST", "ST_conf")}


def _digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _template(n: int, muscles: list[str]) -> xr.Dataset:
    data = {k: ("sample", np.full(n, np.nan)) for k in OUTPUTS}
    data["muscle_energy_change"] = (("sample", "muscle"), np.full((n, len(muscles)), np.nan))
    data["error"] = ("sample", np.full(n, "", dtype=f"<U{ERROR_WIDTH}"))
    return xr.Dataset(data, coords={"sample": np.arange(n), "muscle": muscles})


def run_sensitivity(calibration: Any, settings: SensitivitySettings | None = None, *, store: str | Path,
                    cluster: ClusterSettings | None = None,
                    progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
    """Sobol indices of the default outputs over the default inputs for ``calibration``.

    Parameters
    ----------
    calibration : Calibration
        The nominal calibrated model (subject anatomy: a path-model geometry).
    settings : SensitivitySettings, optional
    store : path
        Zarr store of the per-sample results (resumed when it exists for the same run).
    cluster : ClusterSettings, optional
        Where to evaluate (default: a LocalCluster on every core).
    progress : callable, optional
        ``progress(samples_done, samples_total)``.

    Returns
    -------
    xarray.Dataset
        Dims ``sample`` (N (D + 2)), ``input`` (D), ``output`` (J*, saving, one per muscle),
        ``muscle``. Per sample: the input values ``x`` (sample, input) and the outputs of
        :func:`~exotendon.global_sensitivity.evaluate.evaluate_rows`; per output and input:
        ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` and ``consistent`` (S1 − S1_conf ≤ ST + ST_conf).
        Attrs: settings, nominal J* and saving, ``fixed_stiffness``, ``n_failed``.
    """
    settings = SensitivitySettings() if settings is None else settings
    names = list(calibration.muscles.names)
    inputs = default_inputs(tuple(names))
    x = sample_inputs(settings, inputs)
    values = to_values(inputs, x)
    grid = settings.stiffness_grid()
    nominal_map = energy_map(calibration, grid, [0.0])
    j_nominal = float(nominal_map.optimum_stiffness[0])
    j_fix = round(j_nominal, 3) if settings.fixed_stiffness < 0 else float(settings.fixed_stiffness)
    grid = np.unique(np.concatenate([grid, [j_fix]]))
    nominal = calibration.to_dict()
    fingerprint = {"settings": settings.__dict__, "inputs": [i.__dict__ for i in inputs],
                   "calibration": _digest(nominal), "grid": grid.tolist(), "fixed_stiffness": j_fix}
    ds = run_blocks(store, _template(len(values), names), [row for row in values], evaluate_rows,
                    args=(nominal, inputs, grid, j_fix), block_size=settings.block_size, settings=cluster,
                    fingerprint=fingerprint, progress=progress)
    failed = ds["error"].values != ""
    outputs = {"optimal_stiffness": ds["optimal_stiffness"].values, "saving_at_optimum": ds["saving_at_optimum"].values}
    for j, m in enumerate(names):
        outputs[f"energy_change_{m}"] = ds["muscle_energy_change"].values[:, j]
    indices = {k: np.empty((len(outputs), len(inputs))) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    for o, y in enumerate(outputs.values()):
        y = np.where(failed, np.nanmedian(y) if np.isfinite(y).any() else 0.0, y)  # documented imputation
        for k, v in sobol_indices(y, inputs, settings).items():
            indices[k][o] = v
    do = ("output", "input")
    ds = ds.assign_coords(input=[i.name for i in inputs], output=list(outputs))
    ds["x"] = xr.Variable(("sample", "input"), values, {"long_name": "input values (units of input_unit)"})
    ds = ds.assign_coords(input_unit=("input", [i.unit for i in inputs]),
                          input_low=("input", [i.low for i in inputs]), input_high=("input", [i.high for i in inputs]),
                          input_source=("input", [i.source for i in inputs]))
    for k, v in indices.items():
        ds[k] = xr.Variable(do, v, {"units": "1", "long_name": {"S1": "first-order Sobol index",
                                                                  "ST": "total-order Sobol index"}.get(k, f"{k}: half-width "
                                                                  f"of the {settings.confidence:g} bootstrap interval")})
    ds["consistent"] = xr.Variable(do, indices["S1"] - indices["S1_conf"] <= indices["ST"] + indices["ST_conf"],
                                   {"long_name": "S1 ≤ ST within the intervals"})
    ds.attrs.update({"study": "global_sensitivity", "base_samples": settings.base_samples, "seed": settings.seed,
                     "resamples": settings.resamples, "confidence": settings.confidence,
                     "nominal_optimal_stiffness": j_nominal,
                     "nominal_saving_percent": float(nominal_map.optimum_saving_percent[0]),
                     "fixed_stiffness": j_fix, "n_failed": int(failed.sum()), "redistribution": "seed",
                     "stiffness_grid": json.dumps(grid.tolist())})
    return ds


def top_inputs(ds: xr.Dataset, output: str = "optimal_stiffness", n: int = 3) -> list[dict[str, float]]:
    """The ``n`` inputs of largest total-order index for ``output``, with their indices.

    Examples
    --------
    >>> ds = xr.Dataset({k: (("output", "input"), [[0.1, 0.5, 0.2]]) for k in ("S1", "S1_conf", "ST", "ST_conf")},
    ...                 coords={"output": ["optimal_stiffness"], "input": ["a", "b", "c"]})
    >>> [r["input"] for r in top_inputs(ds, n=2)]
    ['b', 'c']
    """
    sel = ds.sel(output=output)
    order = np.argsort(-np.asarray(sel["ST"].values, dtype=float))[:n]
    return [{"input": str(sel["input"].values[i]), **{k: float(sel[k].values[i]) for k in ("S1", "S1_conf", "ST",
                                                                                             "ST_conf")}}
            for i in order]
