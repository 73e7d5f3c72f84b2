"""The muscle curves evaluated in place on blocks of cells, for the compiled sweep passes (issue 13).

:mod:`exotendon._fiber_jit` computes the fiber state of the stiffness sweep in blocks of cells
that stay in cache. Its compiled (numba) stages do the arithmetic; the curves are evaluated here,
between the stages, into preallocated buffers (``out=``: no temporaries, no page faults). The
curves of :mod:`exotendon.curves` stay the reference: every evaluator here returns **the same
bits** as the curve set's own function on the same input (tests/unit/test_curve_blocks.py checks
that on dense grids with their edges). That is why the transcendental functions are NumPy's
(``np.power``, ``np.exp``, ``np.log1p``: on this machine NumPy's vectorized versions, which differ
from the C library's that numba calls by one ulp in 5–10 % of the arguments), and why the
arithmetic keeps the reference's order of operations.

* ``luo2022``: the curves rewritten as in-place NumPy operations (the transcendental-free
  force-velocity curve as a compiled loop), 3–4× faster than the reference on a block.
* ``degroote2016`` (and any other set): the curve set's own function, copied into ``out``.

Examples
--------
>>> import numpy as np
>>> from exotendon.curves import get_curve_set
>>> blocks = curve_blocks(get_curve_set("luo2022"))
>>> x = np.linspace(0.4, 1.6, 7)
>>> out = np.empty_like(x)
>>> blocks.active_force_length(x, out) is out
True
>>> bool(np.array_equal(out, get_curve_set("luo2022").active_force_length(x)))
True
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from .curves import (
    LUO2022_FL_LENGTH_EXPONENT,
    LUO2022_FL_SHAPE_EXPONENT,
    LUO2022_FL_WIDTH,
    LUO2022_FV_ECCENTRIC_MAX,
    LUO2022_FV_ECCENTRIC_SHAPE,
    LUO2022_FV_K,
    LUO2022_PE_RATE,
    LUO2022_PE_SCALE,
    LUO2022_TENDON_RATE,
    LUO2022_TENDON_SCALE,
    METABOLIC_LENGTHENING_D,
    METABOLIC_LENGTHENING_E,
    METABOLIC_LENGTHENING_G,
    METABOLIC_LENGTHENING_H,
    METABOLIC_SHORTENING_A,
    METABOLIC_SHORTENING_B,
    METABOLIC_SHORTENING_C,
    CurveSet,
    get_curve_set,
)

__all__ = ["CurveBlocks", "Luo2022Blocks", "curve_blocks"]

_J = dict(cache=True, error_model="numpy")


@njit(**_J)
def _luo2022_force_velocity(v, out):
    """luo2022 f_V (eq. 7, K = 4), the reference's arithmetic per cell."""
    n_ecc = LUO2022_FV_ECCENTRIC_MAX
    for i in range(v.size):
        x = v[i]
        if x >= 0.0:
            out[i] = (1.0 - x) / (1.0 + LUO2022_FV_K * x)
        elif x < 0.0:
            out[i] = n_ecc - (n_ecc - 1.0) * (1.0 + x) / (1.0 - LUO2022_FV_ECCENTRIC_SHAPE * x)
        else:  # NaN: the reference's long branch of min(NaN, 0) = NaN
            out[i] = x
    return out


@njit(**_J)
def _metabolic_argument(v, out):
    """exp argument of f_ME: −C ṽ where ṽ ≥ 0 (shortening), H ṽ else (the branch the reference keeps)."""
    for i in range(v.size):
        x = v[i]
        out[i] = (-METABOLIC_SHORTENING_C) * x if x >= 0.0 else METABOLIC_LENGTHENING_H * x
    return out


@njit(**_J)
def _metabolic_finish(v, e, out):
    """f_ME from ṽ and the exponential ``e`` of :func:`_metabolic_argument`."""
    for i in range(v.size):
        x = v[i]
        if x >= 0.0:
            out[i] = METABOLIC_SHORTENING_A - METABOLIC_SHORTENING_B * e[i]
        else:
            out[i] = METABOLIC_LENGTHENING_D - METABOLIC_LENGTHENING_E * x + METABOLIC_LENGTHENING_G * e[i]
    return out


