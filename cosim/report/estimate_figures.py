"""The filter's estimates against the plant's truth, with the ±3σ band (estimator in the loop)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from cosim.report.estimates import estimate_tracks, sample_instants
from cosim.report.figures import new_figure
from cosim.report.paper import LAW_TITLES, law_colors
from cosim.results import RunResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["estimate_figure"]


def estimate_figure(run: RunResult, title: str | None = None) -> Figure:
    """The filter's estimates against the plant's truth, with the ±3σ band.

    Parameters
    ----------
    run : RunResult
        A run with the estimator in the loop (see :func:`has_estimates`).
    title : str, optional
        Figure title (default: the scenario and law).

    Returns
    -------
    matplotlib.figure.Figure
        2 × 2 axes: depth, yaw (top), heave rate, yaw rate (bottom). In each the
        truth (black, label ``"truth"``), the estimate (label ``"estimate"``), the
        ±3σ band around the estimate (a ``fill_between``, label ``"±3σ"``) and,
        for depth and yaw, the sensor's samples (grey dots, label
        ``"measured"``). Yaw in degrees, yaw rate in deg/s; built on the Figure
        API (no pyplot state).

    Raises
    ------
    ValueError
        If the run has no estimates.
    """
    tracks = estimate_tracks(run)
    fig = new_figure(figsize=(11.0, 7.0), layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    color = law_colors([run.law])[run.law]
    panels = (("z", 1.0, "depth z (m)"), ("psi", math.degrees(1.0), "yaw ψ (deg)"),
              ("z_dot", 1.0, "heave rate ż (m/s)"), ("psi_dot", math.degrees(1.0),
                                                      "yaw rate dψ/dt (deg/s)"))
    for ax, (key, scale, ylabel) in zip(axs.flat, panels, strict=True):
        tr = tracks[key]
        est, band = tr.estimate * scale, 3.0 * tr.sigma * scale
        ax.fill_between(run.t, est - band, est + band, color=color, alpha=0.25,
                        linewidth=0.0, label="±3σ")
        if tr.measured is not None:
            new = sample_instants(tr.measured)
            ax.plot(run.t[new], tr.measured[new] * scale, ".", color="0.55", markersize=2.0,
                    label="measured", zorder=1.5)
        ax.plot(run.t, est, color=color, linewidth=1.0, label="estimate", zorder=2.5)
        ax.plot(run.t, tr.truth * scale, color="black", linewidth=0.9, label="truth",
                zorder=3.0)
        ax.set_title(tr.label)
        ax.set_ylabel(ylabel)
        ax.grid(True, linewidth=0.4, alpha=0.6)
    for ax in axs[-1]:
        ax.set_xlabel("time (s)")
    handles, labels = axs[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), frameon=False)
    fig.suptitle(title or f"{run.scenario}: {LAW_TITLES.get(run.law, run.law)}, "
                 "EKF estimates vs truth (±3σ)")
    return fig
