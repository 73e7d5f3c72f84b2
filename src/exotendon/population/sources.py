"""Measured gait cycles as dimensionless templates for virtual subjects (docs/population.md).

A template is one measured cycle with its moments and stride time made dimensionless by the
source subject's body size (Hof 1996, Gait Posture 4:222, "Scaling gait data to body size"):
moment M̂ = M / (m g L) (so a template stores (M/m) / (g L)), stride time T̂ = T √(g / L), angles
and EMG timing as measured; L is the leg length, :data:`LEG_LENGTH_RATIO` × height. A virtual
subject of height h and mass m gets M/m = M̂ g L and T = T̂ √(L / g) with L = 0.530 h
(:func:`rescale`): the cycle of a taller person at the same Froude number.

The templates (:func:`gait_templates`):

* the 11 trials of falisse2019 subject 1 (``Q.subject1.Qs.all``, ``Torques.subject1.all``:
  100 samples × 11 trials; stride time per trial = its stride length / its mean pelvis speed,
  as the data README derives the mean 1.05 s), with the default cycle's EMG envelopes (the
  per-trial EMG is missing in up to 5 of 11 trials per channel; the default cycle has the
  mean envelopes, its gluteus maximus from rajagopal2016 and the iliopsoas timing pattern);
* the rajagopal2016 walk (:func:`exotendon.readers.rajagopal2016.read_rajagopal2016`), its own
  EMG plus the default cycle's iliopsoas pattern;
* without the shared data folder: the built-in default cycle only.

Examples
--------
>>> t = gait_templates(None)
>>> len(t), t[0].name
(1, 'built-in default cycle')
>>> g = rescale(t[0], height=1.80, mass=62.0)
>>> round(g.stride_time, 3), g.mass
(1.05, 62.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import GaitDataError, ParameterError
from ..gait import Gait, load_gait, periodic_resample
from ..numerics import cycle_grid
from ..readers.falisse2019 import FALISSE2019_SUBJECT1_MASS, FALISSE2019_SUBJECT1_STRIDE_TIME
from ..readers.rajagopal2016 import RAJAGOPAL2016_HEIGHT, read_rajagopal2016

__all__ = ["GaitTemplate", "gait_templates", "rescale", "GRAVITY", "LEG_LENGTH_RATIO",
           "FALISSE2019_SUBJECT1_HEIGHT_ESTIMATE", "FALISSE2019_FILE", "RAJAGOPAL2016_FOLDER",
           "VIRTUAL_PROVENANCE"]

#: Standard gravity [m/s²].
GRAVITY = 9.80665
#: Leg length (greater trochanter to floor) over body height (Winter 2009, Biomechanics and
#: Motor Control of Human Movement, 4th ed., Fig. 4.1 segment lengths: 0.530 H).
LEG_LENGTH_RATIO = 0.530
#: Height of falisse2019 subject 1 [m], *estimated*: the data do not state it; its
#: subject1.osim is gait2392 scaled by ≈ 1.00 (femur scale factor 1.00275, knee joint 0.3969 m
#: below the hip), and gait2392's generic subject is 1.80 m tall (Delp et al. 1990 model as
#: distributed with OpenSim).
FALISSE2019_SUBJECT1_HEIGHT_ESTIMATE = 1.80
#: Paths inside the shared data folder (data README).
FALISSE2019_FILE = Path("falisse2019_subject1") / "ExperimentalData.mat"
RAJAGOPAL2016_FOLDER = Path("rajagopal2016_walk")
#: Start of a virtual subject's ``Gait.provenance`` (no shipped anatomy matches it, so the
#: calibration scales its template anatomy to the subject's height and mass).
VIRTUAL_PROVENANCE = "exotendon virtual subject"


@dataclass(frozen=True)
class GaitTemplate:
    """One measured cycle, dimensionless (module docstring).

    Attributes
    ----------
    name : str
    phase : numpy.ndarray (N,)
    hip_angle, knee_angle : numpy.ndarray (N,)
        rad, flexion positive.
    hip_moment, knee_moment : numpy.ndarray (N,)
        Dimensionless moments M / (m g L) [1].
    stride : float
        Dimensionless stride time T √(g / L) [1].
    emg : mapping of str to numpy.ndarray (N,)
    emg_source : mapping of str to str
    """

    name: str
    phase: np.ndarray
    hip_angle: np.ndarray
    knee_angle: np.ndarray
    hip_moment: np.ndarray
    knee_moment: np.ndarray
    stride: float
    emg: Mapping[str, np.ndarray]
    emg_source: Mapping[str, str]


def _template(name: str, gait: Gait, height: float, hip_moment: Any = None, knee_moment: Any = None,
              stride_time: float | None = None, emg: Mapping[str, Any] | None = None,
              emg_source: Mapping[str, str] | None = None) -> GaitTemplate:
    leg = LEG_LENGTH_RATIO * height
    moment_scale = 1.0 / (GRAVITY * leg)
    return GaitTemplate(
        name=name, phase=np.asarray(gait.phase, dtype=float), hip_angle=np.asarray(gait.hip_angle, dtype=float),
        knee_angle=np.asarray(gait.knee_angle, dtype=float),
        hip_moment=np.asarray(gait.hip_moment if hip_moment is None else hip_moment, dtype=float) * moment_scale,
        knee_moment=np.asarray(gait.knee_moment if knee_moment is None else knee_moment, dtype=float) * moment_scale,
        stride=float(gait.stride_time if stride_time is None else stride_time) * math.sqrt(GRAVITY / leg),
        emg={k: np.asarray(v, dtype=float) for k, v in (gait.emg if emg is None else emg).items()},
        emg_source=dict(gait.emg_source if emg_source is None else emg_source))


def _falisse_trials(path: Path, default: Gait) -> list[GaitTemplate]:
    import scipy.io

    try:
        root = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)["ExperimentalData"]
        qs, qdots = root.Q.subject1.Qs, root.Q.subject1.Qdots
        torques, strides = root.Torques.subject1, np.atleast_1d(root.StrideLength.subject1.all)
    except (OSError, KeyError, AttributeError, ValueError) as exc:
        raise GaitDataError(f"{path}: cannot read the falisse2019 per-trial data ({exc})") from None
    cols = [str(c) for c in np.atleast_1d(qs.colheaders)]
    hip_i, knee_i, tx_i = cols.index("hip_flexion"), cols.index("knee_angle"), cols.index("pelvis_tx")
    q, qd, tq = np.asarray(qs.all, float), np.asarray(qdots.all, float), np.asarray(torques.all, float)
    n = default.hip_angle.size
    out = []
    for trial in range(q.shape[-1]):
        speed = float(np.mean(qd[:, tx_i, trial]))
        stride_time = float(strides[trial]) / speed if speed > 0 and np.isfinite(strides[trial]) \
            else FALISSE2019_SUBJECT1_STRIDE_TIME
        rows = np.stack([np.radians(q[:, hip_i, trial]), -np.radians(q[:, knee_i, trial]),  # gait2392 knee
                         tq[:, hip_i, trial] / FALISSE2019_SUBJECT1_MASS,
                         -tq[:, knee_i, trial] / FALISSE2019_SUBJECT1_MASS])
        if not np.all(np.isfinite(rows)):
            continue
        phase = np.arange(rows.shape[1]) / rows.shape[1]
        hip, knee, hip_m, knee_m = periodic_resample(phase, rows, n)
        trial_gait = Gait(cycle_grid(n), stride_time, hip, knee, hip_m, knee_m, emg=dict(default.emg),
                          emg_source=dict(default.emg_source), mass=FALISSE2019_SUBJECT1_MASS,
                          provenance=f"falisse2019 subject1 trial {trial + 1}")
        out.append(_template(f"falisse2019 subject1 trial {trial + 1}", trial_gait,
                             FALISSE2019_SUBJECT1_HEIGHT_ESTIMATE))
    return out


def gait_templates(data_folder: str | Path | None) -> tuple[GaitTemplate, ...]:
    """The templates of the shared data folder (module docstring), or the built-in cycle's.

    Parameters
    ----------
    data_folder : path or None
        The shared datasets' folder (``falisse2019_subject1/ExperimentalData.mat`` and
        ``rajagopal2016_walk/``); None: the built-in default cycle only.
    """
    default = load_gait()
    if data_folder is None:
        return (_template("built-in default cycle", default, FALISSE2019_SUBJECT1_HEIGHT_ESTIMATE),)
    folder = Path(data_folder)
    if not folder.is_dir():
        raise ParameterError(f"{folder}: no such data folder; expected the shared datasets' folder")
    templates = _falisse_trials(folder / FALISSE2019_FILE, default)
    walk = read_rajagopal2016(folder / RAJAGOPAL2016_FOLDER, n_samples=default.hip_angle.size)
    emg = {"iliopsoas": default.emg["iliopsoas"], **walk.emg}
    source = {"iliopsoas": default.emg_source["iliopsoas"], **walk.emg_source}
    templates.append(_template("rajagopal2016 walk", walk, RAJAGOPAL2016_HEIGHT, emg=emg, emg_source=source))
    return tuple(templates)


def rescale(template: GaitTemplate, height: float, mass: float) -> Gait:
    """The cycle of ``template`` for a subject of ``height`` [m] and ``mass`` [kg] (Hof 1996)."""
    if not (0.5 <= height <= 2.5 and 10.0 <= mass <= 300.0):
        raise ParameterError(f"height {height} m, mass {mass} kg; expected 0.5–2.5 m and 10–300 kg")
    leg = LEG_LENGTH_RATIO * height
    scale = GRAVITY * leg
    return Gait(template.phase.copy(), template.stride * math.sqrt(leg / GRAVITY), template.hip_angle.copy(),
                template.knee_angle.copy(), template.hip_moment * scale, template.knee_moment * scale,
                emg={k: v.copy() for k, v in template.emg.items()}, emg_source=dict(template.emg_source),
                mass=float(mass), height=float(height),
                provenance=f"{VIRTUAL_PROVENANCE}: {template.name} rescaled to {height:.3f} m, {mass:.1f} kg "
                           "(Hof 1996 dimensionless moments and stride time)")
