"""The stiffness-sweep kernels: the calibrated model as arrays, the seed rule and the static
optimization with its compliant-tendon fixed point (docs/sweep.md).

Used by :func:`exotendon.stiffness_sweep.sweep`, which assembles the Dataset
(:mod:`exotendon._sweep_dataset`). Everything here is vectorized over a ``(K, M, N)`` block
(stiffness × muscle × cycle sample).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from . import _fiber_jit as _fiber
from . import _seed_iteration as _seed
from . import _so_final as _final
from . import _so_jit as _so
from . import geometry as _geometry
from . import muscle as _muscle
from ._so_linear import FIBER_BLOCK
from .curves import get_curve_set
from .errors import ParameterError
from .redistribution import UNMET

__all__ = [
    "ACTIVATION_TOLERANCE",
    "MIN_HIP_MOMENT_ARM",
    "BALANCE_TOLERANCE",
    "STALL_FRACTION",
    "STALL_WINDOW",
    "RELAXATION",
    "MuscleRoles",
    "muscle_roles",
    "SweepModel",
    "sweep_model",
    "Reporter",
    "no_report",
    "seed_kernel",
    "static_optimization_kernel",
]

#: Tolerance on 0 ≤ a ≤ 1 for ``feasible`` in seed mode and ``activation_out_of_bounds``
#: (numerical slack of the compliant inverse; the calibration's ACTIVATION_TOLERANCE).
ACTIVATION_TOLERANCE = 1e-6
#: Smallest |hip moment arm| [m] the seed mode divides by. The calibration keeps β(t) at least
#: 0.5° from 0° and 180°, i.e. |arm| ≥ 28 mm · sin 0.5° ≈ 2.4e-4 m; 1e-6 m flags a geometry
#: that violates that constraint instead of returning huge forces.
MIN_HIP_MOMENT_ARM = 1e-6
#: Tolerance [N·m] of the moment balance for ``feasible`` in static optimization.
BALANCE_TOLERANCE = 1e-9
#: Static optimization, compliant tendon: a row counts as improving when its residual falls
#: below (1 − STALL_FRACTION) × its best so far ...
STALL_FRACTION = 1e-3
#: ... and stops when it has not improved for STALL_WINDOW iterations.
STALL_WINDOW = 5
#: Static optimization, compliant tendon: under-relaxation factor ω of the linearization,
#: A ← A + ω (A_new − A) (ω = 1: plain fixed point; 0.5 damps the oscillating mode).
RELAXATION = 0.5
#: Static optimization: a fiber stalled on luo2022's passive step is pinned at l̃ = 1 − this.
PIN_OFFSET = 1e-9
#: Seed mode: largest number of fixed-point iterations of the bounds (fiber state ↔ forces).
SEED_MAX_ITERATIONS = 50
#: Seed mode: plain (unrelaxed) iterations before the bounds are under-relaxed.
SEED_PLAIN_ITERATIONS = 1
#: Seed mode: bisection halvings of the a = 0 force (from [0, 2 F_max]: 2 F_max / 2⁴⁸ < 1e-10 N).
SEED_FLOOR_BISECTIONS = 48
#: Seed mode: a stiffness row has converged when no force changes by more than this [N].
SEED_FORCE_TOLERANCE = 1e-2
#: Seed mode: cells (stiffness × muscle × sample) per block of stiffness rows iterated together
#: (their scratch, 122 B a cell: 16 MB, is reused by every block; the values do not depend on it).
SEED_BLOCK_CELLS = 2 ** 17



@dataclass(frozen=True)
class MuscleRoles:
    """Names, hip action and knee crossing of the calibrated muscles, in set order."""

    names: tuple[str, ...]
    hip_action: tuple[str, ...]  # "flexor" / "extensor"
    crosses_knee: np.ndarray  # (M,) bool

    @property
    def flexor_mask(self) -> np.ndarray:
        """``True`` for the hip flexors, shape (M,)."""
        return np.array([a == "flexor" for a in self.hip_action], dtype=bool)


def muscle_roles(muscles: Any) -> MuscleRoles:
    """The roles of ``muscles`` (a :class:`~exotendon.parameters.MuscleSet`), read from the set:
    the muscle set is data (``data/muscles.toml``), so hip action and knee crossing come with it.

    Examples
    --------
    >>> from exotendon.parameters import luo2022_subject
    >>> r = muscle_roles(luo2022_subject())
    >>> r.hip_action, r.crosses_knee.tolist()
    (('flexor', 'flexor', 'extensor', 'extensor'), [False, True, False, True])
    """
    for attribute in ("names", "hip_action", "crosses_knee"):
        if getattr(muscles, attribute, None) is None:
            raise ParameterError(
                f"calibration.muscles has no {attribute}; expected a MuscleSet (exotendon.parameters)"
            )
    names = tuple(str(n) for n in muscles.names)
    return MuscleRoles(names=names, hip_action=tuple(str(a) for a in muscles.hip_action),
                       crosses_knee=np.array(muscles.crosses_knee, dtype=bool).reshape(len(names)))


def require(obj: Any, name: str) -> Any:
    if not hasattr(obj, name):
        raise ParameterError(
            f"calibration has no attribute {name!r} (found {type(obj).__name__}); expected a "
            "Calibration with gait, muscles, geometry, settings and timeseries"
        )
    return getattr(obj, name)


def setting(settings: Any, name: str, default: Any) -> Any:
    if isinstance(settings, Mapping):
        return settings.get(name, default)
    return getattr(settings, name, default)


def timeseries_array(ts: xr.Dataset, name: str, shape: tuple[int, ...]) -> np.ndarray:
    if name not in ts:
        raise ParameterError(
            f"calibration.timeseries has no variable {name!r}; expected the calibration time series schema"
        )
    arr = np.array(ts[name].values, dtype=float)  # a copy: never a view on the input
    if arr.shape != shape:
        raise ParameterError(f"calibration.timeseries[{name!r}] has shape {arr.shape}; expected {shape}")
    return arr


@dataclass(frozen=True)
class SweepModel:
    """What the sweep reads from a calibration (copies; never mutated); build with :func:`sweep_model`."""

    phase: np.ndarray
    time: np.ndarray
    stride_time: float
    hip: np.ndarray
    knee: np.ndarray
    hip_velocity: np.ndarray
    knee_velocity: np.ndarray
    target: np.ndarray  # N·m (measured N·m/kg × model mass)
    knee_target: np.ndarray | None  # N·m
    passive: np.ndarray  # N·m
    arm_hip: np.ndarray  # (M, N)
    arm_knee: np.ndarray  # (M, N)
    lmt: np.ndarray  # (M, N)
    vmt: np.ndarray  # (M, N) analytic dL_MT/dt = −(arm_hip δ̇ + arm_knee η̇)
    base_force: np.ndarray  # (M, N) calibration MTU forces
    base_moment: np.ndarray  # (M, N) calibration muscle hip moments
    arrays: Any  # MuscleArrays (fitted)
    curves: Any
    tendon: str
    pennation: str
    model_mass: float
    provenance: str
    curves_name: str
    roles: MuscleRoles
    #: J-independent arrays the kernels derive from the model (the seed rule's linearization,
    #: a = 0 floor and starting a = 1 force), computed on first use and reused by every later
    #: kernel call on this model (the continuous optimum's one-stiffness sweeps).
    cache: dict = field(default_factory=dict, repr=False, compare=False)


def sweep_model(calibration: Any) -> SweepModel:
    gait = require(calibration, "gait")
    muscles = require(calibration, "muscles")
    geometry = require(calibration, "geometry")
    settings = require(calibration, "settings")
    ts = require(calibration, "timeseries")
    curves_name = str(setting(settings, "curves", "luo2022"))
    tendon = str(setting(settings, "tendon", "compliant"))
    pennation = str(setting(settings, "pennation", "none"))
    model_mass = float(setting(settings, "model_mass", 70.0))
    if not (math.isfinite(model_mass) and model_mass > 0.0):
        raise ParameterError(f"calibration.settings.model_mass = {model_mass!r} kg; expected > 0")
    hip = np.array(gait.hip_angle, dtype=float)
    knee = np.array(gait.knee_angle, dtype=float)
    n = hip.size
    names = tuple(muscles.names)
    m = len(names)
    arms = _geometry.moment_arms(hip, knee, geometry)
    arm_hip = np.array(arms.hip, dtype=float)
    if np.any(np.abs(arm_hip) < MIN_HIP_MOMENT_ARM):
        raise ParameterError(
            f"calibration.geometry: a hip moment arm has |arm| = {np.abs(arm_hip).min():.3g} m; "
            f"expected >= {MIN_HIP_MOMENT_ARM:g} m (every β(t) inside (0°, 180°))"
        )
    if "mtu_length" in ts:
        lmt = timeseries_array(ts, "mtu_length", (m, n))
    else:
        lmt = np.array(_geometry.mtu_length(hip, knee, geometry), dtype=float)
    base_force = timeseries_array(ts, "mtu_force", (m, n))
    if "muscle_moment" in ts:
        base_moment = timeseries_array(ts, "muscle_moment", (m, n))
    else:
        base_moment = arm_hip * base_force
    scale = np.max(np.abs(base_moment)) + 1.0
    if np.max(np.abs(arm_hip * base_force - base_moment)) > 1e-9 * scale:
        raise ParameterError(
            "calibration.timeseries: muscle_moment differs from mtu_force × the geometry's hip moment "
            "arms; expected the time series of this geometry"
        )
    stride = float(gait.stride_time)
    knee_moment = getattr(gait, "knee_moment", None)
    hip_velocity = np.array(gait.hip_velocity, dtype=float)
    knee_velocity = np.array(gait.knee_velocity, dtype=float)
    arm_knee = np.array(arms.knee, dtype=float)
    # analytic MTU velocity by the chain rule, the expression the calibration uses (step H/I)
    vmt = -(arm_knee * knee_velocity + arm_hip * hip_velocity)
    return SweepModel(
        phase=np.array(gait.phase, dtype=float),
        time=np.array(gait.phase, dtype=float) * stride,
        stride_time=stride,
        hip=hip,
        knee=knee,
        hip_velocity=hip_velocity,
        knee_velocity=knee_velocity,
        target=np.array(gait.hip_moment, dtype=float) * model_mass,
        knee_target=None if knee_moment is None else np.array(knee_moment, dtype=float) * model_mass,
        passive=np.array(
            _geometry.passive_hip_moment(hip, knee, law=geometry.passive_moment_law), dtype=float
        ),
        arm_hip=arm_hip,
        arm_knee=arm_knee,
        lmt=lmt,
        vmt=vmt,
        base_force=base_force,
        base_moment=base_moment,
        arrays=muscles.arrays(),
        curves=get_curve_set(curves_name),
        tendon=tendon,
        pennation=pennation,
        model_mass=model_mass,
        provenance=str(getattr(gait, "provenance", "")),
        curves_name=curves_name,
        roles=muscle_roles(muscles),
    )


def fiber_pass(model: SweepModel) -> _fiber.FiberPass:
    """The compiled fiber-state passes of ``model`` (:class:`exotendon._fiber_jit.FiberPass`), built
    on first use and kept in ``model.cache``."""
    if "fiber" not in model.cache:
        model.cache["fiber"] = _fiber.FiberPass(model.lmt, model.vmt, model.arrays, model.curves,
                                                tendon=model.tendon, pennation=model.pennation,
                                                stride_time=model.stride_time)
    return model.cache["fiber"]


class Reporter:
    """Turn (stage, fraction within the stage) into monotone ``progress(stage, overall)`` calls
    (weights normalized to sum 1; completing the last stage reports exactly 1.0; a no-op
    without a callback)."""

    def __init__(self, progress: Callable[[str, float], None] | None, stages: Sequence[tuple[str, float]]) -> None:
        if progress is not None and not callable(progress):
            raise ParameterError(f"progress = {progress!r}; expected a callable progress(stage, fraction) or None")
        self._progress = progress
        total = float(sum(w for _, w in stages))
        self._span: dict[str, tuple[float, float]] = {}
        acc = 0.0
        for name, weight in stages:
            self._span[name] = (acc / total, weight / total)
            acc += weight
        self._final = stages[-1][0]
        self._last = 0.0

    def __call__(self, stage: str, within: float) -> None:
        if self._progress is None:
            return
        within = min(max(float(within), 0.0), 1.0)
        start, weight = self._span[stage]
        fraction = 1.0 if (stage == self._final and within >= 1.0) else min(start + weight * within, 1.0)
        self._last = max(self._last, fraction)
        self._progress(stage, self._last)


def no_report(stage: str, within: float) -> None:
    """The reporter of internal callers that show no progress."""


def passive_floor(fibers: _fiber.FiberPass, model: SweepModel) -> np.ndarray:
    """Each muscle's least MTU force of non-negative activation [N], (M, N).

    a ≥ 0 ⇔ g(F) = F − cos α F_max f_PE(l̃(F)) ≥ 0, pointwise (the tendon sets l̃ from F; the
    velocity only scales the active term), so the floor does not depend on J. g increases with F
    (a longer tendon shortens the fiber and lowers its passive force), also across luo2022's
    passive step at l̃ = 1, where it jumps. So the floor F* = min{F : g(F) ≥ 0} is found by
    bisection (:data:`SEED_FLOOR_BISECTIONS` halvings, vectorized), keeping the side with
    g ≥ 0: the activation at the floor is ≥ 0 exactly, and 0 where g is continuous.
    """
    hi = np.maximum(np.array(model.base_force), 2.0 * fibers.fmax[:, None])
    lo = np.zeros_like(hi)
    for _ in range(SEED_FLOOR_BISECTIONS):
        mid = 0.5 * (lo + hi)
        ok = mid - fibers.passive(mid) >= 0.0
        hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
    return hi


def seed_rule(model: SweepModel) -> _seed.SeedRule:
    """The J-independent part of the seed iteration of ``model`` (:class:`exotendon._seed_iteration.SeedRule`:
    the a = 0 floor, the calibration's fiber state cell by cell and the rule where the spring is
    slack), built on first use and kept in ``model.cache``."""
    if "seed" not in model.cache:
        fibers = fiber_pass(model)
        with np.errstate(all="ignore"):
            floor = passive_floor(fibers, model)
            model.cache["seed"] = _seed.seed_rule(fibers, model.base_force, model.base_moment, model.arm_hip, floor,
                                                  model.roles.flexor_mask, UNMET, ACTIVATION_TOLERANCE)
    return model.cache["seed"]


def _seed_block(model: SweepModel, seed: _seed.SeedRule, fibers: _fiber.FiberPass, m_j: np.ndarray,
                part: _seed.SeedOutputs, workspace: _seed.SeedWorkspace) -> int:
    """The seed iteration of the stiffness rows of ``part`` (spring moments ``m_j``), to its end;
    returns the number of iterations of its slowest row (the rows are independent)."""
    state = _seed.SeedState(fibers, seed.template, ACTIVATION_TOLERANCE, part, workspace)
    engaged = np.any(m_j != 0.0, axis=-1)
    rows, idle = np.flatnonzero(engaged), np.flatnonzero(~engaged)  # idle: J = 0 rows, the calibration
    part.force[idle], part.moment[idle] = model.base_force, model.base_moment
    iterations = 0
    for iterations in range(1, SEED_MAX_ITERATIONS + 1):
        # the bounded rule and the new forces, compiled, one pass over the rows (issue 13)
        state.rule(rows, m_j, seed, iterations == 1)
        if rows.size == 0:
            break
        in_bounds = state.evaluate(rows, iterations <= SEED_PLAIN_ITERATIONS)
        done = (part.change[rows] <= SEED_FORCE_TOLERANCE) & in_bounds
        rows = rows[~done]
        if rows.size == 0:
            break
    state.finish(part.shortfall, BALANCE_TOLERANCE)
    return iterations


def seed_kernel(model: SweepModel, m_j: np.ndarray, report: Callable[[str, float], None] = no_report) -> dict[str, Any]:
    """Bounded seed redistribution (eqs. 21–22 on the active parts) for spring moments ``m_j`` (K, N).

    The bounds (each muscle's force at a = 0 and a = 1) depend on the fiber state, which depends
    on the forces (compliant tendon): a fixed point. Start from the calibration's state; each
    iteration applies the bounded rule with the bounds of the current state, recomputes the
    state at the new forces and stops a row when its forces change by ≤
    :data:`SEED_FORCE_TOLERANCE` and every activation is in [0, 1]. The a = 0 force is solved
    once (:func:`passive_floor`); the a = 1 force is only lowered after
    :data:`SEED_PLAIN_ITERATIONS` plain steps (its plain iteration, through the periodic fiber
    velocity, diverges; so the iteration settles at or below every later a = 1 force).

    Only what moved is recomputed (:class:`exotendon._seed_iteration.SeedState`): the stiffness
    rows still iterating, in those the rule only at samples whose bounds changed (at the first
    iteration, where the spring is slack, the J-independent result), the fiber state only of the
    cells whose force moved (every other cell keeps the calibration's, computed once per model)
    and the fiber velocity within the fd4 stencil of those. All of it compiled and exact: every
    other cell is the same function of the same inputs.
    """
    k, n = m_j.shape
    m = model.base_force.shape[0]
    seed = seed_rule(model)
    fibers = fiber_pass(model)
    m_j = np.ascontiguousarray(m_j, dtype=float)
    out = _seed.SeedOutputs.empty((k, m, n))
    # blocks of stiffness rows (independent), each iterated to its end: the block's scratch stays
    # in cache and is reused (faulted in once)
    block = max(1, min(k, SEED_BLOCK_CELLS // (m * n)))
    iterations = 0
    # the model keeps one scratch for its calls (16 MB at most), so a call does not fault in a fresh
    # one; a call while another holds it gets its own
    slot = model.cache.setdefault("seed_workspace", _seed.WorkspaceSlot())
    with slot.workspace(block * m * n) as workspace, np.errstate(all="ignore"):
        for r0 in range(0, k, block):
            part = out.rows(r0, min(k, r0 + block))
            iterations = max(iterations, _seed_block(model, seed, fibers, m_j[r0:r0 + block], part, workspace))
            report("redistribution", min(1.0, (r0 + block) / k))
    report("fiber state", 1.0)
    return {
        "moment": out.moment,
        "force": out.force,
        "state": out.state,
        "feasible": out.feasible,
        "converged": np.broadcast_to((out.change <= SEED_FORCE_TOLERANCE)[:, None], (k, n)),
        "shortfall": out.shortfall,
        "residual": out.change,
        "sample_residual": np.zeros((k, n)),
        "iterations": iterations,
        "branch": out.branch,
        "qp_activation": None,
    }


def pin_step(linearize: _fiber.SampleLinearization, rows: np.ndarray, force: np.ndarray, activation: np.ndarray,
             active: np.ndarray, passive: np.ndarray, sample: np.ndarray, store: tuple) -> np.ndarray:
    """Pin, in each of ``rows``, the muscle of largest consistency residual at the force where its
    fiber sits at l̃ = 1 − :data:`PIN_OFFSET` (just below luo2022's passive step), with the
    activation that the linearization there gives: a fixed point inside the jump. ``store`` =
    (lower, upper, pin_a, pin_p) arrays (S, M), updated in place. Returns the rows pinned
    (those where the muscle's tendon is taut there and the activation is in [0, 1])."""
    lower, upper, pin_a, pin_p = store
    q = linearize.lin
    err = np.abs(force[rows] - (active * activation[rows] + passive))
    i = np.argmax(err, axis=-1)
    s = sample[rows]
    l0, ls, h = q.l0[i], q.ls[i], q.height[i]
    lm = l0 * (1.0 - PIN_OFFSET)
    x = np.sqrt(np.maximum(lm * lm - h * h, 0.0))
    strain = (q.lmt[s, i] - x) / ls - 1.0
    f_pin = q.fmax[i] * q.curves.tendon_force_length(np.maximum(strain, 0.0) * q.strain_scale[i])
    trial = np.array(force[rows])
    trial[np.arange(rows.size), i] = f_pin
    a_lin, p_lin = linearize.coefficients(trial, np.arange(rows.size), s,
                                          out=(np.empty(trial.shape), np.empty(trial.shape)))
    a_i = a_lin[np.arange(rows.size), i]
    p_i = p_lin[np.arange(rows.size), i]
    a_pin = np.where(a_i > 0.0, (f_pin - p_i) / np.where(a_i > 0.0, a_i, 1.0), np.nan)
    ok = (strain > 0.0) & np.isfinite(a_pin) & (a_pin >= 0.0) & (a_pin <= 1.0)
    r, m = rows[ok], i[ok]
    lower[r, m] = upper[r, m] = a_pin[ok]
    pin_a[r, m], pin_p[r, m] = a_i[ok], p_i[ok]
    return r


def static_optimization_kernel(
    model: SweepModel,
    m_j: np.ndarray,
    *,
    knee_balance: bool,
    max_iterations: int,
    tolerance: float,
    report: Callable[[str, float], None] = no_report,
) -> dict[str, Any]:
    """Minimum Σ a² redistribution, with the compliant-tendon consistency iteration.

    Samples are flattened to S = K·N rows (muscles last). The rigid-tendon QP starts every
    sample; with a compliant tendon each iteration re-linearizes and re-solves only the samples
    that are neither consistent (residual ≤ tolerance) nor stalled (best residual not improved
    for STALL_WINDOW iterations) — the linearization is pointwise, so this is exact
    bookkeeping, not an approximation. Compiled, in blocks of rows (issue 13): the
    linearization (:class:`exotendon._so_linear.SampleLinearization`), then one fused pass of
    residual, bookkeeping, relaxation and QP (:func:`exotendon._so_jit.step_block`, each QP warm
    from the row's previous one). The final inverse dynamics takes each row's fiber lengths and
    length curves from its last linearization, which was at its final forces (the same bits), and
    evaluates only where the fd4 stencil meets an engaged sample (:mod:`exotendon._so_final`).
    """
    k, n = m_j.shape
    n_m = len(model.roles.names)
    # Rows where the spring is slack (M_J = 0) pose the J = 0 problem of their cycle sample
    # (work_grid[0] is always J = 0): solve the distinct rows only and copy the result.
    rigid = _muscle.rigid_force_coefficients(
        model.lmt, model.vmt, model.arrays, curves=model.curves, pennation=model.pennation
    )
    source, sample, target, coef_a, coef_p = _so.distinct_rows(  # and their rigid-tendon coefficients
        np.asarray(m_j, dtype=float), model.target, model.passive, np.asarray(rigid.active), np.asarray(rigid.passive))
    n_rows = sample.size
    arm_rows = np.ascontiguousarray(model.arm_hip.T)  # (N, M)
    knee_rows = knee_target = None
    if knee_balance:
        if model.knee_target is None:
            raise ParameterError(
                "knee_balance=True but the calibration's gait has no knee_moment; expected a gait with one"
            )
        knee_rows = np.ascontiguousarray(model.arm_knee.T)
        knee_target = model.knee_target

    lower = np.zeros((n_rows, n_m))
    upper = np.ones((n_rows, n_m))
    if knee_rows is None:  # the compiled steps take one signature: zero knee arms, not None
        knee_rows, knee_target = np.zeros_like(arm_rows), np.zeros(n)
    knee_target = np.ascontiguousarray(knee_target, dtype=float)
    force = np.empty((n_rows, n_m))
    activation = np.empty((n_rows, n_m))
    feasible = np.empty(n_rows, dtype=bool)
    shortfall = np.empty(n_rows)
    pinned = np.zeros(n_rows, dtype=bool)
    pin_a = np.full((n_rows, n_m), np.nan)  # linearization of a pinned muscle (else NaN)
    pin_p = np.full((n_rows, n_m), np.nan)

    lam = np.full((n_rows, 2), np.nan)  # each row's QP multipliers, the warm start of its next QP
    residual = np.zeros(n_rows)
    best = np.full(n_rows, np.inf)  # smallest residual of each row so far
    last_gain = np.zeros(n_rows, dtype=np.int64)  # iteration of its last improvement
    book = (residual, best, last_gain, pinned, pin_a, pin_p)
    problem = (sample, arm_rows, target, lower, upper, knee_rows, knee_target, knee_balance, BALANCE_TOLERANCE)
    none, no_zero = np.empty(0), np.empty((len(FIBER_BLOCK), 1))
    store = no_store = np.empty((0, 1, 1))

    def solve(rows: np.ndarray, linearization: np.ndarray, relaxation: float) -> None:
        # compiled: relax towards the new linearization (2, rows, M), solve each row's QP (warm from
        # its last multipliers), write its forces (issue 13)
        _so.step_block(rows, 0, rows.size, (none,) * 7, rows, no_zero, state, book,
                       (0, 0.0, 0.0, 0, True, relaxation, False), problem, lam, (feasible, shortfall), linearization,
                       rows, 0, rows, no_store)

    rows = np.arange(n_rows)
    state = (force, activation, coef_a, coef_p)
    solve(rows, np.empty((2, 1, n_m)), 0.0)
    report("redistribution", 1.0)
    iterations = 0
    if model.tendon == "compliant":
        q = _muscle.CompliantLinearization.at(
            model.lmt, model.vmt, model.arrays, curves=model.curves, pennation=model.pennation
        )
        linearize = _fiber.SampleLinearization(q, n_rows)  # compiled q.coefficients, in blocks
        block = linearize.block_rows
        block_ap = np.empty((2, block, n_m))  # a block's new linearization (A, P)
        pin_j = np.empty(block, dtype=np.int64)
        kept = np.empty(n_rows, dtype=np.int64)
        # the fiber state of each row at its last linearization = at its final forces, for the
        # final inverse dynamics (luo2022 without pennation: SampleLinearization.lengths)
        store = np.empty((5, n_rows, n_m)) if linearize.lengths else no_store
        with np.errstate(all="ignore"):
            for iterations in range(1, max_iterations + 1):
                # per block of rows: the linearization at the current forces (its curves), then,
                # compiled and fused (_so_jit.step_block): the coefficients, the residual and the
                # stall bookkeeping, and for each row still iterating the under-relaxed update of
                # its linearization (the plain update oscillates between the extensors with a
                # factor ≈ −0.9 on the default calibration; pinned muscles keep theirs) and its QP
                settings = (iterations, float(tolerance), STALL_FRACTION, STALL_WINDOW,
                            iterations < max_iterations, RELAXATION, True)
                n_kept = 0
                for j0 in range(0, rows.size, block):
                    j1 = min(j0 + block, rows.size)
                    b = linearize.block(force, rows, j0, j1, sample)
                    n_kept, n_pin = _so.step_block(rows, j0, j1, tuple(b[key] for key in FIBER_BLOCK), b["where"],
                                                   b["zero"], state, book, settings, problem, lam,
                                                   (feasible, shortfall), block_ap, kept, n_kept, pin_j, store)
                    if n_pin == 0:
                        continue
                    # rows stalled (no progress for STALL_WINDOW iterations) with a residual above
                    # the tolerance, e.g. a fiber at luo2022's passive step, l̃ = 1, where no exact
                    # fixed point exists: pin the offending fiber just below l̃ = 1 (the consistent
                    # state inside the jump) and iterate the others on; a row not pinned stops
                    jb = pin_j[:n_pin]
                    ok_rows = pin_step(linearize, rows[j0 + jb], force, activation, block_ap[0][jb],
                                       block_ap[1][jb], sample, (lower, upper, pin_a, pin_p))
                    pinned[ok_rows] = True
                    last_gain[ok_rows] = iterations
                    best[ok_rows] = np.inf
                    ok = np.isin(rows[j0 + jb], ok_rows)
                    if iterations < max_iterations:
                        solve(ok_rows, np.ascontiguousarray(block_ap[:, jb[ok]]), RELAXATION)
                    kept[n_kept:n_kept + ok_rows.size] = ok_rows
                    n_kept += ok_rows.size
                if n_kept == 0 or iterations == max_iterations:
                    break
                # the inverse dynamics at the final forces is the last share of the stage
                report("fiber state", 0.9 * iterations / max_iterations)
                rows = kept[:n_kept].copy()
    # the distinct rows copied to every stiffness × sample, (K, M, N) and (K, N), and the fiber state at
    # the final forces: each row's from its last linearization (the same bits), evaluated only where the
    # fd4 stencil meets an engaged sample, elsewhere stiffness row 0's (compiled, _so_final)
    final = _final.final_state(fiber_pass(model), store, source, force, activation, model.arm_hip, feasible,
                               np.stack([shortfall, residual]), ACTIVATION_TOLERANCE)
    (force_kmn, qp_activation, moment), state, (shortfall, residual) = final["results"], final["state"], \
        final["values"]
    report("fiber state", 1.0)
    return {
        "moment": moment,
        "force": force_kmn,
        "state": state,
        # the moment balances (QP, to BALANCE_TOLERANCE) AND the reported activation (the compliant
        # inverse at the QP's forces) is in [0, 1] to ACTIVATION_TOLERANCE
        "feasible": final["flags"] & final["in_bounds"],
        "converged": residual <= tolerance,
        "shortfall": shortfall,
        "residual": residual.max(axis=-1),
        "sample_residual": residual,
        "iterations": iterations,
        "branch": None,
        "qp_activation": qp_activation,
    }
