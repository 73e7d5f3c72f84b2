"""Figures 4–12 of Luo et al. (2022), plus metabolic energy vs stiffness with the optimum marked.

Every function takes a result Dataset of docs/architecture.md ("Sweep result schema" and
"Calibration time series schema") and returns a :class:`matplotlib.figure.Figure`.

Examples
--------
>>> from exotendon.plots.paper import figure_metabolic_energy
>>> # figure_metabolic_energy(sweep_ds).savefig("energy.png")
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ._axes import (
    MARGINS,
    PANEL,
    STIFFNESS_LABEL,
    TITLE_Y,
    activation_sources,
    add_colorbar,
    biarticular_of,
    closed_cycle,
    count_word,
    cycle_percent,
    is_published_pattern,
    label_flexion_extension,
    muscle_label,
    muscle_panels,
    muscles_of,
    new_figure,
    panel_title,
    per_muscle_cycle_figure,
    shade_window,
    stiffness_lines,
    stiffness_norm,
    units_of,
)

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = [
    "figure_hip_moment_metabolic", "figure_activations", "figure_assistance_biological", "figure_flexor_extensor",
    "figure_mdc", "figure_muscle_moments", "figure_muscle_forces", "figure_muscle_powers",
    "figure_mechanical_work", "figure_metabolic_energy", "Optimum", "optimum",
]


# --------------------------------------------------------------------------- figures 4 and 5


def figure_hip_moment_metabolic(timeseries: "xr.Dataset") -> "Figure":
    """Figure 4: (a) model vs measured hip moment (N·m/kg); (b) total metabolic power (W).

    Parameters
    ----------
    timeseries : xarray.Dataset
        ``Calibration.timeseries`` (measured_hip_moment, model_hip_moment, passive_moment,
        total_metabolic_power).
    """
    from ..numerics import cycle_integral

    x = cycle_percent(timeseries)
    fig, (ax_a, ax_b) = new_figure(1, 2, width=11.0, height=4.2)
    measured = np.asarray(timeseries["measured_hip_moment"].values, dtype=float)
    model = np.asarray(timeseries["model_hip_moment"].values, dtype=float)
    unit = units_of(timeseries["model_hip_moment"], "N·m/kg")
    shade_window(ax_a)
    ax_a.plot(*closed_cycle(x, measured), color="k", lw=1.6, label="measured (inverse dynamics)")
    ax_a.plot(*closed_cycle(x, model), color="C3", lw=1.4, label="model")
    if "passive_moment" in timeseries:
        ax_a.plot(
            *closed_cycle(x, np.asarray(timeseries["passive_moment"].values, dtype=float)),
            color="0.5",
            lw=1.0,
            ls="--",
            label="passive moment",
        )
    label_flexion_extension(ax_a)
    ax_a.set_ylabel(f"Hip moment ({unit}), flexion +")
    panel_title(ax_a, "a", "Hip moment: model vs measured")
    ax_a.legend(fontsize=8, loc="lower left")

    power = np.asarray(timeseries["total_metabolic_power"].values, dtype=float)
    punit = units_of(timeseries["total_metabolic_power"], "W")
    shade_window(ax_b)
    ax_b.plot(*closed_cycle(x, power), color="C1", lw=1.5, label="total metabolic power")
    stride = _stride_time(timeseries)
    if stride is not None:
        energy = float(cycle_integral(power, stride))
        ax_b.text(
            0.02, 0.97, f"energy per cycle = {energy:.1f} J", transform=ax_b.transAxes, va="top", fontsize=9
        )
    ax_b.set_ylabel(f"Metabolic power ({punit})")
    panel_title(ax_b, "b", "Total metabolic power (Luo et al. 2022 eqs. 12–14)")
    fig.suptitle("Figure 4 — calibrated model at the joint level")
    return fig


def _stride_time(ds: "xr.Dataset") -> float | None:
    if "stride_time" in ds.attrs:
        return float(ds.attrs["stride_time"])
    if "time" in ds.coords and ds["time"].size > 1:
        t = np.asarray(ds["time"].values, dtype=float)
        return float((t[1] - t[0]) * t.size)
    return None


def figure_activations(timeseries: "xr.Dataset") -> "Figure":
    """Figure 5 (a–d): model activation b(t) vs test activation, one panel per muscle.

    A test activation that is a published timing pattern (iliopsoas: no dataset has its EMG)
    is drawn dotted and labelled as such, never as measured. When the time series has
    ``step_h_activation`` (the test curve scaled, offset and delayed as step H fitted it: the
    reference of the muscle-level metrics), it is drawn too.
    """
    x = cycle_percent(timeseries)
    sources = activation_sources(timeseries)
    muscles = muscles_of(timeseries)
    fig, axes = muscle_panels(len(muscles))
    for k, (ax, muscle) in enumerate(zip(axes, muscles)):
        shade_window(ax)
        model = np.asarray(timeseries["activation"].sel(muscle=muscle).values, dtype=float)
        test = np.asarray(timeseries["test_activation"].sel(muscle=muscle).values, dtype=float)
        src = sources.get(muscle, "")
        if is_published_pattern(src):
            test_label = "test activation: published timing pattern (not measured)"
            ls = ":"
        else:
            test_label = "test activation: measured EMG envelope"
            ls = "--"
        ax.plot(*closed_cycle(x, test), color="k", lw=1.3, ls=ls, label=test_label)
        if "step_h_activation" in timeseries:
            step_h = np.asarray(timeseries["step_h_activation"].sel(muscle=muscle).values, dtype=float)
            ax.plot(*closed_cycle(x, step_h), color="C1", lw=1.1,
                    label="step-H activation (test curve as fitted; the metrics' reference)")
        ax.plot(*closed_cycle(x, model), color="C0", lw=1.4, label="model activation b(t)")
        ax.set_ylim(-0.02, 1.05)
        ax.set_ylabel("Activation (1)")
        panel_title(ax, PANEL[k], muscle_label(muscle))
        ax.legend(fontsize=7, loc="upper left")
        if src:
            ax.text(0.99, 0.03, _shorten(src, 60), transform=ax.transAxes, ha="right", fontsize=6, color="0.3")
    fig.suptitle("Figure 5 — muscle activations: model vs test activation curves")
    return fig


def _shorten(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 1] + "…"


# --------------------------------------------------------------------------- figures 6–11


def _two_panel_moment(sweep: "xr.Dataset", variables: tuple[str, str], titles: tuple[str, str], suptitle: str) -> "Figure":
    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    x = cycle_percent(sweep)
    norm = stiffness_norm(stiffness)
    fig, axes = new_figure(1, 2, width=11.5, height=4.4)
    for k, (ax, var, title) in enumerate(zip(axes, variables, titles)):
        da = sweep[var].transpose("stiffness", "cycle")
        shade_window(ax)
        stiffness_lines(ax, x, np.asarray(da.values, dtype=float), stiffness, norm)
        label_flexion_extension(ax)
        ax.set_ylabel(f"Moment ({units_of(sweep[var], 'N·m')}), flexion +")
        panel_title(ax, PANEL[k], title)
    add_colorbar(fig, axes, norm)
    fig.suptitle(suptitle)
    return fig


def figure_assistance_biological(sweep: "xr.Dataset") -> "Figure":
    """Figure 6: (a) assistance (spring) moment and (b) biological hip moment, per stiffness."""
    fig = _two_panel_moment(
        sweep,
        ("assistance_moment", "biological_moment"),
        ("Assistance moment of the EET", "Biological hip moment (target − assistance)"),
        "Figure 6 — assistance and biological hip moment vs EET stiffness",
    )
    if "target_hip_moment" in sweep:
        ax_b = fig.axes[1]
        x, y = closed_cycle(cycle_percent(sweep), np.asarray(sweep["target_hip_moment"].values, dtype=float))
        ax_b.plot(x, y, color="k", lw=1.0, ls="--", label="measured net hip moment")
        ax_b.legend(fontsize=8, loc="lower left")
    return fig


def figure_flexor_extensor(sweep: "xr.Dataset") -> "Figure":
    """Figure 7: (a) total flexor and (b) total extensor muscle moment, per stiffness."""
    return _two_panel_moment(
        sweep,
        ("flexor_moment", "extensor_moment"),
        ("Total flexor moment", "Total extensor moment"),
        "Figure 7 — total flexor and extensor muscle moment vs EET stiffness",
    )


def figure_mdc(sweep: "xr.Dataset") -> "Figure":
    """Figure 8 (a–d): muscle moment distribution coefficient MDC_i = |M_i| / Σ|M_k|."""
    fig = per_muscle_cycle_figure(
        sweep, "mdc", "MDC (1)", "Figure 8 — muscle moment distribution coefficient vs EET stiffness"
    )
    if "mdc_window_mean" in sweep:
        for ax, muscle in zip(fig.axes, muscles_of(sweep)):
            wm = np.asarray(sweep["mdc_window_mean"].sel(muscle=muscle).values, dtype=float)
            ax.text(
                0.01,
                0.97,
                f"35–65 % mean: {wm[0]:.2f} (J = {float(sweep['stiffness'][0]):g}) → "
                f"{wm[-1]:.2f} (J = {float(sweep['stiffness'][-1]):g})",
                transform=ax.transAxes,
                va="top",
                fontsize=7,
            )
    return fig


def figure_muscle_moments(sweep: "xr.Dataset") -> "Figure":
    """Figure 9 (a–d): hip moment of each muscle (N·m, flexion +), per stiffness."""
    unit = units_of(sweep["muscle_moment"], "N·m")
    return per_muscle_cycle_figure(
        sweep,
        "muscle_moment",
        f"Hip moment ({unit}), flexion +",
        "Figure 9 — muscle moments vs EET stiffness",
        moment=True,
    )


def figure_muscle_forces(sweep: "xr.Dataset") -> "Figure":
    """Figure 10 (a–d): muscle-tendon (tendon) force of each muscle (N), per stiffness."""
    unit = units_of(sweep["mtu_force"], "N")
    return per_muscle_cycle_figure(
        sweep, "mtu_force", f"MTU force ({unit})", "Figure 10 — muscle forces vs EET stiffness"
    )


def figure_muscle_powers(sweep: "xr.Dataset") -> "Figure":
    """Figure 11: muscle power per muscle, per stiffness: top row MTU power (what the paper
    calls muscle power is not defined; we show both), bottom row fiber (contractile) power.
    Positive = concentric (power delivered by the element)."""
    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    x = cycle_percent(sweep)
    norm = stiffness_norm(stiffness)
    muscles = muscles_of(sweep)
    n = len(muscles)
    fig, axes = new_figure(2, n, width=3.75 * n, height=6.6)
    for row, (var, label) in enumerate((("mtu_power", "MTU power"), ("fiber_power", "Fiber power"))):
        unit = units_of(sweep[var], "W")
        for col, muscle in enumerate(muscles):
            ax = axes[row * n + col]
            y = np.asarray(sweep[var].sel(muscle=muscle).transpose("stiffness", "cycle").values, dtype=float)
            shade_window(ax)
            stiffness_lines(ax, x, y, stiffness, norm)
            ax.axhline(0.0, color="k", lw=0.6)
            panel_title(ax, PANEL[row * n + col], f"{muscle_label(muscle)}: {label.lower()}")
            ax.set_ylabel(f"{label} ({unit}), + concentric")
    add_colorbar(fig, axes, norm)
    fig.suptitle("Figure 11 — muscle powers vs EET stiffness")
    return fig


# --------------------------------------------------------------------------- figures 12 and 13


@dataclass(frozen=True)
class Optimum:
    """The metabolic optimum of a sweep: stiffness [N·m/rad], total energy [J per cycle],
    change vs J = 0 [%], and the best grid stiffness [N·m/rad]."""

    stiffness: float
    energy: float
    change_percent: float
    grid_stiffness: float


def optimum(sweep: "xr.Dataset") -> Optimum:
    """Read the optimum from a sweep result (no search: the sweep found it with
    :func:`exotendon.stiffness_sweep.optimal_stiffness` and stored it in ``optimal_stiffness``).

    ``optimal_stiffness`` may be refined between grid points (the sweep stores its energy in
    ``attrs["metabolic_energy"]``); otherwise the energy is the grid value there. The change vs
    J = 0 uses the sweep's own baseline, recovered from ``metabolic_change_percent`` at the
    best grid point, so it agrees with the sweep whether or not J = 0 is on the grid.
    """
    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    total = np.asarray(sweep["total_metabolic_energy"].values, dtype=float)
    change = np.asarray(sweep["metabolic_change_percent"].values, dtype=float)
    k = int(np.nanargmin(total))
    j_opt = float(np.asarray(sweep["optimal_stiffness"].values))
    attrs = sweep["optimal_stiffness"].attrs
    if "metabolic_energy" in attrs:
        e_opt = float(np.asarray(attrs["metabolic_energy"]))
    else:
        e_opt = float(np.interp(j_opt, stiffness, total)) if stiffness.size > 1 else float(total[0])
    baseline = total[k] / (1.0 + change[k] / 100.0)
    pct = 100.0 * (e_opt / baseline - 1.0) if np.isfinite(baseline) and baseline != 0 else float(change[k])
    return Optimum(stiffness=j_opt, energy=e_opt, change_percent=float(pct), grid_stiffness=float(stiffness[k]))


def figure_mechanical_work(sweep: "xr.Dataset") -> "Figure":
    """Figure 12: mechanical work per cycle (J) vs stiffness: (a) hip joint (biological) and
    spring, (b) MTU, (c) fiber, (d) tendon work per muscle, (e) knee work of the biarticular
    muscles, (f) totals over the four muscles. Solid = net, dashed = positive, dotted = negative."""
    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    every = muscles_of(sweep)
    fig, axes = new_figure(2, 3, width=14.0, height=7.6)
    styles = {"net": "-", "positive": "--", "negative": ":"}

    ax = axes[0]
    for part, ls in styles.items():
        ax.plot(stiffness, sweep["joint_work"].sel(work=part).values, color="k", ls=ls, label=f"hip joint, {part}")
    if "spring_work" in sweep:
        for part in ("positive", "negative"):
            ax.plot(
                stiffness, sweep["spring_work"].sel(work=part).values, color="C2", ls=styles[part], label=f"EET spring, {part}"
            )
    panel_title(ax, "a", "Hip joint (biological) and EET work")

    for k, (var, title, muscles) in enumerate(
        (
            ("mtu_work", "MTU work", every),
            ("fiber_work", "Fiber work", every),
            ("tendon_work", "Tendon work", every),
            ("knee_work", "Knee work of biarticular muscles", biarticular_of(sweep)),
        ),
        start=1,
    ):
        ax = axes[k]
        for muscle in muscles:
            color = f"C{every.index(muscle)}"
            for part in ("net", "positive"):
                ax.plot(
                    stiffness,
                    sweep[var].sel(muscle=muscle, work=part).values,
                    color=color,
                    ls=styles[part],
                    label=f"{muscle_label(muscle)}, {part}" if part == "net" else None,
                )
        panel_title(ax, PANEL[k], title)

    ax = axes[5]
    for var, label, color in (("mtu_work", "MTU", "C0"), ("fiber_work", "fiber", "C1"), ("tendon_work", "tendon", "C2")):
        ax.plot(stiffness, sweep[var].sel(work="net").sum("muscle").values, color=color, label=f"Σ {label}, net")
        ax.plot(stiffness, sweep[var].sel(work="positive").sum("muscle").values, color=color, ls="--")
    panel_title(ax, "f", f"Totals over the {count_word(len(every))} muscles")

    for ax in axes:
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel(STIFFNESS_LABEL)
        ax.set_ylabel("Work per cycle (J)")
        ax.legend(fontsize=7)
    fig.suptitle("Figure 12 — mechanical work per gait cycle vs EET stiffness (solid net, dashed positive, dotted negative)")
    return fig


def figure_metabolic_energy(sweep: "xr.Dataset") -> "Figure":
    """Metabolic energy per cycle vs stiffness (total and per muscle), the optimum (minimum
    total) marked; the right axis gives the change vs J = 0 in %. Stiffnesses with infeasible
    samples (muscles could not supply the demand) are circled."""
    stiffness = np.asarray(sweep["stiffness"].values, dtype=float)
    total = np.asarray(sweep["total_metabolic_energy"].values, dtype=float)
    fig, axes = new_figure(1, 1, width=8.0, height=5.0, margins=replace(MARGINS, right=0.85))  # right: the % axis
    ax = axes[0]
    muscles = muscles_of(sweep)
    ax.plot(stiffness, total, color="k", lw=1.8, marker=".", label=f"total ({len(muscles)} muscles)")
    for i, muscle in enumerate(muscles):
        ax.plot(
            stiffness, sweep["metabolic_energy"].sel(muscle=muscle).values, color=f"C{i}", lw=1.0, label=muscle_label(muscle)
        )
    opt = optimum(sweep)
    j_opt, e_opt, d_opt = opt.stiffness, opt.energy, opt.change_percent
    ax.axvline(j_opt, color="C3", lw=0.8, ls="--")
    change = np.asarray(sweep["metabolic_change_percent"].values, dtype=float)
    ax.plot(
        [j_opt], [e_opt], marker="*", ms=14, color="C3", ls="none",
        label=f"optimum J* = {j_opt:.4g} N·m/rad ({d_opt:+.2f} % vs J = 0)",
    )
    if "feasible" in sweep:
        bad = ~np.asarray(sweep["feasible"].all("cycle").values, dtype=bool)
        if bad.any():
            ax.plot(stiffness[bad], total[bad], "o", mfc="none", mec="C3", ms=9, ls="none",
                    label="J with infeasible samples (activation outside [0, 1] or moment unmet)")
    ax.set_xlabel(STIFFNESS_LABEL)
    ax.set_ylabel(f"Metabolic energy per cycle ({units_of(sweep['total_metabolic_energy'], 'J')})")
    # secondary axis: % change vs J = 0 (affine map of the total)
    e0 = total[0] / (1.0 + change[0] / 100.0) if abs(1.0 + change[0] / 100.0) > 0 else np.nan
    if np.isfinite(e0) and e0 != 0:
        sec = ax.secondary_yaxis("right", functions=(lambda e: 100.0 * (e / e0 - 1.0), lambda p: e0 * (1.0 + p / 100.0)))
        sec.set_ylabel("Change of total vs J = 0 (%)")
    if "total_metabolic_energy_by_model" in sweep:  # issue 14: the other energy models, same states
        for k, name in enumerate(sweep["metabolic_model"].values):
            if str(name) != sweep.attrs.get("metabolic_model", "luo2022"):
                ax.plot(stiffness, sweep["total_metabolic_energy_by_model"].sel(metabolic_model=name).values,
                        color="0.4", lw=1.0, ls=("--", ":", "-.")[k % 3], label=f"total, {name} model")
    ax.legend(fontsize=8)
    ax.set_title(f"Metabolic energy vs EET stiffness ({sweep.attrs.get('metabolic_model', 'luo2022')} model)", y=TITLE_Y)
    return fig
