"""Compiled (numba) steps of the static-optimization fixed point of the stiffness sweep (issue 13).

:func:`exotendon._sweep_kernel.static_optimization_kernel` iterates, over the rows (stiffness ×
cycle sample) not yet consistent or stalled: linearize the compliant tendon at the current
forces (NumPy, the curve set's own functions), then the two steps here, each one compiled pass
over those rows — :func:`consistency_check` (residual, best-so-far, stall bookkeeping) and
:func:`relax_and_solve` (under-relaxed linearization, pinned muscles held, the QP of the row
by :func:`exotendon._qp_jit.qp_row`, the new forces written in place). Rows are independent;
the arithmetic is that of the NumPy passes they replace, in the same order.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._qp_jit import qp_row

__all__ = ["consistency_check", "relax_and_solve"]


@njit(cache=True)
def consistency_check(rows, force, activation, active, passive, residual, best, last_gain, pinned,
                      iteration, tolerance, stall_fraction, stall_window):
    """Residual max_i |F_i − (A_i a_i + P_i)| [N] of each of ``rows`` at its new linearization
    ``active``, ``passive`` (len(rows), M), written into ``residual``; a row improves when the
    residual falls below (1 − ``stall_fraction``) × its best so far (``best``, ``last_gain``
    updated) and is stalled after ``stall_window`` iterations without improving. Returns
    (residual of the rows, stalled, stalled with residual > tolerance and not yet pinned)."""
    n, m = active.shape
    r_out = np.empty(n)
    stalled = np.empty(n, dtype=np.bool_)
    pin_now = np.empty(n, dtype=np.bool_)
    for j in range(n):
        row = rows[j]
        r = abs(force[row, 0] - (active[j, 0] * activation[row, 0] + passive[j, 0]))
        for i in range(1, m):
            e = abs(force[row, i] - (active[j, i] * activation[row, i] + passive[j, i]))
            if e > r or e != e:  # NaN propagates, as np.max does
                r = e
        r_out[j] = r
        residual[row] = r
        if r < best[row] * (1.0 - stall_fraction):
            best[row] = r
            last_gain[row] = iteration
        stalled[j] = iteration - last_gain[row] >= stall_window
        pin_now[j] = stalled[j] and r > tolerance and not pinned[row]
    return r_out, stalled, pin_now


@njit(cache=True)
def relax_and_solve(rows, keep, active, passive, relaxation, coef_a, coef_p, pinned, pin_a, pin_p, sample,
                    arm_rows, target, lower, upper, knee_rows, knee_target, knee, tolerance,
                    force, activation, feasible, shortfall):
    """For each ``rows[j]`` with ``keep[j]``: with ``relaxation`` ω > 0, move its linearization
    ``coef_a``, ``coef_p`` (S, M) by ω towards ``active[j]``, ``passive[j]`` (ω = 0: keep it),
    hold the pinned muscles' (finite ``pin_a``, ``pin_p``), solve its QP (hip, and knee with
    ``knee``; arms of cycle sample ``sample[row]``; ``tolerance`` [N·m]) and write ``force``
    (= A a + P), ``activation``, ``feasible`` and ``shortfall`` of the row in place."""
    n = rows.size
    m = coef_a.shape[1]
    a = np.empty(m)
    lam = np.empty(2)
    w = np.empty((16, 2 * m))
    iw = np.empty((4, m), dtype=np.int64)
    for j in range(n):
        if not keep[j]:
            continue
        row = rows[j]
        if relaxation > 0.0:
            for i in range(m):
                coef_a[row, i] += relaxation * (active[j, i] - coef_a[row, i])
                coef_p[row, i] += relaxation * (passive[j, i] - coef_p[row, i])
        if pinned[row]:
            for i in range(m):
                if np.isfinite(pin_a[row, i]):
                    coef_a[row, i] = pin_a[row, i]
                if np.isfinite(pin_p[row, i]):
                    coef_p[row, i] = pin_p[row, i]
        s = sample[row]
        ok, short, _, _, _ = qp_row(coef_a[row], coef_p[row], arm_rows[s], target[row], lower[row], upper[row],
                                    knee_rows[s], knee_target[s], knee, tolerance, a, lam, w, iw)
        for i in range(m):
            activation[row, i] = a[i]
            force[row, i] = coef_a[row, i] * a[i] + coef_p[row, i]
        feasible[row] = ok
        shortfall[row] = short
