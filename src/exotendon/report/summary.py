"""summary.json, summary.csv, the parameter table and the paper's reported numbers.

The numbers Luo et al. (2022) report are kept here, once, as named constants
(:data:`PAPER_JOINT_R2` …); :func:`paper_reference` gives them as the ``paper`` block of
summary.json. :func:`build_summary` assembles summary.json from the calibration metrics and
the sweep result (docs/architecture.md schemas), :func:`summary_rows` the per-stiffness rows of
summary.csv and :func:`parameter_rows` the parameter table (via ``_fields.describe_fields``).

summary.json keys (docs/cli.md lists them with units):
``exotendon_version``, ``joint.{r2, pearson_r2, rmse_nm_per_kg}``,
``muscles.<name>.{activation_r2, activation_pearson_r2, activation_rmse, test_activation_source}``,
``metabolic_energy_j`` (total per cycle at J = 0), ``metabolic_rate_w_per_kg`` (at J = 0),
``calibration_metabolic_energy_j``, ``optimal_stiffness_nm_per_rad`` (the sweep's continuous
optimum, between grid points), ``optimal_stiffness_grid_nm_per_rad`` (best grid value),
``optimal_metabolic_energy_j``, ``metabolic_change_percent`` (at the optimum vs J = 0),
``stiffness_grid_nm_per_rad.{start, stop, step, n}``, ``feasible_fraction``,
``optimal_feasible_fraction`` (share of samples feasible at the optimum; None for a sweep
without it), ``emg_used``, ``emg_flags.{checked, flagged, crosstalk, baseline, floors,
neighbours, threshold, floor_threshold}`` (None without an EMG check), ``paper.{…}``,
``data.{provenance, source, stride_time_s, subject_mass_kg}``, ``settings.{…}``.

Examples
--------
>>> paper_reference()["joint"]["r2"]
0.883
"""

from __future__ import annotations

import dataclasses
import json
import math
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Iterable, Mapping

import numpy as np

from .._json import to_jsonable
from ..names import MUSCLES
from .emg_flags import emg_flags_block

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = [
    "PAPER_SOURCE",
    "PAPER_JOINT_R2",
    "PAPER_JOINT_RMSE_NM_PER_KG",
    "PAPER_MUSCLE_R2",
    "PAPER_MUSCLE_RMSE",
    "PAPER_METABOLIC_ENERGY_J",
    "PAPER_METABOLIC_ENERGY_SD_J",
    "PAPER_TURNING_POINT_NM_PER_RAD",
    "paper_reference",
    "build_summary",
    "summary_rows",
    "SUMMARY_CSV_COLUMNS",
    "summary_csv_columns",
    "parameter_rows",
    "summary_json_text",
]

# ------------------------------------------------------------------ the paper's reported values
#: Source of every PAPER_* number below.
PAPER_SOURCE = (
    "Luo X, Cai G, et al. (2022) Construction and Simulation of Biomechanical Model of Human Hip "
    "Joint Muscle-Tendon Assisted by Elastic External Tendon by Hill Muscle Model. "
    "Comput Intell Neurosci 2022:1987345 (abstract and §3.1, Figs 4-5; §3.2-3.6)"
)
#: Joint level r² of model vs measured hip moment (Luo et al. 2022 §3.1, Fig 4a). The paper does
#: not say whether this is the coefficient of determination or a squared Pearson r; we report both.
PAPER_JOINT_R2 = 0.883
#: Joint level RMSE, N·m/kg (Luo et al. 2022 §3.1, Fig 4a).
PAPER_JOINT_RMSE_NM_PER_KG = 0.18
#: Muscle level r² of model vs test activation (Luo et al. 2022 §3.1, Fig 5).
PAPER_MUSCLE_R2: Mapping[str, float] = MappingProxyType(
    {"iliopsoas": 0.875, "rectus_femoris": 0.890, "gluteus_maximus": 0.892, "hamstrings": 0.879}
)
#: Muscle level RMSE of the activations (Luo et al. 2022 §3.1, Fig 5). The paper prints the unit
#: "Nm/kg", which cannot be right for an activation (dimensionless); we read them as unitless.
PAPER_MUSCLE_RMSE: Mapping[str, float] = MappingProxyType(
    {"iliopsoas": 0.19, "rectus_femoris": 0.15, "gluteus_maximus": 0.16, "hamstrings": 0.18}
)
#: Mean metabolic energy of the hip muscles per gait cycle, J, ± SD (Luo et al. 2022 §3.1, Fig 4b).
#: The paper does not say across what the ± is taken.
PAPER_METABOLIC_ENERGY_J = 243.77
PAPER_METABOLIC_ENERGY_SD_J = 1.59
#: Stiffness at which the reported trends turn, ≈ N·m/rad (Luo et al. 2022 abstract, §3.2-3.6).
#: It is a turning point of the moment trends, not stated to be a metabolic optimum.
PAPER_TURNING_POINT_NM_PER_RAD = 200.0


