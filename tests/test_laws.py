"""One-sample properties of the four laws: the equations, the state updates, masks, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from satsta.dynamics import control_affine
from satsta.kinematics import jacobian, jacobian_inv
from satsta.laws import LAW_NAMES, Controller, GainError, make_controller, make_gains

H = 0.05
ALL = np.ones(6, bool)
DEPTH_YAW = np.array([0, 0, 1, 0, 0, 1], bool)


def _state(rng):
    eta = np.array([1.0, -2.0, 0.4, 0.1, -0.15, 2.5]) + 0.05 * rng.standard_normal(6)
    eta_dot = 0.2 * rng.standard_normal(6)
    ref = (
        eta + 0.1 * rng.standard_normal(6),
        0.2 * rng.standard_normal(6),
        0.1 * rng.standard_normal(6),
    )
    return eta, eta_dot, ref


@pytest.mark.parametrize("law", ["sat-sta", "sta", "asta"])
def test_sliding_dynamics_is_the_super_twisting_term(law, leonard, gains):
    """With exact model and no disturbance, eq. (10) gives σ̇ = u (docs/errata.md sign check)."""
    rng = np.random.default_rng(1)
    eta, eta_dot, (eta_d, eta_d_dot, eta_d_ddot) = _state(rng)
    c = Controller(law, gains[law], leonard, ALL, H)
    c.state.integral = 0.3 * rng.standard_normal(6)
    lam = c.state.integral.copy()
    tau = c.sample(eta, eta_dot, eta_d, eta_d_dot, eta_d_ddot)
    nu = jacobian_inv(eta) @ eta_dot
    f, g = control_affine(leonard, eta, nu)
    eta_ddot = f + g @ tau  # eq. (7) with d = 0
    gam = gains[law].gamma
    e = eta_d - eta
    e_dot = eta_d_dot - eta_dot
    sigma_dot = (eta_d_ddot - eta_ddot) + gam * e_dot
    sigma = e_dot + gam * e
    k1 = gains[law].k1_init if law == "asta" else gains[law].k1
    root = np.sqrt(np.abs(sigma))
    if law == "sat-sta":
        root = np.minimum(root, gains[law].delta)
    u = -k1 * root * np.sign(sigma) + lam
    np.testing.assert_allclose(sigma_dot, u, atol=1e-9)


def test_sat_sta_integral_follows_the_leaky_integrator_exactly(leonard, gains):
    """Λ of eq. (12) with σ held > 0: Λ(t) = −(k2/k3)(1 − e^{−k3 t})."""
    c = Controller("sat-sta", gains["sat-sta"], leonard, ALL, H)
    eta = np.zeros(6)
    for _ in range(40):
        c.sample(eta, np.zeros(6), eta + 0.2, np.zeros(6), np.zeros(6))
    g = gains["sat-sta"]
    t = 40 * H
    np.testing.assert_allclose(
        c.state.integral, -(g.k2 / g.k3) * (1 - np.exp(-g.k3 * t)), rtol=1e-12
    )
    # and the leakage bounds it by K2/K3, where the STA's (39) keeps growing
    sta = Controller("sta", gains["sta"], leonard, ALL, H)
    for _ in range(400):
        sta.sample(eta, np.zeros(6), eta + 0.2, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(sta.state.integral, -400 * H * g.k2, rtol=1e-12)
    assert np.all(np.abs(sta.state.integral) > g.k2 / g.k3)


def test_sat_sta_control_term_is_bounded_by_k1_delta(leonard, gains):
    """|u_sat − Λ| ≤ k1 δ for any σ, eqs. (13)-(14); the STA's term grows as √|σ|."""
    g = gains["sat-sta"]
    eta = np.zeros(6)
    f, gmat = control_affine(leonard, eta, np.zeros(6))
    for scale in (0.01, 1.0, 100.0):
        eta_d = np.array([scale, scale, scale, 0.0, 0.0, 0.0])
        u = {}
        for law in ("sat-sta", "sta"):
            c = Controller(law, gains[law], leonard, ALL, H)
            tau = c.sample(eta, np.zeros(6), eta_d, np.zeros(6), np.zeros(6))
            # η̈ = η̈d + Γė − u with η̈d = ė = 0 and Λ = 0, so u = −η̈
            u[law] = -(f + gmat @ tau)
        assert np.all(np.abs(u["sat-sta"][:3]) <= g.k1[:3] * g.delta[:3] + 1e-9)
        if scale == 100.0:
            assert np.all(np.abs(u["sta"][:3]) > 2 * g.k1[:3] * g.delta[:3])


