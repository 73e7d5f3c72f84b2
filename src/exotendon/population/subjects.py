"""Virtual subjects: drawing them, and evaluating one (calibrate, map the spring) — pure
functions, separate from the distributed runner (docs/population.md).

Subject i is drawn from ``numpy.random.default_rng([seed, i])`` alone, so it is the same in a
population of any size and in any order of evaluation:

* height ~ N(:data:`~exotendon.population.settings.HEIGHT_MEAN`, SD) truncated, mass = BMI × h²
  with BMI ~ N(BMI_MEAN, SD) truncated;
* a gait template, uniformly among :func:`~exotendon.population.sources.gait_templates`,
  rescaled to the subject (:func:`~exotendon.population.sources.rescale`);
* per muscle, log-normal multipliers of F_max, l0 and tendon slack of the starting anatomy.

Evaluating a subject (:func:`evaluate_subjects`): the calibration's default anatomy rule scales
its template model (rajagopal2016) to the subject's height and mass (no shipped anatomy matches
a virtual cycle; :mod:`exotendon.anatomical_model`); the multipliers are applied to those
muscles; :func:`exotendon.calibration.calibrate` fits the subject (a short differential
evolution, ``PopulationSettings.popsize`` / ``maxiter``: docs/population.md compares it with the
full calibration); :func:`~exotendon.population.energy_map.energy_map` gives the seed-rule
energy over the stiffness × engagement-angle grid and J* at θe = 0. A subject whose reading,
calibration or sweep fails is recorded with its error; its numbers are NaN.

Examples
--------
>>> from exotendon.population.settings import PopulationSettings
>>> a = draw_subjects(PopulationSettings(subjects=3), n_templates=12)
>>> b = draw_subjects(PopulationSettings(subjects=5), n_templates=12)
>>> a[2] == b[2], 1.5 <= a[0].height <= 1.95
(True, True)
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import xarray as xr

from ..anatomical_model import anatomical_model
from ..calibration import CalibrationSettings, ModelSettings, calibrate
from ..cluster import ERROR_WIDTH, error_text
from ..errors import ExotendonError
from ..names import MUSCLES
from .energy_map import energy_map
from .settings import (
    BMI_MEAN, BMI_RANGE, BMI_SD, HEIGHT_MEAN, HEIGHT_RANGE, HEIGHT_SD, LENGTH_SD, SLACK_SD, STRENGTH_SD,
    PopulationSettings,
)
from .sources import GaitTemplate, rescale

__all__ = ["SubjectSpec", "draw_subjects", "evaluate_subjects", "subject_template", "ERROR_WIDTH", "SCALARS"]

#: Per-subject scalar results (besides the inputs and the map).
SCALARS = ("optimal_stiffness", "saving_at_optimum", "energy_at_zero", "joint_r2", "calibration_time")


@dataclass(frozen=True)
class SubjectSpec:
    """One virtual subject (inputs only).

    Attributes
    ----------
    index : int
    height : float
        m.
    mass : float
        kg.
    template : int
        Index of its gait template.
    strength, l0, slack : tuple of float
        Per-muscle multipliers of the starting anatomy's F_max, l0, tendon slack length.
    """

    index: int
    height: float
    mass: float
    template: int
    strength: tuple[float, ...]
    l0: tuple[float, ...]
    slack: tuple[float, ...]


def _truncated_normal(rng: np.random.Generator, mean: float, sd: float, bounds: tuple[float, float]) -> float:
    while True:  # rejection: the bounds hold ≥ 95 % of the mass here
        x = float(rng.normal(mean, sd))
        if bounds[0] <= x <= bounds[1]:
            return x


def draw_subjects(settings: PopulationSettings, n_templates: int, muscles: int = len(MUSCLES)) -> list[SubjectSpec]:
    """The ``settings.subjects`` virtual subjects (module docstring)."""
    out = []
    for i in range(settings.subjects):
        rng = np.random.default_rng([settings.seed, i])
        height = _truncated_normal(rng, HEIGHT_MEAN, HEIGHT_SD, HEIGHT_RANGE)
        bmi = _truncated_normal(rng, BMI_MEAN, BMI_SD, BMI_RANGE)
        template = int(rng.integers(n_templates))
        factors = [tuple(float(v) for v in np.exp(rng.normal(0.0, sd, muscles)))
                   for sd in (STRENGTH_SD, LENGTH_SD, SLACK_SD)]
        out.append(SubjectSpec(i, height, bmi * height**2, template, *factors))
    return out


def subject_template(spec: SubjectSpec, templates: Sequence[GaitTemplate]) -> GaitTemplate:
    """The gait template of ``spec``."""
    return templates[spec.template]


def _subject_muscles(gait: Any, spec: SubjectSpec) -> Any:
    muscles, _, _ = anatomical_model(gait)
    for name, k, f, s in zip(muscles.names, spec.strength, spec.l0, spec.slack):
        p = muscles[name]
        muscles = muscles.replace_muscle(name, pcsa=p.pcsa * k, optimal_fiber_length=p.optimal_fiber_length * f,
                                         tendon_slack_length=p.tendon_slack_length * s)
    return muscles


def evaluate_subjects(specs: Sequence[SubjectSpec], templates: Sequence[GaitTemplate],
                      settings: PopulationSettings, model: ModelSettings | None = None) -> xr.Dataset:
    """Calibrate and map each subject of ``specs``: one Dataset along ``subject``.

    Parameters
    ----------
    specs : sequence of SubjectSpec
    templates : sequence of GaitTemplate
    settings : PopulationSettings
        The calibration's ``popsize``/``maxiter`` and the map grid.
    model : ModelSettings, optional
        The model settings of every calibration (default ``ModelSettings()``).

    Returns
    -------
    xarray.Dataset
        Dims ``subject``, ``engagement_angle`` (T), ``stiffness`` (K): the :data:`SCALARS`,
        ``energy`` (subject, engagement_angle, stiffness) [J], and ``error`` (empty when the
        subject was evaluated).
    """
    grid = settings.stiffness_grid()
    theta = np.deg2rad(settings.engagement_angle_grid_deg())
    n, t, k = len(specs), theta.size, grid.size
    scalars = {name: np.full(n, np.nan) for name in SCALARS}
    energy = np.full((n, t, k), np.nan)
    errors = np.full(n, "", dtype=f"<U{ERROR_WIDTH}")
    cal_settings = CalibrationSettings(popsize=settings.popsize, maxiter=settings.maxiter,
                                       seed=settings.seed)
    model = ModelSettings() if model is None else model
    for s, spec in enumerate(specs):  # one subject per calibration; the maps are vectorized over J
        start = time.perf_counter()
        try:
            gait = rescale(subject_template(spec, templates), spec.height, spec.mass)
            cal = calibrate(gait, cal_settings, model=model, muscles=_subject_muscles(gait, spec))
            scalars["calibration_time"][s] = time.perf_counter() - start
            at_zero = energy_map(cal, grid, [0.0])
            full = energy_map(cal, grid, theta, optimum=False)
        except (ExotendonError, ArithmeticError, ValueError, RuntimeError) as exc:
            errors[s] = error_text(exc)
            continue
        scalars["optimal_stiffness"][s] = at_zero.optimum_stiffness[0]
        scalars["saving_at_optimum"][s] = at_zero.optimum_saving_percent[0]
        scalars["energy_at_zero"][s] = at_zero.reference
        scalars["joint_r2"][s] = cal.metrics.joint_r2
        energy[s] = full.total
    units = {"optimal_stiffness": "N·m/rad", "saving_at_optimum": "%", "energy_at_zero": "J", "joint_r2": "1",
             "calibration_time": "s"}
    data = {name: xr.Variable(("subject",), v, {"units": units[name]}) for name, v in scalars.items()}
    data["energy"] = xr.Variable(("subject", "engagement_angle", "stiffness"), energy, {"units": "J"})
    data["error"] = xr.Variable(("subject",), errors)
    return xr.Dataset(data)
