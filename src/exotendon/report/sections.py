"""Extra static sections of a study's report: the extension point (docs/report.md).

A builder is a function ``(sweep, summary, timeseries) -> Section | None`` (None: nothing to
add for this study). :data:`SECTION_BUILDERS` lists the builders every study report runs, in
page order; :func:`extra_sections` runs them. To add a section (for example an energy-model
comparison), write a builder in your module and append it to the tuple here; its HTML is
trusted, so escape user text (``html.escape``, :func:`exotendon.report.html_table`).

Examples
--------
>>> from exotendon.report import Section
>>> def note(sweep, summary, timeseries):
...     return Section("A note", "<p>written by a builder</p>")
>>> [s.title for s in extra_sections(None, {}, builders=(note, lambda *a: None))]
['A note']
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Sequence

import html

from .emg_flags import emg_flags_section
from .page import Section, html_table

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["SectionBuilder", "SECTION_BUILDERS", "extra_sections", "metabolic_models_section", "uncertainty_builder",
           "emg_flags_section"]

#: ``(sweep, summary, timeseries) -> Section | None``.
SectionBuilder = Callable[["xr.Dataset", Mapping[str, Any], Optional["xr.Dataset"]], Optional[Section]]

#: Names of the metabolic models in the energy-model section.
_MODEL_NAMES = {"luo2022": "Luo et al. 2022 eqs. 12–14 (the paper)", "umberger2010": "Umberger 2010 (OpenSim probe)",
                "bhargava2004": "Bhargava et al. 2004 (OpenSim probe)"}


def metabolic_models_section(sweep: Any, summary: Mapping[str, Any], timeseries: Any = None) -> Optional[Section]:
    """Issue 14: the headline metabolic model, and J* / the energy change under each model
    (summary ``metabolic_models``, :func:`exotendon.energy_comparison.metabolic_models_summary`);
    None without it.

    Examples
    --------
    >>> s = {"metabolic_models": {"selected": "luo2022", "models": {"luo2022": {
    ...     "optimal_stiffness_nm_per_rad": 26.5, "metabolic_change_percent": -4.8,
    ...     "metabolic_energy_j": 70.0, "optimal_metabolic_energy_j": 66.6}}}}
    >>> ">26.5</td>" in metabolic_models_section(None, s).html
    True
    >>> metabolic_models_section(None, {}) is None
    True
    """
    block = summary.get("metabolic_models") or {}
    models = block.get("models") or {}
    if not models:
        return None
    rows = [[_MODEL_NAMES.get(m, m) + (" — headline" if m == block.get("selected") else ""),
             v.get("metabolic_energy_j"), v.get("optimal_stiffness_nm_per_rad"),
             v.get("optimal_metabolic_energy_j"), v.get("metabolic_change_percent")] for m, v in models.items()]
    body = (
        f"<p>Headline energy model: <b>{html.escape(str(block.get('selected', '')))}</b>. The same muscle states "
        "(activation, fibre length and velocity of the sweep; excitation = activation) under each model "
        f"(docs/energy.md); optimum: {html.escape(str(block.get('optimum', '')))}.</p>"
        + html_table(("metabolic model", "energy at J = 0 (J)", "J* (N·m/rad)", "energy at J* (J)", "change at J* (%)"),
                     rows, numeric=(1, 2, 3, 4)))
    return Section("Energy model: J* under each metabolic model", body)


def uncertainty_builder(sweep: Any, summary: Mapping[str, Any], timeseries: Any = None) -> Optional[Section]:
    """Issue 15: the Sobol indices and the population's numbers of summary ``uncertainty``
    (:func:`exotendon.population.report.uncertainty_section`); None without it.

    Examples
    --------
    >>> uncertainty_builder(None, {}) is None
    True
    >>> uncertainty_builder(None, {"uncertainty": {"population": {"subjects": 2, "evaluated": 2}}}).title
    'How sure is the answer? Sensitivity and population'
    """
    if not summary.get("uncertainty"):
        return None
    # imported here: exotendon.population pulls in the calibration (0.6 s of import), which a report of a
    # saved results.nc (``exotendon figures``) never needs
    from ..population.report import UNCERTAINTY_TITLE, uncertainty_section

    body = uncertainty_section(summary.get("uncertainty"))
    if not body:
        return None
    return Section(UNCERTAINTY_TITLE, body.replace(f"<h2>{UNCERTAINTY_TITLE}</h2>", "", 1))


#: The builders of every study report, in page order (the EMG flags first: right after the fit
#: metrics and the EMG note of the calibration).
SECTION_BUILDERS: tuple[SectionBuilder, ...] = (emg_flags_section, metabolic_models_section, uncertainty_builder)


def extra_sections(sweep: "xr.Dataset", summary: Mapping[str, Any], timeseries: "xr.Dataset | None" = None, *,
                   builders: Sequence[SectionBuilder] | None = None) -> list[Section]:
    """The sections the ``builders`` (default :data:`SECTION_BUILDERS`) make for a study."""
    found = (b(sweep, summary, timeseries) for b in (SECTION_BUILDERS if builders is None else builders))
    return [s for s in found if s is not None]
