"""Tests for satsta.trajectory (minimum-jerk reference trajectories)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from satsta.trajectory import (
    DOF_NAMES,
    NOMINAL_T_FINAL,
    Segment,
    Trajectory,
    dof_index,
    min_jerk,
    nominal_depth_yaw,
)

# Subnormal targets lose relative precision in any product; never physical.
values = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_subnormal=False)
starts = st.floats(min_value=-5.0, max_value=50.0, allow_nan=False)
durations = st.floats(min_value=0.5, max_value=30.0, allow_nan=False)

ETA0 = np.array([1.0, -2.0, 0.1, 0.05, -0.05, 0.3])


def _two_segment_traj(a: float, b: float, c: float, t0: float, T: float) -> Trajectory:
    """z: a -> b over [t0, t0+T], hold T, b -> c over [t0+2T, t0+3T]."""
    eta0 = ETA0.copy()
    eta0[2] = a
    return Trajectory(eta0, [Segment("z", t0, T, b), Segment(2, t0 + 2.0 * T, T, c)])


# ---------------------------------------------------------------- the profile


def test_min_jerk_profile_values() -> None:
    h, dh, ddh = min_jerk(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_array_equal(h, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(dh, [0.0, 1.875, 0.0])
    np.testing.assert_array_equal(ddh, [0.0, 0.0, 0.0])


# ------------------------------------------------------------ endpoints, holds


@given(a=values, b=values, t0=starts, T=durations)
def test_endpoints_and_holds_exact(a: float, b: float, t0: float, T: float) -> None:
    eta0 = ETA0.copy()
    eta0[5] = a
    tr = Trajectory(eta0, [Segment("psi", t0, T, b)])
    for t in (t0 - 100.0, t0 - 1e-9, t0):
        p, v, acc = tr.evaluate(t)
        assert p[5] == a
        assert v[5] == 0.0
        assert acc[5] == 0.0
    for t in (t0 + T, t0 + T + 1e-9, t0 + T + 1e3):
        p, v, acc = tr.evaluate(t)
        assert p[5] == b
        assert v[5] == 0.0
        assert acc[5] == 0.0
    # DOFs without segments hold eta0 exactly at all times.
    p, v, acc = tr.evaluate(t0 + 0.5 * T)
    np.testing.assert_array_equal(p[:5], eta0[:5])
    np.testing.assert_array_equal(v[:5], 0.0)
    np.testing.assert_array_equal(acc[:5], 0.0)


@given(a=values, b=values, c=values, t0=starts, T=durations)
def test_hold_between_segments_and_chaining(
    a: float, b: float, c: float, t0: float, T: float
) -> None:
    tr = _two_segment_traj(a, b, c, t0, T)
    ts = np.linspace(t0 + T, t0 + 2.0 * T, 13)
    p, v, acc = tr.evaluate(ts)
    np.testing.assert_array_equal(p[:, 2], b)
    np.testing.assert_array_equal(v[:, 2], 0.0)
    np.testing.assert_array_equal(acc[:, 2], 0.0)
    # The second segment starts from the held value b, not from eta0.
    assert tr.evaluate(tr.segments[-1].t_end)[0][2] == c
    mid = tr.evaluate(t0 + 2.5 * T)[0][2]
    assert mid == pytest.approx(0.5 * (b + c), abs=1e-12)


def test_midpoint_and_peak_velocity() -> None:
    tr = Trajectory(np.zeros(6), [Segment("x", 1.0, 4.0, 2.0)])
    p, v, acc = tr.evaluate(3.0)
    assert p[0] == pytest.approx(1.0)
    assert v[0] == pytest.approx(1.875 * 2.0 / 4.0)
    assert acc[0] == pytest.approx(0.0, abs=1e-15)


# -------------------------------------------------------------- derivatives


@given(a=values, b=values, c=values, t0=starts, T=durations)
def test_derivatives_match_finite_differences(
    a: float, b: float, c: float, t0: float, T: float
) -> None:
    tr = _two_segment_traj(a, b, c, t0, T)
    # Grid offset so no point lies within h of a segment end: jerk jumps there,
    # which would spoil the O(h^2) bound of the central differences.
    ts = t0 - 0.5 * T + 0.0037 * T + 0.01 * T * np.arange(400)
    h = 1e-4 * T
    p_plus, v_plus, _ = tr.evaluate(ts + h)
    p_minus, v_minus, _ = tr.evaluate(ts - h)
    p, v, acc = tr.evaluate(ts)
    scale = max(abs(b - a), abs(c - b))
    # Rounding of the positions themselves, amplified by the difference quotient.
    p_round = 8.0 * np.finfo(float).eps * max(abs(a), abs(b), abs(c), abs(t0) + 4.0 * T)
    np.testing.assert_allclose(
        v[:, 2],
        (p_plus[:, 2] - p_minus[:, 2]) / (2.0 * h),
        rtol=0,
        atol=1e-6 * scale / T + p_round / h,
    )
    np.testing.assert_allclose(
        acc[:, 2],
        (v_plus[:, 2] - v_minus[:, 2]) / (2.0 * h),
        rtol=0,
        atol=1e-6 * scale / T**2 + p_round / h**2,
    )
    np.testing.assert_allclose(
        acc[:, 2],
        (p_plus[:, 2] - 2.0 * p[:, 2] + p_minus[:, 2]) / h**2,
        rtol=0,
        atol=1e-4 * scale / T**2 + 2.0 * p_round / h**2,
    )
    # The FD check must actually exercise a move, not only holds.
    inside = (ts > t0) & (ts < t0 + T)
    assert inside.sum() > 50


@given(b=values, t0=starts, T=durations)
def test_velocity_and_acceleration_vanish_at_segment_ends(b: float, t0: float, T: float) -> None:
    tr = Trajectory(np.zeros(6), [Segment("y", t0, T, b)], t_final=t0 + T + 1.0)
    s_eps = 1e-6
    eps = s_eps * T
    _, v, acc = tr.evaluate(np.array([t0, t0 + eps, t0 + T - eps, t0 + T]))
    np.testing.assert_array_equal(v[[0, 3], 1], 0.0)
    np.testing.assert_array_equal(acc[[0, 3], 1], 0.0)
    # Approaching the ends the derivatives go continuously to zero (C^2 joins):
    # |v| <= 30 s^2 |b|/T and |a| <= 60 s |b|/T^2 for distance s from an end.
    assert np.all(np.abs(v[[1, 2], 1]) <= 1.01 * 30.0 * s_eps**2 * abs(b) / T)
    assert np.all(np.abs(acc[[1, 2], 1]) <= 1.01 * 60.0 * s_eps * abs(b) / T**2)


# --------------------------------------------------------- vector vs scalar


@given(
    a=values,
    b=values,
    c=values,
    t0=starts,
    T=durations,
    fracs=st.lists(st.floats(min_value=-1.0, max_value=4.0), min_size=1, max_size=30),
)
def test_vectorised_equals_scalar(
    a: float, b: float, c: float, t0: float, T: float, fracs: list[float]
) -> None:
    tr = _two_segment_traj(a, b, c, t0, T)
    tr = Trajectory(tr.eta0, [*tr.segments, Segment("psi", t0 + 0.3 * T, 2.0 * T, a - c)])
    # Include the exact segment boundaries, where branch choice matters.
    ts = np.array([*(t0 + f * T for f in fracs), t0, t0 + T, t0 + 2.0 * T, t0 + 3.0 * T])
    P, V, A = tr.evaluate(ts)
    assert P.shape == V.shape == A.shape == (ts.size, 6)
    for i, t in enumerate(ts):
        p, v, acc = tr.evaluate(float(t))
        np.testing.assert_allclose(P[i], p, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(V[i], v, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(A[i], acc, rtol=1e-13, atol=1e-13)


def test_output_shapes_and_scalar_types() -> None:
    tr = nominal_depth_yaw()
    for t in (3, 3.0, np.float64(3.0), np.array(3.0)):
        out = tr.evaluate(t)
        assert all(x.shape == (6,) for x in out)
    out = tr(np.linspace(0.0, 60.0, 5))
    assert all(x.shape == (5, 6) for x in out)
    out = tr.evaluate(np.zeros((2, 3)))
    assert all(x.shape == (2, 3, 6) for x in out)
    out = tr.evaluate(np.array([]))
    assert all(x.shape == (0, 6) for x in out)


def test_scalar_results_are_fresh_arrays() -> None:
    # A caller mutating a returned vector must not corrupt later evaluations.
    tr = nominal_depth_yaw()
    p, _, _ = tr.evaluate(0.0)
    p[:] = 123.0
    np.testing.assert_array_equal(tr.evaluate(0.0)[0], [0.0, 0.0, 0.1, 0.0, 0.0, 0.0])


# --------------------------------------------------------------- validation


def test_overlap_error_names_dof_and_times() -> None:
    segs = [Segment("psi", 5.0, 10.0, 1.0), Segment(5, 12.0, 3.0, 0.0)]
    with pytest.raises(ValueError, match=r"DOF 5 \('psi'\).*\[5, 15\].*\[12, 15\]"):
        Trajectory(np.zeros(6), segs)


def test_overlap_detected_regardless_of_order() -> None:
    segs = [
        Segment("z", 20.0, 5.0, 1.0),
        Segment("x", 0.0, 100.0, 1.0),
        Segment("z", 0.0, 21.0, 2.0),
    ]
    with pytest.raises(ValueError, match=r"overlapping segments on DOF 2 \('z'\)"):
        Trajectory(np.zeros(6), segs)


def test_touching_segments_allowed_and_continuous() -> None:
    tr = Trajectory(np.zeros(6), [Segment("z", 0.0, 2.0, 1.0), Segment("z", 2.0, 2.0, 3.0)])
    p, v, acc = tr.evaluate(2.0)
    assert p[2] == 1.0
    assert v[2] == 0.0
    assert acc[2] == 0.0
    assert tr.evaluate(4.0)[0][2] == 3.0


def test_same_dof_segments_on_other_dofs_do_not_conflict() -> None:
    tr = Trajectory(np.zeros(6), [Segment("z", 0.0, 10.0, 1.0), Segment("psi", 0.0, 10.0, 1.0)])
    assert tr.evaluate(10.0)[0][[2, 5]].tolist() == [1.0, 1.0]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dof": "w"}, "unknown DOF name"),
        ({"dof": 6}, "0..5"),
        ({"dof": -1}, "0..5"),
        ({"dof": 2.0}, "must be an int"),
        ({"dof": True}, "must be an int"),
        ({"duration": 0.0}, "duration must be > 0"),
        ({"duration": -1.0}, "duration must be > 0"),
        ({"t0": math.nan}, "t0 must be finite"),
        ({"target": math.inf}, "target must be finite"),
    ],
)
def test_bad_segment_raises(kwargs: dict, match: str) -> None:
    args = {"dof": "z", "t0": 0.0, "duration": 1.0, "target": 1.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        Segment(**args)


def test_dof_names_resolve() -> None:
    assert [dof_index(n) for n in DOF_NAMES] == list(range(6))
    assert dof_index("YAW") == 5
    assert dof_index(np.int64(3)) == 3
    assert Segment("theta", 0.0, 1.0, 0.0).dof == 4


def test_bad_trajectory_inputs() -> None:
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        Trajectory(np.zeros(5))
    with pytest.raises(ValueError, match="non-finite"):
        Trajectory([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="t_final"):
        Trajectory(np.zeros(6), [Segment("z", 0.0, 10.0, 1.0)], t_final=5.0)
    with pytest.raises(TypeError):
        Trajectory(np.zeros(6), [("z", 0.0, 1.0, 1.0)])  # type: ignore[list-item]
    tr = Trajectory(np.zeros(6), [Segment("z", 0.0, 10.0, 1.0)])
    assert tr.t_final == 10.0
    with pytest.raises(ValueError, match="finite"):
        tr.evaluate(math.nan)
    with pytest.raises(ValueError, match="finite"):
        tr.evaluate(np.array([0.0, math.inf]))


# ------------------------------------------------------- nominal scenario


def test_nominal_depth_yaw() -> None:
    tr = nominal_depth_yaw()
    assert tr.t_final == NOMINAL_T_FINAL == 60.0
    expected = {  # t: (z, psi)
        0.0: (0.1, 0.0),
        2.0: (0.1, 0.0),
        12.0: (0.5, None),
        15.0: (0.5, math.pi / 2.0),
        30.0: (0.5, math.pi / 2.0),
        35.0: (None, math.pi / 2.0),
        40.0: (0.25, None),
        45.0: (0.25, 0.0),
        60.0: (0.25, 0.0),
    }
    for t, (z, psi) in expected.items():
        p, _, _ = tr.evaluate(t)
        if z is not None:
            assert p[2] == z, t
        if psi is not None:
            assert p[5] == psi, t
    ts = np.linspace(0.0, 60.0, 6001)
    P, V, A = tr.evaluate(ts)
    np.testing.assert_array_equal(P[:, [0, 1, 3, 4]], 0.0)
    np.testing.assert_array_equal(V[:, [0, 1, 3, 4]], 0.0)
    np.testing.assert_array_equal(A[:, [0, 1, 3, 4]], 0.0)
    assert P[:, 2].min() == 0.1
    assert P[:, 2].max() == 0.5
    assert P[:, 5].min() == 0.0
    assert P[:, 5].max() == pytest.approx(math.pi / 2.0)
    # Peak rates of a 10 s min-jerk move: 1.875 * step / T.
    assert np.abs(V[:, 2]).max() == pytest.approx(1.875 * 0.4 / 10.0, rel=1e-6)
    assert np.abs(V[:, 5]).max() == pytest.approx(1.875 * (math.pi / 2.0) / 10.0, rel=1e-6)


def test_nominal_depth_yaw_parameters() -> None:
    tr = nominal_depth_yaw(z_levels=(0.0, 1.0, 2.0), psi_peak=-1.0, t_final=100.0)
    assert tr.t_final == 100.0
    assert tr.evaluate(0.0)[0][2] == 0.0
    assert tr.evaluate(20.0)[0][[2, 5]].tolist() == [1.0, -1.0]
    assert tr.evaluate(99.0)[0][[2, 5]].tolist() == [2.0, 0.0]
    with pytest.raises(ValueError, match="t_final"):
        nominal_depth_yaw(t_final=40.0)
