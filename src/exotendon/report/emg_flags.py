"""The EMG channel flags of a study: summary.json ``emg_flags``, the CLI's line, the report note.

The calibration checks every measured EMG channel a model muscle uses against the recorded
anatomical neighbours (``Gait.emg`` and ``Gait.emg_auxiliary``, :func:`exotendon.emg.crosstalk_report`)
and records the result as JSON in ``Calibration.timeseries.attrs["emg_crosstalk"]`` ("{}" when no
EMG was used). This module turns that record into what the user sees (docs/emg.md, docs/report.md):

- :func:`emg_flags_block`: summary.json's ``emg_flags`` (None without a check);
- :func:`emg_flags_line`: one line for the command line when something is flagged;
- :func:`emg_flags_section`: the report's "EMG channel flags" section (a section builder of
  :data:`exotendon.report.SECTION_BUILDERS`).

Examples
--------
>>> record = {"checked": ["rectus_femoris"], "crosstalk": ["rectus_femoris"], "baseline": [],
...           "floors": {"rectus_femoris": 0.15}, "neighbours": {"rectus_femoris": ["vastus_lateralis"]},
...           "pairs": [{"channel": "rectus_femoris", "neighbour": "vastus_lateralis", "window": "stance",
...                      "start_percent": 0.0, "end_percent": 60.0, "r": 0.92, "flagged": True}],
...           "threshold": 0.8, "floor_threshold": 0.25}
>>> block = flags_from_record(record)
>>> block["crosstalk"]["rectus_femoris"]["neighbour"], block["flagged"]
('vastus_lateralis', ['rectus_femoris'])
>>> emg_flags_line({"emg_flags": block})
'EMG flags: rectus_femoris follows vastus_lateralis (r = 0.92 in stance 0-60 % GC: likely crosstalk); see report.html'
"""

from __future__ import annotations

import html
import json
from typing import TYPE_CHECKING, Any, Mapping, Optional

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

    from .page import Section

__all__ = ["EMG_FLAGS_TITLE", "flags_from_record", "emg_flags_block", "emg_flags_line", "emg_flags_section"]

#: Title of the report section.
EMG_FLAGS_TITLE = "EMG channel flags: crosstalk and baseline"


def flags_from_record(record: Mapping[str, Any]) -> Optional[dict[str, Any]]:
    """summary.json's ``emg_flags`` from a crosstalk record (``CrosstalkReport.to_dict``).

    Returns
    -------
    dict or None
        None for an empty record (no EMG, nothing checked). Otherwise ``checked`` (channels),
        ``flagged`` (channels with any flag), ``crosstalk`` (flagged channel → its strongest
        flagged pair: ``neighbour``, ``r``, ``window``, ``start_percent``, ``end_percent``),
        ``baseline`` (flagged channel → floor, min/peak [1]), ``floors`` (every checked channel
        [1]), ``neighbours`` (checked channel → recorded neighbours: an empty list means the
        channel could not be checked for crosstalk), ``threshold`` (r) and ``floor_threshold``.
    """
    if not record or not record.get("checked"):
        return None
    crosstalk = {}
    for channel in record.get("crosstalk", []):
        hits = [p for p in record.get("pairs", []) if p["channel"] == channel and p["flagged"]]
        if hits:
            best = max(hits, key=lambda p: p["r"])
            crosstalk[channel] = {k: best[k] for k in ("neighbour", "r", "window", "start_percent", "end_percent")}
    floors = {k: float(v) for k, v in record.get("floors", {}).items()}
    baseline = {c: floors[c] for c in record.get("baseline", []) if c in floors}
    checked = list(record["checked"])
    return {
        "checked": checked,
        "flagged": [c for c in checked if c in crosstalk or c in baseline],
        "crosstalk": crosstalk,
        "baseline": baseline,
        "floors": floors,
        "neighbours": {c: list(v) for c, v in record.get("neighbours", {}).items()},
        "threshold": record.get("threshold"),
        "floor_threshold": record.get("floor_threshold"),
    }


