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

from ._qp_jit import activation as qp_activation
from ._qp_jit import qp_row, scratch

__all__ = ["consistency_check", "relax_and_solve"]

#: Seed rule: a baseline activation within this distance of [0, 1] counts as inside, as a
#: fraction of the muscle's a = 0 … 1 moment range. Equal to the calibration's
#: ACTIVATION_TOLERANCE (its step-I activations are in [0, 1] to that tolerance;
#: tests/unit/test_stiffness_sweep.py checks they agree): without it a baseline at a = −6e-7
#: was clipped to a = 0 and the 6e-6 N·m counted as a shortfall at every J > 0, even where
#: the spring gives no moment (docs/sweep.md, "Mode seed").
BASELINE_SLACK = 1e-6


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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
    w, iw = scratch(m)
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
        ok, short, _, _, _, _, _ = qp_row(coef_a, coef_p, arm_rows, knee_rows, row, s, target[row], knee_target[s],
                                          knee, tolerance, lower, upper, w, iw)
        for i in range(m):
            a_i = qp_activation(w, i)
            activation[row, i] = a_i
            force[row, i] = coef_a[row, i] * a_i + coef_p[row, i]
        feasible[row] = ok
        shortfall[row] = short


# ---------------------------------------------------------------------------------------------
# the bounded seed rule (redistribution.bounded_seed), one sample at a time
# ---------------------------------------------------------------------------------------------
#: Seed branch codes, equal to exotendon.redistribution's SEED_* (this module is below it).
FLEXORS_ABSORB = 0
EXTENSORS_RESIST = 1
NO_FLEXOR_DEMAND = 2


# rows of the seed rule's scratch ``ws`` (14, M) (no array views in the per-sample loop): the
# inputs (baseline, moment at a = 0, at a = 1), then the working rows and the result
_LO, _HI, _AF, _NEWF, _W1, _W2, _ROOM, _GIVEN, _MORE, _OPEN, _COL = range(3, 14)


@njit(cache=True, error_model="numpy", inline="always")
def _water_fill(ws, amount, w_row, room_row, given_row, g, rounds, unmet):
    """Share ``amount`` ≥ 0 among ``g`` muscles in proportion to the weights ``ws[w_row]`` ≥ 0,
    each capped at its room ``ws[room_row]``; a capped muscle's excess goes to the others in
    their proportions (at most ``rounds`` rounds). Writes the shares into ``ws[given_row]``; the
    arithmetic of the NumPy water-filling it replaces, on one sample. Returns Σ shares."""
    for k in range(g):
        ws[given_row, k] = 0.0
    left = 0.0 if amount <= unmet else amount
    if not left > 0.0:
        return 0.0
    for k in range(g):
        ws[_OPEN, k] = 1.0 if (ws[w_row, k] > 0.0 and ws[room_row, k] > 0.0) else 0.0
    for _ in range(rounds):
        w_sum = 0.0
        for k in range(g):
            w_sum += ws[w_row, k] if ws[_OPEN, k] > 0.0 else 0.0
        scale = left / w_sum if w_sum > 0.0 else 0.0
        step_sum = 0.0
        for k in range(g):
            wk = ws[w_row, k] if ws[_OPEN, k] > 0.0 else 0.0
            step = min(wk * scale, ws[room_row, k] - ws[given_row, k])
            ws[given_row, k] += step
            step_sum += step
        left = left - step_sum
        if left <= unmet * (1.0 + amount):
            left = 0.0
        any_open = False
        for k in range(g):
            if ws[_OPEN, k] > 0.0 and not ws[given_row, k] < ws[room_row, k]:
                ws[_OPEN, k] = 0.0
            any_open = any_open or ws[_OPEN, k] > 0.0
        if not (left > 0.0 and any_open):
            break
    total = 0.0
    for k in range(g):
        total += ws[given_row, k]
    return total


