"""The project's one gain-design procedure, from a few physical inputs to the four laws' gains.

The inputs, per DOF (TOML files in ``satsta/presets/gains/``, named like the vehicle preset):

* ``gamma`` — Γ of eq. (9), the bandwidth of the sliding surface, 1/s;
* ``w_max``, ``w_dot_max`` — bounds on the disturbance d of eq. (7) and on its
  rate, in η̈ units (m/s², rad/s²): the uncertainty the design must reject;
* ``k3`` — the leakage of eq. (12), 1/s;
* ``margin`` — relative margin on the strict bounds of (29);
* ``pid_bandwidth`` — ω of the PID's triple closed-loop pole, rad/s;
* ``asta_rate`` — the adaptive STA's adaptation rate, as a fraction of k1 per second;
* ``asta_mu`` — its boundary layer μ of |σ| (m/s, rad/s): k1 grows while |σ| > μ.

Procedure:

1. Sat-STA and STA: L = k3 w_max + ẇ_max bounds ρ of eq. (18); K1, K2, δ come
   from :func:`satsta.gains.design_sta_gains`, so that (29) and Levant's condition
   both hold; the STA uses the same K1, K2 (as the paper does).
2. Adaptive STA: k1 starts at the designed K1 and adapts at ``asta_rate``·K1 per
   second (ω √(ζ/2) with ζ = 2, and η̄ the same rate); ε = 0.1 √L, and β makes
   eq. (41) give the designed K2 at the start; k1_min = K1/10; μ = ``asta_mu``.
3. PID: the loop M̂ s³ + Kd s² + Kp s + Ki of eq. (42) on the decoupled axis with
   the hover inertia m̂ (the diagonal of M̂) gets a triple pole at −ω:
   Kd = 3ωm̂, Kp = 3ω²m̂, Ki = ω³m̂.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from satsta.gains import design_sta_gains, perturbation_bound
from satsta.laws import AstaGains, PidGains, SatStaGains, StaGains
from satsta.vehicle import PRESET_DIR, Vehicle

GAINS_DIR = PRESET_DIR / "gains"
_KEYS = ("gamma", "w_max", "w_dot_max", "k3", "pid_bandwidth", "asta_rate", "asta_mu")


class DesignError(ValueError):
    """A gain-design input is missing or invalid."""


@dataclass(frozen=True, eq=False)
class DesignInputs:
    """Per-DOF inputs of the design procedure (see the module docstring)."""

    gamma: np.ndarray
    w_max: np.ndarray
    w_dot_max: np.ndarray
    k3: np.ndarray
    pid_bandwidth: np.ndarray
    asta_rate: np.ndarray
    asta_mu: np.ndarray
    margin: float = 0.1


def load_design(name_or_path: str | Path) -> DesignInputs:
    """Load design inputs by preset name (``"leonard"``) or from a TOML path."""
    path = Path(name_or_path)
    if not path.exists():
        path = GAINS_DIR / f"{name_or_path}.toml"
        if not path.exists():
            raise DesignError(f"no gain-design file for '{name_or_path}' ({path} does not exist)")
    data = tomllib.loads(path.read_text())
    unknown = set(data) - {*_KEYS, "margin", "description"}
    if unknown:
        raise DesignError(f"{path}: unknown key(s) {sorted(unknown)}")
    values: dict[str, Any] = {}
    for key in _KEYS:
        if key not in data:
            raise DesignError(f"{path}: missing key '{key}'")
        arr = np.broadcast_to(np.asarray(data[key], dtype=float), (6,)).copy()
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
            raise DesignError(f"{path}: '{key}' must be 6 positive finite values, got {data[key]}")
        values[key] = arr
    return DesignInputs(margin=float(data.get("margin", 0.1)), **values)


def design_gains(vehicle: Vehicle, inputs: DesignInputs) -> dict[str, Any]:
    """The gains of the four laws, keyed by law name, for the *estimated* ``vehicle``."""
    L = perturbation_bound(inputs.w_max, inputs.w_dot_max, inputs.k3)
    sta = design_sta_gains(L, inputs.k3, inputs.margin)
    k1, k2 = np.asarray(sta.k1), np.asarray(sta.k2)
    epsilon = 0.1 * np.sqrt(L)
    rate = inputs.asta_rate * k1
    m_hat = np.diag(vehicle.M)
    w = inputs.pid_bandwidth
    return {
        "sat-sta": SatStaGains(
            gamma=inputs.gamma, k1=k1, k2=k2, k3=inputs.k3, delta=np.asarray(sta.delta)
        ),
        "sta": StaGains(gamma=inputs.gamma, k1=k1, k2=k2),
        "asta": AstaGains(
            gamma=inputs.gamma,
            omega=rate,  # ω √(ζ/2) = rate with ζ = 2
            zeta=np.full(6, 2.0),
            epsilon=epsilon,
            beta=np.maximum(k2 - 2.0 * epsilon * k1 - 4.0 * epsilon**2, 1e-3),
            mu=inputs.asta_mu,
            k1_min=0.1 * k1,
            eta_bar=rate,
            k1_init=k1,
        ),
        "pid": PidGains(kp=3.0 * w**2 * m_hat, ki=w**3 * m_hat, kd=3.0 * w * m_hat),
    }
