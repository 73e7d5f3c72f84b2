"""One model evaluation of the sensitivity study: the calibrated model with its parameters
perturbed (no recalibration), swept with the seed rule (docs/population.md).

Two kinds of perturbation, in this order:

1. ``electromechanical_delay`` changes what the calibration *infers*: the EMG envelopes are
   shifted periodically by (target − calibrated delay) and the model is re-evaluated through the
   calibration's own file format (:meth:`~exotendon.calibration.Calibration.to_dict` edited and
   read back with :meth:`~exotendon.calibration.Calibration.load`, which recomputes the step-H
   forces and step-I states from the parameters without optimizing). The muscle moments that
   share the hip moment follow the delayed activations; the joint fit changes (``joint_r2``).
2. The muscle parameters and the geometry change what it takes to *produce* those muscle
   moments: F_max (``strength_<m>``, the PCSA), l0 (``l0_<m>``), tendon slack length
   (``slack_<m>``), every tendon's strain at F_max (``tendon_strain``) and every moment arm
   (``moment_arm_scale``: each non-constant term of each MTU-length polynomial × the factor, so
   the length excursions scale with the arms). Each muscle keeps its calibrated hip moment; its
   force is that moment over the new moment arm, and the fiber state, activation and energy
   follow from the compliant inverse dynamics with the new parameters, as in the sweep. (Applied
   to the forward model instead, a ×1.5 strength would change the model's hip moment itself:
   joint r² down to −5 on a trial run, a model that no longer walks the measured gait.)

``engagement_angle`` is the spring's θe.

Outputs per sample: ``optimal_stiffness`` J* [N·m/rad] (zoomed continuous search,
:mod:`exotendon.population.energy_map`), ``saving_at_optimum`` [%] (energy saved at J* vs
J = 0), ``energy_at_zero`` [J], ``muscle_energy_change`` [J] per muscle at the fixed stiffness
(E_m(J_fix) − E_m(0)), the re-evaluated model's ``joint_r2`` against the measured moment and
``feasible_at_zero``, the share of cycle samples whose activation at J = 0 is within [0, 1] (a
perturbed model that needs a > 1 somewhere cannot produce its moments there).

Examples
--------
>>> from exotendon.global_sensitivity.inputs import default_inputs
>>> nominal = {"muscles": {"muscles": [{"name": "iliopsoas", "pcsa": 0.003}]},
...            "start_muscles": {"muscles": []}, "step_h": {"delay": 0.05}}
>>> perturbed_dict(nominal, default_inputs()[:1], [1.5])["muscles"]["muscles"][0]["pcsa"]
0.0045
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import tempfile
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr

from ..calibration import Calibration
from ..cluster import ERROR_WIDTH, error_text
from ..emg import delay_envelopes
from ..errors import ParameterError
from ..geometry import PathGeometry
from ..paths import PathSet
from ..population.energy_map import energy_map
from .inputs import SensitivityInput

__all__ = ["perturbed_dict", "perturbed_calibration", "evaluate_rows", "OUTPUTS", "ERROR_WIDTH"]

#: Scalar outputs of one sample (besides the per-muscle ``muscle_energy_change``).
OUTPUTS = ("optimal_stiffness", "saving_at_optimum", "energy_at_zero", "joint_r2", "feasible_at_zero")
#: The sensitivity's J* search (:func:`~exotendon.population.energy_map.energy_map` ``zoom``): one
#: pass of 41 stiffnesses over the two grid steps around the grid minimum (1 N·m/rad apart on
#: the default 20 N·m/rad grid), then the parabola vertex; within 0.5 N·m/rad of the sweep's
#: continuous optimum (tests/unit/test_sensitivity.py).
SENSITIVITY_ZOOM = (1, 41)
#: The delay is applied in steps of this [s] (each worker re-evaluates the calibration once per
#: step, :func:`perturbed_calibration`): 0.5 ms at most off the sampled value, 1/180 of its range.
DELAY_RESOLUTION = 0.001
#: Re-evaluated (delayed) calibrations kept per worker process.
_CACHE_SIZE = 256
#: (id of the nominal dict, delay step) -> (that dict, kept alive so that its id is not reused;
#: the re-evaluated calibration)
_DELAYED: dict[tuple[int, int], tuple[Mapping[str, Any], Calibration]] = {}


def _scale_muscle(record: dict, key: str, factor: float) -> None:
    record[key] = float(record[key]) * factor


def perturbed_dict(nominal: Mapping[str, Any], inputs: Sequence[SensitivityInput], values: Any) -> dict:
    """``Calibration.to_dict()`` of the nominal calibration with ``values`` applied (a copy): the
    forward-model form of every perturbation (:func:`perturbed_calibration` uses it for the
    delay only)."""
    d = copy.deepcopy(dict(nominal))
    values = np.asarray(values, dtype=float)
    sets = [d["muscles"]["muscles"], d["start_muscles"]["muscles"]]
    key_of = {"strength": "pcsa", "l0": "optimal_fiber_length", "slack": "tendon_slack_length"}
    for spec, v in zip(inputs, values):
        if spec.kind in key_of:
            for records in sets:
                for r in records:
                    if r["name"] == spec.muscle:
                        _scale_muscle(r, key_of[spec.kind], float(v))
        elif spec.kind == "tendon_strain":
            for records in sets:
                for r in records:
                    r["tendon_strain_at_one_norm_force"] = float(v)
        elif spec.kind == "moment_arm_scale":
            geometry = d["geometry"]
            if geometry.get("kind") != "path_model":
                raise ParameterError("moment_arm_scale needs the subject anatomy (a path-model geometry)")
            for p in geometry["paths"]:
                p["coefficients"] = [c if tuple(e) == (0, 0) else c * float(v)
                                     for e, c in zip(p["exponents"], p["coefficients"])]
        elif spec.kind == "electromechanical_delay":
            gait = d["gait"]
            period = float(gait["stride_time"])
            shift = math.fmod(float(v) - float(d["step_h"]["delay"]), period) % period
            names = list(gait["emg"])
            if names and shift > 0.0:
                e = np.array([gait["emg"][n] for n in names], dtype=float)
                shifted = delay_envelopes(e, shift, period)
                gait["emg"] = {n: shifted[i].tolist() for i, n in enumerate(names)}
    return d


def _delayed(nominal: Mapping[str, Any], inputs: Sequence[SensitivityInput], values: np.ndarray,
             folder: Path | None) -> Calibration:
    """The nominal model re-evaluated with the sample's electromechanical delay (rounded to
    :data:`DELAY_RESOLUTION`; cached per nominal object and delay step)."""
    keep = [(i, round(float(v) / DELAY_RESOLUTION)) for i, v in zip(inputs, values)
            if i.kind == "electromechanical_delay"]
    key = (id(nominal), keep[0][1] if keep else -1)
    if key not in _DELAYED:
        d = perturbed_dict(nominal, [i for i, _ in keep], [k * DELAY_RESOLUTION for _, k in keep])
        with tempfile.TemporaryDirectory(dir=folder) as tmp:
            path = Path(tmp) / "calibration.json"
            path.write_text(json.dumps(d))
            if len(_DELAYED) >= _CACHE_SIZE:
                _DELAYED.clear()
            _DELAYED[key] = (nominal, Calibration.load(path))
    return _DELAYED[key][1]


def _scaled_geometry(geometry: Any, factor: float) -> Any:
    paths = tuple(dataclasses.replace(p, coefficients=tuple(c if tuple(e) == (0, 0) else c * factor
                                                          for e, c in zip(p.exponents, p.coefficients)))
                  for p in geometry.paths.paths)
    return dataclasses.replace(geometry, paths=PathSet(paths))


def perturbed_calibration(nominal: Mapping[str, Any], inputs: Sequence[SensitivityInput], values: Any,
                          folder: Path | None = None) -> Calibration:
    """The perturbed model (module docstring): a :class:`Calibration` the sweep can read."""
    values = np.asarray(values, dtype=float)
    cal = _delayed(nominal, inputs, values, folder)
    muscles, geometry = cal.muscles, cal.geometry
    field_of = {"strength": "pcsa", "l0": "optimal_fiber_length", "slack": "tendon_slack_length"}
    for spec, v in zip(inputs, values):
        if spec.kind in field_of:
            key = field_of[spec.kind]
            muscles = muscles.replace_muscle(spec.muscle, **{key: getattr(muscles[spec.muscle], key) * float(v)})
        elif spec.kind == "tendon_strain":
            for name in muscles.names:
                muscles = muscles.replace_muscle(name, tendon_strain_at_one_norm_force=float(v))
        elif spec.kind == "moment_arm_scale":
            if not isinstance(geometry, PathGeometry):
                raise ParameterError("moment_arm_scale needs the subject anatomy (a path-model geometry)")
            geometry = _scaled_geometry(geometry, float(v))
    ts = cal.timeseries
    arm_hip = np.asarray(geometry.moment_arms(cal.gait.hip_angle, cal.gait.knee_angle)[0], dtype=float)
    force = np.asarray(ts["muscle_moment"].values, dtype=float) / arm_hip  # each muscle keeps its moment
    ts = ts.drop_vars([v for v in ("mtu_length",) if v in ts]).assign(
        mtu_force=(ts["mtu_force"].dims, force, ts["mtu_force"].attrs))
    return dataclasses.replace(cal, muscles=muscles, geometry=geometry, timeseries=ts)


def _angle(inputs: Sequence[SensitivityInput], values: np.ndarray) -> float:
    for spec, v in zip(inputs, values):
        if spec.kind == "engagement_angle":
            return float(v)
    return 0.0


def evaluate_rows(rows: Sequence[Sequence[float]], nominal: Mapping[str, Any], inputs: Sequence[SensitivityInput],
                  grid: Any, fixed_stiffness: float) -> xr.Dataset:
    """Evaluate sample rows (input values in their units): one Dataset along ``sample``.

    Parameters
    ----------
    rows : sequence of (D,)
        Input values (already transformed, :func:`~exotendon.global_sensitivity.inputs.to_values`).
    nominal : mapping
        ``Calibration.to_dict()`` of the nominal calibration.
    inputs : sequence of SensitivityInput
    grid : array_like (K,)
        Stiffness grid [N·m/rad] from 0 (must hold ``fixed_stiffness``).
    fixed_stiffness : float
        J_fix [N·m/rad] of ``muscle_energy_change``.

    Returns
    -------
    xarray.Dataset
        Dims ``sample``, ``muscle``; the :data:`OUTPUTS`, ``muscle_energy_change`` and ``error``
        (empty, or why the sample could not be evaluated; its outputs are then NaN).
    """
    grid = np.asarray(grid, dtype=float)
    k_fix = int(np.flatnonzero(np.isclose(grid, fixed_stiffness))[0])
    names = [m["name"] for m in nominal["muscles"]["muscles"]]
    n = len(rows)
    out = {k: np.full(n, np.nan) for k in OUTPUTS}
    change = np.full((n, len(names)), np.nan)
    errors = np.full(n, "", dtype=f"<U{ERROR_WIDTH}")
    for s, row in enumerate(rows):  # one model per sample: its kernel calls are vectorized over J
        values = np.asarray(row, dtype=float)
        try:
            cal = perturbed_calibration(nominal, inputs, values)
            m = energy_map(cal, grid, [_angle(inputs, values)], zoom=SENSITIVITY_ZOOM)
        except (ArithmeticError, ValueError, RuntimeError, ParameterError) as exc:
            errors[s] = error_text(exc)
            continue
        out["optimal_stiffness"][s] = m.optimum_stiffness[0]
        out["saving_at_optimum"][s] = m.optimum_saving_percent[0]
        out["energy_at_zero"][s] = m.reference
        out["joint_r2"][s] = cal.metrics.joint_r2
        out["feasible_at_zero"][s] = m.feasible_fraction[0, 0]
        change[s] = m.muscle[0, k_fix] - m.muscle[0, 0]
    units = {"optimal_stiffness": "N·m/rad", "saving_at_optimum": "%", "energy_at_zero": "J", "joint_r2": "1",
             "feasible_at_zero": "1"}
    data = {k: xr.Variable(("sample",), v, {"units": units[k]}) for k, v in out.items()}
    data["muscle_energy_change"] = xr.Variable(("sample", "muscle"), change, {"units": "J"})
    data["error"] = xr.Variable(("sample",), errors)
    return xr.Dataset(data, coords={"muscle": names})
