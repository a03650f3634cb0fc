"""Tests for estimation.ekf: consistency, accuracy, bias observability, gating, dropouts, resets.

Truth is a prescribed smooth motion (estimation.openloop.prescribed_motion): depth
and yaw minimum-jerk moves plus small roll and pitch oscillations, with the ideal
sensor signals derived from it analytically. All seeds are fixed, so each test is
deterministic; the statistical bounds are chosen so that a correct filter passes
them by a margin and a mis-modelled one (wrong Q, R, sign or Jacobian) does not.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter
from scipy.stats import chi2

from estimation import EkfConfig, ImuConfig, ImuSample, NavigationEKF, SensorConfig
from estimation.model import DIM_X, ESTIMATED, STATE_NAMES, state_error
from estimation.openloop import (
    Motion,
    measure,
    nees,
    prescribed_motion,
    run_filter,
    true_states,
)
from satsta.conventions import wrap_angle
from satsta.trajectory import Segment, Trajectory, nominal_depth_yaw

RATE = 100.0
ROLL = (math.radians(3.0), 0.2, 0.0)  # amplitude, Hz, phase
PITCH = (math.radians(2.0), 0.13, 1.0)

# Biases of the accuracy run: a few tens of mg and about half a degree per second,
# well above what the filter resolves, so "within 10 %" means something.
ACCEL_BIAS = (0.2, -0.15, 0.3)
GYRO_BIAS = (0.01, -0.008, 0.015)


def _times(t_final: float) -> np.ndarray:
    return np.arange(round(t_final * RATE) + 1) / RATE


def _motion(traj: Trajectory, t_final: float) -> Motion:
    return prescribed_motion(_times(t_final), traj, roll=ROLL, pitch=PITCH)


def _mc_trajectory() -> Trajectory:
    """30 s: a 0.3 m dive and a 60° turn overlapping, then a 0.2 m rise."""
    return Trajectory(
        [0.0, 0.0, 0.1, 0.0, 0.0, 0.0],
        [
            Segment("z", 2.0, 8.0, 0.4),
            Segment("psi", 4.0, 8.0, math.radians(60.0)),
            Segment("z", 18.0, 6.0, 0.2),
        ],
        t_final=30.0,
    )


# ------------------------------------------------------------------ Monte Carlo

MC_RUNS = 20
MC_ACCEL_PRIOR = 0.1  # m/s²: the regime where the filter is linear enough (see ekf docs)
MC_GYRO_PRIOR = 0.02  # rad/s


@pytest.fixture(scope="module")
def monte_carlo() -> dict[str, np.ndarray]:
    """20 open-loop runs; true biases drawn from the filter's own prior."""
    motion = _motion(_mc_trajectory(), 30.0)
    draw = np.random.default_rng(2024)
    nees_runs, nis = [], {"depth": [], "heading": [], "tilt": []}
    marginal = []
    for k in range(MC_RUNS):
        imu = ImuConfig(
            accel_bias=tuple(draw.normal(0.0, MC_ACCEL_PRIOR, 3)),
            gyro_bias=tuple(draw.normal(0.0, MC_GYRO_PRIOR, 3)),
        )
        sensors = SensorConfig(imu=imu)
        series = measure(motion, sensors, seed=1000 + k)
        cfg = EkfConfig.from_sensors(
            sensors, initial_accel_bias_std=MC_ACCEL_PRIOR, initial_gyro_bias_std=MC_GYRO_PRIOR
        )
        run = run_filter(series, cfg)
        # At the epochs: between them a row holds the last epoch's estimate.
        ep = run.epoch
        x_hat, p_hat, x_true = run.x[ep], run.P[ep], true_states(motion, series)[ep]
        nees_runs.append(nees(x_hat, p_hat, x_true))
        marginal.append([nees(x_hat, p_hat, x_true, [j]) for j in range(DIM_X)])
        for sensor, rows in nis.items():
            t, values, _ = run.nis(sensor)
            rows.append((t, values))
    out: dict[str, np.ndarray] = {
        "t": motion.t[run.epoch],  # the same epochs in every run: the sensors' schedule
        "anees": np.mean(nees_runs, axis=0),
        "marginal": np.mean(marginal, axis=0),  # (11, n)
    }
    for sensor, rows in nis.items():
        # Updates happen at the same instants in every run (same schedule); the
        # tilt may be skipped in a run, so align on the common instants.
        common = set(rows[0][0])
        for t, _ in rows[1:]:
            common &= set(t)
        keep = np.array(sorted(common))
        out[f"anis_{sensor}"] = np.mean([v[np.isin(t, keep)] for t, v in rows], axis=0)
    return out


