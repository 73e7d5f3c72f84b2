"""Step-H forward model with everything that does not depend on the unknowns precomputed.

With a path geometry (the subject's anatomy: no lever-arm angle is calibrated) the MTU lengths,
velocities and moment arms are the same for every candidate, and so is the spectrum of the
fixed-dynamics EMG activation.  :class:`FixedInputs` holds them (built once in
``Problem.build``); :func:`forward_fixed` then evaluates a whole population with only the
unknown-dependent work: the per-muscle delay as a phase shift of the stored spectrum, the shape
factor, and the rigid-tendon force with the l0 / tendon-slack factors.  It computes exactly what
the generic path of :func:`exotendon.calibration.problem.step_h_forward` computes (tested to
1e-12), without re-running the geometry or re-transforming the envelopes per candidate.

Examples
--------
>>> from exotendon.gait import load_gait
>>> from exotendon.calibration.problem import Problem
>>> from exotendon.calibration import CalibrationSettings
>>> p = Problem.build(load_gait(), CalibrationSettings())
>>> p.fixed.mtu_length.shape        # (muscles, samples): one trajectory for every candidate
(4, 100)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import geometry as geometry_module
from ..muscle import MIN_FIBER_PROJECTION

__all__ = ["FixedInputs", "forward_fixed", "delayed_activation", "pattern_search", "PATTERN_SWEEPS", "PATTERN_STEP",
           "PATTERN_MIN_STEP", "PATTERN_OFFSETS"]


@dataclass(frozen=True)
class FixedInputs:
    """Unknown-independent arrays of step H for a path geometry, each ``(M, N)`` unless noted."""

    mtu_length: np.ndarray  # m
    mtu_velocity: np.ndarray  # m/s
    hip_arm: np.ndarray  # m
    knee_arm: np.ndarray  # m
    spectrum: np.ndarray | None  # (M, K) rfft of the EMG activation (test_curves = "emg")
    angular: np.ndarray  # (K,) 2π k / T [rad/s]
    fmax: np.ndarray  # (M, 1) N
    l0: np.ndarray  # (M, 1) m
    ls: np.ndarray  # (M, 1) m
    vmax: np.ndarray  # (M, 1) max contraction velocity [l0/s]
    cos_alpha0: np.ndarray  # (M, 1) cos of the pennation angle at l0 (the fiber-stretch bound)

    @classmethod
    def build(cls, gait, geometry, arrays, emg: np.ndarray, spectral: bool) -> "FixedInputs | None":
        """The fixed inputs of ``gait`` (angles, velocities, stride time) with ``geometry`` and the
        muscles' ``arrays``; ``emg`` (M, N) is the test activation (its spectrum is stored if
        ``spectral``).  None when the geometry has lever-arm unknowns."""
        if geometry.n_beta:
            return None
        hip, knee = np.asarray(gait.hip_angle, dtype=float), np.asarray(gait.knee_angle, dtype=float)
        hip_velocity = np.asarray(gait.hip_velocity, dtype=float)
        knee_velocity = np.asarray(gait.knee_velocity, dtype=float)
        stride_time = float(gait.stride_time)
        none = np.zeros((1, 0))
        lmt = geometry_module.mtu_length(hip, knee, geometry, beta=none)[0]
        arms = geometry_module.moment_arms(hip, knee, geometry, beta=none)
        hip_arm, knee_arm = arms.hip[0], arms.knee[0]
        vmt = -(knee_arm * knee_velocity + hip_arm * hip_velocity)
        n = emg.shape[-1]
        col = lambda a: np.asarray(a, dtype=float)[:, None]  # noqa: E731
        return cls(
            mtu_length=lmt, mtu_velocity=vmt, hip_arm=hip_arm, knee_arm=knee_arm,
            spectrum=np.fft.rfft(emg, axis=-1) if spectral else None,
            angular=2.0 * np.pi * np.arange(n // 2 + 1) / float(stride_time),
            fmax=col(arrays.max_isometric_force), l0=col(arrays.optimal_fiber_length),
            ls=col(arrays.tendon_slack_length), vmax=col(arrays.max_contraction_velocity),
            cos_alpha0=np.cos(col(arrays.pennation_angle)),
        )


def delayed_activation(fixed: FixedInputs, n: int, delay: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """``shape_factor_map(clip(spectral_delay(e, d), 0, 1), A)`` from the stored spectrum, (P, M, N).

    The same numbers as :func:`exotendon.emg.spectral_delay` followed by
    :func:`exotendon.emg.shape_factor_map` (bounds of ``A`` checked by the caller's box).
    """
    phase = np.exp(-1j * (np.asarray(delay, float)[..., None] * fixed.angular))
    e = np.fft.irfft(fixed.spectrum * phase, n=n, axis=-1)
    np.clip(e, 0.0, 1.0, out=e)
    a_ = np.asarray(shape, dtype=float)[..., None]
    small = np.abs(a_) < 1e-8
    safe = np.where(small, -1.0, a_)
    return np.where(small, e, np.expm1(safe * e) / np.expm1(safe))


def forward_fixed(problem: Any, u: dict[str, np.ndarray], activation: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`~exotendon.calibration.problem.step_h_forward` on the fixed inputs (pennation "none").

    ``u`` is ``unpack(problem, x)``, ``activation`` the (P, M, N) step-H activation.
    """
    f = problem.fixed
    curves = problem.curves
    p = activation.shape[0]
    l0 = f.l0 * u["l0_factor"][..., None]  # (P, M, 1)
    ls = f.ls * u["slack_factor"][..., None]
    slack = f.mtu_length - ls  # fiber projection (pennation "none": the fiber length)
    lm = np.maximum(slack, MIN_FIBER_PROJECTION * l0)
    l_norm = lm / l0
    v_norm = -f.mtu_velocity / (f.vmax * l0)
    active = f.fmax * curves.active_force_length(l_norm) * curves.force_velocity(v_norm)
    passive = f.fmax * curves.passive_force_length(l_norm)
    stretch = (slack / (l0 * f.cos_alpha0)).max(axis=-1)  # (P, M) [l0]
    rel = (u["scale"] / problem.base_scale)[..., None]
    force = rel * (active * activation + passive)
    shape = (p,) + f.mtu_length.shape
    moment = f.hip_arm * force
    model = (moment.sum(axis=-2) + problem.passive) / problem.settings.model_mass
    return {"model": model, "force": force, "muscle_moment": moment, "knee_moment": f.knee_arm * force,
            "mtu_length": np.broadcast_to(f.mtu_length, shape), "mtu_velocity": np.broadcast_to(f.mtu_velocity, shape),
            "fiber_stretch": stretch}


#: Pattern-search polish of step H (:func:`pattern_search`): at most this many sweeps; the
#: first step is PATTERN_STEP × the bound width of each unknown, halved whenever no coordinate
#: move improves, down to PATTERN_MIN_STEP × the width. Our choices (default cycle, 5 seeds:
#: DE 150 generations + 200 sweeps reach a lower objective than DE 400 alone, docs/calibration.md).
PATTERN_SWEEPS = 200
PATTERN_STEP = 0.02
PATTERN_MIN_STEP = 1e-5
#: Trial moves per unknown and sweep, in units of the current step (default cycle, 5 seeds: these
#: 4 give the same objective and a smaller energy spread, 1.2 %, at 0.8× the time of 8 moves).
PATTERN_OFFSETS = (-1.0, -0.5, 0.5, 1.0)


def pattern_search(objective, z: np.ndarray, bounds: np.ndarray, sweeps: int = PATTERN_SWEEPS) -> tuple[np.ndarray, float, int]:
    """Vectorized coordinate pattern search from ``z`` within ``bounds`` (S, 2).

    Each sweep evaluates, in one call of ``objective`` (S, P) -> (P,), every unknown moved alone
    by each of :data:`PATTERN_OFFSETS` × its step (clipped to the box).  All improving moves are
    taken together if that improves, else the single best one; with no improving move the steps
    are halved.  Derivative-free and monotone (the returned value is never above the start), so
    it works where a gradient polish stops: the step-H objective has a jump (the paper's passive
    force-length curve steps at l̃ = 1) and kinks (the clip of the delayed envelope, the knee band,
    the m/n box).  Deterministic.

    Returns
    -------
    (z, value, sweeps used)

    Examples
    --------
    >>> import numpy as np
    >>> f = lambda z: np.abs(z[0] - 0.3) + (z[1] + 0.2) ** 2      # a kink at z0 = 0.3
    >>> z, value, _ = pattern_search(f, np.array([0.9, 0.5]), np.array([[0.0, 1.0], [-1.0, 1.0]]))
    >>> np.round(z, 4).tolist(), value < 1e-4
    ([0.3, -0.2], True)
    """
    lo, hi = bounds[:, 0], bounds[:, 1]
    width = hi - lo
    z = np.clip(np.asarray(z, dtype=float), lo, hi)
    value = float(objective(z[:, None])[0])
    step = PATTERN_STEP * width
    offsets = np.asarray(PATTERN_OFFSETS)
    s, k = z.size, offsets.size
    rows = np.repeat(np.arange(s), k)
    cols = np.arange(s * k)
    used = 0
    while used < sweeps and np.any(step > PATTERN_MIN_STEP * width):
        used += 1
        trial = np.repeat(z[:, None], s * k, axis=1)
        trial[rows, cols] = np.clip(z[rows] + np.tile(offsets, s) * step[rows], lo[rows], hi[rows])
        f = np.asarray(objective(trial), dtype=float).reshape(s, k)
        f = np.where(np.isfinite(f), f, np.inf)
        best = f.argmin(axis=1)
        gain = value - f[np.arange(s), best]
        better = gain > 0.0
        if not better.any():
            step = 0.5 * step
            continue
        together = z.copy()
        idx = np.flatnonzero(better)
        together[idx] = trial[idx, idx * k + best[idx]]
        f_together = float(objective(together[:, None])[0])
        i = int(np.argmax(gain))
        if f_together < value - gain[i]:
            z, value = together, f_together
        else:
            z, value = trial[:, i * k + best[i]].copy(), float(f[i, best[i]])
    return z, value, used
