"""The static optimization's final state, evaluated only where it differs from the slack spring's
(issue 13).

The sweep's rows where the spring is slack (M_J = 0) pose the J = 0 problem of their cycle sample,
so their forces are stiffness row 0's, bit for bit (``source`` maps each stiffness × sample to its
distinct row). The compliant inverse dynamics at the final forces is pointwise except for the
fiber velocity, a periodic fourth-order difference over the samples s − 2 … s + 2
(:func:`exotendon.numerics.periodic_derivative`). So in stiffness row r every sample whose five
stencil samples are all slack has exactly row 0's state: :func:`final_state` copies it, and
evaluates only row 0 and the engaged windows ± 2 samples (about a third of the sweep's cells),
from the fiber state each distinct row kept at its last linearization (``store``, which was at its
final forces). The arithmetic is that of :meth:`exotendon._fiber_jit.FiberPass.state` in its
order, and the copies to the (K, M, N) results (forces, QP activations, hip moments) are fused
into the same pass, so the results are the same bits as the full pass (tests/unit/test_so_kernel.py).

Examples
--------
>>> import numpy as np
>>> source = np.array([0, 1, 2, 3, 4, 5,  0, 1, 2, 3, 6, 5])  # K = 2, N = 6: one engaged cell
>>> slot = np.empty(12, dtype=np.int64)
>>> int(_needed(source, 2, 6, slot)), slot[6:].tolist()  # row 1: samples 2 … 0 (periodic) needed
(11, [6, -1, 7, 8, 9, 10])
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from . import _so_jit as _so
from ._fiber_jit import FiberState
from .muscle import ACTIVE_MULTIPLIER_FLOOR

__all__ = ["final_state"]

_J = dict(cache=True, error_model="numpy", nogil=True)


@njit(**_J)
def _needed(source, k, n, slot):
    """``slot`` (K·N): the place of stiffness r, sample s among the cells evaluated (row 0, and
    in rows r > 0 the samples whose stencil s − 2 … s + 2, periodic, meets an engaged row, i.e. a
    ``source`` ≥ N), else −1. Returns the number of places."""
    count = 0
    for s in range(n):
        slot[s] = count
        count += 1
    for r in range(1, k):
        base = r * n
        for s in range(n):
            slot[base + s] = -1
        for s in range(n):  # each engaged sample marks its stencil's samples (no modulo in the loop)
            if source[base + s] >= n:
                for d in range(-2, 3):
                    t = s + d
                    t = t + n if t < 0 else (t - n if t >= n else t)
                    slot[base + t] = 0
        for s in range(n):
            if slot[base + s] == 0:
                slot[base + s] = count
                count += 1
    return count


@njit(**_J)
def _velocities(source, slot, r0, r1, n, lm, fd4, step, vmax, vm_out, vnorm_out):
    """Fiber velocity (fd4 of L_M over the cycle, :func:`exotendon._fiber_jit._fd4_at`'s terms in
    its order, / step) and ṽ = −V_M / V_max of the evaluated cells of stiffness rows r0 … r1 − 1,
    from the distinct rows' L_M ``lm`` (S, M); place p, muscle i at p·M + i."""
    m = lm.shape[1]
    a0, a1, a2, a3 = fd4[0], fd4[1], fd4[2], fd4[3]
    for r in range(r0, r1):
        base = r * n
        for s in range(n):
            p = slot[base + s]
            if p < 0:
                continue
            s2, s1 = source[base + (s - 2) % n], source[base + (s - 1) % n]
            t1, t2 = source[base + (s + 1) % n], source[base + (s + 2) % n]
            for i in range(m):
                vm = (a0 * lm[s2, i] + a1 * lm[s1, i] + a2 * lm[t1, i] + a3 * lm[t2, i]) / step
                vm_out[p * m + i] = vm
                vnorm_out[p * m + i] = -vm / vmax[i]


@njit(**_J)
def _finish(source, slot, r0, r1, store, force, activation_rows, arm, fmax, vmax, vmt, vm_b, fv_b, fme_b, flags,
            values, tolerance, out, results, flag_out, value_out, in_bounds):
    """Stiffness rows r0 … r1 − 1 (row 0 before any other). Evaluated cells:
    :func:`exotendon._fiber_jit._state_finish`'s arithmetic at the distinct
    row's stored state (``store`` (5, S, M): L_T, L_M, cos α, f_L, f_PE) into ``out`` (7, K, M,
    N); other cells: stiffness row 0's (there the forces are row 0's too). Also ``results`` (3,
    K, M, N) = (force, QP activation, ``arm`` × force), the (K, N) gathers of ``flags`` and
    ``values`` (V, S), and ``in_bounds``: every muscle's activation within [−tolerance, 1 +
    tolerance] (NaN: False)."""
    m = out.shape[2]
    n = out.shape[3]
    for r in range(r0, r1):
        base = r * n
        for s in range(n):  # AND over the muscles below; stiffness row 0's where copied
            in_bounds[r, s] = True if slot[base + s] >= 0 else in_bounds[0, s]
        # each cell written once: stiffness row 0's (r > 0 and not evaluated), or evaluated
        for i in range(m):
            for s in range(n):
                p = slot[base + s]
                if p < 0:
                    for f in range(7):
                        out[f, r, i, s] = out[f, 0, i, s]
                    for f in range(3):
                        results[f, r, i, s] = results[f, 0, i, s]
                    continue
                src = source[base + s]
                ft = force[src, i]
                results[0, r, i, s] = ft
                results[1, r, i, s] = activation_rows[src, i]
                results[2, r, i, s] = arm[i, s] * ft
                c = p * m + i
                cos_a = store[2, src, i]
                d = store[3, src, i] * fv_b[c]
                d = ACTIVE_MULTIPLIER_FLOOR if abs(d) < ACTIVE_MULTIPLIER_FLOOR else d
                a = (ft / cos_a - fmax[i] * store[4, src, i]) / (fmax[i] * d)
                out[0, r, i, s] = a
                out[1, r, i, s] = store[0, src, i]
                out[2, r, i, s] = store[1, src, i]
                out[3, r, i, s] = vm_b[c]
                out[4, r, i, s] = -(ft / cos_a) * vm_b[c]
                out[5, r, i, s] = -ft * vmt[i, s]
                out[6, r, i, s] = (0.0 if a < 0.0 else a) * fmax[i] * vmax[i] * fme_b[c]
                if not (a >= -tolerance and a <= 1.0 + tolerance):
                    in_bounds[r, s] = False
        for s in range(n):
            src = source[base + s]
            flag_out[r, s] = flags[src]
            for v in range(values.shape[0]):
                value_out[v, r, s] = values[v, src]


