"""Result types of the calibration, their assembly and calibration.json (docs/calibration.md).

Examples
--------
>>> import numpy as np
>>> fit_metrics(np.array([1.0, 2.0, 4.0]), np.array([1.0, 2.0, 3.0])).rmse   # doctest: +ELLIPSIS
0.577...
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .. import muscle as _muscle
from .._json import to_jsonable
from ..emg import EMD_DEFAULT, delay_envelopes, process_envelopes
from ..schemas import read_calibration_json
from ..errors import ExotendonError, ParameterError
from ..geometry import geometry_from_dict
from ..numerics import cycle_integral
from ..parameters import MuscleSet
from .no_emg import has_emg
from .problem import Problem, step_h_forward, unpack
from .settings import ACTIVATION_TOLERANCE, CalibrationSettings, StepHParameters

__all__ = ["FitMetrics", "fit_metrics", "processed_emg", "EMG_REFERENCE_DELAY", "CalibrationMetrics", "Calibration", "SeedSpread",
           "VariantComparison", "scalar_metrics", "step_h_parameters", "x_of", "align_with_geometry", "step_h_muscles",
           "fitted_muscles", "assemble", "calibration_timeseries"]


@dataclass(frozen=True)
class FitMetrics:
    """Goodness of fit of a model curve to a measured curve.

    Attributes
    ----------
    r2 : float
        Coefficient of determination ``1 − SS_res / SS_tot`` (may be negative).
    pearson_r2 : float
        Squared Pearson correlation coefficient (insensitive to offset and scale).
    rmse : float
        Root mean square error, in the units of the curves.
    """

    r2: float
    pearson_r2: float
    rmse: float


def fit_metrics(model: Any, measured: Any) -> FitMetrics:
    """R², Pearson r² and RMSE of ``model`` against ``measured`` along the last axis.

    Parameters
    ----------
    model, measured : array_like, shape (N,)
        Curves on the same samples (same units).

    Returns
    -------
    FitMetrics
        ``r2 = 1 − Σ(y − ŷ)² / Σ(y − ȳ)²``, ``pearson_r2 = corr(ŷ, y)²`` (0 when either curve is
        constant), ``rmse = sqrt(mean((ŷ − y)²))``.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.sin(np.linspace(0, 6, 50))
    >>> fit_metrics(y, y)
    FitMetrics(r2=1.0, pearson_r2=1.0, rmse=0.0)
    """
    yhat = np.asarray(model, dtype=float)
    y = np.asarray(measured, dtype=float)
    if yhat.shape != y.shape or y.ndim != 1 or y.size < 2:
        raise ParameterError(
            f"fit_metrics got shapes {yhat.shape} and {y.shape}; expected two equal 1-D curves"
        )
    res = yhat - y
    ss_res = float(np.sum(res**2))
    dy = y - y.mean()
    dm = yhat - yhat.mean()
    ss_tot = float(np.sum(dy**2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0.0 else (1.0 if ss_res == 0.0 else -math.inf)
    denom = math.sqrt(float(np.sum(dm**2)) * ss_tot)
    pearson = float(np.sum(dm * dy)) / denom if denom > 0.0 else 0.0
    return FitMetrics(r2=float(r2), pearson_r2=pearson**2, rmse=math.sqrt(ss_res / y.size))


#: Electromechanical delay [s] of the processed EMG envelope the muscle-level metrics compare
#: with: exotendon.emg's default (40 ms, Cavanagh & Komi 1979; Corcos et al. 1992), the same for
#: every variant, so that a variant's own fitted delay cannot make its metric trivially perfect.
EMG_REFERENCE_DELAY: float = EMD_DEFAULT


def processed_emg(test: Any, stride_time: float, delay: float = EMG_REFERENCE_DELAY) -> np.ndarray:
    """The processed EMG envelope the muscle-level metrics compare with, shape (M, N), in [0, 1].

    Per channel (docs/emg.md): the cycle minimum removed, the peak normalized to 1
    (:func:`exotendon.emg.process_envelopes`), then delayed by ``delay`` [s]
    (:func:`exotendon.emg.delay_envelopes`).

    Parameters
    ----------
    test : array_like, shape (M, N)
        Test activation curves (e.g. ``Problem.test_activation``: peak-normalized envelopes).
    stride_time : float
        Stride time [s].
    delay : float
        Electromechanical delay [s] (default :data:`EMG_REFERENCE_DELAY`, 40 ms).

    Examples
    --------
    >>> processed_emg([[1.0, 2.0, 3.0, 2.0]], 1.0, delay=0.25).tolist()
    [[0.5, 0.0, 0.5, 1.0]]
    """
    e = process_envelopes(np.asarray(test, dtype=float))
    return delay_envelopes(e, delay, float(stride_time))


@dataclass(frozen=True)
class CalibrationMetrics:
    """Goodness of fit of a calibration (docs/calibration.md, "Report").

    Joint level: ``M_mo / model_mass`` vs the measured hip moment (N·m/kg).  Muscle level
    (``activation_*``): the step-I activation b(t) vs the test activation *as prescribed in
    step H* (``timeseries.step_h_activation``: for the paper variant exactly the peak-normalized
    EMG curve; for the improved variant that curve after the fitted delay, gain and baseline,
    since the raw curve's amplitude is arbitrary).  ``activation_emg_pearson_r2``: b(t) vs the
    unscaled, undelayed test activation (shape and timing only).  ``activation_feasible``: whether
    0 ≤ b(t) ≤ 1 at every sample (within ``ACTIVATION_TOLERANCE``).

    The ``activation_*`` metrics are the paper's (Luo et al. 2022 report step I against the
    step-H test curve); they say how consistent the two steps are, not how well the model agrees
    with the EMG.  The model-against-EMG metrics are (issue 11 item 4):

    - ``emg_pearson_r2`` / ``emg_rmse``: the step-H forward activation (the activation that
      drives the model's fitted hip moment) against the processed EMG envelope
      (:func:`processed_emg`: baseline removed, peak-normalized, delayed by
      :data:`EMG_REFERENCE_DELAY`; the same reference for every variant);
    - ``emg_step_i_pearson_r2`` / ``emg_step_i_rmse``: the step-I activation b(t) (the one the
      metabolic energy uses) against the same envelope;
    - ``emg_measured``: whether the muscle's curve is measured EMG (the iliopsoas curve is a
      published timing pattern: its numbers compare with that pattern, not with EMG);
    - ``emg_used``: whether the calibration used EMG at all.
    """

    joint_r2: float
    joint_pearson_r2: float
    joint_rmse: float  # N·m/kg
    activation_r2: Mapping[str, float]
    activation_pearson_r2: Mapping[str, float]
    activation_rmse: Mapping[str, float]
    metabolic_energy: float  # J per cycle
    metabolic_rate: float  # W/kg
    hip_rmse_step_h: float  # N·m/kg (the step-H objective at the optimum)
    activation_emg_pearson_r2: Mapping[str, float] = field(default_factory=dict)
    activation_feasible: Mapping[str, bool] = field(default_factory=dict)
    n_unknowns_h: int = 8
    emg_pearson_r2: Mapping[str, float] = field(default_factory=dict)
    emg_rmse: Mapping[str, float] = field(default_factory=dict)
    emg_step_i_pearson_r2: Mapping[str, float] = field(default_factory=dict)
    emg_step_i_rmse: Mapping[str, float] = field(default_factory=dict)
    emg_measured: Mapping[str, bool] = field(default_factory=dict)
    emg_used: bool = True

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (JSON-ready)."""
        return {f.name: (dict(v) if isinstance(v := getattr(self, f.name), Mapping) else v)
                for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class Calibration:
    """A calibrated model: fitted parameters, settings, metrics and time series.

    Attributes
    ----------
    gait : Gait
        The gait cycle calibrated on.
    muscles : MuscleSet
        Fitted muscle parameters (force scales m / n, step-I optimal fiber lengths and the
        tendon slack lengths recomputed from them).
    geometry : HipGeometry or PathGeometry
        The paper's lever-arm geometry with the fitted β⁰, or the anatomical model's path
        geometry (nothing fitted).
    settings : CalibrationSettings
    step_h : StepHParameters
        The step-H unknowns (β⁰, m, n and, for the improved variant, delay, gains, baselines).
    metrics : CalibrationMetrics
    timeseries : xarray.Dataset
        Per docs/architecture.md "Calibration time series schema".
    """

    gait: Any
    muscles: Any
    geometry: Any
    settings: CalibrationSettings
    step_h: StepHParameters
    metrics: CalibrationMetrics
    timeseries: xr.Dataset = field(repr=False)
    start_muscles: Any = field(default=None, repr=False)

    # ---- persistence ------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the settings, fitted parameters, starting parameters and the gait."""
        return {
            "format": "exotendon.calibration",
            "format_version": 1,
            "settings": self.settings.to_dict(),
            "step_h": to_jsonable(self.step_h, nan="keep"),
            "muscles": self.muscles.to_dict(),
            "start_muscles": self.start_muscles.to_dict(),
            "geometry": self.geometry.to_dict(),
            "gait": to_jsonable(self.gait, nan="keep"),
            "metrics": self.metrics.as_dict(),
        }

    def save(self, path: str | Path) -> Path:
        """Write the calibration to a JSON file (floats round-trip exactly).

        The time series are not stored; :meth:`load` recomputes them from the parameters.
        """
        path = Path(path)
        path.write_text(json.dumps(to_jsonable(self.to_dict(), nan="keep"), indent=1))
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Calibration":
        """Read a calibration written by :meth:`save` (JSON).

        The fitted parameters and settings are restored exactly; the time series and metrics
        are recomputed from them (no optimization is run).
        """
        path = Path(path)
        data = read_calibration_json(path)  # the whole file checked against its schema (exotendon.schemas)
        from ..gait import Gait

        missing = [k for k in ("settings", "step_h", "muscles", "start_muscles", "geometry", "gait")
                   if k not in data]
        if missing:
            raise ParameterError(f"{path}: no {missing[0]!r} section; expected a file written by Calibration.save")
        settings = CalibrationSettings.from_dict(data["settings"])
        step_h = _from_jsonable(StepHParameters, data["step_h"])
        muscles = MuscleSet.from_dict(data["muscles"])
        start = MuscleSet.from_dict(data["start_muscles"])
        geometry = geometry_from_dict(data["geometry"])
        gait = _from_jsonable(Gait, data["gait"])
        problem = Problem.build(gait, settings, muscles_h=start, geometry=geometry)
        # the problem's settings: the anatomy follows the saved geometry
        return assemble(problem, problem.settings, step_h, muscles)


@dataclass(frozen=True)
class SeedSpread:
    """Metrics of the same calibration repeated over optimizer seeds.

    ``mean`` and ``sd`` (sample SD, ddof = 1; 0 for one seed) are over the seeds: the ± of a
    reported number is the spread caused by the stochastic global optimizer alone (same data,
    same model), not a between-subject or between-trial spread.
    """

    seeds: tuple[int, ...]
    calibrations: tuple[Calibration, ...] = field(repr=False)
    mean: Mapping[str, float]
    sd: Mapping[str, float]

    def to_dataset(self) -> xr.Dataset:
        """Per-seed scalar metrics as an ``xarray.Dataset`` (dim ``seed``)."""
        data = {k: ("seed", [scalar_metrics(c)[k] for c in self.calibrations]) for k in self.mean}
        return xr.Dataset(data, coords={"seed": list(self.seeds)})


@dataclass(frozen=True)
class VariantComparison:
    """The paper and improved variants calibrated on the same gait, side by side."""

    paper: Calibration
    improved: Calibration

    def table(self) -> xr.Dataset:
        """Scalar metrics of both variants (dim ``variant``)."""
        rows = [scalar_metrics(self.paper), scalar_metrics(self.improved)]
        return xr.Dataset({k: ("variant", [r[k] for r in rows]) for k in rows[0]},
                          coords={"variant": ["paper", "improved"]})


def scalar_metrics(cal: Calibration) -> dict[str, float]:
    """Scalar metrics of a calibration, per-muscle ones as ``<metric>_<muscle>``."""
    m = cal.metrics
    out = {
        "joint_r2": m.joint_r2,
        "joint_pearson_r2": m.joint_pearson_r2,
        "joint_rmse": m.joint_rmse,
        "metabolic_energy": m.metabolic_energy,
        "metabolic_rate": m.metabolic_rate,
    }
    for name in cal.muscles.names:
        out[f"activation_r2_{name}"] = m.activation_r2[name]
        out[f"activation_pearson_r2_{name}"] = m.activation_pearson_r2[name]
        out[f"activation_rmse_{name}"] = m.activation_rmse[name]
        out[f"activation_emg_pearson_r2_{name}"] = m.activation_emg_pearson_r2[name]
        for key in ("emg_pearson_r2", "emg_rmse", "emg_step_i_pearson_r2", "emg_step_i_rmse"):
            out[f"{key}_{name}"] = getattr(m, key).get(name, math.nan)
    return out


def _from_jsonable(cls: type, data: Mapping[str, Any]) -> Any:
    """Rebuild a (nested) frozen dataclass from :func:`_to_jsonable` output.

    Field kinds are taken from the class's type hints where they name a dataclass, a tuple or an
    array; everything else is passed as read.
    """
    import typing

    try:
        hints = typing.get_type_hints(cls)
    except Exception:  # noqa: BLE001 - forward references we cannot resolve: fall back to raw
        hints = {}
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name not in data or not f.init:
            continue
        kwargs[f.name] = _coerce(hints.get(f.name, Any), data[f.name])
    return cls(**kwargs)


def _coerce(hint: Any, value: Any) -> Any:
    import types
    import typing

    if value is None:
        return None
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(arg, value)
            except (TypeError, ValueError, ExotendonError):
                continue
        return value
    if isinstance(hint, type) and dataclasses.is_dataclass(hint) and isinstance(value, Mapping):
        return _from_jsonable(hint, value)
    if hint is np.ndarray or (isinstance(hint, type) and issubclass(hint, np.ndarray)):
        return np.asarray(value, dtype=float)
    if origin is tuple or hint is tuple:
        if args and len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v) for v in value)
        if args:
            return tuple(_coerce(a, v) for a, v in zip(args, value))
        return tuple(_coerce(Any, v) if not isinstance(v, list) else tuple(v) for v in value)
    if origin in (Mapping, dict) or hint in (Mapping, dict) or (
        origin is not None and isinstance(origin, type) and issubclass(origin, Mapping)
    ):
        vt = args[1] if len(args) == 2 else Any
        return {k: _coerce(vt, v) for k, v in value.items()}
    if isinstance(value, list) and hint is Any:
        return np.asarray(value, dtype=float) if all(isinstance(v, (int, float, list)) for v in value) else value
    return value


