"""The fused step of the static optimization's compliant-tendon fixed point, compiled (issue 13).

:func:`exotendon._sweep_kernel.static_optimization_kernel` iterates in blocks of rows (stiffness
× cycle sample). Per block, once :meth:`exotendon._so_linear.SampleLinearization.block` has
evaluated the linearization's coefficients A = max(F_max f_L f_V cos α, 0), P = F_max f_PE cos α
at the rows' current forces, :func:`step_block` does the rest of the iteration for each row in
one compiled pass, with no (S, M) temporaries: the consistency residual max_i |F_i − (A_i a_i +
P_i)| and the stall bookkeeping, then, for each row still iterating, the under-relaxed update of
its linearization (the pinned muscles held) and its QP. The arithmetic is that of the passes it
replaced (the former ``_sweep_jit.consistency_check`` and ``relax_and_solve``), in their order; the iterates
are the same. The QP is started from the row's previous solution (its multipliers λ), which is
exact, not an approximation:

* hip only (:func:`hip_warm`): the breakpoint solve of :func:`exotendon._qp_jit.qp_row` picks the
  segment k of the sorted breakpoints with g(s_{k−1}) < b ≤ g(s_k) (g the computed,
  non-decreasing moment of the clipped activations). The previous λ gives the breakpoints L ≤ λ <
  U next to it; when g(L) < b ≤ g(U) they ARE s_{k−1} and s_k, and the segment's activations
  follow with the same arithmetic (the same bits) without sorting or evaluating g at every
  breakpoint;
* hip + knee, a hip target beyond the reachable hip range (:func:`hip_beyond`): the hip-priority
  projection moves it to the end of the range, a single vertex of the zonotope when no muscle's
  hip coefficient is 0, so every activation is at a bound (what ``qp_row``'s boundary solve finds
  there, to round-off);
* hip + knee, otherwise (:func:`knee_warm`): the dual Newton of ``qp_row`` started at the previous
  λ on the unprojected targets. When it converges (residual at round-off) the targets are
  reachable, so the projection is the identity, and a = clip(λ₁ c + λ₂ d) with both balances met
  is the unique minimizer of the strictly convex QP: the cold solve's answer to round-off.

Whatever these do not certify is solved by ``qp_row`` itself. The hip-only sweep is therefore
the same bit for bit; the knee-balanced one to round-off amplified by the fixed point (≤ 5e-9 N,
relative 1e-10, on the stored calibration at 1001 stiffnesses; tests/unit/test_so_kernel.py).

:func:`distinct_rows` picks the rows to solve (stiffness row 0 and every engaged sample) with their
targets and rigid-tendon coefficients; :func:`scatter` and :func:`in_bounds` copy the distinct rows
to the sweep's (K, M, N) arrays and check the final activations.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._qp_jit import NEWTON_ACCEPT, NEWTON_REGULARIZATION, activation, qp_row, scratch

__all__ = ["WARM_ITERATIONS", "hip_warm", "hip_beyond", "knee_warm", "step_block", "distinct_rows", "scatter",
           "in_bounds"]

#: Dual Newton iterations from the previous λ (hip + knee) before the cold solve takes over (a
#: numerical choice; a converged warm Newton is exact whatever the count).
WARM_ITERATIONS = 4
_J = dict(cache=True, error_model="numpy", nogil=True)
# rows of the scratch ``ws`` (_NW, 2M): coefficients, bounds, activations, breakpoints
_C, _D, _LO, _HI, _A, _BR, _NW = range(7)


@njit(inline="always", **_J)
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@njit(inline="always", **_J)
def _g(ws, m, x):
    """Σ clip(x c_i, lo_i, hi_i) c_i, as ``qp_row``'s breakpoint count evaluates it."""
    g = 0.0
    for i in range(m):
        g += _clip(x * ws[_C, i], ws[_LO, i], ws[_HI, i]) * ws[_C, i]
    return g


