"""Validation of the two-step calibration on real gait data (SPEC §4, §8).

* The built-in default cycle (Falisse et al. 2019 subject 1 angles and moments, measured rectus
  femoris / hamstrings EMG, Rajagopal et al. 2016 gluteus maximus EMG, published iliopsoas timing
  pattern) needs no shared data.  The improved variant, with the default subject anatomy and
  with the paper's (``anatomy="paper"``, the default before issue 10), must reach the paper's bar
  (joint Pearson r² ≥ 0.883, RMSE ≤ 0.18 N·m/kg; Luo et al. 2022 §3.1), and the step-I
  activations must lie in [0, 1] at every sample.  The paper-faithful variant's numbers are
  recorded, not asserted (it does not reach the bar on these data; see docs/calibration.md).
* The Rajagopal et al. 2016 cycle (held out, read with the gait module's reader from
  ``../shared/data``; nothing is tuned to it): the metrics are recorded.

Run with ``-s`` to see the numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from exotendon.gait import read_gait
from exotendon.names import MUSCLES

from exotendon import calibration as C

#: The paper's joint-level result (Luo et al. 2022 §3.1, Figure 4a).
PAPER_JOINT_PEARSON_R2 = 0.883
PAPER_JOINT_RMSE = 0.18  # N·m/kg


def _summary(label: str, cal) -> str:
    m = cal.metrics
    per = ", ".join(
        f"{k}: r²={m.activation_pearson_r2[k]:.3f} R²={m.activation_r2[k]:.3f} "
        f"RMSE={m.activation_rmse[k]:.3f}"
        for k in MUSCLES
    )
    return (
        f"{label}: joint R²={m.joint_r2:.3f} r²={m.joint_pearson_r2:.3f} "
        f"RMSE={m.joint_rmse:.3f} N·m/kg; metabolic {m.metabolic_energy:.1f} J/cycle "
        f"({m.metabolic_rate:.2f} W/kg); unknowns {m.n_unknowns_h}; muscles [{per}]; "
        f"feasible {dict(m.activation_feasible)}"
    )


def _record(record_property, label: str, cal) -> None:
    m = cal.metrics
    for key in ("joint_r2", "joint_pearson_r2", "joint_rmse", "metabolic_energy", "metabolic_rate"):
        record_property(f"{label}.{key}", float(getattr(m, key)))
    print("\n" + _summary(label, cal))


def _assert_activations_in_unit_interval(cal) -> None:
    b = cal.timeseries.activation.values
    assert np.all(np.isfinite(b))
    lo, hi = float(b.min()), float(b.max())
    assert lo >= -C.ACTIVATION_TOLERANCE and hi <= 1.0 + C.ACTIVATION_TOLERANCE, (lo, hi)
    assert all(cal.metrics.activation_feasible.values())


@pytest.fixture(scope="module")
def improved(default_calibration):
    """``calibrate(load_gait(), variant="improved", seed=0)``: the session's default calibration
    (root conftest.py; the defaults are the improved variant and seed 0), the default model since
    issue 10: the subject's own anatomy."""
    assert (default_calibration.settings.variant, default_calibration.settings.seed) == ("improved", 0)
    return default_calibration


@pytest.fixture(scope="module")
def improved_paper(paper_anatomy_calibration):
    # the paper's model with the improved variant (the default before issue 10): the session's
    # calibrate(load_gait(), model=ModelSettings(anatomy="paper")) (root conftest.py; the
    # defaults are the improved variant and seed 0)
    assert (paper_anatomy_calibration.settings.variant, paper_anatomy_calibration.settings.seed) == ("improved", 0)
    return paper_anatomy_calibration


def test_improved_variant_reaches_the_paper_bar_on_the_default_cycle(improved, record_property):
    _record(record_property, "default.improved", improved)
    m = improved.metrics
    assert m.joint_pearson_r2 >= PAPER_JOINT_PEARSON_R2
    assert m.joint_rmse <= PAPER_JOINT_RMSE
    assert m.n_unknowns_h == 30  # m, n, 4 delays, 4 gains, 4 baselines, 4 shape factors, 3 × 4 muscle factors; no β
    # the delay found is a physiological electromechanical delay (bounded 0-100 ms)
    assert 0.0 <= improved.step_h.delay <= 0.100


def test_improved_paper_anatomy_reaches_the_paper_bar_on_the_default_cycle(improved_paper, record_property):
    _record(record_property, "default.improved_paper_anatomy", improved_paper)
    m = improved_paper.metrics
    assert m.joint_pearson_r2 >= PAPER_JOINT_PEARSON_R2
    assert m.joint_rmse <= PAPER_JOINT_RMSE
    assert m.n_unknowns_h == 24  # 6 β, m, n, 4 delays, 4 gains, 4 baselines, 4 shape factors
    # the delay found is a physiological electromechanical delay (bounded 0-100 ms)
    assert 0.0 <= improved_paper.step_h.delay <= 0.100


def test_improved_step_i_activations_within_unit_interval(improved, improved_paper):
    _assert_activations_in_unit_interval(improved)
    _assert_activations_in_unit_interval(improved_paper)


@pytest.mark.parametrize("which", ["improved", "improved_paper"])
def test_improved_model_moment_is_muscles_plus_passive(which, request):
    improved = request.getfixturevalue(which)
    ts = improved.timeseries
    mass = improved.settings.model_mass
    np.testing.assert_allclose(
        ts.model_hip_moment.values,
        ts.muscle_moment.sum("muscle").values / mass + ts.passive_moment.values,
        rtol=1e-12,
        atol=1e-12,
    )


def test_paper_variant_on_the_default_cycle_is_recorded(paper_variant_calibration, improved, improved_paper,
                                                        record_property):
    # root conftest.py: calibrate(load_gait(), variant="paper"), seed 0, once per session
    paper = paper_variant_calibration
    assert (paper.settings.variant, paper.settings.seed) == ("paper", 0)
    _record(record_property, "default.paper", paper)
    m = paper.metrics
    assert m.n_unknowns_h == 8
    assert math.isfinite(m.joint_rmse) and math.isfinite(m.metabolic_energy)
    # more unknowns can only help the step-H objective (the improved box contains the paper's
    # point: delay 0, gain 1, baseline 0); a worse improved fit would be an optimizer failure
    assert improved_paper.metrics.joint_rmse <= m.joint_rmse + 1e-9
    # and the default (subject anatomy) fits better than the paper's 8-unknown model
    assert improved.metrics.joint_rmse <= m.joint_rmse + 1e-9


def test_rajagopal2016_cycle_is_calibrated_and_recorded(shared_data, rajagopal2016_calibration, record_property):
    gait = read_gait(shared_data / "rajagopal2016_walk")
    # "improved", seed 0 is the session's rajagopal2016_calibration (root conftest.py: the defaults)
    assert (rajagopal2016_calibration.settings.variant, rajagopal2016_calibration.settings.seed) == ("improved", 0)
    for variant in ("improved", "paper"):
        cal = rajagopal2016_calibration if variant == "improved" else C.calibrate(gait, variant=variant, seed=0)
        _record(record_property, f"rajagopal2016.{variant}", cal)
        m = cal.metrics
        assert math.isfinite(m.joint_rmse) and 0.0 <= m.joint_pearson_r2 <= 1.0
        assert m.metabolic_energy > 0.0
