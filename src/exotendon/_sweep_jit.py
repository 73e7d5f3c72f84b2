"""Compiled (numba) seed rule of the stiffness sweep (issue 13): :func:`seed_pass`, the bounded
seed rule (``redistribution.bounded_seed``, docs/sweep.md "Mode seed") and the force update of
each sample in one compiled pass over the rows, used by the seed iteration
(:mod:`exotendon._seed_iteration`) and, through :func:`seed_rows`, by
:func:`exotendon.redistribution.bounded_seed`. The static optimization's compiled fixed point is
:mod:`exotendon._so_jit`'s.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["BASELINE_SLACK", "seed_pass", "seed_rows"]

#: Seed rule: a baseline activation within this distance of [0, 1] counts as inside, as a
#: fraction of the muscle's a = 0 … 1 moment range. Equal to the calibration's
#: ACTIVATION_TOLERANCE (its step-I activations are in [0, 1] to that tolerance;
#: tests/unit/test_stiffness_sweep.py checks they agree): without it a baseline at a = −6e-7
#: was clipped to a = 0 and the 6e-6 N·m counted as a shortfall at every J > 0, even where
#: the spring gives no moment (docs/sweep.md, "Mode seed").
BASELINE_SLACK = 1e-6


# ---------------------------------------------------------------------------------------------
# the bounded seed rule (redistribution.bounded_seed), one sample at a time
# ---------------------------------------------------------------------------------------------
#: Seed branch codes, equal to exotendon.redistribution's SEED_* (this module is below it).
FLEXORS_ABSORB = 0
EXTENSORS_RESIST = 1
NO_FLEXOR_DEMAND = 2


# rows of the seed rule's scratch ``ws`` (14, M): the inputs (baseline, moment at a = 0, at
# a = 1), then the working rows and the result
_LO, _HI, _AF, _NEWF, _W1, _W2, _ROOM, _GIVEN, _MORE, _OPEN, _COL = range(3, 14)


#: The muscle set whose rule gets its own compiled copy of :func:`seed_pass`, with the counts
#: (muscles, flexors) as constants: its loops over muscles fully unrolled, the same arithmetic in
#: the same order (the default set: 2 flexors, 2 extensors; the rule took 25–30 % less time). The
#: two copies are separate compiled functions, each compiled (or loaded) on its first use: the
#: unrolled one passes the counts as constants (``Literal[int]``, on purpose) to :func:`_seed_rule`.
UNROLLED_MUSCLES, UNROLLED_FLEXORS = 4, 2
UNROLLED_EXTENSORS = UNROLLED_MUSCLES - UNROLLED_FLEXORS


def seed_pass(rows, dirty, m_j, base, low, arm, high, fi, ei, unmet, moment, shortfall, branch, demand, extra,
              base_force, fmax, force, first, change, nans, moved_list, normalized, moved, cert, given):
    """The bounded seed rule (``redistribution.bounded_seed``) at the samples ``dirty`` (K, N) of the
    stiffness rows ``rows`` (and marks them clean): spring moment ``m_j`` (K, N), baseline ``base``
    and moment at a = 0 ``low`` (M, N), at a = 1 ``arm`` (M, N) × ``high`` (K, M, N) [N·m];
    ``fi`` / ``ei`` the flexor and extensor indices. Writes the new moments into ``moment``
    (K, M, N), ``shortfall`` and ``branch`` (K, N), and when ``demand`` is (K, N) (not empty) the
    flexor demand T and the extensor extra into ``demand``, ``extra``.

    When ``force`` is (K, M, N) (not empty; the sweep's seed iteration), also the MTU forces
    F = ``base_force`` + (M_new − M_base) / arm (so that J = 0 is exact; ``first``: the previous
    forces are ``base_force``), each row's ``change`` = max |ΔF| [N] over its samples (updated;
    NaN where ``nans`` (K,), which counts the NaN forces, is > 0), and each cell whose force moved
    (NaN never equals) appended to ``moved_list`` (4, ·: flat index, muscle, sample, row) from
    ``moved``, with F / F_max (``fmax``) into ``normalized``. Returns the new number of moved cells.

    When ``cert`` (K, N) is not empty, a sample whose result provably does not depend on its
    a = 1 moments within limits is marked there, with the extensors' shares ``given`` (K, E, N)
    (−1: none): M_J ≥ 0, every baseline strictly inside its range (so not clipped), the extensors'
    fill a no-op or a single round by active extension that capped nobody, and the second fill a
    no-op. Such a sample is not recomputed while its baselines stay strictly inside the new ranges
    and each share stays below its extensor's new room: the rule would give the same bits (it reads
    the a = 1 moments only through the clip, the rooms and the capacities, which then do not
    change its arithmetic).

    One sample at a time on the named rows of one scratch array, all in this one function: the
    water-filling (a muscle group's share of an amount in proportion to weights, each capped at its
    room, the excess of a capped muscle going to the others; at most M rounds) is the loop over
    the rule's four fills (extensors by active extension or capacity, then by capacity; flexors
    likewise for a negative spring moment). A call per sample, or per fill, cost 20–30 % more in
    the reference counting of the arrays passed."""
    unrolled = base.shape[0] == UNROLLED_MUSCLES and fi.size == UNROLLED_FLEXORS
    return (_seed_pass_unrolled if unrolled else _seed_pass_any)(
        rows, dirty, m_j, base, low, arm, high, fi, ei, unmet, moment, shortfall, branch, demand, extra, base_force,
        fmax, force, first, change, nans, moved_list, normalized, moved, cert, given)


@njit(cache=True, error_model="numpy", nogil=True)
def _seed_pass_unrolled(rows, dirty, m_j, base, low, arm, high, fi, ei, unmet, moment, shortfall, branch, demand,
                        extra, base_force, fmax, force, first, change, nans, moved_list, normalized, moved, cert, given):
    """:func:`seed_pass` for :data:`UNROLLED_MUSCLES` muscles of which :data:`UNROLLED_FLEXORS` flexors."""
    args = (rows, dirty, m_j, base, low, arm, high, fi, ei, unmet, moment, shortfall, branch, demand, extra,
            base_force, fmax, force, first, change, nans, moved_list, normalized, moved, cert, given)
    return _seed_rule(args, UNROLLED_MUSCLES, UNROLLED_FLEXORS, UNROLLED_EXTENSORS)


@njit(cache=True, error_model="numpy", nogil=True)
def _seed_pass_any(rows, dirty, m_j, base, low, arm, high, fi, ei, unmet, moment, shortfall, branch, demand, extra,
                   base_force, fmax, force, first, change, nans, moved_list, normalized, moved, cert, given):
    """:func:`seed_pass` for any muscle set."""
    args = (rows, dirty, m_j, base, low, arm, high, fi, ei, unmet, moment, shortfall, branch, demand, extra,
            base_force, fmax, force, first, change, nans, moved_list, normalized, moved, cert, given)
    return _seed_rule(args, base.shape[0], fi.size, ei.size)


@njit(cache=True, error_model="numpy", nogil=True)
def _seed_rule(args, n_m, nf, ne):
    """:func:`seed_pass` with ``n_m`` muscles, ``nf`` flexors and ``ne`` extensors (compiled for
    the constants of :func:`_seed_pass_unrolled`, and for any counts). Called, not inlined: numba's
    inlining of this body took 3.5 of the 4.2 CPU-s of compiling the unrolled rule, for the same
    bits and no measurable difference in speed."""
    (rows, dirty, m_j, base, low, arm, high, fi, ei, unmet, moment, shortfall, branch, demand, extra,
     base_force, fmax, force, first, change, nans, moved_list, normalized, moved, cert, given) = args
    n = base.shape[1]
    keep = demand.shape[0] > 0
    sweep = force.shape[0] > 0
    certify = cert.shape[0] > 0
    ws = np.empty((14, n_m))
    for r in rows:
        for s in range(n):
            if not dirty[r, s]:
                continue
            dirty[r, s] = False
            if certify and cert[r, s]:  # the last result still holds?
                same = True
                for i in range(n_m):
                    b, q, h = base[i, s], low[i, s], arm[i, s] * high[r, i, s]
                    if not min(q, h) < b < max(q, h):
                        same = False
                        break
                if same:
                    for k in range(ne):
                        g = given[r, k, s]
                        if g >= 0.0:
                            i = ei[k]
                            q, h = low[i, s], arm[i, s] * high[r, i, s]
                            if not g < max(base[i, s] - min(q, h), 0.0):
                                same = False
                                break
                if same:
                    continue
            mj = m_j[r, s]
            inside = True
            # the baseline clipped into its range; a baseline outside it by round-off only, or
            # by less than the calibration's activation tolerance (BASELINE_SLACK of the
            # a = 0 ... 1 range), is inside
            for i in range(n_m):
                b, q, h = base[i, s], low[i, s], arm[i, s] * high[r, i, s]
                ws[0, i] = b
                ws[1, i] = q
                ws[2, i] = h
                lo, hi = min(q, h), max(q, h)
                ws[_LO, i] = lo
                ws[_HI, i] = hi
                inside = inside and lo < b < hi
                c = min(max(b, lo), hi)
                d = abs(c - b)
                ws[_COL, i] = b if (d <= unmet * (1.0 + abs(b)) or d <= BASELINE_SLACK * (hi - lo)) else c
            pos = max(mj, 0.0)
            neg = max(-mj, 0.0)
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
            extra_s = 0.0
            s1 = 0.0
            clipped = 0.0
            fills = 4 if neg > 0.0 else 2
            certified = inside and fills == 2
            for stage in range(fills):
                if stage == 0:  # the rest to the active extensors (by capacity if none is active)
                    amount, w_row, given_row, g = rest, (_W1 if active_sum > 0.0 else _W2), _GIVEN, ne
                elif stage == 1:  # what they cannot take to any extensor with room, by capacity
                    for k in range(ne):
                        ws[_ROOM, k] = ws[_ROOM, k] - ws[_GIVEN, k]
                    amount, w_row, given_row, g = max(rest - extra_s, 0.0), _W2, _MORE, ne
                elif stage == 2:  # a negative spring moment: the flexors add flexion up to a = 1
                    for i in range(n_m):
                        clipped += ws[0, i] - ws[_COL, i]
                    extra_s = 0.0
                    for k in range(ne):
                        taken = ws[_GIVEN, k] + ws[_MORE, k]
                        extra_s += taken
                        ws[_COL, ei[k]] = ws[_COL, ei[k]] - taken
                    for k in range(nf):
                        i = fi[k]
                        ws[_W2, k] = max(ws[2, i] - ws[1, i], 0.0)  # capacity
                        ws[_ROOM, k] = max(ws[_HI, i] - ws[_NEWF, k], 0.0)
                    amount, w_row, given_row, g = neg, (_AF if t > 0.0 else _W2), _GIVEN, nf
                else:
                    for k in range(nf):
                        ws[_ROOM, k] = ws[_ROOM, k] - ws[_GIVEN, k]
                    amount, w_row, given_row, g = max(neg - s1, 0.0), _W2, _MORE, nf
                # the water-filling of ``amount`` among the g muscles: weights ws[w_row], room
                # ws[_ROOM], shares into ws[given_row]
                for k in range(g):
                    ws[given_row, k] = 0.0
                total = 0.0
                left = 0.0 if amount <= unmet else amount
                noop = not left > 0.0
                n_rounds = 0
                if left > 0.0:
                    for k in range(g):
                        ws[_OPEN, k] = 1.0 if (ws[w_row, k] > 0.0 and ws[_ROOM, k] > 0.0) else 0.0
                    for _ in range(n_m):
                        n_rounds += 1
                        w_sum = 0.0
                        for k in range(g):
                            w_sum += ws[w_row, k] if ws[_OPEN, k] > 0.0 else 0.0
                        scale = left / w_sum if w_sum > 0.0 else 0.0
                        step_sum = 0.0
                        for k in range(g):
                            wk = ws[w_row, k] if ws[_OPEN, k] > 0.0 else 0.0
                            step = min(wk * scale, ws[_ROOM, k] - ws[given_row, k])
                            ws[given_row, k] += step
                            step_sum += step
                        left = left - step_sum
                        if left <= unmet * (1.0 + amount):
                            left = 0.0
                        any_open = False
                        for k in range(g):
                            if ws[_OPEN, k] > 0.0 and not ws[given_row, k] < ws[_ROOM, k]:
                                ws[_OPEN, k] = 0.0
                            any_open = any_open or ws[_OPEN, k] > 0.0
                        if not (left > 0.0 and any_open):
                            break
                    for k in range(g):
                        total += ws[given_row, k]
                if stage == 0:
                    extra_s = total
                    if certify:
                        one = noop or (w_row == _W1 and n_rounds == 1 and left == 0.0)
                        for k in range(ne):
                            given[r, k, s] = -1.0
                            if not noop and ws[_W1, k] > 0.0:
                                one = one and ws[_OPEN, k] > 0.0  # open, and not capped
                                given[r, k, s] = ws[_GIVEN, k]
                        certified = certified and one
                elif stage == 1:
                    certified = certified and noop
                elif stage == 2:
                    s1 = total
            added_sum = 0.0
            if fills == 2:
                for i in range(n_m):
                    clipped += ws[0, i] - ws[_COL, i]
                extra_s = 0.0
                for k in range(ne):
                    taken = ws[_GIVEN, k] + ws[_MORE, k]
                    extra_s += taken
                    ws[_COL, ei[k]] = ws[_COL, ei[k]] - taken
            else:
                for k in range(nf):
                    added = ws[_GIVEN, k] + ws[_MORE, k]
                    added_sum += added
                    ws[_NEWF, k] += added
            for k in range(nf):
                ws[_COL, fi[k]] = ws[_NEWF, k]
            unmet_ext = rest - extra_s
            if unmet_ext <= unmet * (1.0 + rest):
                unmet_ext = 0.0
            unmet_flex = neg - added_sum
            if unmet_flex <= unmet * (1.0 + neg):
                unmet_flex = 0.0
            shortfall[r, s] = clipped - unmet_ext + unmet_flex
            if t <= 0.0:
                branch[r, s] = NO_FLEXOR_DEMAND
            elif pos <= t:
                branch[r, s] = FLEXORS_ABSORB
            else:
                branch[r, s] = EXTENSORS_RESIST
            if keep:
                demand[r, s] = t
                extra[r, s] = extra_s
            if certify:
                cert[r, s] = certified
            for i in range(n_m):
                moment[r, i, s] = ws[_COL, i]
            if not sweep:
                continue
            worst = change[r]
            for i in range(n_m):
                old = base_force[i, s] if first else force[r, i, s]
                f = base_force[i, s] + (ws[_COL, i] - base[i, s]) / arm[i, s]
                e = abs(f - old)
                if e > worst or e != e:
                    worst = e
                if f != f:
                    nans[r] += 1
                if old != old and not first:
                    nans[r] -= 1
                force[r, i, s] = f
                if not f == old:
                    moved_list[0, moved] = (r * n_m + i) * n + s
                    moved_list[1, moved] = i
                    moved_list[2, moved] = s
                    moved_list[3, moved] = r
                    x = f / fmax[i]
                    normalized[moved] = x if x > 0.0 or x != x else 0.0  # np.maximum(x, 0): −0 → +0
                    moved += 1
            change[r] = worst
    if sweep:
        for r in rows:
            if nans[r] > 0:
                change[r] = np.nan
    return moved


def seed_rows(base: np.ndarray, m_j: np.ndarray, low: np.ndarray, high: np.ndarray, fi: np.ndarray,
              ei: np.ndarray, unmet: float) -> tuple[np.ndarray, ...]:
    """:func:`seed_pass` at every sample of MUSCLES-FIRST 2-D arrays ``base``, ``low``, ``high``
    (M, S) and ``m_j`` (S,): (new (M, S), shortfall, flexor demand, extra, branch).

    Examples
    --------
    >>> new, shortfall, t, extra, branch = seed_rows(
    ...     np.array([[30.0], [10.0], [-5.0], [-15.0]]), np.array([90.0]),
    ...     np.array([[5.0], [2.0], [0.0], [0.0]]), np.array([[60.0], [40.0], [-20.0], [-30.0]]),
    ...     np.array([0, 1]), np.array([2, 3]), 1e-12)
    >>> new[:, 0].tolist(), shortfall.tolist(), t.tolist(), extra.tolist(), branch.tolist()
    ([5.0, 2.0, -20.0, -30.0], [-27.0], [33.0], [30.0], [1])
    """
    n_m, s = base.shape
    c = lambda x: np.array(x, dtype=float, order="C")  # noqa: E731  (writable copies: one compiled signature)
    new = np.empty((1, n_m, s))
    out = np.empty((3, 1, s))
    branch = np.empty((1, s), dtype=np.int8)
    none = np.empty((0, 0, 0))
    # unused here; a column slice, as the sweep's (_seed_iteration.cell_lists): the same layout ('A'), one signature
    moved_list = np.empty((4, 2), dtype=np.int32)[:, :1]
    seed_pass(np.zeros(1, dtype=np.int64), np.ones((1, s), dtype=np.bool_), c(m_j).reshape(1, s), c(base), c(low),
              np.ones((n_m, s)), c(high).reshape(1, n_m, s), np.array(fi, dtype=np.int64),
              np.array(ei, dtype=np.int64), float(unmet), new, out[0], branch, out[1], out[2], c(base), np.ones(n_m),
              none, False, np.zeros(1), np.zeros(1, dtype=np.int64), moved_list, np.empty(0), 0,
              np.empty((0, 0), dtype=np.bool_), none)
    return new[0], out[0, 0], out[1, 0], out[2, 0], branch[0]