@njit(inline="always", **_J)  # no reference-count updates of ws per row
def hip_warm(ws, m, b, guess):
    """The hip-only QP min Σ a² s.t. Σ c a = b, lo ≤ a ≤ hi of the loaded ``ws`` from the
    multiplier ``guess`` (NaN: none). Returns (solved, λ, b'): when ``solved``, ``ws[_A]`` holds
    the activations of ``qp_row``'s solve, bit for bit (module docstring)."""
    g_min = 0.0
    g_max = 0.0
    for i in range(m):
        ci = ws[_C, i]
        if ci > 0.0:
            g_min += ci * ws[_LO, i]
            g_max += ci * ws[_HI, i]
        else:
            g_min += ci * ws[_HI, i]
            g_max += ci * ws[_LO, i]
    if b >= g_max or b <= g_min:  # the target at or beyond the range: every muscle at a bound
        upper = b >= g_max
        for i in range(m):
            ci, lo_i, hi_i = ws[_C, i], ws[_LO, i], ws[_HI, i]
            if ci == 0.0:
                ws[_A, i] = _clip(0.0, lo_i, hi_i)
            elif (ci > 0.0) == upper:
                ws[_A, i] = hi_i
            else:
                ws[_A, i] = lo_i
        return True, guess, _clip(b, g_min, g_max)
    if not (g_min < b < g_max):  # NaN
        return False, np.nan, b
    if guess != guess:
        c2 = 0.0
        for i in range(m):
            c2 += ws[_C, i] * ws[_C, i]
        guess = b / c2
    low = -np.inf
    high = np.inf
    for bound in (_LO, _HI):  # the 2M breakpoints, lower bounds first (no j % m: an integer division)
        for i in range(m):
            ci = ws[_C, i]
            v = ws[bound, i] / ci if ci != 0.0 else 0.0
            if v <= guess:
                if v > low:
                    low = v
            elif v < high:
                high = v
            elif v != v:
                return False, np.nan, b
    if not (low > -np.inf and high < np.inf):
        return False, np.nan, b
    if not (_g(ws, m, low) < b and _g(ws, m, high) >= b):
        return False, np.nan, b
    mid = 0.5 * (low + high)
    alpha = 0.0
    beta = 0.0
    for i in range(m):
        ci = ws[_C, i]
        x = mid * ci
        if x > ws[_LO, i] and x < ws[_HI, i]:
            alpha += ci * ci
        else:
            beta += ci * _clip(x, ws[_LO, i], ws[_HI, i])
    lam = (b - beta) / alpha if alpha > 0.0 else mid
    for i in range(m):
        ws[_A, i] = _clip(lam * ws[_C, i], ws[_LO, i], ws[_HI, i])
    return True, lam, b


@njit(**_J)
def hip_beyond(ws, m, b1, tolerance):
    """The hip + knee QP of the loaded ``ws`` when the hip target ``b1`` is beyond the reachable
    hip range by more than 2 ``tolerance`` and no muscle's hip coefficient is 0: the hip-priority
    projection moves it to the range's end, which is then a single vertex of the zonotope, every
    muscle at the bound that extends the hip moment that way (``ws[_A]``), whatever the knee
    target. Returns (solved, NaN, NaN): no multipliers certify an unreachable target."""
    x_lo = 0.0
    x_hi = 0.0
    for i in range(m):
        ci = ws[_C, i]
        if ci == 0.0 or ci != ci:
            return False, np.nan, np.nan
        x_lo += min(ci * ws[_LO, i], ci * ws[_HI, i])
        x_hi += max(ci * ws[_LO, i], ci * ws[_HI, i])
    upper = b1 - x_hi > 2.0 * tolerance
    if not (upper or x_lo - b1 > 2.0 * tolerance):
        return False, np.nan, np.nan
    for i in range(m):
        ws[_A, i] = ws[_HI, i] if (ws[_C, i] > 0.0) == upper else ws[_LO, i]
    return True, np.nan, np.nan


@njit(inline="always", **_J)
def _pinv2(g11, g12, g22):
    """The (pseudo-)inverse of a 2×2 Gram matrix, as ``qp_row``'s Newton forms it."""
    det = g11 * g22 - g12 * g12
    trace = g11 + g22
    if det > 1e-12 * trace * trace:
        return g22 / det, -g12 / det, g11 / det
    if trace > 0.0:
        t2 = trace * trace
        return g11 / t2, g12 / t2, g22 / t2
    return 0.0, 0.0, 0.0