def step_h_parameters(problem: Problem, x: np.ndarray) -> StepHParameters:
    u = unpack(problem, x[:, None])
    i_m, i_n = problem.scale_rows
    extra = {}
    if problem.n_subject_factors:
        extra = {k: tuple(u[k][0]) for k in ("strength", "l0_factor", "slack_factor")}
    delay = np.asarray(u["delay"][0], dtype=float)
    if delay.ndim:  # test_curves = "emg": one delay per muscle
        extra["delays"] = tuple(float(v) for v in delay)
    if problem.n_shape:
        extra["shape_factor"] = tuple(float(v) for v in u["shape"][0])
    return StepHParameters(
        beta0=tuple(u["beta0"][0]), flexor_scale=float(x[i_m]), extensor_scale=float(x[i_n]),
        delay=float(delay.mean()) if delay.ndim else float(delay), gain=tuple(u["gain"][0]), offset=tuple(u["offset"][0]), **extra,
    )


def x_of(problem: Problem, h: StepHParameters) -> np.ndarray:
    x = [*h.beta0, h.flexor_scale, h.extensor_scale]
    if problem.settings.variant == "improved":
        x += [*(h.delays if problem.settings.test_curves == "emg" else (h.delay,)), *h.gain, *h.offset]
        if problem.n_shape:
            x += list(h.shape_factor) if h.shape_factor else [0.0] * problem.n_shape
    if problem.n_subject_factors:
        x += [*h.strength, *h.l0_factor, *h.slack_factor]
    return np.asarray(x, dtype=float)


