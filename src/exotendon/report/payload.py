"""The data of the interactive report: a sweep Dataset (+ calibration time series, design map)
turned into the JSON payload the page's script draws (docs/report.md).

:func:`report_payload` is pure: Datasets in, a JSON-ready dict out. Every array is stored as
integers ``q`` with a ``scale``, the value being ``q × scale`` (``scale`` = peak |x| /
:data:`QUANT_STEPS`, one per curve for the cycle curves, so a value is off by at most
``scale / 2``, 2.5e-5 of its curve's peak); :func:`decode` inverts it. When the payload would exceed ``max_bytes`` the
stiffness grid (then the cycle) is decimated: every k-th stiffness is kept, always with the
first and last, J = 0 and the best grid stiffness; the payload's ``decimation`` block says so
and the page prints it.

Examples
--------
>>> import numpy as np
>>> block = quantized(np.array([0.0, 0.5, -2.0]))
>>> block["scale"], block["q"]
(0.0001, [0, 5000, -20000])
>>> decode(block).tolist()
[0.0, 0.5, -2.0]
"""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from .._json import to_jsonable
from ..redistribution import MDC_WINDOW

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = [
    "PAYLOAD_FORMAT", "PAYLOAD_VERSION", "QUANT_STEPS", "DEFAULT_MAX_PAYLOAD_BYTES", "CYCLE_SERIES",
    "JOINT_SERIES", "quantized", "decode", "report_payload", "payload_json",
]

PAYLOAD_FORMAT = "exotendon.report-payload"
PAYLOAD_VERSION = 1
#: Integer steps between 0 and a variable's peak |value| in the payload (resolution 1 / 20000 of
#: the peak: far below what a chart or a 4-digit table shows).
QUANT_STEPS = 20000
#: Default byte budget of the payload: the page's 3 MB (issue 16) less room for its tables, script
#: and style (the default run's payload is about 1 MB, undecimated).
DEFAULT_MAX_PAYLOAD_BYTES = 2_700_000
#: Fewest stiffnesses kept before the cycle is decimated too, and fewest cycle samples kept.
MIN_STIFFNESSES = 21
MIN_CYCLE_SAMPLES = 20

#: Per-muscle cycle curves at each stiffness: (variable of the sweep Dataset, chart title).
CYCLE_SERIES: tuple[tuple[str, str], ...] = (
    ("mtu_force", "MTU force"),
    ("activation", "Activation"),
    ("muscle_moment", "Muscle hip moment (flexion +)"),
    ("mtu_power", "MTU power (concentric +)"),
    ("metabolic_power", "Metabolic power"),
)
#: Joint-level cycle curves at each stiffness (stiffness × cycle).
JOINT_SERIES: tuple[tuple[str, str], ...] = (
    ("assistance_moment", "Assistance moment (spring)"),
    ("biological_moment", "Biological hip moment"),
)


def quantized(values: Any, steps: int = QUANT_STEPS, *, per_row: bool = False) -> dict[str, Any]:
    """``{"scale", "q"}``: ``values`` as nested lists of integers, value ≈ ``q × scale``.

    ``scale`` is ``max|values| / steps`` (1 for an all-zero array); with ``per_row`` it is a
    nested list over all axes but the last, one scale per curve (each stiffness and muscle to
    its own peak). Non-finite entries are
    ``None`` (JSON null). The error of a decoded value is at most half its ``scale``.

    Examples
    --------
    >>> quantized([[1.0, -0.5], [0.0, 0.0]], 10, per_row=True)
    {'scale': [0.1, 1.0], 'q': [[10, -5], [0, 0]]}
    """
    x = np.asarray(values, dtype=float)
    finite = np.isfinite(x)
    if per_row and x.ndim >= 2:
        peak = np.where(finite, np.abs(x), 0.0).max(axis=-1)
        scales = np.where(peak > 0.0, peak / steps, 1.0)
        scale_out: Any = scales.tolist()
        divisor = scales[..., None]
    else:
        peak = float(np.max(np.abs(x[finite]))) if finite.any() else 0.0
        scale_out = divisor = peak / steps if peak > 0.0 else 1.0
    q = np.rint(np.where(finite, x, 0.0) / divisor).astype(np.int64)
    if finite.all():
        data = q.tolist()
    else:
        data = np.where(finite, q, None).tolist() if x.ndim else (int(q) if finite else None)
    return {"scale": scale_out, "q": data}