@njit(**_J)
def knee_warm(ws, m, b1, b2, l1, l2):
    """The hip + knee QP (Σ c a = b1, Σ d a = b2) of the loaded ``ws`` by the dual Newton of
    ``qp_row`` from (``l1``, ``l2``), at most :data:`WARM_ITERATIONS` steps, accepted at its
    tolerance (1e-12 of the moment scale). Returns (converged, λ₁, λ₂); ``ws[_A]`` = the
    activations where converged."""
    eq_scale = 0.0
    for i in range(m):
        bound = max(abs(ws[_LO, i]), abs(ws[_HI, i]))
        eq_scale += (abs(ws[_C, i]) + abs(ws[_D, i])) * bound
    eq_scale += abs(b1) + abs(b2)
    eq_tol = 1e-10 * max(eq_scale, 1e-300) * NEWTON_ACCEPT
    g11a = 0.0
    g12a = 0.0
    g22a = 0.0
    for i in range(m):
        ci, di = ws[_C, i], ws[_D, i]
        g11a += ci * ci
        g12a += ci * di
        g22a += di * di
    for iteration in range(WARM_ITERATIONS + 1):
        s1 = 0.0
        s2 = 0.0
        for i in range(m):
            ai = _clip(l1 * ws[_C, i] + l2 * ws[_D, i], ws[_LO, i], ws[_HI, i])
            ws[_A, i] = ai
            s1 += ws[_C, i] * ai
            s2 += ws[_D, i] * ai
        r1 = b1 - s1
        r2 = b2 - s2
        if max(abs(r1), abs(r2)) <= eq_tol:
            return True, l1, l2
        if iteration == WARM_ITERATIONS:
            break
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        for i in range(m):
            ci, di = ws[_C, i], ws[_D, i]
            x = l1 * ci + l2 * di
            if x > ws[_LO, i] and x < ws[_HI, i]:
                g11 += ci * ci
                g12 += ci * di
                g22 += di * di
        mu = NEWTON_REGULARIZATION if g11 * g22 - g12 * g12 <= 1e-12 * (g11 + g22) ** 2 else 0.0
        p11, p12, p22 = _pinv2(g11 + mu * g11a, g12 + mu * g12a, g22 + mu * g22a)
        l1 += p11 * r1 + p12 * r2
        l2 += p12 * r1 + p22 * r2
    return False, l1, l2


