"""Tests for estimation.config and estimation.sensors: configuration, noise statistics, seeding,
and the ideal signals the sensors read (satsta.plant.ideal_sensors)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from estimation.config import (
    ACCEL_NOISE_DENSITY,
    GYRO_NOISE_DENSITY,
    DepthConfig,
    EkfConfig,
    ImuConfig,
    MagnetometerConfig,
    SensorConfig,
)
from estimation.openloop import prescribed_motion
from estimation.sensors import DepthSensor, Imu, Magnetometer, SensorSuite, channel_seed
from satsta.config import ConfigError, Table
from satsta.conventions import wrap_angle
from satsta.kinematics import euler_rate_matrix, rotation
from satsta.plant import SensorSignals, ideal_sensors
from satsta.trajectory import nominal_depth_yaw

G = 9.81
LEVEL_AT_REST = np.array([0.0, 0.0, -G])


def _series_inputs(n: int, rate: float = 100.0) -> dict[str, np.ndarray]:
    """A smooth, non-trivial set of ideal signals at the IMU times k / rate."""
    t = np.arange(n) / rate
    return {
        "t": t,
        "depth": 0.3 + 0.1 * np.sin(0.5 * t),
        "specific_force": np.stack(
            [0.1 * np.sin(t), 0.05 * np.cos(t), -G + 0.02 * np.sin(2 * t)], axis=1
        ),
        "angular_rate": np.stack([0.01 * np.cos(t), -0.02 * np.sin(t), 0.1 * np.ones(n)], axis=1),
        "heading": 0.1 * t,
    }


def _signals(inputs: dict[str, np.ndarray], i: int) -> SensorSignals:
    return SensorSignals(inputs["depth"][i], inputs["specific_force"][i],
                         inputs["angular_rate"][i], np.zeros(3), inputs["heading"][i])


def _imu_block(imu: Imu, f: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, ...]:
    """Consecutive samples: accel, gyro (n×3) and the true gyro bias of each."""
    accel, gyro, bias = [], [], []
    for fi, wi in zip(f, w, strict=True):
        s = imu.measure(fi, wi)
        accel.append(s.accel)
        gyro.append(s.gyro)
        bias.append(imu.last_gyro_bias)
    return np.array(accel), np.array(gyro), np.array(bias)


# ----------------------------------------------------------------- configuration


def test_defaults_are_the_datasheet_figures() -> None:
    c = SensorConfig()
    assert c.imu.rate == 100.0 and c.depth.rate == 20.0 and c.magnetometer.rate == 20.0
    assert c.imu.gyro_noise_density == pytest.approx(math.radians(0.005))
    assert c.imu.accel_noise_density == pytest.approx(400e-6 * 9.80665)
    assert c.depth.noise == 0.01
    assert math.radians(1.0) <= c.magnetometer.heading_noise <= math.radians(2.0)
    # σ = ND·√f_s, the documented bandwidth assumption.
    assert c.imu.gyro_sigma == pytest.approx(GYRO_NOISE_DENSITY * 10.0)
    assert c.imu.accel_sigma == pytest.approx(ACCEL_NOISE_DENSITY * 10.0)


def test_from_mapping_reads_every_table() -> None:
    c = SensorConfig.from_mapping(
        {
            "imu": {"rate": 200, "gyro_bias": [0.01, 0.0, -0.02], "accel_resolution": 6e-4},
            "depth": {"rate": 10.0, "noise": 0.005, "offset": -0.02},
            "magnetometer": {"hard_iron": [0.1, -0.05], "heading_offset": -0.01},
        }
    )
    assert c.imu.rate == 200.0 and c.imu.gyro_bias == (0.01, 0.0, -0.02)
    assert c.imu.accel_resolution == 6e-4
    assert (c.depth.rate, c.depth.noise, c.depth.offset) == (10.0, 0.005, -0.02)
    assert c.magnetometer.hard_iron == (0.1, -0.05)
    assert SensorConfig.from_mapping(None) == SensorConfig()


@pytest.mark.parametrize(
    ("mapping", "key"),
    [
        ({"imu": {"gyro_nois": 1.0}}, "sensors.imu.gyro_nois"),
        ({"gps": {}}, "sensors.gps"),
        ({"depth": {"where": "x"}}, "sensors.depth.where"),
        ({"depth": {"noise": -0.01}}, "sensors.depth.noise"),
        ({"imu": {"gyro_noise_density": -1e-5}}, "sensors.imu.gyro_noise_density"),
        ({"imu": {"accel_bias_random_walk": -1.0}}, "sensors.imu.accel_bias_random_walk"),
        ({"magnetometer": {"heading_noise": -0.1}}, "sensors.magnetometer.heading_noise"),
        ({"imu": {"rate": 0}}, "sensors.imu.rate"),
        ({"depth": {"rate": -20.0}}, "sensors.depth.rate"),
        ({"depth": {"rate": 200.0}}, "sensors.depth.rate"),
        ({"magnetometer": {"rate": 101.0}}, "sensors.magnetometer.rate"),
        ({"imu": {"rate": 10.0}}, "sensors.depth.rate"),  # default 20 Hz depth > 10 Hz IMU
        ({"imu": {"rate": True}}, "sensors.imu.rate"),
        ({"imu": {"rate": "100"}}, "sensors.imu.rate"),
        ({"imu": {"gyro_bias": [0.0, 0.0]}}, "sensors.imu.gyro_bias"),
        ({"imu": {"accel_bias": 0.1}}, "sensors.imu.accel_bias"),
        ({"depth": {"resolution": float("nan")}}, "sensors.depth.resolution"),
        ({"magnetometer": {"hard_iron": [1.0, 0.0]}}, "sensors.magnetometer.hard_iron"),
        ({"depth": 3}, "sensors.depth"),
    ],
)
def test_invalid_figures_raise_naming_the_key(mapping: dict, key: str) -> None:
    with pytest.raises(ConfigError, match=f"^sensors: .*key '{re.escape(key)}'"):
        SensorConfig.from_mapping(mapping)


def test_a_scenario_table_names_its_file_and_bool_is_not_a_number() -> None:
    table = Table({"sensors": {"imu": {"rate": True}}}, "my.toml").table("sensors")
    with pytest.raises(ConfigError, match=r"^my\.toml: key 'sensors\.imu\.rate': expected a "
                                          r"number, got True$"):
        SensorConfig.from_table(table)


def test_direct_construction_is_validated_too() -> None:
    with pytest.raises(ConfigError, match=r"^DepthConfig: key 'sensors\.depth\.noise'"):
        DepthConfig(noise=-1.0)
    with pytest.raises(ConfigError, match=r"^ImuConfig: key 'sensors\.imu\.rate'"):
        ImuConfig(rate=0.0)
    with pytest.raises(ConfigError, match=r"key 'sensors\.magnetometer\.rate'"):
        SensorConfig(magnetometer=MagnetometerConfig(rate=150.0))
    with pytest.raises(ConfigError, match=r"key 'sensors\.magnetometer\.hard_iron'"):
        MagnetometerConfig(hard_iron=(0.8, 0.8))


def test_filter_config_validation_names_the_key() -> None:
    with pytest.raises(ConfigError, match=r"unknown key 'estimator_tuning\.depth_nois'"):
        EkfConfig.from_sensors(SensorConfig(), tuning={"depth_nois": 0.01})
    with pytest.raises(ConfigError, match=r"key 'estimator_tuning\.depth_noise': expected a "
                                          r"positive number, got 0"):
        EkfConfig.from_sensors(SensorConfig(), tuning={"depth_noise": 0})
    with pytest.raises(ConfigError, match=r"key 'estimator_tuning\.depth_noise'"):
        EkfConfig.from_sensors(SensorConfig.from_mapping({"depth": {"noise": 0.0}}))
    with pytest.raises(ConfigError, match=r"^EkfConfig: key 'estimator_tuning\.tilt_rate'"):
        EkfConfig(tilt_rate=200.0)
    with pytest.raises(ConfigError, match=r"^EkfConfig: key 'estimator_tuning\.filter_rate'"):
        EkfConfig(filter_rate=200.0)
    with pytest.raises(ConfigError, match=r"key 'estimator_tuning\.filter_rate': expected a "
                                          r"positive number, got 0"):
        EkfConfig.from_sensors(SensorConfig(), tuning={"filter_rate": 0})
    # Rounded to an integer divisor of the IMU rate; from_sensors caps it at the IMU's.
    assert EkfConfig(filter_rate=30.0).filter_decimation == 3
    assert EkfConfig.from_sensors(SensorConfig.from_mapping(
        {"imu": {"rate": 10.0}, "depth": {"rate": 5.0}, "magnetometer": {"rate": 5.0}})
    ).filter_decimation == 1
    with pytest.raises(ConfigError, match=r"key 'estimator_tuning\.reset_after': expected a "
                                          r"whole number"):
        EkfConfig(reset_after=2.5)
    with pytest.raises(ConfigError, match=r"key 'estimator_tuning\.gate_probability'"):
        EkfConfig.from_sensors(SensorConfig(), tuning={"gate_probability": 1.5})
    cfg = EkfConfig.from_sensors(SensorConfig.from_mapping({"depth": {"noise": 0.02}}),
                                 tuning={"reset_after": 5})
    assert cfg.depth_noise == 0.02 and cfg.imu_rate == 100.0 and cfg.reset_after == 5


# ------------------------------------------------------------------------ seeding


def _suite_series(config: SensorConfig, seed: int, n: int = 2000):
    return SensorSuite(config, seed).sample_series(**_series_inputs(n, config.imu.rate))


def test_same_seed_gives_bit_identical_measurements() -> None:
    c = SensorConfig()
    a, b = _suite_series(c, 7), _suite_series(c, 7)
    for x, y in ((a.imu.accel, b.imu.accel), (a.imu.gyro, b.imu.gyro), (a.depth, b.depth)):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.mag, b.mag)
    other = _suite_series(c, 8)
    assert not np.array_equal(a.imu.gyro, other.imu.gyro)


def test_step_wise_and_block_sampling_are_bit_identical() -> None:
    c = SensorConfig.from_mapping({"depth": {"rate": 8.0}, "magnetometer": {"rate": 12.5}})
    inputs = _series_inputs(600)
    block = SensorSuite(c, 3).sample_series(**inputs)
    suite = SensorSuite(c, 3)
    for i, t in enumerate(inputs["t"]):
        m = suite.sample(t, _signals(inputs, i))
        ref = block.at(i)
        np.testing.assert_array_equal(m.imu.accel, ref.imu.accel)
        np.testing.assert_array_equal(m.imu.gyro, ref.imu.gyro)
        assert m.depth == ref.depth and m.mag == ref.mag
    # 600 IMU samples at 100 Hz: depth at 8 Hz gives 48 samples, heading at 12.5 Hz 75.
    assert np.count_nonzero(~np.isnan(block.depth)) == 48
    assert np.count_nonzero(~np.isnan(block.mag)) == 75


def test_changing_the_depth_rate_leaves_the_other_streams_unchanged() -> None:
    a = _suite_series(SensorConfig(), 11)
    b = _suite_series(SensorConfig.from_mapping({"depth": {"rate": 5.0, "noise": 0.02}}), 11)
    np.testing.assert_array_equal(a.imu.accel, b.imu.accel)
    np.testing.assert_array_equal(a.imu.gyro, b.imu.gyro)
    np.testing.assert_array_equal(a.mag, b.mag)
    assert np.count_nonzero(~np.isnan(a.depth)) != np.count_nonzero(~np.isnan(b.depth))


def test_changing_an_accelerometer_figure_leaves_the_gyro_unchanged() -> None:
    a = _suite_series(SensorConfig(), 5)
    b = _suite_series(SensorConfig.from_mapping({"imu": {"accel_noise_density": 1e-2}}), 5)
    np.testing.assert_array_equal(a.imu.gyro, b.imu.gyro)
    assert not np.array_equal(a.imu.accel, b.imu.accel)


def test_channel_seeds_depend_on_the_name_only() -> None:
    root = np.random.SeedSequence(42)
    a = channel_seed(42, "depth").generate_state(4)
    b = channel_seed(root, "depth").generate_state(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, channel_seed(42, "magnetometer").generate_state(4))


# ------------------------------------------------------------------ statistics


def test_noise_std_matches_the_configured_figures() -> None:
    n = 20000
    c = ImuConfig(gyro_bias_random_walk=0.0, accel_bias_random_walk=0.0, gyro_bias=(0.1, 0, 0))
    ideal_f = np.tile(LEVEL_AT_REST, (n, 1))
    ideal_w = np.zeros((n, 3))
    accel, gyro, gyro_bias = _imu_block(Imu(c, 1), ideal_f, ideal_w)
    # Std-error of a sample σ is σ/√(2n) = 0.5 %; 3 % is six of them.
    np.testing.assert_allclose((accel - ideal_f).std(axis=0), c.accel_sigma, rtol=0.03)
    np.testing.assert_allclose((gyro - ideal_w - gyro_bias).std(axis=0), c.gyro_sigma, rtol=0.03)
    np.testing.assert_allclose(gyro.mean(axis=0), [0.1, 0.0, 0.0], atol=5 * c.gyro_sigma / 141)
    sensor = DepthSensor(DepthConfig(noise=0.015, offset=0.05), 2)
    depth = np.array([sensor.measure(1.0) for _ in range(n)])
    assert (depth - 1.05).std() == pytest.approx(0.015, rel=0.03)
    assert depth.mean() == pytest.approx(1.05, abs=5 * 0.015 / math.sqrt(n))
    mag = Magnetometer(MagnetometerConfig(heading_noise=math.radians(2.0)), 3)
    heading = np.array([mag.measure(0.5) for _ in range(n)])
    assert (heading - 0.5).std() == pytest.approx(math.radians(2.0), rel=0.03)


def test_bias_random_walk_variance_grows_linearly() -> None:
    walk, rate, runs, n = 2e-3, 100.0, 400, 1000
    c = ImuConfig(rate=rate, gyro_bias_random_walk=walk, gyro_bias=(0.05, 0.0, 0.0))
    paths = np.stack([_imu_block(Imu(c, k), np.zeros((n, 3)), np.zeros((n, 3)))[2]
                      for k in range(runs)])
    assert np.all(paths[:, 0] == np.array([0.05, 0.0, 0.0]))  # the first sample has the constant
    for k in (50, 200, 999):
        var = (paths[:, k] - paths[:, 0]).var(axis=0)
        expected = walk**2 * k / rate
        # 400 realisations: the variance estimate's relative std is √(2/400) ≈ 7 %.
        np.testing.assert_allclose(var, expected, rtol=0.25)


def test_quantisation_puts_readings_on_the_lsb_grid() -> None:
    sensor = DepthSensor(DepthConfig(resolution=2.4e-4), 1)
    depth = np.array([sensor.measure(z) for z in np.linspace(0, 1, 500)])
    np.testing.assert_allclose(depth / 2.4e-4, np.round(depth / 2.4e-4), atol=1e-6)
    assert len(np.unique(depth)) > 100  # on the grid, not stuck
    c = ImuConfig(gyro_resolution=1.3323e-4, accel_resolution=5.9855e-4)
    accel, gyro, _ = _imu_block(Imu(c, 1), np.tile(LEVEL_AT_REST, (200, 1)), np.zeros((200, 3)))
    np.testing.assert_allclose(gyro / 1.3323e-4, np.round(gyro / 1.3323e-4), atol=1e-6)
    np.testing.assert_allclose(accel / 5.9855e-4, np.round(accel / 5.9855e-4), atol=1e-6)


def test_hard_iron_gives_the_one_cycle_heading_error() -> None:
    c = MagnetometerConfig(heading_noise=0.0, hard_iron=(0.0, 0.1))
    psi = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2])
    mag = Magnetometer(c, 1)
    err = np.array([mag.measure(p) for p in psi]) - psi
    err = (err + math.pi) % (2 * math.pi) - math.pi
    # h_y shifts the heading by −atan(h_y) at ψ = 0, +atan(h_y) at ψ = π, and not at ±π/2.
    np.testing.assert_allclose(err, [-math.atan(0.1), 0.0, math.atan(0.1), 0.0], atol=1e-12)
    offset = Magnetometer(MagnetometerConfig(heading_noise=0.0, heading_offset=0.02), 1)
    assert offset.measure(3.0) == pytest.approx(3.02)
    assert offset.measure(3.13) == pytest.approx(3.15 - 2 * math.pi)  # wrapped to (−π, π]


# ------------------------------------------------------------------ ideal signals


def test_specific_force_at_rest_is_the_reaction_to_gravity(leonard) -> None:
    zero = np.zeros(6)
    s = ideal_sensors(leonard, [0, 0, 1.0, 0, 0, 0.7], zero, zero)
    np.testing.assert_allclose(s.specific_force, [0.0, 0.0, -leonard.gravity], atol=1e-15)
    assert s.depth == 1.0 and s.heading == 0.7
    # Rolled to starboard (φ > 0): the body's "up" leans to port, −y.
    phi = 0.3
    s = ideal_sensors(leonard, [0, 0, 0, phi, 0, 0], zero, zero)
    g = leonard.gravity
    np.testing.assert_allclose(
        s.specific_force, [0.0, -g * math.sin(phi), -g * math.cos(phi)], atol=1e-14
    )
    # Nose up (θ > 0): the reading leans forward, +x.
    s = ideal_sensors(leonard, [0, 0, 0, 0, 0.2, 0], zero, zero)
    assert s.specific_force[0] == pytest.approx(g * math.sin(0.2))


def test_specific_force_in_a_known_acceleration(leonard) -> None:
    g = leonard.gravity
    eta = np.zeros(6)
    # Sinking with 2 m/s² (z down): the vehicle feels lighter.
    s = ideal_sensors(leonard, eta, np.zeros(6), [0, 0, 2.0, 0, 0, 0])
    np.testing.assert_allclose(s.specific_force, [0, 0, 2.0 - g])
    # Free fall reads zero.
    s = ideal_sensors(leonard, eta, np.zeros(6), [0, 0, g, 0, 0, 0])
    np.testing.assert_allclose(s.specific_force, 0.0, atol=1e-15)
    # Surging forward at 1 m/s² pushes the proof mass back: reads +1 along x.
    s = ideal_sensors(leonard, eta, np.zeros(6), [1.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(s.specific_force, [1.0, 0, -g])
    # Turning to starboard (r > 0) at 1 m/s surge: centripetal acceleration u r to starboard.
    nu = np.array([1.0, 0, 0, 0, 0, 0.5])
    s = ideal_sensors(leonard, eta, nu, np.zeros(6))
    np.testing.assert_allclose(s.specific_force, [0, 0.5, -g])
    np.testing.assert_array_equal(s.angular_rate, nu[3:])


def test_ideal_sensors_defaults_are_the_plant_fmus(leonard) -> None:
    """No lever arm and the FMU's default earth field [2e-5, 0, 4e-5] T when not given."""
    eta = np.array([0.0, 0.0, 1.5, 0.1, -0.2, 0.4])
    s = ideal_sensors(leonard, eta, np.zeros(6), np.zeros(6))
    assert s.depth == 1.5
    np.testing.assert_allclose(np.linalg.norm(s.magnetic_field), math.hypot(2e-5, 4e-5))
    explicit = ideal_sensors(leonard, eta, np.zeros(6), np.zeros(6), np.zeros(3),
                             np.array([2e-5, 0.0, 4e-5]))
    np.testing.assert_array_equal(s.magnetic_field, explicit.magnetic_field)


