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

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import geometry as geometry_module
from .._curve_blocks import curve_blocks
from ..muscle import MIN_FIBER_PROJECTION
from .objective import EmgReference, KneeBand

__all__ = ["FixedInputs", "forward_fixed", "objective_constants", "rigid_forces", "delayed_activation",
           "scaled_activation", "box_scales", "lever_arm_paths", "path_plans", "differential_evolution", "pattern_search", "PATTERN_SWEEPS", "PATTERN_STEP",
           "PATTERN_MIN_STEP", "PATTERN_OFFSETS"]


@dataclass(frozen=True)
class FixedInputs:
    """Unknown-independent arrays of step H for a path geometry, each ``(M, N)`` unless noted."""

    mtu_length: np.ndarray  # m
    mtu_velocity: np.ndarray  # m/s
    shortening_velocity: np.ndarray  # −mtu_velocity [m/s] (f_V reads −v / (v_max l0) = shortening / (v_max l0))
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
            mtu_length=lmt, mtu_velocity=vmt, shortening_velocity=-vmt, hip_arm=hip_arm, knee_arm=knee_arm,
            spectrum=np.fft.rfft(emg, axis=-1) if spectral else None,
            angular=2.0 * np.pi * np.arange(n // 2 + 1) / float(stride_time),
            fmax=col(arrays.max_isometric_force), l0=col(arrays.optimal_fiber_length),
            ls=col(arrays.tendon_slack_length), vmax=col(arrays.max_contraction_velocity),
            cos_alpha0=np.cos(col(arrays.pennation_angle)),
        )


