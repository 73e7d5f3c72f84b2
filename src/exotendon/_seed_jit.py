"""Compiled (numba) stages of the seed iteration of the stiffness sweep (issue 13), used by
:mod:`exotendon._seed_iteration`.

The seed fixed point (``_sweep_kernel.seed_kernel``) moves only some of the (K, M, N) cells
(stiffness × muscle × cycle sample) from the calibration's state: at the samples where the spring
is slack the rule keeps the baseline, so about two thirds of the forces stay the calibration's
at every stiffness. Every cell's fiber state is therefore held as "the J = 0 state" (a
J-independent (M, N) template, computed once per model) until its force moves, and only the
moved cells, and the cells within the fd4 stencil of their fiber velocity, are evaluated, kept in
flat per-cell arrays that are written only there (``flags`` says which are valid).

Each stage is one pass over a compact list of cells; the curves are evaluated between the stages
by :mod:`exotendon._curve_blocks` (NumPy's transcendental functions, the reference's bits). The
arithmetic of every cell is that of :mod:`exotendon._fiber_jit`'s passes (``FiberPass.state``, the
former ``SeedRange``), in the same order, so the state of a cell is the same function of the same
forces: the same bits (tests/unit/test_seed_kernel.py).

Cells are flat indices (r·M + i)·N + n of C-contiguous (K, M, N) arrays.
"""

from __future__ import annotations


from numba import njit

from ._jit_scalars import fiber_at
from ._jit_scalars import slack as nonnegative  # slack_fill's argument is named slack

from .muscle import ACTIVE_MULTIPLIER_FLOOR, MIN_FIBER_PROJECTION

__all__ = ["MOVED", "VELOCITY", "BAD_KNOWN", "BAD", "slack_fill", "unique_moved", "unique_geometry",
           "scatter_moved", "velocity_cells", "range_cells", "finish_cells", "finish_velocity_cells",
           "metabolic_list"]

#: ``flags`` bits of a cell: its own force-dependent state (L_T, L_M, cos α, f_L, f_PE) is stored ...
MOVED = 1
#: ... its own fiber velocity and f_V ...
VELOCITY = 2
#: ... its activation's violation of [0, 1] is known (else the template's) ...
BAD_KNOWN = 4
#: ... and it is outside [0, 1] by more than the tolerance (or NaN).
BAD = 8

_J = dict(cache=True, error_model="numpy", nogil=True)


@njit(inline="always", **_J)
def _floored(fl, fv):
    d = fl * fv
    return ACTIVE_MULTIPLIER_FLOOR if abs(d) < ACTIVE_MULTIPLIER_FLOOR else d


@njit(inline="always", **_J)
def _wrap(t, n):
    """t modulo n (periodic sample index) for t in [−2, n + 1]."""
    return t if 0 <= t < n else t % n


