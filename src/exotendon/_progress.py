"""Progress of a staged computation: (stage, fraction within the stage) → monotone overall
fractions for a plain ``progress(stage, fraction)`` callback (the calibration's and the sweep's
reporters; the CLI renders the calls)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from .errors import ParameterError

__all__ = ["ProgressReporter"]


class ProgressReporter:
    """Turn (stage, fraction within the stage) into monotone ``progress(stage, overall)`` calls.

    ``stages`` is a sequence of (name, weight); the overall fraction of a stage runs from the sum
    of the previous weights to that plus its own weight (weights normalized to sum 1), clipped
    to be non-decreasing; completing the last stage reports exactly 1.0.  With ``progress=None``
    every call is a no-op.

    Examples
    --------
    >>> calls = []
    >>> r = ProgressReporter(lambda s, f: calls.append(round(f, 2)), (("a", 1.0), ("b", 3.0)))
    >>> r("a", 1.0); r("b", 0.5); r("b", 1.0)
    >>> calls
    [0.25, 0.62, 1.0]
    """

    def __init__(self, progress: Callable[[str, float], None] | None, stages: Sequence[tuple[str, float]]) -> None:
        if progress is not None and not callable(progress):
            raise ParameterError(f"progress = {progress!r}; expected a callable progress(stage, fraction) or None")
        self._progress = progress
        total = float(sum(w for _, w in stages))
        self._start: dict[str, float] = {}
        self._weight: dict[str, float] = {}
        acc = 0.0
        for name, weight in stages:
            self._start[name], self._weight[name] = acc / total, weight / total
            acc += weight
        self._final = stages[-1][0]
        self._last = 0.0

    @property
    def active(self) -> bool:
        """True when there is a callback to call."""
        return self._progress is not None

    def __call__(self, stage: str, within: float) -> None:
        if self._progress is None:
            return
        within = min(max(float(within), 0.0), 1.0)
        if stage == self._final and within >= 1.0:
            fraction = 1.0
        else:
            fraction = min(self._start[stage] + self._weight[stage] * within, 1.0)
        self._last = max(self._last, fraction)
        self._progress(stage, self._last)
