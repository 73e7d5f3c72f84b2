"""The ``exotendon population`` and ``exotendon sensitivity`` commands and ``exotendon design
--robust`` (docs/population.md), registered on the typer app of :mod:`exotendon.cli` by
:func:`register`. A thin shell, like the rest of the command line: it reads the settings
(``[population]``, ``[sensitivity]``, ``[cluster]``), calls :func:`exotendon.population.run_population`
or :func:`exotendon.global_sensitivity.run_sensitivity` with a rich progress bar, and writes the
results.

The per-item results go to a Zarr store *beside* the output folder (``--store``, default
``<out>.zarr``) as they finish, so an interrupted run is resumed by running the same command
again; the output folder itself (a NetCDF copy of the results, a summary JSON, the figure) is
staged and renamed at the end, like every other output folder.

Examples
--------
>>> from exotendon.cli import main
>>> main(["population", "--subjects", "4", "--workers", "2", "--out", "pop"])  # doctest: +SKIP
0
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any, Optional

import typer

from ._files import StagedFolder
from .cli_guards import CliInputError, user_path
from .cli_options import CONFIG as _CONFIG, FORCE as _FORCE, QUIET as _QUIET
from .cli_progress import ProgressDisplay

__all__ = ["register", "robust_design_command", "POPULATION_FILE", "POPULATION_SUMMARY", "SENSITIVITY_FILE",
           "SENSITIVITY_SUMMARY", "ROBUST_SUMMARY", "ROBUST", "POPULATION", "QUANTILE"]

POPULATION_FILE, POPULATION_SUMMARY = "population.nc", "population_summary.json"
SENSITIVITY_FILE, SENSITIVITY_SUMMARY = "sensitivity.nc", "sensitivity_summary.json"
ROBUST_SUMMARY = "robust_design.json"

#: Options of ``exotendon design`` for the robust design (used by :mod:`exotendon.cli`).
ROBUST = typer.Option(False, "--robust", help="Robust design over a virtual population (docs/population.md).")
POPULATION = typer.Option(None, "--population", metavar="DIR",
                          help="With --robust: a folder written by `exotendon population` (default: run one).")
QUANTILE = typer.Option(None, "--quantile", help="With --robust: maximize this quantile of the saving (default: the mean).")

_SCHEDULER = typer.Option(None, "--scheduler", metavar="ADDRESS", help="An existing dask scheduler ([cluster] scheduler).")
_WORKERS = typer.Option(None, "--workers", help="LocalCluster worker processes ([cluster] n_workers; 0: one per core).")
_STORE = typer.Option(None, "--store", help="Zarr store of the per-item results (default: <out>.zarr; resumed when it exists).")


def _settings(config: Optional[Path], scheduler: Optional[str], workers: Optional[int]) -> Any:
    import dataclasses

    from .config import StudySettings, load_settings

    cfg = StudySettings() if config is None else load_settings(user_path(config))
    cluster = cfg.cluster
    try:
        if scheduler is not None:
            cluster = dataclasses.replace(cluster, scheduler=scheduler, serial=False)
        if workers is not None:
            cluster = dataclasses.replace(cluster, n_workers=int(workers))
    except Exception as exc:  # the settings classes' ParameterError, in terms of the flag
        raise CliInputError(f"--scheduler/--workers: {' '.join(str(exc).split())}") from None
    return dataclasses.replace(cfg, cluster=cluster)


def _console() -> Any:
    from rich.console import Console

    return Console(file=sys.stdout)


def _counter(progress: ProgressDisplay, description: str) -> Any:
    """A ``progress(done, total)`` callback drawing one rich bar (None without a display)."""
    bar = progress.stages()
    if bar is None:
        return None
    return lambda done, total: bar(f"{description} ({done}/{total})" if done < total else description,
                                   done / max(total, 1))


def _store(out: Path, store: Optional[Path]) -> Path:
    return user_path(store) if store is not None else out.with_name(out.name + ".zarr")


def _write_json(path: Path, data: Any) -> None:
    from ._json import to_jsonable

    path.write_text(json.dumps(to_jsonable(data), indent=1) + "\n")


def _report(folder: Path, uncertainty: dict, figure: Path, title: str) -> None:
    """report.html: the report's uncertainty section and the figure (self-contained)."""
    import base64
    import html

    from .population.report import uncertainty_section

    image = base64.b64encode(figure.read_bytes()).decode("ascii")
    (folder / "report.html").write_text(
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title></head><body>"
        f"<h1>{html.escape(title)}</h1>{uncertainty_section(uncertainty)}"
        f"<figure><img alt='figure' style='max-width:100%' src='data:image/png;base64,{image}'></figure></body></html>\n")


