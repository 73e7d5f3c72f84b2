"""The files of a study folder: their names, results.nc (NetCDF4 with the calibration group),
summary.csv, the parameter table, figures/ and report.html (docs/cli.md, "Outputs").

Examples
--------
>>> RESULTS_FILE, CALIBRATION_GROUP
('results.nc', 'calibration')
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Sequence

from .._json import to_jsonable
from ..errors import ExotendonError
from ..schemas import (
    DESIGN_FORMAT, DESIGN_VARIABLES, RESULTS_FORMAT, RESULTS_VARIABLES, SchemaError, check_dataset, netcdf_format_attrs,
)

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = [
    "RESULTS_FILE", "SUMMARY_JSON", "SUMMARY_CSV", "CALIBRATION_FILE", "TIMESERIES_FILE", "FIGURES_DIR",
    "REPORT_FILE", "CALIBRATION_GROUP", "DESIGN_FILE", "DESIGN_SUMMARY_JSON", "DESIGN_FIGURE", "Progress",
    "StudyFileError", "report_stage", "netcdf_ready", "write_results", "write_sweep_chunks", "read_results", "read_design", "write_csv",
    "calibration_parameter_rows", "write_figures", "to_netcdf4",
]

#: File names inside a study folder.
RESULTS_FILE = "results.nc"
SUMMARY_JSON = "summary.json"
SUMMARY_CSV = "summary.csv"
CALIBRATION_FILE = "calibration.json"
TIMESERIES_FILE = "timeseries.nc"
FIGURES_DIR = "figures"
REPORT_FILE = "report.html"
#: NetCDF group of results.nc holding the calibration time series (the root holds the sweep).
CALIBRATION_GROUP = "calibration"
#: File names of a design map folder (``exotendon design``).
DESIGN_FILE = "design.nc"
DESIGN_SUMMARY_JSON = "design_summary.json"
DESIGN_FIGURE = "design_map.png"

#: ``progress(stage, fraction)``: stage name, fraction of that stage done in [0, 1].
Progress = Callable[[str, float], None]


class StudyFileError(ExotendonError):
    """A file that is not what a study folder holds (e.g. not a results.nc)."""


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


# ----------------------------------------------------------------------------- results.nc


def netcdf_ready(ds: "xr.Dataset") -> "xr.Dataset":
    """A copy whose attrs NetCDF can store: mappings/lists → JSON text, bools → int, None dropped.

    Examples
    --------
    >>> import xarray as xr
    >>> netcdf_ready(xr.Dataset(attrs={"a": {"b": 1}, "c": True, "d": None})).attrs
    {'a': '{"b": 1}', 'c': 1}
    """

    def clean(attrs: dict) -> dict:
        out = {}
        for key, value in attrs.items():
            if value is None:
                continue
            if isinstance(value, bool):
                value = int(value)
            elif isinstance(value, (dict, list, tuple)) or hasattr(value, "items"):
                value = json.dumps(to_jsonable(value))
            elif not isinstance(value, (str, int, float)) and not hasattr(value, "dtype"):
                value = str(value)
            out[str(key)] = value
        return out

    ds = ds.copy()
    ds.attrs = clean(dict(ds.attrs))
    for name in list(ds.variables):
        ds[name].attrs = clean(dict(ds[name].attrs))
    return ds


def write_results(path: Path, sweep: "xr.Dataset", timeseries: "xr.Dataset | None", *,
                  extra_attrs: Mapping[str, str] | None = None) -> Path:
    """Write results.nc: the sweep Dataset at the root, the calibration time series in group
    :data:`CALIBRATION_GROUP`; ``extra_attrs`` (JSON texts such as the summary) on the root.

    Parameters
    ----------
    path : path
        The NetCDF4 file to write (replaced if it exists).
    sweep : xarray.Dataset
        The sweep result (docs/architecture.md, "Sweep result schema"; SI units in ``attrs``).
    timeseries : xarray.Dataset or None
        The calibration time series, or None for no ``calibration`` group.
    extra_attrs : mapping of str to str, optional
        More root attributes, e.g. ``summary_json``.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    root = netcdf_ready(sweep)
    root.attrs.update(extra_attrs or {})
    root.attrs.update(netcdf_format_attrs(RESULTS_FORMAT))
    to_netcdf4(root, path, mode="w")
    if timeseries is not None:
        to_netcdf4(netcdf_ready(timeseries), path, mode="a", group=CALIBRATION_GROUP)
    return Path(path)


