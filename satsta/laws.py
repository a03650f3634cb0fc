"""The four tracking laws of the paper, 6-DOF MIMO, in discrete time.

Every law takes η, η̇ (measured or estimated), ηd, η̇d, η̈d and the *estimated*
vehicle, and returns the body-frame wrench τ. They share:

* the tracking error e = ηd − η (angles wrapped to (−π, π]) and ė = η̇d − η̇;
* the sliding variable σ = ė + Γ e, eq. (9), for the three super-twisting laws;
* the DOF mask: an uncontrolled DOF gets no commanded earth-frame wrench, and its
  integral or adaptive state stays at its initial value.

Discrete time: the law is sampled every ``period`` seconds. At sample k the
output uses the states of sample k; the states are then advanced over one period
with σ_k held (zero-order hold), exactly for the linear leakage of eq. (12) and
by forward Euler elsewhere. The C controller FMU implements the same recursion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from satsta.checks import FloatOrArray, scalar_or_array
from satsta.conventions import wrap_angle
from satsta.dynamics import earth_frame_terms
from satsta.vehicle import Vehicle

LAW_NAMES = ("sat-sta", "sta", "asta", "pid")

#: |σ| at or below this is rounding noise and sgn(σ) is 0 there. At rest σ is ~1e-21
#: with a sign set by the order of floating-point operations; the super-twisting
#: integral would amplify that sign into a different trajectory in each
#: implementation (the C controller uses the same threshold).
SIGMA_ZERO = 1e-12


class GainError(ValueError):
    """A gain is missing, malformed or outside the range its equation needs."""


def _per_dof(name: str, value: Any) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (6,)).copy()
    if not np.all(np.isfinite(arr)):
        raise GainError(f"{name}: must be finite, got {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class SatStaGains:
    """Gains of Sat-STA, eqs. (9)-(13): Γ, K1, K2, K3 and the saturation level δ."""

    gamma: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    delta: np.ndarray


@dataclass(frozen=True, eq=False)
class StaGains:
    """Gains of the nominal STA, eqs. (37)-(39): Γ, K1, K2."""

    gamma: np.ndarray
    k1: np.ndarray
    k2: np.ndarray


@dataclass(frozen=True, eq=False)
class AstaGains:
    """Gains of the adaptive STA, eqs. (40)-(41) as docs/errata.md, eq. (40) reads them.

    k̇1 = ω √(ζ/2) sgn(|σ| − μ) while k1 > k1_min, else k̇1 = η̄;
    k2 = 2 ε k1 + β + 4 ε². ``k1_init`` is k1 at t = 0.
    """

    gamma: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray
    epsilon: np.ndarray
    beta: np.ndarray
    mu: np.ndarray
    k1_min: np.ndarray
    eta_bar: np.ndarray
    k1_init: np.ndarray


@dataclass(frozen=True, eq=False)
class PidGains:
    """Gains of the PID with model feed-forward, eq. (42): Kp, Ki, Kd (earth frame)."""

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray


GAIN_TYPES: dict[str, type] = {
    "sat-sta": SatStaGains,
    "sta": StaGains,
    "asta": AstaGains,
    "pid": PidGains,
}

# Which gains must be strictly positive on the controlled DOFs; the others must be >= 0.
_POSITIVE = {
    "sat-sta": ("gamma", "k1", "k2", "k3", "delta"),
    "sta": ("gamma", "k1", "k2"),
    "asta": ("gamma", "omega", "zeta", "epsilon", "beta", "mu", "k1_min", "eta_bar", "k1_init"),
    "pid": (),
}


def make_gains(law: str, values: dict[str, Any]) -> Any:
    """Build the gain dataclass of ``law`` from a mapping of scalars or 6-vectors.

    Raises
    ------
    GainError
        For an unknown law, an unknown or missing gain, or a non-finite value.
    """
    if law not in GAIN_TYPES:
        raise GainError(f"unknown law {law!r} (known: {', '.join(LAW_NAMES)})")
    cls = GAIN_TYPES[law]
    names = [f.name for f in fields(cls)]
    unknown = set(values) - set(names)
    if unknown:
        raise GainError(f"{law}: unknown gain(s) {sorted(unknown)} (expected {names})")
    missing = [n for n in names if n not in values]
    if missing:
        raise GainError(f"{law}: missing gain(s) {missing}")
    return cls(**{n: _per_dof(f"{law}.{n}", values[n]) for n in names})


def _check_gains(law: str, gains: Any, mask: np.ndarray) -> None:
    if not isinstance(gains, GAIN_TYPES[law]):
        raise GainError(f"{law}: expected {GAIN_TYPES[law].__name__}, got {type(gains).__name__}")
    for f in fields(gains):
        arr = getattr(gains, f.name)
        if np.shape(arr) != (6,) or not np.all(np.isfinite(arr)):
            raise GainError(f"{law}.{f.name}: expected 6 finite values")
        positive = f.name in _POSITIVE[law]
        bad = (arr <= 0.0) if positive else (arr < 0.0)
        bad &= mask
        if np.any(bad):
            need = "positive" if positive else "non-negative"
            dofs = [int(i) for i in np.flatnonzero(bad)]
            raise GainError(
                f"{law}.{f.name}: must be {need} on the controlled DOFs, got "
                f"{arr.tolist()} (DOF index {dofs})"
            )


@dataclass
class LawState:
    """The internal state of a law, per DOF.

    ``integral`` is Λ of eqs. (12)/(39) for the super-twisting laws and ∫e for
    the PID; ``k1`` is the adaptive gain of the adaptive STA (unused otherwise).
    """

    integral: np.ndarray = field(default_factory=lambda: np.zeros(6))
    k1: np.ndarray = field(default_factory=lambda: np.zeros(6))


def tracking_errors(
    eta: np.ndarray, eta_dot: np.ndarray, eta_d: np.ndarray, eta_d_dot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """e = ηd − η with the three angle errors wrapped to (−π, π], and ė = η̇d − η̇ (eq. (9))."""
    e = eta_d - eta
    e[3:] = wrap_angle(e[3:])
    return e, eta_d_dot - eta_dot


@dataclass(eq=False)
class Controller:
    """One of the four laws with its gains, estimated vehicle, DOF mask and state.

    Parameters
    ----------
    law : {"sat-sta", "sta", "asta", "pid"}
        The control law.
    gains : SatStaGains | StaGains | AstaGains | PidGains
        Its gains (see :func:`make_gains`).
    vehicle : Vehicle
        The *estimated* vehicle used by the model-based terms.
    mask : array_like of bool, shape (6,)
        Controlled DOFs.
    period : float
        Sample period h, s.
    """

    law: str
    gains: Any
    vehicle: Vehicle
    mask: np.ndarray
    period: float
    state: LawState = field(default_factory=LawState)
    #: σ at the last sample (diagnostic)
    sigma: np.ndarray = field(default_factory=lambda: np.zeros(6))

    def __post_init__(self) -> None:
        if self.law not in GAIN_TYPES:
            raise GainError(f"unknown law {self.law!r} (known: {', '.join(LAW_NAMES)})")
        self.mask = np.asarray(self.mask, dtype=bool)
        if self.mask.shape != (6,):
            raise GainError("mask: expected 6 booleans")
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise GainError(f"period: must be positive and finite, got {self.period}")
        _check_gains(self.law, self.gains, self.mask)
        self.reset()

    def reset(self) -> None:
        """Return the law to its initial state."""
        self.state = LawState()
        if self.law == "asta":
            self.state.k1 = np.where(self.mask, self.gains.k1_init, 0.0)
        self.sigma = np.zeros(6)

    def sample(
        self,
        eta: np.ndarray,
        eta_dot: np.ndarray,
        eta_d: np.ndarray,
        eta_d_dot: np.ndarray,
        eta_d_ddot: np.ndarray,
    ) -> np.ndarray:
        """Compute τ (body frame) at one sample and advance the law's state by one period."""
        eta = np.asarray(eta, dtype=float)
        eta_dot = np.asarray(eta_dot, dtype=float)
        terms = earth_frame_terms(self.vehicle, eta, _body_velocity(eta, eta_dot))
        e, e_dot = tracking_errors(
            eta, eta_dot, np.asarray(eta_d, float), np.asarray(eta_d_dot, float)
        )
        if self.law == "pid":
            tau_eta = _pid(
                self.gains,
                self.state,
                terms,
                e,
                e_dot,
                eta_d_dot,
                eta_d_ddot,
                self.period,
                self.mask,
            )
        else:
            sigma = e_dot + self.gains.gamma * e  # eq. (9)
            sigma[~self.mask] = 0.0
            self.sigma = sigma
            u = _STA_FAMILY[self.law](self.gains, self.state, sigma, self.period, self.mask)
            # eq. (10) (and (37)), errata: η̈d in the bracket, u is the body-frame τ.
            # Ĝ⁻¹(a − F̂) = Jᵀ M̂η (a − F̂) = Jᵀ [M̂η a + (Ĉη + D̂η) η̇ + ĝη].
            # An uncontrolled DOF is given no desired acceleration: its coupling
            # into the controlled ones through M̂η's off-diagonal terms is left
            # to the disturbance d, which the super-twisting term rejects.
            a = np.where(
                self.mask, np.asarray(eta_d_ddot, float) + self.gains.gamma * e_dot - u, 0.0
            )
            tau_eta = terms.M @ a + (terms.C + terms.D) @ eta_dot + terms.g
        tau_eta[~self.mask] = 0.0
        return terms.J.T @ tau_eta


