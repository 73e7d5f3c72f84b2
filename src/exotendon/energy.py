"""Muscle metabolic energy models: one protocol, implementations selected by name.

A metabolic model turns the state of the muscle fibers into metabolic power [W], split by
term (e.g. activation/maintenance heat, shortening heat, mechanical work). It sees everything a
published model needs (:class:`MetabolicInputs`): activation, the fiber length and velocity
(normalized and SI), the force-length and force-velocity multipliers f_L and f_V, and the
muscle parameters (:class:`exotendon.parameters.MuscleArrays`: F_max, l0, V_max, PCSA, ...,
from which models such as Umberger 2010 or Bhargava 2004 can derive a muscle mass).

:func:`exotendon.muscle.inverse_dynamics` and :func:`exotendon.muscle.forward_force` compute
``metabolic_power`` through the model they are given (default ``"luo2022"``), so the
calibration and the stiffness sweep use the same model.

Implementations (:data:`METABOLIC_MODELS`)
-------------------------------------------
``"luo2022"`` (:class:`Luo2022Metabolic`)
    Luo et al. (2022) eqs. 12–14: P = max(a, 0) · F_max · V_max · f_ME(ṽ), with the
    Krishnaswamy et al. (2011) form f_ME of :func:`exotendon.curves.metabolic_rate`. It lumps
    the heat and work rates into one term, ``"lumped"``. A negative activation (the inverse
    dynamics reports it as computed) releases no energy: max(a, 0).

``"umberger2010"`` (:class:`Umberger2010Metabolic`)
    Umberger et al. (2003) with Umberger (2010), as OpenSim 4.6's
    ``Umberger2010MuscleMetabolicsProbe`` with its defaults (recruitment by excitation, negative
    work counted, no negative total, 1 W/kg heat floor, no basal rate).
``"bhargava2004"`` (:class:`Bhargava2004Metabolic`)
    Bhargava et al. (2004), as OpenSim 4.6's ``Bhargava2004MuscleMetabolicsProbe`` (defaults).

Both take the muscle mass m = F_max / σ · ρ · l0 (σ the model's own specific tension, ρ of
Mendez & Keys 1960) and the slow-twitch fractions of Uchida et al. 2016
(:data:`SLOW_TWITCH_FRACTIONS`); they match OpenSim's probes term by term to round-off
(docs/energy.md, ``tests/validation/test_opensim_metabolics.py``).

A new model is one class with a ``name`` and a ``power(inputs) -> MetabolicPower`` method,
added to :data:`METABOLIC_MODELS` (docs/architecture.md).

Examples
--------
>>> import numpy as np
>>> from exotendon.parameters import luo2022_subject
>>> m = luo2022_subject().arrays()
>>> x = MetabolicInputs.from_fiber(
...     activation=np.full((4, 1), 0.5), fiber_length=m.optimal_fiber_length[:, None],
...     fiber_velocity=np.zeros((4, 1)), active_force_length=np.ones((4, 1)),
...     force_velocity=np.ones((4, 1)), muscles=m)
>>> p = get_metabolic_model("luo2022").power(x)
>>> tuple(p.terms), p.total.shape
(('lumped',), (4, 1))
>>> bool(np.allclose(p.total[:, 0], 0.5 * m.max_isometric_force * m.max_fiber_velocity * 0.07))
True
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from ._fields import check_fields, custom, flag, quantity
from .curves import metabolic as _mc
from .curves import metabolic_rate
from .errors import ParameterError
from .parameters import SPECIFIC_TENSION_ARNOLD2010

__all__ = [
    "MetabolicInputs",
    "MetabolicPower",
    "MetabolicModel",
    "Luo2022Metabolic",
    "Umberger2010Metabolic",
    "Bhargava2004Metabolic",
    "SLOW_TWITCH_FRACTIONS",
    "METABOLIC_SPECIFIC_TENSION",
    "METABOLIC_MODELS",
    "METABOLIC_MODEL_NAMES",
    "DEFAULT_METABOLIC_MODEL",
    "get_metabolic_model",
]


@dataclass(frozen=True)
class MetabolicInputs:
    """What a metabolic model may use, arrays ``(..., M, N)`` (parameters broadcast ``(..., M, 1)``).

    Attributes
    ----------
    activation : numpy.ndarray
        Activation a [1], as computed (may be < 0 or > 1 in the sweep).
    normalized_fiber_length : numpy.ndarray
        l̃ = L_M / l0 [1].
    normalized_fiber_velocity : numpy.ndarray
        ṽ = −V_M / V_max [1], positive in shortening.
    fiber_length : numpy.ndarray
        L_M [m].
    fiber_velocity : numpy.ndarray
        V_M = dL_M/dt [m/s], positive in lengthening.
    active_force_length, force_velocity : numpy.ndarray
        f_L(l̃), f_V(ṽ) [1].
    max_isometric_force, optimal_fiber_length, max_fiber_velocity : numpy.ndarray
        F_max [N], l0 [m], V_max [m/s], shape ``(..., M, 1)``.
    muscles : object
        The muscle parameters (:class:`exotendon.parameters.MuscleArrays`) for models that
        need more (the muscle names select the fibre-type fractions).
    passive_force_length : numpy.ndarray, optional
        f_PE(l̃) [1] (Bhargava's shortening heat uses the total fibre force); None: 0.
    excitation : numpy.ndarray, optional
        Neural excitation u [1] (Umberger's and Bhargava's recruitment use it); None: u = a,
        as in an inverse (static-optimization) analysis where the controls are the activations.
    """

    activation: np.ndarray
    normalized_fiber_length: np.ndarray
    normalized_fiber_velocity: np.ndarray
    fiber_length: np.ndarray
    fiber_velocity: np.ndarray
    active_force_length: np.ndarray
    force_velocity: np.ndarray
    max_isometric_force: np.ndarray
    optimal_fiber_length: np.ndarray
    max_fiber_velocity: np.ndarray
    muscles: Any = None
    passive_force_length: Any = None
    excitation: Any = None

    @classmethod
    def from_fiber(
        cls,
        *,
        activation: Any,
        fiber_length: Any,
        fiber_velocity: Any,
        active_force_length: Any,
        force_velocity: Any,
        muscles: Any,
        passive_force_length: Any = None,
        excitation: Any = None,
    ) -> MetabolicInputs:
        """Build the inputs from the SI fiber state and the muscle parameters.

        Parameters
        ----------
        activation, fiber_length, fiber_velocity, active_force_length, force_velocity : array_like
            ``(..., M, N)``: a [1], L_M [m], V_M [m/s, lengthening +], f_L, f_V [1].
        muscles : exotendon.parameters.MuscleArrays
            Per-muscle parameters ``(M,)``.
        passive_force_length, excitation : array_like, optional
            f_PE [1] and u [1], ``(..., M, N)`` (None: 0 and u = a).

        Returns
        -------
        MetabolicInputs
        """
        e = lambda v: np.asarray(v, dtype=float)[..., None]  # noqa: E731
        l0, vmax = e(muscles.optimal_fiber_length), e(muscles.max_fiber_velocity)
        lm = np.asarray(fiber_length, dtype=float)
        vm = np.asarray(fiber_velocity, dtype=float)
        return cls(
            activation=np.asarray(activation, dtype=float),
            normalized_fiber_length=lm / l0,
            normalized_fiber_velocity=-vm / vmax,
            fiber_length=lm,
            fiber_velocity=vm,
            active_force_length=np.asarray(active_force_length, dtype=float),
            force_velocity=np.asarray(force_velocity, dtype=float),
            max_isometric_force=e(muscles.max_isometric_force),
            optimal_fiber_length=l0,
            max_fiber_velocity=vmax,
            muscles=muscles,
            passive_force_length=None if passive_force_length is None else np.asarray(passive_force_length, dtype=float),
            excitation=None if excitation is None else np.asarray(excitation, dtype=float),
        )


@dataclass(frozen=True)
class MetabolicPower:
    """Metabolic power [W] by term; ``total`` is their sum.

    Attributes
    ----------
    terms : Mapping[str, numpy.ndarray]
        Power of each term [W], arrays ``(..., M, N)``.
    total : numpy.ndarray
        Σ terms [W].
    """

    terms: Mapping[str, np.ndarray]
    total: np.ndarray


@runtime_checkable
class MetabolicModel(Protocol):
    """A muscle metabolic energy model: ``power(inputs) -> MetabolicPower`` [W]."""

    name: str

    def power(self, inputs: MetabolicInputs) -> MetabolicPower:
        """Metabolic power by term [W], arrays ``(..., M, N)``."""
        ...


@dataclass(frozen=True)
class Luo2022Metabolic:
    """Luo et al. (2022) eqs. 12–14: P = max(a, 0) F_max V_max f_ME(ṽ) [W], one lumped term.

    f_ME is :func:`exotendon.curves.metabolic_rate` (Krishnaswamy et al. 2011 form).
    dP/dṽ = max(a, 0) F_max V_max f_ME'(ṽ) (:func:`exotendon.curves.metabolic_rate_derivative`).

    Examples
    --------
    >>> x = MetabolicInputs(np.array(-0.2), 1.0, 0.0, 0.1, 0.0, 1.0, 1.0, 1000.0, 0.1, 1.0)
    >>> float(Luo2022Metabolic().power(x).total)   # a negative activation releases nothing
    0.0
    """

    name: ClassVar[str] = "luo2022"

    def power(self, inputs: MetabolicInputs) -> MetabolicPower:
        """P = max(a, 0) F_max V_max f_ME(ṽ) [W] as the single term ``"lumped"``."""
        a = np.asarray(inputs.activation, dtype=float)
        p = (
            np.where(a < 0.0, 0.0, a)
            * inputs.max_isometric_force
            * inputs.max_fiber_velocity
            * metabolic_rate(inputs.normalized_fiber_velocity)
        )
        return MetabolicPower(terms=MappingProxyType({"lumped": p}), total=p)



#: Slow-twitch fibre fraction per muscle name (Uchida et al. 2016 from Johnson et al. 1973;
#: hamstrings F_max-weighted over its parts; :mod:`exotendon.curves.metabolic`).
SLOW_TWITCH_FRACTIONS: Mapping[str, float] = MappingProxyType({
    "iliopsoas": _mc.UCHIDA2016_SLOW_TWITCH_ILIOPSOAS,
    "rectus_femoris": _mc.UCHIDA2016_SLOW_TWITCH_RECTUS_FEMORIS,
    "gluteus_maximus": _mc.UCHIDA2016_SLOW_TWITCH_GLUTEUS_MAXIMUS,
    "hamstrings": _mc.UCHIDA2016_SLOW_TWITCH_HAMSTRINGS,
})
#: Specific tension [Pa] turning F_max into a cross-section for the muscle mass: that of the
#: model's own F_max (σ PCSA, Arnold et al. 2010), so m = ρ PCSA l0 is the muscle's mass.
#: OpenSim's probes default to 0.25 MPa (:data:`exotendon.curves.OPENSIM_PROBE_SPECIFIC_TENSION`).
METABOLIC_SPECIFIC_TENSION = SPECIFIC_TENSION_ARNOLD2010


def _slow_twitch_pairs(value: Any) -> tuple[tuple[str, float], ...]:
    pairs = tuple(sorted((dict(value) if isinstance(value, Mapping) else dict(value)).items()))
    if not all(isinstance(k, str) and 0.0 <= float(r) <= 1.0 for k, r in pairs):
        raise ValueError("")
    return tuple((k, float(r)) for k, r in pairs)


def _muscle_model_fields(obj: Any, inputs: MetabolicInputs) -> tuple[np.ndarray, ...]:
    """(a ≥ 0, u ≥ 0, mass [kg] (..., M, 1), slow-twitch fraction (M, 1), f_PE)."""
    a = np.maximum(np.asarray(inputs.activation, dtype=float), 0.0)
    u = a if inputs.excitation is None else np.maximum(np.asarray(inputs.excitation, dtype=float), 0.0)
    mass = inputs.max_isometric_force / obj.specific_tension * obj.density * inputs.optimal_fiber_length
    names = tuple(getattr(inputs.muscles, "names", ()) or ())
    table = dict(obj.slow_twitch)
    m = np.shape(inputs.max_isometric_force)[-2] if np.ndim(inputs.max_isometric_force) >= 2 else 1
    st = np.array([table.get(n, _mc.DEFAULT_SLOW_TWITCH) for n in names] if len(names) == m
                  else [_mc.DEFAULT_SLOW_TWITCH] * m, dtype=float)[:, None]
    f_pe = 0.0 if inputs.passive_force_length is None else np.asarray(inputs.passive_force_length, dtype=float)
    return a, u, mass, st, f_pe


def _recruitment(st: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bhargava et al. (2004) recruitment: slow and fast excitations r sin(πu/2), (1−r)(1−cos(πu/2))."""
    return st * np.sin(0.5 * np.pi * u), (1.0 - st) * (1.0 - np.cos(0.5 * np.pi * u))


def _clamped_total(heat_terms: dict[str, np.ndarray], shortening: str, work: np.ndarray,
                   mass: np.ndarray, *, forbid_negative: bool, minimum_heat: bool) -> dict[str, np.ndarray]:
    """Per-term power [W] with OpenSim's two safeguards, in its order.

    1. ``forbid_negative``: where heat + work < 0, the shortening term is raised so the total is 0.
    2. ``minimum_heat``: the heat rate is floored at :data:`~exotendon.curves.MINIMUM_HEAT_RATE`
       W/kg; the lift is its own term ``"minimum_heat"``.
    """
    terms = dict(heat_terms)
    before = sum(terms.values()) + work
    if forbid_negative:
        terms[shortening] = terms[shortening] - np.minimum(before, 0.0)
    heat = sum(terms.values())
    floor = np.maximum(_mc.MINIMUM_HEAT_RATE * mass - heat, 0.0) if minimum_heat else np.zeros_like(heat)
    terms["minimum_heat"] = floor
    terms["mechanical_work"] = work
    return terms


@dataclass(frozen=True)
class _FibreTypeModel:
    """The fields and the muscle mass that the Umberger 2010 and Bhargava 2004 models share
    (mass from F_max, σ, ρ and l0; slow-twitch fractions per muscle; OpenSim's two safeguards)."""

    specific_tension: float = quantity("Pa", 1e5, 1e6, "specific tension of the muscle mass", default=METABOLIC_SPECIFIC_TENSION,
                                       source="Arnold et al. 2010 (the model's F_max); OpenSim's probes: 0.25 MPa")
    density: float = quantity("kg/m³", 1000.0, 1100.0, "muscle density", default=_mc.MUSCLE_DENSITY,
                              source="Mendez & Keys 1960")
    slow_twitch: tuple = custom(_slow_twitch_pairs, "a mapping muscle -> fraction in [0, 1]",
                                "slow-twitch fibre fraction per muscle (others 0.5)",
                                default=tuple(sorted(SLOW_TWITCH_FRACTIONS.items())))
    forbid_negative_total: bool = flag(True, "raise the shortening heat so no muscle's total is negative")
    minimum_heat: bool = flag(True, "floor the heat rate at 1 W/kg (Umberger et al. 2003)")

    def __post_init__(self) -> None:
        check_fields(self)

    def muscle_mass(self, inputs: MetabolicInputs) -> np.ndarray:
        """m = F_max / σ · ρ · l0 [kg], ``(..., M, 1)``."""
        return _muscle_model_fields(self, inputs)[2]


@dataclass(frozen=True)
class Umberger2010Metabolic(_FibreTypeModel):
    """Umberger et al. (2003) with Umberger (2010), as OpenSim 4.6's ``Umberger2010MuscleMetabolicsProbe``.

    Per muscle of mass m = F_max / σ · ρ · l0 [kg], fast fraction f = 1 − r' (r' the slow-twitch
    fraction r, recruited by excitation: r' = r sin(πu/2) / (r sin(πu/2) + (1 − r)(1 − cos(πu/2)))
    with ``recruitment``, Uchida et al. 2016), A = u if u > a else (u + a)/2, S = 1.5 (aerobic),
    ṽ = V_M / l0 [l0/s, lengthening +], v_max = V_max / l0, all in W/kg then times m:

    * activation-maintenance ``"activation_maintenance"``: S A^0.6 (128 f + 25), times
      (0.4 + 0.6 f_L) above l0;
    * shortening (ṽ ≤ 0) S A² [min(−α_ST ṽ, 100) r' − α_FT ṽ f], α_ST = 100 / (v_max/2.5),
      α_FT = 153 / v_max; lengthening S A · 4 α_ST ṽ (Umberger 2010's α_L = 4 α_ST; 0.3 in 2003);
      times f_L above l0: ``"shortening_lengthening"``;
    * mechanical work ``"mechanical_work"``: −F_CE V_M / m with F_CE = F_max a f_L f_V, negative in
      lengthening (Umberger 2010; ``negative_work=False``: 0 there, as in 2003);
    * where the total would be negative the shortening term is raised to make it 0
      (``forbid_negative_total``, OpenSim's default), and the heat rate is floored at 1 W/kg
      (``"minimum_heat"``, Umberger et al. 2003 p. 104). Basal rate: not included.

    Activations (and excitations) below 0 are taken as 0. Without an excitation, u = a.

    Examples
    --------
    >>> from exotendon.parameters import luo2022_subject
    >>> m = luo2022_subject().arrays()
    >>> x = MetabolicInputs.from_fiber(activation=np.ones((4, 1)), fiber_length=m.optimal_fiber_length[:, None],
    ...     fiber_velocity=np.zeros((4, 1)), active_force_length=np.ones((4, 1)),
    ...     force_velocity=np.ones((4, 1)), muscles=m)
    >>> p = Umberger2010Metabolic().power(x)
    >>> mass = Umberger2010Metabolic().muscle_mass(x)
    >>> round(float(p.total[2, 0] / mass[2, 0]), 3)   # isometric, a = u = 1: 1.5 (128 (1 − 0.55) + 25)
    123.9
    """

    name: ClassVar[str] = "umberger2010"
    recruitment: bool = flag(True, "Bhargava et al. 2004 fibre recruitment by excitation (OpenSim's default)")
    negative_work: bool = flag(True, "count negative fibre work, with α_L = 4 α_ST (Umberger 2010)")

    def power(self, inputs: MetabolicInputs) -> MetabolicPower:
        """Power [W] by term (see the class docstring)."""
        a, u, mass, st, _ = _muscle_model_fields(self, inputs)
        if self.recruitment:
            slow, fast = _recruitment(st, u)
            with np.errstate(invalid="ignore", divide="ignore"):
                r = np.where(u > 0.0, slow / (slow + fast), 1.0)
        else:
            r = np.broadcast_to(st, np.shape(u))
        big_a = np.where(u > a, u, 0.5 * (u + a))
        lt = inputs.normalized_fiber_length
        f_l = inputs.active_force_length
        above = lt > 1.0
        h = _mc.UMBERGER_AM_FAST * (1.0 - r) + _mc.UMBERGER_AM_BASE
        am = _mc.UMBERGER_AEROBIC_FACTOR * big_a ** _mc.UMBERGER_AM_EXPONENT * h
        am = np.where(above, am * (_mc.UMBERGER_AM_LENGTH_FLOOR + (1.0 - _mc.UMBERGER_AM_LENGTH_FLOOR) * f_l), am)
        vn = inputs.fiber_velocity / inputs.optimal_fiber_length  # l0/s, lengthening +
        vmax = inputs.max_fiber_velocity / inputs.optimal_fiber_length
        alpha_st = _mc.UMBERGER_SHORTENING_ST / (vmax / _mc.UMBERGER_VMAX_RATIO_FT_ST)
        alpha_ft = _mc.UMBERGER_SHORTENING_FT / vmax
        short = _mc.UMBERGER_AEROBIC_FACTOR * big_a ** 2 * (
            np.minimum(-alpha_st * vn, _mc.UMBERGER_MAX_SHORTENING_HEAT) * r - alpha_ft * vn * (1.0 - r))
        k_l = _mc.UMBERGER2010_LENGTHENING_FACTOR if self.negative_work else _mc.UMBERGER2003_LENGTHENING_FACTOR
        long_ = _mc.UMBERGER_AEROBIC_FACTOR * big_a * k_l * alpha_st * vn
        sl = np.where(vn <= 0.0, short, long_)
        sl = np.where(above, sl * f_l, sl)
        f_ce = np.maximum(inputs.max_isometric_force * a * f_l * inputs.force_velocity, 0.0)
        work = -f_ce * inputs.fiber_velocity
        if not self.negative_work:
            work = np.where(inputs.fiber_velocity <= 0.0, work, 0.0)
        terms = _clamped_total({"activation_maintenance": am * mass, "shortening_lengthening": sl * mass},
                               "shortening_lengthening", work, mass,
                               forbid_negative=self.forbid_negative_total, minimum_heat=self.minimum_heat)
        return MetabolicPower(terms=MappingProxyType(terms), total=sum(terms.values()))


@dataclass(frozen=True)
class Bhargava2004Metabolic(_FibreTypeModel):
    """Bhargava et al. (2004), as OpenSim 4.6's ``Bhargava2004MuscleMetabolicsProbe`` (its defaults).

    Per muscle of mass m = F_max / σ · ρ · l0 [kg], slow fraction r, recruited excitations
    u_ST = r sin(πu/2), u_FT = (1 − r)(1 − cos(πu/2)) (u = a without an excitation):

    * activation heat ``"activation"``: m (40 u_ST + 133 u_FT) (decay function 1, as OpenSim);
    * maintenance heat ``"maintenance"``: m g(l̃) (74 u_ST + 111 u_FT), g piecewise linear
      through (0, 0.5), (0.5, 0.5), (1, 1), (1.5, 0), (2, 0);
    * shortening heat ``"shortening"``: −0.25 F_M V_M in shortening, 0 in lengthening, with the
      total fibre force F_M = F_max (a f_L f_V + f_PE);
    * mechanical work ``"mechanical_work"``: −F_CE V_M, F_CE = F_max a f_L f_V, negative in
      lengthening (OpenSim's ``include_negative_mechanical_work``);
    * the same safeguards as :class:`Umberger2010Metabolic` (no negative total, heat ≥ 1 W/kg).
      Basal rate: not included.

    Examples
    --------
    >>> from exotendon.parameters import luo2022_subject
    >>> m = luo2022_subject().arrays()
    >>> x = MetabolicInputs.from_fiber(activation=np.ones((4, 1)), fiber_length=m.optimal_fiber_length[:, None],
    ...     fiber_velocity=np.zeros((4, 1)), active_force_length=np.ones((4, 1)),
    ...     force_velocity=np.ones((4, 1)), muscles=m)
    >>> p = Bhargava2004Metabolic().power(x)
    >>> round(float(p.total[2, 0] / Bhargava2004Metabolic().muscle_mass(x)[2, 0]), 2)  # 0.55·114 + 0.45·244
    172.5
    """

    name: ClassVar[str] = "bhargava2004"
    negative_work: bool = flag(True, "count negative fibre work (OpenSim's default)")

    def power(self, inputs: MetabolicInputs) -> MetabolicPower:
        """Power [W] by term (see the class docstring)."""
        a, u, mass, st, f_pe = _muscle_model_fields(self, inputs)
        slow, fast = _recruitment(st, u)
        act = mass * (_mc.BHARGAVA_ACTIVATION_ST * slow + _mc.BHARGAVA_ACTIVATION_FT * fast)
        g = np.interp(inputs.normalized_fiber_length, _mc.BHARGAVA_MAINTENANCE_LENGTH_X, _mc.BHARGAVA_MAINTENANCE_LENGTH_Y)
        maint = mass * g * (_mc.BHARGAVA_MAINTENANCE_ST * slow + _mc.BHARGAVA_MAINTENANCE_FT * fast)
        f_act = inputs.max_isometric_force * a * inputs.active_force_length * inputs.force_velocity
        f_total = f_act + inputs.max_isometric_force * f_pe
        v = inputs.fiber_velocity
        short = np.where(v <= 0.0, -_mc.BHARGAVA_SHORTENING_COEFFICIENT * f_total * v, 0.0)
        work = -f_act * v
        if not self.negative_work:
            work = np.where(v <= 0.0, work, 0.0)
        terms = _clamped_total({"activation": act, "maintenance": maint, "shortening": short}, "shortening",
                               work, mass, forbid_negative=self.forbid_negative_total, minimum_heat=self.minimum_heat)
        return MetabolicPower(terms=MappingProxyType(terms), total=sum(terms.values()))


#: Metabolic models by name (``get_metabolic_model``).
METABOLIC_MODELS: Mapping[str, MetabolicModel] = MappingProxyType({
    "luo2022": Luo2022Metabolic(), "umberger2010": Umberger2010Metabolic(), "bhargava2004": Bhargava2004Metabolic()})
#: Names of :data:`METABOLIC_MODELS` (the choices of ``[model] metabolic``).
METABOLIC_MODEL_NAMES: tuple[str, ...] = tuple(METABOLIC_MODELS)
#: The model of the paper, used unless another is named.
DEFAULT_METABOLIC_MODEL = "luo2022"


def get_metabolic_model(model: str | MetabolicModel = DEFAULT_METABOLIC_MODEL) -> MetabolicModel:
    """The metabolic model called ``model`` (or ``model`` itself when it is one).

    Parameters
    ----------
    model : str or MetabolicModel
        A name of :data:`METABOLIC_MODELS` (``"luo2022"``) or a model object.

    Returns
    -------
    MetabolicModel

    Raises
    ------
    ParameterError
        For an unknown name or an object without ``power``.

    Examples
    --------
    >>> get_metabolic_model("luo2022").name
    'luo2022'
    """
    if isinstance(model, str):
        if model not in METABOLIC_MODELS:
            raise ParameterError(
                f"metabolic model {model!r} is unknown; expected one of {tuple(METABOLIC_MODELS)}"
            )
        return METABOLIC_MODELS[model]
    if not callable(getattr(model, "power", None)):
        raise ParameterError(f"metabolic model = {model!r}; expected a name or an object with power(inputs)")
    return model
