"""Metabolic energy of a calibration over a stiffness × engagement-angle grid, and its optimum
J*, computed the way a population or a sensitivity study needs it: many calibrations, one
vectorized seed-rule kernel call per engagement angle (docs/population.md).

:func:`exotendon.stiffness_sweep.sweep` returns the whole per-sample Dataset of one calibration
and its continuous optimum (a bounded scalar search, ~16 one-stiffness kernel calls). Here only
the energies are kept, and J* is found by a vectorized zoom: the energy on a grid, then on a
finer grid around the grid minimum, :data:`ZOOM_PASSES` times, each pass one kernel call over
:data:`ZOOM_POINTS` stiffnesses; :func:`exotendon.numerics.optimal_stiffness` on the last grid
gives J*. The final grid step is ``step / (ZOOM_POINTS − 1)^ZOOM_PASSES / 2^ZOOM_PASSES``-ish,
below 0.01 N·m/rad for the default grid; tests/unit/test_population.py checks J* and the
energies against :func:`~exotendon.stiffness_sweep.sweep`.

The energies are the seed rule's (the paper's redistribution, bounded; docs/sweep.md), the
default of ``exotendon run``: the same kernel :func:`~exotendon.stiffness_sweep.sweep` calls.

Examples
--------
>>> import numpy as np
>>> from exotendon.gait import load_gait
>>> from exotendon.calibration import calibrate
>>> cal = calibrate(load_gait(), variant="paper")
>>> m = energy_map(cal, np.arange(0.0, 301.0, 50.0), [0.0])
>>> m.total.shape, round(float(m.optimum_stiffness[0]), 1)
((1, 7), 96.4)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._sweep_kernel import no_report, seed_kernel, sweep_model
from ..errors import ParameterError
from ..numerics import cycle_integral, optimal_stiffness
from ..spring import LinearTorsionalSpring

__all__ = ["EnergyMap", "energy_map", "ZOOM_PASSES", "ZOOM_POINTS"]

#: Zoom passes of the optimum search after the first grid (each divides the step by
#: (ZOOM_POINTS − 1) / 2).
ZOOM_PASSES = 3
#: Stiffnesses per zoom pass (one kernel call each).
ZOOM_POINTS = 21


@dataclass(frozen=True)
class EnergyMap:
    """Energies of one calibration over (engagement angle θe, stiffness J).

    Attributes
    ----------
    stiffness : numpy.ndarray (K,)
        Grid [N·m/rad] (J = 0 first).
    engagement_angle : numpy.ndarray (T,)
        θe [rad].
    total : numpy.ndarray (T, K)
        Total metabolic energy per cycle [J].
    muscle : numpy.ndarray (T, K, M)
        Per-muscle metabolic energy per cycle [J].
    feasible_fraction : numpy.ndarray (T, K)
        Share of cycle samples feasible [1].
    optimum_stiffness, optimum_energy : numpy.ndarray (T,)
        J* [N·m/rad] and the total energy there [J] per θe (zoomed search).
    reference : float
        Total energy at J = 0 [J] (the same for every θe).
    muscles : tuple of str
    """

    stiffness: np.ndarray
    engagement_angle: np.ndarray
    total: np.ndarray
    muscle: np.ndarray
    feasible_fraction: np.ndarray
    optimum_stiffness: np.ndarray
    optimum_energy: np.ndarray
    reference: float
    muscles: tuple[str, ...]

    @property
    def saving_percent(self) -> np.ndarray:
        """(T, K) saving [%] vs J = 0: 100 (E(0) − E) / E(0) (positive = the spring saves)."""
        return 100.0 * (self.reference - self.total) / self.reference

    @property
    def optimum_saving_percent(self) -> np.ndarray:
        """(T,) saving [%] at J* of each θe."""
        return 100.0 * (self.reference - self.optimum_energy) / self.reference


def _energies(model: Any, spring: Any, grid: np.ndarray, threads: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(per-muscle energy (K, M) [J], feasible fraction (K,)) for ``grid`` (J = 0 first)."""
    moments = np.asarray(spring.moment(model.hip, grid), dtype=float)
    out = seed_kernel(model, moments, no_report, threads=threads)
    power = np.asarray(out["state"].metabolic_power, dtype=float)
    return cycle_integral(power, model.stride_time), np.asarray(out["feasible"], dtype=float).mean(axis=-1)


