"""Unit tests of exotendon.gait: the Gait value, the readers and their error messages.

Malformed inputs are written into ``tmp_path``; every bad input must raise GaitDataError with a
message naming the file and the column / row.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import xarray as xr

from exotendon.activation import ILIOPSOAS_OFFSET, ILIOPSOAS_ONSET, iliopsoas_timing_pattern
from exotendon.errors import GaitDataError
from exotendon.gait import Gait, load_gait
from exotendon.readers import DataSettings, OpenSimFiles, ReaderOptions, read_gait
from exotendon.names import MUSCLES
from exotendon.numerics import cycle_grid

TWO_PI = 2.0 * np.pi


# --------------------------------------------------------------------------------------
# synthetic cycles
# --------------------------------------------------------------------------------------


def hip_fn(phase):
    """A smooth walking-like hip angle [rad]: +0.45 at heel strike, ±0.4 swing."""
    return 0.05 + 0.4 * np.cos(TWO_PI * phase)


def knee_fn(phase):
    """Knee flexion [rad], positive, peak ≈ 1.2 rad."""
    return 0.6 - 0.5 * np.cos(TWO_PI * phase) + 0.1 * np.sin(2 * TWO_PI * phase)


def hip_moment_fn(phase):
    return -0.5 * np.cos(TWO_PI * phase) + 0.2 * np.sin(2 * TWO_PI * phase)


def knee_moment_fn(phase):
    return 0.3 * np.sin(TWO_PI * phase)


def emg_fn(phase):
    return 0.5 * (1 - np.cos(TWO_PI * phase))


def synthetic(n=100, stride=1.1, **kw):
    p = cycle_grid(n)
    args = dict(
        knee_moment=knee_moment_fn(p),
        emg={"rectus_femoris": emg_fn(p)},
        emg_source={"rectus_femoris": "measured: synthetic"},
        mass=70.0,
        height=1.7,
        provenance="synthetic test cycle",
    )
    args.update(kw)
    return Gait(p, stride, hip_fn(p), knee_fn(p), hip_moment_fn(p), **args)


def write_csv(path, rows, header, meta=("# stride_time: 1.1 s", "# mass: 70 kg")):
    lines = list(meta) + [",".join(header)] + [",".join(f"{v:.10g}" for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def csv_rows(n=100, deg=True, time=False, stride=1.1):
    p = cycle_grid(n)
    scale = 180 / np.pi if deg else 1.0
    first = p * stride if time else 100 * p
    return np.stack(
        [first, scale * hip_fn(p), scale * knee_fn(p), hip_moment_fn(p), knee_moment_fn(p), emg_fn(p)], axis=1
    )


HEADER = ["percent_gc [%]", "hip_angle [deg]", "knee_angle [deg]", "hip_moment [N*m/kg]",
          "knee_moment [N*m/kg]", "emg_rectus_femoris [1]"]


def write_sto(path, columns, in_degrees="no", title="Coordinates"):
    names = list(columns)
    data = np.stack([columns[n] for n in names], axis=1)
    head = [title, "version=1", f"nRows={data.shape[0]}", f"nColumns={len(names)}"]
    if in_degrees is not None:
        head.append(f"inDegrees={in_degrees}")
    lines = head + ["endheader", "\t".join(names)] + ["\t".join(f"{v:.12g}" for v in r) for r in data]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


T0, T1 = 0.3, 1.4  # heel strikes of the synthetic OpenSim trial


def opensim_trial(tmp_path, *, knee_sign=+1, in_degrees=False, path_names=True, dt=0.001):
    """Coordinates, moments and EMG files over 0–1.8 s; the cycle is [T0, T1)."""
    t = np.arange(0.0, 1.8 + dt / 2, dt)
    ph = (t - T0) / (T1 - T0)
    scale = 180 / np.pi if in_degrees else 1.0
    hip, knee = scale * hip_fn(ph), knee_sign * scale * knee_fn(ph)
    if path_names:
        coords = {"time": t, "/jointset/hip_r/hip_flexion_r/value": hip,
                  "/jointset/walker_knee_r/knee_angle_r/value": knee,
                  "/jointset/hip_l/hip_flexion_l/value": 0 * t + 0.1}
    else:
        coords = {"time": t, "hip_flexion_r": hip, "knee_angle_r": knee, "hip_flexion_l": 0 * t + 0.1}
    mass = 80.0
    moments = {"time": t, "hip_flexion_r_moment": mass * hip_moment_fn(ph),
               "knee_angle_r_moment": knee_sign * mass * knee_moment_fn(ph)}
    te = np.arange(0.0, 1.8, 0.0005)
    phe = (te - T0) / (T1 - T0)
    emg = {"time": te, "rectus_femoris": 0.3 * emg_fn(phe) - 0.01, "gluteus_maximus": 0.2 + 0.1 * np.cos(TWO_PI * phe)}
    return dict(
        coordinates=write_sto(tmp_path / "coords.sto", coords, "yes" if in_degrees else "no"),
        moments=write_sto(tmp_path / "id.sto", moments, None, "Inverse Dynamics"),
        emg=write_sto(tmp_path / "emg.sto", emg, "no", "Electromyography"),
    ), mass


# --------------------------------------------------------------------------------------
# Gait value
# --------------------------------------------------------------------------------------


def test_gait_arrays_are_read_only_and_frozen():
    g = synthetic()
    with pytest.raises(ValueError):
        g.hip_angle[0] = 1.0
    with pytest.raises(ValueError):
        g.emg["rectus_femoris"][0] = 0.5
    with pytest.raises(TypeError):
        g.emg["hamstrings"] = g.hip_angle  # mapping proxy
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.stride_time = 2.0


def test_gait_does_not_alias_caller_arrays():
    p = cycle_grid(40)
    hip = hip_fn(p)
    g = Gait(p, 1.0, hip, knee_fn(p), hip_moment_fn(p))
    hip[0] = 99.0
    assert g.hip_angle[0] == pytest.approx(hip_fn(0.0))


def test_time_and_velocity_are_periodic_derivatives():
    g = synthetic(n=100, stride=1.1)
    p = g.phase
    np.testing.assert_allclose(g.time, p * 1.1)
    # analytic d/dt of hip_fn, knee_fn with phase = t / T
    dhip = -0.4 * TWO_PI * np.sin(TWO_PI * p) / 1.1
    dknee = (0.5 * TWO_PI * np.sin(TWO_PI * p) + 0.1 * 2 * TWO_PI * np.cos(2 * TWO_PI * p)) / 1.1
    # 4th-order periodic differences: relative error ~ (2πk/N)^4 / 30 ≈ 1e-5 for k = 2, N = 100
    np.testing.assert_allclose(g.hip_velocity, dhip, atol=1e-5 * np.abs(dhip).max())
    np.testing.assert_allclose(g.knee_velocity, dknee, atol=5e-5 * np.abs(dknee).max())


def test_resample_matches_analytic_and_round_trips():
    g = synthetic(n=60)
    h = g.resample(150)
    p = h.phase
    assert h.n_samples == 150 and h.stride_time == g.stride_time
    # periodic cubic spline error ~ h^4 f''''/384: < 1e-5 rad for these smooth curves at N = 60
    np.testing.assert_allclose(h.hip_angle, hip_fn(p), atol=1e-5)
    np.testing.assert_allclose(h.knee_moment, knee_moment_fn(p), atol=1e-5)
    np.testing.assert_allclose(h.emg["rectus_femoris"], emg_fn(p), atol=1e-5)
    back = h.resample(60)
    np.testing.assert_allclose(back.hip_angle, g.hip_angle, atol=1e-6)
    assert "resampled from 60 to 150" in h.provenance
    assert g.resample(60) is g


def test_resample_of_default_keeps_emg_in_unit_interval():
    g = load_gait().resample(173)
    for m, env in g.emg.items():
        assert env.min() >= 0.0 and env.max() <= 1.0, m
    # cycle-mean of a periodic signal is preserved by interpolation to within the spline error
    assert g.hip_angle.mean() == pytest.approx(load_gait().hip_angle.mean(), abs=2e-4)


def test_to_dataset_schema():
    g = synthetic(n=50)
    ds = g.to_dataset()
    assert isinstance(ds, xr.Dataset)
    assert ds.sizes["cycle"] == 50
    np.testing.assert_allclose(ds["cycle"].values, 100 * cycle_grid(50))
    np.testing.assert_allclose(ds["time"].values, g.time)
    assert ds["time"].attrs["units"] == "s" and ds["cycle"].attrs["units"] == "%"
    for name, unit in [("hip_angle", "rad"), ("knee_angle", "rad"), ("hip_velocity", "rad/s"),
                       ("hip_moment", "N·m/kg"), ("knee_moment", "N·m/kg"), ("emg", "1")]:
        assert ds[name].attrs["units"] == unit
        assert ds[name].attrs["long_name"]
    assert list(ds["muscle"].values) == ["rectus_femoris"]
    assert ds["emg_source"].values[0] == "measured: synthetic"
    assert ds.attrs["stride_time"] == g.stride_time and ds.attrs["mass"] == 70.0


def test_summary_and_repr_name_peaks_and_sources():
    g = load_gait()
    text = g.summary()
    assert repr(g) == text
    assert "stride time 1.05 s" in text and "mass 62 kg" in text
    assert "-17.5 deg at 54 %" in text  # hip minimum
    assert "+0.471 N·m/kg at 58 %" in text  # hip flexion-moment peak
    assert "iliopsoas" in text and "not measured" in text


@pytest.mark.parametrize(
    "change, fragment",
    [
        (dict(hip_angle=np.zeros(99)), "hip_angle has shape (99,)"),
        (dict(knee_angle=np.full(100, np.nan)), "knee_angle[0] = nan"),
        (dict(hip_moment=np.r_[np.zeros(99), np.inf]), "hip_moment[99] = inf"),
        (dict(hip_angle=np.rad2deg(hip_fn(cycle_grid(100)))), "expected radians"),
        (dict(stride_time=0.0), "stride_time = 0.0 s"),
        (dict(stride_time=float("nan")), "stride_time = nan"),
        (dict(mass=-3.0), "mass = -3.0 kg"),
        (dict(emg={"rectus_femoris": np.full(100, 1.5)}), "expected values in [0, 1]"),
        (dict(emg={"vastus": np.zeros(100)}, emg_source={"vastus": "x"}), "key 'vastus'"),
        (dict(emg_source={}), "no entry for 'rectus_femoris'"),
        (dict(emg_source={"rectus_femoris": "m", "hamstrings": "m"}), "'hamstrings' but Gait.emg does not"),
        (dict(phase=np.linspace(0, 1, 100)), "expected the periodic grid"),
    ],
)
def test_gait_rejects_bad_values(change, fragment):
    base = dict(phase=cycle_grid(100), stride_time=1.1, hip_angle=hip_fn(cycle_grid(100)),
                knee_angle=knee_fn(cycle_grid(100)), hip_moment=hip_moment_fn(cycle_grid(100)),
                emg={"rectus_femoris": emg_fn(cycle_grid(100))}, emg_source={"rectus_femoris": "measured: x"})
    base.update(change)
    with pytest.raises(GaitDataError) as err:
        Gait(**base)
    assert fragment in str(err.value)
    assert "\n" not in str(err.value)


def test_gait_needs_twenty_samples():
    p = cycle_grid(19)
    with pytest.raises(GaitDataError, match="at least 20 samples"):
        Gait(p, 1.0, hip_fn(p), knee_fn(p), hip_moment_fn(p))


def test_equality():
    assert synthetic() == synthetic()
    assert synthetic() != synthetic(stride=1.2)


# --------------------------------------------------------------------------------------
# default cycle
# --------------------------------------------------------------------------------------


def test_default_gait_contents():
    g = load_gait()
    assert g.n_samples == 100 and g.stride_time == 1.05 and g.mass == 62.0 and g.height is None
    assert tuple(g.emg) == MUSCLES  # all four, in MUSCLES order
    assert g.emg_source["iliopsoas"].startswith("published timing pattern")
    assert g.emg_source["iliopsoas"].endswith("not measured")
    for m in ("rectus_femoris", "gluteus_maximus", "hamstrings"):
        assert g.emg_source[m].startswith("measured:")
        assert g.emg[m].max() == pytest.approx(1.0, abs=1e-8)  # scaled to peak 1
    np.testing.assert_allclose(g.emg["iliopsoas"], iliopsoas_timing_pattern(g.phase), atol=1e-8)
    # SPEC §1 signs: knee flexed throughout walking, hip flexed at heel strike
    assert g.knee_angle.min() > 0 and g.hip_angle[0] > 0


def test_default_csv_header_credits_sources_and_licences():
    from importlib.resources import files

    text = files("exotendon").joinpath("data/default_gait.csv").read_text(encoding="utf-8")
    header = [ln for ln in text.splitlines() if ln.startswith("#")]
    joined = "\n".join(header)
    assert "Copyright (c) 2019 antoinefalisse" in joined
    assert "Permission is hereby granted, free of charge" in joined
    assert "Apache License" in joined and "Rajagopal" in joined
    assert "iliopsoas_pattern [1]: NOT MEASURED" in joined
    cols = next(ln for ln in text.splitlines() if not ln.startswith("#"))
    assert cols.startswith("percent_gc [%],hip_angle [deg],knee_angle [deg],hip_moment [N*m/kg]")
    assert "iliopsoas_pattern [1]" in cols and "emg_iliopsoas" not in cols


def test_iliopsoas_pattern_shape():
    p = np.arange(2000) / 2000  # holds 0.5, 0.625 and 0.75 exactly
    a = iliopsoas_timing_pattern(p)
    assert a.min() == 0.0 and a.max() == pytest.approx(1.0, abs=1e-6)
    off = (p < ILIOPSOAS_ONSET) | (p >= ILIOPSOAS_OFFSET)
    assert np.all(a[off] == 0.0) and np.all(a[~off][1:] > 0)
    assert p[np.argmax(a)] == pytest.approx(0.625, abs=1e-3)
    # continuous with zero slope at the ends: the largest step is that of the steepest point
    assert np.abs(np.diff(a)).max() < np.pi / (ILIOPSOAS_OFFSET - ILIOPSOAS_ONSET) / 2000 * 1.01
    np.testing.assert_allclose(iliopsoas_timing_pattern(p + 1.0), a, atol=1e-12)  # periodic
    with pytest.raises(GaitDataError):
        iliopsoas_timing_pattern(p, onset=0.7, offset=0.6)


# --------------------------------------------------------------------------------------
# CSV reader
# --------------------------------------------------------------------------------------


def test_csv_round_trip(tmp_path):
    g = synthetic(n=80, stride=1.23, emg={"iliopsoas": iliopsoas_timing_pattern(cycle_grid(80)),
                                          "hamstrings": emg_fn(cycle_grid(80))},
                  emg_source={"iliopsoas": "published timing pattern: test, not measured",
                              "hamstrings": "measured: test"})
    path = g.to_csv(tmp_path / "g.csv", notes=["a note: with a colon", "", "Second line"])
    back = read_gait(path, n_samples=80)
    assert back.stride_time == 1.23 and back.mass == 70.0 and back.height == 1.7
    assert back.provenance == g.provenance
    assert dict(back.emg_source) == dict(g.emg_source)
    np.testing.assert_allclose(back.hip_angle, g.hip_angle, atol=1e-9)
    np.testing.assert_allclose(back.knee_moment, g.knee_moment, atol=1e-8)
    np.testing.assert_allclose(back.emg["iliopsoas"], g.emg["iliopsoas"], atol=1e-8)
    assert "iliopsoas_pattern [1]" in path.read_text()


def test_csv_default_file_reproduces_falisse_grid(tmp_path):
    g = load_gait()
    again = read_gait(g.to_csv(tmp_path / "d.csv"))
    assert again == g or np.allclose(again.hip_angle, g.hip_angle, atol=1e-12)


def test_csv_time_column_and_radians(tmp_path):
    rows = csv_rows(n=50, deg=False, time=True, stride=1.1)
    header = ["time [s]", "hip_angle [rad]", "knee_angle [rad]", "hip_moment [N*m/kg]",
              "knee_moment [N*m/kg]", "emg_rectus_femoris [1]"]
    path = write_csv(tmp_path / "t.csv", rows, header, meta=())  # stride time inferred: 50 · dt
    g = read_gait(path, n_samples=100)
    assert g.stride_time == pytest.approx(1.1, rel=1e-12)
    np.testing.assert_allclose(g.hip_angle, hip_fn(g.phase), atol=2e-5)
    np.testing.assert_allclose(g.emg["rectus_femoris"], emg_fn(g.phase), atol=2e-5)


def test_csv_closing_heel_strike_row_is_dropped(tmp_path):
    p = np.linspace(0, 1, 101)  # 0 … 100 %, last row = next heel strike
    rows = np.stack([100 * p, np.rad2deg(hip_fn(p)), np.rad2deg(knee_fn(p)), hip_moment_fn(p)], axis=1)
    path = write_csv(tmp_path / "c.csv", rows, HEADER[:4])
    g = read_gait(path)
    assert g.n_samples == 100
    np.testing.assert_allclose(g.hip_angle, hip_fn(cycle_grid(100)), atol=1e-8)
    assert g.knee_moment is None and not g.emg


def test_csv_moments_in_newton_metres_need_mass(tmp_path):
    rows = csv_rows()
    rows[:, 3] *= 70.0
    header = HEADER.copy()
    header[3] = "hip_moment [N*m]"
    path = write_csv(tmp_path / "m.csv", rows, header, meta=("# stride_time: 1.1",))
    with pytest.raises(GaitDataError, match=r"m\.csv: column 'hip_moment' is in \[N\*m\] but no mass"):
        read_gait(path)
    g = read_gait(path, mass=70.0)
    np.testing.assert_allclose(g.hip_moment, hip_moment_fn(g.phase), atol=1e-9)


def test_csv_knee_sign_and_emg_map(tmp_path):
    rows = csv_rows()
    rows[:, 2] *= -1
    rows[:, 4] *= -1
    header = HEADER.copy()
    header[5] = "rf_env [1]"
    path = write_csv(tmp_path / "k.csv", rows, header)
    g = read_gait(path, knee_sign=-1, emg_map={"rectus_femoris": "rf_env"})
    np.testing.assert_allclose(g.knee_angle, knee_fn(g.phase), atol=1e-9)
    np.testing.assert_allclose(g.knee_moment, knee_moment_fn(g.phase), atol=1e-9)
    assert "rf_env" in g.emg_source["rectus_femoris"]


def _bad_csv(tmp_path, edit, header=HEADER, meta=("# stride_time: 1.1 s", "# mass: 70 kg"), n=100):
    rows = csv_rows(n=n)
    header = list(header)
    rows, header = edit(rows, header) or (rows, header)
    return write_csv(tmp_path / "bad.csv", rows, header, meta=meta)


def _set(r, h, i, j, v):
    r[i, j] = v
    return r, h


@pytest.mark.parametrize(
    "edit, pattern",
    [
        (lambda r, h: (np.delete(r, 3, axis=1), h[:3] + h[4:]), r"column 'hip_moment' \(moment\) not found"),
        (lambda r, h: _set(r, h, 7, 1, np.nan), r"column 'hip_angle' data row 8 is nan"),
        (lambda r, h: _set(r, h, 3, 4, np.inf), r"column 'knee_moment' data row 4 is inf"),
        (lambda r, h: _set(r, h, 10, 0, 5.0), r"column 'percent_gc' data row 11 is 5 after 9"),
        (lambda r, h: (r, [h[0], "hip_angle [rad]", "knee_angle [rad]", *h[3:]]), r"'hip_angle' is labelled radians .* look like degrees"),
        (lambda r, h: (np.c_[r[:, 0], np.deg2rad(r[:, 1:3]), r[:, 3:]], h), r"'hip_angle' is labelled degrees .* look like radians"),
        (lambda r, h: (r, [h[0], "hip_angle [grad]", *h[2:]]), r"'hip_angle' has unit \[grad\]"),
        (lambda r, h: (r, ["phase [1]", *h[1:]]), r"no 'percent_gc \[%\]' or 'time \[s\]' column"),
        (lambda r, h: (r, [*h[:5], "emg_vastus [1]"]), r"'emg_vastus' names no known muscle"),
        (lambda r, h: _set(r, h, 0, 5, 1.7), r"'emg_rectus_femoris' spans .* expected a normalized envelope"),
        (lambda r, h: (r, [h[0], "hip angle [deg]", *h[2:]]), r"header cell 2"),
        (lambda r, h: (r, [h[0], h[1], "hip_angle [deg]", *h[3:]]), r"'hip_angle' appears twice"),
    ],
)
def test_csv_bad_input(tmp_path, edit, pattern):
    path = _bad_csv(tmp_path, edit)
    with pytest.raises(GaitDataError, match=pattern) as err:
        read_gait(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_csv_too_few_samples(tmp_path):
    path = _bad_csv(tmp_path, lambda r, h: None, n=19)
    with pytest.raises(GaitDataError, match=r"bad\.csv: 19 samples in the cycle; expected at least 20"):
        read_gait(path)


def test_csv_rows_must_cover_the_cycle(tmp_path):
    rows = csv_rows(n=100)[:60]  # 0–59 %: the spline would invent 40 % of the cycle
    path = write_csv(tmp_path / "half.csv", rows, HEADER)
    with pytest.raises(GaitDataError, match=r"half\.csv: no samples between 59 % and 0 % of the cycle"):
        read_gait(path)


def test_csv_missing_stride_time(tmp_path):
    path = _bad_csv(tmp_path, lambda r, h: None, meta=())
    with pytest.raises(GaitDataError, match="no stride time"):
        read_gait(path)
    assert read_gait(path, DataSettings(reader=ReaderOptions(stride_time=1.3))).stride_time == 1.3


def test_csv_bad_number_and_field_count(tmp_path):
    path = _bad_csv(tmp_path, lambda r, h: None)
    lines = path.read_text().splitlines()
    lines[5] = lines[5].replace(",", ";", 1)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(GaitDataError, match=r"bad\.csv: line 6 has 5 fields; expected 6"):
        read_gait(path)
    lines[5] = "1,abc,2,3,4,0.5"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(GaitDataError, match=r"line 6 holds a non-number"):
        read_gait(path)


def test_missing_file_and_unknown_kind(tmp_path):
    with pytest.raises(GaitDataError, match=r"nope\.csv: gait file not found"):
        read_gait(tmp_path / "nope.csv")
    with pytest.raises(GaitDataError, match=r"nope\.csv: gait CSV file not found"):
        read_gait(tmp_path / "nope.csv", kind="csv")
    other = tmp_path / "gait.xlsx"
    other.write_text("x")
    with pytest.raises(GaitDataError, match=r"gait\.xlsx: unknown gait file kind \(suffix '\.xlsx'\)"):
        read_gait(other)
    with pytest.raises(GaitDataError, match=r"kind = 'c3d'"):
        read_gait(other, kind="c3d")
    with pytest.raises(GaitDataError, match=r"ExperimentalData\.mat: falisse2019 ExperimentalData\.mat not found"):
        read_gait(tmp_path / "ExperimentalData.mat", kind="falisse2019")


def test_bad_falisse_file(tmp_path):
    import scipy.io

    path = tmp_path / "x.mat"
    scipy.io.savemat(path, {"Other": np.zeros(3)})
    with pytest.raises(GaitDataError, match=r"x\.mat: no variable 'ExperimentalData'"):
        read_gait(path)
    (tmp_path / "y.mat").write_text("not a mat file")
    with pytest.raises(GaitDataError, match=r"y\.mat: not a readable MATLAB 5 file"):
        read_gait(tmp_path / "y.mat")


# --------------------------------------------------------------------------------------
# OpenSim reader
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("knee_sign", [+1, -1])
@pytest.mark.parametrize("in_degrees", [False, True])
def test_opensim_window_units_and_knee_sign(tmp_path, knee_sign, in_degrees):
    files, mass = opensim_trial(tmp_path, knee_sign=knee_sign, in_degrees=in_degrees, path_names=in_degrees)
    g = read_gait(files, window=(T0, T1), mass=mass, n_samples=100)  # knee sign detected
    p = g.phase
    assert g.stride_time == pytest.approx(T1 - T0)
    np.testing.assert_allclose(g.hip_angle, hip_fn(p), atol=1e-8)
    np.testing.assert_allclose(g.knee_angle, knee_fn(p), atol=1e-8)
    np.testing.assert_allclose(g.hip_moment, hip_moment_fn(p), atol=1e-8)
    np.testing.assert_allclose(g.knee_moment, knee_moment_fn(p), atol=1e-8)
    assert f"knee sign {knee_sign:+d}" in g.provenance
    # EMG: clipped at 0 and scaled to peak 1 within the cycle (shape kept where positive)
    rf = np.clip(0.3 * emg_fn(p) - 0.01, 0, None)
    np.testing.assert_allclose(g.emg["rectus_femoris"], rf / rf.max(), atol=1e-7)
    gm = 0.2 + 0.1 * np.cos(TWO_PI * p)
    np.testing.assert_allclose(g.emg["gluteus_maximus"], gm / gm.max(), atol=1e-7)
    assert g.emg_source["gluteus_maximus"].startswith("measured: emg.sto gluteus_maximus")
    # explicit sign agrees with detection; the opposite flips the knee
    g2 = read_gait(OpenSimFiles(**files), kind="opensim", window=(T0, T1), mass=mass, knee_sign=-knee_sign)
    np.testing.assert_allclose(g2.knee_angle, -knee_fn(p), atol=1e-8)


def test_opensim_single_file_and_side(tmp_path):
    t = np.arange(0.0, 1.2001, 0.002)
    ph = t / 1.2
    path = write_sto(tmp_path / "both.mot", {"time": t, "hip_flexion_l": hip_fn(ph), "knee_angle_l": knee_fn(ph),
                                              "hip_flexion_l_moment": 60 * hip_moment_fn(ph)})
    g = read_gait(path, mass=60.0, side="l", n_samples=64)  # whole file = one cycle
    assert g.stride_time == pytest.approx(1.2) and g.knee_moment is None
    np.testing.assert_allclose(g.hip_moment, hip_moment_fn(g.phase), atol=1e-8)
    with pytest.raises(GaitDataError, match=r"both\.mot: column 'hip_flexion_r' \(coordinate\) not found"):
        read_gait(path, mass=60.0)


def test_opensim_bad_input(tmp_path):
    files, mass = opensim_trial(tmp_path)
    with pytest.raises(GaitDataError, match=r"id\.sto: moments are in N·m; expected mass="):
        read_gait(files, window=(T0, T1))
    with pytest.raises(GaitDataError, match=r"coords\.sto: window 0\.3–2\.5 s lies outside the data 0–1\.8 s"):
        read_gait(files, window=(T0, 2.5), mass=mass)
    with pytest.raises(GaitDataError, match=r"window = \(1\.0, 0\.5\); expected finite start < end"):
        read_gait(files, window=(1.0, 0.5), mass=mass)
    with pytest.raises(GaitDataError, match=r"coords\.sto: cycle window 0\.3–0\.315 s holds 15 samples; expected at least 20"):
        read_gait(files, window=(T0, T0 + 0.015), mass=mass, n_samples=20)
    with pytest.raises(GaitDataError, match=r"stride_time=1\.0 s disagrees with the window length 1\.1"):
        read_gait(files, DataSettings(reader=ReaderOptions(stride_time=1.0)), window=(T0, T1), mass=mass)
    with pytest.raises(GaitDataError, match=r"key 'grf'"):
        read_gait({"coordinates": files["coordinates"], "grf": files["moments"]}, mass=mass)
    with pytest.raises(GaitDataError, match=r"emg\.sto: column 'iliacus' \(EMG of iliopsoas\) not found"):
        read_gait(files, window=(T0, T1), mass=mass, emg_map={"iliopsoas": "iliacus"})
    missing = dict(files, moments=tmp_path / "absent.sto")
    with pytest.raises(GaitDataError, match=r"absent\.sto: OpenSim moments file not found"):
        read_gait(missing, window=(T0, T1), mass=mass)


def _rewrite(path, fn):
    lines = path.read_text().splitlines()
    path.write_text("\n".join(fn(lines)) + "\n")


def test_opensim_bad_rows_and_headers(tmp_path):
    files, mass = opensim_trial(tmp_path)
    coords = files["coordinates"]
    first = coords.read_text().splitlines().index("endheader") + 2  # index of the first data line
    original = coords.read_text()

    _rewrite(coords, lambda ls: ls[:first + 9] + [ls[first + 9].replace(ls[first + 9].split("\t")[1], "nan", 1)] + ls[first + 10:])
    with pytest.raises(GaitDataError, match=r"coords\.sto: column 'hip_flexion_r' data row 10 is nan"):
        read_gait(files, window=(T0, T1), mass=mass)

    coords.write_text(original)
    _rewrite(coords, lambda ls: ls[:first + 5] + [ls[first + 3]] + ls[first + 6:])  # time goes back
    with pytest.raises(GaitDataError, match=r"coords\.sto: column 'time' data row 6 is 0\.003 after 0\.004"):
        read_gait(files, window=(T0, T1), mass=mass)

    coords.write_text(original.replace("inDegrees=no\n", ""))
    with pytest.raises(GaitDataError, match=r"coords\.sto: no 'inDegrees=yes/no' header line"):
        read_gait(files, window=(T0, T1), mass=mass)

    coords.write_text(original.replace("inDegrees=no", "inDegrees=yes"))  # radians labelled degrees
    with pytest.raises(GaitDataError, match=r"'hip_flexion_r' is labelled degrees \(inDegrees=yes\) .* look like radians"):
        read_gait(files, window=(T0, T1), mass=mass)

    coords.write_text(original.replace("endheader", "end"))
    with pytest.raises(GaitDataError, match=r"coords\.sto: no 'endheader' line"):
        read_gait(files, window=(T0, T1), mass=mass)


def test_opensim_degrees_labelled_radians(tmp_path):
    files, mass = opensim_trial(tmp_path, in_degrees=True)
    coords = files["coordinates"]
    coords.write_text(coords.read_text().replace("inDegrees=yes", "inDegrees=no"))
    with pytest.raises(GaitDataError, match=r"coords\.sto: column 'hip_flexion_r' is labelled radians \(inDegrees=no\) but reaches 2[0-9]\.\d"):
        read_gait(files, window=(T0, T1), mass=mass)


def test_read_gait_argument_checks(tmp_path):
    with pytest.raises(GaitDataError, match="side = 'x'"):
        read_gait(tmp_path / "a.csv", side="x")
    with pytest.raises(GaitDataError, match="knee_sign = 2"):
        read_gait(tmp_path / "a.csv", knee_sign=2)
    with pytest.raises(GaitDataError, match="n_samples = 10"):
        read_gait(tmp_path / "a.csv", n_samples=10)
    path = _bad_csv(tmp_path, lambda r, h: None)
    with pytest.raises(GaitDataError, match=r"window=\(0, 1\) applies to kind='opensim' only"):
        read_gait(path, window=(0, 1))
    with pytest.raises(GaitDataError, match=r"stride_time=1\.3 s disagrees with the file's"):
        read_gait(path, DataSettings(reader=ReaderOptions(stride_time=1.3)))
    assert math.isclose(read_gait(path, DataSettings(reader=ReaderOptions(stride_time=1.1))).stride_time, 1.1)


def test_data_settings_is_the_data_table(tmp_path):
    """DataSettings is the [data] table: the same fields, bounds and messages for API and file."""
    import dataclasses
    from pathlib import Path

    from exotendon._fields import from_table, to_table
    from exotendon.errors import ConfigError, ParameterError
    from exotendon.readers import MASS_BOUNDS, DataSettings, ReaderOptions

    table = {"path": "walk.sto", "kind": "opensim", "window": [0.45, 1.5945], "mass": 85.07,
             "emg_map": {"hamstrings": ["medial_hamstrings", "biceps_femoris"], "iliopsoas": "ilio"}}
    s = from_table(DataSettings, table, section="data")
    assert s.path == Path("walk.sto") and s.kind == "opensim" and s.window == (0.45, 1.5945)
    assert s.emg_map == (("hamstrings", ("medial_hamstrings", "biceps_femoris")), ("iliopsoas", ("ilio",)))
    assert to_table(s) == table
    assert to_table(DataSettings()) == {}  # reader options are not [data] keys
    assert MASS_BOUNDS == (1.0, 500.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.mass = 70.0
    bad = [
        ({"mass": -62}, r"\[data\] mass = -62: expected in \[1, 500\] kg"),
        ({"window": [1.0, 0.5]}, r"\[data\] window = \[1\.0, 0\.5\]: expected \[start, stop\] in s with 0 <= start < stop"),
        ({"window": 1.0}, r"\[data\] window = 1\.0: expected \[start, stop\] in s"),
        ({"kind": "c3d"}, r"\[data\] kind = \"c3d\": expected one of \"csv\", \"opensim\""),
        ({"emg_map": {"glute": "G"}}, r"\[data\] emg_map = \{\.\.\.\}: unknown muscle 'glute'; expected keys among"),
        ({"leg": "l"}, r"\[data\] leg = \"l\": unknown key"),  # issue 12: side became a [data] key
        ({"side": "x"}, r"\[data\] side = \"x\": expected one of \"r\", \"l\""),
    ]
    for entry, match in bad:
        with pytest.raises(ConfigError, match=match):
            from_table(DataSettings, entry, section="data")
    with pytest.raises(ParameterError, match=r"DataSettings\.mass = 600: expected in \[1, 500\] kg"):
        DataSettings(mass=600)
    with pytest.raises(ParameterError, match=r"ReaderOptions\.n_samples = 10: expected an integer >= 20"):
        ReaderOptions(n_samples=10)
    with pytest.raises(ParameterError, match="expected a ReaderOptions"):
        DataSettings(reader={"side": "l"})


def test_load_data_and_read_gait_with_settings(tmp_path):
    import inspect

    from exotendon.readers import DataSettings, ReaderOptions, load_data

    assert load_data(DataSettings()) == load_gait()
    csv = load_gait().to_csv(tmp_path / "walk.csv")
    s = DataSettings(path=csv, reader=ReaderOptions(n_samples=50, height=1.8))
    g = load_data(s)
    assert (g.n_samples, g.height) == (50, 1.8)
    assert read_gait(csv, s) == g  # settings.path is not used by read_gait; path is
    assert read_gait(csv, s, n_samples=60).n_samples == 60  # a keyword replaces the setting
    assert read_gait(csv, n_samples=50) == read_gait(csv, DataSettings(reader=ReaderOptions(n_samples=50)))
    with pytest.raises(GaitDataError, match=r"read_gait: mass = 0\.5: expected in \[1, 500\] kg"):
        read_gait(csv, mass=0.5)
    with pytest.raises(GaitDataError, match="expected a DataSettings"):
        read_gait(csv, {"mass": 70.0})
    keywords = [p for p in inspect.signature(read_gait).parameters.values()
                if p.kind is inspect.Parameter.KEYWORD_ONLY]
    assert len(keywords) <= 8


# --------------------------------------------------------------------------------------
# auxiliary EMG (the channels of the crosstalk check, docs/emg.md)
# --------------------------------------------------------------------------------------


def burst(p, at=0.1, width=0.05):
    """A periodic Gaussian burst in [0, 1] peaking (1) at phase ``at``."""
    d = (np.asarray(p) - at + 0.5) % 1.0 - 0.5
    return np.exp(-((d / width) ** 2))


def test_auxiliary_emg_is_checked_read_only_and_carried_along():
    p = cycle_grid(100)
    vl = burst(p)
    g = synthetic(emg_auxiliary={"vastus_lateralis": vl})
    assert list(g.emg_auxiliary) == ["vastus_lateralis"] and not g.emg_auxiliary["vastus_lateralis"].flags.writeable
    with pytest.raises(TypeError):
        g.emg_auxiliary["x"] = vl  # a read-only mapping
    assert g == synthetic(emg_auxiliary={"vastus_lateralis": vl.copy()})
    assert g != synthetic() and g != synthetic(emg_auxiliary={"vastus_lateralis": vl * 0.5})
    assert synthetic().emg_auxiliary == {}
    # resampling carries it (spline of a smooth burst: close to the analytic curve), in [0, 1]
    r = g.resample(200)
    exact = burst(cycle_grid(200))
    np.testing.assert_allclose(r.emg_auxiliary["vastus_lateralis"], exact, atol=5e-3)
    assert r.emg_auxiliary["vastus_lateralis"].min() >= 0.0
    # the model channels resample as they did without it (resampled apart)
    np.testing.assert_array_equal(r.emg["rectus_femoris"], synthetic().resample(200).emg["rectus_femoris"])
    ds = g.to_dataset()
    assert ds["emg_auxiliary"].dims == ("channel", "cycle") and ds["emg_auxiliary"].attrs["units"] == "1"
    assert list(ds["channel"].values) == ["vastus_lateralis"]
    assert "emg auxiliary (crosstalk check only): vastus_lateralis" in g.summary()


@pytest.mark.parametrize("aux, fragment", [
    ({"Vastus-lateralis": np.full(100, 0.5)}, "lower-case channel name"),
    ({"rectus_femoris": np.full(100, 0.5)}, "which Gait.emg has too"),
    ({"vastus_lateralis": np.full(100, 1.5)}, r"expected values in \[0, 1\]"),
    ({"vastus_lateralis": np.full(50, 0.5)}, r"shape \(50,\)"),
    ({"vastus_lateralis": np.full(100, np.nan)}, "non-finite"),
])
def test_auxiliary_emg_rejects_bad_channels(aux, fragment):
    with pytest.raises(GaitDataError, match=fragment):
        synthetic(emg_auxiliary=aux)


def test_csv_auxiliary_columns_are_read_and_round_trip(tmp_path):
    p = cycle_grid(100)
    vl = burst(p)
    tfl = 0.5 * (1 + np.sin(TWO_PI * p))
    rows = np.column_stack([csv_rows(), vl, tfl])
    path = write_csv(tmp_path / "aux.csv", rows, HEADER + ["emg_aux_vastus_lateralis [1]", "emg_aux_tensor_fasciae_latae [1]"])
    g = read_gait(path)
    assert list(g.emg) == ["rectus_femoris"]  # the model channels are unchanged by the extra columns
    assert list(g.emg_auxiliary) == ["vastus_lateralis", "tensor_fasciae_latae"]
    np.testing.assert_allclose(g.emg_auxiliary["vastus_lateralis"], vl, atol=1e-9)
    plain = read_gait(write_csv(tmp_path / "plain.csv", csv_rows(), HEADER))
    assert plain.emg_auxiliary == {}
    np.testing.assert_array_equal(plain.emg["rectus_femoris"], g.emg["rectus_femoris"])
    np.testing.assert_array_equal(plain.hip_moment, g.hip_moment)
    back = read_gait(g.to_csv(tmp_path / "back.csv"))
    assert "emg_aux_tensor_fasciae_latae [1]" in (tmp_path / "back.csv").read_text()
    np.testing.assert_allclose(back.emg_auxiliary["tensor_fasciae_latae"], tfl, atol=1e-8)
    # with an emg_map the auxiliary columns are still read; resampled onto another grid too
    half = read_gait(path, emg_map={"rectus_femoris": "emg_rectus_femoris"}, n_samples=50)
    assert list(half.emg_auxiliary) == ["vastus_lateralis", "tensor_fasciae_latae"]
    np.testing.assert_allclose(half.emg_auxiliary["tensor_fasciae_latae"], 0.5 * (1 + np.sin(TWO_PI * cycle_grid(50))),
                               atol=1e-6)


@pytest.mark.parametrize("unit, scale, fragment", [("1", 2.0, r"spans \S+ to 2;"), ("mV", 1.0, r"\[mV\]")])
def test_csv_auxiliary_column_must_be_a_unit_envelope(tmp_path, unit, scale, fragment):
    vl = scale * burst(cycle_grid(100))
    path = write_csv(tmp_path / "bad.csv", np.column_stack([csv_rows(), vl]), HEADER + [f"emg_aux_vastus_lateralis [{unit}]"])
    with pytest.raises(GaitDataError, match=r"bad\.csv: column 'emg_aux_vastus_lateralis'.*" + fragment):
        read_gait(path)


def test_opensim_emg_file_keeps_the_unmapped_channels(tmp_path):
    files, mass = opensim_trial(tmp_path)
    te = np.arange(0.0, 1.8, 0.0005)
    phe = (te - T0) / (T1 - T0)
    emg = {"time": te, "rectus_femoris": 0.3 * emg_fn(phe) - 0.01, "gluteus_maximus": 0.2 + 0.1 * np.cos(TWO_PI * phe),
           "vastus_lateralis": 0.4 * emg_fn(phe) - 0.02, "soleus": np.full(te.size, np.nan), "flat": 0 * te}
    files["emg"] = write_sto(tmp_path / "emg.sto", emg, "no", "Electromyography")
    g = read_gait(files, window=(T0, T1), mass=mass)
    assert list(g.emg) == ["rectus_femoris", "gluteus_maximus"]
    # a channel with a gap, or never positive in the cycle, is left out (never an error)
    assert list(g.emg_auxiliary) == ["vastus_lateralis"]
    vl = np.clip(0.4 * emg_fn(g.phase) - 0.02, 0, None)
    np.testing.assert_allclose(g.emg_auxiliary["vastus_lateralis"], vl / vl.max(), atol=1e-7)
    # the model channels are those of a file without the extra columns
    files2, _ = opensim_trial(tmp_path / "..")
    plain = read_gait(files2, window=(T0, T1), mass=mass)
    np.testing.assert_array_equal(plain.emg["rectus_femoris"], g.emg["rectus_femoris"])
    assert plain.emg_auxiliary == {}


def test_default_gait_carries_the_rectus_femoris_neighbours():
    g = load_gait()
    assert list(g.emg_auxiliary) == ["vastus_lateralis", "vastus_medialis", "tensor_fasciae_latae"]
    for k, v in g.emg_auxiliary.items():
        assert v.min() >= 0.0 and v.max() == pytest.approx(1.0, abs=1e-8)  # clipped at 0, peak 1
    from importlib.resources import files

    text = files("exotendon").joinpath("data/default_gait.csv").read_text(encoding="utf-8")
    assert "PROVENANCE of the emg_aux_ columns" in text
    cols = next(ln for ln in text.splitlines() if not ln.startswith("#"))
    assert cols.endswith("emg_aux_vastus_lateralis [1],emg_aux_vastus_medialis [1],emg_aux_tensor_fasciae_latae [1]")
