"""The README stays true (issue 5): its two fresh-machine commands, its Python API example, and
the default-study numbers it quotes.

The numbers are a regression guard with named reference figures: if the science changes, the
README table must be regenerated (``exotendon run``, then ``summary.json``), not left stale.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from exotendon.names import MUSCLES

README = Path(__file__).resolve().parents[2] / "README.md"


def _text() -> str:
    return README.read_text(encoding="utf-8")


def _code_blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", _text(), re.S)


def test_readme_opens_with_exactly_the_two_fresh_machine_commands():
    text = _text()
    first = text.index("```")
    assert text[first:].startswith("```bash\n")
    commands = [line for line in _code_blocks("bash")[0].splitlines() if line.strip()]
    assert commands == [  # issue 12: in a virtual environment (a system Python may refuse global installs)
        "python3 -m venv .venv && . .venv/bin/activate && python -m pip install . && exotendon run",
        ". .venv/bin/activate && python -m pip install -e '.[test]' && python -m pytest -q",
    ]
    assert "externally-managed-environment" in text[: text.index("---")]  # and it says why, in one line
    # the test command is the one .ci/run runs
    ci = (README.parent / ".ci" / "run").read_text()
    assert "python -m pytest -q" in ci and "pip install -e '.[test]'" in ci


def test_readme_figure_exists():
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", _text())
    assert images, "the README shows one figure"
    for image in images:
        assert (README.parent / image).is_file(), image


def test_readme_python_api_example_runs(tmp_path, monkeypatch, capsys, default_gait, default_calibration):
    pytest.importorskip("opensim", reason="the example's last line exports an OpenSim model")
    monkeypatch.chdir(tmp_path)
    import exotendon
    from exotendon._json import to_jsonable
    from exotendon.calibration import calibrate

    def calibrate_once(gait, **kw):
        """The session's default calibration when the example asks for it (same gait, default
        settings): the same, deterministic result; anything else is calibrated for real."""
        default = set(kw) <= {"seed"} and kw.get("seed", 0) == 0
        same_gait = type(gait) is type(default_gait) and to_jsonable(gait) == to_jsonable(default_gait)
        return default_calibration if default and same_gait else calibrate(gait, **kw)

    monkeypatch.setattr(exotendon, "calibrate", calibrate_once, raising=False)
    exec(compile(_code_blocks("python")[0], "README.md", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    r2, rmse = (float(v) for v in printed[0].split())
    assert r2 > 0.9 and 0 < rmse < 0.1
    assert float(printed[1]) > 0
    assert printed[2] == "('stiffness', 'muscle', 'cycle')"
    assert (tmp_path / "sweep.nc").is_file() and (tmp_path / "hip_eet.osim").is_file()


@pytest.fixture(scope="module")
def default_study(default_calibration, default_sweep, default_sweep_static_optimization):
    from exotendon.plots import optimum

    so = default_sweep_static_optimization
    return (default_calibration, optimum(default_sweep), optimum(so),
            float(so["total_metabolic_energy"].sel(stiffness=0.0)))


@pytest.fixture(scope="module")
def paper_model_study(paper_anatomy_calibration):
    """The paper's model with the default settings (``anatomy="paper"``, the default before
    issue 10), its sweep in both modes. The calibration is the session's
    ``paper_anatomy_calibration`` (root conftest.py: ``calibrate(load_gait(),
    model=ModelSettings(anatomy="paper"))``)."""
    from exotendon.plots import optimum
    from exotendon.stiffness_sweep import sweep

    cal = paper_anatomy_calibration
    so = sweep(cal, redistribution="static_optimization")
    return (cal, optimum(sweep(cal)), optimum(so), float(so["total_metabolic_energy"].sel(stiffness=0.0)))


def _muscle_r2(m) -> str:
    return " / ".join(f"{m.activation_pearson_r2[k]:.2f}" for k in ("iliopsoas", "rectus_femoris",
                                                                    "gluteus_maximus", "hamstrings"))


def test_readme_quotes_the_paper_model_study(paper_model_study):
    """Reference figures of the paper's model (the default study before issue 10, seed 0)."""
    cal, seed_opt, so_opt, so_energy0 = paper_model_study
    text = _text()
    m = cal.metrics
    for quoted in (f"| {m.joint_pearson_r2:.3f} |", f"| {m.joint_rmse:.3f} |", f"| {m.metabolic_energy:.1f} (",
                   f"{seed_opt.stiffness:.1f} N·m/rad, {seed_opt.change_percent:.2f} %".replace("-", "−"),
                   f"({so_energy0:.1f} J at J = 0)"):
        assert quoted in text, quoted
    assert so_opt.stiffness == 0.0 and "J = 0: every spring at θ_e = 0 costs energy" in text
    assert _muscle_r2(m) in text, _muscle_r2(m)
    assert np.isfinite(seed_opt.energy)


def test_readme_quotes_the_default_study(default_study):
    """Reference figures of the default study (subject anatomy) as the README states them (seed 0)."""
    cal, seed_opt, so_opt, so_energy0 = default_study
    text = _text()
    m = cal.metrics
    for quoted in (f"**{m.joint_pearson_r2:.3f}**", f"**{m.joint_rmse:.3f}**", f"| {m.metabolic_energy:.1f} (",
                   f"{seed_opt.stiffness:.1f} N·m/rad, {seed_opt.change_percent:.2f} %".replace("-", "−"),
                   f"{so_opt.stiffness:.1f} N·m/rad, {so_opt.change_percent:.2f} % ({so_energy0:.1f} J at J = 0)"
                   .replace("-", "−"),
                   # the caption of the README figure (scripts/make_readme_figure.py draws this study)
                   f"The optimum is {seed_opt.stiffness:.1f} N·m/rad ({seed_opt.change_percent:.2f} %)".replace("-", "−")):
        assert quoted in " ".join(text.split()), quoted
    assert _muscle_r2(m) in text, _muscle_r2(m)
    emg = " / ".join(f"{m.emg_pearson_r2[k]:.2f}" for k in MUSCLES)  # issue 11: against the EMG envelope
    assert f"**{emg}**" in text, emg
    assert np.isfinite(seed_opt.energy)
