"""The FIXED calibration of the sweep's regression and kernel tests (tests/data/README.md): the
default calibration of main 3269cb8 with its stored time series, so that those tests do not move
when the calibration changes (issue 13)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import xarray as xr

from exotendon.calibration.results import Calibration

DATA = Path(__file__).resolve().parent / "data"


def stored_sweep_calibration() -> Calibration:
    """``tests/data/sweep_calibration.json`` with ``sweep_calibration_timeseries.json`` as its
    time series (the sweep reads only the parameters and ``mtu_force``, ``muscle_moment``,
    ``mtu_length``)."""
    cal = Calibration.load(DATA / "sweep_calibration.json")
    ts = json.loads((DATA / "sweep_calibration_timeseries.json").read_text())
    stored = xr.Dataset({k: (("muscle", "cycle"), v) for k, v in ts.items()})
    return dataclasses.replace(cal, timeseries=stored)
