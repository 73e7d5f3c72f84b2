"""The stiffness sweep of the elastic external tendon (docs/sweep.md; Luo et al. 2022, §3.2–3.6).

For every stiffness J of a grid, a passive torsional spring in parallel with the hip supplies
M_J(t) = J (θ_e − δ(t)) for δ < θ_e (flexion +, :mod:`exotendon.spring`; any other
:class:`exotendon.spring.Spring` law may be swept instead). Net-moment invariance
(docs/sweep.md): the total hip moment stays as measured; the muscles supply the rest. Two rules say
how the muscles share it (``redistribution``):

``"seed"`` (the paper's eqs. 21–22, :func:`exotendon.redistribution.redistribute_seed`)
    Baseline = the calibrated model's muscle hip moments at J = 0 (``calibration.timeseries``
    ``muscle_moment`` = step-H MTU forces × hip moment arms). **Bounded** (issue 11): eqs.
    21–22 act on the active part of each muscle's moment. The spring first unloads the flexors'
    active flexion in proportion, down to zero activation (they keep their passive force). What
    exceeds it is extra extension for the extensors, in proportion to their active extension,
    each capped at full activation (water-filling). What no muscle can take is the signed
    ``shortfall`` [N·m] (target − achieved), and the sample is infeasible. Hence
    Σ muscles + M_J + M_p + shortfall = the calibrated model's hip moment at every sample and
    every J. The bounds (force at a = 0 and a = 1) come from the fiber state, and the state from
    the forces, so :func:`exotendon._sweep_kernel.seed_kernel` iterates. The a = 0 force is
    pointwise and solved once. The a = 1 force is only lowered after one plain step, because
    its plain iteration diverges through the periodic fiber velocity; so it is conservative.
    New MTU forces F = F_base + (M_new − M_base) / arm_hip (= M_new / arm_hip, written so that
    J = 0 returns the calibration's forces bit for bit). The hip moment arms are never 0
    because the calibration keeps every β(t) inside (0°, 180°), guarded here by
    :data:`MIN_HIP_MOMENT_ARM`. Knee moments of the biarticular muscles = F · arm_knee. The
    fiber state and the activation follow from the calibration's inverse dynamics
    (:func:`exotendon.muscle.inverse_dynamics`, its tendon and pennation settings, calibrated
    l0). Every activation of J > 0 is in [0, 1] (within :data:`ACTIVATION_TOLERANCE`), so no
    energy saving comes from an activation outside it. ``feasible`` = "0 ≤ a ≤ 1 for every
    muscle and no shortfall".

``"static_optimization"`` (:func:`exotendon.redistribution.static_optimization`)
    At every sample the muscles must produce M_hu · m_model − M_J − M_p (the *measured* hip
    moment); minimize Σ a² with 0 ≤ a ≤ 1 (optionally also the measured knee moment with the
    biarticular muscles, ``knee_balance=True``). Rigid tendon: the force is affine in activation
    (:func:`exotendon.muscle.rigid_force_coefficients`) and the QP is exact. Compliant tendon: a
    fixed-point iteration — the QP is solved with the force linearized at the current fiber
    state (F = A a + P, A = F_max f_L f_V cos α, P = F_max f_PE cos α), the fiber state is
    recomputed by the compliant inverse dynamics at those forces, and this is repeated until
    max |F − (A a + P)| at the new state is ≤ ``tolerance`` N, the residual stops falling, or
    ``max_iterations`` is reached; the remainder is ``consistency_residual`` [N].
    DEPARTURE: the linearization uses the fiber length of the compliant state but the
    quasi-static fiber velocity cos α · V_MT (the fiber velocity of OpenSim's equilibrium
    initialization), not the periodic dL_M/dt: with dL_M/dt in f_V the fixed point diverges
    (measured: residual growing from 900 N to > 3000 N on the default calibration), for the
    reason given in :func:`exotendon.muscle.forward_force`; with the velocity held the map is
    pointwise and converges when under-relaxed (ω = RELAXATION). With luo2022 curves the
    residual cannot vanish where a fiber sits at l̃ = 1 (the passive step of 0.0238 F_max: no
    exact fixed point; such a row stops improving and is stopped after STALL_WINDOW
    iterations, with a residual of the order of the step). The reported forces are the QP's
    (they balance the hip moment exactly where feasible); the reported fiber state,
    activation and metabolic power are the compliant inverse dynamics at those forces (with
    the periodic fiber velocity, as in the calibration), so the reported activation is the one
    that truly produces the reported force; its largest deviation from the QP's activation is
    ``activation_mismatch``. ``feasible`` = the hip balance holds (to BALANCE_TOLERANCE) AND
    every reported activation is in [0, 1] (to ACTIVATION_TOLERANCE); infeasible samples are
    flagged, with the signed hip ``shortfall`` [N·m] (target − achieved) where the moment is
    unmet, never silently clipped. ``converged`` flags each sample whose consistency residual
    is within ``tolerance``.

Work per cycle (``numerics.positive_negative_net``): joint (biological moment × hip velocity),
each MTU, fiber and tendon (power delivered by the element), the knee work of the biarticular
muscles (knee moment × knee velocity) and the spring. The two elastic elements are written
as conservative: the spring's power is P_J = −dE_J/dt and the tendon's P_T = −dE_T/dt
(:func:`exotendon.muscle.tendon_energy`, E_T = ∫ F_T dL_T), with the same periodic difference as every other
derivative. They equal M_J δ̇ and −F_T dL_T/dt up to the differentiation error, and make the
net work of the spring and of each tendon exactly 0 over the cycle (to round-off). The price:
MTU work = fiber work + tendon work holds only to that differentiation accuracy (on the
default cycle ≤ 0.1 % of the MTU's absolute work where the forces are smooth, e.g. seed mode at
J = 0; a few % where static optimization switches a muscle on or off, putting kinks in F_T).
Metabolic energy per muscle and in total [J per cycle], mean rate [W/kg], MDC per sample and
its 35–65 % GC mean, the optimum stiffness and the metabolic change vs J = 0.

The linearization is :class:`exotendon.muscle.CompliantLinearization`; the metabolic power is
the calibration's metabolic model (:mod:`exotendon.energy`, eqs. 12–14 by default). The kernels
are in :mod:`exotendon._sweep_kernel`, the Dataset assembly in :mod:`exotendon._sweep_dataset`.
Per-muscle coordinates ``hip_action`` and ``crosses_knee`` (and ``biarticular``, the same as
``crosses_knee``) come from the calibrated muscle set.

Optimum (:func:`exotendon.numerics.optimal_stiffness` with ``energy_at``,
:func:`continuous_optimum`): a bounded scalar minimization on continuous J, bracketed by the
grid minimum's neighbours. It evaluates the sweep at single stiffnesses, so it does not depend
on the grid (within its 0.01 N·m/rad tolerance). It is stored as ``optimal_stiffness``, with
its ``feasible_fraction`` (also ``optimal_feasible_fraction``). The J = 0 reference of
``metabolic_change_percent`` is always computed (J = 0 is added internally when the grid lacks
it).

Examples
--------
>>> import numpy as np
>>> from exotendon.gait import load_gait
>>> from exotendon.calibration import calibrate
>>> cal = calibrate(load_gait(), variant="paper")   # < 1 s; the default "improved" takes ~5 s
>>> ds = sweep(cal, np.arange(0, 1001, 10))          # seed rule, J = 0:10:1000 N·m/rad
>>> round(float(ds["optimal_stiffness"]), 1), ds["optimal_stiffness"].attrs["units"]
(96.4, 'N·m/rad')
>>> e = ds["total_metabolic_energy"]
>>> round(float(e.sel(stiffness=0.0)), 1), e.attrs["units"]   # = the calibration's energy
(334.1, 'J')
>>> round(ds["optimal_stiffness"].attrs["metabolic_energy"], 1)  # at the continuous optimum
305.2
"""


