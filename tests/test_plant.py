"""The plant's environment: water current, payload on a rope, ideal sensor signals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from satsta.dynamics import body_acceleration
from satsta.kinematics import jacobian
from satsta.plant import Environment, Payload, ideal_sensors, payload_load, payload_wrench, rk4_step


def _neutral(v):
    return v.replace(buoyancy=v.weight, r_b=v.r_g - np.array([0.0, 0.0, 0.02]))


def test_an_unpowered_vehicle_drifts_with_the_current(leonard):
    """Damping acts on the relative velocity: the vehicle ends up moving with the water."""
    v = _neutral(leonard)
    env = Environment(current=np.array([0.2, -0.1, 0.0]))
    x = np.zeros(12 + len(v.thrusters))
    f0 = np.zeros(len(v.thrusters))
    for _ in range(3000):  # 60 s
        x = rk4_step(v, x, f0, np.zeros(6), 0.02, env)
    ground = jacobian(x[:6]) @ x[6:12]  # earth frame: the hull may have turned in the flow
    np.testing.assert_allclose(ground[:2], [0.2, -0.1], atol=2e-3)
    assert x[0] > 5.0 and x[1] < -2.5  # it moved over ground


def test_the_current_model_reduces_to_eq_1_without_current(leonard):
    rng = np.random.default_rng(4)
    eta = np.array([0.0, 0.0, 1.0, 0.1, -0.2, 0.7])
    nu = 0.3 * rng.standard_normal(6)
    tau = rng.standard_normal(6)
    still = body_acceleration(leonard, eta, nu, tau)
    tiny = body_acceleration(leonard, eta, nu, tau, current=np.array([1e-13, 0.0, 0.0]))
    np.testing.assert_allclose(tiny, still, rtol=1e-9, atol=1e-12)
    # and a real current changes the acceleration
    assert not np.allclose(body_acceleration(leonard, eta, nu, tau, current=np.array([0.5, 0, 0])),
                           still)


def test_the_rope_carries_the_payload_until_it_rests_on_the_floor():
    """Scenario 3: 335 g on a 60 cm rope; the floor such that it lands at 0.45 m depth."""
    p = Payload(mass=0.335, rope_length=0.6, floor_depth=1.05, transition=0.01)
    shallow = np.array([0, 0, 0.30, 0, 0, 0.0])
    deep = np.array([0, 0, 0.46, 0, 0, 0.0])
    assert payload_load(p, shallow) == 1.0
    assert payload_load(p, deep) == 0.0
    np.testing.assert_allclose(payload_wrench(p, shallow), [0, 0, 0.335 * 9.81, 0, 0, 0])
    np.testing.assert_array_equal(payload_wrench(p, deep), np.zeros(6))
    # continuous and monotone across the 1 cm band
    depths = np.linspace(0.43, 0.46, 301)
    loads = [payload_load(p, np.array([0, 0, z, 0, 0, 0])) for z in depths]
    assert np.all(np.diff(loads) <= 0.0) and max(np.abs(np.diff(loads))) < 0.02


def test_payload_off_centre_pulls_a_moment_and_buoyancy_offsets_weight():
    p = Payload(mass=1.0, volume=2e-4, attach=np.array([0.3, 0.0, 0.0]))
    w = payload_wrench(p, np.zeros(6))
    wet = (1.0 - 0.2) * 9.81
    np.testing.assert_allclose(w, [0, 0, wet, 0, -0.3 * wet, 0], rtol=1e-12)
    with pytest.raises(ValueError, match=r"payload\.mass"):
        Payload(mass=-1.0)
    with pytest.raises(ValueError, match=r"payload\.transition"):
        Payload(mass=1.0, transition=0.0)


def test_ideal_sensors_at_rest_and_turning(leonard):
    earth_field = np.array([2e-5, 0.0, 4e-5])
    level = ideal_sensors(leonard, np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(3), earth_field)
    np.testing.assert_allclose(level.specific_force, [0, 0, -leonard.gravity])
    psi = 0.7
    eta = np.array([0, 0, 2.0, 0, 0, psi])
    nu = np.array([0.5, 0, 0, 0, 0, 0.2])  # turning at 0.2 rad/s at 0.5 m/s
    s = ideal_sensors(leonard, eta, nu, np.zeros(6), np.array([0, 0, 0.1]), earth_field)
    # centripetal acceleration ω × v points to starboard: r u = 0.1 m/s²
    np.testing.assert_allclose(s.specific_force, [0, 0.1, -leonard.gravity], atol=1e-12)
    assert s.depth == pytest.approx(2.1)
    heading = math.atan2(-s.magnetic_field[1], s.magnetic_field[0])
    assert heading == pytest.approx(psi)
    np.testing.assert_array_equal(s.angular_rate, nu[3:])
