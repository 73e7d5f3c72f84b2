"""What a population says about the spring: distributions, the probability of saving, the
stiffness of largest expected saving with its confidence interval, and the robust design
(docs/population.md). Pure functions of the population Dataset.

The saving of subject s at (θe, J) is S = 100 (E_s(0) − E_s(θe, J)) / E_s(0) [%] (positive:
the spring saves energy). Subjects with an error are left out (their count is kept).

* ``saving_probability(J)``: the share of subjects with S(0, J) > 0;
* the *expected-saving* stiffness: argmax over J of the mean S(0, J) (parabola-refined,
  :func:`exotendon.numerics.optimal_stiffness`), with a percentile-bootstrap interval over
  subjects;
* the *robust design* (:func:`robust_design`): the (θe, J) cell of the map that maximizes the
  mean of S over subjects, or a stated quantile of it (e.g. 0.1: the saving that 90 % of users
  get at least), with the *risk*: the share of subjects for whom that design costs energy
  (S < 0), and bootstrap intervals of J, θe and the objective.

Examples
--------
>>> import numpy as np, xarray as xr
>>> e0 = np.array([100.0, 100.0, 100.0])
>>> j = np.array([0.0, 10.0, 20.0])
>>> energy = np.stack([[e0[0] - np.array([0.0, 5.0, 2.0])], [e0[1] - np.array([0.0, 3.0, -1.0])],
...                    [e0[2] - np.array([0.0, -1.0, -4.0])]])    # (subject, θe, J)
>>> ds = xr.Dataset({"energy": (("subject", "engagement_angle", "stiffness"), energy),
...                  "error": ("subject", ["", "", ""])},
...                 coords={"stiffness": j, "engagement_angle": [0.0]})
>>> r = robust_design(ds, resamples=50)
>>> r.stiffness, r.risk                                     # mean saving 7/3 % at J = 10
(10.0, 0.3333333333333333)
>>> saving_probability(ds).values.round(3).tolist()
[0.0, 0.667, 0.333]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from ..errors import ParameterError
from ..numerics import optimal_stiffness

__all__ = ["savings", "saving_probability", "expected_saving_optimum", "RobustDesign", "robust_design",
           "summarize", "BOOTSTRAP_RESAMPLES", "CONFIDENCE"]

#: Bootstrap resamples of the intervals (over subjects) and their confidence level.
BOOTSTRAP_RESAMPLES = 1000
CONFIDENCE = 0.95


def _ok(ds: xr.Dataset) -> np.ndarray:
    ok = np.asarray(ds["error"].values) == ""
    energy = np.asarray(ds["energy"].values, dtype=float)
    return ok & np.all(np.isfinite(energy.reshape(energy.shape[0], -1)), axis=1)


def savings(ds: xr.Dataset) -> xr.DataArray:
    """S (subject, engagement_angle, stiffness) [%] of the evaluated subjects (J = 0 is the
    reference: the map's first stiffness must be 0)."""
    grid = np.asarray(ds["stiffness"].values, dtype=float)
    if grid[0] != 0.0:
        raise ParameterError("the population map has no J = 0 column; expected a stiffness grid from 0")
    keep = _ok(ds)
    energy = np.asarray(ds["energy"].values, dtype=float)[keep]
    ref = energy[:, :1, :1]
    s = 100.0 * (ref - energy) / ref
    coords = {"stiffness": ds["stiffness"], "engagement_angle": ds["engagement_angle"]}
    if "subject" in ds.coords:
        coords["subject"] = ds["subject"].values[keep]
    return xr.DataArray(s, dims=("subject", "engagement_angle", "stiffness"), coords=coords,
                        attrs={"units": "%", "long_name": "metabolic saving vs J = 0 (positive: saves)"})


def _zero_angle(ds: xr.Dataset) -> int:
    theta = np.asarray(ds["engagement_angle"].values, dtype=float)
    return int(np.argmin(np.abs(theta)))


def saving_probability(ds: xr.Dataset, engagement_angle_index: int | None = None) -> xr.DataArray:
    """Share of subjects whose saving is > 0, per stiffness, at θe = 0 (or the given index)."""
    t = _zero_angle(ds) if engagement_angle_index is None else engagement_angle_index
    s = savings(ds).isel(engagement_angle=t)
    return xr.DataArray((s.values > 0.0).mean(axis=0), dims=("stiffness",), coords={"stiffness": s["stiffness"]},
                        attrs={"units": "1", "long_name": "probability that the stiffness saves energy"})


def _quantile_interval(x: np.ndarray, confidence: float) -> tuple[float, float]:
    a = (1.0 - confidence) / 2.0
    return float(np.quantile(x, a)), float(np.quantile(x, 1.0 - a))


def expected_saving_optimum(ds: xr.Dataset, *, resamples: int = BOOTSTRAP_RESAMPLES, confidence: float = CONFIDENCE,
                            seed: int = 0) -> dict[str, float]:
    """The stiffness of largest mean saving at θe = 0 and its bootstrap interval over subjects."""
    s = savings(ds).isel(engagement_angle=_zero_angle(ds))
    grid = np.asarray(s["stiffness"].values, dtype=float)
    values = np.asarray(s.values, dtype=float)
    if values.shape[0] == 0:
        raise ParameterError("no subject was evaluated; expected at least one")

    def best(rows: np.ndarray) -> tuple[float, float]:
        opt = optimal_stiffness(grid, -rows.mean(axis=0))
        return opt.stiffness, -opt.energy

    j, gain = best(values)
    rng = np.random.default_rng(seed)
    boot = np.array([best(values[rng.integers(0, values.shape[0], values.shape[0])])[0] for _ in range(resamples)])
    lo, hi = _quantile_interval(boot, confidence)
    return {"stiffness": j, "mean_saving_percent": gain, "stiffness_low": lo, "stiffness_high": hi,
            "confidence": confidence}


@dataclass(frozen=True)
class RobustDesign:
    """The robust design of a population (module docstring).

    Attributes
    ----------
    stiffness : float
        J [N·m/rad] (a grid value of the map).
    engagement_angle : float
        θe [rad].
    objective : str
        ``"mean"`` or ``"quantile q"``.
    value : float
        The objective at the design: mean or quantile of the saving [%].
    mean_saving, median_saving : float
        Over subjects, at the design [%].
    risk : float
        Share of subjects for whom the design costs energy (saving < 0) [1].
    stiffness_interval, engagement_angle_interval : (float, float)
        Bootstrap intervals over subjects [N·m/rad], [rad].
    confidence : float
    subjects : int
        Subjects used (evaluated without error).
    """

    stiffness: float
    engagement_angle: float
    objective: str
    value: float
    mean_saving: float
    median_saving: float
    risk: float
    stiffness_interval: tuple[float, float]
    engagement_angle_interval: tuple[float, float]
    confidence: float
    subjects: int

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready, angles in degrees."""
        return {"stiffness_nm_per_rad": self.stiffness, "engagement_angle_deg": math.degrees(self.engagement_angle),
                "objective": self.objective, "objective_value_percent": self.value,
                "mean_saving_percent": self.mean_saving, "median_saving_percent": self.median_saving,
                "risk_costs_energy": self.risk,
                "stiffness_interval_nm_per_rad": list(self.stiffness_interval),
                "engagement_angle_interval_deg": [math.degrees(v) for v in self.engagement_angle_interval],
                "confidence": self.confidence, "subjects": self.subjects}


def _objective(s: np.ndarray, quantile: float | None) -> np.ndarray:
    return s.mean(axis=0) if quantile is None else np.quantile(s, quantile, axis=0)


def robust_design(ds: xr.Dataset, quantile: float | None = None, *, resamples: int = BOOTSTRAP_RESAMPLES,
                  confidence: float = CONFIDENCE, seed: int = 0) -> RobustDesign:
    """The (θe, J) that maximizes the mean saving over subjects, or its ``quantile``.

    Parameters
    ----------
    ds : xarray.Dataset
        A population (``energy`` (subject, engagement_angle, stiffness), ``error``).
    quantile : float, optional
        In (0, 1): maximize that quantile of the saving instead of the mean.
    resamples, confidence, seed :
        The bootstrap over subjects.
    """
    if quantile is not None and not 0.0 < quantile < 1.0:
        raise ParameterError(f"quantile = {quantile}; expected within (0, 1)")
    s = savings(ds)
    values = np.asarray(s.values, dtype=float)
    n = values.shape[0]
    if n == 0:
        raise ParameterError("no subject was evaluated; expected at least one")
    grid = np.asarray(s["stiffness"].values, dtype=float)
    theta = np.asarray(s["engagement_angle"].values, dtype=float)

    def best(rows: np.ndarray) -> tuple[int, int]:
        obj = _objective(rows, quantile)
        t, k = np.unravel_index(int(np.argmax(obj)), obj.shape)
        return int(t), int(k)

    t, k = best(values)
    at = values[:, t, k]
    rng = np.random.default_rng(seed)
    boot = np.array([best(values[rng.integers(0, n, n)]) for _ in range(resamples)])
    return RobustDesign(
        stiffness=float(grid[k]), engagement_angle=float(theta[t]),
        objective="mean" if quantile is None else f"quantile {quantile:g}",
        value=float(_objective(values, quantile)[t, k]), mean_saving=float(at.mean()),
        median_saving=float(np.median(at)), risk=float((at < 0.0).mean()),
        stiffness_interval=_quantile_interval(grid[boot[:, 1]], confidence),
        engagement_angle_interval=_quantile_interval(theta[boot[:, 0]], confidence),
        confidence=confidence, subjects=int(n))


def summarize(ds: xr.Dataset, quantile: float | None = None) -> dict[str, Any]:
    """The numbers of a population (JSON-ready): distribution of J* and of the saving at J*
    (mean, SD, 5/25/50/75/95 % quantiles), the expected-saving stiffness with its interval, the
    robust design and its risk, the probability of saving at a few stiffnesses."""
    ok = _ok(ds)
    qs = (0.05, 0.25, 0.5, 0.75, 0.95)

    def dist(name: str) -> dict[str, float]:
        v = np.asarray(ds[name].values, dtype=float)[ok]
        v = v[np.isfinite(v)]
        if v.size == 0:
            return {}
        return {"mean": float(v.mean()), "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                **{f"q{int(100 * q):02d}": float(np.quantile(v, q)) for q in qs}}

    p = saving_probability(ds)
    shown = [j for j in (10.0, 25.0, 50.0, 100.0, 200.0) if j in p["stiffness"].values]
    return {
        "subjects": int(ds.sizes["subject"]), "evaluated": int(ok.sum()), "failed": int((~ok).sum()),
        "optimal_stiffness_nm_per_rad": dist("optimal_stiffness"),
        "saving_at_optimum_percent": dist("saving_at_optimum"),
        "expected_saving_optimum": expected_saving_optimum(ds),
        "robust_design": robust_design(ds, quantile).as_dict(),
        "saving_probability": {f"{j:g}": float(p.sel(stiffness=j)) for j in shown},
    }