def test_uncontrolled_dofs_get_no_earth_frame_wrench(leonard, gains):
    rng = np.random.default_rng(2)
    eta, eta_dot, ref = _state(rng)
    for law in LAW_NAMES:
        c = Controller(law, gains[law], leonard, DEPTH_YAW, H)
        tau = c.sample(eta, eta_dot, *ref)
        tau_eta = jacobian_inv(eta).T @ tau
        np.testing.assert_allclose(tau_eta[~DEPTH_YAW], 0.0, atol=1e-9)
        assert np.all(np.abs(tau_eta[DEPTH_YAW]) > 1e-6)
        assert np.all(c.state.integral[~DEPTH_YAW] == 0.0)


def test_yaw_error_is_wrapped(leonard, gains):
    """ψd just below π and ψ just above −π are 0.02 rad apart, not 2π."""
    eta = np.array([0, 0, 0, 0, 0, -math.pi + 0.01])
    eta_d = np.array([0, 0, 0, 0, 0, math.pi - 0.01])
    c = Controller("sat-sta", gains["sat-sta"], leonard, DEPTH_YAW, H)
    c.sample(eta, np.zeros(6), eta_d, np.zeros(6), np.zeros(6))
    assert c.sigma[5] == pytest.approx(gains["sat-sta"].gamma[5] * -0.02, rel=1e-9)


def test_pid_is_eq_42_with_the_errata(leonard, gains):
    """At η = 0 (J = I): τ = M̂ η̈d + (Ĉ + D̂) η̇d + Kp e + Ki ∫e + Kd ė, with ∫e by Euler."""
    g = gains["pid"]
    c = Controller("pid", g, leonard, ALL, H)
    e = np.array([0.1, -0.2, 0.3, 0.01, -0.02, 0.05])
    eta_d_dot = np.zeros(6)
    eta_d_ddot = np.array([0.0, 0.0, 0.02, 0.0, 0.0, 0.01])
    c.sample(np.zeros(6), np.zeros(6), e, eta_d_dot, eta_d_ddot)
    tau = c.sample(np.zeros(6), np.zeros(6), e, eta_d_dot, eta_d_ddot)
    expected = leonard.M @ eta_d_ddot + g.kp * e + g.ki * (H * e)
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)
    # feedback signs: e = ηd − η > 0 pushes towards ηd
    assert np.all(np.sign(tau - leonard.M @ eta_d_ddot) == np.sign(e))


