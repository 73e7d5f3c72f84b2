"""Steps 1-5 of the EMG-to-activation chain as array functions (docs/emg.md).

All act on the last axis (samples of one periodic cycle) and broadcast over muscles and over a
population of candidates.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import GaitDataError, ParameterError
from .settings import BASELINES, NORMALIZATIONS, SHAPE_FACTOR_MAX, SHAPE_FACTOR_MIN, UNIT_TOL

__all__ = ["as_envelopes", "remove_baseline", "normalize", "delay_envelopes", "spectral_delay",
           "spectral_delay_from_spectrum", "recursive_coefficients",
           "recursive_filter", "first_order_dynamics", "shape_factor_map", "shape_factor_derivative"]


# --------------------------------------------------------------------------- 1-2 processing


def as_envelopes(values: Any, name: str = "envelopes") -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} is not numeric; expected an (M, N) array of envelopes") from None
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[-1] < 3:
        raise ParameterError(f"{name} has shape {arr.shape}; expected (muscles, samples) with >= 3 samples")
    if not np.all(np.isfinite(arr)):
        raise GaitDataError(f"{name} holds NaN or inf; expected finite envelopes")
    return arr


def remove_baseline(envelopes: Any, method: str = "minimum", percentile: float = 5.0) -> np.ndarray:
    """Subtract each channel's baseline (its cycle minimum, or a low percentile) [same units].

    Parameters
    ----------
    envelopes : array_like, shape (M, N)
        Linear envelopes over one cycle, any units.
    method : {"minimum", "percentile", "none"}
        ``"minimum"``: ``e - min(e)``, 0 at the quietest sample. ``"percentile"``:
        ``max(e - P_p(e), 0)``, robust to a single low outlier. ``"none"``: as given.
    percentile : float
        ``p`` in % for ``"percentile"``, within [0, 50].

    Examples
    --------
    >>> remove_baseline([[0.4, 1.0, 0.5]]).tolist()
    [[0.0, 0.6, 0.09999999999999998]]
    """
    e = as_envelopes(envelopes)
    if method == "none":
        return e.copy()
    if method == "minimum":
        return e - e.min(axis=-1, keepdims=True)
    if method == "percentile":
        if not 0.0 <= percentile <= 50.0:
            raise ParameterError(f"percentile = {percentile}; expected within [0, 50] %")
        return np.maximum(e - np.percentile(e, percentile, axis=-1, keepdims=True), 0.0)
    raise ParameterError(f"method = {method!r}; expected one of {BASELINES}")


def normalize(envelopes: Any, method: str = "peak", reference: Any = None, *, clip: bool = True) -> np.ndarray:
    """Divide each channel by its cycle peak, or by a reference (e.g. MVC) value [1].

    Parameters
    ----------
    envelopes : array_like, shape (M, N)
        Baseline-removed envelopes.
    method : {"peak", "reference"}
        ``"peak"``: peak 1 over the cycle. ``"reference"``: ``e / reference``.
    reference : array_like, shape (M,), optional
        Positive reference per channel, in the envelope's units (required for "reference").
    clip : bool
        Clip to [0, 1] (a reference below the cycle's peak, or negative filter undershoot).

    Examples
    --------
    >>> normalize([[0.0, 2.0, 1.0]]).tolist()
    [[0.0, 1.0, 0.5]]
    >>> normalize([[0.0, 2.0, 1.0]], "reference", [4.0]).tolist()
    [[0.0, 0.5, 0.25]]
    """
    e = as_envelopes(envelopes)
    if method == "peak":
        ref = e.max(axis=-1)
        bad = np.flatnonzero(~(ref > 0))
        if bad.size:
            raise GaitDataError(f"envelope {int(bad[0])} has peak {ref[bad[0]]:.3g}; expected a positive peak")
    elif method == "reference":
        if reference is None:
            raise ParameterError("reference is missing; expected one positive value per channel")
        ref = np.broadcast_to(np.asarray(reference, dtype=float), e.shape[:1])
        if not np.all(np.isfinite(ref) & (ref > 0)):
            raise ParameterError(f"reference = {np.asarray(reference).tolist()}; expected positive finite values")
    else:
        raise ParameterError(f"method = {method!r}; expected one of {NORMALIZATIONS}")
    out = e / ref[:, None]
    return np.clip(out, 0.0, 1.0) if clip else out


# --------------------------------------------------------------------------- 3 delay


def delay_envelopes(envelopes: Any, delay: Any, cycle_time_s: float) -> np.ndarray:
    """Per-muscle periodic delay ``e_m(t - d_m)`` with linear interpolation between samples.

    Parameters
    ----------
    envelopes : array_like, shape (M, N)
        Periodic envelopes on the cycle grid.
    delay : float or array_like, shape (M,) or (P, M)
        Delay per muscle [s] (a population gives the leading axis), ``0 <= d < cycle_time_s``.
    cycle_time_s : float
        Stride time [s].

    Returns
    -------
    numpy.ndarray, shape (M, N) or (P, M, N)
        Each value is a convex combination of two samples, so [0, 1] is preserved.

    Examples
    --------
    >>> delay_envelopes([[0.0, 1.0, 0.0, 0.0]], 0.375, 1.0).tolist()
    [[0.0, 0.0, 0.5, 0.5]]
    """
    e = as_envelopes(envelopes)
    m, n = e.shape
    d = np.asarray(delay, dtype=float)
    if not np.all(np.isfinite(d)) or np.any(d < 0) or np.any(d >= cycle_time_s):
        raise ParameterError(f"delay = {d.tolist()} s; expected within [0, cycle_time_s = {cycle_time_s:g}) s")
    d = np.broadcast_to(d, d.shape[:-1] + (m,)) if d.ndim else np.full(m, float(d))
    shift = d / cycle_time_s * n  # (..., M) samples
    whole = np.floor(shift)
    frac = (shift - whole)[..., None]  # the same fraction at every sample of a row
    # out[k] = (1 - frac) e[k - whole] + frac e[k - whole - 1], periodic; flat indices per row
    base = (np.arange(m) * n)[..., :, None]
    j0 = base + np.mod(np.arange(n) - whole[..., None].astype(np.intp), n)
    j1 = base + np.mod(np.arange(n) - whole[..., None].astype(np.intp) - 1, n)
    flat = e.ravel()
    return (1.0 - frac) * flat[j0] + frac * flat[j1]


def spectral_delay(envelopes: Any, delay: Any, cycle_time_s: float) -> np.ndarray:
    """Per-muscle periodic delay ``e_m(t - d_m)`` by a Fourier phase shift, clipped to [0, 1].

    Smooth in ``d`` (linear interpolation, :func:`delay_envelopes`, has a kink at every whole
    sample), so a gradient-based polish can move the delays; exact for whole-sample delays. The
    band-limited interpolant can overshoot a little between samples, hence the clip.

    Parameters
    ----------
    envelopes : array_like, shape (M, N)
        Periodic envelopes in [0, 1] on the cycle grid.
    delay : float or array_like, shape (M,) or (P, M)
        Delay per muscle [s].
    cycle_time_s : float
        Stride time [s].

    Returns
    -------
    numpy.ndarray, shape (M, N) or (P, M, N)

    Examples
    --------
    >>> import numpy as np
    >>> e = 0.5 + 0.5 * np.sin(2 * np.pi * np.arange(8) / 8)
    >>> np.allclose(spectral_delay(e[None], 0.25, 1.0)[0], np.roll(e, 2))
    True
    """
    e = as_envelopes(envelopes)
    m, n = e.shape
    d = np.asarray(delay, dtype=float)
    if not np.all(np.isfinite(d)):
        raise ParameterError(f"delay = {d.tolist()} s; expected finite delays")
    d = np.broadcast_to(d, d.shape[:-1] + (m,)) if d.ndim else np.full(m, float(d))
    return spectral_delay_from_spectrum(np.fft.rfft(e, axis=-1), n, d, cycle_time_s)


def spectral_delay_from_spectrum(spectrum: np.ndarray, n: int, delay: np.ndarray, cycle_time_s: float) -> np.ndarray:
    """:func:`spectral_delay` of envelopes given by their spectrum, for many delays of the same envelopes.

    Parameters
    ----------
    spectrum : ndarray, shape (M, n // 2 + 1)
        ``numpy.fft.rfft(e, axis=-1)`` of the periodic envelopes e (M, n), computed once.
    n : int
        Samples per cycle.
    delay : ndarray, shape (M,) or (..., M)
        Delay per muscle [s], finite (not checked here; :func:`spectral_delay` checks).
    cycle_time_s : float
        Stride time [s].

    Returns
    -------
    numpy.ndarray, shape (..., M, n), clipped to [0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> e = 0.5 + 0.5 * np.sin(2 * np.pi * np.arange(8) / 8)
    >>> out = spectral_delay_from_spectrum(np.fft.rfft(e[None]), 8, np.array([0.25]), 1.0)
    >>> bool(np.array_equal(out, spectral_delay(e[None], 0.25, 1.0)))
    True
    """
    k = np.arange(spectrum.shape[-1])
    # the phase factors, their product with the spectrum and the clip in place (the operations
    # and operand order of the expressions: the same bits without two (..., M, K) temporaries)
    phase = -2j * np.pi * k * (np.asarray(delay, dtype=float) / cycle_time_s)[..., None]  # (..., M, K)
    np.exp(phase, out=phase)
    np.multiply(spectrum, phase, out=phase)
    out = np.fft.irfft(phase, n=n, axis=-1)
    return np.clip(out, 0.0, 1.0, out=out)


# --------------------------------------------------------------------------- 4 dynamics


def recursive_coefficients(tau1: Any, tau2: Any, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(alpha, beta1, beta2)`` of the Lloyd & Besier (2003) filter from two time constants [s].

    ``gamma_i = -exp(-dt / tau_i)``, ``beta1 = gamma1 + gamma2``, ``beta2 = gamma1 gamma2``,
    ``alpha = 1 + beta1 + beta2`` (unit DC gain, the constraint ``alpha - beta1 - beta2 = 1`` in
    their sign convention). Their stability constraint is ``|gamma_i| < 1``; here
    ``-1 < gamma_i < 0`` (two real poles in (0, 1)): the impulse response is then non-negative,
    so the filtered excitation stays within the range of the input.

    Examples
    --------
    >>> a, b1, b2 = recursive_coefficients(0.01, 0.02, 0.01)
    >>> round(float(b1), 4), round(float(b2), 4), round(float(a / (1 + b1 + b2)), 12)
    (-0.9744, 0.2231, 1.0)
    """
    t1, t2 = np.asarray(tau1, dtype=float), np.asarray(tau2, dtype=float)
    if np.any(~(t1 > 0)) or np.any(~(t2 > 0)):
        raise ParameterError("tau1, tau2 must be > 0 s; expected positive time constants")
    g1, g2 = -np.exp(-dt / t1), -np.exp(-dt / t2)
    b1, b2 = g1 + g2, g1 * g2
    return 1.0 + b1 + b2, b1, b2


def recursive_filter(excitation: Any, tau1: Any, tau2: Any, cycle_time_s: float) -> np.ndarray:
    """Steady periodic solution of ``u_t = alpha e_t - beta1 u_(t-1) - beta2 u_(t-2)`` [1].

    Solved exactly by the discrete Fourier transform (the periodic solution of a stable
    linear recursion is the circular convolution with its impulse response):
    ``U_k = alpha E_k / (1 + beta1 w_k + beta2 w_k^2)``, ``w_k = exp(-2 pi i k / N)``.

    Parameters
    ----------
    excitation : array_like, shape (..., M, N)
        Delayed excitations on the cycle grid.
    tau1, tau2 : float or array_like, broadcastable to (..., M)
        Time constants [s] (:func:`recursive_coefficients`).
    cycle_time_s : float
        Stride time [s]; the sample interval is ``cycle_time_s / N``.

    Examples
    --------
    >>> import numpy as np
    >>> recursive_filter(np.full((1, 50), 0.3), 0.02, 0.05, 1.0).round(12).max()
    np.float64(0.3)
    """
    e = np.asarray(excitation, dtype=float)
    n = e.shape[-1]
    alpha, b1, b2 = recursive_coefficients(tau1, tau2, cycle_time_s / n)
    w = np.exp(-2j * np.pi * np.arange(n // 2 + 1) / n)
    h = alpha[..., None] / (1.0 + b1[..., None] * w + b2[..., None] * w * w)
    return np.fft.irfft(np.fft.rfft(e, axis=-1) * h, n=n, axis=-1)


#: Largest -log of the one-cycle decay the periodic first-order solve handles (exp overflow).
MAX_DECAY = 600.0


def first_order_dynamics(
    excitation: Any,
    tau_activation: Any,
    tau_deactivation: Any,
    cycle_time_s: float,
    *,
    max_iterations: int = 30,
) -> np.ndarray:
    """Steady periodic solution of first-order activation/deactivation dynamics [1].

    ``da/dt = (e - a) / tau`` with ``tau = tau_activation`` where ``e > a`` and
    ``tau_deactivation`` otherwise (Thelen 2003's time constants), integrated exactly for ``e``
    held over each sample: ``a_(k+1) = c_k a_k + (1 - c_k) e_k``, ``c_k = exp(-dt / tau_k)``.
    For a given activation/deactivation pattern the periodic solution of this linear recursion
    is exact (cumulative products, no loop over samples); the pattern is then updated from the
    solution until it no longer changes (a fixed point, typically 2-5 iterations).

    Parameters
    ----------
    excitation : array_like, shape (..., M, N)
        Delayed excitations in [0, 1].
    tau_activation, tau_deactivation : float or array_like, broadcastable to (..., M)
        Time constants [s].
    cycle_time_s : float
        Stride time [s].
    max_iterations : int
        Cap on the pattern iterations.

    Examples
    --------
    >>> import numpy as np
    >>> first_order_dynamics(np.full((1, 20), 0.4), 0.015, 0.05, 1.0).round(12).max()
    np.float64(0.4)
    """
    e = np.asarray(excitation, dtype=float)
    n = e.shape[-1]
    dt = cycle_time_s / n
    ta = np.asarray(tau_activation, dtype=float)[..., None]
    td = np.asarray(tau_deactivation, dtype=float)[..., None]
    if np.any(~(ta > 0)) or np.any(~(td > 0)):
        raise ParameterError("tau_activation, tau_deactivation must be > 0 s; expected positive time constants")
    worst = n * dt / float(min(ta.min(), td.min()))
    if worst > MAX_DECAY:
        raise ParameterError(
            f"tau = {min(ta.min(), td.min()):.3g} s on a {n}-sample cycle of {cycle_time_s:g} s; "
            f"expected cycle_time_s / tau <= {MAX_DECAY:g}"
        )
    log_ca, log_cd = -dt / ta, -dt / td
    active = np.ones(np.broadcast_shapes(e.shape, ta.shape, td.shape), dtype=bool)
    a = e
    for _ in range(max_iterations):
        log_c = np.where(active, log_ca, log_cd)
        big_l = np.cumsum(log_c, axis=-1)  # L_(k+1) = sum_(j<=k) log c_j
        gain = -np.expm1(log_c) * e * np.exp(-big_l)  # (1 - c_j) e_j / Phi_(j+1)
        s = np.cumsum(gain, axis=-1)
        phi_n = np.exp(big_l[..., -1:])
        a0 = phi_n * s[..., -1:] / (1.0 - phi_n)
        # a_(k+1) = Phi_(k+1) (a_0 + S_(k+1)); roll so that index k holds a_k
        a = np.roll(np.exp(big_l) * (a0 + s), 1, axis=-1)
        new = e > a
        if np.array_equal(new, active):
            break
        active = new
    return a


def shape_factor_map(u: Any, shape_factor: Any) -> np.ndarray:
    """Nonlinear excitation-to-activation map ``a = (exp(A u) - 1) / (exp(A) - 1)`` [1].

    Lloyd & Besier (2003), ``A in [-3, 0]`` (0: the linear limit ``a = u``). Monotone, ``a(0) = 0``,
    ``a(1) = 1``; ``A < 0`` raises low excitations (concave).

    Examples
    --------
    >>> shape_factor_map([0.0, 0.5, 1.0], -2.0).round(4).tolist()
    [0.0, 0.7311, 1.0]
    """
    u = np.asarray(u, dtype=float)
    a_ = np.asarray(shape_factor, dtype=float)
    if np.any(a_ < SHAPE_FACTOR_MIN - UNIT_TOL) or np.any(a_ > SHAPE_FACTOR_MAX + UNIT_TOL):
        raise ParameterError(
            f"shape_factor = {a_.ravel()[0]:g}; expected within [{SHAPE_FACTOR_MIN:g}, {SHAPE_FACTOR_MAX:g}]"
        )
    small = np.abs(a_) < 1e-8
    safe = np.where(small, -1.0, a_)
    out = np.asarray(safe * u)  # then in place: the expression's operations, no temporaries
    np.expm1(out, out=out)
    out /= np.expm1(safe)
    np.copyto(out, np.broadcast_to(u, out.shape), where=small)  # A = 0: the identity map
    return out


def shape_factor_derivative(u: Any, shape_factor: Any) -> np.ndarray:
    """``da/du = A exp(A u) / (exp(A) - 1)`` of :func:`shape_factor_map` [1].

    Examples
    --------
    >>> shape_factor_derivative([0.0, 1.0], 0.0).tolist()
    [1.0, 1.0]
    """
    u = np.asarray(u, dtype=float)
    a_ = np.asarray(shape_factor, dtype=float)
    small = np.abs(a_) < 1e-8
    safe = np.where(small, -1.0, a_)
    return np.where(small, np.ones_like(u), safe * np.exp(safe * u) / np.expm1(safe))


