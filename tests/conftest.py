"""pytest set-up of ``tests/`` (the root conftest.py holds the shared-data rule and the session's
default calibration and sweeps).

- figures are drawn by the test's own process under pytest-xdist (the cores are taken by the
  test workers), except where a test asks for ``workers=``.
- ``synthetic_figures`` (session): the ten PNGs of ``plots.save_figures`` for the synthetic sweep
  and time series of test_plots.py (stiffness 0, 100, 200, 300 N·m/rad), drawn once; a test that
  needs real, drawn figures of those Datasets takes them instead of drawing them again.
- ``figures_not_drawn``: ``Figure.savefig`` writes a fixed 1 × 1 PNG instead of drawing, for tests
  about what is written where (the CLI plumbing, save_figures' choice of figures), not about the
  drawings (test_plots.py and the end-to-end tests draw real ones).
- ``figures_drawn_small``: ``Figure.savefig`` draws for real but at 20 dpi, for tests whose point
  includes that the figures can be drawn but that read no pixels (the end-to-end runs).
- every test process (``pytest_configure``): the garbage collector runs less often
  (:data:`GC_THRESHOLDS`), and the asserts of the libraries that ship a pytest plugin
  (hypothesis, zarr) are not rewritten (:func:`_plugin_packages_not_rewritten`).
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

import pytest


def _plugin_packages_not_rewritten(config: pytest.Config) -> None:
    """Leave the assertions of the *libraries* that ship a pytest plugin alone.

    pytest marks every module of a distribution that registers a ``pytest11`` entry point for
    assertion rewriting (hypothesis, zarr; pytest-xdist): each of their modules that a test
    process imports is then parsed, rewritten and compiled again in every process (and, where
    bytecode is not written, in every run): ~80 hypothesis modules at collection and the zarr
    package under the population tests, ~1.5 CPU-s per xdist worker. Their asserts are the
    library's own, not the tests'; the tests' modules, conftest files and the plugins' entry
    modules (``_hypothesis_pytestplugin``, ``zarr.testing``) are still rewritten. Nothing is
    changed where pytest's rewrite hook lacks the (private) set of marked names."""
    hook = getattr(config.pluginmanager, "rewrite_hook", None)
    marked = getattr(hook, "_must_rewrite", None)
    cache = getattr(hook, "_marked_for_rewrite_cache", None)
    if not isinstance(marked, set) or not isinstance(cache, dict):
        return
    for package in ("hypothesis", "zarr"):
        marked.discard(package)
    cache.clear()


#: The garbage collector's thresholds in the test processes (Python's default: 700, 10, 10).
#: A test process holds a few million long-lived objects (numpy, scipy, xarray, matplotlib,
#: numba, the collected tests), which every full collection walks again: with the default
#: thresholds the collector took ~1.0 of 7.5 CPU-s of test_cli.py and ~1.7 of 13 of
#: test_plots.py (measured with gc.callbacks), ~0.4 and ~0.9 with these. Only how often cyclic
#: garbage is looked for changes (no test depends on when a reference cycle is freed; objects
#: without cycles are still freed at once, e.g. test_cli_guards' finalizer signal).
GC_THRESHOLDS = (50_000, 20, 20)


def pytest_configure(config: pytest.Config) -> None:
    import gc

    _plugin_packages_not_rewritten(config)
    if gc.get_threshold() == (700, 10, 10):  # Python's default: not a threshold someone chose
        gc.set_threshold(*GC_THRESHOLDS)


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session: pytest.Session) -> None:
    """After the last test: ``gc.freeze()``, so that the full collections that follow in this
    process walk only what is allocated from here on.

    Two follow: pytest's unraisable-exception check collects twice at exit (~0.5–0.9 CPU-s in
    an xdist worker, whose ~0.5–0.9 million objects each walk visits), then the interpreter's
    own at its end; they run after the last test, while the other worker and the controller
    wait. What is lost: the finalizer of a reference cycle that is garbage when the session ends
    (made by a worker's last tests and not collected yet) does not run, so an exception it would
    raise is not reported as pytest's end-of-run warning. An exception raised while a test
    runs is reported as before (pytest's hook records it whenever the finalizer runs)."""
    import gc

    gc.freeze()



