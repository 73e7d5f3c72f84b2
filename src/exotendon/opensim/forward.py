"""A forward simulation of the exported, assisted model in OpenSim (issue 14; docs/opensim.md).

:func:`forward_simulation` integrates the model of :func:`~exotendon.opensim.build_model` (the
calibrated muscles, the EET at stiffness J, gravity, Winter 2009 segment inertia) over one gait
cycle with OpenSim 4.6's ``Manager``:

* **muscles**: driven by exotendon's activations at that J (the sweep's, clipped to
  [:data:`MIN_ACTIVATION`, 1]),
  as controls of a ``PrescribedController`` with ``ignore_activation_dynamics`` (activation =
  control); their tendon-force state starts at exotendon's tendon force and is integrated
  (compliant tendon), so OpenSim computes the forces itself;
* **prescribed actuation** (feed-forward, ``PrescribedForce`` torques on femur and tibia whose
  generalized forces are (τ_hip, τ_knee)): what the four muscles and the spring of exotendon's
  solution do not supply of what the measured motion needs in this model,
  τ_ff = τ_ID(q, q̇, q̈) − (Σ_i U_i F_i + M_J), with τ_ID OpenSim's inverse dynamics of the bare
  model (inertia and gravity) along the measured motion. At the hip it is split into
  ``external`` = τ_ID − M_target (the rest of the body and the ground, which a two-segment model
  lacks; M_target is the hip moment the sweep balances) and ``residual`` = M_target − Σ U F − M_J
  (what the model leaves unmet: shortfall, the passive joint moment, which the export lacks); at
  the knee all of it is "not supplied by the four muscles" (vasti, gastrocnemii, ground);
* **feedback** (``CoordinateActuator`` per coordinate, zero-order hold at ``substeps`` per sample):
  a PD law τ_fb = I ω² (q_ref − q) + 2 ζ I ω (q̇_ref − q̇) on the measured angles (I the diagonal of
  the mass matrix): it only corrects the drift of the integration. Its effort, and how it
  compares with the hip moment, say how well the muscles and spring reproduce the motion.

:func:`verify` runs it at J = 0 and the optimum J* (or given stiffnesses) and returns one Dataset.
OpenSim is imported only when a function here runs (a Python loop over integration intervals).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from .._fields import check_fields, choice, integer, quantity
from ..errors import ParameterError
from ..numerics import periodic_derivative
from .export import build_model, spec_from_calibration
from .model import HIP_COORDINATE, KNEE_COORDINATE, OsimModelSpec, import_opensim
from .so_model import piecewise_function

__all__ = ["ForwardOptions", "forward_simulation", "verify", "verification_calibration", "verification_summary",
           "HIP_ANGLE_RMS_BOUND", "FORCE_BOUND_PERCENT", "MIN_ACTIVATION"]

#: Acceptance bounds of issue 14: hip angle within 2° RMS over the cycle, forces within 5 % of peak.
HIP_ANGLE_RMS_BOUND = math.radians(2.0)
FORCE_BOUND_PERCENT = 5.0
#: Lower bound of the activations given to OpenSim. The DeGroote muscle's explicit tendon
#: dynamics get the fibre velocity by inverting f_V = (F_T/cos α − F_PE) / (a f_L F_max), which
#: is singular at a = 0 (the integrator stalls where the seed rule switches a muscle off). Not a
#: literature value: a numerical floor; it adds at most 1e-3 F_max f_L f_V of active force
#: (0.01 gave rectus femoris force errors of 10 % of its small peak at J*).
MIN_ACTIVATION = 1e-3
#: :attr:`ForwardOptions.integrator` → the name of OpenSim's ``Manager.IntegratorMethod``.
INTEGRATORS = {"cpodes": "CPodes", "runge_kutta_merson": "RungeKuttaMerson"}


@dataclass(frozen=True)
class ForwardOptions:
    """Knobs of :func:`forward_simulation` (frozen; SI units).

    Parameters
    ----------
    natural_frequency : float
        ω of the feedback PD law [rad/s] (gains I ω², 2 ζ I ω per coordinate). Not a literature
        value: a numerical choice, slow next to the muscle and tendon dynamics, fast next to the
        drift it corrects.
    damping_ratio : float
        ζ [1].
    substeps : int
        Integration intervals per sample of the cycle (the feedback is held over each).
    integrator : str
        OpenSim ``Manager`` method: ``"cpodes"`` (default; implicit, variable-order BDF, Simbody's
        CPodes) or ``"runge_kutta_merson"`` (explicit; the Manager's default). The muscles'
        tendon-force dynamics are stiff where an activation sits at :data:`MIN_ACTIVATION`
        (f_V is inverted through a f_L): the explicit method is held there to steps of ~2 µs by
        its stability, not its accuracy (37 000 steps per cycle on the default cycle, 7 CPU-s;
        CPodes at accuracy 1e-8: 7 100 steps, 0.9 CPU-s; docs/opensim.md).
    accuracy : float
        Integrator accuracy of OpenSim's Manager.

    Examples
    --------
    >>> ForwardOptions().natural_frequency
    20.0
    """

    natural_frequency: float = quantity("rad/s", 1.0, 200.0, "feedback natural frequency", default=20.0)
    damping_ratio: float = quantity("1", 0.1, 5.0, "feedback damping ratio", default=1.0)
    substeps: int = integer(1, 20, "integration intervals per sample", default=2)
    integrator: str = choice(tuple(INTEGRATORS), "cpodes", "OpenSim Manager integration method")
    accuracy: float = quantity("1", 1e-10, 1e-2, "integrator accuracy", default=1e-8)

    def __post_init__(self) -> None:
        check_fields(self)


def _coordinates(model: Any) -> tuple[Any, Any]:
    cs = model.getCoordinateSet()
    return cs.get(HIP_COORDINATE), cs.get(KNEE_COORDINATE)


def _set_motion(model: Any, state: Any, q: tuple[float, float], u: tuple[float, float]) -> None:
    hip, knee = _coordinates(model)
    hip.setValue(state, float(q[0]), False)
    knee.setValue(state, float(q[1]), True)
    hip.setSpeedValue(state, float(u[0]))
    knee.setSpeedValue(state, float(u[1]))


def _inverse_dynamics(spec: OsimModelSpec, q: np.ndarray, u: np.ndarray, udot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(τ (2, N) [N·m] the bare model needs along the motion, diagonal inertia (2,) [kg·m²])."""
    osim = import_opensim()
    model = build_model(spec)
    forces = model.updForceSet()
    for i in range(forces.getSize()):
        forces.get(i).set_appliesForce(False)
    state = model.initSystem()
    hip, _ = _coordinates(model)
    hip.setSpeedValue(state, 1.0)
    h = int(np.argmax(np.abs(state.getU().to_numpy())))  # hip's slot in u
    solver = osim.InverseDynamicsSolver(model)
    acc = osim.Vector(2, 0.0)
    tau = np.empty((2, q.shape[1]))
    inertia = np.zeros(2)
    for n in range(q.shape[1]):  # OpenSim evaluates one State at a time
        _set_motion(model, state, q[:, n], u[:, n])
        model.realizeVelocity(state)
        acc.set(h, float(udot[0, n]))
        acc.set(1 - h, float(udot[1, n]))
        out = solver.solve(state, acc)
        tau[:, n] = out.get(h), out.get(1 - h)
    _set_motion(model, state, q.mean(axis=1), (0.0, 0.0))
    model.realizeVelocity(state)
    base = solver.solve(state, osim.Vector(2, 0.0))
    for j, slot in enumerate((h, 1 - h)):
        unit = osim.Vector(2, 0.0)
        unit.set(slot, 1.0)
        inertia[j] = solver.solve(state, unit).get(slot) - base.get(slot)
    return tau, inertia


def _forward_model(spec: OsimModelSpec, time: np.ndarray, activation: np.ndarray, feedforward: np.ndarray) -> Any:
    osim = import_opensim()
    model = build_model(spec)
    bodies = model.updBodySet()
    # a torque T z on the femur is the generalized force (T, 0) on (hip, knee), on the tibia (T, −T)
    tibia = -feedforward[1]
    femur = feedforward[0] - tibia
    for name, body, torque in (("feedforward_femur", "femur", femur), ("feedforward_tibia", "tibia", tibia)):
        pf = osim.PrescribedForce(name, bodies.get(body))
        pf.setTorqueFunctions(osim.Constant(0.0), osim.Constant(0.0), piecewise_function(osim, time, torque))
        pf.set_forceIsGlobal(True)
        model.addForce(pf)
    controller = osim.PrescribedController()
    controller.setName("exotendon_activations")
    muscles = model.updMuscles()
    for i in range(muscles.getSize()):
        m = osim.DeGrooteFregly2016Muscle.safeDownCast(muscles.get(i))
        m.set_ignore_activation_dynamics(True)
        controller.addActuator(m)
        controller.prescribeControlForActuator(m.getName(), piecewise_function(osim, time, activation[i]))
    model.addController(controller)
    for coordinate in (HIP_COORDINATE, KNEE_COORDINATE):
        actuator = osim.CoordinateActuator(coordinate)
        actuator.setName(f"feedback_{coordinate}")
        actuator.setOptimalForce(1.0)
        actuator.setMinControl(-math.inf)
        actuator.setMaxControl(math.inf)
        model.addForce(actuator)
    model.finalizeConnections()
    return model


def forward_simulation(calibration: Any, sweep: xr.Dataset, stiffness: float = 0.0,
                       options: ForwardOptions | None = None) -> xr.Dataset:
    """One gait cycle of the exported model at EET stiffness J, driven by exotendon's activations.

    Parameters
    ----------
    calibration : Calibration
        The calibrated model (its muscles, geometry and gait); best with
        ``curves="degroote2016"``, the curves of the exported muscles.
    sweep : xarray.Dataset
        ``exotendon.stiffness_sweep.sweep(calibration, ...)`` with ``stiffness`` on its grid.
    stiffness : float
        J [N·m/rad].
    options : ForwardOptions, optional

    Returns
    -------
    xarray.Dataset
        (cycle): ``hip_angle``, ``knee_angle`` (forward run) and ``measured_hip_angle``,
        ``measured_knee_angle`` [rad]; ``hip_feedback_moment``, ``knee_feedback_moment``,
        ``hip_external_moment``, ``hip_residual_moment``, ``knee_feedforward_moment``,
        ``hip_target_moment``, ``hip_muscle_moment`` (OpenSim's muscles at the run's state),
        ``spring_moment`` [N·m]; (muscle, cycle): ``mtu_force`` (OpenSim) and
        ``exotendon_mtu_force`` [N]; scalars ``hip_angle_rms_error``, ``knee_angle_rms_error``
        [rad], ``force_error_percent`` (muscle; ``force_error_percent_in_bounds`` over the samples
        where exotendon's activation is in [0, 1], ``activation_above_one`` the samples where it is
        not: the run's activation is 1 there) and the RMS shares of the hip target moment
        ``hip_feedback_share``, ``hip_residual_share``, ``hip_external_share`` [1].
    """
    osim = import_opensim()
    opts = ForwardOptions() if options is None else options
    grid = np.asarray(sweep["stiffness"].values, dtype=float)
    k = np.flatnonzero(np.isclose(grid, float(stiffness), rtol=0.0, atol=1e-9))
    if k.size == 0:
        raise ParameterError(f"stiffness {stiffness:g} N·m/rad is not on the sweep's grid {grid.tolist()}")
    row = sweep.isel(stiffness=int(k[0]))
    spec = dataclasses.replace(spec_from_calibration(calibration), stiffness=float(stiffness),
                               engagement_angle=float(sweep.attrs.get("engagement_angle", 0.0)))
    gait = calibration.gait
    period = float(sweep.attrs.get("stride_time", gait.stride_time))
    time = np.asarray(sweep["time"].values, dtype=float)
    q = np.stack([np.asarray(gait.hip_angle, dtype=float), np.asarray(gait.knee_angle, dtype=float)])
    u = periodic_derivative(q, period)
    udot = periodic_derivative(u, period)
    force = np.asarray(row["mtu_force"].values, dtype=float)
    arms = spec.moment_arms(q[0], q[1])  # (M, 2, N)
    spring = np.asarray(row["assistance_moment"].values, dtype=float)
    supplied = np.stack([(arms[:, 0] * force).sum(0) + spring, (arms[:, 1] * force).sum(0)])
    target = np.asarray(row["biological_moment"].values, dtype=float) + spring
    tau_id, inertia = _inverse_dynamics(spec, q, u, udot)
    feedforward = tau_id - supplied
    activation = np.clip(np.asarray(row["activation"].values, dtype=float), MIN_ACTIVATION, 1.0)
    model = _forward_model(spec, time, activation, feedforward)
    state = model.initSystem()
    _set_motion(model, state, q[:, 0], u[:, 0])
    muscles = [osim.DeGrooteFregly2016Muscle.safeDownCast(model.getMuscles().get(i)) for i in range(len(spec.names))]
    if not spec.rigid_tendon:
        for i, m in enumerate(muscles):
            m.setStateVariableValue(state, "normalized_tendon_force", float(force[i, 0] / spec.max_isometric_force[i]))
    forces = model.getForceSet()
    feedback = [osim.CoordinateActuator.safeDownCast(forces.get(f"feedback_{c}")) for c in (HIP_COORDINATE, KNEE_COORDINATE)]
    for actuator in feedback:
        actuator.overrideActuation(state, True)
        actuator.setOverrideActuation(state, 0.0)
    kp = inertia * opts.natural_frequency ** 2
    kd = 2.0 * opts.damping_ratio * inertia * opts.natural_frequency
    hip, knee = _coordinates(model)
    method = getattr(osim.Manager, f"IntegratorMethod_{INTEGRATORS[opts.integrator]}")
    n, sub = time.shape[0], int(opts.substeps)
    dt = (time[1] - time[0]) / sub
    out_q, out_f, out_fb = np.empty((2, n)), np.empty((len(muscles), n)), np.empty((2, n))
    t_fine = time[0] + dt * np.arange(n * sub)
    q_ref = np.stack([np.interp(t_fine, time, q[j], period=period) for j in range(2)])
    u_ref = np.stack([np.interp(t_fine, time, u[j], period=period) for j in range(2)])
    for step in range(n * sub):  # one integration interval at a time: the feedback is held over it
        model.realizeVelocity(state)
        now = np.array([hip.getValue(state), knee.getValue(state)])
        speed = np.array([hip.getSpeedValue(state), knee.getSpeedValue(state)])
        tau_fb = kp * (q_ref[:, step] - now) + kd * (u_ref[:, step] - speed)
        for j, actuator in enumerate(feedback):
            actuator.setOverrideActuation(state, float(tau_fb[j]))
        if step % sub == 0:
            model.realizeDynamics(state)
            i = step // sub
            out_q[:, i], out_fb[:, i] = now, tau_fb
            out_f[:, i] = [m.getTendonForce(state) for m in muscles]
        manager = osim.Manager(model)
        manager.setIntegratorMethod(method)
        manager.setIntegratorAccuracy(float(opts.accuracy))
        state.setTime(float(t_fine[step]))
        manager.initialize(state)
        state = osim.State(manager.integrate(float(t_fine[step] + dt)))
    arms_run = spec.moment_arms(out_q[0], out_q[1])
    muscle_hip = (arms_run[:, 0] * out_f).sum(0)
    spring_run = float(stiffness) * np.maximum(spec.engagement_angle - out_q[0], 0.0)
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))  # noqa: E731
    peak = np.max(np.abs(force), axis=1)
    force_error = 100.0 * np.max(np.abs(out_f - force), axis=1) / np.where(peak > 0, peak, np.nan)
    raw = np.asarray(row["activation"].values, dtype=float)
    inside = (raw >= 0.0) & (raw <= 1.0)  # where OpenSim's muscle can take exotendon's activation
    force_error_inside = 100.0 * np.max(np.where(inside, np.abs(out_f - force), 0.0), axis=1) / np.where(peak > 0, peak, np.nan)
    target_rms = rms(target)
    c, mc = ("cycle",), ("muscle", "cycle")
    return xr.Dataset(
        {
            "hip_angle": (c, out_q[0], {"units": "rad", "long_name": "hip angle, forward run (flexion +)"}),
            "knee_angle": (c, out_q[1], {"units": "rad", "long_name": "knee angle, forward run (flexion +)"}),
            "measured_hip_angle": (c, q[0], {"units": "rad"}),
            "measured_knee_angle": (c, q[1], {"units": "rad"}),
            "hip_feedback_moment": (c, out_fb[0], {"units": "N·m", "long_name": "PD feedback at the hip"}),
            "knee_feedback_moment": (c, out_fb[1], {"units": "N·m", "long_name": "PD feedback at the knee"}),
            "hip_external_moment": (c, tau_id[0] - target, {"units": "N·m", "long_name":
                                    "prescribed: inverse dynamics of the leg model − the hip moment the sweep balances"}),
            "hip_residual_moment": (c, target - supplied[0], {"units": "N·m", "long_name":
                                    "prescribed: hip moment the sweep balances − exotendon's muscles and spring"}),
            "knee_feedforward_moment": (c, feedforward[1], {"units": "N·m", "long_name":
                                        "prescribed: knee moment the four muscles do not supply"}),
            "hip_target_moment": (c, target, {"units": "N·m", "long_name": "hip moment the sweep balances (muscles + EET)"}),
            "hip_muscle_moment": (c, muscle_hip, {"units": "N·m", "long_name": "OpenSim's muscles' hip moment, forward run"}),
            "spring_moment": (c, spring_run, {"units": "N·m", "long_name": "EET moment, forward run"}),
            "mtu_force": (mc, out_f, {"units": "N", "long_name": "OpenSim tendon force, forward run"}),
            "exotendon_mtu_force": (mc, force, {"units": "N", "long_name": "exotendon's MTU force (sweep)"}),
            "hip_angle_rms_error": ((), rms(out_q[0] - q[0]), {"units": "rad"}),
            "knee_angle_rms_error": ((), rms(out_q[1] - q[1]), {"units": "rad"}),
            "force_error_percent": ("muscle", force_error, {"units": "%", "long_name":
                                    "max |F_OpenSim − F_exotendon| over the cycle, % of exotendon's peak"}),
            "force_error_percent_in_bounds": ("muscle", force_error_inside, {"units": "%", "long_name":
                                              "the same over the samples where exotendon's activation is in [0, 1]"}),
            "activation_above_one": ("muscle", np.count_nonzero(raw > 1.0, axis=1), {"units": "1", "long_name":
                                     "samples where exotendon's activation exceeds 1 (the run uses 1 there)"}),
            "hip_feedback_share": ((), rms(out_fb[0]) / target_rms, {"units": "1", "long_name":
                                   "RMS feedback / RMS hip target moment"}),
            "hip_residual_share": ((), rms(target - supplied[0]) / target_rms, {"units": "1"}),
            "hip_external_share": ((), rms(tau_id[0] - target) / target_rms, {"units": "1"}),
        },
        coords={"muscle": list(spec.names), "cycle": sweep["cycle"], "time": ("cycle", time)},
        attrs={"stiffness": float(stiffness), "feedback_gains": str({"kp": kp.tolist(), "kd": kd.tolist()}),
               "curves_exported": "degroote2016", "curves_calibrated": str(sweep.attrs.get("curves", "")),
               "natural_frequency": opts.natural_frequency, "damping_ratio": opts.damping_ratio,
               "integrator": opts.integrator, "integrator_accuracy": opts.accuracy},
    )


