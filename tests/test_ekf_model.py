"""The filter's model (estimation.model): each Jacobian against finite differences of its function,
one interval's discretisation against the matrix exponential, an epoch's against its intervals
composed one by one, and the package's documented examples."""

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
    # A stack: only the rows flagged as angles wrap.
    mixed = model.angle_residual([3.1, 3.1, 0.1], [-3.1, -3.1, 0.0], np.array([False, True, True]))
    np.testing.assert_allclose(mixed, [6.2, 6.2 - 2 * math.pi, 0.1], atol=1e-12)


def test_tilt_measurement_noise_is_the_accelerometer_noise_through_the_tilt() -> None:
    f = np.array([0.3, -0.5, -9.7])
    z, r = model.tilt_measurement(f, 2e-3)
    g = model.tilt_jacobian(f)
    np.testing.assert_allclose(z, model.tilt(f), rtol=1e-15)
    np.testing.assert_allclose(r, 2e-3 * g @ g.T, rtol=1e-12, atol=1e-20)


VAR_U = np.array([1e-4] * 3 + [1e-6] * 3)
WALK = np.array([0.0] * 5 + [1e-8] * 3 + [1e-10] * 3)


@pytest.mark.parametrize(("x", "u"), _points(5))
def test_one_interval_is_the_exponential_to_second_order(x: np.ndarray, u: np.ndarray) -> None:
    """F = e^{AΔt} and G = ∫₀^Δt e^{As} ds B, each to O(Δt³); Q = G Σ_u Gᵀ + Δt Q_b."""
    a, b = model.jacobians(x, u)
    aug = np.zeros((DIM_X + DIM_U, DIM_X + DIM_U))
    aug[:DIM_X, :DIM_X], aug[:DIM_X, DIM_X:] = a, b
    for dt in (0.01, 0.005):
        f, q = model.transition(a, b, dt, 1, VAR_U, WALK)
        exact = expm(aug * dt)
        g = exact[:DIM_X, DIM_X:]
        bound = (np.linalg.norm(aug) * dt) ** 3
        assert np.max(np.abs(f - exact[:DIM_X, :DIM_X])) < bound
        np.testing.assert_allclose(q, (g * VAR_U) @ g.T + dt * np.diag(WALK),
                                   atol=bound * np.max(VAR_U) * dt)


def _per_sample(a, b, dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """F_N…F_1 and the Q of N intervals composed one by one: P ↦ F₁ P F₁ᵀ + Q₁, N times."""
    f1, q1 = model.transition(a, b, dt / n, 1, VAR_U, WALK)
    f, q = np.eye(DIM_X), np.zeros((DIM_X, DIM_X))
    for _ in range(n):
        f, q = f1 @ f, f1 @ q @ f1.T + q1
    return f, q


@pytest.mark.parametrize(("x", "u"), _points(4))
def test_an_epochs_f_and_q_are_the_per_sample_composition(x: np.ndarray, u: np.ndarray) -> None:
    """Over N = 5 intervals, F is the product of the intervals' to O(ΔT³), and Q their
    composition with a relative error O(ΔT²): halving ΔT divides the errors by 8 and 4.

    One sample's variance held over the epoch (N times too much), or N Q₁ without the
    propagation through the epoch (relative error O(ΔT)), fail the same checks.
    """
    a, b = model.jacobians(x, u)
    n = 5
    errors = []
    for dt in (0.1, 0.05):
        f, q = model.transition(a, b, dt, n, VAR_U, WALK)
        f_ref, q_ref = _per_sample(a, b, dt, n)
        q1 = model.transition(a, b, dt / n, 1, VAR_U, WALK)[1]
        scale = np.max(np.abs(q_ref))
        held = model.transition(a, b, dt, 1, VAR_U, WALK)[1]
        errors.append((np.max(np.abs(f - f_ref)), np.max(np.abs(q - q_ref)) / scale,
                       np.max(np.abs(n * q1 - q_ref)) / scale,
                       np.max(np.abs(held - q_ref)) / scale))
    (f_big, q_big, sum_big, _), (f_small, q_small, sum_small, held_small) = errors
    assert f_big / f_small > 7.0 and q_big / q_small > 3.5
    assert q_small < 1e-3  # at the nominal 50 ms epoch of 5 samples
    assert sum_big / sum_small < 2.5 and sum_small > 3 * q_small
    assert held_small > 1.0  # the variance of one sample over the epoch: N times too much
    # P through one epoch against P through its N intervals, from a realistic P.
    p0 = np.diag([1e-4, 1e-3, 1e-4, 1e-4, 1e-2, 4e-2, 4e-2, 4e-2, 4e-4, 4e-4, 4e-4])
    f, q = model.transition(a, b, 0.05, n, VAR_U, WALK)
    f_ref, q_ref = _per_sample(a, b, 0.05, n)
    np.testing.assert_allclose(f @ p0 @ f.T + q, f_ref @ p0 @ f_ref.T + q_ref,
                               atol=1e-3 * np.max(p0) * 0.05)


def test_heun_is_exact_for_a_constant_acceleration() -> None:
    """Level, not turning, 1 m/s² down: z and ż follow the parabola in one step."""
    x = np.zeros(DIM_X)
    x[0], x[1] = 1.0, 0.5
    u = np.array([0.0, 0.0, 1.0 - G, 0.0, 0.0, 0.0])
    out = model.heun(x, [u, u], [0.1], G)
    np.testing.assert_allclose(out[:2], [1.0 + 0.05 + 0.005, 0.6], rtol=1e-14)
    with pytest.raises(ValueError, match="2 intervals need 3 inputs"):
        model.heun(x, [u, u], [0.1, 0.1], G)


@pytest.mark.parametrize(("x", "u"), _points(3))
def test_heun_across_samples_is_heun_sample_by_sample(x: np.ndarray, u: np.ndarray) -> None:
    """An epoch's integration is the second-order step of each IMU interval in turn."""
    rng = np.random.default_rng(3)
    inputs = [u + rng.normal(0.0, 0.05, DIM_U) for _ in range(6)]
    steps = [0.01, 0.01, 0.012, 0.008, 0.01]
    ref = x.copy()
    for dt, start, end in zip(steps, inputs, inputs[1:], strict=False):
        k1 = model.derivative(ref, start, G)
        ref = ref + 0.5 * dt * (k1 + model.derivative(ref + dt * k1, end, G))
    np.testing.assert_allclose(model.heun(x, inputs, steps, G), ref, rtol=1e-13, atol=1e-15)


def test_wrap_state_wraps_only_the_angles() -> None:
    x = np.zeros(DIM_X)
    x[0], x[2], x[4] = 7.0, 4.0, -4.0
    assert model.wrap_state(x)
    np.testing.assert_allclose(x[[0, 2, 4]], [7.0, 4.0 - 2 * math.pi, -4.0 + 2 * math.pi])
    assert not model.wrap_state(x)


@pytest.mark.parametrize("name", ["estimation", "estimation.aiding", "estimation.config",
                                  "estimation.ekf"])
def test_documented_examples_run(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
