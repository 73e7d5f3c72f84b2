"""Cold ``exotendon run`` on the built-in default data: total wall time and where it goes.

Each repetition runs, interleaved, in fresh Python processes (nothing imported, no font cache
in memory):

- ``python -c pass`` (the interpreter's own start-up: the reference of the import times),
  ``python -c "import exotendon"`` and ``python -c "import exotendon.gait"``;
- the command line itself, ``python -m exotendon run --out DIR --quiet [extra options]``;
- the same study staged through the API in one process, as the command line runs it, timed by
  stage: **import** (the command line's modules and the settings, ``exotendon.cli`` +
  ``StudySettings()``), **read** (the start of the figure process, ``study.figure_workers``, and
  the gait data), **calibrate**, **sweep**, **summary** (``Study.from_results``), **write**
  (calibration.json, results.nc, summary.json/csv, while the figure process draws), **figures**
  (the wait for figures/*.png) and **report** (report.html); the imports a stage needs first are
  timed in that stage. The CPU time of the figure process (its start-up, which overlaps the
  calibration, and its drawing) counts in **figures**, where it is reaped;
- the figures alone (``plots.save_figures`` of the results.nc just written, matplotlib imported
  cold) three times: as drawn now, with the reference layout of the previous implementation
  (matplotlib's constrained layout, one figure after the other), and by a figure process
  (``plots.FigureWorkers``) started 1.5 s before, as a run starts it before it calibrates (its
  wall time is the wait for the figures; its CPU time includes the process's start-up).

It prints min and median over the repetitions of every line, and the ratios: the cold run
against the 5 s target, ``import exotendon`` against ``python -c pass``, and the figures now
against the reference layout. Absolute times drift on a shared machine; the ratios are measured
in the same run. Extra arguments go to ``exotendon run`` (e.g. ``--stiffness 0:1000:100``).

Usage::

    python benchmarks/bench_run.py [--repeat N] [--figure-process auto|on|off] [-- extra exotendon run options]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 5.0  # cold `exotendon run` on 2 cores (issue 13)
CALIBRATION_TARGET_S = 1.5  # the default calibration (issue 13, item 3)
PASS, IMPORT, IMPORT_GAIT = "python -c pass", "python -c 'import exotendon'", "python -c 'import exotendon.gait'"
CLI = "cold exotendon run (command line)"
API, REST = "cold run through the API, whole process", "  start-up and exit (process - stages)"
FIG_NOW, FIG_REF = "figures alone, now", "figures alone, reference (constrained layout, serial)"
FIG_WARM = "figures alone, by a figure process started 1.5 s before"
WARM_S = 1.5  # how long before the figures the process is started (the calibration's target time)
STAGES = ("import", "read", "calibrate", "sweep", "summary", "write", "figures", "report")


# ----------------------------------------------------------------------------- in the child processes


def _child_stages(out: str, extra: list[str], mode: str = "auto") -> None:
    """The study of ``exotendon run [extra]`` through the API, timed stage by stage (JSON on stdout)."""
    t = {"start": time.perf_counter()}
    c = {"start": _cpu()}
    import exotendon.cli  # noqa: F401  (what the command loads before it starts)
    from exotendon.config import StudySettings

    settings = StudySettings()
    if extra:
        settings = _settings_of(extra)
    t["import"], c["import"] = time.perf_counter(), _cpu()
    import exotendon.study
    from exotendon.study import Study, load_data

    folder = Path(out)
    folder.mkdir(parents=True)
    with _figure_workers(exotendon.study, settings, mode) as figures:  # as `exotendon run` does
        process = bool(getattr(figures, "running", False))
        gait = load_data(settings)
        t["read"], c["read"] = time.perf_counter(), _cpu()
        from exotendon.calibration import calibrate

        calibration = calibrate(gait, settings.calibration, model=settings.model)
        t["calibrate"], c["calibrate"] = time.perf_counter(), _cpu()
        if figures is not None:  # as `exotendon run` does: figures 4 and 5 drawn during the sweep
            figures.start(None, calibration.timeseries, folder / "figures")
        from exotendon.stiffness_sweep import sweep

        result = sweep(calibration, settings.sweep, spring=settings.spring)
        t["sweep"], c["sweep"] = time.perf_counter(), _cpu()
        study = Study.from_results(calibration, result, settings, gait)
        t["summary"], c["summary"] = time.perf_counter(), _cpu()
        marks: dict[tuple[str, float], tuple[float, float]] = {}

        def progress(stage: str, fraction: float) -> None:
            if figures is not None and stage.startswith("Drawing") and fraction == 1.0:
                figures.close()  # done drawing: reaped now, so that its CPU time counts in this stage
            marks.setdefault((stage.split()[0], fraction), (time.perf_counter(), _cpu()))

        study.write(folder, progress=progress, **({} if figures is None else {"figures": figures}))
    end = (time.perf_counter(), _cpu())
    (t["write"], c["write"]) = marks.get(("Drawing", 0.0), end)
    (t["figures"], c["figures"]) = marks.get(("Drawing", 1.0), end)
    (t["report"], c["report"]) = end
    times, previous = {"figure process": process}, "start"
    for stage in STAGES:
        times[stage] = t[stage] - t[previous]
        times[f"{stage} cpu"] = c[stage] - c[previous]
        previous = stage
    print(json.dumps(times), flush=True)
    import gc
    import inspect

    if "gc.freeze()" in inspect.getsource(exotendon.cli.main):  # as the command line does before it exits
        gc.freeze()


def _figure_workers(study_module, settings, mode: str):
    """``exotendon.study.figure_workers(settings)``, the figure process ``exotendon run`` starts
    before it calibrates (``mode`` "auto"; "on"/"off": started or not, whatever that would do; a
    null context in a version without it)."""
    import contextlib

    start = getattr(study_module, "figure_workers", None)
    if start is None or mode == "off":
        return contextlib.nullcontext()
    if mode == "on":
        from exotendon.plots import FigureWorkers

        return FigureWorkers(start=True)
    return start(settings)


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (the forked figure workers)."""
    return time.process_time() + _children_cpu()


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
    c_start = _cpu()
    if mode == "process":  # started, then left to get ready while a run would calibrate
        if not hasattr(plots, "FigureWorkers"):  # a version without it
            print(json.dumps({}))
            return
        kwargs["pool"] = plots.FigureWorkers(start=True)
        time.sleep(WARM_S)
    with tempfile.TemporaryDirectory(prefix="exotendon-bench-fig-") as tmp:
        t0, c0 = time.perf_counter(), _cpu()
        plots.save_figures(sweep, timeseries, Path(tmp) / "figures", **kwargs)
        t1 = time.perf_counter()
        if "pool" in kwargs:  # its CPU time, start-up included, counts once it is reaped
            kwargs["pool"].close()
            c0 = c_start
        print(json.dumps({"figures": t1 - t0, "figures cpu": _cpu() - c0}))