def _population(cfg: Any, out: Path, store: Path, progress: ProgressDisplay) -> Any:
    from .population import run_population

    return run_population(cfg.population, store=store, cluster=cfg.cluster, model=cfg.model,
                          progress=_counter(progress, f"Evaluating {cfg.population.subjects} virtual subjects"))


def _write_population(folder: Path, ds: Any, quantile: Optional[float]) -> dict:
    from .population import summarize
    from .population.plots import figure_population

    ds.to_netcdf(folder / POPULATION_FILE)
    summary = summarize(ds, quantile)
    _write_json(folder / POPULATION_SUMMARY, summary)
    (folder / "figures").mkdir()
    figure_population(ds, quantile).savefig(folder / "figures" / "population.png", dpi=110)
    _report(folder, {"population": summary}, folder / "figures" / "population.png", "exotendon virtual population")
    return summary


def _check_quantile(quantile: Optional[float]) -> None:
    if quantile is not None and not 0.0 < quantile < 1.0:
        raise CliInputError(f"--quantile {quantile:g}: expected a number between 0 and 1")


def robust_design_command(*, population: Optional[Path], quantile: Optional[float], out: Path, config: Optional[Path],
                          quiet: bool, force: bool) -> None:
    """``exotendon design --robust``: the robust design of a population folder (or of a new
    population run with the ``[population]`` settings) into ``out``."""
    import xarray as xr

    from .population import robust_design, summarize
    from .population.plots import figure_population

    _check_quantile(quantile)
    cfg = _settings(config, None, None)
    population = user_path(population)
    if population is not None and not (population / POPULATION_FILE).is_file():
        raise CliInputError(f"--population {population}: no {POPULATION_FILE} there; expected a folder written by "
                            "exotendon population")
    out = user_path(out)
    t0 = time.perf_counter()
    with StagedFolder(out, force, label="--out", overwrite_hint="use --force to replace it") as tmp, \
            ProgressDisplay(quiet, _console) as progress:
        if population is None:
            ds = _population(cfg, out, _store(out, None), progress)
        else:
            with xr.open_dataset(population / POPULATION_FILE) as opened:
                ds = opened.load()
        design = robust_design(ds, quantile)
        summary = {"robust_design": design.as_dict(), "population": summarize(ds, quantile)}
        _write_json(tmp / ROBUST_SUMMARY, summary)
        (tmp / "figures").mkdir()
        figure_population(ds, quantile).savefig(tmp / "figures" / "robust_design.png", dpi=110)
    d = design.as_dict()
    progress.done(f"Robust design ({d['objective']} saving over {d['subjects']} subjects): J = "
                  f"{d['stiffness_nm_per_rad']:.0f} N·m/rad, θe = {d['engagement_angle_deg']:.0f}°, "
                  f"{d['objective_value_percent']:.2f} % saving; costs energy for "
                  f"{100 * d['risk_costs_energy']:.0f} % of users; wrote {out} in {time.perf_counter() - t0:.1f} s")


