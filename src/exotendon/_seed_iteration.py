"""The seed iteration's state of the stiffness sweep (issue 13): the bounded rule, the forces, and
the fiber state evaluated only where the forces moved, for ``_sweep_kernel.seed_kernel``.

:class:`SeedRule` holds what does not depend on the stiffness (once per model): the rule's
inputs, the calibration's fiber state at its own forces cell by cell (:class:`SeedTemplate`,
the state every other cell starts from, with its a = 1 force) and the rule's result at the
samples where the spring is slack. :class:`SeedState` is the iteration of one block of stiffness
rows (rows are independent; the kernel runs each block to its end): :meth:`SeedState.rule` (the
bounded rule at the samples whose bounds changed, with the new forces, each row's force change
and the list of moved cells), :meth:`SeedState.evaluate` (the fiber state of the moved cells,
once per distinct muscle, sample and force of a block of them: rows at a bound share their
forces across stiffnesses, 190 000 moved cells of 24 000 distinct ones at 1001 stiffnesses; the
fiber velocity within their fd4 stencil, the a = 1 force and the activation bounds there) and
:meth:`SeedState.finish` (the reported fiber state). The results go into :class:`SeedOutputs`
(views of the block's rows); the per-cell scratch is one :class:`SeedWorkspace`, reused by the
blocks. The compiled stages are :mod:`exotendon._seed_jit`'s and
:func:`exotendon._sweep_jit.seed_pass`; the curves are evaluated between them in blocks of
:data:`BLOCK_CELLS` on compact buffers, as in :mod:`exotendon._fiber_jit`, whose passes give the
same bits (tests/unit/test_seed_kernel.py).

Examples
--------
>>> import numpy as np
>>> from exotendon._fiber_jit import FiberPass
>>> from exotendon.curves import get_curve_set
>>> from exotendon.parameters import luo2022_subject
>>> m = luo2022_subject().arrays()
>>> t = np.arange(50) / 50
>>> lmt = (m.tendon_slack_length * 1.02 + m.optimal_fiber_length)[:, None] + 0.01 * np.sin(2 * np.pi * t)
>>> vmt = 0.01 * 2 * np.pi * np.cos(2 * np.pi * t) / 1.1 + np.zeros((4, 1))
>>> fibers = FiberPass(lmt, vmt, m, get_curve_set("luo2022"), tendon="compliant", pennation="none", stride_time=1.1)
>>> force = np.full((4, 50), 400.0)
>>> template = SeedTemplate.at(fibers, force)
>>> ref = fibers.state(force[None])
>>> bool(np.array_equal(template.state[0], ref.activation[0])), template.high.shape
(True, (4, 50))
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, fields
import numpy as np

from . import _seed_jit as _jit
from ._fiber_jit import FiberPass, FiberState
from ._sweep_jit import seed_pass

__all__ = ["BLOCK_CELLS", "SeedTemplate", "passive_floor", "SeedRule", "seed_rule", "SeedOutputs", "SeedWorkspace",
           "cell_lists", "WorkspaceSlot", "SeedState", "iterate"]

#: Cells per block of the curve evaluations (2¹⁵: the block buffers stay in the 2nd-level cache).
BLOCK_CELLS = 2 ** 15


@dataclass(frozen=True)
class SeedTemplate:
    """The J-independent part of the seed iteration at the calibration's forces ``force`` (M, N):
    ``state`` (12, M, N), rows as :data:`exotendon._seed_jit.T_ACTIVATION` … ``T_FME`` (the
    reported fields, cos α, f_L, f_PE, f_V, f_ME), ``high`` (M, N) its a = 1 force [N], ``bad``
    (M, N) its activation outside [0, 1] by more than the tolerance."""

    force: np.ndarray
    state: np.ndarray
    high: np.ndarray
    bad: np.ndarray

    @classmethod
    def at(cls, fibers: FiberPass, force: np.ndarray, tolerance: float = 1e-6) -> SeedTemplate:
        """Evaluate every cell of the one-row problem at ``force`` (M, N) [N] with the stages of
        :class:`SeedState` (no template: every cell is its own)."""
        m, n = force.shape
        empty = cls(force=np.ascontiguousarray(force, dtype=float), state=np.zeros((12, m, n)),
                    high=np.full((m, n), np.nan), bad=np.zeros((m, n), dtype=np.bool_))
        one = SeedState(fibers, empty, tolerance, SeedOutputs.empty((1, m, n)), SeedWorkspace(m * n))
        rows = np.zeros(1, dtype=np.int64)
        with np.errstate(all="ignore"):
            one.force[0] = empty.force
            cells = np.arange(m * n, dtype=np.int32)
            one.moved = _moved_list(cells, m, n, empty.force, fibers.fmax, one.lists)
            one.evaluate(rows, plain=True)
            fme = np.empty(m * n)
            state = one.finish(np.zeros((1, n)), 0.0, fme_out=fme)
        out = np.empty((12, m, n))
        for row, x in zip(range(_jit.T_COS), (state.activation, state.tendon_length, state.fiber_length,
                                             state.fiber_velocity, state.fiber_power, state.mtu_power,
                                             state.metabolic_power)):
            out[row] = x[0]
        for row, x in ((_jit.T_COS, one.cos), (_jit.T_FL, one.fl), (_jit.T_FPE, one.fpe), (_jit.T_FV, one.fv),
                       (_jit.T_FME, fme)):
            out[row] = x.reshape(m, n)
        bad = (one.flags.reshape(m, n) & _jit.BAD) != 0
        return cls(force=empty.force, state=out, high=one.high[0].copy(), bad=bad)


def _moved_list(cells: np.ndarray, m: int, n: int, force: np.ndarray, fmax: np.ndarray,
                lists: dict[str, np.ndarray]) -> int:
    """Every cell of a one-row problem as moved (the template's evaluation)."""
    moved = lists["moved"]
    moved[0, :cells.size] = cells
    moved[1, :cells.size] = cells // n
    moved[2, :cells.size] = cells % n
    moved[3, :cells.size] = 0
    x = force.reshape(-1) / np.repeat(fmax, n)
    lists["values"][:cells.size] = np.where((x > 0.0) | (x != x), x, 0.0)  # _seed_jit's slack: −0 → +0
    return cells.size


def passive_floor(fibers: FiberPass, base_force: np.ndarray, bisections: int) -> np.ndarray:
    """Each muscle's least MTU force of non-negative activation [N], (M, N).

    a ≥ 0 ⇔ g(F) = F − cos α F_max f_PE(l̃(F)) ≥ 0, pointwise (the tendon sets l̃ from F; the
    velocity only scales the active term), so the floor does not depend on J. g increases with F
    (a longer tendon shortens the fiber and lowers its passive force), also across luo2022's
    passive step at l̃ = 1, where it jumps. So the floor F* = min{F : g(F) ≥ 0} is found by
    bisection (``bisections`` halvings, vectorized, from [0, max(``base_force``, 2 F_max)]),
    keeping the side with g ≥ 0: the activation at the floor is ≥ 0 exactly, and 0 where g is
    continuous.
    """
    hi = np.maximum(np.array(base_force, dtype=float), 2.0 * fibers.fmax[:, None])
    lo = np.zeros_like(hi)
    for _ in range(int(bisections)):
        mid = 0.5 * (lo + hi)
        ok = mid - fibers.passive(mid) >= 0.0
        hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
    return hi


@dataclass(frozen=True)
class SeedRule:
    """The J-independent inputs of the seed rule (one model): the calibration's forces
    ``base_force`` [N] and hip moments ``base_moment`` [N·m], the hip moment arms ``arm`` [m], the
    a = 0 moments ``low_moment`` [N·m] (all (M, N)), the muscles' ``fmax`` [N] (M,) (a writable
    copy, as every array the compiled rule gets: one signature), the flexor and extensor indices ``fi``,
    ``ei``, the rule's round-off threshold ``unmet``, the fiber state ``template`` and the rule's
    result where the spring is slack at that state, ``slack`` = (moments, forces (M, N),
    shortfall, branch, force change from ``base_force``, number of NaN forces (N,), force moved
    (M, N), the rule's certificate (N,) and extensor shares (M, N), as ``seed_pass`` leaves them))."""

    base_force: np.ndarray
    base_moment: np.ndarray
    arm: np.ndarray
    low_moment: np.ndarray
    fmax: np.ndarray
    fi: np.ndarray
    ei: np.ndarray
    unmet: float
    template: SeedTemplate
    slack: tuple[np.ndarray, ...]


def seed_rule(fibers: FiberPass, base_force: np.ndarray, base_moment: np.ndarray, arm: np.ndarray,
              floor: np.ndarray, flexor_mask: np.ndarray, unmet: float, tolerance: float) -> SeedRule:
    """The :class:`SeedRule` of a model: forces ``base_force``, moments ``base_moment``, arms
    ``arm``, a = 0 forces ``floor`` (M, N), ``flexor_mask`` (M,), ``unmet`` and the activation
    ``tolerance``."""
    c = lambda x: np.array(x, dtype=float, order="C")  # noqa: E731  (writable copies)
    base_force, base_moment, arm, fmax = c(base_force), c(base_moment), c(arm), c(fibers.fmax)
    m, n = base_force.shape
    template = SeedTemplate.at(fibers, base_force, tolerance)
    low = c(arm * floor)
    mask = np.asarray(flexor_mask, dtype=bool)
    fi, ei = np.flatnonzero(mask).astype(np.int64), np.flatnonzero(~mask).astype(np.int64)
    moment, shortfall, branch = np.empty((1, m, n)), np.zeros((1, n)), np.zeros((1, n), dtype=np.int8)
    force, change, nans = np.empty((1, m, n)), np.zeros(n), np.zeros(n, dtype=np.int64)
    empty = np.empty((0, 0))
    # the rule at every sample with M_J = 0 at the calibration's state, one sample at a time so
    # that each sample's force change and NaN count come out separately
    one = np.zeros(1, dtype=np.int64)
    cert, given = np.zeros((1, n), dtype=np.bool_), np.full((1, m, n), -1.0)
    for s in range(n):
        dirty = np.zeros((1, n), dtype=np.bool_)
        dirty[0, s] = True
        row_change, row_nans = np.zeros(1), np.zeros(1, dtype=np.int64)
        seed_pass(one, dirty, np.zeros((1, n)), base_moment, low, arm, template.high[None], fi, ei, float(unmet),
                  moment, shortfall, branch, empty, empty, base_force, fmax, force, True, row_change, row_nans,
                  cell_lists(4, m), np.empty(m), 0, cert, given)
        change[s], nans[s] = row_change[0], row_nans[0]
    moved = ~(force[0] == base_force)
    slack = (moment[0], force[0], shortfall[0], branch[0], change, nans, moved, cert[0], given[0])
    return SeedRule(base_force=base_force, base_moment=base_moment, arm=arm, low_moment=low, fmax=fmax, fi=fi, ei=ei,
                    unmet=float(unmet), template=template, slack=slack)


@dataclass(frozen=True)
class SeedOutputs:
    """The seed kernel's results over (K, M, N) (or views of a block of rows of them): ``force``
    [N], ``moment`` [N·m], the fiber ``state`` (K, M, N), ``shortfall`` [N·m], ``branch``,
    ``feasible`` (K, N) and each row's last force ``change`` [N] (K,)."""

    force: np.ndarray
    moment: np.ndarray
    state: FiberState
    shortfall: np.ndarray
    branch: np.ndarray
    feasible: np.ndarray
    change: np.ndarray

    @classmethod
    def empty(cls, shape: tuple[int, int, int]) -> SeedOutputs:
        """Uninitialized outputs of ``shape`` (K, M, N), in two allocations (above 4 MiB NumPy asks
        for huge pages: nine separate 3 MB arrays cost more in 4 kB page faults), the fiber state and
        the forces and moments, which their users may keep apart."""
        k, _, n = shape
        state, real = np.empty((7,) + shape), np.empty((2,) + shape)  # the state and the forces can be freed apart
        return cls(force=real[0], moment=real[1], state=FiberState(*state), shortfall=np.zeros((k, n)),
                   branch=np.zeros((k, n), dtype=np.int8), feasible=np.empty((k, n), dtype=np.bool_),
                   change=np.zeros(k))

    def rows(self, r0: int, r1: int) -> SeedOutputs:
        """Views of the rows r0:r1."""
        return SeedOutputs(force=self.force[r0:r1], moment=self.moment[r0:r1],
                           state=FiberState(*(getattr(self.state, f.name)[r0:r1] for f in fields(FiberState))),
                           shortfall=self.shortfall[r0:r1], branch=self.branch[r0:r1],
                           feasible=self.feasible[r0:r1], change=self.change[r0:r1])


def cell_lists(rows: int, cells: int) -> np.ndarray:
    """``rows`` int32 cell lists of ``cells`` entries, (rows, cells), as the column slice of a
    (rows, cells + 1) array. Every column slice ``[:, :size]`` of it is then non-contiguous, so
    the compiled stages always see one layout ('A') and compile once: a list that happened to be
    a whole C-contiguous row compiled each stage a second time (6.4 s of a cold run).

    Examples
    --------
    >>> lists = cell_lists(4, 10)
    >>> lists.shape, lists[:, :10].flags.c_contiguous, lists[0].flags.c_contiguous
    ((4, 10), False, True)
    """
    return np.empty((rows, cells + 1), dtype=np.int32)[:, :cells]


class SeedWorkspace:
    """The per-cell scratch of the seed iteration for up to ``cells`` cells (K·M·N < 2³¹): two
    allocations (the values, and the :func:`cell_lists`), reused by every block of rows of a kernel
    call (the blocks stay in cache and the scratch is faulted in once)."""

    def __init__(self, cells: int) -> None:
        raw = np.empty(cells * 66, dtype=np.uint8)  # 8 float64 and 2 uint8 per cell
        real = raw[:64 * cells].view(np.float64).reshape(8, cells)
        index = cell_lists(14, cells)  # 14 int32 per cell
        self.cells = cells
        self.high, self.cos, self.fl, self.fpe, self.fv, self.values, self.vnorm, self.given = real
        # cell lists, (4, ·): flat index, muscle, sample, row
        self.moved, self.velocity, self.ever, self.visited = index[0:4], index[4:8], index[8:12], index[12]
        self.stamp = index[13]
        self.stamp.fill(0)
        self.flags = raw[64 * cells:65 * cells]
        self.cert = raw[65 * cells:].view(np.bool_)  # the rule's certificates (SeedState)
        # stamps of a velocity pass; increasing over the blocks, so a block never sees an earlier one's
        self.iteration = 0
        block = min(BLOCK_CELLS, cells)
        # the curves' blocks, and the distinct moved cells' values, muscles and samples, and places
        self.buffers = dict(zip(("b", "lnorm", "fl", "fpe", "fv", "lt", "lm", "cos", "u"), np.empty((9, block))))
        self.buffers["cells"], self.buffers["place"] = cell_lists(2, block), np.empty(block, dtype=np.int64)


class WorkspaceSlot:
    """A model's reusable :class:`SeedWorkspace` s, each lent to one holder at a time
    (:meth:`workspace`: the threads of a kernel call, or concurrent calls, each get their own);
    at most :attr:`keep` are kept between calls; pickles empty (the scratch is rebuilt on use)."""

    #: Workspaces kept between calls (one per thread of a kernel call on a few cores; 16 MB each at most).
    keep = 4

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._free: list[SeedWorkspace] = []

    @contextmanager
    def workspace(self, cells: int) -> Iterator[SeedWorkspace]:
        """A kept workspace (replaced by one of ``cells`` cells if smaller), or a new one when none
        is free; returned to the kept ones afterwards."""
        with self._lock:
            kept = self._free.pop() if self._free else None
        if kept is None or kept.cells < cells:
            kept = SeedWorkspace(cells)
        try:
            yield kept
        finally:
            with self._lock:
                if len(self._free) < self.keep:
                    self._free.append(kept)

    def __getstate__(self) -> dict:
        return {}

    def __setstate__(self, state: dict) -> None:
        self.__init__()


class SeedState:
    """One seed iteration over the rows of ``outputs`` (:class:`SeedOutputs`, (K, M, N)) of the model
    of ``fibers`` (a :class:`~exotendon._fiber_jit.FiberPass`), starting from ``template``, with
    the scratch ``workspace`` (:class:`SeedWorkspace` of at least K·M·N cells); ``tolerance`` is
    the activation tolerance of the bounds check."""

    def __init__(self, fibers: FiberPass, template: SeedTemplate, tolerance: float, outputs: SeedOutputs,
                 workspace: SeedWorkspace) -> None:
        self.fibers, self.template, self.tolerance = fibers, template, float(tolerance)
        k, m, n = shape = outputs.force.shape
        size = k * m * n
        ws = self.ws = workspace
        self.outputs, self.out = outputs, outputs.state
        self.force, self.moment = outputs.force, outputs.moment
        self.shortfall, self.branch, self.change = outputs.shortfall, outputs.branch, outputs.change
        self.high = ws.high[:size].reshape(shape)
        self.high[...] = template.high
        # every cell's L_M starts as the calibration's (a moved cell overwrites its own; the fd4
        # stencils read it); L_T and V_M are the calibration's only where the iteration wrote no
        # value of the cell's own, written there by finish (_seed_jit.finish_cells)
        self.out.fiber_length[...] = template.state[_jit.T_FIBER]
        self.cos, self.fl, self.fpe, self.fv = ws.cos[:size], ws.fl[:size], ws.fpe[:size], ws.fv[:size]
        self.flags = ws.flags[:size]
        self.flags.fill(0)
        self.stamp = ws.stamp[:size]
        self.lists = {"moved": ws.moved[:, :size], "velocity": ws.velocity[:, :size], "ever": ws.ever[:, :size],
                      "visited": ws.visited[:size], "values": ws.values[:size], "vnorm": ws.vnorm[:size]}
        self.dirty = np.zeros((k, n), dtype=np.bool_)
        # samples whose rule result is known not to move with their a = 1 bounds (seed_pass)
        self.cert = ws.cert[:k * n].reshape(k, n)
        self.cert.fill(False)
        self.given = ws.given[:size].reshape(k, m, n)
        self.nans = np.zeros(k, dtype=np.int64)
        self.bad_count = np.full(k, int(np.count_nonzero(template.bad)), dtype=np.int64)
        self.moved = 0
        self.n_ever = 0
        self._buffers = ws.buffers
        # each muscle and sample's last distinct moved cell in a block of evaluate (_seed_jit.unique_moved)
        self._seen_value, self._seen, self._stamp = np.empty(m * n), np.full((2, m * n), -1, dtype=np.int64), 0

    def rule(self, rows: np.ndarray, m_j: np.ndarray, model: SeedRule, first: bool) -> None:
        """The bounded rule of ``model`` at the samples of ``rows`` whose a = 1 bounds changed
        for spring moments ``m_j`` (K, N) (``first``: every sample; where M_J = 0 the rule's
        result at the calibration's state, ``model.slack``), the new forces, each row's ``change``
        [N] and the list of the cells whose force moved."""
        idx = self.lists
        moved = 0
        if first:
            moved = _jit.slack_fill(rows, m_j, self.dirty, model.slack, model.fmax, self.moment, self.force,
                                    self.shortfall, self.branch, self.change, self.nans, idx["moved"], idx["values"],
                                    self.cert, self.given)
        else:
            self.change[rows] = 0.0
        empty = np.empty((0, 0))
        self.moved = seed_pass(rows, self.dirty, m_j, model.base_moment, model.low_moment, model.arm, self.high,
                               model.fi, model.ei, model.unmet, self.moment, self.shortfall, self.branch, empty, empty,
                               model.base_force, model.fmax, self.force, first, self.change, self.nans,
                               idx["moved"], idx["values"], moved, self.cert, self.given)

    def evaluate(self, rows: np.ndarray, plain: bool) -> np.ndarray:
        """The fiber state of the moved cells, the fiber velocity within their fd4 stencil, the
        a = 1 force there (``plain``: as computed, else only lowered; ``dirty`` marks the samples
        whose bound changed) and the bounds check; returns whether each of ``rows`` has every
        activation in [0, 1] to the tolerance."""
        f, b, idx, t = self.fibers, self._buffers, self.lists, self.template.state
        self.ws.iteration += 1
        moved = self.moved
        lt_all, lm_all = self.out.tendon_length.reshape(-1), self.out.fiber_length.reshape(-1)
        cells, mus, aux = idx["moved"][:3]
        for c0 in range(0, moved, BLOCK_CELLS):  # per block: the distinct cells' state, then every cell's
            c1 = min(c0 + BLOCK_CELLS, moved)
            self._stamp += 1
            u = _jit.unique_moved(mus, aux, c0, c1, idx["values"], f.lmt.shape[1], self._seen_value, self._seen,
                                  self._stamp, b["u"], b["cells"], b["place"])
            strain, lnorm, fl, fpe, lt, lm, cos = (b[key][:u] for key in ("b", "lnorm", "fl", "fpe", "lt", "lm", "cos"))
            if f.compliant:
                f.curves.tendon_force_length_inverse(b["u"][:u], strain)
            _jit.unique_geometry(b["cells"], u, strain, f.compliant, f.lmt, f.ls, f.l0, f.height, f.strain_scale,
                                 lt, lm, cos, lnorm)
            f.curves.active_force_length(lnorm, fl)
            f.curves.passive_force_length(lnorm, fpe)
            _jit.scatter_moved(cells, c0, c1, b["place"], lt, lm, cos, fl, fpe, self.flags, lt_all, lm_all, self.cos,
                               self.fl, self.fpe)
        count, self.n_ever = _jit.velocity_cells(
            idx["moved"], moved, self.ws.iteration, self.stamp, self.flags, f.compliant, lm_all, t[_jit.T_FIBER],
            self.cos, t[_jit.T_COS], f.vmt, f.vmax, f.fd4, f.step, self.out.fiber_velocity.reshape(-1), idx["ever"],
            self.n_ever, idx["velocity"], idx["vnorm"], np.empty((2, f.lmt.shape[0]), dtype=np.int64))
        flat_force, flat_high = self.force.reshape(-1), self.high.reshape(-1)
        for c0 in range(0, count, BLOCK_CELLS):
            c1 = min(c0 + BLOCK_CELLS, count)
            fv = f.curves.force_velocity(idx["vnorm"][c0:c1], b["fv"][:c1 - c0])
            _jit.range_cells(idx["velocity"], c0, c1, fv, flat_force, self.flags, self.fl, self.fpe, self.cos, self.fv,
                             t[_jit.T_FL], t[_jit.T_FPE], t[_jit.T_COS], self.template.bad, f.fmax, plain,
                             self.tolerance, flat_high, self.dirty, self.bad_count)
        return self.bad_count[rows] == 0

    def finish(self, shortfall: np.ndarray, balance_tolerance: float,
               fme_out: np.ndarray | None = None) -> FiberState:
        """The reported fiber state at the final forces (:class:`~exotendon._fiber_jit.FiberState`,
        (K, M, N)); ``feasible`` (K, N) = |``shortfall``| ≤ ``balance_tolerance`` and every
        activation of the sample in [0, 1] to the tolerance (``fme_out``: f_ME of the cells with
        their own velocity, in cell order, for the template)."""
        f, o, t, idx = self.fibers, self.out, self.template.state, self.lists
        self.feasible = self.outputs.feasible
        _jit.finish_cells(self.force, shortfall, self.flags, self.cos, self.fl, self.fpe, t, f.fmax, f.vmax, f.vmt,
                          balance_tolerance, self.tolerance, o.activation, o.fiber_power, o.mtu_power,
                          o.metabolic_power, self.feasible, o.tendon_length, o.fiber_velocity)
        ever, count = idx["ever"], self.n_ever
        vnorm = idx["vnorm"]
        _jit.metabolic_list(ever, count, o.fiber_velocity.reshape(-1), f.vmax, vnorm)
        fme = idx["values"]
        for c0 in range(0, count, BLOCK_CELLS):
            c1 = min(c0 + BLOCK_CELLS, count)
            f.curves.metabolic_rate(vnorm[c0:c1], fme[c0:c1])
        _jit.finish_velocity_cells(ever, count, fme, self.force, self.flags, self.cos, self.fl, self.fpe, self.fv, t,
                                   f.fmax, f.vmax, f.vmt, self.tolerance, o.activation, o.fiber_velocity,
                                   o.fiber_power, o.mtu_power, o.metabolic_power, self.feasible)
        if fme_out is not None:
            fme_out[ever[0, :count]] = fme[:count]
        return o


def iterate(seed: SeedRule, fibers: FiberPass, m_j: np.ndarray, part: SeedOutputs, workspace: SeedWorkspace,
            limits: tuple[int, int, float, float, float]) -> int:
    """The seed iteration of the stiffness rows of ``part`` (spring moments ``m_j`` (K, N)) to its
    end, on ``workspace``; ``limits`` = (most iterations, plain iterations, force tolerance [N],
    activation tolerance, balance tolerance [N·m]) (``exotendon._sweep_kernel``'s ``SEED_*``
    constants). Returns the number of iterations of its slowest row (the rows are independent)."""
    max_iterations, plain, force_tolerance, tolerance, balance_tolerance = limits
    state = SeedState(fibers, seed.template, tolerance, part, workspace)
    engaged = np.any(m_j != 0.0, axis=-1)
    rows, idle = np.flatnonzero(engaged), np.flatnonzero(~engaged)  # idle: J = 0 rows, the calibration
    part.force[idle], part.moment[idle] = seed.base_force, seed.base_moment
    iterations = 0
    for iterations in range(1, max_iterations + 1):
        # the bounded rule and the new forces, compiled, one pass over the rows (issue 13)
        state.rule(rows, m_j, seed, iterations == 1)
        if rows.size == 0:
            break
        in_bounds = state.evaluate(rows, iterations <= plain)
        done = (part.change[rows] <= force_tolerance) & in_bounds
        rows = rows[~done]
        if rows.size == 0:
            break
    state.finish(part.shortfall, balance_tolerance)
    return iterations