def paper_reference() -> dict[str, Any]:
    """The paper's reported values as the ``paper`` block of summary.json (a fresh dict)."""
    return {
        "source": PAPER_SOURCE,
        "joint": {"r2": PAPER_JOINT_R2, "rmse_nm_per_kg": PAPER_JOINT_RMSE_NM_PER_KG},
        "muscles": {
            m: {"activation_r2": PAPER_MUSCLE_R2[m], "activation_rmse": PAPER_MUSCLE_RMSE[m]} for m in MUSCLES
        },
        "metabolic_energy_j": PAPER_METABOLIC_ENERGY_J,
        "metabolic_energy_sd_j": PAPER_METABOLIC_ENERGY_SD_J,
        "turning_point_stiffness_nm_per_rad": PAPER_TURNING_POINT_NM_PER_RAD,
    }


def _metric(metrics: Any, name: str) -> Any:
    if metrics is None:
        return None
    if isinstance(metrics, Mapping):
        return metrics.get(name)
    return getattr(metrics, name, None)


def _per_muscle(metrics: Any, name: str, muscle: str) -> float | None:
    table = _metric(metrics, name)
    if table is None:
        return None
    value = table.get(muscle) if isinstance(table, Mapping) else None
    return None if value is None else float(value)


def _float(value: Any) -> float | None:
    if value is None:
        return None
    v = float(np.asarray(value))
    return v if math.isfinite(v) else None


# ------------------------------------------------------------------ summary.json / summary.csv


def _metabolic_models(sweep: "xr.Dataset") -> dict[str, Any]:
    from ..energy_comparison import metabolic_models_summary  # imported when used (light module import)

    return metabolic_models_summary(sweep)


