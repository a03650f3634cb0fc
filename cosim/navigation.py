"""The estimator in the loop: sensors and the EKF as a block between plant and controller.

The block runs at the IMU rate. At each step it takes the plant's ideal sensor
signals at t (depth of the pressure port, specific force, angular rate, and the
heading the magnetometer model measures), samples the sensors that are due,
steps the filter, and outputs η̂, η̂̇ for the controller. x and y are not
observable from these sensors: they are output as 0 (and their rates as 0), and
a scenario that uses the filter must leave them uncontrolled, as the paper's
experiments did. The plant's truth is never passed to the controller.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np

from cosim.master import PythonBlock
from estimation.ekf import EkfConfig, NavigationEKF
from estimation.sensors import IdealSignals, SensorConfig, SensorSuite

DOF6 = range(1, 7)
SIGNALS_IN = (["depth"] + [f"specific_force[{i}]" for i in range(1, 4)]
              + [f"angular_rate[{i}]" for i in range(1, 4)] + ["eta[6]"])
NAV_OUT = ([f"eta_hat[{i}]" for i in DOF6] + [f"eta_hat_dot[{i}]" for i in DOF6]
           + [f"sigma_eta_hat[{i}]" for i in DOF6])


class Navigation:
    """Sensor suite + EKF stepped by the master (see the module docstring)."""

    def __init__(self, sensors: SensorConfig, estimator: EkfConfig, seed: int) -> None:
        self.suite = SensorSuite(sensors, seed)
        self.ekf = NavigationEKF(estimator)

    def __call__(self, t: float, inputs: np.ndarray, out: np.ndarray) -> None:
        signals = IdealSignals(
            depth=float(inputs[0]),
            specific_force=inputs[1:4].copy(),
            angular_rate=inputs[4:7].copy(),
            heading=float(inputs[7]),
        )
        m = self.suite.sample(t, signals)
        if m.imu is None and not self.ekf.initialized:
            out[:] = 0.0
            return
        est = self.ekf.step(t, m.imu, depth=m.depth, mag=m.mag)
        eta, eta_dot = est.filled()
        out[:6] = eta
        out[6:12] = eta_dot
        sd = np.sqrt(np.maximum(np.diag(est.eta_cov), 0.0))
        out[12:] = np.where(np.isfinite(sd), sd, 0.0)


def _configs(sensors: dict[str, Any] | None, estimator: dict[str, Any] | None,
             gravity: float) -> tuple[SensorConfig, EkfConfig]:
    sensor_config = SensorConfig.from_mapping(sensors)
    # The filter's sensor model follows the simulated sensors; the tuning table adds the rest.
    known = {f.name for f in fields(EkfConfig)}
    unknown = sorted(set(estimator or {}) - known)
    if unknown:
        raise ValueError(f"estimator_tuning.{unknown[0]}: unknown key "
                         f"(known: {', '.join(sorted(known))})")
    return sensor_config, EkfConfig.from_sensors(sensor_config, gravity=gravity,
                                                 **(estimator or {}))


def check_navigation(sensors: dict[str, Any] | None, estimator: dict[str, Any] | None,
                     gravity: float) -> None:
    """Validate a scenario's [sensors] and [estimator_tuning] tables (ValueError names the key)."""
    _configs(sensors, estimator, gravity)


def navigation_block(
    sensors: dict[str, Any] | None, estimator: dict[str, Any] | None, seed: int,
    gravity: float,
) -> PythonBlock:
    """The ``nav`` block, stepping at the IMU rate, from a scenario's tables."""
    sensor_config, ekf_config = _configs(sensors, estimator, gravity)
    nav = Navigation(sensor_config, ekf_config, seed)
    step = 1.0 / sensor_config.imu.rate
    if not math.isfinite(step) or step <= 0.0:
        raise ValueError("sensors.imu.rate: must be positive")
    return PythonBlock("nav", step, NAV_OUT, nav, input_names=SIGNALS_IN)
