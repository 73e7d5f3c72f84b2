"""Tests of exotendon.curves (SPEC §2): key points, derivatives, inverses, monotonicity, OpenSim.

Tolerances
----------
* Key points given by construction (f_L(1), f_V(0), f_T(0.049), f_ME(0)): 1e-12 absolute.
* Analytic vs central finite-difference derivatives (step h = 1e-6, error O(h²) + O(eps/h)):
  |analytic - FD| ≤ 1e-6 · max(1, |analytic|), on dense grids excluding ±1e-4 around the
  kinks / steps (luo2022 f_V and f_ME at ṽ = 0, luo2022 f_PE at l̃ = 1, luo2022 f_T at ε = 0).
* Inverse round trips: 1e-12 absolute (in the multiplier or force) / 1e-12 in velocity, strain.
* OpenSim 4.x DeGrooteFregly2016Muscle functions: 1e-9 absolute on dense grids.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from exotendon import curves as cv
from exotendon.curves import degroote2016
from exotendon.errors import ParameterError

KEY_TOL = 1e-12
FD_STEP = 1e-6
FD_RTOL = 1e-6
KINK_GAP = 1e-4
OPENSIM_TOL = 1e-9

SETS = [cv.get_curve_set(name) for name in cv.CURVE_SETS]
SET_IDS = list(cv.CURVE_SETS)

# (curve, derivative, grid lo, grid hi, kink locations to exclude)
DERIVATIVE_CASES = {
    "luo2022_fl": (
        cv.luo2022_active_force_length,
        cv.luo2022_active_force_length_derivative,
        0.3,
        1.8,
        (),
    ),
    "luo2022_fv": (
        cv.luo2022_force_velocity,
        cv.luo2022_force_velocity_derivative,
        -1.5,
        1.5,
        (0.0,),
    ),
    "luo2022_fpe": (
        cv.luo2022_passive_force_length,
        cv.luo2022_passive_force_length_derivative,
        0.4,
        1.8,
        (1.0,),
    ),
    "luo2022_ft": (
        cv.luo2022_tendon_force_length,
        cv.luo2022_tendon_force_length_derivative,
        -0.03,
        0.1,
        (0.0,),
    ),
    "degroote2016_fl": (
        cv.degroote2016_active_force_length,
        cv.degroote2016_active_force_length_derivative,
        0.2,
        1.8,
        (),
    ),
    "degroote2016_fv": (
        cv.degroote2016_force_velocity,
        cv.degroote2016_force_velocity_derivative,
        -1.5,
        1.5,
        (),
    ),
    "degroote2016_fpe": (
        cv.degroote2016_passive_force_length,
        cv.degroote2016_passive_force_length_derivative,
        0.2,
        1.8,
        (),
    ),
    "degroote2016_ft": (
        cv.degroote2016_tendon_force_length,
        cv.degroote2016_tendon_force_length_derivative,
        -0.05,
        0.1,
        (),
    ),
    "metabolic": (cv.metabolic_rate, cv.metabolic_rate_derivative, -1.5, 1.5, (0.0,)),
}


# --------------------------------------------------------------------------------------------
# key points
# --------------------------------------------------------------------------------------------
def test_luo2022_key_points():
    assert cv.luo2022_active_force_length(1.0) == pytest.approx(1.0, abs=KEY_TOL)
    assert cv.luo2022_force_velocity(0.0) == pytest.approx(1.0, abs=KEY_TOL)
    assert cv.luo2022_force_velocity(1.0) == pytest.approx(0.0, abs=KEY_TOL)  # max shortening
    assert cv.luo2022_force_velocity(-1.0) == pytest.approx(1.8, abs=KEY_TOL)  # eccentric max
    assert cv.luo2022_tendon_force_length(0.049) == pytest.approx(1.0, abs=KEY_TOL)
    assert cv.luo2022_tendon_force_length(0.0) == 0.0
    assert cv.luo2022_tendon_force_length(-0.01) == 0.0  # slack tendon
    # active force-length, paper form: half-width points of the Otten curve
    lt = np.array([0.5, 1.5])
    expected = np.exp(-np.abs((lt**0.87 - 1.0) / 0.39) ** 3.19)
    np.testing.assert_allclose(cv.luo2022_active_force_length(lt), expected, rtol=1e-14)
    # hand-computed points of the repaired eq. 7: (1 - 0.5)/(1 + 2) and 1.8 - 0.8*0.5/(1 + 15.12)
    assert cv.luo2022_force_velocity(0.5) == pytest.approx(0.5 / 3.0, rel=1e-14)
    assert cv.luo2022_force_velocity(-0.5) == pytest.approx(1.8 - 0.4 / 16.12, rel=1e-14)


def test_luo2022_k_restored_not_printed_k1():
    """K = 4 (SPEC §2), not the printed (1 - ṽ)/(1 + ṽ) (which gives 1/3 at ṽ = 0.5)."""
    assert cv.LUO2022_FV_K == 4.0
    assert cv.LUO2022_FV_ECCENTRIC_SHAPE == pytest.approx(30.24, abs=1e-12)
    assert abs(cv.luo2022_force_velocity(0.5) - 1.0 / 3.0) > 0.1


def test_luo2022_passive_step_at_optimal_length():
    """f_PE is 0 at and below l̃ = 1 and jumps to 0.0238 just above (the paper's step)."""
    assert cv.luo2022_passive_force_length(1.0) == 0.0
    assert cv.luo2022_passive_force_length(0.7) == 0.0
    assert cv.luo2022_passive_force_length(1.0 + 1e-12) == pytest.approx(0.0238, rel=1e-9)
    assert cv.luo2022_passive_force_length(1.5) == pytest.approx(0.0238 * np.exp(5.31 * 0.5))


def test_degroote2016_key_points():
    # f_L(1) = 1 by OpenSim's choice of b11: to 1e-12 (actual error ~2e-16)
    assert cv.degroote2016_active_force_length(1.0) == pytest.approx(1.0, abs=KEY_TOL)
    # f_V: 1 at rest, 0 at maximum shortening ṽ = 1, 1.7943 at ṽ = -1 (OpenSim f_V(+1))
    assert cv.degroote2016_force_velocity(0.0) == pytest.approx(1.0, abs=KEY_TOL)
    assert cv.degroote2016_force_velocity(1.0) == pytest.approx(0.0, abs=KEY_TOL)
    assert cv.degroote2016_force_velocity(-1.0) == pytest.approx(1.7943429635553, abs=1e-12)
    # tendon with OpenSim 4.x c1 = c3 = 0.2, c2 = 1: exactly 0 at slack, 1 at 4.9 % strain
    assert cv.degroote2016_tendon_force_length(0.0) == pytest.approx(0.0, abs=KEY_TOL)
    assert cv.degroote2016_tendon_force_length(0.049) == pytest.approx(1.0, abs=KEY_TOL)
    assert cv.DEGROOTE2016_TENDON_KT == pytest.approx(np.log(6.0) / 0.049, rel=1e-14)
    # tendon goes compressive below slack, towards -c3 = -0.2
    assert -0.2 < cv.degroote2016_tendon_force_length(-0.2) < -0.199
    # passive: 0 at OpenSim's minimum length 0.2, 1 at 1 + e0 = 1.6, 0.0182 at l̃ = 1
    assert cv.degroote2016_passive_force_length(0.2) == pytest.approx(0.0, abs=KEY_TOL)
    assert cv.degroote2016_passive_force_length(1.6) == pytest.approx(1.0, abs=KEY_TOL)
    offset = np.exp(4.0 * (0.2 - 1.0) / 0.6)
    expected = (1.0 - offset) / (np.exp(4.0) - offset)
    assert cv.degroote2016_passive_force_length(1.0) == pytest.approx(expected, rel=1e-14)
    assert expected == pytest.approx(0.018228823820, abs=1e-11)


def test_degroote2016_active_force_length_peak():
    """The three-Gaussian f_L peaks at 1.00107 at l̃ ≈ 1.0133, not exactly at 1."""
    lt = np.linspace(0.9, 1.1, 200_001)
    f = cv.degroote2016_active_force_length(lt)
    i = int(np.argmax(f))
    assert lt[i] == pytest.approx(1.01329, abs=1e-4)
    assert f[i] == pytest.approx(1.0010734, abs=1e-6)


def _degroote2016_gaussians_broadcast(x):
    """OpenSim's three f_L terms and their derivatives as one (..., 3) broadcast (the form
    degroote2016.py had before it evaluated them term by term in place)."""
    b = degroote2016.DEGROOTE2016_FL_B
    xe = np.asarray(x, dtype=float)[..., None]
    b1, b2, b3, b4 = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = b3 + b4 * xe  # b4 = 0 (3rd term) times ±inf: NaN, as in the in-place form
        g = b1 * np.exp(-0.5 * (xe - b2) ** 2 / s**2)
        dg = g * (b2 - xe) * (b3 + b2 * b4) / s**3
    return np.where(s == 0.0, 0.0, g).sum(axis=-1), np.where(s == 0.0, 0.0, dg).sum(axis=-1)


@pytest.mark.parametrize("shape", [(), (1,), (7,), (3, 5), (2, 4, 101)])
def test_degroote2016_active_force_length_same_bits_as_broadcast(shape):
    """The term-by-term in-place f_L and df_L/dl̃ equal the broadcast formula bit for bit (every
    shape, a dense grid with the zero widths, 0, NaN and ±inf): the calibrations depend on it."""
    b = degroote2016.DEGROOTE2016_FL_B
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1e300, -1e300, 5e-324,
                        *(-b[:2, 2] / b[:2, 3])])  # the two zero widths
    grid = np.concatenate([special, np.linspace(-1.0, 3.0, 8001), np.random.default_rng(1).uniform(0, 2, 4000)])
    n = int(np.prod(shape))
    with np.errstate(over="ignore"):  # ±1e300 overflow (x - b2)², as they always did: not a finding here
        _same_bits_as_broadcast(grid, shape, n)


