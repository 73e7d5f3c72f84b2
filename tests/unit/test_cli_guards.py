"""A signal whose exception Python could not raise (it arrived inside a finalizer) still stops a
command-line run: no output folder, no "Exception ignored" on stderr, the run ends as interrupted
(issue 12's no-lost-file rule; a CI flake of test_output_safety.py where SIGINT arrived during a
numba compile and the run exited 0)."""

from __future__ import annotations

import signal
import sys

import pytest

from exotendon.cli_guards import Interrupted, StagedOutput, raise_if_interrupted, signals_interrupt
from exotendon.cli_progress import ProgressDisplay

pytestmark = pytest.mark.skipif(not hasattr(signal, "raise_signal"), reason="needs signal.raise_signal")


class _SignalsWhenCollected:
    """Sends ``signum`` to this process from its ``__del__``: the handler runs inside the
    finalizer, where the Interrupted it raises cannot propagate."""

    def __init__(self, signum: int) -> None:
        self.signum = signum

    def __del__(self) -> None:
        signal.raise_signal(self.signum)


def test_a_signal_swallowed_in_a_finalizer_leaves_no_output_and_no_stderr(tmp_path, capsys):
    out = tmp_path / "o"
    reached = False
    with pytest.raises(Interrupted) as stop:
        with signals_interrupt():
            with StagedOutput(out) as staged:
                (staged / "results.nc").write_text("partial")
                _SignalsWhenCollected(signal.SIGTERM)  # collected at once: the signal arrives in __del__
                reached = True  # the run went on: the exception was swallowed
    assert reached and stop.value.signum == signal.SIGTERM
    assert list(tmp_path.iterdir()) == []  # neither the output nor the staged folder
    assert capsys.readouterr().err == ""
    raise_if_interrupted()  # the context has ended: nothing pending any more


def test_the_next_stage_stops_a_run_whose_signal_was_swallowed():
    stages = []
    with pytest.raises(Interrupted) as stop:
        with signals_interrupt(), ProgressDisplay(quiet=True, console=lambda: None,
                                                  checkpoint=raise_if_interrupted) as progress:
            with progress.stage("Calibrating"):
                stages.append("calibrating")
                _SignalsWhenCollected(signal.SIGINT)
            stages.append("after calibrating")  # never reached: the stage's end is a checkpoint
            with progress.stage("Sweeping"):
                stages.append("sweeping")
    assert stop.value.signum == signal.SIGINT and stages == ["calibrating"]


def test_other_unraisable_exceptions_are_still_reported(capsys):
    class Broken:
        def __del__(self) -> None:
            raise ValueError("a finalizer's own error")

    seen = []
    previous = sys.unraisablehook
    sys.unraisablehook = lambda info: seen.append(type(info.exc_value))
    try:
        with signals_interrupt():
            Broken()
    finally:
        sys.unraisablehook = previous
    assert seen == [ValueError]


def test_a_signal_inside_the_compiler_is_raised_after_it_not_into_it():
    """A signal while numba compiles (code under a ``/numba/`` path) is not raised there (an
    exception cut into the compiler can leave LLVM state that crashes the interpreter at exit,
    seen once as exit −11 after the right message): the code runs to its end, and the run stops
    at its next check."""
    namespace: dict = {}
    exec(compile("import signal\ndef compile_step(signum):\n    signal.raise_signal(signum)\n    return 'done'\n",
                 "/site-packages/numba/core/fake_compiler.py", "exec"), namespace)
    returned = []
    with pytest.raises(Interrupted) as stop:
        with signals_interrupt():
            returned.append(namespace["compile_step"](signal.SIGTERM))  # not interrupted inside
            raise_if_interrupted()
    assert returned == ["done"] and stop.value.signum == signal.SIGTERM
