"""Cross-checks with OpenSim's own StaticOptimization (via ``AnalyzeTool``) of the EET problem.

:func:`opensim_static_optimization` poses *our* hip-balance problem (docs/opensim.md, the
sweep's ``redistribution="static_optimization"`` with a rigid tendon) to OpenSim 4.6 on the
exported model made for it (:func:`static_optimization_model`); :func:`opensim_stiffness_sweep`
does so for every stiffness of a grid on a calibration's own cycle. OpenSim is imported only
when a function here runs.
"""

from __future__ import annotations

import dataclasses
import os
import re
import time as time_module
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .._fields import check_fields, custom, integer, quantity
from ..errors import ExotendonError, ParameterError
from ..numerics import periodic_derivative
from .evaluate import checked_samples
from .export import print_model, spec_from_calibration
from .model import (
    HIP_COORDINATE,
    HIP_COORDINATE_PATH,
    KNEE_COORDINATE,
    KNEE_COORDINATE_PATH,
    SPRING_NAME,
    OsimModelSpec,
    import_opensim,
)
from .results import time_series_table, write_table
from .so_model import (
    SO_CONVERGENCE_CRITERION,
    SO_MAX_ITERATIONS,
    periodic_times,
    static_optimization_model,
)

__all__ = [
    "opensim_static_optimization",
    "opensim_stiffness_sweep",
    "StaticOptimizationOptions",
    "StaticOptimizationRun",
]

#: OpenSim 4.6 StaticOptimization.record's warning where IPOPT found no solution at a time step.
_FAILED_AT = re.compile(r"could not find a solution at time = ([-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)")



def _parse_name(value: Any) -> str:
    if not isinstance(value, str) or not value or any(c in value for c in "/\\"):
        raise ValueError("")
    return value


@dataclass(frozen=True)
class StaticOptimizationOptions:
    """Knobs of :func:`opensim_static_optimization` (frozen; SI units).

    Parameters
    ----------
    name : str
        Prefix of OpenSim's files in the directory (model ``<name>.osim``, setup, states and
        the ``<name>_results`` folder); no path separators.
    knee_moment : array_like (N,), optional
        Measured knee moment [N·m] (flexion +) the muscles must also balance,
        Σ_i U_knee,i (a_i F_opt,i + P_i) = knee_moment (the sweep's ``knee_balance=True``);
        None = knee free (a reserve of negligible cost).
    convergence_criterion : float
        IPOPT convergence criterion of OpenSim's StaticOptimization, in (0, 1e-2]
        (OpenSim's default is 1e-4; ours :data:`SO_CONVERGENCE_CRITERION`).
    max_iterations : int
        IPOPT iteration limit per time, >= 1.

    Examples
    --------
    >>> StaticOptimizationOptions(name="so_0").max_iterations
    200
    >>> StaticOptimizationOptions(convergence_criterion=0.0)
    Traceback (most recent call last):
    ...
    exotendon.errors.ParameterError: StaticOptimizationOptions.convergence_criterion = 0: expected in (0, 0.01]
    """

    name: str = custom(_parse_name, "a non-empty file-name prefix", "prefix of OpenSim's files", default="so")
    knee_moment: Any = dataclasses.field(default=None, compare=False)
    convergence_criterion: float = quantity(
        "1", 0.0, 1e-2, "IPOPT convergence criterion", default=SO_CONVERGENCE_CRITERION, lower_open=True
    )
    max_iterations: int = integer(1, None, "IPOPT iteration limit", default=SO_MAX_ITERATIONS)

    def __post_init__(self) -> None:
        check_fields(self)