def _same_bits_as_broadcast(grid, shape, n):
    for start in range(0, grid.size - n, max(n, 1) * 997 + 1):
        x = grid[start:start + n].reshape(shape)
        fl, dfl = _degroote2016_gaussians_broadcast(x)
        got, dgot = cv.degroote2016_active_force_length(x), cv.degroote2016_active_force_length_derivative(x)
        assert np.shape(got) == np.shape(fl) and np.shape(dgot) == np.shape(dfl)
        assert np.array_equal(got, fl, equal_nan=True) and np.array_equal(dgot, dfl, equal_nan=True)
    for x in (grid, grid[:grid.size // 7 * 7].reshape(-1, 7)):
        fl, dfl = _degroote2016_gaussians_broadcast(x)
        assert np.array_equal(cv.degroote2016_active_force_length(x), fl, equal_nan=True)
        assert np.array_equal(cv.degroote2016_active_force_length_derivative(x), dfl, equal_nan=True)
        assert np.array_equal(np.signbit(cv.degroote2016_active_force_length(x)), np.signbit(fl))


@pytest.mark.parametrize("shape", [(), (1,), (7,), (3, 5), (2, 4, 101)])
def test_degroote2016_force_velocity_and_passive_same_bits_as_formula(shape):
    """The in-place f_V and f_PE equal their formulas written as expressions, bit for bit."""
    d = degroote2016
    offset = np.exp(d.DEGROOTE2016_PE_KPE * (d.DEGROOTE2016_MIN_NORM_FIBER_LENGTH - 1.0) / d.DEGROOTE2016_PE_E0)
    denom = np.exp(d.DEGROOTE2016_PE_KPE) - offset  # f_PE(0.2) = 0, f_PE(1 + e0) = 1
    grid = np.concatenate([[0.0, -0.0, np.nan, np.inf, -np.inf, 1e300, -1e300, 5e-324],
                           np.linspace(-3.0, 3.0, 12001), np.random.default_rng(2).uniform(-1, 2, 4000)])
    n = int(np.prod(shape))
    with np.errstate(over="ignore", invalid="ignore"):
        for start in range(0, grid.size - n, max(n, 1) * 983 + 1):
            x = grid[start:start + n].reshape(shape)
            fv = d.DEGROOTE2016_FV_D1 * np.arcsinh(d.DEGROOTE2016_FV_D2 * (-x) + d.DEGROOTE2016_FV_D3) + d.DEGROOTE2016_FV_D4
            e = np.exp(d.DEGROOTE2016_PE_KPE * (x - 1.0) / d.DEGROOTE2016_PE_E0)
            fpe = (e - offset) / denom
            got_v, got_p = cv.degroote2016_force_velocity(x), cv.degroote2016_passive_force_length(x)
            assert np.shape(got_v) == np.shape(fv) and np.shape(got_p) == np.shape(fpe)
            assert np.array_equal(got_v, fv, equal_nan=True) and np.array_equal(got_p, fpe, equal_nan=True)
        for x in (grid, grid[:grid.size // 7 * 7].reshape(-1, 7)):
            fv = d.DEGROOTE2016_FV_D1 * np.arcsinh(d.DEGROOTE2016_FV_D2 * (-x) + d.DEGROOTE2016_FV_D3) + d.DEGROOTE2016_FV_D4
            fpe = (np.exp(d.DEGROOTE2016_PE_KPE * (x - 1.0) / d.DEGROOTE2016_PE_E0) - offset) / denom
            assert np.array_equal(cv.degroote2016_force_velocity(x), fv, equal_nan=True)
            assert np.array_equal(cv.degroote2016_passive_force_length(x), fpe, equal_nan=True)


def test_tendon_strain_at_one_norm_force_both_sets():
    for curves in SETS:
        assert curves.tendon_force_length(0.049) == pytest.approx(1.0, abs=KEY_TOL)
        assert curves.tendon_force_length_inverse(1.0) == pytest.approx(0.049, abs=KEY_TOL)


def test_luo2022_tendon_equals_opensim_form_in_tension():
    """SPEC §2: the luo2022 tendon is the DeGroote (OpenSim) curve, cut to 0 for ε ≤ 0."""
    e = np.linspace(1e-6, 0.1, 501)
    np.testing.assert_allclose(
        cv.luo2022_tendon_force_length(e), cv.degroote2016_tendon_force_length(e), rtol=1e-12,
        atol=1e-14,  # c1 exp(.) - c3 cancels near ε = 0 (rounding only)
    )
    e_slack = np.linspace(-0.1, 0.0, 11)
    assert np.all(cv.luo2022_tendon_force_length(e_slack) == 0.0)
    assert np.all(cv.degroote2016_tendon_force_length(e_slack[:-1]) < 0.0)


def test_metabolic_rate_at_zero_from_both_sides():
    # f_ME is no longer a slot of the curve sets (exotendon.energy holds the metabolic model)
    assert not hasattr(SETS[0], "metabolic_rate")
    f = cv.metabolic_rate
    assert f(0.0) == pytest.approx(0.07, abs=KEY_TOL)
    assert f(-1e-13) == pytest.approx(0.07, abs=1e-11)
    assert f(1e-13) == pytest.approx(0.07, abs=1e-11)
    # the two closed forms at 0: 0.23 - 0.16 and 0.01 + 0.06
    assert 0.23 - 0.16 == pytest.approx(0.07, abs=KEY_TOL)
    assert 0.01 + 0.06 == pytest.approx(0.07, abs=KEY_TOL)


def test_metabolic_rate_values():
    assert cv.metabolic_rate(1.0) == pytest.approx(0.23 - 0.16 * np.exp(-8.0), rel=1e-14)
    assert cv.metabolic_rate(-1.0) == pytest.approx(0.01 + 0.11 + 0.06 * np.exp(-23.0), rel=1e-14)
    # minimum in lengthening where -0.11 + 1.38 exp(23 ṽ) = 0
    v_min = np.log(0.11 / 1.38) / 23.0
    assert cv.metabolic_rate_derivative(v_min) == pytest.approx(0.0, abs=1e-14)
    v = np.linspace(-1.5, 1.5, 30001)
    assert v[np.argmin(cv.metabolic_rate(v))] == pytest.approx(v_min, abs=1e-4)


@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
def test_force_velocity_continuous_at_zero(curves):
    eps = 1e-12
    left, mid, right = curves.force_velocity(np.array([-eps, 0.0, eps]))
    assert mid == pytest.approx(1.0, abs=KEY_TOL)
    assert abs(left - mid) < 1e-10 and abs(right - mid) < 1e-10
    assert left > mid > right  # decreasing through 0


def test_luo2022_force_velocity_slope_kink_at_zero():
    """The repaired eq. 7 is continuous but its slope jumps at 0: -5 vs -0.8·31.24."""
    assert cv.luo2022_force_velocity_derivative(1e-9) == pytest.approx(-5.0, rel=1e-7)
    assert cv.luo2022_force_velocity_derivative(-1e-9) == pytest.approx(-0.8 * 31.24, rel=1e-7)


# --------------------------------------------------------------------------------------------
# sign conventions
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
def test_shortening_positive_velocity_reduces_force(curves):
    """ṽ > 0 is shortening (force below isometric), ṽ < 0 lengthening (force above)."""
    assert curves.force_velocity(0.3) < 1.0 < curves.force_velocity(-0.3)
    assert curves.force_velocity_inverse(0.5) > 0.0 > curves.force_velocity_inverse(1.5)
    # metabolic cost is higher in shortening than in lengthening at the same speed
    assert cv.metabolic_rate(0.3) > cv.metabolic_rate(-0.3)


def test_degroote2016_velocity_convention_is_mirrored_opensim_formula():
    """Our degroote2016 f_V(ṽ) is OpenSim's lengthening-positive curve at -ṽ."""
    v = np.linspace(-1.2, 1.2, 241)
    d1, d2 = cv.DEGROOTE2016_FV_D1, cv.DEGROOTE2016_FV_D2
    d3, d4 = cv.DEGROOTE2016_FV_D3, cv.DEGROOTE2016_FV_D4

    def opensim_form(v_lengthening):
        t = d2 * v_lengthening + d3
        return d1 * np.log(t + np.sqrt(t * t + 1.0)) + d4

    np.testing.assert_allclose(cv.degroote2016_force_velocity(v), opensim_form(-v), atol=1e-12)
    assert not np.allclose(cv.degroote2016_force_velocity(v), opensim_form(v), atol=1e-3)


# --------------------------------------------------------------------------------------------
# derivatives
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", list(DERIVATIVE_CASES), ids=list(DERIVATIVE_CASES))
def test_derivative_matches_finite_difference(case):
    f, df, lo, hi, kinks = DERIVATIVE_CASES[case]
    x = np.linspace(lo, hi, 4001)
    for k in kinks:
        x = x[np.abs(x - k) > KINK_GAP]
    fd = (f(x + FD_STEP) - f(x - FD_STEP)) / (2.0 * FD_STEP)
    analytic = df(x)
    err = np.abs(analytic - fd) / np.maximum(1.0, np.abs(analytic))
    assert err.max() < FD_RTOL, f"{case}: max scaled error {err.max():.2e} at x = {x[err.argmax()]}"


@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
def test_curve_set_derivatives_are_the_right_ones(curves):
    pairs = [
        (curves.active_force_length, curves.active_force_length_derivative, 1.2),
        (curves.force_velocity, curves.force_velocity_derivative, 0.4),
        (curves.passive_force_length, curves.passive_force_length_derivative, 1.3),
        (curves.tendon_force_length, curves.tendon_force_length_derivative, 0.03),
        (cv.metabolic_rate, cv.metabolic_rate_derivative, -0.4),
        (curves.tendon_force_length_integral, curves.tendon_force_length, 0.03),
    ]
    for f, df, x in pairs:
        fd = (f(x + FD_STEP) - f(x - FD_STEP)) / (2.0 * FD_STEP)
        assert float(df(x)) == pytest.approx(float(fd), rel=FD_RTOL, abs=FD_RTOL)


# --------------------------------------------------------------------------------------------
# inverses
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
def test_tendon_inverse_round_trip(curves):
    strain = np.linspace(1e-5, 0.1, 2001)
    np.testing.assert_allclose(
        curves.tendon_force_length_inverse(curves.tendon_force_length(strain)), strain, atol=1e-12
    )
    force = np.linspace(1e-6, 5.0, 2001)  # OpenSim's normalized tendon force range is [0, 5]
    np.testing.assert_allclose(
        curves.tendon_force_length(curves.tendon_force_length_inverse(force)), force, atol=1e-12
    )


def test_luo2022_tendon_inverse_slack_and_compression():
    """Zero or compressive force maps to the slack length ε = 0 (the curve is 0 for ε ≤ 0)."""
    np.testing.assert_array_equal(cv.luo2022_tendon_force_length_inverse([-1.0, 0.0]), [0.0, 0.0])


def test_degroote2016_tendon_inverse_domain():
    """OpenSim's tendon curve is > -0.2; the inverse covers (-0.2, ∞) and is NaN elsewhere."""
    strain = np.linspace(-0.15, 0.0, 151)
    np.testing.assert_allclose(
        cv.degroote2016_tendon_force_length_inverse(cv.degroote2016_tendon_force_length(strain)),
        strain,
        atol=1e-11,
    )
    assert np.all(np.isnan(cv.degroote2016_tendon_force_length_inverse([-0.2, -0.5])))


@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
def test_force_velocity_inverse_round_trip(curves):
    v = np.linspace(-1.0, 1.0, 2001)
    np.testing.assert_allclose(
        curves.force_velocity_inverse(curves.force_velocity(v)), v, atol=1e-12
    )
    m = np.linspace(0.0, 1.79, 2001)
    np.testing.assert_allclose(
        curves.force_velocity(curves.force_velocity_inverse(m)), m, atol=1e-12
    )
    # the physiological ends: f_V = 0 <-> maximum shortening ṽ = 1
    assert curves.force_velocity_inverse(0.0) == pytest.approx(1.0, abs=KEY_TOL)
    assert curves.force_velocity_inverse(1.0) == pytest.approx(0.0, abs=KEY_TOL)


def test_luo2022_force_velocity_domain_extension():
    """Extended formulas: strictly decreasing on ℝ onto (-1/4, 1.8 + 0.8/30.24)."""
    assert cv.luo2022_force_velocity_inverse(1.8) == pytest.approx(-1.0, abs=KEY_TOL)
    # faster than V_max in shortening: negative multiplier, inverse consistent
    v = np.array([1.5, 3.0, 100.0])
    m = cv.luo2022_force_velocity(v)
    assert np.all((m < 0.0) & (m > -0.25))
    np.testing.assert_allclose(cv.luo2022_force_velocity_inverse(m), v, rtol=1e-9)
    # faster than V_max in lengthening: above 1.8, below the supremum
    v = np.array([-1.5, -3.0, -100.0])
    m = cv.luo2022_force_velocity(v)
    assert np.all((m > 1.8) & (m < cv.LUO2022_FV_SUPREMUM))
    np.testing.assert_allclose(cv.luo2022_force_velocity_inverse(m), v, rtol=1e-9)
    assert cv.LUO2022_FV_SUPREMUM == pytest.approx(1.8 + 0.8 / 30.24, rel=1e-14)
    assert cv.luo2022_force_velocity(-1e9) == pytest.approx(cv.LUO2022_FV_SUPREMUM, abs=1e-8)
    assert cv.luo2022_force_velocity(1e9) == pytest.approx(-0.25, abs=1e-8)
    # multipliers no velocity produces: NaN, not a clipped value
    out = cv.luo2022_force_velocity_inverse([-0.25, -1.0, cv.LUO2022_FV_SUPREMUM, 2.0])
    assert np.all(np.isnan(out))


# --------------------------------------------------------------------------------------------
# monotonicity (hypothesis)
# --------------------------------------------------------------------------------------------
pairs_v = st.tuples(
    st.floats(-3.0, 3.0, allow_nan=False), st.floats(-3.0, 3.0, allow_nan=False)
).filter(lambda p: p[0] < p[1])
pairs_l = st.tuples(
    st.floats(0.2, 1.8, allow_nan=False), st.floats(0.2, 1.8, allow_nan=False)
).filter(lambda p: p[0] < p[1])
pairs_e = st.tuples(
    st.floats(-0.1, 0.12, allow_nan=False), st.floats(-0.1, 0.12, allow_nan=False)
).filter(lambda p: p[0] < p[1])


@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
@settings(max_examples=150, deadline=None)
@given(pair=pairs_v)
def test_force_velocity_decreasing(curves, pair):
    a, b = pair
    fa, fb = float(curves.force_velocity(a)), float(curves.force_velocity(b))
    assert fa >= fb
    assert float(curves.force_velocity_derivative(a)) < 0.0


@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
@settings(max_examples=150, deadline=None)
@given(pair=pairs_l)
def test_passive_force_non_decreasing(curves, pair):
    a, b = pair
    assert float(curves.passive_force_length(a)) <= float(curves.passive_force_length(b))
    assert float(curves.passive_force_length_derivative(a)) >= 0.0


@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
@settings(max_examples=150, deadline=None)
@given(pair=pairs_e)
def test_tendon_force_non_decreasing(curves, pair):
    a, b = pair
    assert float(curves.tendon_force_length(a)) <= float(curves.tendon_force_length(b))
    assert float(curves.tendon_force_length_derivative(a)) >= 0.0


@settings(max_examples=200, deadline=None)
@given(pair=pairs_l)
def test_luo2022_active_force_length_unimodal_max_at_one(pair):
    a, b = pair
    fa, fb = float(cv.luo2022_active_force_length(a)), float(cv.luo2022_active_force_length(b))
    assert 0.0 < fa <= 1.0 and 0.0 < fb <= 1.0
    if b <= 1.0:
        assert fa <= fb
    elif a >= 1.0:
        assert fa >= fb


@settings(max_examples=200, deadline=None)
@given(pair=pairs_l)
def test_degroote2016_active_force_length_unimodal(pair):
    """Increasing below, decreasing above the peak at l̃ ≈ 1.0133 on OpenSim's [0.2, 1.8]."""
    peak, peak_value = 1.0132940509, 1.0010733891
    a, b = pair
    fa, fb = (float(cv.degroote2016_active_force_length(x)) for x in (a, b))
    assert 0.0 < fa <= peak_value + 1e-9 and 0.0 < fb <= peak_value + 1e-9
    if b <= peak - 1e-6:
        assert fa <= fb
    elif a >= peak + 1e-6:
        assert fa >= fb


@settings(max_examples=150, deadline=None)
@given(st.floats(-1.0, 1.0, allow_nan=False))
def test_luo2022_force_velocity_inverse_property(v):
    assert float(cv.luo2022_force_velocity_inverse(cv.luo2022_force_velocity(v))) == pytest.approx(
        v, abs=1e-11
    )


# --------------------------------------------------------------------------------------------
# shapes, types, curve sets, errors
# --------------------------------------------------------------------------------------------
ALL_FUNCTIONS = [
    getattr(cv, name)
    for name in cv.__all__
    if name.startswith(("luo2022_", "degroote2016_", "metabolic"))
]


@pytest.mark.parametrize("func", ALL_FUNCTIONS, ids=[f.__name__ for f in ALL_FUNCTIONS])
def test_vectorized_shape_and_dtype(func):
    x = np.full((2, 3, 4), 0.5)
    out = func(x)
    assert isinstance(out, np.ndarray) and out.shape == (2, 3, 4) and out.dtype == float
    scalar = func(0.5)
    assert isinstance(scalar, np.ndarray) and scalar.shape == ()
    np.testing.assert_array_equal(out, np.broadcast_to(scalar, out.shape))
    # list input, mixed branches
    assert func([0.2, 0.9, 1.1]).shape == (3,)


@pytest.mark.parametrize("func", ALL_FUNCTIONS, ids=[f.__name__ for f in ALL_FUNCTIONS])
def test_no_warnings_on_wide_inputs(func):
    """Branch-wise evaluation never overflows or divides by zero in the unused branch."""
    x = np.linspace(-5.0, 5.0, 1001)
    with np.errstate(divide="raise", over="raise", invalid="raise", under="ignore"):
        func(np.abs(x) + 0.01 if "active_force_length" in func.__name__ else x)


@pytest.mark.parametrize("func", ALL_FUNCTIONS, ids=[f.__name__ for f in ALL_FUNCTIONS])
def test_non_numeric_input_raises_parameter_error(func):
    with pytest.raises(ParameterError, match="expected a real number"):
        func("fast")


def test_get_curve_set():
    assert cv.CURVE_SETS == ("luo2022", "degroote2016")
    for name in cv.CURVE_SETS:
        curves = cv.get_curve_set(name)
        assert isinstance(curves, cv.CurveSet) and curves.name == name and curves.citation
        for field in dataclasses.fields(curves):
            if field.name not in ("name", "citation"):
                assert callable(getattr(curves, field.name)), field.name
    assert cv.get_curve_set("luo2022").force_velocity is cv.luo2022_force_velocity
    degroote = cv.get_curve_set("degroote2016")
    assert degroote.tendon_force_length is cv.degroote2016_tendon_force_length
    with pytest.raises(dataclasses.FrozenInstanceError):
        cv.get_curve_set("luo2022").name = "other"  # type: ignore[misc]


@pytest.mark.parametrize("bad", ["Luo2022", "thelen2003", "", None, 3])
def test_get_curve_set_unknown_name(bad):
    with pytest.raises(ParameterError, match="'luo2022', 'degroote2016'"):
        cv.get_curve_set(bad)


def test_luo2022_active_force_length_negative_length_is_nan():
    assert np.isnan(cv.luo2022_active_force_length(-0.1))
    assert np.isnan(cv.luo2022_active_force_length_derivative(0.0))


# --------------------------------------------------------------------------------------------
# against OpenSim itself
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def opensim_muscle():
    osim = pytest.importorskip("opensim")
    muscle = osim.DeGrooteFregly2016Muscle()
    muscle.finalizeFromProperties()  # computes kT from tendon_strain_at_one_norm_force
    return osim.DeGrooteFregly2016Muscle, muscle


def _opensim(fn, x):
    return np.array([fn(float(xi)) for xi in x])


@pytest.mark.opensim
def test_opensim_default_properties_match_our_constants(opensim_muscle):
    _, m = opensim_muscle
    assert m.get_tendon_strain_at_one_norm_force() == cv.TENDON_STRAIN_AT_ONE_NORM_FORCE
    assert m.get_passive_fiber_strain_at_one_norm_force() == cv.DEGROOTE2016_PE_E0
    assert m.get_active_force_width_scale() == 1.0
    assert m.get_fiber_damping() == 0.0
    # OpenSim's normalized velocity divides by max_contraction_velocity (in l0/s) × l0:
    # the default 10 l0/s is our V_max, so only the sign differs.
    assert m.get_max_contraction_velocity() == 10.0
    assert m.getMinNormalizedFiberLength() == cv.DEGROOTE2016_MIN_NORM_FIBER_LENGTH
    assert m.getMaxNormalizedFiberLength() == cv.DEGROOTE2016_MAX_NORM_FIBER_LENGTH


@pytest.mark.opensim
def test_degroote2016_fiber_length_curves_match_opensim(opensim_muscle):
    _, m = opensim_muscle
    lt = np.linspace(0.2, 1.8, 801)
    for ours, theirs in [
        (cv.degroote2016_active_force_length, m.calcActiveForceLengthMultiplier),
        (
            cv.degroote2016_active_force_length_derivative,
            m.calcActiveForceLengthMultiplierDerivative,
        ),
        (cv.degroote2016_passive_force_length, m.calcPassiveForceMultiplier),
        (cv.degroote2016_passive_force_length_derivative, m.calcPassiveForceMultiplierDerivative),
    ]:
        np.testing.assert_allclose(ours(lt), _opensim(theirs, lt), rtol=0, atol=OPENSIM_TOL,
                                   err_msg=ours.__name__)


@pytest.mark.opensim
def test_degroote2016_force_velocity_matches_opensim(opensim_muscle):
    cls, _ = opensim_muscle
    v = np.linspace(-1.5, 1.5, 801)  # ours: shortening-positive
    np.testing.assert_allclose(
        cv.degroote2016_force_velocity(v),
        _opensim(cls.calcForceVelocityMultiplier, -v),  # OpenSim: lengthening-positive
        rtol=0,
        atol=OPENSIM_TOL,
    )
    m = np.linspace(0.0, 1.79, 801)
    np.testing.assert_allclose(
        cv.degroote2016_force_velocity_inverse(m),
        -_opensim(cls.calcForceVelocityInverseCurve, m),
        rtol=0,
        atol=OPENSIM_TOL,
    )
    # OpenSim has no force-velocity derivative; check ours against OpenSim's curve by FD
    h = 1e-6
    fd = (_opensim(cls.calcForceVelocityMultiplier, -(v + h))
          - _opensim(cls.calcForceVelocityMultiplier, -(v - h))) / (2 * h)
    np.testing.assert_allclose(cv.degroote2016_force_velocity_derivative(v), fd,
                               rtol=FD_RTOL, atol=FD_RTOL)
    # maximum shortening ṽ = 1 is OpenSim's lengthening-positive -1, where OpenSim gives 0
    assert cls.calcForceVelocityMultiplier(-1.0) == pytest.approx(0.0, abs=KEY_TOL)
    assert cv.degroote2016_force_velocity(1.0) == pytest.approx(0.0, abs=KEY_TOL)


@pytest.mark.opensim
def test_degroote2016_tendon_matches_opensim(opensim_muscle):
    _, m = opensim_muscle
    strain = np.linspace(-0.05, 0.1, 801)
    lt = 1.0 + strain  # OpenSim's normalized tendon length
    np.testing.assert_allclose(
        cv.degroote2016_tendon_force_length(strain),
        _opensim(m.calcTendonForceMultiplier, lt),
        rtol=0,
        atol=OPENSIM_TOL,
    )
    np.testing.assert_allclose(
        cv.degroote2016_tendon_force_length_derivative(strain),
        _opensim(m.calcTendonForceMultiplierDerivative, lt),
        rtol=0,
        atol=OPENSIM_TOL,
    )
    force = np.linspace(0.0, 5.0, 801)
    np.testing.assert_allclose(
        cv.degroote2016_tendon_force_length_inverse(force),
        _opensim(m.calcTendonForceLengthInverseCurve, force) - 1.0,
        rtol=0,
        atol=OPENSIM_TOL,
    )
    # OpenSim 4.x gives exactly 0 at slack length and 1 at 4.9 % strain
    assert m.calcTendonForceMultiplier(1.0) == pytest.approx(0.0, abs=KEY_TOL)
    assert m.calcTendonForceMultiplier(1.049) == pytest.approx(1.0, abs=KEY_TOL)


@pytest.mark.parametrize("curves", SETS, ids=SET_IDS)
def test_tendon_integral_derivative_is_the_tendon_curve(curves):
    """d/dε ∫₀^ε f_T = f_T (central finite difference) over the working range; 0 when slack."""
    integral = curves.tendon_force_length_integral
    eps = np.linspace(0.002, 0.08, 40)
    h = 1e-6
    fd = (integral(eps + h) - integral(eps - h)) / (2.0 * h)
    np.testing.assert_allclose(fd, curves.tendon_force_length(eps), rtol=1e-7, atol=1e-9)
    np.testing.assert_array_equal(integral(np.array([-0.05, 0.0])), 0.0)
    assert integral(np.full((2, 3), 0.02)).shape == (2, 3)


def test_luo2022_tendon_integral_is_analytic():
    """luo2022: f_T = c1 (exp(k ε) − 1) for ε > 0, so ∫₀^ε f_T = c1 ((exp(k ε) − 1)/k − ε)."""
    eps = np.linspace(0.0, 0.06, 13)
    c1, k = cv.LUO2022_TENDON_SCALE, cv.LUO2022_TENDON_RATE
    np.testing.assert_allclose(cv.luo2022_tendon_force_length_integral(eps),
                               c1 * (np.expm1(k * eps) / k - eps), rtol=1e-9, atol=1e-15)


def test_degroote2016_active_force_length_is_the_sum_of_opensims_three_terms():
    """The value-only path (no derivative computed, issue 9's faster calibration) is the plain sum
    b1 exp(−(l̃ − b2)² / (2 (b3 + b4 l̃)²)) of OpenSim's three terms, bit for bit with the sum the
    derivative path also returns, including at the 2nd term's vanishing width (l̃ ≈ 0.149)."""
    from exotendon.curves.degroote2016 import DEGROOTE2016_FL_B, _gaussian_terms

    b = DEGROOTE2016_FL_B
    x = np.concatenate([np.linspace(0.0, 2.0, 2001), [-b[1, 2] / b[1, 3]]])
    s = b[:, 2] + b[:, 3] * x[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(s == 0.0, 0.0, b[:, 0] * np.exp(-0.5 * (x[:, None] - b[:, 1]) ** 2 / s**2))
    value = cv.degroote2016_active_force_length(x)
    np.testing.assert_allclose(value, terms.sum(axis=1), rtol=1e-15, atol=0.0)
    assert value.tobytes() == _gaussian_terms(x)[0].tobytes()
    assert _gaussian_terms(x, derivative=False)[1] is None
