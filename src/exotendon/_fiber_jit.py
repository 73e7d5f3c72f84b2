"""Compiled fiber-state passes of the stiffness sweep (issue 13): the compliant (or rigid) inverse
dynamics at the sweep's forces, the seed rule's a = 0 force and the static optimization's
linearization, fused and in blocks of cells that stay in cache.

Each pass is, per block: a compiled (numba) stage that reads the forces and writes the
arguments of the curves, the curves evaluated in place (:mod:`exotendon._curve_blocks`, the same
bits as :mod:`exotendon.curves`), and a compiled stage that finishes the arithmetic and writes the
results directly into the output arrays (no full-size temporaries, no ``MuscleState``). The
arithmetic is that of the NumPy reference each pass replaces, in the same order:

* :meth:`FiberPass.state` — :func:`exotendon.muscle.inverse_dynamics` (fiber length, periodic
  fiber velocity, activation, powers, the luo2022 metabolic power of eqs. 12–14) at forces
  (K, M, N), returned as a :class:`FiberState`;
* :meth:`FiberPass.passive` — the seed rule's a = 0 force (its a = 1 force and the seed
  iteration are :mod:`exotendon._seed_iteration`'s);
* :class:`SampleLinearization` — :meth:`exotendon.muscle.CompliantLinearization.coefficients`
  (defined in :mod:`exotendon._so_linear`, re-exported here).

So the sweep's answers are unchanged bit for bit (tests/unit/test_fiber_jit.py compares each
pass with its reference on the stored calibration, with ``array_equal``).

Examples
--------
>>> import numpy as np
>>> from exotendon.curves import get_curve_set
>>> from exotendon.muscle import inverse_dynamics
>>> from exotendon.parameters import luo2022_subject
>>> m = luo2022_subject().arrays()
>>> t = np.arange(50) / 50
>>> lmt = (m.tendon_slack_length * 1.02 + m.optimal_fiber_length)[:, None] + 0.01 * np.sin(2 * np.pi * t)
>>> vmt = 0.01 * 2 * np.pi * np.cos(2 * np.pi * t) / 1.1 + np.zeros((4, 1))
>>> force = np.full((3, 4, 50), 400.0) * np.array([1.0, 1.5, 2.0])[:, None, None]
>>> state = FiberPass(lmt, vmt, m, get_curve_set("luo2022"), tendon="compliant", pennation="none",
...                   stride_time=1.1).state(force)
>>> ref = inverse_dynamics(lmt, force, m, stride_time=1.1, mtu_velocity=vmt)
>>> bool(np.array_equal(state.activation, ref.activation)), state.metabolic_power.shape
(True, (3, 4, 50))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from ._curve_blocks import curve_blocks
from ._jit_scalars import fiber_at, slack
from ._so_linear import SampleLinearization
from .curves import TENDON_STRAIN_AT_ONE_NORM_FORCE
from .muscle import ACTIVE_MULTIPLIER_FLOOR, MIN_FIBER_PROJECTION
from .numerics import periodic_derivative

__all__ = ["FiberState", "FiberPass", "SampleLinearization", "BLOCK_CELLS"]

#: Cells (stiffness × muscle × sample) per block: 2¹⁴ cells = 128 kB per buffer, so a block's
#: dozen buffers stay in the 2nd-level cache (the values do not depend on it).
BLOCK_CELLS = 2 ** 14
_J = dict(cache=True, error_model="numpy", nogil=True)


def _fd4() -> np.ndarray:
    """The weights of :func:`exotendon.numerics.periodic_derivative` (``fd4``) on the samples
    n − 2, n − 1, n + 1, n + 2 (times the step), read off the function itself (exact)."""
    d = periodic_derivative(np.eye(5), 5.0)  # step 1: row j is the derivative of e_j
    return np.array([d[0, 2], d[1, 2], d[3, 2], d[4, 2]])


@dataclass(frozen=True)
class FiberState:
    """The sweep's fiber state at its forces, arrays (K, M, N) in SI units (the fields of
    :class:`exotendon.muscle.MuscleState` the sweep reports, computed as that class's)."""

    activation: np.ndarray
    tendon_length: np.ndarray  # m
    fiber_length: np.ndarray  # m
    fiber_velocity: np.ndarray  # m/s, lengthening +
    fiber_power: np.ndarray  # W
    mtu_power: np.ndarray  # W
    metabolic_power: np.ndarray  # W


# ---------------------------------------------------------------------------------------------
# compiled stages over stiffness rows (K, M, N): rows[j0:j1] of ``force``, cells in block order
# ---------------------------------------------------------------------------------------------
@njit(**_J)
def _normalized_force(force, rows, j0, j1, fmax, out):
    """max(F / F_max, 0) of rows ``rows[j0:j1]`` of ``force`` (K, M, N), flat in ``out``."""
    _, m, n = force.shape
    c = 0
    for j in range(j0, j1):
        r = rows[j]
        for i in range(m):
            for s in range(n):
                out[c] = slack(force[r, i, s] / fmax[i])
                c += 1