def register(app: typer.Typer) -> None:
    """Add ``population`` and ``sensitivity`` to the command line ``app``."""

    @app.command("population")
    def population(
        subjects: Optional[int] = typer.Option(None, "--subjects", help="Number of virtual subjects ([population] subjects)."),
        data_folder: Optional[Path] = typer.Option(None, "--data-folder", help="The shared datasets' folder ([population] data_folder)."),
        config: Optional[Path] = _CONFIG,
        out: Path = typer.Option(Path("exotendon-population"), "--out", help="Output folder."),
        store: Optional[Path] = _STORE,
        scheduler: Optional[str] = _SCHEDULER,
        workers: Optional[int] = _WORKERS,
        quantile: Optional[float] = typer.Option(None, "--quantile", help="Robust design of this quantile of the saving (default: the mean)."),
        quiet: bool = _QUIET,
        force: bool = _FORCE,
    ) -> None:
        """Calibrate and map a virtual population on dask: population.nc, population_summary.json, figures/population.png."""
        import dataclasses

        _check_quantile(quantile)
        cfg = _settings(config, scheduler, workers)
        changes: dict[str, Any] = {}
        if subjects is not None:
            changes["subjects"] = subjects
        if data_folder is not None:
            changes["data_folder"] = user_path(data_folder)
        try:
            cfg = dataclasses.replace(cfg, population=dataclasses.replace(cfg.population, **changes))
        except Exception as exc:
            raise CliInputError(f"--subjects/--data-folder: {' '.join(str(exc).split())}") from None
        if cfg.population.data_folder is not None and not Path(cfg.population.data_folder).is_dir():
            raise CliInputError(f"{cfg.population.data_folder}: no such data folder")
        out = user_path(out)
        t0 = time.perf_counter()
        with StagedFolder(out, force, label="--out", overwrite_hint="use --force to replace it") as tmp, \
                ProgressDisplay(quiet, _console) as progress:
            ds = _population(cfg, out, _store(out, store), progress)
            summary = _write_population(tmp, ds, quantile)
        j, s, r = summary["optimal_stiffness_nm_per_rad"], summary["saving_at_optimum_percent"], summary["robust_design"]
        progress.done(f"{summary['evaluated']} of {summary['subjects']} subjects: J* median {j.get('q50', float('nan')):.1f} "
                      f"N·m/rad, saving median {s.get('q50', float('nan')):.2f} %; robust design J = "
                      f"{r['stiffness_nm_per_rad']:.0f} N·m/rad, θe = {r['engagement_angle_deg']:.0f}° "
                      f"(risk {100 * r['risk_costs_energy']:.0f} %); wrote {out} in {time.perf_counter() - t0:.1f} s")

    @app.command("sensitivity")
    def sensitivity(
        base_samples: Optional[int] = typer.Option(None, "--base-samples", help="Saltelli base samples N ([sensitivity] base_samples)."),
        config: Optional[Path] = _CONFIG,
        out: Path = typer.Option(Path("exotendon-sensitivity"), "--out", help="Output folder."),
        store: Optional[Path] = _STORE,
        scheduler: Optional[str] = _SCHEDULER,
        workers: Optional[int] = _WORKERS,
        quiet: bool = _QUIET,
        force: bool = _FORCE,
    ) -> None:
        """Sobol indices of J*, the saving and each muscle's energy change (the default study): sensitivity.nc, sensitivity_summary.json, figures/sensitivity.png."""
        import dataclasses

        from .calibration import calibrate
        from .global_sensitivity import run_sensitivity, top_inputs
        from .global_sensitivity.plots import figure_sensitivity
        from .study import load_data

        cfg = _settings(config, scheduler, workers)
        if base_samples is not None:
            try:
                cfg = dataclasses.replace(cfg, sensitivity=dataclasses.replace(cfg.sensitivity, base_samples=base_samples))
            except Exception as exc:
                raise CliInputError(f"--base-samples {base_samples}: {' '.join(str(exc).split())}") from None
        out = user_path(out)
        t0 = time.perf_counter()
        with StagedFolder(out, force, label="--out", overwrite_hint="use --force to replace it") as tmp, \
                ProgressDisplay(quiet, _console) as progress:
            with progress.stage("Calibrating the default study") as report:
                calibration = calibrate(load_data(cfg), cfg.calibration, model=cfg.model, **progress.api_kwargs(report))
            n = cfg.sensitivity.base_samples
            ds = run_sensitivity(calibration, cfg.sensitivity, store=_store(out, store), cluster=cfg.cluster,
                                 progress=_counter(progress, f"Evaluating the Saltelli sample (N = {n})"))
            ds.attrs["wall_time_s"] = time.perf_counter() - t0
            ds.drop_vars(["input_source"]).to_netcdf(tmp / SENSITIVITY_FILE)
            summary = {str(o): top_inputs(ds, str(o), n=len(ds["input"])) for o in ds["output"].values}
            summary = {"base_samples": n, "evaluations": int(ds.sizes["sample"]), "failed": ds.attrs["n_failed"],
                       "first_order_le_total_within_intervals": bool(ds["consistent"].all()),
                       "nominal_optimal_stiffness_nm_per_rad": ds.attrs["nominal_optimal_stiffness"],
                       "fixed_stiffness_nm_per_rad": ds.attrs["fixed_stiffness"], "indices": summary}
            _write_json(tmp / SENSITIVITY_SUMMARY, summary)
            (tmp / "figures").mkdir()
            figure_sensitivity(ds).savefig(tmp / "figures" / "sensitivity.png", dpi=110)
            _report(tmp, {"sensitivity": summary}, tmp / "figures" / "sensitivity.png", "exotendon global sensitivity")
        top = ", ".join(f"{r['input']} (ST {r['ST']:.2f})" for r in top_inputs(ds, "optimal_stiffness"))
        progress.done(f"{ds.sizes['sample']} evaluations; J* is most sensitive to {top}; wrote {out} in "
                      f"{time.perf_counter() - t0:.1f} s")
