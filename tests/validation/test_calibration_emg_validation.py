"""Issue 11 targets of the default, EMG-informed calibration (docs/calibration.md, "The improved
objective").

* Default cycle, default settings (``test_curves="auto"`` resolves to the exotendon.emg chain):
  joint R² ≥ 0.93 and RMSE ≤ 0.08 N·m/kg; Pearson r² of the model activation against the
  processed EMG envelope ≥ 0.70 for rectus femoris, gluteus maximus and hamstrings; every
  activation (step H and step I) in [0, 1].
* rajagopal2016 (held out, the same defaults, nothing tuned): per-muscle r² ≥ 0.6 and activations
  in [0, 1] are asserted; joint R² ≥ 0.90 is not reached yet (strict xfail: the test fails the
  day it passes, so the marker must then go). Why (docs/calibration.md, "Why rajagopal2016 falls
  short of R² 0.90"): the iliopsoas test curve, a published timing pattern, starts too late for
  this subject's hip flexion moment. Two tests check that account: the residual is a flexion
  deficit in 40–59 % GC with the iliopsoas's timing and strength unknowns on their bounds, and
  with the iliopsoas curve from static optimization (the opt-in
  ``unmeasured_curves="static_optimization"``) the same defaults reach the joint target.
* Over 5 seeds: joint R² spread ≤ 0.01 and spread of the metabolic energy ≤ 5 % (max − min over
  the mean). Seed 0 is the session's default calibration (root conftest.py).

Run with ``-s`` to see the numbers.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from exotendon.calibration import ACTIVATION_TOLERANCE, STRENGTH_FACTOR_BOUNDS, CalibrationSettings, calibrate
from exotendon.calibration.no_emg import HYBRID_SOURCE
from exotendon.emg import EMD_MIN, SHAPE_FACTOR_MIN
from exotendon.readers import read_gait

TARGET_MUSCLES = ("rectus_femoris", "gluteus_maximus", "hamstrings")


def _print(label, cal):
    m = cal.metrics
    per = " / ".join(f"{k} {m.emg_pearson_r2[k]:.2f}" for k in cal.muscles.names)
    print(f"\n{label}: R²={m.joint_r2:.3f} RMSE={m.joint_rmse:.3f} E={m.metabolic_energy:.1f} J; emg r² {per}")


def _assert_unit_interval(cal):
    for name in ("step_h_activation", "activation"):
        a = cal.timeseries[name].values
        assert np.all(np.isfinite(a)), name
        assert a.min() >= -ACTIVATION_TOLERANCE and a.max() <= 1.0 + ACTIVATION_TOLERANCE, (name, a.min(), a.max())


@pytest.fixture(scope="module")
def rajagopal(rajagopal2016_calibration):
    # root conftest.py: calibrate(read_gait(shared_data / "rajagopal2016_walk")), once per session
    return rajagopal2016_calibration


def test_default_cycle_meets_the_joint_and_muscle_targets(default_calibration):
    cal = default_calibration
    _print("default", cal)
    assert cal.settings.test_curves == "emg"  # the default resolves to the EMG chain with EMG
    assert cal.metrics.joint_r2 >= 0.93
    assert cal.metrics.joint_rmse <= 0.08
    for k in TARGET_MUSCLES:
        assert cal.metrics.emg_pearson_r2[k] >= 0.70, (k, cal.metrics.emg_pearson_r2[k])
    _assert_unit_interval(cal)


def test_rajagopal2016_muscle_level_and_activations(rajagopal):
    _print("rajagopal2016", rajagopal)
    measured = [k for k, v in rajagopal.metrics.emg_measured.items() if v]
    assert measured
    for k in measured:
        assert rajagopal.metrics.emg_pearson_r2[k] >= 0.6, (k, rajagopal.metrics.emg_pearson_r2[k])
    _assert_unit_interval(rajagopal)


@pytest.mark.xfail(strict=True, reason="rajagopal2016 joint R² is about 0.80: the iliopsoas's published "
                   "timing pattern (50-75 % GC) starts about 160 ms too late for this subject's hip flexion "
                   "moment (peak at 53 % GC) and no other model muscle may supply it: docs/calibration.md, "
                   "'Why rajagopal2016 falls short of R² 0.90'")
def test_rajagopal2016_joint_r2_target(rajagopal):
    assert rajagopal.metrics.joint_r2 >= 0.90


def test_rajagopal2016_shortfall_is_a_late_stance_flexion_deficit(rajagopal):
    # docs/calibration.md, "Why rajagopal2016 falls short of R² 0.90" (measured: mean residual
    # -0.22 N·m/kg over 40-59 % GC, 54 % of the squared residual in 30-59 % GC)
    ts = rajagopal.timeseries
    residual = ts.model_hip_moment.values - ts.measured_hip_moment.values
    assert residual[40:60].mean() < -0.15
    assert (residual[30:60] ** 2).sum() / (residual**2).sum() > 0.4
    # everything that could make the iliopsoas act earlier or stronger is on its bound
    h, i = rajagopal.step_h, rajagopal.muscles.names.index("iliopsoas")
    assert h.delays[i] == pytest.approx(EMD_MIN, abs=1e-3)
    assert h.shape_factor[i] == pytest.approx(SHAPE_FACTOR_MIN, abs=0.01)
    assert h.strength[i] == pytest.approx(STRENGTH_FACTOR_BOUNDS[1], abs=0.01)


def test_rajagopal2016_reaches_the_joint_target_with_an_iliopsoas_curve_from_static_optimization(shared_data):
    # the diagnosis's counter-check, the opt-in hybrid curves: keep the measured muscles on their
    # EMG, give only the iliopsoas (no EMG: a published pattern) the timing of the static
    # optimization on the subject's model (calibration.no_emg); measured: R² 0.961 (0.962 before
    # the issue-13 optimizer; the same as the former hand-built curve to the last digit),
    # r² 0.97 / 0.94 / 0.91
    gait = read_gait(shared_data / "rajagopal2016_walk")
    cal = calibrate(gait, CalibrationSettings(unmeasured_curves="static_optimization"))
    assert json.loads(cal.timeseries.test_activation.attrs["source"])["iliopsoas"] == HYBRID_SOURCE
    _print("rajagopal2016, iliopsoas from static optimization", cal)
    assert cal.metrics.joint_r2 >= 0.90
    for k in TARGET_MUSCLES:
        assert cal.metrics.emg_pearson_r2[k] >= 0.6, (k, cal.metrics.emg_pearson_r2[k])
    _assert_unit_interval(cal)


@pytest.fixture(scope="module")
def five_seeds(default_gait, default_calibration):
    cals = [default_calibration] + [calibrate(default_gait, seed=s) for s in (1, 2, 3, 4)]
    r2 = np.array([c.metrics.joint_r2 for c in cals])
    energy = np.array([c.metrics.metabolic_energy for c in cals])
    print(f"\n5 seeds: R² {r2.round(4).tolist()}  energy {energy.round(1).tolist()} J")
    return cals, r2, energy


def test_five_seed_joint_r2_spread_and_activations(five_seeds):
    cals, r2, _ = five_seeds
    assert r2.max() - r2.min() <= 0.01
    for c in cals:
        _assert_unit_interval(c)


def test_five_seed_energy_spread(five_seeds):
    # the pattern-search polish walks the flat valley between the extensor scale and the
    # hamstrings' gain (calibration/kernel.py; was 8 % with the DE and L-BFGS-B alone)
    _, _, energy = five_seeds
    assert (energy.max() - energy.min()) / energy.mean() <= 0.05
