"""The paper's two-step model calibration (Luo et al. 2022 eqs. 15–19; docs/calibration.md).

Which model is calibrated (``ModelSettings.anatomy``, issue 10):

``"subject"`` (default)
    The anatomical model: the cycle's subject's OpenSim model (``exotendon.anatomical_model``;
    the default cycle and the falisse2019 reader: ``falisse2019_subject1``; the rajagopal2016
    reader: ``rajagopal2016``; ``ModelSettings.osim`` names another; without one a shipped model
    is scaled to the subject). Its geometry (:class:`~exotendon.geometry.PathGeometry`) is the
    model's and is not calibrated: step H has no β⁰. No joint passive moment is added (the Hill
    parallel elements are the muscles' passive forces). The improved variant adds, per muscle, a
    strength factor (``STRENGTH_FACTOR_BOUNDS``) and l0 and tendon-slack factors within
    ±``SUBJECT_L0_RELATIVE_RANGE`` (15 %) of the model, with a soft bound keeping the walking
    fiber stretch below ``MAX_WALKING_FIBER_STRETCH`` (1.2 l0); step I keeps l0 and L_s in the
    same ±15 % box. Unknowns: m, n, delay, 4 gains, 4 baselines, 12 factors (23); with EMG (the
    default, ``test_curves = "emg"``) 4 delays and 4 shape factors (30; docs/calibration.md).
``"paper"``
    The paper's model, described below: lever arms with calibrated β⁰, the paper subject's
    parameters (``parameters.luo2022_subject``), the Riener & Edrich 1999 passive moment.
    ``variant="paper"`` implies it.

Step H (eqs. 15–18)
    Unknowns ``H = [β⁰_1 … β⁰_B, m, n]``: one lever-arm angle β⁰ per lever arm of the moment-arm
    model (``geometry``; the paper's β1…β6 for the built-in set) and two force scales, ``m`` for
    the hip flexors and ``n`` for the hip extensors (each muscle's ``hip_action`` in the muscle
    table; iliopsoas, rectus femoris and gluteus maximus, hamstrings for the built-in set) — the
    paper does not say which muscles each scales; this grouping is our reading.  The activations are prescribed: the test
    activation curves (``activation.test_activations``).  The MTU forces follow from the
    rigid-tendon forward model ``F_T = A a + P`` (``muscle.rigid_force_coefficients``) and the
    model's net hip moment ``M_mo = Σ_i U_i,hip F_T,i + M_p`` (N·m, flexion positive; the paper's
    eq. 16 is written extension-positive).  The objective is the RMSE (eq. 17) of ``M_mo / m_model``
    against the measured hip moment (N·m/kg), minimized by differential evolution
    (``kernel.differential_evolution``: the whole population evaluated in one NumPy call; seeded)
    and polished by a vectorized pattern search within the bounds (``kernel.pattern_search``).  M_mo is affine in (m, n), so for every candidate m and n are solved exactly (a
    box-constrained 2-D least squares) and the global search runs over the other unknowns: the
    same problem, better conditioned (a solver choice, not a change of formulation).  Bounds: eq. (18) (its second β1 line is a typo and is ignored) and
    ``0.5 ≤ m, n ≤ 1.5``.  The constraint that every β_ij(t) = β⁰_ij + κ_ij θ_j(t) stays inside
    (0°, 180°) over the cycle is a box on β⁰ (κ is fixed and θ(t) is known), so it is enforced
    exactly by intersecting the eq. (18) box with it (``BETA_MARGIN`` from each end): every
    candidate the optimizer sees is feasible.

    ``variant="improved"`` adds unknowns the paper does not have (departure from the paper, for
    a better-posed fit on real EMG whose amplitude is unknown): a common electromechanical delay
    ``d`` (0–100 ms; Cavanagh & Komi 1979, Corcos et al. 1992), and per muscle an activation gain
    ``g`` and baseline ``o``: ``a = o + (1 − o) g e(t − d)``, which stays in [0, 1] for
    ``0 ≤ o ≤ 1``, ``0 ≤ g ≤ 1``, ``0 ≤ e ≤ 1``.

Step I (eq. 19)
    Unknowns: the optimal fiber lengths l0 of the muscles within ±50 % of the literature
    values.  When l0 changes the tendon slack length is recomputed so that the fiber is at l0 in
    the neutral posture (docs/science.md; ``MuscleSet.with_optimal_fiber_lengths``).  Given the step-H MTU
    forces, the compliant-tendon inverse (``muscle.inverse_dynamics``) gives the activation b(t).
    The muscles decouple (each b_i depends on l0_i only), so step I is one 1-D problem per muscle, solved by
    a deterministic vectorized grid search with two zoom passes (every candidate of a pass in one
    NumPy call).  Objectives:

    ``"metabolic"`` (default)
        minimum cycle metabolic energy ``Σ_i ∫ P_ME,i dt`` subject to 0 ≤ b_i(t) ≤ 1 (the
        minimum-energy criterion of Krishnaswamy et al. 2011 with the paper's own metabolic model,
        eqs. 12–14).  Default because it has a unique, physiologically motivated optimum.
    ``"seed"``
        eq. (19) as written: minimize ``b_min = min_t b_i(t)`` subject to 0 ≤ b_i(t) ≤ 1.  Its
        optimum is generally a set (every l0 whose activation touches zero), so ties within
        ``SEED_TIE_TOLERANCE`` are broken by the l0 closest to the literature value.
    ``"tracking"`` (extra)
        minimum RMSE of b(t) against the step-H activation: the compliant step-I model returns
        the activations step H assumed (a consistency criterion, not a physiological one).

    Caveat of ``metabolic``: P_ME ∝ V_max = 10 l0, so it favours short fibers (on the default
    cycle gluteus maximus and hamstrings l0 end at or near the −50 % bound).  See
    docs/calibration.md for the numbers of every variant and objective.

Modules: :mod:`~exotendon.calibration.settings` (settings, constants, step-H parameters),
:mod:`~exotendon.calibration.problem` (the problem and step H), :mod:`~exotendon.calibration.step_i`,
:mod:`~exotendon.calibration.results` (result types, assembly, calibration.json) and
:mod:`~exotendon.calibration.api` (the entry points).

Examples
--------
>>> from exotendon.calibration import CalibrationSettings, calibrate
>>> from exotendon.gait import load_gait
>>> cal = calibrate(load_gait(), CalibrationSettings(variant="paper", maxiter=5))   # a short run
>>> cal.metrics.n_unknowns_h
8
>>> sorted(cal.timeseries.data_vars)[:3]
['activation', 'fiber_length', 'fiber_velocity']
"""