@njit(**_J)
def slack_fill(rows, m_j, dirty, slack, fmax, moment, force, shortfall, branch, change, nans, moved_list, normalized,
               cert, given):
    """First iteration: mark the samples of ``rows`` with a spring moment ``dirty`` (for the rule)
    and give the others (M_J = 0) the rule's result at the calibration's state (the same inputs
    at every stiffness, so the same result): ``slack`` = (moments, forces (M, N), shortfall,
    branch, force change from the calibration's, number of NaN forces (N,), moved (M, N): force ≠
    the calibration's), which also start ``change`` and ``nans`` (K,); the cells whose force moved
    into ``moved_list`` (4, ·) with F / F_max into ``normalized``; the rule's certificate and
    extensor shares of those samples (``slack``'s last two) into ``cert`` (K, N) and ``given``
    (K, ·, N) (``seed_pass``: not recomputed while their bounds allow). Returns their number."""
    moment0, force0, shortfall0, branch0, e0, nan0, moved0, cert0, given0 = slack
    _, m, n = moment.shape
    moved = 0
    for r in rows:
        # only the slack samples get the slack result: the rule writes every other sample's
        # moments and forces (all of them are dirty, none certified yet)
        for i in range(m):
            for s in range(n):
                if m_j[r, s] == 0.0:
                    moment[r, i, s] = moment0[i, s]
                    force[r, i, s] = force0[i, s]
        worst = 0.0
        count = 0
        for s in range(n):
            if m_j[r, s] != 0.0:
                dirty[r, s] = True
                continue
            for i in range(m):
                if moved0[i, s]:  # a baseline clipped at the calibration's state (rare)
                    moved_list[0, moved] = (r * m + i) * n + s
                    moved_list[1, moved] = i
                    moved_list[2, moved] = s
                    moved_list[3, moved] = r
                    normalized[moved] = nonnegative(force0[i, s] / fmax[i])
                    moved += 1
            shortfall[r, s] = shortfall0[s]
            branch[r, s] = branch0[s]
            cert[r, s] = cert0[s]
            for k in range(given0.shape[0]):
                given[r, k, s] = given0[k, s]
            e = e0[s]
            if e > worst or e != e:
                worst = e
            count += nan0[s]
        change[r] = worst
        nans[r] = count
    return moved


@njit(**_J)
def unique_moved(mus, aux, c0, c1, values, n, seen_value, seen, stamp, u_values, u_cells, place):
    """The distinct (muscle, sample, F / F_max) of the moved cells c0:c1 (``mus``, ``aux``: their
    muscles and samples, ``values`` their F / F_max): each gets the next place, its value in
    ``u_values`` and its muscle and sample in ``u_cells`` (2, ·); ``place`` (c1 − c0) the place
    of each cell. A cell's fiber state is a function of its muscle, sample and force alone, so a
    cell with the same three as an earlier one of the block (the same bits: == on a value that
    is not NaN; ``slack`` made −0 +0) takes its place: at 1001 stiffnesses 190 000 moved cells
    have 24 000 distinct ones (rows at a bound share their forces). ``seen_value`` (M · N) and
    ``seen`` (2, M · N) (place, block ``stamp``) remember each muscle and sample's last place.
    Returns the number of places."""
    count = 0
    for c in range(c0, c1):
        i, s = mus[c], aux[c]
        key = i * n + s
        v = values[c]
        if seen[1, key] == stamp and seen_value[key] == v:
            place[c - c0] = seen[0, key]
            continue
        u_values[count] = v
        u_cells[0, count] = i
        u_cells[1, count] = s
        seen_value[key] = v
        seen[0, key] = count
        seen[1, key] = stamp
        place[c - c0] = count
        count += 1
    return count


@njit(**_J)
def unique_geometry(u_cells, count, strain_c, compliant, lmt, ls, l0, height, strain_scale, lt_b, lm_b, cos_b,
                    lnorm_b):
    """L_T, L_M, cos α and l̃ of the first ``count`` places of :func:`unique_moved` from the curve
    strains ``strain_c`` (compliant tendon; rigid: L_T = L_s), into the block buffers."""
    for p in range(count):
        i, s = u_cells[0, p], u_cells[1, p]
        lt = ls[i] * (1.0 + strain_c[p] / strain_scale[i]) if compliant else ls[i]
        x, lm = fiber_at(lmt[i, s] - lt, MIN_FIBER_PROJECTION * l0[i], height[i])
        lt_b[p] = lt
        lm_b[p] = lm
        cos_b[p] = x / lm
        lnorm_b[p] = lm / l0[i]


