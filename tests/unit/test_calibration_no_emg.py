"""Calibration on a trial without EMG (issue 11 item 3): an OpenSim IK + ID trial, kinematics and
moments only, calibrated on static-optimization test curves and swept."""

from __future__ import annotations

import json

import numpy as np
import pytest

from exotendon import calibration as C
from exotendon.calibration import no_emg
from exotendon.calibration.results import scalar_metrics
from exotendon.readers import read_gait
from exotendon.readers.opensim_files import OpenSimFiles
from exotendon.stiffness_sweep import sweep


@pytest.fixture(scope="module")
def ik_id_trial(shared_data):
    d = shared_data / "rajagopal2016_walk"
    mass = read_gait(d).mass  # the subject's mass (the ID moments are in N·m)
    gait = read_gait(OpenSimFiles(d / "coordinates.sto", d / "id_walk.sto"), mass=mass)
    assert not no_emg.has_emg(gait)
    return gait


@pytest.fixture(scope="module")
def no_emg_calibration(ik_id_trial):
    """``calibrate(ik_id_trial, CalibrationSettings(popsize=6, maxiter=20))`` and its
    ``sweep(cal, [0.0, 50.0])``, computed once for the module's two tests (read-only)."""
    cal = C.calibrate(ik_id_trial, C.CalibrationSettings(popsize=6, maxiter=20))
    return cal, sweep(cal, [0.0, 50.0])


def test_so_activation_meets_the_moment_within_bounds():
    rng = np.random.default_rng(0)
    c = rng.normal(size=(4, 50)) * 40.0
    reachable = np.clip(c, 0, None).sum(axis=0) * 0.5
    a = no_emg.so_activation(c, reachable)
    assert a.min() >= 0.0 and a.max() <= 1.0
    np.testing.assert_allclose((c * a).sum(axis=0), reachable, rtol=1e-9, atol=1e-9)
    out = no_emg.so_activation(c, np.clip(c, 0, None).sum(axis=0) * 2.0)  # out of reach: saturates
    np.testing.assert_allclose(out, (c > 0).astype(float), atol=1e-12)


def test_calibrate_and_sweep_without_emg(no_emg_calibration):
    cal, ds = no_emg_calibration  # calibrate(ik_id_trial, popsize=6, maxiter=20), sweep(cal, [0.0, 50.0])
    m = cal.metrics
    assert m.emg_used is False and m.emg_pearson_r2 == {} and not any(m.emg_measured.values())
    assert cal.timeseries.attrs["emg_crosstalk"] == "{}"
    assert set(json.loads(cal.timeseries.test_activation.attrs["source"]).values()) == {no_emg.SO_SOURCE}
    assert m.joint_r2 > 0.9
    assert np.all(np.isfinite(ds["total_metabolic_energy"].values))
    assert np.isnan(scalar_metrics(cal)["emg_pearson_r2_hamstrings"])


def test_summary_and_report_say_no_emg_was_used(no_emg_calibration, default_calibration, default_sweep):
    """Issue 11 item 3: summary.json and the report say that no EMG was used (and that it was,
    on the default cycle)."""
    from exotendon.report import build_summary, render_report

    cal, ds = no_emg_calibration  # the module's calibration of the IK + ID trial and its sweep
    summary = build_summary(ds, metrics=cal.metrics)
    assert summary["emg_used"] is False
    assert all(v["emg_pearson_r2"] is None for v in summary["muscles"].values())
    assert "No EMG was used" in render_report(summary, {})
    used = build_summary(default_sweep, metrics=default_calibration.metrics)
    assert used["emg_used"] is True and "EMG was used" in render_report(used, {})
    assert used["muscles"]["hamstrings"]["emg_pearson_r2"] == pytest.approx(
        default_calibration.metrics.emg_pearson_r2["hamstrings"])
