"""Compiled (numba) row solvers of the static-optimization QPs of :mod:`exotendon._qp` (issue 13).

Each function loops over the rows of ``(S, M)`` arrays (one row = one stiffness × cycle sample,
muscles last) and solves that row's small box-constrained QP exactly, with the algorithms
documented in :mod:`exotendon._qp`: the breakpoint solve of the hip-only QP, and for hip + knee
the hip-priority projection on the reachable zonotope, the boundary solve of an unreachable
target, the dual active-set Newton and the 3^M active-set enumeration. A compiled loop over rows
replaces the vectorized NumPy passes: each row stops as soon as it is solved (the NumPy version
re-evaluated every candidate of every row) and no temporaries are allocated: each row is copied
into the rows of one scratch array ``w`` (its rows named below), on which the solvers work by
index (no array views in the per-row loop, whose reference counting cost more than the
arithmetic).

The functions are compiled on first use and cached on disk (``cache=True``: the next process
loads the machine code instead of compiling). Inputs are writable C-contiguous float64 arrays
(made so by :mod:`exotendon._qp`; the sweep's step passes its own): one signature per function.
A module constant as an argument is ``Literal[int]``, one compile per value: pass ``np.int64(_C)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["solve_one_rows", "project_two_rows", "boundary_two_rows",
           "enumerate_two_rows", "solve_two_rows", "qp_row", "qp_rows", "activation", "scratch"]

#: Iterations of the dual active-set Newton of the hip + knee QP before the exact enumeration
#: takes over the unconverged samples.
NEWTON_ITERATIONS = 15
#: Relative regularization μ of a rank-deficient Newton matrix, H = G_F + μ G_all (a numerical
#: choice: with 0.1, > 99 % of the feasible samples of benchmarks/bench_redistribution.py
#: converge in 15 iterations; the rest are solved exactly by enumeration).
NEWTON_REGULARIZATION = 0.1
#: Newton results are accepted at 1e-12 (not 1e-10) of the moment scale, i.e. only after the
#: step that solves the final free set exactly (round-off level), never a near miss.
NEWTON_ACCEPT = 1e-2
#: Compilation options of every function here: cached on disk, NumPy's floating-point error model.
_J = dict(cache=True, error_model="numpy", nogil=True)

# rows of the scratch ``w`` (_NW, 2M) float; ``iw`` (4, M) int holds order, state, flip, parallel
(_C, _D, _LO, _HI, _A, _GX, _GY, _ANG, _SX, _SY, _PX, _PY, _FR, _AL, _LS, _HS, _BR, _CA, _AOK, _AFB,
 _NW) = range(21)
_ORDER, _STATE, _FLIP, _PAR = range(4)


@njit(inline="always", **_J)
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@njit(**_J)
def scratch(n_muscles):
    """(w, iw): the scratch arrays of the row solvers for ``n_muscles`` muscles."""
    return np.empty((_NW, 2 * n_muscles)), np.empty((4, n_muscles), dtype=np.int64)


@njit(**_J)
def _one(w, m, c, lo, hi, a, b):
    """The hip-only QP (``_qp._solve_one_equality``) of rows ``c``, ``lo``, ``hi`` of ``w`` with
    target ``b``; writes row ``a``; returns (λ, b')."""
    g_min = 0.0
    g_max = 0.0
    for i in range(m):
        ci = w[c, i]
        if ci > 0.0:
            g_min += ci * w[lo, i]
            g_max += ci * w[hi, i]
        else:
            g_min += ci * w[hi, i]
            g_max += ci * w[lo, i]
    b_proj = _clip(b, g_min, g_max)
    for i in range(m):
        ci = w[c, i]
        if ci != 0.0:
            w[_BR, i] = w[lo, i] / ci
            w[_BR, m + i] = w[hi, i] / ci
        else:
            w[_BR, i] = 0.0
            w[_BR, m + i] = 0.0
    for i in range(1, 2 * m):  # insertion sort of the 2M breakpoints
        v = w[_BR, i]
        j = i - 1
        while j >= 0 and w[_BR, j] > v:
            w[_BR, j + 1] = w[_BR, j]
            j -= 1
        w[_BR, j + 1] = v
    k = 0
    for j in range(2 * m):
        g = 0.0
        for i in range(m):
            g += _clip(w[_BR, j] * w[c, i], w[lo, i], w[hi, i]) * w[c, i]
        if g < b_proj:
            k += 1
    k = min(max(k, 1), 2 * m - 1)
    mid = 0.5 * (w[_BR, k - 1] + w[_BR, k])
    alpha = 0.0
    beta = 0.0
    for i in range(m):
        ci = w[c, i]
        x = mid * ci
        if x > w[lo, i] and x < w[hi, i]:
            alpha += ci * ci
        else:
            beta += ci * _clip(x, w[lo, i], w[hi, i])
    lam = (b_proj - beta) / alpha if alpha > 0.0 else mid
    for i in range(m):
        ci, lo_i, hi_i = w[c, i], w[lo, i], w[hi, i]
        zero_clip = _clip(0.0, lo_i, hi_i)
        if b >= g_max:
            w[a, i] = hi_i if ci > 0.0 else (lo_i if ci < 0.0 else zero_clip)
        elif b <= g_min:
            w[a, i] = lo_i if ci > 0.0 else (hi_i if ci < 0.0 else zero_clip)
        else:
            w[a, i] = _clip(lam * ci, lo_i, hi_i)
    return lam, b_proj


@njit(**_J)
def _load(w, m, r, c, d, lo, hi):
    for i in range(m):
        w[_C, i] = c[r, i]
        w[_D, i] = d[r, i]
        w[_LO, i] = lo[r, i]
        w[_HI, i] = hi[r, i]


@njit(**_J)
def solve_one_rows(c, b, lo, hi):
    """(a, λ, b') of every row: min ½|a|² s.t. c·a = b' (b projected on the reachable range)."""
    s, m = c.shape
    a = np.empty((s, m))
    lam = np.empty(s)
    b_proj = np.empty(s)
    w, _ = scratch(m)
    for r in range(s):
        _load(w, m, r, c, c, lo, hi)
        lam[r], b_proj[r] = _one(w, m, np.int64(_C), np.int64(_LO), np.int64(_HI), np.int64(_A), b[r])
        for i in range(m):
            a[r, i] = w[_A, i]
    return a, lam, b_proj


@njit(**_J)
def _tolerances(w, m, b1, b2):
    """(equality [N·m], box [1]) acceptance tolerances of the loaded row (``_qp._two_tolerances``)."""
    eq_scale = 0.0
    big = 0.0
    for i in range(m):
        bound = max(abs(w[_LO, i]), abs(w[_HI, i]))
        eq_scale += (abs(w[_C, i]) + abs(w[_D, i])) * bound
        big = max(big, bound)
    eq_scale += abs(b1) + abs(b2)
    return 1e-10 * max(eq_scale, 1e-300), 1e-10 * (1.0 + big)


@njit(**_J)
def _walk(w, iw, m):
    """The zonotope's polygon walk of the loaded row: flip (iw[_FLIP]), the generators' order by
    angle (iw[_ORDER], a stable insertion sort as NumPy's argsort for M ≤ 16) and the sorted
    steps (w[_SX], w[_SY]); returns the first vertex (bx, by)."""
    base_x = 0.0
    base_y = 0.0
    for i in range(m):
        base_x += w[_C, i] * w[_LO, i]
        base_y += w[_D, i] * w[_LO, i]
    fx = 0.0
    fy = 0.0
    for i in range(m):
        wi = w[_HI, i] - w[_LO, i]
        gx = w[_C, i] * wi
        gy = w[_D, i] * wi
        if (gy < 0.0) or (gy == 0.0 and gx < 0.0):
            iw[_FLIP, i] = 1
            fx += gx
            fy += gy
            gx, gy = -gx, -gy
        else:
            iw[_FLIP, i] = 0
        w[_GX, i] = gx
        w[_GY, i] = gy
        w[_ANG, i] = np.arctan2(gy, gx)
        iw[_ORDER, i] = i
    for i in range(1, m):
        j = i
        while j > 0 and w[_ANG, iw[_ORDER, j - 1]] > w[_ANG, iw[_ORDER, j]]:
            iw[_ORDER, j - 1], iw[_ORDER, j] = iw[_ORDER, j], iw[_ORDER, j - 1]
            j -= 1
    for i in range(m):
        w[_SX, i] = w[_GX, iw[_ORDER, i]]
        w[_SY, i] = w[_GY, iw[_ORDER, i]]
    return base_x + fx, base_y + fy


@njit(**_J)
def _project(w, iw, m, b1, b2):
    """Hip-priority projection of (b1, b2) on the loaded row's zonotope (``_qp._project_two``)."""
    bx, by = _walk(w, iw, m)
    n = 2 * m
    cx = 0.0  # the running sums of the steps, added to the first vertex (NumPy's order)
    cy = 0.0
    x_min = np.inf
    x_max = -np.inf
    for j in range(n):
        w[_PX, j] = bx + cx
        w[_PY, j] = by + cy
        x_min = min(x_min, w[_PX, j])
        x_max = max(x_max, w[_PX, j])
        cx += w[_SX, j] if j < m else -w[_SX, j - m]
        cy += w[_SY, j] if j < m else -w[_SY, j - m]
    x_proj = _clip(b1, x_min, x_max)
    y_low = np.inf
    y_high = -np.inf
    for j in range(n):
        q = (j + 1) % n
        pxj, pxq, pyj, pyq = w[_PX, j], w[_PX, q], w[_PY, j], w[_PY, q]
        if min(pxj, pxq) <= x_proj <= max(pxj, pxq):
            dx = pxq - pxj
            if dx != 0.0:
                t = _clip((x_proj - pxj) / dx, 0.0, 1.0)
                yc = pyj + t * (pyq - pyj)
                y_low = min(y_low, yc)
                y_high = max(y_high, yc)
            else:
                y_low = min(y_low, min(pyj, pyq))
                y_high = max(y_high, max(pyj, pyq))
    return x_proj, _clip(b2, y_low, y_high)


@njit(**_J)
def project_two_rows(c, d, b1, b2, lo, hi):
    """(b1', b2') of every row (hip-priority projection)."""
    s, m = c.shape
    x = np.empty(s)
    y = np.empty(s)
    w, iw = scratch(m)
    for r in range(s):
        _load(w, m, r, c, d, lo, hi)
        x[r], y[r] = _project(w, iw, m, b1[r], b2[r])
    return x, y


@njit(**_J)
def _pinv2(g11, g12, g22):
    det = g11 * g22 - g12 * g12
    trace = g11 + g22
    if det > 1e-12 * trace * trace:
        return g22 / det, -g12 / det, g11 / det, True
    if trace > 0.0:
        t2 = trace * trace
        return g11 / t2, g12 / t2, g22 / t2, False
    return 0.0, 0.0, 0.0, False


@njit(**_J)
def _boundary(w, iw, m, b1, b2):
    """The loaded row's target ON its zonotope's boundary (``_qp._boundary_two``); writes
    w[_A]; returns ok. Needs :func:`_walk` of the row done (as :func:`_project` does)."""
    n = 2 * m
    bx = 0.0
    by = 0.0
    for i in range(m):  # the first vertex, as _walk computed it
        bx += w[_C, i] * w[_LO, i]
        by += w[_D, i] * w[_LO, i]
    fx = 0.0
    fy = 0.0
    for i in range(m):
        if iw[_FLIP, i] == 1:
            wi = w[_HI, i] - w[_LO, i]
            fx += w[_C, i] * wi
            fy += w[_D, i] * wi
    bx += fx
    by += fy
    best = np.inf
    edge = 0
    t_e = 0.0
    cx = 0.0
    cy = 0.0
    for j in range(n):
        ex = w[_SX, j] if j < m else -w[_SX, j - m]
        ey = w[_SY, j] if j < m else -w[_SY, j - m]
        cx += ex
        cy += ey
        length2 = ex * ex + ey * ey
        if length2 > 0.0:
            rx, ry = b1 - (bx + cx - ex), b2 - (by + cy - ey)
            t = _clip((rx * ex + ry * ey) / length2, 0.0, 1.0)
            dist = np.hypot(rx - t * ex, ry - t * ey)
            if dist < best:
                best, edge, t_e = dist, j, t
    first = edge < m
    j = edge if first else edge - m
    for p in range(m):
        if first:
            tp = 1.0 if p < j else (t_e if p == j else 0.0)
        else:
            tp = 0.0 if p < j else (1.0 - t_e if p == j else 1.0)
        w[_FR, iw[_ORDER, p]] = tp
    for i in range(m):
        wi = w[_HI, i] - w[_LO, i]
        if w[_C, i] == 0.0 and w[_D, i] == 0.0:
            w[_A, i] = _clip(0.0, w[_LO, i], w[_HI, i])
        elif iw[_FLIP, i] == 1:
            w[_A, i] = w[_HI, i] - w[_FR, i] * wi
        else:
            w[_A, i] = w[_LO, i] + w[_FR, i] * wi
    # generators parallel to the edge share it: a one-equality QP along it
    ex, ey = w[_SX, j], w[_SY, j]
    e_norm = np.hypot(ex, ey)
    count = 0
    for p in range(m):
        nrm = np.hypot(w[_SX, p], w[_SY, p])
        par = (abs(w[_SX, p] * ey - w[_SY, p] * ex) <= 1e-9 * nrm * e_norm) and nrm > 0.0
        iw[_PAR, iw[_ORDER, p]] = 1 if (par or p == j) else 0
        if par or p == j:
            count += 1
    if count > 1:
        ux, uy = ex / e_norm, ey / e_norm
        for i in range(m):
            w[_AL, i] = ux * w[_C, i] + uy * w[_D, i]
            w[_LS, i] = w[_LO, i] if iw[_PAR, i] == 1 else w[_A, i]
            w[_HS, i] = w[_HI, i] if iw[_PAR, i] == 1 else w[_A, i]
        _one(w, m, np.int64(_AL), np.int64(_LS), np.int64(_HS), np.int64(_A), ux * b1 + uy * b2)
    eq_tol, box_tol = _tolerances(w, m, b1, b2)
    s1 = 0.0
    s2 = 0.0
    box = -np.inf
    for i in range(m):
        s1 += w[_C, i] * w[_A, i]
        s2 += w[_D, i] * w[_A, i]
        box = max(box, max(w[_LO, i] - w[_A, i], w[_A, i] - w[_HI, i]))
    for i in range(m):
        w[_A, i] = min(max(w[_A, i], w[_LO, i]), w[_HI, i])
    return max(abs(s1 - b1), abs(s2 - b2)) <= eq_tol and box <= box_tol


@njit(**_J)
def boundary_two_rows(c, d, b1, b2, lo, hi):
    """(a, ok) of every row whose target lies on its zonotope's boundary."""
    s, m = c.shape
    a = np.empty((s, m))
    ok = np.empty(s, dtype=np.bool_)
    w, iw = scratch(m)
    for r in range(s):
        _load(w, m, r, c, d, lo, hi)
        _walk(w, iw, m)
        ok[r] = _boundary(w, iw, m, b1[r], b2[r])
        for i in range(m):
            a[r, i] = w[_A, i]
    return a, ok


@njit(**_J)
def _newton(w, m, b1, b2):
    """The dual active-set Newton of the loaded row (``_qp._solve_two_equalities``): a =
    clip(λ₁ c + λ₂ d), λ ← λ + H⁺ r with H the Gram matrix of the free muscles (+ μ G_all where
    rank deficient); converged when the residual is round-off. Writes w[_A]; returns
    (converged, λ₁, λ₂)."""
    eq_tol, _ = _tolerances(w, m, b1, b2)
    eq_tol *= NEWTON_ACCEPT
    g11a = 0.0
    g12a = 0.0
    g22a = 0.0
    for i in range(m):
        ci, di = w[_C, i], w[_D, i]
        g11a += ci * ci
        g12a += ci * di
        g22a += di * di
    p11, p12, p22, _ = _pinv2(g11a, g12a, g22a)
    l1 = p11 * b1 + p12 * b2
    l2 = p12 * b1 + p22 * b2
    converged = False
    for iteration in range(NEWTON_ITERATIONS + 1):
        s1 = 0.0
        s2 = 0.0
        for i in range(m):
            ai = _clip(l1 * w[_C, i] + l2 * w[_D, i], w[_LO, i], w[_HI, i])
            s1 += w[_C, i] * ai
            s2 += w[_D, i] * ai
        r1 = b1 - s1
        r2 = b2 - s2
        if max(abs(r1), abs(r2)) <= eq_tol:
            converged = True
            break
        if iteration == NEWTON_ITERATIONS:
            break
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        for i in range(m):
            ci, di = w[_C, i], w[_D, i]
            x = l1 * ci + l2 * di
            if x > w[_LO, i] and x < w[_HI, i]:
                g11 += ci * ci
                g12 += ci * di
                g22 += di * di
        mu = NEWTON_REGULARIZATION if g11 * g22 - g12 * g12 <= 1e-12 * (g11 + g22) ** 2 else 0.0
        p11, p12, p22, _ = _pinv2(g11 + mu * g11a, g12 + mu * g12a, g22 + mu * g22a)
        l1 += p11 * r1 + p12 * r2
        l2 += p12 * r1 + p22 * r2
    for i in range(m):
        w[_A, i] = _clip(l1 * w[_C, i] + l2 * w[_D, i], w[_LO, i], w[_HI, i])
    return converged, l1, l2


@njit(**_J)
def _enumerate(w, iw, m, b1, b2):
    """The loaded row by enumeration of the 3^M active sets (``_qp._enumerate_two``); writes
    w[_A]; returns (λ₁, λ₂), NaN where they do not certify the optimum."""
    eq_tol, box_tol = _tolerances(w, m, b1, b2)
    n_sets = 3 ** m
    best_obj = np.inf
    best_fb = np.inf
    found = False
    l_ok1 = l_ok2 = l_fb1 = l_fb2 = 0.0
    unique_ok = unique_fb = False
    for k in range(n_sets):
        code = k
        for i in range(m - 1, -1, -1):  # itertools.product order: the last muscle varies fastest
            iw[_STATE, i] = code % 3
            code //= 3
        r1 = b1
        r2 = b2
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        for i in range(m):
            st = iw[_STATE, i]
            ci, di = w[_C, i], w[_D, i]
            if st == 0:
                r1 -= w[_LO, i] * ci
                r2 -= w[_LO, i] * di
            elif st == 2:
                r1 -= w[_HI, i] * ci
                r2 -= w[_HI, i] * di
            else:
                g11 += ci * ci
                g12 += ci * di
                g22 += di * di
        p11, p12, p22, full = _pinv2(g11, g12, g22)
        l1 = p11 * r1 + p12 * r2
        l2 = p12 * r1 + p22 * r2
        s1 = 0.0
        s2 = 0.0
        box = -np.inf
        obj = 0.0
        for i in range(m):
            st = iw[_STATE, i]
            if st == 0:
                v = w[_LO, i]
            elif st == 2:
                v = w[_HI, i]
            else:
                v = l1 * w[_C, i] + l2 * w[_D, i]
            w[_CA, i] = v
            s1 += v * w[_C, i]
            s2 += v * w[_D, i]
            box = max(box, abs(v - 0.5 * (w[_LO, i] + w[_HI, i])) - 0.5 * (w[_HI, i] - w[_LO, i]))
            obj += v * v
        eq_v = max(abs(s1 - b1), abs(s2 - b2))
        if eq_v <= eq_tol and box <= box_tol and obj < best_obj:
            best_obj, found = obj, True
            for i in range(m):
                w[_AOK, i] = w[_CA, i]
            l_ok1, l_ok2, unique_ok = l1, l2, full
        score = eq_v / eq_tol + max(box, 0.0) / box_tol
        if score < best_fb:
            best_fb = score
            for i in range(m):
                w[_AFB, i] = w[_CA, i]
            l_fb1, l_fb2, unique_fb = l1, l2, full
    src = _AOK if found else _AFB
    l1, l2, unique = (l_ok1, l_ok2, unique_ok) if found else (l_fb1, l_fb2, unique_fb)
    certified = 0.0
    for i in range(m):
        w[_A, i] = _clip(w[src, i], w[_LO, i], w[_HI, i])
        certified = max(certified, abs(_clip(l1 * w[_C, i] + l2 * w[_D, i], w[_LO, i], w[_HI, i]) - w[_A, i]))
    if unique and certified <= box_tol:
        return l1, l2
    return np.nan, np.nan


@njit(**_J)
def enumerate_two_rows(c, d, b1, b2, lo, hi):
    """(a, λ) of every row by enumeration (targets already projected)."""
    s, m = c.shape
    a = np.empty((s, m))
    lam = np.empty((s, 2))
    w, iw = scratch(m)
    for r in range(s):
        _load(w, m, r, c, d, lo, hi)
        lam[r, 0], lam[r, 1] = _enumerate(w, iw, m, b1[r], b2[r])
        for i in range(m):
            a[r, i] = w[_A, i]
    return a, lam


@njit(**_J)
def _two(w, iw, m, b1, b2, newton, boundary_beyond):
    """The hip + knee QP of the loaded row: project; a target moved by more than
    ``boundary_beyond`` (< 0: never) on the boundary (λ NaN), the others by Newton (if
    ``newton``); what neither solves to its tolerances by the enumeration. Writes w[_A];
    returns (b1', b2', λ₁, λ₂)."""
    x, y = _project(w, iw, m, b1, b2)
    l1 = l2 = np.nan
    done = False
    if newton:
        if boundary_beyond >= 0.0 and (abs(b1 - x) > boundary_beyond or abs(b2 - y) > boundary_beyond):
            done = _boundary(w, iw, m, x, y)
        else:
            done, l1, l2 = _newton(w, m, x, y)
    if not done:
        l1, l2 = _enumerate(w, iw, m, x, y)
    return x, y, l1, l2


@njit(**_J)
def solve_two_rows(c, d, b1, b2, lo, hi, newton, boundary_beyond):
    """(a, λ, b1', b2') of every row of the hip + knee QP (``_qp._solve_two_equalities``)."""
    s, m = c.shape
    a = np.empty((s, m))
    lam = np.empty((s, 2))
    b1p = np.empty(s)
    b2p = np.empty(s)
    w, iw = scratch(m)
    for r in range(s):
        _load(w, m, r, c, d, lo, hi)
        b1p[r], b2p[r], lam[r, 0], lam[r, 1] = _two(w, iw, m, b1[r], b2[r], newton, boundary_beyond)
        for i in range(m):
            a[r, i] = w[_A, i]
    return a, lam, b1p, b2p


@njit(**_J)
def qp_row(active, passive, arm, knee_arm, r, s, target, knee_target, knee, tolerance, lower, upper, w, iw):
    """Sample ``r`` (cycle sample ``s``) of ``_qp.static_optimization``: min Σ a² s.t. the hip
    (and, with ``knee``, the knee) balance Σ arm (A a + P) = target, lower ≤ a ≤ upper, with
    ``active``, ``passive``, ``lower``, ``upper`` (S, M) read at row ``r`` and ``arm``,
    ``knee_arm`` (N, M) at row ``s``. The activations are left in ``w[_A]`` (see
    :func:`activation`). Returns (feasible, hip shortfall, hip moment, knee moment, knee
    residual, λ₁, λ₂) with the definitions of ``static_optimization``: feasible = the targets
    reachable and met to ``tolerance``; shortfall / knee residual = target − achieved where
    infeasible, else 0; λ NaN where infeasible (λ₂ without the knee)."""
    m = active.shape[1]
    sp = 0.0
    skp = 0.0
    for i in range(m):
        w[_C, i] = arm[s, i] * active[r, i]
        sp += arm[s, i] * passive[r, i]
        w[_D, i] = knee_arm[s, i] * active[r, i]
        skp += knee_arm[s, i] * passive[r, i]
        w[_LO, i] = lower[r, i]
        w[_HI, i] = upper[r, i]
    b = target - sp
    if knee:
        bk = knee_target - skp
        bp, bkp, l1, l2 = _two(w, iw, m, b, bk, knee, tolerance)  # knee (True), not a literal True: one _two
        ok = abs(b - bp) <= tolerance and abs(bk - bkp) <= tolerance
    else:
        l1, bp = _one(w, m, np.int64(_C), np.int64(_LO), np.int64(_HI), np.int64(_A), b)
        l2 = np.nan
        ok = abs(b - bp) <= tolerance
    hip = 0.0
    knee_m = 0.0
    for i in range(m):
        f = active[r, i] * w[_A, i] + passive[r, i]
        hip += arm[s, i] * f
        knee_m += knee_arm[s, i] * f
    hip_res = target - hip
    feasible = ok and abs(hip_res) <= tolerance
    knee_res = knee_target - knee_m
    if knee:
        feasible = feasible and abs(knee_res) <= tolerance
    if not feasible:
        l1 = l2 = np.nan
    return feasible, (0.0 if feasible else hip_res), hip, knee_m, (0.0 if feasible else knee_res), l1, l2


@njit(inline="always", **_J)
def activation(w, i):
    """Activation of muscle ``i`` left by :func:`qp_row` in ``w``."""
    return w[_A, i]


@njit(**_J)
def qp_rows(active, passive, arm, target, lo, hi, knee_arm, knee_target, knee, tolerance):
    """:func:`qp_row` of every row (``arm``, ``knee_arm`` per row too): (a, λ, feasible,
    shortfall, hip moment, knee moment, knee residual)."""
    s, m = active.shape
    a = np.empty((s, m))
    lam = np.empty((s, 2))
    feasible = np.empty(s, dtype=np.bool_)
    out = np.empty((4, s))
    w, iw = scratch(m)
    for r in range(s):
        feasible[r], out[0, r], out[1, r], out[2, r], out[3, r], lam[r, 0], lam[r, 1] = qp_row(
            active, passive, arm, knee_arm, r, r, target[r], knee_target[r], knee, tolerance, lo, hi, w, iw)
        for i in range(m):
            a[r, i] = w[_A, i]
    return a, lam, feasible, out[0], out[1], out[2], out[3]