def _tiny_png() -> bytes:
    """A valid 1 × 1 grey PNG."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", 1, 1, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"\x00\x80")) + chunk(b"IEND", b"")


TINY_PNG = _tiny_png()


def stub_savefig(monkeypatch: pytest.MonkeyPatch) -> list[Path]:
    """Make ``matplotlib.figure.Figure.savefig`` write :data:`TINY_PNG` (no drawing) until
    ``monkeypatch`` is undone; returns the list of paths written (by this process: figures
    written by forked figure workers are not listed)."""
    from matplotlib.figure import Figure

    written: list[Path] = []

    def savefig(self, fname, *args, **kwargs):
        Path(fname).write_bytes(TINY_PNG)
        written.append(Path(fname))

    monkeypatch.setattr(Figure, "savefig", savefig)
    return written


@pytest.fixture
def figures_not_drawn(monkeypatch: pytest.MonkeyPatch) -> list[Path]:
    """``Figure.savefig`` writes :data:`TINY_PNG` (:func:`stub_savefig`) during the test."""
    return stub_savefig(monkeypatch)


#: The resolution of :func:`figures_drawn_small` [dots per inch].
SMALL_DPI = 20


def draw_small(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make ``matplotlib.figure.Figure.savefig`` draw at :data:`SMALL_DPI` instead of the dpi
    asked for, until ``monkeypatch`` is undone (forked figure workers inherit it)."""
    from matplotlib.figure import Figure

    real = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        kwargs["dpi"] = SMALL_DPI
        return real(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)


@pytest.fixture
def figures_drawn_small(monkeypatch: pytest.MonkeyPatch) -> None:
    """``Figure.savefig`` draws at :data:`SMALL_DPI` during the test (:func:`draw_small`).

    For tests that run the real drawing (every artist, the layout, the PNG writer) but read no
    pixels, only which files were written: the same drawing code runs, on ~1/30 of the pixels
    (about a quarter less CPU per figure than at the figures' 110 dpi). Tests about the pixels
    (test_plots.py) draw at the real dpi."""
    draw_small(monkeypatch)


@pytest.fixture(scope="session", autouse=True)
def _figures_drawn_here_under_xdist():
    """Under pytest-xdist the cores are busy with test workers: figures are drawn by the test's
    own process (forked figure workers would only add their fork's cost). So the test process
    counts as one usable core: ``save_figures`` forks no drawing workers and
    ``plots.FigureWorkers()`` (the figure process every ``exotendon run`` / ``Study.save``
    starts) starts none: every in-process CLI run of the bad-input corpus forked one, ~0.1 CPU-s
    each, for runs that fail before any figure. The files are the same either way (the figure
    process only moves the drawing; test_plots.py). The forked drawing itself is tested with an
    explicit ``workers=2`` / ``FigureWorkers(start=True)`` (test_plots.py, :func:`synthetic_figures`)."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        yield
        return
    from exotendon.plots import _workers

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_workers, "default_workers", lambda n_jobs: 1)
        mp.setattr(_workers, "usable_cores", lambda: 1)
        yield


@pytest.fixture(scope="session")
def synthetic_figures(tmp_path_factory: pytest.TempPathFactory):
    """``plots.save_figures(synthetic_sweep(), synthetic_timeseries(), <tmp>/figures, workers=2)``,
    drawn once (by two processes where the platform forks)."""
    from exotendon import plots
    from tests.unit.test_plots import synthetic_sweep, synthetic_timeseries

    return plots.save_figures(synthetic_sweep(), synthetic_timeseries(), tmp_path_factory.mktemp("synthetic") / "figures",
                              workers=2)
