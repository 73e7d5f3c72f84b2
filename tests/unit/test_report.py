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
    "emg_flags",  # issue 11: the EMG channels flagged for crosstalk / baseline (None without an EMG check)
    "metabolic_models",  # issue 14: J* and the energy change under every metabolic model
    "paper",
    "data",
    "settings",
}
JOINT_KEYS = {"r2", "pearson_r2", "rmse_nm_per_kg"}
EMG_FLAGS_KEYS = {"checked", "flagged", "crosstalk", "baseline", "floors", "neighbours", "threshold", "floor_threshold"}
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
    text = report.render_report(summary, figures=files.paths, captions=files.captions, parameters=rows)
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


# ------------------------------------------------------------------ the interactive page (issue 16)


def _payload_of(sw, **kw):
    return report.report_payload(sw, report.build_summary(sw), **kw)


def test_quantized_values_are_within_half_a_step():
    from exotendon.report.payload import quantized

    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 50.0, (7, 4, 30))
    x[2, 1, 5] = np.nan
    for per_row in (False, True):
        block = quantized(x, per_row=per_row)
        back = report.decode(json.loads(json.dumps(block)))
        assert np.isnan(back[2, 1, 5])
        scale = np.asarray(block["scale"], dtype=float)
        step = scale[..., None] if per_row else scale
        err = np.abs(np.nan_to_num(back - x))
        assert np.all(err <= 0.5 * step * (1 + 1e-12))
        assert np.max(np.abs(block["q"][0][0])) <= report.payload.QUANT_STEPS
    # per curve, a small curve keeps its own resolution
    small = np.stack([np.full(10, 1e-3), np.full(10, 1e3)])[None]
    assert report.decode(quantized(small, per_row=True))[0, 0, 0] == pytest.approx(1e-3, rel=1e-4)


def test_payload_holds_the_sweep_dataset():
    sw = synthetic_sweep(stiffness=(0, 100, 200, 300, 400), energy_min_at=3)
    p = _payload_of(sw, timeseries=synthetic_timeseries())
    assert p["format"] == report.PAYLOAD_FORMAT and p["version"] == 1
    assert p["stiffness"] == [0.0, 100.0, 200.0, 300.0, 400.0] and p["stiffness_index"] == [0, 1, 2, 3, 4]
    assert p["cycle"] == sw["cycle"].values.tolist()
    assert [m["name"] for m in p["muscles"]] == list(MUSCLES)
    assert p["window_percent"] == [35.0, 65.0]
    assert p["initial_index"] == 3 and p["optimum"]["grid_stiffness"] == 300.0
    names = [s["name"] for s in p["cycle_series"]]
    assert names == ["mtu_force", "activation", "muscle_moment", "mtu_power", "metabolic_power"]
    for block in p["cycle_series"] + p["joint_series"]:
        want = sw[block["name"]].transpose(*block["dims"]).values
        assert block["units"] == sw[block["name"]].attrs["units"]
        step = np.asarray(block["scale"])[..., None]
        assert np.all(np.abs(report.decode(block) - want) <= 0.5 * step * (1 + 1e-12)), block["name"]
    e = p["energy"]
    np.testing.assert_allclose(report.decode(e["total_metabolic_energy"]), sw["total_metabolic_energy"].values,
                               rtol=0, atol=0.5 * e["total_metabolic_energy"]["scale"] * (1 + 1e-12))
    np.testing.assert_allclose(report.decode(e["feasible_fraction"]), sw["feasible"].values.mean(axis=-1), atol=1e-4)
    cal = p["calibration"]
    ts = synthetic_timeseries()
    np.testing.assert_allclose(report.decode(cal["test_activation"]), ts["test_activation"].values, atol=1e-4)
    assert cal["measured_hip_moment"]["units"] == ts["measured_hip_moment"].attrs["units"]
    assert p["design"] is None and p["decimation"]["decimated"] is False
    json.dumps(p, allow_nan=False)


def test_payload_decimates_to_its_budget_and_the_page_says_so():
    sw = synthetic_sweep(stiffness=np.arange(0.0, 1001.0, 5.0), energy_min_at=37)
    full = len(report.payload_json(_payload_of(sw)).encode())
    budget = full // 4
    p = _payload_of(sw, max_bytes=budget)
    assert len(report.payload_json(p).encode()) <= budget
    dec = p["decimation"]
    assert dec["decimated"] and dec["n_stiffness"] == 201 and dec["n_stiffness_shown"] < 201
    kept = p["stiffness_index"]
    assert {0, 37, 200} <= set(kept) and kept == sorted(kept)
    assert p["stiffness"] == sw["stiffness"].values[kept].tolist()
    assert p["stiffness"][p["initial_index"]] == 185.0  # the best grid stiffness stays on the slider
    block = p["cycle_series"][0]
    want = sw["mtu_force"].values[kept][:, :, :: dec["cycle_stride"]]
    assert np.all(np.abs(report.decode(block) - want) <= 0.5 * np.asarray(block["scale"])[..., None] * (1 + 1e-12))
    assert p["cycle"] == sw["cycle"].values[:: dec["cycle_stride"]].tolist()
    assert len(p["energy"]["stiffness"]) == 201  # the energy curve keeps the full grid
    text = report.render_report(report.build_summary(sw), p)
    assert "Decimated to fit the page" in text and f"{dec['n_stiffness_shown']} of the sweep's 201" in text
    with pytest.raises(ValueError, match="budget"):
        _payload_of(sw, max_bytes=1000)


