"""Run many independent evaluations on dask.distributed and stream them to a Zarr store
(docs/population.md, "Running on a cluster").

A run is a list of items (virtual subjects, or rows of a Saltelli sample) cut into *blocks* of
consecutive items. Each block is one task: ``evaluate(items, *args)`` returns an
:class:`xarray.Dataset` with the block's items along ``dim``. The client writes every finished
block into its region of the store as soon as it arrives, then marks it ``done``; so an
interrupted run keeps what finished and a rerun computes only the rest. Every item's result
depends on the item alone (its own seed), never on the order the blocks finish in, so a resumed
run gives the same Dataset as an uninterrupted one (tests/unit/test_population.py).

Where the tasks run (:class:`ClusterSettings`, TOML ``[cluster]``):

* ``scheduler`` empty: a :class:`distributed.LocalCluster` on this machine (``n_workers``
  processes, default one per core, one thread each), started and closed by the run;
* ``scheduler = "tcp://host:8786"`` (CLI ``--scheduler ADDRESS``): an existing cluster; the
  same code submits the same tasks to it;
* ``serial = true`` (tests, the benchmark's baseline): in this process, block by block.

A task whose worker dies is rescheduled by the scheduler, and any task that raises is retried
``retries`` times; an item that fails for its own reasons (e.g. a calibration error) is not an
exception here: ``evaluate`` records it in the item's ``error`` text and the run goes on.

Examples
--------
>>> import numpy as np, xarray as xr
>>> def square(items):
...     x = np.asarray(items, dtype=float)
...     return xr.Dataset({"y": ("item", x**2), "error": ("item", np.full(x.size, "", dtype="<U8"))})
>>> template = xr.Dataset({"y": ("item", np.full(4, np.nan)), "error": ("item", np.full(4, "", dtype="<U8"))})
>>> ds = run_blocks("squares.zarr", template, list(range(4)), square, block_size=2,
...                 settings=ClusterSettings(serial=True))  # doctest: +SKIP
>>> ds["y"].values.tolist()  # doctest: +SKIP
[0.0, 1.0, 4.0, 9.0]
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shutil
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._fields import check_fields, custom, flag, integer
from .errors import ExotendonError, ParameterError

if TYPE_CHECKING:  # the annotations only
    import xarray as xr

__all__ = ["ClusterSettings", "StoreMismatchError", "open_client", "run_blocks", "read_store", "DONE",
           "FINGERPRINT_ATTR", "ERROR_WIDTH", "error_text"]

#: Name of the per-item completion flag in a store.
DONE = "done"
#: Store attribute holding the JSON fingerprint of the run (what was asked); a store made for
#: another run is not resumed.
FINGERPRINT_ATTR = "run_fingerprint"

Progress = Callable[[int, int], None]

#: Width of the error text a store records for an item that failed (characters).
ERROR_WIDTH = 200


def error_text(exc: BaseException) -> str:
    r"""The one-line record of a failed item: ``"Type: message"``, cut to :data:`ERROR_WIDTH`.

    Examples
    --------
    >>> error_text(ValueError("no\n  solution"))
    'ValueError: no solution'
    """
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:ERROR_WIDTH]


class StoreMismatchError(ExotendonError):
    """The store exists but was written for another run (different fingerprint)."""


def _address(value: Any) -> str | None:
    if value is None or value == "":
        return None
    if not isinstance(value, str) or "://" not in value and ":" not in value:
        raise ValueError("")
    return value


@dataclass(frozen=True)
class ClusterSettings:
    """Where the tasks of a population or sensitivity run go (TOML ``[cluster]``).

    Examples
    --------
    >>> ClusterSettings().scheduler is None, ClusterSettings(n_workers=2).n_workers
    (True, 2)
    >>> ClusterSettings(scheduler="tcp://10.0.0.5:8786").scheduler
    'tcp://10.0.0.5:8786'
    """

    scheduler: str | None = custom(_address, "a scheduler address such as tcp://host:8786 (empty: a LocalCluster)",
                                   "address of an existing dask scheduler (empty: a LocalCluster here)",
                                   default=None, dump=lambda v: "" if v is None else v)
    n_workers: int = integer(0, 4096, "LocalCluster worker processes (0: one per core)", default=0)
    threads_per_worker: int = integer(1, 256, "threads per LocalCluster worker", default=1)
    retries: int = integer(0, 20, "retries of a task that raised or whose worker died", default=2)
    serial: bool = flag(False, "run in this process, without dask (tests, benchmarks)")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.serial and self.scheduler is not None:
            raise ParameterError("ClusterSettings: serial = true with a scheduler address; expected one of them")

    def local_workers(self) -> int:
        """Number of LocalCluster workers (``n_workers``, or the number of cores)."""
        return self.n_workers or (os.cpu_count() or 1)


def _fork_server(preload: Sequence[str]) -> dict[str, str]:
    """The dask configuration that makes a LocalCluster's nannies fork their workers from
    multiprocessing's fork server, which imports distributed and ``preload`` once (empty where
    the platform has no fork server: the default, spawn, stays)."""
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return {}
    import dask

    method = {"distributed.worker.multiprocessing-method": "forkserver"}
    try:
        from distributed.utils import get_mp_context
    except ImportError:  # an older distributed: its context was made when it was imported (spawn stays)
        pass
    else:
        with dask.config.set(method):
            get_mp_context()  # distributed sets its own preload list (the first time only): ours replaces it
    # the list of the first LocalCluster of the process is the fork server's (started once); a
    # module that fails to import there is skipped
    modules = [m for m in preload if m != "__main__" and all(part.isidentifier() for part in m.split("."))]
    # dask.array too: every task returns an xarray.Dataset, and xarray imports dask.array (it is
    # installed with distributed) at its first Variable: ~0.6 CPU-s in every worker, a restarted
    # one too, instead of once here (measured 2026-12-17)
    multiprocessing.get_context("forkserver").set_forkserver_preload(["distributed", "dask.array", *modules])
    return method


@contextlib.contextmanager
def open_client(settings: ClusterSettings, *, preload: Sequence[str] = ()) -> Iterator[Any]:
    """A :class:`distributed.Client` for ``settings`` (None when ``serial``), closed at the end
    (a LocalCluster started here is shut down too).

    A LocalCluster's workers (a restarted one too) are forked from a fork server (Linux, macOS)
    that has imported distributed and the modules ``preload`` (dotted names: those of the tasks'
    functions; :func:`run_blocks` passes its ``evaluate``'s), so each worker starts without
    importing them again (spawned workers each imported NumPy, xarray and the model, ~1 CPU-s
    per worker; measured 2026-12-17). The fork server is started by the first LocalCluster of the
    process, with that cluster's ``preload``, and serves the later ones."""
    if settings.serial:
        yield None
        return
    from distributed import Client, LocalCluster

    if settings.scheduler is not None:
        client = Client(settings.scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    import dask

    # The nanny starts each worker with glibc's MALLOC_TRIM_THRESHOLD_ = 64 KiB (distributed's
    # default), so every large NumPy temporary goes back to the OS and is faulted in again: a
    # default calibration took 7.1 s in such a worker against 3.2 s in this process (3.7 s
    # without the variable; measured 2026-12-16). Our workers keep the rest of the environment.
    environ = {k: v for k, v in dict(dask.config.get("distributed.nanny.pre-spawn-environ", {})).items()
               if k != "MALLOC_TRIM_THRESHOLD_"}
    # The workers' statistical profiler samples every thread of the worker every 10 ms for the
    # dashboard's profile page; no dashboard is started (dashboard_address=None) and nothing
    # reads it, so it is off (the nannies pass the configuration of this block to the workers).
    # The event-loop health tick (default every 20 ms in the scheduler, each nanny and worker)
    # only feeds the "event loop unresponsive for 3 s" warning, which a 1 s tick still gives;
    # the system monitor's samples (default 500 ms) feed the dashboard's plots. Together about
    # 0.04 CPU-s per second of an idle 2-worker cluster (measured 2026-12-17).
    worker_config = {"distributed.nanny.pre-spawn-environ": environ, "distributed.worker.profile.enabled": False,
                     "distributed.admin.tick.interval": "1s", "distributed.admin.system-monitor.interval": "2s"}
    with dask.config.set(_fork_server(preload)):  # while the cluster lives: a worker may be restarted
        with warnings.catch_warnings(), dask.config.set(worker_config):
            warnings.simplefilter("ignore")
            cluster = LocalCluster(n_workers=settings.local_workers(), threads_per_worker=settings.threads_per_worker,
                                   processes=True, dashboard_address=None, silence_logs=logging.ERROR)
        try:
            client = Client(cluster)
            try:
                yield client
            finally:
                client.close()
        finally:
            cluster.close()


def _fingerprint_text(fingerprint: Any) -> str:
    return json.dumps(fingerprint, sort_keys=True, default=str)


def _create(path: Path, template: xr.Dataset, dim: str, block_size: int, fingerprint: str) -> None:
    import xarray as xr  # here, not at import: config reads ClusterSettings in every CLI process

    ds = template.copy()
    ds[DONE] = xr.Variable((dim,), np.zeros(template.sizes[dim], dtype=bool),
                           {"long_name": "item finished (its result is written)", "units": "1"})
    ds.attrs[FINGERPRINT_ATTR] = fingerprint
    # Zarr chunks: one block along ``dim``, whole along the other dims; given as an encoding
    # of the NumPy variables, not by chunking them with dask: to_zarr of dask arrays computes
    # on the process's default dask client, which in a cluster run is the cluster (its
    # workers imported zarr and wrote the template; measured 2026-12-17). The index
    # coordinates keep zarr's own chunks, as they did when the Dataset was dask-chunked.
    encoding = {name: {"chunks": tuple(min(block_size, ds.sizes[d]) if d == dim else ds.sizes[d]
                                       for d in var.dims)}
                for name, var in ds.variables.items() if name not in ds.indexes and var.ndim}
    tmp = path.with_name(f".{path.name}.creating")
    if tmp.exists():
        shutil.rmtree(tmp)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # Zarr format 2: its fixed-width text type (the error messages) is specified
        ds.to_zarr(tmp, mode="w", consolidated=False, zarr_format=2, encoding=encoding)
    tmp.rename(path)  # a store exists only once it is complete


def _open(path: str | Path) -> xr.Dataset:
    """The store, lazily: a variable is read when its values are asked for."""
    import xarray as xr

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # chunks=None: NumPy-backed lazy arrays, read here (dask arrays would be read by the
        # default dask client: in a cluster run, its workers)
        return xr.open_zarr(Path(path), consolidated=False, chunks=None)


def read_store(path: str | Path) -> xr.Dataset:
    """The Dataset of a store, loaded into memory (the ``done`` flags included)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = _open(path).load()
    for name in ds.variables:
        ds[name].encoding = {}
    return ds


def _done(path: Path) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return np.asarray(_open(path)[DONE].values, dtype=bool)  # the flags only


def _write(path: Path, block: xr.Dataset, dim: str, region: slice) -> None:
    import xarray as xr

    block = block.drop_vars(list(block.coords))  # the store has them
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        block.to_zarr(path, region={dim: region}, consolidated=False)
        # the flag after the data: a run killed between the two recomputes this block
        xr.Dataset({DONE: (dim, np.ones(region.stop - region.start, dtype=bool))}).to_zarr(
            path, region={dim: region}, consolidated=False)


def _blocks(n: int, block_size: int, done: np.ndarray) -> list[slice]:
    out = []
    for start in range(0, n, block_size):
        region = slice(start, min(start + block_size, n))
        if not done[region].all():
            out.append(region)
    return out


def run_blocks(store: str | Path, template: xr.Dataset, items: Sequence[Any],
               evaluate: Callable[..., xr.Dataset], *, args: Sequence[Any] = (), block_size: int = 1,
               settings: ClusterSettings | None = None, fingerprint: Any = None,
               progress: Progress | None = None) -> xr.Dataset:
    """Evaluate ``items`` block by block on dask (or serially), streaming results to ``store``.

    Parameters
    ----------
    store : path
        The Zarr store. Created from ``template`` when absent; when present (an earlier,
        interrupted run) only the blocks not yet ``done`` are computed.
    template : xarray.Dataset
        The result's layout: every variable with the item dimension first (its only dimension
        of that name), filled with a placeholder (NaN, ""), plus coordinates and attrs.
    items : sequence
        One entry per item along the template's first dimension (same length).
    evaluate : callable
        ``evaluate(items_of_block, *args) -> Dataset`` with the template's variables for those
        items (a module-level function: it is pickled to the workers).
    args : sequence
        More arguments of ``evaluate`` (scattered once to every worker).
    block_size : int
        Items per task (and Zarr chunk).
    settings : ClusterSettings, optional
        Where to run (default: a LocalCluster on every core).
    fingerprint : JSON-able, optional
        What the run computes; a store written with another fingerprint raises
        :class:`StoreMismatchError` instead of being resumed.
    progress : callable, optional
        ``progress(items_done, items_total)`` after every block (and once at the start).

    Returns
    -------
    xarray.Dataset
        The whole store, loaded (:func:`read_store`).
    """
    settings = ClusterSettings() if settings is None else settings
    path = Path(store)
    dim = next(iter(template.dims))
    n = template.sizes[dim]
    if len(items) != n:
        raise ParameterError(f"{len(items)} items for a template of {n} along {dim!r}; expected the same number")
    if block_size < 1:
        raise ParameterError(f"block_size = {block_size}; expected >= 1")
    text = _fingerprint_text(fingerprint)
    if path.exists():
        found = _open(path).attrs.get(FINGERPRINT_ATTR)  # the attrs only
        if found != text:
            raise StoreMismatchError(f"{path}: a store of another run (other settings or sample); "
                                     "expected the store of this run, or a new path")
    else:
        _create(path, template, dim, block_size, text)
    todo = _blocks(n, block_size, _done(path))
    finished = n - sum(r.stop - r.start for r in todo)
    if progress is not None:
        progress(finished, n)
    with open_client(settings if todo else ClusterSettings(serial=True),  # nothing left: no cluster
                     preload=[getattr(evaluate, "__module__", None) or "__main__"]) as client:
        if client is None:
            for region in todo:
                _write(path, evaluate(list(items[region]), *args), dim, region)
                finished += region.stop - region.start
                if progress is not None:
                    progress(finished, n)
        else:
            from distributed import as_completed

            shared = [client.scatter(a, broadcast=True) for a in args]
            futures = {client.submit(evaluate, list(items[r]), *shared, retries=settings.retries, pure=False): r
                       for r in todo}
            for future in as_completed(futures):
                region = futures.pop(future)
                _write(path, future.result(), dim, region)
                future.release()
                finished += region.stop - region.start
                if progress is not None:
                    progress(finished, n)
    return read_store(path)