def test_prescribed_motion_is_self_consistent(leonard) -> None:
    """The open-loop truth (estimation.openloop): its finite differences match its closed-form
    rates and accelerations, and its specific force is ideal_sensors' on (η, ν, ν̇)."""
    t = np.arange(2001) / 100.0
    m = prescribed_motion(t, nominal_depth_yaw(), roll=(math.radians(3.0), 0.2, 0.0),
                          pitch=(math.radians(2.0), 0.13, 1.0), gravity=9.81)
    h = 0.01
    for i in (150, 700, 1234):  # inside the depth and yaw moves
        # Ṙ = R S(ω), the definition of the body rate.
        r_dot = (rotation(*m.eta[i + 1, 3:]) - rotation(*m.eta[i - 1, 3:])) / (2 * h)
        w = m.angular_rate[i]
        s_w = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        np.testing.assert_allclose(r_dot, rotation(*m.eta[i, 3:]) @ s_w, atol=2e-6)
        np.testing.assert_allclose(
            euler_rate_matrix(*m.eta[i, 3:5]) @ w, m.eta_dot[i, 3:], atol=1e-12
        )
        # ω̇ and the earth acceleration by central differences.
        np.testing.assert_allclose(
            (m.nu[i + 1, 3:] - m.nu[i - 1, 3:]) / (2 * h), m.nu_dot[i, 3:], atol=1e-5
        )
        np.testing.assert_allclose(
            (m.eta_dot[i + 1, :3] - m.eta_dot[i - 1, :3]) / (2 * h), m.eta_ddot[i, :3], atol=1e-6
        )
        # The vectorised specific force is what ideal_sensors computes from (η, ν, ν̇).
        s = ideal_sensors(leonard, m.eta[i], m.nu[i], m.nu_dot[i])
        np.testing.assert_allclose(s.specific_force, m.specific_force[i], atol=1e-12)
        np.testing.assert_allclose(s.angular_rate, m.angular_rate[i], atol=1e-15)
        r = rotation(*m.eta[i, 3:])
        np.testing.assert_allclose(
            r @ m.specific_force[i] + [0, 0, 9.81], m.eta_ddot[i, :3], atol=1e-12
        )


