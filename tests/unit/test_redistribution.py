"""Tests of the moment redistribution solvers (SPEC §5, eqs. 21–22 and static optimization)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog, minimize

from exotendon.errors import ParameterError
from exotendon.names import MUSCLES
from exotendon.redistribution import (
    FLEXOR_MASK,
    MDC_WINDOW,
    SEED_EXTENSORS_RESIST,
    SEED_FLEXORS_ABSORB,
    SEED_NO_FLEXOR_DEMAND,
    KneeBalance,
    bounded_seed,
    mdc,
    mdc_window_mean,
    redistribute_seed,
    static_optimization,
)

F_MAX = np.array([1763.0, 2123.0, 2855.0, 4453.0])  # 61 N/cm² × PCSA of SPEC §3 [N]


def test_flexor_mask_follows_names():
    assert FLEXOR_MASK.tolist() == [m in ("iliopsoas", "rectus_femoris") for m in MUSCLES]


# ============================================================================ seed mode


def _baseline(rng, shape):
    """Physical baseline hip moments: flexors ≥ 0, extensors ≤ 0 [N·m]."""
    flex = rng.uniform(0.0, 40.0, shape + (2,))
    ext = -rng.uniform(0.0, 60.0, shape + (2,))
    return np.concatenate([flex, ext], axis=-1)


def _rel_invariant_error(result, base, m_j):
    lhs = result.muscle_moments.sum(axis=-1) + m_j
    rhs = base.sum(axis=-1)
    scale = np.abs(base).sum(axis=-1) + np.abs(m_j)
    return np.max(np.abs(lhs - rhs) / scale)


def test_seed_invariant_all_branches():
    rng = np.random.default_rng(1)
    base = _baseline(rng, (50, 100))
    m_t = base[..., :2].sum(axis=-1)
    m_j = rng.uniform(0.0, 2.0, (50, 100)) * m_t  # spans both branches
    m_j[:, :5] = rng.uniform(0.0, 30.0, (50, 5))
    base[:, :5, :2] = 0.0  # M_T = 0: branch 2
    r = redistribute_seed(base, m_j, max_isometric_force=F_MAX)
    assert set(np.unique(r.branch)) == {SEED_FLEXORS_ABSORB, SEED_EXTENSORS_RESIST, SEED_NO_FLEXOR_DEMAND}
    assert _rel_invariant_error(r, base, m_j) < 1e-12
    np.testing.assert_allclose(r.biological_moment, base.sum(axis=-1) - m_j, rtol=1e-12, atol=1e-12)


def test_seed_branch_flexors_absorb_keeps_proportions_and_extensors():
    base = np.array([30.0, 10.0, -5.0, -15.0])
    r = redistribute_seed(base, np.array(24.0), max_isometric_force=F_MAX)
    assert r.branch == SEED_FLEXORS_ABSORB
    np.testing.assert_allclose(r.muscle_moments[:2], [12.0, 4.0])  # 16 = 40 − 24, split 3 : 1
    np.testing.assert_array_equal(r.muscle_moments[2:], base[2:])
    assert r.extensor_extra == 0.0
    assert r.flexor_demand == 40.0


def test_seed_branch_extensors_resist_keeps_their_proportions():
    base = np.array([30.0, 10.0, -5.0, -15.0])
    r = redistribute_seed(base, np.array(60.0), max_isometric_force=F_MAX)
    assert r.branch == SEED_EXTENSORS_RESIST
    np.testing.assert_array_equal(r.muscle_moments[:2], [0.0, 0.0])
    assert float(r.extensor_extra) == pytest.approx(20.0)
    # 20 N·m of extra extension split 1 : 3 like the baseline extensors
    np.testing.assert_allclose(r.muscle_moments[2:], [-10.0, -30.0])


def test_seed_extensors_silent_split_by_max_isometric_force():
    base = np.array([10.0, 10.0, 0.0, 0.0])
    r = redistribute_seed(base, np.array(50.0), max_isometric_force=F_MAX)
    extra = 30.0
    expected = -extra * F_MAX[2:] / F_MAX[2:].sum()
    np.testing.assert_allclose(r.muscle_moments, [0.0, 0.0, *expected])


def test_seed_no_flexor_demand():
    base = np.array([0.0, 0.0, -20.0, -20.0])
    r = redistribute_seed(base, np.array(10.0), max_isometric_force=F_MAX)
    assert r.branch == SEED_NO_FLEXOR_DEMAND
    np.testing.assert_allclose(r.muscle_moments, [0.0, 0.0, -25.0, -25.0])
    # non-physical net-extending flexor group: flexors unchanged, extensors take all of M_J
    base = np.array([5.0, -8.0, -20.0, -20.0])
    r = redistribute_seed(base, np.array(10.0), max_isometric_force=F_MAX)
    np.testing.assert_allclose(r.muscle_moments, [5.0, -8.0, -25.0, -25.0])
    assert float(r.extensor_extra) == 10.0


def test_seed_continuous_across_branches():
    base = np.array([30.0, 10.0, -5.0, -15.0])
    m_j = np.array([40.0 - 1e-9, 40.0, 40.0 + 1e-9])
    r = redistribute_seed(base, m_j, max_isometric_force=F_MAX)
    assert np.ptp(r.muscle_moments, axis=0).max() < 1e-8
    # M_T → 0⁺ (branch 1) meets M_T = 0 (branch 2)
    tiny = np.array([[1e-10, 0.0, -20.0, -20.0], [0.0, 0.0, -20.0, -20.0]])
    r = redistribute_seed(tiny, np.array(10.0), max_isometric_force=F_MAX)
    assert np.abs(r.muscle_moments[0] - r.muscle_moments[1]).max() < 1e-9


def test_seed_zero_spring_is_identity_and_broadcasts_over_stiffness():
    rng = np.random.default_rng(2)
    base = _baseline(rng, (100,))  # (N, M)
    stiffness = np.linspace(0.0, 1000.0, 7)
    hip = 0.3 * np.sin(2 * np.pi * np.arange(100) / 100)
    m_j = stiffness[:, None] * np.maximum(-hip, 0.0)  # (K, N)
    r = redistribute_seed(base, m_j, max_isometric_force=F_MAX)
    assert r.muscle_moments.shape == (7, 100, 4)
    np.testing.assert_array_equal(r.muscle_moments[0], base)
    for k in range(7):
        rk = redistribute_seed(base, m_j[k], max_isometric_force=F_MAX)
        np.testing.assert_array_equal(rk.muscle_moments, r.muscle_moments[k])


@settings(max_examples=200, deadline=None)
@given(
    base=st.lists(st.floats(-100, 100), min_size=4, max_size=4),
    m_j=st.floats(-50, 300),
)
def test_seed_invariant_property(base, m_j):
    base = np.array(base)
    r = redistribute_seed(base, np.array(m_j), max_isometric_force=F_MAX)
    scale = np.abs(base).sum() + abs(m_j) + 1e-300
    assert abs(r.muscle_moments.sum() + m_j - base.sum()) <= 1e-12 * scale
    if r.branch == SEED_EXTENSORS_RESIST:
        assert np.all(r.muscle_moments[:2] == 0.0)


def test_seed_bad_input():
    base = np.array([30.0, 10.0, -5.0, -15.0])
    with pytest.raises(ParameterError, match="flexor_mask"):
        redistribute_seed(base, 1.0, max_isometric_force=F_MAX, flexor_mask=np.array([1, 1, 0, 0]))
    with pytest.raises(ParameterError, match="flexor_mask"):
        redistribute_seed(base, 1.0, max_isometric_force=F_MAX, flexor_mask=np.ones(4, bool))
    with pytest.raises(ParameterError, match="max_isometric_force"):
        redistribute_seed(base, 1.0, max_isometric_force=np.array([1.0, 1.0, 0.0, 0.0]))
    with pytest.raises(ParameterError, match="spring_moment"):
        redistribute_seed(base, np.nan, max_isometric_force=F_MAX)
    with pytest.raises(ParameterError, match="max_isometric_force"):
        redistribute_seed(base, 1.0, max_isometric_force=F_MAX[:3])


def test_seed_result_is_frozen():
    r = redistribute_seed(np.array([1.0, 1.0, -1.0, -1.0]), 0.5, max_isometric_force=F_MAX)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.branch = None  # type: ignore[misc]
    with pytest.raises(ValueError):
        r.muscle_moments[0] = 1.0
    so = static_optimization(np.ones(4), np.zeros(4), np.array([0.03, 0.05, -0.06, -0.03]), 0.01)
    with pytest.raises(ValueError):
        so.activation[0] = 1.0


# ============================================================================ static optimization


def _instances(rng, n, knee):
    """Random hip-muscle instances with signed arms; targets reached by a random a0 in [0, 1]."""
    A = rng.uniform(100.0, 3000.0, (n, 4))
    A[rng.uniform(size=(n, 4)) < 0.05] = 0.0  # some muscles with no active force
    P = rng.uniform(0.0, 300.0, (n, 4)) * (rng.uniform(size=(n, 4)) < 0.5)
    arm = np.column_stack(
        [
            rng.uniform(0.01, 0.06, n),
            rng.uniform(0.01, 0.06, n),
            -rng.uniform(0.01, 0.08, n),
            -rng.uniform(0.01, 0.06, n),
        ]
    )
    a0 = rng.uniform(0.0, 1.0, (n, 4))
    a0[rng.uniform(size=(n, 4)) < 0.2] = 0.0
    force = A * a0 + P
    target = np.sum(arm * force, axis=-1)
    if not knee:
        return A, P, arm, target, None
    knee_arm = np.column_stack(
        [np.zeros(n), -rng.uniform(0.01, 0.05, n), np.zeros(n), rng.uniform(0.01, 0.04, n)]
    )
    return A, P, arm, target, KneeBalance(knee_arm, np.sum(knee_arm * force, axis=-1))


def _slsqp(A, P, arm, target, knee_arm=None, knee_target=None, lower=0.0, upper=1.0):
    """Reference: scipy SLSQP, constraints scaled to O(1) so its tolerances are meaningful."""
    s_hip = np.abs(arm * A).sum()
    cons = [{"type": "eq", "fun": lambda a: (arm @ (A * a + P) - target) / s_hip, "jac": lambda a: arm * A / s_hip}]
    if knee_arm is not None:
        s_knee = np.abs(knee_arm * A).sum()
        cons.append(
            {
                "type": "eq",
                "fun": lambda a: (knee_arm @ (A * a + P) - knee_target) / s_knee,
                "jac": lambda a: knee_arm * A / s_knee,
            }
        )
    res = minimize(
        lambda a: a @ a,
        np.full(4, 0.5 * (lower + upper)),
        jac=lambda a: 2 * a,
        bounds=[(lower, upper)] * 4,
        constraints=cons,
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 1000},
    )
    assert res.success, res.message
    return res.x


@pytest.mark.parametrize("knee", [False, True], ids=["hip", "hip+knee"])
def test_matches_slsqp_on_random_feasible_instances(knee):
    rng = np.random.default_rng(10 + knee)
    n = 250
    A, P, arm, target, kb = _instances(rng, n, knee)
    r = static_optimization(A, P, arm, target, knee=kb)
    assert r.feasible.all()
    for i in range(n):
        ref = _slsqp(A[i], P[i], arm[i], target[i], *((kb.moment_arm[i], kb.target[i]) if knee else ()))
        np.testing.assert_allclose(r.activation[i], ref, atol=1e-6, err_msg=f"instance {i}")


def test_matches_slsqp_with_nonzero_lower_bound():
    rng = np.random.default_rng(3)
    A, P, arm, _, kb = _instances(rng, 60, True)
    a0 = rng.uniform(0.1, 0.9, (60, 4))
    target = np.sum(arm * (A * a0 + P), axis=-1)
    knee = KneeBalance(kb.moment_arm, np.sum(kb.moment_arm * (A * a0 + P), axis=-1))
    for kn in (None, knee):
        r = static_optimization(A, P, arm, target, lower=0.1, upper=0.9, knee=kn)
        assert r.feasible.all()
        for i in range(60):
            extra = () if kn is None else (kn.moment_arm[i], kn.target[i])
            ref = _slsqp(A[i], P[i], arm[i], target[i], *extra, lower=0.1, upper=0.9)
            np.testing.assert_allclose(r.activation[i], ref, atol=1e-6)


@pytest.mark.parametrize("knee", [False, True], ids=["hip", "hip+knee"])
def test_exact_moment_balance_and_kkt(knee):
    rng = np.random.default_rng(20 + knee)
    A, P, arm, target, kb = _instances(rng, 2000, knee)
    r = static_optimization(A, P, arm, target, knee=kb)
    assert r.feasible.all()
    hip = np.sum(arm * (A * r.activation + P), axis=-1)
    assert np.max(np.abs(hip - target)) < 1e-9
    assert np.all(r.shortfall == 0.0)
    assert np.all((r.activation >= 0.0) & (r.activation <= 1.0))
    # KKT in projection form: a_i = clip(λ·C_i, lo, hi) (stationarity, complementarity and
    # dual feasibility of min ½|a|² together).
    direction = r.multiplier[:, :1] * arm * A
    if knee:
        knee_mom = np.sum(kb.moment_arm * (A * r.activation + P), axis=-1)
        assert np.max(np.abs(knee_mom - kb.target)) < 1e-9
        assert np.all(r.knee_residual == 0.0)
        direction = direction + r.multiplier[:, 1:] * kb.moment_arm * A
    unique = np.isfinite(r.multiplier).all(axis=-1)
    assert unique.mean() > 0.9
    np.testing.assert_allclose(
        r.activation[unique], np.clip(direction[unique], 0.0, 1.0), atol=1e-9, rtol=0
    )


def test_vectorized_equals_per_sample_and_broadcasts():
    rng = np.random.default_rng(4)
    n_samples, n_stiff = 30, 5
    A, P, arm, target, kb = _instances(rng, n_samples, True)
    shift = np.linspace(0.0, 20.0, n_stiff)[:, None]  # (K, N) targets, (N, M) muscles
    targets = target[None, :] - shift
    for knee in (None, kb):
        r = static_optimization(A, P, arm, targets, knee=knee)
        assert r.activation.shape == (n_stiff, n_samples, 4)
        assert r.feasible.shape == r.shortfall.shape == (n_stiff, n_samples)
        for k in range(n_stiff):
            for i in range(0, n_samples, 7):
                kn = None if knee is None else KneeBalance(knee.moment_arm[i], knee.target[i])
                one = static_optimization(A[i], P[i], arm[i], targets[k, i], knee=kn)
                assert one.activation.shape == (4,)
                np.testing.assert_allclose(one.activation, r.activation[k, i], atol=1e-13, rtol=0)
                assert one.feasible == r.feasible[k, i]
                assert one.shortfall == pytest.approx(r.shortfall[k, i], abs=1e-12)


def test_infeasible_hip_flagged_with_signed_shortfall():
    rng = np.random.default_rng(5)
    A, P, arm, _, _ = _instances(rng, 200, False)
    c = arm * A
    reach_max = np.sum(arm * P, axis=-1) + np.sum(np.maximum(c, 0.0), axis=-1)
    reach_min = np.sum(arm * P, axis=-1) + np.sum(np.minimum(c, 0.0), axis=-1)
    over = rng.uniform(0.1, 50.0, 200)
    target = np.where(np.arange(200) % 2 == 0, reach_max + over, reach_min - over)
    r = static_optimization(A, P, arm, target)
    assert not r.feasible.any()
    np.testing.assert_allclose(r.shortfall, np.where(np.arange(200) % 2 == 0, over, -over), atol=1e-9)
    assert np.all(np.isnan(r.multiplier))
    # the closest bound solution: full activation of the muscles pulling toward the target
    want_up = (np.arange(200) % 2 == 0)[:, None]
    expected = np.where(c > 0, want_up, np.where(c < 0, ~want_up, False)).astype(float)
    np.testing.assert_array_equal(r.activation, expected)
    np.testing.assert_allclose(r.hip_moment, np.where(want_up[:, 0], reach_max, reach_min), atol=1e-9)
    # hip priority: the same hip shortfall with a (trivially reachable) knee equation
    kb = KneeBalance(np.zeros((200, 4)), np.zeros(200))
    rk = static_optimization(A, P, arm, target, knee=kb)
    np.testing.assert_allclose(rk.shortfall, r.shortfall, atol=1e-9)
    np.testing.assert_allclose(rk.activation, r.activation, atol=1e-12)


def test_infeasible_knee_flagged_with_knee_residual():
    """Hip reachable, knee not: the knee residual is target − nearest knee moment reachable at that
    hip moment (checked with an LP), the hip balance still holds exactly."""
    rng = np.random.default_rng(6)
    A, P, arm, target, kb = _instances(rng, 60, True)
    c, d = arm * A, kb.moment_arm * A
    b = target - np.sum(arm * P, axis=-1)
    knee_passive = np.sum(kb.moment_arm * P, axis=-1)
    kmax = np.empty(60)
    kmin = np.empty(60)
    for i in range(60):
        kw = dict(A_eq=c[i][None], b_eq=[b[i]], bounds=[(0, 1)] * 4, method="highs")
        kmax[i] = -linprog(-d[i], **kw).fun
        kmin[i] = linprog(d[i], **kw).fun
    over = rng.uniform(0.5, 20.0, 60)
    up = np.arange(60) % 2 == 0
    knee_target = knee_passive + np.where(up, kmax + over, kmin - over)
    r = static_optimization(A, P, arm, target, knee=KneeBalance(kb.moment_arm, knee_target))
    assert not r.feasible.any()
    np.testing.assert_allclose(r.shortfall, 0.0, atol=1e-9)  # hip reached exactly
    np.testing.assert_allclose(r.hip_moment, target, atol=1e-9)
    np.testing.assert_allclose(r.knee_residual, np.where(up, over, -over), atol=1e-7)
    assert np.all((r.activation >= 0.0) & (r.activation <= 1.0))


def test_reduces_to_one_equality_when_knee_is_trivial():
    rng = np.random.default_rng(7)
    A, P, arm, target, _ = _instances(rng, 500, False)
    target = target + rng.normal(0.0, 30.0, 500)  # some infeasible
    one = static_optimization(A, P, arm, target)
    two = static_optimization(A, P, arm, target, knee=KneeBalance(np.zeros((500, 4)), np.zeros(500)))
    assert (~one.feasible).any() and one.feasible.any()
    np.testing.assert_array_equal(one.feasible, two.feasible)
    np.testing.assert_allclose(two.activation, one.activation, atol=1e-9)
    np.testing.assert_allclose(two.shortfall, one.shortfall, atol=1e-9)


def test_degenerate_cases():
    arm = np.array([0.03, 0.05, -0.06, -0.03])
    # a muscle without active force stays at clip(0) = lower bound
    A = np.array([0.0, 1000.0, 1000.0, 1000.0])
    r = static_optimization(A, np.zeros(4), arm, 20.0)
    assert r.feasible and r.activation[0] == 0.0
    assert r.activation[1] == pytest.approx(0.4)
    # fixed activation (lower == upper) for one muscle
    r = static_optimization(np.full(4, 1000.0), np.zeros(4), arm, 20.0, lower=[0.2, 0, 0, 0], upper=[0.2, 1, 1, 1])
    assert r.feasible and r.activation[0] == 0.2
    np.testing.assert_allclose(r.hip_moment, 20.0, atol=1e-12)
    # zero target with no passive force: everything off
    r = static_optimization(np.full(4, 1000.0), np.zeros(4), arm, 0.0)
    np.testing.assert_array_equal(r.activation, 0.0)
    # all-zero active forces: feasible only where the passive moment equals the target
    P = np.array([100.0, 0.0, 0.0, 0.0])
    r = static_optimization(np.zeros(4), P, arm, np.array([3.0, 4.0]))
    np.testing.assert_array_equal(r.feasible, [True, False])
    np.testing.assert_allclose(r.shortfall, [0.0, 1.0])


def test_static_optimization_bad_input():
    A, P, arm = np.ones(4), np.zeros(4), np.array([0.03, 0.05, -0.06, -0.03])
    with pytest.raises(ParameterError, match="active"):
        static_optimization(-A, P, arm, 0.0)
    with pytest.raises(ParameterError, match="lower > upper"):
        static_optimization(A, P, arm, 0.0, lower=0.6, upper=0.5)
    with pytest.raises(ParameterError, match="target"):
        static_optimization(A, P, arm, np.nan)
    with pytest.raises(ParameterError, match="moment_arm"):
        static_optimization(A, P, arm[:3], 0.0)
    with pytest.raises(ParameterError, match="broadcast"):
        static_optimization(np.ones((3, 4)), P, arm, np.zeros(5))
    with pytest.raises(ParameterError, match="knee.moment_arm"):
        static_optimization(A, P, arm, 0.0, knee=KneeBalance(np.zeros(3), 0.0))


# ============================================================================ MDC


def test_mdc_sums_to_one_and_zero_where_silent():
    rng = np.random.default_rng(8)
    moments = rng.normal(0.0, 20.0, (5, 100, 4))
    moments[:, 10] = 0.0
    values = mdc(moments)
    sums = values.sum(axis=-1)
    active = np.any(moments != 0.0, axis=-1)
    np.testing.assert_allclose(sums[active], 1.0, atol=1e-14)
    assert np.all(values[~active] == 0.0)
    assert np.all((values >= 0.0) & (values <= 1.0))
    np.testing.assert_array_equal(mdc(-moments), values)  # flexion and extension count alike


def test_mdc_window_mean_known_value():
    phase = np.arange(100) / 100
    moments = np.zeros((100, 4))
    moments[:, 0] = 1.0
    moments[35:66, 0] = 0.0
    moments[35:66, 2] = -2.0  # the window 35–65 % (inclusive: 31 samples)
    mean = mdc_window_mean(mdc(moments), phase)
    np.testing.assert_allclose(mean, [0.0, 0.0, 1.0, 0.0])
    assert MDC_WINDOW == (0.35, 0.65)
    stacked = mdc_window_mean(mdc(np.stack([moments, moments])), phase)
    assert stacked.shape == (2, 4)
    with pytest.raises(ParameterError, match="phase"):
        mdc_window_mean(mdc(moments), phase[:50])
    with pytest.raises(ParameterError, match="window"):
        mdc_window_mean(mdc(moments), phase, window=(0.7, 0.3))


def test_newton_path_equals_exact_enumeration():
    """The fast dual Newton (accepted only where KKT holds) gives the enumeration's answer."""
    from exotendon._qp import _solve_two_equalities

    rng = np.random.default_rng(9)
    n = 3000
    A, P, arm, target, kb = _instances(rng, n, True)
    c, d = arm * A, kb.moment_arm * A
    b = target - np.sum(arm * P, axis=-1) + rng.normal(0.0, 5.0, n) * (np.arange(n) % 3 == 0)
    bk = kb.target - np.sum(kb.moment_arm * P, axis=-1) + rng.normal(0.0, 5.0, n) * (np.arange(n) % 4 == 0)
    lo, hi = np.zeros((n, 4)), np.ones((n, 4))
    fast = _solve_two_equalities(c, d, b, bk, lo, hi, newton=True)
    exact = _solve_two_equalities(c, d, b, bk, lo, hi, newton=False)
    np.testing.assert_allclose(fast[0], exact[0], atol=1e-9, rtol=0)
    np.testing.assert_array_equal(fast[2], exact[2])
    np.testing.assert_array_equal(fast[3], exact[3])