from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np
import xarray as xr

from ._json import to_jsonable
from ._progress import ProgressReporter
from ._sweep_dataset import assemble_dataset, optimum_variables
from ._sweep_kernel import (
    ACTIVATION_TOLERANCE,
    BALANCE_TOLERANCE,
    MIN_HIP_MOMENT_ARM,
    RELAXATION,
    SEED_FORCE_TOLERANCE,
    STALL_FRACTION,
    STALL_WINDOW,
    no_report,
    seed_kernel,
    static_optimization_kernel,
    sweep_model,
)
from .errors import ParameterError
from .muscle import tendon_energy
from .numerics import OptimalStiffness, cycle_integral, optimal_stiffness
from .redistribution import MDC_WINDOW
from .spring import SPRINGS, LinearTorsionalSpring, Spring, check_stiffness
from .sweep_settings import (  # defined there (imported by config without the kernels), re-exported here
    DEFAULT_CONSISTENCY_TOLERANCE,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_STIFFNESS,
    MAX_STIFFNESS_VALUES,
    REDISTRIBUTIONS,
    SweepSettings,
)

__all__ = [
    "REDISTRIBUTIONS",
    "DEFAULT_STIFFNESS",
    "ACTIVATION_TOLERANCE",
    "MIN_HIP_MOMENT_ARM",
    "SEED_FORCE_TOLERANCE",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_CONSISTENCY_TOLERANCE",
    "MAX_STIFFNESS_VALUES",
    "SweepSettings",
    "Spring",
    "SPRINGS",
    "check_stiffness",
    "OptimalStiffness",
    "optimal_stiffness",
    "sweep_optimum",
    "tendon_energy",
    "sweep",
    "SweepChunks",
    "CHUNK_CELLS",
    "ProgressCallback",
    "SWEEP_STAGES",
]
# re-exported kernel constants (documented in exotendon._sweep_kernel)
_ = (BALANCE_TOLERANCE, RELAXATION, STALL_FRACTION, STALL_WINDOW)

