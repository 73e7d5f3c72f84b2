"""Core of the Hill muscle-tendon unit solvers: the state record, the parameter broadcast and
input checks shared by :mod:`exotendon.muscle` (inverse dynamics, linearizations) and
:mod:`exotendon._forward` (forward force). Conventions: :mod:`exotendon.muscle`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from .curves import TENDON_STRAIN_AT_ONE_NORM_FORCE as CURVE_REFERENCE_STRAIN
from .curves import CurveSet, get_curve_set
from .energy import MetabolicInputs
from .errors import ParameterError
from .parameters import MuscleArrays, MuscleSet

__all__ = [
    "MuscleState",
    "ForceCoefficients",
    "Params",
    "params",
    "curve_set",
    "muscle_arrays",
    "check_choice",
    "samples",
    "stride",
    "tendon_force_at",
    "fiber_from_projection",
    "assemble",
    "TENDONS",
    "PENNATIONS",
    "FIBER_VELOCITIES",
    "ACTIVE_MULTIPLIER_FLOOR",
    "MIN_FIBER_PROJECTION",
    "BISECTION_ITERATIONS",
    "JUMP_THRESHOLD",
    "LINE_SEARCH_HALVINGS",
    "DEFAULT_TOLERANCE",
    "DEFAULT_MAX_ITERATIONS",
    "CURVE_REFERENCE_STRAIN",
]

#: Floor of |f_L · f_V| in the activation inversion b = (F_T/cos α − F_PE)/(F_max f_L f_V).
#: Where |f_L f_V| is below it, the denominator is replaced by this value and the sample is
#: flagged in ``MuscleState.activation_ill_conditioned`` (b is then not meaningful).
ACTIVE_MULTIPLIER_FLOOR = 1e-6
#: Smallest fiber projection along the tendon, as a fraction of l0. Lower end of the bracket of
#: the compliant-tendon root finder; inverse dynamics clamps shorter fibers to it and flags them
#: in ``fiber_length_clamped``.
MIN_FIBER_PROJECTION = 0.01
#: Bisection halvings: 2^-64 of any bracket below 2 m is below double-precision spacing.
BISECTION_ITERATIONS = 64
#: Size of a discontinuity of the equilibrium residual, as a fraction of F_max, above which a
#: sample is treated as sitting on a jump (luo2022's passive step is 0.0238 F_max).
JUMP_THRESHOLD = 1e-4
#: Step halvings of the backtracking line search of the periodic Newton solver.
LINE_SEARCH_HALVINGS = 20
#: Default convergence tolerance of the compliant solver: max |residual| ≤ tol · F_max.
DEFAULT_TOLERANCE = 1e-11
#: Default maximum number of Newton iterations of the periodic compliant solver.
DEFAULT_MAX_ITERATIONS = 60

TENDONS = ("compliant", "rigid")
PENNATIONS = ("none", "constant_thickness")
FIBER_VELOCITIES = ("periodic", "mtu")

_UNITS = {
    "mtu_length": "m",
    "mtu_velocity": "m/s",
    "tendon_force": "N",
    "tendon_length": "m",
    "tendon_strain": "1",
    "tendon_velocity": "m/s",
    "fiber_length": "m",
    "normalized_fiber_length": "1",
    "fiber_velocity": "m/s",
    "normalized_fiber_velocity": "1",
    "pennation_angle": "rad",
    "active_force_length": "1",
    "force_velocity": "1",
    "passive_force": "N",
    "fiber_force": "N",
    "active_fiber_force": "N",
    "activation": "1",
    "fiber_power": "W",
    "tendon_power": "W",
    "mtu_power": "W",
    "metabolic_power": "W",
    "activation_ill_conditioned": "1",
    "negative_activation": "1",
    "fiber_length_clamped": "1",
    "bracket_failed": "1",
    "on_force_jump": "1",
    "consistency_residual": "N",
}
_LONG_NAMES = {
    "mtu_length": "muscle-tendon unit length L_MT",
    "mtu_velocity": "MTU lengthening velocity V_MT",
    "tendon_force": "tendon (MTU) force F_T",
    "tendon_length": "tendon length L_T",
    "tendon_strain": "tendon strain (L_T - L_s)/L_s",
    "tendon_velocity": "tendon lengthening velocity dL_T/dt",
    "fiber_length": "fiber length L_M",
    "normalized_fiber_length": "normalized fiber length L_M/l0",
    "fiber_velocity": "fiber velocity dL_M/dt (lengthening +)",
    "normalized_fiber_velocity": "normalized fiber velocity -V_M/V_max (shortening +)",
    "pennation_angle": "pennation angle α",
    "active_force_length": "active force-length multiplier f_L",
    "force_velocity": "force-velocity multiplier f_V",
    "passive_force": "passive fiber force F_PE",
    "fiber_force": "fiber force along the fiber F_T/cos α",
    "active_fiber_force": "active fiber force F_max a f_L f_V",
    "activation": "activation",
    "fiber_power": "fiber power -F_M V_M (concentric +)",
    "tendon_power": "tendon power -F_T V_T (recoil +)",
    "mtu_power": "MTU power -F_T V_MT (concentric +)",
    "metabolic_power": "metabolic power max(a,0) F_max V_max f_ME (eq. 12)",
    "activation_ill_conditioned": "|f_L f_V| below ACTIVE_MULTIPLIER_FLOOR",
    "negative_activation": "activation < 0 (metabolic power uses 0)",
    "fiber_length_clamped": "fiber projection clamped to MIN_FIBER_PROJECTION l0",
    "bracket_failed": "no sign change in the root bracket (input outside the valid range)",
    "on_force_jump": "equilibrium on a jump of the curves (luo2022 passive step): no exact root",
    "consistency_residual": "max over the cycle of |F_T(L_T) - (F_CE + F_PE) cos α|",
}
_FLAG_FIELDS = (
    "activation_ill_conditioned",
    "negative_activation",
    "fiber_length_clamped",
    "bracket_failed",
    "on_force_jump",
)


@dataclass(frozen=True)
class MuscleState:
    """Muscle-tendon state over one cycle; arrays ``(..., M, N)`` unless noted (SI units).

    Flags are boolean arrays ``(..., M, N)``: ``activation_ill_conditioned`` (inverse: |f_L f_V|
    below :data:`ACTIVE_MULTIPLIER_FLOOR`), ``negative_activation`` (metabolic power used
    a = 0 there), ``fiber_length_clamped`` (inverse: L_MT − L_T below
    :data:`MIN_FIBER_PROJECTION` l0), ``bracket_failed`` (forward compliant: no sign change,
    i.e. input outside the valid range; the bracket end is returned), ``on_force_jump``
    (forward compliant: the equilibrium sits on a jump of the curves — luo2022's passive step
    at l̃ = 1 — where no exact root exists; the fiber is held at the jump and the violation,
    at most 0.0238 F_max, shows in ``consistency_residual``; inverse dynamics of such a sample
    does not return the forward activation).
    ``consistency_residual`` ``(..., M)`` [N] is the largest equilibrium violation over the
    cycle with the reported fiber velocity (0 for the rigid tendon and for inverse dynamics);
    ``iterations`` and ``converged`` describe the compliant forward solver.
    """

    mtu_length: np.ndarray
    mtu_velocity: np.ndarray
    tendon_force: np.ndarray
    tendon_length: np.ndarray
    tendon_strain: np.ndarray
    tendon_velocity: np.ndarray
    fiber_length: np.ndarray
    normalized_fiber_length: np.ndarray
    fiber_velocity: np.ndarray
    normalized_fiber_velocity: np.ndarray
    pennation_angle: np.ndarray
    active_force_length: np.ndarray
    force_velocity: np.ndarray
    passive_force: np.ndarray
    fiber_force: np.ndarray
    active_fiber_force: np.ndarray
    activation: np.ndarray
    fiber_power: np.ndarray
    tendon_power: np.ndarray
    mtu_power: np.ndarray
    metabolic_power: np.ndarray
    activation_ill_conditioned: np.ndarray
    negative_activation: np.ndarray
    fiber_length_clamped: np.ndarray
    bracket_failed: np.ndarray
    on_force_jump: np.ndarray
    consistency_residual: np.ndarray
    iterations: int
    converged: bool
    stride_time: float
    names: tuple[str, ...]
    settings: dict = dataclasses.field(default_factory=dict)

    def to_dataset(
        self,
        muscle_names: Sequence[str] | None = None,
        phase: np.ndarray | None = None,
        *,
        leading_dims: Sequence[str] | None = None,
    ) -> xr.Dataset:
        """Labelled copy: dims ``(*leading_dims, "muscle", "cycle")``, units in attrs.

        Parameters
        ----------
        muscle_names : sequence of str, optional
            Labels of the muscle axis (default: the parameter set's names, i.e. MUSCLES).
        phase : array (N,), optional
            Gait-cycle phase in [0, 1) (default k/N); the ``cycle`` coordinate is percent,
            with a non-index coordinate ``time`` [s].
        leading_dims : sequence of str, optional
            Names of leading dimensions (default ``dim_0``, ``dim_1`` ...).

        Examples
        --------
        >>> import numpy as np
        >>> from exotendon.muscle import forward_force
        >>> from exotendon.parameters import luo2022_subject
        >>> m = luo2022_subject().arrays()
        >>> lmt = (m.tendon_slack_length + m.optimal_fiber_length)[:, None] + np.zeros(50)
        >>> ds = forward_force(lmt, np.zeros((4, 50)), np.full((4, 50), 0.5), m,
        ...                    stride_time=1.0).to_dataset()
        >>> ds["tendon_force"].dims, ds["tendon_force"].attrs["units"]
        (('muscle', 'cycle'), 'N')
        """
        names = tuple(muscle_names) if muscle_names is not None else self.names
        arr = self.tendon_force
        n = arr.shape[-1]
        lead_n = arr.ndim - 2
        if leading_dims is None:
            leading_dims = tuple(f"dim_{i}" for i in range(lead_n))
        leading_dims = tuple(leading_dims)
        if len(leading_dims) != lead_n:
            raise ParameterError(
                f"MuscleState.to_dataset: leading_dims = {leading_dims}; expected {lead_n} names"
            )
        if len(names) != arr.shape[-2]:
            raise ParameterError(
                f"MuscleState.to_dataset: {len(names)} muscle names; expected {arr.shape[-2]}"
            )
        ph = np.arange(n) / n if phase is None else np.asarray(phase, dtype=float)
        if ph.shape != (n,):
            raise ParameterError(f"MuscleState.to_dataset: phase shape {ph.shape}; expected ({n},)")
        dims = leading_dims + ("muscle", "cycle")
        data_vars = {}
        for key in _UNITS:
            value = np.asarray(getattr(self, key))
            vdims = dims if value.ndim == len(dims) else dims[:-1]
            value = np.broadcast_to(value, arr.shape if vdims == dims else arr.shape[:-1])
            data_vars[key] = xr.Variable(
                vdims, np.array(value), {"units": _UNITS[key], "long_name": _LONG_NAMES[key]}
            )
        coords = {
            "muscle": ("muscle", list(names)),
            "cycle": ("cycle", 100.0 * ph, {"units": "%", "long_name": "gait cycle"}),
            "time": ("cycle", ph * self.stride_time, {"units": "s"}),
        }
        attrs = {str(k): str(v) for k, v in self.settings.items()}
        attrs.update(
            {
                "stride_time": self.stride_time,
                "iterations": int(self.iterations),
                "converged": int(bool(self.converged)),
            }
        )
        return xr.Dataset(data_vars, coords=coords, attrs=attrs)


@dataclass(frozen=True)
class ForceCoefficients:
    """Rigid-tendon MTU force affine in activation: ``F_T = active · a + passive`` [N].

    ``active = F_max f_L f_V cos α`` and ``passive = F_max f_PE cos α``, arrays ``(..., M, N)``.
    """

    active: np.ndarray
    passive: np.ndarray

    def force(self, activation: Any) -> np.ndarray:
        """Tendon force [N] for ``activation`` broadcastable to ``(..., M, N)``."""
        return self.active * np.asarray(activation, dtype=float) + self.passive


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def curve_set(curves: str | CurveSet) -> CurveSet:
    if isinstance(curves, CurveSet):
        return curves
    return get_curve_set(curves)


def muscle_arrays(muscles: MuscleArrays | MuscleSet) -> MuscleArrays:
    if isinstance(muscles, MuscleSet):
        return muscles.arrays()
    if isinstance(muscles, MuscleArrays):
        return muscles
    raise ParameterError(
        f"muscles: found {type(muscles).__name__}; expected a MuscleSet or MuscleArrays"
    )


def check_choice(name: str, value: str, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ParameterError(f"{name} = {value!r}; expected one of {allowed}")
    return value


def samples(name: str, value: Any, n_muscles: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: expected an array of numbers, found {value!r}") from None
    if arr.ndim < 2 or arr.shape[-2] != n_muscles:
        raise ParameterError(
            f"{name}: shape {arr.shape}; expected (..., M = {n_muscles}, N samples)"
        )
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name}: contains NaN or infinite values; expected finite numbers")
    return arr


def stride(stride_time: Any) -> float:
    try:
        t = float(stride_time)
    except (TypeError, ValueError):
        raise ParameterError(f"stride_time = {stride_time!r}; expected a duration in s") from None
    if not (np.isfinite(t) and t > 0.0):
        raise ParameterError(f"stride_time = {stride_time!r} s; expected a finite value > 0")
    return t


@dataclass(frozen=True)
class Params:
    """Parameters broadcast as ``(..., M, 1)``."""

    fmax: np.ndarray
    l0: np.ndarray
    ls: np.ndarray
    alpha0: np.ndarray
    vmax: np.ndarray
    strain_scale: np.ndarray  # curve strain = our strain × strain_scale
    h: np.ndarray  # constant-thickness height (0 without pennation)


def params(p: MuscleArrays, pennation: str) -> Params:
    e = lambda a: np.asarray(a, dtype=float)[..., None]  # noqa: E731
    h = p.fiber_thickness if pennation == "constant_thickness" else np.zeros_like(p.pennation_angle)
    return Params(
        fmax=e(p.max_isometric_force),
        l0=e(p.optimal_fiber_length),
        ls=e(p.tendon_slack_length),
        alpha0=e(p.pennation_angle),
        vmax=e(p.max_fiber_velocity),
        strain_scale=e(CURVE_REFERENCE_STRAIN / p.tendon_strain_at_one_norm_force),
        h=e(h),
    )


def tendon_force_at(c: CurveSet, q: Params, tendon_length: np.ndarray) -> np.ndarray:
    strain = (tendon_length - q.ls) / q.ls
    return q.fmax * c.tendon_force_length(strain * q.strain_scale)


def fiber_from_projection(q: Params, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fiber length L_M = sqrt(x² + h²) and cos α = x / L_M from the projection x."""
    length = np.hypot(x, q.h)
    return length, x / length


def assemble(c: CurveSet, q: Params, fields: Mapping[str, Any]) -> MuscleState:
    """The :class:`MuscleState` of a solved sample block.

    ``fields`` holds the solver's arrays ``(..., M, N)`` — ``mtu_length``, ``mtu_velocity``,
    ``tendon_length``, ``tendon_force``, ``tendon_velocity``, ``fiber_length``, ``cos_alpha``,
    ``fiber_velocity``, ``activation`` — and its bookkeeping: ``stride_time`` [s], ``names``,
    ``flags``, ``consistency_residual``, ``iterations``, ``converged``, ``settings``, the
    ``metabolic_model`` (:mod:`exotendon.energy`) and the ``muscles`` parameters.
    """
    (stride_time, names, mtu_length, mtu_velocity, tendon_length, tendon_force, tendon_velocity, fiber_length, cos_alpha, fiber_velocity, activation, flags, consistency_residual, iterations, converged, settings, metabolic_model, muscles) = (fields[k] for k in (
        "stride_time", "names", "mtu_length", "mtu_velocity", "tendon_length", "tendon_force", "tendon_velocity", "fiber_length", "cos_alpha", "fiber_velocity", "activation", "flags", "consistency_residual", "iterations", "converged", "settings", "metabolic_model", "muscles"))
    shape = np.broadcast_shapes(mtu_length.shape, fiber_length.shape, activation.shape)
    b = lambda a: np.array(np.broadcast_to(a, shape), dtype=float)  # noqa: E731
    kept: set[int] = set()

    def fresh(a: Any) -> np.ndarray:
        """An array computed here: kept as is when it is a new full-shape float array not
        already kept (no copy; issue 13), else copied as :func:`b` does."""
        if (isinstance(a, np.ndarray) and a.shape == shape and a.dtype == np.float64 and a.base is None
                and a.flags.writeable and id(a) not in kept):
            kept.add(id(a))
            return a
        return b(a)

    lt = fiber_length / q.l0
    vt = -fiber_velocity / q.vmax
    f_l = c.active_force_length(lt)
    f_v = c.force_velocity(vt)
    f_pe = c.passive_force_length(lt)
    fiber_force = tendon_force / cos_alpha
    negative = activation < 0.0
    metabolic = metabolic_model.power(
        MetabolicInputs(
            activation=activation, normalized_fiber_length=lt, normalized_fiber_velocity=vt,
            fiber_length=fiber_length, fiber_velocity=fiber_velocity, active_force_length=f_l,
            force_velocity=f_v, max_isometric_force=q.fmax, optimal_fiber_length=q.l0,
            max_fiber_velocity=q.vmax, muscles=muscles, passive_force_length=f_pe,
        )
    ).total
    all_flags = {k: np.zeros(shape, dtype=bool) for k in _FLAG_FIELDS}
    all_flags.update({k: np.array(np.broadcast_to(v, shape), dtype=bool) for k, v in flags.items()})
    all_flags["negative_activation"] = np.array(np.broadcast_to(negative, shape))
    return MuscleState(
        mtu_length=b(mtu_length),
        mtu_velocity=b(mtu_velocity),
        tendon_force=b(tendon_force),
        tendon_length=b(tendon_length),
        tendon_strain=fresh((tendon_length - q.ls) / q.ls),
        tendon_velocity=b(tendon_velocity),
        fiber_length=b(fiber_length),
        normalized_fiber_length=fresh(lt),
        fiber_velocity=b(fiber_velocity),
        normalized_fiber_velocity=fresh(vt),
        pennation_angle=fresh(np.arccos(np.clip(cos_alpha, -1.0, 1.0))),
        active_force_length=fresh(f_l),
        force_velocity=fresh(f_v),
        passive_force=fresh(q.fmax * f_pe),
        fiber_force=fresh(fiber_force),
        active_fiber_force=fresh(q.fmax * activation * f_l * f_v),
        activation=b(activation),
        fiber_power=fresh(-fiber_force * fiber_velocity),
        tendon_power=fresh(-tendon_force * tendon_velocity),
        mtu_power=fresh(-tendon_force * mtu_velocity),
        metabolic_power=fresh(metabolic),
        consistency_residual=np.array(np.broadcast_to(consistency_residual, shape[:-1])),
        iterations=int(iterations),
        converged=bool(converged),
        stride_time=stride_time,
        names=names,
        settings=settings,
        **all_flags,
    )

