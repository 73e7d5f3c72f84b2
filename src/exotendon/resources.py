"""Memory of a study's grids, estimated before anything is allocated.

A stiffness sweep holds, per stiffness value, about :data:`SWEEP_BYTES_PER_CELL` bytes per
cycle sample and muscle in its result Dataset (≈ 15 float64 arrays: forces, activations,
powers, fiber states …). It is computed in chunks of stiffnesses
(:class:`exotendon.stiffness_sweep.SweepChunks`) written into the result's own arrays, so its
peak is the result plus one chunk's temporaries (issue 13; it was about three times the result
before). The design map keeps one sweep result per engagement angle. Measured on the default
study (100 samples, 4 muscles, ``tracemalloc`` before issue 13): Dataset 47.6 kB per stiffness
value, i.e. 119 bytes per sample and muscle; peak (``/usr/bin/time -v``, 1001 stiffnesses,
static optimization, less the 138 MB of the process at 2 stiffnesses): 67 MB for a 48.4 MB
result, i.e. 167 bytes per sample and muscle (it was 149 MB, 3.1×). A grid too large for memory
can be streamed to a NetCDF file by :func:`exotendon.study.files.write_sweep_chunks`.

:func:`check_grid_memory` refuses a grid whose estimate exceeds :func:`memory_limit`
(:data:`DEFAULT_MEMORY_LIMIT_GB`, or the environment variable ``EXOTENDON_MEMORY_LIMIT_GB``)
with the estimate and how to shrink the grid, before the sweep or the map starts.

Examples
--------
>>> round(grid_memory_bytes(101, 100, 4) / 1e6, 1)   # one sweep of 101 stiffnesses
6.9
>>> check_grid_memory(2001, 100, 4, n_engagement_angle=181, limit_bytes=4e9)
Traceback (most recent call last):
...
exotendon.resources.ResourceLimitError: the design map of 181 engagement angles × 2001 stiffnesses (100 samples, 4 muscles) needs about 17 GB of memory, over the limit of 4 GB (EXOTENDON_MEMORY_LIMIT_GB); expected a coarser grid: a larger --stiffness step or a narrower or coarser --engagement-angle-deg (at most about 83000 grid cells)
"""

from __future__ import annotations

import math
import os

from .errors import ExotendonError

__all__ = [
    "SWEEP_BYTES_PER_CELL", "SWEEP_PEAK_BYTES_PER_CELL", "DEFAULT_MEMORY_LIMIT_GB", "MEMORY_LIMIT_ENV",
    "ResourceLimitError", "memory_limit", "grid_memory_bytes", "check_grid_memory",
]

#: Bytes per stiffness value, cycle sample and muscle of a sweep result (measured 119).
SWEEP_BYTES_PER_CELL = 120
#: Bytes per stiffness value, cycle sample and muscle at the peak of one sweep (measured 167;
#: 357–392 before the chunked sweep of issue 13).
SWEEP_PEAK_BYTES_PER_CELL = 170
#: Default memory limit of one grid [GB, 10⁹ bytes].
DEFAULT_MEMORY_LIMIT_GB = 4.0
#: Environment variable overriding :data:`DEFAULT_MEMORY_LIMIT_GB` (a positive number of GB).
MEMORY_LIMIT_ENV = "EXOTENDON_MEMORY_LIMIT_GB"


class ResourceLimitError(ExotendonError):
    """A grid whose estimated memory exceeds the limit (refused before it starts)."""


def memory_limit() -> float:
    """The memory limit of one grid [bytes]: ``EXOTENDON_MEMORY_LIMIT_GB`` × 10⁹ if set (a bad
    value is refused), else :data:`DEFAULT_MEMORY_LIMIT_GB`.

    Examples
    --------
    >>> memory_limit() > 0
    True
    """
    text = os.environ.get(MEMORY_LIMIT_ENV)
    if text is None or not text.strip():
        return DEFAULT_MEMORY_LIMIT_GB * 1e9
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ResourceLimitError(f"{MEMORY_LIMIT_ENV}={text}: expected a positive number of GB")
    return value * 1e9


def grid_memory_bytes(n_stiffness: int, n_samples: int, n_muscles: int, n_engagement_angle: int = 1) -> float:
    """Estimated peak memory [bytes] of a sweep (``n_engagement_angle`` = 1) or of a design map
    (one sweep result kept per engagement angle, plus the peak of the one being computed).

    Examples
    --------
    >>> grid_memory_bytes(2001, 100, 4, n_engagement_angle=181) > 1.7e10
    True
    """
    cells = float(n_stiffness) * float(n_samples) * float(n_muscles)
    kept = (n_engagement_angle - 1) * cells * SWEEP_BYTES_PER_CELL if n_engagement_angle > 1 else 0.0
    return kept + cells * SWEEP_PEAK_BYTES_PER_CELL


def _gb(n: float) -> str:
    return f"{n / 1e9:.2g} GB" if n < 1e10 else f"{n / 1e9:.0f} GB"


def check_grid_memory(n_stiffness: int, n_samples: int, n_muscles: int, *, n_engagement_angle: int = 1,
                      limit_bytes: float | None = None) -> float:
    """Refuse a grid whose :func:`grid_memory_bytes` exceeds the limit; return the estimate.

    Raises
    ------
    ResourceLimitError
        One line with the grid, the estimate, the limit and how to shrink the grid.
    """
    limit = memory_limit() if limit_bytes is None else float(limit_bytes)
    need = grid_memory_bytes(n_stiffness, n_samples, n_muscles, n_engagement_angle)
    if need <= limit:
        return need
    per_cell = float(n_samples) * n_muscles * (SWEEP_BYTES_PER_CELL if n_engagement_angle > 1 else SWEEP_PEAK_BYTES_PER_CELL)
    cells = int(limit / per_cell)
    if n_engagement_angle > 1:
        what = f"the design map of {n_engagement_angle} engagement angles × {n_stiffness} stiffnesses"
        how = ("a larger --stiffness step or a narrower or coarser --engagement-angle-deg "
               f"(at most about {float(f'{cells:.2g}'):.0f} grid cells)")
    else:
        what = f"the sweep of {n_stiffness} stiffnesses"
        how = f"a larger --stiffness step or fewer samples (at most about {float(f'{cells:.2g}'):.0f} stiffnesses)"
    raise ResourceLimitError(
        f"{what} ({n_samples} samples, {n_muscles} muscles) needs about {_gb(need)} of memory, over the limit "
        f"of {_gb(limit)} ({MEMORY_LIMIT_ENV}); expected a coarser grid: {how}"
    )
