"""Every command that ends on a calibrated model names its flagged EMG channels in one more line
(docs/emg.md): ``calibrate``, ``sweep`` and ``figures`` as ``run`` does. On the built-in cycle
rectus femoris follows vastus lateralis (r = 0.92, tests/unit/test_study.py), so the line is
there; a calibration without the check prints none."""

from __future__ import annotations

import dataclasses

import pytest

from exotendon import cli

FLAG = "EMG flags: rectus_femoris follows vastus_lateralis (r = 0.92"


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = cli.main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def saved_default(default_calibration, tmp_path, monkeypatch):
    """The session's default calibration behind the command line (calibrate returns it)."""
    real = cli._backend()
    monkeypatch.setattr(cli, "_backend", lambda: cli.Backend(
        real.load_gait, real.read_gait, lambda gait, settings, **kw: default_calibration,
        real.load_calibration, real.sweep))
    no_figures = tmp_path / "no_figures.toml"
    no_figures.write_text("[output]\nfigures = false\nreport = false\n")
    return no_figures


def test_calibrate_sweep_and_figures_print_the_emg_flags(saved_default, tmp_path, capsys, figures_not_drawn):
    code, out, err = _run(capsys, "calibrate", "--out", str(tmp_path / "cal"))
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[-2] == f"exotendon: wrote {tmp_path / 'cal'}" and lines[-1].startswith(FLAG)

    code, out, err = _run(capsys, "sweep", str(tmp_path / "cal" / "calibration.json"), "--out", str(tmp_path / "sw"),
                          "--stiffness", "0:100:100", "--config", str(saved_default))
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[-2].startswith(f"exotendon: wrote {tmp_path / 'sw'} in ") and lines[-1].startswith(FLAG)

    code, out, err = _run(capsys, "figures", str(tmp_path / "sw" / "results.nc"), "--out", str(tmp_path / "fig"))
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[-2] == f"exotendon: wrote {tmp_path / 'fig'}" and lines[-1].startswith(FLAG)


def test_no_flag_line_without_the_check(default_calibration, tmp_path, capsys, monkeypatch):
    ts = default_calibration.timeseries.copy()
    ts.attrs = {k: v for k, v in ts.attrs.items() if k != "emg_crosstalk"}
    plain = dataclasses.replace(default_calibration, timeseries=ts)
    real = cli._backend()
    monkeypatch.setattr(cli, "_backend", lambda: cli.Backend(
        real.load_gait, real.read_gait, lambda gait, settings, **kw: plain, real.load_calibration, real.sweep))
    code, out, err = _run(capsys, "calibrate", "--out", str(tmp_path / "cal"))
    assert code == 0, err
    assert out.strip().splitlines()[-1] == f"exotendon: wrote {tmp_path / 'cal'}"
    assert "EMG flags" not in out
