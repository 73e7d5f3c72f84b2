"""Virtual populations (issue 15): drawing subjects, the gait templates' body-size scaling, the
energy map against the sweep, the aggregation (known answers), and the Zarr runner's resume
(an interrupted store resumes to the Dataset of an uninterrupted run)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from exotendon.cluster import ClusterSettings, StoreMismatchError, read_store, run_blocks
from exotendon.errors import ParameterError
from exotendon.population import PopulationSettings, population_template, robust_design, saving_probability, summarize
from exotendon.population.aggregate import expected_saving_optimum, savings
from exotendon.population.energy_map import energy_map
from exotendon.population.settings import HEIGHT_RANGE
from exotendon.population.sources import GRAVITY, LEG_LENGTH_RATIO, gait_templates, rescale
from exotendon.population.subjects import draw_subjects, evaluate_subjects

SERIAL = ClusterSettings(serial=True)


# ----------------------------------------------------------------------------- drawing subjects


def test_subject_i_depends_on_its_seed_alone():
    a = draw_subjects(PopulationSettings(subjects=4, seed=3), n_templates=12)
    b = draw_subjects(PopulationSettings(subjects=9, seed=3), n_templates=12)
    assert a == b[:4]  # the same subjects whatever the population size
    c = draw_subjects(PopulationSettings(subjects=4, seed=4), n_templates=12)
    assert all(x.height != y.height for x, y in zip(a, c))


def test_subjects_follow_the_stated_distributions():
    subjects = draw_subjects(PopulationSettings(subjects=400, seed=1), n_templates=12)
    h = np.array([s.height for s in subjects])
    bmi = np.array([s.mass / s.height**2 for s in subjects])
    assert HEIGHT_RANGE[0] <= h.min() and h.max() <= HEIGHT_RANGE[1]
    assert abs(h.mean() - 1.69) < 0.02 and abs(bmi.mean() - 24.5) < 0.5  # truncated normals, ~symmetric
    templates = np.array([s.template for s in subjects])
    assert set(templates) == set(range(12))  # every template drawn (400 draws of 12)
    strength = np.log(np.array([s.strength for s in subjects]))
    assert abs(strength.std() - 0.15) < 0.02 and abs(strength.mean()) < 0.02


# ----------------------------------------------------------------------------- gait templates


def test_rescale_follows_hof_scaling():
    t = gait_templates(None)[0]
    base = rescale(t, height=1.60, mass=60.0)
    tall = rescale(t, height=2.40, mass=60.0)
    ratio = 2.40 / 1.60
    np.testing.assert_allclose(tall.hip_moment, base.hip_moment * ratio, rtol=1e-12)  # M/m ∝ L
    assert math.isclose(tall.stride_time, base.stride_time * math.sqrt(ratio), rel_tol=1e-12)  # T ∝ √L
    np.testing.assert_array_equal(tall.hip_angle, base.hip_angle)
    # the built-in cycle at its own subject's size is the built-in cycle
    same = rescale(t, height=1.80, mass=62.0)
    from exotendon.gait import load_gait

    np.testing.assert_allclose(same.hip_moment, load_gait().hip_moment, rtol=1e-12)
    assert math.isclose(t.stride, 1.05 * math.sqrt(GRAVITY / (LEG_LENGTH_RATIO * 1.80)), rel_tol=1e-12)
    with pytest.raises(ParameterError):
        rescale(t, height=3.0, mass=60.0)


@pytest.mark.shared_data
def test_templates_of_the_shared_data(shared_data):
    templates = gait_templates(shared_data)
    assert len(templates) == 12  # 11 falisse2019 trials and the rajagopal2016 walk
    strides = np.array([t.stride for t in templates[:11]])
    # stride length / mean pelvis speed per trial, dimensionless with L = 0.53 × 1.80 m: the mean is
    # the data README's 1.05 s (1.377 m / 1.318 m/s), the trials 1.00–1.11 s (speeds 1.22–1.43 m/s)
    seconds = strides / math.sqrt(GRAVITY / (LEG_LENGTH_RATIO * 1.80))
    assert abs(seconds.mean() - 1.05) < 0.02 and 0.95 < seconds.min() and seconds.max() < 1.15
    mean_hip = np.mean([t.hip_angle for t in templates[:11]], axis=0)
    from exotendon.gait import load_gait

    assert np.max(np.abs(mean_hip - load_gait().hip_angle)) < math.radians(0.5)  # the mean of trials


# ----------------------------------------------------------------------------- the energy map


@pytest.fixture(scope="module")
def paper_calibration(paper_variant_calibration):
    # root conftest.py: calibrate(load_gait(), variant="paper"), once per session
    return paper_variant_calibration


def test_energy_map_equals_the_sweep(paper_calibration):
    from exotendon.stiffness_sweep import sweep

    grid = np.arange(0.0, 301.0, 25.0)
    for theta in (0.0, math.radians(8.0)):
        m = energy_map(paper_calibration, grid, [theta])
        ds = sweep(paper_calibration, stiffness=grid, engagement_angle=theta)
        np.testing.assert_allclose(m.total[0], ds["total_metabolic_energy"].values, rtol=1e-12)
        np.testing.assert_allclose(m.muscle[0], ds["metabolic_energy"].values, rtol=1e-12)
        # the zoomed optimum is at least as low as the sweep's bounded scalar search (Brent's method
        # may stop in a shallow side dip: at θe = 8° it gives 77.39 N·m/rad, 298.9666 J, where the
        # zoom finds 78.56 N·m/rad, 298.9597 J on a 0.1 N·m/rad grid), and close to it
        e_sweep = ds["optimal_stiffness"].attrs["metabolic_energy"]
        assert m.optimum_energy[0] <= e_sweep + 2e-3  # the parabola value is within 2e-3 J of the grid's
        assert abs(m.optimum_energy[0] - e_sweep) < 0.02
        assert abs(m.optimum_stiffness[0] - float(ds["optimal_stiffness"])) < 1.5
    with pytest.raises(ParameterError):
        energy_map(paper_calibration, [10.0, 20.0])


# ----------------------------------------------------------------------------- aggregation


def _population(saving: np.ndarray, theta=(0.0,), grid=None, errors=None) -> xr.Dataset:
    """A population Dataset whose saving (subject, θe, J) [%] is ``saving`` (E(0) = 100 J)."""
    saving = np.asarray(saving, dtype=float)
    n, t, k = saving.shape
    grid = np.arange(k, dtype=float) * 10.0 if grid is None else grid
    return xr.Dataset({"energy": (("subject", "engagement_angle", "stiffness"), 100.0 - saving),
                       "error": ("subject", [""] * n if errors is None else errors),
                       "optimal_stiffness": ("subject", np.full(n, 1.0)),
                       "saving_at_optimum": ("subject", np.full(n, 1.0))},
                      coords={"stiffness": grid, "engagement_angle": list(theta), "subject": np.arange(n)})


def test_robust_design_known_answer():
    # two angles; at θe = +5° subject 2 loses energy, but the mean is best there
    s = np.array([[[0, 1, 2], [0, 6, 3]],
                  [[0, 1, 2], [0, 6, 3]],
                  [[0, 1, 2], [0, -1, 1]]], dtype=float)
    ds = _population(s, theta=(0.0, math.radians(5.0)))
    r = robust_design(ds, resamples=100)
    assert (r.stiffness, r.engagement_angle) == (10.0, math.radians(5.0))
    assert math.isclose(r.value, 11.0 / 3.0) and math.isclose(r.risk, 1.0 / 3.0)
    # the 10 % quantile: the cell where the worst users still save most
    q = robust_design(ds, quantile=0.1, resamples=100)
    assert (q.stiffness, q.engagement_angle, q.risk) == (20.0, 0.0, 0.0)
    assert saving_probability(ds).values.tolist() == [0.0, 1.0, 1.0]
    with pytest.raises(ParameterError):
        robust_design(ds, quantile=1.5)


def test_failed_subjects_are_left_out():
    s = np.array([[[0, 2, 1]], [[0, 2, 1]], [[0, -5, -5]]], dtype=float)
    ds = _population(s, errors=["", "", "ParameterError: calibration failed"])
    assert savings(ds).sizes["subject"] == 2
    assert robust_design(ds, resamples=20).risk == 0.0
    summary = summarize(ds)
    assert (summary["evaluated"], summary["failed"]) == (2, 1)


def test_expected_saving_optimum_and_its_interval():
    grid = np.arange(0.0, 201.0, 10.0)
    rng = np.random.default_rng(0)
    peaks = rng.normal(80.0, 10.0, 300)  # subject optimum stiffnesses
    # parabolas through 0 at J = 0: the mean 0.001 (2 J mean(peak) − J²) peaks at mean(peak)
    saving = 0.001 * (peaks[:, None] ** 2 - (grid[None, :] - peaks[:, None]) ** 2)
    ds = _population(saving[:, None, :], grid=grid)
    r = expected_saving_optimum(ds, resamples=300)
    assert abs(r["stiffness"] - peaks.mean()) < 1e-6  # the parabola vertex of the mean curve, exactly
    assert r["stiffness_low"] < peaks.mean() < r["stiffness_high"]
    # the interval is the standard error of the mean peak, about ±1.96 σ/√n = ±1.1 N·m/rad
    assert 0.5 < (r["stiffness_high"] - r["stiffness_low"]) / 2.0 < 2.0


# ----------------------------------------------------------------------------- the runner and resume


class Interrupt(BaseException):
    """Stands for the run being killed (not an Exception: nothing may catch it)."""


def _square(items, stop_at=None):
    x = np.asarray(items, dtype=float)
    if stop_at is not None and stop_at in items:
        raise Interrupt()
    return xr.Dataset({"y": ("item", x**2), "z": (("item", "k"), np.outer(x, [1.0, -1.0])),
                       "error": ("item", np.full(x.size, "", dtype="<U16"))})


def _template(n: int) -> xr.Dataset:
    return xr.Dataset({"y": ("item", np.full(n, np.nan)), "z": (("item", "k"), np.full((n, 2), np.nan)),
                       "error": ("item", np.full(n, "", dtype="<U16"))},
                      coords={"item": np.arange(n), "k": [0, 1]}, attrs={"what": "squares"})


def test_interrupted_store_resumes_to_the_uninterrupted_dataset(tmp_path):
    items = list(range(10))
    whole = run_blocks(tmp_path / "whole.zarr", _template(10), items, _square, block_size=3, settings=SERIAL,
                       fingerprint={"n": 10})
    path = tmp_path / "cut.zarr"
    with pytest.raises(Interrupt):  # killed while the third block (items 6-8) runs
        run_blocks(path, _template(10), items, _square, args=(7,), block_size=3, settings=SERIAL,
                   fingerprint={"n": 10})
    part = read_store(path)
    assert part["done"].values.tolist() == [True] * 6 + [False] * 4
    assert np.isnan(part["y"].values[6:]).all()
    seen = []
    resumed = run_blocks(path, _template(10), items, _square, block_size=3, settings=SERIAL, fingerprint={"n": 10},
                         progress=lambda done, total: seen.append((done, total)))
    assert seen[0] == (6, 10) and seen[-1] == (10, 10)  # only the missing blocks were computed
    xr.testing.assert_identical(resumed, whole)
    np.testing.assert_array_equal(whole["y"].values, np.arange(10.0) ** 2)


def test_a_store_of_another_run_is_not_resumed(tmp_path):
    path = tmp_path / "s.zarr"
    run_blocks(path, _template(4), list(range(4)), _square, block_size=2, settings=SERIAL, fingerprint={"n": 4})
    with pytest.raises(StoreMismatchError):
        run_blocks(path, _template(4), list(range(4)), _square, block_size=2, settings=SERIAL, fingerprint={"n": 5})


def test_population_template_and_a_failing_subject(tmp_path):
    settings = PopulationSettings(subjects=2, popsize=4, maxiter=1, stiffness_stop=40.0, stiffness_step=20.0,
                                  engagement_angle_stop_deg=2.0, engagement_angle_step_deg=2.0)
    templates = list(gait_templates(None))
    specs = draw_subjects(settings, len(templates))
    template = population_template(settings, specs, [t.name for t in templates])
    assert template["energy"].shape == (2, 3, 3) and np.isnan(template["energy"]).all()
    # subject 1 gets an impossible size: it is recorded with its error, subject 0 is evaluated
    import dataclasses

    bad = dataclasses.replace(specs[1], height=3.5)
    ds = evaluate_subjects([specs[0], bad], templates, settings)
    assert ds["error"].values[0] == "" and "ParameterError" in ds["error"].values[1]
    assert np.isfinite(ds["energy"].values[0]).all() and np.isnan(ds["energy"].values[1]).all()
    assert np.isfinite(ds["optimal_stiffness"].values[0])
    # the map's J = 0 column is the same energy at every θe (the spring is off)
    e = ds["energy"].values[0]
    np.testing.assert_allclose(e[:, 0], e[0, 0], rtol=1e-12)
