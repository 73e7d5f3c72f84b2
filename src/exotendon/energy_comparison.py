"""The stiffness sweep's energy under every metabolic model, side by side (docs/energy.md).

The sweep (:func:`exotendon.stiffness_sweep.sweep`) computes its metabolic power with the
paper's model (``luo2022``, eqs. 12–14) inside its kernel. The other models of
:data:`exotendon.energy.METABOLIC_MODELS` need only the fibre state the sweep Dataset already
holds — ``activation``, ``fiber_length``, ``fiber_velocity`` — plus the muscle parameters and the
curve set (``attrs["curves"]``) for f_L, f_V and f_PE. So they are evaluated here on the same
muscle states: the answer differs by the energy model alone.

* :func:`sweep_metabolic_power`: one model's power ``(stiffness, muscle, cycle)`` [W] by term;
* :func:`compare_metabolic_models`: per model, the energy per cycle, its change vs J = 0 and the
  optimum J* (grid minimum refined by the parabola through its neighbours, the same rule for
  every model, :func:`exotendon.numerics.optimal_stiffness`);
* :func:`with_metabolic_comparison`: the sweep with those variables added (dimension
  ``metabolic_model``) and, when another model is selected (``[model] metabolic``), its
  energies as the sweep's headline ``metabolic_power`` … ``optimal_stiffness``;
* :func:`metabolic_models_summary`: the summary.json block ``metabolic_models``.

The sweep has no neural excitation (it is an inverse analysis): u = a, as OpenSim users get
when they feed static-optimization activations to the probes as controls.

Examples
--------
>>> import numpy as np, xarray as xr
>>> from exotendon.parameters import luo2022_subject
>>> m = luo2022_subject().arrays()
>>> k, n = 2, 8
>>> l0 = m.optimal_fiber_length[None, :, None]
>>> ds = xr.Dataset({"activation": (("stiffness", "muscle", "cycle"), np.full((k, 4, n), 0.3)),
...                  "fiber_length": (("stiffness", "muscle", "cycle"), np.broadcast_to(l0, (k, 4, n)).copy()),
...                  "fiber_velocity": (("stiffness", "muscle", "cycle"), np.zeros((k, 4, n)))},
...                 coords={"stiffness": [0.0, 100.0], "muscle": list(m.names),
...                         "time": ("cycle", np.linspace(0, 1, n, endpoint=False))},
...                 attrs={"curves": "luo2022", "stride_time": 1.0})
>>> c = compare_metabolic_models(ds, m)
>>> c["total_metabolic_energy_by_model"].dims, c["metabolic_model"].values.tolist()
(('metabolic_model', 'stiffness'), ['luo2022', 'umberger2010', 'bhargava2004'])
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from .curves import get_curve_set
from .energy import DEFAULT_METABOLIC_MODEL, METABOLIC_MODEL_NAMES, MetabolicInputs, MetabolicPower, get_metabolic_model
from .errors import ParameterError
from .numerics import cycle_integral, optimal_stiffness

__all__ = [
    "sweep_metabolic_power",
    "compare_metabolic_models",
    "with_metabolic_comparison",
    "metabolic_models_summary",
    "COMPARISON_VARIABLES",
    "REFINE_POINTS",
    "REFINE_RTOL",
    "study_comparison",
]

#: Stiffnesses of the fine grid of the optimum search (:func:`compare_metabolic_models`).
REFINE_POINTS = 41
#: The fine sweep must reproduce the sweep's energy at the bracket ends to this relative
#: tolerance (same states; the compliant fixed point converges to a force tolerance).
REFINE_RTOL = 1e-4
#: Variables :func:`compare_metabolic_models` returns (and :func:`with_metabolic_comparison` adds).
COMPARISON_VARIABLES = (
    "metabolic_energy_by_model", "total_metabolic_energy_by_model", "metabolic_change_percent_by_model",
    "optimal_stiffness_by_model", "optimal_metabolic_energy_by_model", "optimal_change_percent_by_model",
    "metabolic_energy_at_zero_by_model",
)


def _arrays(muscles: Any) -> Any:
    return muscles.arrays() if callable(getattr(muscles, "arrays", None)) else muscles


def _stride_time(sweep: xr.Dataset) -> float:
    if "stride_time" in sweep.attrs:
        return float(sweep.attrs["stride_time"])
    t = np.asarray(sweep["time"].values, dtype=float)
    return float(t[-1] - t[0] + (t[1] - t[0]))


def sweep_metabolic_power(sweep: xr.Dataset, muscles: Any, model: Any = DEFAULT_METABOLIC_MODEL) -> MetabolicPower:
    """Metabolic power [W] by term of ``model`` on the sweep's fibre states, ``(stiffness, muscle, cycle)``.

    Parameters
    ----------
    sweep : xarray.Dataset
        A sweep result (``activation``, ``fiber_length`` [m], ``fiber_velocity`` [m/s,
        lengthening +], ``attrs["curves"]``).
    muscles : MuscleSet or MuscleArrays
        The calibrated muscles (``calibration.muscles``), in the sweep's muscle order.
    model : str or MetabolicModel
        A name of :data:`exotendon.energy.METABOLIC_MODELS` or a model object.

    Returns
    -------
    exotendon.energy.MetabolicPower
    """
    arrays = _arrays(muscles)
    names = tuple(str(m) for m in sweep["muscle"].values)
    if tuple(arrays.names) != names:
        raise ParameterError(f"muscles are {tuple(arrays.names)}; the sweep's are {names}")
    curves = get_curve_set(str(sweep.attrs.get("curves", "luo2022")))
    dims = ("stiffness", "muscle", "cycle")
    a, lm, vm = (np.asarray(sweep[v].transpose(*dims).values, dtype=float)
                 for v in ("activation", "fiber_length", "fiber_velocity"))
    l0 = np.asarray(arrays.optimal_fiber_length, dtype=float)[:, None]
    vmax = np.asarray(arrays.max_fiber_velocity, dtype=float)[:, None]
    inputs = MetabolicInputs.from_fiber(
        activation=a, fiber_length=lm, fiber_velocity=vm, active_force_length=curves.active_force_length(lm / l0),
        force_velocity=curves.force_velocity(-vm / vmax), muscles=arrays,
        passive_force_length=curves.passive_force_length(lm / l0))
    return get_metabolic_model(model).power(inputs)


def _model_totals(sweep: xr.Dataset, muscles: Any, models: Sequence[str]) -> np.ndarray:
    """Energy per cycle (model, stiffness, muscle) [J]."""
    period = _stride_time(sweep)
    return np.stack([cycle_integral(sweep_metabolic_power(sweep, muscles, m).total, period) for m in models])


def compare_metabolic_models(sweep: xr.Dataset, muscles: Any,
                             models: Sequence[str] = METABOLIC_MODEL_NAMES, *,
                             refine: Callable[[np.ndarray], xr.Dataset] | None = None) -> xr.Dataset:
    """Energy per cycle, its change vs J = 0 and the optimum J* of every model, on the same states.

    The optimum of each model is the grid minimum, parabola-refined
    (:func:`exotendon.numerics.optimal_stiffness`). With ``refine`` — a function returning the
    sweep (same calibration and settings) at a given stiffness grid — it is searched again on a
    fine grid of :data:`REFINE_POINTS` stiffnesses spanning the grid minimum's neighbours
    (step 0.5 N·m/rad on the default 10 N·m/rad grid), then parabola-refined there: the energy
    curve has kinks where the seed rule changes branch, which a coarse parabola misses.

    Returns
    -------
    xarray.Dataset
        Coordinates ``metabolic_model``, ``stiffness``, ``muscle``: ``metabolic_energy_by_model``
        (metabolic_model, stiffness, muscle) J, ``total_metabolic_energy_by_model`` (metabolic_model,
        stiffness) J, ``metabolic_change_percent_by_model`` %, and per model
        ``optimal_stiffness_by_model`` N·m/rad, ``optimal_metabolic_energy_by_model`` J,
        ``optimal_change_percent_by_model`` %, ``metabolic_energy_at_zero_by_model`` J (NaN change
        when J = 0 is not on the grid).
    """
    grid = np.asarray(sweep["stiffness"].values, dtype=float)
    per_muscle = _model_totals(sweep, muscles, models)
    total = per_muscle.sum(axis=-1)  # (model, K)
    zero = np.flatnonzero(grid == 0.0)
    reference = total[:, zero[0]] if zero.size else np.full(len(models), np.nan)
    change = 100.0 * (total / reference[:, None] - 1.0)
    fine: dict[tuple[float, float], xr.Dataset] = {}
    opts = []
    for i, name in enumerate(models):
        ref = float(reference[i]) if zero.size else None
        opt = optimal_stiffness(grid, total[i], reference=ref)
        if refine is not None and grid.size > 1:
            k = opt.grid_index
            bracket = (float(grid[max(k - 1, 0)]), float(grid[min(k + 1, grid.size - 1)]))
            if bracket not in fine:
                fine[bracket] = refine(np.linspace(*bracket, REFINE_POINTS))
            sub = fine[bracket]
            sub_total = _model_totals(sub, muscles, (name,))[0].sum(axis=-1)
            ends = total[i][[max(k - 1, 0), min(k + 1, grid.size - 1)]]
            if not np.allclose(sub_total[[0, -1]], ends, rtol=REFINE_RTOL, atol=0.0):
                raise ParameterError(
                    f"refine: the fine sweep gives {sub_total[[0, -1]].tolist()} J at the bracket {list(bracket)} "
                    f"N·m/rad, the sweep {ends.tolist()} J; expected the same calibration and settings")
            opt = optimal_stiffness(np.asarray(sub["stiffness"].values, dtype=float), sub_total, reference=ref)
        opts.append(opt)
    rule = ("grid minimum, refined on a fine grid between its neighbours, then parabola" if refine is not None
            else "grid minimum, parabola-refined (numerics.optimal_stiffness)")
    mk, mks, mkm = ("metabolic_model",), ("metabolic_model", "stiffness"), ("metabolic_model", "stiffness", "muscle")
    return xr.Dataset(
        {
            "metabolic_energy_by_model": (mkm, per_muscle, {"units": "J", "long_name": "metabolic energy per cycle per muscle, by model"}),
            "total_metabolic_energy_by_model": (mks, total, {"units": "J", "long_name": "total metabolic energy per cycle, by model"}),
            "metabolic_change_percent_by_model": (mks, change, {"units": "%", "long_name": "total metabolic energy change vs J = 0, by model"}),
            "optimal_stiffness_by_model": (mk, np.array([o.stiffness for o in opts]),
                                           {"units": "N·m/rad", "long_name": f"J* of least total energy, by model ({rule})"}),
            "optimal_metabolic_energy_by_model": (mk, np.array([o.energy for o in opts]),
                                                  {"units": "J", "long_name": "total metabolic energy at J*, by model"}),
            "optimal_change_percent_by_model": (mk, np.array([o.change_percent for o in opts]),
                                                {"units": "%", "long_name": "energy change at J* vs J = 0, by model"}),
            "metabolic_energy_at_zero_by_model": (mk, reference, {"units": "J", "long_name": "total energy per cycle at J = 0, by model"}),
        },
        coords={"metabolic_model": list(models), "stiffness": sweep["stiffness"], "muscle": sweep["muscle"]},
        attrs={"excitation": "u = a (inverse analysis)", "optimum": rule},
    )


def with_metabolic_comparison(sweep: xr.Dataset, muscles: Any, selected: str = DEFAULT_METABOLIC_MODEL, *,
                              refine: Callable[[np.ndarray], xr.Dataset] | None = None) -> xr.Dataset:
    """The sweep with :func:`compare_metabolic_models` added, and ``selected`` as its headline model.

    With ``selected`` other than ``"luo2022"`` the headline ``metabolic_power``,
    ``metabolic_energy``, ``total_metabolic_energy``, ``metabolic_rate``,
    ``metabolic_change_percent`` and ``optimal_stiffness`` are that model's (the optimum then the
    fine-grid search with ``refine``, ``attrs["continuous"] = 1``, else the grid-parabola estimate); the kernel's luo2022 values stay in the
    ``*_by_model`` variables. ``attrs["metabolic_model"]`` names the headline model. ``refine``:
    as in :func:`compare_metabolic_models`.
    """
    get_metabolic_model(selected)
    models = tuple(dict.fromkeys((selected, *METABOLIC_MODEL_NAMES)))
    models = tuple(m for m in METABOLIC_MODEL_NAMES if m in models)
    comparison = compare_metabolic_models(sweep, muscles, models, refine=refine)
    out = sweep.drop_vars([v for v in (*COMPARISON_VARIABLES, "metabolic_model") if v in sweep]).merge(comparison)
    out.attrs = dict(sweep.attrs, metabolic_model=selected)
    if selected != "luo2022":
        row = comparison.sel(metabolic_model=selected)
        power = sweep_metabolic_power(sweep, muscles, selected).total
        dims = ("stiffness", "muscle", "cycle")
        if "metabolic_rate" in sweep and "model_mass" in sweep.attrs:
            out["metabolic_rate"] = ("stiffness", np.asarray(row["total_metabolic_energy_by_model"].values)
                                     / _stride_time(sweep) / float(sweep.attrs["model_mass"]), dict(sweep["metabolic_rate"].attrs))
        out["metabolic_power"] = (dims, power, {"units": "W", "long_name": f"metabolic power ({selected})"})
        out["metabolic_energy"] = (("stiffness", "muscle"), row["metabolic_energy_by_model"].values,
                                   {"units": "J", "long_name": f"metabolic energy per cycle ({selected})"})
        out["total_metabolic_energy"] = ("stiffness", row["total_metabolic_energy_by_model"].values,
                                         {"units": "J", "long_name": f"total metabolic energy per cycle ({selected})"})
        out["metabolic_change_percent"] = ("stiffness", row["metabolic_change_percent_by_model"].values,
                                           {"units": "%", "long_name": f"total metabolic energy change vs J = 0 ({selected})"})
        attrs = dict(sweep["optimal_stiffness"].attrs) if "optimal_stiffness" in sweep else {}
        grid = np.asarray(sweep["stiffness"].values, dtype=float)
        j_star = float(row["optimal_stiffness_by_model"])
        attrs.update(long_name=f"stiffness of least total metabolic energy ({selected}; grid, parabola-refined)",
                     metabolic_energy=float(row["optimal_metabolic_energy_by_model"]),
                     grid_stiffness=float(grid[int(np.nanargmin(row["total_metabolic_energy_by_model"].values))]),
                     continuous=int(refine is not None), evaluations=0, refined=int(j_star not in grid),
                     refined_on_fine_grid=int(refine is not None))
        out["optimal_stiffness"] = ((), j_star, attrs)
    return out


def metabolic_models_summary(sweep: xr.Dataset) -> dict[str, Any]:
    """summary.json block: the headline model and, per model, J*, the energy there and its change.

    Returns ``{}`` for a sweep without the comparison.
    """
    if "optimal_stiffness_by_model" not in sweep:
        return {}

    def num(x: Any) -> float | None:
        x = float(x)
        return x if np.isfinite(x) else None

    models: Mapping[str, Any] = {
        str(m): {
            "optimal_stiffness_nm_per_rad": num(sweep["optimal_stiffness_by_model"].sel(metabolic_model=m)),
            "optimal_metabolic_energy_j": num(sweep["optimal_metabolic_energy_by_model"].sel(metabolic_model=m)),
            "metabolic_change_percent": num(sweep["optimal_change_percent_by_model"].sel(metabolic_model=m)),
            "metabolic_energy_j": num(sweep["metabolic_energy_at_zero_by_model"].sel(metabolic_model=m)),
        }
        for m in sweep["metabolic_model"].values
    }
    return {"selected": str(sweep.attrs.get("metabolic_model", DEFAULT_METABOLIC_MODEL)),
            "optimum": str(sweep["optimal_stiffness_by_model"].attrs.get("long_name", "")),
            "excitation": "u = a (inverse analysis)", "models": dict(models)}


def study_comparison(sweep: xr.Dataset, calibration: Any, settings: Any = None) -> xr.Dataset:
    """:func:`with_metabolic_comparison` of a study's sweep: the model ``settings.model.metabolic``
    (default ``"luo2022"``), the optimum refined by re-sweeping ``calibration`` with the study's
    ``settings.sweep`` and ``settings.spring`` (a :class:`exotendon.config.StudySettings`).

    A sweep without fibre states (``fiber_length``), already compared, or of a calibration without
    muscle parameters is returned unchanged.
    """
    if "optimal_stiffness_by_model" in sweep or not all(v in sweep for v in ("activation", "fiber_length", "fiber_velocity")):
        return sweep
    arrays = _arrays(getattr(calibration, "muscles", None))
    if not all(hasattr(arrays, a) for a in ("names", "optimal_fiber_length", "max_fiber_velocity", "max_isometric_force")):
        return sweep  # not a calibrated muscle set (a stand-in): nothing to evaluate the models with
    from .stiffness_sweep import sweep as run_sweep

    model = getattr(settings, "model", None)
    selected = str(getattr(model, "metabolic", DEFAULT_METABOLIC_MODEL))
    sweep_settings, spring = getattr(settings, "sweep", None), getattr(settings, "spring", None)

    attrs = sweep.attrs
    same: dict[str, Any] = {}  # the sweep's own redistribution, whatever the settings say
    if "redistribution" in attrs:
        same["redistribution"] = str(attrs["redistribution"])
    if "knee_balance" in attrs:
        same["knee_balance"] = bool(attrs["knee_balance"])
    if spring is None and "engagement_angle" in attrs:
        same["engagement_angle"] = float(attrs["engagement_angle"])

    def refine(grid: np.ndarray) -> xr.Dataset:
        return run_sweep(calibration, sweep_settings, stiffness=grid, spring=spring, **same)

    return with_metabolic_comparison(sweep, calibration.muscles, selected, refine=refine)
