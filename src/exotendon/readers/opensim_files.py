"""Readers of OpenSim ``.sto``/``.mot`` files: coordinates, inverse-dynamics moments and EMG.

:class:`OpenSimFiles` names the files of one trial; :func:`read_opensim` reads one heel-strike
window of them onto the cycle grid (docs/data.md).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import GaitDataError
from ..gait import Gait
from ..numerics import cycle_grid
from ._common import (
    Table,
    angle_to_rad,
    as_emg_map,
    auxiliary_envelopes,
    check_finite,
    check_increasing,
    checked_window,
    emg_envelope,
    knee_sign_auto,
    read_sto,
    window_samples,
)
from .plausibility import DIVIDED_BY_MASS, check_moment, check_stride_time
from .settings import DataSettings, emg_map_dict

__all__ = ["OpenSimFiles", "read_opensim", "read_emg_channels", "EmgChannels", "table_time", "table_columns",
           "OPENSIM_EMG_MAP"]

#: EMG channels used per muscle in OpenSim EMG files (rajagopal2016 naming). Hamstrings = mean of
#: medial_hamstrings and biceps_femoris, each first scaled to peak 1 within the cycle.
OPENSIM_EMG_MAP: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "iliopsoas": ("iliopsoas",),
        "rectus_femoris": ("rectus_femoris",),
        "gluteus_maximus": ("gluteus_maximus",),
        "hamstrings": ("medial_hamstrings", "biceps_femoris"),
    }
)


@dataclasses.dataclass(frozen=True)
class OpenSimFiles:
    """The OpenSim files of one trial for ``read_gait(..., kind="opensim")``.

    Parameters
    ----------
    coordinates : path
        ``.sto``/``.mot`` of generalized coordinates (inverse kinematics), with ``inDegrees``.
    moments : path, optional
        Inverse-dynamics generalized forces (``*_moment`` columns, N·m). If None, the
        coordinates file must also hold the moment columns.
    emg : path, optional
        EMG envelopes (``.sto``), one column per channel.

    Examples
    --------
    >>> files = OpenSimFiles("coordinates.sto", "id_walk.sto", emg="electromyography.sto")
    >>> files.emg
    'electromyography.sto'
    """

    coordinates: str | Path
    moments: str | Path | None = None
    emg: str | Path | None = None

    @classmethod
    def from_mapping(cls, files: Mapping[str, Any]) -> OpenSimFiles:
        """From ``{"coordinates": …, "moments": …, "emg": …}``; unknown keys raise."""
        unknown = [k for k in files if k not in ("coordinates", "moments", "emg")]
        if unknown:
            raise GaitDataError(
                f"OpenSim file set has key {unknown[0]!r}; expected 'coordinates', 'moments', 'emg'"
            )
        if "coordinates" not in files:
            raise GaitDataError("OpenSim file set has no 'coordinates' entry; expected a .sto/.mot path")
        return cls(files["coordinates"], files.get("moments"), files.get("emg"))


def table_time(table: Table) -> np.ndarray:
    """The ``time`` column of an OpenSim table [s], checked finite and strictly increasing."""
    time = table.column("time", "time in s")
    check_finite(table.path, "time", time)
    check_increasing(table.path, "time", time)
    return time


def table_columns(table: Table, names: Sequence[str], what: str) -> np.ndarray:
    """Columns ``names`` of an OpenSim table stacked ``(len(names), rows)``, checked finite."""
    cols = np.stack([table.column(n, what) for n in names])
    for n, c in zip(names, cols):
        check_finite(table.path, n, c)
    return cols


@dataclasses.dataclass(frozen=True)
class EmgChannels:
    """What :func:`read_emg_channels` returns: one cycle of an EMG file on the gait grid.

    Attributes
    ----------
    emg : dict of str to ndarray (N,)
        Envelope of each model muscle [1] (clipped at 0, scaled to peak 1 in the cycle).
    source : dict of str to str
        Where each muscle's envelope came from (file, columns, window, processing).
    auxiliary : dict of str to ndarray (N,)
        The file's other channels, processed the same way, keyed by lower-case column name:
        ``Gait.emg_auxiliary`` (the crosstalk check).
    """

    emg: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    source: dict[str, str] = dataclasses.field(default_factory=dict)
    auxiliary: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)


def read_emg_channels(
    emg_path: str | Path,
    t_start: float,
    t_end: float,
    emg_map: Mapping[str, str | Sequence[str]] | None,
    n_samples: int,
    label: str,
) -> EmgChannels:
    """EMG channels over one window on the grid (clipped at 0, scaled to peak 1 in the cycle), and
    the file's other channels, as an :class:`EmgChannels`.

    ``auxiliary`` holds every column that is not mapped alone to a model muscle (vastus
    lateralis, gluteus medius, the hamstrings' parts …), over the same window, processed the
    same way (clipped at 0, scaled to peak 1 within the cycle), keyed by the lower-case column
    name: the ``Gait.emg_auxiliary`` of the crosstalk check.
    """
    table = read_sto(emg_path, "EMG file")
    time = table_time(table)
    if emg_map is None:
        mapping = {m: cols for m, cols in OPENSIM_EMG_MAP.items() if all(c in table.names for c in cols)}
    else:
        mapping = as_emg_map(emg_map)
    emg, source = {}, {}
    phase = cycle_grid(n_samples)
    for muscle, cols in mapping.items():
        raw = table_columns(table, cols, f"EMG of {muscle}")
        chans = window_samples(table.path, time, raw, t_start, t_end, phase, what="EMG cycle window")
        emg[muscle] = emg_envelope(list(chans), [f"{table.path}: column {c!r}" for c in cols])
        how = cols[0] if len(cols) == 1 else "mean of " + " and ".join(cols) + " (each scaled to peak 1)"
        source[muscle] = (
            f"measured: {label} {how}, {t_start:g}-{t_end:g} s, clipped at 0, scaled to peak 1 within the cycle"
        )
    singles = [cols[0] for cols in mapping.values() if len(cols) == 1]
    others = [n for n in table.names if n != "time" and n not in singles]
    aux: dict[str, np.ndarray] = {}
    if others:
        raw = np.stack([table.column(n) for n in others])
        finite = np.all(np.isfinite(raw), axis=1)  # a channel with a gap is left out, never an error
        kept, chans = [n for n, ok in zip(others, finite) if ok], []
        try:
            if kept:
                chans = window_samples(table.path, time, raw[finite], t_start, t_end, phase, what="EMG cycle window")
        except GaitDataError:  # a window the file does not cover: no auxiliary channels (the model ones raise)
            kept = []
        aux = auxiliary_envelopes(dict(zip(kept, chans)), singles, taken=list(emg))
    return EmgChannels(emg=emg, source=source, auxiliary=aux)


def read_opensim(files: OpenSimFiles, settings: DataSettings) -> Gait:
    """Read one cycle from OpenSim coordinates + inverse-dynamics moments (+ EMG) files.

    The cycle is ``settings.window`` (heel-strike times [s]; None: the whole file), moments
    are divided by ``settings.mass`` (required), the leg is ``settings.reader.side`` and the
    knee sign is detected from the data unless ``settings.reader.knee_sign`` is given. The EMG
    file's columns not mapped alone to a model muscle go to ``Gait.emg_auxiliary``
    (:func:`read_emg_channels`). Use :func:`exotendon.readers.read_gait`.

    Examples
    --------
    >>> s = DataSettings(window=(0.45, 1.5945), mass=85.07)
    >>> g = read_opensim(OpenSimFiles("coordinates.sto", "id_walk.sto"), s)  # doctest: +SKIP
    """
    window, mass, height, emg_map = settings.window, settings.mass, settings.reader.height, emg_map_dict(settings)
    side, n_samples = settings.reader.side, settings.reader.n_samples
    stride_time, knee_sign = settings.reader.stride_time, settings.reader.knee_sign
    coords = read_sto(files.coordinates, "OpenSim coordinates file")
    moments = coords if files.moments is None else read_sto(files.moments, "OpenSim moments file")
    if coords.in_degrees is None:
        raise GaitDataError(f"{coords.path}: no 'inDegrees=yes/no' header line; expected the angle unit")
    tq, tm = table_time(coords), table_time(moments)
    if mass is None:
        raise GaitDataError(f"{moments.path}: moments are in N·m; expected mass= (kg) to normalize to N·m/kg")
    if window is None:
        window = (float(tq[0]), float(tq[-1]))
    t0, t1 = checked_window(window)
    for tab, tt in ((coords, tq), (moments, tm)):
        dt = float(np.median(np.diff(tt)))
        if t0 < tt[0] - 0.5 * dt or t1 > tt[-1] + 0.5 * dt:
            raise GaitDataError(
                f"{tab.path}: window {t0:g}–{t1:g} s lies outside the data {tt[0]:g}–{tt[-1]:g} s; "
                f"expected heel strikes inside the file"
            )
    if stride_time is not None and not math.isclose(stride_time, t1 - t0, rel_tol=1e-6):
        raise GaitDataError(
            f"read_gait: stride_time={stride_time} s disagrees with the window length {t1 - t0:.6g} s; "
            f"expected None or the same value"
        )
    phase = cycle_grid(n_samples)
    hip_c, knee_c = f"hip_flexion_{side}", f"knee_angle_{side}"
    q_raw = table_columns(coords, [hip_c, knee_c], "coordinate")
    ang = window_samples(coords.path, tq, q_raw, t0, t1, phase)
    where = f"inDegrees={'yes' if coords.in_degrees else 'no'}"
    raw_window = (tq >= t0) & (tq <= t1)
    raw_angles = q_raw[:, raw_window]
    for name, raw in zip((hip_c, knee_c), raw_angles):  # unit plausibility on the raw values
        angle_to_rad(coords.path, name, raw, bool(coords.in_degrees), where)
    if coords.in_degrees:
        ang = np.deg2rad(ang)
    sign = knee_sign_auto(ang[1]) if knee_sign is None else knee_sign
    m_names = [f"hip_flexion_{side}_moment"]
    if f"knee_angle_{side}_moment" in moments.names:
        m_names.append(f"knee_angle_{side}_moment")
    m_raw = table_columns(moments, m_names, "moment")
    mom = window_samples(moments.path, tm, m_raw, t0, t1, phase) / mass
    check_stride_time(coords.path, t1 - t0, f"the window {t0:g}-{t1:g} s" if settings.window is not None
                      else f"the whole file {t0:g}-{t1:g} s, no window given")
    for name, values, joint in zip(m_names, mom, ("hip", "knee")):
        check_moment(moments.path, name, values, source=DIVIDED_BY_MASS, mass=mass, joint=joint)
    channels = EmgChannels()
    if files.emg is not None:
        channels = read_emg_channels(files.emg, t0, t1, emg_map, n_samples, Path(files.emg).name)
    emg, source, aux = channels.emg, channels.source, channels.auxiliary
    provenance = (
        f"OpenSim files {Path(files.coordinates).name}"
        + (f" + {Path(files.moments).name}" if files.moments is not None else "")
        + (f" + {Path(files.emg).name}" if files.emg is not None else "")
        + f", side {side}, window {t0:g}-{t1:g} s, knee sign {sign:+d}, mass {mass:g} kg"
    )
    return Gait(
        phase, t1 - t0, ang[0], sign * ang[1], mom[0], sign * mom[1] if len(m_names) > 1 else None,
        emg=emg, emg_source=source, mass=mass, height=height, provenance=provenance, emg_auxiliary=aux,
    )

