"""One computation per test session, shared by the pytest-xdist workers.

The session fixtures of the root ``conftest.py`` (the default calibration, the paper-anatomy and
rajagopal2016 calibrations, the default sweeps, ...) are needed by test modules that xdist
sends to both workers. A plain session fixture is computed once *per worker*; through
:class:`SessionCache` the first worker that asks computes the value and stores it (pickled) in
the session's own temporary folder, under a file lock, and the other worker loads it instead of
computing it again.

- **Fresh in every run.** The folder is ``<base temp of the session>/exotendon-session-cache-<run
  id>``: pytest makes a new base temp for every session (``pytest-<n>``, with the workers'
  ``popen-gw<k>`` inside it) and xdist gives every run its own id, so nothing is ever read from
  an earlier session; every value is computed from the code under test in the run that uses it.
- **Without xdist** (``-n0``) the cache is a plain per-process dictionary: nothing is written.
- **Read-only values.** As for any session fixture, a test must not modify what it gets.
- **Exactly the computed value.** Pickling round-trips floats, arrays and Datasets bit for bit;
  the one type our results hold that the standard pickler refuses (``types.MappingProxyType``,
  the read-only mappings of a ``Gait``) is pickled as a dict and unpickled as a mapping proxy
  again, by this module's own pickler (``copyreg`` is not touched: the code under test pickles
  as it would without the tests).
- **A failure is not cached.** When the computation raises (or skips), nothing is stored and the
  next worker that asks computes it again, and fails the same way.

The lock is ``fcntl.flock`` (POSIX). Where there is no ``fcntl`` each worker computes for itself.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import io
import os
import pickle
import re
import struct
import types
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Callable, Iterator

try:  # POSIX
    import fcntl
except ImportError:  # pragma: no cover - Windows: no sharing, each worker computes
    fcntl = None  # type: ignore[assignment]

_KEY = re.compile(r"[A-Za-z0-9_.\-]+")


def _mapping_proxy(items: dict) -> types.MappingProxyType:
    """Unpickle a ``types.MappingProxyType`` (pickled by :class:`_Pickler` as its dict)."""
    return types.MappingProxyType(items)


class _Pickler(pickle.Pickler):
    """The standard pickler, plus ``types.MappingProxyType`` (as a dict, made read-only again)."""

    def reducer_override(self, obj: Any) -> Any:
        if type(obj) is types.MappingProxyType:
            return _mapping_proxy, (dict(obj),)
        return NotImplemented


def dumps(value: Any) -> bytes:
    """``pickle.dumps`` with :class:`_Pickler`."""
    buffer = io.BytesIO()
    _Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(value)
    return buffer.getvalue()


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    with open(path, "a+b") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


class SessionCache:
    """``cache.get(key, compute)``: ``compute()``, computed once per test session.

    Parameters
    ----------
    folder : Path or None
        The session's shared folder (one per run, see the module docstring), or ``None`` for a
        per-process cache (no xdist, or no ``fcntl``).
    """

    def __init__(self, folder: Path | None):
        self.folder = folder
        self._values: dict[str, Any] = {}
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)

    def get(self, key: str, compute: Callable[[], Any]) -> Any:
        """The value stored under ``key`` in this session, else ``compute()`` (then stored).

        ``key`` names the computation exactly (one key, one computation): letters, digits,
        ``_.-``.
        """
        if not _KEY.fullmatch(key):
            raise ValueError(f"session cache key {key!r}: use letters, digits and _.-")
        if key in self._values:
            return self._values[key]
        if self.folder is None:
            value = compute()
        else:
            path = self.folder / f"{key}.pickle"
            with _locked(self.folder / f"{key}.lock"):
                if path.exists():
                    value = pickle.loads(path.read_bytes())
                else:
                    value = compute()
                    staged = path.with_name(f"{path.name}.{os.getpid()}.tmp")
                    staged.write_bytes(dumps(value))
                    staged.replace(path)
        self._values[key] = value
        return value


def session_folder(config: Any, basetemp: Path) -> Path | None:
    """The folder shared by the workers of this run (``None`` when not an xdist worker, or
    without ``fcntl``)."""
    workerinput = getattr(config, "workerinput", None)
    if workerinput is None or fcntl is None:
        return None
    return basetemp.parent / f"exotendon-session-cache-{workerinput['testrunuid']}"


def cached_call(cache: SessionCache, name: str, function: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``function(*args, **kwargs)`` through ``cache``: computed once per session for every call
    of ``name`` with the same inputs bit for bit (the key is ``name`` and :func:`fingerprint` of
    the arguments; keyword order does not matter). ``function`` is what computes on a miss."""
    return cache.get(f"{name}-{fingerprint(args, kwargs)}", lambda: function(*args, **kwargs))


