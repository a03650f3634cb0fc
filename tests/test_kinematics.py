"""Tests for satsta.kinematics: R(Θ), T(Θ), J(η), J⁻¹, J̇ and the pitch singularity."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from satsta.kinematics import (
    PITCH_MARGIN,
    PitchSingularityError,
    check_pitch,
    euler_rate_matrix,
    euler_rate_matrix_inv,
    jacobian,
    jacobian_dot,
    jacobian_inv,
    rotation,
    skew,
)

angle = st.floats(min_value=-math.pi, max_value=math.pi)
# Pitch kept clear of ±π/2 so that T(Θ) is well conditioned for the numeric checks.
pitch = st.floats(min_value=-1.4, max_value=1.4)
pos = st.floats(min_value=-100.0, max_value=100.0)
rate = st.floats(min_value=-3.0, max_value=3.0)

SETTINGS = settings(max_examples=80, deadline=None)


@st.composite
def etas(draw: st.DrawFn) -> np.ndarray:
    return np.array([draw(pos), draw(pos), draw(pos), draw(angle), draw(pitch), draw(angle)])


@st.composite
def nus(draw: st.DrawFn) -> np.ndarray:
    return np.array([draw(rate) for _ in range(6)])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# --------------------------------------------------------------------------- #
# R(Θ)
# --------------------------------------------------------------------------- #


@SETTINGS
@given(phi=angle, theta=angle, psi=angle)
def test_rotation_is_orthonormal_with_det_one(phi: float, theta: float, psi: float) -> None:
    r = rotation(phi, theta, psi)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-13)


@SETTINGS
@given(phi=angle, theta=angle, psi=angle)
def test_rotation_is_zyx_composition(phi: float, theta: float, psi: float) -> None:
    np.testing.assert_allclose(
        rotation(phi, theta, psi), _rz(psi) @ _ry(theta) @ _rx(phi), atol=1e-14
    )


def test_rotation_known_values() -> None:
    # Yaw 90°: body x (forward) points east (earth y in NED).
    np.testing.assert_allclose(rotation(0.0, 0.0, math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    # Pitch up 90° (nose up): body x points up, i.e. earth −z in NED.
    np.testing.assert_allclose(rotation(0.0, math.pi / 2, 0.0) @ [1, 0, 0], [0, 0, -1], atol=1e-15)
    # Roll 90° (starboard down): body y points down.
    np.testing.assert_allclose(rotation(math.pi / 2, 0.0, 0.0) @ [0, 1, 0], [0, 0, 1], atol=1e-15)


def test_skew_is_cross_product() -> None:
    rng = np.random.default_rng(0)
    for _ in range(10):
        a, b = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), atol=1e-15)
        np.testing.assert_array_equal(skew(a), -skew(a).T)


# --------------------------------------------------------------------------- #
# T(Θ), J(η), J⁻¹
# --------------------------------------------------------------------------- #


@SETTINGS
@given(eta=etas())
def test_jacobian_inverse(eta: np.ndarray) -> None:
    j, j_inv = jacobian(eta), jacobian_inv(eta)
    np.testing.assert_allclose(j_inv @ j, np.eye(6), atol=1e-11)
    np.testing.assert_allclose(j @ j_inv, np.eye(6), atol=1e-11)
    np.testing.assert_allclose(j_inv, np.linalg.inv(j), atol=1e-10)
    # Block-diagonal with the translational block R(Θ).
    np.testing.assert_array_equal(j[:3, 3:], 0.0)
    np.testing.assert_array_equal(j[3:, :3], 0.0)
    np.testing.assert_allclose(j[:3, :3], rotation(*eta[3:]), atol=0.0)


@SETTINGS
@given(phi=angle, theta=pitch)
def test_euler_rate_inverse(phi: float, theta: float) -> None:
    t, t_inv = euler_rate_matrix(phi, theta), euler_rate_matrix_inv(phi, theta)
    np.testing.assert_allclose(t_inv @ t, np.eye(3), atol=1e-11)
    np.testing.assert_allclose(t @ t_inv, np.eye(3), atol=1e-11)


@SETTINGS
@given(eta=etas(), nu=nus())
def test_euler_rate_matrix_gives_body_rates(eta: np.ndarray, nu: np.ndarray) -> None:
    # Independent of T's formula: along Θ̇ = T(Θ) ω, the rotation obeys Ṙ = R S(ω).
    omega = nu[3:]
    theta_dot = euler_rate_matrix(eta[3], eta[4]) @ omega
    h = 1e-6
    r_p = rotation(*(eta[3:] + h * theta_dot))
    r_m = rotation(*(eta[3:] - h * theta_dot))
    r_dot = (r_p - r_m) / (2.0 * h)
    np.testing.assert_allclose(rotation(*eta[3:]).T @ r_dot, skew(omega), atol=1e-7)


# --------------------------------------------------------------------------- #
# J̇
# --------------------------------------------------------------------------- #


@SETTINGS
@given(eta=etas(), nu=nus())
def test_jacobian_dot_matches_finite_difference(eta: np.ndarray, nu: np.ndarray) -> None:
    eta_dot = jacobian(eta) @ nu
    h = 1e-6
    fd = (jacobian(eta + h * eta_dot) - jacobian(eta - h * eta_dot)) / (2.0 * h)
    jd = jacobian_dot(eta, nu)
    scale = max(1.0, float(np.abs(fd).max()))
    np.testing.assert_allclose(jd, fd, atol=1e-6 * scale)


def test_jacobian_dot_zero_at_rest() -> None:
    eta = np.array([1.0, 2.0, 3.0, 0.3, -0.4, 1.2])
    np.testing.assert_array_equal(jacobian_dot(eta, np.zeros(6)), np.zeros((6, 6)))
    # Pure translation moves no angle: J̇ = 0 as well.
    np.testing.assert_allclose(jacobian_dot(eta, np.array([1.0, -2.0, 0.5, 0, 0, 0])), 0.0)


# --------------------------------------------------------------------------- #
# Pitch singularity (Assumption 1)
# --------------------------------------------------------------------------- #

HALF_PI = 0.5 * math.pi


@pytest.mark.parametrize(
    "theta",
    [
        HALF_PI,
        -HALF_PI,
        HALF_PI - 0.5 * PITCH_MARGIN,
        -HALF_PI + 0.5 * PITCH_MARGIN,
        HALF_PI - 0.999 * PITCH_MARGIN,
        HALF_PI + 0.5 * PITCH_MARGIN,
        2.0,
        -3.0,
        float("nan"),
    ],
)
def test_pitch_near_singularity_raises(theta: float) -> None:
    with pytest.raises(PitchSingularityError, match="theta"):
        check_pitch(theta)
    with pytest.raises(PitchSingularityError):
        euler_rate_matrix(0.2, theta)
    with pytest.raises(PitchSingularityError):
        euler_rate_matrix_inv(0.2, theta)
    eta = np.array([0.0, 0.0, 0.0, 0.2, theta, -0.7])
    with pytest.raises(PitchSingularityError):
        jacobian(eta)
    with pytest.raises(PitchSingularityError):
        jacobian_inv(eta)
    with pytest.raises(PitchSingularityError):
        jacobian_dot(eta, np.ones(6))


def test_pitch_singularity_error_is_value_error() -> None:
    assert issubclass(PitchSingularityError, ValueError)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_pitch_just_outside_margin_works(sign: float) -> None:
    theta = sign * (HALF_PI - 1.01 * PITCH_MARGIN)
    check_pitch(theta)
    eta = np.array([0.0, 0.0, 0.0, 0.2, theta, -0.7])
    for m in (
        euler_rate_matrix(0.2, theta),
        euler_rate_matrix_inv(0.2, theta),
        jacobian(eta),
        jacobian_inv(eta),
        jacobian_dot(eta, np.ones(6)),
    ):
        assert np.all(np.isfinite(m))
    # Still invertible there (large but finite entries, ~1/PITCH_MARGIN).
    np.testing.assert_allclose(jacobian_inv(eta) @ jacobian(eta), np.eye(6), atol=1e-9)
