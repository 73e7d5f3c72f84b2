"""The progress display of the command line (rich bars, one per stage), for :mod:`exotendon.cli`.

Examples
--------
>>> with ProgressDisplay(quiet=True, console=lambda: None) as progress:
...     with progress.stage("Calibrating") as report:
...         report is None
True
"""

from __future__ import annotations

import contextlib
import sys
from typing import Any, Callable, Iterator, Optional

__all__ = ["ProgressDisplay"]


class ProgressDisplay:
    """rich progress bars, one task per stage (reading, calibration, sweep, writing, figures,
    report); silent with --quiet or when stdout is not a terminal.

    The calibration and the sweep report their own progress through the plain
    ``progress(stage, fraction)`` callback of :func:`exotendon.calibration.calibrate` and
    :func:`exotendon.stiffness_sweep.sweep` (:meth:`callback`); the other stages are a bar
    that fills when they finish.  Without a display no callback is passed to the API at all.
    """

    def __init__(self, quiet: bool, console: Callable[[], Any], checkpoint: Callable[[], None] = lambda: None) -> None:
        self.quiet = quiet
        self.checkpoint = checkpoint  # called as each stage starts and ends, and at each report
        self.console = None if quiet else console()
        self.enabled = self.console is not None and bool(self.console.is_terminal)
        self._progress: Any = None

    def __enter__(self) -> "ProgressDisplay":
        if self.enabled:
            from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

            self._progress = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                TaskProgressColumn(),
                TimeElapsedColumn(),
                console=self.console,
            )
            self._progress.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._progress is not None:
            self._progress.stop()

    @contextlib.contextmanager
    def stage(self, description: str) -> Iterator[Optional[Callable[[str, float], None]]]:
        """A bar for one stage; yields the ``progress(stage, fraction)`` callback to hand to the
        API (None when there is no display), and fills the bar when the stage ends."""
        self.checkpoint()
        if self._progress is None:
            yield None
            self.checkpoint()
            return
        progress = self._progress
        task = progress.add_task(description, total=1.0)

        def callback(sub_stage: str, fraction: float) -> None:
            self.checkpoint()
            progress.update(task, completed=min(max(float(fraction), 0.0), 1.0),
                            description=f"{description}: {sub_stage}")

        yield callback
        self.checkpoint()
        progress.update(task, completed=1.0, description=f"{description} [green]done")

    @staticmethod
    def api_kwargs(callback: Optional[Callable[[str, float], None]]) -> dict[str, Any]:
        """``{"progress": callback}`` for the API call, or nothing without a display."""
        return {} if callback is None else {"progress": callback}

    def stages(self) -> Optional[Callable[[str, float], None]]:
        """A ``progress(stage, fraction)`` callback that shows one bar per stage name (for the
        writers of :mod:`exotendon.study`), or None without a display."""
        if self._progress is None:
            return None
        progress, tasks = self._progress, {}

        def callback(stage: str, fraction: float) -> None:
            if stage not in tasks:
                tasks[stage] = progress.add_task(stage, total=1.0)
            done = fraction >= 1.0
            progress.update(tasks[stage], completed=min(max(float(fraction), 0.0), 1.0),
                            description=f"{stage} [green]done" if done else stage)

        return callback

    def done(self, message: str) -> None:
        if not self.quiet:
            print(message, file=sys.stdout)
