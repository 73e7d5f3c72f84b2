"""The static optimization's compliant-tendon linearization, compiled and in blocks (issue 13).

:class:`SampleLinearization` evaluates :meth:`exotendon.muscle.CompliantLinearization.coefficients`
(A = F_max f_L f_V cos α, P = F_max f_PE cos α at the fiber state of a tendon force) over rows
(stiffness × cycle sample, muscles last) of the sweep, in blocks of cells that stay in cache: a
compiled (numba) stage reads the forces and writes the curves' arguments, the curves are evaluated
in place, a compiled stage writes the results. The arithmetic is the reference's, in its order,
so the coefficients are the same bits (tests/unit/test_fiber_jit.py).

:meth:`SampleLinearization.block` leaves a block's fiber state and curve values in buffers, for
the fused fixed-point step of :mod:`exotendon._so_jit` to finish. Two paths fill them:

* ``luo2022``: the curve set's arithmetic fused into the compiled stages (the basic operations
  between the transcendental functions, which stay NumPy's ``np.log1p``, ``np.power``,
  ``np.exp`` — the same bits as :mod:`exotendon._curve_blocks`, in fewer passes, and one
  ``np.exp`` call for both length curves);
  without pennation the block is compacted first: a cell at F = 0 takes its cycle sample's state
  at F = 0 (a table), and a cell with the cycle sample, muscle and force (the same bits) of an
  earlier cell of the block takes that cell's place — its state is a function of the three alone.
  At 1001 stiffnesses 85 % of the evaluated cells repeat one (rows at a bound: their forces do not
  depend on the stiffness), so the transcendental functions see 0.15 M cells, not 1.1 M;
* any other curve set: the evaluators of :func:`exotendon._curve_blocks.curve_blocks`.

Both give the same bits (tests/unit/test_so_kernel.py).

Examples
--------
>>> import numpy as np
>>> from exotendon.muscle import CompliantLinearization
>>> from exotendon.parameters import luo2022_subject
>>> m = luo2022_subject().arrays()
>>> lmt = (m.tendon_slack_length * 1.02 + m.optimal_fiber_length)[:, None] + np.zeros(5)
>>> q = CompliantLinearization.at(lmt, np.zeros((4, 5)), m)
>>> force = np.full((5, 4), 300.0)
>>> a, p = SampleLinearization(q, 5).coefficients(force, np.arange(5), np.arange(5))
>>> ref_a, ref_p = q.coefficients(force, np.arange(5))
>>> bool(np.array_equal(a, ref_a) and np.array_equal(p, ref_p))
True
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from ._curve_blocks import Luo2022Blocks, curve_blocks
from ._jit_scalars import hypot_exact, slack
from .curves import (
    LUO2022_FL_LENGTH_EXPONENT,
    LUO2022_FL_SHAPE_EXPONENT,
    LUO2022_FL_WIDTH,
    LUO2022_PE_RATE,
    LUO2022_PE_SCALE,
    LUO2022_TENDON_RATE,
    LUO2022_TENDON_SCALE,
)
from .muscle import MIN_FIBER_PROJECTION

__all__ = ["SampleLinearization", "FIBER_BLOCK", "BLOCK_CELLS", "PIN_OFFSET", "pin_step"]

#: Cells (row × muscle) per block (the values do not depend on it). Only a block's distinct
#: cells fill its buffers (``_luo_gather``: 15 % of the sweep's), so 2¹⁶ (16 384 rows, half of
#: the 1001-stiffness sweep's 33 100 distinct rows) keeps them in the 2nd-level cache, with fewer
#: Python calls than 2¹⁴: 4 % less CPU time at 1001 stiffnesses; 2¹⁷: 6 % more (2026-12-17).
BLOCK_CELLS = 2 ** 16
#: Static optimization: a fiber stalled on luo2022's passive step is pinned at l̃ = 1 − this.
PIN_OFFSET = 1e-9
_J = dict(cache=True, error_model="numpy", nogil=True)


@njit(**_J)
def _sample_force(force, rows, j0, j1, fmax, scale, out):
    """max(F / F_max, 0) / ``scale`` of rows ``rows[j0:j1]`` of ``force`` (S, M), flat in ``out``
    (``scale`` = 1: the normalized force; luo2022's 0.2: the argument of its log1p)."""
    m = force.shape[1]
    c = 0
    for j in range(j0, j1):
        r = rows[j]
        for i in range(m):
            f = slack(force[r, i] / fmax[i])
            out[c] = f if scale == 1.0 else f / scale
            c += 1


@njit(**_J)
def _sample_geometry(rows, j0, j1, sample, lmt, vmt, ls, l0, height, strain_scale, strain_c, rate, pennate, vmax,
                     fv_table, lnorm_b, cos_b, v_b, pe_b):
    """l̃, cos α of rows ``rows[j0:j1]`` from the curve strains ``strain_c`` / ``rate`` (ε = strain
    / strain scale), into ``v_b`` ṽ_qs = −cos α V_MT / V_max (pennation) or f_V(ṽ_qs) from
    ``fv_table``; with ``pe_b`` of non-zero size, luo2022's f_PE exp argument 5.31 (max(l̃, 1) − 1)."""
    m = lmt.shape[1]
    luo = pe_b.size > 0
    c = 0
    for j in range(j0, j1):
        s = sample[rows[j]]
        for i in range(m):
            strain = strain_c[c] / rate if luo else strain_c[c]
            x = lmt[s, i] - ls[i] * (1.0 + strain / strain_scale[i])
            x_min = MIN_FIBER_PROJECTION * l0[i]
            if x < x_min:
                x = x_min
            lm = hypot_exact(x, height[i])
            # x / lm: exactly 1 where lm = |x| = x > 0 (no pennation; NaN stays NaN), a division saved
            cos_a = x / lm if height[i] != 0.0 or x != x else 1.0
            cos_b[c] = cos_a
            lnorm = lm / l0[i]
            lnorm_b[c] = lnorm
            v_b[c] = -cos_a * vmt[s, i] / vmax[i] if pennate else fv_table[s, i]
            if luo:
                pe_b[c] = LUO2022_PE_RATE * (max(lnorm, 1.0) - 1.0)
            c += 1


@njit(**_J)
def _luo_gather(force, rows, j0, j1, sample, params, lmt, fv_table, skip, out, lmt_b, v_b, cell_params, where,
                seen_force, seen, stamp):
    """luo2022 without pennation, stage 1 of rows ``rows[j0:j1]``, compacted: each cell with a
    force ≠ 0 and not met before in the block (``skip``; else every cell) gets the next place, with
    max(F / F_max, 0) / 0.2 (its log1p argument) in ``out``, its L_MT, quasi-static f_V and muscle
    parameters (``params`` (5, M): L_s, strain scale, clamp, l0, F_max); ``where`` (cells) holds
    the place, or −1 − (s M + i) for a cell at F = 0 (its state is the cycle sample's at F = 0).
    A cell whose cycle sample, muscle and force (the same bits: == on a force ≠ 0) are those of
    an earlier cell of the block takes that cell's place: its state is a function of them alone
    (most such cells are rows at a bound, whose forces do not depend on the stiffness).
    ``seen_force`` (N · M) and ``seen`` (2, N · M) (place, block stamp) remember the last such
    place of each sample and muscle; ``stamp`` is the block's (a new one each call). Returns the
    places used."""
    m = force.shape[1]
    c = 0
    count = 0
    for j in range(j0, j1):
        r = rows[j]
        s = sample[r]
        for i in range(m):
            f = force[r, i]
            key = s * m + i
            if skip and f == 0.0:
                where[c] = -1 - key
            elif skip and seen[1, key] == stamp and seen_force[key] == f:
                where[c] = seen[0, key]
            else:
                out[count] = slack(f / params[4, i]) / LUO2022_TENDON_SCALE
                lmt_b[count] = lmt[s, i]
                v_b[count] = fv_table[s, i]
                for k in range(5):
                    cell_params[k, count] = params[k, i]
                where[c] = count
                seen_force[key] = f
                seen[0, key] = count
                seen[1, key] = stamp
                count += 1
            c += 1
    return count


@njit(**_J)
def _luo_geometry(log1p_b, lmt_b, ls, strain_scale, x_min, l0, lt_b, lm_b, lnorm_b, cos_b, pe_b):
    """luo2022 without pennation: :func:`_sample_geometry`'s arithmetic on flat cells (per-cell
    parameters tiled), a loop the compiler vectorizes: L_M = |x| = x > 0, so cos α = x / x = 1.
    Also L_T and L_M (``exotendon._fiber_jit``'s ``_geometry``, the same bits)."""
    for c in range(log1p_b.size):
        lt = ls[c] * (1.0 + log1p_b[c] / LUO2022_TENDON_RATE / strain_scale[c])
        x = lmt_b[c] - lt
        x = x_min[c] if x < x_min[c] else x
        lnorm = x / l0[c]
        lt_b[c] = lt
        lm_b[c] = x
        lnorm_b[c] = lnorm
        cos_b[c] = 1.0 if x == x else x
        pe_b[c] = LUO2022_PE_RATE * (max(lnorm, 1.0) - 1.0)


@njit(**_J)
def _flat_finish(fmax, fl_b, fpe_b, fv_b, cos_b, active, passive):
    """:func:`_sample_finish` on flat cells (``fmax`` tiled): A = max(F_max f_L f_V cos α, 0),
    P = F_max f_PE cos α."""
    for c in range(active.size):
        a = fmax[c] * fl_b[c] * fv_b[c] * cos_b[c]
        active[c] = 0.0 if a < 0.0 else a
        passive[c] = fmax[c] * fpe_b[c] * cos_b[c]


@njit(**_J)
def _luo_fl_middle(u):
    """|(l̃^0.87 − 1) / 0.39| in place (luo2022's f_L between its two powers)."""
    for c in range(u.size):
        u[c] = abs((u[c] - 1.0) / LUO2022_FL_WIDTH)


@njit(**_J)
def _luo_fl_negate(u):
    for c in range(u.size):
        u[c] = -u[c]


@njit(**_J)
def _luo_pe_finish(lnorm, e):
    """luo2022's f_PE = 0.0238 e where l̃ > 1, else 0 (the step at l̃ = 1), in place of ``e``."""
    for c in range(e.size):
        e[c] = LUO2022_PE_SCALE * e[c] if lnorm[c] > 1.0 else 0.0


class SampleLinearization:
    """:meth:`exotendon.muscle.CompliantLinearization.coefficients`, compiled and in blocks, into
    preallocated arrays (``lin`` is the linearization; rows are (stiffness × sample), muscles last).
    ``fused`` (default: for luo2022) selects the luo2022 path of :meth:`block`."""

    def __init__(self, lin: Any, n_rows: int, fused: bool | None = None) -> None:
        self.lin = lin
        self.curves = curve_blocks(lin.curves)
        self.fused = isinstance(self.curves, Luo2022Blocks) if fused is None else bool(fused)
        if self.fused and not isinstance(self.curves, Luo2022Blocks):
            raise ValueError(f"fused = True needs the luo2022 curves; got {self.curves.name!r}")
        m = lin.fmax.size
        self.pennate = lin.force_velocity is None
        self.fv_table = np.zeros((1, m)) if self.pennate else np.ascontiguousarray(lin.force_velocity)
        self.block_rows = max(1, BLOCK_CELLS // m)
        size = self.block_rows * m
        block = np.empty((12, size))
        self._buffers = dict(zip(("a", "lnorm", "cos", "vnorm", "fv", "fpe", "A", "P", "lt", "lm"), block[:10]))
        self._buffers["e"] = block[10:].reshape(-1)  # f_L | f_PE exp arguments (luo2022: one np.exp)
        #: :meth:`block` also leaves L_T and L_M (the flat luo2022 path without pennation)
        self.lengths = self.fused and not self.pennate
        self.active = np.empty((n_rows, m))
        self.passive = np.empty((n_rows, m))
        self._none = np.empty(0)
        # per-muscle parameters of the flat luo2022 geometry: L_s, strain scale, the clamp, l0, F_max
        self._params = np.array([lin.ls, lin.strain_scale, MIN_FIBER_PROJECTION * lin.l0, lin.l0, lin.fmax])
        self._fmax_tiles = None  # F_max per cell in block order, for the paths that do not compact (built on use)
        self._cell_params = np.empty((5, size))
        self._where = np.empty(size, dtype=np.int64)
        n_cells = lin.lmt.size  # each cycle sample and muscle: its last force and place in a block
        self._seen_force, self._seen, self._stamp = np.empty(n_cells), np.full((2, n_cells), -1, dtype=np.int64), 0
        self._identity = np.arange(size)
        self.zero = np.zeros((len(FIBER_BLOCK), 1))
        if self.lengths:  # each cycle sample's state at F = 0, (7, N · M)
            n = lin.lmt.shape[0]
            zero = np.empty((len(FIBER_BLOCK), n * m))
            for j0 in range(0, n, self.block_rows):
                j1 = min(j0 + self.block_rows, n)
                b = self.block(np.zeros((n, m)), np.arange(n), j0, j1, np.arange(n), skip=False)
                for v, key in enumerate(FIBER_BLOCK):
                    zero[v, j0 * m:j1 * m] = b[key]
            self.zero = zero

    def block(self, force: np.ndarray, rows: np.ndarray, j0: int, j1: int, sample: np.ndarray,
              skip: bool = True) -> dict[str, np.ndarray]:
        """The fiber state, curves and coefficients of rows ``rows[j0:j1]`` of ``force`` (S, M) (at
        most :attr:`block_rows` rows): buffers ``lnorm``, ``cos``, ``fl``, ``fpe``, ``fv``,
        ``active``, ``passive`` and (where :attr:`lengths`) ``lt``, ``lm``, overwritten by the
        next call. Cell c (row-major over (row, muscle)) is place ``where[c]`` of them, or, where
        ``where[c]`` < 0 (:attr:`lengths` and ``skip``: a cell at F = 0, a quarter of the sweep's,
        not evaluated again), place −1 − ``where[c]`` of ``zero`` (:data:`FIBER_BLOCK` (7,
        N · M), the state of each cycle sample and muscle at F = 0); :meth:`cells` expands."""
        q, m = self.lin, self.lin.fmax.size
        cells = (j1 - j0) * m
        buf = self._buffers
        where = self._identity[:cells]
        if self.lengths:  # luo2022 without pennation: compacted, then flat loops
            where = self._where[:cells]
            self._stamp += 1
            count = _luo_gather(force, rows, j0, j1, sample, self._params, q.lmt, self.fv_table, skip, buf["a"],
                                buf["fpe"], buf["vnorm"], self._cell_params, where, self._seen_force, self._seen,
                                self._stamp)
            a, e = buf["a"][:count], buf["e"]
            lnorm, cos, fv = buf["lnorm"][:count], buf["cos"][:count], buf["vnorm"][:count]
            fl, fpe = e[:count], e[count:2 * count]
            np.log1p(a, out=a)
            t = self._cell_params
            _luo_geometry(a, buf["fpe"][:count], t[0][:count], t[1][:count], t[2][:count], t[3][:count],
                          buf["lt"][:count], buf["lm"][:count], lnorm, cos, fpe)
            self._luo_curves(lnorm, fl, fpe, e[:2 * count])
            fmax = t[4][:count]
        else:
            count = cells
            a, e = buf["a"][:cells], buf["e"]
            lnorm, cos, vnorm = buf["lnorm"][:cells], buf["cos"][:cells], buf["vnorm"][:cells]
            fl = e[:cells]
            if self.fused:  # luo2022 with pennation (Luo2022Blocks' operations, in its order)
                fpe = e[cells:2 * cells]
                _sample_force(force, rows, j0, j1, q.fmax, LUO2022_TENDON_SCALE, a)
                np.log1p(a, out=a)
                _sample_geometry(rows, j0, j1, sample, q.lmt, q.mtu_velocity, q.ls, q.l0, q.height, q.strain_scale,
                                 a, LUO2022_TENDON_RATE, self.pennate, q.vmax, self.fv_table, lnorm, cos, vnorm, fpe)
                self._luo_curves(lnorm, fl, fpe, e[:2 * cells])
            else:
                b = buf["fpe"][:cells]
                _sample_force(force, rows, j0, j1, q.fmax, 1.0, a)
                self.curves.tendon_force_length_inverse(a, b)
                _sample_geometry(rows, j0, j1, sample, q.lmt, q.mtu_velocity, q.ls, q.l0, q.height, q.strain_scale,
                                 b, 1.0, self.pennate, q.vmax, self.fv_table, lnorm, cos, vnorm, self._none)
                self.curves.active_force_length(lnorm, fl)
                fpe = self.curves.passive_force_length(lnorm, buf["fpe"][:cells])
            fv = vnorm
            if self.pennate:
                fv = self.curves.force_velocity(vnorm, buf["fv"][:cells])
            if self._fmax_tiles is None:
                self._fmax_tiles = np.tile(q.fmax, self.block_rows)
            fmax = self._fmax_tiles[:cells]
        active, passive = buf["A"][:count], buf["P"][:count]
        _flat_finish(fmax, fl, fpe, fv, cos, active, passive)
        return {"lnorm": lnorm, "cos": cos, "fl": fl, "fpe": fpe, "fv": fv, "active": active, "passive": passive,
                "lt": buf["lt"][:count], "lm": buf["lm"][:count], "where": where, "zero": self.zero}

    @staticmethod
    def _luo_curves(lnorm: np.ndarray, fl: np.ndarray, fpe: np.ndarray, both: np.ndarray) -> None:
        """luo2022's f_L into ``fl`` and f_PE into ``fpe`` (holding its exp argument), ``both`` =
        the buffer of the two (one np.exp)."""
        np.power(lnorm, LUO2022_FL_LENGTH_EXPONENT, out=fl)
        _luo_fl_middle(fl)
        np.power(fl, LUO2022_FL_SHAPE_EXPONENT, out=fl)
        _luo_fl_negate(fl)
        np.exp(both, out=both)
        _luo_pe_finish(lnorm, fpe)

    def cells(self, b: dict[str, np.ndarray], key: str) -> np.ndarray:
        """Field ``key`` of :data:`FIBER_BLOCK` of a :meth:`block` result, one value per cell."""
        where = b["where"]
        values, zero = b[key], b["zero"][FIBER_BLOCK.index(key)]
        return np.where(where >= 0, values[np.maximum(where, 0)] if values.size else 0.0, zero[np.maximum(-1 - where, 0)])

    def coefficients(self, force: np.ndarray, rows: np.ndarray, sample: np.ndarray,
                     out: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(A, P) [N] of rows ``rows`` of ``force`` (S, M) at cycle samples ``sample[rows]``, shape
        (len(rows), M): into ``out``, or views of the instance's arrays (overwritten by the next call)."""
        active, passive = (self.active[:rows.size], self.passive[:rows.size]) if out is None else out
        for j0 in range(0, rows.size, self.block_rows):
            j1 = min(j0 + self.block_rows, rows.size)
            b = self.block(force, rows, j0, j1, sample)
            active[j0:j1] = self.cells(b, "active").reshape(j1 - j0, -1)
            passive[j0:j1] = self.cells(b, "passive").reshape(j1 - j0, -1)
        return active, passive


#: The keys of :meth:`SampleLinearization.block` that the fused step reads, in its order.
FIBER_BLOCK = ("active", "passive", "lt", "lm", "cos", "fl", "fpe")


def pin_step(linearize: SampleLinearization, rows: np.ndarray, force: np.ndarray, activation: np.ndarray,
             active: np.ndarray, passive: np.ndarray, sample: np.ndarray, store: tuple) -> np.ndarray:
    """Pin, in each of ``rows``, the muscle of largest consistency residual at the force where its
    fiber sits at l̃ = 1 − :data:`PIN_OFFSET` (just below luo2022's passive step), with the
    activation that the linearization there gives: a fixed point inside the jump. ``store`` =
    (lower, upper, pin_a, pin_p) arrays (S, M), updated in place. Returns the rows pinned
    (those where the muscle's tendon is taut there and the activation is in [0, 1])."""
    lower, upper, pin_a, pin_p = store
    q = linearize.lin
    err = np.abs(force[rows] - (active * activation[rows] + passive))
    i = np.argmax(err, axis=-1)
    s = sample[rows]
    l0, ls, h = q.l0[i], q.ls[i], q.height[i]
    lm = l0 * (1.0 - PIN_OFFSET)
    x = np.sqrt(np.maximum(lm * lm - h * h, 0.0))
    strain = (q.lmt[s, i] - x) / ls - 1.0
    f_pin = q.fmax[i] * q.curves.tendon_force_length(np.maximum(strain, 0.0) * q.strain_scale[i])
    trial = np.array(force[rows])
    trial[np.arange(rows.size), i] = f_pin
    a_lin, p_lin = linearize.coefficients(trial, np.arange(rows.size), s,
                                          out=(np.empty(trial.shape), np.empty(trial.shape)))
    a_i = a_lin[np.arange(rows.size), i]
    p_i = p_lin[np.arange(rows.size), i]
    a_pin = np.where(a_i > 0.0, (f_pin - p_i) / np.where(a_i > 0.0, a_i, 1.0), np.nan)
    ok = (strain > 0.0) & np.isfinite(a_pin) & (a_pin >= 0.0) & (a_pin <= 1.0)
    r, m = rows[ok], i[ok]
    lower[r, m] = upper[r, m] = a_pin[ok]
    pin_a[r, m], pin_p[r, m] = a_i[ok], p_i[ok]
    return r