def test_hip_and_knee_both_unreachable():
    """Hip beyond its range: hip shortfall as without the knee; knee then projected on the knee
    range reachable at the hip bound (LP reference)."""
    rng = np.random.default_rng(11)
    n = 40
    A, P, arm, _, kb = _instances(rng, n, True)
    c, d = arm * A, kb.moment_arm * A
    hip_max = np.sum(arm * P, axis=-1) + np.sum(np.maximum(c, 0.0), axis=-1)
    target = hip_max + 10.0
    knee_passive = np.sum(kb.moment_arm * P, axis=-1)
    knee_target = knee_passive + rng.normal(0.0, 60.0, n)
    r = static_optimization(A, P, arm, target, knee=KneeBalance(kb.moment_arm, knee_target))
    assert not r.feasible.any()
    np.testing.assert_allclose(r.shortfall, 10.0, atol=1e-9)
    for i in range(n):
        kw = dict(A_eq=c[i][None], b_eq=[hip_max[i] - np.sum(arm[i] * P[i])], bounds=[(0, 1)] * 4, method="highs")
        k_hi = -linprog(-d[i], **kw).fun + knee_passive[i]
        k_lo = linprog(d[i], **kw).fun + knee_passive[i]
        expected = knee_target[i] - np.clip(knee_target[i], k_lo, k_hi)
        assert r.knee_residual[i] == pytest.approx(expected, abs=1e-7)


