"""summary.json / summary.csv / parameter table / HTML report on synthetic schema Datasets."""

from __future__ import annotations

import base64
import json
import re
from dataclasses import dataclass, field

import numpy as np
import pytest

from exotendon import report
from exotendon._fields import check_bounds, quantity
from exotendon.names import MUSCLES

try:
    from .test_plots import synthetic_sweep, synthetic_timeseries
except ImportError:  # rootdir-relative import mode
    from test_plots import synthetic_sweep, synthetic_timeseries

#: summary.json keys documented in docs/cli.md (top level, and nested blocks).
SUMMARY_KEYS = {
    "exotendon_version",
    "joint",
    "muscles",
    "metabolic_energy_j",
    "metabolic_rate_w_per_kg",
    "calibration_metabolic_energy_j",
    "optimal_stiffness_nm_per_rad",
    "optimal_stiffness_grid_nm_per_rad",
    "optimal_metabolic_energy_j",
    "metabolic_change_percent",
    "stiffness_grid_nm_per_rad",
    "feasible_fraction",
    "optimal_feasible_fraction",
    "emg_used",
    "metabolic_models",  # issue 14: J* and the energy change under every metabolic model
    "paper",
    "data",
    "settings",
}
JOINT_KEYS = {"r2", "pearson_r2", "rmse_nm_per_kg"}
MUSCLE_KEYS = {"activation_r2", "activation_pearson_r2", "activation_rmse", "emg_pearson_r2", "emg_rmse",
               "test_activation_source"}


@dataclass(frozen=True)
class Metrics:
    """Stand-in for calibrate.CalibrationMetrics (same field names)."""

    joint_r2: float = 0.91
    joint_pearson_r2: float = 0.93
    joint_rmse: float = 0.07
    activation_r2: dict = field(default_factory=lambda: {m: 0.5 + 0.1 * i for i, m in enumerate(MUSCLES)})
    activation_pearson_r2: dict = field(default_factory=lambda: {m: 0.6 + 0.1 * i for i, m in enumerate(MUSCLES)})
    activation_rmse: dict = field(default_factory=lambda: {m: 0.1 + 0.01 * i for i, m in enumerate(MUSCLES)})
    metabolic_energy: float = 251.0
    metabolic_rate: float = 3.4


def test_paper_constants_in_one_place():
    ref = report.paper_reference()
    assert ref["joint"] == {"r2": 0.883, "rmse_nm_per_kg": 0.18}
    assert [ref["muscles"][m]["activation_r2"] for m in MUSCLES] == [0.875, 0.890, 0.892, 0.879]
    assert [ref["muscles"][m]["activation_rmse"] for m in MUSCLES] == [0.19, 0.15, 0.16, 0.18]
    assert (ref["metabolic_energy_j"], ref["metabolic_energy_sd_j"]) == (243.77, 1.59)
    assert ref["turning_point_stiffness_nm_per_rad"] == 200.0
    assert "Luo" in ref["source"] and "2022" in ref["source"]


def test_summary_keys_and_values_follow_the_sweep():
    sw = synthetic_sweep(stiffness=(0, 100, 200, 300, 400), energy_min_at=3)
    ts = synthetic_timeseries()
    s = report.build_summary(sw, metrics=Metrics(), timeseries=ts, settings={"sweep": {"stiffness_step": 100.0}},
                             data={"provenance": "synthetic"}, version="9.9")
    assert set(s) == SUMMARY_KEYS
    assert set(s["joint"]) == JOINT_KEYS
    assert set(s["muscles"]) == set(MUSCLES)
    for m in MUSCLES:
        assert set(s["muscles"][m]) == MUSCLE_KEYS
    total = sw["total_metabolic_energy"].values
    assert s["optimal_stiffness_nm_per_rad"] == 300.0
    assert s["metabolic_energy_j"] == pytest.approx(total[0])  # J = 0, from the sweep
    assert s["optimal_metabolic_energy_j"] == pytest.approx(total.min())
    assert s["metabolic_change_percent"] == pytest.approx(100 * (total.min() / total[0] - 1))
    assert s["metabolic_change_percent"] < 0
    assert s["calibration_metabolic_energy_j"] == 251.0
    assert s["joint"] == {"r2": 0.91, "pearson_r2": 0.93, "rmse_nm_per_kg": 0.07}
    assert s["muscles"]["hamstrings"]["activation_r2"] == pytest.approx(0.8)
    assert s["muscles"]["iliopsoas"]["test_activation_source"].startswith("published timing pattern")
    assert s["stiffness_grid_nm_per_rad"] == {"start": 0.0, "stop": 400.0, "step": 100.0, "n": 5}
    assert s["feasible_fraction"] == pytest.approx(1 - 2 / (5 * sw.sizes["cycle"]))
    assert s["exotendon_version"] == "9.9"
    json.dumps(s, allow_nan=False)  # strict JSON


