"""Reader of the exotendon gait CSV schema (docs/data.md), also the format of the built-in cycle."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import GaitDataError
from ..gait import EMG_TOL, MIN_SAMPLES, Gait, periodic_resample
from ..names import MUSCLES
from ..numerics import cycle_grid
from ._common import (
    DEG_UNITS,
    MOMENT_ABS,
    MOMENT_PER_KG,
    RAD_UNITS,
    angle_to_rad,
    as_emg_map,
    check_coverage,
    check_finite,
    check_increasing,
    emg_envelope,
    metadata_float,
    norm_unit,
    read_csv,
)
from .plausibility import DIVIDED_BY_MASS, PER_KG_LABEL, check_moment, check_stride_time
from .settings import DataSettings, emg_map_dict

__all__ = ["read_csv_gait", "EMG_AUX_PREFIX"]

#: Column-name prefix of an auxiliary EMG channel (``emg_aux_vastus_lateralis [1]``): an envelope
#: in [0, 1] that no model muscle uses, kept in ``Gait.emg_auxiliary`` for the crosstalk check.
EMG_AUX_PREFIX = "emg_aux_"


def read_csv_gait(p: Path, settings: DataSettings) -> Gait:
    """Read one cycle from an exotendon gait CSV (docs/data.md) on the grid of ``settings``.

    ``settings.mass`` and ``settings.reader.height`` override the file's ``# mass:`` /
    ``# height:``; ``settings.reader.stride_time`` must agree with ``# stride_time:``. Use
    :func:`exotendon.readers.read_gait`, which checks the arguments and dispatches here.
    Columns ``emg_aux_<name> [1]`` (:data:`EMG_AUX_PREFIX`, values in [0, 1]) become
    ``Gait.emg_auxiliary[<name>]``, the channels of the crosstalk check.

    Examples
    --------
    >>> import os, tempfile
    >>> from exotendon.gait import load_gait
    >>> with tempfile.TemporaryDirectory() as d:
    ...     g = read_csv_gait(load_gait().to_csv(os.path.join(d, "g.csv")), DataSettings())
    >>> g.n_samples
    100
    """
    mass, height, emg_map = settings.mass, settings.reader.height, emg_map_dict(settings)
    n_samples, stride_time, knee_sign = settings.reader.n_samples, settings.reader.stride_time, settings.reader.knee_sign
    p = Path(p)
    t = read_csv(p)
    units = dict(zip(t.names, t.units))
    for name in t.names:
        check_finite(p, name, t.column(name), row0=1)
    mass = mass if mass is not None else metadata_float(p, t.metadata, "mass")
    height = height if height is not None else metadata_float(p, t.metadata, "height")
    meta_stride = metadata_float(p, t.metadata, "stride_time")
    if (
        stride_time is not None
        and meta_stride is not None
        and not math.isclose(stride_time, meta_stride, rel_tol=1e-9)
    ):
        raise GaitDataError(
            f"{p}: stride_time={stride_time} s disagrees with the file's '# stride_time: {meta_stride}'; "
            f"expected one value (pass stride_time=None to use the file's)"
        )
    stride = stride_time if stride_time is not None else meta_stride

    # --- phase from percent_gc or time
    if "percent_gc" in t.names:
        if norm_unit(units["percent_gc"]) not in ("%", "percent"):
            raise GaitDataError(f"{p}: column 'percent_gc' has unit [{units['percent_gc']}]; expected [%]")
        pc = t.column("percent_gc")
        check_increasing(p, "percent_gc", pc)
        rows = np.arange(pc.size)
        if pc[0] < 0 or pc[-1] > 100:
            raise GaitDataError(
                f"{p}: column 'percent_gc' spans {pc[0]:.6g} to {pc[-1]:.6g}; expected values in [0, 100)"
            )
        if pc[-1] == 100.0:  # the next heel strike repeated: periodic grid drops it
            rows = rows[:-1]
        phase = pc[rows] / 100.0
        if stride is None:
            raise GaitDataError(
                f"{p}: no stride time; expected a '# stride_time: <s>' line, "
                f"a 'time [s]' column or stride_time="
            )
    elif "time" in t.names:
        if norm_unit(units["time"]) != "s":
            raise GaitDataError(f"{p}: column 'time' has unit [{units['time']}]; expected [s]")
        time = t.column("time")
        check_increasing(p, "time", time)
        if stride is None:  # rows are taken as a periodic grid: one more step closes the cycle
            stride = float(time[-1] - time[0] + np.median(np.diff(time)))
        phase = (time - time[0]) / stride
        rows = np.arange(time.size)
        if phase[-1] > 1.0 + 1e-9:
            raise GaitDataError(
                f"{p}: column 'time' spans {time[-1] - time[0]:.6g} s, longer than the stride time "
                f"{stride:.6g} s; expected one cycle"
            )
        if phase[-1] >= 1.0 - 1e-9:  # the last row is the next heel strike
            rows = rows[:-1]
            phase = phase[:-1]
    else:
        raise GaitDataError(f"{p}: no 'percent_gc [%]' or 'time [s]' column; found {', '.join(t.names)}")
    if rows.size < MIN_SAMPLES:
        raise GaitDataError(f"{p}: {rows.size} samples in the cycle; expected at least {MIN_SAMPLES}")
    check_coverage(p, phase)
    if stride_time is not None:
        check_stride_time(p, stride, f"the stride_time setting {stride_time:g}")
    elif meta_stride is not None:
        check_stride_time(p, stride, f"'# stride_time: {t.metadata['stride_time']}'")
    else:
        check_stride_time(p, stride, "column 'time'")

    def angle(name: str) -> np.ndarray:
        v = t.column(name, "angle")[rows]
        u = norm_unit(units[name])
        if u in DEG_UNITS:
            return angle_to_rad(p, name, v, True, "header unit [deg]")
        if u in RAD_UNITS:
            return angle_to_rad(p, name, v, False, "header unit [rad]")
        raise GaitDataError(f"{p}: column {name!r} has unit [{units[name]}]; expected [deg] or [rad]")

    def moment(name: str) -> np.ndarray:
        v = t.column(name, "moment")[rows]
        u = norm_unit(units[name])
        joint = "hip" if name == "hip_moment" else "knee"
        if u in MOMENT_PER_KG:
            check_moment(p, name, v, source=PER_KG_LABEL, joint=joint)
            return v
        if u in MOMENT_ABS:
            if mass is None:
                raise GaitDataError(
                    f"{p}: column {name!r} is in [{units[name]}] but no mass is known; expected "
                    f"'# mass: <kg>' or mass= to normalize to N*m/kg"
                )
            check_moment(p, name, v / mass, source=DIVIDED_BY_MASS, mass=mass, joint=joint)
            return v / mass
        raise GaitDataError(f"{p}: column {name!r} has unit [{units[name]}]; expected [N*m/kg] or [N*m]")

    sign = 1 if knee_sign is None else knee_sign
    hip, knee = angle("hip_angle"), sign * angle("knee_angle")
    hip_m = moment("hip_moment")
    knee_m = sign * moment("knee_moment") if "knee_moment" in t.names else None

    if emg_map is None:
        mapping = {m: (f"emg_{m}",) for m in MUSCLES if f"emg_{m}" in t.names}
        if "iliopsoas" not in mapping and "iliopsoas_pattern" in t.names:
            mapping["iliopsoas"] = ("iliopsoas_pattern",)
        unknown = [n for n in t.names if n.startswith("emg_") and not n.startswith(EMG_AUX_PREFIX)
                   and n[4:] not in MUSCLES]
        if unknown:
            raise GaitDataError(
                f"{p}: column {unknown[0]!r} names no known muscle; expected emg_<muscle> with {MUSCLES}"
            )
    else:
        mapping = as_emg_map(emg_map)
    emg, source = {}, {}
    for muscle, cols in mapping.items():
        chans = [t.column(c, f"EMG of {muscle}")[rows] for c in cols]
        for c, ch in zip(cols, chans):
            if ch.min() < -EMG_TOL or ch.max() > 1 + EMG_TOL:
                raise GaitDataError(
                    f"{p}: column {c!r} spans {ch.min():.4g} to {ch.max():.4g}; "
                    f"expected a normalized envelope in [0, 1]"
                )
        if len(chans) == 1:
            emg[muscle] = chans[0]
        else:
            emg[muscle] = emg_envelope(chans, [f"{p}: column {c!r}" for c in cols])
        default = (
            f"published timing pattern (column {cols[0]} of {p.name}), not measured"
            if cols == ("iliopsoas_pattern",)
            else f"column {' + '.join(cols)} of {p.name}"
        )
        source[muscle] = t.metadata.get(f"emg_source.{muscle}", default) if emg_map is None else default
    aux = {}
    for c in t.names:
        if c.startswith(EMG_AUX_PREFIX):
            ch = t.column(c)[rows]
            if norm_unit(units[c]) not in ("", "1") or ch.min() < -EMG_TOL or ch.max() > 1 + EMG_TOL:
                raise GaitDataError(
                    f"{p}: column {c!r} [{units[c]}] spans {ch.min():.4g} to {ch.max():.4g}; expected an "
                    f"auxiliary EMG envelope in [0, 1] with unit [1]"
                )
            aux[c[len(EMG_AUX_PREFIX):]] = ch
    values = np.stack([hip, knee, hip_m] + ([knee_m] if knee_m is not None else []) + [emg[m] for m in emg])
    out = periodic_resample(phase, values, n_samples)
    k = 4 if knee_m is not None else 3
    provenance = t.metadata.get("provenance", f"read from {p.name}")
    if out.shape[-1] != phase.size or not np.allclose(phase, cycle_grid(n_samples), atol=1e-12):
        provenance += f" | resampled from {phase.size} to {n_samples} samples (periodic cubic spline)"
    if aux:  # resampled apart, so the model channels' numbers do not depend on them
        a = periodic_resample(phase, np.stack(list(aux.values())), n_samples)
        aux = {k: np.clip(a[i], 0.0, 1.0) for i, k in enumerate(aux)}
    return Gait(
        cycle_grid(n_samples),
        stride,
        out[0],
        out[1],
        out[2],
        out[3] if knee_m is not None else None,
        emg={m: np.clip(out[k + i], 0.0, 1.0) for i, m in enumerate(emg)},
        emg_source=source,
        mass=mass,
        height=height,
        provenance=provenance,
        emg_auxiliary=aux,
    )