@njit(**_J)
def scatter_moved(cells, c0, c1, place, lt_b, lm_b, cos_b, fl_b, fpe_b, flags, lt_all, lm_all, cos_all, fl_all,
                  fpe_all):
    """The state of each moved cell c0:c1 (flat index ``cells``) from its place (``place``) in the
    block buffers into the flat per-cell arrays, and its ``MOVED`` flag."""
    for c in range(c0, c1):
        cell, p = cells[c], place[c - c0]
        lt_all[cell] = lt_b[p]
        lm_all[cell] = lm_b[p]
        cos_all[cell] = cos_b[p]
        fl_all[cell] = fl_b[p]
        fpe_all[cell] = fpe_b[p]
        flags[cell] |= MOVED


@njit(**_J)
def velocity_cells(moved_list, moved, iteration, stamp, flags, compliant, lm_all, lm0, cos_all, cos0, vmt, vmax, fd4,
                   step, vm_all, ever_list, n_ever, velocity_list, vnorm, cover):
    """The cells whose fiber velocity can have changed: within the fd4 stencil s − 2 … s + 2 of a
    moved cell (rigid tendon: the cell itself), once each (``stamp`` = ``iteration``). Their
    fiber velocity (periodic fd4 derivative of L_M, ``lm_all`` (every cell's); rigid: cos α V_MT) into
    ``vm_all``, flat index,
    muscle, sample and row into the rows of ``velocity_list`` (4, ·), ṽ = −V_M / V_max into
    ``vnorm``; a cell evaluated for the first time is appended to ``ever_list`` (4, ·) from
    ``n_ever``. The moved cells are ``moved_list`` (4, ·) (flat index, muscle, sample, row; no
    integer division per cell: it cost more than the arithmetic). Returns (their number, the new
    length of ``ever_list``).

    The moved cells of a row come mostly in runs of consecutive samples, whose stencils overlap:
    each muscle keeps the interval of (unwrapped) samples s − 2 … s + 2 of its row already
    stamped (``cover`` (2, M) int64 scratch), and only the rest of a stencil is looked up (the stamps
    still decide)."""
    m, n = lm0.shape
    a0, a1, a2, a3 = fd4[0], fd4[1], fd4[2], fd4[3]
    reach = 2 if compliant else 0
    count = 0
    lo_cov, hi_cov = cover[0], cover[1]  # per muscle: samples lo_cov ... hi_cov of the row are stamped
    row = -1
    for c in range(moved):
        cell, i, s, r = moved_list[0, c], moved_list[1, c], moved_list[2, c], moved_list[3, c]
        if r != row:
            row = r
            for k in range(m):
                hi_cov[k] = -1 - 2 * reach - 2
                lo_cov[k] = 0
        base = cell - s  # the row-muscle's sample 0
        first, last = s - reach, s + reach
        if lo_cov[i] <= first <= hi_cov[i] + 1:  # the stencil extends the stamped interval
            start = max(first, hi_cov[i] + 1)
            hi_cov[i] = max(hi_cov[i], last)
        else:
            start = first
            lo_cov[i], hi_cov[i] = first, last
        for d in range(start, last + 1):
            t = _wrap(d, n)
            vc = base + t
            if stamp[vc] == iteration:
                continue
            stamp[vc] = iteration
            if compliant:  # L_M of the stencil (``lm_all`` holds every cell's: its own or the template's)
                if 2 <= t < n - 2:
                    y0, y1, y2, y3 = lm_all[vc - 2], lm_all[vc - 1], lm_all[vc + 1], lm_all[vc + 2]
                else:
                    y0, y1 = lm_all[base + _wrap(t - 2, n)], lm_all[base + _wrap(t - 1, n)]
                    y2, y3 = lm_all[base + _wrap(t + 1, n)], lm_all[base + _wrap(t + 2, n)]
                vm = (a0 * y0 + a1 * y1 + a2 * y2 + a3 * y3) / step
            else:
                cos_a = cos_all[vc] if flags[vc] & MOVED else cos0[i, t]
                vm = cos_a * vmt[i, t]
            vm_all[vc] = vm
            if not flags[vc] & VELOCITY:
                flags[vc] |= VELOCITY
                ever_list[0, n_ever] = vc
                ever_list[1, n_ever] = i
                ever_list[2, n_ever] = t
                ever_list[3, n_ever] = r
                n_ever += 1
            velocity_list[0, count] = vc
            velocity_list[1, count] = i
            velocity_list[2, count] = t
            velocity_list[3, count] = r
            vnorm[count] = -vm / vmax[i]
            count += 1
    return count, n_ever


