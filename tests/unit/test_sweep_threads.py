"""The sweep kernels on threads (issue 13): the stiffness rows (seed) and the distinct rows (static
optimization) are independent, so splitting them between threads must not change one bit.

* Each mode (seed, static optimization, knee-balanced) gives every output array equal
  (``assert_array_equal``, NaN = NaN) and the same iteration count on 1, 2 and 3 threads, on
  grids whose rows do not divide evenly between the threads, with the default part sizes and
  with tiny ones (several seed blocks and many static-optimization runs per thread).
* ``sweep()`` with ``SweepSettings(threads=2)`` returns the serial Dataset.
* Progress is reported from the calling thread only; an exception in a worker reaches the caller,
  after every part has ended.
* The thread count: 0 = the usable cores, 1 inside a dask worker; at most one per
  ``THREAD_MIN_CELLS`` cells and per row; a negative count is refused; the TOML ``[sweep]``
  table reads it through ``SweepSettings``.
"""

from __future__ import annotations

import dataclasses
import sys
import threading
import time
import types

import numpy as np
import pytest

from exotendon import _sweep_kernel
from exotendon._sweep_kernel import kernel_threads, run_parts, seed_kernel, static_optimization_kernel, sweep_model
from exotendon.errors import ExotendonError, ParameterError
from exotendon.spring import LinearTorsionalSpring
from exotendon.stiffness_sweep import SweepSettings, sweep
from tests.stored_calibration import stored_sweep_calibration

FIELDS = [f.name for f in dataclasses.fields(_sweep_kernel._fiber.FiberState)]
MODES = ("seed", "static_optimization", "knee_balance")


@pytest.fixture(scope="module")
def model():
    return sweep_model(stored_sweep_calibration())


def moments(model, grid):
    return np.asarray(LinearTorsionalSpring().moment(model.hip, np.asarray(grid, dtype=float)), dtype=float)


def run(model, mode, m_j, threads, report=_sweep_kernel.no_report):
    if mode == "seed":
        return seed_kernel(model, m_j, report, threads=threads)
    return static_optimization_kernel(model, m_j, knee_balance=mode == "knee_balance", max_iterations=50,
                                      tolerance=1e-2, report=report, threads=threads)


def assert_same(got, want):
    assert got.keys() == want.keys()
    assert got["iterations"] == want["iterations"]
    for key, value in want.items():
        if key == "state":
            for name in FIELDS:
                np.testing.assert_array_equal(getattr(got["state"], name), getattr(value, name), err_msg=name)
        elif key != "iterations" and value is not None:
            np.testing.assert_array_equal(got[key], value, err_msg=key)
        else:
            assert got[key] == value, key


@pytest.mark.parametrize("mode", MODES)
def test_threads_give_the_serial_bits(model, mode, monkeypatch):
    """1001 stiffnesses, the default part sizes: 2 threads (and 3, an uneven split) = 1 thread."""
    m_j = moments(model, np.linspace(0.0, 1000.0, 1001))
    serial = run(model, mode, m_j, 1)
    assert serial["iterations"] > 1  # a real fixed point, not a one-step problem
    asked = []
    real = _sweep_kernel.kernel_threads
    monkeypatch.setattr(_sweep_kernel, "kernel_threads", lambda *a: asked.append(real(*a)) or asked[-1])
    run(model, mode, m_j, 2)
    assert asked and asked[0] == 2  # the default part sizes do split this grid (not 1 = 1)
    for threads in (2, 3):
        assert_same(run(model, mode, m_j, threads), serial)


@pytest.mark.parametrize("mode", MODES)
def test_tiny_parts_give_the_serial_bits(model, mode, monkeypatch):
    """37 stiffnesses on 3 threads with parts of a few rows: 37 rows / 3 threads and 5 seed blocks
    (of 2–3 rows) per thread, static-optimization runs of 7 rows interleaved between threads."""
    m_j = moments(model, np.linspace(0.0, 1000.0, 37))
    serial = run(model, mode, m_j, 1)
    monkeypatch.setattr(_sweep_kernel, "THREAD_MIN_CELLS", 1)
    monkeypatch.setattr(_sweep_kernel, "SEED_BLOCK_CELLS", 3 * model.base_force.size)
    monkeypatch.setattr(_sweep_kernel, "SO_RUN_ROWS", 7)
    for threads in (2, 3):
        assert_same(run(model, mode, m_j, threads), serial)
    # more threads than rows: each row its own part
    few = m_j[:2]
    assert_same(run(model, mode, few, 5), run(model, mode, few, 1))
    # one static-optimization run longer than all the rows: the other threads get no part
    monkeypatch.setattr(_sweep_kernel, "SO_RUN_ROWS", 10 ** 6)
    assert_same(run(model, mode, m_j, 3), serial)