@njit(**_J)
def _geometry(strain_c, nrows, compliant, lmt, ls, l0, height, strain_scale, lt_b, lm_b, cos_b, lnorm_b):
    """Fiber geometry of ``nrows`` rows from the curve strains ``strain_c`` (compliant tendon;
    rigid: L_T = L_s): L_T, L_M (projection clamped at MIN_FIBER_PROJECTION l0), cos α, l̃."""
    m, n = lmt.shape
    c = 0
    for _ in range(nrows):
        for i in range(m):
            x_min = MIN_FIBER_PROJECTION * l0[i]
            for s in range(n):
                if compliant:
                    lt = ls[i] * (1.0 + strain_c[c] / strain_scale[i])
                else:
                    lt = ls[i]
                x, lm = fiber_at(lmt[i, s] - lt, x_min, height[i])
                lt_b[c] = lt
                lm_b[c] = lm
                cos_b[c] = x / lm
                lnorm_b[c] = lm / l0[i]
                c += 1


@njit(**_J)
def _velocity(lm_b, cos_b, nrows, compliant, vmt, vmax, fd4, step, vm_b, vnorm_b):
    """Fiber velocity of ``nrows`` rows (periodic fd4 derivative of L_M over the stride; rigid
    tendon: cos α V_MT) and ṽ = −V_M / V_max."""
    m, n = vmt.shape
    a0, a1, a2, a3 = fd4[0], fd4[1], fd4[2], fd4[3]
    for r in range(nrows):
        for i in range(m):
            c0 = (r * m + i) * n
            for s in range(n):
                if compliant:
                    vm = _fd4_at(lm_b, c0, s, n, a0, a1, a2, a3) / step
                else:
                    vm = cos_b[c0 + s] * vmt[i, s]
                vm_b[c0 + s] = vm
                vnorm_b[c0 + s] = -vm / vmax[i]


@njit(inline="always", **_J)
def _fd4_at(y, c0, s, n, a0, a1, a2, a3):
    """Σ of numerics.periodic_derivative's fd4 terms (weights a0…a3) at sample s of the periodic
    row y[c0:c0 + n], before the division by the step, in its order: y[s−2], y[s−1], y[s+1], y[s+2]."""
    if 2 <= s < n - 2:
        return a0 * y[c0 + s - 2] + a1 * y[c0 + s - 1] + a2 * y[c0 + s + 1] + a3 * y[c0 + s + 2]
    return (a0 * y[c0 + (s - 2) % n] + a1 * y[c0 + (s - 1) % n]
            + a2 * y[c0 + (s + 1) % n] + a3 * y[c0 + (s + 2) % n])


@njit(inline="always", **_J)
def _floored(fl, fv):
    d = fl * fv
    return ACTIVE_MULTIPLIER_FLOOR if abs(d) < ACTIVE_MULTIPLIER_FLOOR else d


@njit(**_J)
def _state_finish(force, rows, j0, j1, fmax, vmax, vmt, fl_b, fpe_b, fv_b, fme_b, lt_b, lm_b, cos_b, vm_b,
                  activation, tendon_length, fiber_length, fiber_velocity, fiber_power, mtu_power, metabolic):
    """The inverse dynamics' activation b = (F/cos α − F_max f_PE)/(F_max f_L f_V), the powers and
    P_ME = max(b, 0) F_max V_max f_ME, written into rows ``rows[j0:j1]`` of the (K, M, N) outputs."""
    _, m, n = force.shape
    c = 0
    for j in range(j0, j1):
        r = rows[j]
        for i in range(m):
            for s in range(n):
                ft = force[r, i, s]
                cos_a = cos_b[c]
                a = (ft / cos_a - fmax[i] * fpe_b[c]) / (fmax[i] * _floored(fl_b[c], fv_b[c]))
                activation[r, i, s] = a
                tendon_length[r, i, s] = lt_b[c]
                fiber_length[r, i, s] = lm_b[c]
                fiber_velocity[r, i, s] = vm_b[c]
                fiber_power[r, i, s] = -(ft / cos_a) * vm_b[c]
                mtu_power[r, i, s] = -ft * vmt[i, s]
                metabolic[r, i, s] = (0.0 if a < 0.0 else a) * fmax[i] * vmax[i] * fme_b[c]
                c += 1


@njit(**_J)
def _passive_finish(fmax, fpe_b, cos_b, out):
    """F(a = 0) = cos α F_max f_PE of one (M, N) row, flat."""
    m = fmax.size
    n = out.size // m
    for i in range(m):
        for s in range(n):
            c = i * n + s
            out[c] = cos_b[c] * fmax[i] * fpe_b[c]