@njit(**_J)
def range_cells(velocity_list, c0, c1, fv_b, force, flags, fl_all, fpe_all, cos_all, fv_all, fl0, fpe0, cos0, bad0,
                fmax, plain, tolerance, high, dirty, bad_count):
    """At the velocity cells c0:c1 of ``velocity_list`` (f_V in ``fv_b``): F(a = 1) = cos α F_max
    (f_PE + f_L f_V) into ``high`` (``plain``, or only lowered; ``dirty`` (K, N) marks a sample
    whose bound changed), f_V into ``fv_all``, and whether the activation of its force is outside
    [0, 1] by more than ``tolerance`` (NaN: outside) into ``flags``, with each row's number of
    such cells in ``bad_count`` (K,)."""
    for c in range(c0, c1):
        cell, i, s, r = velocity_list[0, c], velocity_list[1, c], velocity_list[2, c], velocity_list[3, c]
        fv = fv_b[c - c0]
        fv_all[cell] = fv
        own = flags[cell] & MOVED
        cos_a = cos_all[cell] if own else cos0[i, s]
        fl = fl_all[cell] if own else fl0[i, s]
        fpe = fpe_all[cell] if own else fpe0[i, s]
        scale = cos_a * fmax[i]
        passive = scale * fpe
        active = scale * _floored(fl, fv)
        hi = passive + active
        a = (force[cell] - passive) / active
        old = high[cell]
        if plain or hi < old or hi != hi:
            if not hi == old:
                dirty[r, s] = True
            high[cell] = hi
        v = max(-a, a - 1.0) if a == a else a
        bad = not v <= tolerance
        f = flags[cell]
        was = (f & BAD) != 0 if f & BAD_KNOWN else bad0[i, s]
        if bad != was:
            bad_count[r] += 1 if bad else -1
        flags[cell] = (f | BAD_KNOWN | BAD) if bad else ((f | BAD_KNOWN) & ~BAD)


@njit(**_J)
def metabolic_list(ever_list, count, vm_all, vmax, vnorm):
    """ṽ = −V_M / V_max of the first ``count`` cells of ``ever_list`` (those with their own fiber
    velocity)."""
    for c in range(count):
        vnorm[c] = -vm_all[ever_list[0, c]] / vmax[ever_list[1, c]]


@njit(inline="always", **_J)
def _finish(ft, cos_a, fpe, fl, fv, vm, fme, fmax, vmax, vmt):
    """The inverse dynamics' activation, fiber power, MTU power and metabolic power at one cell
    (``_fiber_jit``'s final stage: b = (F/cos α − F_max f_PE)/(F_max f_L f_V), P_ME = max(b, 0)
    F_max V_max f_ME)."""
    a = (ft / cos_a - fmax * fpe) / (fmax * _floored(fl, fv))
    return a, -(ft / cos_a) * vm, -ft * vmt, (0.0 if a < 0.0 else a) * fmax * vmax * fme


#: rows of the template (12, M, N): the calibration's state (the reported fields, then the
#: per-cell quantities the stages read)
T_ACTIVATION, T_TENDON, T_FIBER, T_VELOCITY, T_FIBER_POWER, T_MTU_POWER, T_METABOLIC, T_COS, T_FL, T_FPE, T_FV, \
    T_FME = range(12)