from __future__ import annotations

from .._lazy import LazyNames

# public name -> the module that defines it (relative to this package). The names are imported
# on first use (PEP 562), so that ``from exotendon.calibration.settings import ...`` (the
# settings of ``exotendon.config``, read by every CLI process) does not import the whole
# calibration (geometry, the kernel, xarray, numba: about 0.6 CPU-s).
_SETTINGS = (
    "ACTIVATION_TOLERANCE", "BETA_MARGIN", "CALIBRATION_STAGES", "DE_MAXITER", "DE_MUTATION",
    "DE_POPSIZE", "DE_RECOMBINATION", "DE_TOL", "DEFAULT_OBJECTIVE", "DELAY_BOUNDS",
    "FORCE_SCALE_BOUNDS", "GAIN_BOUNDS", "L0_RELATIVE_RANGE", "ANATOMIES", "MAX_WALKING_FIBER_STRETCH",
    "PAPER_MODEL_MASS", "STRENGTH_FACTOR_BOUNDS", "SUBJECT_L0_RELATIVE_RANGE", "MIN_TENDON_SLACK_LENGTH",
    "MODEL_MASS_BOUNDS", "OBJECTIVES", "OFFSET_BOUNDS", "PAPER_BETA_BOUNDS_DEG", "PENNATION_MODELS",
    "SEED_TIE_TOLERANCE", "STEP_I_GRID", "STEP_I_ZOOMS", "TENDON_MODELS", "VARIANTS",
    "CalibrationSettings", "ModelSettings", "ProgressCallback", "StepHParameters",
)
_API: dict[str, str] = {
    **{name: ".settings" for name in _SETTINGS},
    "calibrate": ".api", "calibrate_seeds": ".api", "compare_variants": ".api",
    "step_h_bounds": ".problem",
    **{name: ".results" for name in (
        "Calibration", "CalibrationMetrics", "FitMetrics", "SeedSpread", "VariantComparison", "fit_metrics")},
    "BETA_NAMES": "..geometry",
}

__all__ = [
    "VARIANTS",
    "OBJECTIVES",
    "DEFAULT_OBJECTIVE",
    "BETA_NAMES",
    "FitMetrics",
    "fit_metrics",
    "StepHParameters",
    "ModelSettings",
    "CalibrationSettings",
    "CalibrationMetrics",
    "Calibration",
    "SeedSpread",
    "VariantComparison",
    "calibrate",
    "calibrate_seeds",
    "ProgressCallback",
    "CALIBRATION_STAGES",
    "compare_variants",
    "step_h_bounds",
    "ANATOMIES",
    "PAPER_MODEL_MASS",
    "STRENGTH_FACTOR_BOUNDS",
    "SUBJECT_L0_RELATIVE_RANGE",
    "MAX_WALKING_FIBER_STRETCH",
]


_LAZY = LazyNames(__name__, _API)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
