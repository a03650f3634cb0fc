"""The estimator in the loop: sensors and the EKF as a block between plant and controller.

The block runs at the IMU rate. At each step it takes the plant's ideal sensor
signals at t (:class:`satsta.plant.SensorSignals`, which the AUVPlant FMU
outputs), samples the sensors that are due, steps the filter, and outputs η̂,
η̂̇ for the controller. x and y are not
observable from these sensors: they are output as 0 (and their rates as 0), and
a scenario that uses the filter must leave them uncontrolled, as the paper's
experiments did. The plant's truth is never passed to the controller.

The master calls every Python block once at t = 0 *before* the FMUs are
initialised (so that their t = 0 inputs exist), then again at t = 0 in its
loop. At that first call the plant has produced nothing yet: its specific
force reads exactly zero, which no vehicle in water (nor a real accelerometer,
whose noise alone is non-zero) ever reads. The block then outputs zeros and
takes no sample, so the filter starts from the plant's first real outputs.
A call at a time not after the last one stepped (a repeated call) holds the
outputs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from cosim.master import PythonBlock
from estimation import EkfConfig, NavigationEKF, SensorConfig, SensorSuite
from satsta.config import Table
from satsta.plant import SensorSignals

DOF6 = range(1, 7)
AXES = range(1, 4)
#: The plant's ideal sensor signals (:class:`satsta.plant.SensorSignals`), the
#: heading as the yaw ``eta[6]``.
SIGNALS_IN = (["depth"] + [f"specific_force[{i}]" for i in AXES]
              + [f"angular_rate[{i}]" for i in AXES] + [f"magnetic_field[{i}]" for i in AXES]
              + ["eta[6]"])
#: The block's outputs. The first twelve feed the controller; the others are
#: recorded beside the plant's truth (:func:`cosim.runner.run_law`):
#: ``sigma_eta_hat[i]``, ``sigma_eta_hat_dot[i]`` the filter's 1σ of η̂ and η̂̇
#: (0 for the not-estimated x, y); ``depth_meas``, ``heading_meas``,
#: ``specific_force_meas[i]``, ``angular_rate_meas[i]`` the latest sample of
#: each sensor, held until the next one (the raw measurements the filter used).
NAV_OUT = ([f"eta_hat[{i}]" for i in DOF6] + [f"eta_hat_dot[{i}]" for i in DOF6]
           + [f"sigma_eta_hat[{i}]" for i in DOF6] + [f"sigma_eta_hat_dot[{i}]" for i in DOF6]
           + ["depth_meas", "heading_meas"]
           + [f"specific_force_meas[{i}]" for i in AXES]
           + [f"angular_rate_meas[{i}]" for i in AXES])
_N_ESTIMATE = 24  # the outputs of Estimate.flat


class Navigation:
    """Sensor suite + EKF stepped by the master (see the module docstring)."""

    def __init__(self, sensors: SensorConfig, estimator: EkfConfig, seed: int) -> None:
        self.suite = SensorSuite(sensors, seed)
        self.ekf = NavigationEKF(estimator)
        self.t_last: float | None = None
        # The latest sample of each sensor, held until the next one: depth,
        # heading, specific force (3), angular rate (3).
        self._meas = np.zeros(len(NAV_OUT) - _N_ESTIMATE)

    def __call__(self, t: float, inputs: np.ndarray, out: np.ndarray) -> None:
        if self.t_last is None and not inputs[1:4].any():
            out[:] = 0.0  # the master's pre-initialisation call: no plant outputs yet
            return
        if self.t_last is not None and t <= self.t_last:
            return  # a repeated call: the outputs of t_last hold
        self.t_last = t
        # Views of the master's input buffer: the sensors read them at once.
        signals = SensorSignals(float(inputs[0]), inputs[1:4], inputs[4:7], inputs[7:10],
                                float(inputs[10]))
        m = self.suite.sample(t, signals)
        if m.imu is None and not self.ekf.initialized:
            out[:] = 0.0
            return
        estimate = self.ekf.step(t, m.imu, depth=m.depth, mag=m.mag)
        meas = self._meas
        if m.depth is not None:
            meas[0] = m.depth
        if m.mag is not None:
            meas[1] = m.mag
        if m.imu is not None:
            meas[2:5] = m.imu.accel
            meas[5:8] = m.imu.gyro
        # x, y and their rates are not estimated and output as 0.
        out[:_N_ESTIMATE] = estimate.flat(0.0)
        out[_N_ESTIMATE:] = meas


Tables = Table | Mapping[str, Any] | None


def _table(data: Tables, key: str) -> Table | None:
    """A scenario's table as it is, or a mapping built in code labelled with its key."""
    return data if data is None or isinstance(data, Table) else Table(data, key, f"{key}.")


def _configs(sensors: Tables, estimator: Tables, gravity: float) -> tuple[SensorConfig, EkfConfig]:
    sensor_config = SensorConfig.from_table(_table(sensors, "sensors"))
    # The filter's sensor model follows the simulated sensors; the tuning table adds the rest.
    ekf_config = EkfConfig.from_sensors(sensor_config, gravity=gravity,
                                        tuning=_table(estimator, "estimator_tuning"))
    return sensor_config, ekf_config


def check_navigation(sensors: Tables, estimator: Tables, gravity: float,
                     communication_step: float | None = None) -> None:
    """Validate a scenario's [sensors] and [estimator_tuning] tables.

    Tables (:class:`satsta.config.Table`) or mappings; the error
    (:class:`satsta.config.ConfigError`, or the tables' own class) names the
    file or label and the key. With ``communication_step`` (the scenario's
    ``plant.communication_step``), also check that the IMU period is a whole
    multiple of it: the block steps with the master, and a faster IMU would
    sample the plant's held outputs twice.
    """
    table = _table(sensors, "sensors") or Table({}, "sensors", "sensors.")
    sensor_config, _ = _configs(table, estimator, gravity)
    if communication_step is not None:
        rate = sensor_config.imu.rate
        period = 1.0 / rate
        k = round(period / communication_step)
        if k < 1 or abs(k * communication_step - period) > 1e-9 * period:
            raise table.table_or_empty("imu").problem(
                "rate", f"{rate:g} Hz gives a period of {period:.6g} s, not a whole multiple "
                f"of plant.communication_step ({communication_step:g} s)")


def navigation_block(sensors: Tables, estimator: Tables, seed: int,
                     gravity: float) -> PythonBlock:
    """The ``nav`` block, stepping at the IMU rate, from a scenario's tables."""
    sensor_config, ekf_config = _configs(sensors, estimator, gravity)
    nav = Navigation(sensor_config, ekf_config, seed)
    step = 1.0 / sensor_config.imu.rate
    if not math.isfinite(step):
        raise ValueError(f"sensors.imu.rate: {sensor_config.imu.rate!r} Hz has no finite period")
    return PythonBlock("nav", step, NAV_OUT, nav, input_names=SIGNALS_IN)
