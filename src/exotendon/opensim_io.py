"""Former home of the OpenSim interoperability, kept as an alias of :mod:`exotendon.opensim`.

Everything moved into the :mod:`exotendon.opensim` package (export, results, cross-checks);
``from exotendon.opensim_io import to_osim`` and ``exotendon.opensim_io.<name>`` keep working.
Importing this module does not import OpenSim.
"""

from __future__ import annotations

from typing import Any

from . import opensim as _package
from .opensim import __all__  # noqa: F401


def __getattr__(name: str) -> Any:
    """The package's public ``name`` (imported on first use, as there: PEP 562)."""
    if name not in __all__:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(_package, name)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
