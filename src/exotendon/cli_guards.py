"""Guards of the command line (:mod:`exotendon.cli`): the signals that interrupt a run, the
inputs an output folder must not hold, what ``export-osim --force`` may replace, and the final
line of ``exotendon design``.

Examples
--------
>>> from pathlib import Path
>>> from exotendon.config import StudySettings
>>> run_inputs(StudySettings(), Path("study.toml"))
[('--config', PosixPath('study.toml'))]
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator, Optional

from ._files import StagedFolder
from .errors import ExotendonError

if TYPE_CHECKING:  # pragma: no cover
    from .config import StudySettings

__all__ = ["check_memory", "in_terms_of", "user_path", "SIGNAL_EXIT_BASE", "Interrupted", "signals_interrupt", "raise_if_interrupted", "StagedOutput", "run_inputs", "require_replaceable_osim",
           "design_message", "CliInputError"]

#: Exit code of a run stopped by a signal: 128 + the signal number (SIGINT 130, SIGTERM 143,
#: SIGHUP 129), as a shell reports a process killed by it.
SIGNAL_EXIT_BASE = 128


class CliInputError(ExotendonError):
    """Bad command-line input that no API function sees (e.g. an existing --out)."""


class Interrupted(BaseException):
    """Raised in the main thread by SIGINT, SIGTERM or SIGHUP: it unwinds the run (the staged
    output folder is removed on the way) to :func:`main`, which prints one line and exits with
    ``128 + signum``. A BaseException, so that no ``except Exception`` of the API swallows it and
    click does not turn it into a bare Abort."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


#: The signal caught by the active :func:`signals_interrupt` (None: none, or none active).
_PENDING: dict[str, Optional[int]] = {"signum": None}


@contextlib.contextmanager
def signals_interrupt() -> Iterator[None]:
    """While the CLI runs, SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (once: a second
    signal during the clean-up is ignored). Outside the main thread nothing changes.

    Python runs a signal handler between two bytecodes of the main thread, which may be inside a
    finalizer (``__del__``) or a callback from C, where a raised exception cannot propagate (the
    interpreter reports it as "Exception ignored in …" and carries on), or inside numba's
    compiler, which an exception from outside can leave in a state that crashes the interpreter
    at exit. So the signal is always recorded, and raised at once only outside those
    (:func:`_safe_to_raise`); an :class:`Interrupted` that is swallowed anyway is not printed
    (``sys.unraisablehook``). :func:`raise_if_interrupted` raises a recorded signal where the run
    checks (each stage and progress report, and before the staged output folder is renamed), so a
    run stopped by a signal never writes its output nor exits 0."""
    import signal
    import sys
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        if _PENDING["signum"] is not None:
            return
        _PENDING["signum"] = signum
        if not _safe_to_raise(frame):  # recorded: raise_if_interrupted raises it at the next check
            return
        raise Interrupted(signum)

    previous_hook = sys.unraisablehook

    def unraisable(info: Any) -> None:
        if not isinstance(info.exc_value, Interrupted):  # ours is re-raised by raise_if_interrupted
            previous_hook(info)

    names = [n for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]
    previous = {}
    _PENDING["signum"] = None
    sys.unraisablehook = unraisable
    for name in names:
        signum = getattr(signal, name)
        previous[signum] = signal.signal(signum, handler)
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)
        sys.unraisablehook = previous_hook
        _PENDING["signum"] = None


#: Code the signal handler must not raise into (:func:`_safe_to_raise`): the compiler's Python
#: side holds C-level LLVM state that an exception from outside leaves half built.
_NO_RAISE_PATHS = ("/numba/", "/llvmlite/")


def _safe_to_raise(frame: Any) -> bool:
    """False when the interrupted code runs inside a finalizer (``__del__``: the exception would
    be swallowed) or inside numba / llvmlite (a compile cut short by an exception can crash the
    interpreter at exit); the signal is then raised at the run's next check instead."""
    while frame is not None:
        code = frame.f_code
        if code.co_name == "__del__" or any(part in code.co_filename for part in _NO_RAISE_PATHS):
            return False
        frame = frame.f_back
    return True


def raise_if_interrupted() -> None:
    """Raise :class:`Interrupted` if the active :func:`signals_interrupt` caught a signal whose
    exception was swallowed (see there); else do nothing.

    Examples
    --------
    >>> raise_if_interrupted()  # no signal caught
    """
    signum = _PENDING["signum"]
    if signum is not None:
        raise Interrupted(signum)


class StagedOutput(StagedFolder):
    """The command line's :class:`~exotendon._files.StagedFolder`: not renamed to its output
    folder after a signal whose exception was swallowed (:func:`raise_if_interrupted`), but
    removed, and the run ends as interrupted."""

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is None:
            try:
                raise_if_interrupted()
            except Interrupted as stop:
                super().__exit__(Interrupted, stop, None)  # removes the staged folder
                raise
        super().__exit__(exc_type, exc, tb)


