"""Static optimization of the muscle activations: min Σ a² s.t. the hip (and optionally knee)
moment balance within box bounds, solved exactly and vectorized (docs/sweep.md).

Re-exported by :mod:`exotendon.redistribution` (array layout: muscles on the trailing axis).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ._fields import finite_array as _array
from .errors import ParameterError

__all__ = ["KneeBalance", "StaticOptimizationResult", "static_optimization", "muscle_array", "bounds_array",
           "freeze_arrays"]

#: Largest number of muscles for the 3^M active-set enumeration of the two-equality QP.
_MAX_MUSCLES_ENUMERATION = 8
#: Samples per block of the vectorized solvers (bounds the temporary memory; not a
#: per-sample loop).
_BLOCK_ONE = 16384
_BLOCK_TWO = 2048
#: Iterations of the dual active-set Newton of the hip + knee QP before the exact enumeration
#: takes over the unconverged samples.
_NEWTON_ITERATIONS = 15
#: Relative regularization μ of a rank-deficient Newton matrix, H = G_F + μ G_all (a numerical
#: choice: with 0.1, > 99 % of the feasible samples of benchmarks/bench_redistribution.py
#: converge in 15 iterations; the rest are solved exactly by enumeration).
_NEWTON_REGULARIZATION = 0.1
#: Newton results are accepted at 1e-12 (not 1e-10) of the moment scale, i.e. only after the
#: step that solves the final free set exactly (round-off level), never a near miss.
_NEWTON_ACCEPT = 1e-2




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


def _clip(x, lo, hi):
    """np.clip(x, lo, hi) for lo ≤ hi with array bounds (the same values, NaN kept; faster)."""
    out = np.maximum(x, lo)
    return np.minimum(out, hi, out=out)


def _solve_one_equality(c, b, lo, hi):
    """Exact min ½|a|² s.t. c·a = b', lo ≤ a ≤ hi, with b' = b projected on the reachable range.

    ``c, lo, hi`` (S, M); ``b`` (S,). Returns (a, λ, b') with λ the exact multiplier.

    g(λ) = Σ c_i clip(λ c_i, lo_i, hi_i) is continuous, nondecreasing and piecewise linear,
    with breakpoints λ = lo_i / c_i, hi_i / c_i. Between two consecutive breakpoints the set of
    free muscles F is fixed and g(λ) = λ Σ_F c_i² + Σ_{not F} c_i a_i, solved for λ exactly.
    """
    n_samples, n_muscles = c.shape
    g_min = np.sum(np.where(c > 0.0, c * lo, c * hi), axis=-1)
    g_max = np.sum(np.where(c > 0.0, c * hi, c * lo), axis=-1)
    b_proj = np.clip(b, g_min, g_max)
    nonzero = c != 0.0
    safe_c = np.where(nonzero, c, 1.0)
    # Placeholder breakpoints (c_i = 0) at 0: an extra breakpoint only refines the partition.
    breaks = np.concatenate([np.where(nonzero, lo / safe_c, 0.0), np.where(nonzero, hi / safe_c, 0.0)], axis=-1)
    breaks.sort(axis=-1)
    a_at = breaks[:, :, None] * c[:, None, :]
    np.maximum(a_at, lo[:, None, :], out=a_at)  # clip, in place (np.clip is slower, same values)
    np.minimum(a_at, hi[:, None, :], out=a_at)
    g_at = np.einsum("skm,sm->sk", a_at, c)
    k = np.count_nonzero(g_at < b_proj[:, None], axis=-1)
    k = np.clip(k, 1, 2 * n_muscles - 1)
    lam_lo = np.take_along_axis(breaks, (k - 1)[:, None], axis=-1)[:, 0]
    lam_hi = np.take_along_axis(breaks, k[:, None], axis=-1)[:, 0]
    mid = 0.5 * (lam_lo + lam_hi)
    x = mid[:, None] * c
    free = (x > lo) & (x < hi)
    alpha = np.sum(np.where(free, c * c, 0.0), axis=-1)
    beta = np.sum(np.where(free, 0.0, c * _clip(x, lo, hi)), axis=-1)
    safe_alpha = np.where(alpha > 0.0, alpha, 1.0)
    lam = np.where(alpha > 0.0, (b_proj - beta) / safe_alpha, mid)
    a = _clip(lam[:, None] * c, lo, hi)
    # At (or beyond) the ends of the reachable range the solution is the bound solution itself
    # (the λ → ±∞ limit), set exactly rather than through λ.
    zero_clip = np.clip(0.0, lo, hi)
    top = np.where(c > 0.0, hi, np.where(c < 0.0, lo, zero_clip))
    bottom = np.where(c > 0.0, lo, np.where(c < 0.0, hi, zero_clip))
    a = np.where((b >= g_max)[:, None], top, np.where((b <= g_min)[:, None], bottom, a))
    return a, lam, b_proj


def _active_sets(n_muscles: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    states = np.array(list(itertools.product((0, 1, 2), repeat=n_muscles)), dtype=np.int8)
    return states == 0, states == 1, states == 2


def _project_two(c, d, b1, b2, lo, hi):
    """Hip-priority projection of (b1, b2) on the reachable set of (c·a, d·a), lo ≤ a ≤ hi.

    The reachable set is the zonotope Σ_i [lo_i, hi_i] (c_i, d_i), a convex polygon of ≤ 2M
    vertices, built by sorting its generators by angle. The hip target is clipped to the
    polygon's x-range, then the knee target to the polygon's vertical extent at that x.
    """
    width = hi - lo
    gx, gy = c * width, d * width
    base_x = np.sum(c * lo, axis=-1)
    base_y = np.sum(d * lo, axis=-1)
    flip = (gy < 0.0) | ((gy == 0.0) & (gx < 0.0))
    base_x = base_x + np.sum(np.where(flip, gx, 0.0), axis=-1)
    base_y = base_y + np.sum(np.where(flip, gy, 0.0), axis=-1)
    gx, gy = np.where(flip, -gx, gx), np.where(flip, -gy, gy)
    order = np.argsort(np.arctan2(gy, gx), axis=-1)
    gx = np.take_along_axis(gx, order, axis=-1)
    gy = np.take_along_axis(gy, order, axis=-1)
    steps_x = np.concatenate([gx, -gx], axis=-1)
    steps_y = np.concatenate([gy, -gy], axis=-1)
    px = base_x[:, None] + np.concatenate([np.zeros_like(base_x)[:, None], np.cumsum(steps_x[:, :-1], axis=-1)], axis=-1)
    py = base_y[:, None] + np.concatenate([np.zeros_like(base_y)[:, None], np.cumsum(steps_y[:, :-1], axis=-1)], axis=-1)
    qx, qy = np.roll(px, -1, axis=-1), np.roll(py, -1, axis=-1)
    x_proj = np.clip(b1, px.min(axis=-1), px.max(axis=-1))
    xs = x_proj[:, None]
    hits = (np.minimum(px, qx) <= xs) & (xs <= np.maximum(px, qx))
    dx = qx - px
    sloped = dx != 0.0
    t = np.clip(np.where(sloped, (xs - px) / np.where(sloped, dx, 1.0), 0.0), 0.0, 1.0)
    y_cross = py + t * (qy - py)
    y_lo = np.where(sloped, y_cross, np.minimum(py, qy))
    y_hi = np.where(sloped, y_cross, np.maximum(py, qy))
    y_low = np.min(np.where(hits, y_lo, np.inf), axis=-1)
    y_high = np.max(np.where(hits, y_hi, -np.inf), axis=-1)
    y_proj = np.clip(b2, y_low, y_high)
    return x_proj, y_proj


def _pinv2(g11, g12, g22):
    """Closed-form pseudo-inverse of symmetric PSD 2 × 2 matrices [[g11, g12], [g12, g22]].

    Inverse where full rank (det > 1e-12 tr²); G / tr² where rank 1 (G = σ u uᵀ, G⁺ = u uᵀ / σ);
    0 where G = 0. Returns (p11, p12, p22, full_rank).
    """
    det = g11 * g22 - g12 * g12
    trace = g11 + g22
    full_rank = det > 1e-12 * trace * trace
    safe_det = np.where(full_rank, det, 1.0)
    safe_tr2 = np.where(trace > 0.0, trace * trace, 1.0)
    p11 = np.where(full_rank, g22 / safe_det, np.where(trace > 0.0, g11 / safe_tr2, 0.0))
    p22 = np.where(full_rank, g11 / safe_det, np.where(trace > 0.0, g22 / safe_tr2, 0.0))
    p12 = np.where(full_rank, -g12 / safe_det, np.where(trace > 0.0, g12 / safe_tr2, 0.0))
    return p11, p12, p22, full_rank


def _two_tolerances(c, d, b1, b2, lo, hi):
    """Acceptance tolerances of the two-equality solvers: equality [N·m], box [1]."""
    bound = np.maximum(np.abs(lo), np.abs(hi))
    eq_scale = np.sum((np.abs(c) + np.abs(d)) * bound, axis=-1) + np.abs(b1) + np.abs(b2)
    return 1e-10 * np.maximum(eq_scale, 1e-300), 1e-10 * (1.0 + np.max(bound, axis=-1))


def _newton_two(c, d, b1, b2, lo, hi, n_iter=_NEWTON_ITERATIONS):
    """Active-set (semismooth) Newton on the dual of the two-equality QP.

    Iterates a = clip(λ₁ c + λ₂ d, lo, hi), λ ← λ + H⁻¹ r, with r = b − (c·a, d·a) the equality
    residual and H the Gram matrix G_F of the currently free muscles. Once the free set is the
    optimal one, a single step solves the (then linear) equations exactly. Where G_F is rank
    deficient (e.g. only monoarticular muscles free, so the knee residual cannot move), H is
    regularized to G_F + μ G_all (μ = :data:`_NEWTON_REGULARIZATION`), a step that unclamps
    the missing muscles. A sample counts as converged when the residual is within tolerance;
    then a = clip(λ·C) holds by construction, i.e. the KKT conditions hold and a is *the*
    optimum (strictly convex). Unconverged samples are returned with ``converged = False``
    for the exact enumeration. Only the unconverged samples are iterated.
    """
    eq_tol, _ = _two_tolerances(c, d, b1, b2, lo, hi)
    eq_tol = eq_tol * _NEWTON_ACCEPT  # accept only round-off residuals: the exact landing step
    g11a, g12a, g22a = np.sum(c * c, -1), np.sum(c * d, -1), np.sum(d * d, -1)
    p11, p12, p22, _ = _pinv2(g11a, g12a, g22a)
    lam = np.stack([p11 * b1 + p12 * b2, p12 * b1 + p22 * b2], axis=-1)  # unbounded min-norm start
    converged = np.zeros(c.shape[0], dtype=bool)
    todo = np.arange(c.shape[0])
    for iteration in range(n_iter + 1):  # a few vectorized iterations (not a sample loop)
        cs, ds, los, his = c[todo], d[todo], lo[todo], hi[todo]
        l1, l2 = lam[todo, 0], lam[todo, 1]
        x = l1[:, None] * cs + l2[:, None] * ds
        a = _clip(x, los, his)
        r1 = b1[todo] - np.sum(cs * a, -1)
        r2 = b2[todo] - np.sum(ds * a, -1)
        done = np.maximum(np.abs(r1), np.abs(r2)) <= eq_tol[todo]
        converged[todo[done]] = True
        keep = ~done
        todo, cs, ds, x, r1, r2 = todo[keep], cs[keep], ds[keep], x[keep], r1[keep], r2[keep]
        if todo.size == 0 or iteration == n_iter:
            break
        free = ((x > los[keep]) & (x < his[keep])).astype(float)
        g11, g12, g22 = np.sum(free * cs * cs, -1), np.sum(free * cs * ds, -1), np.sum(free * ds * ds, -1)
        singular = g11 * g22 - g12 * g12 <= 1e-12 * (g11 + g22) ** 2
        mu = np.where(singular, _NEWTON_REGULARIZATION, 0.0)
        p11, p12, p22, _ = _pinv2(g11 + mu * g11a[todo], g12 + mu * g12a[todo], g22 + mu * g22a[todo])
        lam[todo, 0] += p11 * r1 + p12 * r2
        lam[todo, 1] += p12 * r1 + p22 * r2
    a = _clip(lam[:, :1] * c + lam[:, 1:] * d, lo, hi)
    return a, lam, converged


def _enumerate_two(c, d, b1, b2, lo, hi):
    """Exact min ½|a|² s.t. c·a = b1, d·a = b2, lo ≤ a ≤ hi by active-set enumeration.

    For each of the 3^M assignments (at lower bound / free / at upper bound), the free
    activations are the minimum-norm solution of the two equalities given the clamped ones,
    a_F = C_Fᵀ (C_F C_Fᵀ)⁺ r (a 2 × 2 pseudo-inverse in closed form). The optimum is the
    candidate of least Σ a² among those that are primal feasible: the true optimum is always
    a candidate (its free part is the minimum-norm solution of its own active set, by the KKT
    conditions, which hold for any feasible linearly constrained convex QP), and every
    accepted candidate is feasible, so no dual check is needed; degenerate (rank-deficient)
    active sets are handled by the pseudo-inverse. (b1, b2) must be reachable (projected).
    """
    n_samples, n_muscles = c.shape
    at_lo, free, at_hi = _active_sets(n_muscles)
    free_f = free.astype(float)
    C = np.stack([c, d], axis=-1)  # (S, M, 2)
    B = np.stack([b1, b2], axis=-1)  # (S, 2)
    fixed = lo[:, None, :] * at_lo[None] + hi[:, None, :] * at_hi[None]  # (S, A, M), 0 where free
    rhs = B[:, None, :] - np.matmul(fixed, C)  # (S, A, 2)
    outer = (C[:, :, :, None] * C[:, :, None, :]).reshape(n_samples, n_muscles, 4)
    gram = np.matmul(free_f[None], outer)  # (S, A, 4): g11, g12, g21, g22
    p11, p12, p22, full_rank = _pinv2(gram[..., 0], gram[..., 1], gram[..., 3])
    lam = np.stack([p11 * rhs[..., 0] + p12 * rhs[..., 1], p12 * rhs[..., 0] + p22 * rhs[..., 1]], axis=-1)
    a = np.matmul(lam, C.transpose(0, 2, 1))  # (S, A, M): λ·C_i, kept where free
    a *= free_f[None]
    a += fixed
    residual = np.matmul(a, C) - B[:, None, :]
    eq_violation = np.maximum(np.abs(residual[..., 0]), np.abs(residual[..., 1]))
    # only free activations can leave the box: |a − mid| − half-width > 0
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    box_violation = np.max(np.abs(a - mid[:, None, :]) - half[:, None, :], axis=-1)
    eq_tol, box_tol = _two_tolerances(c, d, b1, b2, lo, hi)
    ok = (eq_violation <= eq_tol[:, None]) & (box_violation <= box_tol[:, None])
    objective = np.einsum("skm,skm->sk", a, a)
    best_ok = np.argmin(np.where(ok, objective, np.inf), axis=-1)
    fallback = np.argmin(eq_violation / eq_tol[:, None] + np.maximum(box_violation, 0.0) / box_tol[:, None], axis=-1)
    best = np.where(ok.any(axis=-1), best_ok, fallback)
    take = best[:, None]
    a_best = np.clip(np.take_along_axis(a, take[:, :, None], axis=1)[:, 0, :], lo, hi)
    unique = np.take_along_axis(full_rank, take, axis=1)[:, 0]
    lam = np.take_along_axis(lam, take[:, :, None], axis=1)[:, 0, :]
    # λ is reported only where it certifies optimality (a = clip(λ·C) to round-off): in
    # degenerate cases (a free activation exactly at its bound) the free set's λ can be
    # unique yet not dual feasible, while the true multipliers form a non-unique family.
    certified = np.max(np.abs(np.clip(lam[:, :1] * c + lam[:, 1:] * d, lo, hi) - a_best), axis=-1)
    lam = np.where((unique & (certified <= box_tol))[:, None], lam, np.nan)
    return a_best, lam


def _boundary_two(c, d, b1, b2, lo, hi):
    """The activations of a target (b1, b2) ON the boundary of the reachable zonotope.

    There the feasible set is (generically) one point: walking the polygon of
    :func:`_project_two`, the edge through the target is a generator g_j, every generator
    before it on the walk is at one end of its range, every one after at the other, and g_j at
    the fraction t of the edge where the target lies. A muscle of zero generator (c_i = d_i =
    0) does not move the moments: it takes clip(0) (least a²). Returns (a, ok): ``ok`` is
    False where the point found does not reproduce the target and box to the tolerances of :func:`_two_tolerances` (those samples
    are left to the enumeration). Generators parallel to the edge share it: along the edge
    they are a one-equality QP (:func:`_solve_one_equality`), the others at their ends.
    """
    n_muscles = c.shape[-1]
    width = hi - lo
    gx, gy = c * width, d * width
    flip = (gy < 0.0) | ((gy == 0.0) & (gx < 0.0))
    base_x = np.sum(c * lo, axis=-1) + np.sum(np.where(flip, gx, 0.0), axis=-1)
    base_y = np.sum(d * lo, axis=-1) + np.sum(np.where(flip, gy, 0.0), axis=-1)
    gx, gy = np.where(flip, -gx, gx), np.where(flip, -gy, gy)
    order = np.argsort(np.arctan2(gy, gx), axis=-1)
    sx = np.take_along_axis(gx, order, axis=-1)
    sy = np.take_along_axis(gy, order, axis=-1)
    steps_x = np.concatenate([sx, -sx], axis=-1)
    steps_y = np.concatenate([sy, -sy], axis=-1)
    px = base_x[:, None] + np.cumsum(steps_x, axis=-1) - steps_x
    py = base_y[:, None] + np.cumsum(steps_y, axis=-1) - steps_y
    # the edge nearest to the target, and where on it the target lies
    rx, ry = b1[:, None] - px, b2[:, None] - py
    length2 = steps_x * steps_x + steps_y * steps_y
    safe = np.where(length2 > 0.0, length2, 1.0)
    t = np.clip((rx * steps_x + ry * steps_y) / safe, 0.0, 1.0)
    dist = np.hypot(rx - t * steps_x, ry - t * steps_y)
    dist = np.where(length2 > 0.0, dist, np.inf)
    edge = np.argmin(dist, axis=-1)
    t_e = np.take_along_axis(t, edge[:, None], axis=-1)[:, 0]
    first = edge < n_muscles
    j = np.where(first, edge, edge - n_muscles)
    idx = np.arange(n_muscles)[None, :]
    jj = j[:, None]
    t_sorted = np.where(first[:, None],
                        np.where(idx < jj, 1.0, np.where(idx == jj, t_e[:, None], 0.0)),
                        np.where(idx < jj, 0.0, np.where(idx == jj, 1.0 - t_e[:, None], 1.0)))
    fraction = np.empty_like(t_sorted)
    np.put_along_axis(fraction, order, t_sorted, axis=-1)
    a = np.where(flip, hi - fraction * width, lo + fraction * width)
    zero_generator = (c == 0.0) & (d == 0.0)
    a = np.where(zero_generator, np.clip(0.0, lo, hi), a)
    # generators parallel to the edge's (e.g. the two monoarticular muscles on an edge of
    # constant knee moment) share the edge: along it they pose a one-equality QP, the others
    # stay at their ends
    ex = np.take_along_axis(sx, jj, axis=-1)
    ey = np.take_along_axis(sy, jj, axis=-1)
    norm = np.hypot(sx, sy)
    parallel_sorted = (np.abs(sx * ey - sy * ex) <= 1e-9 * norm * np.hypot(ex, ey)) & (norm > 0.0)
    parallel_sorted |= idx == jj
    parallel = np.empty_like(parallel_sorted)
    np.put_along_axis(parallel, order, parallel_sorted, axis=-1)
    shared = np.flatnonzero(parallel.sum(axis=-1) > 1)
    if shared.size:
        e_len = np.hypot(ex[shared, 0], ey[shared, 0])
        ux, uy = ex[shared, 0] / e_len, ey[shared, 0] / e_len
        along = ux[:, None] * c[shared] + uy[:, None] * d[shared]
        free = parallel[shared]
        lo_s = np.where(free, lo[shared], a[shared])
        hi_s = np.where(free, hi[shared], a[shared])
        a_s, _, _ = _solve_one_equality(along, ux * b1[shared] + uy * b2[shared], lo_s, hi_s)
        a[shared] = a_s
    eq_tol, box_tol = _two_tolerances(c, d, b1, b2, lo, hi)
    residual = np.maximum(np.abs(np.sum(c * a, -1) - b1), np.abs(np.sum(d * a, -1) - b2))
    box = np.max(np.maximum(lo - a, a - hi), axis=-1)
    ok = (residual <= eq_tol) & (box <= box_tol)
    return np.minimum(np.maximum(a, lo), hi), ok


def _solve_two_equalities(c, d, b1, b2, lo, hi, *, newton=True, boundary_beyond=None):
    """Exact hip + knee QP: project the targets (hip priority), then Newton, then enumeration.

    The Newton result is accepted only where it satisfies the KKT conditions (see
    :func:`_newton_two`); every other sample is solved by the exact enumeration
    (:func:`_enumerate_two`). ``newton=False`` enumerates every sample (used by the tests).
    With ``boundary_beyond`` [N·m], a target projected by more than that (an unreachable one,
    whose projection lies on the zonotope's boundary and has no finite multiplier, so Newton
    cannot land there) is solved by :func:`_boundary_two` (issue 13: these were two thirds
    of the enumerated samples of a knee-balanced sweep); its λ is NaN.
    Returns (a, λ, b1', b2').
    """
    b1p, b2p = _project_two(c, d, b1, b2, lo, hi)
    if newton:
        a, lam, done = np.empty_like(c), np.full(c.shape[:-1] + (2,), np.nan), np.zeros(c.shape[0], bool)
        interior = np.arange(c.shape[0])
        if boundary_beyond is not None:
            moved = (np.abs(b1 - b1p) > boundary_beyond) | (np.abs(b2 - b2p) > boundary_beyond)
            edge = np.flatnonzero(moved)
            if edge.size:
                a_e, ok = _boundary_two(c[edge], d[edge], b1p[edge], b2p[edge], lo[edge], hi[edge])
                a[edge[ok]] = a_e[ok]
                done[edge[ok]] = True
            interior = np.flatnonzero(~moved)
        a_n, lam_n, done_n = _newton_two(c[interior], d[interior], b1p[interior], b2p[interior],
                                         lo[interior], hi[interior])
        a[interior], lam[interior], done[interior] = a_n, lam_n, done_n
    else:
        a, lam, done = np.empty_like(c), np.full(c.shape[:-1] + (2,), np.nan), np.zeros(c.shape[0], bool)
    rest = np.flatnonzero(~done)
    for s in range(0, rest.size, _BLOCK_TWO):  # blocks of samples, bounded memory
        idx = rest[s : s + _BLOCK_TWO]
        a[idx], lam[idx] = _enumerate_two(c[idx], d[idx], b1p[idx], b2p[idx], lo[idx], hi[idx])
    return a, lam, b1p, b2p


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
    c = arm_f * A_f
    b = flat(tgt) - np.sum(arm_f * P_f, axis=-1)
    activation = np.empty((n_samples, n_muscles))
    if knee is None:
        n_eq = 1
        multiplier = np.empty((n_samples, 1))
        b_proj = np.empty(n_samples)
        for s in range(0, n_samples, _BLOCK_ONE):  # blocks of samples, bounded memory
            blk = slice(s, s + _BLOCK_ONE)
            a_blk, lam_blk, bp_blk = _solve_one_equality(c[blk], b[blk], lo_f[blk], hi_f[blk])
            activation[blk], multiplier[blk, 0], b_proj[blk] = a_blk, lam_blk, bp_blk
        projected_ok = np.abs(b - b_proj) <= tolerance
    else:
        n_eq = 2
        k_arm_f = flat_m(k_arm)
        d = k_arm_f * A_f
        bk = flat(k_tgt) - np.sum(k_arm_f * P_f, axis=-1)
        activation, multiplier, b_proj, bk_proj = _solve_two_equalities(c, d, b, bk, lo_f, hi_f,
                                                                        boundary_beyond=tolerance)
        projected_ok = (np.abs(b - b_proj) <= tolerance) & (np.abs(bk - bk_proj) <= tolerance)

    force = A_f * activation + P_f
    hip_moment = np.sum(arm_f * force, axis=-1)
    hip_residual = flat(tgt) - hip_moment
    feasible = projected_ok & (np.abs(hip_residual) <= tolerance)
    knee_moment = knee_residual = None
    if knee is not None:
        knee_moment = np.sum(k_arm_f * force, axis=-1)
        knee_res = flat(k_tgt) - knee_moment
        feasible &= np.abs(knee_res) <= tolerance
        knee_residual = np.where(feasible, 0.0, knee_res).reshape(lead)
        knee_moment = knee_moment.reshape(lead)
    multiplier = np.where(feasible[:, None], multiplier, np.nan)
    return StaticOptimizationResult(
        activation=activation.reshape(shape_m),
        feasible=feasible.reshape(lead),
        shortfall=np.where(feasible, 0.0, hip_residual).reshape(lead),
        hip_moment=hip_moment.reshape(lead),
        multiplier=multiplier.reshape(lead + (n_eq,)),
        knee_residual=knee_residual,
        knee_moment=knee_moment,
    )
