"""Settings, constants and result types of the calibration (docs/calibration.md).

:class:`ModelSettings` (curve set, tendon and pennation models, model mass) and
:class:`CalibrationSettings` (variant, objective, optimizer settings, EMG map) are frozen
settings dataclasses declared with the field helpers of :mod:`exotendon._fields`: the bounds
and choices below are the one truth, read both by the API and by the settings file
(``[model]`` and ``[calibration]`` tables).

Examples
--------
>>> s = CalibrationSettings(variant="paper", model=ModelSettings(tendon="rigid"))
>>> s.tendon, s.model_mass      # the flat view read by the sweep; the mass is filled in by calibrate
('rigid', None)
>>> ModelSettings(model_mass=5.0)
Traceback (most recent call last):
...
exotendon.errors.ParameterError: ModelSettings.model_mass = 5: expected in [20, 300] kg
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .._fields import check_bounds, check_fields, choice, custom, integer, optional_path, quantity
from ..curves import CURVE_SETS
from ..energy import DEFAULT_METABOLIC_MODEL, METABOLIC_MODEL_NAMES
from .._progress import ProgressReporter
from ..errors import ParameterError
from ..muscle_table import default_muscle_table

__all__ = [
    "VARIANTS", "TEST_CURVES", "UNMEASURED_CURVES", "OBJECTIVES", "DEFAULT_OBJECTIVE", "TENDON_MODELS", "PENNATION_MODELS",
    "MODEL_MASS_BOUNDS", "ANATOMIES", "PAPER_MODEL_MASS", "PAPER_BETA_BOUNDS_DEG", "FORCE_SCALE_BOUNDS", "BETA_MARGIN",
    "DELAY_BOUNDS", "GAIN_BOUNDS", "OFFSET_BOUNDS", "L0_RELATIVE_RANGE", "SUBJECT_L0_RELATIVE_RANGE", "STRENGTH_FACTOR_BOUNDS", "MAX_WALKING_FIBER_STRETCH", "STRETCH_PENALTY", "MIN_TENDON_SLACK_LENGTH",
    "ACTIVATION_TOLERANCE", "SEED_TIE_TOLERANCE", "STEP_I_GRID", "STEP_I_ZOOMS", "DE_POPSIZE",
    "DE_MAXITER", "DE_TOL", "DE_MUTATION", "DE_RECOMBINATION", "ProgressCallback",
    "CALIBRATION_STAGES", "ProgressReporter", "ModelSettings", "CalibrationSettings",
    "StepHParameters",
]

VARIANTS: tuple[str, ...] = ("paper", "improved")
#: Test curves of step H (issue 11 item 1): ``"raw"`` the peak-normalized envelopes as the
#: paper uses them (the improved variant adds one delay, gains and baselines); ``"emg"`` the
#: exotendon.emg chain (docs/emg.md: per-channel minimum removed, peak-normalized, a delay per
#: muscle within [10, 100] ms, first-order activation dynamics at their cited defaults).
#: ``"auto"`` (default): ``"emg"`` for the improved variant on a trial with measured EMG, else
#: ``"raw"`` (the paper variant, and the static-optimization curves of a trial without EMG).
TEST_CURVES: tuple[str, ...] = ("auto", "raw", "emg")
#: Test curves of the muscles without measured EMG next to measured ones (docs/calibration.md,
#: "Hybrid curves"): ``"pattern"`` (default) the published timing pattern (the iliopsoas);
#: ``"static_optimization"`` the static optimization on the starting model (calibration.no_emg),
#: the hybrid idea of CEINMS (measured muscles on EMG, the others from an optimization).
UNMEASURED_CURVES: tuple[str, ...] = ("pattern", "static_optimization")
OBJECTIVES: tuple[str, ...] = ("metabolic", "seed", "tracking")
#: Default step-I objective (see docs/calibration.md for why).
DEFAULT_OBJECTIVE = "metabolic"
#: Tendon models of the step-I inverse and the sweep (step H always uses the rigid tendon).
TENDON_MODELS: tuple[str, ...] = ("compliant", "rigid")
#: Pennation models.
PENNATION_MODELS: tuple[str, ...] = ("none", "constant_thickness")
#: Model subject mass bounds [kg]: adult humans (the one truth of the API and the settings
#: file; the API's former 1–500 kg admitted no human, the file's 20–300 kg is kept).
MODEL_MASS_BOUNDS: tuple[float, float] = (20.0, 300.0)
#: Muscle models (``ModelSettings.anatomy``): ``"subject"`` (default) is the anatomical model,
#: the subject's OpenSim model (paths and parameters, geometry not calibrated, no joint passive
#: moment on top of the muscles'); ``"paper"`` is Luo et al. 2022's lever-arm model with
#: calibrated β, its 170 cm / 70 kg subject's parameters and the Riener & Edrich 1999 passive
#: moment (docs/anatomy.md, docs/science.md).
ANATOMIES: tuple[str, ...] = ("subject", "paper")
#: Mass of the paper's model subject [kg] (Luo et al. 2022 §2.2, 170 cm / 70 kg): the model mass
#: of the ``paper`` anatomy when ``ModelSettings.model_mass`` is not given.
PAPER_MODEL_MASS = 70.0

#: Eq. (18) bounds of β1…β6 of the built-in set in degrees (Luo et al. 2022; the duplicated
#: "0° ≤ β1 ≤ 120°" line is a typo): the β⁰ ranges of the muscle table (``beta0_range_deg``).
PAPER_BETA_BOUNDS_DEG: tuple[tuple[float, float], ...] = tuple(
    tuple(float(v) for v in r.lever_arms[j]["beta0_range_deg"])
    for r in default_muscle_table().records for j in r.joints
)
#: Eq. (18) bounds of the force scales m (flexors) and n (extensors).
FORCE_SCALE_BOUNDS: tuple[float, float] = (0.5, 1.5)
#: Distance kept from 0° and 180° by every β_ij(t) over the cycle (rad): the open interval
#: (0°, 180°) made closed for the optimizer; 0.5° keeps sin β > 0.0087.
BETA_MARGIN = math.radians(0.5)
#: Electromechanical delay bounds (s): 0–100 ms; typical 40–100 ms (Cavanagh & Komi 1979,
#: Eur J Appl Physiol 42:159; Corcos et al. 1992, J Physiol 454:629).
DELAY_BOUNDS: tuple[float, float] = (0.0, 0.100)
#: Activation gain bounds (the peak activation of a peak-normalized EMG curve).  1 is the physical
#: limit (a ≤ 1); the 0.05 floor is our choice: it keeps every muscle's measured timing in play
#: (a gain of 0 would delete the EMG information).  Not a literature value.
GAIN_BOUNDS: tuple[float, float] = (0.05, 1.0)
#: Activation baseline bounds: tonic activity between bursts.  OpenSim's
#: Millard2012EquilibriumMuscle defaults to a minimum activation of 0.01 (Millard et al. 2013,
#: J Biomech Eng 135:021005); the 0.10 upper bound (some co-contraction) is our choice.
OFFSET_BOUNDS: tuple[float, float] = (0.0, 0.10)
#: Step H, subject anatomy, improved variant: bounds of the per-muscle strength factor that
#: multiplies the model's F_max on top of the flexor / extensor scales m, n (issue 11 item 2).
#: Our choice, not a literature value: ×1.5 either way (the product with m or n spans
#: ×0.33…×2.25). Wider bounds (×0.5…×2) fit the joint moment better but let the iliopsoas become
#: a stretched passive spring (active flexors below half of the late-stance moment).
STRENGTH_FACTOR_BOUNDS: tuple[float, float] = (2.0 / 3.0, 1.5)
#: Subject anatomy, step H: largest fiber stretch [l0] allowed while walking (rigid tendon, the
#: longest the fiber can be). Lower-limb fibers operate at or below ~1.2 l0 in walking (Arnold &
#: Delp 2011, Phil Trans R Soc B 366:1530, fibre operating lengths during walking); the l0 / L_s
#: factors may not turn a muscle into a stretched passive spring instead.
MAX_WALKING_FIBER_STRETCH = 1.2
#: Penalty [N·m/kg per l0 of excess stretch, summed over muscles] added to the step-H RMSE
#: beyond :data:`MAX_WALKING_FIBER_STRETCH` (a soft bound for the global search; our choice).
STRETCH_PENALTY = 10.0
#: Step I: l0 bounds as a fraction around the literature value (±50 %), paper anatomy.
L0_RELATIVE_RANGE = 0.5
#: Subject anatomy: l0 and tendon slack length stay within ±15 % of the subject's OpenSim model
#: (step H fits both, step I moves l0 inside the same box). The bound is issue 11 item 2's upper
#: end ("within a few per cent to ±15 %"); its reason: the model's values are measured, and
#: model predictions are most sensitive to tendon slack length (Ackland, Lin & Pandy 2012,
#: J Biomech 45:1463, Monte-Carlo analysis), so they may be corrected only a little.
SUBJECT_L0_RELATIVE_RANGE = 0.15
#: Step I: shortest tendon slack length a candidate l0 may leave (m); a numerical guard only.
MIN_TENDON_SLACK_LENGTH = 1e-3
#: Step I: tolerance on 0 ≤ b ≤ 1 (numerical slack of the compliant inverse).
ACTIVATION_TOLERANCE = 1e-6
#: Step I ``seed`` objective: b_min values within this of the best are ties.
SEED_TIE_TOLERANCE = 1e-4
#: Step I grid: candidates per pass and zoom passes (each pass ±2 cells of the previous best).
STEP_I_GRID = 161
STEP_I_ZOOMS = 2
#: Differential-evolution settings (scipy's names, calibration/kernel.py; deterministic for a seed).  popsize is per
#: searched unknown (m and n are solved exactly, so 12 × 15 = 180 members for the improved
#: variant); tol is kept tiny so that maxiter is the budget (tol = 1e-3 stopped every seed early
#: in one local optimum on rajagopal2016).  Tuned on the default cycle: 12 × 100 generations,
#: then the pattern search with pattern moves (calibration/kernel.py), reach a lower mean step-H
#: objective over 5 seeds than 12 × 150 generations with 200 coordinate sweeps (0.10327 against
#: 0.10334), the metabolic energy at J = 0 spreading 1.6 % (8 % after 12 × 400 generations
#: alone); with 80 generations one seed in five lands in a worse basin (docs/calibration.md;
#: benchmarks/bench_calibrate.py).
DE_POPSIZE = 12
DE_MAXITER = 100
DE_TOL = 1e-7
DE_MUTATION = (0.5, 1.0)
DE_RECOMBINATION = 0.9

#: ``progress(stage, fraction)`` of :func:`calibrate`: ``stage`` names the part running,
#: ``fraction`` in [0, 1] is the completed fraction of the whole call (non-decreasing; the last
#: call is exactly 1.0).  Plain Python, no terminal code: a display is the caller's business.
ProgressCallback = Callable[[str, float], None]
#: Stages reported by :func:`calibrate`, in order, with their share of the reported fraction
#: (display weights only, roughly the share of the wall time on the default cycle; no effect on
#: any result).  Step H reports one call per differential-evolution generation (fraction of
#: ``maxiter``; the search may converge earlier and then jumps to its end), step I one per zoom pass.
CALIBRATION_STAGES: tuple[tuple[str, float], ...] = (
    ("step H: differential evolution", 0.80),
    ("step H: polish", 0.05),
    ("step I: fiber-length grid search", 0.12),
    ("assembly", 0.03),
)


# --------------------------------------------------------------------------------------------
# settings
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModelSettings:
    """Model options of a calibration (and of the sweep that reads it): the ``[model]`` table.

    Parameters
    ----------
    curves : {"luo2022", "degroote2016"}
        Muscle curve set (:data:`exotendon.curves.CURVE_SETS`).
    tendon : {"compliant", "rigid"}
        Tendon model of the step-I inverse and the sweep (step H always uses the rigid tendon).
    pennation : {"none", "constant_thickness"}
        Pennation model.
    model_mass : float, optional
        Model subject mass [kg] converting model moments (N·m) to N·m/kg, in
        :data:`MODEL_MASS_BOUNDS` (20–300 kg). Default (None): the mass of the subject the
        muscles belong to (the anatomy's; :data:`PAPER_MODEL_MASS` = 70 kg for the paper's
        model); the calibration stores the value used.
    anatomy : {"subject", "paper"}
        ``"subject"`` (default): the anatomical model, the cycle's own subject's OpenSim model
        (``exotendon.anatomical_model``: paths and parameters, nothing geometric calibrated,
        no joint passive moment besides the muscles'). ``"paper"``: Luo et al. 2022's lever
        arms with calibrated β, their 70 kg subject's parameters and the Riener & Edrich 1999
        passive moment. The ``paper`` calibration variant implies it.
    osim : path, optional
        The subject's scaled OpenSim model (``[model] osim = "subject.osim"``), read by
        :func:`exotendon.osim_anatomy.muscles_from_osim` (needs ``pip install
        'exotendon[opensim]'``); default: the cycle's own shipped model, else a shipped model
        scaled to the subject (docs/anatomy.md).
    metabolic : {"luo2022", "umberger2010", "bhargava2004"}
        The metabolic model (:data:`exotendon.energy.METABOLIC_MODELS`) of the study's headline
        energy and optimum J* (the sweep reports all three side by side either way; docs/energy.md).
        The calibration's step-I ``metabolic`` objective keeps the paper's model.

    Examples
    --------
    >>> ModelSettings(curves="degroote2016").tendon
    'compliant'
    >>> ModelSettings().anatomy, ModelSettings().model_mass
    ('subject', None)
    """

    curves: str = choice(CURVE_SETS, "luo2022", "muscle curve set")
    tendon: str = choice(TENDON_MODELS, "compliant", "tendon model")
    pennation: str = choice(PENNATION_MODELS, "none", "pennation model")
    model_mass: float | None = quantity(
        "kg", *MODEL_MASS_BOUNDS, "model subject mass (default: the muscles' subject's)", default=None, optional=True,
        source="the anatomy's subject mass; Luo et al. 2022 §2.2 (170 cm / 70 kg) for the paper anatomy")
    anatomy: str = choice(ANATOMIES, "subject", "muscle model: the subject's OpenSim anatomy or the paper's")
    osim: Path | None = optional_path("the subject's scaled OpenSim model (needs the [opensim] extra)")
    metabolic: str = choice(METABOLIC_MODEL_NAMES, DEFAULT_METABOLIC_MODEL,
                            "metabolic model of the reported energy and J* (docs/energy.md)")

    def __post_init__(self) -> None:
        if isinstance(self.osim, str):
            object.__setattr__(self, "osim", Path(self.osim).expanduser())
        check_fields(self)
        if self.osim is not None and self.anatomy == "paper":
            raise ParameterError(
                f"ModelSettings.osim = {str(self.osim)!r} with anatomy = 'paper'; the paper's model "
                "has its own lever arms: expected anatomy = 'subject' to use an OpenSim model"
            )


def _emg_map(value: Any) -> tuple[tuple[str, str], ...]:
    if isinstance(value, Mapping):
        pairs = tuple(sorted(value.items()))
    else:
        pairs = tuple(tuple(p) for p in value)
    if any(len(p) != 2 or not all(isinstance(x, str) for x in p) for p in pairs):
        raise ValueError("muscle and channel names must be strings")
    return pairs


#: Fields of :class:`CalibrationSettings`.to_dict, in the order of calibration.json.
_FLAT_ORDER = ("variant", "objective", "seed", "curves", "tendon", "pennation", "model_mass",
               "emg_map", "popsize", "maxiter", "tol")


@dataclass(frozen=True)
class CalibrationSettings:
    """Everything that defines a calibration run besides the gait and the starting parameters.

    Parameters
    ----------
    variant : {"improved", "paper"}
        ``"paper"``: the paper's model (it implies ``model.anatomy = "paper"``) with exactly the
        unknowns H = [β⁰…, m, n] (8 for the built-in set). ``"improved"``: also an
        electromechanical delay and per-muscle activation gains and baselines (17 unknowns with
        the paper anatomy; 11 with the default subject anatomy, which has no β⁰).
    objective : {"metabolic", "seed", "tracking"}
        Step-I objective (docs/calibration.md).
    seed : int
        Seed of the differential-evolution optimizer, in [0, 2³² − 1].
    popsize, maxiter : int
        Differential-evolution population size per unknown (>= 4) and generations (>= 1).
    tol : float
        Differential-evolution relative tolerance (> 0).
    emg_map : mapping or pairs
        Muscle -> EMG channel name for :func:`exotendon.activation.test_activations`; stored as
        (muscle, channel) pairs (sorted when given as a mapping), so settings stay hashable.
    test_curves : {"auto", "raw", "emg"}
        Step-H test curves (:data:`TEST_CURVES`). ``"emg"``: baseline-removed, normalized
        envelopes through a per-muscle delay and shape factor (unknowns of the improved variant,
        bounded 10–100 ms and [−3, 0]; 40 ms and 0 fixed in the paper variant) and first-order
        activation dynamics (cited fixed defaults, docs/emg.md); the iliopsoas timing pattern
        goes through the same chain. ``"auto"`` (default) is resolved by the calibration:
        ``"emg"`` for the improved variant on a trial with EMG, else ``"raw"``.
    unmeasured_curves : {"pattern", "static_optimization"}
        Curves of the muscles without EMG on a trial with EMG (:data:`UNMEASURED_CURVES`):
        ``"pattern"`` (default) the published timing pattern; ``"static_optimization"`` (opt-in,
        hybrid) the static optimization on the starting model, labelled
        ``"static optimization (hybrid): ..."`` (docs/calibration.md, "Hybrid curves").
    model : ModelSettings
        Curves, tendon, pennation, model mass; also readable flat (``settings.tendon``).

    Examples
    --------
    >>> CalibrationSettings(variant="paper", emg_map={"hamstrings": "medial_hamstrings"}).emg_map
    (('hamstrings', 'medial_hamstrings'),)
    """

    variant: str = choice(VARIANTS, "improved", "calibration variant")
    objective: str = choice(OBJECTIVES, DEFAULT_OBJECTIVE, "step-I objective")
    seed: int = integer(0, 2**32 - 1, "random seed of the global optimizer", default=0)
    popsize: int = integer(4, None, "differential-evolution population size per unknown", default=DE_POPSIZE)
    maxiter: int = integer(1, None, "differential-evolution generations", default=DE_MAXITER)
    tol: float = quantity("1", 0.0, None, "differential-evolution relative tolerance", default=DE_TOL,
                          lower_open=True)
    emg_map: tuple[tuple[str, str], ...] = custom(_emg_map, "a table muscle = \"channel\"",
                                                  "muscle -> EMG channel", default=(), dump=dict)
    model: ModelSettings = field(default_factory=ModelSettings)
    test_curves: str = choice(TEST_CURVES, "auto", "step-H test curves: 'auto' (emg with measured EMG in "
                              "the improved variant, else raw), 'raw' (the paper's) or 'emg' "
                              "(exotendon.emg: baseline, normalization, per-muscle delay, dynamics)")
    unmeasured_curves: str = choice(UNMEASURED_CURVES, "pattern", "test curves of muscles without EMG next to "
                                    "measured ones: 'pattern' (published timing) or 'static_optimization' "
                                    "(hybrid, on the starting model)")

    def __post_init__(self) -> None:
        if isinstance(self.seed, (np.integer,)):
            object.__setattr__(self, "seed", int(self.seed))
        if not isinstance(self.model, ModelSettings):
            raise ParameterError(f"CalibrationSettings.model = {self.model!r}; expected a ModelSettings")
        if self.variant == "paper" and self.model.anatomy != "paper":
            if self.model.osim is not None:
                raise ParameterError(
                    f"CalibrationSettings.variant = 'paper' with model osim = {str(self.model.osim)!r}; "
                    "the paper variant is the paper's lever-arm model: expected variant = 'improved' "
                    "to calibrate an OpenSim model"
                )
            # the paper variant is the paper's whole model: it implies the paper anatomy
            object.__setattr__(self, "model", dataclasses.replace(self.model, anatomy="paper"))
        if self.variant == "paper" and self.test_curves == "auto":  # exactly the paper's curves
            object.__setattr__(self, "test_curves", "raw")
        check_fields(self)

    # the flat view read by the sweep, the OpenSim export and the report
    curves = property(lambda self: self.model.curves, doc="Curve set (``model.curves``).")
    tendon = property(lambda self: self.model.tendon, doc="Tendon model (``model.tendon``).")
    pennation = property(lambda self: self.model.pennation, doc="Pennation model (``model.pennation``).")
    model_mass = property(lambda self: self.model.model_mass, doc="Model mass [kg] (``model.model_mass``).")
    anatomy = property(lambda self: self.model.anatomy, doc="Muscle model (``model.anatomy``).")
    osim = property(lambda self: self.model.osim, doc="OpenSim model (``model.osim``).")

    def to_dict(self) -> dict[str, Any]:
        """Flat JSON-ready dict (the calibration.json ``settings`` section, unchanged format)."""
        # the anatomy is saved with the geometry (a lever-arm geometry is the paper's; a path
        # geometry records its source), so the layout of calibration.json is unchanged
        out = {k: ([list(p) for p in self.emg_map] if k == "emg_map" else getattr(self, k)) for k in _FLAT_ORDER}
        if self.test_curves != "raw":  # files of the paper's scheme keep their layout
            out["test_curves"] = self.test_curves
        if self.unmeasured_curves != "pattern":  # default files keep their layout
            out["unmeasured_curves"] = self.unmeasured_curves
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "CalibrationSettings":
        """Inverse of :meth:`to_dict` (the flat section of every calibration.json written so far;
        a file without ``test_curves`` was written with the ``"raw"`` curves)."""
        return cls.from_options(**{"test_curves": "raw", **dict(data)})

    def replace(self, **changes: Any) -> "CalibrationSettings":
        """A copy with fields of this class or of :class:`ModelSettings` changed by name.

        Examples
        --------
        >>> CalibrationSettings().replace(tendon="rigid", seed=2).model.tendon
        'rigid'
        """
        return self.from_options(self, **changes)

    @classmethod
    def from_options(cls, base: "CalibrationSettings | None" = None, **options: Any) -> "CalibrationSettings":
        """``base`` (default the defaults) with fields of this class or of :class:`ModelSettings`
        replaced by name, e.g. ``from_options(variant="paper", tendon="rigid")``."""
        base = cls() if base is None else base
        own = {f.name for f in dataclasses.fields(cls)} - {"model"}
        model_fields = {f.name for f in dataclasses.fields(ModelSettings)}
        unknown = sorted(set(options) - own - model_fields - {"model"})
        if unknown:
            raise ParameterError(
                f"calibration option {unknown[0]!r} is unknown; expected one of {sorted(own | model_fields)}"
            )
        model = options.pop("model", None) or base.model
        model_changes = {k: options.pop(k) for k in list(options) if k in model_fields}
        if model_changes:
            model = dataclasses.replace(model, **model_changes)
        return dataclasses.replace(base, model=model, **options)


@dataclass(frozen=True)
class StepHParameters:
    """Step-H unknowns (and the improved variant's extra activation unknowns).

    ``beta0`` holds the lever-arm angles β⁰ (rad) in the geometry's order (``beta_names``; β1…β6
    for the built-in set); ``gain`` and ``offset`` one value per muscle.  For the paper variant
    ``delay = 0``, ``gain = 1`` and ``offset = 0`` (the test activations used as they are).

    Examples
    --------
    >>> h = StepHParameters(beta0=(1.0,) * 6, flexor_scale=1.2, extensor_scale=0.8)
    >>> h.force_scales.tolist()
    [1.2, 1.2, 0.8, 0.8]
    >>> StepHParameters(beta0=(1.0,) * 6, flexor_scale=2.0, extensor_scale=1.0)
    Traceback (most recent call last):
    ...
    exotendon.errors.ParameterError: StepHParameters.flexor_scale = 2.0 1 is out of bounds; expected within [0.5, 1.5]
    """

    beta0: tuple[float, ...] = quantity("rad", 0.0, math.pi, "lever-arm angles β⁰ (neutral)")
    flexor_scale: float = quantity("1", *FORCE_SCALE_BOUNDS, "m: F_max scale of the hip flexors")
    extensor_scale: float = quantity("1", *FORCE_SCALE_BOUNDS, "n: F_max scale of the hip extensors")
    delay: float = quantity("s", *DELAY_BOUNDS, "electromechanical delay", default=0.0,
                            source="Cavanagh & Komi 1979; Corcos et al. 1992")
    gain: tuple[float, ...] = quantity("1", 0.0, 1.0, "activation gain per muscle", default=(1.0,) * 4)
    offset: tuple[float, ...] = quantity("1", 0.0, 1.0, "activation baseline per muscle", default=(0.0,) * 4)
    strength: tuple[float, ...] = quantity("1", *STRENGTH_FACTOR_BOUNDS, "per-muscle strength factor "
                                           "(subject anatomy, improved variant; empty: none)", default=())
    l0_factor: tuple[float, ...] = quantity("1", 0.5, 1.5, "per-muscle l0 factor of step H (empty: none)",
                                            default=())
    slack_factor: tuple[float, ...] = quantity("1", 0.5, 1.5, "per-muscle tendon slack factor of step H "
                                               "(empty: none)", default=())
    delays: tuple[float, ...] = quantity("s", *DELAY_BOUNDS, "per-muscle electromechanical delay "
                                         "(test_curves = 'emg'; empty: the one delay)", default=())
    shape_factor: tuple[float, ...] = quantity("1", -3.0, 0.0, "per-muscle activation shape factor A "
                                               "(test_curves = 'emg'; empty: none, linear)", default=(),
                                               source="Lloyd & Besier 2003")

    def __post_init__(self) -> None:
        for name in ("beta0", "gain", "offset", "strength", "l0_factor", "slack_factor", "delays", "shape_factor"):
            object.__setattr__(self, name, tuple(float(v) for v in np.ravel(getattr(self, name))))
        if len(self.gain) != len(self.offset) or not self.gain:
            raise ParameterError(
                f"StepHParameters has {len(self.gain)} gains and {len(self.offset)} offsets; expected "
                "one gain and offset per muscle (β⁰: one per lever arm, none for a path-model geometry)"
            )
        check_bounds(self)

    def scales(self, hip_action: Sequence[str]) -> np.ndarray:
        """F_max scale per muscle: m for the flexors, n for the extensors of ``hip_action``."""
        return np.array([self.flexor_scale if a == "flexor" else self.extensor_scale for a in hip_action])

    @property
    def force_scales(self) -> np.ndarray:
        """F_max scale per muscle of the built-in set (:meth:`scales` for another set)."""
        return self.scales([r.hip_action for r in default_muscle_table().records])