def run_inputs(cfg: "StudySettings", config: Optional[Path], **more: Any) -> list[tuple[str, Any]]:
    """The files a run reads, as ``(how the user named it, path)``, for the output folder check
    (:class:`exotendon._files.StagedFolder`): ``--config``, the ``[data]`` files, the
    ``[model]`` files and ``more`` (option name → path)."""
    found: list[tuple[str, Any]] = [("--config", config)]
    data = cfg.data
    for name in ("path", "coordinates", "moments", "emg"):
        value = getattr(data, name, None)
        if value is not None:
            found.append(("--data" if name == "path" else f"[data] {name}", value))
    for name in ("osim", "anatomy"):
        value = getattr(cfg.model, name, None)
        if isinstance(value, Path) or (isinstance(value, str) and (value.endswith(".osim") or "/" in value)):
            found.append((f"[model] {name}", value))
    found.extend((option, value) for option, value in more.items())
    return found


def require_replaceable_osim(out: Path, calibration_file: Path) -> None:
    """``export-osim --force`` replaces only an .osim model file (never the calibration it reads,
    a folder, or a file that is not an OpenSim document)."""
    if out.resolve() == calibration_file.resolve():
        raise CliInputError(f"--out {out}: is the input CALIBRATION.json; expected a new .osim file")
    if not out.is_file():
        raise CliInputError(f"--out {out}: exists and is not a file; expected an .osim file to replace")
    try:
        with open(out, "rb") as fh:
            head = fh.read(4096)
    except OSError as exc:
        raise CliInputError(f"--out {out}: cannot read it ({exc.strerror})") from None
    if b"<OpenSimDocument" not in head:
        raise CliInputError(
            f"--out {out}: is not an OpenSim model file; --force replaces only an .osim file (choose another --out)"
        )


def design_message(target: Path, seconds: float, summary: dict[str, Any]) -> str:
    j_star, theta = summary["optimum_stiffness_nm_per_rad"], summary["optimum_engagement_angle_deg"]
    head = f"exotendon: wrote {target} in {seconds:.1f} s: "
    if j_star is None:
        return head + "no optimum (no cell has a finite energy)"
    if theta is None:
        return head + f"optimum J* = {j_star:.4g} N·m/rad: no spring lowers the metabolic energy (θe* undefined)"
    edge = " (on the grid edge)" if summary["optimum_on_grid_edge"] else ""
    infeasible = summary["optimum_infeasible_fraction"] or 0.0
    return (
        head + f"optimum J* = {j_star:.4g} N·m/rad, θe* = {theta:.3g}°{edge}: metabolic change "
        f"{summary['metabolic_change_percent']:+.2f} % vs J = 0, {100 * infeasible:.0f} % of samples infeasible"
    )


def user_path(path: Optional[Path]) -> Optional[Path]:
    """A path the user typed, with ``~`` expanded (as the shell would; also for ``--out=~/x``).

    Examples
    --------
    >>> user_path(Path("~/walk.csv")) == Path.home() / "walk.csv"
    True
    """
    return None if path is None else Path(path).expanduser()


def _names_a_file(text: str) -> bool:
    """True when ``text`` starts with ``<an existing path>: ``."""
    head = text.split(": ", 1)[0]
    try:
        return bool(head) and len(head) < 1024 and Path(head).exists()
    except (OSError, ValueError):
        return False


def in_terms_of(path: Path, read: Callable[[], Any], what: str) -> Any:
    """``read()``, with any error put in terms of the file the user gave: an
    :class:`~exotendon.errors.ExotendonError` whose message does not name ``path`` gets it in
    front (e.g. ``walk.csv: Gait.stride_time = 1050.0 s ...``), and a TypeError, KeyError,
    ValueError, IndexError or AttributeError (a file of the right form with a wrong value
    inside) becomes one line naming the file.

    Examples
    --------
    >>> def bad():
    ...     raise KeyError("muscles")
    >>> in_terms_of(Path("calibration.json"), bad, "calibration.json")
    Traceback (most recent call last):
    ...
    exotendon.cli_guards.CliInputError: calibration.json: not a valid calibration.json (KeyError: 'muscles'); expected a file written by exotendon
    """
    try:
        return read()
    except ExotendonError as exc:
        text = " ".join(str(exc).split())
        if str(path) in text or _names_a_file(text):
            raise  # the message names the file already (this one, or another the user gave)
        try:
            again = type(exc)(f"{path}: {text}")
        except TypeError:  # pragma: no cover - a subclass with another signature
            again = ExotendonError(f"{path}: {text}")
        raise again from None
    except (TypeError, KeyError, ValueError, IndexError, AttributeError) as exc:
        raise CliInputError(
            f"{path}: not a valid {what} ({type(exc).__name__}: {' '.join(str(exc).split())[:120]}); "
            "expected a file written by exotendon" if what == "calibration.json" else
            f"{path}: cannot read the {what} ({type(exc).__name__}: {' '.join(str(exc).split())[:120]})"
        ) from None


def check_memory(cfg: "StudySettings", n_engagement_angle: int = 1, calibration: Any = None) -> None:
    """Refuse a grid too large for memory before it starts (:mod:`exotendon.resources`): the
    samples and muscles of ``calibration`` when known, else of the settings."""
    from .names import MUSCLES
    from .resources import check_grid_memory

    gait = getattr(calibration, "gait", None)
    n_samples = int(getattr(gait, "n_samples", 0) or (cfg.data.reader.n_samples if cfg.data.path is not None else 100))
    names = getattr(getattr(calibration, "muscles", None), "names", None)
    n_muscles = len(names) if names else len(MUSCLES)
    check_grid_memory(cfg.sweep.n_stiffness, n_samples, n_muscles, n_engagement_angle=n_engagement_angle)
