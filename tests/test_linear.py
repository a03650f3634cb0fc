"""The linearised vehicle (satsta.linear) against the nonlinear model and the analytic channels."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
import scipy.linalg

from satsta import channels, linear
from satsta.dynamics import body_acceleration
from satsta.kinematics import jacobian
from satsta.plant import plant_derivative
from satsta.thrusters import time_constants
from satsta.vehicle import load_vehicle

PRESETS = ("leonard", "bluerov2_heavy")
OMEGAS = np.array([0.03, 0.1, 0.5, 1.0, 3.0, 10.0, 50.0])
# Central differences of D_q |nu| nu at nu = 0 err by D_q h / M: h must be small.
FD_STEP = 1e-8


@pytest.fixture(scope="module", params=PRESETS)
def vehicle(request):
    return load_vehicle(request.param)


def _lag(vehicle) -> float:
    tc = time_constants(vehicle)
    assert np.all(tc == tc[0]), "the presets share one thruster time constant"
    return float(tc[0])


def _response(sys, omegas):
    return np.array([complex(np.squeeze(sys(1j * w))) for w in omegas])


def _analytic(inertia, damping, lag, omegas):
    s = 1j * omegas
    out = 1.0 / (inertia * s**2 + damping * s)
    return out / (lag * s + 1.0) if lag else out


@pytest.mark.parametrize("thruster_lag", [False, True])
def test_depth_channel_is_the_analytic_transfer_function(vehicle, thruster_lag):
    m = vehicle.mass + vehicle.added_mass[2]  # m + Z_wdot
    z_w = vehicle.linear_damping[2]  # |w| = 0 at hover: linear damping only
    lag = _lag(vehicle) if thruster_lag else 0.0
    expected = _analytic(m, z_w, lag, OMEGAS)

    g = channels.channel_tf(vehicle, "z", thruster_lag=thruster_lag)
    den = np.array([m, z_w, 0.0])
    if thruster_lag:
        den = np.polymul(den, [lag, 1.0])
    np.testing.assert_allclose(np.squeeze(g.den[0][0]), den, rtol=1e-12)
    np.testing.assert_allclose(np.squeeze(g.num[0][0]), [1.0], rtol=1e-12)

    # The z / Z_cmd entry of the 6-DOF hover linearisation, at several frequencies.
    full = linear.linearize(vehicle, depth=5.0, heading=0.4, thruster_lag=thruster_lag)
    sub = full[list(full.output_labels).index("z"), list(full.input_labels).index("Z_cmd")]
    np.testing.assert_allclose(_response(sub, OMEGAS), expected, rtol=1e-9)
    np.testing.assert_allclose(_response(g, OMEGAS), expected, rtol=1e-12)


@pytest.mark.parametrize("thruster_lag", [False, True])
def test_yaw_channel_is_the_analytic_transfer_function(vehicle, thruster_lag):
    inertia = vehicle.inertia[2, 2] + vehicle.added_mass[5]  # I_z + N_rdot (r_g = 0)
    n_r = vehicle.linear_damping[5]
    lag = _lag(vehicle) if thruster_lag else 0.0
    expected = _analytic(inertia, n_r, lag, OMEGAS)
    full = linear.linearize(vehicle, depth=1.0, heading=-1.2, thruster_lag=thruster_lag)
    sub = full[5, 5]
    np.testing.assert_allclose(_response(sub, OMEGAS), expected, rtol=1e-9)
    np.testing.assert_allclose(
        _response(channels.channel_tf(vehicle, "psi", thruster_lag=thruster_lag), OMEGAS),
        expected,
        rtol=1e-12,
    )


def _f(vehicle, x, tau):
    return np.concatenate([jacobian(x[:6]) @ x[6:], body_acceleration(vehicle, x[:6], x[6:], tau)])


def _fd_jacobian(fun, x0, step=FD_STEP):
    return np.column_stack(
        [(fun(x0 + step * e) - fun(x0 - step * e)) / (2.0 * step) for e in np.eye(x0.size)]
    )


def _rel_err(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize(
    ("depth", "heading", "surge_speed"), [(0.0, 0.0, 0.0), (4.0, 0.7, 0.25), (2.0, -2.5, -0.2)]
)
def test_jacobian_matches_finite_differences_of_the_nonlinear_model(
    vehicle, depth, heading, surge_speed
):
    op = linear.operating_point(vehicle, depth, heading, surge_speed)
    x0 = np.concatenate([op.eta, op.nu])
    # The trim really trims: nu_dot = 0 at the operating point.
    np.testing.assert_allclose(body_acceleration(vehicle, op.eta, op.nu, op.tau), 0.0, atol=1e-12)
    a_fd = _fd_jacobian(lambda x: _f(vehicle, x, op.tau), x0)
    b_fd = _fd_jacobian(lambda t: _f(vehicle, x0, t), op.tau)
    sys = linear.linearize(vehicle, depth, heading, surge_speed)
    assert _rel_err(sys.A, a_fd) <= 1e-6
    assert _rel_err(sys.B, b_fd) <= 1e-6
    np.testing.assert_array_equal(sys.C, np.hstack([np.eye(6), np.zeros((6, 6))]))


@pytest.mark.parametrize("surge_speed", [0.0, 0.2])
def test_lagged_model_matches_the_reference_plant_with_thruster_states(vehicle, surge_speed):
    """The per-DOF lag model is the thruster-state plant of satsta.plant seen through τ = B f."""
    op = linear.operating_point(vehicle, 3.0, 0.3, surge_speed)
    tc = time_constants(vehicle)
    lagged = tc > 0.0
    n = tc.size
    w = np.zeros(6)
    x0 = np.concatenate([op.eta, op.nu, op.thrust])
    np.testing.assert_allclose(
        plant_derivative(vehicle, x0, op.thrust, w, lagged, tc)[6:], 0.0, atol=1e-12
    )
    a_full = _fd_jacobian(lambda x: plant_derivative(vehicle, x, op.thrust, w, lagged, tc), x0)
    b_full = _fd_jacobian(lambda f: plant_derivative(vehicle, x0, f, w, lagged, tc), op.thrust)
    sys = linear.linearize(vehicle, 3.0, 0.3, surge_speed, thruster_lag=True)
    assert sys.nstates == 18
    # x_dof = P x_thr with P = diag(I, B): then P A_thr = A_dof P and P B_thr B⁺ = B_dof.
    p = scipy.linalg.block_diag(np.eye(12), vehicle.B)
    assert p.shape == (18, 12 + n)
    assert _rel_err(sys.A @ p, p @ a_full) <= 1e-6
    assert _rel_err(sys.B, p @ b_full @ vehicle.B_pinv) <= 1e-6


def test_trim_wrench_is_the_net_buoyancy_at_hover_and_adds_drag_at_speed(vehicle):
    hover = linear.operating_point(vehicle, depth=3.0, heading=1.0)
    np.testing.assert_allclose(
        hover.tau, [0, 0, vehicle.buoyancy - vehicle.weight, 0, 0, 0], atol=1e-9
    )
    np.testing.assert_allclose(vehicle.B @ hover.thrust, hover.tau, atol=1e-9)
    u0 = 0.2
    moving = linear.operating_point(vehicle, surge_speed=u0)
    drag = (vehicle.linear_damping[0] + vehicle.quadratic_damping[0] * u0) * u0
    assert moving.tau[0] == pytest.approx(drag, rel=1e-12)


@pytest.mark.parametrize("u0", [0.15, -0.25])
def test_surge_damping_at_forward_speed_includes_twice_the_quadratic_term(vehicle, u0):
    d_l, d_q = vehicle.linear_damping[0], vehicle.quadratic_damping[0]
    expected = d_l + 2.0 * d_q * abs(u0)
    sys = linear.linearize(vehicle, surge_speed=u0)
    # Both presets have a diagonal M, so the (u, u) entry of A is -X_u,eff / (m + X_udot).
    assert -vehicle.M[0, 0] * sys.A[6, 6] == pytest.approx(expected, rel=1e-12)
    assert channels.channel_params(vehicle, "x", surge_speed=u0).damping == pytest.approx(
        expected, rel=1e-12
    )
    assert -vehicle.M[0, 0] * linear.linearize(vehicle).A[6, 6] == pytest.approx(d_l, rel=1e-12)
    # At speed, pitch tilts the velocity: z_dot picks up -u0 theta (kinematics).
    assert sys.A[2, 4] == pytest.approx(-u0, rel=1e-12)


def test_trim_beyond_the_thruster_limits_is_an_error():
    leonard = load_vehicle("leonard")
    with pytest.raises(ValueError, match=r"surge_speed=1\.0.*limits"):
        linear.linearize(leonard, surge_speed=1.0)
    sys = linear.linearize(leonard, surge_speed=1.0, check_limits=False)
    assert np.all(np.isfinite(sys.A))


def test_per_dof_time_constants_are_participation_weighted():
    leonard = load_vehicle("leonard")
    np.testing.assert_allclose(linear.dof_time_constants(leonard), 0.1)
    # Leonard: T1, T2 make X and N together; T3 alone makes Y.
    thr = list(leonard.thrusters)
    tcs = [0.1, 0.3, 0.05, 0.2, 0.2, 0.2]
    thr = [dataclasses.replace(t, time_constant=tc) for t, tc in zip(thr, tcs, strict=True)]
    mixed = leonard.replace(thrusters=tuple(thr))
    t_dof = linear.dof_time_constants(mixed)
    assert t_dof[0] == pytest.approx(0.2)  # X: half T1, half T2
    assert t_dof[5] == pytest.approx(0.2)  # N: the same two thrusters
    assert t_dof[1] == pytest.approx(0.05)  # Y: T3 only
    assert t_dof[2] == pytest.approx(0.2)
    # No lag anywhere: the lagged model has no extra states.
    none = leonard.replace(thrusters=tuple(dataclasses.replace(t, time_constant=0.0) for t in thr))
    assert linear.linearize(none, thruster_lag=True).nstates == 12


def test_discretize_is_zoh_plus_one_sample_of_delay(vehicle):
    h = vehicle.control_period
    g = channels.channel_tf(vehicle, "z", thruster_lag=True)
    gd = linear.discretize(g, h)
    zoh = control.c2d(g, h, method="zoh")
    assert gd.dt == h
    w = np.array([0.1, 1.0, 5.0, 20.0])
    z = np.exp(1j * w * h)
    d_resp = np.array([complex(np.squeeze(gd(zi))) for zi in z])
    zoh_resp = np.array([complex(np.squeeze(zoh(zi))) for zi in z])
    np.testing.assert_allclose(d_resp, zoh_resp / z, rtol=1e-10)
    # Step responses: the delayed one is the ZOH one shifted by one sample.
    t = np.arange(40) * h
    y_d = control.step_response(gd, t).outputs
    y_z = control.step_response(zoh, t).outputs
    assert y_d[0] == 0.0 and y_d[1] == 0.0
    np.testing.assert_allclose(y_d[1:], y_z[:-1], rtol=1e-9, atol=1e-15)
    # The state-space path gives the same z / Z_cmd response and keeps the names.
    sysd = linear.discretize(linear.linearize(vehicle, thruster_lag=True), h)
    assert sysd.nstates == 18 + 6 and "Z_cmd_held" in sysd.state_labels
    sub = sysd[2, 2]
    np.testing.assert_allclose([complex(np.squeeze(sub(zi))) for zi in z], d_resp, rtol=1e-8)
    assert linear.discretize(g, h, delay=False).dt == h


@pytest.mark.parametrize("period", [0.0, -0.05, float("nan"), float("inf")])
def test_discretize_rejects_a_bad_period(period):
    g = channels.channel_tf(load_vehicle("leonard"), "z")
    with pytest.raises(ValueError, match="period"):
        linear.discretize(g, period)


def test_discretize_rejects_a_discrete_system():
    g = channels.channel_tf(load_vehicle("leonard"), "z")
    with pytest.raises(ValueError, match="continuous"):
        linear.discretize(control.c2d(g, 0.05), 0.05)


@pytest.mark.parametrize("dof", ["phi", "theta"])
def test_roll_and_pitch_channels_have_the_restoring_stiffness(dof):
    leonard = load_vehicle("leonard")
    p = channels.channel_params(leonard, dof)
    # r_g = 0, r_b = [0, 0, z_b]: stiffness -B z_b (z down, CB above: z_b < 0).
    assert p.stiffness == pytest.approx(-leonard.buoyancy * leonard.r_b[2], rel=1e-12)
    assert p.stiffness > 0.0


def test_unknown_dof_is_an_error():
    with pytest.raises(ValueError, match="DOF"):
        channels.channel_params(load_vehicle("leonard"), "depth")