def to_netcdf4(ds: "xr.Dataset", path: Path, *, mode: str = "w", group: str | None = None) -> None:
    """``ds.to_netcdf(path, mode=mode, group=group, engine="netcdf4")`` for a Dataset of NumPy
    arrays, the same file, without the look-up of a dask scheduler that ``to_netcdf`` makes
    before it writes: it imports dask and dask.distributed when they are installed (0.3 s of a
    cold ``exotendon run``, for arrays that are never dask arrays here).

    Examples
    --------
    >>> import tempfile, xarray as xr
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     to_netcdf4(xr.Dataset({"a": ("x", [1.0, 2.0])}), Path(tmp) / "a.nc")
    ...     xr.load_dataset(Path(tmp) / "a.nc")["a"].values.tolist()
    [1.0, 2.0]
    """
    from xarray.backends import NetCDF4DataStore
    from xarray.backends.locks import HDF5_LOCK, NETCDFC_LOCK, combine_locks

    # the lock xarray's netCDF4 backend takes for NETCDF4 files (without the dask write lock)
    store = NetCDF4DataStore.open(str(path), mode=mode, group=group, lock=combine_locks([NETCDFC_LOCK, HDF5_LOCK]))
    try:
        ds.dump_to_store(store, unlimited_dims=ds.encoding.get("unlimited_dims"))
    finally:
        store.close()


