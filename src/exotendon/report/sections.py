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

from .page import Section

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["SectionBuilder", "SECTION_BUILDERS", "extra_sections"]

#: ``(sweep, summary, timeseries) -> Section | None``.
SectionBuilder = Callable[["xr.Dataset", Mapping[str, Any], Optional["xr.Dataset"]], Optional[Section]]

#: The builders of every study report, in page order (none yet).
SECTION_BUILDERS: tuple[SectionBuilder, ...] = ()


def extra_sections(sweep: "xr.Dataset", summary: Mapping[str, Any], timeseries: "xr.Dataset | None" = None, *,
                   builders: Sequence[SectionBuilder] | None = None) -> list[Section]:
    """The sections the ``builders`` (default :data:`SECTION_BUILDERS`) make for a study."""
    found = (b(sweep, summary, timeseries) for b in (SECTION_BUILDERS if builders is None else builders))
    return [s for s in found if s is not None]
