"""The project's one gain-design procedure, from a few physical inputs to the four laws' gains.

The inputs, per DOF (TOML files in ``satsta/presets/gains/``, named like the vehicle preset):

* ``gamma`` — Γ of eq. (9), the bandwidth of the sliding surface, 1/s;
* ``w_max``, ``w_dot_max`` — bounds on the disturbance d of eq. (7) and on its
  rate, in η̈ units (m/s², rad/s²): the uncertainty the design must reject;
* ``k3`` — the leakage of eq. (12), 1/s;
* ``margin`` — relative margin on the strict bounds of (29);
* ``pid_bandwidth``, ``pid_damping`` — ω_n (rad/s) and ζ of the PID's dominant
  closed-loop pair (:func:`satsta.pid_design.pid_gains_for_laws`);
* ``asta_rate`` — the adaptive STA's adaptation rate, as a fraction of k1 per second;
* ``asta_mu`` — its boundary layer μ of |σ| (m/s, rad/s): k1 grows while |σ| > μ.

Procedure:

1. Sat-STA and STA: L = k3 w_max + ẇ_max bounds ρ of eq. (18); K1, K2, δ come
   from :func:`satsta.gains.design_sta_gains`, so that (29) and Levant's condition
   both hold; the STA uses the same K1, K2 (as the paper does).
2. Adaptive STA: k1 starts at the designed K1 and adapts at ``asta_rate``·K1 per
   second (ω √(ζ/2) with ζ = 2, and η̄ the same rate); ε = 0.1 √L, and β makes
   eq. (41) give the designed K2 at the start; k1_min = K1/10; μ = ``asta_mu``.
3. PID: pole placement on each decoupled channel of the linearised vehicle
   (:mod:`satsta.linear`: inertia M̂_jj, hover damping, restoring stiffness and
   thruster lag) by :func:`satsta.pid_design.pid_gains_for_laws`: the loop
   s a(s) + Kd s² + Kp s + Ki of eq. (42)'s PID (velocity measured, no
   derivative filter) gets the pair s² + 2ζω_n s + ω_n² and a real pole at
   −2ω_n; with the lag the fourth pole is the one the structure leaves free.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from satsta.config import ConfigError, read_toml
from satsta.gains import design_sta_gains, perturbation_bound
from satsta.laws import AstaGains, PidGains, SatStaGains, StaGains
from satsta.pid_design import pid_gains_for_laws
from satsta.vehicle import PRESET_DIR, Vehicle

GAINS_DIR = PRESET_DIR / "gains"
_KEYS = ("gamma", "w_max", "w_dot_max", "k3", "pid_bandwidth", "pid_damping", "asta_rate",
         "asta_mu")


class DesignError(ConfigError):
    """A gain-design input is missing or invalid."""


@dataclass(frozen=True, eq=False)
class DesignInputs:
    """Per-DOF inputs of the design procedure (see the module docstring)."""

    gamma: np.ndarray
    w_max: np.ndarray
    w_dot_max: np.ndarray
    k3: np.ndarray
    pid_bandwidth: np.ndarray
    pid_damping: np.ndarray
    asta_rate: np.ndarray
    asta_mu: np.ndarray
    margin: float = 0.1


def load_design(name_or_path: str | Path) -> DesignInputs:
    """Load design inputs by preset name (``"leonard"``) or from a TOML path.

    Every input is 6 positive values, one per DOF, or one value for all six.

    Raises
    ------
    DesignError
        For a missing file or key, an unknown key, or a value that is not
        positive; the message names the file and the key.
    """
    path = Path(name_or_path)
    if not path.exists():
        path = GAINS_DIR / f"{name_or_path}.toml"
        if not path.exists():
            raise DesignError(f"no gain-design file for '{name_or_path}' ({path} does not exist)")
    t = read_toml(path, DesignError)
    values: dict[str, Any] = {}
    for key in _KEYS:
        arr = t.array(key, (6,), required=True, broadcast=True)
        if np.any(arr <= 0.0):
            raise t.fail(key, "6 positive values (or one)", t.get(key))
        values[key] = arr
    margin = t.number("margin", 0.1, positive=True)
    t.string("description", "")
    t.done()
    return DesignInputs(margin=margin, **values)


def design_gains(vehicle: Vehicle, inputs: DesignInputs) -> dict[str, Any]:
    """The gains of the four laws, keyed by law name, for the *estimated* ``vehicle``."""
    L = perturbation_bound(inputs.w_max, inputs.w_dot_max, inputs.k3)
    sta = design_sta_gains(L, inputs.k3, inputs.margin)
    k1, k2 = np.asarray(sta.k1), np.asarray(sta.k2)
    epsilon = 0.1 * np.sqrt(L)
    rate = inputs.asta_rate * k1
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
        "pid": _pid_gains(vehicle, inputs),
    }


def _pid_gains(vehicle: Vehicle, inputs: DesignInputs) -> PidGains:
    try:
        return pid_gains_for_laws(vehicle, inputs.pid_bandwidth, inputs.pid_damping)
    except ValueError as exc:  # an infeasible placement is a bad design input
        raise DesignError(f"PID design (pid_bandwidth, pid_damping): {exc}") from None