# ------------------------------------------------------------------ bounded seed rule (issue 11)
def _random_bounded_case(rng, shape=(40, 60)):
    """Baselines inside each muscle's range [Q, H] (flexors) / [H, Q] (extensors)."""
    q = np.concatenate([rng.uniform(0.0, 5.0, shape + (2,)), rng.uniform(-5.0, 0.0, shape + (2,))], axis=-1)
    cap = np.concatenate([rng.uniform(10.0, 60.0, shape + (2,)), -rng.uniform(10.0, 60.0, shape + (2,))], axis=-1)
    h = q + cap
    base = q + rng.uniform(0.0, 1.0, shape + (4,)) * cap
    return base, q, h


def test_bounded_seed_stays_in_range_and_balances_with_the_shortfall():
    rng = np.random.default_rng(11)
    base, q, h = _random_bounded_case(rng)
    m_j = rng.uniform(-40.0, 200.0, base.shape[:-1])
    r = redistribute_seed(base, m_j, max_isometric_force=F_MAX, moment_range=(q, h))
    lo, hi = np.minimum(q, h), np.maximum(q, h)
    assert np.all(r.muscle_moments >= lo - 1e-12) and np.all(r.muscle_moments <= hi + 1e-12)
    # Σ new + M_J + shortfall = Σ baseline, everywhere
    np.testing.assert_allclose(r.muscle_moments.sum(-1) + m_j + r.shortfall, base.sum(-1), atol=1e-9)
    # shortfall = demand − what the bounded muscles can give: for M_J > 0 the flexors' active
    # part plus the extensors' room to a = 1
    give = np.sum(np.where(FLEXOR_MASK, base - q, base - h), axis=-1)
    pos = m_j > 0
    np.testing.assert_allclose(r.shortfall[pos], -np.maximum(m_j - give, 0.0)[pos], atol=1e-9)
    neg = m_j < 0  # M_J < 0: the flexors add up to a = 1
    room = np.sum(np.where(FLEXOR_MASK, h - base, 0.0), axis=-1)
    np.testing.assert_allclose(r.shortfall[neg], np.maximum(-m_j - room, 0.0)[neg], atol=1e-9)


