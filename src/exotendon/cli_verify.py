"""``exotendon verify-opensim``: the forward OpenSim check of the assisted model (issue 14).

Registered on :data:`exotendon.cli.app` by :func:`register`. The command only parses, calls
:func:`exotendon.opensim.forward.verify` and writes; the science is there (docs/opensim.md,
"Forward simulation"). Output folder (staged, renamed at the end): ``verify_opensim.nc`` (the
Dataset), ``verify_opensim.json`` (:func:`~exotendon.opensim.forward.verification_summary`) and
``verify_opensim.png`` (:func:`exotendon.plots.forward.figure_forward_verification`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import typer

from ._files import StagedFolder
from .cli_guards import CliInputError, user_path
from .cli_options import CONFIG, FORCE, QUIET

__all__ = ["verify_opensim", "register", "VERIFY_FILES"]

#: Files of the output folder.
VERIFY_FILES = ("verify_opensim.nc", "verify_opensim.json", "verify_opensim.png")


def register(app: typer.Typer) -> None:
    """Add ``verify-opensim`` to the command-line ``app`` (:data:`exotendon.cli.app` calls it)."""
    app.command("verify-opensim")(verify_opensim)


def verify_opensim(
    calibration_file: Optional[Path] = typer.Option(
        None, "--calibration", help="A calibration.json (default: calibrate the configured data with OpenSim's curves)."),
    config: Optional[Path] = CONFIG,
    stiffness: Optional[list[float]] = typer.Option(
        None, "--stiffness", help="EET stiffness J (N·m/rad), repeatable (default: 0 and the optimum J*)."),
    out: Path = typer.Option(Path("exotendon-verify"), "--out", help="Output folder."),
    force: bool = FORCE,
    quiet: bool = QUIET,
) -> None:
    """Run the exported, assisted model forward in OpenSim with exotendon's activations; write a figure."""
    from .config import StudySettings, load_settings

    config, out, calibration_file = user_path(config), user_path(out), user_path(calibration_file)
    if config is not None and not config.is_file():
        raise CliInputError(f"{config}: no such configuration file")
    if calibration_file is not None and not calibration_file.is_file():
        raise CliInputError(f"{calibration_file}: no such calibration file")
    if stiffness is not None and not all(math.isfinite(j) and j >= 0 for j in stiffness):
        raise CliInputError(f"--stiffness {stiffness}: expected finite values >= 0 N·m/rad")
    cfg = StudySettings() if config is None else load_settings(config)
    staged = StagedFolder(out, force, label="--out", overwrite_hint="pass --force to replace it",
                          inputs=[("--config", config), ("--calibration", calibration_file)])
    staged.check()
    from .opensim.forward import verification_calibration, verification_summary, verify
    from .plots.forward import figure_forward_verification

    if calibration_file is not None:
        from .calibration import Calibration

        calibration = Calibration.load(calibration_file)
    else:
        from .study import load_data

        calibration = verification_calibration(load_data(cfg), cfg)
    ds = verify(calibration, stiffness, sweep_settings=cfg.sweep, spring=cfg.spring)
    summary = verification_summary(ds)
    with staged as tmp:
        ds.to_netcdf(tmp / VERIFY_FILES[0])
        (tmp / VERIFY_FILES[1]).write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
        figure_forward_verification(ds).savefig(tmp / VERIFY_FILES[2], dpi=110)
    if not quiet:
        rows = ", ".join(f"J = {r['stiffness_nm_per_rad']:.4g}: hip RMS {r['hip_angle_rms_error_deg']:.3f}°, "
                         f"max force error {max(r['force_error_percent_of_peak'].values()):.2f} %, "
                         f"feedback {100 * r['hip_feedback_share']:.1f} % of the hip moment" for r in summary["runs"])
        typer.echo(f"exotendon: wrote {out}: {rows}")