def write_sweep_chunks(path: Path, chunks: Any, timeseries: "xr.Dataset | None" = None, *,
                       extra_attrs: Mapping[str, str] | None = None) -> Path:
    """Stream a sweep computed in chunks (:class:`exotendon.stiffness_sweep.SweepChunks`) to a
    NetCDF4 file, the layout of :func:`write_results`, holding one chunk in memory at a time
    (issue 13: a grid too large for memory is written, not refused).

    The first chunk creates the file with an unlimited ``stiffness`` dimension; each later chunk
    is appended along it; the continuous optimum and the attributes are written last.
    ``xarray.open_dataset(path)`` then reads it lazily (what :func:`read_results` does).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    import netCDF4
    import numpy as np
    import xarray as xr

    created = False
    for where, part in chunks:
        if not created:
            first = netcdf_ready(part)
            first.attrs = {}
            first.encoding["unlimited_dims"] = {"stiffness"}
            to_netcdf4(first, path, mode="w")
            created = True
            continue
        with netCDF4.Dataset(path, "a") as nc:
            for name, var in part.variables.items():
                if var.dims[:1] == ("stiffness",):
                    values = np.asarray(var.values)
                    nc.variables[name][where.start:where.stop] = (values.astype("i1") if values.dtype == bool
                                                                 else values)
    if not created:
        raise StudyFileError(f"{path}: the sweep has no stiffness; expected at least one chunk")
    optimum = netcdf_ready(xr.Dataset(chunks.finish()))
    attrs = netcdf_ready(xr.Dataset(attrs=chunks.attrs())).attrs
    attrs.update(extra_attrs or {})
    attrs.update(netcdf_format_attrs(RESULTS_FORMAT))
    with netCDF4.Dataset(path, "a") as nc:
        for name, var in optimum.variables.items():
            nc.variables[name].assignValue(float(var.values))
            for key, value in var.attrs.items():
                nc.variables[name].setncattr(key, value)
        nc.setncatts(attrs)
    if timeseries is not None:
        to_netcdf4(netcdf_ready(timeseries), path, mode="a", group=CALIBRATION_GROUP)
    return Path(path)


def read_results(path: Path) -> tuple["xr.Dataset", "xr.Dataset | None"]:
    """Read results.nc back: ``(sweep, timeseries or None)``.

    Raises
    ------
    StudyFileError
        ``path`` is missing or is not a results.nc of ``exotendon run`` (the message names it).
    """
    import xarray as xr

    path = Path(path)
    sweep = _read_netcdf(path, "results")
    try:
        check_dataset(path, sweep, RESULTS_FORMAT, RESULTS_VARIABLES, "a results.nc of exotendon run")
    except SchemaError as exc:
        raise StudyFileError(str(exc)) from None
    try:
        timeseries = xr.load_dataset(path, group=CALIBRATION_GROUP, engine="netcdf4")
    except (OSError, ValueError, KeyError):
        timeseries = None
    return sweep, timeseries


def _read_netcdf(path: Path, kind: str) -> "xr.Dataset":
    """The root group of a NetCDF file ``path`` (a regular file; its kind named in messages)."""
    import xarray as xr

    from .._files import refuse_special_file

    if not path.is_file():
        refuse_special_file(path, f"{kind}.nc file")
        raise StudyFileError(f"{path}: no such {kind} file")
    try:
        return xr.load_dataset(path, engine="netcdf4")
    except (OSError, ValueError, RuntimeError, KeyError) as exc:
        raise StudyFileError(
            f"{path}: cannot read as NetCDF ({_one_line(exc)}); expected a {kind}.nc of exotendon"
            + (" run" if kind == "results" else " design")
        ) from None


def read_design(path: Path) -> "xr.Dataset":
    """Read design.nc back (``exotendon design``), checked against its schema
    (:data:`exotendon.schemas.DESIGN_VARIABLES`, format attributes).

    Raises
    ------
    StudyFileError, exotendon.schemas.SchemaError
        ``path`` is missing or is not a design.nc of ``exotendon design`` (the message names it).
    """
    path = Path(path)
    ds = _read_netcdf(path, "design")
    try:
        check_dataset(path, ds, DESIGN_FORMAT, DESIGN_VARIABLES, "a design.nc of exotendon design")
    except SchemaError as exc:
        raise StudyFileError(str(exc)) from None
    return ds


def write_csv(path: Path, rows: list[dict[str, float]], columns: Sequence[str]) -> None:
    """A CSV file of ``rows`` with the header ``columns`` (floats written with ``repr``: exact)."""
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(columns))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})


def calibration_parameter_rows(calibration: Any) -> list[dict[str, Any]]:
    """Parameter table of a calibration (``report.parameter_rows`` of its muscles, geometry,
    step-H parameters and settings); muscle values changed by the calibration (force scales,
    optimal fiber lengths, tendon slack lengths) are marked as fitted, with the literature
    starting value (``Calibration.start_muscles``) beside their source."""
    from ..report import parameter_rows

    rows = parameter_rows(
        ("muscles", getattr(calibration, "muscles", None)),
        ("geometry", getattr(calibration, "geometry", None)),
        ("step_h", getattr(calibration, "step_h", None)),
        ("settings", getattr(calibration, "settings", None)),
    )
    start = getattr(calibration, "start_muscles", None)
    if start is not None:
        start_rows = {(r["group"], r["name"]): r for r in parameter_rows(("muscles", start))}
        for row in rows:
            ref = start_rows.get((row["group"], row["name"]))
            if ref is not None and ref["value"] != row["value"]:
                shown = f"{ref['value']:.4g}" if isinstance(ref["value"], float) else str(ref["value"])
                row["source"] = f"fitted by the calibration (start value {shown} {row['unit']}); {ref['source']}"
    return rows

# ----------------------------------------------------------------------------- figures and report


def report_stage(progress: Optional[Progress], name: str, fraction: float) -> None:
    """Call ``progress(name, fraction)`` when there is a callback."""
    if progress is not None:
        progress(name, fraction)


def write_figures(folder: Path, sweep: "xr.Dataset", timeseries: "xr.Dataset | None", summary: Mapping[str, Any],
                  parameters: list, *, report: bool = True, progress: Optional[Progress] = None,
                  design: "xr.Dataset | None" = None, pool: Any = None) -> None:
    """Draw ``folder/figures/fig04…fig13.png`` and, with ``report``, write ``folder/report.html``
    (the interactive page of the sweep, the ``summary`` numbers and the ``parameters`` table;
    docs/report.md).

    Parameters
    ----------
    folder : path
        An existing folder; ``figures/`` is created in it.
    sweep, timeseries : xarray.Dataset
        The sweep result and the calibration time series (None: figures 4 and 5 and the
        report's calibration charts are skipped).
    summary : mapping
        summary.json (:func:`exotendon.report.build_summary`).
    parameters : list of dict
        The parameter table (:func:`calibration_parameter_rows`).
    report : bool
        Also write report.html.
    progress : callable, optional
        ``progress(stage, fraction)``, called at the start (0) and end (1) of each stage.
    design : xarray.Dataset, optional
        A design map (:func:`exotendon.design.design_map`) for the report's heat map.
    pool : exotendon.plots.FigureWorkers, optional
        The run's figure process, which draws the figures (``plots.save_figures(pool=...)``).
    """
    from .. import plots
    from ..report import extra_sections, render_report, report_payload

    report_stage(progress, "Drawing figures 4-13", 0.0)
    plots.save_figures(sweep, timeseries, Path(folder) / FIGURES_DIR, pool=pool)
    report_stage(progress, "Drawing figures 4-13", 1.0)
    if report:
        report_stage(progress, "Writing report.html", 0.0)
        payload = report_payload(sweep, summary, timeseries=timeseries, design=design)
        text = render_report(summary, payload, parameters=parameters,
                             sections=extra_sections(sweep, summary, timeseries))
        (Path(folder) / REPORT_FILE).write_text(text, encoding="utf-8")
        report_stage(progress, "Writing report.html", 1.0)
