"""Former home of the OpenSim interoperability, kept as an alias of :mod:`exotendon.opensim`.

Everything moved into the :mod:`exotendon.opensim` package (export, results, cross-checks);
``from exotendon.opensim_io import to_osim`` and ``exotendon.opensim_io.<name>`` keep working.
Importing this module does not import OpenSim.
"""

from __future__ import annotations

from ._lazy import LazyNames
from .opensim import __all__  # noqa: F401

# every public name from the package, on first use (which itself imports it lazily: PEP 562)
_LAZY = LazyNames(__name__, {name: "exotendon.opensim" for name in __all__})
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
