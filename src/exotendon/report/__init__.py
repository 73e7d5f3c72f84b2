"""Summary (JSON/CSV) and the self-contained, interactive HTML report of a run; the paper's
reported numbers (docs/report.md).

- :mod:`~exotendon.report.summary`: the paper's numbers (:data:`PAPER_JOINT_R2` …,
  :func:`paper_reference`), summary.json (:func:`build_summary`), summary.csv
  (:func:`summary_rows`) and the parameter table (:func:`parameter_rows`);
- :mod:`~exotendon.report.payload`: :func:`report_payload`, the sweep Dataset (+ calibration
  time series, design map) as the page's JSON data, decimated to a byte budget;
- :mod:`~exotendon.report.page`: :func:`render_report`, the page (script and style are the
  package data files ``report/assets/report.js`` and ``report.css``, inlined);
- :mod:`~exotendon.report.sections`: the extension point for extra static sections;
- :mod:`~exotendon.report.emg_flags`: the EMG channel flags (summary ``emg_flags``, the CLI's
  line, the report's section).

Examples
--------
>>> paper_reference()["joint"]["r2"]
0.883
>>> # page = render_report(summary, report_payload(sweep, summary, timeseries=ts), parameters=rows)
"""

from __future__ import annotations

from .emg_flags import emg_flags_block, emg_flags_line
from .page import DEFAULT_TITLE, REPORT_CSP, Section, html_table, render_report
from .payload import DEFAULT_MAX_PAYLOAD_BYTES, PAYLOAD_FORMAT, decode, payload_json, report_payload
from .sections import SECTION_BUILDERS, extra_sections
from .summary import (
    PAPER_JOINT_R2,
    PAPER_JOINT_RMSE_NM_PER_KG,
    PAPER_METABOLIC_ENERGY_J,
    PAPER_METABOLIC_ENERGY_SD_J,
    PAPER_MUSCLE_R2,
    PAPER_MUSCLE_RMSE,
    PAPER_SOURCE,
    PAPER_TURNING_POINT_NM_PER_RAD,
    SUMMARY_CSV_COLUMNS,
    build_summary,
    paper_reference,
    parameter_rows,
    summary_csv_columns,
    summary_json_text,
    summary_rows,
)

__all__ = [
    "PAPER_SOURCE", "PAPER_JOINT_R2", "PAPER_JOINT_RMSE_NM_PER_KG", "PAPER_MUSCLE_R2", "PAPER_MUSCLE_RMSE",
    "PAPER_METABOLIC_ENERGY_J", "PAPER_METABOLIC_ENERGY_SD_J", "PAPER_TURNING_POINT_NM_PER_RAD",
    "paper_reference", "build_summary", "summary_rows", "SUMMARY_CSV_COLUMNS", "summary_csv_columns",
    "parameter_rows", "summary_json_text", "render_report", "Section", "html_table", "REPORT_CSP", "DEFAULT_TITLE",
    "report_payload", "payload_json", "decode", "PAYLOAD_FORMAT", "DEFAULT_MAX_PAYLOAD_BYTES",
    "SECTION_BUILDERS", "extra_sections", "emg_flags_block", "emg_flags_line",
]