def decode(block: Mapping[str, Any]) -> np.ndarray:
    """The float array of a :func:`quantized` block (null → NaN)."""
    q = np.array(block["q"], dtype=object)
    q = np.where(q == None, np.nan, q).astype(float)  # noqa: E711 (element-wise test for null)
    scale = np.asarray(block["scale"], dtype=float)
    return q * scale.reshape(scale.shape + (1,) * (q.ndim - scale.ndim))


def _units(da: "xr.DataArray", default: str = "") -> str:
    return str(da.attrs.get("units", default))


def _label(muscle: str) -> str:
    return muscle.replace("_", " ").capitalize()


def _series(da: "xr.DataArray", label: str, dims: tuple[str, ...], k: np.ndarray, c: np.ndarray) -> dict[str, Any]:
    values = np.asarray(da.transpose(*dims).values, dtype=float)
    index: list[Any] = [slice(None)] * values.ndim
    if "stiffness" in dims:
        index[dims.index("stiffness")] = k
    values = values[tuple(index)][..., c] if "cycle" in dims else values[tuple(index)]
    return {"name": da.name, "label": label, "units": _units(da), "long_name": str(da.attrs.get("long_name", "")),
            "dims": list(dims), **quantized(values, per_row="stiffness" in dims)}


def _kept(n: int, stride: int, keep: set[int]) -> np.ndarray:
    return np.array(sorted(set(range(0, n, stride)) | {0, n - 1} | {i for i in keep if 0 <= i < n}), dtype=int)


def _window(sweep: "xr.Dataset") -> list[float]:
    window = sweep.attrs.get("mdc_window", list(MDC_WINDOW))
    if isinstance(window, str):
        window = json.loads(window)
    return [100.0 * float(window[0]), 100.0 * float(window[1])]


def _calibration_block(ts: "xr.Dataset", muscles: list[str], c: np.ndarray) -> dict[str, Any] | None:
    need = ("measured_hip_moment", "model_hip_moment", "activation", "test_activation")
    if ts is None or any(v not in ts for v in need):
        return None
    ts = ts.sel(muscle=[m for m in muscles if m in ts["muscle"].values])
    block: dict[str, Any] = {"cycle": np.asarray(ts["cycle"].values, dtype=float)[c].tolist(),
                             "muscles": [str(m) for m in ts["muscle"].values]}
    for name in need:
        da = ts[name]
        dims = ("muscle", "cycle") if "muscle" in da.dims else ("cycle",)
        block[name] = {"units": _units(da), "long_name": str(da.attrs.get("long_name", "")),
                       **quantized(np.asarray(da.transpose(*dims).values, dtype=float)[..., c])}
    sources = ts["test_activation"].attrs.get("source", "")
    block["test_activation_source"] = str(sources)
    return block


def _design_block(design: "xr.Dataset") -> dict[str, Any] | None:
    if design is None or "metabolic_change_percent" not in design:
        return None
    change = design["metabolic_change_percent"].transpose("engagement_angle", "stiffness")
    block: dict[str, Any] = {
        "stiffness": np.asarray(design["stiffness"].values, dtype=float).tolist(),
        "engagement_angle_deg": np.round(np.rad2deg(np.asarray(design["engagement_angle"].values, dtype=float)), 9).tolist(),
        "metabolic_change_percent": {"units": _units(change, "%"), **quantized(change.values)},
        "redistribution": str(design.attrs.get("redistribution", "")),
    }
    for name in ("total_metabolic_energy", "infeasible_fraction", "peak_assistance_moment"):
        if name in design:
            da = design[name].transpose("engagement_angle", "stiffness")
            block[name] = {"units": _units(da), **quantized(da.values)}
    if "optimum_stiffness" in design:
        theta = float(design["optimum_engagement_angle"])
        block["optimum"] = {
            "stiffness": float(design["optimum_stiffness"]),
            "engagement_angle_deg": round(math.degrees(theta), 9) if math.isfinite(theta) else None,
            "change_percent": float(design["optimum_change_percent"]),
        }
    return to_jsonable(block)


