"""Flags for EMG channels that are likely crosstalk, or that never fall silent (docs/emg.md).

Surface EMG over a small muscle picks up its neighbours (crosstalk). The classic case in gait is
rectus femoris, which lies between vastus lateralis and vastus medialis: its surface envelope
in early stance is likely low-level rectus activity plus crosstalk (Di Nardo & Fioretti 2013,
J Electromyogr Kinesiol 23:56). A channel is flagged when its envelope correlates with a
recorded anatomical neighbour's above a threshold (Pearson r) in one of the phase windows
(default the whole cycle and stance, 0-60 % GC). A channel whose minimum over the cycle is a
large fraction of its peak never falls silent: a baseline problem (offset, noise, or crosstalk),
flagged too.

Examples
--------
>>> import numpy as np
>>> t = np.arange(100) / 100
>>> vl = np.exp(-((t - 0.1) / 0.05) ** 2)
>>> rep = crosstalk_report({"Rectus-femoris": 0.3 + vl, "Vastus-lateralis": vl})
>>> rep.flagged
('rectus_femoris',)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import GaitDataError, ParameterError
from .settings import EmgSettings

__all__ = ["EMG_NEIGHBOURS", "CHANNEL_ALIASES", "canonical_channel", "CrosstalkPair", "CrosstalkReport",
           "crosstalk_report"]

#: Anatomical neighbours whose surface EMG can reach a muscle's electrode (canonical names).
#: rectus femoris lies on the anterior thigh between vastus lateralis and vastus medialis, with
#: tensor fasciae latae lateral to its origin; gluteus maximus borders gluteus medius superiorly
#: and covers the hamstrings' origin (biceps femoris) inferiorly; biceps femoris borders vastus
#: lateralis across the lateral intermuscular septum; the medial hamstrings border gracilis and
#: adductor magnus (recorded in neither shared dataset). Standard anatomy (e.g. Gray's Anatomy).
EMG_NEIGHBOURS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "rectus_femoris": ("vastus_lateralis", "vastus_medialis", "tensor_fasciae_latae"),
    "gluteus_maximus": ("gluteus_medius", "biceps_femoris"),
    "biceps_femoris": ("vastus_lateralis",),
    "medial_hamstrings": ("gracilis", "adductor_magnus"),
})

#: Spellings of channel names in the datasets -> canonical name (after lower-casing and
#: replacing "-" and spaces by "_").
CHANNEL_ALIASES: Mapping[str, str] = MappingProxyType({
    "hamstrings_lateralis": "biceps_femoris",
    "hamstrings_medialis": "medial_hamstrings",
    "semitendinosus": "medial_hamstrings",
    "vastus_medius": "vastus_medialis",
    "gluteus_medialis": "gluteus_medius",
})


def canonical_channel(name: str) -> str:
    """Canonical anatomical name of an EMG channel.

    Examples
    --------
    >>> canonical_channel("Hamstrings-lateralis"), canonical_channel("vastus_medius")
    ('biceps_femoris', 'vastus_medialis')
    """
    key = "_".join(str(name).strip().lower().replace("-", " ").split())
    return CHANNEL_ALIASES.get(key, key)


@dataclasses.dataclass(frozen=True)
class CrosstalkPair:
    """Pearson ``r`` of one channel with one neighbour in one phase window."""

    channel: str
    neighbour: str
    window: str
    start: float  #: window start [% GC]
    end: float  #: window end [% GC]
    r: float
    flagged: bool


@dataclasses.dataclass(frozen=True)
class CrosstalkReport:
    """Crosstalk and baseline flags of a gait's EMG channels, for the report.

    Attributes
    ----------
    pairs : tuple of CrosstalkPair
        Every (checked channel, recorded neighbour, window) with its ``r``.
    floors : mapping of str to float
        Each checked channel's cycle minimum over its peak [1] (before baseline removal).
    crosstalk : tuple of str
        Channels with a neighbour pair above the threshold.
    baseline : tuple of str
        Channels whose floor is above ``floor_threshold``.
    threshold, floor_threshold : float
        The thresholds used.
    """

    pairs: tuple[CrosstalkPair, ...]
    floors: Mapping[str, float]
    crosstalk: tuple[str, ...]
    baseline: tuple[str, ...]
    threshold: float
    floor_threshold: float

    @property
    def flagged(self) -> tuple[str, ...]:
        """Channels flagged for crosstalk or baseline, in check order."""
        return tuple(c for c in self.floors if c in self.crosstalk or c in self.baseline)

    def r(self, channel: str, neighbour: str, window: str = "cycle") -> float:
        """``r`` of a pair (canonical or dataset spelling)."""
        c, nb = canonical_channel(channel), canonical_channel(neighbour)
        for p in self.pairs:
            if (p.channel, p.neighbour, p.window) == (c, nb, window):
                return p.r
        raise KeyError(f"no pair {c!r} / {nb!r} in window {window!r}")

    def strongest(self, channel: str) -> CrosstalkPair | None:
        """The pair of largest ``r`` of a checked channel (any window), or None without a
        recorded neighbour."""
        c = canonical_channel(channel)
        pairs = [p for p in self.pairs if p.channel == c]
        return max(pairs, key=lambda p: p.r) if pairs else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (``Calibration.timeseries.attrs["emg_crosstalk"]``, docs/emg.md).

        Keys: ``checked`` (channels, check order), ``crosstalk`` and ``baseline`` (flagged
        channels), ``floors`` (min/peak [1]), ``max_r`` (largest r per channel with a
        neighbour), ``neighbours`` (the recorded neighbours of each checked channel),
        ``pairs`` (every pair: ``channel``, ``neighbour``, ``window``, ``start_percent``,
        ``end_percent`` [% GC], ``r``, ``flagged``), ``threshold``, ``floor_threshold``.

        Examples
        --------
        >>> import numpy as np
        >>> vl = np.exp(-((np.arange(100) / 100 - 0.1) / 0.05) ** 2)
        >>> d = crosstalk_report({"rectus_femoris": 0.3 + vl, "vastus_lateralis": vl}).to_dict()
        >>> d["crosstalk"], d["neighbours"], round(d["pairs"][0]["r"], 6)
        (['rectus_femoris'], {'rectus_femoris': ['vastus_lateralis']}, 1.0)
        """
        neighbours: dict[str, list[str]] = {c: [] for c in self.floors}
        for p in self.pairs:
            if p.neighbour not in neighbours[p.channel]:
                neighbours[p.channel].append(p.neighbour)
        return {
            "checked": list(self.floors),
            "crosstalk": list(self.crosstalk),
            "baseline": list(self.baseline),
            "floors": {k: float(v) for k, v in self.floors.items()},
            "max_r": {c: float(self.strongest(c).r) for c, nbs in neighbours.items() if nbs},
            "neighbours": neighbours,
            "pairs": [{"channel": p.channel, "neighbour": p.neighbour, "window": p.window,
                       "start_percent": float(p.start), "end_percent": float(p.end), "r": float(p.r),
                       "flagged": bool(p.flagged)} for p in self.pairs],
            "threshold": float(self.threshold),
            "floor_threshold": float(self.floor_threshold),
        }

    def summary(self) -> str:
        """A few lines for the report: every pair's r, each floor, and the flags."""
        lines = [f"EMG crosstalk (flag: r > {self.threshold:g} with a neighbour in a window):"]
        for p in self.pairs:
            mark = "  FLAG" if p.flagged else ""
            lines.append(f"  {p.channel} ~ {p.neighbour} [{p.window} {p.start:g}-{p.end:g} %]: r = {p.r:+.2f}{mark}")
        lines.append(f"EMG floor (cycle minimum / peak; flag above {self.floor_threshold:g}):")
        for c, f in self.floors.items():
            lines.append(f"  {c}: {f:.2f}" + ("  FLAG" if c in self.baseline else ""))
        return "\n".join(lines)