def align_with_geometry(muscles, geometry):
    """Tendon slack lengths that put each fiber at l0 in the neutral posture of ``geometry``.

    L_s = L⁰_MT − l0 cos α0 (docs/science.md) with L⁰_MT the geometry's neutral MTU length.  A muscle set
    built with another L⁰_MT (e.g. a different literature lumping) would give the rigid tendon a
    fiber length that is not l0 at neutral (or negative), so the calibration always aligns L_s to
    the geometry it calibrates; l0, α0 and F_max are kept.
    """
    lmt0 = np.asarray(geometry.neutral_mtu_length, dtype=float)
    if muscles.names != geometry.names:
        raise ParameterError(
            f"muscles {muscles.names} and geometry muscles {geometry.names} differ; expected the same "
            "muscles in the same order"
        )
    out = muscles
    for j, name in enumerate(muscles.names):
        p = muscles[name]
        slack = float(lmt0[j] - p.optimal_fiber_length * math.cos(p.pennation_angle))
        if not slack > 0.0:
            raise ParameterError(
                f"{name}: neutral MTU length {lmt0[j]:.4g} m of the geometry leaves tendon slack "
                f"length {slack:.4g} m; expected l0·cos(α0) < L⁰_MT"
            )
        out = out.replace_muscle(name, tendon_slack_length=slack)
    return out