def cached_calibration(cache: SessionCache, calibrate: Callable[..., Any], gait: Any, *args: Any, **kwargs: Any) -> Any:
    """``calibrate(gait, *args, **kwargs)`` through ``cache``, keyed by what the calibration is
    computed from: the gait and :func:`exotendon.calibration.api.resolved_inputs` of the arguments
    (the settings, starting muscles and geometry with every default resolved, as ``calibrate``
    resolves them), so that equivalent calls share one computation: ``variant="paper"``,
    ``CalibrationSettings(variant="paper")`` and ``geometry=HipGeometry()`` with it are one key.
    ``calibrate`` (the real :func:`exotendon.calibration.calibrate`) computes on a miss, with the
    arguments as given. A call with a ``progress`` callback is not cached (it runs as given), nor
    one whose arguments ``resolved_inputs`` refuses (``calibrate`` then raises its error)."""
    from exotendon.calibration.api import resolved_inputs

    if kwargs.get("progress") is not None:
        return calibrate(gait, *args, **kwargs)
    try:
        inputs = resolved_inputs(gait, *args, **{k: v for k, v in kwargs.items() if k != "progress"})
    except Exception:  # bad arguments: calibrate raises the error, nothing is cached
        return calibrate(gait, *args, **kwargs)
    return cache.get(f"calibrate-{fingerprint(gait, inputs.settings, inputs.muscles, inputs.geometry)}", lambda: calibrate(gait, *args, **kwargs))


def fingerprint(*values: Any) -> str:
    """A SHA-256 of ``values`` that is equal exactly when the values are equal, bit for bit.

    For keying the result of an expensive computation by its inputs (a test that runs the same
    computation as a fixture can be given the fixture's result): arrays by dtype, shape and
    bytes; floats by their bits; dataclasses by every field (``compare=False`` ones included);
    mappings by sorted keys; xarray objects by their variables, coordinates and attrs; other
    objects by type and ``vars()``. A type it cannot read raises ``TypeError`` (no false match).
    """
    digest = hashlib.sha256()
    _feed(digest, values)
    return digest.hexdigest()


def _feed(digest: Any, value: Any) -> None:
    import numpy as np

    def tag(text: str) -> None:
        digest.update(text.encode() + b"\0")

    if value is None or isinstance(value, (bool, str, bytes)):
        tag(f"{type(value).__name__}:{value!r}")
    elif isinstance(value, int) and not isinstance(value, bool):
        tag(f"int:{value}")
    elif isinstance(value, float):
        tag("float")
        digest.update(struct.pack("<d", value))
    elif isinstance(value, (np.ndarray, np.generic)):
        array = np.ascontiguousarray(value)
        tag(f"array:{array.dtype.str}:{array.shape}")
        if array.dtype.hasobject:
            for item in array.ravel().tolist():
                _feed(digest, item)
        else:
            digest.update(array.tobytes())
    elif isinstance(value, (tuple, list)):
        tag(f"{type(value).__name__}:{len(value)}")
        for item in value:
            _feed(digest, item)
    elif isinstance(value, Mapping):
        tag(f"mapping:{len(value)}")
        for key in sorted(value, key=repr):
            _feed(digest, key)
            _feed(digest, value[key])
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        tag(f"dataclass:{type(value).__module__}.{type(value).__qualname__}")
        for field in dataclasses.fields(value):
            _feed(digest, field.name)
            _feed(digest, getattr(value, field.name))
    elif type(value).__module__.startswith("xarray.") and hasattr(value, "variables"):  # Dataset
        tag("xarray.Dataset")
        _feed(digest, {str(k): (v.dims, v.values, dict(v.attrs)) for k, v in value.variables.items()})
        _feed(digest, (sorted(map(str, value.coords)), dict(value.attrs)))
    elif type(value).__module__.startswith("xarray.") and hasattr(value, "dims"):  # DataArray, Variable
        tag(f"xarray.{type(value).__name__}")
        coords = getattr(value, "coords", {})
        _feed(digest, (value.dims, value.values, dict(value.attrs),
                       {str(k): (c.dims, c.values) for k, c in coords.items()}))
    elif hasattr(value, "__dict__") and not callable(value):
        tag(f"object:{type(value).__module__}.{type(value).__qualname__}")
        _feed(digest, vars(value))
    else:
        raise TypeError(f"fingerprint: cannot read a {type(value).__name__}")
