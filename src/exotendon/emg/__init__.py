"""EMG envelopes to muscle activations, as EMG-informed models do (docs/emg.md, issue 11).

The chain, per muscle ``m`` on the periodic gait-cycle grid (``N`` samples, ``dt = T / N``):

1. **baseline removal** (:func:`remove_baseline`): subtract the channel's cycle minimum (or a
   low percentile, clipped at 0), so that a channel that never falls silent is not read as a
   tonic activation (e.g. the rajagopal2016 gluteus maximus envelope never falls below 40 % of
   its peak);
2. **normalization** (:func:`normalize`): divide by the peak of the baseline-removed cycle
   (``"peak"``), or by a given reference, e.g. an MVC value in the envelope's units
   (``"reference"``);
3. **electromechanical delay** (:func:`delay_envelopes`): ``e(t - d_m)`` with one delay per
   muscle (and per candidate of a population), bounded to [10, 100] ms, periodic, sub-sample by
   linear interpolation;
4. **activation dynamics** (:func:`recursive_filter`, :func:`first_order_dynamics`): the
   steady periodic solution over one cycle;
5. **shape factor** (:func:`shape_factor_map`): ``a = (exp(A u) - 1)/(exp(A) - 1)``,
   ``A in [-3, 0]`` (Lloyd & Besier 2003).

:func:`emg_activations` runs 1-5 for one parameter vector or a population ``(P, M)``.
:func:`crosstalk_report` flags channels that are likely crosstalk from a neighbour muscle, or
that never fall silent (a baseline problem).

Examples
--------
>>> import numpy as np
>>> e = np.vstack([0.2 + 0.8 * np.sin(np.pi * np.arange(100) / 100) ** 4, np.full(100, 0.5)])
>>> a = emg_activations(e, 1.0, EmgSettings(normalization="reference"), reference=[1.0, 1.0],
...                     muscles=["a", "b"])
>>> a.dims, round(float(a.sel(muscle="b").min()), 6)
(('muscle', 'cycle'), 0.0)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from ..errors import ParameterError
from ..names import MUSCLES
from .crosstalk import EMG_NEIGHBOURS, CrosstalkPair, CrosstalkReport, canonical_channel, crosstalk_report
from .dynamics import (
    delay_envelopes,
    first_order_dynamics,
    spectral_delay,
    spectral_delay_from_spectrum,
    normalize,
    recursive_coefficients,
    recursive_filter,
    remove_baseline,
    shape_factor_derivative,
    shape_factor_map,
)
from .settings import (
    EMD_DEFAULT,
    EMD_MAX,
    EMD_MIN,
    SHAPE_FACTOR_MAX,
    SHAPE_FACTOR_MIN,
    TAU_ACTIVATION,
    TAU_ACTIVATION_RANGE,
    TAU_DEACTIVATION,
    TAU_DEACTIVATION_RANGE,
    UNIT_TOL,
    EmgSettings,
)

__all__ = [
    "EmgSettings",
    "emg_activations",
    "process_envelopes",
    "DYNAMICS_PARAMS",
    "remove_baseline",
    "normalize",
    "delay_envelopes",
    "spectral_delay",
    "spectral_delay_from_spectrum",
    "recursive_filter",
    "recursive_coefficients",
    "first_order_dynamics",
    "shape_factor_map",
    "shape_factor_derivative",
    "CrosstalkPair",
    "CrosstalkReport",
    "crosstalk_report",
    "canonical_channel",
    "EMG_NEIGHBOURS",
    "EMD_MIN",
    "EMD_MAX",
    "EMD_DEFAULT",
    "TAU_ACTIVATION",
    "TAU_DEACTIVATION",
    "TAU_ACTIVATION_RANGE",
    "TAU_DEACTIVATION_RANGE",
    "SHAPE_FACTOR_MIN",
    "SHAPE_FACTOR_MAX",
]


# --------------------------------------------------------------------------- 1-5 chain

#: Keys of ``dynamics_params`` per model, with the settings field each defaults to.
DYNAMICS_PARAMS: Mapping[str, tuple[tuple[str, str], ...]] = {
    "first_order": (("tau_activation", "tau_activation"), ("tau_deactivation", "tau_deactivation"),
                    ("shape_factor", "shape_factor")),
    "recursive": (("tau1", "tau_activation"), ("tau2", "tau_deactivation"), ("shape_factor", "shape_factor")),
    "none": (("shape_factor", "shape_factor"),),
}


def _bounded(name: str, value: Any, lo: float, hi: float, unit: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 2:
        raise ParameterError(f"{name} has shape {arr.shape}; expected a scalar, (M,) or (P, M)")
    bad = ~np.isfinite(arr) | (arr < lo - UNIT_TOL) | (arr > hi + UNIT_TOL)
    if np.any(bad):
        u = f" {unit}" if unit else ""
        raise ParameterError(
            f"{name} = {arr[bad].ravel()[0]:g}{u} is out of bounds; expected within [{lo:g}, {hi:g}]{u}"
        )
    return arr


def _field_bounds(settings: EmgSettings, field: str) -> tuple[float, float]:
    meta = {f.name: f.metadata for f in dataclasses.fields(settings)}[field]
    return meta["bounds"]


def process_envelopes(envelopes: Any, settings: EmgSettings | None = None, *, reference: Any = None) -> np.ndarray:
    """Baseline removal then normalization of ``(M, N)`` envelopes (steps 1-2), in [0, 1].

    Examples
    --------
    >>> process_envelopes([[2.0, 4.0, 3.0]]).tolist()
    [[0.0, 1.0, 0.5]]
    """
    s = EmgSettings() if settings is None else settings
    e = remove_baseline(envelopes, s.baseline, s.baseline_percentile)
    return normalize(e, s.normalization, reference, clip=s.clip)


def emg_activations(
    envelopes: Any,
    cycle_time_s: float,
    settings: EmgSettings | None = None,
    *,
    delay: Any = None,
    dynamics_params: Mapping[str, Any] | None = None,
    reference: Any = None,
    muscles: Sequence[str] | None = None,
) -> xr.DataArray:
    """Activations from EMG envelopes: baseline, normalization, delay, dynamics, shape factor.

    Parameters
    ----------
    envelopes : xarray.DataArray (muscle, cycle) or array_like, shape (M, N)
        Linear envelopes over one periodic cycle (any units; e.g. ``test_activations(gait)``).
    cycle_time_s : float
        Stride time [s] (> 0).
    settings : EmgSettings, optional
        The processing choices; default ``EmgSettings()``.
    delay : float or array_like, shape (M,) or (P, M), optional
        Electromechanical delay per muscle [s], within ``[settings.delay_min, settings.delay_max]``
        (default ``settings.delay``). A ``(P, M)`` array is a population of candidates.
    dynamics_params : mapping, optional
        Parameters of ``settings.dynamics``, each a scalar, ``(M,)`` or ``(P, M)``:
        first_order: ``tau_activation``, ``tau_deactivation`` [s]; recursive: ``tau1``, ``tau2`` [s];
        all: ``shape_factor`` [1]. Missing keys take the settings' defaults.
    reference : array_like, shape (M,), optional
        Normalization references (``settings.normalization == "reference"``), envelope units.
    muscles : sequence of str, optional
        Names of the rows when ``envelopes`` is a plain array (default the four muscles).

    Returns
    -------
    xarray.DataArray
        ``(muscle, cycle)``, or ``(candidate, muscle, cycle)`` for a population, in [0, 1];
        ``cycle`` in % of the gait cycle; ``attrs`` name the settings used.

    Examples
    --------
    >>> import numpy as np
    >>> e = 1.0 + np.sin(2 * np.pi * np.arange(100) / 100) ** 2 * np.ones((4, 1))
    >>> emg_activations(e, 1.0, delay=np.full((120, 4), 0.05)).shape
    (120, 4, 100)
    """
    s = EmgSettings() if settings is None else settings
    if not isinstance(s, EmgSettings):
        raise ParameterError(f"settings = {type(s).__name__}; expected an EmgSettings")
    if not (np.isfinite(cycle_time_s) and cycle_time_s > 0):
        raise ParameterError(f"cycle_time_s = {cycle_time_s}; expected a stride time > 0 s")
    if isinstance(envelopes, xr.DataArray):
        names = [str(m) for m in envelopes["muscle"].values] if "muscle" in envelopes.coords else None
        arr = envelopes.transpose("muscle", ...).values if "muscle" in envelopes.dims else envelopes.values
    else:
        names, arr = None, envelopes
    e = process_envelopes(arr, s, reference=reference)
    m, n = e.shape
    if names is None:
        names = list(MUSCLES if muscles is None else muscles)
    if len(names) != m:
        raise ParameterError(f"muscles has {len(names)} names for {m} envelopes; expected one per row")
    d = _bounded("delay", s.delay if delay is None else delay, s.delay_min, s.delay_max, "s")
    params = dict(dynamics_params or {})
    allowed = DYNAMICS_PARAMS[s.dynamics]
    unknown = sorted(set(params) - {k for k, _ in allowed})
    if unknown:
        raise ParameterError(
            f"dynamics_params has {unknown[0]!r}; expected keys {[k for k, _ in allowed]} for dynamics={s.dynamics!r}"
        )
    values = {}
    for key, field in allowed:
        lo, hi = _field_bounds(s, field)
        values[key] = _bounded(key, params.get(key, getattr(s, field)), lo, hi, "s" if key != "shape_factor" else "")
    shapes = [np.shape(v) for v in (d, *values.values())]
    try:
        lead = np.broadcast_shapes(*shapes, (m,))
    except ValueError:
        raise ParameterError(
            f"delay/dynamics_params shapes {shapes}; expected scalars, (M,) or (P, M) with M = {m}"
        ) from None
    d = np.broadcast_to(d, lead)
    x = delay_envelopes(e, d, cycle_time_s)  # (..., M, N)
    if s.dynamics == "first_order":
        u = first_order_dynamics(x, np.broadcast_to(values["tau_activation"], lead),
                                 np.broadcast_to(values["tau_deactivation"], lead), cycle_time_s)
    elif s.dynamics == "recursive":
        u = recursive_filter(x, np.broadcast_to(values["tau1"], lead), np.broadcast_to(values["tau2"], lead),
                             cycle_time_s)
    else:
        u = x
    a = shape_factor_map(np.clip(u, 0.0, 1.0), np.broadcast_to(values["shape_factor"], lead)[..., None])
    dims = ("muscle", "cycle") if a.ndim == 2 else ("candidate", "muscle", "cycle")
    return xr.DataArray(
        a, dims=dims, coords={"muscle": names, "cycle": 100.0 * np.arange(n) / n}, name="emg_activation",
        attrs={"units": "1", "long_name": "activation from EMG (docs/emg.md)", "baseline": s.baseline,
               "normalization": s.normalization, "dynamics": s.dynamics, "cycle_time_s": float(cycle_time_s)},
    )
