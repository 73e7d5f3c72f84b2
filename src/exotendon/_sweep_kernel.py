"""The stiffness-sweep kernels: the calibrated model as arrays, the seed rule and the static
optimization with its compliant-tendon fixed point (docs/sweep.md).

Used by :func:`exotendon.stiffness_sweep.sweep`, which assembles the Dataset
(:mod:`exotendon._sweep_dataset`). Everything here is vectorized over a ``(K, M, N)`` block
(stiffness × muscle × cycle sample).
"""

from __future__ import annotations

import math
import os
import sys
import threading
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, wait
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
from ._so_linear import FIBER_BLOCK, pin_step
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
    "no_report",
    "seed_kernel",
    "static_optimization_kernel",
    "THREAD_MIN_CELLS",
    "usable_cores",
    "kernel_threads",
    "run_parts",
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
#: Fewest cells (stiffness or distinct row × muscle × sample) per thread of a kernel call: a part has a
#: fixed cost (scratch, Python between compiled stages); sweep()'s ~2¹⁵-cell chunks stay serial (docs/sweep.md).
THREAD_MIN_CELLS = 2 ** 16
#: Static optimization on threads: distinct rows per run of consecutive rows a thread takes.
SO_RUN_ROWS = 256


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


def no_report(stage: str, within: float) -> None:
    """The reporter of internal callers that show no progress."""


def usable_cores() -> int:
    """The cores this process may run on (``os.sched_getaffinity``; else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _in_dask_worker() -> bool:
    """True inside a task of a dask.distributed worker (whose cluster runs one worker per core)."""
    try:
        return sys.modules["distributed"].get_worker() is not None
    except (KeyError, ValueError, AttributeError):
        return False


def kernel_threads(threads: int, cells: int, parts: int) -> int:
    """The threads of a kernel call of ``cells`` cells made of ``parts`` independent rows:
    ``threads`` (0: automatic, :func:`usable_cores`, but 1 inside a dask worker: its cluster runs
    a worker per core already), at most one per :data:`THREAD_MIN_CELLS` cells and per row.

    Examples
    --------
    >>> kernel_threads(2, 10 ** 6, 1001), kernel_threads(2, 1000, 3), kernel_threads(1, 10 ** 6, 1001)
    (2, 1, 1)
    """
    threads = int(threads)
    if threads < 0:
        raise ParameterError(f"threads = {threads}; expected 0 (automatic) or a count >= 1")
    if threads == 0:
        threads = 1 if _in_dask_worker() else usable_cores()
    return max(1, min(threads, cells // THREAD_MIN_CELLS, parts))


_POOL: dict[str, Any] = {"executor": None, "workers": 0, "hooked": False, "lock": threading.Lock()}


def _forget_pool() -> None:  # a forked child has none of its parent's threads
    _POOL.update(executor=None, workers=0, lock=threading.Lock())


def _executor(workers: int) -> ThreadPoolExecutor:
    """The kernels' thread pool, created on first use, grown to ``workers`` threads if smaller."""
    with _POOL["lock"]:
        if _POOL["workers"] < workers:
            old = _POOL["executor"]
            _POOL.update(executor=ThreadPoolExecutor(workers, thread_name_prefix="exotendon-kernel"), workers=workers)
            if old is not None:
                old.shutdown(wait=False)  # its running tasks finish; its threads then exit
            if not _POOL["hooked"] and hasattr(os, "register_at_fork"):
                os.register_at_fork(after_in_child=_forget_pool)
                _POOL["hooked"] = True
        return _POOL["executor"]


