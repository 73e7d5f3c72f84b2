"""The figure of ``exotendon verify-opensim``: the forward OpenSim run against the measured cycle.

:func:`figure_forward_verification` draws the Dataset of :func:`exotendon.opensim.forward.verify`.

Examples
--------
>>> from exotendon.plots.forward import figure_forward_verification
>>> # figure_forward_verification(verify(calibration)).savefig("verify_opensim.png")
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._axes import closed_cycle, muscle_label, new_figure, panel_title

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr
    from matplotlib.figure import Figure

__all__ = ["figure_forward_verification"]


def figure_forward_verification(ds: "xr.Dataset") -> "Figure":
    """(a) hip angle, measured vs forward run per J; (b) MTU force, OpenSim (solid) vs exotendon
    (dashed) at each J; (c) hip moments at the last J: the target, OpenSim's muscles + EET, the
    prescribed residual and the feedback.

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`exotendon.opensim.forward.verify` (dimension ``stiffness``).
    """
    x = np.asarray(ds["cycle"].values, dtype=float)
    fig, (ax_a, ax_b, ax_c) = new_figure(1, 3, width=15.0, height=4.6)
    stiffness = np.asarray(ds["stiffness"].values, dtype=float)
    ax_a.plot(*closed_cycle(x, np.degrees(ds["measured_hip_angle"].isel(stiffness=0).values)), color="k", lw=2.0,
              label="measured")
    for k, j in enumerate(stiffness):
        run = ds.isel(stiffness=k)
        rms = np.degrees(float(run["hip_angle_rms_error"]))
        ax_a.plot(*closed_cycle(x, np.degrees(run["hip_angle"].values)), color=f"C{k + 1}", lw=1.2, ls="--",
                  label=f"OpenSim forward, J = {j:.4g} N·m/rad (RMS error {rms:.3f}°)")
    ax_a.set_xlabel("Gait cycle (%)")
    ax_a.set_ylabel("Hip angle (deg), flexion +")
    panel_title(ax_a, "a", "Hip angle: forward run vs measured")
    ax_a.legend(fontsize=7)
    for i, m in enumerate(ds["muscle"].values):
        for k, j in enumerate(stiffness):
            run = ds.isel(stiffness=k).sel(muscle=m)
            style = {"color": f"C{i}", "lw": 1.2 if k == len(stiffness) - 1 else 0.7}
            err = float(run["force_error_percent"])
            ax_b.plot(*closed_cycle(x, run["mtu_force"].values), **style,
                      label=f"{muscle_label(str(m))}, J = {j:.4g} (max err {err:.2f} % of peak)")
            ax_b.plot(*closed_cycle(x, run["exotendon_mtu_force"].values), ls=":", **style)
    ax_b.set_xlabel("Gait cycle (%)")
    ax_b.set_ylabel("MTU force (N): OpenSim solid, exotendon dotted")
    panel_title(ax_b, "b", "Muscle forces")
    ax_b.legend(fontsize=6)
    last = ds.isel(stiffness=-1)
    for name, label, style in (
        ("hip_target_moment", "hip moment the sweep balances", {"color": "k", "lw": 2.0}),
        (None, "OpenSim muscles + EET (forward run)", {"color": "C3", "lw": 1.2}),
        ("hip_residual_moment", "prescribed residual (not met by the model)", {"color": "C4", "lw": 1.0}),
        ("hip_feedback_moment", "PD feedback", {"color": "C2", "lw": 1.0}),
    ):
        y = (last["hip_muscle_moment"] + last["spring_moment"]).values if name is None else last[name].values
        ax_c.plot(*closed_cycle(x, y), label=label, **style)
    share = float(last["hip_feedback_share"])
    ax_c.set_xlabel("Gait cycle (%)")
    ax_c.set_ylabel("Hip moment (N·m), flexion +")
    panel_title(ax_c, "c", f"Hip moments at J = {stiffness[-1]:.4g} (feedback {100 * share:.1f} % RMS)")
    ax_c.legend(fontsize=7)
    fig.suptitle("Forward simulation of the exported, assisted model in OpenSim (exotendon activations)")
    return fig
