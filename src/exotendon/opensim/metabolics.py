"""OpenSim's muscle metabolics probes on the exported model, at exotendon's muscle states.

:func:`opensim_metabolic_power` evaluates OpenSim 4.6's ``Umberger2010MuscleMetabolicsProbe``
or ``Bhargava2004MuscleMetabolicsProbe`` on the model of :func:`~exotendon.opensim.build_model`
with every muscle put in exactly the state exotendon computed (docs/energy.md, "Cross-check"):

* the coordinates at the sample's hip and knee angles and speeds;
* ``normalized_tendon_force`` = the tendon curve at L_T = L_MT − L_M cos α, so OpenSim's fibre
  length is ours (to round-off);
* the muscles in the DeGroote ``implicit`` tendon-compliance mode, where the fibre velocity
  follows from the tendon-force derivative (a discrete variable): it is solved per sample so
  that OpenSim's fibre velocity is ours (it is affine in the derivative: two evaluations);
* the activation state and the control (excitation) set to ours.

One probe per term (only that term switched on; OpenSim computes every term when
``forbid_negative_total_power`` is on, so a one-term probe reports the term as the full probe
uses it) and one with all terms on; the basal rate is off. ``minimum_heat`` is the full
probe's total minus the sum of its terms (its 1 W/kg floor). :func:`compare_metabolic_probes`
puts exotendon's model (:mod:`exotendon.energy`) beside it. OpenSim is imported only when a
function here runs; it evaluates one ``State`` at a time (a loop over samples).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from ..curves import MUSCLE_DENSITY, OPENSIM_PROBE_SPECIFIC_TENSION
from ..energy import MetabolicInputs, get_metabolic_model
from ..errors import ParameterError
from ..numerics import periodic_derivative
from .export import build_model
from .model import HIP_COORDINATE, KNEE_COORDINATE, OsimModelSpec, import_opensim

__all__ = ["PROBE_TERMS", "metabolic_states", "sweep_states", "opensim_metabolic_power", "compare_metabolic_probes"]

#: Per model, its terms and the switches of the OpenSim probe constructor that measure each one:
#: Umberger (activation_maintenance, shortening, basal, work), Bhargava (activation, maintenance,
#: shortening, basal, work). ``total`` has every term on (basal off).
PROBE_TERMS: Mapping[str, Mapping[str, tuple[bool, ...]]] = {
    "umberger2010": {
        "activation_maintenance": (True, False, False, False),
        "shortening_lengthening": (False, True, False, False),
        "mechanical_work": (False, False, False, True),
        "total": (True, True, False, True),
    },
    "bhargava2004": {
        "activation": (True, False, False, False, False),
        "maintenance": (False, True, False, False, False),
        "shortening": (False, False, True, False, False),
        "mechanical_work": (False, False, False, False, True),
        "total": (True, True, True, False, True),
    },
}
_PROBE_CLASS = {"umberger2010": "Umberger2010MuscleMetabolicsProbe", "bhargava2004": "Bhargava2004MuscleMetabolicsProbe"}
_DERIVATIVE = "implicitderiv_normalized_tendon_force"


def metabolic_states(hip_angle: Any, knee_angle: Any, state: Any, *, stride_time: float,
                     excitation: Any = None, muscles: Any = None) -> xr.Dataset:
    """The states a probe comparison needs, from a :class:`exotendon.muscle.MuscleState`.

    Parameters
    ----------
    hip_angle, knee_angle : array_like (N,)
        Flexion-positive angles [rad] of the periodic cycle (speeds: periodic derivatives).
    state : MuscleState
        ``fiber_length`` [m], ``fiber_velocity`` [m/s, lengthening +], ``activation``,
        ``active_force_length``, ``force_velocity``, ``passive_force`` / F_max (M, N).
    stride_time : float
        [s].
    excitation : array_like (M, N), optional
        Neural excitation; default u = a.
    muscles : MuscleSet or MuscleArrays, optional
        With it, ``passive_force_length`` = passive force / F_max is included (Bhargava's
        shortening heat uses the total fibre force).

    Returns
    -------
    xarray.Dataset
        (cycle) ``hip_angle``, ``knee_angle``, ``hip_velocity``, ``knee_velocity``;
        (muscle, cycle) ``fiber_length``, ``fiber_velocity``, ``activation`` (clipped to [0, 1]:
        OpenSim's probes take a^0.6), ``excitation``, ``active_force_length``, ``force_velocity``.
    """
    hip, knee = (np.asarray(x, dtype=float) for x in (hip_angle, knee_angle))
    a = np.clip(np.asarray(state.activation, dtype=float), 0.0, 1.0)
    u = a if excitation is None else np.clip(np.asarray(excitation, dtype=float), 0.0, 1.0)
    mc, c = ("muscle", "cycle"), ("cycle",)
    extra = {}
    if muscles is not None:
        arrays = muscles.arrays() if callable(getattr(muscles, "arrays", None)) else muscles
        f_max = np.asarray(arrays.max_isometric_force, dtype=float)[:, None]
        extra["passive_force_length"] = (mc, np.asarray(state.passive_force, dtype=float) / f_max, {"units": "1"})
    return xr.Dataset(
        {
            "hip_angle": (c, hip, {"units": "rad"}), "knee_angle": (c, knee, {"units": "rad"}),
            "hip_velocity": (c, periodic_derivative(hip, stride_time), {"units": "rad/s"}),
            "knee_velocity": (c, periodic_derivative(knee, stride_time), {"units": "rad/s"}),
            "fiber_length": (mc, np.asarray(state.fiber_length, dtype=float), {"units": "m"}),
            "fiber_velocity": (mc, np.asarray(state.fiber_velocity, dtype=float), {"units": "m/s"}),
            "activation": (mc, a, {"units": "1"}), "excitation": (mc, u, {"units": "1"}),
            "active_force_length": (mc, np.asarray(state.active_force_length, dtype=float), {"units": "1"}),
            "force_velocity": (mc, np.asarray(state.force_velocity, dtype=float), {"units": "1"}),
            **extra,
        },
        coords={"muscle": list(getattr(state, "names", ())) or None},
        attrs={"stride_time": float(stride_time)},
    )


def sweep_states(sweep: xr.Dataset, calibration: Any, stiffness: float, *, excitation: Any = None) -> xr.Dataset:
    """:func:`metabolic_states` of a stiffness sweep's muscle states at stiffness J.

    f_L, f_V and f_PE come from the sweep's curve set (``attrs["curves"]``) at its fibre length and
    velocity; the angles from ``calibration.gait``.

    Parameters
    ----------
    sweep : xarray.Dataset
        ``exotendon.stiffness_sweep.sweep(calibration, ...)`` with ``stiffness`` on its grid.
    calibration : Calibration
    stiffness : float
        J [N·m/rad].
    excitation : array_like (M, N), optional
        Default u = a.
    """
    from types import SimpleNamespace

    from ..curves import get_curve_set

    grid = np.asarray(sweep["stiffness"].values, dtype=float)
    k = np.flatnonzero(np.isclose(grid, float(stiffness), rtol=0.0, atol=1e-9))
    if k.size == 0:
        raise ParameterError(f"stiffness {stiffness:g} N·m/rad is not on the sweep's grid {grid.tolist()}")
    row = sweep.isel(stiffness=int(k[0])).transpose("muscle", "cycle", ...)
    arrays = calibration.muscles.arrays()
    curves = get_curve_set(str(sweep.attrs.get("curves", "luo2022")))
    l0 = np.asarray(arrays.optimal_fiber_length, dtype=float)[:, None]
    vmax = np.asarray(arrays.max_fiber_velocity, dtype=float)[:, None]
    lm, vm = np.asarray(row["fiber_length"].values, dtype=float), np.asarray(row["fiber_velocity"].values, dtype=float)
    state = SimpleNamespace(
        names=tuple(str(m) for m in sweep["muscle"].values), activation=row["activation"].values, fiber_length=lm,
        fiber_velocity=vm, active_force_length=curves.active_force_length(lm / l0),
        force_velocity=curves.force_velocity(-vm / vmax),
        passive_force=np.asarray(arrays.max_isometric_force, dtype=float)[:, None] * curves.passive_force_length(lm / l0))
    gait = calibration.gait
    return metabolic_states(gait.hip_angle, gait.knee_angle, state, stride_time=float(sweep.attrs.get("stride_time", gait.stride_time)),
                            excitation=excitation, muscles=arrays)


def _probe(osim: Any, name: str, term: str, switches: tuple[bool, ...], spec: OsimModelSpec, model: Any) -> Any:
    probe = getattr(osim, _PROBE_CLASS[name])(*switches)
    probe.setName(f"{name}_{term}")
    probe.set_report_total_metabolics_only(False)
    probe.set_forbid_negative_total_power(bool(model.forbid_negative_total))
    probe.set_enforce_minimum_heat_rate_per_muscle(bool(model.minimum_heat))
    probe.set_include_negative_mechanical_work(bool(model.negative_work))
    if name == "umberger2010":
        probe.set_use_Bhargava_recruitment_model(bool(model.recruitment))
    return probe


def _add_muscles(probe: Any, name: str, spec: OsimModelSpec, model: Any) -> None:
    """Add the muscles with the model's slow-twitch fractions (and Bhargava's constants)."""
    from ..curves import metabolic as mc

    slow = dict(model.slow_twitch)
    for m in spec.names:
        r = float(slow.get(m, mc.DEFAULT_SLOW_TWITCH))
        if name == "umberger2010":
            probe.addMuscle(m, r)
        else:
            probe.addMuscle(m, r, mc.BHARGAVA_ACTIVATION_ST, mc.BHARGAVA_ACTIVATION_FT,
                            mc.BHARGAVA_MAINTENANCE_ST, mc.BHARGAVA_MAINTENANCE_FT)


def _use_model_masses(probe: Any, spec: OsimModelSpec, model: Any) -> np.ndarray:
    """OpenSim's own masses (F_max / 0.25 MPa · 1059.7 kg/m³ · l0, its defaults); then each muscle
    gets the mass of ``model`` (its specific tension and density: the probe's parameter set is not
    reachable from Python, ``useProvidedMass`` is)."""
    default = np.array([probe.getMuscleMass(m) for m in spec.names])
    for i, m in enumerate(spec.names):
        mass = spec.max_isometric_force[i] / model.specific_tension * model.density * spec.optimal_fiber_length[i]
        probe.useProvidedMass(m, float(mass))
    return default


def opensim_metabolic_power(spec: OsimModelSpec, states: xr.Dataset, model: Any = "umberger2010") -> xr.Dataset:
    """OpenSim's per-muscle metabolic power by term at exotendon's states (see the module docstring).

    Parameters
    ----------
    spec : OsimModelSpec
        The exported model (compliant tendon: OpenSim's fibre length and velocity are set
        through the tendon state).
    states : xarray.Dataset
        :func:`metabolic_states`.
    model : {"umberger2010", "bhargava2004"} or the model object
        Its options (mass: specific tension and density; slow-twitch fractions; safeguards)
        are given to the probe.

    Returns
    -------
    xarray.Dataset
        ``power`` (term, muscle, cycle) [W] with the model's terms, ``minimum_heat`` and
        ``total``; ``muscle_mass`` (muscle) [kg] the probe used, ``default_muscle_mass`` the
        mass OpenSim computes itself with its default tension and density; ``fiber_length_error`` and
        ``fiber_velocity_error`` (muscle, cycle), OpenSim's minus ours [m], [m/s].
    """
    osim = import_opensim()
    obj = get_metabolic_model(model)
    name = obj.name
    if name not in PROBE_TERMS:
        raise ParameterError(f"metabolic model {name!r} has no OpenSim probe; expected one of {tuple(PROBE_TERMS)}")
    if spec.rigid_tendon:
        raise ParameterError("opensim_metabolic_power needs a compliant tendon (spec.rigid_tendon=False): the fibre "
                             "state is set through OpenSim's tendon-force state")
    om = build_model(spec)
    muscles = om.getMuscles()
    dg = [osim.DeGrooteFregly2016Muscle.safeDownCast(muscles.get(i)) for i in range(muscles.getSize())]
    for m in dg:
        m.set_tendon_compliance_dynamics_mode("implicit")
    probes = {}
    for term, switches in PROBE_TERMS[name].items():
        probes[term] = _probe(osim, name, term, switches, spec, obj)
        om.addProbe(probes[term])
        _add_muscles(probes[term], name, spec, obj)
    om.initSystem()  # connects the probes' muscle maps
    default_mass = [_use_model_masses(p, spec, obj) for p in probes.values()][-1]
    s = om.initSystem()
    cs = om.getCoordinateSet()
    hip, knee = cs.get(HIP_COORDINATE), cs.get(KNEE_COORDINATE)
    q = {k: np.asarray(states[k].values, dtype=float) for k in ("hip_angle", "knee_angle", "hip_velocity", "knee_velocity")}
    lm, vm, a, u = (np.asarray(states[k].values, dtype=float) for k in ("fiber_length", "fiber_velocity", "activation", "excitation"))
    lmt = spec.mtu_length(q["hip_angle"], q["knee_angle"])
    cos_a = np.sqrt(np.maximum(1.0 - (spec.optimal_fiber_length * np.sin(spec.pennation_angle))[:, None] ** 2 / lm ** 2, 0.0))
    n_m, n = lm.shape
    terms = list(probes)
    power = np.empty((len(terms), n_m, n))
    errors = np.empty((2, n_m, n))

    def set_speeds(t: int) -> None:  # (re)setting a speed invalidates the Velocity stage
        hip.setSpeedValue(s, float(q["hip_velocity"][t]))
        knee.setSpeedValue(s, float(q["knee_velocity"][t]))

    def velocities() -> np.ndarray:
        om.realizeVelocity(s)
        return np.array([m.getFiberVelocity(s) for m in dg])

    for t in range(n):  # OpenSim evaluates one State at a time
        hip.setValue(s, float(q["hip_angle"][t]), False)
        knee.setValue(s, float(q["knee_angle"][t]), True)
        set_speeds(t)
        for i, m in enumerate(dg):
            m.setActivation(s, float(a[i, t]))
            lt = (lmt[i, t] - lm[i, t] * cos_a[i, t]) / spec.tendon_slack_length[i]
            m.setStateVariableValue(s, "normalized_tendon_force", float(m.calcTendonForceMultiplier(lt)))
            m.setDiscreteVariableValue(s, _DERIVATIVE, 0.0)
        set_speeds(t)
        v0 = velocities()
        for m in dg:
            m.setDiscreteVariableValue(s, _DERIVATIVE, 1.0)
        set_speeds(t)
        slope = velocities() - v0
        for i, m in enumerate(dg):
            m.setDiscreteVariableValue(s, _DERIVATIVE, float((vm[i, t] - v0[i]) / slope[i]))
        set_speeds(t)
        om.realizeVelocity(s)
        controls = om.updControls(s)
        for i, m in enumerate(dg):
            m.setControls(osim.Vector(1, float(u[i, t])), controls)
        om.setControls(s, controls)
        om.realizeDynamics(s)
        errors[0, :, t] = [m.getFiberLength(s) for m in dg] - lm[:, t]
        errors[1, :, t] = [m.getFiberVelocity(s) for m in dg] - vm[:, t]
        for k, term in enumerate(terms):
            out = probes[term].computeProbeInputs(s)
            power[k, :, t] = [out.get(2 + i) for i in range(n_m)]
    parts = [k for k, term in enumerate(terms) if term != "total"]
    floor = power[terms.index("total")] - power[parts].sum(axis=0)
    labels = [*terms[:-1], "minimum_heat", "total"]
    values = np.concatenate([power[:-1], floor[None], power[-1:]], axis=0)
    masses = np.array([probes["total"].getMuscleMass(m) for m in spec.names])
    return xr.Dataset(
        {
            "power": (("term", "muscle", "cycle"), values, {"units": "W", "long_name": f"OpenSim {_PROBE_CLASS[name]} power"}),
            "muscle_mass": ("muscle", masses, {"units": "kg", "long_name": "mass the probe used (the model's)"}),
            "default_muscle_mass": ("muscle", default_mass, {"units": "kg", "long_name":
                                    "OpenSim's own mass: F_max / 0.25 MPa · 1059.7 kg/m³ · l0"}),
            "fiber_length_error": (("muscle", "cycle"), errors[0], {"units": "m"}),
            "fiber_velocity_error": (("muscle", "cycle"), errors[1], {"units": "m/s"}),
        },
        coords={"term": labels, "muscle": list(spec.names)},
        attrs={"metabolic_model": name, "basal_rate": "off"},
    )


def compare_metabolic_probes(spec: OsimModelSpec, states: xr.Dataset, muscles: Any,
                             models: Sequence[str] = ("umberger2010", "bhargava2004")) -> xr.Dataset:
    """exotendon's metabolic models against OpenSim's probes, term by term, at the same states.

    Parameters
    ----------
    spec : OsimModelSpec
        The exported model of ``muscles``.
    states : xarray.Dataset
        :func:`metabolic_states` (its f_L and f_V feed our models: with the ``degroote2016``
        curves they are OpenSim's).
    muscles : MuscleSet or MuscleArrays
        exotendon's muscle parameters (F_max, l0, V_max for the mass and velocities).
    models : sequence of str
        Model names (or objects) with a probe.

    Returns
    -------
    xarray.Dataset
        Per model (dimension ``metabolic_model``): ``exotendon_power`` and ``opensim_power``
        (metabolic_model, term, muscle, cycle) [W]; ``max_difference_percent`` (metabolic_model,
        term, muscle): max over the cycle of |OpenSim − ours| in % of that muscle's peak total
        power (ours); ``mass_difference`` (metabolic_model, muscle) [kg]: OpenSim's own muscle
        mass minus ours at OpenSim's default tension and density (a check of the mass formula).
    """
    arrays = muscles.arrays() if callable(getattr(muscles, "arrays", None)) else muscles
    lm = np.asarray(states["fiber_length"].values, dtype=float)
    inputs = MetabolicInputs.from_fiber(
        activation=states["activation"].values, fiber_length=lm, fiber_velocity=states["fiber_velocity"].values,
        active_force_length=states["active_force_length"].values, force_velocity=states["force_velocity"].values,
        muscles=arrays, excitation=states["excitation"].values,
        passive_force_length=states["passive_force_length"].values if "passive_force_length" in states else None)
    ours, theirs, diff, mass = [], [], [], []
    labels = None
    for name in models:
        obj = get_metabolic_model(name)
        p = obj.power(inputs)
        osim_ds = opensim_metabolic_power(spec, states, obj)
        labels = list(osim_ds["term"].values)
        mine = np.stack([p.total if t == "total" else p.terms[t] for t in labels])
        peak = np.max(np.abs(p.total), axis=-1)  # (M,)
        theirs.append(np.asarray(osim_ds["power"].values))
        ours.append(mine)
        diff.append(100.0 * np.max(np.abs(theirs[-1] - mine), axis=-1) / peak)
        at_opensim_defaults = dataclasses.replace(obj, specific_tension=OPENSIM_PROBE_SPECIFIC_TENSION, density=MUSCLE_DENSITY)
        mass.append(np.asarray(osim_ds["default_muscle_mass"].values) - at_opensim_defaults.muscle_mass(inputs)[:, 0])
    # terms differ by model: pad the shorter term list with NaN under a common label set
    all_terms = list(dict.fromkeys(t for name in models for t in PROBE_TERMS[get_metabolic_model(name).name]
                                   if t != "total")) + ["minimum_heat", "total"]

    def pad(arrays_: list[np.ndarray], per_model_labels: list[list[str]]) -> np.ndarray:
        shape = (len(arrays_), len(all_terms)) + arrays_[0].shape[1:]
        out = np.full(shape, np.nan)
        for k, (arr, lab) in enumerate(zip(arrays_, per_model_labels)):
            for j, t in enumerate(lab):
                out[k, all_terms.index(t)] = arr[j]
        return out

    per_labels = [[*[t for t in PROBE_TERMS[get_metabolic_model(m).name] if t != "total"], "minimum_heat", "total"]
                  for m in models]
    del labels
    dims = ("metabolic_model", "term", "muscle", "cycle")
    return xr.Dataset(
        {
            "exotendon_power": (dims, pad(ours, per_labels), {"units": "W"}),
            "opensim_power": (dims, pad(theirs, per_labels), {"units": "W"}),
            "max_difference_percent": (dims[:3], pad(diff, per_labels), {"units": "%", "long_name":
                                       "max |OpenSim − exotendon| over the cycle, % of the muscle's peak total power"}),
            "mass_difference": (("metabolic_model", "muscle"), np.stack(mass), {"units": "kg"}),
        },
        coords={"metabolic_model": [get_metabolic_model(m).name for m in models], "term": all_terms,
                "muscle": list(spec.names)},
    )