def _cycle_arrays(time: Any, hip_angle: Any, knee_angle: Any, hip_velocity: Any,
                  knee_velocity: Any, hip_moment: Any, passive_moment: Any
                  ) -> dict[str, np.ndarray]:
    t = checked_samples("time", time)
    n = t.shape[0]
    if n < 4 or not np.all(np.diff(t) > 0):
        raise ParameterError(f"time has {n} samples or is not increasing; expected >= 4 "
                             f"strictly increasing times in s")
    out = {"time": t}
    for name, value in (("hip_angle", hip_angle), ("knee_angle", knee_angle),
                        ("hip_velocity", hip_velocity), ("knee_velocity", knee_velocity),
                        ("hip_moment", hip_moment), ("passive_moment", passive_moment)):
        arr = np.broadcast_to(np.asarray(value, dtype=float), (n,))
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f"{name} has non-finite values; expected finite numbers")
        out[name] = np.array(arr)
    return out


def _passive_fiber_force(model: Any, q_hip: np.ndarray, q_knee: np.ndarray,
                         u_hip: np.ndarray, u_knee: np.ndarray) -> np.ndarray:
    """OpenSim's passive fiber force along the tendon ``(M, N)`` [N] at prescribed motion."""
    state = model.initSystem()
    cs = model.getCoordinateSet()
    hip, knee = cs.get(HIP_COORDINATE), cs.get(KNEE_COORDINATE)
    muscles = model.getMuscles()
    m = muscles.getSize()
    out = np.empty((m, q_hip.shape[0]))
    for t in range(q_hip.shape[0]):  # OpenSim evaluates one State at a time
        hip.setValue(state, float(q_hip[t]), False)
        knee.setValue(state, float(q_knee[t]), True)
        hip.setSpeedValue(state, float(u_hip[t]))
        knee.setSpeedValue(state, float(u_knee[t]))
        model.realizeDynamics(state)
        for i in range(m):
            out[i, t] = muscles.get(i).getPassiveFiberForceAlongTendon(state)
    return out


def _inertial_forces(model: Any, q_hip: np.ndarray, q_knee: np.ndarray, u_hip: np.ndarray,
                     u_knee: np.ndarray, a_hip: np.ndarray, a_knee: np.ndarray) -> np.ndarray:
    """Hip and knee generalized forces ``(2, N)`` [N·m] the model's inertia needs (forces off)."""
    osim = import_opensim()
    forces = model.updForceSet()
    for i in range(forces.getSize()):
        forces.get(i).set_appliesForce(False)
    state = model.initSystem()
    cs = model.getCoordinateSet()
    hip, knee = cs.get(HIP_COORDINATE), cs.get(KNEE_COORDINATE)
    solver = osim.InverseDynamicsSolver(model)
    hip.setSpeedValue(state, 1.0)
    knee.setSpeedValue(state, 0.0)
    hip_index = int(np.argmax(np.abs(state.getU().to_numpy())))  # hip's slot in u / udot
    out = np.empty((2, q_hip.shape[0]))
    udot = osim.Vector(2, 0.0)
    for t in range(q_hip.shape[0]):  # one State at a time
        hip.setValue(state, float(q_hip[t]), False)
        knee.setValue(state, float(q_knee[t]), True)
        hip.setSpeedValue(state, float(u_hip[t]))
        knee.setSpeedValue(state, float(u_knee[t]))
        model.realizeVelocity(state)
        udot.set(hip_index, float(a_hip[t]))
        udot.set(1 - hip_index, float(a_knee[t]))
        tau = solver.solve(state, udot)
        out[0, t], out[1, t] = tau.get(hip_index), tau.get(1 - hip_index)
    return out