@njit(cache=True, error_model="numpy")
def seed_sample(m_j, fi, ei, unmet, ws):
    """The bounded seed rule (``redistribution.bounded_seed``) at one sample, on the scratch
    ``ws`` (14, M): its rows 0, 1, 2 hold on entry the baseline, the moment at a = 0 and at
    a = 1 of each muscle [N·m]; ``m_j`` is the spring moment, ``fi`` / ``ei`` the flexor and
    extensor indices. On return row :data:`_COL` holds the new moments. Returns (shortfall,
    flexor demand T, extensor extra, branch)."""
    n_m = fi.size + ei.size
    nf, ne = fi.size, ei.size
    # rows 0..2 are the inputs (base, q, h); keep them and work on the others
    for i in range(n_m):
        b, q, h = ws[0, i], ws[1, i], ws[2, i]
        lo, hi = min(q, h), max(q, h)
        ws[_LO, i] = lo
        ws[_HI, i] = hi
        c = min(max(b, lo), hi)
        # a baseline outside its range by round-off only, or by less than the calibration's
        # activation tolerance (BASELINE_SLACK of the a = 0 … 1 range), is inside
        d = abs(c - b)
        ws[_COL, i] = b if (d <= unmet * (1.0 + abs(b)) or d <= BASELINE_SLACK * (hi - lo)) else c
    pos = max(m_j, 0.0)
    neg = max(-m_j, 0.0)
    t = 0.0
    for k in range(nf):
        i = fi[k]
        ws[_AF, k] = max(ws[_COL, i] - ws[1, i], 0.0)
        t += ws[_AF, k]
    absorbed = min(pos, t)
    fraction = absorbed / t if t > 0.0 else 0.0
    for k in range(nf):
        ws[_NEWF, k] = ws[_COL, fi[k]] - ws[_AF, k] * fraction
    rest = pos - absorbed
    active_sum = 0.0
    for k in range(ne):
        i = ei[k]
        ws[_W1, k] = max(ws[1, i] - ws[_COL, i], 0.0)  # active extension
        ws[_W2, k] = max(ws[1, i] - ws[2, i], 0.0)  # capacity
        ws[_ROOM, k] = max(ws[_COL, i] - ws[_LO, i], 0.0)
        active_sum += ws[_W1, k]
    extra = _water_fill(ws, rest, _W1 if active_sum > 0.0 else _W2, _ROOM, _GIVEN, ne, n_m, unmet)
    # what the active extensors cannot take goes to any extensor with room, by capacity
    for k in range(ne):
        ws[_ROOM, k] = ws[_ROOM, k] - ws[_GIVEN, k]
    _water_fill(ws, max(rest - extra, 0.0), _W2, _ROOM, _MORE, ne, n_m, unmet)
    extra = 0.0
    clipped = 0.0
    for i in range(n_m):
        clipped += ws[0, i] - ws[_COL, i]
    for k in range(ne):
        taken = ws[_GIVEN, k] + ws[_MORE, k]
        extra += taken
        ws[_COL, ei[k]] = ws[_COL, ei[k]] - taken
    added_sum = 0.0
    if neg > 0.0:  # a negative spring moment: the flexors add flexion up to a = 1
        for k in range(nf):
            i = fi[k]
            ws[_W2, k] = max(ws[2, i] - ws[1, i], 0.0)  # capacity
            ws[_ROOM, k] = max(ws[_HI, i] - ws[_NEWF, k], 0.0)
        s1 = _water_fill(ws, neg, _AF if t > 0.0 else _W2, _ROOM, _GIVEN, nf, n_m, unmet)
        for k in range(nf):
            ws[_ROOM, k] = ws[_ROOM, k] - ws[_GIVEN, k]
        _water_fill(ws, max(neg - s1, 0.0), _W2, _ROOM, _MORE, nf, n_m, unmet)
        for k in range(nf):
            added = ws[_GIVEN, k] + ws[_MORE, k]
            added_sum += added
            ws[_NEWF, k] += added
    for k in range(nf):
        ws[_COL, fi[k]] = ws[_NEWF, k]
    unmet_ext = rest - extra
    if unmet_ext <= unmet * (1.0 + rest):
        unmet_ext = 0.0
    unmet_flex = neg - added_sum
    if unmet_flex <= unmet * (1.0 + neg):
        unmet_flex = 0.0
    shortfall = clipped - unmet_ext + unmet_flex
    if t <= 0.0:
        branch = NO_FLEXOR_DEMAND
    elif pos <= t:
        branch = FLEXORS_ABSORB
    else:
        branch = EXTENSORS_RESIST
    return shortfall, t, extra, branch


@njit(cache=True, error_model="numpy")
def seed_rows(base, m_j, low, high, fi, ei, unmet):
    """:func:`seed_sample` of every sample of MUSCLES-FIRST 2-D arrays ``base``, ``low``,
    ``high`` (M, S) and ``m_j`` (S,): (new (M, S), shortfall, flexor demand, extra, branch)."""
    n_m, s = base.shape
    new = np.empty((n_m, s))
    out = np.empty((3, s))
    branch = np.empty(s, dtype=np.int8)
    ws = np.empty((14, n_m))
    for r in range(s):
        for i in range(n_m):
            ws[0, i] = base[i, r]
            ws[1, i] = low[i, r]
            ws[2, i] = high[i, r]
        out[0, r], out[1, r], out[2, r], branch[r] = seed_sample(m_j[r], fi, ei, unmet, ws)
        for i in range(n_m):
            new[i, r] = ws[_COL, i]
    return new, out[0], out[1], out[2], branch


@njit(cache=True, error_model="numpy")
def seed_step(rows, m_j, base_moment, base_force, arm, floor_moment, high, fi, ei, unmet,
              force, moment, shortfall, branch, change, dirty):
    """One seed iteration of the stiffness rows ``rows``: the bounded rule (:func:`seed_sample`)
    at every cycle sample n with the baseline ``base_moment`` (M, N), the a = 0 moments
    ``floor_moment`` (M, N) and the a = 1 moments ``arm`` × ``high`` (K, M, N) [N·m], then the
    MTU forces F = F_base + (M_new − M_base) / arm (so that J = 0 is exact). Writes ``force``,
    ``moment`` (K, M, N), ``shortfall``, ``branch`` (K, N) and ``change`` (K,) = max |ΔF| [N]
    of the row, in place. Only the samples ``dirty`` (K, N) are recomputed (and marked clean): the
    rule at a sample depends on nothing else that changes between iterations (its a = 1 moments),
    so every other sample's result, and its force change (0, or NaN for a NaN force), is what it
    was."""
    n_m, n = base_moment.shape
    ws = np.empty((14, n_m))
    for r in rows:
        worst = 0.0
        for s in range(n):
            if not dirty[r, s]:
                for i in range(n_m):
                    if force[r, i, s] != force[r, i, s]:
                        worst = np.nan
                continue
            dirty[r, s] = False
            for i in range(n_m):
                ws[0, i] = base_moment[i, s]
                ws[1, i] = floor_moment[i, s]
                ws[2, i] = arm[i, s] * high[r, i, s]
            shortfall[r, s], _, _, branch[r, s] = seed_sample(m_j[r, s], fi, ei, unmet, ws)
            for i in range(n_m):
                moment[r, i, s] = ws[_COL, i]
                f = base_force[i, s] + (ws[_COL, i] - base_moment[i, s]) / arm[i, s]
                e = abs(f - force[r, i, s])
                if e > worst or e != e:
                    worst = e
                force[r, i, s] = f
        change[r] = worst
