"""The static optimization's fused fixed point (issue 13: exotendon._so_jit, exotendon._so_linear).

* The warm-started hip-only QP is the breakpoint solve of ``_qp_jit.qp_row`` bit for bit, and
  its fast path (the breakpoints next to the previous multiplier) is taken when the problem moved
  a little, as between two iterations.
* The hip + knee shortcuts (a hip target beyond the reachable range: the x-extreme vertex; a
  reachable target: the dual Newton from the previous multipliers) give the cold solve's
  activations to round-off.
* The luo2022 linearization fused into fewer passes (cells at F = 0 from a per-sample table, a
  cell with an earlier cell's sample, muscle and force at that cell's place) and the curve set's
  generic evaluators give the same bits, and so does the kernel with either
  (including the final inverse dynamics from the stored fiber state against a fresh one), in both
  modes, on the calibration in tests/data.
* With a curve set without the fused path (degroote2016) the kernel meets the hip moment balance
  wherever it reports a feasible sample.
* The final state evaluated only where the fd4 stencil meets an engaged sample (exotendon._so_final)
  is the whole inverse dynamics at the kernel's forces, bit for bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotendon import _qp_jit, _so_jit, _so_linear, _sweep_kernel, muscle
from exotendon._so_jit import _A, _C, _D, _HI, _LO, _NW
from exotendon._sweep_kernel import static_optimization_kernel, sweep_model
from exotendon.curves import get_curve_set
from exotendon.spring import LinearTorsionalSpring
from tests.stored_calibration import stored_sweep_calibration

M = 4


@pytest.fixture(scope="module")
def model():
    return sweep_model(stored_sweep_calibration())


def problems(seed: int, n: int = 400):
    """Random box-constrained QPs: hip and knee coefficients of both signs (some zero), bounds
    [0, 1] with some muscles pinned (lo = hi), targets inside and beyond the reachable range."""
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(n, M)) * rng.uniform(1.0, 100.0, size=(n, 1))
    c[rng.random((n, M)) < 0.05] = 0.0
    d = rng.normal(size=(n, M)) * 30.0
    d[:, [0, 2]] = 0.0  # single-joint muscles: parallel (horizontal) generators, as in the sweep
    lo, hi = np.zeros((n, M)), np.ones((n, M))
    pin = rng.random((n, M)) < 0.05
    lo[pin] = hi[pin] = rng.random(pin.sum())
    span = np.abs(c).sum(axis=1)
    b1 = rng.uniform(-0.8, 0.8, n) * span
    b1[rng.random(n) < 0.2] *= 3.0  # beyond the range
    b2 = rng.uniform(-0.6, 0.6, n) * np.abs(d).sum(axis=1)
    return c, d, lo, hi, b1, b2


def cold(c, d, lo, hi, b1, b2, knee):
    """qp_row of every problem (hip arms 1, knee arms 1: the coefficients are the problem's)."""
    ones = np.ones_like(c)
    a, lam, feasible, *_ = _qp_jit.qp_rows(c, np.zeros_like(c), ones, b1, lo, hi,
                                           ones if knee else np.zeros_like(c), b2, knee, 1e-9)
    return a, lam, feasible


def loaded(c, d, lo, hi, r):
    ws = np.zeros((_NW, 2 * M))
    ws[_C, :M], ws[_D, :M], ws[_LO, :M], ws[_HI, :M] = c[r], d[r] * (c[r] != 0), lo[r], hi[r]
    return ws


def test_hip_warm_is_the_breakpoint_solve_bit_for_bit():
    c, d, lo, hi, b1, _ = problems(0)
    a_ref, lam_ref, _ = cold(c, d, lo, hi, b1, b1, False)
    moved = c * (1.0 + 1e-3 * np.random.default_rng(1).normal(size=c.shape))  # the next iteration's problem
    a_next, _, _ = cold(moved, d, lo, hi, b1, b1, False)
    fast = 0
    for r in range(c.shape[0]):
        for guess, problem, expected in ((np.nan, c, a_ref), (lam_ref[r, 0], moved, a_next), (7.0, c, a_ref)):
            ws = loaded(problem, d, lo, hi, r)
            solved, _, _ = _so_jit.hip_warm(ws, M, b1[r], guess)
            if solved:
                np.testing.assert_array_equal(ws[_A, :M], expected[r])
                fast += guess == lam_ref[r, 0]
    inside = np.isfinite(lam_ref[:, 0]).sum()
    assert fast >= 0.9 * inside  # the warm start is taken where the problem moved a little


def test_knee_shortcuts_are_the_cold_solve_to_round_off():
    c, d, lo, hi, b1, b2 = problems(2)
    d = d * (c != 0)  # a muscle without force has no knee moment either
    a_ref, lam_ref, feasible = cold(c, d, lo, hi, b1, b2, True)
    scale = np.abs(c).sum(axis=1) + np.abs(d).sum(axis=1)
    beyond = warm = 0
    for r in range(c.shape[0]):
        ws = loaded(c, d, lo, hi, r)
        solved, _, _ = _so_jit.hip_beyond(ws, M, b1[r], 1e-9)
        if solved:
            beyond += 1
            assert not feasible[r]
            np.testing.assert_allclose(ws[_A, :M], a_ref[r], rtol=0, atol=1e-9)
        if feasible[r]:
            ws = loaded(c, d, lo, hi, r)
            start = lam_ref[r] * (1.0 + 1e-4)
            converged, _, _ = _so_jit.knee_warm(ws, M, b1[r], b2[r], start[0], start[1])
            if converged:
                warm += 1
                np.testing.assert_allclose(ws[_A, :M], a_ref[r], rtol=0, atol=1e-9)
                assert abs(c[r] @ ws[_A, :M] - b1[r]) <= 1e-10 * scale[r]
                assert abs(d[r] @ ws[_A, :M] - b2[r]) <= 1e-10 * scale[r]
    assert beyond >= 20 and warm >= 0.9 * feasible.sum()


@pytest.mark.parametrize("pennation", ["none", "constant_thickness"])
def test_fused_luo2022_linearization_is_the_generic_one_bit_for_bit(model, pennation):
    q = muscle.CompliantLinearization.at(model.lmt, model.vmt, model.arrays, curves=model.curves,
                                         pennation=pennation)
    rng = np.random.default_rng(3)
    n = 5000  # more than one block
    force = np.ascontiguousarray(rng.uniform(-0.2, 1.2, (n, M)) * q.fmax)
    force[rng.random((n, M)) < 0.01] = np.nan
    sample = rng.integers(0, model.lmt.shape[1], n)
    fused, generic = (_so_linear.SampleLinearization(q, n, fused=f) for f in (True, False))
    assert fused.fused and not generic.fused and fused.lengths == (pennation == "none")
    force[rng.random((n, M)) < 0.25] = 0.0  # inactive muscles without passive force, as in the sweep
    force[rng.random((n, M)) < 0.02] = -0.0
    rows = np.flatnonzero(rng.random(n) < 0.9)
    with np.errstate(all="ignore"):
        for a, b in zip(fused.coefficients(force, rows, sample), generic.coefficients(force, rows, sample)):
            np.testing.assert_array_equal(a, b)
        x = fused.block(force, rows, 0, 100, sample)
        y = generic.block(force, rows, 0, 100, sample)
        assert (x["where"] < 0).any() == fused.lengths  # cells at F = 0 from the table
        for key in ("active", "passive", "cos", "fl", "fpe"):
            np.testing.assert_array_equal(fused.cells(x, key), generic.cells(y, key), err_msg=key)
        if fused.lengths:  # the lengths the final inverse dynamics takes from the linearization
            finite = np.ascontiguousarray(np.nan_to_num(force))
            x = fused.block(finite, rows, 0, 100, sample)
            s = sample[rows[:100]]
            ref = muscle.inverse_dynamics(model.lmt[:, s], finite[rows[:100]].T, model.arrays,
                                          stride_time=model.stride_time, mtu_velocity=model.vmt[:, s])
            np.testing.assert_array_equal(fused.cells(x, "lt"), np.asarray(ref.tendon_length).T.reshape(-1))
            np.testing.assert_array_equal(fused.cells(x, "lm"), np.asarray(ref.fiber_length).T.reshape(-1))



def test_fused_linearization_evaluates_a_repeated_cell_once_with_the_same_bits(model):
    """Rows at a bound share their forces across stiffnesses: a block's cell with the sample,
    muscle and force of an earlier cell takes that cell's place; cells that differ in any of the
    three (the force by one ulp, or the sample) get their own."""
    q = muscle.CompliantLinearization.at(model.lmt, model.vmt, model.arrays, curves=model.curves)
    n = model.lmt.shape[1]
    rng = np.random.default_rng(5)
    base = rng.uniform(0.05, 1.0, (n, M)) * q.fmax
    force = np.concatenate([base, base, base])  # three "stiffnesses" at every sample, the same forces
    force[2 * n + 3, 1] = np.nextafter(force[2 * n + 3, 1], np.inf)  # one ulp apart: its own place
    sample = np.tile(np.arange(n), 3)
    sample[2 * n + 7] = (sample[2 * n + 7] + 1) % n  # the same forces at another sample: its own
    rows = np.arange(3 * n)
    fused, generic = (_so_linear.SampleLinearization(q, rows.size, fused=f) for f in (True, False))
    assert fused.lengths and fused.block_rows >= rows.size
    with np.errstate(all="ignore"):
        x = fused.block(force, rows, 0, rows.size, sample)
        y = generic.block(force, rows, 0, rows.size, sample)
        where = x["where"].reshape(3 * n, M)
        assert np.array_equal(where[n:2 * n], where[:n])  # repeated cells: the first's places
        assert where[2 * n + 3, 1] not in where[:2 * n] and not np.isin(where[2 * n + 7], where[:2 * n]).any()
        # places: the first copy, the one-ulp cell, the moved row, and row 2n + 8 (each sample and
        # muscle remembers its last place only, and the moved row took sample 8's)
        assert x["active"].size == n * M + 1 + 2 * M
        for key in ("active", "passive", "cos", "fl", "fpe"):
            np.testing.assert_array_equal(fused.cells(x, key), generic.cells(y, key), err_msg=key)
        for a, b in zip(fused.coefficients(force, rows, sample), generic.coefficients(force, rows, sample)):
            np.testing.assert_array_equal(a, b)

def kernel(model, knee, k=12):
    m_j = np.asarray(LinearTorsionalSpring().moment(model.hip, np.linspace(0.0, 1000.0, k)), dtype=float)
    return static_optimization_kernel(model, m_j, knee_balance=knee, max_iterations=50, tolerance=1e-2), m_j


@pytest.mark.parametrize("knee", [False, True])
def test_kernel_with_the_generic_linearization_is_the_same(model, knee, monkeypatch):
    fast, _ = kernel(model, knee)
    original = _so_linear.SampleLinearization.__init__
    monkeypatch.setattr(_so_linear.SampleLinearization, "__init__",
                        lambda self, lin, n_rows, fused=None: original(self, lin, n_rows, fused=False))
    plain, _ = kernel(dataclasses.replace(model, cache={}), knee)
    assert fast["iterations"] == plain["iterations"]
    for key in ("force", "moment", "feasible", "converged", "shortfall", "sample_residual", "qp_activation"):
        np.testing.assert_array_equal(fast[key], plain[key], err_msg=key)
    for name in ("activation", "tendon_length", "fiber_length", "fiber_velocity", "metabolic_power"):
        np.testing.assert_array_equal(getattr(fast["state"], name), getattr(plain["state"], name), err_msg=name)


def test_kernel_balances_the_hip_with_a_curve_set_without_the_fused_path(model):
    other = dataclasses.replace(model, curves=get_curve_set("degroote2016"), curves_name="degroote2016", cache={})
    out, m_j = kernel(other, False)
    balance = out["moment"].sum(axis=-2) - (other.target - m_j - other.passive)
    feasible = out["feasible"]
    assert feasible.mean() > 0.5
    assert np.abs(balance[feasible]).max() <= 1e-9
    assert out["converged"].mean() > 0.9


@pytest.mark.parametrize("wrap", [False, True])
def test_final_state_where_the_stencil_meets_the_spring_is_the_full_inverse_bit_for_bit(model, wrap):
    """_so_final evaluates the fiber state only where the fd4 stencil (samples s − 2 … s + 2,
    periodic) meets an engaged sample and copies stiffness row 0's elsewhere: it must equal the
    whole compliant inverse dynamics at the kernel's forces, fresh, in every field; ``wrap``: the
    spring moment rolled so its engaged window crosses the cycle's end (the periodic stencil)."""
    m_j = np.asarray(LinearTorsionalSpring().moment(model.hip, np.linspace(0.0, 1000.0, 12)), dtype=float)
    if wrap:
        engaged = np.flatnonzero(m_j[-1] != 0.0)
        m_j = np.roll(m_j, m_j.shape[1] - 1 - engaged[0], axis=1)
        assert m_j[-1, -1] != 0.0 and m_j[-1, 0] != 0.0
    out = static_optimization_kernel(model, m_j, knee_balance=False, max_iterations=50, tolerance=1e-2)
    assert 0.0 < (m_j == 0.0).mean() < 1.0  # slack and engaged samples: copies and evaluations
    fresh = _sweep_kernel.fiber_pass(model).state(out["force"])
    for name in ("activation", "tendon_length", "fiber_length", "fiber_velocity", "fiber_power", "mtu_power",
                 "metabolic_power"):
        np.testing.assert_array_equal(getattr(out["state"], name), getattr(fresh, name), err_msg=name)
    in_bounds = ((fresh.activation >= -1e-6) & (fresh.activation <= 1.0 + 1e-6)).all(axis=1)
    assert not (out["feasible"] & ~in_bounds).any()
    np.testing.assert_array_equal(out["moment"], out["force"] * model.arm_hip)