def test_summary_uses_a_refined_optimum_between_grid_points():
    sw = synthetic_sweep(stiffness=(0, 100, 200, 300), energy_min_at=2)
    total = sw["total_metabolic_energy"].values
    sw["optimal_stiffness"] = sw["optimal_stiffness"].copy(data=170.0)
    sw["optimal_stiffness"].attrs.update(units="N·m/rad", metabolic_energy=total[2] - 1.0, grid_stiffness=200.0)
    s = report.build_summary(sw)
    assert s["optimal_stiffness_nm_per_rad"] == 170.0
    assert s["optimal_stiffness_grid_nm_per_rad"] == 200.0
    assert s["optimal_metabolic_energy_j"] == pytest.approx(total[2] - 1.0)
    assert s["metabolic_change_percent"] == pytest.approx(100 * ((total[2] - 1.0) / total[0] - 1))
    assert s["optimal_feasible_fraction"] is None  # a sweep without the continuous optimum's fraction


def test_summary_carries_the_feasible_fraction_at_the_optimum():
    sw = synthetic_sweep(stiffness=(0, 100, 200, 300), energy_min_at=2)
    sw["optimal_feasible_fraction"] = ((), 0.75, {"units": "1", "long_name": "feasible at J*"})
    assert report.build_summary(sw)["optimal_feasible_fraction"] == 0.75


def test_summary_change_uses_the_sweep_baseline_when_zero_is_off_grid():
    sw = synthetic_sweep(stiffness=(0, 100, 200, 300), energy_min_at=2).isel(stiffness=slice(1, None))
    s = report.build_summary(sw)
    assert s["metabolic_change_percent"] == pytest.approx(float(sw["metabolic_change_percent"].sel(stiffness=200.0)))


def test_summary_without_zero_on_grid_uses_calibration_energy():
    sw = synthetic_sweep(stiffness=(100, 200, 300))
    s = report.build_summary(sw, metrics=Metrics())
    assert s["metabolic_energy_j"] == 251.0
    assert s["metabolic_rate_w_per_kg"] == 3.4


def test_summary_without_metrics_writes_nulls_not_nan():
    s = report.build_summary(synthetic_sweep())
    assert s["joint"] == {"r2": None, "pearson_r2": None, "rmse_nm_per_kg": None}
    text = report.summary_json_text(s)
    assert "NaN" not in text and json.loads(text)["muscles"]["iliopsoas"]["activation_r2"] is None


def test_summary_rows_one_per_stiffness():
    sw = synthetic_sweep(stiffness=(0, 50, 100))
    rows = report.summary_rows(sw)
    assert len(rows) == 3
    assert list(rows[0]) == list(report.SUMMARY_CSV_COLUMNS)
    assert [r["stiffness_nm_per_rad"] for r in rows] == [0.0, 50.0, 100.0]
    for k, r in enumerate(rows):
        assert r["total_metabolic_energy_j"] == pytest.approx(float(sw["total_metabolic_energy"][k]))
        assert r["metabolic_energy_gluteus_maximus_j"] == pytest.approx(
            float(sw["metabolic_energy"].sel(muscle="gluteus_maximus")[k])
        )
        assert r["peak_assistance_moment_nm"] == pytest.approx(float(sw["assistance_moment"][k].max()))
        assert sum(r[f"metabolic_energy_{m}_j"] for m in MUSCLES) == pytest.approx(r["total_metabolic_energy_j"])
    assert rows[-1]["feasible_fraction"] == pytest.approx(1 - 2 / sw.sizes["cycle"])
    assert rows[-1]["max_shortfall_nm"] == 3.0


