"""Export the hip model to OpenSim: :func:`build_model`, :func:`write_osim`, :func:`to_osim`.

The model (docs/opensim.md): ``pelvis`` welded to ground; ``femur`` on a ``PinJoint`` ``hip``
with coordinate ``hip_flexion``; ``tibia`` on a ``PinJoint`` ``knee`` with coordinate
``knee_flexion``, both flexion positive; one ``DeGrooteFregly2016Muscle`` per muscle whose path
is a ``FunctionBasedPath`` holding the lever-arm length law symbolically
(:func:`~exotendon.opensim.model.length_expression`); the elastic external tendon as an
``ExpressionBasedCoordinateForce`` on ``hip_flexion`` whose expression the spring writes
(:func:`~exotendon.opensim.model.spring_expression`; the linear J max(0, theta_e - q) by
default). OpenSim is imported only when a function here runs.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._files import write_atomically
from ..errors import ExotendonError, ParameterError
from ..names import MUSCLES
from .model import (
    COORDINATE_PATHS,
    COORDINATE_VARIABLES,
    HIP_COORDINATE,
    HIP_RANGE,
    KNEE_COORDINATE,
    KNEE_RANGE,
    LUO2022_BODY_MASS,
    SPRING_NAME,
    WINTER2009_LEG_COM_PROXIMAL,
    WINTER2009_LEG_GYRATION_COM,
    WINTER2009_LEG_MASS_FRACTION,
    WINTER2009_PELVIS_MASS_FRACTION,
    WINTER2009_THIGH_COM_PROXIMAL,
    WINTER2009_THIGH_GYRATION_COM,
    WINTER2009_THIGH_MASS_FRACTION,
    OsimModelSpec,
    OutputExistsError,
    import_opensim,
    length_expression,
    spring_expression,
)

__all__ = [
    "build_model",
    "write_osim",
    "to_osim",
    "spec_from_calibration",
    "spec_from_parts",
    "geometry_arrays",
    "load_model",
    "print_model",
    "check_target",
]


def _body(osim: Any, name: str, mass: float, length: float, com_fraction: float,
          gyration_fraction: float) -> Any:
    """A segment hanging along -y from its proximal joint, inertia about its centre of mass."""
    k = gyration_fraction * length
    i_transverse = mass * k * k
    # Axial inertia is small for a long segment; a tenth of the transverse one keeps the
    # inertia matrix physical (triangle inequality) without claiming a literature value.
    inertia = osim.Inertia(i_transverse, 0.1 * i_transverse, i_transverse)
    return osim.Body(name, mass, osim.Vec3(0.0, -com_fraction * length, 0.0), inertia)


def build_model(spec: OsimModelSpec) -> Any:
    """Build (and finalize) an ``opensim.Model`` of the four-muscle hip model.

    Parameters
    ----------
    spec : OsimModelSpec
        Muscle parameters, lever-arm geometry and spring, SI units.

    Returns
    -------
    opensim.Model
        With ``initSystem()`` already called once (so it is valid), coordinates
        ``hip_flexion`` and ``knee_flexion`` (flexion positive), muscles in ``/forceset``
        named as ``spec.names`` and the spring ``/forceset/eet``.

    Examples
    --------
    >>> model = build_model(OsimModelSpec.example())
    >>> model.getMuscles().getSize()
    4
    >>> coordinates = model.getCoordinateSet()
    >>> [coordinates.get(i).getName() for i in range(coordinates.getSize())]
    ['hip_flexion', 'knee_flexion']
    """
    osim = import_opensim()
    model = osim.Model()
    model.setName(spec.model_name)
    model.set_gravity(osim.Vec3(0.0, -9.80665, 0.0))
    ground = model.getGround()
    mass = spec.body_mass
    pelvis = osim.Body("pelvis", WINTER2009_PELVIS_MASS_FRACTION * mass, osim.Vec3(0.0),
                       osim.Inertia(0.1, 0.1, 0.1))
    femur = _body(osim, "femur", WINTER2009_THIGH_MASS_FRACTION * mass, spec.thigh_length,
                  WINTER2009_THIGH_COM_PROXIMAL, WINTER2009_THIGH_GYRATION_COM)
    tibia = _body(osim, "tibia", WINTER2009_LEG_MASS_FRACTION * mass, spec.shank_length,
                  WINTER2009_LEG_COM_PROXIMAL, WINTER2009_LEG_GYRATION_COM)
    for body in (pelvis, femur, tibia):
        model.addBody(body)
    zero = osim.Vec3(0.0)
    # Pelvis held so that the extended leg clears the ground.
    hip_height = spec.thigh_length + spec.shank_length + 0.1
    weld = osim.WeldJoint("ground_pelvis", ground, osim.Vec3(0.0, hip_height, 0.0), zero,
                          pelvis, zero, zero)
    # Hip: rotation about +z (x anterior, y up): q > 0 swings the femur forward = flexion.
    hip = osim.PinJoint("hip", pelvis, zero, zero, femur, zero, zero)
    # Knee: both joint frames turned by pi about x, so the joint's z axis is -z of the
    # segments: q > 0 swings the tibia backward = flexion (docs/data.md).
    flip = osim.Vec3(math.pi, 0.0, 0.0)
    knee = osim.PinJoint("knee", femur, osim.Vec3(0.0, -spec.thigh_length, 0.0), flip,
                         tibia, zero, flip)
    for joint in (weld, hip, knee):
        model.addJoint(joint)
    for joint, name, (lo, hi) in ((hip, HIP_COORDINATE, HIP_RANGE),
                                  (knee, KNEE_COORDINATE, KNEE_RANGE)):
        coord = joint.updCoordinate()
        coord.setName(name)
        coord.setRangeMin(lo)
        coord.setRangeMax(hi)
        coord.setDefaultValue(0.0)

    for i, name in enumerate(spec.names):
        expr, coords = length_expression(spec, i)
        function = osim.ExpressionBasedFunction()
        function.setExpression(expr)
        variables = osim.StdVectorString()
        paths = osim.StdVectorString()
        for c in coords:
            variables.append(COORDINATE_VARIABLES[COORDINATE_PATHS.index(c)])
            paths.append(c)
        function.setVariables(variables)
        path = osim.FunctionBasedPath()
        path.setName("path")
        path.setCoordinatePaths(paths)
        path.setLengthFunction(function)
        muscle = osim.DeGrooteFregly2016Muscle()
        muscle.setName(name)
        muscle.set_max_isometric_force(float(spec.max_isometric_force[i]))
        muscle.set_optimal_fiber_length(float(spec.optimal_fiber_length[i]))
        muscle.set_tendon_slack_length(float(spec.tendon_slack_length[i]))
        muscle.set_pennation_angle_at_optimal(float(spec.pennation_angle[i]))
        muscle.set_max_contraction_velocity(float(spec.max_contraction_velocity[i]))
        muscle.set_tendon_strain_at_one_norm_force(
            float(spec.tendon_strain_at_one_norm_force[i]))
        muscle.set_ignore_tendon_compliance(bool(spec.rigid_tendon))
        muscle.set_fiber_damping(0.0)
        muscle.set_path(path)
        model.addForce(muscle)

    # The EET: the spring's own expression; by default eq. (20), M_J = J*(theta_e - q) for
    # q < theta_e, else 0 (flexion positive).
    spring = osim.ExpressionBasedCoordinateForce(HIP_COORDINATE, spring_expression(spec))
    spring.setName(SPRING_NAME)
    model.addForce(spring)
    model.finalizeConnections()
    model.initSystem()
    return model


def print_model(model: Any, path: Path) -> None:
    """Print ``model`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    write_atomically(path, model.printToXML)


def check_target(path: Path, overwrite: bool) -> Path:
    """``path`` if its folder exists and it may be written (absent, or ``overwrite``)."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ExotendonError(f"output directory {path.parent} does not exist; expected an "
                             f"existing directory")
    if path.exists() and not overwrite:
        raise OutputExistsError(f"{path} exists; pass overwrite=True to replace it")
    return path


def write_osim(spec: OsimModelSpec, path: str | os.PathLike[str], *,
               overwrite: bool = False) -> Path:
    """Build the model of ``spec`` and write it to ``path`` (``.osim``), atomically.

    The file is printed to a temporary file in the same directory and renamed, so a reader
    never sees a half-written model. An existing file is replaced only with
    ``overwrite=True``; otherwise :class:`OutputExistsError`.

    Returns
    -------
    pathlib.Path
        The written path.

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = write_osim(OsimModelSpec.example(stiffness=200.0), os.path.join(d, "hip.osim"))
    ...     path.name, path.is_file()
    ('hip.osim', True)
    """
    path = check_target(Path(path), overwrite)
    model = build_model(spec)
    print_model(model, path)
    return path


def to_osim(calibration: Any, path: str | os.PathLike[str], *, stiffness: float = 0.0,
            engagement_angle: float | None = None, spring: Any = None,
            overwrite: bool = False) -> Path:
    """Export a calibrated model (with an EET of stiffness J) to an OpenSim ``.osim`` file.

    Parameters
    ----------
    calibration : Calibration or OsimModelSpec
        A :class:`exotendon.calibration.Calibration` (its fitted muscles and geometry), or an
        :class:`OsimModelSpec` directly.
    path : path-like
        Output ``.osim`` file.
    stiffness : float
        EET stiffness J [N·m/rad], >= 0.
    engagement_angle : float, optional
        EET engagement angle theta_e [rad]; default the spring's ``engagement_angle`` if it
        has one, else 0 (the paper's case).
    spring : object, optional
        The EET as a spring of :mod:`exotendon.spring` (anything with
        ``opensim_expression(stiffness, coordinate) -> str``): the model's
        ``ExpressionBasedCoordinateForce`` then holds the spring's own expression. None: the
        linear J max(0, theta_e - q) (:func:`~exotendon.opensim.model.spring_expression`).
    overwrite : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = to_osim(OsimModelSpec.example(), os.path.join(d, "hip.osim"), stiffness=200.0)
    ...     "200.0*max(0,0.0-q)" in path.read_text()   # the EET expression, M_J = J max(θe - q, 0)
    True
    """
    if isinstance(calibration, OsimModelSpec):
        spec = calibration
    else:
        spec = spec_from_calibration(calibration)
    if engagement_angle is None:
        engagement_angle = getattr(spring, "engagement_angle", 0.0) if spring is not None else 0.0
    spec = dataclasses.replace(spec, stiffness=float(stiffness),
                               engagement_angle=float(engagement_angle),
                               spring=spring if spring is not None else spec.spring)
    return write_osim(spec, path, overwrite=overwrite)


def geometry_arrays(geometry: Any) -> dict[str, np.ndarray]:
    """Per muscle-joint arrays of a ``HipGeometry`` for :class:`OsimModelSpec`.

    Returns ``lever_arm``, ``beta0``, ``kappa``, ``sign`` of shape (M, 2) (columns hip, knee;
    zeros where a muscle does not cross the knee) and ``neutral_mtu_length`` (M,), read from
    the geometry's (M, 2) views of the same names.

    Examples
    --------
    >>> from exotendon.geometry import HipGeometry
    >>> geometry_arrays(HipGeometry())["lever_arm"].shape
    (4, 2)
    """
    if hasattr(geometry, "paths") and getattr(geometry, "n_beta", None) == 0:
        return path_geometry_arrays(geometry)
    out = {}
    for name in ("lever_arm", "beta0", "kappa", "sign", "neutral_mtu_length"):
        if not hasattr(geometry, name):
            raise ExotendonError(
                f"geometry {type(geometry).__name__} has no attribute {name!r}; expected a "
                f"exotendon.geometry.HipGeometry with (M, 2) views lever_arm/beta0/kappa/sign"
            )
        out[name] = np.asarray(getattr(geometry, name), dtype=float)
    return out


def path_geometry_arrays(geometry: Any) -> dict[str, Any]:
    """:func:`geometry_arrays` of a path-model geometry (the anatomical model).

    The polynomials (``paths``) define the exported lengths; the lever-arm arrays describe them
    at q = 0: r = |moment arm|, β⁰ = 90°, κ = +1, s = the sign of the moment arm (a muscle crosses
    a joint when its moment arm there is not zero over the walking range), L⁰_MT = L(0, 0).

    Examples
    --------
    >>> from exotendon.geometry import PathGeometry
    >>> from exotendon.paths import load_anatomy
    >>> a = path_geometry_arrays(PathGeometry.from_anatomy(load_anatomy()))
    >>> a["lever_arm"][:, 1].round(3).tolist()      # knee arms at 0°: RF and hamstrings only
    [0.0, 0.044, 0.0, 0.034]
    """
    paths = geometry.paths
    hip, knee = paths.moment_arms(np.zeros(1), np.zeros(1))
    arms = np.stack([np.asarray(hip, float)[:, 0], np.asarray(knee, float)[:, 0]], axis=1)
    crosses = np.stack([np.ones(len(paths.names), bool), np.asarray(paths.crosses_knee, bool)], axis=1)
    # a crossing joint keeps a (tiny) lever arm even where the moment arm vanishes at q = 0
    lever = np.where(crosses, np.maximum(np.abs(arms), 1e-6), 0.0)
    sign = np.where(arms < 0, -1.0, 1.0)
    return {"lever_arm": lever, "beta0": np.full(arms.shape, math.pi / 2), "kappa": np.ones(arms.shape),
            "sign": sign, "neutral_mtu_length": np.asarray(paths.length(np.zeros(1), np.zeros(1)), float)[:, 0],
            "paths": paths}


def spec_from_parts(muscles: Any, geometry: Any, *, pennation: str = "none",
                    tendon: str = "compliant", body_mass: float = LUO2022_BODY_MASS,
                    stiffness: float = 0.0, engagement_angle: float = 0.0) -> OsimModelSpec:
    """An :class:`OsimModelSpec` from a ``MuscleSet`` and a ``HipGeometry``.

    Parameters
    ----------
    muscles : exotendon.parameters.MuscleSet
        F_max (= sigma PCSA scale), l0, L_s, alpha0, V_max, tendon strain at F_max.
    geometry : exotendon.geometry.HipGeometry
        Lever arms, beta0, kappa, signs and neutral MTU lengths.
    pennation : {"none", "constant_thickness"}
        ``"none"`` (the paper's default, docs/science.md) writes alpha0 = 0 to OpenSim, whose DeGroote
        muscle always uses constant thickness, so that both models compute the same thing.
    tendon : {"compliant", "rigid"}
        ``"rigid"`` sets ``ignore_tendon_compliance``.
    body_mass : float
        [kg] (segment masses, Winter 2009).
    stiffness, engagement_angle : float
        EET J [N·m/rad] and theta_e [rad].

    Examples
    --------
    >>> from exotendon.parameters import luo2022_subject
    >>> from exotendon.geometry import HipGeometry
    >>> spec = spec_from_parts(luo2022_subject(), HipGeometry())
    >>> float(spec.pennation_angle.max())
    0.0
    """
    if pennation not in ("none", "constant_thickness"):
        raise ParameterError(f"pennation = {pennation!r}; expected 'none' or 'constant_thickness'")
    if tendon not in ("compliant", "rigid"):
        raise ParameterError(f"tendon = {tendon!r}; expected 'compliant' or 'rigid'")
    rows = list(getattr(muscles, "muscles", muscles))
    names = tuple(getattr(m, "name", None) for m in rows)
    if names != MUSCLES:
        raise ExotendonError(f"muscles are {names}; expected MuscleParameters for {MUSCLES}")
    try:
        values = {
            name: np.array([getattr(m, name) for m in rows], dtype=float)
            for name in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                         "pennation_angle", "max_contraction_velocity",
                         "tendon_strain_at_one_norm_force")
        }
    except AttributeError as exc:
        raise ExotendonError(f"muscle parameters lack {exc.name!r}; expected "
                             f"exotendon.parameters.MuscleParameters") from None
    if pennation == "none":
        values["pennation_angle"] = np.zeros(len(rows))
    return OsimModelSpec(**values, **geometry_arrays(geometry), body_mass=float(body_mass),
                         rigid_tendon=(tendon == "rigid"), stiffness=float(stiffness),
                         engagement_angle=float(engagement_angle))


def spec_from_calibration(calibration: Any) -> OsimModelSpec:
    """An :class:`OsimModelSpec` from a ``Calibration`` (its muscles, geometry and settings).

    The export is always a ``DeGrooteFregly2016Muscle`` model: with ``curves="luo2022"`` the
    OpenSim curves differ from the calibration's (docs/science.md); use ``curves="degroote2016"`` for a
    like-for-like check.
    """
    try:
        muscles = calibration.muscles
        geometry = calibration.geometry
    except AttributeError:
        raise ExotendonError(
            f"to_osim needs a Calibration (with .muscles and .geometry) or an OsimModelSpec; "
            f"got {type(calibration).__name__}"
        ) from None
    settings = getattr(calibration, "settings", None)
    return spec_from_parts(
        muscles, geometry,
        pennation=getattr(settings, "pennation", "none"),
        tendon=getattr(settings, "tendon", "compliant"),
        body_mass=getattr(settings, "model_mass", LUO2022_BODY_MASS),
    )


def load_model(path: str | os.PathLike[str]) -> Any:
    """Load an ``.osim`` file with OpenSim and initialize it (raises on an invalid model).

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     model = load_model(write_osim(OsimModelSpec.example(), os.path.join(d, "hip.osim")))
    >>> model.getName()
    'exotendon_hip'
    """
    osim = import_opensim()
    path = Path(path)
    if not path.is_file():
        raise ExotendonError(f"OpenSim model {path} does not exist; expected an .osim file")
    model = osim.Model(str(path))
    model.initSystem()
    return model

