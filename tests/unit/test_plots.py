"""Figures on small synthetic Datasets built to the schemas of docs/architecture.md.

The builders below (:func:`synthetic_sweep`, :func:`synthetic_timeseries`) are also used by
test_report.py and test_cli.py. Their numbers are not physiology; they are consistent where a
figure or a summary reads a relation (biological = target − assistance, flexor/extensor from the
muscle moments, MDC from |moments|, the optimum at the minimum of the total energy).
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
import xarray as xr

from exotendon import plots
from exotendon.names import MUSCLES

N_CYCLE = 50


def _cycle_coords(n: int = N_CYCLE, stride_time: float = 1.05) -> dict:
    percent = 100.0 * np.arange(n) / n
    return {"cycle": ("cycle", percent), "time": ("cycle", stride_time * np.arange(n) / n)}


def _attrs(units: str, long_name: str) -> dict:
    return {"units": units, "long_name": long_name}


def synthetic_sweep(stiffness=(0.0, 100.0, 200.0, 300.0), n: int = N_CYCLE, *, energy_min_at: int = 2) -> xr.Dataset:
    """A sweep result with every schema variable; the total energy is minimal at index
    ``energy_min_at`` of the stiffness grid."""
    J = np.asarray(stiffness, dtype=float)
    K, M = J.size, len(MUSCLES)
    phase = np.arange(n) / n
    hip = np.deg2rad(5.0 + 22.0 * np.cos(2 * np.pi * phase))  # min −17° at 50 %
    knee = np.deg2rad(35.0 - 30.0 * np.cos(2 * np.pi * phase))
    target = 35.0 * np.sin(2 * np.pi * (phase - 0.3))  # N·m
    passive = -2.0 * hip
    assistance = J[:, None] * np.clip(0.0 - hip, 0.0, None)[None, :]
    biological = target[None, :] - assistance
    demand = biological - passive[None, :]
    moment = np.zeros((K, M, n))
    moment[:, 0] = 0.6 * np.clip(demand, 0, None)
    moment[:, 1] = 0.4 * np.clip(demand, 0, None)
    moment[:, 2] = 0.5 * np.clip(demand, None, 0)
    moment[:, 3] = 0.5 * np.clip(demand, None, 0)
    flexor = np.where(moment > 0, moment, 0).sum(1)
    extensor = np.where(moment < 0, moment, 0).sum(1)
    total_abs = np.abs(moment).sum(1, keepdims=True)
    mdc = np.divide(np.abs(moment), total_abs, out=np.zeros_like(moment), where=total_abs > 0)
    window = (100 * phase >= 35) & (100 * phase <= 65)
    arms = np.array([0.028, 0.05, -0.06, -0.028])[None, :, None]
    force = np.abs(moment / arms)
    act = np.clip(force / 3000.0, 0, 1)
    power = 0.01 * force * np.sin(2 * np.pi * phase)
    energy_total = 240.0 + 0.002 * (np.arange(K) - energy_min_at) ** 2 * 1000.0
    energy = energy_total[:, None] * np.array([0.3, 0.2, 0.25, 0.25])[None, :]
    work_pos = np.abs(power).mean(-1)[..., None] * np.array([1.0, 0.0, 1.0])
    work = np.stack([work_pos[..., 0], -0.5 * work_pos[..., 0], 0.5 * work_pos[..., 0]], axis=-1)
    joint = np.stack([10 + 0 * J, -5 - 0.01 * J, 5 - 0.01 * J], -1)
    spring = np.stack([0.01 * J, -0.01 * J, 0 * J], -1)
    feasible = np.ones((K, n), dtype=bool)
    feasible[-1, 10:12] = False
    shortfall = np.where(feasible, 0.0, 3.0)
    change = 100.0 * (energy_total / energy_total[0] - 1.0)
    per_smc = ("stiffness", "muscle", "cycle")
    ds = xr.Dataset(
        {
            "hip_angle": ("cycle", hip, _attrs("rad", "hip angle, flexion +")),
            "knee_angle": ("cycle", knee, _attrs("rad", "knee angle, flexion +")),
            "target_hip_moment": ("cycle", target, _attrs("N·m", "measured net hip moment")),
            "passive_moment": ("cycle", passive, _attrs("N·m", "passive hip moment")),
            "assistance_moment": (("stiffness", "cycle"), assistance, _attrs("N·m", "EET moment")),
            "biological_moment": (("stiffness", "cycle"), biological, _attrs("N·m", "biological moment")),
            "muscle_moment": (per_smc, moment, _attrs("N·m", "muscle hip moment")),
            "muscle_knee_moment": (per_smc, 0.3 * moment * np.array([0, 1, 0, 1])[None, :, None], _attrs("N·m", "knee")),
            "flexor_moment": (("stiffness", "cycle"), flexor, _attrs("N·m", "total flexor moment")),
            "extensor_moment": (("stiffness", "cycle"), extensor, _attrs("N·m", "total extensor moment")),
            "mdc": (per_smc, mdc, _attrs("1", "moment distribution coefficient")),
            "mdc_window_mean": (("stiffness", "muscle"), mdc[..., window].mean(-1), _attrs("1", "MDC 35-65 %")),
            "mtu_force": (per_smc, force, _attrs("N", "MTU force")),
            "activation": (per_smc, act, _attrs("1", "activation")),
            "fiber_length": (per_smc, 0.1 + 0 * force, _attrs("m", "fiber length")),
            "tendon_length": (per_smc, 0.2 + 0 * force, _attrs("m", "tendon length")),
            "mtu_length": (per_smc, 0.3 + 0 * force, _attrs("m", "MTU length")),
            "fiber_velocity": (per_smc, 0 * force, _attrs("m/s", "fiber velocity")),
            "fiber_power": (per_smc, 0.8 * power, _attrs("W", "fiber power")),
            "tendon_power": (per_smc, 0.2 * power, _attrs("W", "tendon power")),
            "mtu_power": (per_smc, power, _attrs("W", "MTU power")),
            "metabolic_power": (per_smc, 2.0 * np.abs(power) + 10, _attrs("W", "metabolic power")),
            "mtu_work": (("stiffness", "muscle", "work"), work, _attrs("J", "MTU work")),
            "fiber_work": (("stiffness", "muscle", "work"), 0.8 * work, _attrs("J", "fiber work")),
            "tendon_work": (("stiffness", "muscle", "work"), 0.2 * work, _attrs("J", "tendon work")),
            "knee_work": (("stiffness", "muscle", "work"), 0.1 * work * np.array([0, 1, 0, 1])[None, :, None], _attrs("J", "knee work")),
            "joint_work": (("stiffness", "work"), joint, _attrs("J", "hip joint work")),
            "spring_work": (("stiffness", "work"), spring, _attrs("J", "spring work")),
            "metabolic_energy": (("stiffness", "muscle"), energy, _attrs("J", "metabolic energy per cycle")),
            "total_metabolic_energy": ("stiffness", energy_total, _attrs("J", "total metabolic energy")),
            "metabolic_rate": ("stiffness", energy_total / 1.05 / 70.0, _attrs("W/kg", "metabolic rate")),
            "feasible": (("stiffness", "cycle"), feasible, _attrs("1", "feasible")),
            "shortfall": (("stiffness", "cycle"), shortfall, _attrs("N·m", "shortfall")),
            "consistency_residual": ("stiffness", 0.0 * J, _attrs("N", "residual")),
            "optimal_stiffness": ((), J[int(np.argmin(energy_total))], _attrs("N·m/rad", "optimal stiffness")),
            "metabolic_change_percent": ("stiffness", change, _attrs("%", "change vs J = 0")),
        },
        coords={
            "stiffness": ("stiffness", J, _attrs("N·m/rad", "EET stiffness")),
            "muscle": ("muscle", list(MUSCLES)),
            "work": ("work", ["positive", "negative", "net"]),
            **_cycle_coords(n),
        },
        attrs={
            "exotendon_version": "0.1.0",
            "redistribution": "seed",
            "engagement_angle": 0.0,
            "curves": "luo2022",
            "tendon": "compliant",
            "pennation": "none",
            "model_mass": 70.0,
            "stride_time": 1.05,
            "provenance": "synthetic test data",
            "parameters": json.dumps({"iliopsoas": {"optimal_fiber_length": 0.1}}),
        },
    )
    return ds


def synthetic_timeseries(n: int = N_CYCLE, *, iliopsoas_source: str = "published timing pattern: Andersson 1997") -> xr.Dataset:
    """A calibration time series with every schema variable."""
    phase = np.arange(n) / n
    measured = 0.5 * np.sin(2 * np.pi * (phase - 0.3))
    model = measured + 0.05 * np.cos(4 * np.pi * phase)
    test = np.clip(np.stack([np.sin(2 * np.pi * (phase - s)) for s in (0.4, 0.45, 0.0, 0.9)]), 0, 1)
    b = np.clip(test + 0.05, 0, 1)
    force = 1000.0 * b
    metab = 50.0 * b + 5.0
    sources = {
        "iliopsoas": iliopsoas_source,
        "rectus_femoris": "measured: falisse2019 Rectus-femoris",
        "gluteus_maximus": "measured: rajagopal2016 gluteus_maximus",
        "hamstrings": "measured: falisse2019 Hamstrings-medialis",
    }
    mc = ("muscle", "cycle")
    return xr.Dataset(
        {
            "measured_hip_moment": ("cycle", measured, _attrs("N·m/kg", "measured hip moment")),
            "model_hip_moment": ("cycle", model, _attrs("N·m/kg", "model hip moment")),
            "passive_moment": ("cycle", 0.02 * np.cos(2 * np.pi * phase), _attrs("N·m/kg", "passive")),
            "muscle_moment": (mc, 0.04 * force, _attrs("N·m", "muscle moment")),
            "test_activation": (mc, test, {**_attrs("1", "test activation"), "source": sources}),
            "activation": (mc, b, _attrs("1", "step-I activation")),
            "step_h_activation": (mc, test, _attrs("1", "step-H activation")),
            "mtu_force": (mc, force, _attrs("N", "MTU force")),
            "fiber_length": (mc, 0.1 + 0 * force, _attrs("m", "fiber length")),
            "fiber_velocity": (mc, 0 * force, _attrs("m/s", "fiber velocity")),
            "metabolic_power": (mc, metab, _attrs("W", "metabolic power")),
            "total_metabolic_power": ("cycle", metab.sum(0), _attrs("W", "total metabolic power")),
        },
        coords={"muscle": ("muscle", list(MUSCLES)), **_cycle_coords(n)},
        attrs={"stride_time": 1.05},
    )


# ------------------------------------------------------------------------------------- tests


def _line_collections(ax):
    from matplotlib.collections import LineCollection

    if ax.get_label() == "<colorbar>":
        return []
    return [c for c in ax.collections if isinstance(c, LineCollection)]


def _has_window(ax) -> bool:
    for p in ax.patches:
        x0, x1 = p.get_x(), p.get_x() + p.get_width()
        if np.isclose(x0, 35.0) and np.isclose(x1, 65.0):
            return True
    return False


def test_import_has_no_matplotlib_side_effect():
    import subprocess
    import sys

    code = "import sys, exotendon, exotendon.plots, exotendon.report, exotendon.cli; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize(
    "maker, variable",
    [
        (plots.figure_mdc, "mdc"),
        (plots.figure_muscle_moments, "muscle_moment"),
        (plots.figure_muscle_forces, "mtu_force"),
    ],
)
def test_per_muscle_figures_one_line_per_stiffness_coloured_by_stiffness(maker, variable):
    sw = synthetic_sweep()
    fig = maker(sw)
    data_axes = [ax for ax in fig.axes if _line_collections(ax)]
    assert len(data_axes) == 4
    cbar_axes = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert [ax.get_ylabel() for ax in cbar_axes] == ["EET stiffness J (N·m/rad)"]
    assert len(cbar_axes) == 1
    for ax, muscle in zip(data_axes, MUSCLES):
        (lc,) = _line_collections(ax)
        np.testing.assert_array_equal(lc.get_array(), sw["stiffness"].values)
        segs = lc.get_segments()
        assert len(segs) == sw.sizes["stiffness"]
        # the cycle is closed: N + 1 points, last equals first, x ends at 100 %
        seg = segs[-1]
        assert seg.shape == (N_CYCLE + 1, 2)
        assert seg[-1, 0] == pytest.approx(100.0)
        expected = sw[variable].sel(muscle=muscle).isel(stiffness=-1).values
        np.testing.assert_allclose(seg[:-1, 1], expected)
        np.testing.assert_allclose(seg[-1, 1], expected[0])
        assert _has_window(ax)
        assert ax.get_xlabel() == "Gait cycle (%)"
        assert "(" in ax.get_ylabel() and ")" in ax.get_ylabel()  # units


def test_moment_figures_label_flexion_and_extension():
    sw = synthetic_sweep()
    for maker in (plots.figure_assistance_biological, plots.figure_flexor_extensor, plots.figure_muscle_moments):
        fig = maker(sw)
        for ax in (a for a in fig.axes if _line_collections(a)):
            texts = {t.get_text() for t in ax.texts}
            assert {"flexion ↑", "extension ↓"} <= texts
            assert "N·m" in ax.get_ylabel() and "flexion +" in ax.get_ylabel()


def test_figure6_biological_panel_holds_target_minus_assistance():
    sw = synthetic_sweep()
    fig = plots.figure_assistance_biological(sw)
    ax_a, ax_b = [ax for ax in fig.axes if _line_collections(ax)]
    seg_a = _line_collections(ax_a)[0].get_segments()
    seg_b = _line_collections(ax_b)[0].get_segments()
    k = 3
    target = sw["target_hip_moment"].values
    np.testing.assert_allclose(seg_b[k][:-1, 1], target - seg_a[k][:-1, 1])


def test_figure4_and_5_from_timeseries():
    ts = synthetic_timeseries()
    fig4 = plots.figure_hip_moment_metabolic(ts)
    ax_a, ax_b = fig4.axes[:2]
    assert "N·m/kg" in ax_a.get_ylabel()
    assert "W" in ax_b.get_ylabel()
    labels = [ln.get_label() for ln in ax_a.get_lines()]
    assert "model" in labels and any("measured" in lab for lab in labels)
    # energy annotation = rectangle-rule integral of the total power over one stride
    energy = float(ts["total_metabolic_power"].mean()) * 1.05
    assert any(f"{energy:.1f} J" in t.get_text() for t in ax_b.texts)

    fig5 = plots.figure_activations(ts)
    axes = fig5.axes[:4]
    il_labels = [ln.get_label() for ln in axes[0].get_lines()]
    assert any("published timing pattern" in lab and "not measured" in lab for lab in il_labels)
    for ax in axes[1:]:
        labels = [ln.get_label() for ln in ax.get_lines()]
        assert any("measured EMG" in lab for lab in labels)
        assert not any("published" in lab for lab in labels)
    # the metrics' reference (step-H activation) is drawn, with its own data
    for ax, muscle in zip(axes, MUSCLES):
        (line,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("step-H activation")]
        np.testing.assert_array_equal(line.get_ydata()[:-1], ts["step_h_activation"].sel(muscle=muscle).values)


def test_activation_sources_accepts_json_text_and_coordinate():
    ts = synthetic_timeseries()
    src = ts["test_activation"].attrs["source"]
    ts_json = ts.copy()
    ts_json["test_activation"].attrs["source"] = json.dumps(src)
    assert plots.activation_sources(ts_json) == src
    ts_coord = ts.copy()
    ts_coord["test_activation"].attrs.pop("source")
    ts_coord = ts_coord.assign_coords(source=("muscle", [src[m] for m in MUSCLES]))
    assert plots.activation_sources(ts_coord) == src


def test_metabolic_energy_figure_marks_the_optimum():
    sw = synthetic_sweep(stiffness=(0, 50, 100, 150, 200), energy_min_at=3)
    fig = plots.figure_metabolic_energy(sw)
    ax = fig.axes[0]
    stars = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
    assert len(stars) == 1
    assert stars[0].get_xdata()[0] == pytest.approx(150.0)
    assert stars[0].get_ydata()[0] == pytest.approx(float(sw["total_metabolic_energy"].min()))
    assert "150 N·m/rad" in stars[0].get_label()
    # infeasible stiffness (last, by construction) circled
    circles = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert circles and circles[0].get_xdata().tolist() == [200.0]


def test_mechanical_work_figure_panels():
    sw = synthetic_sweep()
    fig = plots.figure_mechanical_work(sw)
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    for word in ("Hip joint", "MTU", "Fiber", "Tendon", "Knee"):
        assert any(word in t for t in titles), word
    assert all(ax.get_xlabel() == "EET stiffness J (N·m/rad)" for ax in fig.axes)


def test_save_figures_writes_one_png_per_figure(synthetic_figures):
    files = synthetic_figures  # plots.save_figures(synthetic_sweep(), synthetic_timeseries(), tmp / "figures")
    assert list(files.paths) == [spec.stem for spec in plots.FIGURES]
    assert len(files.paths) == 10
    for path in files.paths.values():
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_save_figures_without_timeseries_skips_figures_4_and_5(tmp_path, figures_not_drawn):
    files = plots.save_figures(synthetic_sweep(), None, tmp_path)
    assert "fig04_hip_moment_metabolic_power" not in files.paths
    assert "fig06_assistance_biological_moment" in files.paths


def test_single_stiffness_sweep_plots(tmp_path, figures_drawn_small):
    # drawn for real (a one-value colour scale and grid must draw), at 20 dpi: no pixel is read
    files = plots.save_figures(synthetic_sweep(stiffness=(0.0,), energy_min_at=0), None, tmp_path)
    assert len(files.paths) == 8


def _with_fifth_muscle(ds: xr.Dataset, *, knee: bool) -> xr.Dataset:
    """``ds`` with a fifth muscle (a copy of gluteus maximus named ``vastus_lateralis``) and the
    ``crosses_knee`` coordinate of the muscle set (rectus femoris, hamstrings and, if ``knee``, the fifth)."""
    fifth = ds.sel(muscle=["gluteus_maximus"]).assign_coords(muscle=["vastus_lateralis"])
    per_muscle = [name for name in ds.data_vars if "muscle" in ds[name].dims]
    out = xr.concat([ds[per_muscle], fifth[per_muscle]], dim="muscle")
    out = out.merge(ds.drop_vars([*per_muscle, "muscle"]), compat="override")
    out.attrs = dict(ds.attrs)
    crosses = [m in ("rectus_femoris", "hamstrings") or (knee and m == "vastus_lateralis")
               for m in out["muscle"].values]
    return out.assign_coords(crosses_knee=("muscle", crosses))


def test_figures_take_the_muscles_from_the_dataset():
    """A five-muscle sweep and time series: one panel per muscle, the knee-work panel shows the
    muscles whose ``crosses_knee`` is true, the totals name five muscles (nothing drawn to PNG)."""
    sw = _with_fifth_muscle(synthetic_sweep(), knee=True)
    ts = _with_fifth_muscle(synthetic_timeseries(), knee=True)
    for maker in (plots.figure_muscle_moments, plots.figure_muscle_forces, plots.figure_mdc):
        fig = maker(sw)
        titles = [ax.get_title(loc="left") for ax in fig.axes if ax.get_visible() and ax.get_title(loc="left")]
        assert titles[-1] == "(e) Vastus lateralis" and len(titles) == 5
    fig5 = plots.figure_activations(ts)
    assert [ax.get_title(loc="left") for ax in fig5.axes if ax.get_visible()][-1] == "(e) Vastus lateralis"
    fig11 = plots.figure_muscle_powers(sw)
    assert sum(1 for ax in fig11.axes if ax.get_title(loc="left")) == 10
    fig12 = plots.figure_mechanical_work(sw)
    knee = [ax for ax in fig12.axes if "Knee work" in ax.get_title(loc="left")][0]
    assert {ln.get_label() for ln in knee.get_lines()} >= {"Rectus femoris, net", "Hamstrings, net",
                                                          "Vastus lateralis, net"}
    assert "five muscles" in fig12.axes[5].get_title(loc="left")
    fig13 = plots.figure_metabolic_energy(sw)
    assert "total (5 muscles)" in [ln.get_label() for ln in fig13.axes[0].get_lines()]
    # without crosses_knee: the default set's biarticular muscles
    no_coord = _with_fifth_muscle(synthetic_sweep(), knee=True).drop_vars("crosses_knee")
    knee = [ax for ax in plots.figure_mechanical_work(no_coord).axes if "Knee work" in ax.get_title(loc="left")][0]
    assert "Vastus lateralis, net" not in {ln.get_label() for ln in knee.get_lines()}


# --------------------------------------------------------------------------- workers and layout


def test_figures_drawn_by_workers_are_the_pixels_of_a_serial_drawing(synthetic_figures, tmp_path):
    """synthetic_figures is drawn with workers=2 (two processes, where the platform forks);
    figures 7 and 13 drawn here, serially, have the same pixels."""
    from PIL import Image

    sw = synthetic_sweep()
    for spec in plots.FIGURES:
        if spec.stem.startswith(("fig07", "fig13")):
            spec.make(sw).savefig(tmp_path / f"{spec.stem}.png", dpi=110)
            serial = np.asarray(Image.open(tmp_path / f"{spec.stem}.png"))
            parallel = np.asarray(Image.open(synthetic_figures.paths[spec.stem]))
            assert serial.shape == parallel.shape and np.array_equal(serial, parallel), spec.stem


def test_draw_all_runs_every_job_once_and_a_failing_job_raises_here(tmp_path):
    from exotendon.plots._workers import draw_all

    def job(k):
        def run():
            with open(tmp_path / f"{k}.txt", "a") as fh:
                fh.write("x")
        return run

    draw_all([job(k) for k in range(6)], workers=2)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{k}.txt" for k in range(6)]
    assert all((tmp_path / f"{k}.txt").read_text() == "x" for k in range(6))  # each job once

    def failing():
        raise ValueError("figure 3 cannot be drawn")

    with pytest.raises(ValueError, match="figure 3 cannot be drawn"):  # in a worker or here: raised here
        draw_all([job(10), failing, job(11), job(12)], workers=2)
    assert {"10.txt", "11.txt", "12.txt"} <= {p.name for p in tmp_path.iterdir()}


def test_fixed_margins_keep_every_label_inside_the_figure_and_panels_apart():
    """The fixed layout (no constrained layout), on the figures of each kind of grid (2 × 2 panels,
    2 × 4 with a colorbar, 2 × 3 with legends, one panel with a right-hand axis): no axis label,
    tick label or title falls outside the figure, and no two panels' labels overlap.

    The layout is that of a drawing (``draw_without_rendering``: the same pass, ticks, tick labels
    and their positions, without rasterizing the pixels, which no box depends on: ~0.45 of
    1.2 CPU-s; the boxes are the same, to the last bit, as after ``fig.draw(renderer)``)."""
    sw, ts = synthetic_sweep(), synthetic_timeseries()
    for spec in plots.FIGURES:
        if not spec.stem.startswith(("fig05", "fig11", "fig12", "fig13")):
            continue
        fig = spec.make(ts if spec.needs == "timeseries" else sw)
        assert fig.get_layout_engine() is None
        renderer = fig.canvas.get_renderer()
        fig.draw_without_rendering()
        boxes = [ax.get_tightbbox(renderer) for ax in fig.axes if ax.get_visible()]
        for box in boxes:
            assert box.x0 >= -1 and box.y0 >= -1 and box.x1 <= fig.bbox.width + 1 and box.y1 <= fig.bbox.height + 1, (
                spec.stem, box)
        for i, a in enumerate(boxes):
            for b in boxes[i + 1:]:
                overlap_w = min(a.x1, b.x1) - max(a.x0, b.x0)
                overlap_h = min(a.y1, b.y1) - max(a.y0, b.y0)
                assert min(overlap_w, overlap_h) <= 1.0, (spec.stem, a, b)


# --------------------------------------------------------------------------- the figure process of a run

needs_fork = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the figure process is forked (Linux only)")


@pytest.fixture
def no_warm_up(monkeypatch):
    """The figure processes started in the test skip their warm-up (``plots._prepare_drawing``:
    a small figure drawn to memory before any data, ~0.05 CPU-s a process here, where matplotlib
    is already imported), for tests about what the process draws, raises and how it stops, not
    about its warm-up (whose errors the process ignores anyway). The test of the whole sequence,
    warm-up included, is the first one below."""
    monkeypatch.setattr(plots, "_prepare_drawing", lambda: None)


@needs_fork
def test_figure_process_started_before_the_data_draws_the_pixels_of_a_serial_drawing(synthetic_figures, tmp_path,
                                                                                     monkeypatch):
    """A FigureWorkers process, started before the Datasets exist, draws figures 4-5 when given
    the time series and the others when given the sweep; the PNGs have the pixels of
    save_figures without it (synthetic_figures) and this process draws none of them."""
    from PIL import Image

    sw, ts = synthetic_sweep(), synthetic_timeseries()
    with plots.FigureWorkers(start=True) as pool:
        assert pool.running and pool.pid is not None
        pool.start(None, ts, tmp_path / "figures")
        drawn_here = []
        monkeypatch.setattr(plots, "_draw", lambda *args: drawn_here.append(args))  # here only: forked before
        files = plots.save_figures(sw, ts, tmp_path / "figures", pool=pool)
    assert not pool.running and drawn_here == []
    assert list(files.paths) == list(synthetic_figures.paths)
    for stem, path in files.paths.items():
        serial = np.asarray(Image.open(synthetic_figures.paths[stem]))
        assert np.array_equal(np.asarray(Image.open(path)), serial), stem


@needs_fork
def test_figures_the_process_did_not_write_are_drawn_here_and_their_error_raised_here(tmp_path, monkeypatch,
                                                                                      figures_not_drawn, no_warm_up):
    from exotendon.plots import _workers

    monkeypatch.setattr(_workers, "default_workers", lambda n_jobs: 1)  # no more forks: figures_not_drawn sees all
    sw = synthetic_sweep()
    with plots.FigureWorkers(start=True) as pool:  # an error in the figure process: drawn again here
        with pytest.raises(KeyError, match="mdc"):
            plots.save_figures(sw.drop_vars("mdc"), None, tmp_path / "a", pool=pool)
        assert pool.running  # the next batch is still the process's
        files = plots.save_figures(sw, None, tmp_path / "b", pool=pool)
        assert not [p for p in figures_not_drawn if p.parent == tmp_path / "b"]  # all by the process
    assert all(path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for path in files.paths.values())
    import os
    import signal

    with plots.FigureWorkers(start=True) as pool:  # the process is gone: everything drawn here
        os.kill(pool.pid, signal.SIGKILL)
        files = plots.save_figures(sw, None, tmp_path / "c", pool=pool)
    assert sorted(figures_not_drawn[-len(files.paths):]) == sorted(files.paths.values())
    with plots.FigureWorkers(start=False) as pool:  # none started: drawn here
        assert not pool.running and pool.pid is None
        plots.save_figures(sw, None, tmp_path / "d", pool=pool)
    assert len({p for p in figures_not_drawn if p.parent == tmp_path / "d"}) == 8


@needs_fork
def test_warnings_of_the_figure_process_are_raised_here(tmp_path, monkeypatch, figures_not_drawn, no_warm_up):
    import warnings

    def warning_figure(ds):
        warnings.warn("the optimum is at the end of the grid", UserWarning)
        return plots.figure_metabolic_energy(ds)

    monkeypatch.setattr(plots, "FIGURES", (plots.FigureSpec("fig99_test", "-", "caption", "sweep", warning_figure),))
    with plots.FigureWorkers(start=True) as pool, pytest.warns(UserWarning, match="at the end of the grid"):
        files = plots.save_figures(synthetic_sweep(), None, tmp_path, pool=pool)
    assert list(files.paths) == ["fig99_test"] and figures_not_drawn == []  # drawn by the process


@needs_fork
def test_leaving_stops_a_figure_process_that_is_still_drawing(tmp_path, monkeypatch, no_warm_up):
    """An interrupted run does not wait for its figures: leaving the context while a batch is
    being drawn (by the figure process and a worker it forked) ends both at once and reaps them."""
    import os
    import time

    from exotendon.plots import _workers

    def slow_figure(ds):
        (tmp_path / f"{os.getpid()}.pid").write_text("")
        time.sleep(60.0)

    slow = plots.FigureSpec("fig98_slow", "-", "caption", "sweep", slow_figure)
    monkeypatch.setattr(plots, "FIGURES", (slow, plots.FigureSpec("fig99_slow", "-", "caption", "sweep", slow_figure)))
    monkeypatch.setattr(_workers, "default_workers", lambda n_jobs: 2)
    t0 = time.perf_counter()
    with plots.FigureWorkers(start=True) as pool:
        server = pool.pid
        pool.start(synthetic_sweep(), None, tmp_path / "figures")
        while len(list(tmp_path.glob("*.pid"))) < 2 and time.perf_counter() - t0 < 30.0:
            time.sleep(0.05)
        drawing = sorted(int(p.stem) for p in tmp_path.glob("*.pid"))
    assert time.perf_counter() - t0 < 40.0
    assert len(drawing) == 2 and server in drawing  # the process and its worker were drawing
    with pytest.raises(ChildProcessError):  # reaped: no such child any more
        os.waitpid(server, os.WNOHANG)
    for pid in drawing:
        with pytest.raises(ProcessLookupError):  # the worker too is gone (reaped by the process)
            os.kill(pid, 0)


def test_a_figure_process_that_cannot_be_forked_leaves_the_drawing_here(tmp_path, monkeypatch, figures_not_drawn):
    """fork fails (no process left, EAGAIN): no figure process, the garbage collector is not left
    frozen, and save_figures draws everything here."""
    import gc
    import os

    from exotendon.plots import _workers

    def no_fork():
        raise OSError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(_workers, "default_workers", lambda n_jobs: 1)
    monkeypatch.setattr(os, "fork", no_fork)
    frozen = gc.get_freeze_count()
    with plots.FigureWorkers(start=True) as pool:
        assert not pool.running and gc.get_freeze_count() == frozen
        files = plots.save_figures(synthetic_sweep(), None, tmp_path, pool=pool)
    assert sorted(figures_not_drawn) == sorted(files.paths.values())