def verify(calibration: Any, stiffness: Sequence[float] | None = None, *, sweep_settings: Any = None,
           spring: Any = None, options: ForwardOptions | None = None) -> xr.Dataset:
    """:func:`forward_simulation` at J = 0 and at the optimum J* (or at ``stiffness``).

    Parameters
    ----------
    calibration : Calibration
    stiffness : sequence of float, optional
        [N·m/rad]; default (0, J*) with J* the continuous optimum of ``sweep(calibration,
        sweep_settings)``.
    sweep_settings : SweepSettings, optional
        Redistribution etc. of the sweep whose activations drive the run.
    spring : Spring, optional
        Linear springs only (the export's expression).
    options : ForwardOptions, optional

    Returns
    -------
    xarray.Dataset
        The variables of :func:`forward_simulation` along a new dimension ``stiffness``; attrs
        ``optimal_stiffness`` when J* was computed.
    """
    from ..stiffness_sweep import sweep as run_sweep

    attrs: dict[str, Any] = {}
    if stiffness is None:
        full = run_sweep(calibration, sweep_settings, spring=spring)
        j_star = float(full["optimal_stiffness"])
        attrs["optimal_stiffness"] = j_star
        stiffness = (0.0, j_star)
    grid = np.unique(np.asarray(stiffness, dtype=float))
    if grid.size == 0 or np.any(~np.isfinite(grid)) or np.any(grid < 0):
        raise ParameterError(f"stiffness = {list(stiffness)}; expected finite values >= 0 N·m/rad")
    ds = run_sweep(calibration, sweep_settings, stiffness=grid, spring=spring)
    runs = [forward_simulation(calibration, ds, float(j), options) for j in grid]
    out = xr.concat(runs, dim=xr.DataArray(grid, dims="stiffness", attrs={"units": "N·m/rad"}), combine_attrs="drop_conflicts")
    out.attrs.update(attrs)
    out.attrs.pop("stiffness", None)
    return out