def run_parts(task: Callable[[Any, Callable[[str, float], None]], Any], parts: Sequence[Any],
              report: Callable[[str, float], None]) -> list[Any]:
    """``[task(part, report) for part in parts]``, the parts at once: the first in the calling
    thread (the only one that reports progress), the others in the kernels' pool (with
    :func:`no_report` and the caller's NumPy error state). Returns after every part has ended (they
    write into the caller's arrays); an exception of any part is raised here.

    Examples
    --------
    >>> run_parts(lambda part, report: sum(part), [range(3), range(5)], no_report)
    [3, 10]
    """
    if len(parts) == 1:
        return [task(parts[0], report)]
    errors = np.geterr()

    def worker(part: Any) -> Any:
        with np.errstate(**errors):
            return task(part, no_report)

    futures = [_executor(len(parts) - 1).submit(worker, part) for part in parts[1:]]
    try:
        first = task(parts[0], report)
    finally:
        wait(futures)
    return [first] + [f.result() for f in futures]


def seed_rule(model: SweepModel) -> _seed.SeedRule:
    """The J-independent part of the seed iteration of ``model`` (:class:`exotendon._seed_iteration.SeedRule`:
    the a = 0 floor, the calibration's fiber state cell by cell and the rule where the spring is
    slack), built on first use and kept in ``model.cache``."""
    if "seed" not in model.cache:
        fibers = fiber_pass(model)
        with np.errstate(all="ignore"):
            floor = _seed.passive_floor(fibers, model.base_force, SEED_FLOOR_BISECTIONS)
            model.cache["seed"] = _seed.seed_rule(fibers, model.base_force, model.base_moment, model.arm_hip, floor,
                                                  model.roles.flexor_mask, UNMET, ACTIVATION_TOLERANCE)
    return model.cache["seed"]


