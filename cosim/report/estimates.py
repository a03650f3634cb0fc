"""The estimator in the loop, read back from a run: truth, estimate, 1σ and measurement.

A run with ``estimator = "ekf"`` records the navigation block's outputs
(:mod:`cosim.navigation`); :func:`estimate_tracks` sets each estimated quantity
beside the plant's truth, for :func:`cosim.report.estimate_figures.estimate_figure`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cosim.results import PSI, RunResult, Z
from satsta.conventions import wrap_angle

__all__ = ["EstimateTrack", "estimate_tracks", "has_estimates", "sample_instants"]

#: The signals the navigation block (:mod:`cosim.navigation`) records, which
#: :func:`estimate_tracks` needs beside the plant's pose and body velocity.
_NAV_NEEDED = ("nav.eta_hat[3]", "nav.eta_hat[6]", "nav.eta_hat_dot[3]", "nav.eta_hat_dot[6]",
               "nav.sigma_eta_hat[3]", "nav.sigma_eta_hat[6]", "nav.sigma_eta_hat_dot[3]",
               "nav.sigma_eta_hat_dot[6]", *(f"plant.nu[{i}]" for i in range(1, 7)))


@dataclass(frozen=True)
class EstimateTrack:
    """One estimated quantity of a run beside its truth, in SI units.

    Attributes
    ----------
    label, unit : str
        What it is ("depth z", ...) and its SI unit.
    truth, estimate, sigma : ndarray, shape (n,)
        The plant's value, the filter's estimate and the filter's 1σ. Angles:
        ``estimate`` is placed on the branch of ``truth`` (the error is wrapped).
    measured : ndarray, shape (n,) or None
        The sensor's latest sample, held between samples, where the quantity is
        measured directly (depth, heading), else None.
    """

    label: str
    unit: str
    truth: NDArray[np.float64]
    estimate: NDArray[np.float64]
    sigma: NDArray[np.float64]
    measured: NDArray[np.float64] | None = None


def has_estimates(run: RunResult) -> bool:
    """Whether ``run`` recorded the navigation block's estimates (``estimator = "ekf"``)."""
    return all(name in run.extra for name in _NAV_NEEDED)


def estimate_tracks(run: RunResult) -> dict[str, EstimateTrack]:
    """Depth, yaw, heave rate and yaw rate of ``run``: truth, estimate, 1σ, measurement.

    The truth is the plant's: z and ψ from its pose, ż and ψ̇ from J(η)ν with
    its recorded body velocity ``plant.nu`` (exactly the plant's η̇ of eq. (2)).

    Returns
    -------
    dict
        ``{"z", "psi", "z_dot", "psi_dot"}`` to :class:`EstimateTrack`.

    Raises
    ------
    ValueError
        If the run has no estimates (it was not run with the estimator).
    """
    missing = [n for n in _NAV_NEEDED if n not in run.extra]
    if missing:
        raise ValueError(f"{run.name}: no estimates recorded (missing {missing[0]!r}; "
                         "run it with estimator='ekf')")
    e = run.extra
    phi, theta = run.eta[:, 3], run.eta[:, 4]
    u, v, w, _p, q, r = (e[f"plant.nu[{i}]"] for i in range(1, 7))
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    z_dot = -st * u + ct * sf * v + ct * cf * w
    psi_dot = (sf * q + cf * r) / ct
    psi = run.eta[:, PSI]

    def on_branch(angle: NDArray[np.float64]) -> NDArray[np.float64]:
        return psi + np.asarray(wrap_angle(angle - psi))

    heading = e.get("nav.heading_meas")
    return {
        "z": EstimateTrack("depth z", "m", run.eta[:, Z], e["nav.eta_hat[3]"],
                           e["nav.sigma_eta_hat[3]"], e.get("nav.depth_meas")),
        "psi": EstimateTrack("yaw ψ", "rad", psi, on_branch(e["nav.eta_hat[6]"]),
                             e["nav.sigma_eta_hat[6]"],
                             None if heading is None else on_branch(heading)),
        "z_dot": EstimateTrack("heave rate ż", "m/s", z_dot, e["nav.eta_hat_dot[3]"],
                               e["nav.sigma_eta_hat_dot[3]"]),
        "psi_dot": EstimateTrack("yaw rate dψ/dt", "rad/s", psi_dot, e["nav.eta_hat_dot[6]"],
                                 e["nav.sigma_eta_hat_dot[6]"]),
    }


def sample_instants(held: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Where a held measurement takes a new value (its sample instants, approximately)."""
    new = np.ones(held.shape, dtype=bool)
    new[1:] = held[1:] != held[:-1]
    return new
