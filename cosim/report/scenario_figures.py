"""One scenario's runs drawn like the paper's Figures 7–10: depth and yaw, errors, effort."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from cosim.report.figures import new_figure
from cosim.report.paper import LAW_TITLES, law_colors, law_order
from cosim.results import PSI, RunResult, Z
from satsta.conventions import wrap_angle

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["scenario_figure"]


def _yaw_deg(psi: NDArray[np.float64], psi_ref: NDArray[np.float64]) -> NDArray[np.float64]:
    """ψ in degrees, drawn continuously next to the unwrapped reference ``psi_ref``.

    Unwrapping the actual and desired yaw independently could leave them 360°
    apart; placing ψ at the wrapped error from the unwrapped reference keeps the
    two curves together and free of ±180° jumps.
    """
    return np.degrees(np.unwrap(psi_ref) - wrap_angle(psi_ref - psi))


def scenario_figure(runs: Mapping[str, RunResult], title: str) -> Figure:
    """One scenario's runs drawn like the paper's Figures 7–10.

    Parameters
    ----------
    runs : mapping of law to RunResult
        The runs to compare (the laws of one scenario).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        3 rows × 2 columns: depth (left) and yaw (right); top the desired (black
        dashed) and actual trajectories, middle the tracking errors
        ``eta_d - eta``, bottom the commanded force Z and torque N (drawn as the
        zero-order hold they are). Sat-STA red, STA blue, adaptive STA green,
        PID gold; one legend for the whole figure. Built on the Figure API, so no
        pyplot state is touched and no display is needed.

    Raises
    ------
    ValueError
        If ``runs`` is empty.
    """
    if not runs:
        raise ValueError(f"scenario_figure({title!r}): no runs to draw")
    laws = law_order(list(runs))
    colors = law_colors(laws)
    fig = new_figure(figsize=(11.0, 8.5), layout="constrained")
    axs = fig.subplots(3, 2, sharex=True)
    (ax_z, ax_psi), (ax_ez, ax_epsi), (ax_fz, ax_tn) = axs

    ref = runs[laws[0]]
    psi_ref = ref.eta_d[:, PSI]
    for law in laws:
        run = runs[law]
        style = {"color": colors[law], "linewidth": 1.2, "label": LAW_TITLES.get(law, law),
                 # The proposed law on top of the others, as the paper's figures show it.
                 "zorder": 2.5 if law == "sat-sta" else 2.0}
        e = run.eta_d - run.eta
        e_psi = np.asarray(wrap_angle(e[:, PSI]))
        same_ref = run.eta_d.shape == ref.eta_d.shape and np.allclose(run.eta_d, ref.eta_d)
        # A run on another time grid or reference keeps its own continuous yaw branch.
        yaw_ref = psi_ref if same_ref else run.eta_d[:, PSI]
        ax_z.plot(run.t, run.eta[:, Z], **style)
        ax_psi.plot(run.t, _yaw_deg(run.eta[:, PSI], yaw_ref), **style)
        ax_ez.plot(run.t, e[:, Z], **style)
        ax_epsi.plot(run.t, np.degrees(e_psi), **style)
        ax_fz.step(run.t, run.tau_cmd[:, Z], where="post", **style)
        ax_tn.step(run.t, run.tau_cmd[:, PSI], where="post", **style)
        if not same_ref:
            # Normally every law tracks the same reference and it is drawn once;
            # if one differs, draw it too rather than hide the difference.
            ax_z.plot(run.t, run.eta_d[:, Z], "--", color="black", linewidth=0.8, zorder=3)
            ax_psi.plot(run.t, np.degrees(np.unwrap(run.eta_d[:, PSI])), "--", color="black",
                        linewidth=0.8, zorder=3)
    desired = {"color": "black", "linestyle": "--", "linewidth": 1.4, "label": "desired",
               "zorder": 3.0}
    ax_z.plot(ref.t, ref.eta_d[:, Z], **desired)
    ax_psi.plot(ref.t, np.degrees(np.unwrap(psi_ref)), **desired)

    ax_z.set_title("depth")
    ax_psi.set_title("yaw")
    ax_z.set_ylabel("depth z (m)")
    ax_psi.set_ylabel("yaw ψ (deg)")
    ax_ez.set_ylabel("depth error (m)")
    ax_epsi.set_ylabel("yaw error (deg)")
    ax_fz.set_ylabel("force Z (N)")
    ax_tn.set_ylabel("torque N (N m)")
    for ax in axs.flat:
        ax.grid(True, linewidth=0.4, alpha=0.6)
    for ax in axs[-1]:
        ax.set_xlabel("time (s)")
    handles, labels = ax_z.get_legend_handles_labels()
    # The desired line first, as the paper's captions list it.
    order = [labels.index("desired")] + [i for i, lab in enumerate(labels) if lab != "desired"]
    # Below the axes: constrained layout stacks an "outside upper" legend on the title.
    fig.legend([handles[i] for i in order], [labels[i] for i in order],
               loc="outside lower center", ncols=len(order), frameon=False)
    fig.suptitle(title)
    return fig