def _motion_parts(spec: OsimModelSpec, c: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """OpenSim's passive fiber forces ``(M, N)`` [N] and the inertial generalized forces ``(2, N)``
    [N·m] along the prescribed motion, on one static-optimization model (the same bits as on
    the bare export; the muscles are its muscles). Neither involves the EET: a stiffness sweep
    computes them once (:func:`opensim_stiffness_sweep`)."""
    t = c["time"]
    model = static_optimization_model(spec, t, np.zeros_like(t))
    motion = (c["hip_angle"], c["knee_angle"], c["hip_velocity"], c["knee_velocity"])
    passive = _passive_fiber_force(model, *motion)
    period = float(t[-1] - t[0] + (t[1] - t[0]))
    accelerations = (periodic_derivative(c["hip_velocity"], period), periodic_derivative(c["knee_velocity"], period))
    return passive, _inertial_forces(model, *motion, *accelerations)  # (turns the model's forces off)


def _write_states(osim: Any, path: Path, t: np.ndarray, q_hip: np.ndarray, q_knee: np.ndarray,
                  u_hip: np.ndarray, u_knee: np.ndarray, muscles: Sequence[str]) -> None:
    """States over three periods: exact coordinate values and speeds (no spline derivatives)."""
    tt, _ = periodic_times(t)
    cols = [np.tile(x, 3) for x in (q_hip, u_hip, q_knee, u_knee)]
    labels = [f"{HIP_COORDINATE_PATH}/value", f"{HIP_COORDINATE_PATH}/speed",
              f"{KNEE_COORDINATE_PATH}/value", f"{KNEE_COORDINATE_PATH}/speed"]
    for m in muscles:  # activation states are overridden by the analysis; any value will do
        labels.append(f"/forceset/{m}/activation")
        cols.append(np.full(tt.shape, 0.5))
    table = time_series_table(osim, tt, labels, np.stack(cols, axis=1), {"inDegrees": "no"})
    write_table(osim, table, path)


@dataclass(frozen=True)
class StaticOptimizationRun:
    """Where :func:`opensim_static_optimization` left OpenSim's files (for inspection)."""

    model: Path
    setup: Path
    states: Path
    activation: Path
    force: Path


def _read_sto(osim: Any, path: Path, labels: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    table = osim.TimeSeriesTable(str(path))
    t = np.array(table.getIndependentColumn(), dtype=float)
    have = list(table.getColumnLabels())
    cols = []
    for label in labels:
        if label not in have:
            raise ExotendonError(f"{path}: no column {label!r}; OpenSim wrote {have}")
        cols.append(table.getDependentColumn(label).to_numpy())
    return t, np.array(cols)


def opensim_static_optimization(spec: OsimModelSpec, directory: str | os.PathLike[str], *,
                                time: Any, hip_angle: Any, knee_angle: Any, hip_velocity: Any,
                                knee_velocity: Any, hip_moment: Any, passive_moment: Any,
                                options: StaticOptimizationOptions | None = None) -> xr.Dataset:
    """OpenSim 4.6's ``StaticOptimization`` (via ``AnalyzeTool``) on our hip-balance problem.

    The problem solved at every sample is that of
    :func:`exotendon.redistribution.static_optimization` with a rigid tendon::

        minimize Σ a_i²  s.t.  Σ_i U_i (a_i F_opt,i + P_i) + M_J + M_p = M_hu,  0 <= a_i <= 1

    OpenSim's StaticOptimization (activation exponent 2, ``use_muscle_physiology``) replaces
    each muscle's force by a_i F_opt,i with F_opt,i = F_max f_L f_V cos(alpha) from the
    rigid-tendon fiber state (``calcInextensibleTendonActiveFiberForce``): it **omits the
    parallel elastic force** P_i. So P_i is computed by OpenSim itself (the same rigid-tendon
    DeGroote muscles, ``getPassiveFiberForceAlongTendon``) and its hip moment is put on the
    right-hand side: the prescribed femur torque of :func:`static_optimization_model` carries
    ``M_hu - M_p - Σ U_i P_i``. The reported MTU force is a_i F_opt,i + P_i. The analysis is
    driven by a states file with our exact coordinate speeds over three periods (no spline
    derivative of the angles, no end effects), and records at the N sample times.

    Parameters
    ----------
    spec : OsimModelSpec
        Rigid tendon (``rigid_tendon=True``); ``spec.stiffness`` / ``engagement_angle`` set the
        EET in the model.
    time, hip_angle, knee_angle, hip_velocity, knee_velocity : array_like (N,)
        Uniform periodic samples [s], [rad], [rad/s] (flexion positive).
    hip_moment : array_like (N,)
        Target hip moment M_hu [N·m] (measured N·m/kg x model mass), flexion positive.
    passive_moment : array_like (N,)
        Passive joint moment M_p [N·m], flexion positive.
    options : StaticOptimizationOptions, optional
        File prefix ``name`` (default "so"), the ``knee_moment`` to balance too (default None:
        knee free) and the optimizer's convergence criterion and iteration limit.

    Returns
    -------
    xarray.Dataset
        (muscle, cycle): ``activation`` [1], ``active_force`` (a F_opt) [N],
        ``passive_force`` [N], ``mtu_force`` [N], ``optimal_force`` (F_opt) [N],
        ``hip_moment_arm`` [m]; (cycle): ``spring_moment`` (OpenSim's ``eet`` generalized force)
        [N·m], ``hip_reserve`` (OpenSim's unreachable hip moment, our ``shortfall``) [N·m],
        ``knee_reserve`` [N·m], ``hip_demand`` [N·m]; attrs ``files`` and the settings.

    Examples
    --------
    >>> import tempfile
    >>> from exotendon.gait import load_gait
    >>> from exotendon.geometry import passive_hip_moment
    >>> g = load_gait()
    >>> spec = OsimModelSpec.example(rigid_tendon=True, stiffness=100.0)
    >>> with tempfile.TemporaryDirectory() as d:   # ~0.5 s
    ...     ds = opensim_static_optimization(
    ...         spec, d, time=g.time, hip_angle=g.hip_angle, knee_angle=g.knee_angle,
    ...         hip_velocity=g.hip_velocity, knee_velocity=g.knee_velocity,
    ...         hip_moment=g.hip_moment * spec.body_mass,
    ...         passive_moment=passive_hip_moment(g.hip_angle, g.knee_angle))
    >>> ds["activation"].dims
    ('muscle', 'cycle')
    >>> round(float(ds["spring_moment"].max()), 1)   # J x 17.5° peak hip extension
    30.6
    >>> bool(abs(ds["hip_reserve"]).max() < 1e-3)    # the hip moment is balanced everywhere
    True
    """
    cycle = (time, hip_angle, knee_angle, hip_velocity, knee_velocity, hip_moment, passive_moment)
    return _static_optimization(spec, directory, cycle, options, None)[0]


def _static_optimization(spec: OsimModelSpec, directory: str | os.PathLike[str], cycle: tuple,
                         options: StaticOptimizationOptions | None,
                         parts: tuple[np.ndarray, np.ndarray] | None) -> tuple[xr.Dataset, tuple]:
    """:func:`opensim_static_optimization` of ``cycle`` (its seven arrays, in its order), and the
    :func:`_motion_parts` it used (``parts``, or computed when None)."""
    osim = import_opensim()
    options = StaticOptimizationOptions() if options is None else options
    if not isinstance(options, StaticOptimizationOptions):
        raise ParameterError(f"options = {options!r:.60}; expected a StaticOptimizationOptions or None")
    name, knee_moment = options.name, options.knee_moment
    directory = Path(directory)
    if not directory.is_dir():
        raise ExotendonError(f"directory {directory} does not exist; expected a directory")
    c = _cycle_arrays(*cycle)
    t, n = c["time"], c["time"].shape[0]
    if not spec.rigid_tendon:
        raise ParameterError(
            "opensim_static_optimization: spec.rigid_tendon is False; expected a rigid-tendon "
            "spec (OpenSim's StaticOptimization is the rigid-tendon problem, docs/opensim.md)")
    passive, inertial = _motion_parts(spec, c) if parts is None else parts
    arms = spec.moment_arms(c["hip_angle"], c["knee_angle"])
    hip_arm, knee_arm = arms[:, 0, :], arms[:, 1, :]
    demand = c["hip_moment"] - c["passive_moment"] - np.sum(hip_arm * passive, axis=0)
    # The small segment inertia still takes a generalized force along the motion (``inertial``),
    # M(q) qdd + C(q, qd) (OpenSim's InverseDynamicsSolver with all forces off). The
    # prescribed torque supplies it, so that what is left for muscles and spring is exactly
    # the measured balance: tau_muscles + M_J = demand. (It is < 0.5 % of the hip moment.)
    knee_demand = None
    if knee_moment is not None:
        knee_target = np.broadcast_to(np.asarray(knee_moment, dtype=float), (n,))
        if not np.all(np.isfinite(knee_target)):
            raise ParameterError("knee_moment has non-finite values; expected N·m")
        knee_demand = knee_target - np.sum(knee_arm * passive, axis=0) - inertial[1]
    model = static_optimization_model(spec, t, demand - inertial[0], knee_demand)
    names = list(spec.names)
    model_path = directory / f"{name}.osim"
    states_path = directory / f"{name}_states.sto"
    setup_path = directory / f"{name}_setup.xml"
    results = directory / f"{name}_results"
    results.mkdir(exist_ok=True)
    print_model(model, model_path)
    _write_states(osim, states_path, t, c["hip_angle"], c["knee_angle"], c["hip_velocity"],
                  c["knee_velocity"], names)
    tool = osim.AnalyzeTool()
    tool.setName(name)
    tool.setModelFilename(str(model_path))
    tool.setStatesFileName(str(states_path))
    tool.setLowpassCutoffFrequency(-1)
    tool.setInitialTime(float(t[0]))
    tool.setFinalTime(float(t[-1]))
    tool.setResultsDir(str(results))
    so = osim.StaticOptimization()
    so.setUseModelForceSet(True)
    so.setUseMusclePhysiology(True)
    so.setActivationExponent(2.0)
    so.setConvergenceCriterion(float(options.convergence_criterion))
    so.setMaxIterations(int(options.max_iterations))
    tool.getAnalysisSet().cloneAndAppend(so)
    tool.printToXML(str(setup_path))
    # The tool built from its own XML loads the model file itself (the reliable way, 4.6).
    # OpenSim's own word on each time step: it logs "The optimizer could not find a solution
    # at time = t" where IPOPT failed; that record is kept per sample (``optimizer_failed``).
    # (the warnings are needed for that record: a quieter log level is raised to "warn" for the run)
    sink = osim.StringLogSink()
    osim.Logger.addSink(sink)
    level = osim.Logger.getLevelString()
    if level.lower() in ("error", "critical", "off"):
        osim.Logger.setLevelString("warn")
    try:
        if not osim.AnalyzeTool(str(setup_path)).run():
            raise ExotendonError(f"OpenSim AnalyzeTool {setup_path} failed")
    finally:
        osim.Logger.setLevelString(level)
        osim.Logger.removeSink(sink)
    failed_times = [float(x) for x in _FAILED_AT.findall(sink.getString())]
    optimizer_failed = np.zeros(n, dtype=bool)
    for time_s in failed_times:  # a handful of log lines, not a loop over samples
        optimizer_failed[int(np.argmin(np.abs(t - time_s)))] = True
    act_path = results / f"{name}_StaticOptimization_activation.sto"
    force_path = results / f"{name}_StaticOptimization_force.sto"
    reserves = [f"reserve_{HIP_COORDINATE}", f"reserve_{KNEE_COORDINATE}"]
    t_a, act = _read_sto(osim, act_path, names)
    t_f, force = _read_sto(osim, force_path, [*names, SPRING_NAME, *reserves])
    if t_a.shape != (n,) or np.max(np.abs(t_a - t)) > 1e-9 or np.max(np.abs(t_f - t)) > 1e-9:
        raise ExotendonError(f"{act_path}: OpenSim recorded {t_a.shape[0]} times; expected the "
                             f"{n} sample times")
    m = len(names)
    active = force[:m]
    # F_opt = (a F_opt) / a from the result files, whose values are rounded to 1e-8
    # absolute: meaningful (relative error < 1e-6) only where a is not small.
    with np.errstate(invalid="ignore", divide="ignore"):
        optimal = np.where(act[:m] > 0.02, active / act[:m], np.nan)
    mus = ("muscle", "cycle")
    data = {
        "activation": (mus, act, {"units": "1", "long_name": "activation"}),
        "active_force": (mus, active, {"units": "N", "long_name": "a F_opt (OpenSim)"}),
        "passive_force": (mus, passive, {"units": "N",
                                         "long_name": "passive fiber force along tendon"}),
        "mtu_force": (mus, active + passive, {"units": "N", "long_name": "MTU force"}),
        "optimal_force": (mus, optimal, {
            "units": "N", "long_name": "F_max f_L f_V cos(alpha), NaN where a <= 0.02"}),
        "hip_moment_arm": (mus, hip_arm, {"units": "m", "long_name": "hip moment arm"}),
        "knee_moment_arm": (mus, knee_arm, {"units": "m", "long_name": "knee moment arm"}),
        "spring_moment": ("cycle", force[m], {"units": "N·m", "long_name": "EET moment"}),
        "hip_reserve": ("cycle", force[m + 1], {"units": "N·m",
                                                "long_name": "unreachable hip moment"}),
        "knee_reserve": ("cycle", force[m + 2], {"units": "N·m", "long_name": "knee reserve"}),
        "hip_demand": ("cycle", demand, {"units": "N·m",
                                         "long_name": "M_hu - M_p - sum U P (prescribed)"}),
        "optimizer_failed": ("cycle", optimizer_failed, {
            "units": "1", "long_name": "OpenSim logged that its optimizer found no solution here"}),
    }
    ds = xr.Dataset(
        data, coords={"muscle": names, "time": ("cycle", t)},
        attrs={"source": "OpenSim " + str(osim.GetVersion()) + " StaticOptimization",
               "activation_exponent": 2.0, "use_muscle_physiology": 1,
               "stiffness": float(spec.stiffness), "engagement_angle": float(spec.engagement_angle),
               "knee_balance": int(knee_moment is not None),
               "files": str(StaticOptimizationRun(model_path, setup_path, states_path, act_path,
                                                  force_path))})
    return ds, (passive, inertial)


def opensim_stiffness_sweep(calibration: Any, stiffness: Sequence[float], *,
                            engagement_angle: float = 0.0, knee_balance: bool = False,
                            directory: str | os.PathLike[str],
                            max_iterations: int = SO_MAX_ITERATIONS) -> xr.Dataset:
    """OpenSim's static-optimization answer for an EET stiffness sweep of a calibration.

    For each J, :func:`opensim_static_optimization` on the rigid-tendon export of
    ``calibration`` (``spec_from_calibration`` with ``rigid_tendon=True``), on its own gait
    cycle: target hip moment = measured N·m/kg x ``settings.model_mass``, passive hip moment
    = ``geometry.passive_hip_moment`` with the calibration's law, coordinate speeds =
    ``gait.hip_velocity`` / ``knee_velocity``. This is the problem the sweep's
    ``redistribution="static_optimization"`` solves with a rigid tendon; only the optimizer
    and the muscle model code are OpenSim's.

    Parameters
    ----------
    calibration : exotendon.calibration.Calibration
    stiffness : sequence of float
        EET stiffnesses J [N·m/rad].
    engagement_angle : float
        theta_e [rad].
    knee_balance : bool
        Also balance the measured knee moment (N·m/kg x model mass), as the sweep's
        ``knee_balance=True``.
    directory : path-like
        Existing directory for OpenSim's files (one sub-prefix per J).
    max_iterations : int
        IPOPT iteration limit per time (:class:`StaticOptimizationOptions`), >= 1; default
        :data:`SO_MAX_ITERATIONS`.

    Returns
    -------
    xarray.Dataset
        Dims (stiffness, muscle, cycle): the variables of :func:`opensim_static_optimization`
        stacked over ``stiffness`` (N·m/rad), plus ``wall_time`` (stiffness) [s].

    Examples
    --------
    >>> import tempfile
    >>> from exotendon.calibration import CalibrationSettings, calibrate
    >>> from exotendon.gait import load_gait
    >>> cal = calibrate(load_gait(), CalibrationSettings(variant="paper", maxiter=5))   # a short run
    >>> with tempfile.TemporaryDirectory() as d:   # ~0.6 s per stiffness
    ...     # the short run's muscles cannot balance ~20 samples, where IPOPT fails at any limit
    ...     ds = opensim_stiffness_sweep(cal, [100.0], directory=d, max_iterations=50)
    >>> ds["activation"].dims
    ('stiffness', 'muscle', 'cycle')
    >>> ds["spring_moment"].max("cycle").round(1).values.tolist()   # as the sweep's M_J
    [30.6]
    """
    from ..geometry import passive_hip_moment  # noqa: PLC0415  (imported on use)

    gait = getattr(calibration, "gait", None)
    settings = getattr(calibration, "settings", None)
    if gait is None or settings is None:
        raise ExotendonError(f"opensim_stiffness_sweep needs a Calibration; got "
                             f"{type(calibration).__name__}")
    spec = dataclasses.replace(spec_from_calibration(calibration), rigid_tendon=True)
    hip, knee = np.asarray(gait.hip_angle, float), np.asarray(gait.knee_angle, float)
    passive = passive_hip_moment(hip, knee, calibration.geometry.passive_moment_law)
    target = np.asarray(gait.hip_moment, float) * float(settings.model_mass)
    knee_target = None
    if knee_balance:
        if getattr(gait, "knee_moment", None) is None:
            raise ParameterError("knee_balance=True but the calibration's gait has no "
                                 "knee_moment; expected a gait with one")
        knee_target = np.asarray(gait.knee_moment, float) * float(settings.model_mass)
    runs, times, parts = [], [], None
    values = [float(k) for k in np.atleast_1d(np.asarray(stiffness, dtype=float))]
    cycle = (gait.time, hip, knee, gait.hip_velocity, gait.knee_velocity, target, passive)
    for k_index, k in enumerate(values):
        start = time_module.perf_counter()
        options = StaticOptimizationOptions(name=f"so_{k_index}", knee_moment=knee_target,
                                            max_iterations=max_iterations)
        # the passive fiber forces and the inertial forces do not involve the EET: those of the
        # first J serve every J (the same bits as computing them again)
        run, parts = _static_optimization(
            dataclasses.replace(spec, stiffness=k, engagement_angle=float(engagement_angle)),
            directory, cycle, options, parts)
        runs.append(run)
        times.append(time_module.perf_counter() - start)
    out = xr.concat(runs, dim="stiffness", coords="minimal", combine_attrs="drop")
    out = out.assign_coords(stiffness=("stiffness", values, {"units": "N·m/rad"}))
    out["wall_time"] = ("stiffness", np.array(times), {"units": "s"})
    out["passive_moment"] = ("cycle", passive, {"units": "N·m"})
    out["target_hip_moment"] = ("cycle", target, {"units": "N·m"})
    out.attrs = {"source": runs[0].attrs["source"], "tendon": "rigid",
                 "knee_balance": int(knee_balance),
                 "engagement_angle": float(engagement_angle),
                 "model_mass": float(settings.model_mass)}
    return out
