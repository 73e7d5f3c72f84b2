"""The sweep's answers are those of the implementation before issue 13 (to 1e-9).

Issue 13 rewrote the sweep kernels for speed (the knee-balanced QP on the zonotope boundary,
the seed rule on each muscle group's slabs, cached J-independent arrays). These reference
figures were computed by main 3269cb8 (before those changes) on a FIXED calibration: the default
calibration of that commit, stored with its time series under tests/data (the sweep reads only
the parameters and the time series ``mtu_force``, ``muscle_moment``, ``mtu_length``), so the test
does not move when the calibration changes. Grid 0:10:1000 N·m/rad.

The largest differences found against the reference NetCDF of the whole 1001-stiffness sweep
(every variable) are 0 in seed and static-optimization modes, and 5e-8 W (metabolic power) in
knee-balanced mode, where the unreachable targets are now solved exactly on the zonotope
boundary (residual 1e-15 N·m) instead of by the enumeration (which met them to 1e-9 N·m).
The compiled kernels that followed (numba: ``exotendon._qp_jit``, ``exotendon._sweep_jit``)
reproduce main dee100a's NetCDF bit for bit in seed and static-optimization modes, and to
4e-9 N (``mtu_force``, relative 1e-12) in knee-balanced mode.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from exotendon.stiffness_sweep import sweep
from tests.stored_calibration import stored_sweep_calibration

GRID = np.arange(0.0, 1001.0, 10.0)
ENERGY_AT = [0.0, 100.0, 300.0, 600.0, 1000.0]  # N·m/rad
RTOL = 1e-9

#: main 3269cb8: total metabolic energy [J] at ENERGY_AT, the continuous optimum [N·m/rad] and
#: its energy [J], Σ|mtu_force| at J = 500 [N], Σ activation at J = 1000, infeasible samples,
#: Σ shortfall [N·m] and the fixed-point iterations.
REFERENCE = {
    "seed": {
        "energy": [69.95338991947071, 130.67346219364538, 145.8248389288271, 145.21709794201797,
                   148.49168455831727],
        "optimal_stiffness": 26.660637129358296, "optimal_energy": 66.5755602155108,
        "force_sum_500": 34082.001832352544, "activation_sum_1000": 89.42028552050115,
        "infeasible": 2851, "shortfall_sum": -284726.77815441263, "iterations": 6,
    },
    "static_optimization": {
        "energy": [47.965178099766845, 114.37918254312665, 130.26414857264803, 131.9834995170608,
                   134.53343921420418],
        "optimal_stiffness": 6.53017398422695, "optimal_energy": 47.82328743632459,
        "force_sum_500": 31002.888817532435, "activation_sum_1000": 84.42026815568786,
        "infeasible": 2894, "shortfall_sum": -275736.36296166445, "iterations": 15,
    },
    "knee_balance": {
        "energy": [188.38187433447695, 225.65826937566658, 242.85318695210665, 244.45697191348933,
                   246.71502789496083],
        "optimal_stiffness": 37.14949805126787, "optimal_energy": 182.75272084324945,
        "force_sum_500": 53869.031320418435, "activation_sum_1000": 157.18387055936373,
        "infeasible": 6149, "shortfall_sum": -275736.36654070555, "iterations": 15,
    },
}
MODES = {"seed": {"redistribution": "seed"},
         "static_optimization": {"redistribution": "static_optimization"},
         "knee_balance": {"redistribution": "static_optimization", "knee_balance": True}}


@pytest.fixture(scope="module")
def fixed_calibration():
    return stored_sweep_calibration()


@pytest.mark.parametrize("mode", list(MODES))
def test_sweep_matches_the_pre_issue_13_reference(fixed_calibration, mode):
    ds = sweep(fixed_calibration, GRID, **MODES[mode])
    ref = REFERENCE[mode]
    np.testing.assert_allclose(ds["total_metabolic_energy"].sel(stiffness=ENERGY_AT).values, ref["energy"],
                               rtol=RTOL, atol=0)
    np.testing.assert_allclose(float(ds["optimal_stiffness"]), ref["optimal_stiffness"], rtol=RTOL, atol=0)
    np.testing.assert_allclose(ds["optimal_stiffness"].attrs["metabolic_energy"], ref["optimal_energy"],
                               rtol=RTOL, atol=0)
    np.testing.assert_allclose(float(np.abs(ds["mtu_force"].sel(stiffness=500.0)).sum()), ref["force_sum_500"],
                               rtol=RTOL, atol=0)
    np.testing.assert_allclose(float(ds["activation"].sel(stiffness=1000.0).sum()), ref["activation_sum_1000"],
                               rtol=RTOL, atol=0)
    np.testing.assert_allclose(float(ds["shortfall"].sum()), ref["shortfall_sum"], rtol=RTOL, atol=0)
    assert int((~ds["feasible"]).sum()) == ref["infeasible"]
    assert int(ds.attrs["iterations"]) == ref["iterations"]


def test_chunks_do_not_change_the_answers(fixed_calibration):
    """sweep() in chunks (issue 13: peak memory ~1.4x the result) equals one chunk, bit for bit,
    with and without J = 0 on the grid (each chunk is computed with J = 0 as its first row)."""
    from exotendon.stiffness_sweep import SweepChunks

    for grid in (GRID, GRID[1:]):
        one = sweep(fixed_calibration, grid, redistribution="static_optimization")
        plan = SweepChunks(fixed_calibration, grid, redistribution="static_optimization", max_cells=7 * 400)
        assert len(plan.slices) == int(np.ceil(grid.size / 7))
        parts = list(plan)
        for where, part in parts:
            expected = one.isel(stiffness=where).drop_vars(["optimal_stiffness", "optimal_feasible_fraction"])
            expected.attrs = {}  # the chunks carry no Dataset attributes (plan.attrs() below)
            xr.testing.assert_identical(part.drop_vars(["optimal_stiffness", "optimal_feasible_fraction"]),
                                        expected)
        finish = plan.finish()
        assert finish["optimal_stiffness"].values == one["optimal_stiffness"].values
        assert finish["optimal_stiffness"].attrs == one["optimal_stiffness"].attrs
        assert plan.attrs()["iterations"] == one.attrs["iterations"]


def test_streamed_sweep_file_holds_the_in_memory_sweep(fixed_calibration, tmp_path):
    """write_sweep_chunks streams the chunks to NetCDF (a grid too large for memory, issue 13):
    the file read back equals the in-memory sweep written by write_results."""
    from exotendon.stiffness_sweep import SweepChunks
    from exotendon.study.files import write_results, write_sweep_chunks

    grid = GRID[:23]
    whole = write_results(tmp_path / "whole.nc", sweep(fixed_calibration, grid, redistribution="seed"), None)
    plan = SweepChunks(fixed_calibration, grid, redistribution="seed", max_cells=5 * 400)
    streamed = write_sweep_chunks(tmp_path / "streamed.nc", plan)
    with xr.open_dataset(whole) as a, xr.open_dataset(streamed) as b:
        assert len(plan.slices) == 5
        xr.testing.assert_identical(a.load(), b.load())
