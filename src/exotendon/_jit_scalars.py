"""Scalar helpers shared by the compiled (numba) fiber-state passes of the stiffness sweep
(:mod:`exotendon._fiber_jit`, :mod:`exotendon._seed_jit`, :mod:`exotendon._so_linear`): each
gives the same bits as the NumPy expression it stands for, so the compiled passes reproduce
their NumPy references exactly (issue 13).

Examples
--------
>>> slack(-2.0), slack(3.0), hypot_exact(-0.3, 0.0), hypot_exact(3.0, 4.0)
(0.0, 3.0, 0.3, 5.0)
>>> fiber_at(0.03, 0.001, 0.04), fiber_at(-0.01, 0.001, 0.0)
((0.03, 0.05), (0.001, 0.001))
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["slack", "hypot_exact", "fiber_at"]

_J = dict(cache=True, error_model="numpy", nogil=True)


@njit(inline="always", **_J)
def slack(x):
    """``np.maximum(x, 0.0)``: a tendon cannot push (F ≤ 0 is the slack length; NaN stays NaN,
    −0 → +0)."""
    return x if x > 0.0 or x != x else 0.0


@njit(inline="always", **_J)
def hypot_exact(x, h):
    """``np.hypot(x, h)`` (the same bits): |x| exactly where h = 0 (no pennation)."""
    return abs(x) if h == 0.0 else math.hypot(x, h)


@njit(inline="always", **_J)
def fiber_at(x, x_min, height):
    """The fiber's projection along the tendon ``x`` [m] (L_MT − L_T) clamped at ``x_min``
    (``MIN_FIBER_PROJECTION`` l0; NaN stays NaN) and the fiber length sqrt(x² + h²) at pennation
    height ``height`` [m]: ``(x, L_M)``, as :func:`exotendon.muscle.inverse_dynamics` computes
    them (the same bits)."""
    if x < x_min:
        x = x_min
    return x, hypot_exact(x, height)
