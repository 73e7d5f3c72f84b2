"""Cold ``exotendon run`` on the built-in default data: total wall time and where it goes.

Each repetition runs, interleaved, in fresh Python processes (nothing imported, no font cache
in memory):

- ``python -c pass`` (the interpreter's own start-up: the reference of the import times),
  ``python -c "import exotendon"`` and ``python -c "import exotendon.gait"``;
- the command line itself, ``python -m exotendon run --out DIR --quiet [extra options]``;
- the same study staged through the API in one process, timed by stage: **import** (the command
  line's modules and the settings, ``exotendon.cli`` + ``StudySettings()``), **read** (the gait
  data), **calibrate**, **sweep**, **summary** (``Study.from_results``), **write**
  (calibration.json, results.nc, summary.json/csv), **figures** (figures/*.png) and **report**
  (report.html); the imports a stage needs first are timed in that stage;
- the figures alone (``plots.save_figures`` of the results.nc just written, matplotlib imported
  cold) twice: as drawn now, and with the reference layout of the previous implementation
  (matplotlib's constrained layout, one figure after the other).

It prints min and median over the repetitions of every line, and the ratios: the cold run
against the 5 s target, ``import exotendon`` against ``python -c pass``, and the figures now
against the reference layout. Absolute times drift on a shared machine; the ratios are measured
in the same run. Extra arguments go to ``exotendon run`` (e.g. ``--stiffness 0:1000:100``).

Usage::

    python benchmarks/bench_run.py [--repeat N] [-- extra exotendon run options]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 5.0  # cold `exotendon run` on 2 cores (issue 13)
PASS, IMPORT, IMPORT_GAIT = "python -c pass", "python -c 'import exotendon'", "python -c 'import exotendon.gait'"
CLI = "cold exotendon run (command line)"
FIG_NOW, FIG_REF = "figures alone, now", "figures alone, reference (constrained layout, serial)"
STAGES = ("import", "read", "calibrate", "sweep", "summary", "write", "figures", "report")


# ----------------------------------------------------------------------------- in the child processes


def _child_stages(out: str, extra: list[str]) -> None:
    """The study of ``exotendon run [extra]`` through the API, timed stage by stage (JSON on stdout)."""
    t = {"start": time.perf_counter()}
    import exotendon.cli  # noqa: F401  (what the command loads before it starts)
    from exotendon.config import StudySettings

    settings = StudySettings()
    if extra:
        settings = _settings_of(extra)
    t["import"] = time.perf_counter()
    from exotendon.study import Study, load_data

    gait = load_data(settings)
    t["read"] = time.perf_counter()
    from exotendon.calibration import calibrate

    calibration = calibrate(gait, settings.calibration, model=settings.model)
    t["calibrate"] = time.perf_counter()
    from exotendon.stiffness_sweep import sweep

    result = sweep(calibration, settings.sweep, spring=settings.spring)
    t["sweep"] = time.perf_counter()
    study = Study.from_results(calibration, result, settings, gait)
    t["summary"] = time.perf_counter()
    marks: dict[tuple[str, float], float] = {}

    def progress(stage: str, fraction: float) -> None:
        marks.setdefault((stage.split()[0], fraction), time.perf_counter())

    folder = Path(out)
    folder.mkdir(parents=True)
    study.write(folder, progress=progress)
    end = time.perf_counter()
    t["write"] = marks.get(("Drawing", 0.0), end)
    t["figures"] = marks.get(("Drawing", 1.0), end)
    t["report"] = end
    times, previous = {}, t["start"]
    for stage in STAGES:
        times[stage] = t[stage] - previous
        previous = t[stage]
    print(json.dumps(times))


def _settings_of(extra: list[str]):
    """The settings of ``exotendon run`` with the ``--stiffness``/``--redistribution``/``--seed``
    options of ``extra`` (the ones this benchmark passes through to the API as well)."""
    from exotendon.config import StudySettings

    names = {"--stiffness": "stiffness", "--redistribution": "redistribution", "--seed": "seed"}
    given = dict(zip(extra[::2], extra[1::2]))
    unknown = set(given) - set(names)
    if unknown:
        raise SystemExit(f"bench_run.py: the stage breakdown takes only {sorted(names)}, not {sorted(unknown)}")
    overrides = {names[k]: (int(v) if k == "--seed" else v) for k, v in given.items()}
    return StudySettings().with_overrides(**overrides)


def _reference_layout() -> None:
    """Draw as the previous implementation did: every figure under matplotlib's constrained
    layout (the panels placed by measuring their text in an extra drawing pass), serially."""
    import warnings

    import numpy as np

    from exotendon.plots import _axes, design_map, paper

    def constrained_figure(nrows, ncols, *, width, height, margins=None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(width, height), layout="constrained")
        FigureCanvasAgg(fig)
        return fig, np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()

    for module in (_axes, paper, design_map):
        module.new_figure = constrained_figure
    warnings.simplefilter("ignore")


def _child_figures(results: str, mode: str) -> None:
    """Time ``plots.save_figures`` of a run's results.nc (matplotlib imported inside the timing)."""
    import inspect

    from exotendon.study import read_results

    sweep, timeseries = read_results(Path(results) / "results.nc")
    from exotendon import plots

    kwargs = {}
    if mode == "reference":
        _reference_layout()
        if "workers" in inspect.signature(plots.save_figures).parameters:
            kwargs["workers"] = 1
    with tempfile.TemporaryDirectory(prefix="exotendon-bench-fig-") as tmp:
        t0 = time.perf_counter()
        plots.save_figures(sweep, timeseries, Path(tmp) / "figures", **kwargs)
        print(json.dumps({"figures": time.perf_counter() - t0}))