def test_bounded_seed_unloads_active_flexors_first_in_proportion():
    base = np.array([30.0, 10.0, -5.0, -15.0])
    q = np.array([5.0, 2.0, 0.0, 0.0])
    h = np.array([60.0, 40.0, -20.0, -30.0])
    r = redistribute_seed(base, np.array(16.5), max_isometric_force=F_MAX, moment_range=(q, h))
    np.testing.assert_allclose(r.muscle_moments, [17.5, 6.0, -5.0, -15.0])  # extensors unchanged
    assert r.branch == SEED_FLEXORS_ABSORB and r.shortfall == 0.0
    # beyond the flexors' active part (33 N·m) they stop at their passive moment and the
    # extensors share the rest in proportion to their active extension (5 : 15), capped at a = 1
    r = redistribute_seed(base, np.array(45.0), max_isometric_force=F_MAX, moment_range=(q, h))
    np.testing.assert_allclose(r.muscle_moments, [5.0, 2.0, -8.0, -24.0])
    assert r.branch == SEED_EXTENSORS_RESIST and r.shortfall == 0.0
    # the hamstrings' cap (−30) passes the excess on to the gluteus maximus (water-filling)
    r = redistribute_seed(base, np.array(60.0), max_isometric_force=F_MAX, moment_range=(q, h))
    np.testing.assert_allclose(r.muscle_moments, [5.0, 2.0, -17.0, -30.0])
    assert r.shortfall == 0.0
    r = redistribute_seed(base, np.array(0.0), max_isometric_force=F_MAX, moment_range=(q, h))
    np.testing.assert_array_equal(r.muscle_moments, base)  # M_J = 0: the baseline, bit for bit


