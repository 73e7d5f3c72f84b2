"""Static optimization of the muscle activations: min Σ a² s.t. the hip (and optionally knee)
moment balance within box bounds, solved exactly and vectorized (docs/sweep.md).

Re-exported by :mod:`exotendon.redistribution` (array layout: muscles on the trailing axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _qp_jit as _jit
from ._fields import finite_array as _array
from .errors import ParameterError

__all__ = ["KneeBalance", "StaticOptimizationResult", "static_optimization", "muscle_array", "bounds_array",
           "freeze_arrays"]

#: Largest number of muscles for the 3^M active-set enumeration of the two-equality QP.
_MAX_MUSCLES_ENUMERATION = 8
#: The Newton settings of the hip + knee QP (documented in :mod:`exotendon._qp_jit`).
_NEWTON_ITERATIONS = _jit.NEWTON_ITERATIONS
_NEWTON_REGULARIZATION = _jit.NEWTON_REGULARIZATION
_NEWTON_ACCEPT = _jit.NEWTON_ACCEPT


def muscle_array(value: object, name: str, n_muscles: int | None) -> np.ndarray:
    arr = _array(value, name)
    if arr.ndim == 0 or (n_muscles is not None and arr.shape[-1] != n_muscles):
        expected = "a trailing muscle axis" if n_muscles is None else f"a trailing muscle axis of {n_muscles}"
        raise ParameterError(f"{name} has shape {arr.shape}; expected {expected} (..., M)")
    return arr


def bounds_array(value: object, name: str, n_muscles: int) -> np.ndarray:
    arr = _array(value, name)
    if arr.ndim == 0:
        return np.broadcast_to(arr, (n_muscles,))
    if arr.shape[-1] != n_muscles:
        raise ParameterError(f"{name} has shape {arr.shape}; expected a scalar or (..., {n_muscles})")
    return arr


def freeze_arrays(obj: object) -> None:
    """Make the array fields of a frozen result read-only (results are values, not buffers)."""
    for value in vars(obj).values():
        if isinstance(value, np.ndarray) and value.flags.writeable:
            value.setflags(write=False)




@dataclass(frozen=True)
class KneeBalance:
    """Optional second equality of :func:`static_optimization`: the knee moment.

    Σ_i knee_arm_i (A_i a_i + P_i) = target, with the same forces as the hip balance.

    Attributes
    ----------
    moment_arm : array_like (..., M)
        Signed knee moment arms [m] (contribution to the knee *flexion* moment per newton;
        0 for the monoarticular muscles).
    target : array_like (...)
        Knee moment the muscles must produce [N·m], flexion positive.
    """

    moment_arm: np.ndarray
    target: np.ndarray


@dataclass(frozen=True)
class StaticOptimizationResult:
    """Result of :func:`static_optimization`; leading dims ``(...)`` as the broadcast inputs.

    Attributes
    ----------
    activation : ndarray (..., M)
        Optimal activations a_i (dimensionless), always within [lower, upper]. Where the target
        is unreachable: the closest reachable solution (see :func:`static_optimization`).
    feasible : ndarray (...) of bool
        True where the balance equation(s) hold to ``tolerance``.
    shortfall : ndarray (...)
        Hip: target − best achievable muscle hip moment [N·m] (signed; 0 where feasible).
    hip_moment : ndarray (...)
        Achieved muscle hip moment Σ arm_i (A_i a_i + P_i) [N·m].
    multiplier : ndarray (..., n_eq)
        Lagrange multiplier(s) λ of the balance equation(s) [1/(N·m)]: a_i = clip(λ·C_i) with
        C_i = (hip arm_i A_i[, knee arm_i A_i]). NaN where infeasible, or (knee case) where the
        multipliers are not unique (degenerate active sets).
    knee_residual : ndarray (...) or None
        Knee: target − achieved muscle knee moment [N·m] (0 where feasible); None without knee.
    knee_moment : ndarray (...) or None
        Achieved muscle knee moment [N·m]; None without knee.
    """

    activation: np.ndarray
    feasible: np.ndarray
    shortfall: np.ndarray
    hip_moment: np.ndarray
    multiplier: np.ndarray
    knee_residual: np.ndarray | None = None
    knee_moment: np.ndarray | None = None

    def __post_init__(self) -> None:
        freeze_arrays(self)


def _rows(*arrays):
    """Writable C-contiguous float64 arrays (copies where needed): the one signature the compiled
    solvers take. Read-only inputs (a broadcast view reshaped without a copy, a frozen result) are
    copied too, else each mix of read-only and writable arguments compiled :func:`_jit.qp_rows`
    (and the :func:`_jit.qp_row` it calls, also called by the sweep's step with writable arrays)
    once more: six versions in the test suite, 1.3 MB of machine code. The solvers never write
    their inputs; a copy of an (S, M) array is negligible next to its QPs."""
    return tuple(np.require(x, dtype=float, requirements=("C", "W")) for x in arrays)


def _solve_one_equality(c, b, lo, hi):
    """Exact min ½|a|² s.t. c·a = b', lo ≤ a ≤ hi, with b' = b projected on the reachable range.

    ``c, lo, hi`` (S, M); ``b`` (S,). Returns (a, λ, b') with λ the exact multiplier.

    g(λ) = Σ c_i clip(λ c_i, lo_i, hi_i) is continuous, nondecreasing and piecewise linear,
    with breakpoints λ = lo_i / c_i, hi_i / c_i. Between two consecutive breakpoints the set of
    free muscles F is fixed and g(λ) = λ Σ_F c_i² + Σ_{not F} c_i a_i, solved for λ exactly.
    At (or beyond) the ends of the reachable range the solution is the bound solution itself
    (the λ → ±∞ limit), set exactly rather than through λ. Compiled, row by row
    (:func:`exotendon._qp_jit.solve_one_rows`).
    """
    return _jit.solve_one_rows(*_rows(c, b, lo, hi))


def _project_two(c, d, b1, b2, lo, hi):
    """Hip-priority projection of (b1, b2) on the reachable set of (c·a, d·a), lo ≤ a ≤ hi.

    The reachable set is the zonotope Σ_i [lo_i, hi_i] (c_i, d_i), a convex polygon of ≤ 2M
    vertices, built by sorting its generators by angle. The hip target is clipped to the
    polygon's x-range, then the knee target to the polygon's vertical extent at that x.
    Compiled (:func:`exotendon._qp_jit.project_two_rows`).
    """
    return _jit.project_two_rows(*_rows(c, d, b1, b2, lo, hi))


def _enumerate_two(c, d, b1, b2, lo, hi):
    """Exact min ½|a|² s.t. c·a = b1, d·a = b2, lo ≤ a ≤ hi by active-set enumeration.

    For each of the 3^M assignments (at lower bound / free / at upper bound), the free
    activations are the minimum-norm solution of the two equalities given the clamped ones,
    a_F = C_Fᵀ (C_F C_Fᵀ)⁺ r (a 2 × 2 pseudo-inverse in closed form). The optimum is the
    candidate of least Σ a² among those that are primal feasible (equality within 1e-10 of the
    moment scale, box within 1e-10): the true optimum is always a candidate (its free part is
    the minimum-norm solution of its own active set, by the KKT conditions), and every accepted
    candidate is feasible, so no dual check is needed; degenerate (rank-deficient) active sets
    are handled by the pseudo-inverse. (b1, b2) must be reachable (projected). λ is reported
    only where it certifies optimality (full-rank free set and a = clip(λ·C) to round-off),
    else NaN. Compiled (:func:`exotendon._qp_jit.enumerate_two_rows`).
    """
    return _jit.enumerate_two_rows(*_rows(c, d, b1, b2, lo, hi))


def _boundary_two(c, d, b1, b2, lo, hi):
    """The activations of a target (b1, b2) ON the boundary of the reachable zonotope.

    There the feasible set is (generically) one point: walking the polygon of
    :func:`_project_two`, the edge through the target is a generator g_j, every generator
    before it on the walk is at one end of its range, every one after at the other, and g_j at
    the fraction t of the edge where the target lies. A muscle of zero generator (c_i = d_i =
    0) does not move the moments: it takes clip(0) (least a²). Generators parallel to the edge
    share it: along the edge they are a one-equality QP (:func:`_solve_one_equality`), the
    others at their ends. Returns (a, ok): ``ok`` is False where the point found does not
    reproduce the target and box to the tolerances of the enumeration (those samples are left
    to it). Compiled (:func:`exotendon._qp_jit.boundary_two_rows`).
    """
    return _jit.boundary_two_rows(*_rows(c, d, b1, b2, lo, hi))


def _solve_two_equalities(c, d, b1, b2, lo, hi, *, newton=True, boundary_beyond=None):
    """Exact hip + knee QP: project the targets (hip priority), then Newton, then enumeration.

    The Newton result (a dual active-set Newton: a = clip(λ₁ c + λ₂ d), λ ← λ + G_F⁺ r with the
    Gram matrix G_F of the free muscles, regularized by :data:`_NEWTON_REGULARIZATION` × G_all where
    rank deficient, at most :data:`_NEWTON_ITERATIONS` steps) is accepted only where the residual
    is round-off (:data:`_NEWTON_ACCEPT` × the equality tolerance), i.e. where it satisfies the KKT
    conditions; every other sample is solved by the exact enumeration
    (:func:`_enumerate_two`). ``newton=False`` enumerates every sample (used by the tests).
    With ``boundary_beyond`` [N·m], a target projected by more than that (an unreachable one,
    whose projection lies on the zonotope's boundary and has no finite multiplier, so Newton
    cannot land there) is solved by :func:`_boundary_two` (issue 13: these were two thirds
    of the enumerated samples of a knee-balanced sweep); its λ is NaN. Each row is solved
    once, compiled, and stops at the first method that solves it
    (:func:`exotendon._qp_jit.solve_two_rows`). Returns (a, λ, b1', b2').
    """
    beyond = -1.0 if boundary_beyond is None else float(boundary_beyond)
    return _jit.solve_two_rows(*_rows(c, d, b1, b2, lo, hi), bool(newton), beyond)


def static_optimization(
    active: np.ndarray,
    passive: np.ndarray,
    moment_arm: np.ndarray,
    target: np.ndarray,
    *,
    lower: float | np.ndarray = 0.0,
    upper: float | np.ndarray = 1.0,
    knee: KneeBalance | None = None,
    tolerance: float = 1e-9,
) -> StaticOptimizationResult:
    """Minimum Σ a_i² activations that balance the hip (and optionally knee) moment, exactly.

    At every sample (docs/sweep.md "static_optimization")::

        minimize  Σ_i a_i²
        s.t.      Σ_i arm_i (A_i a_i + P_i) = target                     (hip)
                  Σ_i knee_arm_i (A_i a_i + P_i) = knee.target            (knee, optional)
                  lower_i ≤ a_i ≤ upper_i

    with the muscle force affine in activation, F_i = A_i a_i + P_i (rigid tendon, or a
    compliant tendon linearized around the current fiber state: an outer consistency loop in
    the sweep re-linearizes and calls this again). The problem is a strictly convex QP over
    M = 4 variables; it is solved exactly, vectorized over all samples:

    * hip only: the KKT solution is a_i = clip(λ c_i, lower_i, upper_i) with c_i = arm_i A_i;
      λ is found exactly from the sorted breakpoints of the monotone piecewise-linear
      function λ ↦ Σ c_i a_i(λ);
    * hip + knee: a dual active-set Newton iteration (a = clip(λ₁ c + λ₂ d), each step a
      closed-form 2 × 2 solve) accepted only where it meets the KKT conditions to round-off;
      the remaining samples by enumeration of the 3^M = 81 active sets, where the feasible
      candidate of least Σ a² is the optimum (see ``_enumerate_two``).

    Unreachable targets are never silently clipped. The hip target is projected on the
    reachable range [min, max] of Σ arm (A a + P) over the box; with the knee, the knee target is
    then projected on the range reachable *at that hip moment* (hip priority: the hip balance
    is the study's constraint, the knee one is optional, so the hip shortfall is the same with
    or without the knee equation). The activation returned is the minimum Σ a² solution for the
    projected targets — at the hip bound it is the bound solution (muscles with positive
    c_i at one bound, negative at the other, c_i = 0 at clip(0)). ``feasible`` is False there
    and ``shortfall`` (and ``knee_residual``) give target − achieved, signed.

    Parameters
    ----------
    active : array_like (..., M)
        A_i ≥ 0 [N]: active force per unit activation (e.g. F_max f_L f_V cos α).
    passive : array_like (..., M)
        P_i [N]: activation-independent force (e.g. passive fiber force).
    moment_arm : array_like (..., M)
        Signed hip moment arms [m]: contribution to the hip *flexion* moment per newton.
    target : array_like (...)
        Hip moment the muscles must produce [N·m], flexion positive
        (e.g. M_hu · mass − M_J − M_p).
    lower, upper : float or array_like (..., M)
        Activation bounds (default 0 and 1); lower ≤ upper.
    knee : KneeBalance, optional
        Knee moment arms (..., M) [m] and knee target (...) [N·m].
    tolerance : float
        [N·m] a sample is ``feasible`` when every balance holds to this (default 1e-9).

    Returns
    -------
    StaticOptimizationResult

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([1000.0, 1000.0, 1000.0, 1000.0])
    >>> arm = np.array([0.02, 0.04, -0.05, -0.03])
    >>> r = static_optimization(A, np.zeros(4), arm, np.array([30.0, 200.0]))
    >>> np.round(r.activation, 4)
    array([[0.3, 0.6, 0. , 0. ],
           [1. , 1. , 0. , 0. ]])
    >>> r.feasible, r.shortfall
    (array([ True, False]), array([  0., 140.]))
    """
    A = muscle_array(active, "active", None)
    n_muscles = A.shape[-1]
    if np.any(A < 0.0):
        raise ParameterError("active has a negative entry; expected A_i >= 0 N (force per unit activation)")
    P = muscle_array(passive, "passive", n_muscles)
    arm = muscle_array(moment_arm, "moment_arm", n_muscles)
    tgt = _array(target, "target")
    lo = bounds_array(lower, "lower", n_muscles)
    hi = bounds_array(upper, "upper", n_muscles)
    if np.any(lo > hi):
        raise ParameterError("lower > upper for some activation bound; expected lower <= upper")
    if not (np.isfinite(tolerance) and tolerance >= 0.0):
        raise ParameterError(f"tolerance = {tolerance!r} N·m; expected a finite value >= 0")
    leads = [A.shape[:-1], P.shape[:-1], arm.shape[:-1], tgt.shape, lo.shape[:-1], hi.shape[:-1]]
    if knee is not None:
        if n_muscles > _MAX_MUSCLES_ENUMERATION:
            raise ParameterError(
                f"{n_muscles} muscles with a knee balance; expected at most {_MAX_MUSCLES_ENUMERATION}"
            )
        k_arm = muscle_array(knee.moment_arm, "knee.moment_arm", n_muscles)
        k_tgt = _array(knee.target, "knee.target")
        leads += [k_arm.shape[:-1], k_tgt.shape]
    try:
        lead = np.broadcast_shapes(*leads)
    except ValueError:
        raise ParameterError(
            f"leading shapes {leads} of the inputs do not broadcast; expected compatible (..., M) and (...)"
        ) from None
    shape_m = lead + (n_muscles,)
    n_samples = int(np.prod(lead, dtype=int))

    def flat_m(x):
        return np.broadcast_to(x, shape_m).reshape(n_samples, n_muscles)

    def flat(x):
        return np.broadcast_to(x, lead).reshape(n_samples)

    A_f, P_f, arm_f, lo_f, hi_f = (flat_m(x) for x in (A, P, arm, lo, hi))
    if knee is None:
        n_eq, k_arm_f, k_tgt_f = 1, np.zeros((n_samples, n_muscles)), np.zeros(n_samples)
    else:
        n_eq, k_arm_f, k_tgt_f = 2, flat_m(k_arm), flat(k_tgt)
    # each sample solved once, compiled (exotendon._qp_jit.qp_row)
    activation, multiplier, feasible, shortfall, hip_moment, knee_moment, knee_residual = _jit.qp_rows(
        *_rows(A_f, P_f, arm_f, flat(tgt), lo_f, hi_f, k_arm_f, k_tgt_f), knee is not None, float(tolerance))
    if knee is None:
        knee_moment = knee_residual = None
    else:
        knee_moment, knee_residual = knee_moment.reshape(lead), knee_residual.reshape(lead)
    return StaticOptimizationResult(
        activation=activation.reshape(shape_m),
        feasible=feasible.reshape(lead),
        shortfall=shortfall.reshape(lead),
        hip_moment=hip_moment.reshape(lead),
        multiplier=multiplier[:, :n_eq].reshape(lead + (n_eq,)),
        knee_residual=knee_residual,
        knee_moment=knee_moment,
    )