def _band(dof: int, runs: int = MC_RUNS) -> tuple[float, float]:
    lo, hi = chi2.ppf([0.025, 0.975], runs * dof) / runs
    return float(lo), float(hi)


def test_average_nees_inside_the_95_percent_band(monte_carlo) -> None:
    lo, hi = _band(DIM_X)
    anees = monte_carlo["anees"][monte_carlo["t"] >= 1.0]
    inside = np.mean((anees > lo) & (anees < hi))
    # A consistent filter has about 95 % of the instants inside (they are
    # correlated in time, hence the margin); the time average must be inside.
    assert inside >= 0.90, f"ANEES inside [{lo:.2f}, {hi:.2f}] only {inside:.1%} of the time"
    assert lo < anees.mean() < hi, f"time-mean ANEES {anees.mean():.2f}"


def test_marginal_nees_of_every_state_is_consistent(monte_carlo) -> None:
    """No single state is over- or under-confident (the 11-dof NEES could hide one)."""
    lo, hi = _band(1)
    late = monte_carlo["t"] >= 1.0
    means = monte_carlo["marginal"][:, late].mean(axis=1)
    bad = {STATE_NAMES[j]: round(float(m), 2) for j, m in enumerate(means) if not lo < m < hi}
    assert not bad, f"time-mean marginal ANEES outside [{lo:.2f}, {hi:.2f}]: {bad}"


@pytest.mark.parametrize(("sensor", "dof"), [("depth", 1), ("heading", 1), ("tilt", 2)])
def test_average_nis_inside_the_95_percent_band(monte_carlo, sensor: str, dof: int) -> None:
    lo, hi = _band(dof)
    anis = monte_carlo[f"anis_{sensor}"]
    inside = np.mean((anis > lo) & (anis < hi))
    assert inside >= 0.90, f"{sensor}: ANIS inside [{lo:.2f}, {hi:.2f}] {inside:.1%} of updates"
    assert lo < anis.mean() < hi, f"{sensor}: mean ANIS {anis.mean():.3f}"


# -------------------------------------------------------------- nominal accuracy


@pytest.fixture(scope="module")
def nominal() -> dict:
    """The nominal 60 s depth + yaw scenario with roll/pitch oscillation and real biases."""
    motion = _motion(nominal_depth_yaw(), 60.0)
    sensors = SensorConfig(imu=ImuConfig(accel_bias=ACCEL_BIAS, gyro_bias=GYRO_BIAS))
    series = measure(motion, sensors, seed=1)
    run = run_filter(series, EkfConfig.from_sensors(sensors))
    return {"motion": motion, "series": series, "run": run, "x_true": true_states(motion, series)}


def _rmse(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a**2)))


def test_steady_state_accuracy_with_default_sensors(nominal) -> None:
    m, run = nominal["motion"], nominal["run"]
    # After the biases have converged; includes the later moves. At the epochs,
    # where the estimate is of the row's instant.
    late = (m.t >= 15.0) & run.epoch
    depth = _rmse(run.eta[late, 2] - m.eta[late, 2])
    heave = _rmse(run.eta_dot[late, 2] - m.eta_dot[late, 2])
    yaw = math.degrees(_rmse(wrap_angle(run.eta[late, 5] - m.eta[late, 5])))
    yaw_rate = math.degrees(_rmse(run.eta_dot[late, 5] - m.eta_dot[late, 5]))
    assert depth <= 0.005, f"depth RMSE {depth * 1e3:.2f} mm"
    assert heave <= 0.01, f"heave-rate RMSE {heave * 1e3:.2f} mm/s"
    assert yaw <= 0.5, f"yaw RMSE {yaw:.3f} deg"
    assert yaw_rate <= 0.2, f"yaw-rate RMSE {yaw_rate:.3f} deg/s"
    # Roll and pitch ride along (tilt + gyro): a small fraction of a degree.
    for i in (3, 4):
        assert math.degrees(_rmse(run.eta[late, i] - m.eta[late, i])) <= 0.2


