"""The degroote2016 curve set: OpenSim's DeGrooteFregly2016Muscle curves (De Groote et al. 2016,
as modified and implemented in OpenSim 4.x), in this package's conventions.

Examples
--------
>>> round(float(degroote2016_force_velocity(0.0)), 12)
1.0
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._common import TENDON_STRAIN_AT_ONE_NORM_FORCE, FloatArray, as_float, out, tendon_integral

__all__ = [
    "DEGROOTE2016_FL_B",
    "DEGROOTE2016_FV_D1",
    "DEGROOTE2016_FV_D2",
    "DEGROOTE2016_FV_D3",
    "DEGROOTE2016_FV_D4",
    "DEGROOTE2016_PE_KPE",
    "DEGROOTE2016_PE_E0",
    "DEGROOTE2016_MIN_NORM_FIBER_LENGTH",
    "DEGROOTE2016_MAX_NORM_FIBER_LENGTH",
    "DEGROOTE2016_TENDON_C1",
    "DEGROOTE2016_TENDON_C2",
    "DEGROOTE2016_TENDON_C3",
    "DEGROOTE2016_TENDON_KT",
    "degroote2016_active_force_length",
    "degroote2016_active_force_length_derivative",
    "degroote2016_force_velocity",
    "degroote2016_force_velocity_derivative",
    "degroote2016_force_velocity_inverse",
    "degroote2016_passive_force_length",
    "degroote2016_passive_force_length_derivative",
    "degroote2016_tendon_force_length",
    "degroote2016_tendon_force_length_derivative",
    "degroote2016_tendon_force_length_inverse",
    "degroote2016_tendon_force_length_integral",
]


# ---------------------------------------------------------------------------------------------
# degroote2016 constants: OpenSim 4.x DeGrooteFregly2016Muscle.h (Dembia, Bianco; values from
# De Groote et al. 2016 and https://simtk.org/projects/optcntrlmuscle, modified by OpenSim so
# that the curves pass through f_L(1) = 1, f_V(0) = 1 and f_V(lengthening-positive -1) = 0).
# ---------------------------------------------------------------------------------------------
#: Active force-length: three Gaussian-like terms b1 exp(-(x - b2)^2 / (2 (b3 + b4 x)^2)),
#: rows (b1, b2, b3, b4) (OpenSim b11..b43; b11 modified by OpenSim so that f_L(1) = 1).
DEGROOTE2016_FL_B = np.array(
    [
        [0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465],
        [0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188],
        [0.1, 1.0, 0.353553390593274, 0.0],  # b33 = 0.5 sqrt(0.5)
    ]
)
#: Force-velocity f_V = d1 asinh(d2 v + d3) + d4 with v lengthening-positive (OpenSim; d1 and
#: d4 re-solved by OpenSim so that f_V(0) = 1 and f_V(-1) = 0; De Groote et al. 2016: d2, d3).
DEGROOTE2016_FV_D1 = -0.3211346127989808
DEGROOTE2016_FV_D2 = -8.149
DEGROOTE2016_FV_D3 = -0.374
DEGROOTE2016_FV_D4 = 0.8825327733249912
#: Passive exponential shape factor kPE (OpenSim, De Groote et al. 2016).
DEGROOTE2016_PE_KPE = 4.0
#: Passive fiber strain at one normalized force e0 (OpenSim property default).
DEGROOTE2016_PE_E0 = 0.6
#: OpenSim's minimum normalized fiber length; the passive curve is shifted to be 0 here.
DEGROOTE2016_MIN_NORM_FIBER_LENGTH = 0.2
#: OpenSim's maximum normalized fiber length (domain bound of the curves).
DEGROOTE2016_MAX_NORM_FIBER_LENGTH = 1.8
#: Tendon f_T = c1 exp(k_T (l̃_T - c2)) - c3 (OpenSim 4.x constants).
#: DEPARTURE from De Groote et al. 2016 (c2 = 0.995, c3 = 0.250, which make f_T(ε = 0) < 0 and
#: the asymptote -0.25): OpenSim 4.x, which this set reproduces, uses c2 = 1.0 and c3 = 0.2 so
#: that f_T(ε = 0) = 0 exactly.
DEGROOTE2016_TENDON_C1 = 0.2
DEGROOTE2016_TENDON_C2 = 1.0
DEGROOTE2016_TENDON_C3 = 0.2
#: k_T from the strain at one normalized force, as OpenSim computes it in
#: extendFinalizeFromProperties: ln((1 + c3)/c1) / (1 + ε0 - c2).
DEGROOTE2016_TENDON_KT = np.log((1.0 + DEGROOTE2016_TENDON_C3) / DEGROOTE2016_TENDON_C1) / (
    1.0 + TENDON_STRAIN_AT_ONE_NORM_FORCE - DEGROOTE2016_TENDON_C2
)

# ---------------------------------------------------------------------------------------------
# degroote2016 (OpenSim DeGrooteFregly2016Muscle, active_force_width_scale = 1,
# passive_fiber_strain_at_one_norm_force = 0.6, tendon_strain_at_one_norm_force = 0.049)
# ---------------------------------------------------------------------------------------------
def _gaussian_terms(x: FloatArray, derivative: bool = True) -> tuple[FloatArray, FloatArray | None]:
    """Sum of OpenSim's three Gaussian-like terms and (``derivative``) of their x-derivatives;
    without ``derivative`` the second is None and the sum the same bits (the calibration's rigid
    force coefficients need only the value: ~1/4 of a degroote2016 calibration's CPU).

    One term at a time, in place on arrays of x's shape (no (..., 3) broadcast and its
    temporaries: about half the time), with each term's operations in the order of the formula
    and the sum as (g₀ + g₁) + g₂, which is what NumPy's sum over a last axis of three computes
    (the same bits; tests/unit/test_curves.py compares with the broadcast form).
    """
    b = DEGROOTE2016_FL_B
    xa = np.atleast_1d(np.asarray(x, dtype=float))
    total = dtotal = None
    with np.errstate(divide="ignore", invalid="ignore"):
        for b1, b2, b3, b4 in b:
            s = b4 * xa
            s += b3  # width b3 + b4 x; the 2nd term's width vanishes at x ≈ 0.149 (< OpenSim's 0.2)
            zero = s == 0.0
            g = np.subtract(xa, b2)
            np.square(g, out=g)
            g *= -0.5
            g /= np.square(s)
            np.exp(g, out=g)
            g *= b1
            if derivative:
                dg = g * (b2 - xa)
                dg *= b3 + b2 * b4
                dg /= s**3
                np.copyto(dg, 0.0, where=zero)
                if dtotal is None:
                    dtotal = dg
                else:
                    dtotal += dg
            np.copyto(g, 0.0, where=zero)
            if total is None:
                total = g
            else:
                total += g
    shape = np.shape(x)
    return total.reshape(shape), (None if dtotal is None else dtotal.reshape(shape))


def degroote2016_active_force_length(normalized_fiber_length: Any) -> FloatArray:
    """Active force-length multiplier of OpenSim's DeGrooteFregly2016Muscle.

    Sum of three Gaussian-like terms b1 exp(-(l̃ - b2)^2 / (2 (b3 + b4 l̃)^2)) with OpenSim's
    constants (:data:`DEGROOTE2016_FL_B`) and ``active_force_width_scale`` = 1.
    f_L(1) = 1 to 3e-16; the maximum, 1.00107, lies at l̃ ≈ 1.0133, not at 1. OpenSim's domain
    is l̃ ∈ [0.2, 1.8].

    Parameters
    ----------
    normalized_fiber_length : array_like
        l̃ [1].

    Returns
    -------
    numpy.ndarray
        f_L [1], same shape as the input.

    Examples
    --------
    >>> round(float(degroote2016_active_force_length(1.0)), 12)
    1.0
    """
    lt = as_float(normalized_fiber_length, "normalized_fiber_length")
    return out(_gaussian_terms(lt, derivative=False)[0])


def degroote2016_active_force_length_derivative(normalized_fiber_length: Any) -> FloatArray:
    """Derivative df_L/dl̃ of :func:`degroote2016_active_force_length` (OpenSim's formula).

    Parameters
    ----------
    normalized_fiber_length : array_like
        l̃ [1].

    Returns
    -------
    numpy.ndarray
        df_L/dl̃ [1], same shape as the input.

    Examples
    --------
    >>> float(degroote2016_active_force_length_derivative(1.0)) > 0.0   # peak is at 1.013
    True
    """
    lt = as_float(normalized_fiber_length, "normalized_fiber_length")
    return out(_gaussian_terms(lt)[1])


def degroote2016_force_velocity(normalized_fiber_velocity: Any) -> FloatArray:
    """Force-velocity multiplier of OpenSim's DeGrooteFregly2016Muscle, in OUR convention.

    Takes ṽ positive in SHORTENING and evaluates OpenSim's curve at its lengthening-positive
    velocity v_OS = -ṽ (this is the one place the sign convention is converted):
    f_V(ṽ) = d1 asinh(d2 v_OS + d3) + d4 = d1 asinh(-d2 ṽ + d3) + d4. Both normalizations divide
    by max_contraction_velocity × l0 with V_max = 10 l0/s, so only the sign differs.

    f_V(0) = 1, f_V(1) = 0 (maximum shortening) to rounding, f_V(-1) = 1.7943 (OpenSim
    ``calcForceVelocityMultiplier(1)``). Smooth and strictly decreasing on ℝ (unbounded: negative
    beyond ṽ = 1, above 1.79 beyond ṽ = -1, logarithmically).

    Parameters
    ----------
    normalized_fiber_velocity : array_like
        ṽ = -V_M / V_max [1], positive in shortening.

    Returns
    -------
    numpy.ndarray
        f_V [1], same shape as the input.

    Examples
    --------
    >>> round(float(degroote2016_force_velocity(-1.0)), 4)
    1.7943
    """
    v = as_float(normalized_fiber_velocity, "normalized_fiber_velocity")
    # d1 asinh(d2 v_OS + d3) + d4 in place on one buffer (the formula's operations in its order)
    f = np.negative(np.atleast_1d(v))  # v_OS = -ṽ, OpenSim: lengthening-positive
    f *= DEGROOTE2016_FV_D2
    f += DEGROOTE2016_FV_D3
    np.arcsinh(f, out=f)
    f *= DEGROOTE2016_FV_D1
    f += DEGROOTE2016_FV_D4
    return f.reshape(v.shape)


def degroote2016_force_velocity_derivative(normalized_fiber_velocity: Any) -> FloatArray:
    """Derivative df_V/dṽ of :func:`degroote2016_force_velocity` (ṽ shortening-positive).

    df_V/dṽ = -d1 d2 / sqrt((d2 v_OS + d3)^2 + 1), v_OS = -ṽ (the minus is the chain rule of
    the sign conversion). Always negative.

    Parameters
    ----------
    normalized_fiber_velocity : array_like
        ṽ [1], positive in shortening.

    Returns
    -------
    numpy.ndarray
        df_V/dṽ [1], same shape as the input.

    Examples
    --------
    >>> float(degroote2016_force_velocity_derivative(0.0)) < 0.0
    True
    """
    v = as_float(normalized_fiber_velocity, "normalized_fiber_velocity")
    t = DEGROOTE2016_FV_D2 * (-v) + DEGROOTE2016_FV_D3
    return out(-DEGROOTE2016_FV_D1 * DEGROOTE2016_FV_D2 / np.sqrt(t * t + 1.0))


def degroote2016_force_velocity_inverse(force_velocity_multiplier: Any) -> FloatArray:
    """Normalized fiber velocity ṽ (shortening +) from f_V, OpenSim DeGroote curve.

    OpenSim's ``calcForceVelocityInverseCurve``, v_OS = (sinh((f_V - d4)/d1) - d3)/d2, returned
    with our sign: ṽ = -v_OS. Defined for every real multiplier (the asinh curve maps ℝ onto ℝ);
    f_V ∈ [0, 1.7943] maps onto ṽ ∈ [1, -1].

    Parameters
    ----------
    force_velocity_multiplier : array_like
        f_V [1].

    Returns
    -------
    numpy.ndarray
        ṽ [1] (positive in shortening), same shape as the input.

    Examples
    --------
    >>> round(float(degroote2016_force_velocity_inverse(0.0)), 12)
    1.0
    """
    m = as_float(force_velocity_multiplier, "force_velocity_multiplier")
    v_opensim = (
        np.sinh((m - DEGROOTE2016_FV_D4) / DEGROOTE2016_FV_D1) - DEGROOTE2016_FV_D3
    ) / DEGROOTE2016_FV_D2
    return out(-v_opensim)


_PE_OFFSET = np.exp(
    DEGROOTE2016_PE_KPE * (DEGROOTE2016_MIN_NORM_FIBER_LENGTH - 1.0) / DEGROOTE2016_PE_E0
)
_PE_DENOM = np.exp(DEGROOTE2016_PE_KPE) - _PE_OFFSET


def degroote2016_passive_force_length(normalized_fiber_length: Any) -> FloatArray:
    """Passive force multiplier of OpenSim's DeGrooteFregly2016Muscle.

    f_PE = (exp(kPE (l̃ - 1)/e0) - o) / (exp(kPE) - o), o = exp(kPE (0.2 - 1)/e0), kPE = 4,
    e0 = 0.6: OpenSim's version, shifted so that f_PE(0.2) = 0 (negative below l̃ = 0.2, the
    minimum normalized fiber length). Smooth, no step; f_PE(1) = 0.01823, f_PE(1.6) = 1.

    Parameters
    ----------
    normalized_fiber_length : array_like
        l̃ [1].

    Returns
    -------
    numpy.ndarray
        f_PE [1], same shape as the input.

    Examples
    --------
    >>> round(float(degroote2016_passive_force_length(1.6)), 12)
    1.0
    """
    lt = as_float(normalized_fiber_length, "normalized_fiber_length")
    # (exp(kPE (l̃ - 1)/e0) - o) / (exp(kPE) - o) in place on one buffer (the same operations)
    f = np.subtract(np.atleast_1d(lt), 1.0)
    f *= DEGROOTE2016_PE_KPE
    f /= DEGROOTE2016_PE_E0
    np.exp(f, out=f)
    f -= _PE_OFFSET
    f /= _PE_DENOM
    return f.reshape(lt.shape)


def degroote2016_passive_force_length_derivative(normalized_fiber_length: Any) -> FloatArray:
    """Derivative df_PE/dl̃ of :func:`degroote2016_passive_force_length` (OpenSim's formula).

    Parameters
    ----------
    normalized_fiber_length : array_like
        l̃ [1].

    Returns
    -------
    numpy.ndarray
        df_PE/dl̃ [1] > 0, same shape as the input.

    Examples
    --------
    >>> float(degroote2016_passive_force_length_derivative(1.0)) > 0.0
    True
    """
    lt = as_float(normalized_fiber_length, "normalized_fiber_length")
    e = np.exp(DEGROOTE2016_PE_KPE * (lt - 1.0) / DEGROOTE2016_PE_E0)
    return out(DEGROOTE2016_PE_KPE * e / (DEGROOTE2016_PE_E0 * _PE_DENOM))


def degroote2016_tendon_force_length(tendon_strain: Any) -> FloatArray:
    """Tendon force multiplier of OpenSim's DeGrooteFregly2016Muscle, from tendon strain.

    f_T = c1 exp(k_T (l̃_T - c2)) - c3 with l̃_T = 1 + ε (the conversion from our strain to
    OpenSim's normalized tendon length), c1 = c3 = 0.2, c2 = 1, k_T = ln(6)/0.049. Not cut at
    zero, as in OpenSim: negative (compressive, down to -0.2) for ε < 0. f_T(0) = 0,
    f_T(0.049) = 1 to rounding.

    Parameters
    ----------
    tendon_strain : array_like
        ε = (L_T - L_s) / L_s [1].

    Returns
    -------
    numpy.ndarray
        f_T [1], same shape as the input.

    Examples
    --------
    >>> round(float(degroote2016_tendon_force_length(0.049)), 12)
    1.0
    """
    e = as_float(tendon_strain, "tendon_strain")
    lt = 1.0 + e
    return out(
        DEGROOTE2016_TENDON_C1 * np.exp(DEGROOTE2016_TENDON_KT * (lt - DEGROOTE2016_TENDON_C2))
        - DEGROOTE2016_TENDON_C3
    )


def degroote2016_tendon_force_length_derivative(tendon_strain: Any) -> FloatArray:
    """Derivative df_T/dε of :func:`degroote2016_tendon_force_length` (= df_T/dl̃_T).

    Parameters
    ----------
    tendon_strain : array_like
        ε [1].

    Returns
    -------
    numpy.ndarray
        df_T/dε [1] > 0, same shape as the input.

    Examples
    --------
    >>> round(float(degroote2016_tendon_force_length_derivative(0.0)), 4)
    7.3133
    """
    e = as_float(tendon_strain, "tendon_strain")
    lt = 1.0 + e
    return out(
        DEGROOTE2016_TENDON_C1
        * DEGROOTE2016_TENDON_KT
        * np.exp(DEGROOTE2016_TENDON_KT * (lt - DEGROOTE2016_TENDON_C2))
    )


def degroote2016_tendon_force_length_inverse(normalized_tendon_force: Any) -> FloatArray:
    """Tendon strain from normalized tendon force, OpenSim's calcTendonForceLengthInverseCurve.

    l̃_T = ln((f_T + c3)/c1)/k_T + c2, returned as ε = l̃_T - 1. Defined for f_T > -c3 = -0.2
    (the curve's asymptote); NaN for f_T ≤ -0.2, which no strain produces.

    Parameters
    ----------
    normalized_tendon_force : array_like
        f_T [1].

    Returns
    -------
    numpy.ndarray
        ε [1], same shape as the input.

    Examples
    --------
    >>> round(float(degroote2016_tendon_force_length_inverse(1.0)), 12)
    0.049
    """
    f = as_float(normalized_tendon_force, "normalized_tendon_force")
    ok = f > -DEGROOTE2016_TENDON_C3
    arg = np.where(ok, f, 0.0) + DEGROOTE2016_TENDON_C3
    lt = np.log(arg / DEGROOTE2016_TENDON_C1) / DEGROOTE2016_TENDON_KT + DEGROOTE2016_TENDON_C2
    return out(np.where(ok, lt - 1.0, np.nan))




def degroote2016_tendon_force_length_integral(tendon_strain: Any) -> FloatArray:
    """Tendon-curve integral ∫₀^ε f_T(e) de of :func:`degroote2016_tendon_force_length` [1].

    The elastic energy stored in a tendon is F_max · L_s · (this at the curve strain) / (strain
    scale); ε ≤ 0 (slack) gives 0. Its derivative with respect to ε is the tendon curve.
    Computed by 6-point Gauss–Legendre quadrature (relative error < 1e-9 up to f_T ≈ 20).

    Parameters
    ----------
    tendon_strain : array_like
        ε [1].

    Returns
    -------
    numpy.ndarray
        ∫₀^ε f_T [1], same shape as the input.

    Examples
    --------
    >>> float(degroote2016_tendon_force_length_integral(0.0))
    0.0
    >>> bool(degroote2016_tendon_force_length_integral(0.049) > 0)
    True
    """
    return tendon_integral(degroote2016_tendon_force_length, tendon_strain)
