"""The filter's model (estimation.model): each Jacobian against finite differences of its function,
the discretisation against the matrix exponential, and the package's documented examples."""

from __future__ import annotations

import doctest
import importlib
import math

import numpy as np
import pytest
from scipy.linalg import expm

from estimation import model
from estimation.model import DEPTH, DIM_U, DIM_X, HEADING, TILT

G = 9.81


def _numeric_jacobian(fn, v: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Central differences of fn at v, one column per entry of v."""
    cols = []
    for j in range(len(v)):
        d = np.zeros(len(v))
        d[j] = eps
        cols.append((np.asarray(fn(v + d)) - np.asarray(fn(v - d))) / (2 * eps))
    return np.array(cols).T


def _points(n: int = 20) -> list[tuple[np.ndarray, np.ndarray]]:
    """States and IMU inputs away from the singularities: tilted, turning, biased."""
    rng = np.random.default_rng(7)
    out = []
    for _ in range(n):
        x = np.concatenate((rng.normal(0, 1, 2), rng.uniform(-0.6, 0.6, 2),
                            rng.uniform(-3, 3, 1), rng.normal(0, 0.2, 3), rng.normal(0, 0.02, 3)))
        u = np.concatenate((rng.normal(0, 1, 3) + np.array([0, 0, -G]), rng.normal(0, 0.5, 3)))
        out.append((x, u))
    return out


@pytest.mark.parametrize(("x", "u"), _points())
def test_a_and_b_are_the_derivatives_of_f(x: np.ndarray, u: np.ndarray) -> None:
    a, b = model.jacobians(x, u)
    assert a.shape == (DIM_X, DIM_X) and b.shape == (DIM_X, DIM_U)
    np.testing.assert_allclose(a, _numeric_jacobian(lambda v: model.derivative(v, u, G), x),
                               rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(b, _numeric_jacobian(lambda v: model.derivative(x, v, G), u),
                               rtol=1e-6, atol=1e-8)


def test_f_at_rest_and_level_is_zero_and_biases_enter_as_the_inputs_do() -> None:
    x = np.zeros(DIM_X)
    at_rest = np.array([0.0, 0.0, -G, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(model.derivative(x, at_rest, G), 0.0, atol=1e-15)
    x[1], x[7], x[10] = 0.3, 0.2, 0.01  # sinking; b_a,z; b_g,z
    f = model.derivative(x, at_rest + np.array([0, 0, 0.2, 0, 0, 0.01]), G)
    np.testing.assert_allclose(f, [0.3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0], atol=1e-15)


@pytest.mark.parametrize(("x", "u"), _points(8))
@pytest.mark.parametrize("sensor", [DEPTH, HEADING, TILT], ids=lambda s: s.name)
def test_each_h_matrix_is_the_derivative_of_its_h(sensor, x: np.ndarray, u: np.ndarray) -> None:
    args = (G,) if sensor is TILT else ()
    h = sensor.jacobian(x, *args)
    assert h.shape == (len(sensor.h(x, *args)), DIM_X)
    np.testing.assert_allclose(h, _numeric_jacobian(lambda v: sensor.h(v, *args), x),
                               rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize(("x", "u"), _points(8))
def test_tilt_jacobian_is_the_derivative_of_tilt(x: np.ndarray, u: np.ndarray) -> None:
    f = u[:3]
    np.testing.assert_allclose(model.tilt_jacobian(f), _numeric_jacobian(model.tilt, f),
                               rtol=1e-6, atol=1e-9)


def test_tilt_of_the_reading_at_rest_is_the_attitude_and_the_bias_tilts_it() -> None:
    x = np.zeros(DIM_X)
    x[2], x[3] = 0.2, -0.1
    np.testing.assert_allclose(TILT.h(x, G), [0.2, -0.1], atol=1e-15)
    x[5] = 0.1  # b_a,x reads as a pitch of about b_a,x / g
    assert TILT.h(x, G)[1] == pytest.approx(-0.1 + 0.1 / G, abs=1e-3)


def test_angle_residuals_are_wrapped() -> None:
    y = HEADING.residual(np.array([3.1]), np.array([-3.1]))
    np.testing.assert_allclose(y, [6.2 - 2 * math.pi], atol=1e-12)
    np.testing.assert_array_equal(DEPTH.residual(np.array([3.1]), np.array([-3.1])), [6.2])


@pytest.mark.parametrize(("x", "u"), _points(5))
def test_transition_is_the_exponential_to_second_order(x: np.ndarray, u: np.ndarray) -> None:
    """F = e^{AΔt} and G = ∫₀^Δt e^{As} ds B, each to O(Δt³); Q = G Σ_u Gᵀ + Δt Q_b."""
    a, b = model.jacobians(x, u)
    var_u = np.array([1e-4] * 3 + [1e-6] * 3)
    walk = np.diag([0.0] * 5 + [1e-8] * 3 + [1e-10] * 3)
    aug = np.zeros((DIM_X + DIM_U, DIM_X + DIM_U))
    aug[:DIM_X, :DIM_X], aug[:DIM_X, DIM_X:] = a, b
    for dt in (0.01, 0.005):
        f, q = model.transition(a, b, dt, var_u, walk)
        exact = expm(aug * dt)
        g = exact[:DIM_X, DIM_X:]
        bound = (np.linalg.norm(aug) * dt) ** 3
        assert np.max(np.abs(f - exact[:DIM_X, :DIM_X])) < bound
        np.testing.assert_allclose(q, (g * var_u) @ g.T + dt * walk,
                                   atol=bound * np.max(var_u) * dt)


def test_heun_step_is_exact_for_a_constant_acceleration() -> None:
    """Level, not turning, 1 m/s² down: z and ż follow the parabola in one step."""
    x = np.zeros(DIM_X)
    x[0], x[1] = 1.0, 0.5
    u = np.array([0.0, 0.0, 1.0 - G, 0.0, 0.0, 0.0])
    out = model.heun_step(x, u, u, 0.1, G)
    np.testing.assert_allclose(out[:2], [1.0 + 0.05 + 0.005, 0.6], rtol=1e-14)


def test_wrap_state_wraps_only_the_angles() -> None:
    x = np.zeros(DIM_X)
    x[0], x[2], x[4] = 7.0, 4.0, -4.0
    assert model.wrap_state(x)
    np.testing.assert_allclose(x[[0, 2, 4]], [7.0, 4.0 - 2 * math.pi, -4.0 + 2 * math.pi])
    assert not model.wrap_state(x)


@pytest.mark.parametrize("name", ["estimation", "estimation.config", "estimation.ekf"])
def test_documented_examples_run(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
