"""Kinematics of eq. (2), η̇ = J(η) ν, with ZYX Euler angles (Fossen 2011, ch. 2).

η = [x, y, z, φ, θ, ψ] in the NED earth frame, ν = [u, v, w, p, q, r] in the body
frame. The Euler-angle representation is singular at θ = ±π/2; the paper's
Assumption 1 excludes it, and here it is an error, not a NaN.
"""

from __future__ import annotations

import math

import numpy as np

#: |θ| may come no closer than this to π/2 (rad), Assumption 1.
PITCH_MARGIN = 1e-3


class PitchSingularityError(ValueError):
    """|θ| is within :data:`PITCH_MARGIN` of π/2, where J(η) is not invertible."""


def check_pitch(theta: float) -> None:
    """Raise :class:`PitchSingularityError` unless |θ| < π/2 − PITCH_MARGIN (Assumption 1)."""
    if not abs(theta) < 0.5 * math.pi - PITCH_MARGIN:
        raise PitchSingularityError(
            f"theta = {theta!r} rad: |theta| must stay below pi/2 - {PITCH_MARGIN} "
            "(Assumption 1; J(eta) is singular at +-pi/2)"
        )


def skew(a: np.ndarray) -> np.ndarray:
    """S(a), the skew-symmetric matrix with S(a) b = a × b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """R(Θ) = Rz(ψ) Ry(θ) Rx(φ), body to earth (Fossen 2011, eq. 2.18)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """T(Θ), with Θ̇ = T(Θ) ω (Fossen 2011, eq. 2.41)."""
    check_pitch(theta)
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def euler_rate_matrix_inv(phi: float, theta: float) -> np.ndarray:
    """T(Θ)⁻¹, with ω = T⁻¹ Θ̇ (closed form)."""
    check_pitch(theta)
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array([[1.0, 0.0, -st], [0.0, cf, ct * sf], [0.0, -sf, ct * cf]])


def jacobian(eta: np.ndarray) -> np.ndarray:
    """J(η) = diag(R(Θ), T(Θ)) of eq. (2)."""
    out = np.zeros((6, 6))
    out[:3, :3] = rotation(eta[3], eta[4], eta[5])
    out[3:, 3:] = euler_rate_matrix(eta[3], eta[4])
    return out


def jacobian_inv(eta: np.ndarray) -> np.ndarray:
    """J(η)⁻¹ = diag(Rᵀ, T⁻¹), in closed form."""
    out = np.zeros((6, 6))
    out[:3, :3] = rotation(eta[3], eta[4], eta[5]).T
    out[3:, 3:] = euler_rate_matrix_inv(eta[3], eta[4])
    return out


def jacobian_dot(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """J̇(η, ν), the time derivative of J(η) along η̇ = J(η)ν, used by C_η in eq. (3).

    Ṙ = R S(ω) with ω = ν[3:]; Ṫ = ∂T/∂φ φ̇ + ∂T/∂θ θ̇ with [φ̇, θ̇, ψ̇] = T ω.
    """
    phi, theta = eta[3], eta[4]
    r = rotation(phi, theta, eta[5])
    t = euler_rate_matrix(phi, theta)
    dphi, dtheta, _ = t @ nu[3:]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    tt, sec2 = st / ct, 1.0 / (ct * ct)
    dt_dphi = np.array([[0.0, cf * tt, -sf * tt], [0.0, -sf, -cf], [0.0, cf / ct, -sf / ct]])
    dt_dtheta = np.array(
        [[0.0, sf * sec2, cf * sec2], [0.0, 0.0, 0.0], [0.0, sf * st * sec2, cf * st * sec2]]
    )
    out = np.zeros((6, 6))
    out[:3, :3] = r @ skew(nu[3:])
    out[3:, 3:] = dt_dphi * dphi + dt_dtheta * dtheta
    return out
