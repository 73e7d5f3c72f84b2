"""The calibration problem and its step H (Luo et al. 2022 eqs. 15–18; docs/calibration.md).

:class:`Problem` holds the precomputed inputs of both steps. The step-H unknown vector is laid
out from the muscle set: ``[β⁰_1 … β⁰_B, m, n]`` (one β⁰ per lever arm of the geometry, then the
flexor and extensor force scales) and, for the improved variant, ``[d, g_1 … g_M, o_1 … o_M]``.
:func:`solve_step_h` runs the differential evolution over the unknowns other than m and n,
which are solved exactly for every candidate (:func:`optimal_scales`).

Examples
--------
>>> from exotendon.gait import load_gait
>>> p = Problem.build(load_gait(), CalibrationSettings(variant="paper"))
>>> p.bounds.shape, p.scale_rows
((8, 2), (6, 7))
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from .. import geometry as geometry_module
from .. import muscle as _muscle
from .. import parameters as _parameters
from ..activation import periodic_shift, test_activations
from ..curves import get_curve_set
from ..emg import (EMD_DEFAULT, EMD_MAX, EMD_MIN, SHAPE_FACTOR_MAX, SHAPE_FACTOR_MIN, EmgSettings,
                   crosstalk_report, delay_envelopes, first_order_dynamics, process_envelopes,
                   shape_factor_map, spectral_delay, spectral_delay_from_spectrum)
from ..errors import ExotendonError, ParameterError
from ..anatomical_model import anatomical_model
from ..geometry import HipGeometry, PathGeometry
from .kernel import (FixedInputs, box_scales, delayed_activation, differential_evolution, forward_fixed,
                     lever_arm_paths, objective_constants, pattern_search, rigid_forces, scaled_activation)
from .rows import MuscleRows
from .no_emg import has_emg, hybrid_test_activations, so_test_activations
from .objective import W_EFFORT, W_EMG, W_KNEE, W_REG, regularization
from .settings import (
    CALIBRATION_STAGES,
    DE_MUTATION,
    DE_RECOMBINATION,
    DELAY_BOUNDS,
    FORCE_SCALE_BOUNDS,
    GAIN_BOUNDS,
    MAX_WALKING_FIBER_STRETCH,
    STRETCH_PENALTY,
    OFFSET_BOUNDS,
    PAPER_MODEL_MASS,
    STRENGTH_FACTOR_BOUNDS,
    SUBJECT_L0_RELATIVE_RANGE,
    VARIANTS,
    BETA_MARGIN,
    CalibrationSettings,
    ProgressReporter,
)

__all__ = ["Problem", "resolve_model", "step_h_bounds", "unpack", "step_h_activation", "step_h_forward",
           "step_h_rmse", "with_scales", "optimal_scales", "solve_step_h"]


def step_h_bounds(gait, variant: str = "improved", geometry=None, test_curves: str = "raw") -> np.ndarray:
    """Bounds of the step-H unknown vector, shape (S, 2).

    Layout: ``[β⁰_1 … β⁰_B (rad), m, n]`` (B lever arms of the geometry: 6 for the paper's
    built-in set, 0 for the anatomical model's :class:`~exotendon.geometry.PathGeometry`)
    and, for ``variant="improved"``, then ``[d (s), g_1 … g_M, o_1 … o_M]`` (M muscles).  The β
    bounds are each lever arm's β⁰ range (eq. 18 for the built-in set) intersected with the box
    that keeps every β_ij(t) = β⁰_ij + κ_ij θ_j(t) within [BETA_MARGIN, π − BETA_MARGIN] over the
    cycle.  With ``test_curves="emg"`` the one delay d is replaced by one per muscle,
    ``[d_1 … d_M]`` within [EMD_MIN, EMD_MAX] = [10, 100] ms (exotendon.emg), and the offsets
    are followed by one activation shape factor per muscle, ``[A_1 … A_M]`` within [−3, 0]
    (Lloyd & Besier 2003).

    Raises
    ------
    ParameterError
        If the two boxes do not intersect for some β (the gait's range of motion leaves no
        admissible lever-arm angle).

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> step_h_bounds(load_gait(), "paper").shape
    (8, 2)
    """
    if variant not in VARIANTS:
        raise ParameterError(f"variant = {variant!r}; expected one of {VARIANTS}")
    geometry = geometry if geometry is not None else HipGeometry()
    # extremes of κ_ij θ_j(t) over the cycle: β(t) − β⁰ for β⁰ = 0
    swing = geometry_module.beta_range(gait.hip_angle, gait.knee_angle, geometry,
                                       beta=np.zeros(geometry.n_beta))
    rows = []
    for i, (name, (lo_range, hi_range)) in enumerate(zip(geometry.beta_names, geometry.beta_bounds)):
        lo = max(float(lo_range), BETA_MARGIN - float(swing.minimum[i]))
        hi = min(float(hi_range), math.pi - BETA_MARGIN - float(swing.maximum[i]))
        if not lo < hi:
            raise ParameterError(
                f"{name}: range {math.degrees(lo_range):g}–{math.degrees(hi_range):g}° and the cycle's "
                f"range of motion leave no β⁰ with β(t) inside (0°, 180°); expected a smaller range"
            )
        rows.append((lo, hi))
    rows += [FORCE_SCALE_BOUNDS, FORCE_SCALE_BOUNDS]
    if variant == "improved":
        n = len(geometry.names)
        delays = [(EMD_MIN, EMD_MAX)] * n if test_curves == "emg" else [DELAY_BOUNDS]
        rows += delays + [GAIN_BOUNDS] * n + [OFFSET_BOUNDS] * n
        if test_curves == "emg":  # the shape factor A per muscle (Lloyd & Besier 2003)
            rows += [(SHAPE_FACTOR_MIN, SHAPE_FACTOR_MAX)] * n
        if isinstance(geometry, PathGeometry):  # the subject's model: per-muscle strength,
            # l0 and tendon slack factors around the model's values
            near = (1.0 - SUBJECT_L0_RELATIVE_RANGE, 1.0 + SUBJECT_L0_RELATIVE_RANGE)
            rows += [STRENGTH_FACTOR_BOUNDS] * n + [near] * (2 * n)
    return np.asarray(rows, dtype=float)


def resolve_model(gait, settings: CalibrationSettings, muscles=None, geometry=None):
    """The muscles, geometry and settings (model mass, anatomy filled in) a calibration uses.

    - ``geometry`` not given: ``settings.anatomy == "subject"`` (default) gives the anatomical
      model of the cycle's subject (:func:`exotendon.anatomical_model.anatomical_model`, with
      ``settings.osim`` if named); ``"paper"`` the paper's ``HipGeometry()``.
    - ``muscles`` not given: the anatomy's muscles, or ``luo2022_subject()`` with a lever-arm
      geometry.
    - ``settings.model_mass`` not given: the mass the muscles belong to (the anatomy's subject;
      :data:`PAPER_MODEL_MASS` with a lever-arm geometry).
    - A lever-arm geometry given explicitly records ``anatomy = "paper"``.

    Returns
    -------
    (CalibrationSettings, MuscleSet, geometry)

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> s, m, g = resolve_model(load_gait(), CalibrationSettings())
    >>> s.anatomy, round(s.model_mass), type(g).__name__
    ('subject', 62, 'PathGeometry')
    >>> resolve_model(load_gait(), CalibrationSettings(variant="paper"))[0].model_mass
    70.0
    """
    mass = settings.model_mass
    if geometry is None and settings.anatomy == "subject":
        subject_muscles, geometry, subject_mass = anatomical_model(gait, settings.osim)
        muscles = subject_muscles if muscles is None else muscles
        mass = subject_mass if mass is None else mass
    geometry = HipGeometry() if geometry is None else geometry
    lever_arms = not isinstance(geometry, PathGeometry)
    if muscles is None:
        if not lever_arms:
            raise ParameterError("a PathGeometry was given without muscles; expected the muscles of its "
                                 "anatomy (exotendon.anatomical_model.muscle_set_from_anatomy)")
        muscles = _parameters.luo2022_subject()
    if mass is None:
        mass = PAPER_MODEL_MASS if lever_arms else float(getattr(gait, "mass", None) or PAPER_MODEL_MASS)
    changes = {"model_mass": float(mass)}
    if settings.test_curves == "auto":  # the EMG chain where there is measured EMG to process
        changes["test_curves"] = "emg" if settings.variant == "improved" and has_emg(gait) else "raw"
    if lever_arms and settings.anatomy != "paper":
        changes["anatomy"] = "paper"
    return settings.replace(**changes), muscles, geometry


@dataclass(frozen=True)
class Problem:
    """Precomputed, read-only inputs of both steps (the muscles of ``muscles_h`` and
    ``geometry`` in the same order)."""

    gait: Any
    settings: CalibrationSettings
    curves: Any
    geometry: Any
    muscles_h: Any  # MuscleSet used in step H (literature l0 / L_s, force_scale 1)
    arrays_h: Any  # its MuscleArrays
    hip: np.ndarray
    knee: np.ndarray
    hip_velocity: np.ndarray
    knee_velocity: np.ndarray
    target: np.ndarray  # N·m/kg
    passive: np.ndarray  # N·m
    test_activation: xr.DataArray
    emg: np.ndarray  # (M, N)
    bounds: np.ndarray  # (S, 2)
    base_scale: np.ndarray  # (M,) force scale of muscles_h
    flexor: np.ndarray  # (M,) bool: hip flexor (scaled by m), else extensor (n)
    n_beta: int  # B, the number of lever-arm angles
    crosstalk: Any = None  # exotendon.emg.CrosstalkReport of the gait's EMG channels (or None)
    emg_reference: Any = None  # (M, N) processed EMG envelope of the muscle-level metric
    emg_weight: Any = None  # (M,) weight of each muscle in the EMG term (1 with EMG, else 0)
    knee_target: Any = None  # (N,) measured knee moment [N·m/kg] (None: not known)
    biarticular: Any = None  # (M,) bool: crosses the knee
    fixed: Any = None  # kernel.FixedInputs: unknown-independent arrays (path geometry), else None

    @property
    def n_shape(self) -> int:
        """Shape-factor unknowns: one per muscle with ``test_curves = "emg"`` (improved variant)."""
        return self.flexor.size if (self.settings.test_curves == "emg" and self.settings.variant == "improved") else 0

    @property
    def n_delays(self) -> int:
        """Delay unknowns of the improved variant: one per muscle with ``test_curves = "emg"``."""
        return self.flexor.size if self.settings.test_curves == "emg" else 1

    @property
    def n_subject_factors(self) -> int:
        """Per-muscle strength, l0 and tendon-slack factors in the unknowns (3 M for the subject
        anatomy's improved variant, else 0)."""
        base = self.n_beta + 2 + (self.n_delays + 2 * self.flexor.size + self.n_shape
                                  if self.settings.variant == "improved" else 0)
        return int(self.bounds.shape[0] - base)

    @functools.cached_property
    def constants(self) -> dict[str, Any]:
        """The unknown-independent arrays of the step-H objective, computed once (kernel.py)."""
        return objective_constants(self)

    @property
    def scale_rows(self) -> tuple[int, int]:
        """Rows of m and n in the full step-H vector."""
        return (self.n_beta, self.n_beta + 1)

    @classmethod
    def build(cls, gait, settings: CalibrationSettings, *, muscles_h=None, geometry=None) -> "Problem":
        curves = get_curve_set(settings.curves)
        settings, muscles_h, geometry = resolve_model(gait, settings, muscles_h, geometry)
        if muscles_h.names != geometry.names:
            raise ParameterError(
                f"muscles {muscles_h.names} and geometry muscles {geometry.names} differ; expected "
                "the same muscles in the same order"
            )
        if not muscles_h.flexors or not muscles_h.extensors:
            raise ParameterError(
                f"muscles {muscles_h.names} have hip actions {muscles_h.hip_action}; expected at "
                "least one flexor and one extensor (force scales m and n)"
            )
        if has_emg(gait):
            test = test_activations(gait, emg_map=dict(settings.emg_map), muscles=muscles_h.names)
            if settings.unmeasured_curves == "static_optimization":  # hybrid (docs/calibration.md)
                test = hybrid_test_activations(test, gait, muscles_h, geometry, curves=curves,
                                               pennation=settings.pennation, model_mass=settings.model_mass)
        else:  # no EMG: static optimization on the starting model (issue 11 item 3)
            test = so_test_activations(gait, muscles_h, geometry, curves=curves, pennation=settings.pennation,
                                       model_mass=settings.model_mass)
        arrays = muscles_h.arrays()
        emg = np.asarray(test.values, dtype=float)
        if settings.test_curves == "emg":  # exotendon.emg steps 1-2, 4-5 (docs/emg.md)
            # the dynamics and shape factor are fixed and time-invariant, so they commute with
            # the periodic delay (exactly for whole-sample delays): run them once here, and
            # only the per-muscle delays and shape factors (the unknowns) per candidate in
            # step_h_activation
            chain = _CHAIN
            u = first_order_dynamics(process_envelopes(emg, chain), chain.tau_activation, chain.tau_deactivation,
                                     float(gait.stride_time))
            emg = np.clip(u, 0.0, 1.0)
        crosstalk = _crosstalk(gait, test)
        # the EMG term covers every muscle whose test curve comes from EMG: the measured channels
        # and the iliopsoas's published timing pattern (itself from fine-wire EMG); without
        # measured EMG (static-optimization curves) it is off
        measured = np.full(len(muscles_h), has_emg(gait))
        # the muscle-level metric's reference (results.processed_emg: minimum removed, peak 1, 40 ms)
        reference = delay_envelopes(process_envelopes(np.asarray(test.values, dtype=float)), EMD_DEFAULT,
                                    float(gait.stride_time))
        knee = getattr(gait, "knee_moment", None)
        fixed = FixedInputs.build(gait, geometry, arrays, emg, settings.test_curves == "emg")
        return cls(
            gait=gait,
            settings=settings,
            curves=curves,
            geometry=geometry,
            muscles_h=muscles_h,
            arrays_h=arrays,
            hip=np.asarray(gait.hip_angle, dtype=float),
            knee=np.asarray(gait.knee_angle, dtype=float),
            hip_velocity=np.asarray(gait.hip_velocity, dtype=float),
            knee_velocity=np.asarray(gait.knee_velocity, dtype=float),
            target=np.asarray(gait.hip_moment, dtype=float),
            passive=np.asarray(geometry_module.passive_hip_moment(
                gait.hip_angle, gait.knee_angle, law=geometry.passive_moment_law), dtype=float),
            test_activation=test,
            emg=emg,
            bounds=step_h_bounds(gait, settings.variant, geometry, settings.test_curves),
            base_scale=np.array([m.force_scale for m in muscles_h], dtype=float),
            flexor=np.array([a == "flexor" for a in muscles_h.hip_action]),
            n_beta=geometry.n_beta,
            crosstalk=crosstalk,
            emg_reference=reference,
            emg_weight=measured.astype(float),
            knee_target=None if knee is None else np.asarray(knee, dtype=float),
            biarticular=np.asarray(muscles_h.crosses_knee, dtype=bool),
            fixed=fixed,
        )


def _crosstalk(gait, test):
    """Crosstalk / baseline flags of the measured EMG channels the model uses, against every
    recorded neighbour among the gait's channels (``emg`` and ``emg_auxiliary``, docs/emg.md);
    None without measured channels or when they cannot be checked. A timing pattern is no
    recording: it is not checked."""
    channels = {k: np.asarray(v, dtype=float) for k, v in (getattr(gait, "emg", None) or {}).items()}
    measured = dict(zip(test["muscle"].values.tolist(), test["measured"].values.tolist()))
    used = [c for m, c in dict(test.attrs.get("channels", {})).items() if c in channels and measured.get(m)]
    if not used:
        return None
    aux = {k: np.asarray(v, dtype=float) for k, v in (getattr(gait, "emg_auxiliary", None) or {}).items()}
    try:
        return crosstalk_report({**aux, **channels}, checked=used)  # a model channel wins a name clash
    except (ExotendonError, ValueError):  # a flat or short channel: not checkable
        return None


def unpack(problem: Problem, x: np.ndarray) -> dict[str, np.ndarray]:
    """Split unknown vectors ``x`` (S, P) into named (P, ...) arrays."""
    x = np.atleast_2d(np.asarray(x, dtype=float).T).T if np.ndim(x) == 1 else np.asarray(x, float)
    p = x.shape[1]
    nb, nm = problem.n_beta, problem.flexor.size
    beta0 = x[0:nb].T  # (P, B)
    m, n = x[nb], x[nb + 1]
    emg_curves = problem.settings.test_curves == "emg"
    if problem.settings.variant == "improved":
        d, nd = nb + 2, problem.n_delays
        delay = x[d:d + nd].T if emg_curves else x[d]  # (P, M) or (P,)
        gain, offset = x[d + nd:d + nd + nm].T, x[d + nd + nm:d + nd + 2 * nm].T
        k = d + nd + 2 * nm
        shape = x[k:k + problem.n_shape].T if problem.n_shape else np.zeros((p, nm))
    else:
        delay = np.full((p, nm), EMD_DEFAULT) if emg_curves else np.zeros(p)
        gain, offset = np.ones((p, nm)), np.zeros((p, nm))
        shape = np.zeros((p, nm))
    if problem.n_subject_factors:  # subject anatomy, improved: strength, l0, L_s factors (P, M)
        strength, l0_factor, slack_factor = x[-3 * nm:-2 * nm].T, x[-2 * nm:-nm].T, x[-nm:].T
    else:
        strength = l0_factor = slack_factor = np.ones((p, nm))
    scale = np.where(problem.flexor, m[:, None], n[:, None]) * strength  # (P, M): m for a flexor, else n
    return {"beta0": beta0, "scale": scale, "delay": delay, "gain": gain, "offset": offset,
            "shape": shape, "strength": strength, "l0_factor": l0_factor, "slack_factor": slack_factor}


def step_h_activation(problem: Problem, delay: np.ndarray, gain: np.ndarray,
                       offset: np.ndarray, shape: np.ndarray | None = None) -> np.ndarray:
    """``a = o + (1 − o) g e(t − d)``, shape (P, M, N).

    With ``test_curves = "emg"``, ``e`` is the exotendon.emg activation of the processed
    envelopes (first-order dynamics, fixed), ``d`` the per-muscle delays ``delay`` (P, M),
    applied to the whole population at once (:func:`exotendon.emg.delay_envelopes`), then the
    per-muscle shape factors ``shape`` (P, M) (:func:`exotendon.emg.shape_factor_map`).
    """
    if problem.settings.test_curves == "emg":
        if problem.fixed is not None and shape is not None:  # the stored spectrum (kernel.py)
            return scaled_activation(offset, gain, delayed_activation(problem.fixed, problem.emg.shape[-1], delay, shape))
        # a Fourier phase shift: smooth in d (linear interpolation has a kink at every sample);
        # from the stored spectrum (the same bits as spectral_delay), already clipped to [0, 1]
        d, spectrum = np.asarray(delay, float), problem.constants["spectrum"]
        e = (spectral_delay_from_spectrum(spectrum, problem.emg.shape[-1], d, float(problem.gait.stride_time))
             if spectrum is not None and d.shape == offset.shape and np.all(np.isfinite(d))
             else spectral_delay(problem.emg, d, float(problem.gait.stride_time)))
        e = e if shape is None else shape_factor_map(e, np.asarray(shape, float)[..., None])
        return scaled_activation(offset, gain, e) if e.shape[:-1] == np.shape(offset) else (
            offset[..., None] + (1.0 - offset[..., None]) * gain[..., None] * e)
    shift = np.asarray(delay, dtype=float) / float(problem.gait.stride_time) * problem.emg.shape[-1]
    e = periodic_shift(problem.emg, shift)
    return offset[..., None] + (1.0 - offset[..., None]) * gain[..., None] * e


#: The exotendon.emg chain of ``test_curves = "emg"``: minimum baseline, peak normalization,
#: first-order activation dynamics at EmgSettings' cited defaults (Thelen 2003 time constants,
#: linear shape factor A = 0, Lloyd & Besier 2003).
_CHAIN = EmgSettings(dynamics="first_order")


def step_h_forces(problem: Problem, x: np.ndarray, rows: MuscleRows | None = None) -> dict[str, np.ndarray]:
    """MTU forces of a population ``x`` (S, P) of step-H unknowns, with what they act through.

    ``force`` (P, M, N) [N], ``activation`` (P, M, N), ``hip_arm`` and ``knee_arm`` [m],
    ``mtu_length`` [m], ``mtu_velocity`` [m/s] ((M, N) with the precomputed inputs, else
    (P, M, N)), ``fiber_stretch`` (P, M) [l0] and the ``unknowns``; what the objective reads
    (:func:`optimal_scales`); :func:`step_h_forward` derives the moments from it.
    """
    u = unpack(problem, x)
    if rows is not None and rows.x is not None:  # the rows that differ from the reference (rows.py)
        return {**rows.forward(problem, np.asarray(x, dtype=float), u), "unknowns": u}
    if problem.fixed is not None and problem.settings.pennation == "none":  # precomputed (kernel.py)
        a = step_h_activation(problem, u["delay"], u["gain"], u["offset"], u["shape"])
        return {**forward_fixed(problem, u, a), "activation": a, "unknowns": u}
    geom = problem.geometry
    if problem.n_beta and np.all(np.isfinite(u["beta0"])):  # lengths and arms in one pass, the same bits
        lmt, hip_arm, knee_arm = lever_arm_paths(problem, u["beta0"])
    else:  # a path geometry (pennation not "none"), or the geometry's error for a non-finite β
        lmt = geometry_module.mtu_length(problem.hip, problem.knee, geom, beta=u["beta0"])
        arms = geometry_module.moment_arms(problem.hip, problem.knee, geom, beta=u["beta0"])
        hip_arm, knee_arm = arms.hip, arms.knee
    # dL_MT/dt = −Σ_j arm_ij θ̇_j (what geometry.mtu_velocity computes; arms reused), its negation kept
    shortening = knee_arm * problem.knee_velocity + hip_arm * problem.hip_velocity
    vmt = -shortening
    arrays = problem.arrays_h
    if problem.n_subject_factors:
        arrays = dataclasses.replace(
            arrays, optimal_fiber_length=np.asarray(arrays.optimal_fiber_length) * u["l0_factor"],
            tendon_slack_length=np.asarray(arrays.tendon_slack_length) * u["slack_factor"])
    # largest rigid-tendon fiber stretch over the cycle, (P, M) [l0] (an upper bound of the
    # compliant tendon's: a stretched tendon shortens the fiber); max(s) / l0 = max(s / l0), l0 > 0
    l0 = np.asarray(arrays.optimal_fiber_length, dtype=float) * np.cos(np.asarray(arrays.pennation_angle))
    slack = lmt - np.asarray(arrays.tendon_slack_length, dtype=float)[..., None]
    stretch = slack.max(axis=-1) / np.asarray(l0)
    a = step_h_activation(problem, u["delay"], u["gain"], u["offset"], u["shape"])
    rel = (u["scale"] / problem.base_scale)[..., None]  # (P, M, 1)
    if problem.settings.pennation == "none":  # the curves in place, the same bits (kernel.py)
        force = rigid_forces(problem, lmt, vmt, arrays, a, rel, slack=slack, shortening=shortening)
    else:
        force = rel * _muscle.rigid_force_coefficients(
            lmt, vmt, arrays, curves=problem.curves, pennation=problem.settings.pennation).force(a)
    return {"force": force, "activation": a, "hip_arm": hip_arm, "knee_arm": knee_arm,
            "mtu_length": lmt, "mtu_velocity": vmt, "fiber_stretch": stretch, "unknowns": u}


def step_h_forward(problem: Problem, x: np.ndarray) -> dict[str, np.ndarray]:
    """Model hip moment and MTU forces of a population ``x`` (S, P) of step-H unknowns.

    :func:`step_h_forces` plus ``model`` (P, N) [N·m/kg], ``muscle_moment`` and ``knee_moment``
    (P, M, N) [N·m]; every (M, N) array broadcast to (P, M, N).
    """
    fwd = step_h_forces(problem, x)
    force = fwd["force"]
    muscle_moment = fwd["hip_arm"] * force  # (P, M, N) N·m
    model = (muscle_moment.sum(axis=-2) + problem.passive) / problem.settings.model_mass
    full = {k: np.broadcast_to(fwd[k], force.shape) for k in ("mtu_length", "mtu_velocity", "hip_arm", "knee_arm")}
    return {**fwd, **full, "model": model, "muscle_moment": muscle_moment, "knee_moment": fwd["knee_arm"] * force}


def step_h_rmse(problem: Problem, x: np.ndarray) -> np.ndarray:
    """Eq. (17) RMSE (N·m/kg) of full unknown vectors ``x`` (S, P).

    A large population is evaluated in blocks of about :data:`CHUNK_ELEMENTS` values, as in
    :func:`optimal_scales` (a 10 201-member grid: ~4.5× faster than in one pass; nothing is
    reduced across members)."""
    x = np.asarray(x, dtype=float)
    blocks = -(-x.shape[-1] * problem.flexor.size * problem.target.size // CHUNK_ELEMENTS) if x.ndim == 2 else 1
    if blocks > 1:
        return np.concatenate([step_h_rmse(problem, part) for part in np.array_split(x, blocks, axis=1)])
    model = step_h_forward(problem, x)["model"]
    rmse = np.sqrt(np.mean((model - problem.target) ** 2, axis=-1))
    return np.where(np.isfinite(rmse), rmse, 1e6)


def with_scales(problem: Problem, z: np.ndarray, m: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Full vectors (S, P) from reduced ones ``z`` (S − 2, P) and the scales m, n (P,)."""
    nb = problem.n_beta
    return np.concatenate([z[:nb], m[None], n[None], z[nb:]], axis=0)


#: Values per (member, muscle, sample) block of :func:`optimal_scales`: 2¹⁵ doubles (256 KiB per
#: temporary, within a core's L2 cache). On the default calibration (4 muscles × 100 samples,
#: 336 members) 5 blocks of 67-68 members cut the CPU time of step H by about 20 % against one
#: block (benchmarks/bench_calibrate.py); the parameters are bit-identical.
CHUNK_ELEMENTS = 2**15


def unit_scales(problem: Problem, z: np.ndarray) -> np.ndarray:
    """Full vectors (S, P) from reduced ones ``z`` at m, n = the base scales of the first flexor
    and extensor (what :func:`optimal_scales` evaluates)."""
    p = z.shape[1]
    i_m, i_n = int(np.argmax(problem.flexor)), int(np.argmax(~problem.flexor))
    return with_scales(problem, z, np.full(p, problem.base_scale[i_m]), np.full(p, problem.base_scale[i_n]))


def optimal_scales(problem: Problem, z: np.ndarray, rows: MuscleRows | None = None) -> dict[str, np.ndarray]:
    """Exact minimizer over m, n ∈ FORCE_SCALE_BOUNDS of the eq. (17) error, per member.

    M_mo is affine in (m, n): M_mo / mass = m u(t) + n w(t) + M_p / mass, with u, w the flexor and
    extensor moments at unit force scale.  The squared error is a convex quadratic in (m, n), so
    its box-constrained minimum is either the unconstrained solution (if inside) or the exact
    1-D minimizer on one of the four edges; all five candidates are evaluated and the least
    feasible one is kept (vectorized over the population).

    A large population is evaluated in blocks of about :data:`CHUNK_ELEMENTS` (member, muscle,
    sample) values, so that the temporaries stay in the CPU cache; every member's numbers are
    the same as in one call (nothing is reduced across members).
    """
    p = z.shape[1]
    blocks = -(-p * problem.flexor.size * problem.target.size // CHUNK_ELEMENTS)  # ceil
    if blocks > 1:  # equal blocks (no small remainder block)
        parts = [optimal_scales(problem, part, rows) for part in np.array_split(z, blocks, axis=1)]
        return {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
    # the forward model at m = base scale of the first flexor, n = of the first extensor; then
    # divide every muscle's moment by its own base scale to get unit-scale moments
    fwd = step_h_forces(problem, unit_scales(problem, z), rows)
    flex, c = problem.flexor, problem.constants
    # hip moment per unit force scale [N·m/kg per N]: (M, N) with the precomputed inputs
    per_force = (c["per_force"] if problem.fixed is not None and fwd["hip_arm"] is problem.fixed.hip_arm
                 else fwd["hip_arm"] / problem.base_scale[:, None] / problem.settings.model_mass)
    # flexor and extensor moments at unit scales, u and w (P, N): one (2, M) @ (M, N) per member
    both = np.matmul(c["sides"], fwd["force"] * per_force)
    u, w = both[:, 0], both[:, 1]
    r, rr = c["r"], c["rr"]  # (N,), target minus the passive moment
    uu, ww, uw = np.einsum("pn,pn->p", u, u), np.einsum("pn,pn->p", w, w), np.einsum("pn,pn->p", u, w)
    ur, wr = u @ r, w @ r
    cm, cn, sse = box_scales(uu, ww, uw, ur, wr, rr, FORCE_SCALE_BOUNDS)  # the five candidates (5, P)
    k = np.argmin(sse, axis=0)
    cols = np.arange(p)
    rmse = np.sqrt(np.maximum(sse[k, cols], 0.0) / r.size)
    penalty = np.zeros(p)
    if problem.n_subject_factors:  # keep the step-H l0 / L_s factors physiological
        excess = np.maximum(np.broadcast_to(fwd["fiber_stretch"], (p, flex.size)) - MAX_WALKING_FIBER_STRETCH, 0.0)
        penalty = STRETCH_PENALTY * excess.sum(axis=-1)
    m_best, n_best = cm[k, cols], cn[k, cols]
    terms = {"knee": np.zeros(p), "emg": np.zeros(p), "regularization": np.zeros(p), "effort": np.zeros(p)}
    if problem.settings.variant == "improved":
        terms = extra_terms(problem, fwd, m_best, n_best)
        penalty = penalty + (W_KNEE * terms["knee"] + W_EMG * terms["emg"] + W_REG * terms["regularization"]
                             + W_EFFORT * terms["effort"])
    return {"m": m_best, "n": n_best, "rmse": np.where(np.isfinite(rmse), rmse, 1e6),
            "penalty": np.where(np.isfinite(penalty), penalty, 1e6), **terms}


def extra_terms(problem: Problem, fwd: dict, m: np.ndarray, n: np.ndarray) -> dict[str, np.ndarray]:
    """The improved variant's knee, EMG and regularization terms (:mod:`.objective`), (P,) each.

    ``fwd`` is the forward model at the unit scales of :func:`optimal_scales`; the knee moment is
    rescaled to the candidate's m and n (forces are linear in them).
    """
    u = fwd["unknowns"]
    p = m.size
    out = {"knee": np.zeros(p), "emg": np.zeros(p), "regularization": np.zeros(p), "effort": np.zeros(p)}
    c = problem.constants
    bi = c["biarticular"]
    if problem.knee_target is not None and np.any(bi):
        sel = np.where(problem.flexor[bi], m[:, None], n[:, None]) / problem.base_scale[bi]  # (P, B)
        arm = c["knee_arm"] if fwd["knee_arm"] is getattr(problem.fixed, "knee_arm", None) else fwd["knee_arm"][..., bi, :]
        knee = (fwd["knee_moment"][:, bi] if "knee_moment" in fwd  # step_h_forward's, else the forces'
                else fwd["force"][:, bi] * arm)
        knee = (knee * sel[..., None]).sum(axis=1)
        out["knee"] = c["knee"].error(knee / problem.settings.model_mass)  # objective.knee_share_error
    a = fwd["activation"]
    out["emg"] = c["emg"].disagreement(a, fwd.get("emg_r2"))  # objective.emg_disagreement
    if problem.n_subject_factors:
        out["regularization"] = regularization(u["strength"], u["l0_factor"], u["slack_factor"])
    # effort: F_max and the EMG gain trade off (force ∝ scale · g), a valley the hip moment
    # cannot resolve; the least activation breaks the tie (the static-optimization criterion);
    # the mean of a² over muscles and the cycle
    out["effort"] = np.einsum("pmn,pmn->p", a, a) / (a.shape[-2] * a.shape[-1])
    return out


def solve_step_h(problem: Problem, report: ProgressReporter | None = None) -> np.ndarray:
    """Step-H optimum (full vector, S).

    The global search runs over the unknowns other than m and n (β and, for the improved
    variant, delay / gains / baselines); for every candidate m and n are solved exactly
    (:func:`optimal_scales`).  The problem is unchanged (same unknowns, bounds and objective);
    eliminating the two unknowns the model is linear in only makes the search better conditioned.
    """
    s = problem.settings
    keep = [i for i in range(problem.bounds.shape[0]) if i not in problem.scale_rows]
    bounds = problem.bounds[keep]

    def objective(z: np.ndarray, rows: MuscleRows | None = None) -> np.ndarray:  # DE passes (S − 2, P)
        best = optimal_scales(problem, z, rows)
        return best["rmse"] + best["penalty"]

    de_stage, polish_stage = CALIBRATION_STAGES[0][0], CALIBRATION_STAGES[1][0]
    callback = None
    if report is not None and report.active:  # without a display DE runs exactly as before
        def callback(generation: int) -> None:
            # read-only: nothing here touches the optimizer's state or random generator
            report(de_stage, generation / s.maxiter)

    best, _, _ = differential_evolution(
        objective, bounds, seed=s.seed, popsize=s.popsize, maxiter=s.maxiter, tol=s.tol,
        mutation=DE_MUTATION, recombination=DE_RECOMBINATION, callback=callback)
    if report is not None:
        report(de_stage, 1.0)
    # a gradient polish (L-BFGS-B, central differences) stops at once at the objective's jumps
    # and kinks on most seeds; a derivative-free, vectorized pattern search with pattern moves
    # walks the valley instead (kernel.py; issue 11's 5-seed energy spread)
    z = np.clip(best, bounds[:, 0], bounds[:, 1])
    rows = MuscleRows.of(problem, unpack)
    if rows is not None:  # the polish's trials move one unknown: one muscle's row to compute
        def polish(z: np.ndarray) -> np.ndarray:
            return objective(z, rows)

        def reference(z: np.ndarray) -> None:
            x = unit_scales(problem, z[:, None])
            if rows.x is None or not np.array_equal(x[:, 0], rows.x):  # a halving sweep keeps z
                rows.set(problem, x[:, 0], unpack(problem, x), step_h_forces(problem, x))

        polish.reference = reference  # type: ignore[attr-defined]
    z, _, _ = pattern_search(objective if rows is None else polish, z, bounds)
    if report is not None:
        report(polish_stage, 1.0)
    sc = optimal_scales(problem, z[:, None])
    return with_scales(problem, z[:, None], sc["m"], sc["n"])[:, 0]