def emg_flags_block(timeseries: "xr.Dataset | None") -> Optional[dict[str, Any]]:
    """summary.json's ``emg_flags`` from a calibration time series (None without the record,
    an unreadable one, or no EMG)."""
    text = None if timeseries is None else timeseries.attrs.get("emg_crosstalk")
    if not text:
        return None
    try:
        record = json.loads(text) if isinstance(text, str) else dict(text)
    except (TypeError, ValueError):
        return None
    return flags_from_record(record) if isinstance(record, Mapping) else None


def emg_flags_line(summary: Mapping[str, Any]) -> str:
    """One line naming the flagged EMG channels of summary.json ("" when none is flagged)."""
    block = summary.get("emg_flags") or {}
    parts = []
    for channel in block.get("flagged", []):
        bits = []
        pair = block.get("crosstalk", {}).get(channel)
        if pair:
            bits.append(f"follows {pair['neighbour']} (r = {pair['r']:.2f} in {pair['window']} "
                        f"{pair['start_percent']:g}-{pair['end_percent']:g} % GC: likely crosstalk)")
        floor = block.get("baseline", {}).get(channel)
        if floor is not None:
            bits.append(f"never falls below {100 * floor:.0f} % of its peak (baseline)")
        parts.append(f"{channel} " + " and ".join(bits))
    return ("EMG flags: " + "; ".join(parts) + "; see report.html") if parts else ""


def emg_flags_section(sweep: Any, summary: Mapping[str, Any], timeseries: Any = None) -> Optional["Section"]:
    """The report's note on the EMG channel flags of summary ``emg_flags`` (None without a check).

    Examples
    --------
    >>> s = {"emg_flags": {"checked": ["gluteus_maximus"], "flagged": ["gluteus_maximus"], "crosstalk": {},
    ...      "baseline": {"gluteus_maximus": 0.40}, "floors": {"gluteus_maximus": 0.40},
    ...      "neighbours": {"gluteus_maximus": []}, "threshold": 0.8, "floor_threshold": 0.25}}
    >>> "no recorded neighbour" in emg_flags_section(None, s).html
    True
    >>> emg_flags_section(None, {"emg_flags": None}) is None
    True
    """
    from .page import Section, html_table  # here: page imports summary, which imports this module

    block = summary.get("emg_flags")
    if not block:
        return None
    thr, floor_thr = block.get("threshold"), block.get("floor_threshold")
    rows = []
    for channel in block.get("checked", []):
        pair = block.get("crosstalk", {}).get(channel)
        neighbours = block.get("neighbours", {}).get(channel, [])
        if pair:
            cross = f"yes: {pair['neighbour']}, r = {pair['r']:.2f} ({pair['window']} " \
                    f"{pair['start_percent']:g}–{pair['end_percent']:g} % GC)"
        elif neighbours:
            cross = "no (checked against " + ", ".join(neighbours) + ")"
        else:
            cross = "not checked: no recorded neighbour"
        floor = block.get("floors", {}).get(channel)
        base = "yes" if channel in block.get("baseline", {}) else "no"
        rows.append([channel.replace("_", " "), cross, floor, base])
    flagged = block.get("flagged", [])
    lead = (f"<p class='note'><b>Flagged: {html.escape(', '.join(flagged))}.</b> " if flagged
            else "<p class='note'>No EMG channel is flagged. ")
    body = (
        lead + "Each measured EMG channel a model muscle uses is compared with the recorded anatomical "
        f"neighbours (Pearson r above {html.escape(str(thr))} in a phase window: likely crosstalk) and with "
        f"its own floor (cycle minimum above {html.escape(str(floor_thr))} of its peak: it never falls silent). "
        "A flag asks for inspection; it does not change the calibration (docs/emg.md).</p>"
        + html_table(("channel", "crosstalk with a neighbour", "floor (min/peak)", "baseline flag"), rows, numeric=(2,))
    )
    return Section(EMG_FLAGS_TITLE, body)