@dataclass(frozen=True)
class _Arm:
    length: float = quantity("m", 0.0, 1.0, "lever-arm length", default=0.05, source="Luo et al. 2022")

    def __post_init__(self):
        check_bounds(self)


@dataclass(frozen=True)
class _Muscle:
    name: str
    pcsa: float = quantity("m²", 0.0, 1.0, "physiological cross-sectional area")
    arm: _Arm = field(default_factory=_Arm)
    source: str = "Rajagopal et al. 2016 (lumped)"


@dataclass(frozen=True)
class _Set:
    muscles: tuple = ()
    provenance: str = "test"


def test_parameter_rows_walk_nested_dataclasses_with_sources():
    s = _Set(muscles=(_Muscle("iliopsoas", 28.9e-4), _Muscle("hamstrings", 73.0e-4)))
    rows = report.parameter_rows(("muscles", s))
    by = {(r["group"], r["name"]): r for r in rows}
    pcsa = by[("muscles.iliopsoas", "pcsa")]
    assert pcsa["value"] == pytest.approx(28.9e-4) and pcsa["unit"] == "m²"
    assert pcsa["source"] == "Rajagopal et al. 2016 (lumped)"  # inherited from the object
    arm = by[("muscles.hamstrings.arm", "length")]
    assert arm["source"] == "Luo et al. 2022" and arm["unit"] == "m"
    assert not any(r["name"] in ("source", "provenance") for r in rows)
    json.dumps(rows)


def test_report_is_self_contained_with_figures_metrics_and_parameters(synthetic_figures):
    sw = synthetic_sweep(stiffness=(0, 100, 200, 300))
    ts = synthetic_timeseries()
    files = synthetic_figures  # plots.save_figures(sw, ts, tmp / "figures"): the same Datasets
    summary = report.build_summary(sw, metrics=Metrics(), timeseries=ts,
                                   settings={"sweep": {"redistribution": "seed"}}, data={"provenance": "synthetic cycle"})
    rows = [{"group": "muscles.iliopsoas", "name": "pcsa", "value": 0.00289, "unit": "m²", "doc": "PCSA",
             "source": "Luo et al. 2022"}]
    text = report.render_report(summary, files.paths, captions=files.captions, parameters=rows)
    # every figure embedded as a decodable PNG, nothing loaded from elsewhere
    uris = re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", text)
    assert len(uris) == len(files.paths) == 10
    for uri in uris:
        assert base64.b64decode(uri)[:8] == b"\x89PNG\r\n\x1a\n"
    assert not re.search(r"(src|href)=['\"](?!data:)", text)
    # fit table: ours beside the paper's
    assert "<td class=\"num\">0.91</td><td class=\"num\">0.883</td>" in text  # joint R², ours | paper
    assert "243.77 ± 1.59" in text
    assert "published timing pattern" in text
    assert "J* = 200 N·m/rad" in text
    assert "Luo et al. 2022" in text and "synthetic cycle" in text and "[sweep]" in text
    assert text.count("<figure") == 10


def test_summary_and_csv_take_the_muscles_from_the_sweep():
    try:
        from .test_plots import _with_fifth_muscle
    except ImportError:  # rootdir-relative import mode
        from test_plots import _with_fifth_muscle

    sw = _with_fifth_muscle(synthetic_sweep(), knee=False)
    s = report.build_summary(sw)
    assert list(s["muscles"]) == [*MUSCLES, "vastus_lateralis"]
    rows = report.summary_rows(sw)
    assert list(rows[0]) == list(report.summary_csv_columns([*MUSCLES, "vastus_lateralis"]))
    assert rows[0]["metabolic_energy_vastus_lateralis_j"] == rows[0]["metabolic_energy_gluteus_maximus_j"]
    assert report.SUMMARY_CSV_COLUMNS == report.summary_csv_columns(MUSCLES)
    html = report.render_report(s, {}, parameters=[])
    assert "vastus lateralis" in html
