"""The muscle set is data: a five-muscle set built from a table alone is calibrated and swept.

The built-in table ``data/muscles.toml`` is copied and one record is appended (a uniarticular hip
flexor, the tensor fasciae latae, with illustrative numbers); no module is edited for it.
"""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from exotendon import geometry as G
from exotendon import parameters as P
from exotendon.calibration import CalibrationSettings, calibrate
from exotendon.errors import ParameterError
from exotendon.gait import load_gait
from exotendon.stiffness_sweep import sweep

#: A fifth record, in the table's own format (numbers illustrative, not literature values).
FIFTH = '''
[[muscle]]
name = "tensor_fasciae_latae"
hip_action = "flexor"
joints = ["hip"]
pcsa_cm2 = 6.7
pennation_angle_deg = 3.0
optimal_fiber_length = 0.095
neutral_mtu_length = 0.50
source = "test record: illustrative numbers"

[muscle.hip]
lever_arm = 0.035
sign = 1
kappa = 1
beta0_deg = 60.0
beta0_range_deg = [12.0, 145.0]
'''

QUICK = {"popsize": 5, "maxiter": 15}


def builtin_text() -> str:
    return resources.files("exotendon").joinpath("data/muscles.toml").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def table():
    return P.read_muscle_table(builtin_text() + FIFTH)


@pytest.fixture(scope="module")
def five(table):
    muscles = P.muscle_set(table)
    geometry = G.geometry_from_table(table)
    settings = CalibrationSettings(variant="improved", seed=0,
                                   emg_map={"tensor_fasciae_latae": "rectus_femoris"}, **QUICK)
    return calibrate(load_gait(), settings, muscles=muscles, geometry=geometry)


def test_builtin_table_is_the_default_set():
    t = P.default_muscle_table()
    assert P.muscle_set(t) == P.luo2022_subject()
    assert G.geometry_from_table(t) == G.HipGeometry()
    assert P.luo2022_subject().to_dict() == P.MuscleSet.from_dict(P.luo2022_subject().to_dict()).to_dict()


def test_five_muscle_set_from_data(table):
    s = P.muscle_set(table)
    assert len(s) == 5 and s.names[-1] == "tensor_fasciae_latae"
    assert s.flexors == ("iliopsoas", "rectus_femoris", "tensor_fasciae_latae")
    assert s.extensors == ("gluteus_maximus", "hamstrings")
    assert s.biarticular == ("rectus_femoris", "hamstrings")
    assert s.crosses_knee.tolist() == [False, True, False, True, False]
    assert s.hip_action[-1] == "flexor"
    assert P.MuscleSet.from_dict(s.to_dict()) == s  # roles survive the round trip
    g = G.geometry_from_table(table)
    assert g.n_beta == 7 and g.beta_names[-1] == "beta7_tensor_fasciae_latae_hip"
    assert G.HipGeometry.from_dict(g.to_dict()) == g
    np.testing.assert_allclose(g.neutral_mtu_length[-1], 0.50)


def test_five_muscle_calibration(five):
    cal = five
    # unknowns: 7 β⁰, m, n, 5 delays, 5 gains, 5 baselines, 5 shape factors (EMG chain, issue 11)
    assert cal.metrics.n_unknowns_h == 7 + 2 + 5 + 5 + 5 + 5
    assert len(cal.step_h.beta0) == 7 and len(cal.step_h.gain) == 5
    ts = cal.timeseries
    assert list(ts.muscle.values) == list(cal.muscles.names)
    assert ts.hip_action.values.tolist() == ["flexor", "flexor", "extensor", "extensor", "flexor"]
    assert ts.crosses_knee.values.tolist() == [False, True, False, True, False]
    # the fifth muscle is a flexor: it carries the flexor scale m
    assert cal.muscles["tensor_fasciae_latae"].force_scale == cal.step_h.flexor_scale
    assert set(cal.metrics.activation_r2) == set(cal.muscles.names)
    model = (ts.muscle_moment.sum("muscle") / cal.settings.model_mass + ts.passive_moment).values
    np.testing.assert_allclose(model, ts.model_hip_moment.values, rtol=1e-12, atol=1e-12)
    assert cal.metrics.joint_rmse < 0.3  # N·m/kg: a fit, not a failure


def test_five_muscle_save_load(five, tmp_path):
    back = type(five).load(five.save(tmp_path / "five.json"))
    assert back.muscles == five.muscles and back.geometry == five.geometry
    assert back.step_h == five.step_h


def test_five_muscle_sweep(five):
    ds = sweep(five, np.arange(0.0, 101.0, 50.0))
    assert ds.sizes["muscle"] == 5
    assert list(ds.muscle.values) == list(five.muscles.names)
    assert np.all(np.isfinite(ds["metabolic_energy"].values))
    # at J = 0 the sweep reproduces the calibration's forces
    np.testing.assert_allclose(ds["mtu_force"].isel(stiffness=0).values, five.timeseries.mtu_force.values,
                               rtol=1e-9, atol=1e-9)


def test_mismatched_muscles_and_geometry_raise(table):
    with pytest.raises(ParameterError, match="geometry"):
        calibrate(load_gait(), CalibrationSettings(**QUICK), muscles=P.muscle_set(table))


def test_table_errors_name_the_record():
    bad = builtin_text() + FIFTH.replace('hip_action = "flexor"', 'hip_action = "rotator"')
    with pytest.raises(ParameterError, match="tensor_fasciae_latae.*hip_action"):
        P.read_muscle_table(bad)
    with pytest.raises(ParameterError, match="unique"):
        P.read_muscle_table(builtin_text() + FIFTH.replace("tensor_fasciae_latae", "hamstrings"))


def test_table_emg_channels_are_the_readers_maps():
    """The table's EMG channels per data kind are the channel maps the gait readers use."""
    from exotendon import gait

    t = P.default_muscle_table()
    assert t.emg_map("falisse2019") == dict(gait.FALISSE2019_EMG_MAP)
    assert t.emg_map("opensim") == dict(gait.OPENSIM_EMG_MAP)