def test_outputs_mark_x_and_y_as_not_estimated(nominal) -> None:
    run = nominal["run"]
    assert np.all(np.isnan(run.eta[:, :2])) and np.all(np.isnan(run.eta_dot[:, :2]))
    assert np.all(np.isfinite(run.eta[:, 2:])) and np.all(np.isfinite(run.eta_dot[:, 2:]))
    np.testing.assert_array_equal(ESTIMATED, [False, False, True, True, True, True])


def test_observable_biases_converge_within_ten_percent(nominal) -> None:
    """All six biases, in this scenario: the 90° turns make b_a,x and b_a,y observable."""
    run, x_true = nominal["run"], nominal["x_true"]
    end = nominal["motion"].t >= 55.0
    est = run.x[end, 5:].mean(axis=0)
    true = x_true[end, 5:].mean(axis=0)
    rel = np.abs(est - true) / np.abs(true)
    names = STATE_NAMES[5:]
    assert np.all(rel < 0.10), {n: round(float(r), 3) for n, r in zip(names, rel, strict=True)}


def test_horizontal_accel_biases_are_unobservable_without_a_turn() -> None:
    """Level, constant heading: a tilt error and b_a,x/b_a,y look alike, so σ stays at the prior.

    In the same run b_a,z (through depth), b_g,x/b_g,y (through tilt) and b_g,z
    (through the heading) shrink by orders of magnitude. With the roll/pitch
    oscillation alone (no turn) b_a,x/b_a,y become weakly observable (the heave
    channel sees b_a,x sin θ); the turns of the nominal scenario are what pin
    them down to the 10 % of the previous test.
    """
    traj = Trajectory([0, 0, 0.2, 0, 0, 0.3], [Segment("z", 2.0, 8.0, 0.5)], t_final=20.0)
    sensors = SensorConfig(imu=ImuConfig(accel_bias=ACCEL_BIAS, gyro_bias=GYRO_BIAS))
    cfg = EkfConfig.from_sensors(sensors)
    level = prescribed_motion(_times(20.0), traj)
    sd = np.sqrt(np.diag(run_filter(measure(level, sensors, seed=4), cfg).P[-1]))
    prior_a, prior_g = cfg.initial_accel_bias_std, cfg.initial_gyro_bias_std
    assert np.all(sd[5:7] > 0.9 * prior_a), sd[5:7]  # b_a,x, b_a,y: not observable
    # b_a,z is pinned by depth, up to the unobservable b_a,x, b_a,y leaking in
    # through sin θ̂ ≈ b_a,x / g (the tilt estimate absorbs the bias): ~0.2·0.03.
    assert sd[7] < 0.05 * prior_a  # b_a,z
    assert np.all(sd[8:11] < 0.02 * prior_g)  # b_g
    rocking = _motion(traj, 20.0)
    sd_rocking = np.sqrt(np.diag(run_filter(measure(rocking, sensors, seed=4), cfg).P[-1]))
    assert np.all(sd_rocking[5:7] < 0.5 * prior_a)  # partly observable through the rocking


# ------------------------------------------------------------------- robustness


@pytest.fixture(scope="module")
def short_case() -> dict:
    motion = _motion(nominal_depth_yaw(), 30.0)
    sensors = SensorConfig(imu=ImuConfig(accel_bias=(0.05, -0.04, 0.08), gyro_bias=(5e-3, 0, 6e-3)))
    series = measure(motion, sensors, seed=1)
    cfg = EkfConfig.from_sensors(sensors)
    return {"motion": motion, "series": series, "cfg": cfg, "clean": run_filter(series, cfg)}


