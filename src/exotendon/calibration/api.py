"""Public entry points of the calibration: :func:`calibrate`, :func:`calibrate_seeds`,
:func:`compare_variants` (docs/calibration.md)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..geometry import HipGeometry
from .problem import Problem, resolve_model, solve_step_h, step_h_forward
from .results import (
    Calibration,
    SeedSpread,
    VariantComparison,
    align_with_geometry,
    assemble,
    fitted_muscles,
    scalar_metrics,
    step_h_muscles,
    step_h_parameters,
)
from .settings import CALIBRATION_STAGES, CalibrationSettings, ModelSettings, ProgressCallback, ProgressReporter
from .step_i import solve_step_i

__all__ = ["calibrate", "calibrate_seeds", "compare_variants", "resolved_inputs", "ResolvedInputs"]


def calibrate(
    gait,
    settings: CalibrationSettings | None = None,
    *,
    model: ModelSettings | None = None,
    muscles=None,
    geometry=None,
    progress: ProgressCallback | None = None,
    variant: str | None = None,
    seed: int | None = None,
) -> Calibration:
    """Calibrate the hip muscle model on a gait cycle (steps H and I, docs/calibration.md).

    Parameters
    ----------
    gait : exotendon.gait.Gait
        Gait cycle: hip/knee angles (rad), hip moment (N·m/kg, flexion +), EMG envelopes.
    settings : CalibrationSettings, optional
        Variant, step-I objective, optimizer seed and settings, EMG map (default
        ``CalibrationSettings()``: improved variant, metabolic objective, seed 0).
    model : ModelSettings, optional
        Curves, tendon, pennation, model mass, anatomy (``"subject"``, the default, or
        ``"paper"``) and the subject's ``osim`` model (default ``settings.model``).
    muscles : MuscleSet, optional
        Starting muscle parameters. Default: with ``anatomy = "subject"`` (the default) the
        subject's anatomy (:func:`exotendon.anatomical_model.anatomical_model`: the cycle's own
        shipped OpenSim model, ``osim`` if named, else a scaled one); with ``anatomy = "paper"``
        ``parameters.luo2022_subject()``. Any number of muscles, with ``geometry`` for the same
        muscles (e.g. both from one muscle table: ``parameters.muscle_set(table)``,
        ``geometry.geometry_from_table(table)``).
    geometry : HipGeometry or PathGeometry, optional
        A lever-arm geometry (its β⁰ are fitted; it implies ``anatomy = "paper"``) or a path
        geometry (nothing fitted). Default from ``anatomy`` as for ``muscles``.
    progress : callable, optional
        ``progress(stage, fraction)``, called after every differential-evolution generation of
        step H, after its polish, after every step-I zoom pass and at the end; ``stage`` is one
        of the names in :data:`CALIBRATION_STAGES`, ``fraction`` in [0, 1] the completed share
        of the whole calibration (non-decreasing, the last call exactly 1.0).  It only observes:
        the result is bit-identical with and without it.  Its return value is ignored.
    variant : {"improved", "paper"}, optional
        Replaces ``settings.variant``: ``calibrate(gait, variant="paper", seed=1)`` is
        ``calibrate(gait, CalibrationSettings(variant="paper", seed=1))``.
    seed : int, optional
        Replaces ``settings.seed`` (optimizer seed). Every other knob (objective, popsize,
        maxiter, tol, emg_map) is a field of ``settings``, e.g.
        ``CalibrationSettings(popsize=4, maxiter=3)`` or
        ``CalibrationSettings.from_options(objective="tracking", tendon="rigid")``.

    Returns
    -------
    Calibration

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> cal = calibrate(load_gait(), variant="paper", seed=1)   # < 1 s; "improved" takes ~1.5 s
    >>> cal.metrics.n_unknowns_h
    8
    >>> round(cal.metrics.joint_r2, 2)    # the 8-unknown paper model fits the real cycle poorly
    0.38
    >>> short = CalibrationSettings(variant="paper", maxiter=5)        # the same, as settings
    >>> calibrate(load_gait(), short, model=ModelSettings(tendon="rigid")).settings.tendon
    'rigid'
    """
    inputs = resolved_inputs(gait, settings, model=model, muscles=muscles, geometry=geometry, variant=variant,
                             seed=seed)
    settings, start, geometry = inputs.settings, inputs.muscles, inputs.geometry
    report = ProgressReporter(progress, CALIBRATION_STAGES)
    problem = Problem.build(gait, settings, muscles_h=start, geometry=geometry)
    x = solve_step_h(problem, report)
    h = step_h_parameters(problem, x)
    fwd = step_h_forward(problem, x[:, None])
    # step I sees the step-H force scales m, n (F_max of the fitted set)
    scaled = step_h_muscles(start, h)
    l0 = solve_step_i(problem, scaled, fwd["mtu_length"][0], fwd["mtu_velocity"][0],
                      fwd["force"][0], fwd["activation"][0], report)
    fitted = fitted_muscles(start, h, l0)
    calibration = assemble(problem, settings, h, fitted)
    report(CALIBRATION_STAGES[-1][0], 1.0)
    return calibration


@dataclass(frozen=True)
class ResolvedInputs:
    """What :func:`calibrate` computes from besides the gait, every default resolved.

    Attributes
    ----------
    settings : CalibrationSettings
        The settings, with the model options, variant and seed applied.
    muscles : object
        The starting muscle parameters of step H (SI units; L_s aligned with the paper's
        geometry where that geometry is used).
    geometry : object
        The hip geometry (``HipGeometry`` for the paper's lever-arm model, else the subject's
        path model).
    """

    settings: CalibrationSettings
    muscles: Any
    geometry: Any


def resolved_inputs(gait, settings: CalibrationSettings | None = None, *, model: ModelSettings | None = None,
                    muscles=None, geometry=None, variant: str | None = None, seed: int | None = None):
    """What :func:`calibrate` computes from, besides ``gait``: a :class:`ResolvedInputs` (settings,
    start muscles, geometry) with every default resolved (the arguments as for :func:`calibrate`,
    without ``progress``).

    Two calls of :func:`calibrate` with the same gait and equal resolved inputs compute the same
    calibration (e.g. ``variant="paper"`` and ``CalibrationSettings(variant="paper")``).

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> inputs = resolved_inputs(load_gait(), variant="paper")
    >>> s = inputs.settings
    >>> s.anatomy, s.test_curves, type(inputs.geometry).__name__     # the paper's model, raw EMG curves
    ('paper', 'raw', 'HipGeometry')
    >>> resolved_inputs(load_gait(), CalibrationSettings(variant="paper")).settings == s
    True
    """
    if settings is not None and not isinstance(settings, CalibrationSettings):
        raise ParameterError(f"settings = {settings!r}; expected a CalibrationSettings or None")
    if model is not None:
        if not isinstance(model, ModelSettings):
            raise ParameterError(f"model = {model!r}; expected a ModelSettings or None")
    options = {k: v for k, v in (("model", model), ("variant", variant), ("seed", seed)) if v is not None}
    settings = CalibrationSettings.from_options(settings, **options) if options or settings is None else settings
    settings, start, geometry = resolve_model(gait, settings, muscles, geometry)
    if isinstance(geometry, HipGeometry):  # the paper's model: L_s from its neutral MTU lengths
        start = align_with_geometry(start, geometry)
    return ResolvedInputs(settings, start, geometry)


_CALIBRATE_KEYWORDS = ("model", "muscles", "geometry", "progress", "variant", "seed")


def _as_calibrate_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """Keywords of :func:`calibrate`, with any settings field given by name (``maxiter=5``,
    ``tendon="rigid"``) folded into ``settings`` (``CalibrationSettings.from_options``)."""
    own = {k: kwargs.pop(k) for k in list(kwargs) if k in _CALIBRATE_KEYWORDS}
    settings = kwargs.pop("settings", None)
    if kwargs:
        settings = CalibrationSettings.from_options(settings, **kwargs)
    return {"settings": settings, **own}


def calibrate_seeds(gait, seeds: Iterable[int] = range(5), **kwargs: Any) -> SeedSpread:
    """Repeat :func:`calibrate` over optimizer seeds and summarize the spread of the metrics.

    Parameters
    ----------
    gait : Gait
    seeds : iterable of int
        Optimizer seeds (default 0…4).
    **kwargs
        Passed to :func:`calibrate` (``seed`` excepted).

    Returns
    -------
    SeedSpread
        ``mean`` and ``sd`` (ddof = 1) over the seeds of every scalar metric (joint R², r²,
        RMSE, per-muscle activation metrics, metabolic energy J and rate W/kg).

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> s = calibrate_seeds(load_gait(), seeds=[0, 1], variant="paper")
    >>> s.seeds
    (0, 1)
    >>> f"{s.mean['metabolic_energy']:.1f} ± {s.sd['metabolic_energy']:.2f} J"
    '334.1 ± 0.00 J'
    """
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise ParameterError("calibrate_seeds got no seeds; expected at least one")
    kwargs = _as_calibrate_kwargs(kwargs)
    cals = tuple(calibrate(gait, seed=s, **kwargs) for s in seeds)
    rows = [scalar_metrics(c) for c in cals]
    mean = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    sd = {k: (float(np.std([r[k] for r in rows], ddof=1)) if len(rows) > 1 else 0.0) for k in rows[0]}
    return SeedSpread(seeds=seeds, calibrations=cals, mean=mean, sd=sd)


def compare_variants(gait, **kwargs: Any) -> VariantComparison:
    """Calibrate the ``paper`` and ``improved`` variants with the same settings.

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> t = compare_variants(load_gait(), maxiter=5).table()   # short runs
    >>> t["variant"].values.tolist()
    ['paper', 'improved']
    >>> t["joint_rmse"].round(2).values.tolist()                # N·m/kg
    [0.24, 0.09]
    """
    kwargs.pop("variant", None)
    kwargs = _as_calibrate_kwargs(kwargs)
    return VariantComparison(paper=calibrate(gait, variant="paper", **kwargs),
                             improved=calibrate(gait, variant="improved", **kwargs))