#: ``progress(stage, fraction)`` of :func:`sweep`: ``stage`` names the part running, ``fraction``
#: in [0, 1] the completed share of the whole sweep (non-decreasing; the last call exactly 1.0).
#: Plain Python, no terminal code.
ProgressCallback = Callable[[str, float], None]
#: Stages reported by :func:`sweep`, in order, with their share of the reported fraction per
#: redistribution (display weights only, roughly the share of the wall time on the default
#: calibration; no effect on any result).  "fiber state" is the compliant-tendon fixed-point
#: iteration of static optimization (one call per iteration, as a fraction of
#: ``max_iterations``; it usually stops earlier and then jumps to its end) followed by the
#: inverse dynamics at the final forces; in seed mode it is that inverse dynamics only.
SWEEP_STAGES: Mapping[str, tuple[tuple[str, float], ...]] = {
    "seed": (("setup", 0.05), ("redistribution", 0.15), ("fiber state", 0.45),
             ("work and metabolic assembly", 0.35)),
    "static_optimization": (("setup", 0.02), ("redistribution", 0.18), ("fiber state", 0.65),
                            ("work and metabolic assembly", 0.15)),
}


def _version() -> str:
    from . import __version__

    return str(__version__)


def _resolve(settings: Any, stiffness: Any, overrides: Mapping[str, Any]) -> tuple[SweepSettings, np.ndarray]:
    """(settings, grid): ``settings`` may be a SweepSettings or (legacy positional) a grid."""
    if settings is not None and not isinstance(settings, SweepSettings):
        if stiffness is not None:
            raise ParameterError("stiffness given twice (positionally and as stiffness=); expected one grid")
        settings, stiffness = None, settings
    base = SweepSettings() if settings is None else settings
    given = {k: v for k, v in overrides.items() if v is not None}
    if given:
        base = replace(base, **given)
    grid = check_stiffness(DEFAULT_STIFFNESS if settings is None and stiffness is None
                           else base.stiffness_grid() if stiffness is None else stiffness)
    return base, grid


def _spring(spring: Any, engagement_angle: Any) -> Any:
    if spring is None:
        return LinearTorsionalSpring(engagement_angle=0.0 if engagement_angle is None else float(engagement_angle))
    if not (callable(getattr(spring, "moment", None)) and callable(getattr(spring, "energy", None))):
        raise ParameterError(
            f"spring = {spring!r}; expected a Spring (moment(hip_angle, stiffness), energy(hip_angle, stiffness))"
        )
    if engagement_angle is not None:
        if not hasattr(spring, "engagement_angle"):
            raise ParameterError(f"engagement_angle given, but {type(spring).__name__} has no engagement angle")
        spring = replace(spring, engagement_angle=float(engagement_angle))
    return spring


