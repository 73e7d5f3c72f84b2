"""Design studies the paper did not run: a stiffness × engagement-angle map and a sensitivity study.

Luo et al. (2022) sweep the stiffness J of the elastic external tendon (EET) at one engagement
angle, θ_e = 0 (eq. 20), on one calibration. Two questions are left open:

1. **Where should the spring engage?** :func:`design_map` sweeps J and θ_e together. The spring
   moment is M_J = J max(θ_e − δ, 0) (flexion +, :mod:`exotendon.spring`). A larger θ_e engages the
   spring earlier in hip extension and stores more energy at the same J. The map holds, for every
   (θ_e, J), the total metabolic energy of the four hip muscles, its change vs J = 0, the peak
   assistance moment, the peak elastic energy of the spring, the fraction of infeasible samples
   and the biological hip work, plus the optimum (J*, θ_e*) and the per-θ_e optimum stiffness.
   It is built from :func:`exotendon.stiffness_sweep.sweep`, one vectorized sweep (over the whole
   stiffness grid) per engagement angle, so every cell equals the corresponding sweep exactly.

2. **How much does the answer depend on modelling choices the paper left open?**
   :func:`sensitivity` recalibrates the model under each combination of passive hip moment law
   (the paper names an "M_p" without a law, docs/calibration.md), step-I objective (eq. 19 is ambiguous,
   docs/calibration.md) and calibration variant, sweeps the stiffness in both redistribution modes, and
   reports the joint fit, the energy at J = 0, the optimum stiffness and its metabolic change.

The optimum of the map
    ``optimum_*`` is the grid minimum of ``total_metabolic_energy`` over all (θ_e, J) cells; no
    parabola refinement (the per-θ_e curve ``optimal_stiffness`` is refined by the sweep's rule,
    :func:`exotendon.stiffness_sweep.optimal_stiffness`). Every cell with J = 0, and every θ_e
    below the smallest hip angle of the cycle (the spring never engages), has the J = 0 energy.
    When no cell is below that energy, no spring helps: the optimum is reported as J* = 0 with
    θ_e* = NaN (undefined), not as an arbitrary θ_e. (This needs J = 0 on the grid; on a grid
    without it the best cell is reported even when it costs energy, ``optimum_change_percent``
    ≥ 0 then says so.) ``feasible_optimum_*`` is the same minimum
    restricted to cells whose every sample is feasible (``infeasible_fraction == 0``); it is NaN
    when no such cell exists.

Examples
--------
>>> import numpy as np
>>> from exotendon.gait import load_gait
>>> from exotendon.calibration import calibrate
>>> cal = calibrate(load_gait(), variant="paper")   # < 1 s; the default "improved" takes ~5 s
>>> dm = design_map(cal, np.arange(0, 501, 50), np.deg2rad([-10.0, 0.0, 10.0]))
>>> float(dm["optimum_stiffness"]), round(float(np.rad2deg(dm["optimum_engagement_angle"])), 1)
(50.0, 10.0)
>>> dm["optimum_stiffness"].attrs["on_grid_edge"]     # θe* is the largest angle tried
1
>>> round(float(dm["optimum_change_percent"]), 2)
-10.17
>>> dm["optimal_stiffness"].round(1).values.tolist()  # per θe (continuous J*): later engagement, softer spring
[177.8, 96.4, 73.4]
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from ._design_grid import (
    DEFAULT_ENGAGEMENT_ANGLE,
    MAX_ENGAGEMENT_ANGLE_VALUES,
    DesignSettings,
    check_engagement_angles,
)
from .calibration import DE_MAXITER, DE_POPSIZE, OBJECTIVES, VARIANTS, CalibrationSettings, calibrate
from .errors import ParameterError
from .geometry import PASSIVE_MOMENT_LAWS, HipGeometry
from .numerics import grid_minimum
from .spring import LinearTorsionalSpring, check_stiffness
from .stiffness_sweep import DEFAULT_STIFFNESS, REDISTRIBUTIONS, SweepSettings
from .stiffness_sweep import sweep as _sweep

__all__ = [
    "DEFAULT_ENGAGEMENT_ANGLE",
    "MAX_ENGAGEMENT_ANGLE_VALUES",
    "DesignSettings",
    "design_map",
    "sensitivity",
]

#: Scalar sweep attrs copied into the design-map attrs (the settings of every sweep).
_COPIED_ATTRS = ("redistribution", "spring", "knee_balance", "curves", "tendon", "pennation",
                 "model_mass", "stride_time", "provenance", "max_iterations",
                 "consistency_tolerance", "mdc_window")


def _version() -> str:
    from . import __version__

    return str(__version__)


def _var(dims, values, units: str, long_name: str, **extra) -> xr.Variable:
    return xr.Variable(dims, np.asarray(values), {"units": units, "long_name": long_name, **extra})


def _grid_minimum(energy: np.ndarray, stiffness: np.ndarray, allowed: np.ndarray, reference: float) -> tuple:
    """Grid argmin (i_theta, i_J) of ``energy`` (T, K) over ``allowed`` cells, or None."""
    found = grid_minimum(energy, allowed)
    if found is None:
        return None
    i, k = found
    if not energy[i, k] < reference:
        # no spring beats J = 0: the optimum is "no spring" (J = 0, θ_e undefined), if allowed
        zero = np.flatnonzero(stiffness == 0.0)
        if zero.size and allowed[:, zero[0]].any():
            return (None, int(zero[0]))
    return (int(i), int(k))


def design_map(
    calibration: Any,
    settings: DesignSettings | Any = None,
    engagement_angle: Any = None,
    *,
    stiffness: Any = None,
    sweep: SweepSettings | None = None,
    spring: Any = None,
    redistribution: str | None = None,
    knee_balance: bool | None = None,
) -> xr.Dataset:
    """Metabolic energy and spring loads over a grid of EET stiffness × engagement angle.

    Parameters
    ----------
    calibration : exotendon.calibration.Calibration
        Calibrated model (never modified).
    settings : DesignSettings or array_like, optional
        The engagement-angle grid; default ``DesignSettings()`` (−20°:2°:20°). An array here is
        the stiffness grid (the form ``design_map(cal, stiffness, engagement_angle)``).
    engagement_angle : array_like (T,), optional
        Strictly increasing grid of θ_e [rad] (|θ_e| ≤ π/2), overriding ``settings``.
    stiffness : array_like (K,), optional
        Strictly increasing grid of J [N·m/rad], ≥ 0; default the sweep settings' grid
        (0:10:1000). Include 0 for the J = 0 column (the change vs J = 0 is always computed, as
        in :func:`sweep`).
    sweep : SweepSettings, optional
        Settings of every sweep of the map (grid, redistribution, knee balance, solver knobs).
    spring : exotendon.spring.Spring, optional
        Spring law with an ``engagement_angle`` field, varied by :func:`dataclasses.replace`;
        default :class:`exotendon.spring.LinearTorsionalSpring` (eq. 20).
    redistribution : {"seed", "static_optimization"}, optional
        Overrides the sweep settings: how the muscles share the moment the spring leaves.
    knee_balance : bool, optional
        Overrides the sweep settings. Static optimization only: also balance the measured knee
        moment (:func:`sweep`).

    Returns
    -------
    xarray.Dataset
        Dims ``engagement_angle`` (T, rad; non-index coordinate ``engagement_angle_deg``),
        ``stiffness`` (K, N·m/rad), ``muscle``, ``work``. Variables (every one with ``units`` and
        ``long_name``):

        * ``total_metabolic_energy`` (T, K) J per cycle; ``metabolic_energy`` (T, K, muscle) J;
          ``metabolic_rate`` (T, K) W/kg; ``metabolic_change_percent`` (T, K) % vs J = 0;
        * ``peak_assistance_moment`` (T, K) N·m: max over the cycle of M_J;
        * ``peak_spring_energy`` (T, K) J: max over the cycle of ½ J max(θ_e − δ, 0)², the energy
          the spring stores (and returns) once per cycle; ``spring_positive_work`` (T, K) J;
        * ``infeasible_fraction`` (T, K) 1: fraction of the cycle's samples flagged infeasible by
          the sweep; ``min_activation``, ``max_activation`` (T, K) 1 (as computed);
          ``max_abs_shortfall`` (T, K) N·m;
        * ``joint_work`` (T, K, work) J: biological hip work; ``biological_hip_positive_work``
          (T, K) J;
        * ``optimal_stiffness``, ``optimal_energy``, ``optimal_change_percent``,
          ``optimal_refined`` (T): the sweep's optimum at each θ_e (parabola-refined when
          interior);
        * ``optimum_stiffness`` [N·m/rad], ``optimum_engagement_angle`` [rad],
          ``optimum_energy`` [J], ``optimum_change_percent`` [%], ``optimum_infeasible_fraction``
          (scalars): the grid minimum of the map (module docstring for ties and J* = 0;
          ``optimum_stiffness.attrs["on_grid_edge"]`` is 1 when it lies on the largest J or
          the first/last θ_e, i.e. the grid may be too small);
          ``feasible_optimum_*``: the same over cells without infeasible samples;
        * ``reference_energy`` (scalar) J: the total at J = 0.

        Attrs: ``exotendon_version``, the sweep settings (``redistribution``, ``knee_balance``,
        ``curves``, ``tendon``, ``pennation``, ``model_mass``, ``stride_time``, ``provenance``, …)
        and ``parameters`` (JSON: calibrated parameters and the design grid).

    Raises
    ------
    ParameterError
        Bad grids or redistribution (also anything :func:`sweep` refuses).

    Examples
    --------
    >>> import numpy as np
    >>> from exotendon.gait import load_gait
    >>> from exotendon.calibration import CalibrationSettings, calibrate
    >>> cal = calibrate(load_gait(), CalibrationSettings(variant="paper", maxiter=5))   # a short run
    >>> dm = design_map(cal, [0.0, 100.0], np.deg2rad([0.0, 10.0]))
    >>> dm["total_metabolic_energy"].dims
    ('engagement_angle', 'stiffness')
    >>> dm["peak_spring_energy"].round(2).values.tolist()   # ½ J (θe + 17.5°)² at J = 100
    [[0.0, 4.69], [0.0, 11.56]]
    """
    if settings is not None and not isinstance(settings, DesignSettings):
        if stiffness is not None:
            raise ParameterError("stiffness given twice (positionally and as stiffness=); expected one grid")
        settings, stiffness = None, settings
    design = DesignSettings() if settings is None else settings
    if redistribution is not None and redistribution not in REDISTRIBUTIONS:
        raise ParameterError(f"redistribution = {redistribution!r}; expected one of {REDISTRIBUTIONS}")
    sweep_settings = SweepSettings() if sweep is None else sweep
    if stiffness is None:
        stiffness = sweep_settings.stiffness_grid()
    theta = check_engagement_angles(design.engagement_angle_grid() if engagement_angle is None else engagement_angle)
    base_spring = LinearTorsionalSpring() if spring is None else spring
    if not hasattr(base_spring, "engagement_angle"):
        raise ParameterError(f"spring {type(base_spring).__name__} has no engagement_angle to vary")
    springs = [dataclasses.replace(base_spring, engagement_angle=float(t)) for t in theta]
    # one sweep per engagement angle, each vectorized over the whole stiffness grid
    sweeps = [
        _sweep(calibration, sweep_settings, stiffness=stiffness, spring=sp, redistribution=redistribution,
               knee_balance=knee_balance)
        for sp in springs
    ]
    grid = np.asarray(sweeps[0]["stiffness"].values, dtype=float)
    hip = np.asarray(sweeps[0]["hip_angle"].values, dtype=float)

    def stack(get) -> np.ndarray:
        return np.stack([np.asarray(get(ds)) for ds in sweeps])

    total = stack(lambda ds: ds["total_metabolic_energy"].values)  # (T, K)
    change = stack(lambda ds: ds["metabolic_change_percent"].values)
    # J = 0 reference: the sweep always computes it (energy / (1 + change/100) recovers it when the
    # grid lacks J = 0); take it from the first sweep's definition
    zero = np.flatnonzero(grid == 0.0)
    if zero.size:
        reference = float(total[0, zero[0]])
    else:
        reference = float(total[0, 0] / (1.0 + change[0, 0] / 100.0))
    peak_energy = np.stack([np.asarray(sp.energy(hip, grid)).max(axis=-1) for sp in springs])
    infeasible = stack(lambda ds: 1.0 - ds["feasible"].values.mean(axis=-1))
    joint_work = stack(lambda ds: ds["joint_work"].values)  # (T, K, 3)
    work_labels = list(sweeps[0]["work"].values)
    positive = work_labels.index("positive")

    opt_j = stack(lambda ds: float(ds["optimal_stiffness"]))
    opt_e = stack(lambda ds: ds["optimal_stiffness"].attrs["metabolic_energy"])
    opt_refined = stack(lambda ds: bool(ds["optimal_stiffness"].attrs["refined"]))
    opt_change = 100.0 * (opt_e - reference) / reference if reference != 0.0 else np.full_like(opt_e, np.nan)

    def optimum_vars(prefix: str, allowed: np.ndarray, what: str) -> dict[str, xr.Variable]:
        found = _grid_minimum(total, grid, allowed, reference)
        edge = False
        if found is None:
            j_star = t_star = e_star = c_star = f_star = np.nan
        else:
            i, k = found
            j_star = float(grid[k])
            edge = bool(k == grid.size - 1 or (i is not None and (i in (0, theta.size - 1)) and theta.size > 1))
            t_star = np.nan if i is None else float(theta[i])
            row = 0 if i is None else i
            e_star, c_star, f_star = float(total[row, k]), float(change[row, k]), float(infeasible[row, k])
        return {
            f"{prefix}_stiffness": _var(
                (), j_star, "N·m/rad", f"stiffness J* of least total metabolic energy ({what})",
                on_grid_edge=int(edge),
            ),
            f"{prefix}_engagement_angle": _var(
                (), t_star, "rad", f"engagement angle θe* of least total metabolic energy ({what}; NaN if J* = 0)"
            ),
            f"{prefix}_energy": _var((), e_star, "J", f"total metabolic energy per cycle at (J*, θe*) ({what})"),
            f"{prefix}_change_percent": _var((), c_star, "%", f"metabolic change vs J = 0 at (J*, θe*) ({what})"),
            f"{prefix}_infeasible_fraction": _var((), f_star, "1", f"fraction of infeasible samples at (J*, θe*) ({what})"),
        }

    dims_tk = ("engagement_angle", "stiffness")
    data: dict[str, xr.Variable] = {
        "total_metabolic_energy": _var(dims_tk, total, "J", "total metabolic energy per cycle (4 hip muscles)"),
        "metabolic_energy": _var(
            dims_tk + ("muscle",), stack(lambda ds: ds["metabolic_energy"].values), "J",
            "metabolic energy per cycle per muscle (eq. 14)",
        ),
        "metabolic_rate": _var(dims_tk, stack(lambda ds: ds["metabolic_rate"].values), "W/kg",
                               "mean metabolic rate (total / stride time / model mass)"),
        "metabolic_change_percent": _var(dims_tk, change, "%", "total metabolic energy change vs J = 0"),
        "peak_assistance_moment": _var(
            dims_tk, stack(lambda ds: ds["assistance_moment"].values.max(axis=-1)), "N·m",
            "peak spring (EET) hip moment over the cycle (flexion +)",
        ),
        "peak_spring_energy": _var(
            dims_tk, peak_energy, "J",
            "peak elastic energy of the spring over the cycle, ½ J max(θe − δ, 0)² (stored once per cycle)",
        ),
        "spring_positive_work": _var(
            dims_tk, stack(lambda ds: ds["spring_work"].values[..., positive]), "J",
            "positive spring work on the hip per cycle (energy returned)",
        ),
        "infeasible_fraction": _var(dims_tk, infeasible, "1", "fraction of cycle samples flagged infeasible"),
        "min_activation": _var(
            dims_tk, stack(lambda ds: ds["activation"].values.min(axis=(-2, -1))), "1",
            "smallest activation over the muscles and the cycle (as computed, not clipped)",
        ),
        "max_activation": _var(
            dims_tk, stack(lambda ds: ds["activation"].values.max(axis=(-2, -1))), "1",
            "largest activation over the muscles and the cycle (as computed, not clipped)",
        ),
        "max_abs_shortfall": _var(
            dims_tk, stack(lambda ds: np.abs(ds["shortfall"].values).max(axis=-1)), "N·m",
            "largest |hip moment target − achieved| over the cycle (0 in seed mode)",
        ),
        "joint_work": _var(dims_tk + ("work",), joint_work, "J",
                           "biological hip work per cycle (biological moment × hip velocity)"),
        "biological_hip_positive_work": _var(
            dims_tk, joint_work[..., positive], "J", "positive biological hip work per cycle",
        ),
        "optimal_stiffness": _var(
            ("engagement_angle",), opt_j, "N·m/rad",
            "stiffness of least total metabolic energy at each θe (parabola-refined when interior)",
        ),
        "optimal_energy": _var(("engagement_angle",), opt_e, "J",
                               "total metabolic energy per cycle at the optimal stiffness of each θe"),
        "optimal_change_percent": _var(("engagement_angle",), opt_change, "%",
                                       "metabolic change vs J = 0 at the optimal stiffness of each θe"),
        "optimal_refined": _var(("engagement_angle",), opt_refined, "1",
                                "whether the per-θe optimum was parabola-refined"),
        "reference_energy": _var((), reference, "J", "total metabolic energy per cycle at J = 0 (no spring)"),
    }
    data.update(optimum_vars("optimum", np.ones_like(total, dtype=bool), "whole map"))
    data.update(optimum_vars("feasible_optimum", infeasible == 0.0, "cells without infeasible samples"))

    coords = {
        "engagement_angle": ("engagement_angle", theta,
                             {"units": "rad", "long_name": "EET engagement angle θe (spring engaged for δ < θe)"}),
        "engagement_angle_deg": ("engagement_angle", np.rad2deg(theta),
                                 {"units": "deg", "long_name": "EET engagement angle θe"}),
        "stiffness": ("stiffness", grid, {"units": "N·m/rad", "long_name": "EET stiffness J"}),
        "muscle": ("muscle", list(sweeps[0]["muscle"].values)),
        "work": ("work", work_labels),
    }
    ds = xr.Dataset(data, coords=coords)
    first = sweeps[0].attrs
    parameters = json.loads(first["parameters"])
    parameters["sweep"]["engagement_angle"] = [float(t) for t in theta]
    parameters["design"] = {"stiffness": [float(j) for j in grid], "engagement_angle": [float(t) for t in theta]}
    ds.attrs.update({"exotendon_version": _version(), "study": "design_map"})
    ds.attrs.update({k: first[k] for k in _COPIED_ATTRS if k in first})
    ds.attrs["parameters"] = json.dumps(parameters, allow_nan=False)
    return ds


# ============================================================================ sensitivity


def _check_choices(values: Any, allowed: Sequence[str], name: str) -> tuple[str, ...]:
    if isinstance(values, str):
        values = (values,)
    try:
        out = tuple(values)
    except TypeError:
        raise ParameterError(f"{name} = {values!r}; expected a sequence drawn from {tuple(allowed)}") from None
    if not out:
        raise ParameterError(f"{name} is empty; expected at least one of {tuple(allowed)}")
    bad = [v for v in out if v not in allowed]
    if bad:
        raise ParameterError(f"{name} has {bad[0]!r}; expected values from {tuple(allowed)}")
    if len(set(out)) != len(out):
        raise ParameterError(f"{name} = {out!r} has repeats; expected distinct values")
    return out


def sensitivity(
    gait: Any,
    *,
    passive_moment_law: Sequence[str] = PASSIVE_MOMENT_LAWS,
    objectives: Sequence[str] = ("metabolic", "tracking"),
    variants: Sequence[str] = ("improved",),
    stiffness: Any = DEFAULT_STIFFNESS,
    seed: int = 0,
    engagement_angle: float = 0.0,
    geometry: HipGeometry | None = None,
    calibration_options: Mapping[str, Any] | None = None,
) -> xr.Dataset:
    """Recalibrate and sweep under each modelling choice the paper left open.

    For every combination (passive moment law × step-I objective × variant) the model is
    calibrated (:func:`exotendon.calibration.calibrate` with ``geometry =
    dataclasses.replace(geometry, passive_moment_law=law)``, ``objective``, ``variant``, ``seed``)
    and the stiffness is swept in both redistribution modes at ``engagement_angle``.

    Parameters
    ----------
    gait : exotendon.gait.Gait
        Gait cycle to calibrate on.
    passive_moment_law : sequence of str
        Values of :attr:`HipGeometry.passive_moment_law` (``riener_edrich1999``, ``anderson1999``,
        ``none``).
    objectives : sequence of str
        Step-I objectives (``metabolic``, ``seed``, ``tracking``).
    variants : sequence of str
        Calibration variants (``improved``, ``paper``).
    stiffness : array_like (K,)
        Stiffness grid [N·m/rad] of every sweep.
    seed : int
        Differential-evolution seed of every calibration.
    engagement_angle : float
        θ_e [rad] of the spring (0, the paper's).
    geometry : HipGeometry, optional
        Base geometry (default ``HipGeometry()``); only its passive moment law is varied.
    calibration_options : mapping, optional
        Solver settings passed to every :func:`calibrate`, e.g. ``{"popsize": 4, "maxiter": 3}``
        (keys ``popsize`` and ``maxiter``; defaults: calibrate's).

    Returns
    -------
    xarray.Dataset
        Dims ``passive_moment_law``, ``objective``, ``variant`` (one entry per choice),
        ``redistribution`` ("seed", "static_optimization"), ``muscle``, ``stiffness``. Variables:
        ``joint_r2``, ``joint_pearson_r2`` (1), ``joint_rmse`` (N·m/kg),
        ``calibration_metabolic_energy`` (J per cycle), ``optimal_fiber_length`` (…, muscle; m),
        ``activation_feasible`` (…, muscle; step-I b(t) within [0, 1]), and per redistribution
        ``metabolic_energy_at_zero`` (J, the sweep at J = 0), ``optimal_stiffness`` (N·m/rad),
        ``optimal_energy`` (J), ``optimal_change_percent`` (%), ``total_metabolic_energy`` and
        ``metabolic_change_percent`` (…, stiffness).

    Raises
    ------
    ParameterError
        Unknown or repeated choices, a bad stiffness grid or engagement angle (checked before
        any calibration runs), or anything calibrate/sweep refuse.

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> s = sensitivity(load_gait(), passive_moment_law=("riener_edrich1999", "none"),
    ...                 objectives=("metabolic",), variants=("paper",))   # 2 calibrations, ~1.5 s
    >>> j = s["optimal_stiffness"].sel(redistribution="seed").squeeze(drop=True)
    >>> dict(zip(j["passive_moment_law"].values.tolist(), j.round(1).values.tolist()))
    {'riener_edrich1999': 96.4, 'none': 75.1}
    """
    options = dict(calibration_options or {})
    unknown = set(options) - {"popsize", "maxiter"}
    if unknown:
        raise ParameterError(
            f"calibration_options has {sorted(unknown)[0]!r}; expected keys from ('popsize', 'maxiter')"
        )
    popsize = int(options.get("popsize", DE_POPSIZE))
    maxiter = int(options.get("maxiter", DE_MAXITER))
    laws = _check_choices(passive_moment_law, PASSIVE_MOMENT_LAWS, "passive_moment_law")
    # validate the sweep inputs before the first (expensive) calibration, not after it
    stiffness = check_stiffness(stiffness)
    theta = check_engagement_angles(engagement_angle)
    if theta.size != 1:
        raise ParameterError(
            f"engagement_angle has {theta.size} values; expected one angle in rad (use design_map for a grid)"
        )
    engagement_angle = float(theta[0])
    objs = _check_choices(objectives, OBJECTIVES, "objectives")
    vars_ = _check_choices(variants, VARIANTS, "variants")
    base = geometry if geometry is not None else HipGeometry()
    if not isinstance(base, HipGeometry):
        raise ParameterError(f"geometry is a {type(base).__name__}; expected a HipGeometry")
    shape = (len(laws), len(objs), len(vars_))
    modes = REDISTRIBUTIONS
    scalars = {k: np.full(shape, np.nan) for k in ("joint_r2", "joint_pearson_r2", "joint_rmse", "energy")}
    names: tuple[str, ...] | None = None
    l0 = act_ok = None
    e_zero = np.full(shape + (len(modes),), np.nan)
    j_opt = np.full_like(e_zero, np.nan)
    e_opt = np.full_like(e_zero, np.nan)
    curves_total: np.ndarray | None = None
    curves_change: np.ndarray | None = None
    grid: np.ndarray | None = None
    provenance = ""
    for a, law in enumerate(laws):
        geom = dataclasses.replace(base, passive_moment_law=law)
        for b, obj in enumerate(objs):
            for c, variant in enumerate(vars_):
                cal = calibrate(gait, CalibrationSettings(objective=obj, popsize=popsize, maxiter=maxiter),
                                geometry=geom, variant=variant, seed=seed)
                m = cal.metrics
                scalars["joint_r2"][a, b, c] = m.joint_r2
                scalars["joint_pearson_r2"][a, b, c] = m.joint_pearson_r2
                scalars["joint_rmse"][a, b, c] = m.joint_rmse
                scalars["energy"][a, b, c] = m.metabolic_energy
                if names is None:  # the muscle set of the calibrations (the same for every cell)
                    names = tuple(cal.muscles.names)
                    l0 = np.full(shape + (len(names),), np.nan)
                    act_ok = np.zeros(shape + (len(names),), dtype=bool)
                l0[a, b, c] = np.asarray(cal.muscles.arrays().optimal_fiber_length, dtype=float)
                act_ok[a, b, c] = [bool(m.activation_feasible.get(name, False)) for name in names]
                for r, mode in enumerate(modes):
                    ds = _sweep(cal, stiffness=stiffness, redistribution=mode, engagement_angle=engagement_angle)
                    if grid is None:
                        grid = np.asarray(ds["stiffness"].values, dtype=float)
                        curves_total = np.full(shape + (len(modes), grid.size), np.nan)
                        curves_change = np.full_like(curves_total, np.nan)
                        provenance = str(ds.attrs.get("provenance", ""))
                    total = np.asarray(ds["total_metabolic_energy"].values, dtype=float)
                    change = np.asarray(ds["metabolic_change_percent"].values, dtype=float)
                    curves_total[a, b, c, r] = total
                    curves_change[a, b, c, r] = change
                    e_zero[a, b, c, r] = total[0] / (1.0 + change[0] / 100.0)  # = total at J = 0
                    j_opt[a, b, c, r] = float(ds["optimal_stiffness"])
                    e_opt[a, b, c, r] = ds["optimal_stiffness"].attrs["metabolic_energy"]
    c_opt = 100.0 * (e_opt - e_zero) / e_zero
    dims = ("passive_moment_law", "objective", "variant")
    dims_r = dims + ("redistribution",)
    data = {
        "joint_r2": _var(dims, scalars["joint_r2"], "1", "joint-level R² of the calibrated hip moment"),
        "joint_pearson_r2": _var(dims, scalars["joint_pearson_r2"], "1", "joint-level Pearson r² of the hip moment"),
        "joint_rmse": _var(dims, scalars["joint_rmse"], "N·m/kg", "joint-level RMSE of the hip moment"),
        "calibration_metabolic_energy": _var(dims, scalars["energy"], "J",
                                             "metabolic energy per cycle of the calibrated model (step I)"),
        "optimal_fiber_length": _var(dims + ("muscle",), l0, "m", "calibrated optimal fiber length l0"),
        "activation_feasible": _var(dims + ("muscle",), act_ok, "1", "step-I activation b(t) within [0, 1]"),
        "metabolic_energy_at_zero": _var(dims_r, e_zero, "J", "total metabolic energy per cycle at J = 0"),
        "optimal_stiffness": _var(dims_r, j_opt, "N·m/rad",
                                  "stiffness of least total metabolic energy (parabola-refined when interior)"),
        "optimal_energy": _var(dims_r, e_opt, "J", "total metabolic energy per cycle at the optimal stiffness"),
        "optimal_change_percent": _var(dims_r, c_opt, "%", "metabolic change vs J = 0 at the optimal stiffness"),
        "total_metabolic_energy": _var(dims_r + ("stiffness",), curves_total, "J",
                                       "total metabolic energy per cycle"),
        "metabolic_change_percent": _var(dims_r + ("stiffness",), curves_change, "%",
                                         "total metabolic energy change vs J = 0"),
    }
    coords = {
        "passive_moment_law": ("passive_moment_law", list(laws)),
        "objective": ("objective", list(objs)),
        "variant": ("variant", list(vars_)),
        "redistribution": ("redistribution", list(modes)),
        "muscle": ("muscle", list(names)),
        "stiffness": ("stiffness", grid, {"units": "N·m/rad", "long_name": "EET stiffness J"}),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        {
            "exotendon_version": _version(),
            "study": "sensitivity",
            "seed": int(seed),
            "engagement_angle": float(engagement_angle),
            "popsize": int(popsize),
            "maxiter": int(maxiter),
            "provenance": provenance,
            "parameters": json.dumps(
                {
                    "passive_moment_law": list(laws), "objectives": list(objs), "variants": list(vars_),
                    "seed": int(seed), "engagement_angle": float(engagement_angle),
                    "popsize": int(popsize), "maxiter": int(maxiter),
                    "geometry": base.to_dict() if hasattr(base, "to_dict") else None,
                },
                allow_nan=False,
            ),
        }
    )
    return ds