# ------------------------------------------------------------- drawn in chunks


def _stream(seed: int, name: str) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(channel_seed(seed, name)))


def test_noise_is_each_channels_own_stream_in_order_across_chunks() -> None:
    """Samples taken one by one and in blocks, mixed, across many draw-ahead chunks,
    carry exactly the channel's stream: the k-th sample's noise is its k-th draw."""
    c = SensorConfig.from_mapping({
        "imu": {"gyro_bias_random_walk": 0.0, "accel_bias_random_walk": 0.0},
        "depth": {"rate": 100.0}, "magnetometer": {"rate": 100.0},
    })
    n, seed = 1500, 21
    inputs = _series_inputs(n)
    suite = SensorSuite(c, seed)
    accel, gyro, depth, mag = [], [], [], []
    i = 0
    for block in (1, 7, 300, 1, 1, 450, 3, 737):  # sums to n
        if block == 1:
            t = inputs["t"][i]
            m = suite.sample(t, _signals(inputs, i))
            accel.append(m.imu.accel[None])
            gyro.append(m.imu.gyro[None])
            depth.append([m.depth])
            mag.append([m.mag])
        else:
            s = suite.sample_series(**{k: v[i:i + block] for k, v in inputs.items()})
            accel.append(s.imu.accel)
            gyro.append(s.imu.gyro)
            depth.append(s.depth)
            mag.append(s.mag)
        i += block
    assert i == n
    w_a = _stream(seed, "imu.accel").standard_normal((n, 6))
    w_g = _stream(seed, "imu.gyro").standard_normal((n, 6))
    np.testing.assert_array_equal(
        np.concatenate(accel), inputs["specific_force"] + c.imu.accel_sigma * w_a[:, :3])
    np.testing.assert_array_equal(
        np.concatenate(gyro), inputs["angular_rate"] + c.imu.gyro_sigma * w_g[:, :3])
    np.testing.assert_array_equal(
        np.concatenate(depth),
        inputs["depth"] + c.depth.noise * _stream(seed, "depth").standard_normal(n))
    ideal = np.array([math.atan2(math.sin(p), math.cos(p)) for p in inputs["heading"]])
    raw = ideal + c.magnetometer.heading_noise * _stream(seed, "magnetometer").standard_normal(n)
    np.testing.assert_array_equal(np.concatenate(mag), wrap_angle(raw))