@njit(**_J)
def step_block(rows, j0, j1, block, where, zero, state, bookkeeping, settings, problem, lam, out, block_ap,
               next_rows, n_next, pin_j, store):
    """One fixed-point iteration of rows ``rows[j0:j1]``. With ``block`` = (A, P, L_T, L_M, cos α, f_L,
    f_PE) of the rows' new linearization, cell c (row-major over (row, muscle)) at place
    ``where[c]``, or at −1 − ``where[c]`` of ``zero`` (7, N · M) (``settings[6]`` true; A, P copied
    into ``block_ap`` (2, rows, M)): the residual and the stall bookkeeping (the former
    ``consistency_check``); rows stalled with residual > tolerance and not yet pinned are left
    alone, their block index written to ``pin_j``; the rows iterated on are appended to
    ``next_rows`` from ``n_next``; the others' fiber state (the last five of ``block``) is kept in
    ``store`` (5, S, M) (if not empty): the state at their final forces. Otherwise every row is
    iterated on with ``block_ap`` (2, rows, M) as its new linearization. For each (``settings[4]``
    true: not the last iteration) the relaxed update and its QP, warm from ``lam`` (S, 2) (updated),
    else by ``qp_row`` (the former ``relax_and_solve``). Returns (n_next, number to pin).

    One flat loop on purpose: a call that passes arrays costs two atomic reference-count
    updates per array, more than the arithmetic of a row.
    """
    force, activation_out, coef_a, coef_p = state
    residual, best, last_gain, pinned, pin_a, pin_p = bookkeeping
    iteration, tolerance, stall_fraction, stall_window, solve_now, relaxation, check = settings
    sample, arm_rows, target, lower, upper, knee_rows, knee_target, knee, balance_tolerance = problem
    feasible, shortfall = out
    active, passive = block_ap[0], block_ap[1]
    m = coef_a.shape[1]
    keep_state = store.shape[0] > 0
    ws = np.empty((_NW, 2 * m))
    w, iw = scratch(m)
    n_pin = 0
    b_a, b_p, b_lt, b_lm, b_cos, b_fl, b_fpe = block
    z_a, z_p = zero[0], zero[1]
    for j in range(j0, j1):
        jb = j - j0
        row = rows[j]
        if check:
            r = 0.0
            for i in range(m):
                pos = where[jb * m + i]
                if pos >= 0:
                    a = b_a[pos]
                    p = b_p[pos]
                else:
                    a = z_a[-1 - pos]
                    p = z_p[-1 - pos]
                active[jb, i] = a
                passive[jb, i] = p
                e = abs(force[row, i] - (a * activation_out[row, i] + p))
                if i == 0 or e > r or e != e:  # NaN propagates, as np.max does
                    r = e
            residual[row] = r
            if r < best[row] * (1.0 - stall_fraction):
                best[row] = r
                last_gain[row] = iteration
            stalled = iteration - last_gain[row] >= stall_window
            pin = stalled and r > tolerance and not pinned[row]
            go_on = not (pin or r <= tolerance or stalled)
            if keep_state and not (go_on and solve_now):  # its final linearization (if pinned: a later one)
                for i in range(m):
                    pos = where[jb * m + i]
                    if pos >= 0:
                        store[0, row, i] = b_lt[pos]
                        store[1, row, i] = b_lm[pos]
                        store[2, row, i] = b_cos[pos]
                        store[3, row, i] = b_fl[pos]
                        store[4, row, i] = b_fpe[pos]
                    else:
                        for v in range(5):
                            store[v, row, i] = zero[2 + v, -1 - pos]
            if pin:
                pin_j[n_pin] = jb
                n_pin += 1
                continue
            if not go_on:
                continue
            next_rows[n_next] = row
            n_next += 1
        if not solve_now:
            continue
        # as the former relax_and_solve: the under-relaxed linearization, the pinned muscles held, then the
        # row's QP as qp_row loads it (one loop: each muscle's arithmetic in the same order)
        s = sample[row]
        sp = 0.0
        skp = 0.0
        held = pinned[row]
        for i in range(m):
            ca = coef_a[row, i]
            cp = coef_p[row, i]
            if relaxation > 0.0:
                ca += relaxation * (active[jb, i] - ca)
                cp += relaxation * (passive[jb, i] - cp)
            if held:
                if np.isfinite(pin_a[row, i]):
                    ca = pin_a[row, i]
                if np.isfinite(pin_p[row, i]):
                    cp = pin_p[row, i]
            coef_a[row, i] = ca
            coef_p[row, i] = cp
            ws[_C, i] = arm_rows[s, i] * ca
            sp += arm_rows[s, i] * cp
            if knee:
                ws[_D, i] = knee_rows[s, i] * ca
                skp += knee_rows[s, i] * cp
            # bounds other than [0, 1] only where pinned (pin_step)
            ws[_LO, i] = lower[row, i] if held else 0.0
            ws[_HI, i] = upper[row, i] if held else 1.0
        b = target[row] - sp
        bk = knee_target[s] - skp
        l2 = np.nan
        if knee:
            done, l1, l2 = hip_beyond(ws, m, b, balance_tolerance)
            ok = not done
            if not done and lam[row, 0] == lam[row, 0]:  # NaN: no certified λ last time
                done, l1, l2 = knee_warm(ws, m, b, bk, lam[row, 0], lam[row, 1])
        else:
            done, l1, bp = hip_warm(ws, m, b, lam[row, 0])
            ok = abs(b - bp) <= balance_tolerance
        if done:  # qp_row's results from the warm solve
            hip = 0.0
            knee_m = 0.0
            for i in range(m):
                a_i = ws[_A, i]
                f = coef_a[row, i] * a_i + coef_p[row, i]
                activation_out[row, i] = a_i
                force[row, i] = f
                hip += arm_rows[s, i] * f
                if knee:
                    knee_m += knee_rows[s, i] * f
            hip_res = target[row] - hip
            ok = ok and abs(hip_res) <= balance_tolerance
            if knee:
                ok = ok and abs(knee_target[s] - knee_m) <= balance_tolerance
            feasible[row] = ok
            shortfall[row] = 0.0 if ok else hip_res
        else:
            ok, short, _, _, _, l1, l2 = qp_row(coef_a, coef_p, arm_rows, knee_rows, row, s, target[row],
                                                knee_target[s], knee, balance_tolerance, lower, upper, w, iw)
            for i in range(m):
                a_i = activation(w, i)
                activation_out[row, i] = a_i
                force[row, i] = coef_a[row, i] * a_i + coef_p[row, i]
            feasible[row] = ok
            shortfall[row] = short
        lam[row, 0] = l1
        lam[row, 1] = l2
    return n_next, n_pin