def test_adaptive_gain_moves_at_its_rate(leonard, gains):
    g = gains["asta"]
    c = Controller("asta", g, leonard, ALL, H)
    big = np.zeros(6)
    big[:3] = 1.0  # |σ| ≫ μ on x, y, z: k1 grows at ω √(ζ/2)
    k_start = c.state.k1.copy()
    c.sample(np.zeros(6), np.zeros(6), big, np.zeros(6), np.zeros(6))
    rate = g.omega * np.sqrt(g.zeta / 2)
    np.testing.assert_allclose(c.state.k1[:3], k_start[:3] + H * rate[:3], rtol=1e-12)
    # σ = 0 < μ on the angles: k1 shrinks
    np.testing.assert_allclose(c.state.k1[3:], k_start[3:] - H * rate[3:], rtol=1e-12)
    # below k1_min it is pushed back up at η̄
    c.state.k1 = np.where(ALL, 0.5 * g.k1_min, 0.0)
    c.sample(np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(c.state.k1, 0.5 * g.k1_min + H * g.eta_bar, rtol=1e-12)


def test_reset_restores_the_initial_state(leonard, gains):
    c = Controller("asta", gains["asta"], leonard, ALL, H)
    c.sample(np.zeros(6), np.zeros(6), np.ones(6) * 0.1, np.zeros(6), np.zeros(6))
    c.reset()
    np.testing.assert_array_equal(c.state.integral, 0.0)
    np.testing.assert_array_equal(c.state.k1, gains["asta"].k1_init)


@pytest.mark.parametrize(
    ("law", "values", "match"),
    [
        (
            "sat-sta",
            {"gamma": 1, "k1": -1, "k2": 1, "k3": 1, "delta": 1},
            r"sat-sta\.k1: must be positive",
        ),
        ("sat-sta", {"gamma": 1, "k1": 1, "k2": 1, "k3": 0, "delta": 1}, r"sat-sta\.k3"),
        ("sta", {"gamma": 0, "k1": 1, "k2": 1}, r"sta\.gamma"),
        ("pid", {"kp": 1, "ki": -1, "kd": 1}, r"pid\.ki: must be non-negative"),
        ("sta", {"gamma": 1, "k1": float("nan"), "k2": 1}, r"sta\.k1: must be finite"),
    ],
)
def test_bad_gains_name_the_gain(leonard, law, values, match):
    with pytest.raises(GainError, match=match):
        make_controller(law, values, leonard, ALL, H)


def test_gain_mapping_errors(leonard):
    with pytest.raises(GainError, match="unknown law 'lqr'"):
        make_gains("lqr", {})
    with pytest.raises(GainError, match=r"unknown gain\(s\) \['k4'\]"):
        make_gains("sta", {"gamma": 1, "k1": 1, "k2": 1, "k4": 1})
    with pytest.raises(GainError, match=r"missing gain\(s\) \['k2'\]"):
        make_gains("sta", {"gamma": 1, "k1": 1})
    with pytest.raises(GainError, match="period"):
        make_controller("sta", {"gamma": 1, "k1": 1, "k2": 1}, leonard, ALL, 0.0)
    # gains on an uncontrolled DOF may be zero
    c = make_controller(
        "sta",
        {"gamma": [1, 1, 1, 1, 1, 1], "k1": [0, 0, 1, 0, 0, 1], "k2": 1},
        leonard,
        DEPTH_YAW,
        H,
    )
    assert c.gains.k1.shape == (6,)


def test_jacobian_transpose_maps_earth_wrench_to_body(leonard, gains):
    """τ = Jᵀ τη (errata of eq. (7)): the body wrench does the same work as τη on η̇."""
    rng = np.random.default_rng(3)
    eta, eta_dot, ref = _state(rng)
    c = Controller("sta", gains["sta"], leonard, ALL, H)
    tau = c.sample(eta, eta_dot, *ref)
    nu = jacobian_inv(eta) @ eta_dot
    tau_eta = jacobian_inv(eta).T @ tau
    assert tau @ nu == pytest.approx(tau_eta @ (jacobian(eta) @ nu), rel=1e-10)


def test_gains_on_uncontrolled_dofs_are_not_used(leonard, gains):
    """Zero δ, k3 and ζ off the mask are accepted (not checked) and change nothing."""
    import warnings

    sat_g = gains["sat-sta"]
    odd = type(sat_g)(gamma=sat_g.gamma, k1=sat_g.k1, k2=sat_g.k2,
                      k3=np.where(DEPTH_YAW, sat_g.k3, 0.0),
                      delta=np.where(DEPTH_YAW, sat_g.delta, 0.0))
    rng = np.random.default_rng(5)
    eta, eta_dot, ref = _state(rng)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a = Controller("sat-sta", sat_g, leonard, DEPTH_YAW, H).sample(eta, eta_dot, *ref)
        b = Controller("sat-sta", odd, leonard, DEPTH_YAW, H).sample(eta, eta_dot, *ref)
    np.testing.assert_array_equal(a, b)
