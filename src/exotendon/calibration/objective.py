"""The extra terms of the improved variant's step-H objective (issue 11; docs/calibration.md).

The improved variant minimizes, per candidate (the whole population in one NumPy call),

    f = RMSE_hip + W_KNEE · E_knee + W_EMG · E_emg + W_REG · E_reg + W_EFFORT · E_effort
        (+ the fiber-stretch soft bound)

- ``RMSE_hip`` [N·m/kg]: eq. (17), with m and n solved exactly for the hip moment;
- ``E_knee`` [N·m/kg] (:func:`knee_share_error`): the RMS over the cycle of the part of the
  biarticular muscles' knee moment (rectus femoris, hamstrings) that lies outside the band
  between 0 and the measured net knee moment.  The rest of the knee moment belongs to the
  uniarticular knee muscles the model does not have (vasti, biceps femoris short head) and to
  gastrocnemius; it is not costed.  Zero whenever the biarticular moment is a share (0…100 %)
  of the measured one, in particular when it matches it;
- ``E_emg`` [1] (:func:`emg_disagreement`): mean over the muscles whose test curve comes from
  EMG (the measured channels and the iliopsoas's published fine-wire timing pattern) of
  ``1 − r²`` between the model activation and the processed EMG envelope (the reference of the
  muscle-level metric, ``results.processed_emg``).  Pearson r² is scale-free, so the unknown EMG
  amplitude (the gains) is not constrained by it: only timing and shape (delay, shape factor);
- ``E_reg`` [1] (:func:`regularization`): mean squared log of the strength, l0 and tendon-slack
  factors (0 at the subject's model), a small pull towards the measured anatomy;
- ``E_effort`` [1]: mean squared step-H activation, a tie-breaker: F_max and the EMG gain trade
  off (the active force goes with scale × gain), a valley the hip moment cannot resolve.

Examples
--------
>>> import numpy as np
>>> knee = np.array([0.2, -0.3, 0.1])
>>> float(knee_share_error(knee[None], knee)[0])        # the biarticular moment matches: 0
0.0
>>> round(float(knee_share_error(np.array([[0.4, -0.3, -0.1]]), knee)[0]), 4)
0.1291
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["W_KNEE", "W_EMG", "W_REG", "W_EFFORT", "knee_share_error", "KneeBand", "emg_disagreement",
           "EmgReference", "regularization"]

#: Weight of the knee-share term (N·m/kg per N·m/kg: the same units as the hip RMSE). Our choice,
#: not a literature value: at 1 the hamstrings' early-stance co-contraction (against the
#: measured knee extension moment) is suppressed and the hip fit drops to R² 0.92 on the default
#: cycle (0.914 at 0.6); at 0.3 the biarticular knee error falls from 0.074 (term off) to 0.053
#: N·m/kg at R² 0.943 (0.950 off). Ablation on both datasets: docs/calibration.md, "Why
#: rajagopal2016 falls short of R² 0.90" (scripts/calibration_diagnosis.py).
W_KNEE = 0.3
#: Weight of the EMG term [N·m/kg per unit of 1 − r²]. Our choice, not a literature value: a
#: muscle whose activation has lost all correlation with its EMG (1 − r² = 1) costs like
#: 0.1 N·m/kg of hip RMSE; at 0.05 the hamstrings' r² falls to 0.73 on the default cycle and to
#: 0.82 on rajagopal2016 (0.76 and 0.97 at 0.1), with the EMG term off to 0.70 and 0.14.
W_EMG = 0.1
#: Weight of the regularization [N·m/kg per unit mean (log factor)²]. Our choice, small: a factor
#: of 1.5 (log² = 0.16) on every muscle costs 0.008 N·m/kg. It also sets the seed spread: at 0.01
#: the metabolic energy at J = 0 spread 13 % over 5 seeds (80–92 J, a flat valley of the fit), at
#: 0.05 about 3 %.
W_REG = 0.05
#: Weight of the effort term [N·m/kg per unit mean a²] (mean over muscles and the cycle of the
#: squared step-H activation). Our choice: a tie-breaker for the F_max × gain valley.
W_EFFORT = 0.05


def knee_share_error(biarticular: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """RMS [same units] of the biarticular knee moment outside the band [0, measured].

    Parameters
    ----------
    biarticular : ndarray, shape (P, N)
        Knee moment of the biarticular muscles per candidate (flexion +).
    measured : ndarray, shape (N,)
        Measured net knee moment (flexion +), same units.

    Returns
    -------
    ndarray, shape (P,)
    """
    return KneeBand.of(measured).error(biarticular)


@dataclass(frozen=True)
class KneeBand:
    """The measurement-only half of :func:`knee_share_error`, computed once per problem: the band
    ``[min(measured, 0), max(measured, 0)]`` (N,) each.

    Examples
    --------
    >>> import numpy as np
    >>> band = KneeBand.of(np.array([0.2, -0.3, 0.1]))
    >>> round(float(band.error(np.array([[0.4, -0.3, -0.1]]))[0]), 4)
    0.1291
    """

    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, measured: np.ndarray) -> "KneeBand":
        """From the measured net knee moment (N,)."""
        measured = np.asarray(measured, dtype=float)
        return cls(lo=np.minimum(measured, 0.0), hi=np.maximum(measured, 0.0))

    def error(self, biarticular: np.ndarray) -> np.ndarray:
        """:func:`knee_share_error` of ``biarticular`` (P, N), (P,): the same operations in the
        same order, the band computed once."""
        b = np.asarray(biarticular, dtype=float)
        out = np.maximum(b - self.hi, 0.0) + np.maximum(self.lo - b, 0.0)
        return np.sqrt(np.mean(out**2, axis=-1))


def emg_disagreement(activation: np.ndarray, reference: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weighted mean over muscles of ``1 − r²`` (Pearson) of activation vs reference, (P,).

    Parameters
    ----------
    activation : ndarray, shape (P, M, N)
    reference : ndarray, shape (M, N)
        Processed EMG envelopes.
    weights : ndarray, shape (M,)
        1 for a muscle with measured EMG, 0 otherwise (all 0: the term is 0).

    Examples
    --------
    >>> import numpy as np
    >>> ref = np.array([[0.0, 1.0, 0.0, 0.5]])
    >>> float(emg_disagreement(0.2 + 0.3 * ref[None], ref, np.ones(1))[0])   # affine: r² = 1
    0.0
    """
    return EmgReference.of(reference, weights).disagreement(activation)


