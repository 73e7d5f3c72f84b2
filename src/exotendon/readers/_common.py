"""Low-level parsers and cycle-normalization helpers shared by the readers of this package.

Nothing here is public API: :func:`exotendon.readers.read_gait` is. This module turns files
into plain labelled tables (:class:`Table`) and turns time series into samples on the periodic
gait-cycle grid (docs/data.md). Every failure raises :class:`~exotendon.errors.GaitDataError` with a
one-line message naming the file, the column or row, what was found and what was expected.
"""

from __future__ import annotations

import dataclasses
import io
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._files import refuse_special_file
from ..errors import ExotendonError, GaitDataError
from ..gait import MAX_ABS_ANGLE_RAD, MIN_SAMPLES
from ..names import MUSCLES

__all__: list[str] = []  # internals of exotendon.readers

#: Header units of an angle column in degrees / radians, and of a moment column per kg / absolute.
DEG_UNITS = ("deg", "degree", "degrees", "°")
RAD_UNITS = ("rad", "radian", "radians")
MOMENT_PER_KG = ("n*m/kg", "n·m/kg", "nm/kg", "n m/kg", "n.m/kg")
MOMENT_ABS = ("n*m", "n·m", "nm", "n m", "n.m")
#: Smallest peak-to-peak hip angle of a walking cycle, in degrees. Walking hip excursion is
#: ≈ 40–45° (e.g. Winter 2009; 44.8° in falisse2019, 43.8° in rajagopal2016), so a column
#: labelled degrees with a range below this is almost certainly radians mislabelled.
MIN_HIP_RANGE_DEG = 5.0


@dataclasses.dataclass(frozen=True)
class Table:
    """A parsed numeric table: column names, float data ``(rows, columns)``, header info."""

    path: Path
    names: tuple[str, ...]
    data: np.ndarray
    units: tuple[str, ...] = ()
    metadata: Mapping[str, str] = dataclasses.field(default_factory=dict)
    in_degrees: bool | None = None

    def column(self, name: str, what: str = "") -> np.ndarray:
        """Column ``name``; a missing column raises with the list of what is there."""
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            shown = ", ".join(self.names[:12]) + (" …" if len(self.names) > 12 else "")
            raise GaitDataError(
                f"{self.path}: column {name!r}{' (' + what + ')' if what else ''} not found; "
                f"found columns: {shown}"
            ) from None


def require_file(path: str | Path, role: str = "gait file") -> Path:
    """``Path(path)`` (``~`` expanded) if it is an existing regular file, else
    :class:`GaitDataError` (a FIFO or a device is refused without reading it)."""
    p = Path(path).expanduser()
    try:
        refuse_special_file(p, role)
    except ExotendonError as exc:
        raise GaitDataError(str(exc)) from None
    if not p.is_file():
        raise GaitDataError(f"{p}: {role} not found; expected an existing file")
    return p


def check_finite(path: Path, name: str, values: np.ndarray, row0: int = 1) -> None:
    """Raise naming the first non-finite row of column ``name``."""
    bad = ~np.isfinite(values)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise GaitDataError(
            f"{path}: column {name!r} data row {i + row0} is {float(values[i])}; expected a finite number"
        )


def check_increasing(path: Path, name: str, values: np.ndarray, row0: int = 1) -> None:
    """Raise naming the first row where column ``name`` does not increase strictly."""
    d = np.diff(values)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0)) + 1
        raise GaitDataError(
            f"{path}: column {name!r} data row {i + row0} is {values[i]:.6g} after {values[i - 1]:.6g}; "
            f"expected strictly increasing values"
        )


# --------------------------------------------------------------------------------------
# OpenSim .sto / .mot
# --------------------------------------------------------------------------------------


def short_opensim_name(name: str) -> str:
    """``/jointset/hip_r/hip_flexion_r/value`` → ``hip_flexion_r``; plain names unchanged."""
    if "/" not in name:
        return name
    parts = [p for p in name.split("/") if p]
    if len(parts) >= 2 and parts[-1] in ("value", "speed", "activation"):
        return parts[-2]
    return parts[-1]


