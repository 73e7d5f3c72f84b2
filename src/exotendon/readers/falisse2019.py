"""Reader of the Falisse et al. (2019) ``ExperimentalData.mat`` layout (docs/data.md)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import GaitDataError
from ..gait import MIN_SAMPLES, Gait, periodic_resample
from ..numerics import cycle_grid
from ._common import angle_to_rad, as_emg_map, auxiliary_envelopes, check_finite, emg_envelope, require_file
from .plausibility import DIVIDED_BY_MASS, check_moment, check_stride_time
from .settings import DataSettings, emg_map_dict

__all__ = [
    "read_falisse2019",
    "FALISSE2019_SUBJECT1_MASS",
    "FALISSE2019_SUBJECT1_STRIDE_TIME",
    "FALISSE2019_EMG_MAP",
]

# --- falisse2019 (Falisse et al. 2019, J R Soc Interface 16:20190402; data README §1) ---------
#: Body mass of falisse2019 subject1 [kg]: sum of the body masses of its subject1.osim (data README).
FALISSE2019_SUBJECT1_MASS = 62.0
#: Stride time of falisse2019 subject1 [s], *derived* in the data README: stride length 1.377 m
#: over the mean pelvis_tx speed 1.318 m/s = 1.045 s, quoted there as 1.05 s (per trial 1.01–1.09).
FALISSE2019_SUBJECT1_STRIDE_TIME = 1.05
#: Falisse 2019 EMG channels used per muscle. Hamstrings = mean of the medial (semitendinosus /
#: semimembranosus) and lateral (biceps femoris) channels, each first scaled to peak 1.
FALISSE2019_EMG_MAP: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "rectus_femoris": ("Rectus-femoris",),
        "hamstrings": ("Hamstrings-medialis", "Hamstrings-lateralis"),
    }
)


def read_falisse2019(p: Path, settings: DataSettings) -> Gait:
    """Read the mean cycle of one subject of the Falisse et al. (2019) ``ExperimentalData.mat``.

    ``settings.reader.subject`` picks the subject field (default "subject1", whose mass and
    stride time are known: :data:`FALISSE2019_SUBJECT1_MASS`,
    :data:`FALISSE2019_SUBJECT1_STRIDE_TIME`; other subjects need ``mass`` and
    ``reader.stride_time``). The knee coordinate is gait2392's (negative = flexion) unless
    ``reader.knee_sign`` says otherwise. The EMG channels not mapped alone to a model muscle
    (vastus lateralis, gluteus medius, the two hamstrings channels …) are kept, processed the
    same way, in ``Gait.emg_auxiliary`` for the crosstalk check. Use
    :func:`exotendon.readers.read_gait`.

    Examples
    --------
    ``shared_data`` is the ``data`` folder of the project's shared datasets (see docs/data.md):

    >>> g = read_falisse2019(shared_data / "falisse2019_subject1" / "ExperimentalData.mat", DataSettings())
    >>> g.mass, g.stride_time
    (62.0, 1.05)
    >>> "vastus_lateralis" in g.emg_auxiliary
    True
    """
    import scipy.io

    subject, mass, height = settings.reader.subject, settings.mass, settings.reader.height
    emg_map, n_samples = emg_map_dict(settings), settings.reader.n_samples
    stride_time, knee_sign = settings.reader.stride_time, settings.reader.knee_sign
    p = Path(p)

    require_file(p, "falisse2019 ExperimentalData.mat")
    try:
        root = scipy.io.loadmat(p, squeeze_me=True, struct_as_record=False)
    except Exception as exc:  # scipy raises several types for a bad MAT-file
        raise GaitDataError(
            f"{p}: not a readable MATLAB 5 file ({exc}); expected ExperimentalData.mat"
        ) from None
    if "ExperimentalData" not in root:
        raise GaitDataError(f"{p}: no variable 'ExperimentalData'; expected the falisse2019 layout")
    E = root["ExperimentalData"]

    def field(obj: Any, name: str, where: str) -> Any:
        try:
            return getattr(obj, name)
        except AttributeError:
            have = ", ".join(getattr(obj, "_fieldnames", []) or [])
            raise GaitDataError(f"{p}: {where} has no field {name!r}; found: {have}") from None

    qs = field(field(field(E, "Q", "ExperimentalData"), subject, "ExperimentalData.Q"), "Qs", f"Q.{subject}")
    tq = field(field(E, "Torques", "ExperimentalData"), subject, "ExperimentalData.Torques")
    q_cols = [str(c) for c in np.atleast_1d(qs.colheaders)]
    t_cols = [str(c) for c in np.atleast_1d(tq.colheaders)]
    q_mean, t_mean = np.atleast_2d(qs.mean), np.atleast_2d(tq.mean)

    def col(table: np.ndarray, cols: list[str], name: str, where: str) -> np.ndarray:
        if name not in cols:
            raise GaitDataError(f"{p}: {where} has no column {name!r}; found: {', '.join(cols)}")
        v = np.asarray(table[:, cols.index(name)], dtype=float)
        check_finite(p, f"{where} {name}", v)
        return v

    n_rows = q_mean.shape[0]
    if t_mean.shape[0] != n_rows:
        raise GaitDataError(
            f"{p}: Torques.{subject}.mean has {t_mean.shape[0]} rows but Q.{subject}.Qs.mean has {n_rows}; "
            f"expected the same gait-cycle grid"
        )
    if n_rows < MIN_SAMPLES:
        raise GaitDataError(f"{p}: Q.{subject}.Qs.mean has {n_rows} rows; expected at least {MIN_SAMPLES}")
    if subject == "subject1":
        mass = FALISSE2019_SUBJECT1_MASS if mass is None else mass
        stride_time = FALISSE2019_SUBJECT1_STRIDE_TIME if stride_time is None else stride_time
    if mass is None:
        raise GaitDataError(
            f"{p}: falisse2019 {subject} torques are in N·m; expected mass= in kg to normalize"
        )
    if stride_time is None:
        raise GaitDataError(f"{p}: falisse2019 {subject} has no stride time; expected stride_time= in s")
    sign = -1 if knee_sign is None else knee_sign  # gait2392 knee: negative = flexion
    hip_deg = col(q_mean, q_cols, "hip_flexion", "Qs")
    knee_deg = col(q_mean, q_cols, "knee_angle", "Qs")
    hip = angle_to_rad(p, "Qs hip_flexion", hip_deg, True, "falisse2019 Qs")
    knee = sign * angle_to_rad(p, "Qs knee_angle", knee_deg, True, "falisse2019 Qs")
    hip_m = col(t_mean, t_cols, "hip_flexion", "Torques") / mass
    knee_m = sign * col(t_mean, t_cols, "knee_angle", "Torques") / mass
    check_stride_time(p, stride_time, f"the stride time of falisse2019 {subject}")
    check_moment(p, f"Torques.{subject} hip_flexion", hip_m, source=DIVIDED_BY_MASS, mass=mass)
    check_moment(p, f"Torques.{subject} knee_angle", knee_m, source=DIVIDED_BY_MASS, mass=mass, joint="knee")

    mapping = dict(FALISSE2019_EMG_MAP) if emg_map is None else as_emg_map(emg_map)
    emg, source, aux = {}, {}, {}
    if mapping:
        em = field(field(E, "EMG", "ExperimentalData"), subject, "ExperimentalData.EMG")
        e_cols = [str(c) for c in np.atleast_1d(em.colheaders)]
        e_mean = np.atleast_2d(em.mean)
        if e_mean.shape[0] != n_rows:
            raise GaitDataError(
                f"{p}: EMG.{subject}.mean has {e_mean.shape[0]} rows but Q.{subject}.Qs.mean has {n_rows}; "
                f"expected the same gait-cycle grid"
            )
        for muscle, cols in mapping.items():
            chans = [col(e_mean, e_cols, c, "EMG") for c in cols]
            emg[muscle] = emg_envelope(chans, [f"{p}: EMG {c!r}" for c in cols])
            how = (
                f"{cols[0]}, scaled to peak 1"
                if len(cols) == 1
                else "mean of " + " and ".join(cols) + " (each scaled to peak 1), rescaled to peak 1"
            )
            source[muscle] = (
                f"measured: falisse2019 {subject} EMG (mean of trials) {how}; "
                f"amplitude unknown, shape/timing only"
            )
        # the other channels (vasti, gluteus medius ...) for the crosstalk check only
        singles = [cols[0] for cols in mapping.values() if len(cols) == 1]
        aux = auxiliary_envelopes({c: e_mean[:, i] for i, c in enumerate(e_cols)}, singles, taken=list(emg))
    phase = np.arange(n_rows) / n_rows  # samples 0…99 % GC, sample 0 = right heel strike
    values = np.stack([hip, knee, hip_m, knee_m] + [emg[m] for m in emg])
    out = periodic_resample(phase, values, n_samples)
    provenance = (
        f"Falisse et al. 2019 (J R Soc Interface 16:20190402, MIT), ExperimentalData.mat {subject}, "
        f"mean of trials, right leg; mass {mass:g} kg, stride time {stride_time:g} s"
    )
    if n_samples != n_rows:
        provenance += f" | resampled from {n_rows} to {n_samples} samples (periodic cubic spline)"
    if aux:  # resampled apart, so the model channels' numbers do not depend on them
        a = periodic_resample(phase, np.stack(list(aux.values())), n_samples)
        aux = {k: np.clip(a[i], 0.0, 1.0) for i, k in enumerate(aux)}
    return Gait(
        cycle_grid(n_samples), stride_time, out[0], out[1], out[2], out[3],
        emg={m: np.clip(out[4 + i], 0.0, 1.0) for i, m in enumerate(emg)},
        emg_source=source, mass=mass, height=height, provenance=provenance, emg_auxiliary=aux,
    )

