"""The pattern-search polish's forward model by muscle rows (:class:`MuscleRows`).

A polish trial moves one unknown, which enters the forward model of one muscle (or of the
muscles one lever-arm angle belongs to): :class:`MuscleRows` computes only the rows of the
(member, muscle) pairs whose unknowns differ from a reference point and copies the others.
Every row is computed with the operations of the population's forward model
(:func:`exotendon.calibration.problem.step_h_forces`), elementwise or along the row, so the
numbers are those of the whole population, bit for bit (tests/unit/test_calibration.py).

Examples
--------
>>> from exotendon.gait import load_gait
>>> from exotendon.calibration import CalibrationSettings
>>> from exotendon.calibration.problem import Problem, unpack
>>> rows = MuscleRows.of(Problem.build(load_gait(), CalibrationSettings()), unpack)
>>> rows.depends.shape              # (unknowns of the step-H vector, muscles)
(30, 4)
"""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..emg import shape_factor_map, spectral_delay_from_spectrum
from .kernel import delayed_activation, forward_fixed, lever_arm_paths, rigid_forces, scaled_activation

__all__ = ["MuscleRows", "ROW_UNKNOWNS"]

#: The per-muscle unknowns of :func:`exotendon.calibration.problem.unpack` that a muscle's row
#: of the forward model reads (each (P, M)); a lever-arm geometry's rows also read their β⁰.
ROW_UNKNOWNS = ("scale", "delay", "gain", "offset", "shape", "strength", "l0_factor", "slack_factor")
#: The per-member arrays of a lever-arm geometry's forward model that the rows hold beside the forces.
PATH_KEYS = ("hip_arm", "knee_arm", "mtu_length", "mtu_velocity")
_ARRAY_FIELDS = ("optimal_fiber_length", "tendon_slack_length", "max_isometric_force", "max_fiber_velocity")