@njit(**_J)
def _passive_argument(lt, out):
    """exp argument of luo2022's f_PE: 5.31 (max(l̃, 1) − 1)."""
    for i in range(lt.size):
        out[i] = LUO2022_PE_RATE * (max(lt[i], 1.0) - 1.0)
    return out


@njit(**_J)
def _passive_finish(lt, e, out):
    """luo2022's f_PE: 0.0238 e where l̃ > 1, else 0 (the step at l̃ = 1)."""
    for i in range(lt.size):
        out[i] = LUO2022_PE_SCALE * e[i] if lt[i] > 1.0 else 0.0
    return out


class CurveBlocks:
    """In-place evaluators of a curve set on 1-D float64 blocks: each method writes
    ``curve(x)`` into ``out`` (same size as ``x``, not aliasing it) and returns ``out``.

    This base class evaluates the curve set's own functions (exact by definition); subclasses
    replace them with faster in-place versions that return the same bits.
    """

    def __init__(self, curves: CurveSet) -> None:
        self.curves = curves
        self.name = curves.name

    def tendon_force_length_inverse(self, f: np.ndarray, out: np.ndarray) -> np.ndarray:
        """ε(f_T), the curve set's inverse tendon curve."""
        out[...] = self.curves.tendon_force_length_inverse(f)
        return out

    def active_force_length(self, lt: np.ndarray, out: np.ndarray) -> np.ndarray:
        """f_L(l̃)."""
        out[...] = self.curves.active_force_length(lt)
        return out

    def passive_force_length(self, lt: np.ndarray, out: np.ndarray) -> np.ndarray:
        """f_PE(l̃)."""
        out[...] = self.curves.passive_force_length(lt)
        return out

    def force_velocity(self, v: np.ndarray, out: np.ndarray) -> np.ndarray:
        """f_V(ṽ), ṽ positive in shortening."""
        out[...] = self.curves.force_velocity(v)
        return out

    def metabolic_rate(self, v: np.ndarray, out: np.ndarray) -> np.ndarray:
        """f_ME(ṽ) of :func:`exotendon.curves.metabolic_rate` (shared by the curve sets)."""
        _metabolic_finish(v, np.exp(_metabolic_argument(v, out), out=out), out)
        return out


class Luo2022Blocks(CurveBlocks):
    """luo2022 (:mod:`exotendon.curves.luo2022`) in place; the same bits as the reference for
    every input the sweep produces (l̃ ≥ 0, finite or NaN forces and velocities)."""

    def tendon_force_length_inverse(self, f: np.ndarray, out: np.ndarray) -> np.ndarray:
        """ε = ln(1 + max(f_T, 0)/0.2)/k_T."""
        np.maximum(f, 0.0, out=out)
        np.divide(out, LUO2022_TENDON_SCALE, out=out)
        np.log1p(out, out=out)
        return np.divide(out, LUO2022_TENDON_RATE, out=out)

    def active_force_length(self, lt: np.ndarray, out: np.ndarray) -> np.ndarray:
        """f_L = exp(−|(l̃^0.87 − 1)/0.39|^3.19) for l̃ ≥ 0; NaN below 0 as the reference's
        (there l̃^0.87 is NaN already)."""
        np.power(lt, LUO2022_FL_LENGTH_EXPONENT, out=out)
        np.subtract(out, 1.0, out=out)
        np.divide(out, LUO2022_FL_WIDTH, out=out)
        np.abs(out, out=out)
        np.power(out, LUO2022_FL_SHAPE_EXPONENT, out=out)
        np.negative(out, out=out)
        return np.exp(out, out=out)

    def passive_force_length(self, lt: np.ndarray, out: np.ndarray) -> np.ndarray:
        """f_PE = 0.0238 exp(5.31 (l̃ − 1)) for l̃ > 1, else 0."""
        np.exp(_passive_argument(lt, out), out=out)
        return _passive_finish(lt, out, out)

    def force_velocity(self, v: np.ndarray, out: np.ndarray) -> np.ndarray:
        """f_V (eq. 7 with K = 4), compiled (no transcendental function: exact)."""
        return _luo2022_force_velocity(v, out)


def curve_blocks(curves: Any) -> CurveBlocks:
    """The in-place evaluators of the curve set ``curves`` (a :class:`~exotendon.curves.CurveSet`)."""
    return Luo2022Blocks(curves) if curves == get_curve_set("luo2022") else CurveBlocks(curves)