def test_sweep_with_threads_is_the_serial_dataset(monkeypatch):
    cal = stored_sweep_calibration()
    monkeypatch.setattr(_sweep_kernel, "THREAD_MIN_CELLS", 1)  # sweep() computes small chunks
    grid = np.linspace(0.0, 600.0, 13)
    for mode in ("seed", "static_optimization"):
        one = sweep(cal, SweepSettings(redistribution=mode, threads=1), stiffness=grid)
        two = sweep(cal, SweepSettings(redistribution=mode, threads=2), stiffness=grid)
        assert one.attrs == two.attrs
        for name in one.variables:
            np.testing.assert_array_equal(two[name].values, one[name].values, err_msg=name)


@pytest.mark.parametrize("mode", MODES)
def test_progress_only_from_the_calling_thread(model, mode, monkeypatch):
    monkeypatch.setattr(_sweep_kernel, "THREAD_MIN_CELLS", 1)
    calls = []
    run(model, mode, moments(model, np.linspace(0.0, 1000.0, 21)), 2,
        report=lambda stage, within: calls.append((threading.get_ident(), within)))
    assert calls and {ident for ident, _ in calls} == {threading.get_ident()}
    assert all(0.0 <= w <= 1.0 for _, w in calls)


def test_a_worker_exception_reaches_the_caller_after_every_part():
    ended = []

    def task(part, report):
        if part == 1:
            raise ExotendonError("part 1 failed")
        time.sleep(0.05 * part)
        ended.append(part)
        return part

    with pytest.raises(ExotendonError, match="part 1 failed"):
        run_parts(task, [0, 1, 2], _sweep_kernel.no_report)
    assert sorted(ended) == [0, 2]  # the caller waited for part 2 before raising

    def caller_fails(part, report):
        if part == 0:
            raise ValueError("part 0 failed")
        time.sleep(0.05)
        ended.append(part)

    ended.clear()
    with pytest.raises(ValueError, match="part 0 failed"):
        run_parts(caller_fails, [0, 1], _sweep_kernel.no_report)
    assert ended == [1]
    # a later call still works (the pool is reused)
    assert run_parts(lambda part, report: part * 2, [1, 2, 3], _sweep_kernel.no_report) == [2, 4, 6]


def test_worker_threads_get_the_callers_numpy_error_state():
    def task(part, report):
        return np.geterr()["invalid"]

    with np.errstate(invalid="raise"):
        assert run_parts(task, [0, 1], _sweep_kernel.no_report) == ["raise", "raise"]
    with np.errstate(invalid="ignore"):
        assert run_parts(task, [0, 1], _sweep_kernel.no_report) == ["ignore", "ignore"]


def test_thread_count(monkeypatch):
    big = 100 * _sweep_kernel.THREAD_MIN_CELLS
    monkeypatch.setattr(_sweep_kernel, "usable_cores", lambda: 6)
    assert kernel_threads(0, big, 1001) == 6  # automatic: the usable cores
    assert kernel_threads(1, big, 1001) == 1
    assert kernel_threads(3, big, 1001) == 3
    assert kernel_threads(3, big, 2) == 2  # at most one per row
    assert kernel_threads(4, 2 * _sweep_kernel.THREAD_MIN_CELLS, 1001) == 2  # at most one per THREAD_MIN_CELLS
    assert kernel_threads(4, 10, 1001) == 1
    with pytest.raises(ParameterError, match="threads = -1"):
        kernel_threads(-1, big, 1001)
    # inside a dask worker (one worker per core already) automatic is 1; an explicit count is kept
    fake = types.ModuleType("distributed")
    fake.get_worker = lambda: object()
    monkeypatch.setitem(sys.modules, "distributed", fake)
    assert kernel_threads(0, big, 1001) == 1
    assert kernel_threads(2, big, 1001) == 2

    def outside():
        raise ValueError("No worker found")

    fake.get_worker = outside
    assert kernel_threads(0, big, 1001) == 6


def test_usable_cores_is_the_affinity():
    import os

    if not hasattr(os, "sched_getaffinity"):
        pytest.skip("no sched_getaffinity on this platform")
    assert _sweep_kernel.usable_cores() == len(os.sched_getaffinity(0))


def test_threads_setting_bounds_and_toml():
    from exotendon.config import settings_from_tables

    assert SweepSettings().threads == 0
    assert SweepSettings(threads=2).threads == 2
    with pytest.raises(ParameterError, match="threads"):
        SweepSettings(threads=-1)
    assert settings_from_tables({"sweep": {"threads": 1}}).sweep.threads == 1
    with pytest.raises(ExotendonError, match=r"\[sweep\] threads"):
        settings_from_tables({"sweep": {"threads": -2}})
