"""Settings of a virtual population (TOML ``[population]``; docs/population.md).

Examples
--------
>>> s = PopulationSettings(subjects=10)
>>> s.subjects, float(s.stiffness_grid()[-1]), s.engagement_angle_grid_deg().tolist()[:3]
(10, 300.0, [-10.0, -8.0, -6.0])
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._fields import check_fields, integer, optional_path, quantity
from ..errors import ParameterError

__all__ = ["PopulationSettings", "HEIGHT_MEAN", "HEIGHT_SD", "HEIGHT_RANGE", "BMI_MEAN", "BMI_SD", "BMI_RANGE",
           "STRENGTH_SD", "LENGTH_SD", "SLACK_SD"]

#: Body height [m]: mean and SD of US adults, sexes pooled (Fryar et al. 2021, NHANES 2015–2018
#: anthropometric reference data: men 175.4 cm, women 161.7 cm), truncated to the range the
#: template anatomy is scaled over without extrapolating far (our choice).
HEIGHT_MEAN, HEIGHT_SD, HEIGHT_RANGE = 1.69, 0.10, (1.50, 1.95)
#: Body-mass index [kg/m²] of healthy walking adults: normal to overweight (WHO 2000 classes
#: 18.5–30), mean and SD our choice; mass = BMI × height².
BMI_MEAN, BMI_SD, BMI_RANGE = 24.5, 3.0, (18.5, 30.0)
#: Log-normal SD of the per-muscle multipliers of the starting anatomy (before calibration):
#: F_max 15 %, l0 5 %, tendon slack 2 % (our choice, inside the calibration's own boxes: it
#: re-fits strength ×2/3…×1.5 and l0 and L_s within ±15 %; exotendon.calibration).
STRENGTH_SD, LENGTH_SD, SLACK_SD = 0.15, 0.05, 0.02


@dataclass(frozen=True)
class PopulationSettings:
    """A virtual population: how many, from which data, how each is calibrated and mapped."""

    subjects: int = integer(1, 1_000_000, "number of virtual subjects", default=200)
    seed: int = integer(0, 2**31 - 1, "seed of the population (subject i uses seed [seed, i])", default=0)
    data_folder: Path | None = optional_path("the shared datasets' folder (falisse2019 trials, rajagopal2016); "
                                             "empty: the built-in cycle only")
    popsize: int = integer(1, 100, "differential-evolution population factor of each subject's calibration",
                           default=6)
    maxiter: int = integer(1, 10000, "differential-evolution generations of each subject's calibration",
                           default=40)
    stiffness_stop: float = quantity("N·m/rad", 1.0, 1e4, "last stiffness of the map", default=300.0)
    stiffness_step: float = quantity("N·m/rad", 0.0, None, "stiffness step of the map", default=5.0,
                                     lower_open=True)
    engagement_angle_stop_deg: float = quantity("deg", 0.0, 45.0, "map θe from −this to +this", default=10.0)
    engagement_angle_step_deg: float = quantity("deg", 0.0, None, "θe step of the map", default=2.0,
                                                lower_open=True)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.stiffness_grid().size > 2001 or self.engagement_angle_grid_deg().size > 91:
            raise ParameterError("PopulationSettings: the map grid is too fine; expected ≤ 2001 stiffnesses and "
                                 "≤ 91 engagement angles")

    def stiffness_grid(self) -> np.ndarray:
        """The map's stiffness grid [N·m/rad], 0 to ``stiffness_stop``."""
        return np.arange(0.0, self.stiffness_stop + 1e-9 * self.stiffness_step, self.stiffness_step)

    def engagement_angle_grid_deg(self) -> np.ndarray:
        """The map's engagement angles [deg], symmetric about 0 (0 included)."""
        k = int(np.floor(self.engagement_angle_stop_deg / self.engagement_angle_step_deg + 1e-9))
        return self.engagement_angle_step_deg * np.arange(-k, k + 1, dtype=float)
