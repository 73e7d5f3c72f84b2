"""The uncertain inputs of the global sensitivity study, each with its range and its source, in
one place (docs/population.md, "Inputs and their ranges").

Every input perturbs the *calibrated* model (no recalibration): a factor multiplies a calibrated
value, the delay and the tendon strain are set to an absolute value, the engagement angle is the
spring's. Factors are sampled uniformly in log space (so ×2/3 and ×1.5 are equally likely);
the others uniformly.

Examples
--------
>>> [i.name for i in default_inputs()][:3]
['strength_iliopsoas', 'strength_rectus_femoris', 'strength_gluteus_maximus']
>>> len(default_inputs())
16
>>> problem(default_inputs()[-3:])["names"]
['tendon_strain', 'electromechanical_delay', 'engagement_angle']
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..calibration import STRENGTH_FACTOR_BOUNDS, SUBJECT_L0_RELATIVE_RANGE
from ..emg import EMD_MAX, EMD_MIN
from ..errors import ParameterError
from ..names import MUSCLES

__all__ = ["SensitivityInput", "default_inputs", "problem", "to_values", "KINDS", "MOMENT_ARM_SCALE_RANGE",
           "TENDON_STRAIN_RANGE", "ENGAGEMENT_ANGLE_RANGE_DEG", "SLACK_RELATIVE_RANGE"]

#: Kinds of input and what they change.
KINDS = ("strength", "l0", "slack", "moment_arm_scale", "tendon_strain", "electromechanical_delay",
         "engagement_angle")

#: Moment-arm scale (all muscles, hip and knee, length excursions with them): ×0.85…×1.15. The two
#: subject models shipped with exotendon (falisse2019 subject1, ~1.80 m, and rajagopal2016,
#: 1.829 m; data/paths_*.json fitted to their OpenSim models) differ per lumped muscle by −16 %
#: (iliopsoas) to +20 % (gluteus maximus) in hip moment arm over −15°…30° hip flexion, at nearly
#: the same height: ±15 % is the between-model spread (derived here, docs/population.md).
MOMENT_ARM_SCALE_RANGE = (0.85, 1.15)
#: Tendon strain at F_max ε₁ (the series-elastic, i.e. passive, stiffness of every tendon):
#: 0.033 (Zajac 1989, Crit Rev Biomed Eng 17:359) to 0.10 (the compliant end of the 1–10 %
#: studied by Uchida et al. 2016, PLoS ONE 11:e0150378); nominal 0.049 (De Groote et al. 2016).
TENDON_STRAIN_RANGE = (0.033, 0.10)
#: Tendon slack length L_s: ±5 %, the "within a few per cent" end of issue 11's range for the
#: subject model's L_s (the calibration allows ±15 % jointly with l0 and a fiber-stretch bound).
#: Model outputs are most sensitive to L_s (Ackland, Lin & Pandy 2012, J Biomech 45:1463): at
#: ×1.15 alone the rectus femoris and hamstrings fibers (L_s ≈ 2.7 l0) fall so short that the
#: activation needed at J = 0 exceeds 1000 (a model that cannot walk), so ±15 % is not a plausible
#: uncertainty of one L_s with the others fixed.
SLACK_RELATIVE_RANGE = 0.05
#: Spring engagement angle θe [deg]: ±10°, half the design map's default range (exotendon.design,
#: −20°…20°): how far the spring's neutral angle may be set off on the thigh cuff.
ENGAGEMENT_ANGLE_RANGE_DEG = (-10.0, 10.0)


@dataclass(frozen=True)
class SensitivityInput:
    """One uncertain input.

    Attributes
    ----------
    name : str
        Input name (a SALib variable name).
    kind : str
        One of :data:`KINDS`.
    muscle : str or None
        The muscle of a per-muscle input.
    low, high : float
        Range, in ``unit``.
    unit : str
    log : bool
        Sampled uniformly in log space (factors).
    source : str
        Where the range comes from.
    """

    name: str
    kind: str
    muscle: str | None
    low: float
    high: float
    unit: str
    log: bool
    source: str

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ParameterError(f"SensitivityInput.kind = {self.kind!r}; expected one of {KINDS}")
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ParameterError(f"SensitivityInput {self.name}: range ({self.low}, {self.high}) is empty")
        if self.log and self.low <= 0.0:
            raise ParameterError(f"SensitivityInput {self.name}: a log-sampled range must be > 0")


def default_inputs(muscles: tuple[str, ...] = MUSCLES) -> tuple[SensitivityInput, ...]:
    """The 16 inputs of the default study (4 muscles × strength, l0, tendon slack; moment-arm
    scale; tendon strain; electromechanical delay; engagement angle)."""
    lo_l = 1.0 - SUBJECT_L0_RELATIVE_RANGE
    hi_l = 1.0 + SUBJECT_L0_RELATIVE_RANGE
    box = ("the calibration's own box for this factor (exotendon.calibration.{name}; issue 11, "
           "Ackland, Lin & Pandy 2012 J Biomech 45:1463 for l0 and tendon slack)")
    out = []
    for kind, (low, high), constant in (("strength", STRENGTH_FACTOR_BOUNDS, "STRENGTH_FACTOR_BOUNDS"),
                                        ("l0", (lo_l, hi_l), "SUBJECT_L0_RELATIVE_RANGE"),
                                        ("slack", (1.0 - SLACK_RELATIVE_RANGE, 1.0 + SLACK_RELATIVE_RANGE), "SLACK_RELATIVE_RANGE")):
        for m in muscles:
            out.append(SensitivityInput(f"{kind}_{m}", kind, m, float(low), float(high), "1", True,
                                        box.format(name=constant)))
    out.append(SensitivityInput("moment_arm_scale", "moment_arm_scale", None, *MOMENT_ARM_SCALE_RANGE, "1", True,
                                "spread of the two shipped subject models (MOMENT_ARM_SCALE_RANGE)"))
    out.append(SensitivityInput("tendon_strain", "tendon_strain", None, *TENDON_STRAIN_RANGE, "1", False,
                                "Zajac 1989; Uchida et al. 2016 (TENDON_STRAIN_RANGE)"))
    out.append(SensitivityInput("electromechanical_delay", "electromechanical_delay", None, EMD_MIN, EMD_MAX,
                                "s", False, "Lloyd & Besier 2003 (exotendon.emg.EMD_MIN, EMD_MAX)"))
    out.append(SensitivityInput("engagement_angle", "engagement_angle", None,
                                *np.deg2rad(ENGAGEMENT_ANGLE_RANGE_DEG).tolist(), "rad", False,
                                "ENGAGEMENT_ANGLE_RANGE_DEG"))
    return tuple(out)


def problem(inputs: tuple[SensitivityInput, ...]) -> dict[str, Any]:
    """The SALib problem of ``inputs``: bounds in the sampled space (log for factors)."""
    bounds = [[math.log(i.low), math.log(i.high)] if i.log else [i.low, i.high] for i in inputs]
    return {"num_vars": len(inputs), "names": [i.name for i in inputs], "bounds": bounds}


def to_values(inputs: tuple[SensitivityInput, ...], sample: Any) -> np.ndarray:
    """Input values (in their units) of SALib sample rows (..., D) in the sampled space.

    Examples
    --------
    >>> inputs = default_inputs()[:1]
    >>> to_values(inputs, [[0.0]]).tolist()
    [[1.0]]
    """
    x = np.asarray(sample, dtype=float)
    if x.shape[-1] != len(inputs):
        raise ParameterError(f"sample rows have {x.shape[-1]} values; expected {len(inputs)} (one per input)")
    log = np.array([i.log for i in inputs])
    return np.where(log, np.exp(x), x)