@njit(**_J)
def distinct_rows(m_j, target, passive, active, passive_coef):
    """The distinct rows of a sweep: stiffness row 0 and every (stiffness, sample) with spring
    moment ``m_j`` (K, N) ≠ 0 (the others pose row 0's problem). Returns ``source`` (K·N): the
    distinct row of each stiffness × sample; ``sample`` (S,) each row's cycle sample; its QP
    target (``target`` − M_J) − ``passive`` (N,) [N·m]; and the rigid-tendon coefficients
    ``active``, ``passive_coef`` (M, N) [N] of its sample, (S, M) each."""
    k, n = m_j.shape
    m = active.shape[0]
    count = n
    for r in range(1, k):
        for s in range(n):
            if m_j[r, s] != 0.0:
                count += 1
    source = np.empty(k * n, dtype=np.int64)
    sample = np.empty(count, dtype=np.int64)
    row_target = np.empty(count)
    coef_a = np.empty((count, m))
    coef_p = np.empty((count, m))
    c = 0
    for r in range(k):
        for s in range(n):
            if r > 0 and not m_j[r, s] != 0.0:
                source[r * n + s] = s  # row 0's
                continue
            source[r * n + s] = c
            sample[c] = s
            row_target[c] = target[s] - m_j[r, s] - passive[s]
            for i in range(m):
                coef_a[c, i] = active[i, s]
                coef_p[c, i] = passive_coef[i, s]
            c += 1
    return source, sample, row_target, coef_a, coef_p


@njit(**_J)
def scatter(source, force, activation_rows, arm, flags, values, out, flag_out, value_out):
    """The sweep's arrays from the distinct rows: row ``source[r · n + s]`` of ``force`` and
    ``activation_rows`` (S, M) is stiffness r, sample s. Writes ``out`` (3, K, M, N) = (force, QP
    activation, hip moment = ``arm`` (M, N) × force) and the (K, N) gathers of the (S,) arrays
    ``flags`` (bool) into ``flag_out`` and ``values`` (V, S) into ``value_out`` (V, K, N)."""
    _, k, m, n = out.shape
    for r in range(k):
        for i in range(m):
            for s in range(n):
                src = source[r * n + s]
                f = force[src, i]
                out[0, r, i, s] = f
                out[1, r, i, s] = activation_rows[src, i]
                out[2, r, i, s] = arm[i, s] * f
        for s in range(n):
            src = source[r * n + s]
            flag_out[r, s] = flags[src]
            for v in range(values.shape[0]):
                value_out[v, r, s] = values[v, src]


@njit(**_J)
def in_bounds(activation, tolerance):
    """(K, N): every muscle's activation (K, M, N) within [−tol, 1 + tol] (NaN: False)."""
    k, m, n = activation.shape
    out = np.ones((k, n), dtype=np.bool_)
    for r in range(k):
        for i in range(m):
            for s in range(n):
                a = activation[r, i, s]
                if not (a >= -tolerance and a <= 1.0 + tolerance):
                    out[r, s] = False
    return out

