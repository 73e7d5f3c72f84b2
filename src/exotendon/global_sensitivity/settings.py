"""The settings of a global sensitivity run (the TOML ``[sensitivity]`` table).

A module of its own (NumPy and ``exotendon._fields`` only): :mod:`exotendon.config` reads it in
every CLI process without importing the analysis (xarray, the calibration, the sweep kernels).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._fields import check_fields, integer, quantity
from ..errors import ParameterError

__all__ = ["SensitivitySettings"]


@dataclass(frozen=True)
class SensitivitySettings:
    """Settings of a global sensitivity run (TOML ``[sensitivity]``).

    Examples
    --------
    >>> SensitivitySettings().base_samples, SensitivitySettings().stiffness_grid()[:3].tolist()
    (1024, [0.0, 20.0, 40.0])
    """

    base_samples: int = integer(4, 2**20, "Saltelli base samples N (a power of 2)", default=1024)
    seed: int = integer(0, 2**31 - 1, "seed of the scrambled Sobol sequence and of the bootstrap", default=0)
    stiffness_stop: float = quantity("N·m/rad", 1.0, 1e4, "last stiffness of the first grid", default=400.0)
    stiffness_step: float = quantity("N·m/rad", 0.0, None, "step of the first grid (J* is then zoomed)",
                                     default=20.0, lower_open=True)
    fixed_stiffness: float = quantity("N·m/rad", -1.0, 1e4, "J of the per-muscle energy change (< 0: the "
                                      "nominal model's J*)", default=-1.0)
    resamples: int = integer(10, 100000, "bootstrap resamples of the confidence intervals", default=1000)
    confidence: float = quantity("1", 0.5, 0.999, "confidence level of the intervals", default=0.95)
    block_size: int = integer(1, 100000, "samples per task (and Zarr chunk)", default=64)

    def __post_init__(self) -> None:
        check_fields(self)
        n = self.base_samples
        if n & (n - 1):
            raise ParameterError(f"SensitivitySettings.base_samples = {n}: expected a power of 2 (Sobol sequence)")

    def stiffness_grid(self) -> np.ndarray:
        """The first grid [N·m/rad], 0 to ``stiffness_stop``."""
        return np.arange(0.0, self.stiffness_stop + 1e-9 * self.stiffness_step, self.stiffness_step)