def read_sto(path: str | Path, role: str = "OpenSim file") -> Table:
    """Parse an OpenSim ``.sto``/``.mot`` table (header up to ``endheader``, tab-separated names).

    Path-style column names are shortened with :func:`short_opensim_name`. The header's
    ``nColumns`` is not trusted (it is wrong in rajagopal2016 ``coordinates.sto``); the
    column-name line is.
    """
    p = require_file(path, role)
    try:
        lines = p.read_text(encoding="utf-8-sig", errors="replace").splitlines()
    except OSError as exc:
        raise GaitDataError(f"{p}: cannot read ({exc}); expected a readable text file") from None
    end = next((i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader"), None)
    if end is None:
        raise GaitDataError(f"{p}: no 'endheader' line; expected an OpenSim .sto/.mot header")
    metadata: dict[str, str] = {}
    for ln in lines[:end]:
        if "=" in ln:
            k, v = ln.split("=", 1)
            metadata[k.strip()] = v.strip()
    in_degrees = None
    if "inDegrees" in metadata:
        flag = metadata["inDegrees"].lower()
        if flag not in ("yes", "no"):
            raise GaitDataError(f"{p}: inDegrees={metadata['inDegrees']!r}; expected 'yes' or 'no'")
        in_degrees = flag == "yes"
    if end + 1 >= len(lines):
        raise GaitDataError(f"{p}: no column-name line after 'endheader'; expected column names")
    header = lines[end + 1]
    raw_names = header.split("\t") if "\t" in header else header.split()
    names = tuple(short_opensim_name(n.strip()) for n in raw_names)
    rows = [ln for ln in lines[end + 2 :] if ln.strip()]
    data = _parse_rows(p, rows, len(names), sep=None, row0=end + 3)
    return Table(p, names, data, metadata=metadata, in_degrees=in_degrees)


def _parse_rows(path: Path, rows: Sequence[str], ncol: int, sep: str | None, row0: int) -> np.ndarray:
    """Rows of text → float array; a wrong field count or a non-number names its line."""
    if not rows:
        raise GaitDataError(f"{path}: no data rows after the header; expected one row per sample")
    try:  # fast path: numpy's C parser
        out = np.loadtxt(io.StringIO("\n".join(rows)), delimiter=sep, ndmin=2, dtype=float)
        if out.shape[1] == ncol:
            return out
    except ValueError:
        pass
    # slow path, only to name the offending line
    out = np.empty((len(rows), ncol))
    for i, ln in enumerate(rows):
        fields = ln.split(sep)
        if len(fields) != ncol:
            raise GaitDataError(
                f"{path}: line {row0 + i} has {len(fields)} fields; expected {ncol} (one per column)"
            )
        try:
            out[i] = [float(f) for f in fields]
        except ValueError:
            raise GaitDataError(
                f"{path}: line {row0 + i} holds a non-number ({ln.strip()[:60]!r}); expected numbers"
            ) from None
    raise GaitDataError(f"{path}: rows do not form a table of {ncol} columns; expected one value per column")


# --------------------------------------------------------------------------------------
# exotendon CSV
# --------------------------------------------------------------------------------------

#: Metadata keys read from ``# key: value`` lines; other comment lines are free text.
CSV_METADATA_KEYS = ("mass", "height", "stride_time", "provenance", "subject", "side")
_META_RE = re.compile(r"^#\s*([a-z][a-z0-9_]*(?:\.[a-z0-9_]+)?)\s*:\s*(.*?)\s*$")
_COL_RE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*$")


def read_csv(path: str | Path) -> Table:
    """Parse the exotendon gait CSV (docs/data.md): ``# key: value`` lines, ``name [unit]`` header."""
    p = require_file(path, "gait CSV file")
    try:
        lines = p.read_text(encoding="utf-8-sig").splitlines()  # a spreadsheet's "CSV UTF-8" starts with a BOM
    except (OSError, UnicodeDecodeError) as exc:
        raise GaitDataError(f"{p}: cannot read ({exc}); expected a UTF-8 text file") from None
    metadata: dict[str, str] = {}
    header_at = None
    for i, ln in enumerate(lines):
        s = ln.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _META_RE.match(s)
            if m and (m.group(1) in CSV_METADATA_KEYS or m.group(1).startswith("emg_source.")):
                metadata[m.group(1)] = m.group(2)
            continue
        header_at = i
        break
    if header_at is None:
        raise GaitDataError(f"{p}: no header row; expected a line like 'percent_gc [%],hip_angle [deg],…'")
    names, units = [], []
    for j, cell in enumerate(lines[header_at].split(",")):
        m = _COL_RE.match(cell)
        if not m:
            raise GaitDataError(
                f"{p}: header cell {j + 1} is {cell.strip()!r}; expected 'name [unit]', e.g. 'hip_angle [deg]'"
            )
        names.append(m.group(1))
        units.append((m.group(2) or "").strip())
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise GaitDataError(f"{p}: column {dup!r} appears twice in the header; expected unique names")
    rows = [ln for ln in lines[header_at + 1 :] if ln.strip() and not ln.lstrip().startswith("#")]
    data = _parse_rows(p, rows, len(names), sep=",", row0=header_at + 2)
    return Table(p, tuple(names), data, units=tuple(units), metadata=metadata)


def metadata_float(path: Path, metadata: Mapping[str, str], key: str) -> float | None:
    """``float(metadata[key])`` (unit words after the number are allowed), or None if absent."""
    if key not in metadata:
        return None
    text = metadata[key].split()[0] if metadata[key].split() else ""
    try:
        value = float(text)
    except ValueError:
        raise GaitDataError(
            f"{path}: metadata '{key}: {metadata[key]}' is not a number; expected e.g. '{key}: 1.05'"
        ) from None
    if not math.isfinite(value) or value <= 0:
        raise GaitDataError(f"{path}: metadata '{key}' = {value}; expected a positive number")
    return value


# --------------------------------------------------------------------------------------
# Angle units
# --------------------------------------------------------------------------------------


def angle_to_rad(path: Path, name: str, values: np.ndarray, in_degrees: bool, where: str) -> np.ndarray:
    """Convert an angle column to rad, refusing degrees that look like radians and vice versa.

    ``where`` says where the unit came from (e.g. "header unit [deg]" or "inDegrees=no").
    """
    if in_degrees:
        peak = float(np.max(np.abs(values)))
        if peak <= MAX_ABS_ANGLE_RAD and float(np.ptp(values)) < MIN_HIP_RANGE_DEG:
            raise GaitDataError(
                f"{path}: column {name!r} is labelled degrees ({where}) but spans only "
                f"{np.min(values):.3g} to {np.max(values):.3g}; these look like radians "
                f"(expected a walking range of tens of degrees)"
            )
        return np.deg2rad(values)
    peak = float(np.max(np.abs(values)))
    if peak > MAX_ABS_ANGLE_RAD:
        raise GaitDataError(
            f"{path}: column {name!r} is labelled radians ({where}) but reaches {peak:.3g}; "
            f"these look like degrees (expected |angle| <= pi rad)"
        )
    return np.asarray(values, dtype=float)


# --------------------------------------------------------------------------------------
# Cycle normalization
# --------------------------------------------------------------------------------------


#: Largest gap between consecutive samples of a cycle (wrapping around), fraction of the cycle.
#: Beyond this the periodic spline would invent a large part of the cycle.
MAX_PHASE_GAP = 0.1


def check_coverage(path: Path, phase: np.ndarray) -> None:
    """Raise if the samples leave a gap larger than :data:`MAX_PHASE_GAP` of the cycle."""
    gaps = np.diff(np.append(phase, phase[0] + 1.0))
    k = int(np.argmax(gaps))
    if gaps[k] > MAX_PHASE_GAP:
        raise GaitDataError(
            f"{path}: no samples between {100 * phase[k]:.4g} % and {100 * (phase[k] + gaps[k]) % 100:.4g} % "
            f"of the cycle; expected samples over the whole cycle (gaps <= {100 * MAX_PHASE_GAP:g} %)"
        )


def checked_window(window: Any) -> tuple[float, float]:
    """``(start, end)`` [s] of a cycle window, or the historical read_gait error for a window that
    is not a pair of finite, increasing times.

    Examples
    --------
    >>> checked_window([0.45, 1.5945])
    (0.45, 1.5945)
    """
    try:
        t0, t1 = (float(w) for w in window)
    except (TypeError, ValueError):
        raise GaitDataError(
            f"read_gait: window = {window!r}; expected (start, end) heel-strike times in s"
        ) from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise GaitDataError(f"read_gait: window = {window!r}; expected finite start < end in s")
    return t0, t1


def window_samples(
    path: Path,
    time: np.ndarray,
    values: np.ndarray,
    t_start: float,
    t_end: float,
    phase: np.ndarray,
    *,
    what: str = "cycle window",
) -> np.ndarray:
    """Values ``(..., rows)`` at times ``t_start + phase·(t_end − t_start)``, cubic interpolation.

    The data must cover every requested time (within half a sample interval, no
    extrapolation beyond that) and hold at least :data:`MIN_SAMPLES` rows in the window.
    """
    time = np.asarray(time, dtype=float)
    targets = t_start + np.asarray(phase) * (t_end - t_start)
    dt = float(np.median(np.diff(time))) if time.size > 1 else 0.0
    lo, hi = float(targets.min()), float(targets.max())
    if lo < time[0] - 0.5 * dt or hi > time[-1] + 0.5 * dt:
        raise GaitDataError(
            f"{path}: {what} {t_start:.6g}–{t_end:.6g} s needs data over {lo:.6g}–{hi:.6g} s but the "
            f"file covers {time[0]:.6g}–{time[-1]:.6g} s; expected a window inside the data"
        )
    inside = int(np.count_nonzero((time >= lo - 1e-12) & (time <= hi + 1e-12)))
    if inside < MIN_SAMPLES:
        raise GaitDataError(
            f"{path}: {what} {t_start:.6g}–{t_end:.6g} s holds {inside} samples; "
            f"expected at least {MIN_SAMPLES}"
        )
    from scipy.interpolate import CubicSpline  # here: scipy.interpolate only where a window is resampled

    spline = CubicSpline(time, values, axis=-1, extrapolate=True)
    return spline(np.clip(targets, time[0], time[-1]))


# --------------------------------------------------------------------------------------
# Units, EMG envelopes, channel maps
# --------------------------------------------------------------------------------------


def norm_unit(unit: str) -> str:
    """A header unit, lower case without spaces.

    Examples
    --------
    >>> norm_unit(" N m/kg")
    'nm/kg'
    """
    return unit.strip().lower().replace(" ", "")


def emg_envelope(channels: Sequence[np.ndarray], labels: Sequence[str]) -> np.ndarray:
    """Clip each channel at 0, scale it to peak 1, average the channels, rescale to peak 1.

    Examples
    --------
    >>> emg_envelope([np.array([0.0, 2.0, -1.0]), np.array([1.0, 1.0, 0.0])], ["a", "b"]).tolist()
    [0.5, 1.0, 0.0]
    """
    scaled = []
    for ch, name in zip(channels, labels):
        c = np.clip(np.asarray(ch, dtype=float), 0.0, None)
        peak = float(c.max())
        if not peak > 0:
            raise GaitDataError(f"{name}: EMG channel is never positive in the cycle; expected an envelope")
        scaled.append(c / peak)
    mean = np.mean(scaled, axis=0)
    return mean / mean.max()


#: A key of ``Gait.emg_auxiliary`` (and the ``<name>`` of a CSV column ``emg_aux_<name>``).
_CHANNEL_KEY_RE = re.compile(r"[a-z][a-z0-9_]*")


def channel_key(name: str) -> str:
    """A dataset's EMG channel name as a :attr:`Gait.emg_auxiliary` key: lower case, ``-``
    and spaces as ``_``.

    Examples
    --------
    >>> channel_key("Tensor-fasciae-latae")
    'tensor_fasciae_latae'
    """
    return "_".join(str(name).strip().lower().replace("-", " ").split())


def auxiliary_envelopes(channels: Mapping[str, np.ndarray], used: Sequence[str],
                        taken: Sequence[str] = ()) -> dict[str, np.ndarray]:
    """The EMG channels no model muscle uses as such, processed like a model channel.

    Every channel of ``channels`` (dataset name -> values on the cycle grid) that is not mapped
    alone to a model muscle (``used``: the single-channel mappings; the parts of a mean, e.g.
    biceps femoris in the hamstrings, are kept) is clipped at 0 and scaled to peak 1
    (:func:`emg_envelope`), under its :func:`channel_key`. Left out: a key in ``taken`` (the
    gait's ``emg`` keys) or that is not a plain name, and a channel that is not finite or never
    positive in the cycle: the auxiliary channels only feed the crosstalk check, they never make
    a file unreadable.

    Examples
    --------
    >>> aux = auxiliary_envelopes({"Rectus-femoris": np.ones(3), "Vastus-lateralis": np.array([0.0, 2.0, -1.0]),
    ...                            "Soleus": np.zeros(3)}, used=["Rectus-femoris"])
    >>> {k: v.tolist() for k, v in aux.items()}
    {'vastus_lateralis': [0.0, 1.0, 0.0]}
    """
    out: dict[str, np.ndarray] = {}
    skip, taken_keys = set(used), set(taken)
    for name, values in channels.items():
        v = np.asarray(values, dtype=float)
        key = channel_key(name)
        if name in skip or key in out or key in taken_keys or not _CHANNEL_KEY_RE.fullmatch(key):
            continue
        if v.size == 0 or not np.all(np.isfinite(v)) or not float(v.max()) > 0:
            continue
        out[key] = emg_envelope([v], [name])
    return out


def as_emg_map(emg_map: Mapping[str, str | Sequence[str]]) -> dict[str, tuple[str, ...]]:
    """``{muscle: column or [columns]}`` → ``{muscle: (columns, ...)}``; unknown muscles raise."""
    out = {}
    for muscle, cols in emg_map.items():
        if muscle not in MUSCLES:
            raise GaitDataError(f"emg_map has muscle {muscle!r}; expected one of {MUSCLES}")
        out[muscle] = (cols,) if isinstance(cols, str) else tuple(cols)
    return out


def knee_sign_auto(knee: np.ndarray) -> int:
    """Sign of knee flexion in a knee coordinate: the sign of its sample of largest magnitude
    (walking flexes the knee ≈ 60–70° and never hyperextends that far)."""
    return 1 if knee[int(np.argmax(np.abs(knee)))] > 0 else -1
