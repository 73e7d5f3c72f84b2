"""The path-geometry adapter of the anatomical model (exotendon.geometry.PathGeometry, issue 10).

Moment arms are the exact negative derivatives of the MTU length polynomials (virtual work) and
the MTU velocity is −Σ r q̇, checked against central finite differences over the default cycle.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotendon import geometry as G
from exotendon.anatomical_model import (
    anatomical_model, gait_anatomy_name, muscle_set_from_anatomy, subject_anatomy,
)
from exotendon.errors import ParameterError
from exotendon.gait import load_gait
from exotendon.paths import load_anatomy

NAMES = ("falisse2019_subject1", "rajagopal2016")


@pytest.fixture(scope="module")
def gait():
    return load_gait()


@pytest.mark.parametrize("name", NAMES)
def test_moment_arm_is_minus_the_length_derivative(name, gait):
    g = G.PathGeometry.from_anatomy(load_anatomy(name))
    hip, knee = np.asarray(gait.hip_angle), np.asarray(gait.knee_angle)
    h = 1e-6  # rad
    arms = G.moment_arms(hip, knee, g)
    d_hip = (G.mtu_length(hip + h, knee, g) - G.mtu_length(hip - h, knee, g)) / (2 * h)
    d_knee = (G.mtu_length(hip, knee + h, g) - G.mtu_length(hip, knee - h, g)) / (2 * h)
    np.testing.assert_allclose(arms.hip, -d_hip, atol=1e-8)
    np.testing.assert_allclose(arms.knee, -d_knee, atol=1e-8)
    # monoarticular muscles have no knee arm; flexors have positive hip arms at 0°, 0°
    assert np.all(arms.knee[~g.crosses_knee] == 0.0)


@pytest.mark.parametrize("name", NAMES)
def test_mtu_velocity_matches_the_time_derivative_of_length_over_the_cycle(name, gait):
    g = G.PathGeometry.from_anatomy(load_anatomy(name))
    v = G.mtu_velocity(gait.hip_angle, gait.knee_angle, gait.hip_velocity, gait.knee_velocity, g)
    # the cycle's angles are periodic: differentiate L(t) with a periodic central difference
    length = G.mtu_length(gait.hip_angle, gait.knee_angle, g)
    dt = gait.stride_time / gait.n_samples
    fd = (np.roll(length, -1, axis=-1) - np.roll(length, 1, axis=-1)) / (2 * dt)
    scale = np.abs(v).max(axis=-1, keepdims=True)
    assert np.max(np.abs(v - fd) / scale) < 0.03  # second-order difference on 100 samples
    # and exactly −Σ r q̇
    arms = G.moment_arms(gait.hip_angle, gait.knee_angle, g)
    np.testing.assert_allclose(v, -(arms.hip * gait.hip_velocity + arms.knee * gait.knee_velocity),
                               rtol=0, atol=1e-15)


def test_population_shape_and_no_beta(gait):
    g = G.PathGeometry.from_anatomy(load_anatomy())
    assert g.n_beta == 0 and g.beta.shape == (0,) and g.beta_bounds.shape == (0, 2)
    pop = np.zeros((5, 0))
    assert G.mtu_length(gait.hip_angle, gait.knee_angle, g, beta=pop).shape == (5, 4, gait.n_samples)
    assert G.moment_arms(gait.hip_angle, gait.knee_angle, g, beta=pop).hip.shape == (5, 4, gait.n_samples)
    assert G.beta_range(gait.hip_angle, gait.knee_angle, g, beta=pop).minimum.shape == (5, 0)
    assert G.passive_hip_moment(gait.hip_angle, gait.knee_angle, law=g.passive_moment_law).max() == 0.0
    back = G.geometry_from_dict(g.to_dict())
    assert isinstance(back, G.PathGeometry) and back == g
    with pytest.raises(ParameterError, match="passive_moment_law"):
        G.PathGeometry(g.paths, passive_moment_law="nope")


def test_each_cycle_gets_its_own_subject_and_others_a_scaled_model(gait):
    assert gait_anatomy_name(gait) == "falisse2019_subject1"
    muscles, geometry, mass = anatomical_model(gait)
    anatomy = load_anatomy("falisse2019_subject1")
    assert mass == pytest.approx(anatomy.subject_mass)
    np.testing.assert_allclose([m.max_isometric_force for m in muscles], anatomy.parameter("max_isometric_force"))
    np.testing.assert_allclose([m.tendon_slack_length for m in muscles], anatomy.parameter("tendon_slack_length"))
    assert muscles.hip_action == ("flexor", "flexor", "extensor", "extensor")
    assert geometry.names == muscles.names
    # a cycle of nobody we know: the Rajagopal model scaled to its height and mass
    other = dataclasses.replace(gait, provenance="lab X", height=1.60, mass=55.0)
    assert gait_anatomy_name(other) is None
    scaled = subject_anatomy(other)
    ref = load_anatomy("rajagopal2016")
    assert scaled.subject_height == 1.60 and scaled.subject_mass == 55.0
    np.testing.assert_allclose(scaled.parameter("optimal_fiber_length"),
                               ref.parameter("optimal_fiber_length") * 1.60 / ref.subject_height)
    np.testing.assert_allclose(scaled.parameter("max_isometric_force"),
                               ref.parameter("max_isometric_force") * 55.0 / ref.subject_mass)
    assert "Handsfield" in scaled.metadata["chosen_because"]
    assert muscle_set_from_anatomy(scaled).names == muscles.names


def test_a_normal_run_never_imports_opensim(gait):
    import subprocess
    import sys

    # gc.freeze() after the print: the garbage collections of the interpreter's exit (~0.25 CPU-s)
    # are skipped, as `exotendon` itself does (cli.main); nothing is checked after the print
    code = ("import sys; from exotendon.gait import load_gait; from exotendon.calibration import calibrate; "
            "from exotendon.calibration import CalibrationSettings; "
            "calibrate(load_gait(), CalibrationSettings(maxiter=2, popsize=4)); print('opensim' in sys.modules); "
            "import gc; gc.freeze()")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "False"


def test_the_paper_variant_is_the_paper_model():
    from exotendon.calibration import CalibrationSettings, ModelSettings

    assert CalibrationSettings(variant="paper").anatomy == "paper"
    assert CalibrationSettings().anatomy == "subject"
    with pytest.raises(ParameterError, match="anatomy = 'subject'"):
        ModelSettings(anatomy="paper", osim="subject.osim")
    with pytest.raises(ParameterError, match="variant = 'improved'"):
        CalibrationSettings(variant="paper", model=ModelSettings(osim="subject.osim"))


def test_osim_is_a_model_table_path_and_needs_the_opensim_extra(tmp_path, monkeypatch):
    import sys

    from exotendon._fields import from_table
    from exotendon.calibration import ModelSettings, calibrate
    from exotendon.gait import load_gait

    m = from_table(ModelSettings, {"osim": "subject.osim"}, section="model")
    assert m.osim.name == "subject.osim" and m.anatomy == "subject"
    # without opensim, naming a model gives the install hint (a normal run never needs it).
    # In this process (opensim may be imported already): None in sys.modules makes every
    # `import opensim` fail as it does where the package is not installed.
    osim = tmp_path / "subject.osim"
    osim.write_text("<OpenSimDocument/>")
    monkeypatch.setitem(sys.modules, "opensim", None)
    out = ""
    try:
        calibrate(load_gait(), model=ModelSettings(osim=str(osim)))
    except ImportError as e:
        out = f"IMPORT {e}"
    assert "IMPORT" in out and "exotendon[opensim]" in out


def test_a_path_geometry_without_its_muscles_is_an_error(gait):
    from exotendon.calibration import CalibrationSettings, calibrate

    with pytest.raises(ParameterError, match="without muscles"):
        calibrate(gait, CalibrationSettings(maxiter=2), geometry=G.PathGeometry.from_anatomy(load_anatomy()))
