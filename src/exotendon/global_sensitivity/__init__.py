"""Global sensitivity of the stiffness answer: Sobol indices (SALib, Saltelli design) of J*, the
saving at J* and each muscle's energy change at a fixed J, over the uncertain inputs of
:mod:`~exotendon.global_sensitivity.inputs` (docs/population.md, "Global sensitivity").

The sample is SALib's Saltelli design (``SALib.sample.sobol.sample``, first and total order
only: N (D + 2) model evaluations for N base samples and D inputs); every row is one perturbed
calibration (:mod:`~exotendon.global_sensitivity.evaluate`), evaluated in blocks on dask and
streamed to Zarr (:func:`exotendon.cluster.run_blocks`); the indices and their bootstrap
confidence intervals are ``SALib.analyze.sobol.analyze``'s.

Modules: :mod:`~exotendon.global_sensitivity.settings` (``[sensitivity]``),
:mod:`~exotendon.global_sensitivity.inputs`, :mod:`~exotendon.global_sensitivity.evaluate`,
:mod:`~exotendon.global_sensitivity.analysis` (the sample, the run and the indices) and
:mod:`~exotendon.global_sensitivity.plots`.

Examples
--------
>>> from exotendon.global_sensitivity import SensitivitySettings, sample_inputs
>>> s = SensitivitySettings(base_samples=8)
>>> sample_inputs(s).shape     # N (D + 2) rows, D = 16 inputs
(144, 16)
"""

from __future__ import annotations

from .._lazy import LazyNames

# public name -> the module that defines it. Imported on first use (PEP 562): ``exotendon.config``
# reads ``SensitivitySettings`` in every CLI process; the analysis imports xarray, the
# calibration and the sweep kernels.
_API: dict[str, str] = {
    "SensitivitySettings": ".settings",
    **{name: ".analysis" for name in ("sample_inputs", "sobol_indices", "run_sensitivity", "top_inputs")},
    "SensitivityInput": ".inputs", "default_inputs": ".inputs",
}

__all__ = ["SensitivitySettings", "sample_inputs", "sobol_indices", "run_sensitivity", "top_inputs",
           "SensitivityInput", "default_inputs"]


_LAZY = LazyNames(__name__, _API)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