def test_payload_design_map_block():
    sw = synthetic_sweep()
    j, theta = np.array([0.0, 100.0, 200.0]), np.deg2rad([-5.0, 0.0, 5.0])
    change = np.array([[0.0, -1.0, 2.0], [0.0, -3.0, 1.0], [0.0, 0.5, 4.0]])
    import xarray as xr

    dm = xr.Dataset(
        {"metabolic_change_percent": (("engagement_angle", "stiffness"), change, {"units": "%"}),
         "infeasible_fraction": (("engagement_angle", "stiffness"), 0 * change, {"units": "1"}),
         "optimum_stiffness": ((), 100.0), "optimum_engagement_angle": ((), theta[1]), "optimum_change_percent": ((), -3.0)},
        coords={"stiffness": j, "engagement_angle": theta}, attrs={"redistribution": "seed"},
    )
    block = _payload_of(sw, design=dm)["design"]
    assert block["stiffness"] == j.tolist() and block["engagement_angle_deg"] == [-5.0, 0.0, 5.0]
    np.testing.assert_allclose(report.decode(block["metabolic_change_percent"]), change, atol=1e-3)
    assert block["optimum"] == {"stiffness": 100.0, "engagement_angle_deg": 0.0, "change_percent": -3.0}


def test_interactive_page_is_one_offline_file_with_escaped_text():
    sw = synthetic_sweep()
    sw.attrs["redistribution"] = "</script><img src=x onerror=alert(1)>"
    summary = report.build_summary(sw, data={"provenance": "<b>bold</b> & co"})
    text = report.render_report(summary, report.report_payload(sw, summary), title="<i>t</i>",
                                parameters=[{"group": "g", "name": "<n>", "value": 1.0, "unit": "m", "doc": "", "source": "<s>"}])
    assert text.count("</script>") == 2  # the payload's and the script's own end tags, nothing injected
    assert "<img src=x" not in text and "&lt;b&gt;bold&lt;/b&gt; &amp; co" in text and "&lt;i&gt;t&lt;/i&gt;" in text
    assert "&lt;n&gt;" in text and "&lt;s&gt;" in text
    # nothing to load: no src/href but data URIs, a CSP that forbids connections, no fetching script
    assert not re.search(r"(src|href)\s*=\s*['\"](?!data:)", text)
    assert f'content="{report.REPORT_CSP}"' in text and "default-src 'none'" in report.REPORT_CSP
    for call in ("fetch(", "XMLHttpRequest", "import(", "WebSocket", "sendBeacon", "<link"):
        assert call not in text
    data = re.search(r"<script type='application/json' id='report-data'>(.*?)</script>", text, re.S).group(1)
    assert json.loads(data)["redistribution"] == sw.attrs["redistribution"]
    # the static part stays: optimum with its feasible fraction, fit metrics, parameters, provenance, settings
    for heading in ("Optimum stiffness", "Fit metrics", "Parameters", "Data provenance", "Settings"):
        assert f">{heading}" in text
    assert "Feasible fraction at the optimum" in text
    assert "id='stiffness'" in text and "max='3'" in text


def test_extra_sections_are_placed_and_escaped():
    sw = synthetic_sweep()
    summary = report.build_summary(sw)
    text = report.render_report(summary, report.report_payload(sw, summary),
                                sections=[report.Section("Energy <models>", "<p>one</p>"), ("Populations", "<p>two</p>")])
    assert "<h2 id='energy-models'>Energy &lt;models&gt;</h2>\n<p>one</p>" in text
    assert text.index("Fit metrics") < text.index("Energy &lt;models&gt;") < text.index("Populations") < text.index(
        ">Parameters<")
    assert report.extra_sections(sw, summary) == []  # no builder registered by default


def test_assets_ship_as_package_data():
    from importlib import resources

    root = resources.files("exotendon.report").joinpath("assets")
    js, css = root.joinpath("report.js").read_text(), root.joinpath("report.css").read_text()
    assert "exotendonReport" in js and "</script" not in js.lower()
    assert "@media print" in css


# ----------------------------------------------------------------------------- EMG channel flags (issue 11)


