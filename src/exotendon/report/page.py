"""report.html: one self-contained, interactive page (docs/report.md).

:func:`render_report` writes the page: the static, print-friendly part (the optimum and its
feasible fraction, the fit metrics against the paper, extra sections, the parameters with their
sources, data provenance and settings) as HTML tables, and, given a payload of
:func:`exotendon.report.report_payload`, the interactive explorer: a stiffness slider over the
sweep's grid driving the per-muscle charts, the energy-vs-stiffness chart and, when the payload
has one, the design-map heat map. Script and style are package data (``report/assets``),
inlined; a Content-Security-Policy forbids every network request.

Extra static sections (the extension point): pass ``sections=[Section("Title", "<p>…</p>"), …]``
(or ``(title, html)`` pairs) to :func:`render_report`, or add a builder to
:data:`exotendon.report.sections.SECTION_BUILDERS` so that every report of a study gets it.

Examples
--------
>>> text = render_report({"joint": {}}, sections=[("Notes", "<p>hello</p>")])
>>> text.startswith("<!DOCTYPE html>"), "<h2 id='notes'>Notes</h2>" in text, "id='report-data'" in text
(True, True, False)
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from ..names import MUSCLES
from .payload import payload_json
from .summary import PAPER_SOURCE, paper_reference

__all__ = ["Section", "html_table", "render_report", "REPORT_CSP", "DEFAULT_TITLE"]

DEFAULT_TITLE = "exotendon run report"
#: The page may load nothing: no script, style, image, font or connection from anywhere but itself.
REPORT_CSP = ("default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:; "
              "base-uri 'none'; form-action 'none'")


@dataclass(frozen=True)
class Section:
    """An extra static section of the report.

    Attributes
    ----------
    title : str
        Heading (escaped when written).
    html : str
        The body, **trusted** HTML: escape any user text in it (``html.escape``, or build tables
        with :func:`html_table`, which escapes every cell).
    id : str
        Anchor id (default: from the title).
    """

    title: str
    html: str
    id: str = ""

    @property
    def anchor(self) -> str:
        return self.id or re.sub(r"[^a-z0-9]+", "-", self.title.lower()).strip("-") or "section"


def _asset(name: str) -> str:
    return resources.files("exotendon.report").joinpath("assets", name).read_text(encoding="utf-8")


def _fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.{digits}g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v, digits) for v in value) + "]"
    return str(value)


def _g(value: Any) -> str:
    return "—" if value is None else f"{float(value):g}"


def html_table(header: Iterable[str], rows: Iterable[Iterable[Any]], numeric: Iterable[int] = ()) -> str:
    """An HTML table; every header and cell is escaped (numbers formatted to 4 digits).

    Examples
    --------
    >>> html_table(("a", "b"), [["<x>", 1.23456]], numeric=(1,))
    '<table><thead><tr><th scope="col">a</th><th scope="col">b</th></tr></thead><tbody><tr><td>&lt;x&gt;</td><td class="num">1.235</td></tr></tbody></table>'
    """
    numeric = set(numeric)
    head = "".join(f'<th scope="col">{html.escape(h)}</th>' for h in header)
    body = []
    for row in rows:
        cells = []
        for i, cell in enumerate(row):
            cls = ' class="num"' if i in numeric else ""
            cells.append(f"<td{cls}>{html.escape(cell if isinstance(cell, str) else _fmt(cell))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _emg_note(summary: Mapping[str, Any]) -> str:
    """One line saying whether the calibration used EMG (an IK + ID trial has none)."""
    used = summary.get("emg_used")
    if used is False:
        return ("<p class='note'><b>No EMG was used.</b> The trial has no EMG; the test activations "
                "are a static optimization of the starting model (docs/calibration.md), so the muscle-level "
                "metrics compare the model with itself, not with measured EMG.</p>")
    if used is True:
        return "<p class='note'>EMG was used: the test activations come from the trial's EMG envelopes.</p>"
    return ""


def _fit_table(summary: Mapping[str, Any]) -> str:
    paper = summary.get("paper") or paper_reference()
    joint = summary.get("joint", {})
    rows: list[list[Any]] = [
        ["hip moment", "R² (1 − SS_res/SS_tot)", joint.get("r2"), paper["joint"]["r2"]],
        ["hip moment", "Pearson r²", joint.get("pearson_r2"), paper["joint"]["r2"]],
        ["hip moment", "RMSE (N·m/kg)", joint.get("rmse_nm_per_kg"), paper["joint"]["rmse_nm_per_kg"]],
    ]
    for m in summary.get("muscles") or MUSCLES:
        ours = summary.get("muscles", {}).get(m, {})
        pm = paper["muscles"].get(m, {})
        label = m.replace("_", " ")
        src = ours.get("test_activation_source") or ""
        if src and ("published" in src.lower() or "pattern" in src.lower()):
            label += " (vs a published timing pattern, not EMG)"
        rows.append([label, "activation R²", ours.get("activation_r2"), pm.get("activation_r2")])
        rows.append([label, "activation Pearson r²", ours.get("activation_pearson_r2"), pm.get("activation_r2")])
        rows.append([label, "activation RMSE (1)", ours.get("activation_rmse"), pm.get("activation_rmse")])
    rows.append(["hip muscles", "metabolic energy per cycle at J = 0 (J)", summary.get("metabolic_energy_j"),
                 f"{paper['metabolic_energy_j']} ± {paper['metabolic_energy_sd_j']}"])
    rows.append(["sweep", "optimal stiffness (ours: min. metabolic energy; paper: turning point of trends) (N·m/rad)",
                 summary.get("optimal_stiffness_nm_per_rad"), f"≈ {paper['turning_point_stiffness_nm_per_rad']:g}"])
    return html_table(("level", "metric", "ours", "Luo et al. 2022"), rows, numeric=(2, 3))


def _settings_table(settings: Mapping[str, Any]) -> str:
    rows = []
    for section, table in settings.items():
        if isinstance(table, Mapping):
            for key, value in table.items():
                rows.append([f"[{section}]", key, _fmt(value) if not isinstance(value, str) else value])
        else:
            rows.append(["", section, _fmt(table) if not isinstance(table, str) else table])
    return html_table(("section", "key", "value"), rows)


def _png_data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _optimum_text(summary: Mapping[str, Any]) -> str:
    grid = summary.get("stiffness_grid_nm_per_rad", {}) or {}
    j_opt = summary.get("optimal_stiffness_nm_per_rad")
    at_opt = summary.get("optimal_feasible_fraction")
    return (
        f"<p>Minimum total metabolic energy of the hip muscles at <b>J* = {'—' if j_opt is None else f'{float(j_opt):.4g}'} N·m/rad</b> "
        f"({_fmt(summary.get('optimal_metabolic_energy_j'))} J per cycle; {_fmt(summary.get('metabolic_change_percent'), 2)} % vs J = 0, "
        f"{_fmt(summary.get('metabolic_energy_j'))} J; best grid value {_fmt(summary.get('optimal_stiffness_grid_nm_per_rad'))} N·m/rad), "
        f"over the grid {_g(grid.get('start'))} … {_g(grid.get('stop'))} N·m/rad ({grid.get('n', '—')} values). "
        f"<b>Feasible fraction at the optimum: {_fmt(at_opt)}</b> (share of cycle samples the redistribution could "
        f"meet there: seed redistribution 0 ≤ a ≤ 1 for every muscle; static optimization: hip moment balanced within "
        f"bounds). Over the whole grid: {_fmt(summary.get('feasible_fraction'))} of the (stiffness, sample) points.</p>"
    )


def _explorer(payload: Mapping[str, Any]) -> list[str]:
    dec = payload.get("decimation", {})
    n, shown = dec.get("n_stiffness"), dec.get("n_stiffness_shown")
    k0 = int(payload.get("initial_index", 0))
    j0 = payload["stiffness"][k0]
    note = (f"<p class='note decimated' id='decimation-note'><b>Decimated to fit the page's size budget:</b> "
            f"{shown} of the sweep's {n} stiffnesses (every {dec.get('stiffness_stride')}th, with J = 0, the best grid "
            f"value and the ends) and {dec.get('n_cycle_shown')} of {dec.get('n_cycle')} cycle samples are shown; "
            f"results.nc holds them all. The energy-vs-stiffness chart uses the full grid.</p>"
            if dec.get("decimated") else
            f"<p class='note' id='decimation-note'>Every one of the sweep's {n} stiffnesses and {dec.get('n_cycle')} cycle "
            f"samples is shown (not decimated). Values are stored to 1/20000 of each quantity's peak.</p>")
    theta = payload.get("engagement_angle_deg")
    parts = [
        "<h2 id='explorer'>Explore the stiffness</h2>",
        f"<p class='note'>{html.escape(str(payload.get('redistribution', '')))} redistribution, engagement angle "
        f"θe = {_fmt(theta)}°. Move the slider (or focus it and use the arrow keys, Page Up/Down, Home/End) to a "
        "stiffness of the sweep's grid; every chart follows. Hover a chart for values with units; each chart has its "
        "data at the selected stiffness as a table below it. The shaded band is 35–65 % of the gait cycle.</p>",
        "<div class='controls' id='controls' role='group' aria-label='Stiffness and muscles'>",
        "<label for='stiffness'>Stiffness</label>",
        f"<input type='range' id='stiffness' min='0' max='{len(payload['stiffness']) - 1}' step='1' value='{k0}' "
        f"aria-valuetext='J = {_fmt(j0)} N·m/rad'>",
        f"<output id='stiffness-value' for='stiffness' aria-live='polite'>J = {_fmt(j0)} N·m/rad</output>",
        "<button type='button' id='prev' aria-label='previous stiffness'>◀</button>",
        "<button type='button' id='next' aria-label='next stiffness'>▶</button>",
        "<button type='button' id='to-optimum'>best grid stiffness</button>",
        "<label class='toggle'><input type='checkbox' id='fixed-axes'> same axes at every stiffness</label>",
        "<fieldset id='muscle-toggles'><legend>Muscles</legend></fieldset>",
        "<p id='selection-summary' aria-live='polite'></p>",
        "</div>",
        note,
        "<noscript><p class='note'>The interactive charts need JavaScript; the tables of this page hold the "
        "summary numbers, results.nc all of them.</p></noscript>",
        "<div class='charts' id='charts'></div>",
    ]
    if payload.get("design"):
        parts += ["<h2 id='design'>Design map</h2>", "<div id='design-map'></div>"]
    if payload.get("calibration"):
        parts += ["<h2 id='calibration'>Calibration fit</h2>", "<div class='charts' id='fit-charts'></div>"]
    return parts


def render_report(
    summary: Mapping[str, Any],
    payload: Mapping[str, Any] | None = None,
    *,
    parameters: Iterable[Mapping[str, Any]] = (),
    sections: Iterable[Section | tuple[str, str]] = (),
    title: str = DEFAULT_TITLE,
    figures: Mapping[str, str | Path] | None = None,
    captions: Mapping[str, str] | None = None,
) -> str:
    """The self-contained HTML report (no network request; script and style inlined).

    Parameters
    ----------
    summary : mapping
        summary.json as built by :func:`exotendon.report.build_summary`.
    payload : mapping, optional
        The interactive data, :func:`exotendon.report.report_payload` of the sweep (None or
        empty: a static page).
    parameters : iterable of mapping
        Rows of :func:`exotendon.report.parameter_rows`.
    sections : iterable of Section or (title, html)
        Extra static sections, placed after the fit metrics; their HTML is trusted.
    title : str
    figures : mapping, optional
        Figure stem → PNG path, embedded as base64 data URIs in a "Static figures" section (the
        study's report does not embed them: they are in ``figures/`` beside it).
    captions : mapping, optional
        Figure stem → caption.

    Returns
    -------
    str
        One HTML document; it references no external file.
    """
    data = summary.get("data", {}) or {}
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<meta http-equiv='Content-Security-Policy' content=\"{REPORT_CSP}\">",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>{html.escape(title)}</title><style>{_asset('report.css')}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p class='note'>exotendon {html.escape(str(summary.get('exotendon_version', '')))} — a "
        "reimplementation of Luo, Cai et al. (2022), Comput Intell Neurosci 2022:1987345, on real gait data.</p>",
        "<h2 id='optimum'>Optimum stiffness</h2>",
        _optimum_text(summary),
    ]
    if payload:
        parts += _explorer(payload)
    parts += [
        "<h2 id='fit'>Fit metrics: ours vs the paper</h2>",
        _fit_table(summary),
        "<p class='note'>The paper reports a single “r²” per curve without defining it; both the "
        "coefficient of determination and the squared Pearson correlation are shown beside it. Its "
        "activation RMSEs are printed in “Nm/kg” and read here as dimensionless. No dataset has "
        "iliopsoas EMG: its test activation is a published timing pattern.</p>",
        _emg_note(summary),
    ]
    for section in sections:
        sec = section if isinstance(section, Section) else Section(*section)
        parts.append(f"<h2 id='{html.escape(sec.anchor)}'>{html.escape(sec.title)}</h2>")
        parts.append(sec.html)
    if figures:
        captions = captions or {}
        parts.append("<h2 id='figures'>Static figures</h2>")
        for stem, path in figures.items():
            parts.append(
                f"<figure id='{html.escape(stem)}'><img alt='{html.escape(stem)}' src='{_png_data_uri(Path(path))}'>"
                f"<figcaption><b>{html.escape(stem)}</b>: {html.escape(captions.get(stem, ''))}</figcaption></figure>"
            )
    rows = list(parameters)
    parts.append("<h2 id='parameters'>Parameters</h2>")
    if rows:
        parts.append(html_table(
            ("group", "parameter", "value", "unit", "description", "source"),
            ([r.get("group", ""), r.get("name", ""), r.get("value"), r.get("unit", ""), r.get("doc", ""), r.get("source", "")]
             for r in rows),
            numeric=(2,),
        ))
    else:
        parts.append("<p class='note'>No parameter table available.</p>")
    parts.append("<h2 id='provenance'>Data provenance</h2>")
    parts.append(html_table(("item", "value"), ([k, v if isinstance(v, str) else _fmt(v)] for k, v in data.items())))
    parts.append("<h2 id='settings'>Settings</h2>")
    parts.append(_settings_table(summary.get("settings", {}) or {}))
    parts.append(f"<p class='note'>Paper values: {html.escape(PAPER_SOURCE)}.</p>")
    if payload:
        parts.append(f"<script type='application/json' id='report-data'>{payload_json(payload)}</script>")
        parts.append(f"<script>{_asset('report.js')}</script>")
    parts.append("</body></html>")
    return "\n".join(parts)