def test_depth_spike_is_rejected_and_leaves_the_estimate_undisturbed(short_case) -> None:
    series, cfg, clean = short_case["series"], short_case["cfg"], short_case["clean"]
    i = 2001  # t = 20.01 s, between two depth samples: a spurious 1 m reading
    assert np.isnan(series.depth[i])
    spiked = series.depth.copy()
    spiked[i] = short_case["motion"].eta[i, 2] + 1.0
    run = run_filter(dataclasses.replace(series, depth=spiked), cfg)
    assert run.counts["depth"]["rejected"] == clean.counts["depth"]["rejected"] + 1
    t, values, accepted = run.nis("depth")
    k = int(np.flatnonzero(np.isclose(t, 20.01))[0])
    assert not accepted[k] and values[k] > 1e3
    assert np.max(np.abs(run.x[:, 0] - clean.x[:, 0])) < 1e-3
    # Without the gate the same spike drags the depth estimate by centimetres.
    ungated = run_filter(
        dataclasses.replace(series, depth=spiked), dataclasses.replace(cfg, gate_probability=1.0)
    )
    assert np.max(np.abs(ungated.x[:, 0] - clean.x[:, 0])) > 0.01


def test_a_spike_replacing_a_sample_is_the_same_as_a_missing_sample(short_case) -> None:
    series, cfg = short_case["series"], short_case["cfg"]
    i = 2000  # a regular depth sample time
    spiked, missing = series.depth.copy(), series.depth.copy()
    spiked[i] += 1.0
    missing[i] = np.nan
    a = run_filter(dataclasses.replace(series, depth=spiked), cfg)
    b = run_filter(dataclasses.replace(series, depth=missing), cfg)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.P, b.P)


def test_one_second_dropout_is_bridged_by_prediction(short_case) -> None:
    series, cfg, motion = short_case["series"], short_case["cfg"], short_case["motion"]
    t = motion.t
    drop = (t > 20.0) & (t < 21.0)  # depth and heading silent in (20, 21) s
    run = run_filter(
        dataclasses.replace(
            series,
            depth=np.where(drop, np.nan, series.depth),
            mag=np.where(drop, np.nan, series.mag),
        ),
        cfg,
    )
    x_true = true_states(motion, series)
    err = state_error(run.x, x_true)
    i0, i1 = 2000, 2095  # last update before, last prediction-only epoch
    window = np.arange(i0, i1 + 100)
    window = window[run.epoch[window]]
    for j, bound in ((0, 0.02), (4, math.radians(0.5))):
        sd = np.sqrt(run.P[window, j, j])
        assert np.all(np.abs(err[window, j]) < 4.0 * sd), STATE_NAMES[j]
        assert np.max(np.abs(err[window, j])) < bound, STATE_NAMES[j]
    for j, grow in ((0, 1.5), (4, 1.02)):
        before, during, after = run.P[i0, j, j], run.P[i1, j, j], run.P[i1 + 100, j, j]
        assert during > grow * before, STATE_NAMES[j]  # grows while predicting only
        assert after < during, STATE_NAMES[j]  # shrinks once the samples are back
    # The dropout was predict-only, not rejected samples.
    assert run.counts["depth"]["rejected"] == short_case["clean"].counts["depth"]["rejected"]


def test_persistent_depth_offset_resets_the_channel(short_case) -> None:
    """A lasting 0.5 m jump is rejected ``reset_after`` times, then re-acquired."""
    series, cfg, motion = short_case["series"], short_case["cfg"], short_case["motion"]
    jumped = np.where(motion.t >= 20.0, series.depth + 0.5, series.depth)
    run = run_filter(dataclasses.replace(series, depth=jumped), cfg)
    assert run.counts["depth"]["resets"] == 1
    assert run.counts["depth"]["rejected"] >= cfg.reset_after
    late = (motion.t >= 23.0) & run.epoch
    np.testing.assert_allclose(run.x[late, 0], motion.eta[late, 2] + 0.5, atol=0.02)