def test_continuous_optimum_is_grid_independent():
    from exotendon.numerics import optimal_stiffness

    def f(j):  # a flat, asymmetric minimum at 63.4: the grid parabola misses it
        return 70.0 - 0.5 * np.exp(-((j - 63.4) / 30.0) ** 2) + 1e-4 * max(j - 63.4, 0.0) ** 1.5

    found = []
    for step in (50.0, 25.0, 10.0, 5.0):
        j = np.arange(0.0, 1001.0, step)
        r = optimal_stiffness(j, [f(x) for x in j], reference=f(0.0), energy_at=f)
        assert r.continuous and r.evaluations > 0
        found.append(r.stiffness)
    assert max(found) - min(found) <= 0.5 and abs(np.mean(found) - 63.4) < 0.5


@pytest.mark.parametrize("monoarticular", [True, False])
def test_boundary_path_equals_exact_enumeration(monoarticular):
    """Unreachable hip + knee targets (issue 13): the zonotope-boundary solve gives the
    enumeration's activations (to the enumeration's own tolerance, 1e-10 of the moment scale)
    and meets the projected targets at least as well; with two monoarticular muscles (knee arm
    0) the edges of constant knee moment are shared by two parallel generators."""
    from exotendon._qp import _boundary_two, _enumerate_two, _project_two, _solve_two_equalities

    rng = np.random.default_rng(13)
    n = 3000
    A, P, arm, target, kb = _instances(rng, n, True)
    knee_arm = kb.moment_arm if monoarticular else kb.moment_arm + rng.uniform(0.005, 0.02, (n, 4))
    c, d = arm * A, knee_arm * A
    b = target - np.sum(arm * P, axis=-1) + rng.normal(0.0, 80.0, n)
    bk = kb.target - np.sum(knee_arm * P, axis=-1) + rng.normal(0.0, 80.0, n)
    lo = np.where(rng.uniform(size=(n, 4)) < 0.1, 0.3, 0.0)   # a few pinned-like narrow boxes
    hi = np.where(lo > 0.0, 0.3, 1.0)
    b1p, b2p = _project_two(c, d, b, bk, lo, hi)
    moved = (np.abs(b - b1p) > 1e-9) | (np.abs(bk - b2p) > 1e-9)
    assert moved.mean() > 0.3  # the case under test is common here
    fast = _solve_two_equalities(c, d, b, bk, lo, hi, boundary_beyond=1e-9)
    exact, _ = _enumerate_two(c[moved], d[moved], b1p[moved], b2p[moved], lo[moved], hi[moved])
    direct, ok = _boundary_two(c[moved], d[moved], b1p[moved], b2p[moved], lo[moved], hi[moved])
    assert ok.all()  # no sample left to the enumeration: the boundary solve itself is compared
    np.testing.assert_allclose(direct, exact, atol=1e-7, rtol=0)
    np.testing.assert_allclose(fast[0][moved], exact, atol=1e-7, rtol=0)
    res = lambda a: np.maximum(np.abs(np.sum(c[moved] * a, -1) - b1p[moved]),  # noqa: E731
                               np.abs(np.sum(d[moved] * a, -1) - b2p[moved]))
    scale = np.sum((np.abs(c) + np.abs(d))[moved], axis=-1)
    assert np.all(res(fast[0][moved]) <= 1e-12 * scale + np.maximum(res(exact), 0.0))
    assert np.all((fast[0] >= lo) & (fast[0] <= hi))


