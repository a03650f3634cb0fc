"""Tests for the configuration matrix (satsta.vehicle) and satsta.thrusters: allocation, lag."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from satsta.thrusters import (
    allocate,
    applied_wrench,
    force_limits,
    thruster_rate,
    time_constants,
)
from satsta.vehicle import Thruster, Vehicle, configuration_matrix, load_vehicle

SETTINGS = settings(max_examples=80, deadline=None)

LEONARD = load_vehicle("leonard")
BLUEROV = load_vehicle("bluerov2_heavy")
# Asymmetric limits (reverse weaker than forward), still able to push both ways.
ASYMMETRIC = LEONARD.replace(
    thrusters=tuple(
        Thruster(t.position, t.direction, -12.0, 20.0, t.time_constant, t.name)
        for t in LEONARD.thrusters
    ),
    name="asymmetric",
)
VEHICLES = {"leonard": LEONARD, "bluerov2_heavy": BLUEROV, "asymmetric": ASYMMETRIC}

unit = st.floats(min_value=-1.0, max_value=1.0)


@st.composite
def directions(draw: st.DrawFn) -> np.ndarray:
    d = np.array([draw(unit) for _ in range(6)])
    if np.linalg.norm(d) < 1e-3:
        d[0] = 1.0
    return d / np.linalg.norm(d)


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


def _within_limits(v: Vehicle, f: np.ndarray) -> bool:
    lo, hi = force_limits(v)
    return bool(np.all(f >= lo - 1e-12) and np.all(f <= hi + 1e-12))


# --------------------------------------------------------------------------- #
# Configuration matrix
# --------------------------------------------------------------------------- #


def test_configuration_matrix_hand_computed() -> None:
    # Leonard's T1 at (−0.25, −0.2, 0) pushing +x: r × d = (0, 0, 0.2), a yaw moment.
    b = configuration_matrix(LEONARD.thrusters)
    assert b.shape == (6, 6)
    np.testing.assert_allclose(b[:, 0], [1.0, 0.0, 0.0, 0.0, 0.0, 0.2], atol=1e-15)
    # T4 forward at (0.3, 0, 0) pushing +z (down): r × d = (0, −0.3, 0), nose-down pitch.
    np.testing.assert_allclose(b[:, 3], [0.0, 0.0, 1.0, 0.0, -0.3, 0.0], atol=1e-15)

    # A skewed seventh thruster at r = (0.1, −0.2, 0.3), d = (2, 3, 6)/7:
    # r × d = ((−0.2)(6) − (0.3)(3), (0.3)(2) − (0.1)(6), (0.1)(3) − (−0.2)(2)) / 7
    #       = (−2.1, 0, 0.7) / 7 = (−0.3, 0, 0.1).
    extra = Thruster(np.array([0.1, -0.2, 0.3]), np.array([2.0, 3.0, 6.0]) / 7.0, -5.0, 5.0)
    v = LEONARD.replace(thrusters=(*LEONARD.thrusters, extra))
    b7 = configuration_matrix(v.thrusters)
    assert b7.shape == (6, 7)
    np.testing.assert_allclose(b7[:, 6], [2 / 7, 3 / 7, 6 / 7, -0.3, 0.0, 0.1], atol=1e-15)
    np.testing.assert_array_equal(v.B, b7)


@pytest.mark.parametrize("name", list(VEHICLES))
def test_configuration_matrix_columns(name: str) -> None:
    v = VEHICLES[name]
    b = configuration_matrix(v.thrusters)
    assert b.shape == (6, len(v.thrusters))
    for i, t in enumerate(v.thrusters):
        np.testing.assert_array_equal(b[:3, i], t.direction)
        np.testing.assert_allclose(b[3:, i], np.cross(t.position, t.direction), atol=1e-16)
    np.testing.assert_allclose(v.B_pinv, np.linalg.pinv(b), atol=1e-12)


def test_bluerov_vertical_thrusters_lift_equally() -> None:
    # Four identical up-pushing verticals: pure heave is shared about equally
    # (the layout is symmetric only to ~1 mm, see the preset), horizontals idle.
    f = allocate(BLUEROV, np.array([0.0, 0.0, -40.0, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(f[4:], 10.0, rtol=2e-2)
    np.testing.assert_allclose(f[:4], 0.0, atol=0.1)


# --------------------------------------------------------------------------- #
# Allocation
# --------------------------------------------------------------------------- #


@SETTINGS
@given(d=directions(), frac=st.floats(min_value=0.0, max_value=0.99))
@pytest.mark.parametrize("name", list(VEHICLES))
def test_allocation_exact_without_saturation(name: str, d: np.ndarray, frac: float) -> None:
    v = VEHICLES[name]
    lo, hi = force_limits(v)
    # Largest multiple of d that the unconstrained solution can give within limits.
    f_dir = v.B_pinv @ d
    ratios = np.where(f_dir > 0, f_dir / hi, np.where(f_dir < 0, f_dir / lo, 0.0))
    tau = frac / ratios.max() * d
    for method in ("scale", "clip"):
        f = allocate(v, tau, method=method)
        assert _within_limits(v, f)
        np.testing.assert_allclose(applied_wrench(v, f), tau, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(v.B @ f, tau, rtol=0.0, atol=1e-12)


def test_allocation_zero() -> None:
    for v in VEHICLES.values():
        np.testing.assert_array_equal(allocate(v, np.zeros(6)), 0.0)


@SETTINGS
@given(d=directions(), factor=st.floats(min_value=1.05, max_value=50.0))
@pytest.mark.parametrize("name", list(VEHICLES))
def test_scale_keeps_direction_when_saturating(name: str, d: np.ndarray, factor: float) -> None:
    v = VEHICLES[name]
    lo, hi = force_limits(v)
    f_unc = v.B_pinv @ d
    ratios = np.where(f_unc > 0, f_unc / hi, np.where(f_unc < 0, f_unc / lo, 0.0))
    tau = factor / ratios.max() * d  # `factor` times the largest feasible multiple
    f = allocate(v, tau, method="scale")
    assert _within_limits(v, f)
    produced = applied_wrench(v, f)
    assert _cosine(produced, tau) == pytest.approx(1.0, abs=1e-12)
    # Shrunk, not overshrunk: by 1/factor, with some thruster exactly at its limit.
    np.testing.assert_allclose(produced, tau / factor, rtol=1e-9, atol=1e-9)
    assert np.isclose(f, lo, rtol=0, atol=1e-9).any() or np.isclose(f, hi, rtol=0, atol=1e-9).any()


@SETTINGS
@given(d=directions(), factor=st.floats(min_value=1.05, max_value=50.0))
@pytest.mark.parametrize("name", list(VEHICLES))
def test_clip_respects_limits(name: str, d: np.ndarray, factor: float) -> None:
    v = VEHICLES[name]
    lo, hi = force_limits(v)
    tau = factor * 100.0 * d
    f = allocate(v, tau, method="clip")
    assert _within_limits(v, f)
    np.testing.assert_array_equal(f, np.clip(v.B_pinv @ tau, lo, hi))


def test_clip_can_turn_the_wrench_but_scale_does_not() -> None:
    # Heave plus a small yaw on Leonard: clip saturates the verticals only (heave
    # 200 -> 60 N) while the yaw pair (+-15 N) is unsaturated, so the wrench
    # turns; scale shrinks the whole command by 60/200 and keeps it parallel.
    tau = np.array([0.0, 0.0, 200.0, 0.0, 0.0, 6.0])
    clip = applied_wrench(LEONARD, allocate(LEONARD, tau, method="clip"))
    scale = applied_wrench(LEONARD, allocate(LEONARD, tau, method="scale"))
    np.testing.assert_allclose(clip, [0.0, 0.0, 60.0, 0.0, 0.0, 6.0], atol=1e-12)
    np.testing.assert_allclose(scale, 0.3 * tau, atol=1e-12)
    assert _cosine(clip, tau) < 0.999
    assert _cosine(scale, tau) == pytest.approx(1.0, abs=1e-14)


def test_scale_with_one_way_thruster_still_respects_limits() -> None:
    # A thruster that cannot push in reverse (f_min = 0): scaling cannot help it,
    # the documented fallback is clipping. Limits must hold anyway.
    ts = list(LEONARD.thrusters)
    t = ts[2]
    ts[2] = Thruster(t.position, t.direction, 0.0, 20.0, t.time_constant, t.name)
    v = LEONARD.replace(thrusters=tuple(ts))
    f = allocate(v, np.array([0.0, -30.0, 40.0, 0.0, 0.0, 0.0]), method="scale")
    assert _within_limits(v, f)
    assert f[2] == 0.0


def test_unknown_method_raises() -> None:
    with pytest.raises(ValueError, match="allocation method"):
        allocate(LEONARD, np.ones(6), method="spread")  # type: ignore[arg-type]


# --------------------------------------------------------------------------- #
# Thruster lag
# --------------------------------------------------------------------------- #


def test_time_constants_of_presets() -> None:
    np.testing.assert_array_equal(time_constants(LEONARD), np.full(6, 0.1))
    np.testing.assert_array_equal(time_constants(BLUEROV), np.full(8, 0.05))


def test_thruster_rate_is_first_order_lag() -> None:
    # Different lags per thruster (one without), so an index mix-up shows.
    tcs = [0.05, 0.1, 0.2, 0.3, 0.0, 0.15]
    v = LEONARD.replace(
        thrusters=tuple(
            Thruster(t.position, t.direction, t.f_min, t.f_max, tc, t.name)
            for t, tc in zip(LEONARD.thrusters, tcs, strict=True)
        )
    )
    f_cmd = np.array([10.0, -15.0, 20.0, 5.0, 7.0, -8.0])
    f = np.zeros(6)
    # Initial slope f_cmd / T where lagged, zero where T = 0.
    np.testing.assert_allclose(
        thruster_rate(v, f, f_cmd), [200.0, -150.0, 100.0, 5.0 / 0.3, 0.0, -8.0 / 0.15]
    )
    dt, t = 1e-3, 0.0
    tc = np.array(tcs)
    lagged = tc > 0
    for _ in range(600):  # RK4 to t = 0.6 s, checking the exact step response on the way
        k1 = thruster_rate(v, f, f_cmd)
        k2 = thruster_rate(v, f + 0.5 * dt * k1, f_cmd)
        k3 = thruster_rate(v, f + 0.5 * dt * k2, f_cmd)
        k4 = thruster_rate(v, f + dt * k3, f_cmd)
        f = f + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        expected = f_cmd[lagged] * (1.0 - np.exp(-t / tc[lagged]))
        np.testing.assert_allclose(f[lagged], expected, rtol=1e-9, atol=1e-9)
    assert f[4] == 0.0  # T = 0: thruster_rate leaves it to the caller (force follows at once)
    # At t = T the response is 1 − 1/e of the step.
    one_tau = f_cmd[1] * (1.0 - math.exp(-1.0))
    assert one_tau == pytest.approx(-15.0 * 0.6321205588, rel=1e-9)


def test_thruster_rate_zero_at_command() -> None:
    f = np.array([1.0, -2.0, 3.0, 0.0, 4.0, -5.0])
    np.testing.assert_array_equal(thruster_rate(LEONARD, f, f), 0.0)