# ----------------------------------------------------------------------------- the parent


def _timed(cmd: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        sys.stderr.write(res.stderr)
        raise SystemExit(f"bench_run.py: {' '.join(cmd)} failed with exit code {res.returncode}")
    return wall, res.stdout


def _stats(values: list[float]) -> str:
    return f"min {min(values):6.2f} s  median {statistics.median(values):6.2f} s"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="number of interleaved repetitions (default 3)")
    parser.add_argument("--child-stages", metavar="OUT", help=argparse.SUPPRESS)
    parser.add_argument("--child-figures", nargs=2, metavar=("RESULTS", "MODE"), help=argparse.SUPPRESS)
    parser.add_argument("extra", nargs="*", help="options passed to exotendon run")
    args = parser.parse_args(argv)
    if args.child_stages:
        _child_stages(args.child_stages, args.extra)
        return 0
    if args.child_figures:
        _child_figures(*args.child_figures)
        return 0

    py, me = sys.executable, str(Path(__file__).resolve())
    rows: dict[str, list[float]] = {}
    print("load average (1, 5, 15 min) at start:", " ".join(f"{x:.2f}" for x in os.getloadavg()),
          f"on {os.cpu_count()} cores")
    for k in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="exotendon-bench-") as tmp:
            rows.setdefault(PASS, []).append(_timed([py, "-c", "pass"])[0])
            rows.setdefault(IMPORT, []).append(_timed([py, "-c", "import exotendon"])[0])
            rows.setdefault(IMPORT_GAIT, []).append(_timed([py, "-c", "import exotendon.gait"])[0])
            cli = [py, "-m", "exotendon", "run", "--out", f"{tmp}/cli", "--quiet", *args.extra]
            rows.setdefault(CLI, []).append(_timed(cli)[0])
            wall, out = _timed([py, me, "--child-stages", f"{tmp}/api", "--", *args.extra])
            stages = json.loads(out.splitlines()[-1])
            rows.setdefault("cold run through the API, whole process", []).append(wall)
            rows.setdefault("  interpreter start-up (process - stages)", []).append(wall - sum(stages.values()))
            for stage in STAGES:
                rows.setdefault(f"  stage {stage}", []).append(stages[stage])
            for mode in ("reference", "current"):
                out = _timed([py, me, "--child-figures", f"{tmp}/api", mode])[1]
                seconds = json.loads(out.splitlines()[-1])["figures"]
                rows.setdefault(FIG_NOW if mode == "current" else FIG_REF, []).append(seconds)
        print(f"repetition {k + 1}/{args.repeat} done; load average {os.getloadavg()[0]:.2f}", flush=True)

    print(f"\ncold exotendon run {' '.join(args.extra) or '(defaults)'}: {args.repeat} interleaved repetitions")
    width = max(map(len, rows))
    for label, values in rows.items():
        print(f"{label:{width}s}  {_stats(values)}")
    med = {label: statistics.median(values) for label, values in rows.items()}
    pass_s, imp, imp_gait = med[PASS], med[IMPORT], med[IMPORT_GAIT]
    ref, now = med[FIG_REF], med[FIG_NOW]
    print("\nratios (medians, measured in this run):")
    print(f"  cold run / {TARGET_S:g} s target:                 {med[CLI] / TARGET_S:.2f}")
    print(f"  import exotendon, beyond python -c pass:      {imp - pass_s:+.3f} s ({imp / pass_s:.2f} x python -c pass)")
    print(f"  import exotendon.gait, beyond python -c pass: {imp_gait - pass_s:+.3f} s ({imp_gait / pass_s:.2f} x)")
    print(f"  figures now / reference layout:               {now / ref:.2f} ({ref:.2f} s -> {now:.2f} s)")
    print("load average (1, 5, 15 min) at end:", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
