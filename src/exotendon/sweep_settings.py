"""The settings of the stiffness sweep (the TOML ``[sweep]`` table): :class:`SweepSettings`, its
grid limits and defaults.

A module of its own (NumPy and ``exotendon._fields`` only) so that :mod:`exotendon.config`, read by
every CLI process, does not import the sweep's kernels (numba, xarray); every name here is also
importable from :mod:`exotendon.stiffness_sweep`, where it was first defined.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._fields import check_fields, choice, flag, integer, quantity
from .errors import ParameterError

__all__ = [
    "REDISTRIBUTIONS",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_CONSISTENCY_TOLERANCE",
    "MAX_STIFFNESS_VALUES",
    "SweepSettings",
    "DEFAULT_STIFFNESS",
]

#: Redistribution rules (docs/sweep.md).
REDISTRIBUTIONS: tuple[str, ...] = ("seed", "static_optimization")
#: Static optimization, compliant tendon: maximum number of fixed-point iterations.
DEFAULT_MAX_ITERATIONS = 50
#: Static optimization, compliant tendon: a sample is consistent when max |F − (A a + P)| ≤ this
#: [N] (0.01 N: four orders below the forces' uncertainty; the energies change by < 1e-3 J
#: between 1e-6 N and 1e-2 N on the default calibration).
DEFAULT_CONSISTENCY_TOLERANCE = 1e-2
#: Largest number of stiffness values a grid of :class:`SweepSettings` may hold (guards
#: against a typo such as step 0.001).
MAX_STIFFNESS_VALUES = 2001


@dataclass(frozen=True)
class SweepSettings:
    """Settings of the stiffness sweep (the TOML ``[sweep]`` table), SI units.

    The grid is ``stiffness_start + stiffness_step · k`` up to ``stiffness_stop`` (inclusive,
    within 1e-9 of a step); the spring law and its engagement angle are the spring's
    (:mod:`exotendon.spring`, TOML ``[spring]``).

    Examples
    --------
    >>> s = SweepSettings(stiffness_stop=100.0, stiffness_step=25.0)
    >>> s.stiffness_grid(), s.n_stiffness
    (array([  0.,  25.,  50.,  75., 100.]), 5)
    >>> SweepSettings(redistribution="magic")
    Traceback (most recent call last):
    ...
    exotendon.errors.ParameterError: SweepSettings.redistribution = 'magic': expected one of "seed", "static_optimization"
    """

    stiffness_start: float = quantity("N·m/rad", 0.0, 1e5, "first stiffness of the grid", default=0.0)
    stiffness_stop: float = quantity("N·m/rad", 0.0, 1e5, "last stiffness of the grid (inclusive)", default=1000.0)
    stiffness_step: float = quantity("N·m/rad", 0.0, None, "grid step", default=10.0, lower_open=True)
    redistribution: str = choice(REDISTRIBUTIONS, "seed", "how muscles share the spring's moment")
    knee_balance: bool = flag(False, "static optimization: also balance the measured knee moment")
    max_iterations: int = integer(1, None, "static optimization, compliant tendon: fixed-point iteration limit",
                                  default=DEFAULT_MAX_ITERATIONS)
    tolerance: float = quantity("N", 0.0, None, "static optimization, compliant tendon: consistency tolerance",
                                default=DEFAULT_CONSISTENCY_TOLERANCE, lower_open=True)
    threads: int = integer(0, 256, "threads of the sweep kernels: 0 = automatic (the cores this process may use; "
                           "1 inside a dask worker), 1 = serial; the answers do not depend on it", default=0)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.stiffness_stop < self.stiffness_start:
            raise ParameterError(
                f"SweepSettings.stiffness_stop = {self.stiffness_stop:g}: expected >= stiffness_start "
                f"({self.stiffness_start:g} N·m/rad)"
            )
        n = self.n_stiffness
        if n > MAX_STIFFNESS_VALUES:
            raise ParameterError(
                f"SweepSettings.stiffness_step = {self.stiffness_step:g}: gives {n} stiffness values; "
                f"expected at most {MAX_STIFFNESS_VALUES}"
            )

    @property
    def n_stiffness(self) -> int:
        """Number of grid values: start, start + step, … up to stop (inclusive, within 1e-9)."""
        span = (self.stiffness_stop - self.stiffness_start) / self.stiffness_step
        return int(math.floor(span + 1e-9)) + 1

    def stiffness_grid(self) -> np.ndarray:
        """Stiffness grid [N·m/rad], ``start + step·k`` for ``k = 0 … n-1``."""
        return self.stiffness_start + self.stiffness_step * np.arange(self.n_stiffness, dtype=float)


#: Default grid: 0 to 1000 N·m/rad in steps of 10 (the paper's range, Luo et al. 2022 §3.2),
#: the grid of ``SweepSettings()``.
DEFAULT_STIFFNESS: np.ndarray = np.arange(0.0, 1001.0, 10.0)
DEFAULT_STIFFNESS.setflags(write=False)