def delayed_activation(fixed: FixedInputs, n: int, delay: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """``shape_factor_map(clip(spectral_delay(e, d), 0, 1), A)`` from the stored spectrum, (P, M, N).

    The same numbers as :func:`exotendon.emg.spectral_delay` followed by
    :func:`exotendon.emg.shape_factor_map` (to rounding; bounds of ``A`` checked by the caller's
    box).  The phase factors exp(−i ω_k d) = z^k, z = exp(−i ω_1 d), are the cumulative product
    of z (one complex exponential per member and muscle instead of one per harmonic; relative
    rounding ≈ k · 1e-16).
    """
    d = np.asarray(delay, float)
    phase = np.empty(d.shape + fixed.angular.shape, dtype=complex)
    phase[..., 0] = 1.0
    if phase.shape[-1] > 1:
        phase[..., 1:] = np.exp(-1j * fixed.angular[1] * d)[..., None]
        np.cumprod(phase, axis=-1, out=phase)
    phase *= fixed.spectrum
    e = np.fft.irfft(phase, n=n, axis=-1)
    np.clip(e, 0.0, 1.0, out=e)
    a_ = np.asarray(shape, dtype=float)
    small = np.abs(a_) < 1e-8
    safe = np.where(small, -1.0, a_)
    out = np.multiply(e, safe[..., None])
    np.expm1(out, out=out)
    out *= (1.0 / np.expm1(safe))[..., None]
    if small.any():  # A = 0: the identity map (the limit of the formula)
        out[small] = e[small]
    return out


def scaled_activation(offset: np.ndarray, gain: np.ndarray, e: np.ndarray) -> np.ndarray:
    """``o + (1 − o) g e`` (P, M, N) from ``offset``, ``gain`` (P, M) and ``e`` (P, M, N), in
    ``e``'s buffer (overwritten): the operations of the expression in its order, ``((1 − o) g) e``
    then the sum with ``o`` (addition commutes exactly), the same bits without two temporaries."""
    o = offset[..., None]
    np.multiply((1.0 - o) * gain[..., None], e, out=e)
    return np.add(o, e, out=e)


@functools.lru_cache(maxsize=8)
def _blocks(curves):
    """The in-place evaluators of a curve set (one per set)."""
    return curve_blocks(curves)


def forward_fixed(problem: Any, u: dict[str, np.ndarray], activation: np.ndarray) -> dict[str, np.ndarray]:
    """The MTU forces of :func:`~exotendon.calibration.problem.step_h_forces` on the fixed inputs
    (pennation "none"), with the arrays they act through.

    ``u`` is ``unpack(problem, x)``, ``activation`` the (P, M, N) step-H activation.  Returns
    ``force`` (P, M, N) [N], ``fiber_stretch`` (P, M) [l0] and the unknown-independent
    ``hip_arm``, ``knee_arm``, ``mtu_length``, ``mtu_velocity`` (M, N).  The temporaries are
    reused in place (the population pass is a few dozen elementwise operations).
    """
    f = problem.fixed
    curves = problem.curves
    l0 = f.l0 * u["l0_factor"][..., None]  # (P, M, 1)
    ls = f.ls * u["slack_factor"][..., None]
    # C order throughout: the in-place curve evaluators work on flat views of these buffers
    slack = np.subtract(f.mtu_length, ls, order="C")  # fiber projection (pennation "none": the fiber length)
    stretch = slack.max(axis=-1) / (l0 * f.cos_alpha0)[..., 0]  # (P, M) [l0] (monotone scaling)
    l_norm = np.maximum(slack, MIN_FIBER_PROJECTION * l0, out=slack)
    l_norm /= l0
    # −(v / (v_max l0)) as (−v) / (v_max l0): IEEE division is sign-symmetric, the same bits
    v_norm = np.divide(f.shortening_velocity, f.vmax * l0, order="C")
    # the curves in place (exotendon._curve_blocks: the same bits as the curve set's functions)
    blocks, flat = _blocks(curves), l_norm.reshape(-1)
    force, other = np.empty(l_norm.shape), np.empty(l_norm.shape)
    blocks.active_force_length(flat, force.reshape(-1))
    blocks.force_velocity(v_norm.reshape(-1), other.reshape(-1))
    force *= other
    force *= activation
    blocks.passive_force_length(flat, other.reshape(-1))
    force += other
    force *= (u["scale"] / problem.base_scale * f.fmax[:, 0])[..., None]
    return {"force": force, "fiber_stretch": stretch, "hip_arm": f.hip_arm, "knee_arm": f.knee_arm,
            "mtu_length": f.mtu_length, "mtu_velocity": f.mtu_velocity}


def objective_constants(problem: Any) -> dict[str, Any]:
    """The unknown-independent arrays of the step-H objective (``Problem.constants``), each
    computed as :func:`~exotendon.calibration.problem.optimal_scales` and ``extra_terms``
    computed them per call: ``sides`` (2, M) the flexor / extensor rows, ``r`` (N,) the target
    minus the passive moment [N·m/kg] and ``rr`` its squared norm, ``per_force`` (M, N) the hip
    moment per unit force scale with the fixed inputs (else None), ``biarticular`` (M,) and
    ``emg`` the :class:`~exotendon.calibration.objective.EmgReference` of the EMG term, ``knee``
    the :class:`~exotendon.calibration.objective.KneeBand` of the knee term (or None) and
    ``knee_arm`` the biarticular rows of the fixed knee moment arms (else None), ``joints`` the
    lever-arm geometry's ``joint_arrays`` of the hip and knee (else None)."""
    r = problem.target - problem.passive / problem.settings.model_mass
    per_force = (None if problem.fixed is None
                 else problem.fixed.hip_arm / problem.base_scale[:, None] / problem.settings.model_mass)
    bi = np.asarray(problem.biarticular, dtype=bool)
    joints = {j: problem.geometry.joint_arrays(j) for j in ("hip", "knee")} if problem.n_beta else None
    return {"sides": np.stack([problem.flexor, ~problem.flexor]).astype(float), "r": r, "rr": float(r @ r),
            "per_force": per_force, "biarticular": bi,
            "emg": None if problem.emg_weight is None else EmgReference.of(problem.emg_reference, problem.emg_weight),
            "knee": None if problem.knee_target is None else KneeBand.of(problem.knee_target),
            "knee_arm": None if problem.fixed is None else problem.fixed.knee_arm[bi],
            "joints": joints, "paths": None if joints is None else path_plans(joints, problem.hip, problem.knee),
            "spectrum": (np.fft.rfft(np.asarray(problem.emg, dtype=float), axis=-1)
                         if problem.fixed is None and problem.settings.test_curves == "emg" else None)}


def lever_arm_paths(problem: Any, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MTU lengths, hip and knee moment arms (P, M, N) [m] of the lever-arm geometry at β⁰ ``beta`` (P, B).

    :func:`exotendon.geometry.mtu_length` and :func:`exotendon.geometry.moment_arms` in one
    pass: β(t) = β⁰ + κ θ(t) of each joint computed once for both (and the joint arrays once
    per problem, ``constants["joints"]``, with their unknown-independent products,
    :func:`path_plans`), every other operation theirs in their order, the same bits
    (tests/unit/test_calibration.py).  The temporaries are reused in place, and the rows of a
    muscle that does not cross a joint (r = s = κ = 0) are not evaluated over the cycle: their
    length term is exactly 0 and their arm ``(s r) sin β⁰`` (β(t) = β⁰ + 0 θ(t) = β⁰ for β⁰ ≠ −0).
    ``beta`` must be finite (the caller checks).
    """
    c = problem.constants
    plans = c.get("paths")
    if plans is None:  # a subset's constants (calibration/rows.py): computed once per subset
        plans = c["paths"] = path_plans(c["joints"], problem.hip, problem.knee)
    neutral = problem.geometry.neutral_mtu_length[:, None]
    length = None
    arms = []
    for take, cross, idle, kt, skr, sr, sr_idle in plans:
        b0 = np.take(beta, take, axis=-1)[..., :, None]  # (P, M, 1); dummy where not crossed
        b0c = b0 if idle is None else b0[:, cross]
        bt = np.add(b0c, kt)  # β(t) = β⁰ + κ θ(t), (P, C, N)
        term = np.cos(bt)
        np.subtract(np.cos(b0c), term, out=term)
        np.multiply(skr, term, out=term)  # s κ r (cos β⁰ − cos β(t))
        if idle is None:
            length = np.subtract(neutral if length is None else length, term, out=term if length is None else length)
        else:
            if length is None:
                length = np.empty(b0.shape[:-1] + kt.shape[-1:])
                length[...] = neutral
            length[:, cross] = np.subtract(length[:, cross], term, out=term)
        arm = np.multiply(sr, np.sin(bt, out=bt), out=bt)  # s r sin β(t)
        if idle is not None:
            full = np.empty(arm.shape[:1] + b0.shape[1:2] + arm.shape[2:])
            full[:, cross] = arm
            full[:, idle] = sr_idle * np.sin(b0[:, idle])
            arm = full
        arms.append(arm)
    return length, arms[0], arms[1]


def path_plans(joints: dict, hip: np.ndarray, knee: np.ndarray) -> list[tuple]:
    """Per joint (hip, knee) of ``joints`` (``constants["joints"]``: r, s, κ, β-index (M,)) and
    the joint angles (N,): the β⁰ column of each muscle, the crossing muscles' rows (and the
    others', None when every muscle crosses), κ θ(t) (C, N), s κ r and s r (C, 1), and s r of
    the others (I, 1) (:func:`lever_arm_paths`).

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> from exotendon.calibration.problem import Problem
    >>> from exotendon.calibration import CalibrationSettings
    >>> hip, knee = Problem.build(load_gait(), CalibrationSettings(variant="paper")).constants["paths"]
    >>> hip[2] is None, knee[2].tolist()       # all four muscles cross the hip; two not the knee
    (True, [0, 2])
    """
    plans = []
    for joint, theta in (("hip", hip), ("knee", knee)):
        r, s, k, idx = joints[joint]
        crossed = (r != 0) | (s != 0) | (k != 0)
        cross, idle = np.flatnonzero(crossed), np.flatnonzero(~crossed)
        col = lambda a, rows: np.asarray(a, dtype=float)[rows][:, None]  # noqa: E731
        skr, sr = s * k * r, s * r
        plans.append((np.where(idx < 0, 0, idx), cross, idle if idle.size else None,
                      k[cross][:, None] * theta[..., None, :], col(skr, cross), col(sr, cross), col(sr, idle)))
    return plans


def box_scales(uu: np.ndarray, ww: np.ndarray, uw: np.ndarray, ur: np.ndarray, wr: np.ndarray, rr: float,
               bounds: tuple[float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The five candidates of the box-constrained (m, n) of
    :func:`~exotendon.calibration.problem.optimal_scales` and their squared errors, (5, P) each.

    From the (P,) products of the flexor and extensor moments ``u``, ``w`` and the residual
    target ``r`` (``uu`` = u·u, ``uw`` = u·w, ``ur`` = u·r, ...; ``rr`` = r·r): row 0 the
    unconstrained solution clipped to the box, rows 1-2 m on its bounds with the best n, rows
    3-4 n on its bounds with the best m.  One array operation per formula for all five.

    Examples
    --------
    >>> import numpy as np
    >>> one = np.ones(1)
    >>> cm, cn, sse = box_scales(one, one, 0 * one, one, 2 * one, 5.0, (0.5, 1.5))
    >>> cm[:, 0].tolist(), cn[:, 0].tolist()
    ([1.0, 0.5, 1.5, 1.0, 1.0], [1.5, 1.5, 1.5, 0.5, 1.5])
    """
    lo, hi = bounds
    tiny = 1e-300
    edges = np.array([[lo], [hi]])
    p = np.shape(uu)[0]
    cm, cn = np.empty((5, p)), np.empty((5, p))
    det = uu * ww - uw * uw
    with np.errstate(divide="ignore", invalid="ignore"):
        cm[0] = np.where(det > tiny, (ur * ww - wr * uw) / det, lo)
        cn[0] = np.where(det > tiny, (wr * uu - ur * uw) / det, lo)
        cm[1:3], cn[1:3] = edges, np.where(ww > tiny, (wr - edges * uw) / ww, lo)  # m on a bound, best n
        cn[3:5], cm[3:5] = edges, np.where(uu > tiny, (ur - edges * uw) / uu, lo)  # n on a bound, best m
    np.clip(cm, lo, hi, out=cm)
    np.clip(cn, lo, hi, out=cn)
    sse = cm**2 * uu + cn**2 * ww + 2 * cm * cn * uw - 2 * cm * ur - 2 * cn * wr + rr
    return cm, cn, np.where(np.isfinite(sse), sse, np.inf)


def rigid_forces(problem: Any, mtu_length: np.ndarray, mtu_velocity: np.ndarray, arrays: Any,
                 activation: np.ndarray, relative_scale: np.ndarray, *, slack: np.ndarray | None = None,
                 shortening: np.ndarray | None = None) -> np.ndarray:
    """``relative_scale · rigid_force_coefficients(...).force(activation)`` for pennation "none", (P, M, N) [N].

    The generic step-H path (a lever-arm geometry: MTU lengths per candidate) with the curves
    evaluated in place (:mod:`exotendon._curve_blocks`, the same bits as the curve set's
    functions).  Pennation "none" makes cos α exactly 1 and the fiber length the projection,
    so every other operation is the one of :func:`exotendon.muscle.rigid_force_coefficients`
    in the same order: ``rel · ((F_max f_L) f_V · a + F_max f_PE)``, the same bits.
    Non-finite MTU lengths or velocities go through ``rigid_force_coefficients`` (its error).
    ``slack`` (L_MT − L_s) and ``shortening`` (−v_MT), if given with the result's shape, are
    the caller's values of the first operations (computed once for the fiber stretch and the
    MTU velocity): their buffers are overwritten, the same bits.
    """
    lmt = np.asarray(mtu_length, dtype=float)
    vmt = np.asarray(mtu_velocity, dtype=float)
    # a sum is finite only if every term is (a finite overflow only costs the reference call)
    if not (np.isfinite(lmt.sum()) and np.isfinite(vmt.sum())):  # the reference raises
        from ..muscle import rigid_force_coefficients

        rigid_force_coefficients(lmt, vmt, arrays, curves=problem.curves, pennation="none")
    col = lambda a: np.asarray(a, dtype=float)[..., None]  # noqa: E731
    l0, ls, fmax, vmax = (col(arrays.optimal_fiber_length), col(arrays.tendon_slack_length),
                          col(arrays.max_isometric_force), col(arrays.max_fiber_velocity))
    shape = np.broadcast_shapes(lmt.shape, vmt.shape, l0.shape, ls.shape, fmax.shape, vmax.shape,
                                np.shape(activation), np.shape(relative_scale))
    l_norm = slack if slack is not None and slack.shape == shape else np.subtract(lmt, ls, out=np.empty(shape))
    np.maximum(l_norm, MIN_FIBER_PROJECTION * l0, out=l_norm)
    l_norm /= l0
    v_norm = (shortening if shortening is not None and shortening.shape == shape
              else np.negative(vmt, out=np.empty(shape)))
    v_norm /= vmax
    blocks, flat = _blocks(problem.curves), l_norm.reshape(-1)
    force, other = np.empty(shape), np.empty(shape)
    blocks.active_force_length(flat, force.reshape(-1))
    force *= fmax
    blocks.force_velocity(v_norm.reshape(-1), other.reshape(-1))
    force *= other
    force *= activation
    blocks.passive_force_length(flat, other.reshape(-1))
    other *= fmax
    force += other
    force *= relative_scale
    return force


def differential_evolution(objective, bounds: np.ndarray, *, seed: int, popsize: int, maxiter: int, tol: float,
                           mutation: tuple[float, float], recombination: float,
                           callback=None) -> tuple[np.ndarray, float, int]:
    """Differential evolution ``best1bin`` within ``bounds`` (S, 2), every generation in one call.

    The scheme of :func:`scipy.optimize.differential_evolution` with ``vectorized=True``,
    ``updating="deferred"``, ``init="latinhypercube"`` and a dithered mutation (Storn & Price
    1997): ``popsize × S`` members in the unit cube; each generation draws one mutation factor
    F in ``mutation``, and every member i the trial ``best + F (x_r0 − x_r1)`` (r0 ≠ r1 ≠ i)
    crossed binomially with x_i at rate ``recombination`` (one coordinate always from the
    mutant); coordinates outside the cube are redrawn uniformly; a trial replaces its member
    if it is better.  Stops after ``maxiter`` generations or when the SD of the population's
    values falls below ``tol`` × |their mean|.  The member selection and crossover are drawn
    for the whole population at once (scipy draws them member by member, in Python: about 30 %
    of the calibration's DE time); the random stream is therefore not scipy's.  Deterministic
    for a ``seed``.  ``callback(generation)`` is called after each generation and only observes.

    Returns
    -------
    (best point (S,), its value, generations run)

    Examples
    --------
    >>> import numpy as np
    >>> f = lambda z: ((z - 0.25) ** 2).sum(axis=0)              # (S, P) -> (P,)
    >>> x, value, _ = differential_evolution(f, np.array([[-1.0, 1.0]] * 3), seed=0, popsize=10,
    ...                                      maxiter=200, tol=1e-10, mutation=(0.5, 1.0), recombination=0.9)
    >>> np.round(x, 3).tolist(), value < 1e-6
    ([0.25, 0.25, 0.25], True)
    """
    rng = np.random.default_rng(seed)
    lo, hi = bounds[:, 0], bounds[:, 1]
    s = lo.size
    n = max(int(popsize) * s, 5)
    # Latin hypercube: one point per stratum of each coordinate, strata paired at random
    unit = (np.arange(n)[:, None] + rng.random((n, s))) / n
    unit = np.take_along_axis(unit, np.argsort(rng.random((n, s)), axis=0), axis=0)

    def evaluate(u: np.ndarray) -> np.ndarray:
        f = np.asarray(objective((lo + u * (hi - lo)).T), dtype=float)
        return np.where(np.isfinite(f), f, np.inf)

    energy = evaluate(unit)
    members = np.arange(n)
    generation = 0
    for generation in range(1, int(maxiter) + 1):
        best = int(np.argmin(energy))
        factor = rng.uniform(mutation[0], mutation[1])
        r0 = rng.integers(0, n - 1, n)
        r0 += r0 >= members  # r0 ≠ i
        r1 = rng.integers(0, n - 2, n)
        first, second = np.minimum(members, r0), np.maximum(members, r0)
        r1 += r1 >= first
        r1 += r1 >= second  # r1 ∉ {i, r0}
        mutant = unit[best] + factor * (unit[r0] - unit[r1])
        cross = rng.random((n, s)) < recombination
        cross[members, rng.integers(0, s, n)] = True
        trial = np.where(cross, mutant, unit)
        outside = (trial < 0.0) | (trial > 1.0)
        trial[outside] = rng.random(int(np.count_nonzero(outside)))
        f = evaluate(trial)
        better = f < energy
        unit[better], energy[better] = trial[better], f[better]
        if callback is not None:
            callback(generation)
        finite = energy[np.isfinite(energy)]
        if finite.size == n and np.std(finite) <= tol * abs(np.mean(finite)):
            break
    best = int(np.argmin(energy))
    return lo + unit[best] * (hi - lo), float(energy[best]), generation


#: Pattern-search polish of step H (:func:`pattern_search`): at most this many sweeps; the
#: first step is PATTERN_STEP × the bound width of each unknown, halved whenever no move
#: improves, down to PATTERN_MIN_STEP × the width. Our choices (default cycle, 5 seeds, after
#: DE 100 generations: 150 sweeps reach a mean step-H objective of 0.10327, 100 sweeps 0.10353;
#: docs/calibration.md "Performance").
PATTERN_SWEEPS = 150
PATTERN_STEP = 0.02
PATTERN_MIN_STEP = 1e-5
#: Trial moves per unknown and sweep, in units of the current step (default cycle, 5 seeds: these
#: 4 give the same objective and a smaller energy spread, 1.2 %, at 0.8× the time of 8 moves).
PATTERN_OFFSETS = (-1.0, -0.5, 0.5, 1.0)
#: Pattern moves (Hooke & Jeeves 1961): once the steps have halved, each sweep also tries
#: z + α (z − z_k) for these α, z_k the point PATTERN_MEMORY accepted moves back, so that the
#: search follows a valley that is not along a coordinate. Default cycle, from the same 5 DE
#: points (scipy DE, 150 generations): mean step-H objective 0.10312 after 150 sweeps with them,
#: 0.10336 after 200 coordinate sweeps without (tried from the first sweep on, 200 sweeps: a
#: memory of 6 moves 0.10310, of 1 move, the textbook pattern move, 0.10335).
PATTERN_EXTRAPOLATIONS = (1.0, 2.0, 4.0, 8.0)
PATTERN_MEMORY = 6


def pattern_search(objective, z: np.ndarray, bounds: np.ndarray, sweeps: int = PATTERN_SWEEPS) -> tuple[np.ndarray, float, int]:
    """Vectorized pattern search from ``z`` within ``bounds`` (S, 2).

    Each sweep evaluates, in one call of ``objective`` (S, P) -> (P,), every unknown moved alone
    by each of :data:`PATTERN_OFFSETS` × its step, and the pattern moves z + α (z − z_k) of
    :data:`PATTERN_EXTRAPOLATIONS` along the direction of the last :data:`PATTERN_MEMORY`
    accepted moves (all clipped to the box).  Of the improving coordinate moves taken together,
    the single best coordinate move and the best pattern move, the lowest is taken; with no
    improving move the steps are halved.  Derivative-free and monotone (the returned value is
    never above the start), so it works where a gradient polish stops: the step-H objective has
    a jump (the paper's passive force-length curve steps at l̃ = 1) and kinks (the clip of the
    delayed envelope, the knee band, the m/n box).  Deterministic.

    If ``objective`` has an attribute ``reference``, ``objective.reference(z)`` is called with
    the current point before each sweep's trials are evaluated (it only observes: see
    :class:`exotendon.calibration.rows.MuscleRows`).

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
    alphas = np.asarray(PATTERN_EXTRAPOLATIONS)
    s, k = z.size, offsets.size
    rows = np.repeat(np.arange(s), k)
    cols = np.arange(s * k)
    history = [z]
    used = 0
    halved = False
    reference = getattr(objective, "reference", None)  # told the point the trials move from
    while used < sweeps and np.any(step > PATTERN_MIN_STEP * width):
        used += 1
        if reference is not None:
            reference(z)
        direction = z - history[max(0, len(history) - 1 - PATTERN_MEMORY)]
        # pattern moves once a sweep has found no better point (the steps were halved): the
        # coordinate moves alone then no longer make progress, e.g. along a diagonal valley
        n_pattern = alphas.size if (halved and np.any(direction != 0.0)) else 0
        trial = np.repeat(z[:, None], s * k + n_pattern, axis=1)
        trial[rows, cols] = np.clip(z[rows] + np.tile(offsets, s) * step[rows], lo[rows], hi[rows])
        if n_pattern:
            trial[:, s * k:] = np.clip(z[:, None] + direction[:, None] * alphas, lo[:, None], hi[:, None])
        f_all = np.asarray(objective(trial), dtype=float)
        f_all = np.where(np.isfinite(f_all), f_all, np.inf)
        f = f_all[:s * k].reshape(s, k)
        best = f.argmin(axis=1)
        gain = value - f[np.arange(s), best]
        better = gain > 0.0
        candidates = []
        if n_pattern:
            j = int(np.argmin(f_all[s * k:]))
            candidates.append((float(f_all[s * k + j]), trial[:, s * k + j]))
        if better.any():
            together = z.copy()
            idx = np.flatnonzero(better)
            together[idx] = trial[idx, idx * k + best[idx]]
            i = int(np.argmax(gain))
            candidates += [(float(objective(together[:, None])[0]), together),
                           (float(f[i, best[i]]), trial[:, i * k + best[i]])]
        f_new, z_new = min(candidates, key=lambda c: c[0]) if candidates else (np.inf, z)
        if not f_new < value:
            step = 0.5 * step
            halved = True
            continue
        z, value = z_new.copy(), f_new
        history.append(z)
    return z, value, used
