"""OpenSim interoperability: export the hip model to ``.osim``, write results, cross-check.

The core package never needs OpenSim: every function here imports ``opensim`` lazily and
raises :class:`OpenSimUnavailableError` (an :class:`~exotendon.errors.ExotendonError` and an
``ImportError``) with the install hint ``pip install exotendon[opensim]`` when it is missing.

Modules (details and reasons in docs/opensim.md):

- :mod:`~exotendon.opensim.model`: :class:`OsimModelSpec` (plain SI arrays), the Lepton
  expressions of the path lengths and of the spring, the coordinate names;
- :mod:`~exotendon.opensim.export`: :func:`build_model`, :func:`write_osim`, :func:`to_osim`
  (the ``.osim`` model: ``DeGrooteFregly2016Muscle`` muscles on ``FunctionBasedPath`` length
  functions of the lever-arm law, the spring as an ``ExpressionBasedCoordinateForce`` on
  ``hip_flexion`` whose expression the spring writes), :func:`load_model`;
- :mod:`~exotendon.opensim.evaluate`: OpenSim's own path kinematics and muscle equilibrium;
- :mod:`~exotendon.opensim.results`: :func:`write_opensim_results` (``.mot``/``.sto`` tables);
- :mod:`~exotendon.opensim.so_model` and :mod:`~exotendon.opensim.crosscheck`: OpenSim's
  ``StaticOptimization`` posed as our hip-balance problem
  (:func:`opensim_static_optimization` with :class:`StaticOptimizationOptions`,
  :func:`opensim_stiffness_sweep`), the cross-check of ``redistribution="static_optimization"``;
- :mod:`~exotendon.opensim.metabolics`: OpenSim's Umberger 2010 / Bhargava 2004 probes at
  exotendon's muscle states (:func:`opensim_metabolic_power`, :func:`compare_metabolic_probes`).

Examples
--------
>>> from exotendon.opensim import OsimModelSpec, spring_expression
>>> spring_expression(OsimModelSpec.example(stiffness=100.0))
'100.0*max(0,0.0-q)'
"""

from __future__ import annotations

from .._lazy import LazyNames
from .model import (
    HIP_COORDINATE,
    HIP_COORDINATE_PATH,
    HIP_RANGE,
    INSTALL_HINT,
    KNEE_COORDINATE,
    KNEE_COORDINATE_PATH,
    KNEE_RANGE,
    LUO2022_BODY_MASS,
    LUO2022_HEIGHT,
    LUO2022_THIGH_LENGTH,
    SPRING_NAME,
    WINTER2009_LEG_COM_PROXIMAL,
    WINTER2009_LEG_GYRATION_COM,
    WINTER2009_LEG_LENGTH_FRACTION,
    WINTER2009_LEG_MASS_FRACTION,
    WINTER2009_PELVIS_MASS_FRACTION,
    WINTER2009_THIGH_COM_PROXIMAL,
    WINTER2009_THIGH_GYRATION_COM,
    WINTER2009_THIGH_MASS_FRACTION,
    OpenSimUnavailableError,
    OsimModelSpec,
    OutputExistsError,
    import_opensim,
    length_expression,
    spring_expression,
)

# public name -> the module that defines it (relative to this package), imported on first use
# (PEP 562): ``from exotendon.opensim import build_model`` imports the exporter alone, not the
# cross-checks and xarray (~0.35 CPU-s); the names of .model above are always there.
_API: dict[str, str] = {
    **{name: ".crosscheck" for name in (
        "StaticOptimizationOptions", "StaticOptimizationRun", "opensim_static_optimization", "opensim_stiffness_sweep")},
    "muscle_equilibrium": ".evaluate", "path_kinematics": ".evaluate",
    **{name: ".export" for name in (
        "build_model", "geometry_arrays", "load_model", "spec_from_calibration", "spec_from_parts", "to_osim",
        "write_osim")},
    **{name: ".metabolics" for name in ("compare_metabolic_probes", "metabolic_states", "opensim_metabolic_power")},
    "OpenSimResultFiles": ".results", "write_opensim_results": ".results",
    **{name: ".so_model" for name in (
        "HIP_DEMAND_NAME", "HIP_RESERVE_OPTIMAL_FORCE", "KNEE_DEMAND_NAME", "KNEE_RESERVE_OPTIMAL_FORCE",
        "SO_CONVERGENCE_CRITERION", "SO_MAX_ITERATIONS", "SO_SEGMENT_INERTIA", "SO_SEGMENT_MASS",
        "static_optimization_model")},
}

__all__ = [
    "OpenSimUnavailableError",
    "OutputExistsError",
    "OsimModelSpec",
    "OpenSimResultFiles",
    "import_opensim",
    "length_expression",
    "spring_expression",
    "build_model",
    "write_osim",
    "to_osim",
    "spec_from_calibration",
    "spec_from_parts",
    "geometry_arrays",
    "load_model",
    "path_kinematics",
    "muscle_equilibrium",
    "write_opensim_results",
    "static_optimization_model",
    "opensim_static_optimization",
    "opensim_stiffness_sweep",
    "opensim_metabolic_power",
    "compare_metabolic_probes",
    "metabolic_states",
    "StaticOptimizationOptions",
    "StaticOptimizationRun",
    "HIP_COORDINATE",
    "KNEE_COORDINATE",
    "HIP_COORDINATE_PATH",
    "KNEE_COORDINATE_PATH",
    "HIP_RANGE",
    "KNEE_RANGE",
    "SPRING_NAME",
    "INSTALL_HINT",
    "LUO2022_BODY_MASS",
    "LUO2022_HEIGHT",
    "LUO2022_THIGH_LENGTH",
    "WINTER2009_PELVIS_MASS_FRACTION",
    "WINTER2009_THIGH_MASS_FRACTION",
    "WINTER2009_THIGH_COM_PROXIMAL",
    "WINTER2009_THIGH_GYRATION_COM",
    "WINTER2009_LEG_MASS_FRACTION",
    "WINTER2009_LEG_COM_PROXIMAL",
    "WINTER2009_LEG_GYRATION_COM",
    "WINTER2009_LEG_LENGTH_FRACTION",
    "SO_SEGMENT_MASS",
    "SO_SEGMENT_INERTIA",
    "KNEE_RESERVE_OPTIMAL_FORCE",
    "HIP_RESERVE_OPTIMAL_FORCE",
    "SO_CONVERGENCE_CRITERION",
    "SO_MAX_ITERATIONS",
    "HIP_DEMAND_NAME",
    "KNEE_DEMAND_NAME",
]


_LAZY = LazyNames(__name__, _API)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
