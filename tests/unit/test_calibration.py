"""Unit tests of exotendon.calibration (SPEC §4): metrics, bounds, determinism, persistence.

The optimizer runs here are short (small ``maxiter``) so the suite stays quick; the full-length
runs and the paper's bar live in tests/validation/test_calibration_validation.py.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import xarray as xr

from exotendon import geometry as G
from exotendon.errors import ParameterError
from exotendon.gait import load_gait
from exotendon.names import MUSCLES
from exotendon.numerics import cycle_integral

from exotendon import calibration as C
from exotendon.calibration import problem as CP
from exotendon.calibration import results as CR
from exotendon.calibration import step_i as CI
from tests.session_cache import cached_calibration

QUICK = C.CalibrationSettings(popsize=6, maxiter=25)  # short optimizer runs (settings, not keywords)


@pytest.fixture(scope="module")
def gait():
    return load_gait()


# The module's three calibrations, through the session cache (tests/session_cache.py,
# cached_calibration: once per session for these resolved inputs):
# test_compare_variants_table_side_by_side's compare_variants makes four of the same calls.
@pytest.fixture(scope="module")
def paper_cal(gait, session_cache):
    return cached_calibration(session_cache, C.api.calibrate, gait, settings=QUICK, variant="paper", seed=3)


@pytest.fixture(scope="module")
def improved_cal(gait, session_cache):
    # the paper's model with the improved variant (the default before issue 10)
    return cached_calibration(session_cache, C.api.calibrate, gait, settings=QUICK.replace(anatomy="paper"),
                       variant="improved", seed=3)


@pytest.fixture(scope="module")
def subject_cal(gait, session_cache):
    # the default since issue 10: the subject's anatomy (falisse2019 subject 1)
    return cached_calibration(session_cache, C.api.calibrate, gait, settings=QUICK, variant="improved", seed=3)


# ---- metrics -----------------------------------------------------------------------------
def test_fit_metrics_perfect_fit():
    y = np.sin(np.linspace(0.0, 2 * np.pi, 100, endpoint=False))
    m = C.fit_metrics(y, y)
    assert m.r2 == 1.0 and m.pearson_r2 == pytest.approx(1.0, abs=1e-15) and m.rmse == 0.0


def test_fit_metrics_known_values():
    y = np.array([0.0, 1.0, 2.0, 3.0])
    # offset by 1: RMSE 1, perfectly correlated, R² = 1 − 4/5
    m = C.fit_metrics(y + 1.0, y)
    assert m.rmse == pytest.approx(1.0)
    assert m.pearson_r2 == pytest.approx(1.0)
    assert m.r2 == pytest.approx(0.2)
    # the mean as model: R² = 0, no correlation
    m = C.fit_metrics(np.full(4, 1.5), y)
    assert m.r2 == pytest.approx(0.0) and m.pearson_r2 == 0.0
    assert m.rmse == pytest.approx(math.sqrt(1.25))
    # anti-correlated: r² = 1 but R² = 1 − Σ(2y − 3)² / 5 = 1 − 20/5 = −3
    m = C.fit_metrics(3.0 - y, y)
    assert m.pearson_r2 == pytest.approx(1.0) and m.r2 == pytest.approx(-3.0)


def test_fit_metrics_rejects_shape_mismatch():
    with pytest.raises(ParameterError, match="shapes"):
        C.fit_metrics(np.zeros(3), np.zeros(4))


# ---- bounds --------------------------------------------------------------------------------
def test_step_h_bounds_sizes_and_eq18(gait):
    paper = C.step_h_bounds(gait, "paper")
    improved = C.step_h_bounds(gait, "improved")
    assert paper.shape == (8, 2) and improved.shape == (17, 2)
    np.testing.assert_array_equal(paper, improved[:8])
    eq18 = np.deg2rad(np.array(C.PAPER_BETA_BOUNDS_DEG))
    assert np.all(paper[:6, 0] >= eq18[:, 0]) and np.all(paper[:6, 1] <= eq18[:, 1])
    np.testing.assert_array_equal(paper[6:], [C.FORCE_SCALE_BOUNDS] * 2)
    np.testing.assert_array_equal(improved[8], C.DELAY_BOUNDS)
    assert improved[8, 1] == pytest.approx(0.100)  # 100 ms, Cavanagh & Komi 1979


def test_beta_box_keeps_beta_t_inside_open_interval(gait):
    """Every β⁰ in the box keeps β_ij(t) = β⁰ + κθ(t) within (0°, 180°) over the cycle."""
    box = C.step_h_bounds(gait, "paper")[:6]
    rng = np.random.default_rng(0)
    corners = np.array([box[:, 0], box[:, 1]])
    inside = box[:, 0] + rng.random((200, 6)) * (box[:, 1] - box[:, 0])
    for beta in (corners, inside):
        assert np.all(G.beta_in_range(gait.hip_angle, gait.knee_angle, G.HipGeometry(), beta))
    # ... and the box is tight: moving a corner out by more than the margin leaves the interval
    # for at least one β whose bound came from the range of motion, not from eq. (18)
    eq18 = np.deg2rad(np.array(C.PAPER_BETA_BOUNDS_DEG))
    from_motion = box[:, 1] < eq18[:, 1] - 1e-12
    if from_motion.any():
        out = box[:, 1].copy()
        out[from_motion] += 2 * C.BETA_MARGIN
        assert not G.beta_in_range(gait.hip_angle, gait.knee_angle, G.HipGeometry(), out)


def test_fitted_parameters_within_bounds(gait, improved_cal):
    box = C.step_h_bounds(gait, "improved", test_curves=improved_cal.settings.test_curves)
    x = CR.x_of(CP.Problem.build(gait, improved_cal.settings, muscles_h=improved_cal.start_muscles),
                improved_cal.step_h)
    assert np.all(x >= box[:, 0]) and np.all(x <= box[:, 1])
    lit = np.array([m.optimal_fiber_length for m in improved_cal.start_muscles])
    l0 = np.array([m.optimal_fiber_length for m in improved_cal.muscles])
    assert np.all(l0 >= 0.5 * lit - 1e-12) and np.all(l0 <= 1.5 * lit + 1e-12)


# ---- variants ------------------------------------------------------------------------------
def test_paper_variant_has_exactly_eight_unknowns(paper_cal, improved_cal):
    assert paper_cal.metrics.n_unknowns_h == 8
    h = paper_cal.step_h
    assert h.delay == 0.0 and h.gain == (1.0,) * 4 and h.offset == (0.0,) * 4
    # the paper variant prescribes the test activations unchanged
    ts = paper_cal.timeseries
    np.testing.assert_array_equal(ts.step_h_activation.values, ts.test_activation.values)
    assert improved_cal.metrics.n_unknowns_h == 24


def test_force_scales_group_flexors_and_extensors(paper_cal):
    h = paper_cal.step_h
    for m in paper_cal.muscles:
        expected = h.flexor_scale if m.name in ("iliopsoas", "rectus_femoris") else h.extensor_scale
        assert m.force_scale == expected


def test_step_h_activation_stays_in_unit_interval(gait):
    problem = CP.Problem.build(gait, C.CalibrationSettings(variant="improved"))
    box = problem.bounds
    rng = np.random.default_rng(1)
    x = box[:, :1] + rng.random((box.shape[0], 64)) * (box[:, 1:] - box[:, :1])
    x[9:13, :2] = 1.0  # gain 1
    x[13:17, :2] = C.OFFSET_BOUNDS[1]  # largest baseline
    u = CP.unpack(problem, x)
    a = CP.step_h_activation(problem, u["delay"], u["gain"], u["offset"])
    assert a.shape == (64, 4, gait.n_samples)
    assert a.min() >= 0.0 and a.max() <= 1.0 + 1e-15



@pytest.mark.parametrize("test_curves", ["emg", "raw"])
def test_precomputed_inputs_give_the_generic_forward_model(gait, test_curves):
    # kernel.FixedInputs (paths, arms, EMG spectrum computed once) must not change the model:
    # the same population through the generic path (fixed=None: geometry and FFT per
    # candidate) agrees to rounding, and so does the objective
    problem = CP.Problem.build(gait, C.CalibrationSettings(test_curves=test_curves))
    assert problem.fixed is not None and problem.n_beta == 0
    generic = dataclasses.replace(problem, fixed=None)
    box = problem.bounds
    x = box[:, :1] + np.random.default_rng(4).random((box.shape[0], 40)) * (box[:, 1:] - box[:, :1])
    fast, slow = CP.step_h_forward(problem, x), CP.step_h_forward(generic, x)
    for key in ("model", "force", "activation", "muscle_moment", "knee_moment", "mtu_length",
                "mtu_velocity", "fiber_stretch"):
        assert np.shape(fast[key]) == np.shape(slow[key]), key
        scale = max(float(np.max(np.abs(slow[key]))), 1.0)
        assert np.max(np.abs(fast[key] - slow[key])) <= 1e-12 * scale, key
    z = np.delete(x, problem.scale_rows, axis=0)
    a, b = CP.optimal_scales(problem, z), CP.optimal_scales(generic, z)
    for key in ("m", "n", "rmse", "penalty"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("anatomy", ["subject", "paper"])
def test_muscle_rows_give_the_bits_of_the_whole_population(gait, anatomy):
    # rows.MuscleRows (the pattern search's trials: only the rows of the muscles whose unknowns
    # moved are computed, the others copied from the reference point) gives the same numbers
    # bit for bit as the forward model of the whole population, and so the same objective: on
    # the subject's fixed inputs and on the paper's lever-arm geometry (β⁰ and EMG delays fitted)
    from exotendon.calibration.rows import MuscleRows

    problem = CP.Problem.build(gait, C.CalibrationSettings().replace(anatomy=anatomy))
    assert (problem.fixed is None) == (anatomy == "paper")
    rows = MuscleRows.of(problem, CP.unpack)
    keep = [i for i in range(problem.bounds.shape[0]) if i not in problem.scale_rows]
    box = problem.bounds[keep]
    rng = np.random.default_rng(5)
    z0 = box[:, 0] + rng.random(len(keep)) * (box[:, 1] - box[:, 0])
    trial = np.repeat(z0[:, None], 2 * len(keep) + 2, axis=1)
    for s in range(len(keep)):  # every unknown moved alone, both ways, as a sweep moves them
        trial[s, 2 * s] = box[s, 0] + 0.3 * (box[s, 1] - box[s, 0])
        trial[s, 2 * s + 1] = box[s, 0] + 0.9 * (box[s, 1] - box[s, 0])
    trial[:, -2] = box[:, 0] + rng.random(len(keep)) * (box[:, 1] - box[:, 0])  # every unknown moved
    x0 = CP.unit_scales(problem, z0[:, None])
    rows.set(problem, x0[:, 0], CP.unpack(problem, x0), CP.step_h_forces(problem, x0))
    x = CP.unit_scales(problem, trial)
    changed = rows.changed(x)
    assert not changed[-1].any() and changed[-2].all() and np.all(changed[:-2].sum(axis=1) == 1)  # one muscle each
    fast, whole = CP.step_h_forces(problem, x, rows), CP.step_h_forces(problem, x)
    keys = ("force", "activation", "fiber_stretch") + (("hip_arm", "knee_arm", "mtu_length", "mtu_velocity")
                                                       if anatomy == "paper" else ())
    for key in keys:
        np.testing.assert_array_equal(fast[key], whole[key], err_msg=key)
        assert fast[key].strides == whole[key].strides, key  # the layout the objective's sums run over
    a, b = CP.optimal_scales(problem, trial, rows), CP.optimal_scales(problem, trial)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    # the lever-arm geometry and the raw test curves have no rows to reuse
    assert MuscleRows.of(CP.Problem.build(gait, C.CalibrationSettings(variant="paper")), CP.unpack) is None
    assert MuscleRows.of(CP.Problem.build(gait, C.CalibrationSettings(test_curves="raw")), CP.unpack) is None


def test_lever_arm_geometry_has_no_precomputed_inputs(gait):
    # the paper's lever-arm angles are unknowns: nothing geometric can be precomputed
    assert CP.Problem.build(gait, C.CalibrationSettings(variant="paper")).fixed is None

# ---- determinism ---------------------------------------------------------------------------
def test_same_seed_gives_identical_parameters(gait, paper_cal):
    again = C.calibrate(gait, QUICK, variant="paper", seed=3)
    assert again.step_h == paper_cal.step_h
    assert again.muscles == paper_cal.muscles
    assert again.metrics == paper_cal.metrics
    other = C.calibrate(gait, QUICK, variant="paper", seed=4)
    assert other.step_h != paper_cal.step_h


# ---- consistency of the reported model -----------------------------------------------------
def test_timeseries_schema_and_internal_consistency(paper_cal):
    ts = paper_cal.timeseries
    for name in ("measured_hip_moment", "model_hip_moment", "passive_moment", "muscle_moment",
                 "test_activation", "activation", "step_h_activation", "mtu_force",
                 "fiber_length", "fiber_velocity", "metabolic_power", "total_metabolic_power"):
        assert name in ts and "units" in ts[name].attrs, name
    assert list(ts.muscle.values) == list(MUSCLES)
    mass = paper_cal.settings.model_mass
    model = (ts.muscle_moment.sum("muscle") / mass + ts.passive_moment).values
    np.testing.assert_allclose(model, ts.model_hip_moment.values, rtol=1e-12, atol=1e-12)
    m = paper_cal.metrics
    joint = C.fit_metrics(ts.model_hip_moment.values, ts.measured_hip_moment.values)
    assert (m.joint_r2, m.joint_pearson_r2, m.joint_rmse) == (joint.r2, joint.pearson_r2, joint.rmse)
    T = paper_cal.gait.stride_time
    energy = cycle_integral(ts.total_metabolic_power.values, T)
    assert m.metabolic_energy == pytest.approx(float(energy), rel=1e-12)
    assert m.metabolic_rate == pytest.approx(m.metabolic_energy / T / mass, rel=1e-12)
    assert "published" in json.loads(ts.test_activation.attrs["source"])["iliopsoas"]


def test_step_i_recomputes_tendon_slack_for_the_neutral_posture(improved_cal):
    neutral = improved_cal.geometry.neutral_mtu_length
    for j, m in enumerate(improved_cal.muscles):
        assert m.tendon_slack_length + m.optimal_fiber_length * math.cos(m.pennation_angle) == (
            pytest.approx(neutral[j], rel=1e-12)
        )


def test_step_h_recovers_a_synthetic_target(gait):
    """A target made by the model itself is fitted to (near) zero error."""
    settings = C.CalibrationSettings(variant="paper")
    problem = CP.Problem.build(gait, settings)
    box = problem.bounds
    x_true = box[:, 0] + np.array([0.3, 0.6, 0.5, 0.4, 0.7, 0.35, 0.8, 0.2]) * (box[:, 1] - box[:, 0])
    target = CP.step_h_forward(problem, x_true[:, None])["model"][0]
    synthetic = dataclasses.replace(gait, hip_moment=target)
    cal = C.calibrate(synthetic, C.CalibrationSettings(popsize=10, maxiter=120), variant="paper", seed=0)
    assert cal.metrics.joint_rmse < 5e-3  # N·m/kg, vs a target range of ~1 N·m/kg
    assert cal.metrics.joint_r2 > 0.999


# ---- step I objectives ---------------------------------------------------------------------
def test_step_i_objectives_rank_candidates_as_defined():
    l0 = np.array([[0.08], [0.10], [0.12], [0.14]])
    lit = np.array([0.10])
    scores = {
        "violation": np.array([[0.0], [0.0], [0.0], [0.3]]),
        "metabolic": np.array([[5.0], [4.0], [6.0], [1.0]]),  # the cheapest one is infeasible
        "seed": np.array([[0.0], [0.0], [0.02], [-0.3]]),  # tie 0.08 / 0.10 -> nearest literature
        "tracking": np.array([[0.3], [0.2], [0.1], [0.0]]),
    }
    assert CI.pick("metabolic", l0, lit, scores)[0] == 1
    assert CI.pick("seed", l0, lit, scores)[0] == 1
    assert CI.pick("tracking", l0, lit, scores)[0] == 2
    none = dict(scores, violation=np.array([[0.5], [0.2], [0.4], [0.3]]))
    assert CI.pick("metabolic", l0, lit, none)[0] == 1  # least violation


def test_improved_step_i_activation_feasible_and_metrics(improved_cal):
    m = improved_cal.metrics
    b = improved_cal.timeseries.activation.values
    for j, name in enumerate(MUSCLES):
        feasible = bool(b[j].min() >= -C.ACTIVATION_TOLERANCE and b[j].max() <= 1 + C.ACTIVATION_TOLERANCE)
        assert m.activation_feasible[name] == feasible
        ref = improved_cal.timeseries.step_h_activation.values[j]
        assert m.activation_rmse[name] == pytest.approx(C.fit_metrics(b[j], ref).rmse)


def test_muscle_metrics_compare_the_model_with_the_processed_emg(paper_cal, improved_cal):
    # issue 11 item 4: model activation (step H forward, and step I) vs the processed envelope
    for cal in (paper_cal, improved_cal):
        m, ts = cal.metrics, cal.timeseries
        ref = CR.processed_emg(ts.test_activation.values, cal.gait.stride_time)
        np.testing.assert_allclose(ts.processed_emg.values, ref)
        assert ref.min() >= 0.0 and np.allclose(ref.max(axis=1), 1.0, atol=0.01)  # sub-sample delay
        for j, name in enumerate(MUSCLES):
            h = C.fit_metrics(ts.step_h_activation.values[j], ref[j])
            i = C.fit_metrics(ts.activation.values[j], ref[j])
            assert m.emg_pearson_r2[name] == pytest.approx(h.pearson_r2)
            assert m.emg_rmse[name] == pytest.approx(h.rmse)
            assert m.emg_step_i_pearson_r2[name] == pytest.approx(i.pearson_r2)
            assert m.emg_step_i_rmse[name] == pytest.approx(i.rmse)
        assert m.emg_used is True
        assert m.emg_measured == {"iliopsoas": False, "rectus_femoris": True, "gluteus_maximus": True,
                                  "hamstrings": True}
        assert CR.scalar_metrics(cal)["emg_pearson_r2_hamstrings"] == m.emg_pearson_r2["hamstrings"]


# ---- settings and persistence --------------------------------------------------------------
def test_bad_settings_raise():
    with pytest.raises(ParameterError, match="variant"):
        C.CalibrationSettings(variant="genetic")
    with pytest.raises(ParameterError, match="objective"):
        C.CalibrationSettings(objective="fastest")
    with pytest.raises(ParameterError, match="model_mass"):
        C.ModelSettings(model_mass=-70.0)
    with pytest.raises(ParameterError, match="model_mass"):
        C.calibrate(load_gait(), model=C.ModelSettings(model_mass=-70.0))


def test_save_load_round_trip(tmp_path, improved_cal):
    path = improved_cal.save(tmp_path / "cal.json")
    back = C.Calibration.load(path)
    assert back.step_h == improved_cal.step_h
    assert back.settings == improved_cal.settings
    assert back.muscles == improved_cal.muscles
    assert back.start_muscles == improved_cal.start_muscles
    assert back.geometry == improved_cal.geometry
    assert back.gait == improved_cal.gait
    assert back.metrics == improved_cal.metrics
    xr.testing.assert_identical(back.timeseries, improved_cal.timeseries)
    # floats survive exactly (JSON repr round-trip)
    data = json.loads(path.read_text())
    assert tuple(data["step_h"]["beta0"]) == improved_cal.step_h.beta0


def test_load_rejects_foreign_files(tmp_path):
    p = tmp_path / "x.json"
    p.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ParameterError, match="format"):
        C.Calibration.load(p)
    with pytest.raises(ParameterError, match="cannot read"):
        C.Calibration.load(tmp_path / "missing.json")
    p.write_text(json.dumps({"format": "exotendon.calibration", "settings": {}}))
    with pytest.raises(ParameterError, match="step_h"):
        C.Calibration.load(p)


def test_seed_spread_is_mean_and_sample_sd(gait):
    spread = C.calibrate_seeds(gait, seeds=[0, 1, 2], variant="paper", popsize=5, maxiter=8)
    energies = [c.metrics.metabolic_energy for c in spread.calibrations]
    assert spread.mean["metabolic_energy"] == pytest.approx(np.mean(energies))
    assert spread.sd["metabolic_energy"] == pytest.approx(np.std(energies, ddof=1))
    ds = spread.to_dataset()
    assert list(ds.seed.values) == [0, 1, 2]
    with pytest.raises(ParameterError, match="seeds"):
        C.calibrate_seeds(gait, seeds=[])


def test_rigid_tracking_step_i_inverts_step_h_exactly(gait):
    """With the rigid tendon the step-I inverse is the exact inverse of the step-H forward model,
    so the ``tracking`` objective returns the literature l0 and b(t) = a(t) to round-off."""
    cal = C.calibrate(gait, QUICK.replace(anatomy="paper", tendon="rigid", objective="tracking"),
                      variant="improved", seed=1)
    lit = np.array([m.optimal_fiber_length for m in cal.start_muscles])
    l0 = np.array([m.optimal_fiber_length for m in cal.muscles])
    np.testing.assert_allclose(l0, lit, rtol=1e-3)
    ts = cal.timeseries
    np.testing.assert_allclose(ts.activation.values, ts.step_h_activation.values, atol=2e-3)
    # and at exactly the literature l0 the inverse reproduces a(t) to round-off
    problem = CP.Problem.build(gait, cal.settings, muscles_h=cal.start_muscles)
    fwd = CP.step_h_forward(problem, CR.x_of(problem, cal.step_h)[:, None])
    scaled = cal.start_muscles.with_force_scales(
        flexor=cal.step_h.flexor_scale, extensor=cal.step_h.extensor_scale
    )
    scores = CI.step_i_scores(problem, scaled, lit[None], fwd["mtu_length"], fwd["mtu_velocity"],
                              fwd["force"], fwd["activation"])
    assert np.all(scores["tracking"] < 1e-9)


def test_rigid_tracking_step_i_keeps_the_step_h_l0_of_the_subject_anatomy(gait):
    """The subject anatomy fits l0 in step H (factor within ±15 %); with the rigid tendon the
    ``tracking`` step I returns that l0 and b(t) = a(t)."""
    cal = C.calibrate(gait, QUICK.replace(tendon="rigid", objective="tracking"), variant="improved", seed=1)
    step_h = CR.step_h_muscles(cal.start_muscles, cal.step_h)
    l0_h = np.array([m.optimal_fiber_length for m in step_h])
    l0 = np.array([m.optimal_fiber_length for m in cal.muscles])
    np.testing.assert_allclose(l0, l0_h, rtol=1e-3)
    ts = cal.timeseries
    np.testing.assert_allclose(ts.activation.values, ts.step_h_activation.values, atol=2e-3)
    model = np.array([m.optimal_fiber_length for m in cal.start_muscles])
    assert np.all(np.abs(l0 / model - 1.0) <= C.SUBJECT_L0_RELATIVE_RANGE + 1e-9)


def test_compare_variants_table_side_by_side(gait, session_cache, monkeypatch):
    # Seed 3 (was 2; nothing here depends on the seed): compare_variants' calibrate() calls are
    # then those of paper_cal, subject_cal and improved_cal, and are given their results
    # (cached_calibration: the same resolved inputs bit for bit); the paper variant of the
    # paper's model is paper_cal's too (the paper variant resolves to the paper's model).
    # compare_variants itself runs as it is.
    real = C.api.calibrate
    monkeypatch.setattr(C.api, "calibrate", lambda g, **kw: cached_calibration(session_cache, real, g, **kw))
    default = C.compare_variants(gait, settings=QUICK, seed=3)
    assert default.paper.metrics.n_unknowns_h == 8 and default.improved.metrics.n_unknowns_h == 30
    assert isinstance(default.improved.geometry, G.PathGeometry)
    both = C.compare_variants(gait, settings=QUICK.replace(anatomy="paper"), seed=3)
    table = both.table()
    assert list(table.variant.values) == ["paper", "improved"]
    assert table.joint_rmse.sel(variant="paper") == both.paper.metrics.joint_rmse
    assert table.joint_rmse.sel(variant="improved") == both.improved.metrics.joint_rmse
    assert both.paper.metrics.n_unknowns_h == 8 and both.improved.metrics.n_unknowns_h == 24


def test_emg_map_reaches_step_h_and_survives_save_load(tmp_path, gait):
    cal = C.calibrate(gait, C.CalibrationSettings(emg_map={"hamstrings": "rectus_femoris"}, popsize=5, maxiter=5),
                      variant="paper", seed=0)
    ts = cal.timeseries
    np.testing.assert_array_equal(ts.test_activation.sel(muscle="hamstrings").values,
                                  ts.test_activation.sel(muscle="rectus_femoris").values)
    assert cal.settings.emg_map == (("hamstrings", "rectus_femoris"),)
    back = C.Calibration.load(cal.save(tmp_path / "mapped.json"))
    assert back.settings == cal.settings
    xr.testing.assert_identical(back.timeseries, cal.timeseries)


def test_inner_force_scale_solve_is_the_box_constrained_optimum(gait):
    """m, n solved exactly per candidate: no point of a dense (m, n) grid does better, and the
    full model at the solved (m, n) has exactly the reported RMSE."""
    problem = CP.Problem.build(gait, C.CalibrationSettings(variant="improved"))
    box = problem.bounds
    keep = [i for i in range(box.shape[0]) if i not in problem.scale_rows]
    rng = np.random.default_rng(7)
    z = box[keep, :1] + rng.random((len(keep), 4)) * (box[keep, 1:] - box[keep, :1])
    sol = CP.optimal_scales(problem, z)
    lo, hi = C.FORCE_SCALE_BOUNDS
    assert np.all((sol["m"] >= lo) & (sol["m"] <= hi) & (sol["n"] >= lo) & (sol["n"] <= hi))
    mm, nn = (g.ravel() for g in np.meshgrid(np.linspace(lo, hi, 101), np.linspace(lo, hi, 101)))
    for k in range(z.shape[1]):
        full = CP.with_scales(problem, np.repeat(z[:, k:k + 1], mm.size, axis=1), mm, nn)
        assert sol["rmse"][k] <= CP.step_h_rmse(problem, full).min() + 1e-12
        at = CP.with_scales(problem, z[:, k:k + 1], sol["m"][k:k + 1], sol["n"][k:k + 1])
        assert CP.step_h_rmse(problem, at)[0] == pytest.approx(sol["rmse"][k], rel=1e-9)


# ---- progress callback --------------------------------------------------------------------
def test_progress_reports_every_generation_monotone_to_one_without_changing_results(gait, improved_cal):
    calls: list[tuple[str, float]] = []
    cal = C.calibrate(gait, QUICK.replace(anatomy="paper"), variant="improved", seed=3,
                      progress=lambda s, f: calls.append((s, f)))
    # bit-identical to the run without a callback (same seed)
    for a, b in ((cal.muscles, improved_cal.muscles), (cal.geometry, improved_cal.geometry),
                 (cal.step_h, improved_cal.step_h)):
        assert a == b
    np.testing.assert_array_equal(cal.timeseries["activation"].values, improved_cal.timeseries["activation"].values)
    assert cal.metrics.metabolic_energy == improved_cal.metrics.metabolic_energy
    stages = [s for s, _ in calls]
    fractions = np.array([f for _, f in calls])
    names = [name for name, _ in C.CALIBRATION_STAGES]
    assert set(stages) == set(names)
    # stages appear in their declared order
    assert [names.index(s) for s in stages] == sorted(names.index(s) for s in stages)
    # one call per DE generation (at most maxiter, plus the closing call), one per step-I pass
    n_de = stages.count(names[0])
    assert 2 <= n_de <= QUICK.maxiter + 1
    assert stages.count(names[2]) == C.STEP_I_ZOOMS + 1
    assert np.all((fractions >= 0.0) & (fractions <= 1.0))
    assert np.all(np.diff(fractions) >= 0.0)
    assert fractions[-1] == 1.0 and fractions[0] < 0.5
    # the DE generations fill the step-H share: its fractions rise by generation
    de = fractions[: n_de - 1]
    assert np.all(np.diff(de) > 0.0)


def test_progress_must_be_callable(gait):
    with pytest.raises(ParameterError, match="progress"):
        C.calibrate(gait, QUICK, variant="paper", progress="yes")


# ---- settings schema (one truth for the API and the settings file) ------------------------
def test_settings_from_and_to_table():
    from exotendon._fields import from_table, to_table
    from exotendon.errors import ConfigError

    s = from_table(C.CalibrationSettings, {"variant": "paper", "objective": "tracking", "seed": 4,
                                           "emg_map": {"hamstrings": "x"}}, section="calibration")
    assert (s.variant, s.objective, s.seed, s.emg_map) == ("paper", "tracking", 4, (("hamstrings", "x"),))
    assert from_table(C.CalibrationSettings, to_table(s), section="calibration") == s
    assert "model" not in to_table(s)  # the [model] table is ModelSettings'
    m = from_table(C.ModelSettings, {"tendon": "rigid", "model_mass": 62}, section="model")
    assert m == C.ModelSettings(tendon="rigid", model_mass=62.0)
    with pytest.raises(ConfigError, match=r"\[model\] model_mass = 5: expected in \[20, 300\] kg"):
        from_table(C.ModelSettings, {"model_mass": 5}, section="model")
    with pytest.raises(ConfigError, match=r"\[calibration\] objective = \"fastest\": expected one of"):
        from_table(C.CalibrationSettings, {"objective": "fastest"}, section="calibration")
    with pytest.raises(ParameterError, match="popsize"):
        C.CalibrationSettings(popsize=3)
    with pytest.raises(ParameterError, match="seed"):
        C.CalibrationSettings(seed=-1)


def test_settings_flat_view_options_and_old_files():
    s = C.CalibrationSettings(variant="paper", model=C.ModelSettings(tendon="rigid", model_mass=62.0))
    assert (s.curves, s.tendon, s.pennation, s.model_mass) == ("luo2022", "rigid", "none", 62.0)
    flat = s.to_dict()
    assert list(flat) == ["variant", "objective", "seed", "curves", "tendon", "pennation", "model_mass",
                          "emg_map", "popsize", "maxiter", "tol"]  # the calibration.json layout
    assert C.CalibrationSettings.from_dict(flat) == s
    assert s.replace(tendon="compliant", seed=5) == C.CalibrationSettings(variant="paper", seed=5,
                                                                           model=C.ModelSettings(model_mass=62.0))
    with pytest.raises(ParameterError, match="unknown"):
        s.replace(colour="red")
    with pytest.raises(ParameterError, match="settings"):
        C.calibrate(load_gait(), {"variant": "paper"})


# ---- test curves from exotendon.emg (issue 11 item 1) ---------------------------------------
def test_emg_test_curves_have_a_bounded_delay_per_muscle_and_round_trip(tmp_path, gait, session_cache, subject_cal):
    from exotendon.emg import EMD_MAX, EMD_MIN

    # test_curves="emg" named explicitly: the inputs subject_cal's "auto" resolves to on this
    # cycle (with EMG), so the session's subject_cal calibration (was popsize 6, maxiter 15, seed 0:
    # nothing here depends on the optimizer's budget or seed)
    s = QUICK.replace(test_curves="emg", seed=3)
    assert C.api.resolved_inputs(gait, s) == C.api.resolved_inputs(gait, subject_cal.settings)
    cal = cached_calibration(session_cache, C.api.calibrate, gait, s)
    assert cal.settings.test_curves == "emg"
    p = CP.Problem.build(gait, cal.settings)
    assert p.n_delays == 4 and p.n_subject_factors == 12
    assert len(cal.step_h.delays) == 4
    assert all(EMD_MIN - 1e-12 <= d <= EMD_MAX + 1e-12 for d in cal.step_h.delays)
    np.testing.assert_array_equal(CR.x_of(p, cal.step_h), CR.x_of(p, CR.step_h_parameters(p, CR.x_of(p, cal.step_h))))
    a = cal.timeseries.step_h_activation.values
    assert a.min() >= 0.0 and a.max() <= 1.0
    flags = json.loads(cal.timeseries.attrs["emg_crosstalk"])
    assert flags["baseline"] == ["gluteus_maximus"]  # never below 40 % of its peak
    assert cal.timeseries.attrs["test_curves"] == "emg"
    again = C.Calibration.load(cal.save(tmp_path / "cal.json"))
    assert again.settings.test_curves == "emg" and again.step_h == cal.step_h
    assert again.metrics.joint_r2 == pytest.approx(cal.metrics.joint_r2, abs=1e-12)
    assert "test_curves" not in C.CalibrationSettings(variant="paper").to_dict()  # paper files keep their layout
    assert C.CalibrationSettings.from_dict(C.CalibrationSettings().to_dict()) == C.CalibrationSettings()


def test_emg_test_curves_in_the_paper_variant_use_the_default_delay(gait):
    from exotendon.emg import EMD_DEFAULT

    cal = C.calibrate(gait, C.CalibrationSettings(popsize=6, maxiter=10, test_curves="emg"), variant="paper")
    assert cal.metrics.n_unknowns_h == 8 and cal.step_h.delays == (EMD_DEFAULT,) * 4


# ---- the improved objective's extra terms (issue 11 item 1) --------------------------------
def test_knee_share_term_is_zero_inside_the_band_and_the_rms_outside():
    from exotendon.calibration.objective import knee_share_error

    t = np.linspace(0.0, 1.0, 100, endpoint=False)
    knee = 0.5 * np.sin(2 * np.pi * t)
    assert knee_share_error(knee[None], knee)[0] == 0.0           # matches the measured moment
    assert knee_share_error(0.4 * knee[None], knee)[0] == 0.0     # a share of it
    over = knee_share_error(knee[None] + 0.1, knee)[0]            # 0.1 above wherever knee ≥ 0 ...
    outside = np.where(knee >= 0, 0.1, np.maximum(knee - (knee + 0.1), 0) + np.maximum(knee + 0.1, 0))
    assert over == pytest.approx(np.sqrt(np.mean(outside**2)), rel=1e-12)
    assert knee_share_error(-knee[None], knee)[0] == pytest.approx(np.sqrt(np.mean(knee**2)), rel=1e-12)


def test_emg_term_is_scale_free_and_one_for_uncorrelated_curves():
    from exotendon.calibration.objective import emg_disagreement, regularization

    t = np.linspace(0.0, 1.0, 100, endpoint=False)
    ref = np.vstack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)])
    a = np.stack([0.1 + 0.2 * ref, np.stack([np.cos(2 * np.pi * t), ref[1]])])  # (2, 2, N)
    d = emg_disagreement(a, ref, np.array([1.0, 1.0]))
    assert d[0] == pytest.approx(0.0, abs=1e-12)
    assert d[1] == pytest.approx(0.5, abs=1e-12)  # muscle 0 uncorrelated (1 − r² = 1), muscle 1 exact
    assert emg_disagreement(a, ref, np.zeros(2)).tolist() == [0.0, 0.0]
    assert regularization(np.ones((1, 4)))[0] == 0.0
    assert regularization(np.full((1, 2), np.e))[0] == pytest.approx(1.0)


def test_extra_terms_vanish_for_a_knee_target_equal_to_the_biarticular_moment(gait):
    s = C.CalibrationSettings(popsize=6, maxiter=2)
    p = CP.Problem.build(gait, CP.resolve_model(gait, s)[0])
    assert p.settings.test_curves == "emg" and p.n_shape == 4
    lo, hi = p.bounds[:, 0], p.bounds[:, 1]
    shape_rows = p.bounds[-3 * 4 - 4:-3 * 4]
    assert shape_rows.tolist() == [[-3.0, 0.0]] * 4  # Lloyd & Besier 2003
    x = (0.5 * (lo + hi))[:, None]
    fwd = CP.step_h_forward(p, x)
    knee = (fwd["knee_moment"][0] * p.biarticular[:, None]).sum(axis=0) / p.settings.model_mass
    m, n = x[p.scale_rows[0]], x[p.scale_rows[1]]
    unit = CP.with_scales(p, np.delete(x, p.scale_rows, axis=0), np.ones(1), np.ones(1))
    matched = dataclasses.replace(p, knee_target=knee / m[0])  # m = n here
    assert m[0] == n[0]
    terms = CP.extra_terms(matched, CP.step_h_forward(matched, unit), m, n)
    assert terms["knee"][0] == pytest.approx(0.0, abs=1e-12)
    off = CP.extra_terms(dataclasses.replace(p, knee_target=-knee / m[0]), CP.step_h_forward(p, unit), m, n)
    assert off["knee"][0] > 0.0


def test_pattern_search_is_monotone_and_crosses_a_jump():
    # a jump (like the paper's passive curve at l̃ = 1) and a kink stop a gradient polish; the
    # pattern search must still reach the minimizer and never return a worse point
    from exotendon.calibration.kernel import pattern_search

    def f(z):
        z = np.asarray(z, dtype=float)
        return np.abs(z[0] - 0.3) + (z[1] - 0.6) ** 2 + 0.05 * (z[1] > 0.5) + (z[2] + 0.25) ** 2

    box = np.array([[0.0, 1.0], [0.0, 1.0], [-1.0, 1.0]])
    start = np.array([0.9, 0.1, 0.8])
    z, value, sweeps = pattern_search(f, start, box)
    assert value <= float(f(start[:, None])[0])
    assert value == pytest.approx(float(f(z[:, None])[0]), abs=0.0)
    np.testing.assert_allclose(z, [0.3, 0.5, -0.25], atol=1e-3)  # at the jump's lower side
    assert 0 < sweeps <= 200 and np.all((z >= box[:, 0]) & (z <= box[:, 1]))


def test_pattern_moves_follow_a_diagonal_valley(monkeypatch):
    # a narrow valley along z0 = z1: no single-coordinate move improves once on its floor, so the
    # coordinate search alone halves its steps to the end; the pattern moves walk along it
    from exotendon.calibration import kernel as K

    def f(z):
        z = np.asarray(z, dtype=float)
        return 1e4 * (z[0] - z[1]) ** 2 + (z[0] + z[1] - 1.2) ** 2  # minimum 0 at (0.6, 0.6)

    box = np.array([[-2.0, 2.0], [-2.0, 2.0]])
    start = np.zeros(2)
    _, with_moves, _ = K.pattern_search(f, start, box)
    monkeypatch.setattr(K, "PATTERN_EXTRAPOLATIONS", ())
    _, coordinate_only, _ = K.pattern_search(f, start, box)
    assert coordinate_only <= float(f(start[:, None])[0])  # monotone either way
    assert with_moves < 0.01 < coordinate_only and with_moves < 0.01 * coordinate_only


def test_differential_evolution_finds_a_minimum_on_the_bound_and_is_seeded():
    from exotendon.calibration.kernel import differential_evolution

    calls = []

    def f(z):  # (S, P) -> (P,): a shifted sphere whose minimizer has one coordinate on the bound
        calls.append(z.shape)
        return ((z - np.array([[0.3], [-0.2], [1.7]])) ** 2).sum(axis=0)

    box = np.array([[-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0]])
    options = dict(popsize=10, maxiter=300, tol=1e-12, mutation=(0.5, 1.0), recombination=0.9)
    x, value, generations = differential_evolution(f, box, seed=5, **options)
    assert all(shape == (3, 30) for shape in calls)  # the whole population in every call
    assert 1 <= generations <= 300 and len(calls) == generations + 1
    np.testing.assert_allclose(x, [0.3, -0.2, 1.0], atol=1e-3)
    assert value == pytest.approx(0.49, abs=1e-5) and value == pytest.approx(float(f(x[:, None])[0]), abs=0)
    again = differential_evolution(f, box, seed=5, **options)
    other = differential_evolution(f, box, seed=6, **options)
    assert np.array_equal(again[0], x) and again[1] == value  # bit-identical for a seed
    assert not np.array_equal(other[0], x)
    # a budget-limited run stops at maxiter, inside the box
    short = differential_evolution(f, box, seed=5, **{**options, "maxiter": 3})
    assert short[2] == 3 and np.all(np.abs(short[0]) <= 1.0)


@pytest.mark.parametrize("delay_shape", [(), (3,), (5, 3), (2, 4, 3)])
def test_spectral_delay_same_bits_as_the_expression(delay_shape):
    """exotendon.emg.spectral_delay (the step-H delay of the lever-arm calibrations) computes its
    phase product and clip in place: the same bits as the expression it replaced."""
    from exotendon.emg import spectral_delay

    rng = np.random.default_rng(3)
    for n in (100, 101, 8):
        e = rng.random((3, n))
        d = rng.uniform(-0.2, 0.2, delay_shape)
        k = np.arange(n // 2 + 1)
        dd = np.broadcast_to(d, d.shape[:-1] + (3,)) if d.ndim else np.full(3, float(d))
        phase = np.exp(-2j * np.pi * k * (dd / 1.1)[..., None])
        want = np.clip(np.fft.irfft(np.fft.rfft(e, axis=-1) * phase, n=n, axis=-1), 0.0, 1.0)
        got = spectral_delay(e, d, 1.1)
        assert got.shape == want.shape and np.array_equal(got, want)


@pytest.mark.parametrize("shapes", [((), ()), ((7,), ()), ((4, 1), (4, 100)), ((2, 4, 1), (2, 4, 100)), ((3,), (5, 3))])
def test_shape_factor_map_same_bits_as_the_expression(shapes):
    """exotendon.emg.shape_factor_map (the step-H activation of the lever-arm calibrations) works
    in place: the same bits as the expression it replaced, the A = 0 identity included."""
    from exotendon.emg import shape_factor_map

    rng = np.random.default_rng(4)
    a_shape, u_shape = shapes
    for _ in range(5):
        a_ = rng.uniform(-3.0, 0.0, a_shape)
        a_ = np.where(rng.random(a_shape) < 0.3, 0.0, a_)  # some linear muscles
        u = rng.random(u_shape)
        small = np.abs(a_) < 1e-8
        safe = np.where(small, -1.0, a_)
        want = np.where(small, u, np.expm1(safe * u) / np.expm1(safe))
        got = shape_factor_map(u, a_)
        assert np.shape(got) == np.shape(want) and np.array_equal(got, want)


@pytest.mark.parametrize("anatomy", ["paper", "five"])
def test_lever_arm_paths_give_the_bits_of_the_geometry(gait, anatomy):
    # kernel.lever_arm_paths (the lever-arm calibrations' MTU lengths and moment arms in one pass,
    # β(t) once per joint) is geometry.mtu_length and geometry.moment_arms, bit for bit
    from exotendon import parameters as P
    from exotendon.calibration.kernel import lever_arm_paths

    muscles = geometry = None
    if anatomy == "five":  # a fifth, uniarticular muscle from a table (tests/unit/test_muscle_set.py)
        from tests.unit.test_muscle_set import FIFTH, builtin_text

        table = P.read_muscle_table(builtin_text() + FIFTH)
        muscles, geometry = P.muscle_set(table), G.geometry_from_table(table)
    settings = C.CalibrationSettings(variant="paper", emg_map={"tensor_fasciae_latae": "rectus_femoris"} if muscles else {})
    problem = CP.Problem.build(gait, settings, muscles_h=muscles, geometry=geometry)
    box = problem.bounds[:problem.n_beta]
    beta = (box[:, :1] + np.random.default_rng(8).random((problem.n_beta, 37)) * (box[:, 1:] - box[:, :1])).T
    for b in (beta, beta[:1], np.ascontiguousarray(beta)):
        lmt, hip, knee = lever_arm_paths(problem, b)
        arms = G.moment_arms(problem.hip, problem.knee, problem.geometry, beta=b)
        np.testing.assert_array_equal(lmt, G.mtu_length(problem.hip, problem.knee, problem.geometry, beta=b))
        np.testing.assert_array_equal(hip, arms.hip)
        np.testing.assert_array_equal(knee, arms.knee)


def test_lever_arm_activation_and_forces_give_the_bits_of_their_expressions(gait):
    # the lever-arm geometry's step_h_activation (the EMG spectrum stored per Problem, the
    # clipped envelope not clipped again, o + (1 - o) g e in place) and rigid_forces with the
    # caller's slack and shortening velocity are the expressions they replace, bit for bit
    from exotendon.calibration.kernel import lever_arm_paths, rigid_forces
    from exotendon.emg import shape_factor_map, spectral_delay

    problem = CP.Problem.build(gait, C.CalibrationSettings().replace(anatomy="paper"))
    assert problem.fixed is None and problem.constants["spectrum"] is not None
    box = problem.bounds
    x = box[:, :1] + np.random.default_rng(11).random((box.shape[0], 23)) * (box[:, 1:] - box[:, :1])
    u = CP.unpack(problem, x)
    e = spectral_delay(problem.emg, u["delay"], float(problem.gait.stride_time))
    e = shape_factor_map(np.clip(e, 0.0, 1.0), u["shape"][..., None])
    o, g = u["offset"][..., None], u["gain"][..., None]
    a = CP.step_h_activation(problem, u["delay"], u["gain"], u["offset"], u["shape"])
    assert a.tobytes() == (o + (1.0 - o) * g * e).tobytes()
    lmt, hip, knee = lever_arm_paths(problem, u["beta0"])
    vmt = -(knee * problem.knee_velocity + hip * problem.hip_velocity)
    rel = (u["scale"] / problem.base_scale)[..., None]
    want = rigid_forces(problem, lmt, vmt, problem.arrays_h, a, rel)
    slack = lmt - np.asarray(problem.arrays_h.tendon_slack_length)[:, None]
    got = rigid_forces(problem, lmt, vmt, problem.arrays_h, a, rel, slack=slack, shortening=-vmt)
    assert got.tobytes() == want.tobytes()