def final_state(fibers: Any, store: np.ndarray, source: np.ndarray, force: np.ndarray, activation: np.ndarray,
                arm: np.ndarray, flags: np.ndarray, values: np.ndarray, tolerance: float, threads: int = 1,
                run: Callable[..., Any] | None = None) -> dict[str, Any]:
    """The static optimization's (K, M, N) results from its distinct rows.

    ``fibers`` is the model's :class:`~exotendon._fiber_jit.FiberPass` (its parameters, curves and
    fd4 weights), ``store`` (5, S, M) each distinct row's L_T, L_M, cos α, f_L, f_PE at its final
    forces ``force`` (S, M) [N] (compliant tendon, luo2022 without pennation; else of size 0: the
    whole inverse dynamics at the copied forces, :meth:`~exotendon._fiber_jit.FiberPass.state`),
    ``activation`` (S, M) its QP activations, ``source`` (K·N) the distinct row of each
    stiffness × sample, ``arm`` (M, N) [m] the hip moment arms, ``flags`` (S,) and ``values``
    (V, S) per-row results to gather and ``tolerance`` the activation bound's. Returns
    ``results`` (3, K, M, N): forces [N], QP activations, hip moments [N·m]; ``state``
    (:class:`~exotendon._fiber_jit.FiberState`), ``flags`` and ``values`` (K, N), (V, K, N), and
    ``in_bounds`` (K, N). With ``threads`` > 1, stiffness rows 1 … K − 1 (row 0, which they copy,
    first) are split into as many contiguous ranges, run by ``run(task, ranges, report)``
    (:func:`exotendon._sweep_kernel.run_parts`: ``task(range, report)`` for each, at once).
    """
    m, n = fibers.vmt.shape
    k = source.size // n
    arm = np.ascontiguousarray(arm, dtype=float)  # a model's arms may be F-ordered: one compiled signature
    flag_out, value_out = np.empty((k, n), dtype=bool), np.empty((values.shape[0], k, n))
    if store.shape[0] == 0:
        results = np.empty((3, k, m, n))
        _so.scatter(source, force, activation, arm, flags, values, results, flag_out, value_out)
        with np.errstate(all="ignore"):
            state = fibers.state(results[0])
        return {"results": results, "state": state, "flags": flag_out, "values": value_out,
                "in_bounds": _so.in_bounds(state.activation, tolerance)}
    slot = np.empty(k * n, dtype=np.int64)
    count = _needed(source, k, n, slot)
    # each stiffness row's first place (the places are numbered row after row)
    start = np.zeros(k + 1, dtype=np.int64)
    np.cumsum(np.count_nonzero(slot.reshape(k, n) >= 0, axis=1), out=start[1:])
    vm, vnorm, fv, fme = np.empty((4, count * m))
    # one allocation for the ten (K, M, N) arrays: above 4 MiB NumPy asks for huge pages
    both = np.empty((10, k, m, n))
    out, results = both[:7], both[7:]
    in_bounds = np.empty((k, n), dtype=bool)

    def rows(bounds: tuple[int, int], report: Any = None) -> None:
        r0, r1 = bounds
        cells = slice(start[r0] * m, start[r1] * m)
        _velocities(source, slot, r0, r1, n, store[1], fibers.fd4, fibers.step, fibers.vmax, vm, vnorm)
        with np.errstate(all="ignore"):
            fibers.curves.force_velocity(vnorm[cells], fv[cells])
            fibers.curves.metabolic_rate(vnorm[cells], fme[cells])
        _finish(source, slot, r0, r1, store, force, activation, arm, fibers.fmax, fibers.vmax, fibers.vmt, vm, fv,
                fme, flags, values, float(tolerance), out, results, flag_out, value_out, in_bounds)

    rows((0, 1))
    threads = max(1, min(int(threads), k - 1)) if run is not None else 1
    edges = [1 + (t * (k - 1)) // threads for t in range(threads + 1)]
    ranges = [(a, b) for a, b in zip(edges[:-1], edges[1:]) if b > a]
    if len(ranges) > 1:
        run(rows, ranges, lambda stage, within: None)
    elif ranges:
        rows(ranges[0])
    return {"results": results, "state": FiberState(*out), "flags": flag_out, "values": value_out,
            "in_bounds": in_bounds}