def sweep(
    calibration: Any,
    settings: SweepSettings | Any = None,
    *,
    stiffness: Any = None,
    spring: Spring | None = None,
    redistribution: str | None = None,
    engagement_angle: float | None = None,
    knee_balance: bool | None = None,
    progress: ProgressCallback | None = None,
) -> xr.Dataset:
    """Sweep the EET stiffness J over a grid and return every per-sample and per-cycle result.

    Parameters
    ----------
    calibration : exotendon.calibration.Calibration
        Calibrated model (``gait``, fitted ``muscles`` and ``geometry``, ``settings`` with
        ``curves``, ``tendon``, ``pennation``, ``model_mass``, and ``timeseries`` with at least
        ``mtu_force`` and ``muscle_moment``). Never modified.
    settings : SweepSettings or array_like, optional
        Sweep settings (grid, redistribution, knee balance, solver knobs); default
        ``SweepSettings()``. An array here is the stiffness grid (``sweep(cal, grid)``).
    stiffness : array_like (K,), optional
        Strictly increasing grid of J [N·m/rad], ≥ 0, overriding the settings' grid; default
        the settings' grid (0:10:1000 for the default settings).
    spring : Spring, optional
        Spring law (:class:`exotendon.spring.Spring`: ``moment`` and ``energy`` of
        ``(hip_angle, stiffness)`` giving (K, N)); default the linear spring of eq. 20,
        :class:`exotendon.spring.LinearTorsionalSpring`.
    redistribution : {"seed", "static_optimization"}, optional
        Overrides ``settings.redistribution``: how the muscles share the moment the spring
        leaves (module docstring).
    engagement_angle : float, optional
        θ_e [rad] of the spring (``dataclasses.replace`` on a given spring); default 0.
    knee_balance : bool, optional
        Overrides ``settings.knee_balance``. Static optimization only: also balance the
        measured knee moment with the biarticular muscles (needs ``gait.knee_moment``). Samples
        where the knee cannot be balanced are flagged infeasible; the hip balance keeps priority.
    progress : callable, optional
        ``progress(stage, fraction)``, called as the stages of :data:`SWEEP_STAGES` complete
        (setup, redistribution, each compliant fixed-point iteration and the fiber state, the
        work and metabolic assembly); ``fraction`` in [0, 1] is the completed share of the
        whole sweep (non-decreasing, the last call exactly 1.0).  It only observes: the result
        is identical with and without it.  Its return value is ignored.

    Returns
    -------
    xarray.Dataset
        docs/architecture.md "Sweep result schema", plus ``calibrated_hip_moment`` (cycle, the
        calibrated model's Σ muscle moments + M_p at J = 0, N·m), ``activation_out_of_bounds``
        (stiffness, muscle, cycle), ``sample_consistency_residual`` (stiffness, cycle, N),
        ``activation_mismatch`` (stiffness) and, in seed mode, ``seed_branch`` (stiffness, cycle).

    Raises
    ------
    ParameterError
        Unknown redistribution, bad grid, a calibration without the needed fields, knee balance
        without a measured knee moment.

    Examples
    --------
    >>> from exotendon.calibration import CalibrationSettings, calibrate
    >>> from exotendon.gait import load_gait
    >>> cal = calibrate(load_gait(), CalibrationSettings(variant="paper", maxiter=5))   # a short run
    >>> ds = sweep(cal, [0.0, 100.0, 200.0])
    >>> ds["assistance_moment"].dims
    ('stiffness', 'cycle')
    >>> ds["assistance_moment"].max("cycle").round(1).values.tolist()  # J x 17.5° peak extension
    [0.0, 30.6, 61.2]
    """
    plan = SweepChunks(calibration, settings, stiffness=stiffness, spring=spring, redistribution=redistribution,
                       engagement_angle=engagement_angle, knee_balance=knee_balance, progress=progress)
    full: dict[str, np.ndarray] = {}
    first = None
    for where, part in plan:  # chunks of stiffnesses, written into the result's own arrays
        if first is None:
            first = part
            full = {name: np.empty((plan.grid.size,) + v.shape[1:], dtype=v.dtype)
                    for name, v in part.variables.items() if v.dims[:1] == ("stiffness",)}
        for name, values in full.items():
            values[where] = part.variables[name].values
    data = {name: xr.Variable(v.dims, full[name] if name in full else v.data, v.attrs)
            for name, v in first.variables.items() if name not in first.coords}
    data.update(plan.finish())
    coords = {"stiffness": xr.Variable(("stiffness",), plan.grid, first["stiffness"].attrs)}
    coords.update({name: first.coords[name].variable for name in first.coords if name != "stiffness"})
    ds = xr.Dataset(data, coords=coords, attrs=plan.attrs())
    plan.report("work and metabolic assembly", 1.0)
    return ds


#: Stiffness × sample × muscle cells of one chunk of :class:`SweepChunks` (2¹⁵: about 0.26 MB per
#: (K, M, N) array; the kernels' temporaries then stay a small share of the result, issue 13).
CHUNK_CELLS = 2 ** 15