def build_summary(
    sweep: "xr.Dataset",
    *,
    metrics: Any = None,
    timeseries: "xr.Dataset | None" = None,
    settings: Mapping[str, Any] | None = None,
    data: Mapping[str, Any] | None = None,
    version: str | None = None,
) -> dict[str, Any]:
    """Assemble summary.json.

    Parameters
    ----------
    sweep : xarray.Dataset
        Sweep result (docs/architecture.md). ``metabolic_energy_j`` is its total at J = 0 when
        0 is on the grid; otherwise the calibration's metabolic energy (same state: no spring).
    metrics : CalibrationMetrics or mapping, optional
        Joint and muscle fit metrics (``joint_r2``, ``joint_pearson_r2``, ``joint_rmse``,
        ``activation_r2``/``_pearson_r2``/``_rmse`` by muscle, ``metabolic_energy``,
        ``metabolic_rate``). Missing values are written as null.
    timeseries : xarray.Dataset, optional
        Calibration time series, for the test activation source of each muscle and the EMG
        channel flags (``attrs["emg_crosstalk"]``, :func:`exotendon.report.emg_flags.emg_flags_block`).
    settings : mapping, optional
        The run configuration (``RunConfig.to_dict()``).
    data : mapping, optional
        Data provenance block: ``provenance``, ``source``, ``stride_time_s``, ``subject_mass_kg``.
    version : str, optional
        exotendon version (default: ``sweep.attrs["exotendon_version"]`` or the package's).

    Returns
    -------
    dict
        JSON-ready (no NaN: missing or non-finite numbers are null).
    """
    from .. import __version__

    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    total = np.asarray(sweep["total_metabolic_energy"].values, dtype=float)
    rate = np.asarray(sweep["metabolic_rate"].values, dtype=float) if "metabolic_rate" in sweep else None
    from ..plots import optimum

    opt = optimum(sweep)
    at_zero = np.flatnonzero(stiffness == 0.0)
    if at_zero.size:
        e0 = float(total[at_zero[0]])
        r0 = None if rate is None else float(rate[at_zero[0]])
    else:
        e0 = _float(_metric(metrics, "metabolic_energy"))
        r0 = _float(_metric(metrics, "metabolic_rate"))

    sources: dict[str, str] = {}
    if timeseries is not None and "test_activation" in timeseries:
        from ..plots import activation_sources

        sources = activation_sources(timeseries)

    muscles = {
        m: {
            "activation_r2": _per_muscle(metrics, "activation_r2", m),
            "activation_pearson_r2": _per_muscle(metrics, "activation_pearson_r2", m),
            "activation_rmse": _per_muscle(metrics, "activation_rmse", m),
            "emg_pearson_r2": _per_muscle(metrics, "emg_pearson_r2", m),
            "emg_rmse": _per_muscle(metrics, "emg_rmse", m),
            "test_activation_source": sources.get(m),
        }
        for m in _muscles_of(sweep)
    }
    step = float(stiffness[1] - stiffness[0]) if stiffness.size > 1 else None
    feasible = (
        float(np.asarray(sweep["feasible"].values, dtype=bool).mean()) if "feasible" in sweep else None
    )
    summary = {
        "exotendon_version": version or str(sweep.attrs.get("exotendon_version", __version__)),
        "joint": {
            "r2": _float(_metric(metrics, "joint_r2")),
            "pearson_r2": _float(_metric(metrics, "joint_pearson_r2")),
            "rmse_nm_per_kg": _float(_metric(metrics, "joint_rmse")),
        },
        "muscles": muscles,
        "metabolic_energy_j": e0,
        "metabolic_rate_w_per_kg": r0,
        "calibration_metabolic_energy_j": _float(_metric(metrics, "metabolic_energy")),
        "optimal_stiffness_nm_per_rad": opt.stiffness,
        "optimal_stiffness_grid_nm_per_rad": opt.grid_stiffness,
        "optimal_metabolic_energy_j": opt.energy,
        "metabolic_change_percent": opt.change_percent,
        "stiffness_grid_nm_per_rad": {
            "start": float(stiffness[0]),
            "stop": float(stiffness[-1]),
            "step": step,
            "n": int(stiffness.size),
        },
        "feasible_fraction": feasible,
        "optimal_feasible_fraction": (
            _float(np.asarray(sweep["optimal_feasible_fraction"].values)) if "optimal_feasible_fraction" in sweep
            else None
        ),
        "emg_used": None if _metric(metrics, "emg_used") is None else bool(_metric(metrics, "emg_used")),
        "emg_flags": emg_flags_block(timeseries),  # crosstalk / baseline flags (None: no EMG check)
        "metabolic_models": _metabolic_models(sweep),  # issue 14 ({} without the comparison)
        "paper": paper_reference(),
        "data": dict(data or {"provenance": str(sweep.attrs.get("provenance", ""))}),
        "settings": dict(settings or {}),
    }
    return to_jsonable(summary)


def _muscles_of(sweep: "xr.Dataset") -> tuple[str, ...]:
    """The muscles of a sweep, in its ``muscle`` order (default: names.MUSCLES)."""
    if "muscle" in sweep.coords:
        return tuple(str(m) for m in sweep["muscle"].values)
    return tuple(MUSCLES)


def summary_csv_columns(muscles: Iterable[str] = MUSCLES) -> tuple[str, ...]:
    """Columns of summary.csv for a muscle set, in order (one row per stiffness).

    Examples
    --------
    >>> summary_csv_columns(("a",))[4:6]
    ('metabolic_energy_a_j', 'mdc_window_mean_a')
    """
    muscles = tuple(muscles)
    return (
        "stiffness_nm_per_rad",
        "total_metabolic_energy_j",
        "metabolic_rate_w_per_kg",
        "metabolic_change_percent",
        *(f"metabolic_energy_{m}_j" for m in muscles),
        *(f"mdc_window_mean_{m}" for m in muscles),
        "joint_work_positive_j",
        "joint_work_negative_j",
        "joint_work_net_j",
        "spring_work_positive_j",
        "peak_assistance_moment_nm",
        "feasible_fraction",
        "max_shortfall_nm",
        "consistency_residual_n",
    )