def _flag_record():
    """A crosstalk record as Calibration.timeseries.attrs["emg_crosstalk"] holds it (CrosstalkReport.to_dict)."""
    from exotendon.emg import crosstalk_report

    phase = np.arange(100) / 100
    vl = np.exp(-((phase - 0.1) / 0.05) ** 2)
    own = np.exp(-((phase - 0.65) / 0.05) ** 2)
    return crosstalk_report({"rectus_femoris": own + 0.8 * vl, "vastus_lateralis": vl, "gluteus_maximus": 0.5 + own,
                             "hamstrings": own}, checked=["rectus_femoris", "gluteus_maximus", "hamstrings"]).to_dict()


def test_summary_carries_the_emg_flags_of_the_calibration_record():
    from exotendon.report.emg_flags import emg_flags_block

    record = _flag_record()
    ts = synthetic_timeseries()
    ts.attrs["emg_crosstalk"] = json.dumps(record)
    s = report.build_summary(synthetic_sweep(), metrics=Metrics(), timeseries=ts)
    flags = s["emg_flags"]
    assert set(flags) == EMG_FLAGS_KEYS
    assert flags["checked"] == ["rectus_femoris", "gluteus_maximus", "hamstrings"]
    assert flags["flagged"] == ["rectus_femoris", "gluteus_maximus"]
    best = max((p for p in record["pairs"] if p["channel"] == "rectus_femoris"), key=lambda p: p["r"])
    assert flags["crosstalk"] == {"rectus_femoris": {k: best[k] for k in
                                                      ("neighbour", "r", "window", "start_percent", "end_percent")}}
    assert flags["baseline"] == {"gluteus_maximus": pytest.approx(0.5 / 1.5, abs=1e-3)}
    assert flags["neighbours"] == {"rectus_femoris": ["vastus_lateralis"], "gluteus_maximus": [], "hamstrings": []}
    assert (flags["threshold"], flags["floor_threshold"]) == (0.8, 0.25)
    json.dumps(s, allow_nan=False)
    # no EMG ("{}", the EMG-free calibration), no record, or a record that is no JSON: null
    for attrs in ({"emg_crosstalk": "{}"}, {}, {"emg_crosstalk": "not json"}):
        ts.attrs.pop("emg_crosstalk", None)
        ts.attrs.update(attrs)
        assert report.build_summary(synthetic_sweep(), timeseries=ts)["emg_flags"] is None
    assert emg_flags_block(None) is None
    # nothing flagged: an empty flag set, and no line for the command line
    quiet = {**record, "crosstalk": [], "baseline": []}
    ts.attrs["emg_crosstalk"] = json.dumps(quiet)
    calm = report.build_summary(synthetic_sweep(), timeseries=ts)
    assert calm["emg_flags"]["flagged"] == [] and calm["emg_flags"]["crosstalk"] == {}
    assert report.emg_flags_line(calm) == "" and report.emg_flags_line({}) == ""


def test_cli_line_names_each_flag_once():
    ts = synthetic_timeseries()
    ts.attrs["emg_crosstalk"] = json.dumps(_flag_record())
    line = report.emg_flags_line(report.build_summary(synthetic_sweep(), timeseries=ts))
    assert "\n" not in line and line.startswith("EMG flags: rectus_femoris follows vastus_lateralis (r = ")
    assert "gluteus_maximus never falls below 33 % of its peak (baseline)" in line
    assert line.count("rectus_femoris") == 1 and "hamstrings" not in line


def test_report_page_shows_the_emg_flags_after_the_fit_metrics():
    sw = synthetic_sweep()
    ts = synthetic_timeseries()
    ts.attrs["emg_crosstalk"] = json.dumps(_flag_record())
    summary = report.build_summary(sw, timeseries=ts)
    sections = report.extra_sections(sw, summary, ts)
    assert [s.title for s in sections] == ["EMG channel flags: crosstalk and baseline"]
    text = report.render_report(summary, {}, parameters=[], sections=sections)
    assert text.index("Fit metrics") < text.index("EMG channel flags") < text.index(">Parameters<")
    r = summary["emg_flags"]["crosstalk"]["rectus_femoris"]["r"]
    assert "<b>Flagged: rectus_femoris, gluteus_maximus.</b>" in text
    assert f"yes: vastus_lateralis, r = {r:.2f} (stance 0–60 % GC)" in text
    assert "not checked: no recorded neighbour" in text  # gluteus maximus and hamstrings: none recorded
    # a study without an EMG check has no such section
    ts.attrs["emg_crosstalk"] = "{}"
    plain = report.build_summary(sw, timeseries=ts)
    assert report.extra_sections(sw, plain, ts) == []
    assert "EMG channel flags" not in report.render_report(plain, {}, parameters=[])
