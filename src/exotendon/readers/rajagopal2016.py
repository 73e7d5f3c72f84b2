"""Reader of the Rajagopal et al. (2016) walking trial, stitched from two partial cycles (docs/data.md)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..errors import GaitDataError
from ..gait import MIN_SAMPLES, Gait
from ..numerics import cycle_grid
from ._common import angle_to_rad, read_sto, window_samples
from .opensim_files import EmgChannels, read_emg_channels, table_columns, table_time

__all__ = [
    "read_rajagopal2016",
    "RAJAGOPAL2016_MASS",
    "RAJAGOPAL2016_HEIGHT",
    "RAJAGOPAL2016_HEEL_STRIKES",
    "RAJAGOPAL2016_BLEND",
]

# --- rajagopal2016 (Rajagopal et al. 2016, IEEE TBME 63:2068; data README §2) ----------------
#: Body mass [kg] and height [m] (opensim-models Rajagopal scale_setup_walk_scaleOnly.xml).
RAJAGOPAL2016_MASS = 85.07
RAJAGOPAL2016_HEIGHT = 1.829
#: Right heel strikes [s] from grf_walk.mot, vertical GRF > 5 N (data README §2, gait events).
RAJAGOPAL2016_HEEL_STRIKES = (0.2505, 1.395)
#: Stitching: phases [0, start) come from the second cycle (t ≥ 1.395 s), phases (end, 1) from the
#: first (IK/ID start at 0.45 s = 17.4 % of the first cycle, and its first ~30 ms may lack the
#: left-foot GRF, i.e. up to ≈ 20 %). Between them a cosine cross-fade (both cycles exist there:
#: the second cycle's data reach 35.3 %).
RAJAGOPAL2016_BLEND = (0.20, 0.25)


def read_rajagopal2016(
    folder: str | Path,
    *,
    n_samples: int = 100,
    blend: tuple[float, float] = RAJAGOPAL2016_BLEND,
    emg_map: Mapping[str, str | Sequence[str]] | None = None,
) -> Gait:
    """The right-leg cycle of the Rajagopal et al. (2016) walking trial, stitched from two cycles.

    IK/ID cover 17.4–100 % of the cycle starting at heel strike 0.2505 s and 0–35.3 % of the
    next one (from 1.395 s). Both are time-normalized with the measured stride time 1.1445 s.
    Phases below ``blend[0]`` come from the second cycle, phases above ``blend[1]`` from the
    first, and in between a cosine cross-fade ``w = ½(1 + cos(π (φ − φ₀)/(φ₁ − φ₀)))`` weights
    the second cycle. The step between the cycles (second − first) at ``blend[0]`` and its
    largest magnitude over the blend are written into ``provenance``. EMG (rectus femoris,
    gluteus maximus, hamstrings = mean of medial_hamstrings and biceps_femoris) is taken over
    0.2505–1.395 s without stitching, clipped at 0 and scaled to peak 1 within the cycle; the
    other channels (vastus lateralis, gluteus medius …) the same way into ``emg_auxiliary``.
    Mass 85.07 kg, height 1.829 m, walker_knee (knee flexion positive).

    Parameters
    ----------
    folder : path
        Folder holding ``coordinates.sto``, ``id_walk.sto`` and ``electromyography.sto``.
    n_samples : int
        Output grid size.
    blend : (float, float)
        Cross-fade interval [fraction of the cycle], inside the overlap (0.174, 0.353).
    emg_map : mapping, optional
        Muscle → EMG column(s); default ``OPENSIM_EMG_MAP`` (channels present in the file).

    Returns
    -------
    Gait

    Examples
    --------
    ``shared_data`` is the ``data`` folder of the project's shared datasets (see docs/data.md):

    >>> g = read_rajagopal2016(shared_data / "rajagopal2016_walk")
    >>> round(g.mass, 2), round(g.stride_time, 4)
    (85.07, 1.1445)
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise GaitDataError(
            f"{folder}: rajagopal2016 folder not found; "
            f"expected a folder with coordinates.sto and id_walk.sto"
        )
    b0, b1 = (float(b) for b in blend)
    if not (0.174 < b0 < b1 < 0.353):
        raise GaitDataError(
            f"read_rajagopal2016: blend = {blend}; "
            f"expected 0.174 < start < end < 0.353 (where both cycles exist)"
        )
    n = int(n_samples)
    if n < MIN_SAMPLES:
        raise GaitDataError(f"read_rajagopal2016: n_samples = {n_samples}; expected at least {MIN_SAMPLES}")
    coords = read_sto(folder / "coordinates.sto", "rajagopal2016 coordinates.sto")
    moments = read_sto(folder / "id_walk.sto", "rajagopal2016 id_walk.sto")
    hs0, hs1 = RAJAGOPAL2016_HEEL_STRIKES
    stride = hs1 - hs0
    tq, tm = table_time(coords), table_time(moments)
    q_raw = table_columns(coords, ["hip_flexion_r", "knee_angle_r"], "coordinate")
    m_raw = table_columns(moments, ["hip_flexion_r_moment", "knee_angle_r_moment"], "moment")
    if coords.in_degrees:
        q_raw = np.deg2rad(q_raw)
    angle_to_rad(coords.path, "hip_flexion_r", q_raw[0], False, "inDegrees=no")
    phase = cycle_grid(n)
    first = phase > b0 - 1e-12  # samples taken (at least partly) from the first cycle
    second = phase < b1 + 1e-12  # … from the second cycle
    series = []
    for table, tt, raw in ((coords, tq, q_raw), (moments, tm, m_raw)):
        a = window_samples(table.path, tt, raw, hs0, hs1, phase[first], what="first cycle part")
        b = window_samples(table.path, tt, raw, hs1, hs1 + stride, phase[second], what="second cycle part")
        series.append((a, b))
    (qa, qb), (ma, mb) = series
    a_all = np.full((4, n), np.nan)
    b_all = np.full((4, n), np.nan)
    a_all[:, first] = np.concatenate([qa, ma / RAJAGOPAL2016_MASS])
    b_all[:, second] = np.concatenate([qb, mb / RAJAGOPAL2016_MASS])
    fade = 0.5 * (1.0 + np.cos(np.pi * (phase - b0) / (b1 - b0)))
    w = np.where(phase <= b0, 1.0, np.where(phase >= b1, 0.0, fade))  # weight of the second cycle
    stitched = np.where(w == 1.0, b_all, np.where(w == 0.0, a_all, w * b_all + (1 - w) * a_all))
    overlap = first & second
    step = b_all[:, overlap] - a_all[:, overlap]
    step_at = step[:, 0]
    step_max = step[np.arange(4), np.argmax(np.abs(step), axis=1)]
    deg = 180.0 / math.pi
    seam = (
        f"seam: cosine cross-fade {100 * b0:g}-{100 * b1:g} % GC (second cycle below, first above); "
        f"step second-first at {100 * b0:g} %: hip angle {step_at[0] * deg:+.2f} deg, knee angle "
        f"{step_at[1] * deg:+.2f} deg, hip moment {step_at[2]:+.3f} N*m/kg, "
        f"knee moment {step_at[3]:+.3f} N*m/kg; "
        f"largest over the blend: {step_max[0] * deg:+.2f} deg, {step_max[1] * deg:+.2f} deg, "
        f"{step_max[2]:+.3f} N*m/kg, {step_max[3]:+.3f} N*m/kg"
    )
    channels = EmgChannels()
    emg_file = folder / "electromyography.sto"
    if emg_file.is_file() or emg_map is not None:
        channels = read_emg_channels(emg_file, hs0, hs1, emg_map, n, "rajagopal2016 electromyography.sto")
    emg, source, aux = channels.emg, channels.source, channels.auxiliary
    provenance = (
        "Rajagopal et al. 2016 (IEEE TBME 63:2068) walking trial via opensim-core example3DWalking "
        f"(Apache-2.0), right leg, heel strikes {hs0:g} and {hs1:g} s, stride {stride:.5g} s; " + seam
    )
    return Gait(
        phase, stride, stitched[0], stitched[1], stitched[2], stitched[3],
        emg=emg, emg_source=source, mass=RAJAGOPAL2016_MASS, height=RAJAGOPAL2016_HEIGHT,
        provenance=provenance, emg_auxiliary=aux,
    )