class FiberPass:
    """The compiled fiber-state passes of one sweep model (parameters and curves, built once; each
    pass allocates its own block buffers, so concurrent passes on one instance are safe).

    ``lmt``, ``vmt`` (M, N) [m, m/s] are the MTU length and velocity over the cycle, ``arrays``
    the muscles' :class:`~exotendon.parameters.MuscleArrays`, ``curves`` the curve set,
    ``tendon`` / ``pennation`` the model's choices and ``stride_time`` [s] the cycle.
    """

    def __init__(self, lmt: np.ndarray, vmt: np.ndarray, arrays: Any, curves: Any, *, tendon: str,
                 pennation: str, stride_time: float) -> None:
        f = lambda a: np.require(a, dtype=float, requirements=("C", "W"))  # noqa: E731  (read-only too: one signature)
        self.lmt, self.vmt = f(lmt), f(vmt)
        m, n = self.lmt.shape
        self.fmax, self.l0, self.ls = f(arrays.max_isometric_force), f(arrays.optimal_fiber_length), f(
            arrays.tendon_slack_length)
        self.vmax = f(arrays.max_fiber_velocity)
        self.height = f(arrays.fiber_thickness) if pennation == "constant_thickness" else np.zeros(m)
        self.strain_scale = f(TENDON_STRAIN_AT_ONE_NORM_FORCE / np.asarray(arrays.tendon_strain_at_one_norm_force,
                                                                         dtype=float))
        self.compliant = tendon == "compliant"
        self.curves = curve_blocks(curves)
        self.fd4 = _fd4()
        self.step = float(stride_time) / n
        self.block_rows = max(1, BLOCK_CELLS // (m * n))

    def _buffers(self, nrows: int) -> dict[str, np.ndarray]:
        """A pass's block buffers for ``nrows`` rows (one set per call: the instance is shared by the
        model's users)."""
        size = min(self.block_rows, max(nrows, 1)) * self.lmt.size
        block = np.empty((12, size))
        return dict(zip(("a", "b", "lt", "lm", "cos", "lnorm", "vm", "vnorm", "fl", "fpe", "fv", "fme"), block))

    def _fiber(self, force: np.ndarray, rows: np.ndarray, j0: int, j1: int,
               buffers: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Stage 1 and the curves of rows ``rows[j0:j1]``: ``buffers`` trimmed to the block."""
        cells = (j1 - j0) * self.lmt.size
        b = {k: v[:cells] for k, v in buffers.items()}
        if self.compliant:
            _normalized_force(force, rows, j0, j1, self.fmax, b["a"])
            self.curves.tendon_force_length_inverse(b["a"], b["b"])
        _geometry(b["b"], j1 - j0, self.compliant, self.lmt, self.ls, self.l0, self.height, self.strain_scale,
                  b["lt"], b["lm"], b["cos"], b["lnorm"])
        self.curves.active_force_length(b["lnorm"], b["fl"])
        self.curves.passive_force_length(b["lnorm"], b["fpe"])
        self._velocity(b, j1 - j0)
        return b

    def _velocity(self, b: dict[str, np.ndarray], nrows: int) -> None:
        _velocity(b["lm"], b["cos"], nrows, self.compliant, self.vmt, self.vmax, self.fd4, self.step, b["vm"],
                  b["vnorm"])
        self.curves.force_velocity(b["vnorm"], b["fv"])

    def _blocks(self, rows: np.ndarray):
        for j0 in range(0, rows.size, self.block_rows):
            yield j0, min(j0 + self.block_rows, rows.size)

    def state(self, force: np.ndarray) -> FiberState:
        """The inverse dynamics (compliant or rigid tendon) at MTU forces ``force`` (K, M, N) [N]."""
        force = np.ascontiguousarray(force, dtype=float)
        # one allocation for the seven results: above 4 MiB NumPy asks for huge pages, and seven
        # separate 3 MB arrays (K = 1001) cost 3x the pass in page faults
        out = FiberState(*np.empty((7,) + force.shape))
        rows = np.arange(force.shape[0])
        buffers = self._buffers(rows.size)
        for j0, j1 in self._blocks(rows):
            b = self._fiber(force, rows, j0, j1, buffers)
            self.curves.metabolic_rate(b["vnorm"], b["fme"])
            _state_finish(force, rows, j0, j1, self.fmax, self.vmax, self.vmt, b["fl"], b["fpe"], b["fv"], b["fme"],
                          b["lt"], b["lm"], b["cos"], b["vm"], out.activation, out.tendon_length, out.fiber_length,
                          out.fiber_velocity, out.fiber_power, out.mtu_power, out.metabolic_power)
        return out

    def passive(self, force: np.ndarray) -> np.ndarray:
        """F at a = 0, cos α F_max f_PE [N], at the fiber state of forces ``force`` (M, N) (pointwise)."""
        b = self._fiber(np.ascontiguousarray(force[None], dtype=float), np.zeros(1, dtype=np.int64), 0, 1,
                        self._buffers(1))
        out = np.empty(force.size)
        _passive_finish(self.fmax, b["fpe"], b["cos"], out)
        return out.reshape(force.shape)