class SweepChunks:
    """The sweep of :func:`sweep` computed in chunks of stiffnesses (same arguments as it).

    Iterating yields ``(slice of the grid, Dataset of those stiffnesses)``; each chunk holds at
    most ``max_cells`` stiffness × sample × muscle cells (default :data:`CHUNK_CELLS`) and is
    computed with J = 0 as its first row (the kernels need it; the rows are independent, so the
    answers do not depend on the chunking). After the iteration, :meth:`finish` gives the
    continuous optimum's variables and :meth:`attrs` the Dataset attributes: :func:`sweep`
    gathers the chunks in memory, :func:`exotendon.study.files.write_results` can stream them
    to a NetCDF file for a grid too large for memory.
    """

    def __init__(self, calibration: Any, settings: SweepSettings | Any = None, *, stiffness: Any = None,
                 spring: Spring | None = None, redistribution: str | None = None,
                 engagement_angle: float | None = None, knee_balance: bool | None = None,
                 progress: ProgressCallback | None = None, max_cells: int = CHUNK_CELLS) -> None:
        base, grid = _resolve(settings, stiffness, {"redistribution": redistribution, "knee_balance": knee_balance})
        self.settings, self.grid = base, grid
        self.family = _spring(spring, engagement_angle)
        self.report = ProgressReporter(progress, SWEEP_STAGES[base.redistribution])
        self.calibration = calibration
        self.model = sweep_model(calibration)
        rows = max(1, int(max_cells) // (self.model.lmt.size))
        self.slices = [slice(i, min(i + rows, grid.size)) for i in range(0, grid.size, rows)]
        self.totals = np.empty(grid.size)
        self.feasible = np.empty(grid.size)
        self.reference = math.nan
        self.iterations = 0
        self.report("setup", 1.0)

    def run(self, moments: np.ndarray, reporter: Callable[[str, float], None] = no_report) -> dict[str, Any]:
        """The kernel of the redistribution on spring moments (K, N) whose first row is J = 0."""
        s = self.settings
        if s.redistribution == "seed":
            return seed_kernel(self.model, moments, reporter, threads=int(s.threads))
        return static_optimization_kernel(
            self.model, moments, knee_balance=bool(s.knee_balance), max_iterations=int(s.max_iterations),
            tolerance=float(s.tolerance), report=reporter, threads=int(s.threads),
        )

    def __iter__(self):
        model, family = self.model, self.family
        single = len(self.slices) == 1
        for i, where in enumerate(self.slices):
            grid = self.grid[where]
            # J = 0 is always computed (reference of metabolic_change_percent); dropped afterwards
            has_zero = bool(grid[0] == 0.0)
            work_grid = grid if has_zero else np.concatenate([[0.0], grid])
            m_j = np.asarray(family.moment(model.hip, work_grid), dtype=float)
            energy_j = np.asarray(family.energy(model.hip, work_grid), dtype=float)
            out = self.run(m_j, self.report if single else no_report)
            sl = slice(0, None) if has_zero else slice(1, None)
            total = cycle_integral(np.asarray(out["state"].metabolic_power), model.stride_time).sum(axis=-1)
            self.reference = float(total[0])
            self.totals[where] = total[sl]
            self.feasible[where] = np.mean(out["feasible"][sl], axis=-1)
            self.iterations = max(self.iterations, int(out["iterations"]))
            part = assemble_dataset(model, grid, work_grid, sl, m_j, energy_j, out,
                                    (OptimalStiffness(math.nan, math.nan, 0, False), math.nan))
            del out
            if not single:
                self.report("redistribution", (i + 1) / len(self.slices))
            yield where, part
        if not single:
            self.report("fiber state", 1.0)

    def finish(self) -> dict[str, xr.Variable]:
        """``optimal_stiffness`` and ``optimal_feasible_fraction`` (after the iteration)."""
        opt, feasible = continuous_optimum(self.model, self.family, self.run, self.grid, self.totals,
                                           self.reference, self.feasible)
        return optimum_variables(self.grid, opt, feasible)

    def attrs(self) -> dict[str, Any]:
        """The Dataset attributes (after the iteration)."""
        s, family, model, calibration = self.settings, self.family, self.model, self.calibration
        return {
            "exotendon_version": _version(),
            "redistribution": s.redistribution,
            "engagement_angle": float(getattr(family, "engagement_angle", 0.0)),
            "spring": str(getattr(family, "dataset_label", type(family).__name__)),
            "knee_balance": int(bool(s.knee_balance)),
            "curves": model.curves_name,
            "tendon": model.tendon,
            "pennation": model.pennation,
            "model_mass": model.model_mass,
            "stride_time": model.stride_time,
            "provenance": model.provenance,
            "iterations": int(self.iterations),
            "max_iterations": int(s.max_iterations),
            "consistency_tolerance": float(s.tolerance),
            "mdc_window": json.dumps(list(MDC_WINDOW)),
            "parameters": json.dumps(
                {
                    "muscles": to_jsonable(calibration.muscles),
                    "geometry": to_jsonable(calibration.geometry),
                    "settings": to_jsonable(calibration.settings),
                    "step_h": to_jsonable(getattr(calibration, "step_h", None)),
                    "sweep": {
                        "redistribution": s.redistribution,
                        "engagement_angle": float(getattr(family, "engagement_angle", 0.0)),
                        "knee_balance": bool(s.knee_balance),
                        "max_iterations": int(s.max_iterations),
                        "consistency_tolerance": float(s.tolerance),
                    },
                },
                allow_nan=False,
            ),
        }


def continuous_optimum(model: Any, family: Any, run: Callable[..., dict[str, Any]], grid: np.ndarray,
                       totals: np.ndarray, reference: float,
                       feasible: np.ndarray) -> tuple[OptimalStiffness, float]:
    """(optimum, feasible fraction at it): :func:`optimal_stiffness` on continuous J.

    ``totals`` (K,) is the total metabolic energy [J] on ``grid``, ``reference`` the J = 0 one,
    ``feasible`` (K,) each grid stiffness's feasible fraction. The energy at one stiffness J is a
    sweep of the grid [0, J] (the kernels need J = 0 first) with the same redistribution; the
    search is bracketed by the grid minimum's neighbours. The feasible fraction is the share of
    cycle samples feasible at J*.
    """
    cache: dict[float, tuple[float, float]] = {}

    def at(j: float) -> tuple[float, float]:
        if j not in cache:
            moments = np.asarray(family.moment(model.hip, np.array([0.0, j])), dtype=float)
            one = run(moments)
            energy = cycle_integral(np.asarray(one["state"].metabolic_power)[1], model.stride_time).sum()
            cache[j] = (float(energy), float(np.mean(one["feasible"][1])))
        return cache[j]

    opt = optimal_stiffness(grid, totals, reference=float(reference), energy_at=lambda j: at(j)[0])
    k = int(np.flatnonzero(grid == opt.stiffness)[0]) if np.any(grid == opt.stiffness) else None
    return opt, (float(feasible[k]) if k is not None else at(opt.stiffness)[1])


def sweep_optimum(ds: xr.Dataset) -> OptimalStiffness:
    """The optimum stored in a sweep Dataset (:func:`optimal_stiffness` of its energy curve).

    ``change_percent`` is against the sweep's own J = 0 energy, recovered from
    ``metabolic_change_percent`` (so it is right whether or not J = 0 is on the grid).

    Examples
    --------
    >>> j = np.array([0.0, 100.0, 200.0])
    >>> e = np.array([10.0, 9.0, 9.5])
    >>> ds = xr.Dataset({"total_metabolic_energy": ("stiffness", e),
    ...                  "metabolic_change_percent": ("stiffness", 100 * (e / 10.0 - 1))},
    ...                 coords={"stiffness": j})
    >>> r = sweep_optimum(ds)
    >>> round(r.stiffness, 3), round(r.change_percent, 3), r.grid_stiffness
    (116.667, -10.208, 100.0)
    """
    grid = np.asarray(ds["stiffness"].values, dtype=float)
    total = np.asarray(ds["total_metabolic_energy"].values, dtype=float)
    change = np.asarray(ds["metabolic_change_percent"].values, dtype=float)
    k = int(np.nanargmin(total))
    reference = float(total[k] / (1.0 + change[k] / 100.0))
    grid_opt = optimal_stiffness(grid, total, reference=reference)
    attrs = ds["optimal_stiffness"].attrs if "optimal_stiffness" in ds else {}
    if not attrs.get("continuous"):
        return grid_opt
    # the sweep's continuous optimum, as stored
    j, e = float(ds["optimal_stiffness"]), float(attrs["metabolic_energy"])
    return replace(grid_opt, stiffness=j, energy=e, refined=bool(attrs.get("refined", True)), continuous=True,
                   evaluations=int(attrs.get("evaluations", 0)),
                   change_percent=100.0 * (e - reference) / reference if reference != 0.0 else math.nan)
