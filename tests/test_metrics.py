"""Tests for satsta.metrics (eqs. (43), (44)) and satsta.conventions.wrap_angle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from satsta.conventions import wrap_angle
from satsta.metrics import int_index, integral_abs, integrate, rmse

finite = st.floats(min_value=-1e3, max_value=1e3, allow_subnormal=False)


def _random_times(seed: int, n: int, t_end: float) -> np.ndarray:
    """Non-uniform, strictly increasing stamps from 0 to t_end (both included)."""
    rng = np.random.default_rng(seed)
    inner = np.sort(rng.uniform(0.0, t_end, size=n - 2))
    t = np.concatenate([[0.0], inner, [t_end]])
    assert np.all(np.diff(t) > 0)
    return t


@st.composite
def nonuniform_times(draw: st.DrawFn) -> np.ndarray:
    n = draw(st.integers(min_value=2, max_value=60))
    t0 = draw(st.floats(min_value=-100.0, max_value=100.0))
    steps = draw(st.lists(st.floats(min_value=1e-3, max_value=5.0), min_size=n - 1, max_size=n - 1))
    return t0 + np.concatenate([[0.0], np.cumsum(steps)])


# ---------------------------------------------------------------- RMSE, eq. (43)


@given(c=finite, t=nonuniform_times())
def test_rmse_of_constant_is_abs_value(c: float, t: np.ndarray) -> None:
    assert rmse(t, np.full(t.shape, c)) == pytest.approx(abs(c), rel=1e-12, abs=1e-12)


def test_rmse_returns_python_float_for_1d() -> None:
    out = rmse([0.0, 1.0, 3.0], [2.0, 2.0, 2.0])
    assert isinstance(out, float)
    assert out == pytest.approx(2.0)


@pytest.mark.parametrize("periods", [1, 3, 7])
def test_rmse_of_sine_over_whole_periods(periods: int) -> None:
    omega = 2.0 * np.pi / 4.0  # 4 s period
    t = np.linspace(0.0, 4.0 * periods, 20001)
    assert rmse(t, 3.0 * np.sin(omega * t)) == pytest.approx(3.0 / math.sqrt(2.0), rel=1e-7)


def test_rmse_of_sine_on_nonuniform_grid_converges() -> None:
    t = _random_times(1, 40000, 8.0)
    assert rmse(t, np.sin(np.pi * t)) == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-5)


def test_rmse_is_columnwise_for_2d() -> None:
    t = np.linspace(0.0, 10.0, 20001)
    e = np.column_stack([np.full_like(t, -0.2), np.sin(2.0 * np.pi * t), np.zeros_like(t)])
    out = rmse(t, e)
    assert isinstance(out, np.ndarray)
    assert out.shape == (3,)
    np.testing.assert_allclose(out, [0.2, 1.0 / math.sqrt(2.0), 0.0], rtol=1e-7, atol=1e-15)


def test_rmse_vector_norm_relation() -> None:
    # eq. (43) with the Euclidean norm over DOFs equals the root-sum-square of per-DOF RMSEs.
    t = _random_times(2, 500, 5.0)
    rng = np.random.default_rng(3)
    e = rng.normal(size=(t.size, 2))
    full = math.sqrt(integrate(t, np.sum(e**2, axis=1)) / (t[-1] - t[0]))
    assert math.sqrt(np.sum(rmse(t, e) ** 2)) == pytest.approx(full, rel=1e-12)


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 200), t_end=st.floats(0.1, 100.0))
def test_rmse_exact_when_squared_error_is_linear(seed: int, n: int, t_end: float) -> None:
    # e = sqrt(t) makes e^2 = t linear, where the trapezoidal rule is exact: any
    # non-uniform sampling must reproduce the closed form sqrt(T_f / 2).
    t = _random_times(seed, n, t_end)
    assert rmse(t, np.sqrt(t)) == pytest.approx(math.sqrt(t_end / 2.0), rel=1e-12)


def test_rmse_linear_error_nonuniform_matches_uniform() -> None:
    # e = a t: RMSE over [0, T] is |a| T / sqrt(3); both grids must converge to it.
    a, t_end = -0.7, 12.0
    t_u = np.linspace(0.0, t_end, 20001)
    t_n = _random_times(4, 20001, t_end)
    exact = abs(a) * t_end / math.sqrt(3.0)
    r_u = rmse(t_u, a * t_u)
    r_n = rmse(t_n, a * t_n)
    assert r_u == pytest.approx(exact, rel=1e-7)
    assert r_n == pytest.approx(r_u, rel=1e-6)


def test_rmse_uses_elapsed_time_not_absolute_time() -> None:
    # T_f is t[-1] - t[0]: shifting the time axis must not change the result.
    t = np.array([0.0, 0.4, 1.5, 2.0])
    e = np.array([1.0, -2.0, 0.5, 3.0])
    assert rmse(t + 1000.0, e) == pytest.approx(rmse(t, e), rel=1e-9)


def test_rmse_zoh() -> None:
    t = np.array([0.0, 1.0, 3.0, 4.0])
    e = np.array([1.0, 2.0, -1.0, 99.0])  # last sample only closes the interval
    expected = math.sqrt((1.0 * 1.0 + 4.0 * 2.0 + 1.0 * 1.0) / 4.0)
    assert rmse(t, e, hold="zoh") == pytest.approx(expected, rel=1e-14)


# ----------------------------------------------------------------- INT, eq. (44)


@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 200),
    slope=st.floats(0.0, 10.0),
    offset=st.floats(0.0, 10.0),
)
def test_int_linear_signal_nonuniform_equals_uniform_and_exact(
    seed: int, n: int, slope: float, offset: float
) -> None:
    # tau = offset + slope t >= 0 is linear, so the trapezoidal rule is exact on any grid.
    t_end = 7.0
    t_n = _random_times(seed, n, t_end)
    t_u = np.linspace(0.0, t_end, n)
    exact = offset * t_end + 0.5 * slope * t_end**2
    i_n = integral_abs(t_n, offset + slope * t_n)
    i_u = integral_abs(t_u, offset + slope * t_u)
    assert i_n == pytest.approx(exact, rel=1e-12, abs=1e-12)
    assert i_u == pytest.approx(exact, rel=1e-12, abs=1e-12)


def test_int_of_negative_signal_uses_absolute_value() -> None:
    t = np.array([0.0, 2.0, 5.0])
    assert integral_abs(t, [-1.0, -1.0, -1.0]) == pytest.approx(5.0)


def test_int_zoh_square_wave_exact() -> None:
    # On/off controller output at irregular update instants, held between them.
    amp = 2.5
    t = np.array([0.0, 0.05, 0.12, 0.3, 0.31, 1.0, 1.7])
    u = amp * np.array([1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    on_time = (0.05 - 0.0) + (0.3 - 0.12) + (1.0 - 0.31)
    assert integral_abs(t, u, hold="zoh") == pytest.approx(amp * on_time, rel=1e-14)
    # The trapezoidal rule smears every jump over its interval and gets amp * T / 2.
    assert integral_abs(t, u, hold="linear") == pytest.approx(0.5 * amp * 1.7, rel=1e-14)
    assert abs(integral_abs(t, u, hold="linear") - amp * on_time) > 0.1


def test_int_zoh_bipolar_square_wave_exact() -> None:
    amp = 2.5
    t = np.array([0.0, 0.05, 0.12, 0.3, 0.31, 1.0, 1.7])
    u = amp * np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    assert integral_abs(t, u, hold="zoh") == pytest.approx(amp * 1.7, rel=1e-14)
    # Signed integral of the held signal, for contrast with |tau|.
    signed = amp * (0.05 - 0.07 + 0.18 - 0.01 + 0.69 - 0.7)
    assert integrate(t, u, hold="zoh") == pytest.approx(signed, rel=1e-12)


def test_int_zoh_uses_left_value() -> None:
    t = np.array([0.0, 1.0, 4.0])
    u = np.array([3.0, -0.5, 1000.0])
    assert integral_abs(t, u, hold="zoh") == pytest.approx(3.0 * 1.0 + 0.5 * 3.0)


def test_int_columnwise_and_alias() -> None:
    t = np.array([0.0, 0.5, 2.0])
    tau = np.array([[1.0, -2.0], [1.0, -2.0], [1.0, -2.0]])
    out = integral_abs(t, tau, hold="zoh")
    np.testing.assert_allclose(out, [2.0, 4.0])
    np.testing.assert_allclose(int_index(t, tau, hold="zoh"), out)


def test_integrate_signed() -> None:
    t = np.linspace(0.0, 2.0 * np.pi, 1001)
    assert integrate(t, np.sin(t)) == pytest.approx(0.0, abs=1e-12)
    assert integrate(t, np.ones_like(t), hold="zoh") == pytest.approx(2.0 * np.pi)


# ------------------------------------------------------------------- validation


@pytest.mark.parametrize("func", [rmse, integral_abs, integrate])
@pytest.mark.parametrize(
    ("t", "y", "match"),
    [
        ([0.0, 1.0, 1.0], [1.0, 2.0, 3.0], "strictly increasing"),
        ([0.0, 2.0, 1.0], [1.0, 2.0, 3.0], r"strictly increasing; t\[1\]=2.0"),
        ([0.0, 1.0, 2.0], [1.0, 2.0], "same length"),
        ([0.0], [1.0], "at least 2 samples"),
        ([], [], "at least 2 samples"),
        ([0.0, np.nan, 2.0], [1.0, 2.0, 3.0], "t contains non-finite"),
        ([0.0, 1.0, np.inf], [1.0, 2.0, 3.0], "t contains non-finite"),
        ([0.0, 1.0, 2.0], [1.0, np.inf, 3.0], "signal contains non-finite"),
        ([0.0, 1.0, 2.0], [[1.0], [np.nan], [3.0]], "signal contains non-finite"),
        ([[0.0, 1.0]], [1.0, 2.0], "t must be 1-D"),
        ([0.0, 1.0], np.zeros((2, 1, 1)), "1-D or 2-D"),
    ],
)
def test_bad_input_raises(func, t, y, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=match):
        func(t, y)


@pytest.mark.parametrize("func", [rmse, integral_abs, integrate])
def test_bad_hold_raises(func) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match="hold must be one of"):
        func([0.0, 1.0], [1.0, 1.0], hold="cubic")


# ------------------------------------------------------------------- wrap_angle


@pytest.mark.parametrize(
    ("a", "expected"),
    [
        (0.0, 0.0),
        (np.pi, np.pi),
        (-np.pi, np.pi),
        (3.0 * np.pi, np.pi),
        (-3.0 * np.pi, np.pi),
        (2.0 * np.pi, 0.0),
        (np.pi / 2.0, np.pi / 2.0),
        (-np.pi / 2.0 - 4.0 * np.pi, -np.pi / 2.0),
        (1.5 * np.pi, -0.5 * np.pi),
    ],
)
def test_wrap_angle_known_values(a: float, expected: float) -> None:
    out = wrap_angle(a)
    assert isinstance(out, float)
    assert out == pytest.approx(expected, abs=1e-12)


def test_wrap_angle_array_shape_preserved() -> None:
    a = np.array([[0.0, 2.0 * np.pi], [-np.pi, 7.0]])
    out = wrap_angle(a)
    assert isinstance(out, np.ndarray)
    assert out.shape == (2, 2)
    np.testing.assert_allclose(out, [[0.0, 0.0], [np.pi, 7.0 - 2.0 * np.pi]], atol=1e-12)


@settings(max_examples=300)
@given(a=st.floats(min_value=-1e4, max_value=1e4))
def test_wrap_angle_range_and_congruence(a: float) -> None:
    w = wrap_angle(a)
    assert -np.pi < w <= np.pi
    k = (a - w) / (2.0 * np.pi)
    assert k == pytest.approx(round(k), abs=1e-9)


@given(a=st.floats(min_value=-np.pi, max_value=np.pi, exclude_min=True))
def test_wrap_angle_identity_inside_range(a: float) -> None:
    assert wrap_angle(a) == a


def test_wrap_angle_just_above_minus_pi_stays_negative() -> None:
    a = np.nextafter(-np.pi, 0.0)
    assert wrap_angle(a) == a
    # Away from ulp scale the -pi side must survive a full-turn offset too.
    b = -np.pi + 1e-9
    for k in (-3, -1, 1, 3):
        assert wrap_angle(b + 2.0 * np.pi * k) == pytest.approx(b, abs=1e-13)
