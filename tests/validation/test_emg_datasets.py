"""Validation of exotendon.emg on the two shared datasets (docs/emg.md reports these numbers).

The first tests read *all* channels from the files themselves: falisse2019's 14 mean envelopes
on its 0-99 % grid, rajagopal2016's 10 envelopes over the cycle 0.2505-1.395 s (heel strikes of
exotendon.readers), linearly interpolated on a 100-sample grid. The last ones check that the
readers' Gait.emg_auxiliary (the unmapped channels) gives the same flags in a calibration.
"""

from __future__ import annotations

import numpy as np
import pytest

from exotendon.emg import EmgSettings, crosstalk_report, emg_activations, process_envelopes
from exotendon.readers.rajagopal2016 import RAJAGOPAL2016_HEEL_STRIKES

pytestmark = pytest.mark.shared_data

N = 100


@pytest.fixture(scope="module")
def falisse_channels(shared_data) -> dict[str, np.ndarray]:
    import scipy.io

    path = shared_data / "falisse2019_subject1" / "ExperimentalData.mat"
    emg = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)["ExperimentalData"].EMG.subject1
    return {str(c): np.asarray(emg.mean[:, i], dtype=float) for i, c in enumerate(emg.colheaders)}


@pytest.fixture(scope="module")
def rajagopal_channels(shared_data) -> dict[str, np.ndarray]:
    lines = (shared_data / "rajagopal2016_walk" / "electromyography.sto").read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    names = lines[k + 1].split("\t")
    data = np.loadtxt(lines[k + 2:])
    hs0, hs1 = RAJAGOPAL2016_HEEL_STRIKES
    t = hs0 + np.arange(N) / N * (hs1 - hs0)
    return {n: np.interp(t, data[:, 0], data[:, i]) for i, n in enumerate(names) if n != "time"}


FALISSE_MAPPED = ("Rectus-femoris", "Hamstrings-medialis", "Hamstrings-lateralis")
RAJAGOPAL_MAPPED = ("rectus_femoris", "gluteus_maximus", "medial_hamstrings", "biceps_femoris")


def test_falisse2019_rectus_femoris_is_flagged_as_vastus_crosstalk(falisse_channels):
    rep = crosstalk_report(falisse_channels, checked=FALISSE_MAPPED)
    print("\nfalisse2019 subject1\n" + rep.summary())
    assert rep.r("Rectus-femoris", "Vastus-lateralis", "cycle") == pytest.approx(0.81, abs=0.01)
    assert rep.r("Rectus-femoris", "Vastus-lateralis", "stance") == pytest.approx(0.92, abs=0.01)
    assert rep.r("Rectus-femoris", "Vastus-medialis", "stance") == pytest.approx(0.90, abs=0.01)
    assert rep.crosstalk == ("rectus_femoris",)
    assert rep.baseline == ()  # floors 0.05-0.15 of peak
    assert rep.floors["rectus_femoris"] == pytest.approx(0.15, abs=0.01)


def test_rajagopal2016_gluteus_maximus_never_falls_silent_and_follows_gluteus_medius(rajagopal_channels):
    rep = crosstalk_report(rajagopal_channels, checked=RAJAGOPAL_MAPPED)
    print("\nrajagopal2016\n" + rep.summary())
    assert rep.floors["gluteus_maximus"] == pytest.approx(0.40, abs=0.01)
    assert rep.baseline == ("gluteus_maximus",)
    # rectus femoris here has its own (swing) pattern: no vastus crosstalk
    assert rep.r("rectus_femoris", "vastus_lateralis", "cycle") == pytest.approx(0.28, abs=0.01)
    assert rep.r("rectus_femoris", "vastus_lateralis", "stance") == pytest.approx(0.21, abs=0.01)
    # gluteus maximus follows gluteus medius (both are loading-response muscles, so this flags a
    # channel to inspect, not proven crosstalk; together with its 40 % floor it is suspect)
    assert rep.r("gluteus_maximus", "gluteus_medius", "cycle") == pytest.approx(0.81, abs=0.01)
    assert rep.r("gluteus_maximus", "gluteus_medius", "stance") == pytest.approx(0.86, abs=0.01)
    assert rep.crosstalk == ("gluteus_maximus",)


