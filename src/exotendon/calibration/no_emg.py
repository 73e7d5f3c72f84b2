"""Test curves without EMG: static optimization on the starting model (issue 11 item 3).

A gait with kinematics and moments only (e.g. an OpenSim IK + ID trial) has no EMG envelopes
to prescribe step H with.  The calibration then uses the activations of a static optimization
on the starting (subject's) model as its test curves:

    min Σ_i a_i(t)²   subject to   Σ_i r_i(t) (A_i(t) a_i + P_i(t)) + M_p(t) = M(t),  0 ≤ a_i ≤ 1

at every sample, with the rigid-tendon force ``F_i = A_i a_i + P_i`` (active and passive
coefficients of :func:`exotendon.muscle.rigid_force_coefficients`), moment arms r_i and the
passive joint moment M_p.  The minimum-activation-squared cost is the usual static-optimization
criterion (Anderson & Pandy 2001; Crowninshield & Brand 1981 for the family of criteria).  The
solution is ``a_i = clip(λ c_i, 0, 1)`` with ``c_i = r_i A_i`` and the one multiplier λ per
sample found by bisection (the moment is monotone in λ); a moment the muscles cannot reach at
a ∈ [0, 1] leaves the nearest bound.  The curves are then normalized to peak 1 like EMG
envelopes, so the rest of the calibration runs unchanged; they are labelled as not measured.

Examples
--------
>>> import numpy as np
>>> so_activation(np.array([[1.0, 1.0], [2.0, -1.0]]), np.array([1.5, 0.0])).round(3).tolist()
[[0.3, 0.0], [0.6, 0.0]]
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .. import geometry as geometry_module
from .. import muscle as _muscle

__all__ = ["SO_SOURCE", "HYBRID_SOURCE", "so_activation", "so_test_activations", "hybrid_test_activations", "has_emg"]

#: Label of the static-optimization test curves (``attrs["source"]``; never "measured").
SO_SOURCE = ("static optimization on the starting model (min Σa², rigid tendon; Anderson & Pandy "
             "2001), no EMG; peak-normalized")
#: Label of a hybrid curve: an unmeasured muscle's static-optimization curve next to measured EMG
#: (``unmeasured_curves = "static_optimization"``, docs/calibration.md; the hybrid idea of CEINMS).
HYBRID_SOURCE = "static optimization (hybrid): " + SO_SOURCE
#: Bisection steps of the multiplier (2⁻⁶⁰ of the bracket: below float resolution).
_BISECTION_STEPS = 60


def has_emg(gait) -> bool:
    """Whether ``gait`` carries any EMG envelope (``gait.emg`` non-empty)."""
    return bool(getattr(gait, "emg", None))


def so_activation(coefficient: np.ndarray, required: np.ndarray) -> np.ndarray:
    """Per-sample min Σa² with Σ c_i a_i = required and 0 ≤ a ≤ 1, shape (M, N).

    Parameters
    ----------
    coefficient : ndarray, shape (M, N)
        Moment per unit activation c_i(t) [N·m].
    required : ndarray, shape (N,)
        Active moment to produce [N·m] (joint moment − passive moments).

    Returns
    -------
    ndarray, shape (M, N)
        Activations in [0, 1]; where the moment is out of reach, the bound nearest to it.
    """
    c = np.asarray(coefficient, dtype=float)
    r = np.asarray(required, dtype=float)
    # at |λ| = 1 / (smallest nonzero |c_i|) every active muscle is saturated: the bracket
    smallest = np.min(np.where(c != 0.0, np.abs(c), np.inf), axis=0)
    hi = 1.0 / np.maximum(np.where(np.isfinite(smallest), smallest, 1.0), 1e-9)
    lo = -hi
    for _ in range(_BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        moment = (c * np.clip(mid * c, 0.0, 1.0)).sum(axis=0)
        low = moment < r
        lo = np.where(low, mid, lo)
        hi = np.where(low, hi, mid)
    return np.clip(0.5 * (lo + hi) * c, 0.0, 1.0)


def so_test_activations(gait, muscles, geometry, *, curves, pennation: str, model_mass: float) -> xr.DataArray:
    """Static-optimization test curves of ``gait`` on ``muscles``/``geometry`` (module docstring).

    Returns
    -------
    xarray.DataArray
        (muscle, cycle) in [0, 1], peak 1 per muscle (a muscle never active stays 0), with the
        coordinates and attrs of :func:`exotendon.activation.test_activations` (``measured``
        all False, ``source`` :data:`SO_SOURCE`).
    """
    hip = np.asarray(gait.hip_angle, dtype=float)
    knee = np.asarray(gait.knee_angle, dtype=float)
    lmt = geometry_module.mtu_length(hip, knee, geometry)
    arms = geometry_module.moment_arms(hip, knee, geometry)
    vmt = -(arms.knee * np.asarray(gait.knee_velocity, float) + arms.hip * np.asarray(gait.hip_velocity, float))
    coef = _muscle.rigid_force_coefficients(lmt, vmt, muscles.arrays(), curves=curves, pennation=pennation)
    passive_joint = geometry_module.passive_hip_moment(hip, knee, law=geometry.passive_moment_law)
    required = (np.asarray(gait.hip_moment, float) * model_mass - passive_joint
                - (arms.hip * coef.passive).sum(axis=0))
    a = so_activation(arms.hip * coef.active, required)
    peak = a.max(axis=1, keepdims=True)
    a = np.where(peak > 0, a / np.where(peak > 0, peak, 1.0), 0.0)
    n = a.shape[1]
    phase = np.asarray(getattr(gait, "phase", np.arange(n) / n), dtype=float)
    names = list(muscles.names)
    return xr.DataArray(
        a, dims=("muscle", "cycle"),
        coords={"muscle": names, "cycle": 100.0 * phase, "measured": ("muscle", [False] * len(names))},
        name="test_activation",
        attrs={"units": "1", "long_name": "test activation (static optimization, no EMG)",
               "source": {m: SO_SOURCE for m in names}, "channels": {}, "normalize": "peak", "delay": 0.0,
               "delay_units": "s"},
    )


def hybrid_test_activations(test: xr.DataArray, gait, muscles, geometry, *, curves, pennation: str,
                            model_mass: float) -> xr.DataArray:
    """``test`` with the curve of every muscle not measured (``measured`` False, e.g. the iliopsoas's
    published pattern) replaced by its :func:`so_test_activations` curve; measured curves unchanged.

    The ``source`` of a replaced muscle is :data:`HYBRID_SOURCE`; ``measured`` stays False.

    Examples
    --------
    >>> from exotendon.gait import load_gait
    >>> from exotendon.calibration import CalibrationSettings
    >>> from exotendon.calibration.problem import resolve_model
    >>> from exotendon.activation import test_activations
    >>> from exotendon.curves import get_curve_set
    >>> g = load_gait(); s, m, geo = resolve_model(g, CalibrationSettings())
    >>> t = test_activations(g, muscles=m.names)
    >>> h = hybrid_test_activations(t, g, m, geo, curves=get_curve_set(s.curves), pennation=s.pennation,
    ...                             model_mass=s.model_mass)
    >>> [k for k in m.names if not (h.sel(muscle=k) == t.sel(muscle=k)).all()]
    ['iliopsoas']
    """
    unmeasured = ~np.asarray(test["measured"].values, dtype=bool)
    if not unmeasured.any():
        return test
    so = so_test_activations(gait, muscles, geometry, curves=curves, pennation=pennation, model_mass=model_mass)
    out = test.copy(data=np.where(unmeasured[:, None], so.values, test.values))
    source = dict(test.attrs["source"])
    source.update({m: HYBRID_SOURCE for m, u in zip(test["muscle"].values.tolist(), unmeasured) if u})
    out.attrs = {**test.attrs, "source": source}
    return out