def seed_kernel(model: SweepModel, m_j: np.ndarray, report: Callable[[str, float], None] = no_report, *,
                threads: int = 0) -> dict[str, Any]:
    """Bounded seed redistribution (eqs. 21–22 on the active parts) for spring moments ``m_j`` (K, N).

    The bounds (each muscle's force at a = 0 and a = 1) depend on the fiber state, which depends
    on the forces (compliant tendon): a fixed point. Start from the calibration's state; each
    iteration applies the bounded rule with the bounds of the current state, recomputes the
    state at the new forces and stops a row when its forces change by ≤
    :data:`SEED_FORCE_TOLERANCE` and every activation is in [0, 1]. The a = 0 force is solved
    once (:func:`exotendon._seed_iteration.passive_floor`); the a = 1 force is only lowered after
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
    m_j = np.require(m_j, dtype=float, requirements=("C", "W"))  # a read-only m_j: one compiled signature too
    out = _seed.SeedOutputs.empty((k, m, n))
    # blocks of stiffness rows (independent), each iterated to its end: the block's scratch stays
    # in cache and is reused (faulted in once); as many blocks of (nearly) equal rows per thread,
    # each thread's part a contiguous run of them (the rows are independent: the same bits)
    n_threads = kernel_threads(threads, k * m * n, k)
    blocks = -(-k // max(1, SEED_BLOCK_CELLS // (m * n)))  # ceil: each at most SEED_BLOCK_CELLS
    per = max(1, -(-blocks // n_threads))  # blocks per thread
    edges = (np.arange(n_threads * per + 1) * k) // (n_threads * per)
    # the model keeps its scratch for its calls (16 MB at most each), so a call does not fault in a
    # fresh one; each thread (or concurrent call) holds its own
    slot = model.cache.setdefault("seed_workspace", _seed.WorkspaceSlot())
    cells = int(np.max(np.diff(edges))) * m * n
    limits = (SEED_MAX_ITERATIONS, SEED_PLAIN_ITERATIONS, SEED_FORCE_TOLERANCE, ACTIVATION_TOLERANCE,
              BALANCE_TOLERANCE)

    def part(bounds: np.ndarray, report: Callable[[str, float], None]) -> int:
        iterations = 0
        with slot.workspace(cells) as workspace, np.errstate(all="ignore"):
            for r0, r1 in zip(bounds[:-1], bounds[1:]):
                if r1 > r0:
                    iterations = max(iterations, _seed.iterate(seed, fibers, m_j[r0:r1], out.rows(r0, r1),
                                                               workspace, limits))
                report("redistribution", (r1 - bounds[0]) / max(1, bounds[-1] - bounds[0]))
        return iterations

    iterations = max(run_parts(part, [edges[t * per:(t + 1) * per + 1] for t in range(n_threads)], report))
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


def static_optimization_kernel(
    model: SweepModel,
    m_j: np.ndarray,
    *,
    knee_balance: bool,
    max_iterations: int,
    tolerance: float,
    report: Callable[[str, float], None] = no_report,
    threads: int = 0,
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
    c = lambda x: np.require(x, dtype=float, requirements=("C", "W"))  # noqa: E731  (F-ordered too: one signature)
    source, sample, target, coef_a, coef_p = _so.distinct_rows(  # and their rigid-tendon coefficients
        *map(c, (m_j, model.target, model.passive, rigid.active, rigid.passive)))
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
    no_store = np.empty((0, 1, 1))

    def solve(rows: np.ndarray, linearization: np.ndarray, relaxation: float) -> None:
        # compiled: relax towards the new linearization (2, rows, M), solve each row's QP (warm from
        # its last multipliers), write its forces (issue 13)
        _so.step_block(rows, 0, rows.size, (none,) * 7, rows, no_zero, state, book,
                       (0, 0.0, 0.0, 0, True, relaxation, False), problem, lam, (feasible, shortfall), linearization,
                       rows, 0, rows, no_store)

    state = (force, activation, coef_a, coef_p)
    q = None if model.tendon != "compliant" else _muscle.CompliantLinearization.at(
        model.lmt, model.vmt, model.arrays, curves=model.curves, pennation=model.pennation)
    # the distinct rows are independent: one part of them per thread, each iterated to its end with
    # its own scratch (the same bits; the count of the slowest part is the kernel's). A row's cost
    # grows with the spring's moment, so each part takes every n-th run of SO_RUN_ROWS rows
    n_threads = kernel_threads(threads, n_rows * n_m, n_rows)
    runs = np.arange(n_rows) // SO_RUN_ROWS % n_threads
    parts = [rows for rows in (np.flatnonzero(runs == t) for t in range(n_threads)) if rows.size]
    first = None if q is None else _fiber.SampleLinearization(q, parts[0].size)  # compiled q.coefficients
    # the fiber state of each row at its last linearization = at its final forces, for the
    # final inverse dynamics (luo2022 without pennation: SampleLinearization.lengths)
    store = np.empty((5, n_rows, n_m)) if first is not None and first.lengths else no_store

    def part(rows: np.ndarray, report: Callable[[str, float], None]) -> int:
        solve(rows, np.empty((2, 1, n_m)), 0.0)  # the rigid-tendon QP starts every row
        report("redistribution", 1.0)
        iterations = 0
        if q is None:
            return iterations
        linearize = first if rows is parts[0] else _fiber.SampleLinearization(q, rows.size)
        block = linearize.block_rows
        block_ap = np.empty((2, block, n_m))  # a block's new linearization (A, P)
        pin_j = np.empty(block, dtype=np.int64)
        kept = np.empty(rows.size, dtype=np.int64)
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
        return iterations

    iterations = max(run_parts(part, parts, report))
    # the distinct rows copied to every stiffness × sample, (K, M, N) and (K, N), and the fiber state at
    # the final forces: each row's from its last linearization (the same bits), evaluated only where the
    # fd4 stencil meets an engaged sample, elsewhere stiffness row 0's (compiled, _so_final)
    final = _final.final_state(fiber_pass(model), store, source, force, activation, model.arm_hip, feasible,
                               np.stack([shortfall, residual]), ACTIVATION_TOLERANCE,
                               threads=kernel_threads(threads, k * n * n_m, k), run=run_parts)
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