def test_compiled_seed_rule_is_the_same_in_every_layout():
    """bounded_seed (compiled, one sample at a time) gives, on strided muscles-first views of a
    (K, N, M) block with a broadcast baseline, exactly what it gives sample by sample."""
    rng = np.random.default_rng(5)
    base, q, h = _random_bounded_case(rng, (7, 9))
    base = base[:1]  # one baseline, broadcast over the 7 rows
    m_j = rng.uniform(-60.0, 200.0, (7, 9))
    split = bounded_seed(np.moveaxis(base, -1, 0), m_j, np.moveaxis(q, -1, 0), np.moveaxis(h, -1, 0), FLEXOR_MASK)
    new, short, t, extra, branch = (split.moments, split.shortfall, split.flexor_demand, split.extensor_extra,
                                    split.branch)
    assert new.shape == (4, 7, 9) and short.shape == branch.shape == (7, 9)
    for k, n in [(0, 0), (3, 4), (6, 8), (5, 1)]:
        one = bounded_seed(base[0, n][:, None], m_j[k, n][None], q[k, n][:, None], h[k, n][:, None], FLEXOR_MASK)
        np.testing.assert_array_equal(new[:, k, n], one.moments[:, 0])
        assert (short[k, n], t[k, n], extra[k, n], branch[k, n]) == (
            one.shortfall[0], one.flexor_demand[0], one.extensor_extra[0], one.branch[0])


