"""The report section of issue 15, "How sure is the answer?": the Sobol indices of J* and of
the saving, and what a virtual population says (docs/population.md). HTML only; the numbers
are the summaries of ``exotendon sensitivity`` and ``exotendon population``.

Examples
--------
>>> uncertainty_section(None)
''
>>> "robust" in uncertainty_section({"population": {"subjects": 2, "evaluated": 2}}).lower()
True
"""

from __future__ import annotations

import html
import math
from typing import Any, Iterable, Mapping

__all__ = ["UNCERTAINTY_TITLE", "uncertainty_section"]

#: The heading of the uncertainty section (the population/sensitivity pages and a study's report).
UNCERTAINTY_TITLE = "How sure is the answer? Sensitivity and population"


def _number(value: Any, digits: int = 4) -> str:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "—"
    return f"{v:.{digits}g}" if math.isfinite(v) else "—"


def _html_table(header: Iterable[str], rows: Iterable[Iterable[Any]], numeric: Iterable[int] = ()) -> str:
    numeric = set(numeric)
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{_number(v) if i in numeric else html.escape(str(v))}</td>"
                                    for i, v in enumerate(row)) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def uncertainty_section(uncertainty: Mapping[str, Any] | None) -> str:
    """The report's "How sure is the answer?" section (issue 15, docs/population.md): the Sobol
    indices of J* and of the saving (``uncertainty["sensitivity"]``: sensitivity_summary.json)
    and the population's numbers (``uncertainty["population"]``: population_summary.json);
    "" without either.

    Examples
    --------
    >>> uncertainty_section(None)
    ''
    """
    if not uncertainty:
        return ""
    parts = [f"<h2>{UNCERTAINTY_TITLE}</h2>"]
    sens = uncertainty.get("sensitivity")
    if sens:
        parts.append(f"<p>Sobol indices (Saltelli design, N = {sens.get('base_samples')} base samples, "
                     f"{sens.get('evaluations')} evaluations, {sens.get('failed')} failed; first order ≤ total "
                     f"order within the intervals: {sens.get('first_order_le_total_within_intervals')}).</p>")
        for output, rows in (sens.get("indices") or {}).items():
            if output in ("optimal_stiffness", "saving_at_optimum"):
                parts.append(f"<p><b>{html.escape(output)}</b></p>" + _html_table(
                    ("input", "S1", "± (95 %)", "ST", "± (95 %)"),
                    ([r["input"], r["S1"], r["S1_conf"], r["ST"], r["ST_conf"]] for r in rows), numeric=(1, 2, 3, 4)))
    pop = uncertainty.get("population")
    if pop:
        j, sv = pop.get("optimal_stiffness_nm_per_rad", {}), pop.get("saving_at_optimum_percent", {})
        best, rd = pop.get("expected_saving_optimum", {}), pop.get("robust_design", {})
        parts.append(_html_table(("quantity (population of %s, %s evaluated)" % (pop.get("subjects"), pop.get("evaluated")),
                             "median", "5 %", "95 %"),
                            [["J* at θe = 0 (N·m/rad)", j.get("q50"), j.get("q05"), j.get("q95")],
                             ["saving at J* (%)", sv.get("q50"), sv.get("q05"), sv.get("q95")]], numeric=(1, 2, 3)))
        parts.append(f"<p>Largest mean saving at θe = 0: J = {_number(best.get('stiffness'))} N·m/rad (95 % CI "
                     f"{_number(best.get('stiffness_low'))}–{_number(best.get('stiffness_high'))}). Robust design "
                     f"({html.escape(str(rd.get('objective')))}): J = {_number(rd.get('stiffness_nm_per_rad'))} N·m/rad, "
                     f"θe = {_number(rd.get('engagement_angle_deg'))}°, {_number(rd.get('objective_value_percent'), 3)} % "
                     f"saving; it costs energy for {_number(100 * float(rd.get('risk_costs_energy', float('nan'))), 3)} % "
                     f"of the population.</p>")
    return "\n".join(parts)