def crosstalk_report(
    channels: Mapping[str, Any],
    settings: EmgSettings | None = None,
    *,
    checked: Sequence[str] | None = None,
) -> CrosstalkReport:
    """Flag likely crosstalk and never-silent channels among a gait's EMG channels.

    Parameters
    ----------
    channels : mapping of str to array_like, shape (N,)
        *All* the gait's EMG envelopes on one cycle grid, including channels no model muscle
        uses (vastus lateralis ..., ``Gait.emg_auxiliary``), any units, names as in the
        dataset. A window where a channel is flat forms no pair (r undefined).
    settings : EmgSettings, optional
        ``crosstalk_threshold``, ``crosstalk_windows`` (% GC) and ``floor_threshold``.
    checked : sequence of str, optional
        The channels to check (those mapped to model muscles); default every channel that has
        neighbours in :data:`EMG_NEIGHBOURS`.

    Returns
    -------
    CrosstalkReport

    Raises
    ------
    GaitDataError
        Channels of different lengths, non-finite values, or a flat channel.
    ParameterError
        A ``checked`` name that is not among ``channels``.
    """
    s = EmgSettings() if settings is None else settings
    data: dict[str, np.ndarray] = {}
    for name, values in channels.items():
        arr = np.asarray(values, dtype=float)
        if arr.ndim != 1 or not np.all(np.isfinite(arr)):
            raise GaitDataError(
                f"EMG channel {name!r} has shape {arr.shape} or non-finite values; expected (N,) finite"
            )
        data[canonical_channel(name)] = arr
    lengths = {a.shape[0] for a in data.values()}
    if len(lengths) > 1:
        raise GaitDataError(f"EMG channels have lengths {sorted(lengths)}; expected one cycle grid")
    if checked is None:
        todo = [c for c in data if c in EMG_NEIGHBOURS]
    else:
        todo = [canonical_channel(c) for c in checked]
        missing = [c for c in todo if c not in data]
        if missing:
            raise ParameterError(f"checked channel {missing[0]!r} is not among the channels {sorted(data)}")
    n = next(iter(lengths)) if lengths else 0
    pct = 100.0 * np.arange(n) / max(n, 1)
    pairs, floors, cross, base = [], {}, [], []
    for c in todo:
        y = data[c]
        peak = float(y.max())
        if not peak > 0 or np.ptp(y) == 0:
            raise GaitDataError(f"EMG channel {c!r} is flat or never positive; expected an envelope")
        floors[c] = float(y.min()) / peak
        if floors[c] > s.floor_threshold:
            base.append(c)
        for nb in EMG_NEIGHBOURS.get(c, ()):
            if nb not in data:
                continue
            for wname, lo, hi in s.crosstalk_windows:
                sel = (pct >= lo) & (pct < hi) if hi < 100.0 else pct >= lo
                if np.ptp(y[sel]) == 0 or np.ptp(data[nb][sel]) == 0:
                    continue  # a flat window: r is undefined, no pair
                r = float(np.corrcoef(y[sel], data[nb][sel])[0, 1])
                hit = bool(r > s.crosstalk_threshold)
                pairs.append(CrosstalkPair(c, nb, wname, lo, hi, r, hit))
                if hit and c not in cross:
                    cross.append(c)
    return CrosstalkReport(tuple(pairs), MappingProxyType(floors), tuple(cross), tuple(base),
                           float(s.crosstalk_threshold), float(s.floor_threshold))
