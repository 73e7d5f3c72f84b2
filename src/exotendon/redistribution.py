"""Redistribution of the hip moment between the muscles and the spring (docs/sweep.md, eqs. 21–22).

Net-moment invariance (docs/sweep.md): the total hip moment stays as measured; when the elastic
external tendon supplies M_J, the muscles supply the rest. Two redistribution rules:

* :func:`redistribute_seed` — the paper's rule (eqs. 21–22), made precise: the spring first
  unloads the flexor group; what exceeds the flexors' demand is resisted by the extensors.
* :func:`static_optimization` — at every sample, the activations of minimum Σ a_i² that
  balance the hip moment (and optionally the knee moment of the biarticular muscles) within
  box bounds, solved *exactly* and vectorized (no per-sample optimizer calls).

Plus the muscle moment distribution coefficient :func:`mdc` and its window mean
:func:`mdc_window_mean` over 35–65 % of the gait cycle (the paper's window, :data:`MDC_WINDOW`).

Array layout (all functions of this module)
-------------------------------------------
**Muscles on the trailing axis.** Muscle-level arrays are ``(..., M)`` with ``M = 4`` muscles
in :data:`exotendon.names.MUSCLES` order (iliopsoas, rectus femoris = flexor group; gluteus
maximus, hamstrings = extensors); sample-level arrays are ``(...)``, where ``...`` are any
leading dimensions, typically ``(K, N)`` = stiffness × cycle samples. All leading dimensions
broadcast against each other, so e.g. a ``(N, M)`` baseline and a ``(K, N)`` spring moment give
``(K, N, M)`` results. This is the transpose of the project's muscle-level ``(..., M, N)``
layout (docs/architecture.md): a caller holding ``(..., M, N)`` arrays passes
``np.moveaxis(x, -2, -1)`` and moves the result back the same way. Muscles last is the natural
layout of a per-sample problem over the muscles (the solvers reduce over the last axis).

All moments are flexion positive [N·m] (docs/architecture.md).

Examples
--------
>>> import numpy as np
>>> base = np.array([30.0, 10.0, -5.0, -15.0])       # IL, RF, GM, HAM hip moments [N·m]
>>> r = redistribute_seed(base, np.array(20.0), max_isometric_force=np.ones(4))
>>> r.muscle_moments
array([ 15.,   5.,  -5., -15.])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _sweep_jit as _jit
from ._fields import finite_array as _array
from ._qp import (
    KneeBalance,
    StaticOptimizationResult,
    freeze_arrays,
    muscle_array,
    static_optimization,
)
from .errors import ParameterError
from .names import FLEXORS, MUSCLES

__all__ = [
    "MDC_WINDOW",
    "FLEXOR_MASK",
    "SEED_FLEXORS_ABSORB",
    "SEED_EXTENSORS_RESIST",
    "SEED_NO_FLEXOR_DEMAND",
    "SeedRedistribution",
    "redistribute_seed",
    "bounded_seed",
    "SeedSplit",
    "UNMET",
    "KneeBalance",
    "StaticOptimizationResult",
    "static_optimization",
    "mdc",
    "mdc_window_mean",
]

#: Gait-cycle window (fractions of the cycle, inclusive) over which the paper averages the
#: muscle moment distribution coefficient and describes its trends: 35–65 % GC
#: (Luo et al. 2022, §3.2–3.4 and abstract).
MDC_WINDOW: tuple[float, float] = (0.35, 0.65)

#: ``True`` for the hip flexor group (iliopsoas, rectus femoris) in MUSCLES order (docs/sweep.md).
FLEXOR_MASK: np.ndarray = np.array([name in FLEXORS for name in MUSCLES], dtype=bool)
FLEXOR_MASK.setflags(write=False)

#: Seed branch codes (``SeedRedistribution.branch``).
#: M_T > 0 and M_J ≤ M_T: the flexors supply M_T − M_J, extensors unchanged (eq. 21).
SEED_FLEXORS_ABSORB: int = _jit.FLEXORS_ABSORB
#: M_T > 0 and M_J > M_T: flexors off, extensors add M_J − M_T of extension (eq. 22).
SEED_EXTENSORS_RESIST: int = _jit.EXTENSORS_RESIST
#: M_T ≤ 0: the flexor group produces no net flexion; flexors unchanged, extensors add M_J.
SEED_NO_FLEXOR_DEMAND: int = _jit.NO_FLEXOR_DEMAND

#: Relative size below which a muscle-group moment sum counts as cancelled to round-off.
_CANCELLATION = 1e-12
#: Relative size below which an undistributed remainder of the bounded rule is round-off.
UNMET = 1e-12

# ============================================================================ seed mode


@dataclass(frozen=True)
class SeedRedistribution:
    """Result of :func:`redistribute_seed`; arrays broadcast over the leading dims ``(...)``.

    Attributes
    ----------
    muscle_moments : ndarray (..., M)
        New hip moments of the muscles [N·m], flexion positive.
    spring_moment : ndarray (...)
        M_J [N·m] (broadcast to the leading shape).
    flexor_demand : ndarray (...)
        M_T = Σ baseline flexor-group moments [N·m] (at J = 0).
    extensor_extra : ndarray (...)
        Extra extension moment supplied by the extensors [N·m], ≥ 0 when M_J ≥ 0:
        M_J − M_T in branch 1, M_J in branch 2, 0 in branch 0.
    branch : ndarray (...) of int8
        :data:`SEED_FLEXORS_ABSORB` (0), :data:`SEED_EXTENSORS_RESIST` (1) or
        :data:`SEED_NO_FLEXOR_DEMAND` (2).
    biological_moment : ndarray (...)
        Σ new muscle moments [N·m] = Σ baseline − M_J − shortfall.
    shortfall : ndarray (...)
        Bounded rule: the part of the spring's moment the bounded muscles cannot redistribute,
        target − achieved = (Σ baseline − M_J) − Σ new [N·m] (< 0: extension missing; 0 where
        the rule is feasible, and always 0 for the unbounded rule).
    """

    muscle_moments: np.ndarray
    spring_moment: np.ndarray
    flexor_demand: np.ndarray
    extensor_extra: np.ndarray
    branch: np.ndarray
    biological_moment: np.ndarray
    shortfall: np.ndarray

    def __post_init__(self) -> None:
        freeze_arrays(self)


def redistribute_seed(
    baseline_muscle_moments: np.ndarray,
    spring_moment: np.ndarray,
    *,
    max_isometric_force: np.ndarray,
    flexor_mask: np.ndarray | None = None,
    moment_range: tuple[np.ndarray, np.ndarray] | None = None,
) -> SeedRedistribution:
    """The paper's redistribution rule (docs/sweep.md "seed", eqs. 21–22 made precise).

    With the baseline (J = 0) muscle moments M_i and the flexor-group demand
    M_T = Σ_{flexors} M_i (= M_IL + M_RF):

    * **branch 0** (M_T > 0 and M_J ≤ M_T, eq. 21): the flexors supply M_T − M_J, split in
      their baseline proportions, M_i ← M_i (1 − M_J / M_T); extensors unchanged.
    * **branch 1** (M_T > 0 and M_J > M_T, eq. 22): the flexors go to zero and the extensors
      supply an extra M_J − M_T of extension (the paper's "resistance moment"),
      M_i ← M_i − (M_J − M_T) w_i.
    * **branch 2** (M_T ≤ 0, or M_T cancelled to round-off, M_T ≤ 1e-12 Σ|M_flexor|; our
      definition, the paper is silent): the flexor group produces no net flexion at that
      sample, so there is no flexion demand for the spring to take over. The flexors are left
      unchanged and the extensors supply the whole spring moment as extra extension,
      M_i ← M_i − M_J w_i. For M_J > 0 this is the M_T → 0⁺ limit of branch 1, so the rule is
      continuous in the baseline; with the paper's spring (M_J ≥ 0) and physical flexor
      moments (≥ 0) it only occurs where both flexors are silent (M_T = 0).

    The extensor weights w_i are their baseline proportions E_i / Σ E, or, where the
    extensors' baseline sum is zero (or cancels to round-off, |Σ E| ≤ 1e-12 Σ |E_i|), their
    F_max proportions F_i / Σ F (docs/sweep.md).
    In every branch the invariant Σ new + M_J = Σ baseline holds (to round-off).
    Negative M_J (a spring resisting flexion, not the paper's case) goes through the same
    formulas (branch 0 then scales the flexors up) and keeps the invariant.

    Parameters
    ----------
    baseline_muscle_moments : array_like (..., M)
        Hip moments of the muscles at J = 0 [N·m], flexion positive, MUSCLES order.
    spring_moment : array_like (...)
        M_J [N·m], flexion positive; broadcast against the leading dims of the baseline.
    max_isometric_force : array_like (M,) or (..., M)
        F_max [N] (> 0 for the extensors), used only where the extensors' baseline is zero.
    flexor_mask : array_like of bool (M,), optional
        Flexor group; default :data:`FLEXOR_MASK` (iliopsoas, rectus femoris).
    moment_range : (array_like (..., M), array_like (..., M)), optional
        (Q, H): each muscle's hip moment at zero and at full activation [N·m] (Q = arm · F(a = 0),
        H = arm · F(a = 1)). Given, the rule is **bounded** (:func:`_bounded_seed`): it acts on
        the active parts M_i − Q_i only, no muscle leaves [min(Q, H), max(Q, H)], and what cannot
        be redistributed is the signed ``shortfall``. Omitted: the unbounded algebra above.

    Returns
    -------
    SeedRedistribution

    Examples
    --------
    >>> import numpy as np
    >>> base = np.array([30.0, 10.0, -5.0, -15.0])
    >>> r = redistribute_seed(base, np.array([0.0, 20.0, 60.0]), max_isometric_force=np.ones(4))
    >>> r.muscle_moments
    array([[ 30.,  10.,  -5., -15.],
           [ 15.,   5.,  -5., -15.],
           [  0.,   0., -10., -30.]])
    >>> r.branch
    array([0, 0, 1], dtype=int8)

    Bounded (each muscle's hip moment at a = 0 and a = 1 given): the flexors stop at their
    passive moment, the extensors at full activation, the rest is the shortfall:

    >>> q = np.array([5.0, 2.0, 0.0, 0.0])             # passive moments (a = 0) [N·m]
    >>> h = np.array([60.0, 40.0, -20.0, -30.0])       # moments at a = 1 [N·m]
    >>> b = redistribute_seed(base, np.array([16.5, 90.0]), max_isometric_force=np.ones(4),
    ...                       moment_range=(q, h))
    >>> b.muscle_moments                               # half of the 33 N·m of active flexion
    array([[ 17.5,   6. ,  -5. , -15. ],
           [  5. ,   2. , -20. , -30. ]])
    >>> b.shortfall                                    # 90 − 33 of active flexion − 30 of room
    array([  0., -27.])
    """
    base = muscle_array(baseline_muscle_moments, "baseline_muscle_moments", None)
    n_muscles = base.shape[-1]
    m_j = _array(spring_moment, "spring_moment")
    mask = FLEXOR_MASK if flexor_mask is None else np.asarray(flexor_mask)
    if mask.dtype != bool or mask.shape != (n_muscles,):
        raise ParameterError(
            f"flexor_mask = {mask!r}; expected a boolean array of shape ({n_muscles},)"
        )
    if not mask.any() or mask.all():
        raise ParameterError("flexor_mask selects no flexor or no extensor; expected both groups")
    f_max = muscle_array(max_isometric_force, "max_isometric_force", n_muscles)
    if np.any(f_max < 0.0):
        raise ParameterError("max_isometric_force has a negative entry; expected F_max >= 0 N")
    ext = ~mask
    f_ext_sum = np.sum(np.where(ext, f_max, 0.0), axis=-1, keepdims=True)
    if np.any(f_ext_sum <= 0.0):
        raise ParameterError("max_isometric_force of the extensors sums to 0; expected > 0 N")

    lead = np.broadcast_shapes(base.shape[:-1], m_j.shape, f_max.shape[:-1])
    base = np.broadcast_to(base, lead + (n_muscles,))
    m_j = np.broadcast_to(m_j, lead)

    if moment_range is not None:
        return _bounded_seed(base, m_j, mask, moment_range)
    flex_base = np.where(mask, base, 0.0)
    ext_base = np.where(ext, base, 0.0)
    m_t = np.sum(flex_base, axis=-1)
    e_t = np.sum(ext_base, axis=-1, keepdims=True)
    # A group sum that cancels to round-off (only possible with mixed-sign, non-physical
    # inputs) has no meaningful proportions: it is treated as zero.
    flexors_flex = m_t > _CANCELLATION * np.sum(np.abs(flex_base), axis=-1)
    extensors_act = np.abs(e_t) > _CANCELLATION * np.sum(np.abs(ext_base), axis=-1, keepdims=True)
    branch = np.where(
        ~flexors_flex,
        SEED_NO_FLEXOR_DEMAND,
        np.where(m_j <= m_t, SEED_FLEXORS_ABSORB, SEED_EXTENSORS_RESIST),
    ).astype(np.int8)

    flexor_share = flex_base / np.where(flexors_flex, m_t, 1.0)[..., None]  # baseline proportions
    new_flexors = np.where(
        (branch == SEED_FLEXORS_ABSORB)[..., None],
        base - m_j[..., None] * flexor_share,
        np.where((branch == SEED_EXTENSORS_RESIST)[..., None], 0.0, base),
    )
    extra = np.where(
        branch == SEED_EXTENSORS_RESIST,
        m_j - m_t,
        np.where(branch == SEED_NO_FLEXOR_DEMAND, m_j, 0.0),
    )
    weights = np.where(extensors_act, ext_base / np.where(extensors_act, e_t, 1.0), f_max / f_ext_sum)
    new = np.where(mask, new_flexors, base - extra[..., None] * weights)
    return SeedRedistribution(
        muscle_moments=new,
        spring_moment=np.array(m_j),
        flexor_demand=m_t,
        extensor_extra=extra,
        branch=branch,
        biological_moment=new.sum(axis=-1),
        shortfall=np.zeros(lead),
    )


def _bounded_seed(base, m_j, mask, moment_range) -> SeedRedistribution:
    """The bounded seed rule (docs/sweep.md "seed"): eqs. 21–22 on the active parts.

    With Q_i, H_i the muscle's hip moment at a = 0 and a = 1 and the (clipped) baseline
    M_i ∈ [Q_i, H_i] (flexors) or [H_i, Q_i] (extensors), for a spring moment M_J ≥ 0:

    1. the flexors' active flexion u_i = M_i − Q_i ≥ 0, T = Σ u_i, absorbs min(M_J, T), each
       flexor in proportion u_i / T (it reaches a = 0 exactly when M_J ≥ T);
    2. the rest R = M_J − min(M_J, T) is extra extension for the extensors, shared in
       proportion to their active extension Q_i − M_i (their capacity Q_i − H_i where all are
       0), each capped at its room M_i − H_i (a = 1), the excess passed on (water-filling; what the
       active extensors cannot take goes to any extensor with room, by capacity);
    3. what no extensor can take is the shortfall, target − achieved (< 0: extension missing).

    M_J < 0 (a spring resisting flexion) mirrors it: the flexors add −M_J in proportion to their
    active flexion (capacity where 0), capped at a = 1; the extensors are not unloaded. A
    baseline outside its range is first clipped into it (the clipped moment counts in the
    shortfall); inside, M_J = 0 returns it unchanged, bit for bit.
    """
    n_muscles = base.shape[-1]
    low, high = (muscle_array(x, name, n_muscles) for x, name in
                 zip(moment_range, ("moment_range[0]", "moment_range[1]")))
    lead = base.shape[:-1]

    def muscles_first(x):
        return np.moveaxis(np.broadcast_to(x, lead + (n_muscles,)), -1, 0)

    split = bounded_seed(muscles_first(base), m_j, muscles_first(low), muscles_first(high), mask)
    return SeedRedistribution(
        muscle_moments=np.moveaxis(split.moments, 0, -1),
        spring_moment=np.array(m_j),
        flexor_demand=split.flexor_demand,
        extensor_extra=split.extensor_extra,
        branch=split.branch,
        biological_moment=split.moments.sum(axis=0),
        shortfall=split.shortfall,
    )


@dataclass(frozen=True)
class SeedSplit:
    """What :func:`bounded_seed` returns: the bounded seed rule on muscles-first arrays.

    Attributes
    ----------
    moments : ndarray (M, ...)
        New muscle moments [N·m], muscles first.
    shortfall : ndarray (...)
        Target − achieved [N·m] (< 0: extension missing), 0 where the rule meets the target.
    flexor_demand, extensor_extra, branch : ndarray (...)
        As in :class:`SeedRedistribution`.
    """

    moments: np.ndarray
    shortfall: np.ndarray
    flexor_demand: np.ndarray
    extensor_extra: np.ndarray
    branch: np.ndarray

    def __post_init__(self) -> None:
        freeze_arrays(self)


def bounded_seed(base: np.ndarray, m_j: np.ndarray, low: np.ndarray, high: np.ndarray,
                 flexor_mask: np.ndarray) -> SeedSplit:
    """The bounded seed rule of :func:`redistribute_seed` (``moment_range`` given) on MUSCLES-FIRST
    arrays, without input checks: the stiffness sweep's kernel entry (inputs already checked).

    ``base``, ``low``, ``high`` (M, ...) are the baseline moments and the moments at a = 0 and
    a = 1 [N·m] (any strides; e.g. ``np.moveaxis(x, -2, 0)`` of a ``(K, M, N)`` array),
    ``m_j`` (...) the spring moment, ``flexor_mask`` (M,) bool. Each muscle group is computed on
    its own slabs only (the rule never moves a flexor's moment into an extensor's). Returns a
    :class:`SeedSplit` (the fields of :class:`SeedRedistribution`, muscles first).

    Examples
    --------
    >>> base = np.array([[30.0], [10.0], [-5.0], [-15.0]])      # (M, 1)
    >>> q = np.array([[5.0], [2.0], [0.0], [0.0]])
    >>> h = np.array([[60.0], [40.0], [-20.0], [-30.0]])
    >>> split = bounded_seed(base, np.array([90.0]), q, h, FLEXOR_MASK)
    >>> split.moments[:, 0].tolist(), split.shortfall.tolist()
    ([5.0, 2.0, -20.0, -30.0], [-27.0])
    """
    n_muscles = base.shape[0]
    mask = np.asarray(flexor_mask, dtype=bool)
    fi, ei = np.flatnonzero(mask), np.flatnonzero(~mask)
    m_j = np.asarray(m_j, dtype=float)
    lead = np.broadcast_shapes(base.shape[1:], low.shape[1:], high.shape[1:], m_j.shape)
    size = int(np.prod(lead, dtype=int))

    def flat(x):
        return np.ascontiguousarray(np.broadcast_to(x, (n_muscles,) + lead), dtype=float).reshape(n_muscles, size)

    # compiled, one pass over the samples (exotendon._sweep_jit.seed_pass, the sweep's own rule)
    new, shortfall, t, extra, branch = _jit.seed_rows(
        flat(base), np.ascontiguousarray(np.broadcast_to(m_j, lead), dtype=float).reshape(size),
        flat(low), flat(high), fi, ei, UNMET)
    return SeedSplit(moments=new.reshape((n_muscles,) + lead), shortfall=shortfall.reshape(lead),
                     flexor_demand=t.reshape(lead), extensor_extra=extra.reshape(lead), branch=branch.reshape(lead))


# ============================================================================ MDC


def mdc(muscle_moments: np.ndarray) -> np.ndarray:
    """Muscle moment distribution coefficient MDC_i = |M_i| / Σ_k |M_k| (docs/sweep.md).

    Defined as 0 for every muscle at samples where all muscle moments are 0 (no muscle
    moment to distribute), so Σ_i MDC_i is 1 where any muscle acts and 0 elsewhere.

    Parameters
    ----------
    muscle_moments : array_like (..., M)
        Hip moments of the muscles [N·m], muscles on the last axis.

    Returns
    -------
    numpy.ndarray (..., M)
        MDC (dimensionless, in [0, 1]).

    Examples
    --------
    >>> mdc(np.array([[30.0, 10.0, -5.0, -5.0], [0.0, 0.0, 0.0, 0.0]]))
    array([[0.6, 0.2, 0.1, 0.1],
           [0. , 0. , 0. , 0. ]])
    """
    m = np.abs(muscle_array(muscle_moments, "muscle_moments", None))
    total = m.sum(axis=-1, keepdims=True)
    return np.where(total > 0.0, m / np.where(total > 0.0, total, 1.0), 0.0)


def mdc_window_mean(
    mdc_values: np.ndarray, phase: np.ndarray, *, window: tuple[float, float] = MDC_WINDOW
) -> np.ndarray:
    """Mean MDC over a gait-cycle window (default 35–65 % GC, :data:`MDC_WINDOW`).

    Parameters
    ----------
    mdc_values : array_like (..., N, M)
        MDC per sample (from :func:`mdc`), samples on the second-to-last axis, muscles last.
    phase : array_like (N,)
        Gait-cycle phase of the samples, fraction of the cycle in [0, 1).
    window : (float, float)
        Inclusive phase window (fractions), default (0.35, 0.65).

    Returns
    -------
    numpy.ndarray (..., M)
        Arithmetic mean of MDC over the samples with window[0] ≤ phase ≤ window[1].

    Examples
    --------
    >>> phase = np.arange(100) / 100
    >>> values = mdc(np.tile([3.0, 1.0, 0.0, 0.0], (100, 1)))
    >>> mdc_window_mean(values, phase)
    array([0.75, 0.25, 0.  , 0.  ])
    """
    values = muscle_array(mdc_values, "mdc_values", None)
    ph = _array(phase, "phase")
    if values.ndim < 2 or ph.ndim != 1 or ph.shape[0] != values.shape[-2]:
        raise ParameterError(
            f"mdc_values {values.shape} and phase {ph.shape}; expected (..., N, M) and (N,)"
        )
    lo, hi = window
    if not (0.0 <= lo <= hi <= 1.0):
        raise ParameterError(f"window = {window!r}; expected 0 <= start <= end <= 1 (cycle fractions)")
    inside = (ph >= lo) & (ph <= hi)
    if not inside.any():
        raise ParameterError(f"no sample of phase lies in window {window!r}; expected at least one")
    return values[..., inside, :].mean(axis=-2)
