"""The exported model set up so that OpenSim's StaticOptimization poses *our* hip-balance problem.

See :func:`static_optimization_model` and docs/opensim.md. OpenSim is imported only when a
function here runs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ParameterError
from .evaluate import checked_samples
from .export import build_model
from .model import (
    HIP_COORDINATE,
    KNEE_COORDINATE,
    OsimModelSpec,
    import_opensim,
)

__all__ = [
    "static_optimization_model",
    "periodic_times",
    "SO_SEGMENT_MASS",
    "SO_SEGMENT_INERTIA",
    "KNEE_RESERVE_OPTIMAL_FORCE",
    "HIP_RESERVE_OPTIMAL_FORCE",
    "SO_CONVERGENCE_CRITERION",
    "SO_MAX_ITERATIONS",
    "HIP_DEMAND_NAME",
    "KNEE_DEMAND_NAME",
]

#: Static-optimization model (see :func:`static_optimization_model`): segment mass and
#: inertia small enough that the inertial generalized forces of the prescribed motion are
#: negligible (< 1e-4 N·m on the default cycle) next to the hip moment (~40 N·m), yet large
#: enough to keep the mass matrix well conditioned. Not a literature value: a numerical choice.
SO_SEGMENT_MASS = 1e-3  # kg
SO_SEGMENT_INERTIA = 1e-3  # kg·m^2
#: Optimal force of the knee reserve [N·m per unit control]: so large that its share of the
#: cost, (tau_knee / 1e6)^2 ~ 1e-9, is nil; the knee is then free, as in our hip-only balance.
KNEE_RESERVE_OPTIMAL_FORCE = 1e5
#: Optimal force of the hip "shortfall" actuator [N·m per unit control]. It is so weak that
#: it takes a share of only ~(0.1 / (r F_opt))^2 < 1e-6 of the hip moment where the muscles
#: can balance it, and exactly the unreachable remainder where they cannot: OpenSim's analogue
#: of the ``shortfall`` of :func:`exotendon.redistribution.static_optimization`.
HIP_RESERVE_OPTIMAL_FORCE = 0.1
#: IPOPT convergence criterion given to OpenSim's StaticOptimization (its default is 1e-4).
SO_CONVERGENCE_CRITERION = 1e-8
SO_MAX_ITERATIONS = 200
#: Name of the prescribed femur torque that carries the measured hip moment.
HIP_DEMAND_NAME = "hip_demand"
#: Name of the prescribed tibia torque that carries the measured knee moment (knee balance).
KNEE_DEMAND_NAME = "knee_demand"


def periodic_times(t: np.ndarray) -> tuple[np.ndarray, float]:
    """Three periods of the uniform periodic grid ``t`` [s] (one before, one after) and the period [s].

    Examples
    --------
    >>> import numpy as np
    >>> tt, period = periodic_times(np.array([0.0, 0.5]))
    >>> tt.tolist(), period
    ([-1.0, -0.5, 0.0, 0.5, 1.0, 1.5], 1.0)
    """
    period = float(t[-1] - t[0] + (t[1] - t[0]))
    return np.concatenate([t - period, t, t + period]), period


def piecewise_function(osim: Any, t: np.ndarray, y: np.ndarray) -> Any:
    """A PiecewiseLinearFunction through (t, y) over three periods (exact at the samples)."""
    tt, _ = periodic_times(t)
    yy = np.concatenate([y, y, y])
    f = osim.PiecewiseLinearFunction()
    for ti, yi in zip(tt, yy):  # OpenSim functions are built point by point
        f.addPoint(float(ti), float(yi))
    return f



def static_optimization_model(spec: OsimModelSpec, time: Any, hip_demand: Any,
                              knee_demand: Any = None) -> Any:
    """The exported model, set up so that OpenSim's StaticOptimization solves *our* problem.

    OpenSim balances the model's own inverse dynamics; we balance the measured hip moment
    (docs/sweep.md). To make the two the same problem, starting from :func:`build_model` (which must
    use a rigid tendon: ``spec.rigid_tendon``):

    * gravity off; femur and tibia of mass :data:`SO_SEGMENT_MASS` and inertia
      :data:`SO_SEGMENT_INERTIA`, so the inertial forces of the motion are small (~0.1 N·m;
      :func:`opensim_static_optimization` moves them into ``hip_demand`` / ``knee_demand``);
    * a ``PrescribedForce`` ``hip_demand`` on the femur: a torque about the ground z axis (the
      hip axis, so it loads ``hip_flexion`` only) equal to ``-hip_demand(t)`` (piecewise linear
      in time, exact at the samples). The muscles and the spring must then supply
      ``hip_demand`` (plus the small inertial force): M_muscles + M_J - hip_demand = M qdd + C;
    * a ``CoordinateActuator`` ``reserve_knee_flexion`` of optimal force
      :data:`KNEE_RESERVE_OPTIMAL_FORCE` (cost ~ 0): the knee is free, as in our hip-only
      balance. With ``knee_demand`` (our ``knee_balance=True``) instead: a torque pair
      ``knee_demand`` (+D_k on the tibia, -D_k on the femur, about ground z; the knee axis is
      -z, so the pair loads ``knee_flexion`` with -D_k and the hip with 0) and a knee reserve
      as weak as the hip one, so the muscles must supply the knee moment D_k too;
    * a ``CoordinateActuator`` ``reserve_hip_flexion`` of optimal force
      :data:`HIP_RESERVE_OPTIMAL_FORCE`: it takes the unreachable part of the hip moment
      (our ``shortfall``) and a negligible share elsewhere;
    * the EET stays the model's own force (``eet``).

    Parameters
    ----------
    spec : OsimModelSpec
        With ``rigid_tendon=True``.
    time : array_like (N,)
        Uniform periodic sample times [s] (the last sample is not the next heel strike).
    hip_demand : array_like (N,)
        Hip flexion moment [N·m] that muscles and spring must supply (e.g. measured moment x
        mass - passive joint moment - passive fiber moments).
    knee_demand : array_like (N,), optional
        Knee flexion moment [N·m] the muscles must supply; None = knee free.

    Returns
    -------
    opensim.Model

    Examples
    --------
    >>> import numpy as np
    >>> from exotendon.gait import load_gait
    >>> g = load_gait()
    >>> m = static_optimization_model(OsimModelSpec.example(rigid_tendon=True), g.time,
    ...                               np.zeros(g.n_samples))
    >>> forces = m.getForceSet()
    >>> [forces.get(i).getName() for i in range(forces.getSize())]  # doctest: +NORMALIZE_WHITESPACE
    ['iliopsoas', 'rectus_femoris', 'gluteus_maximus', 'hamstrings', 'eet', 'hip_demand',
     'reserve_knee_flexion', 'reserve_hip_flexion']
    """
    osim = import_opensim()
    if not spec.rigid_tendon:
        raise ParameterError(
            "static_optimization_model: spec.rigid_tendon is False; OpenSim's "
            "StaticOptimization uses the muscle's state-dependent active force "
            "(calcInextensibleTendonActiveFiberForce) and is only the rigid-tendon problem "
            "with ignore_tendon_compliance, expected rigid_tendon=True")
    t = checked_samples("time", time)
    demand = checked_samples("hip_demand", hip_demand, t.shape[0])
    knee = None if knee_demand is None else checked_samples("knee_demand", knee_demand, t.shape[0])
    model = build_model(spec)
    model.set_gravity(osim.Vec3(0.0, 0.0, 0.0))
    bodies = model.updBodySet()
    for name in ("femur", "tibia"):
        body = bodies.get(name)
        body.setMass(SO_SEGMENT_MASS)
        body.setInertia(osim.Inertia(SO_SEGMENT_INERTIA, SO_SEGMENT_INERTIA,
                                     SO_SEGMENT_INERTIA))
    # omega_femur = u_hip z and omega_tibia = (u_hip - u_knee) z: a torque T z on the femur is
    # the generalized force (T, 0) on (hip, knee), on the tibia (T, -T).
    femur_torque = -demand if knee is None else -demand - knee
    torques = [(HIP_DEMAND_NAME, bodies.get("femur"), femur_torque)]
    if knee is not None:
        torques.append((KNEE_DEMAND_NAME, bodies.get("tibia"), knee))
    for force_name, body, torque in torques:
        prescribed = osim.PrescribedForce(force_name, body)
        prescribed.setTorqueFunctions(osim.Constant(0.0), osim.Constant(0.0),
                                      piecewise_function(osim, t, torque))
        prescribed.set_forceIsGlobal(True)
        model.addForce(prescribed)
    knee_optimal = KNEE_RESERVE_OPTIMAL_FORCE if knee is None else HIP_RESERVE_OPTIMAL_FORCE
    for coordinate, optimal in ((KNEE_COORDINATE, knee_optimal),
                                (HIP_COORDINATE, HIP_RESERVE_OPTIMAL_FORCE)):
        reserve = osim.CoordinateActuator(coordinate)
        reserve.setName(f"reserve_{coordinate}")
        reserve.setOptimalForce(optimal)
        reserve.setMinControl(-math.inf)
        reserve.setMaxControl(math.inf)
        model.addForce(reserve)
    model.finalizeConnections()
    model.initSystem()
    return model