def report_payload(
    sweep: "xr.Dataset",
    summary: Mapping[str, Any] | None = None,
    *,
    timeseries: "xr.Dataset | None" = None,
    design: "xr.Dataset | None" = None,
    max_bytes: int = DEFAULT_MAX_PAYLOAD_BYTES,
) -> dict[str, Any]:
    """The interactive report's data: JSON-ready, at most ``max_bytes`` as :func:`payload_json`.

    Parameters
    ----------
    sweep : xarray.Dataset
        The sweep result (results.nc; docs/architecture.md, "Sweep result schema").
    summary : mapping, optional
        summary.json (:func:`exotendon.report.build_summary`), for the optimum; default: read
        from ``sweep``.
    timeseries : xarray.Dataset, optional
        The calibration time series (group ``calibration`` of results.nc): the fit charts.
    design : xarray.Dataset, optional
        A design map (:func:`exotendon.design.design_map`): the heat map.
    max_bytes : int
        Byte budget; the stiffness grid, then the cycle, are decimated to meet it.

    Returns
    -------
    dict
        Keys ``format``, ``version``, ``stiffness`` (kept grid, N·m/rad), ``stiffness_index``
        (their indices in the sweep), ``cycle`` (%), ``muscles``, ``window_percent``,
        ``cycle_series`` and ``joint_series`` (quantized, dims stiffness × [muscle ×] cycle),
        ``target_hip_moment``, ``energy`` (full grid: total and per muscle metabolic energy,
        change vs J = 0, feasible fraction), ``optimum``, ``initial_index``, ``calibration``,
        ``design``, ``decimation``.

    Raises
    ------
    ValueError
        Even the most decimated payload exceeds ``max_bytes``.
    """
    from ..plots import optimum

    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    cycle = np.asarray(sweep["cycle"].values, dtype=float)
    n_k, n_c = stiffness.size, cycle.size
    opt = optimum(sweep)
    best = int(np.flatnonzero(stiffness == opt.grid_stiffness)[0])
    keep = {best, *np.flatnonzero(stiffness == 0.0).tolist()}
    base = _static_blocks(sweep, summary, opt, timeseries, design)
    k_stride, c_stride = 1, 1
    while True:
        payload = _payload(sweep, base, _kept(n_k, k_stride, keep), np.arange(0, n_c, c_stride), (k_stride, c_stride))
        size = len(payload_json(payload).encode("utf-8"))
        if size <= max_bytes:
            return payload
        # the curves dominate the size: jump to the stride that would about fit, then step
        wanted = max(k_stride * c_stride + 1, int(k_stride * c_stride * size / max_bytes))
        most_k = max(1, (n_k - 1) // max(1, min(n_k, MIN_STIFFNESSES) - 1))  # keeps >= MIN_STIFFNESSES
        if k_stride < most_k:
            k_stride = min(most_k, max(k_stride + 1, wanted // c_stride))
        elif n_c // (c_stride + 1) >= MIN_CYCLE_SAMPLES:
            c_stride = min(n_c // MIN_CYCLE_SAMPLES, max(c_stride + 1, wanted // k_stride))
        else:
            raise ValueError(f"the report's data need {size} bytes even decimated; the budget is {max_bytes}")


def _static_blocks(sweep, summary, opt, timeseries, design) -> dict[str, Any]:
    """The payload blocks that do not depend on decimation."""
    summary = summary or {}
    muscles = [str(m) for m in sweep["muscle"].values]
    action = sweep["hip_action"].values if "hip_action" in sweep.coords else [""] * len(muscles)
    knee = sweep["crosses_knee"].values if "crosses_knee" in sweep.coords else [False] * len(muscles)
    total = sweep["total_metabolic_energy"]
    energy = {
        "stiffness": np.asarray(sweep["stiffness"].values, dtype=float).tolist(),
        "total_metabolic_energy": {"units": _units(total, "J"), **quantized(total.values)},
        "metabolic_energy": {"units": _units(sweep["metabolic_energy"], "J"),
                             **quantized(sweep["metabolic_energy"].transpose("stiffness", "muscle").values)},
        "metabolic_change_percent": {"units": "%", **quantized(sweep["metabolic_change_percent"].values)},
        "feasible_fraction": {"units": "1", **quantized(
            np.asarray(sweep["feasible"].transpose("stiffness", "cycle").values, dtype=float).mean(axis=-1))},
    }
    feasible_at_opt = summary.get("optimal_feasible_fraction")
    if feasible_at_opt is None and "optimal_feasible_fraction" in sweep:
        feasible_at_opt = float(np.asarray(sweep["optimal_feasible_fraction"].values))
    theta = float(sweep.attrs.get("engagement_angle", 0.0))
    return {
        "muscles": [{"name": m, "label": _label(m), "hip_action": str(a), "crosses_knee": bool(b)}
                    for m, a, b in zip(muscles, action, knee)],
        "window_percent": _window(sweep),
        "redistribution": str(sweep.attrs.get("redistribution", "")),
        "engagement_angle_deg": round(math.degrees(theta), 9) if math.isfinite(theta) else None,
        "energy": energy,
        "optimum": to_jsonable({"stiffness": opt.stiffness, "grid_stiffness": opt.grid_stiffness, "energy": opt.energy,
                                "change_percent": opt.change_percent, "feasible_fraction": feasible_at_opt}),
        "design": _design_block(design),
        "timeseries": timeseries,
    }


def _payload(sweep: "xr.Dataset", base: dict[str, Any], k: np.ndarray, c: np.ndarray, strides: tuple[int, int]):
    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    muscles = [m["name"] for m in base["muscles"]]
    kmc, kc = ("stiffness", "muscle", "cycle"), ("stiffness", "cycle")
    best = base["optimum"]["grid_stiffness"]
    out = {
        "format": PAYLOAD_FORMAT,
        "version": PAYLOAD_VERSION,
        "stiffness": stiffness[k].tolist(),
        "stiffness_index": k.tolist(),
        "stiffness_units": _units(sweep["stiffness"], "N·m/rad"),
        "cycle": np.asarray(sweep["cycle"].values, dtype=float)[c].tolist(),
        "cycle_units": _units(sweep["cycle"], "%"),
        **{key: base[key] for key in ("muscles", "window_percent", "redistribution", "engagement_angle_deg")},
        "cycle_series": [_series(sweep[name], label, kmc, k, c) for name, label in CYCLE_SERIES if name in sweep],
        "joint_series": [_series(sweep[name], label, kc, k, c) for name, label in JOINT_SERIES if name in sweep],
        "target_hip_moment": _series(sweep["target_hip_moment"], "Measured hip moment (target)", ("cycle",),
                                     k, c) if "target_hip_moment" in sweep else None,
        "energy": base["energy"],
        "optimum": base["optimum"],
        "initial_index": int(np.flatnonzero(stiffness[k] == best)[0]) if best in stiffness[k] else 0,
        "calibration": _calibration_block(base["timeseries"], muscles, c),
        "design": base["design"],
        "decimation": {
            "decimated": strides != (1, 1),
            "stiffness_stride": strides[0], "cycle_stride": strides[1],
            "n_stiffness": int(stiffness.size), "n_stiffness_shown": int(k.size),
            "n_cycle": int(sweep.sizes["cycle"]), "n_cycle_shown": int(c.size),
        },
    }
    return out


def payload_json(payload: Mapping[str, Any]) -> str:
    """The payload as compact, strict JSON (no NaN), safe inside a ``<script>`` element
    (``<``, ``>`` and ``&`` escaped as JSON unicode escapes, so no ``</script>`` can occur)."""
    text = json.dumps(payload, separators=(",", ":"), allow_nan=False, ensure_ascii=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