#: Columns of summary.csv for the default four muscles (:func:`summary_csv_columns`).
SUMMARY_CSV_COLUMNS: tuple[str, ...] = summary_csv_columns(MUSCLES)


def summary_rows(sweep: "xr.Dataset") -> list[dict[str, float]]:
    """One dict per stiffness with the columns :func:`summary_csv_columns` of the sweep's
    muscles (units in the names)."""
    def col(var: str, **sel: Any) -> np.ndarray:
        da = sweep[var]
        if sel:
            da = da.sel(**sel)
        return np.asarray(da.transpose("stiffness", ...).values, dtype=float)

    columns: dict[str, np.ndarray] = {
        "stiffness_nm_per_rad": np.asarray(sweep["stiffness"].values, dtype=float),
        "total_metabolic_energy_j": col("total_metabolic_energy"),
        "metabolic_rate_w_per_kg": col("metabolic_rate"),
        "metabolic_change_percent": col("metabolic_change_percent"),
    }
    muscles = _muscles_of(sweep)
    for m in muscles:
        columns[f"metabolic_energy_{m}_j"] = col("metabolic_energy", muscle=m)
    for m in muscles:
        columns[f"mdc_window_mean_{m}"] = col("mdc_window_mean", muscle=m)
    for part in ("positive", "negative", "net"):
        columns[f"joint_work_{part}_j"] = col("joint_work", work=part)
    columns["spring_work_positive_j"] = col("spring_work", work="positive")
    columns["peak_assistance_moment_nm"] = col("assistance_moment").max(axis=-1)
    columns["feasible_fraction"] = np.asarray(sweep["feasible"].values, dtype=bool).mean(axis=-1)
    columns["max_shortfall_nm"] = np.abs(col("shortfall")).max(axis=-1)
    columns["consistency_residual_n"] = col("consistency_residual")
    n = columns["stiffness_nm_per_rad"].size
    return [{name: float(columns[name][k]) for name in summary_csv_columns(muscles)} for k in range(n)]


# ------------------------------------------------------------------ parameter table


def parameter_rows(*objects: tuple[str, Any]) -> list[dict[str, Any]]:
    """Rows ``{group, name, value, unit, doc, source}`` of frozen parameter dataclasses.

    Parameters
    ----------
    *objects : (str, dataclass instance)
        ``(group label, object)`` pairs, e.g. ``("muscles", calibration.muscles)``. Nested
        dataclasses and tuples of dataclasses are walked; each leaf field gives one row via
        ``_fields.describe_fields``. A field without a literature source inherits the object's
        own ``source`` text (e.g. ``MuscleParameters.source``) when it has one.
    """
    from .._fields import describe_fields

    rows: list[dict[str, Any]] = []

    def walk(group: str, obj: Any) -> None:
        own_source = getattr(obj, "source", "") if isinstance(getattr(obj, "source", ""), str) else ""
        for row in describe_fields(obj):
            value = row["value"]
            if row["name"] in ("source", "provenance") or (row["name"] == "name" and isinstance(value, str)):
                continue  # provenance text goes into the source column; the name is in the group
            if dataclasses.is_dataclass(value) and not isinstance(value, type):
                walk(f"{group}.{row['name']}", value)
                continue
            if isinstance(value, (tuple, list)) and value and all(
                dataclasses.is_dataclass(v) and not isinstance(v, type) for v in value
            ):
                for i, item in enumerate(value):
                    walk(f"{group}.{getattr(item, 'name', i)}", item)
                continue
            if value is None and not row["unit"]:
                continue
            rows.append(
                {
                    "group": group,
                    "name": row["name"],
                    "value": to_jsonable(value),
                    "unit": row["unit"],
                    "doc": row["doc"],
                    "source": row["source"] or own_source,
                }
            )

    for group, obj in objects:
        if obj is not None:
            walk(group, obj)
    return rows


def summary_json_text(summary: Mapping[str, Any]) -> str:
    """summary.json text (indented, strict JSON: no NaN)."""
    return json.dumps(to_jsonable(summary), indent=2, allow_nan=False) + "\n"