def step_h_muscles(muscles_h, h: StepHParameters):
    """Starting set with the step-H force scales (m or n, times the strength factor) and, for the
    subject anatomy, the step-H l0 and tendon slack factors."""
    fitted = muscles_h.with_force_scales(flexor=h.flexor_scale, extensor=h.extensor_scale)
    if not h.strength:
        return fitted
    for name, k, fl, fs in zip(fitted.names, h.strength, h.l0_factor, h.slack_factor):
        p = fitted[name]
        fitted = fitted.replace_muscle(name, force_scale=p.force_scale * k,
                                       optimal_fiber_length=p.optimal_fiber_length * fl,
                                       tendon_slack_length=p.tendon_slack_length * fs)
    return fitted


def fitted_muscles(muscles_h, h: StepHParameters, l0: np.ndarray):
    """Starting set with the fitted force scales and l0 (tendon slack recomputed, keeping the
    step-H neutral MTU length)."""
    fitted = step_h_muscles(muscles_h, h)
    return fitted.with_optimal_fiber_lengths({name: float(v) for name, v in zip(fitted.names, l0)})


def assemble(problem: Problem, settings: CalibrationSettings, h: StepHParameters, fitted) -> Calibration:
    """Evaluate the fitted model and package it (used by calibrate and by load)."""
    x = x_of(problem, h)
    fwd = step_h_forward(problem, x[:, None])
    lmt, force = fwd["mtu_length"][0], fwd["force"][0]
    model = fwd["model"][0]
    state = _muscle.inverse_dynamics(
        lmt, force, fitted.arrays(), stride_time=problem.gait.stride_time, curves=problem.curves,
        tendon=settings.tendon, pennation=settings.pennation, mtu_velocity=fwd["mtu_velocity"][0],
    )
    b = np.asarray(state.activation, dtype=float)
    p_me = np.asarray(state.metabolic_power, dtype=float)
    test = problem.test_activation
    a_h = fwd["activation"][0]
    joint = fit_metrics(model, problem.target)
    names = fitted.names
    per = {name: fit_metrics(b[j], a_h[j]) for j, name in enumerate(names)}
    emg = {name: fit_metrics(b[j], test.values[j]).pearson_r2 for j, name in enumerate(names)}
    ref = processed_emg(test.values, problem.gait.stride_time)
    vs_h = {name: fit_metrics(a_h[j], ref[j]) for j, name in enumerate(names)}
    vs_i = {name: fit_metrics(b[j], ref[j]) for j, name in enumerate(names)}
    energy = float(cycle_integral(p_me.sum(axis=0), problem.gait.stride_time))
    feasible = {name: bool(b[j].min() >= -ACTIVATION_TOLERANCE and b[j].max() <= 1 + ACTIVATION_TOLERANCE)
                for j, name in enumerate(names)}
    metrics = CalibrationMetrics(
        joint_r2=joint.r2, joint_pearson_r2=joint.pearson_r2, joint_rmse=joint.rmse,
        activation_r2={k: v.r2 for k, v in per.items()},
        activation_pearson_r2={k: v.pearson_r2 for k, v in per.items()},
        activation_rmse={k: v.rmse for k, v in per.items()},
        activation_emg_pearson_r2=emg,
        metabolic_energy=energy,
        metabolic_rate=energy / float(problem.gait.stride_time) / settings.model_mass,
        hip_rmse_step_h=joint.rmse,
        activation_feasible=feasible,
        n_unknowns_h=int(x.size),
        **_emg_metrics(vs_h, vs_i, has_emg(problem.gait)),
        emg_measured={name: bool(v) for name, v in zip(names, test["measured"].values)},
        emg_used=has_emg(problem.gait),
    )
    geometry = (problem.geometry.with_beta(np.asarray(h.beta0, dtype=float)) if problem.n_beta
                else problem.geometry)  # a path-model geometry has nothing calibrated
    ts = calibration_timeseries(problem, settings, fwd, state, model, b, p_me)
    ts["processed_emg"] = xr.Variable(("muscle", "cycle"), ref, attrs={
        "units": "1", "long_name": "processed EMG envelope (baseline removed, peak-normalized, delayed)",
        "delay_s": EMG_REFERENCE_DELAY})
    return Calibration(gait=problem.gait, muscles=fitted, geometry=geometry, settings=settings,
                       step_h=h, metrics=metrics, timeseries=ts, start_muscles=problem.muscles_h)


