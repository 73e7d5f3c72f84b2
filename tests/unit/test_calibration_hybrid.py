"""Opt-in hybrid test curves (issue 11): ``unmeasured_curves = "static_optimization"`` gives the
muscles without EMG (the iliopsoas's published pattern) the static-optimization curve on the
starting model and leaves every measured curve as it is; the default ("pattern") is unchanged."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotendon import calibration as C
from exotendon.activation import test_activations
from exotendon.calibration import no_emg
from exotendon.calibration import problem as CP
from exotendon.calibration.api import resolved_inputs
from exotendon.config import settings_from_tables
from exotendon.curves import get_curve_set
from exotendon.errors import ConfigError
from exotendon.gait import load_gait
from tests.session_cache import cached_calibration, fingerprint

QUICK = C.CalibrationSettings(popsize=6, maxiter=10)
HYBRID = dataclasses.replace(QUICK, unmeasured_curves="static_optimization")


@pytest.fixture(scope="module")
def gait():
    return load_gait()


def test_default_is_the_pattern_and_the_calibration_is_unchanged(gait, session_cache):
    assert C.CalibrationSettings().unmeasured_curves == "pattern"
    assert "unmeasured_curves" not in C.CalibrationSettings().to_dict()  # default files keep their layout
    p = CP.Problem.build(gait, QUICK)
    direct = test_activations(gait, emg_map=dict(QUICK.emg_map), muscles=p.muscles_h.names)
    np.testing.assert_array_equal(p.test_activation.values, direct.values)  # the path before the option
    assert p.test_activation.attrs["source"] == direct.attrs["source"]
    # the explicit default is the same calibration: the same resolved inputs bit for bit (so one
    # computation through the session cache, tests/session_cache.py; calibrate is deterministic
    # for its inputs, test_calibration.py::test_same_seed_gives_identical_parameters)
    explicit_settings = dataclasses.replace(QUICK, unmeasured_curves="pattern")
    assert explicit_settings == QUICK
    assert fingerprint(resolved_inputs(gait, explicit_settings)) == fingerprint(resolved_inputs(gait, QUICK))
    implicit = cached_calibration(session_cache, C.api.calibrate, gait, QUICK)
    explicit = cached_calibration(session_cache, C.api.calibrate, gait, explicit_settings)
    assert explicit.step_h == implicit.step_h and explicit.metrics == implicit.metrics
    assert explicit.timeseries.equals(implicit.timeseries)  # bit-identical arrays
    assert implicit.timeseries.attrs["unmeasured_curves"] == "pattern"


def test_static_optimization_replaces_only_the_unmeasured_curve(gait, tmp_path):
    base = CP.Problem.build(gait, QUICK)
    hybrid = CP.Problem.build(gait, HYBRID)
    names = list(base.muscles_h.names)
    measured = base.test_activation["measured"].values
    assert names[int(np.flatnonzero(~measured)[0])] == "iliopsoas" and (~measured).sum() == 1
    np.testing.assert_array_equal(hybrid.test_activation.values[measured], base.test_activation.values[measured])
    np.testing.assert_array_equal(hybrid.emg[measured], base.emg[measured])  # EMG chain rows too
    np.testing.assert_array_equal(hybrid.test_activation["measured"].values, measured)
    so = no_emg.so_test_activations(gait, base.muscles_h, base.geometry, curves=get_curve_set(QUICK.curves),
                                    pennation=base.settings.pennation, model_mass=base.settings.model_mass)
    ilio = hybrid.test_activation.sel(muscle="iliopsoas").values
    np.testing.assert_array_equal(ilio, so.sel(muscle="iliopsoas").values)
    assert ilio.max() == pytest.approx(1.0) and ilio.min() >= 0.0
    assert np.abs(ilio - base.test_activation.sel(muscle="iliopsoas").values).max() > 0.1  # a different timing
    source = hybrid.test_activation.attrs["source"]
    assert source["iliopsoas"] == no_emg.HYBRID_SOURCE and source["iliopsoas"].startswith("static optimization (hybrid)")
    assert {k: v for k, v in source.items() if k != "iliopsoas"} == {
        k: v for k, v in base.test_activation.attrs["source"].items() if k != "iliopsoas"}
    # the same inputs as the hand-built construction it replaces (the curve put into gait.emg)
    built = dataclasses.replace(gait, emg={**gait.emg, "iliopsoas": so.sel(muscle="iliopsoas").values},
                                emg_source={**gait.emg_source, "iliopsoas": "static optimization"})
    by_hand = CP.Problem.build(built, QUICK)
    np.testing.assert_array_equal(by_hand.test_activation.values, hybrid.test_activation.values)
    np.testing.assert_array_equal(by_hand.emg, hybrid.emg)
    cal = C.calibrate(gait, HYBRID)
    assert cal.timeseries.attrs["unmeasured_curves"] == "static_optimization"
    assert '"static optimization (hybrid)' in cal.timeseries.test_activation.attrs["source"]
    again = C.Calibration.load(cal.save(tmp_path / "cal.json"))
    assert again.settings.unmeasured_curves == "static_optimization" and again.step_h == cal.step_h


def test_unmeasured_curves_from_toml_and_a_bad_value():
    s = settings_from_tables({"calibration": {"unmeasured_curves": "static_optimization"}})
    assert s.calibration.unmeasured_curves == "static_optimization"
    with pytest.raises(ConfigError, match=r"\[calibration\] unmeasured_curves = \"emg\": expected one of"):
        settings_from_tables({"calibration": {"unmeasured_curves": "emg"}})