@pytest.mark.parametrize("dataset", ["falisse", "rajagopal"])
@pytest.mark.parametrize("baseline", ["minimum", "percentile"])
def test_processed_envelopes_are_in_unit_interval_and_reach_zero(dataset, baseline, request):
    channels = request.getfixturevalue(f"{dataset}_channels")
    mapped = FALISSE_MAPPED if dataset == "falisse" else RAJAGOPAL_MAPPED
    raw = np.stack([channels[c] for c in mapped])
    s = EmgSettings(baseline=baseline)
    e = process_envelopes(raw, s)
    assert e.min() >= 0.0 and e.max() <= 1.0
    assert np.all(e.min(axis=1) == 0.0) and np.allclose(e.max(axis=1), 1.0)
    floors_before = raw.min(axis=1) / raw.max(axis=1)
    print(f"\n{dataset} {baseline}: floor/peak before", dict(zip(mapped, floors_before.round(3))),
          "after", dict(zip(mapped, e.min(axis=1).round(3))))
    a = emg_activations(raw, 1.05, s, muscles=list(mapped), delay=np.full((3, len(mapped)), 0.05))
    assert float(a.min()) >= 0.0 and float(a.max()) <= 1.0


# ----------------------------------------------------------------------------- the readers' auxiliary EMG
# The readers now keep the unmapped channels (Gait.emg_auxiliary), so the same flags come out of
# a real calibration; the numbers are those of the tables above (docs/emg.md), to ±0.01.


def test_falisse2019_reader_keeps_the_neighbour_channels(shared_data, falisse_channels):
    from exotendon.readers import read_gait

    g = read_gait(shared_data / "falisse2019_subject1" / "ExperimentalData.mat", kind="falisse2019")
    assert list(g.emg) == ["rectus_femoris", "hamstrings"]
    # every channel but the one mapped alone (Rectus-femoris); the hamstrings' two parts are kept
    assert len(g.emg_auxiliary) == len(falisse_channels) - 1 and "rectus_femoris" not in g.emg_auxiliary
    for name in ("Vastus-lateralis", "Vastus-medialis", "Tensor-fasciae-latae", "Gluteus-medialis",
                 "Hamstrings-lateralis"):
        raw = np.clip(falisse_channels[name], 0.0, None)
        key = name.lower().replace("-", "_")
        np.testing.assert_allclose(g.emg_auxiliary[key], raw / raw.max(), rtol=0, atol=1e-12)  # same grid: exact
    rep = crosstalk_report({**g.emg_auxiliary, **g.emg}, checked=list(g.emg))
    assert rep.r("rectus_femoris", "vastus_lateralis", "cycle") == pytest.approx(0.81, abs=0.01)
    assert rep.r("rectus_femoris", "vastus_lateralis", "stance") == pytest.approx(0.92, abs=0.01)
    assert rep.crosstalk == ("rectus_femoris",)


@pytest.mark.parametrize("route", ["rajagopal2016", "opensim"])
def test_rajagopal2016_calibration_flags_gluteus_maximus(shared_data, route):
    from exotendon.calibration import CalibrationSettings
    from exotendon.calibration.problem import Problem
    from exotendon.readers import OpenSimFiles, read_gait, read_rajagopal2016

    folder = shared_data / "rajagopal2016_walk"
    if route == "rajagopal2016":
        g = read_rajagopal2016(folder)
    else:  # the OpenSim reader on the same files, one measured cycle window
        files = OpenSimFiles(folder / "coordinates.sto", folder / "id_walk.sto", emg=folder / "electromyography.sto")
        g = read_gait(files, window=(0.45, 1.5945), mass=85.07)
    assert {"vastus_lateralis", "vastus_medius", "gluteus_medius", "biceps_femoris", "medial_hamstrings"} <= set(
        g.emg_auxiliary)
    assert not set(g.emg_auxiliary) & {"rectus_femoris", "gluteus_maximus"}  # mapped alone: model channels
    if route == "opensim":
        return  # another window: the table's numbers are those of the heel-strike cycle
    rep = Problem.build(g, CalibrationSettings()).crosstalk
    print("\nrajagopal2016 calibration\n" + rep.summary())
    assert rep.crosstalk == ("gluteus_maximus",) and rep.baseline == ("gluteus_maximus",)
    assert rep.r("gluteus_maximus", "gluteus_medius", "cycle") == pytest.approx(0.81, abs=0.01)
    assert rep.r("gluteus_maximus", "gluteus_medius", "stance") == pytest.approx(0.86, abs=0.01)
    assert rep.r("rectus_femoris", "vastus_lateralis", "cycle") == pytest.approx(0.28, abs=0.01)
    assert rep.floors["gluteus_maximus"] == pytest.approx(0.40, abs=0.01)


def test_default_cycle_neighbours_are_falisse2019_subject1s(shared_data):
    from exotendon.gait import load_gait
    from exotendon.readers import read_gait

    falisse = read_gait(shared_data / "falisse2019_subject1" / "ExperimentalData.mat", kind="falisse2019")
    default = load_gait()
    for key in ("vastus_lateralis", "vastus_medialis", "tensor_fasciae_latae"):
        np.testing.assert_allclose(default.emg_auxiliary[key], falisse.emg_auxiliary[key], atol=1e-8)
    # no gluteus medius: the default's gluteus maximus is another subject's
    assert "gluteus_medialis" not in default.emg_auxiliary
