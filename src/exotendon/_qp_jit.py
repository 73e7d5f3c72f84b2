"""Compiled (numba) row solvers of the static-optimization QPs of :mod:`exotendon._qp` (issue 13).

Each function loops over the rows of ``(S, M)`` arrays (one row = one stiffness × cycle sample,
muscles last) and solves that row's small box-constrained QP exactly, with the algorithms
documented in :mod:`exotendon._qp`: the breakpoint solve of the hip-only QP, and for hip + knee
the hip-priority projection on the reachable zonotope, the boundary solve of an unreachable
target, the dual active-set Newton and the 3^M active-set enumeration. A compiled loop over rows
replaces the vectorized NumPy passes: each row stops as soon as it is solved (the NumPy version
re-evaluated every candidate of every row) and no temporaries are allocated.

The functions are compiled on first use and cached on disk (``cache=True``: the next process
loads the machine code instead of compiling). Inputs are C-contiguous float64 arrays; the
wrappers in :mod:`exotendon._qp` make them so, which keeps one compiled signature per function.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["solve_one_rows", "project_two_rows", "boundary_two_rows", "newton_two_rows",
           "enumerate_two_rows", "solve_two_rows", "qp_row", "qp_rows"]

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


@njit(cache=True, error_model="numpy", inline="always")
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True, error_model="numpy")
def _one(c, b, lo, hi, a, breaks):
    """One row of the hip-only QP (``_qp._solve_one_equality``); writes ``a``, returns (λ, b').
    ``breaks`` is scratch of 2M."""
    m = c.size
    g_min = 0.0
    g_max = 0.0
    for i in range(m):
        if c[i] > 0.0:
            g_min += c[i] * lo[i]
            g_max += c[i] * hi[i]
        else:
            g_min += c[i] * hi[i]
            g_max += c[i] * lo[i]
    b_proj = _clip(b, g_min, g_max)
    for i in range(m):
        if c[i] != 0.0:
            breaks[i] = lo[i] / c[i]
            breaks[m + i] = hi[i] / c[i]
        else:
            breaks[i] = 0.0
            breaks[m + i] = 0.0
    for i in range(1, 2 * m):  # insertion sort of the 2M breakpoints
        v = breaks[i]
        j = i - 1
        while j >= 0 and breaks[j] > v:
            breaks[j + 1] = breaks[j]
            j -= 1
        breaks[j + 1] = v
    k = 0
    for j in range(2 * m):
        g = 0.0
        for i in range(m):
            g += _clip(breaks[j] * c[i], lo[i], hi[i]) * c[i]
        if g < b_proj:
            k += 1
    k = min(max(k, 1), 2 * m - 1)
    mid = 0.5 * (breaks[k - 1] + breaks[k])
    alpha = 0.0
    beta = 0.0
    for i in range(m):
        x = mid * c[i]
        if x > lo[i] and x < hi[i]:
            alpha += c[i] * c[i]
        else:
            beta += c[i] * _clip(x, lo[i], hi[i])
    lam = (b_proj - beta) / alpha if alpha > 0.0 else mid
    for i in range(m):
        zero_clip = _clip(0.0, lo[i], hi[i])
        if b >= g_max:
            a[i] = hi[i] if c[i] > 0.0 else (lo[i] if c[i] < 0.0 else zero_clip)
        elif b <= g_min:
            a[i] = lo[i] if c[i] > 0.0 else (hi[i] if c[i] < 0.0 else zero_clip)
        else:
            a[i] = _clip(lam * c[i], lo[i], hi[i])
    return lam, b_proj


@njit(cache=True, error_model="numpy")
def solve_one_rows(c, b, lo, hi):
    """(a, λ, b') of every row: min ½|a|² s.t. c·a = b' (b projected on the reachable range)."""
    s, m = c.shape
    a = np.empty((s, m))
    lam = np.empty(s)
    b_proj = np.empty(s)
    breaks = np.empty(2 * m)
    for r in range(s):
        lam[r], b_proj[r] = _one(c[r], b[r], lo[r], hi[r], a[r], breaks)
    return a, lam, b_proj


@njit(cache=True, error_model="numpy")
def _tolerances(c, d, b1, b2, lo, hi):
    """(equality [N·m], box [1]) acceptance tolerances of one row (``_qp._two_tolerances``)."""
    eq_scale = 0.0
    big = 0.0
    for i in range(c.size):
        bound = max(abs(lo[i]), abs(hi[i]))
        eq_scale += (abs(c[i]) + abs(d[i])) * bound
        big = max(big, bound)
    eq_scale += abs(b1) + abs(b2)
    return 1e-10 * max(eq_scale, 1e-300), 1e-10 * (1.0 + big)


@njit(cache=True, error_model="numpy")
def _angle_order(gx, gy, angle, order):
    """Fill ``order`` with the indices sorting the generators by angle (stable insertion sort,
    as NumPy's argsort for M ≤ 16); ``angle`` is scratch."""
    m = gx.size
    for i in range(m):
        angle[i] = np.arctan2(gy[i], gx[i])
        order[i] = i
    for i in range(1, m):
        j = i
        while j > 0 and angle[order[j - 1]] > angle[order[j]]:
            order[j - 1], order[j] = order[j], order[j - 1]
            j -= 1


@njit(cache=True, error_model="numpy")
def _walk(c, d, lo, hi, w, iw):
    """The zonotope's polygon walk: fills flip (iw[2]), order (iw[0]) and the sorted steps
    sx, sy (w[3], w[4]); returns the first vertex (bx, by). ``w`` (16, 2M) and ``iw`` (4, M)
    are scratch."""
    m = c.size
    gx = w[0, :m]
    gy = w[1, :m]
    flip = iw[2]
    base_x = 0.0
    base_y = 0.0
    for i in range(m):
        base_x += c[i] * lo[i]
        base_y += d[i] * lo[i]
    fx = 0.0
    fy = 0.0
    for i in range(m):
        wi = hi[i] - lo[i]
        gx[i] = c[i] * wi
        gy[i] = d[i] * wi
        flip[i] = 1 if ((gy[i] < 0.0) or (gy[i] == 0.0 and gx[i] < 0.0)) else 0
        if flip[i] == 1:
            fx += gx[i]
            fy += gy[i]
            gx[i] = -gx[i]
            gy[i] = -gy[i]
    order = iw[0]
    _angle_order(gx, gy, w[2, :m], order)
    sx = w[3, :m]
    sy = w[4, :m]
    for i in range(m):
        sx[i] = gx[order[i]]
        sy[i] = gy[order[i]]
    return base_x + fx, base_y + fy


@njit(cache=True, error_model="numpy")
def _project(c, d, b1, b2, lo, hi, w, iw):
    """Hip-priority projection of one row's (b1, b2) on its zonotope (``_qp._project_two``)."""
    m = c.size
    bx, by = _walk(c, d, lo, hi, w, iw)
    sx = w[3, :m]
    sy = w[4, :m]
    n = 2 * m
    px = w[5]
    py = w[6]
    cx = 0.0  # the running sums of the steps, added to the first vertex (NumPy's order)
    cy = 0.0
    for j in range(n):
        px[j] = bx + cx
        py[j] = by + cy
        cx += sx[j] if j < m else -sx[j - m]
        cy += sy[j] if j < m else -sy[j - m]
    x_proj = _clip(b1, px.min(), px.max())
    y_low = np.inf
    y_high = -np.inf
    for j in range(n):
        q = (j + 1) % n
        if min(px[j], px[q]) <= x_proj <= max(px[j], px[q]):
            dx = px[q] - px[j]
            if dx != 0.0:
                t = _clip((x_proj - px[j]) / dx, 0.0, 1.0)
                yc = py[j] + t * (py[q] - py[j])
                y_low = min(y_low, yc)
                y_high = max(y_high, yc)
            else:
                y_low = min(y_low, min(py[j], py[q]))
                y_high = max(y_high, max(py[j], py[q]))
    return x_proj, _clip(b2, y_low, y_high)


@njit(cache=True, error_model="numpy")
def project_two_rows(c, d, b1, b2, lo, hi):
    """(b1', b2') of every row (hip-priority projection)."""
    s, m = c.shape
    x = np.empty(s)
    y = np.empty(s)
    w = np.empty((16, 2 * m))
    iw = np.empty((4, m), dtype=np.int64)
    for r in range(s):
        x[r], y[r] = _project(c[r], d[r], b1[r], b2[r], lo[r], hi[r], w, iw)
    return x, y


@njit(cache=True, error_model="numpy")
def _pinv2(g11, g12, g22):
    det = g11 * g22 - g12 * g12
    trace = g11 + g22
    full = det > 1e-12 * trace * trace
    if full:
        return g22 / det, -g12 / det, g11 / det, True
    if trace > 0.0:
        t2 = trace * trace
        return g11 / t2, g12 / t2, g22 / t2, False
    return 0.0, 0.0, 0.0, False


@njit(cache=True, error_model="numpy")
def _boundary(c, d, b1, b2, lo, hi, a, w, iw):
    """One row ON the zonotope's boundary (``_qp._boundary_two``); writes ``a``, returns ok."""
    m = c.size
    bx, by = _walk(c, d, lo, hi, w, iw)
    flip, order, sx, sy = iw[2], iw[0], w[3, :m], w[4, :m]
    n = 2 * m
    best = np.inf
    edge = 0
    t_e = 0.0
    cx = 0.0
    cy = 0.0
    for j in range(n):
        ex = sx[j] if j < m else -sx[j - m]
        ey = sy[j] if j < m else -sy[j - m]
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
    fraction = w[5, :m]
    for p in range(m):
        if first:
            tp = 1.0 if p < j else (t_e if p == j else 0.0)
        else:
            tp = 0.0 if p < j else (1.0 - t_e if p == j else 1.0)
        fraction[order[p]] = tp
    for i in range(m):
        wi = hi[i] - lo[i]
        a[i] = hi[i] - fraction[i] * wi if flip[i] == 1 else lo[i] + fraction[i] * wi
        if c[i] == 0.0 and d[i] == 0.0:
            a[i] = _clip(0.0, lo[i], hi[i])
    # generators parallel to the edge share it: a one-equality QP along it
    ex, ey = sx[j], sy[j]
    e_norm = np.hypot(ex, ey)
    parallel = iw[3]
    parallel[:] = 0
    count = 0
    for p in range(m):
        nrm = np.hypot(sx[p], sy[p])
        par = (abs(sx[p] * ey - sy[p] * ex) <= 1e-9 * nrm * e_norm) and nrm > 0.0
        if par or p == j:
            parallel[order[p]] = 1
            count += 1
    if count > 1:
        ux, uy = ex / e_norm, ey / e_norm
        along, lo_s, hi_s = w[6, :m], w[7, :m], w[8, :m]
        for i in range(m):
            along[i] = ux * c[i] + uy * d[i]
            lo_s[i] = lo[i] if parallel[i] == 1 else a[i]
            hi_s[i] = hi[i] if parallel[i] == 1 else a[i]
        _one(along, ux * b1 + uy * b2, lo_s, hi_s, a, w[9])
    eq_tol, box_tol = _tolerances(c, d, b1, b2, lo, hi)
    s1 = 0.0
    s2 = 0.0
    box = -np.inf
    for i in range(m):
        s1 += c[i] * a[i]
        s2 += d[i] * a[i]
        box = max(box, max(lo[i] - a[i], a[i] - hi[i]))
    for i in range(m):
        a[i] = min(max(a[i], lo[i]), hi[i])
    return max(abs(s1 - b1), abs(s2 - b2)) <= eq_tol and box <= box_tol


@njit(cache=True, error_model="numpy")
def boundary_two_rows(c, d, b1, b2, lo, hi):
    """(a, ok) of every row whose target lies on its zonotope's boundary."""
    s, m = c.shape
    a = np.empty((s, m))
    ok = np.empty(s, dtype=np.bool_)
    w = np.empty((16, 2 * m))
    iw = np.empty((4, m), dtype=np.int64)
    for r in range(s):
        ok[r] = _boundary(c[r], d[r], b1[r], b2[r], lo[r], hi[r], a[r], w, iw)
    return a, ok


@njit(cache=True, error_model="numpy")
def _newton(c, d, b1, b2, lo, hi, a, lam):
    """One row of the dual active-set Newton (``_qp._newton_two``); writes ``a``, ``lam``."""
    m = c.size
    eq_tol, _ = _tolerances(c, d, b1, b2, lo, hi)
    eq_tol *= NEWTON_ACCEPT
    g11a = 0.0
    g12a = 0.0
    g22a = 0.0
    for i in range(m):
        g11a += c[i] * c[i]
        g12a += c[i] * d[i]
        g22a += d[i] * d[i]
    p11, p12, p22, _ = _pinv2(g11a, g12a, g22a)
    l1 = p11 * b1 + p12 * b2
    l2 = p12 * b1 + p22 * b2
    converged = False
    for iteration in range(NEWTON_ITERATIONS + 1):
        r1 = b1
        r2 = b2
        s1 = 0.0
        s2 = 0.0
        for i in range(m):
            ai = _clip(l1 * c[i] + l2 * d[i], lo[i], hi[i])
            s1 += c[i] * ai
            s2 += d[i] * ai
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
            x = l1 * c[i] + l2 * d[i]
            if x > lo[i] and x < hi[i]:
                g11 += c[i] * c[i]
                g12 += c[i] * d[i]
                g22 += d[i] * d[i]
        mu = NEWTON_REGULARIZATION if g11 * g22 - g12 * g12 <= 1e-12 * (g11 + g22) ** 2 else 0.0
        p11, p12, p22, _ = _pinv2(g11 + mu * g11a, g12 + mu * g12a, g22 + mu * g22a)
        l1 += p11 * r1 + p12 * r2
        l2 += p12 * r1 + p22 * r2
    for i in range(m):
        a[i] = _clip(l1 * c[i] + l2 * d[i], lo[i], hi[i])
    lam[0] = l1
    lam[1] = l2
    return converged


@njit(cache=True, error_model="numpy")
def newton_two_rows(c, d, b1, b2, lo, hi):
    """(a, λ, converged) of every row (targets already projected)."""
    s, m = c.shape
    a = np.empty((s, m))
    lam = np.empty((s, 2))
    conv = np.empty(s, dtype=np.bool_)
    for r in range(s):
        conv[r] = _newton(c[r], d[r], b1[r], b2[r], lo[r], hi[r], a[r], lam[r])
    return a, lam, conv


@njit(cache=True, error_model="numpy")
def _enumerate(c, d, b1, b2, lo, hi, a, lam, w, iw):
    """One row by enumeration of the 3^M active sets (``_qp._enumerate_two``); writes a, λ."""
    m = c.size
    eq_tol, box_tol = _tolerances(c, d, b1, b2, lo, hi)
    n_sets = 3 ** m
    state = iw[1]
    cand = w[10, :m]
    best_obj = np.inf
    best_fb = np.inf
    best_ok = -1
    best_any = 0
    a_ok = w[11, :m]
    a_fb = w[12, :m]
    lam_ok = w[13, :2]
    lam_fb = w[14, :2]
    unique_ok = False
    unique_fb = False
    for k in range(n_sets):
        code = k
        for i in range(m - 1, -1, -1):  # itertools.product order: the last muscle varies fastest
            state[i] = code % 3
            code //= 3
        r1 = b1
        r2 = b2
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        for i in range(m):
            if state[i] == 0:
                r1 -= lo[i] * c[i]
                r2 -= lo[i] * d[i]
            elif state[i] == 2:
                r1 -= hi[i] * c[i]
                r2 -= hi[i] * d[i]
            else:
                g11 += c[i] * c[i]
                g12 += c[i] * d[i]
                g22 += d[i] * d[i]
        p11, p12, p22, full = _pinv2(g11, g12, g22)
        l1 = p11 * r1 + p12 * r2
        l2 = p12 * r1 + p22 * r2
        s1 = 0.0
        s2 = 0.0
        box = -np.inf
        obj = 0.0
        for i in range(m):
            if state[i] == 0:
                v = lo[i]
            elif state[i] == 2:
                v = hi[i]
            else:
                v = l1 * c[i] + l2 * d[i]
            cand[i] = v
            s1 += v * c[i]
            s2 += v * d[i]
            box = max(box, abs(v - 0.5 * (lo[i] + hi[i])) - 0.5 * (hi[i] - lo[i]))
            obj += v * v
        eq_v = max(abs(s1 - b1), abs(s2 - b2))
        if eq_v <= eq_tol and box <= box_tol:
            if obj < best_obj:
                best_obj, best_ok = obj, k
                a_ok[:] = cand
                lam_ok[0], lam_ok[1], unique_ok = l1, l2, full
        score = eq_v / eq_tol + max(box, 0.0) / box_tol
        if score < best_fb:
            best_fb, best_any = score, k
            a_fb[:] = cand
            lam_fb[0], lam_fb[1], unique_fb = l1, l2, full
    if best_ok >= 0:
        src, l_src, unique = a_ok, lam_ok, unique_ok
    else:
        src, l_src, unique = a_fb, lam_fb, unique_fb
    certified = 0.0
    for i in range(m):
        a[i] = _clip(src[i], lo[i], hi[i])
        certified = max(certified, abs(_clip(l_src[0] * c[i] + l_src[1] * d[i], lo[i], hi[i]) - a[i]))
    if unique and certified <= box_tol:
        lam[0], lam[1] = l_src[0], l_src[1]
    else:
        lam[0] = lam[1] = np.nan
    return best_any


@njit(cache=True, error_model="numpy")
def enumerate_two_rows(c, d, b1, b2, lo, hi):
    """(a, λ) of every row by enumeration (targets already projected)."""
    s, m = c.shape
    a = np.empty((s, m))
    lam = np.empty((s, 2))
    w = np.empty((16, 2 * m))
    iw = np.empty((4, m), dtype=np.int64)
    for r in range(s):
        _enumerate(c[r], d[r], b1[r], b2[r], lo[r], hi[r], a[r], lam[r], w, iw)
    return a, lam


@njit(cache=True, error_model="numpy")
def solve_two_rows(c, d, b1, b2, lo, hi, newton, boundary_beyond):
    """(a, λ, b1', b2') of every row of the hip + knee QP (``_qp._solve_two_equalities``).

    Project; a target moved by more than ``boundary_beyond`` (< 0: never) is solved on the
    boundary (λ NaN), the others by Newton (if ``newton``); what neither solves to its
    tolerances goes to the enumeration.
    """
    s, m = c.shape
    a = np.empty((s, m))
    lam = np.full((s, 2), np.nan)
    b1p = np.empty(s)
    b2p = np.empty(s)
    w = np.empty((16, 2 * m))
    iw = np.empty((4, m), dtype=np.int64)
    for r in range(s):
        b1p[r], b2p[r] = _two(c[r], d[r], b1[r], b2[r], lo[r], hi[r], newton, boundary_beyond, a[r], lam[r], w, iw)
    return a, lam, b1p, b2p


@njit(cache=True, error_model="numpy")
def _two(c, d, b1, b2, lo, hi, newton, boundary_beyond, a, lam, w, iw):
    """One row of the hip + knee QP; writes ``a`` and ``lam`` (NaN unless certified), returns
    the projected targets (b1', b2')."""
    x, y = _project(c, d, b1, b2, lo, hi, w, iw)
    lam[0] = lam[1] = np.nan
    done = False
    if newton:
        if boundary_beyond >= 0.0 and (abs(b1 - x) > boundary_beyond or abs(b2 - y) > boundary_beyond):
            done = _boundary(c, d, x, y, lo, hi, a, w, iw)
        else:
            done = _newton(c, d, x, y, lo, hi, a, lam)
    if not done:
        _enumerate(c, d, x, y, lo, hi, a, lam, w, iw)
    return x, y


@njit(cache=True, error_model="numpy")
def qp_row(active, passive, arm, target, lo, hi, knee_arm, knee_target, knee, tolerance, a, lam, w, iw):
    """One sample of ``_qp.static_optimization``: min Σ a² s.t. the hip (and, with ``knee``, the
    knee) balance Σ arm (A a + P) = target, lo ≤ a ≤ hi; writes ``a`` and ``lam`` (2,) (NaN
    where not feasible, λ₂ NaN without the knee). Returns (feasible, hip shortfall, hip moment,
    knee moment, knee residual) with the definitions of ``static_optimization``: feasible = the
    targets reachable and met to ``tolerance``; shortfall / knee residual = target − achieved
    where infeasible, else 0. ``w`` (16, 2M) float and ``iw`` (4, M) int64 are scratch.
    """
    m = active.size
    c = w[15, :m]
    d = w[15, m:]
    sp = 0.0
    for i in range(m):
        c[i] = arm[i] * active[i]
        sp += arm[i] * passive[i]
    b = target - sp
    if knee:
        skp = 0.0
        for i in range(m):
            d[i] = knee_arm[i] * active[i]
            skp += knee_arm[i] * passive[i]
        bk = knee_target - skp
        bp, bkp = _two(c, d, b, bk, lo, hi, True, tolerance, a, lam, w, iw)
        ok = abs(b - bp) <= tolerance and abs(bk - bkp) <= tolerance
    else:
        lam[0], bp = _one(c, b, lo, hi, a, w[9])
        lam[1] = np.nan
        ok = abs(b - bp) <= tolerance
    hip = 0.0
    knee_m = 0.0
    for i in range(m):
        f = active[i] * a[i] + passive[i]
        hip += arm[i] * f
        knee_m += knee_arm[i] * f
    hip_res = target - hip
    feasible = ok and abs(hip_res) <= tolerance
    knee_res = knee_target - knee_m
    if knee:
        feasible = feasible and abs(knee_res) <= tolerance
    if not feasible:
        lam[0] = lam[1] = np.nan
    return feasible, (0.0 if feasible else hip_res), hip, knee_m, (0.0 if feasible else knee_res)


@njit(cache=True, error_model="numpy")
def qp_rows(active, passive, arm, target, lo, hi, knee_arm, knee_target, knee, tolerance):
    """:func:`qp_row` of every row: (a, λ, feasible, shortfall, hip moment, knee moment, knee residual)."""
    s, m = active.shape
    a = np.empty((s, m))
    lam = np.empty((s, 2))
    feasible = np.empty(s, dtype=np.bool_)
    out = np.empty((4, s))
    w = np.empty((16, 2 * m))
    iw = np.empty((4, m), dtype=np.int64)
    for r in range(s):
        feasible[r], out[0, r], out[1, r], out[2, r], out[3, r] = qp_row(
            active[r], passive[r], arm[r], target[r], lo[r], hi[r], knee_arm[r], knee_target[r], knee, tolerance,
            a[r], lam[r], w, iw)
    return a, lam, feasible, out[0], out[1], out[2], out[3]
