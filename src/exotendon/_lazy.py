"""Public names of a package imported on first use (PEP 562).

A package whose submodules are expensive to import (the calibration, the population and the
sensitivity packages import xarray, numba and the model) keeps a table *name → submodule* and
hands its module-level ``__getattr__`` and ``__dir__`` to :class:`LazyNames`: ``from package
import name`` and ``package.name`` then work as before, but only the submodule that defines the
name is imported, the first time it is asked for (``exotendon.config`` reads the settings
classes in every CLI process without importing the model).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Mapping
from typing import Any

__all__ = ["LazyNames"]


class LazyNames:
    """The ``__getattr__`` and ``__dir__`` of a package with lazily imported public names.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : mapping of str to str
        Public name → the (relative, or absolute) module that defines it, e.g.
        ``{"PopulationSettings": ".settings"}``.

    Examples
    --------
    >>> lazy = LazyNames("exotendon.population", {"PopulationSettings": ".settings"})
    >>> lazy.getattr("PopulationSettings").__name__
    'PopulationSettings'
    >>> "PopulationSettings" in lazy.dir()
    True
    """

    def __init__(self, package: str, table: Mapping[str, str]) -> None:
        self.package = package
        self.table = dict(table)

    def getattr(self, name: str) -> Any:
        """The public ``name``, imported from its submodule and kept in the package's namespace
        (so that the next look-up does not come here); AttributeError for any other name."""
        module = self.table.get(name)
        if module is None:
            raise AttributeError(f"module {self.package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, self.package), name)
        setattr(sys.modules[self.package], name, value)
        return value

    def dir(self) -> list[str]:
        """The package's names: those already in its namespace and every lazy one."""
        return sorted({*vars(sys.modules[self.package]), *self.table})
