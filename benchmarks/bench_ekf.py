"""Cost of the navigation filter's work: an epoch's prediction and update, a step between epochs.

Run ``python benchmarks/bench_ekf.py`` (optionally ``--repeat N``). It prints
figures; it asserts nothing. Each figure is the best of five timings of N calls
on a filter warmed up on the nominal scenario, so that P and the state are
realistic; the best-of-five is the least disturbed by other load on the machine.
Timed in a loop of the same call, the figures are lower than inside a
co-simulation, where other code runs between the calls.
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


def filter_costs(n: int) -> list[tuple[str, float]]:
    """µs per call of the filter's work on a warmed-up filter, best of five timings of ``n``."""
    ekf, imu, _ = _warm_filter()
    x, p = ekf.x.copy(), ekf.P.copy()
    # The same state in a filter whose epochs are pushed off (no aiding, tilt
    # and filter rates of 1e-6 Hz): its steps only buffer, propagate is called here.
    quiet = NavigationEKF(EkfConfig.from_sensors(SensorConfig(), tilt_rate=1e-6,
                                                 filter_rate=1e-6), x0=x, P0=p)
    clock = {"t": 0.0}
    quiet.step(0.0, imu=imu)

    def buffer_only(_i: int) -> None:
        clock["t"] += 0.01
        quiet.step(clock["t"], imu=imu)

    def epoch_predict(_i: int) -> None:
        for _ in range(5):
            buffer_only(_i)
        quiet.propagate()

    def epoch_fuse(_i: int) -> None:
        ekf.x, ekf.P = x.copy(), p.copy()
        ekf.fuse(0.0, [ekf.depth_aiding(float(x[0])), ekf.heading_aiding(float(x[4])),
                       ekf.tilt_aiding(imu.accel)])

    est = ekf.estimate()
    step_us = _best_us(buffer_only, n)
    return [
        ("step() between epochs (buffering)", step_us),
        ("epoch prediction over 5 samples (Heun, F, Q, filterpy predict)",
         _best_us(epoch_predict, n) - 5 * step_us),
        ("epoch update, depth + heading + tilt (gate, stack, filterpy update)",
         _best_us(epoch_fuse, n)),
        ("Estimate.flat (the block's outputs, once per epoch)", _best_us(lambda _i: est.flat(), n)),
    ]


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
    rows = filter_costs(n)
    dt = 0.01
    # A full step as the co-simulation calls it, on the sensor schedule
    # (IMU 100 Hz; depth, heading, tilt and epochs 20 Hz), from a fresh filter.
    sensors = SensorConfig()
    suite = SensorSuite(sensors, seed=2)
    signals = SensorSignals(0.3, np.array([0.0, 0.0, -9.81]), np.zeros(3), np.zeros(3), 0.0)
    samples = [suite.sample(k * dt, signals) for k in range(n + 1)]
    best = math.inf
    for _ in range(5):
        ekf2 = NavigationEKF(EkfConfig.from_sensors(sensors))
        last = None
        t0 = time.perf_counter()
        for m in samples:
            est = ekf2.step(m.t, imu=m.imu, depth=m.depth, mag=m.mag)
            if est is not last:
                last = est
                est.flat()
        best = min(best, time.perf_counter() - t0)
    mean_step = best / len(samples) * 1e6
    rows.append(("step() + Estimate.flat() per epoch on the 100/20 Hz schedule, mean", mean_step))

    width = max(len(name) for name, _ in rows)
    print(f"NavigationEKF, {n} calls per timing (best of 5), µs per call")
    for name, us in rows:
        print(f"  {name:<{width}}  {us:8.1f}")
    print(f"  real-time factor of the filter alone at 100 Hz: {1e6 / (100 * mean_step):.0f}x")


if __name__ == "__main__":
    main()