def verification_calibration(gait: Any, settings: Any = None) -> Any:
    """The calibration a forward check runs on: ``calibrate(gait, settings.calibration,
    model=settings.model)`` with the OpenSim muscle curves (``curves="degroote2016"``), so the
    exported muscles are exotendon's muscles (a ``luo2022`` calibration's export differs in its
    curves, docs/opensim.md). ``settings``: a :class:`exotendon.config.StudySettings` (default:
    the defaults).
    """
    from ..calibration import calibrate
    from ..config import StudySettings

    settings = StudySettings() if settings is None else settings
    model = dataclasses.replace(settings.model, curves="degroote2016")
    return calibrate(gait, settings.calibration, model=model)


def verification_summary(ds: xr.Dataset) -> dict[str, Any]:
    """JSON-ready numbers of :func:`verify`: per stiffness the hip/knee angle RMS error [deg], the
    force error per muscle [% of peak], the RMS shares of the hip moment (feedback, residual,
    external) and whether the issue-14 bounds hold.

    Examples
    --------
    >>> import xarray as xr
    >>> ds = xr.Dataset({"hip_angle_rms_error": ("stiffness", [0.001]), "knee_angle_rms_error": ("stiffness", [0.002]),
    ...                  "force_error_percent": (("stiffness", "muscle"), [[1.0, 2.0]]),
    ...                  "hip_feedback_share": ("stiffness", [0.02]), "hip_residual_share": ("stiffness", [0.1]),
    ...                  "hip_external_share": ("stiffness", [0.7])}, coords={"stiffness": [0.0], "muscle": ["a", "b"]})
    >>> verification_summary(ds)["runs"][0]["within_bounds"]
    True
    """
    runs = []
    for k, j in enumerate(np.asarray(ds["stiffness"].values, dtype=float)):
        r = ds.isel(stiffness=k)
        force = {str(m): float(r["force_error_percent"].sel(muscle=m)) for m in ds["muscle"].values}
        hip = float(r["hip_angle_rms_error"])
        runs.append({
            "stiffness_nm_per_rad": float(j),
            "hip_angle_rms_error_deg": math.degrees(hip),
            "knee_angle_rms_error_deg": math.degrees(float(r["knee_angle_rms_error"])),
            "force_error_percent_of_peak": force,
            "force_error_percent_of_peak_where_activation_in_bounds": {
                str(m): float(r["force_error_percent_in_bounds"].sel(muscle=m)) for m in ds["muscle"].values}
            if "force_error_percent_in_bounds" in r else None,
            "samples_with_activation_above_one": {
                str(m): int(r["activation_above_one"].sel(muscle=m)) for m in ds["muscle"].values}
            if "activation_above_one" in r else None,
            "hip_feedback_share": float(r["hip_feedback_share"]),
            "hip_residual_share": float(r["hip_residual_share"]),
            "hip_external_share": float(r["hip_external_share"]),
            "within_bounds": bool(hip <= HIP_ANGLE_RMS_BOUND and max(force.values()) <= FORCE_BOUND_PERCENT),
        })
    return {"bounds": {"hip_angle_rms_deg": math.degrees(HIP_ANGLE_RMS_BOUND), "force_percent_of_peak": FORCE_BOUND_PERCENT},
            "optimal_stiffness_nm_per_rad": ds.attrs.get("optimal_stiffness"), "runs": runs}
