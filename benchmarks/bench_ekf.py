"""Cost of the navigation filter's steps: one predict and one update of each kind, in µs.

Run ``python benchmarks/bench_ekf.py`` (optionally ``--repeat N``). It prints
figures; it asserts nothing. Each figure is the best of five timings of N calls
on a filter warmed up on the nominal scenario, so that P and the state are
realistic; the best-of-five is the least disturbed by other load on the machine.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np

from estimation import EkfConfig, ImuConfig, ImuSample, NavigationEKF, SensorConfig, SensorSuite
from estimation.openloop import measure, prescribed_motion
from satsta.plant import SensorSignals
from satsta.trajectory import nominal_depth_yaw


def _best_us(fn: Callable[[int], None], n: int) -> float:
    """Best of five wall-clock timings of ``fn(i)`` for i in range(n), per call, µs."""
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for i in range(n):
            fn(i)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def _warm_filter(seconds: float = 10.0) -> tuple[NavigationEKF, ImuSample, float]:
    sensors = SensorConfig(imu=ImuConfig(accel_bias=(0.1, -0.05, 0.1), gyro_bias=(5e-3, 0, 5e-3)))
    t = np.arange(round(seconds * 100) + 1) / 100.0
    motion = prescribed_motion(t, nominal_depth_yaw(), roll=(0.05, 0.2, 0.0))
    series = measure(motion, sensors, seed=1)
    ekf = NavigationEKF(EkfConfig.from_sensors(sensors))
    for i in range(len(series)):
        m = series.at(i)
        ekf.step(m.t, imu=m.imu, depth=m.depth, mag=m.mag)
    return ekf, series.at(len(series) - 1).imu, float(t[-1])


def main(argv: list[str] | None = None) -> None:
    """Print the per-call cost of the filter's operations.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2000, help="calls per timing")
    n = parser.parse_args(argv).repeat

    ekf, imu, t_end = _warm_filter()
    dt = 0.01
    clock = {"t": t_end}

    def predict(_i: int) -> None:
        clock["t"] += dt
        ekf.propagate(clock["t"], imu)

    def step_predict_only(_i: int) -> None:
        clock["t"] += dt
        ekf.step(clock["t"], imu=imu)

    z, psi = float(ekf.x[0]), float(ekf.x[4])
    rows = [
        ("predict (propagate: F, Q, Heun, P = F P F' + Q)", _best_us(predict, n)),
        ("update depth (gate + filterpy update)", _best_us(lambda _i: ekf.update_depth(0, z), n)),
        (
            "update heading (gate + filterpy update)",
            _best_us(lambda _i: ekf.update_heading(0, psi), n),
        ),
        (
            "update tilt (2-D, gate + filterpy update)",
            _best_us(lambda _i: ekf.update_tilt(0, imu.accel), n),
        ),
        ("step() predict only, with Estimate", _best_us(step_predict_only, n)),
    ]
    # A full step as the co-simulation calls it, on the sensor schedule
    # (IMU 100 Hz, depth and heading 20 Hz, tilt 20 Hz), from a fresh filter.
    sensors = SensorConfig()
    suite = SensorSuite(sensors, seed=2)
    signals = SensorSignals(0.3, np.array([0.0, 0.0, -9.81]), np.zeros(3), np.zeros(3), 0.0)
    samples = [suite.sample(k * dt, signals) for k in range(n + 1)]
    best = math.inf
    for _ in range(5):
        ekf2 = NavigationEKF(EkfConfig.from_sensors(sensors))
        t0 = time.perf_counter()
        for m in samples:
            ekf2.step(m.t, imu=m.imu, depth=m.depth, mag=m.mag).flat()
        best = min(best, time.perf_counter() - t0)
    mean_step = best / len(samples) * 1e6
    rows.append(("step() + Estimate.flat() on the 100/20/20 Hz schedule, mean", mean_step))

    width = max(len(name) for name, _ in rows)
    print(f"NavigationEKF, {n} calls per timing (best of 5), µs per call")
    for name, us in rows:
        print(f"  {name:<{width}}  {us:8.1f}")
    print(f"  real-time factor of the filter alone at 100 Hz: {1e6 / (100 * mean_step):.0f}x")


if __name__ == "__main__":
    main()