@njit(**_J)
def finish_cells(force, shortfall, flags, cos_all, fl_all, fpe_all, template, fmax, vmax, vmt, balance_tolerance,
                 activation_tolerance, activation, fiber_power, mtu_power, metabolic, feasible, tendon_length,
                 fiber_velocity):
    """The activation and powers of every cell (K, M, N) but those with their own fiber velocity
    (:func:`finish_velocity_cells`): the ``template``'s (12, M, N) where nothing moved, else
    computed at the cell's force and own length state (L_M is in the state's array already: the
    calibration's, or the cell's own where it moved); the ``template``'s L_T into ``tendon_length``
    where the cell did not move and its V_M into ``fiber_velocity`` where the cell has no fiber
    velocity of its own (the others were written by the iteration: each array written once per
    cell, not filled first and overwritten); and ``feasible`` (K, N) = |shortfall| ≤
    ``balance_tolerance`` and those activations in [0, 1] to ``activation_tolerance``."""
    k, m, n = force.shape
    lo, hi = -activation_tolerance, 1.0 + activation_tolerance
    for r in range(k):
        for s in range(n):
            feasible[r, s] = abs(shortfall[r, s]) <= balance_tolerance
        for i in range(m):
            c0 = (r * m + i) * n
            for s in range(n):
                cell = c0 + s
                f = flags[cell]
                if not f & MOVED:
                    tendon_length[r, i, s] = template[T_TENDON, i, s]
                if f & VELOCITY:
                    continue
                fiber_velocity[r, i, s] = template[T_VELOCITY, i, s]
                if f & MOVED:
                    a, p_f, p_mtu, p_me = _finish(force[r, i, s], cos_all[cell], fpe_all[cell], fl_all[cell],
                                                  template[T_FV, i, s], template[T_VELOCITY, i, s],
                                                  template[T_FME, i, s], fmax[i], vmax[i], vmt[i, s])
                else:
                    a, p_f = template[T_ACTIVATION, i, s], template[T_FIBER_POWER, i, s]
                    p_mtu, p_me = template[T_MTU_POWER, i, s], template[T_METABOLIC, i, s]
                activation[r, i, s] = a
                fiber_power[r, i, s] = p_f
                mtu_power[r, i, s] = p_mtu
                metabolic[r, i, s] = p_me
                if not (a >= lo and a <= hi):
                    feasible[r, s] = False


@njit(**_J)
def finish_velocity_cells(ever_list, count, fme_b, force, flags, cos_all, fl_all, fpe_all, fv_all, template, fmax,
                          vmax, vmt, activation_tolerance, activation, fiber_velocity, fiber_power, mtu_power,
                          metabolic, feasible):
    """:func:`finish_cells` for the first ``count`` cells of ``ever_list`` (those with their own
    fiber velocity, in ``fiber_velocity``, f_V in ``fv_all``), f_ME in ``fme_b``."""
    lo, hi = -activation_tolerance, 1.0 + activation_tolerance
    flat_force, flat_vm = force.reshape(-1), fiber_velocity.reshape(-1)
    flat_a, flat_pf = activation.reshape(-1), fiber_power.reshape(-1)
    flat_mtu, flat_me = mtu_power.reshape(-1), metabolic.reshape(-1)
    for c in range(count):
        cell, i, s, r = ever_list[0, c], ever_list[1, c], ever_list[2, c], ever_list[3, c]
        if flags[cell] & MOVED:
            cos_a, fl, fpe = cos_all[cell], fl_all[cell], fpe_all[cell]
        else:
            cos_a, fl, fpe = template[T_COS, i, s], template[T_FL, i, s], template[T_FPE, i, s]
        a, p_f, p_mtu, p_me = _finish(flat_force[cell], cos_a, fpe, fl, fv_all[cell], flat_vm[cell], fme_b[c],
                                      fmax[i], vmax[i], vmt[i, s])
        flat_a[cell] = a
        flat_pf[cell] = p_f
        flat_mtu[cell] = p_mtu
        flat_me[cell] = p_me
        if not (a >= lo and a <= hi):
            feasible[r, s] = False