def test_negative_spring_moment_without_active_flexion_shares_by_capacity():
    # the flexors at their passive moment (no active flexion, T = 0): −M_J is shared in
    # proportion to their capacity H − Q (40 : 20), each capped at a = 1
    base = np.array([5.0, 2.0, -5.0, -15.0])
    q = np.array([5.0, 2.0, 0.0, 0.0])
    h = np.array([45.0, 22.0, -20.0, -30.0])
    r = redistribute_seed(base, np.array(-30.0), max_isometric_force=F_MAX, moment_range=(q, h))
    np.testing.assert_allclose(r.muscle_moments, [25.0, 12.0, -5.0, -15.0], rtol=0, atol=1e-12)
    assert r.branch == SEED_NO_FLEXOR_DEMAND and r.shortfall == 0.0
    # beyond both caps (60 N·m) the rest is the (positive: flexion missing) shortfall
    r = redistribute_seed(base, np.array(-70.0), max_isometric_force=F_MAX, moment_range=(q, h))
    np.testing.assert_allclose(r.muscle_moments, [45.0, 22.0, -5.0, -15.0], rtol=0, atol=1e-12)
    assert r.shortfall == pytest.approx(10.0, abs=1e-12)


def test_muscle_without_hip_or_knee_arm_stays_at_zero_activation():
    # c_i = d_i = 0 (no moment arm): the compiled solvers must not divide by it; the muscle
    # takes clip(0) = its lower bound and the others balance the moments
    A = np.full(4, 1000.0)
    arm = np.array([0.03, 0.0, -0.05, -0.02])
    r = static_optimization(A, np.zeros(4), arm, np.array([15.0, -20.0]), lower=0.0, upper=1.0)
    assert r.feasible.all()
    np.testing.assert_array_equal(r.activation[:, 1], 0.0)
    np.testing.assert_allclose(r.hip_moment, [15.0, -20.0], atol=1e-9)
    knee = KneeBalance(np.array([0.0, 0.0, 0.0, -0.03]), np.array([-3.0, -6.0]))
    r = static_optimization(A, np.zeros(4), arm, np.array([15.0, -20.0]), knee=knee)
    assert r.feasible.all()
    np.testing.assert_array_equal(r.activation[:, 1], 0.0)
    np.testing.assert_allclose(r.knee_moment, [-3.0, -6.0], atol=1e-9)