def _zoom(model: Any, spring: Any, grid: np.ndarray, total: np.ndarray, passes: int,
          points: int, threads: int = 0) -> tuple[float, float]:
    """J* and E(J*) by repeated finer grids around the grid minimum (each pass: one kernel call)."""
    j, e = grid, total
    for _ in range(passes):
        i = int(np.argmin(e))
        lo, hi = j[max(i - 1, 0)], j[min(i + 1, j.size - 1)]
        if not hi > lo:
            break
        fine = np.linspace(lo, hi, points)
        energy, _ = _energies(model, spring, np.concatenate([[0.0], fine[fine > 0.0]]), threads)
        fine_e = energy.sum(axis=-1)[1:]
        j = fine[fine > 0.0] if fine[0] > 0.0 else fine
        e = fine_e if fine[0] > 0.0 else np.concatenate([[total[0]], fine_e])
    opt = optimal_stiffness(j, e)
    return float(opt.stiffness), float(opt.energy)


def energy_map(calibration: Any, stiffness: Any, engagement_angle: Any = (0.0,), *, spring: Any = None,
               optimum: bool = True, zoom: tuple[int, int] = (ZOOM_PASSES, ZOOM_POINTS),
               threads: int = 0) -> EnergyMap:
    """Seed-rule metabolic energy of ``calibration`` on a stiffness × engagement-angle grid.

    Parameters
    ----------
    calibration : Calibration
        A calibrated model (never modified).
    stiffness : array_like (K,)
        Strictly increasing grid [N·m/rad] starting at 0.
    engagement_angle : array_like (T,)
        Engagement angles θe [rad].
    spring : Spring, optional
        Spring law with an ``engagement_angle`` field (default the linear spring, eq. 20).
    optimum : bool
        Also search J* per θe (the zoom: ``zoom[0]`` more kernel calls per θe).
    zoom : (int, int)
        Zoom passes and stiffnesses per pass (default :data:`ZOOM_PASSES`, :data:`ZOOM_POINTS`).
        After the last pass J* is the parabola vertex of :func:`exotendon.numerics.optimal_stiffness`.
    threads : int
        Threads of the seed kernel (``SweepSettings.threads``): 0 = automatic, which is 1 inside a
        dask worker (a population or sensitivity run on a cluster: one worker per core already);
        1 = serial. The energies do not depend on it.

    Returns
    -------
    EnergyMap
    """
    grid = np.asarray(stiffness, dtype=float)
    if grid.ndim != 1 or grid.size < 2 or grid[0] != 0.0 or np.any(np.diff(grid) <= 0.0):
        raise ParameterError(f"stiffness grid {grid.tolist()!r:.60}; expected an increasing grid from 0 N·m/rad")
    theta = np.atleast_1d(np.asarray(engagement_angle, dtype=float))
    base = LinearTorsionalSpring() if spring is None else spring
    model = sweep_model(calibration)
    shape = (theta.size, grid.size)
    names = tuple(calibration.muscles.names)
    muscle = np.empty(shape + (len(names),))
    feasible = np.empty(shape)
    j_opt = np.full(theta.size, np.nan)
    e_opt = np.full(theta.size, np.nan)
    for t, angle in enumerate(theta):  # one vectorized kernel call per angle (T is small)
        family = dataclasses.replace(base, engagement_angle=float(angle))
        muscle[t], feasible[t] = _energies(model, family, grid, threads)
        if optimum:
            j_opt[t], e_opt[t] = _zoom(model, family, grid, muscle[t].sum(axis=-1), *zoom, threads)
    total = muscle.sum(axis=-1)
    return EnergyMap(stiffness=grid, engagement_angle=theta, total=total, muscle=muscle,
                     feasible_fraction=feasible, optimum_stiffness=j_opt, optimum_energy=e_opt,
                     reference=float(total[0, 0]), muscles=names)