def _body_velocity(eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
    from satsta.kinematics import jacobian_inv

    return jacobian_inv(eta) @ eta_dot


def sat(q: ArrayLike, delta: ArrayLike) -> FloatOrArray:
    """Saturation function sat_δ of eq. (13).

    sat_δ(q) = q for |q| < δ, δ·sgn(q) for |q| ≥ δ. In the control law (11) it is
    applied to √|σ|, so 0 ≤ sat_δ(|q|^½) ≤ δ, property (14).

    Parameters
    ----------
    q : float or array
        Argument.
    delta : float or array
        Saturation level δ > 0 (``np.inf`` gives the identity, i.e. no saturation).

    Returns
    -------
    float or ndarray
        sat_δ(q), broadcast over ``q`` and ``delta``.
    """
    d = np.asarray(delta, dtype=float)
    if np.isnan(d).any() or (d <= 0).any():
        raise ValueError(f"delta must be > 0, got {delta!r}")
    # clip is exactly (13): |q| ≥ δ maps to ±δ, including |q| = δ.
    out = np.clip(np.asarray(q, dtype=float), -d, d)
    return scalar_or_array(np.asarray(out))


def sigma_sign(sigma: np.ndarray) -> np.ndarray:
    """sgn(σ) of eqs. (11)-(12), (38)-(39), zero where |σ| <= :data:`SIGMA_ZERO`."""
    return np.where(np.abs(sigma) <= SIGMA_ZERO, 0.0, np.sign(sigma))


def _sat_sta(
    g: SatStaGains, s: LawState, sigma: np.ndarray, h: float, mask: np.ndarray
) -> np.ndarray:
    """u_sat of eqs. (11), (13), element-wise (errata), and the update of Λ by eq. (12)."""
    sgn = sigma_sign(sigma)
    # Gains on uncontrolled DOFs are unchecked and unused: keep them out of sat and 1/k3.
    delta = np.where(mask, g.delta, 1.0)
    k3 = np.where(mask, g.k3, 1.0)
    u = -g.k1 * sat(np.sqrt(np.abs(sigma)), delta) * sgn + s.integral
    # Exact ZOH solution of Λ̇ = −k2 sgn σ − k3 Λ over one period.
    decay = np.exp(-k3 * h)
    new = decay * s.integral - (1.0 - decay) / k3 * g.k2 * sgn
    s.integral = np.where(mask, new, s.integral)
    return u


def _sta(g: StaGains, s: LawState, sigma: np.ndarray, h: float, mask: np.ndarray) -> np.ndarray:
    """u_STA of eq. (38) and the update of Λ by eq. (39)."""
    sgn = sigma_sign(sigma)
    u = -g.k1 * np.sqrt(np.abs(sigma)) * sgn + s.integral
    s.integral = np.where(mask, s.integral - h * g.k2 * sgn, s.integral)
    return u


def _asta(g: AstaGains, s: LawState, sigma: np.ndarray, h: float, mask: np.ndarray) -> np.ndarray:
    """u of eq. (38) with the adaptive gains of eqs. (40)-(41) (docs/errata.md, eq. (40))."""
    sgn = sigma_sign(sigma)
    k1 = s.k1
    k2 = 2.0 * g.epsilon * k1 + g.beta + 4.0 * g.epsilon**2  # eq. (41)
    u = -k1 * np.sqrt(np.abs(sigma)) * sgn + s.integral
    # eq. (40), read as the adaptation rate of Shtessel et al. (2012).
    rate = np.where(
        k1 > g.k1_min,
        g.omega * np.sqrt(np.where(mask, g.zeta, 0.0) / 2.0) * np.sign(np.abs(sigma) - g.mu),
        g.eta_bar,
    )
    s.integral = np.where(mask, s.integral - h * k2 * sgn, s.integral)
    s.k1 = np.where(mask, k1 + h * rate, k1)
    return u


_STA_FAMILY = {"sat-sta": _sat_sta, "sta": _sta, "asta": _asta}


def _pid(
    g: PidGains,
    s: LawState,
    terms: Any,
    e: np.ndarray,
    e_dot: np.ndarray,
    eta_d_dot: np.ndarray,
    eta_d_ddot: np.ndarray,
    h: float,
    mask: np.ndarray,
) -> np.ndarray:
    """τη of eq. (42) with the errata: D̂η η̇d, and +Kp e + Ki ∫e + Kd ė for e = ηd − η."""
    eta_d_dot = np.asarray(eta_d_dot, float)
    tau_eta = (
        terms.M @ np.asarray(eta_d_ddot, float)
        + (terms.C + terms.D) @ eta_d_dot
        + g.kp * e
        + g.ki * s.integral
        + g.kd * e_dot
    )
    s.integral = np.where(mask, s.integral + h * e, s.integral)
    return tau_eta


def make_controller(law: str, gains: Any, vehicle: Vehicle, mask: Any, period: float) -> Controller:
    """A :class:`Controller`; ``gains`` is a gain dataclass or a mapping (:func:`make_gains`)."""
    if isinstance(gains, dict):
        gains = make_gains(law, gains)
    return Controller(
        law=law, gains=gains, vehicle=vehicle, mask=np.asarray(mask, bool), period=period
    )