def test_bounded_seed_keeps_a_baseline_within_the_activation_tolerance_of_its_range():
    """A calibrated baseline a hair below a = 0 (within the calibration's ACTIVATION_TOLERANCE,
    e.g. a = −6e-7 after the step-I solve) is inside its range: with no spring moment the rule
    leaves it unchanged and reports no shortfall. Beyond the tolerance it is still clipped and
    counted (docs/sweep.md, "Mode seed"; regression of the paper model's 85 % GC sample, which
    was infeasible at every J > 0)."""
    from exotendon import _sweep_jit
    from exotendon.calibration import ACTIVATION_TOLERANCE

    assert _sweep_jit.BASELINE_SLACK == ACTIVATION_TOLERANCE
    q = np.array([[5.0], [2.0], [0.0], [0.0]])
    h = np.array([[60.0], [40.0], [-20.0], [-30.0]])
    for a_rf, expect_short in ((-6e-7, 0.0), (-1e-4, True)):
        base = np.array([[30.0], [2.0 + a_rf * 38.0], [-5.0], [-15.0]])
        split = bounded_seed(base, np.array([0.0]), q, h, FLEXOR_MASK)
        new, shortfall = split.moments, split.shortfall
        if expect_short is True:
            assert abs(shortfall[0]) == pytest.approx(1e-4 * 38.0, rel=1e-6)
        else:
            assert shortfall[0] == 0.0
            np.testing.assert_array_equal(new, base)
