"""Assembly of the stiffness-sweep Dataset from the kernels' arrays (docs/sweep.md).

Work per cycle (:func:`exotendon.numerics.positive_negative_net`) of the joint, each MTU, fiber
and tendon, the biarticular muscles' knee work and the spring; the elastic elements' powers are
written as conservative (P = −dE/dt); metabolic energy, MDC and the optimum stiffness.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ._sweep_kernel import ACTIVATION_TOLERANCE, SweepModel
from .muscle import tendon_energy
from .numerics import cycle_integral, optimal_stiffness, periodic_derivative, positive_negative_net
from .redistribution import MDC_WINDOW, mdc, mdc_window_mean

__all__ = ["WORK_LABELS", "assemble_dataset", "optimum_variables"]

#: Labels of the ``work`` dimension.
WORK_LABELS: tuple[str, ...] = ("positive", "negative", "net")
_WORK = WORK_LABELS


def assemble_dataset(
    model: SweepModel,
    grid: np.ndarray,
    work_grid: np.ndarray,
    sl: slice,
    m_j: np.ndarray,
    energy_j: np.ndarray,
    out: dict[str, Any],
    optimum: tuple[Any, float] | None = None,
) -> xr.Dataset:
    """The sweep Dataset (docs/architecture.md "Sweep result schema") from the kernel's output.

    ``grid`` (K,) is the requested stiffness grid, ``work_grid`` the computed one (J = 0
    prepended when missing) and ``sl`` selects ``grid`` from it; ``m_j``, ``energy_j`` (K', N) are
    the spring's moment [N·m] and stored energy [J]; ``out`` the kernel's result dict.
    """
    state = out["state"]
    period = model.stride_time
    moment = out["moment"]  # (K, M, N)
    force = out["force"]
    knee_moment = force * model.arm_knee
    activation = np.asarray(state.activation)
    target = model.target
    biological = target - m_j
    spring_power = -periodic_derivative(energy_j, period)  # = M_J δ̇, exactly conservative
    # tendon: power = −dE_T/dt (= −F_T dL_T/dt up to the differentiation error), so a tendon's
    # net work over the cycle is 0 to round-off; rigid tendon: E_T = 0
    tendon_power = -periodic_derivative(
        tendon_energy(state.tendon_length, model.arrays, model.curves), period
    )

    def work(power):
        return np.stack(positive_negative_net(power, period), axis=-1)

    metabolic = cycle_integral(np.asarray(state.metabolic_power), period)  # (K, M)
    total = metabolic.sum(axis=-1)
    reference = total[0]  # J = 0 (work_grid[0] == 0)
    change = 100.0 * (total - reference) / reference if reference != 0.0 else np.full_like(total, np.nan)
    # the continuous optimum (stiffness_sweep.continuous_optimum) and its feasible fraction
    opt, feasible_fraction = (optimal_stiffness(grid, total[sl]), float("nan")) if optimum is None else optimum
    # the biarticular muscles' knee moment change vs J = 0 (work_grid[0] == 0), counted nowhere
    # in seed mode and in static optimization without knee_balance
    knee_sum = knee_moment.sum(axis=-2)  # (K, N): monoarticular arms are 0
    knee_change = knee_sum - knee_sum[:1]
    window = (model.phase >= MDC_WINDOW[0]) & (model.phase <= MDC_WINDOW[1])
    knee_change_window = np.abs(knee_change[:, window]).mean(axis=-1)
    mdc_values = mdc(np.moveaxis(moment, -2, -1))  # (K, N, M)
    mdc_mean = mdc_window_mean(mdc_values, model.phase)

    dims_kmn = ("stiffness", "muscle", "cycle")
    dims_kn = ("stiffness", "cycle")

    def var(dims, values, units, long_name, dtype=float):
        # every array here is freshly computed by this sweep (no view on an input), so it is
        # wrapped without a copy; broadcast views are materialized
        values = np.asarray(values, dtype=dtype)
        if dims and dims[0] == "stiffness":
            values = values[sl]
        broadcast_view = values.base is not None and 0 in values.strides
        if not values.flags.writeable or broadcast_view:
            values = np.array(values)
        return xr.Variable(dims, values, {"units": units, "long_name": long_name})

    def const(dims, values, units, long_name):
        return xr.Variable(dims, np.array(values, dtype=float), {"units": units, "long_name": long_name})

    kmn = lambda x: np.broadcast_to(x, moment.shape)  # noqa: E731
    data = {
        "hip_angle": const("cycle", model.hip, "rad", "hip angle (flexion +)"),
        "knee_angle": const("cycle", model.knee, "rad", "knee angle (flexion +)"),
        "target_hip_moment": const("cycle", target, "N·m", "measured hip moment × model mass (flexion +)"),
        "calibrated_hip_moment": const(
            "cycle", model.base_moment.sum(axis=0) + model.passive, "N·m",
            "calibrated model hip moment at J = 0: Σ muscle moments + passive (flexion +)",
        ),
        "passive_moment": const("cycle", model.passive, "N·m", "passive hip moment M_p (flexion +)"),
        "assistance_moment": var(dims_kn, m_j, "N·m", "spring (EET) hip moment M_J (flexion +)"),
        "biological_moment": var(
            dims_kn, biological, "N·m",
            "biological hip moment: target − assistance",
        ),
        "muscle_moment": var(dims_kmn, moment, "N·m", "muscle hip moment (flexion +)"),
        "muscle_knee_moment": var(
            dims_kmn, knee_moment, "N·m",
            "muscle knee moment (flexion +; 0 if monoarticular)",
        ),
        "flexor_moment": var(
            dims_kn, np.where(moment > 0, moment, 0.0).sum(axis=-2), "N·m",
            "sum of positive muscle hip moments",
        ),
        "extensor_moment": var(
            dims_kn, np.where(moment < 0, moment, 0.0).sum(axis=-2), "N·m",
            "sum of negative muscle hip moments (≤ 0)",
        ),
        "mdc": var(
            dims_kmn, np.moveaxis(mdc_values, -1, -2), "1",
            "muscle moment distribution coefficient |M_i| / Σ|M_k|",
        ),
        "mdc_window_mean": var(
            ("stiffness", "muscle"), mdc_mean, "1",
            "MDC mean over 35–65 % gait cycle",
        ),
        "knee_moment_change": var(
            dims_kn, knee_change, "N·m",
            "change of the muscles' summed knee moment vs J = 0 (biarticular muscles; flexion +)",
        ),
        "knee_moment_change_window_mean": var(
            ("stiffness",), knee_change_window, "N·m",
            "mean |knee_moment_change| over 35–65 % gait cycle",
        ),
        "mtu_force": var(dims_kmn, force, "N", "MTU (tendon) force"),
        "activation": var(dims_kmn, activation, "1", "activation (as computed, not clipped)"),
        "activation_out_of_bounds": var(
            dims_kmn, (activation < -ACTIVATION_TOLERANCE) | (activation > 1.0 + ACTIVATION_TOLERANCE),
            "1", "activation outside [0, 1] (metabolic power uses max(a, 0))", dtype=bool,
        ),
        "fiber_length": var(dims_kmn, state.fiber_length, "m", "fiber length L_M"),
        "tendon_length": var(dims_kmn, state.tendon_length, "m", "tendon length L_T"),
        "mtu_length": var(dims_kmn, kmn(model.lmt), "m", "MTU length L_MT"),
        "fiber_velocity": var(
            dims_kmn, state.fiber_velocity, "m/s",
            "fiber velocity dL_M/dt (lengthening +)",
        ),
        "fiber_power": var(dims_kmn, state.fiber_power, "W", "fiber power −F_M V_M (concentric +)"),
        "tendon_power": var(dims_kmn, tendon_power, "W", "tendon power −dE_T/dt (recoil +)"),
        "mtu_power": var(dims_kmn, state.mtu_power, "W", "MTU power −F_T V_MT (concentric +)"),
        "metabolic_power": var(
            dims_kmn, state.metabolic_power, "W",
            "metabolic power max(a,0) F_max V_max f_ME (eq. 12)",
        ),
        "mtu_work": var(
            ("stiffness", "muscle", "work"), work(state.mtu_power), "J",
            "MTU work per cycle",
        ),
        "fiber_work": var(
            ("stiffness", "muscle", "work"), work(state.fiber_power), "J",
            "fiber work per cycle",
        ),
        "tendon_work": var(
            ("stiffness", "muscle", "work"), work(tendon_power), "J",
            "tendon work per cycle (power −dE_T/dt)",
        ),
        "knee_work": var(
            ("stiffness", "muscle", "work"), work(knee_moment * model.knee_velocity), "J",
            "knee work per cycle (muscle knee moment × knee velocity; 0 if monoarticular)",
        ),
        "joint_work": var(("stiffness", "work"), work(biological * model.hip_velocity), "J",
                          "biological hip work per cycle (biological moment × hip velocity)"),
        "spring_work": var(("stiffness", "work"), work(spring_power), "J",
                           "spring work on the hip per cycle (power −dE_J/dt)"),
        "metabolic_energy": var(
            ("stiffness", "muscle"), metabolic, "J",
            "metabolic energy per cycle (eq. 14)",
        ),
        "total_metabolic_energy": var(
            ("stiffness",), total, "J",
            "total metabolic energy per cycle",
        ),
        "metabolic_rate": var(("stiffness",), total / period / model.model_mass, "W/kg",
                              "mean metabolic rate (total / stride time / model mass)"),
        "feasible": var(dims_kn, out["feasible"], "1",
                        "redistribution feasible: moment balanced and every activation in [0, 1]", dtype=bool),
        "converged": var(dims_kn, out["converged"], "1",
                         "fixed point converged at the sample (SO: consistency residual ≤ tolerance; "
                         "seed: forces settled)", dtype=bool),
        "shortfall": var(
            dims_kn, out["shortfall"], "N·m",
            "hip moment target − achieved (0 where feasible)",
        ),
        "consistency_residual": var(("stiffness",), out["residual"], "N",
                                    "compliant-tendon consistency residual max|F − (A a + P)|"),
        "sample_consistency_residual": var(
            dims_kn, out["sample_residual"], "N",
            "compliant-tendon consistency residual per sample max_i|F_i − (A_i a_i + P_i)|",
        ),
        "activation_mismatch": var(
            ("stiffness",),
            np.zeros(activation.shape[0]) if out["qp_activation"] is None
            else np.max(np.abs(activation - out["qp_activation"]), axis=(-2, -1)),
            "1", "max |reported activation − QP activation| (static optimization; 0 in seed mode)",
        ),
        "metabolic_change_percent": var(
            ("stiffness",), change, "%",
            "total metabolic energy change vs J = 0",
        ),
    }
    if out["branch"] is not None:
        data["seed_branch"] = var(
            dims_kn, out["branch"], "1",
            "seed rule branch: 0 flexors absorb, 1 extensors resist, 2 no flexor demand", dtype=np.int8,
        )
    data.update(optimum_variables(grid, opt, feasible_fraction))
    coords = {
        "stiffness": ("stiffness", grid, {"units": "N·m/rad", "long_name": "EET stiffness J"}),
        "muscle": ("muscle", list(model.roles.names)),
        "cycle": ("cycle", 100.0 * model.phase, {"units": "%", "long_name": "gait cycle"}),
        "time": ("cycle", model.time, {"units": "s", "long_name": "time from heel strike"}),
        "work": ("work", list(_WORK)),
        "biarticular": ("muscle", np.array(model.roles.crosses_knee, dtype=bool)),
        "hip_action": ("muscle", list(model.roles.hip_action),
                       {"long_name": "hip action of the muscle (flexor / extensor)"}),
        "crosses_knee": ("muscle", np.array(model.roles.crosses_knee, dtype=bool),
                         {"long_name": "muscle crosses the knee"}),
    }
    return xr.Dataset(data, coords=coords)


def optimum_variables(grid: np.ndarray, opt: Any, feasible_fraction: float) -> dict[str, xr.Variable]:
    """``optimal_stiffness`` (with the optimum's attributes) and ``optimal_feasible_fraction``."""
    return {
        "optimal_stiffness": xr.Variable(
            (), opt.stiffness,
            {
                "units": "N·m/rad",
                "long_name": "stiffness of least total metabolic energy (continuous bounded search)",
                "metabolic_energy": opt.energy,
                "grid_stiffness": float(grid[opt.grid_index]),
                "refined": int(opt.refined),
                "continuous": int(opt.continuous),
                "evaluations": int(opt.evaluations),
                "feasible_fraction": feasible_fraction,
            },
        ),
        "optimal_feasible_fraction": xr.Variable(
            (), feasible_fraction,
            {"units": "1", "long_name": "fraction of cycle samples feasible at the optimal stiffness"},
        ),
    }