def test_yaw_through_the_branch_cut_behaves_as_anywhere_else() -> None:
    """ψ from 170° to 200° (−160°): the heading samples jump by 2π, the filter must not.

    The same turn from 10° to 40°, with the same noise, must give the same
    (wrapped) yaw error: ψ only enters through the wrapped residual and state.
    """

    def yaw_error(start_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        traj = Trajectory(
            [0, 0, 0.2, 0, 0, math.radians(start_deg)],
            [Segment("psi", 3.0, 6.0, math.radians(start_deg + 30.0))],
        )
        motion = _motion(traj, 15.0)
        series = measure(motion, SensorConfig(), seed=9)
        run = run_filter(series, EkfConfig())
        ep = run.epoch
        return wrap_angle(run.eta[ep, 5] - motion.eta[ep, 5]), run.x[:, 4], series.mag, ep

    err_cut, psi_cut, mag_cut, ep = yaw_error(170.0)
    err_ref, _, _, _ = yaw_error(10.0)
    heading = mag_cut[~np.isnan(mag_cut)]
    assert heading.max() > 3.0 and heading.min() < -2.5  # the samples did wrap
    assert np.all((psi_cut > -math.pi) & (psi_cut <= math.pi))
    np.testing.assert_allclose(err_cut, err_ref, atol=1e-9)
    assert np.max(np.abs(err_cut[_times(15.0)[ep] >= 5.0])) < math.radians(0.5)


# -------------------------------------------------------------------------- API


def test_the_filter_steps_at_its_epochs_and_holds_between() -> None:
    """Epochs at the aiding instants and at least every imu_rate / filter_rate samples."""
    sensors = SensorConfig()
    series = measure(_motion(nominal_depth_yaw(), 2.0), sensors, seed=2)
    run = run_filter(series, EkfConfig.from_sensors(sensors))
    k = np.arange(len(series))
    np.testing.assert_array_equal(run.epoch, k % 5 == 0)  # 100 Hz IMU, 20 Hz aiding
    np.testing.assert_array_equal(run.x[1:5], np.repeat(run.x[:1], 4, axis=0))  # held
    assert {r.t for r in run.records} == set(series.t[k % 5 == 0][1:])
    # Without aiding (no depth or heading, the tilt at 2 Hz) the filter rate still holds.
    silent = dataclasses.replace(series, depth=np.full(len(series), np.nan),
                                 mag=np.full(len(series), np.nan))
    for rate, every in ((20.0, 5), (50.0, 2), (100.0, 1)):
        cfg = EkfConfig.from_sensors(sensors, tilt_rate=2.0, filter_rate=rate)
        np.testing.assert_array_equal(run_filter(silent, cfg).epoch, k % every == 0)
    ekf = NavigationEKF(EkfConfig())
    level = ImuSample(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    first = ekf.step(0.0, imu=level, depth=1.0, mag=0.0)
    assert ekf.step(0.01, imu=level) is first and ekf.buffered == 1
    assert ekf.step(0.02, imu=level, depth=1.0).t == 0.02 and ekf.buffered == 0  # aiding


def _aiding(ekf: NavigationEKF, depth_offset: float) -> list:
    """Depth, heading and tilt samples near the filter's own prediction of them."""
    z, _, phi, theta, psi = ekf.x[:5]
    g = ekf.config.gravity
    reading = g * np.array([math.sin(theta), -math.cos(theta) * math.sin(phi),
                            -math.cos(theta) * math.cos(phi)]) + ekf.x[5:8] + 0.01
    return [ekf.depth_aiding(z + depth_offset), ekf.heading_aiding(psi + 0.01),
            ekf.tilt_aiding(reading)]


def test_one_stacked_update_is_the_sequential_updates_at_the_prior() -> None:
    """Block-diagonal R, stacked H and the wrapped residual: one update equals one per
    sensor, each linearised at the prior (the order does not matter then)."""
    ekf, _ = _warm()
    aiding = _aiding(ekf, 0.003)
    x0, p0 = ekf.x.copy(), ekf.P.copy()
    records = ekf.fuse(1.0, aiding)
    assert [r.accepted for r in records] == [True, True, True]
    seq = ExtendedKalmanFilter(dim_x=DIM_X, dim_z=1)
    seq.x, seq.P = x0.copy(), p0.copy()
    for a in reversed(aiding):
        h, hx = a.sensor.jacobian(x0, *a.args), a.sensor.h(x0, *a.args)
        seq.update(np.array(a.z), lambda _x, h=h: h, lambda x, h=h, hx=hx: hx + h @ (x - x0),
                   R=np.array(a.R), residual=a.sensor.residual)
    np.testing.assert_allclose(ekf.x, seq.x, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ekf.P, seq.P, rtol=1e-7, atol=1e-14)


def test_each_sensor_is_gated_on_its_own_nis() -> None:
    """A depth outlier is left out of the stack; the heading and tilt are fused as if alone."""
    ekf, _ = _warm()
    twin = copy.deepcopy(ekf)
    records = ekf.fuse(1.0, _aiding(ekf, 1.0))
    assert [r.accepted for r in records] == [False, True, True]
    assert records[0].nis > 1e3 and [r.dof for r in records] == [1, 1, 2]
    twin.fuse(1.0, _aiding(twin, 1.0)[1:])
    np.testing.assert_array_equal(ekf.x, twin.x)
    np.testing.assert_array_equal(ekf.P, twin.P)
    # The NIS is from the prior, so the heading's is the same with or without the depth.
    assert records[1].nis == twin.records[-2].nis


def test_step_api_and_estimate_contents() -> None:
    cfg = EkfConfig()
    ekf = NavigationEKF(cfg)
    assert isinstance(ekf, ExtendedKalmanFilter)
    with pytest.raises(ValueError, match="first step needs an IMU sample"):
        ekf.step(0.0, imu=None, depth=0.1, mag=0.0)
    at_rest = ImuSample(np.array([0.0, 0.0, -cfg.gravity]), np.zeros(3))
    est = ekf.step(0.0, imu=at_rest, depth=0.3, mag=0.2)
    assert est.eta[2] == 0.3 and est.eta[5] == pytest.approx(0.2)
    assert est.P.shape == (DIM_X, DIM_X) and est.x.shape == (DIM_X,)
    assert np.all(np.isnan(est.eta_cov[:2])) and np.all(np.isfinite(est.eta_cov[2:, 2:]))
    assert est.eta_cov[2, 2] == pytest.approx(cfg.depth_noise**2)
    est = ekf.step(0.01, imu=at_rest)  # predict only
    assert est.updates == () or all(u.sensor == "tilt" for u in est.updates)
    est = ekf.step(0.02, imu=None, depth=0.3)  # missing IMU sample: the last one is held
    assert [u.sensor for u in est.updates][:1] == ["depth"]
    eta, eta_dot = est.filled(eta_xy=(1.0, 2.0))
    assert eta[0] == 1.0 and eta[1] == 2.0 and eta_dot[0] == 0.0 and eta[2] == est.eta[2]
    with pytest.raises(ValueError, match="time must advance"):
        ekf.step(0.02, imu=at_rest)


def test_given_initial_state_is_used_and_propagated() -> None:
    x0 = np.zeros(DIM_X)
    x0[0], x0[1] = 1.0, 0.2  # 1 m deep, sinking at 0.2 m/s
    p0 = np.eye(DIM_X) * 1e-4
    ekf = NavigationEKF(EkfConfig(), x0=x0, P0=p0, t0=0.0)
    at_rest = ImuSample(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    est = ekf.step(0.5, imu=at_rest)
    assert est.eta[2] == pytest.approx(1.1, abs=1e-9)  # z + ż t, no acceleration
    assert est.P[0, 0] > 1e-4
    with pytest.raises(ValueError, match="x0 and P0"):
        NavigationEKF(EkfConfig(), x0=x0)


# ------------------------------------------------------------- gating, filterpy's state


def _warm(seconds: float = 12.0) -> tuple[NavigationEKF, object]:
    """A filter run on the nominal motion (realistic x and P), and its measurements."""
    sensors = SensorConfig(imu=ImuConfig(accel_bias=(0.1, -0.05, 0.1), gyro_bias=(5e-3, 0, 5e-3)))
    series = measure(_motion(nominal_depth_yaw(), seconds), sensors, seed=5)
    ekf = NavigationEKF(EkfConfig.from_sensors(sensors))
    for i in range(len(series) - 1):
        m = series.at(i)
        ekf.step(m.t, imu=m.imu, depth=m.depth, mag=m.mag)
    return ekf, series


def test_gate_rejects_counts_and_leaves_the_state_untouched() -> None:
    ekf, _ = _warm()
    x, p = ekf.x.copy(), ekf.P.copy()
    before = dict(ekf.counts["depth"])
    [rec] = ekf.fuse(1.0, [ekf.depth_aiding(float(ekf.x[0]) + 1.0)])  # a 1 m outlier
    assert not rec.accepted and rec.nis > chi2.ppf(ekf.config.gate_probability, 1)
    np.testing.assert_array_equal(ekf.x, x)
    np.testing.assert_array_equal(ekf.P, p)
    assert ekf.counts["depth"]["rejected"] == before["rejected"] + 1
    assert ekf.records[-1] == rec


@pytest.mark.parametrize(("sensor", "index", "offset"), [("depth", 0, 0.004),
                                                          ("heading", 4, 0.01)])
def test_an_accepted_update_leaves_filterpys_state(sensor: str, index: int, offset: float) -> None:
    """y, S, K, x_post are filterpy's after an update, and the gate's NIS is yᵀ S⁻¹ y."""
    ekf, _ = _warm()
    c = ekf.config
    r = (c.depth_noise if sensor == "depth" else c.heading_noise) ** 2
    x, p = ekf.x.copy(), ekf.P.copy()
    [rec] = ekf.fuse(1.0, [getattr(ekf, f"{sensor}_aiding")(float(x[index]) + offset)])
    assert rec.accepted and rec.dof == 1
    np.testing.assert_allclose(ekf.y, [offset], rtol=1e-9)
    np.testing.assert_allclose(ekf.S, [[p[index, index] + r]], rtol=1e-12)
    np.testing.assert_allclose(ekf.K[:, 0], p[:, index] / ekf.S[0, 0], rtol=1e-12)
    np.testing.assert_array_equal(ekf.x_post, ekf.x)
    assert rec.nis == pytest.approx(float(ekf.y @ ekf.SI @ ekf.y), rel=1e-12)
    # The measured state moves towards the sample and its variance shrinks.
    assert x[index] < ekf.x[index] < x[index] + offset
    assert ekf.P[index, index] < p[index, index]


def test_predict_sets_filterpys_F_Q_and_prior() -> None:
    """One filterpy predict across the buffered samples, with the epoch's F and Q."""
    ekf, _ = _warm()
    assert ekf.buffered == 4  # the last step, 11.99 s, is 4 samples after the 11.95 s epoch
    t0, p0 = ekf.t, ekf.P.copy()
    ekf.propagate()
    assert ekf.t == pytest.approx(t0 + 0.04) and ekf.buffered == 0
    np.testing.assert_allclose(ekf.P, ekf.F @ p0 @ ekf.F.T + ekf.Q, rtol=1e-12, atol=1e-20)
    np.testing.assert_array_equal(ekf.x_prior, ekf.x)
    np.testing.assert_array_equal(ekf.P_prior, ekf.P)
    assert np.all(np.linalg.eigvalsh(ekf.Q) > -1e-20)  # Q is a covariance
    with pytest.raises(RuntimeError, match="no IMU sample buffered"):
        ekf.propagate()
