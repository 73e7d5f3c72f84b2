"""Virtual populations: draw subjects, calibrate and map each one on dask, stream the results
to Zarr, and read off the distribution of J* and of the saving, the probability that a
stiffness saves energy, the stiffness of largest expected saving and the robust design
(docs/population.md).

Modules: :mod:`~exotendon.population.settings` (``[population]``),
:mod:`~exotendon.population.sources` (dimensionless gait templates from the shared data),
:mod:`~exotendon.population.subjects` (drawing and evaluating subjects: pure functions),
:mod:`~exotendon.population.energy_map` (energies over stiffness × engagement angle),
:mod:`~exotendon.population.aggregate` (what the population says),
:mod:`~exotendon.population.run` (the population template and :func:`run_population`) and
:mod:`~exotendon.population.plots` (its figures). The distributed runner is
:func:`exotendon.cluster.run_blocks`.

Examples
--------
>>> from exotendon.cluster import ClusterSettings
>>> from exotendon.population import PopulationSettings, run_population
>>> ds = run_population(PopulationSettings(subjects=2), store="pop.zarr",
...                     cluster=ClusterSettings(n_workers=2))  # doctest: +SKIP
>>> ds.sizes["subject"]  # doctest: +SKIP
2
"""

from __future__ import annotations

from .._lazy import LazyNames

# public name -> the module that defines it. Imported on first use (PEP 562): ``exotendon.config``
# reads ``population.settings`` in every CLI process, and this package's runs import the
# calibration, xarray and numba.
_API: dict[str, str] = {
    "PopulationSettings": ".settings",
    "population_template": ".run", "run_population": ".run",
    **{name: ".aggregate" for name in ("RobustDesign", "robust_design", "saving_probability", "savings",
                                       "summarize", "expected_saving_optimum")},
}

__all__ = ["PopulationSettings", "run_population", "population_template", "RobustDesign", "robust_design",
           "saving_probability", "savings", "summarize", "expected_saving_optimum"]


_LAZY = LazyNames(__name__, _API)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
