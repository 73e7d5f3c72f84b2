"""A 2-worker dask LocalCluster in CI (issue 15): a tiny population gives the same Dataset on the
cluster as in-process; a task whose worker dies is retried and the run completes.

The two tests of the cluster come last: the module's cluster lives until the module ends, so it
starts after the commands' tests (in this process, ``[cluster] serial = true``) instead of idling
through them, and only they need distributed (the others run, and pass, without it)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from exotendon.cluster import ClusterSettings, open_client, read_store, run_blocks
from exotendon.population import PopulationSettings, run_population

#: A tiny population: 2 subjects, a short calibration, a 3 × 3 map (≈ 10 CPU-s in all).
TINY = PopulationSettings(subjects=2, popsize=4, maxiter=2, stiffness_stop=40.0, stiffness_step=20.0,
                          engagement_angle_stop_deg=2.0, engagement_angle_step_deg=2.0)
CLUSTER = ClusterSettings(n_workers=2, retries=2)


#: ``exotendon population --config`` of TINY, in-process (``[cluster] serial = true``).
TINY_TOML = ("[population]\nsubjects = 2\npopsize = 4\nmaxiter = 2\nstiffness_stop = 40.0\n"
             "stiffness_step = 20.0\nengagement_angle_stop_deg = 2.0\nengagement_angle_step_deg = 2.0\n"
             "[cluster]\nserial = true\n")


@pytest.fixture(scope="module")
def cluster_client():
    """The module's 2-worker LocalCluster, as :func:`run_population` starts its own (its workers
    forked from a fork server that has imported the subjects' module, ``evaluate_subjects``')."""
    pytest.importorskip("distributed")
    with open_client(CLUSTER, preload=["exotendon.population.subjects"]) as client:
        yield client


@pytest.fixture(scope="module")
def population_command(tmp_path_factory):
    """``exotendon population --config tiny.toml --out pop --quiet`` (TINY, serial), run once:
    ``(exit code, tmp folder)``; its store ``pop.zarr`` is the serial run of TINY, the reference
    of the cluster test (the same computation as ``run_population(TINY, cluster=serial)``: the
    store's attrs, compared there, hold the settings and the model)."""
    from exotendon.cli import main

    from tests.conftest import draw_small

    tmp = tmp_path_factory.mktemp("population")
    config = tmp / "tiny.toml"
    config.write_text(TINY_TOML)
    with pytest.MonkeyPatch.context() as mp:  # its figure drawn for real, at 20 dpi (no pixel is read)
        draw_small(mp)
        return main(["population", "--config", str(config), "--out", str(tmp / "pop"), "--quiet"]), tmp


def test_population_and_robust_design_commands(tmp_path, capsys, population_command, figures_drawn_small):
    import json

    from exotendon.cli import main

    code, folder = population_command  # main(["population", "--config", tiny.toml, "--out", pop, "--quiet"])
    config, out = folder / "tiny.toml", folder / "pop"
    assert code == 0
    assert {p.name for p in out.iterdir()} >= {"population.nc", "population_summary.json", "report.html", "figures"}
    assert (folder / "pop.zarr").is_dir()  # the store stays beside the folder (a rerun resumes it)
    summary = json.loads((out / "population_summary.json").read_text())
    assert summary["evaluated"] == 2 and summary["robust_design"]["subjects"] == 2
    robust = tmp_path / "robust"
    assert main(["design", "--robust", "--population", str(out), "--quantile", "0.5", "--out", str(robust),
                 "--quiet"]) == 0
    design = json.loads((robust / "robust_design.json").read_text())["robust_design"]
    assert design["objective"] == "quantile 0.5" and 0.0 <= design["risk_costs_energy"] <= 1.0
    # bad input: one line, exit 2, nothing written
    capsys.readouterr()
    assert main(["design", "--robust", "--quantile", "2", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("exotendon: error: --quantile 2") and err.count("\n") == 1
    assert not (tmp_path / "x").exists()
    assert main(["population", "--config", str(config), "--subjects", "3", "--out", str(tmp_path / "y"),
                 "--store", str(folder / "pop.zarr"), "--quiet"]) == 2  # a store of another run
    assert "another run" in capsys.readouterr().err


def test_sensitivity_command(tmp_path, figures_drawn_small):
    import json

    from exotendon.cli import main

    config = tmp_path / "tiny.toml"
    config.write_text("[calibration]\npopsize = 4\nmaxiter = 3\n[sensitivity]\nbase_samples = 4\nresamples = 20\n"
                      "block_size = 36\n[cluster]\nserial = true\n")
    out = tmp_path / "sens"
    assert main(["sensitivity", "--config", str(config), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "sensitivity_summary.json").read_text())
    assert summary["evaluations"] == 4 * 18 and summary["failed"] == 0
    assert set(summary["indices"]) >= {"optimal_stiffness", "saving_at_optimum"}
    assert len(summary["indices"]["optimal_stiffness"]) == 16  # every input, by total-order index
    ds = xr.open_dataset(out / "sensitivity.nc")
    assert ds["x"].shape == (72, 16) and np.isfinite(ds["optimal_stiffness"].values).all()
    assert (out / "figures" / "sensitivity.png").is_file() and (out / "report.html").is_file()


def test_population_on_two_workers_equals_serial(tmp_path, cluster_client, population_command):
    assert len(cluster_client.scheduler_info()["workers"]) == 2
    on_cluster = run_population(TINY, store=tmp_path / "c.zarr",
                                cluster=ClusterSettings(scheduler=cluster_client.scheduler.address))
    code, folder = population_command
    assert code == 0
    serial = read_store(folder / "pop.zarr")  # run_population(TINY, cluster=ClusterSettings(serial=True))
    calibration_time = ["calibration_time"]
    xr.testing.assert_identical(on_cluster.drop_vars(calibration_time), serial.drop_vars(calibration_time))
    assert (on_cluster["error"].values == "").all() and on_cluster["done"].values.all()
    assert np.isfinite(on_cluster["energy"].values).all()


def _die_once(items, marker):
    """Kill this worker the first time it runs (the marker file says it has), then square."""
    marker = Path(marker)
    if not marker.exists():
        marker.write_text(str(os.getpid()))
        os._exit(1)
    x = np.asarray(items, dtype=float)
    return xr.Dataset({"y": ("item", x**2), "error": ("item", np.full(x.size, "", dtype="<U8"))})


def test_a_dead_worker_is_retried(tmp_path, cluster_client):
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers need not import the tests
    template = xr.Dataset({"y": ("item", np.full(4, np.nan)), "error": ("item", np.full(4, "", dtype="<U8"))})
    marker = tmp_path / "died"
    ds = run_blocks(tmp_path / "d.zarr", template, list(range(4)), _die_once, args=(str(marker),), block_size=2,
                    settings=ClusterSettings(scheduler=cluster_client.scheduler.address, retries=2))
    assert marker.exists()  # a worker did die
    np.testing.assert_array_equal(ds["y"].values, np.arange(4.0) ** 2)
    assert ds["done"].values.all()