class MuscleRows:
    """The forward rows of one reference member, for a population near it.

    With pennation "none" and the EMG test curves, muscle i's force, activation and fiber
    stretch (and, with a lever-arm geometry, its MTU length, velocity and moment arms) depend
    only on the unknowns of muscle i (its delay, gain, baseline, shape factor, strength, l0 and
    L_s factors; the force scale m or n; the β⁰ of its lever arms) and every operation is
    elementwise or along that muscle's own row.  :meth:`forward` computes the rows whose
    unknowns differ from the reference (:meth:`set`) and copies the others: the same numbers,
    bit for bit, as the forward model of the whole population.

    Parameters
    ----------
    depends : ndarray of bool, shape (S, M)
        Whether unknown s (of the full vector) enters the row of muscle m.
    spectrum : ndarray, optional
        ``rfft`` of the problem's EMG activation (M, K) (a lever-arm geometry: the delay per row).
    """

    def __init__(self, depends: np.ndarray, spectrum: np.ndarray | None = None) -> None:
        self.depends = np.asarray(depends, dtype=bool)
        self.spectrum = spectrum
        self.x: np.ndarray | None = None
        self._subsets: dict[bytes, Any] = {}  # muscle indices -> their rows of the fixed inputs

    @classmethod
    def of(cls, problem: Any, unpack: Any) -> "MuscleRows | None":
        """The rows of ``problem`` (pennation "none", the EMG test curves; the fixed inputs, or
        a lever-arm geometry without per-muscle factors), else None; which unknown enters which
        muscle's row is read off ``unpack`` (problem.unpack) and the geometry's joint arrays."""
        generic = problem.fixed is None
        if (problem.settings.pennation != "none" or problem.settings.test_curves != "emg"
                or (generic and (not problem.n_beta or problem.n_subject_factors))):
            return None
        s, m = problem.bounds.shape[0], problem.flexor.size
        x = np.repeat(problem.bounds.mean(axis=1)[:, None], s + 1, axis=1)
        x[np.arange(s), np.arange(1, s + 1)] += 0.25 * np.diff(problem.bounds, axis=1)[:, 0]  # column s + 1 moves s
        u = unpack(problem, x)
        if any(np.shape(u[k]) != (s + 1, m) for k in ROW_UNKNOWNS):
            return None
        depends = np.any([u[k][1:] != u[k][:1] for k in ROW_UNKNOWNS], axis=0)
        if not generic:
            return cls(depends)
        moved = u["beta0"][1:] != u["beta0"][:1]  # (S, B)
        for _, _, _, idx in problem.constants["joints"].values():  # β_b moves the muscles it is an angle of
            depends[:, idx >= 0] |= moved[:, idx[idx >= 0]]
        return cls(depends, np.fft.rfft(np.asarray(problem.emg, dtype=float), axis=-1))

    def set(self, problem: Any, x: np.ndarray, u: dict[str, np.ndarray], fwd: dict[str, np.ndarray]) -> None:
        """Make the member ``x`` (S,) the reference: ``u`` its unpacked unknowns, ``fwd`` its
        forward model (P = 1)."""
        self.x = np.array(x, dtype=float)
        keys = ("force", "fiber_stretch") + (PATH_KEYS if problem.fixed is None else ())
        self.rows = {k: np.array(fwd[k][0]) for k in keys}
        if problem.fixed is None:
            self.rows["envelope"] = self._envelope(problem, self.spectrum, u["delay"], u["shape"])[0]
        else:
            self.rows["envelope"] = delayed_activation(problem.fixed, problem.emg.shape[-1], u["delay"], u["shape"])[0]
        emg = problem.constants["emg"]
        self.emg_r2 = emg.r2(fwd["activation"])[0] if emg is not None and emg.total > 0 else None  # (M,)

    @staticmethod
    def _envelope(problem: Any, spectrum: np.ndarray, delay: np.ndarray, shape: np.ndarray) -> np.ndarray:
        """The delayed, shape-mapped activation e of step_h_activation without the fixed inputs."""
        e = spectral_delay_from_spectrum(spectrum, problem.emg.shape[-1], delay, float(problem.gait.stride_time))
        return shape_factor_map(e, np.asarray(shape, float)[..., None])

    def _subset(self, problem: Any, i: np.ndarray) -> SimpleNamespace:
        """The forward model's inputs of the muscles ``i`` (one per changed pair), cached: the
        trials of every sweep change the same pattern of muscles."""
        key = i.tobytes()
        if key in self._subsets:
            return self._subsets[key]
        if problem.fixed is not None:
            f = problem.fixed
            sub = replace(f, **{k: getattr(f, k)[i] for k in ("mtu_length", "mtu_velocity", "shortening_velocity",
                                                              "hip_arm", "knee_arm", "spectrum", "fmax", "l0", "ls",
                                                              "vmax", "cos_alpha0")})
            out = SimpleNamespace(fixed=sub, curves=problem.curves, base_scale=problem.base_scale[i])
        else:  # each pair's β⁰ of a joint is column (joint offset + pair) of a (1, 2 T) angle row
            arrays, t = problem.arrays_h, i.size
            l0 = np.asarray(arrays.optimal_fiber_length, dtype=float) * np.cos(np.asarray(arrays.pennation_angle))
            joints = {j: (r[i], s[i], k[i], n * t + np.arange(t))
                      for n, (j, (r, s, k, _)) in enumerate(problem.constants["joints"].items())}
            out = SimpleNamespace(
                curves=problem.curves, hip=problem.hip, knee=problem.knee, base_scale=problem.base_scale[i],
                geometry=SimpleNamespace(neutral_mtu_length=problem.geometry.neutral_mtu_length[i]),
                constants={"joints": joints}, spectrum=self.spectrum[i], l0=l0[i],
                beta_index=[np.where(idx < 0, 0, idx)[i] for _, _, _, idx in problem.constants["joints"].values()],
                arrays=SimpleNamespace(**{k: np.asarray(getattr(arrays, k), dtype=float)[i] for k in _ARRAY_FIELDS}))
        self._subsets[key] = out
        return out

    def changed(self, x: np.ndarray) -> np.ndarray:
        """(P, M): whether member p's row of muscle m differs from the reference's inputs."""
        differs = np.asarray(x, dtype=float) != self.x[:, None]  # (S, P); NaN differs
        return (differs[:, :, None] & self.depends[:, None, :]).any(axis=0)

    def forward(self, problem: Any, x: np.ndarray, u: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``force``, ``activation``, ``fiber_stretch`` of the population ``x`` (S, P), ``u``
        its unpacked unknowns: the changed rows computed, the others the reference's (and
        ``hip_arm``, ``knee_arm``, ``mtu_length``, ``mtu_velocity``: the fixed ones, or the
        lever-arm geometry's rows).  The activation is ``o + (1 − o) g e`` on the whole
        population, as step_h_activation computes it (the same array layout, on which the
        objective's sums depend)."""
        p = u["gain"].shape[0]
        out = {k: np.array(np.broadcast_to(v, (p,) + v.shape), order="C") for k, v in self.rows.items()}
        if problem.fixed is None:  # step_h_activation's layout there, muscle-major (the delays are x's rows)
            envelope = self.rows["envelope"]
            out["envelope"] = np.empty((envelope.shape[0], p, envelope.shape[1])).transpose(1, 0, 2)
            out["envelope"][...] = envelope
        j, i = np.nonzero(self.changed(x))
        if j.size:  # the changed (member, muscle) pairs as the muscles of one member
            sub = self._subset(problem, i)
            pu = {k: u[k][j, i][None] for k in ROW_UNKNOWNS}
            if problem.fixed is not None:
                e = delayed_activation(sub.fixed, problem.emg.shape[-1], pu["delay"], pu["shape"])
                out["envelope"][j, i] = e[0]
                rows = forward_fixed(sub, pu, scaled_activation(pu["offset"], pu["gain"], e))
            else:
                rows = self._lever_arm_rows(problem, sub, u["beta0"][j], pu)
                out["envelope"][j, i] = rows["envelope"][0]
            for k in out:
                if k != "envelope":
                    out[k][j, i] = rows[k][0]
        activation = scaled_activation(u["offset"], u["gain"], out.pop("envelope"))
        if self.emg_r2 is not None:  # the EMG term's r² of the changed rows; the others the reference's
            out["emg_r2"] = np.array(np.broadcast_to(self.emg_r2, (p,) + self.emg_r2.shape))
            if j.size:
                out["emg_r2"][j, i] = problem.constants["emg"].r2(activation[j, i][None], i)[0]
        if problem.fixed is None:
            return {**out, "activation": activation}
        f = problem.fixed
        return {**out, "activation": activation, "hip_arm": f.hip_arm, "knee_arm": f.knee_arm,
                "mtu_length": f.mtu_length, "mtu_velocity": f.mtu_velocity}

    def _lever_arm_rows(self, problem: Any, sub: SimpleNamespace, beta: np.ndarray, pu: dict) -> dict[str, np.ndarray]:
        """The generic step_h_forces on the pairs of ``sub`` (``beta`` (T, B) each pair's
        member's β⁰, ``pu`` the pairs' unknowns (1, T)), its operations in its order."""
        t = np.arange(beta.shape[0])
        angles = np.concatenate([beta[t, index] for index in sub.beta_index])[None]  # (1, 2 T)
        lmt, hip_arm, knee_arm = lever_arm_paths(sub, angles)
        shortening = knee_arm * problem.knee_velocity + hip_arm * problem.hip_velocity
        vmt = -shortening
        slack = lmt - sub.arrays.tendon_slack_length[..., None]
        stretch = slack.max(axis=-1) / sub.l0  # max(s / l0) = max(s) / l0 (l0 > 0)
        e = self._envelope(problem, sub.spectrum, pu["delay"], pu["shape"])
        envelope = e.copy()
        rel = (pu["scale"] / sub.base_scale)[..., None]
        force = rigid_forces(sub, lmt, vmt, sub.arrays, scaled_activation(pu["offset"], pu["gain"], e), rel,
                             slack=slack, shortening=shortening)
        return {"force": force, "fiber_stretch": stretch, "envelope": envelope, "hip_arm": hip_arm,
                "knee_arm": knee_arm, "mtu_length": lmt, "mtu_velocity": vmt}