def _emg_metrics(vs_h, vs_i, used: bool) -> dict[str, dict[str, float]]:
    """The model-against-EMG metrics; empty mappings when no EMG was used (nothing to compare)."""
    if not used:
        return {k: {} for k in ("emg_pearson_r2", "emg_rmse", "emg_step_i_pearson_r2", "emg_step_i_rmse")}
    return {"emg_pearson_r2": {k: v.pearson_r2 for k, v in vs_h.items()},
            "emg_rmse": {k: v.rmse for k, v in vs_h.items()},
            "emg_step_i_pearson_r2": {k: v.pearson_r2 for k, v in vs_i.items()},
            "emg_step_i_rmse": {k: v.rmse for k, v in vs_i.items()}}


def _crosstalk_flags(report) -> dict[str, Any]:
    """JSON-ready crosstalk / baseline flags of :func:`exotendon.emg.crosstalk_report`
    (``CrosstalkReport.to_dict``: flagged channels, every pair with its neighbour, window and r,
    floors, thresholds), or {} without a check (no EMG)."""
    return {} if report is None else report.to_dict()


def calibration_timeseries(problem, settings, fwd, state, model, b, p_me) -> xr.Dataset:
    """The calibration time series (docs/architecture.md, "Calibration time series schema")."""
    test = problem.test_activation
    muscles = problem.muscles_h
    mass = settings.model_mass
    mc = ("muscle", "cycle")

    def var(dims, values, units, long_name, **extra):
        return xr.Variable(dims, np.asarray(values, dtype=float), attrs={"units": units, "long_name": long_name, **extra})

    data = {
        "measured_hip_moment": var("cycle", problem.target, "N·m/kg", "measured hip moment (flexion +)"),
        "model_hip_moment": var("cycle", model, "N·m/kg", "model net hip moment M_mo / model mass (flexion +)"),
        "passive_moment": var("cycle", problem.passive / mass, "N·m/kg", "passive hip moment M_p / model mass"),
        "muscle_moment": var(mc, fwd["muscle_moment"][0], "N·m", "muscle hip moment (flexion +)"),
        "test_activation": var(mc, test.values, "1", "test activation (peak-normalized EMG)",
                               source=json.dumps(test.attrs["source"])),
        "activation": var(mc, b, "1", "step-I activation b(t) (compliant-tendon inverse)"),
        "step_h_activation": var(mc, fwd["activation"][0], "1", "activation prescribed in step H"),
        "mtu_force": var(mc, fwd["force"][0], "N", "MTU force (step H, rigid tendon)"),
        "mtu_length": var(mc, fwd["mtu_length"][0], "m", "MTU length"),
        "fiber_length": var(mc, state.fiber_length, "m", "fiber length (step I)"),
        "fiber_velocity": var(mc, state.fiber_velocity, "m/s", "fiber velocity (lengthening +)"),
        "metabolic_power": var(mc, p_me, "W", "metabolic power (Krishnaswamy 2011 form)"),
        "total_metabolic_power": var("cycle", p_me.sum(axis=0), "W", "total metabolic power"),
    }
    t = np.asarray(problem.gait.time, dtype=float)
    return xr.Dataset(
        data,
        coords={"muscle": list(muscles.names), "cycle": test["cycle"].values, "time": ("cycle", t),
                "measured": ("muscle", test["measured"].values),
                "hip_action": ("muscle", list(muscles.hip_action)),
                "crosses_knee": ("muscle", muscles.crosses_knee)},
        attrs={"variant": settings.variant, "objective": settings.objective, "seed": settings.seed,
               "curves": settings.curves, "tendon": settings.tendon, "pennation": settings.pennation,
               "model_mass": settings.model_mass, "stride_time": float(problem.gait.stride_time),
               "provenance": str(getattr(problem.gait, "provenance", "")),
               "test_curves": settings.test_curves,
               "unmeasured_curves": settings.unmeasured_curves,
               "emg_crosstalk": json.dumps(_crosstalk_flags(problem.crosstalk))},
    )