# ----------------------------------------------------------------------------- the parent


def _children_cpu() -> float:
    """CPU seconds (user + system) of the finished child processes of this one (and theirs)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _timed(cmd: list[str], cpu: dict[str, list[float]] | None = None, label: str = "") -> tuple[float, str]:
    """Run ``cmd``; its wall time and stdout (and its CPU time appended to ``cpu[label]``)."""
    c0, t0 = _children_cpu(), time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if cpu is not None:
        cpu.setdefault(label, []).append(_children_cpu() - c0)
    if res.returncode != 0:
        sys.stderr.write(res.stderr)
        raise SystemExit(f"bench_run.py: {' '.join(cmd)} failed with exit code {res.returncode}")
    return wall, res.stdout


def _stats(values: list[float]) -> str:
    return f"min {min(values):6.2f} s  median {statistics.median(values):6.2f} s"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="number of interleaved repetitions (default 3)")
    parser.add_argument("--figure-process", choices=("auto", "on", "off"), default="auto",
                        help="the figure process of the staged run: started as `exotendon run` does "
                             "(auto, default), always (on) or never (off)")
    parser.add_argument("--child-stages", metavar="OUT", help=argparse.SUPPRESS)
    parser.add_argument("--child-figures", nargs=2, metavar=("RESULTS", "MODE"), help=argparse.SUPPRESS)
    parser.add_argument("extra", nargs="*", help="options passed to exotendon run")
    args = parser.parse_args(argv)
    if args.child_stages:
        _child_stages(args.child_stages, args.extra, args.figure_process)
        return 0
    if args.child_figures:
        _child_figures(*args.child_figures)
        return 0

    py, me = sys.executable, str(Path(__file__).resolve())
    rows: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    processes = 0
    forks = sys.platform.startswith("linux")  # the figure process is forked
    print("load average (1, 5, 15 min) at start:", " ".join(f"{x:.2f}" for x in os.getloadavg()),
          f"on {os.cpu_count()} cores")
    for k in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="exotendon-bench-") as tmp:
            rows.setdefault(PASS, []).append(_timed([py, "-c", "pass"])[0])
            rows.setdefault(IMPORT, []).append(_timed([py, "-c", "import exotendon"])[0])
            rows.setdefault(IMPORT_GAIT, []).append(_timed([py, "-c", "import exotendon.gait"])[0])
            cli = [py, "-m", "exotendon", "run", "--out", f"{tmp}/cli", "--quiet", *args.extra]
            rows.setdefault(CLI, []).append(_timed(cli, cpu, CLI)[0])
            wall, out = _timed([py, me, "--child-stages", f"{tmp}/api", "--figure-process", args.figure_process,
                                "--", *args.extra], cpu, API)
            stages = json.loads(out.splitlines()[-1])
            processes += bool(stages.get("figure process"))
            rows.setdefault(API, []).append(wall)
            rows.setdefault(REST, []).append(wall - sum(stages[s] for s in STAGES))
            cpu.setdefault(REST, []).append(cpu[API][-1] - sum(stages[f"{s} cpu"] for s in STAGES))
            for stage in STAGES:
                rows.setdefault(f"  stage {stage}", []).append(stages[stage])
                cpu.setdefault(f"  stage {stage}", []).append(stages[f"{stage} cpu"])
            for mode, label in (("reference", FIG_REF), ("current", FIG_NOW), ("process", FIG_WARM)):
                if mode == "process" and not forks:
                    continue
                out = _timed([py, me, "--child-figures", f"{tmp}/api", mode])[1]
                if not json.loads(out.splitlines()[-1]):
                    continue
                seconds = json.loads(out.splitlines()[-1])
                rows.setdefault(label, []).append(seconds["figures"])
                cpu.setdefault(label, []).append(seconds["figures cpu"])
        print(f"repetition {k + 1}/{args.repeat} done; load average {os.getloadavg()[0]:.2f}", flush=True)

    print(f"\ncold exotendon run {' '.join(args.extra) or '(defaults)'}: {args.repeat} interleaved repetitions; "
          f"the staged run's figure process ({args.figure_process}) started in {processes} of them")
    width = max(map(len, rows))
    print(f"{'':{width}s}  {'wall':^30s}  {'CPU (process + its children)':^30s}")
    for label, values in rows.items():
        print(f"{label:{width}s}  {_stats(values)}  " + (_stats(cpu[label]) if label in cpu else ""))
    med = {label: statistics.median(values) for label, values in rows.items()}
    pass_s, imp, imp_gait = med[PASS], med[IMPORT], med[IMPORT_GAIT]
    ref, now = med[FIG_REF], med[FIG_NOW]
    ref_cpu, now_cpu = statistics.median(cpu[FIG_REF]), statistics.median(cpu[FIG_NOW])
    print("\nratios (medians, measured in this run):")
    print(f"  cold run / {TARGET_S:g} s target:                 {med[CLI] / TARGET_S:.2f}")
    projected = statistics.median(w - c + CALIBRATION_TARGET_S for w, c in zip(rows[API], rows["  stage calibrate"]))
    print(f"  staged run with the calibration at its {CALIBRATION_TARGET_S:g} s target (projected: whole process "
          f"- calibrate stage + {CALIBRATION_TARGET_S:g} s): {projected:.2f} s = {projected / TARGET_S:.2f} x target")
    print(f"  import exotendon, beyond python -c pass:      {imp - pass_s:+.3f} s ({imp / pass_s:.2f} x python -c pass)")
    print(f"  import exotendon.gait, beyond python -c pass: {imp_gait - pass_s:+.3f} s ({imp_gait / pass_s:.2f} x)")
    print(f"  figures now / reference layout, wall:         {now / ref:.2f} ({ref:.2f} s -> {now:.2f} s)")
    print(f"  figures now / reference layout, CPU:          {now_cpu / ref_cpu:.2f} ({ref_cpu:.2f} s -> {now_cpu:.2f} s)")
    if FIG_WARM in med:
        warm = med[FIG_WARM]
        print(f"  figures by a started process / now, wall:     {warm / now:.2f} ({now:.2f} s -> {warm:.2f} s; "
              f"its CPU, start-up included: {statistics.median(cpu[FIG_WARM]):.2f} s)")
    print("load average (1, 5, 15 min) at end:", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
