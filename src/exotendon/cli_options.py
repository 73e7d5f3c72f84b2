"""The options shared by the commands of :mod:`exotendon.cli` (typer), and the ``[data]`` flags
as ``with_overrides(data_options=...)`` takes them.

Examples
--------
>>> data_options(mass=85.07, side=None)
{'--mass': ('mass', 85.07)}
"""

from __future__ import annotations

from typing import Any

import typer

__all__ = ["DATA", "CONFIG", "OUT", "STIFF", "REDIS", "SEED", "QUIET", "COORDS", "MOMENTS", "EMG", "WINDOW", "SIDE", "MASS", "HEIGHT", "EMG_MAP", "OSIM", "ANATOMY", "FORCE", "data_options", "model_options", "click_command"]

DATA = typer.Option(None, "--data", help="Gait data file or folder (default: the built-in cycle).")
CONFIG = typer.Option(None, "--config", help="TOML configuration (keys: docs/cli.md).")
OUT = typer.Option(None, "--out", help="Output folder (default: [output] directory, exotendon-out).")
STIFF = typer.Option(None, "--stiffness", help="Stiffness grid START:STOP:STEP in N·m/rad (default 0:1000:10).")
REDIS = typer.Option(None, "--redistribution", help="seed | static_optimization")
SEED = typer.Option(None, "--seed", help="Random seed of the calibration optimizer.")
QUIET = typer.Option(False, "--quiet", "-q", help="No progress display and no final message.")
# [data] keys of an OpenSim trial (or of any data file), as flags (docs/cli.md)
COORDS = typer.Option(None, "--coordinates", help="OpenSim inverse-kinematics .mot/.sto ([data] coordinates).")
MOMENTS = typer.Option(None, "--moments", help="OpenSim inverse-dynamics .sto in N·m ([data] moments).")
EMG = typer.Option(None, "--emg", help="OpenSim EMG envelopes .sto ([data] emg).")
WINDOW = typer.Option(None, "--window", metavar="START:STOP", help="Cycle window in s, heel strike to heel strike ([data] window).")
SIDE = typer.Option(None, "--side", help="Leg of the OpenSim columns: r or l ([data] side).")
MASS = typer.Option(None, "--mass", help="Subject mass in kg ([data] mass).")
HEIGHT = typer.Option(None, "--height", help="Subject height in m ([data] height).")
EMG_MAP = typer.Option(None, "--emg-map", metavar="MUSCLE=COL[+COL],...", help="EMG channels per muscle ([data] emg_map).")


# [model] keys as flags: the subject's own OpenSim model, or the paper's model (docs/anatomy.md)
OSIM = typer.Option(None, "--osim", help="The subject's scaled OpenSim model .osim ([model] osim; needs the opensim extra).")
ANATOMY = typer.Option(None, "--anatomy", help="subject (the subject's own anatomy, default) | paper (Luo et al. 2022's model) ([model] anatomy).")


def model_options(**values: Any) -> dict[str, tuple[str, Any]]:
    """The [model] flags given, as ``{flag: (key, value)}`` for ``with_overrides(model_options=)``.

    Examples
    --------
    >>> model_options(osim=None, anatomy="paper")
    {'--anatomy': ('anatomy', 'paper')}
    """
    return {"--" + key.replace("_", "-"): (key, value) for key, value in values.items() if value is not None}


def data_options(**values: Any) -> dict[str, tuple[str, Any]]:
    """The [data] flags given, as ``{flag: (key, value)}`` for ``with_overrides(data_options=)``."""
    return {"--" + key.replace("_", "-"): (key, value) for key, value in values.items() if value is not None}
FORCE = typer.Option(False, "--force", help="Replace an existing output folder that exotendon wrote (it holds .exotendon-output.json).")


#: The click command of each typer app, with the app's number of commands and groups when built.
_BUILT: dict[int, tuple[Any, int, Any]] = {}


def click_command(app: typer.Typer) -> Any:
    """``typer.main.get_command(app)``, built once per app (again if commands were added since).

    Building it reads every command's signature and options (~7 ms for exotendon's app), which
    every in-process call of :func:`exotendon.cli.main` paid again; the click command itself is
    reusable (each call parses into a new context). The callbacks are the command functions,
    which look up the module's names when they run.

    Examples
    --------
    >>> app = typer.Typer()
    >>> @app.command()
    ... def hello() -> None: ...
    >>> click_command(app) is click_command(app)
    True
    """
    size = len(app.registered_commands) + len(app.registered_groups)
    built = _BUILT.get(id(app))
    if built is None or built[0] is not app or built[1] != size:
        built = (app, size, typer.main.get_command(app))
        _BUILT[id(app)] = built
    return built[2]