@dataclass(frozen=True)
class EmgReference:
    """The activation-independent half of :func:`emg_disagreement`, computed once per problem:
    the centered reference (M, N), its sum of squares (M,), the weights (M,) and their sum.

    Examples
    --------
    >>> import numpy as np
    >>> ref = np.array([[0.0, 1.0, 0.0, 0.5]])
    >>> float(EmgReference.of(ref, np.ones(1)).disagreement(0.2 + 0.3 * ref[None])[0])
    0.0
    """

    centered: np.ndarray | None
    power: np.ndarray | None
    weights: np.ndarray
    total: float

    @classmethod
    def of(cls, reference: np.ndarray, weights: np.ndarray) -> "EmgReference":
        """From the processed EMG envelopes ``reference`` (M, N) and the ``weights`` (M,)."""
        w = np.asarray(weights, dtype=float)
        if not w.sum() > 0:  # the term is 0: the reference is not read
            return cls(centered=None, power=None, weights=w, total=w.sum())
        r = np.asarray(reference, dtype=float)
        r = r - r.mean(axis=-1, keepdims=True)
        return cls(centered=r, power=(r * r).sum(axis=-1), weights=w, total=w.sum())

    def disagreement(self, activation: np.ndarray, r2: np.ndarray | None = None) -> np.ndarray:
        """:func:`emg_disagreement` of ``activation`` (P, M, N), (P,): the same operations in
        the same order, the reference's computed once. ``r2`` (P, M): the rows' :meth:`r2` if
        already known (the polish's unchanged rows, calibration/rows.py)."""
        if not self.total > 0:
            return np.zeros(np.shape(activation)[0])
        r2 = self.r2(activation) if r2 is None else r2
        return ((1.0 - r2) * self.weights).sum(axis=-1) / self.total

    def r2(self, activation: np.ndarray, muscles: np.ndarray | None = None) -> np.ndarray:
        """Pearson r² of every row of ``activation`` (..., M, N) with its muscle's reference, (..., M)
        (row by row: a row's r² does not depend on the others); ``muscles`` (T,): the muscles of
        the rows of an activation (..., T, N) (default all, in order)."""
        centered, power = (self.centered, self.power) if muscles is None else (self.centered[muscles],
                                                                             self.power[muscles])
        a = np.asarray(activation, dtype=float)
        a = a - a.mean(axis=-1, keepdims=True)
        num = (a * centered).sum(axis=-1)
        den = np.sqrt((a * a).sum(axis=-1) * power)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0, (num / np.where(den > 0, den, 1.0)) ** 2, 0.0)


def regularization(*factors: np.ndarray) -> np.ndarray:
    """Mean squared log over every factor array (each (P, M)), shape (P,); 0 at factors of 1.

    Examples
    --------
    >>> import numpy as np
    >>> float(regularization(np.ones((1, 4)), np.ones((1, 4)))[0])
    0.0
    """
    logs = np.concatenate([np.log(np.asarray(f, dtype=float)) for f in factors], axis=-1)
    return np.mean(logs**2, axis=-1)
