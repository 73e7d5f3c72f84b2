"""Gait data: the :class:`Gait` value and the built-in default cycle (docs/data.md).

A :class:`Gait` is one gait cycle of one leg (heel strike to the next heel strike) on the
periodic grid of ``N`` samples uniformly on ``[0, 1)`` (the last sample is *not* the next heel
strike), in the conventions of docs/data.md: angles in rad, flexion positive (hip and knee);
moments as generalized forces on those coordinates in N·m/kg, flexion positive; normalized EMG
envelopes in ``[0, 1]`` with their source named per muscle.

The readers live in :mod:`exotendon.readers` (:func:`~exotendon.readers.read_gait`, the
dispatcher over the CSV, OpenSim ``.sto``/``.mot``, falisse2019 ``.mat`` and rajagopal2016
readers, and :class:`~exotendon.readers.DataSettings` / :func:`~exotendon.readers.load_data`);
their names stay importable from here (``from exotendon.gait import read_gait``).

Examples
--------
>>> from exotendon.gait import load_gait
>>> gait = load_gait()
>>> gait.n_samples, gait.stride_time
(100, 1.05)
>>> sorted(gait.emg)
['gluteus_maximus', 'hamstrings', 'iliopsoas', 'rectus_femoris']
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from ._fields import quantity
from .errors import GaitDataError
from .names import MUSCLES
from .numerics import cycle_grid, periodic_derivative

if TYPE_CHECKING:  # pragma: no cover  (xarray and scipy are imported where they are used)
    import xarray as xr

__all__ = [
    "Gait",
    "periodic_resample",
    "MIN_SAMPLES",
    "MAX_ABS_ANGLE_RAD",
    "MAX_STRIDE_TIME",
    "EMG_TOL",
    # re-exported from exotendon.readers (resolved lazily, see __getattr__)
    "load_gait",
    "read_gait",
    "load_data",
    "DataSettings",
    "OpenSimFiles",
    "read_rajagopal2016",
    "GAIT_KINDS",
]

#: Fewest raw samples accepted for one gait cycle (the Gait contract, docs/architecture.md).
MIN_SAMPLES = 20
#: Largest |angle| accepted as radians: a hip or knee angle in walking never exceeds 180°.
MAX_ABS_ANGLE_RAD = math.pi
#: Largest accepted stride time [s] (slow walking is ≈ 1.5 s; anything beyond is not one stride).
MAX_STRIDE_TIME = 5.0
#: Tolerance on EMG values outside [0, 1] (round-off of a resampling); beyond it is an error.
EMG_TOL = 1e-9

#: Names defined in :mod:`exotendon.readers` and kept importable from this module.
_READER_NAMES = frozenset(
    {
        "load_gait", "read_gait", "load_data", "DataSettings", "OpenSimFiles", "read_rajagopal2016", "GAIT_KINDS",
        "FALISSE2019_SUBJECT1_MASS", "FALISSE2019_SUBJECT1_STRIDE_TIME", "FALISSE2019_EMG_MAP",
        "RAJAGOPAL2016_MASS", "RAJAGOPAL2016_HEIGHT", "RAJAGOPAL2016_HEEL_STRIKES",
        "RAJAGOPAL2016_BLEND", "OPENSIM_EMG_MAP",
    }
)


def __getattr__(name: str) -> Any:
    """The reader names (``read_gait`` …) from :mod:`exotendon.readers`, imported on first use.

    The readers build on this module (they construct :class:`Gait`), so this module imports
    them lazily instead of at import time.
    """
    if name in _READER_NAMES:
        return getattr(importlib.import_module(".readers", __package__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def periodic_resample(phase: np.ndarray, values: np.ndarray, n_samples: int) -> np.ndarray:
    """Samples of a periodic signal at ``phase`` (in [0, 1), increasing) → the grid ``k / n``.

    Periodic cubic spline through the samples and the first sample repeated at ``phase[0] + 1``.
    ``values`` is ``(..., len(phase))``; returns ``(..., n_samples)``. If ``phase`` already is
    the target grid the values are returned unchanged (no round-off).

    Examples
    --------
    >>> import numpy as np
    >>> p = np.arange(40) / 40
    >>> y = periodic_resample(p, np.sin(2 * np.pi * p), 80)
    >>> bool(np.allclose(y, np.sin(2 * np.pi * cycle_grid(80)), atol=1e-4))
    True
    """
    phase = np.asarray(phase, dtype=float)
    values = np.asarray(values, dtype=float)
    grid = cycle_grid(n_samples)
    if phase.size == n_samples and np.allclose(phase, grid, rtol=0.0, atol=1e-12):
        return values.copy()
    x = np.append(phase, phase[0] + 1.0)
    y = np.concatenate([values, values[..., :1]], axis=-1)
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(x, y, axis=-1, bc_type="periodic")
    g = np.where(grid < phase[0], grid + 1.0, grid)
    return spline(g)


def _readonly(values: Any, name: str) -> np.ndarray:
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise GaitDataError(f"Gait.{name} = {values!r:.60}; expected an array of numbers") from None
    arr.setflags(write=False)
    return arr


#: An auxiliary EMG channel name: lower case, digits and "_" (also a CSV column ``emg_aux_<name>``).
_CHANNEL_RE = re.compile(r"^[a-z][a-z0-9_]*$")


def _auxiliary(channels: Any, emg: Mapping[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    """Checked, read-only auxiliary EMG channels (see :class:`Gait`), in the given order."""
    out: dict[str, np.ndarray] = {}
    for name, values in dict(channels or {}).items():
        if not isinstance(name, str) or not _CHANNEL_RE.match(name):
            raise GaitDataError(
                f"Gait.emg_auxiliary has key {name!r}; expected a lower-case channel name such as 'vastus_lateralis'"
            )
        if name in emg:
            raise GaitDataError(f"Gait.emg_auxiliary has key {name!r}, which Gait.emg has too; expected other channels")
        arr = np.array(values, dtype=float)
        if arr.shape != (n,) or not np.all(np.isfinite(arr)):
            raise GaitDataError(
                f"Gait.emg_auxiliary[{name!r}] has shape {arr.shape} or non-finite values; expected ({n},) finite"
            )
        if arr.min() < -EMG_TOL or arr.max() > 1.0 + EMG_TOL:
            raise GaitDataError(
                f"Gait.emg_auxiliary[{name!r}] spans {arr.min():.4g} to {arr.max():.4g}; expected values in [0, 1] "
                "(normalized envelope)"
            )
        arr = np.clip(arr, 0.0, 1.0)
        arr.setflags(write=False)
        out[name] = arr
    return out


def _argmax_text(x: np.ndarray, percent: np.ndarray, scale: float, unit: str) -> str:
    i, j = int(np.argmax(x)), int(np.argmin(x))
    return (
        f"max {x[i] * scale:+.3g} {unit} at {percent[i]:.0f} %, "
        f"min {x[j] * scale:+.3g} {unit} at {percent[j]:.0f} %"
    )


@dataclasses.dataclass(frozen=True, eq=False)
class Gait:
    """One gait cycle on the periodic grid (docs/data.md). Arrays are stored read-only.

    Parameters
    ----------
    phase : array_like, shape (N,)
        Gait-cycle phase ``k / N``, ``k = 0 … N-1`` (dimensionless; 0 = heel strike).
    stride_time : float
        Duration of the cycle [s].
    hip_angle, knee_angle : array_like, shape (N,)
        Hip angle δ and knee angle η [rad], flexion positive.
    hip_moment : array_like, shape (N,)
        Net hip moment [N·m/kg], flexion positive (generalized force on the hip coordinate).
    knee_moment : array_like, shape (N,), optional
        Net knee moment [N·m/kg], flexion positive.
    emg : mapping of str to array_like, optional
        Normalized EMG envelopes in [0, 1], keys in :data:`exotendon.names.MUSCLES`.
    emg_source : mapping of str to str, optional
        Where each envelope comes from ("measured: …" or "published timing pattern: …, not
        measured"); required for every key of ``emg``.
    mass, height : float, optional
        Subject body mass [kg] and height [m].
    provenance : str
        Where the cycle comes from and how it was processed.
    emg_auxiliary : mapping of str to array_like, optional
        EMG envelopes [1] of recorded channels that no model muscle uses (vastus lateralis,
        gluteus medius …), on the same grid, processed like the model channels (clipped at 0,
        scaled to peak 1 within the cycle), values in [0, 1]. Keys are the dataset's channel
        names in lower case with ``-`` and spaces as ``_`` (``"vastus_lateralis"``), never a
        key of ``emg``. Only the crosstalk check (:func:`exotendon.emg.crosstalk_report`)
        reads them; the calibration uses ``emg`` alone (docs/emg.md).

    Raises
    ------
    GaitDataError
        Arrays of different lengths, fewer than 20 samples, a phase that is not the periodic
        grid, non-finite values, angles beyond ±π rad (degrees?), EMG outside [0, 1] or
        without a source, an unknown muscle, an auxiliary channel that is not a lower-case
        name or repeats an ``emg`` key, a non-positive stride time, mass or height.

    Examples
    --------
    >>> import numpy as np
    >>> from exotendon.numerics import cycle_grid
    >>> p = cycle_grid(50)
    >>> g = Gait(p, 1.1, 0.4 * np.cos(2 * np.pi * p), 0.6 * (1 - np.cos(2 * np.pi * p)),
    ...          0.5 * np.sin(2 * np.pi * p))
    >>> g.n_samples, round(float(g.hip_velocity.max()), 2)
    (50, 2.28)
    """

    phase: np.ndarray = quantity("1", 0.0, 1.0, "gait-cycle phase k/N on [0, 1)")
    stride_time: float = quantity("s", 0.0, MAX_STRIDE_TIME, "duration of the gait cycle")
    hip_angle: np.ndarray = quantity("rad", -math.pi, math.pi, "hip angle, flexion positive")
    knee_angle: np.ndarray = quantity("rad", -math.pi, math.pi, "knee angle, flexion positive")
    hip_moment: np.ndarray = quantity("N·m/kg", None, None, "net hip moment, flexion positive")
    knee_moment: np.ndarray | None = quantity(
        "N·m/kg", None, None, "net knee moment, flexion positive", default=None
    )
    emg: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)
    emg_source: Mapping[str, str] = dataclasses.field(default_factory=dict)
    mass: float | None = quantity("kg", 0.0, 500.0, "subject body mass", default=None)
    height: float | None = quantity("m", 0.0, 3.0, "subject height", default=None)
    provenance: str = ""
    emg_auxiliary: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        set_ = object.__setattr__
        phase = _readonly(self.phase, "phase")
        if phase.ndim != 1 or phase.size < MIN_SAMPLES:
            raise GaitDataError(
                f"Gait.phase has shape {phase.shape}; expected one dimension with at least "
                f"{MIN_SAMPLES} samples"
            )
        n = phase.size
        grid = cycle_grid(n)
        if not np.allclose(phase, grid, rtol=0.0, atol=1e-9):
            k = int(np.argmax(np.abs(phase - grid) > 1e-9))
            raise GaitDataError(
                f"Gait.phase[{k}] = {phase[k]:.9g}; expected the periodic grid k/N = {grid[k]:.9g} "
                f"(N = {n}; use read_gait or resample to get there)"
            )
        grid.setflags(write=False)
        set_(self, "phase", grid)
        arrays = {"hip_angle": self.hip_angle, "knee_angle": self.knee_angle, "hip_moment": self.hip_moment}
        if self.knee_moment is not None:
            arrays["knee_moment"] = self.knee_moment
        for name, values in arrays.items():
            arr = _readonly(values, name)
            if arr.shape != (n,):
                raise GaitDataError(f"Gait.{name} has shape {arr.shape}; expected ({n},) like phase")
            if not np.all(np.isfinite(arr)):
                k = int(np.argmax(~np.isfinite(arr)))
                raise GaitDataError(f"Gait.{name}[{k}] = {float(arr[k])}; expected a finite number")
            set_(self, name, arr)
        for name in ("hip_angle", "knee_angle"):
            peak = float(np.max(np.abs(getattr(self, name))))
            if peak > MAX_ABS_ANGLE_RAD:
                raise GaitDataError(
                    f"Gait.{name} reaches {peak:.4g}; expected radians (|angle| <= pi): "
                    f"degrees must be converted with numpy.deg2rad"
                )
        for name, upper in (("stride_time", MAX_STRIDE_TIME), ("mass", 500.0), ("height", 3.0)):
            value = getattr(self, name)
            if value is None and name != "stride_time":
                continue
            unit = {"stride_time": "s", "mass": "kg", "height": "m"}[name]
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise GaitDataError(f"Gait.{name} = {value!r}; expected a number in {unit}") from None
            if not (math.isfinite(v) and 0.0 < v <= upper):
                raise GaitDataError(f"Gait.{name} = {value!r} {unit}; expected within (0, {upper}]")
            set_(self, name, v)
        emg: dict[str, np.ndarray] = {}
        unknown = [k for k in self.emg if k not in MUSCLES]
        if unknown:
            raise GaitDataError(f"Gait.emg has key {unknown[0]!r}; expected keys among {MUSCLES}")
        for muscle in MUSCLES:
            if muscle not in self.emg:
                continue
            arr = np.array(self.emg[muscle], dtype=float)
            if arr.shape != (n,):
                raise GaitDataError(f"Gait.emg[{muscle!r}] has shape {arr.shape}; expected ({n},)")
            if not np.all(np.isfinite(arr)):
                raise GaitDataError(f"Gait.emg[{muscle!r}] holds non-finite values; expected [0, 1]")
            if arr.min() < -EMG_TOL or arr.max() > 1.0 + EMG_TOL:
                raise GaitDataError(
                    f"Gait.emg[{muscle!r}] spans {arr.min():.4g} to {arr.max():.4g}; expected values "
                    f"in [0, 1] (normalized envelope)"
                )
            arr = np.clip(arr, 0.0, 1.0)
            arr.setflags(write=False)
            emg[muscle] = arr
        sources = dict(self.emg_source)
        for muscle in emg:
            if not str(sources.get(muscle, "")).strip():
                raise GaitDataError(
                    f"Gait.emg_source has no entry for {muscle!r}; expected a source such as "
                    f"'measured: …' or 'published timing pattern: …, not measured'"
                )
        extra = [k for k in sources if k not in emg]
        if extra:
            raise GaitDataError(
                f"Gait.emg_source has {extra[0]!r} but Gait.emg does not; expected the same keys"
            )
        set_(self, "emg", MappingProxyType(emg))
        set_(self, "emg_source", MappingProxyType({m: str(sources[m]) for m in emg}))
        set_(self, "provenance", str(self.provenance))
        set_(self, "emg_auxiliary", MappingProxyType(_auxiliary(self.emg_auxiliary, emg, n)))

    # ------------------------------------------------------------------ derived
    @property
    def n_samples(self) -> int:
        """Number of samples N of the cycle."""
        return int(self.phase.size)

    @property
    def percent(self) -> np.ndarray:
        """Gait-cycle percent ``100 · phase`` (0 ≤ · < 100)."""
        return 100.0 * self.phase

    @property
    def time(self) -> np.ndarray:
        """Time since heel strike [s], ``phase · stride_time``."""
        return self.phase * self.stride_time

    @property
    def hip_velocity(self) -> np.ndarray:
        """Hip angular velocity dδ/dt [rad/s], periodic 4th-order differences."""
        return periodic_derivative(self.hip_angle, self.stride_time)

    @property
    def knee_velocity(self) -> np.ndarray:
        """Knee angular velocity dη/dt [rad/s], periodic 4th-order differences."""
        return periodic_derivative(self.knee_angle, self.stride_time)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Gait):
            return NotImplemented

        def same(a: Any, b: Any) -> bool:
            if a is None or b is None:
                return a is b
            return bool(np.array_equal(a, b))

        return (
            self.stride_time == other.stride_time
            and self.mass == other.mass
            and self.height == other.height
            and self.provenance == other.provenance
            and all(
                same(getattr(self, f), getattr(other, f))
                for f in ("phase", "hip_angle", "knee_angle", "hip_moment", "knee_moment")
            )
            and dict(self.emg_source) == dict(other.emg_source)
            and all(same(self.emg[m], other.emg[m]) for m in self.emg)
            and list(self.emg_auxiliary) == list(other.emg_auxiliary)
            and all(same(v, other.emg_auxiliary[k]) for k, v in self.emg_auxiliary.items())
        )

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ transforms
    def resample(self, n_samples: int) -> Gait:
        """The same cycle on a grid of ``n_samples`` points (periodic cubic spline).

        EMG envelopes (and the auxiliary channels) are clipped to [0, 1] after interpolation (a
        spline can overshoot by a little near sharp bursts).

        Examples
        --------
        >>> from exotendon.gait import load_gait
        >>> g = load_gait().resample(200)
        >>> g.n_samples
        200
        """
        n = int(n_samples)
        if n < MIN_SAMPLES:
            raise GaitDataError(f"resample(n_samples={n_samples}); expected at least {MIN_SAMPLES}")
        if n == self.n_samples:
            return self
        names = ["hip_angle", "knee_angle", "hip_moment"]
        if self.knee_moment is not None:
            names.append("knee_moment")
        stack = np.stack([getattr(self, k) for k in names] + [self.emg[m] for m in self.emg])
        out = periodic_resample(self.phase, stack, n)
        fields = dict(zip(names, out[: len(names)]))
        emg = {m: np.clip(out[len(names) + i], 0.0, 1.0) for i, m in enumerate(self.emg)}
        aux = {}
        if self.emg_auxiliary:  # resampled apart: the model channels' numbers do not depend on them
            a = periodic_resample(self.phase, np.stack(list(self.emg_auxiliary.values())), n)
            aux = {k: np.clip(a[i], 0.0, 1.0) for i, k in enumerate(self.emg_auxiliary)}
        return dataclasses.replace(
            self,
            phase=cycle_grid(n),
            emg=emg,
            emg_auxiliary=aux,
            provenance=(
                f"{self.provenance} | resampled from {self.n_samples} to {n} samples "
                "(periodic cubic spline)"
            ),
            **fields,
        )

    def to_dataset(self) -> xr.Dataset:
        """The cycle as an :class:`xarray.Dataset` (dim ``cycle``; EMG along ``muscle``).

        Coordinates: ``cycle`` = gait-cycle percent, ``time`` [s] along ``cycle``, ``muscle``
        (those with EMG, in MUSCLES order) with ``emg_source``, and ``channel`` for the
        auxiliary EMG (variable ``emg_auxiliary``, if any). Variables carry
        ``attrs["units"]`` and ``attrs["long_name"]``.

        Examples
        --------
        >>> from exotendon.gait import load_gait
        >>> ds = load_gait().to_dataset()
        >>> ds.hip_angle.attrs["units"], ds.sizes["cycle"]
        ('rad', 100)
        """
        import xarray as xr

        cycle = ("cycle", self.percent, {"units": "%", "long_name": "gait cycle (right heel strike = 0)"})
        coords: dict[str, Any] = {
            "cycle": cycle,
            "time": ("cycle", self.time, {"units": "s", "long_name": "time since heel strike"}),
        }

        def var(values: np.ndarray, units: str, long_name: str) -> tuple:
            return ("cycle", np.asarray(values), {"units": units, "long_name": long_name})

        data = {
            "hip_angle": var(self.hip_angle, "rad", "hip angle (flexion +)"),
            "knee_angle": var(self.knee_angle, "rad", "knee angle (flexion +)"),
            "hip_velocity": var(self.hip_velocity, "rad/s", "hip angular velocity (flexion +)"),
            "knee_velocity": var(self.knee_velocity, "rad/s", "knee angular velocity (flexion +)"),
            "hip_moment": var(self.hip_moment, "N·m/kg", "net hip moment (flexion +)"),
        }
        if self.knee_moment is not None:
            data["knee_moment"] = var(self.knee_moment, "N·m/kg", "net knee moment (flexion +)")
        if self.emg:
            muscles = list(self.emg)
            coords["muscle"] = ("muscle", muscles)
            coords["emg_source"] = ("muscle", [self.emg_source[m] for m in muscles])
            data["emg"] = (
                ("muscle", "cycle"),
                np.stack([self.emg[m] for m in muscles]),
                {"units": "1", "long_name": "normalized EMG envelope / timing pattern (see emg_source)"},
            )
        if self.emg_auxiliary:
            coords["channel"] = ("channel", list(self.emg_auxiliary))
            data["emg_auxiliary"] = (
                ("channel", "cycle"),
                np.stack(list(self.emg_auxiliary.values())),
                {"units": "1", "long_name": "auxiliary EMG envelope (crosstalk check only; peak 1 in the cycle)"},
            )
        attrs: dict[str, Any] = {
            "stride_time": self.stride_time,
            "stride_time_units": "s",
            "provenance": self.provenance,
        }
        if self.mass is not None:
            attrs.update(mass=self.mass, mass_units="kg")
        if self.height is not None:
            attrs.update(height=self.height, height_units="m")
        return xr.Dataset(data, coords=coords, attrs=attrs)

    # ------------------------------------------------------------------ text
    def summary(self) -> str:
        """Multi-line human-readable description (ranges, peaks with % GC, EMG sources)."""
        pc = self.percent
        deg = 180.0 / math.pi
        lines = [
            f"Gait: {self.n_samples} samples, stride time {self.stride_time:.5g} s"
            + (f", mass {self.mass:.4g} kg" if self.mass is not None else "")
            + (f", height {self.height:.4g} m" if self.height is not None else ""),
            f"  hip angle   : {self.hip_angle[0] * deg:+.3g} deg at heel strike; "
            + _argmax_text(self.hip_angle, pc, deg, "deg"),
            f"  knee angle  : {_argmax_text(self.knee_angle, pc, deg, 'deg')}",
            f"  hip moment  : {self.hip_moment[0]:+.3g} N·m/kg at heel strike; "
            + _argmax_text(self.hip_moment, pc, 1.0, "N·m/kg"),
        ]
        if self.knee_moment is not None:
            lines.append(f"  knee moment : {_argmax_text(self.knee_moment, pc, 1.0, 'N·m/kg')}")
        for m, values in self.emg.items():
            lines.append(f"  emg {m:<16s}: peak at {pc[int(np.argmax(values))]:.0f} %; {self.emg_source[m]}")
        if not self.emg:
            lines.append("  emg: none")
        if self.emg_auxiliary:
            lines.append(f"  emg auxiliary (crosstalk check only): {', '.join(self.emg_auxiliary)}")
        if self.provenance:
            lines.append(f"  provenance  : {self.provenance}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.summary()

    # ------------------------------------------------------------------ writing
    def to_csv(self, path: str | Path, *, notes: Sequence[str] = ()) -> Path:
        """Write the cycle in the exotendon CSV schema (docs/data.md); returns the path.

        Metadata lines (``# key: value``) come first, then ``notes`` as ``# `` comment lines,
        then the header and one row per sample. Angles are written in degrees. A muscle whose
        source starts with "published timing pattern" is written as ``<muscle>_pattern``, a
        measured one as ``emg_<muscle>``, an auxiliary channel as ``emg_aux_<name>``.
        ``read_gait`` reads the file back to within the printed precision (1e-8 deg, 1e-8
        N·m/kg).

        Examples
        --------
        >>> import os, tempfile
        >>> from exotendon.readers import load_gait, read_gait
        >>> with tempfile.TemporaryDirectory() as d:
        ...     p = load_gait().to_csv(os.path.join(d, "g.csv"))
        ...     read_gait(p).n_samples
        100
        """
        out = Path(path)
        meta = [f"# stride_time: {self.stride_time:.10g} s"]
        if self.mass is not None:
            meta.append(f"# mass: {self.mass:.10g} kg")
        if self.height is not None:
            meta.append(f"# height: {self.height:.10g} m")
        if self.provenance:
            meta.append(f"# provenance: {' '.join(self.provenance.split())}")
        for m, src in self.emg_source.items():
            meta.append(f"# emg_source.{m}: {' '.join(src.split())}")
        comment = [("# " + ln).rstrip() for note in notes for ln in note.splitlines()]
        cols = ["percent_gc [%]", "hip_angle [deg]", "knee_angle [deg]", "hip_moment [N*m/kg]"]
        values = [self.percent, np.rad2deg(self.hip_angle), np.rad2deg(self.knee_angle), self.hip_moment]
        fmts = ["%.10g", "%.8f", "%.8f", "%.8f"]
        if self.knee_moment is not None:
            cols.append("knee_moment [N*m/kg]")
            values.append(self.knee_moment)
            fmts.append("%.8f")
        for m, env in self.emg.items():
            pattern = self.emg_source[m].startswith("published timing pattern")
            cols.append(f"{m}_pattern [1]" if pattern else f"emg_{m} [1]")
            values.append(env)
            fmts.append("%.8f")
        for name, env in self.emg_auxiliary.items():
            cols.append(f"emg_aux_{name} [1]")
            values.append(env)
            fmts.append("%.8f")
        table = np.stack(values, axis=1)
        rows = [",".join(f % v for f, v in zip(fmts, row)) for row in table]
        text = "\n".join(meta + comment + [",".join(cols)] + rows) + "\n"
        # "-0.00000000" and "0.00000000" are the same number; print one form so files are stable
        text = text.replace("-0.00000000,", "0.00000000,").replace("-0.00000000\n", "0.00000000\n")
        out.write_text(text, encoding="utf-8")
        return out
