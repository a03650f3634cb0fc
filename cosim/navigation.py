"""The estimator in the loop: sensors and the EKF as a block between plant and controller.

The block runs at the IMU rate. At each step it takes the plant's ideal sensor
signals at t (:class:`satsta.plant.SensorSignals`, which the AUVPlant FMU
outputs), samples the sensors that are due and hands the samples to the
filter, which buffers the IMU samples and steps at its epochs
(:mod:`estimation.ekf`: the aiding instants, and at least ``filter_rate``,
20 Hz by default). At an epoch the block outputs the new η̂, η̂̇ and their σ
for the controller; between epochs they hold. The block runs before the
controller, so a controller sampled on the epoch grid (the scenarios' 20 Hz)
gets the estimate of its own instant; a faster one gets estimates up to one
epoch old. x and y are not observable from these sensors: they are output as
0 (and their rates as 0), and a scenario that uses the filter must leave them
uncontrolled, as the paper's experiments did. The plant's truth is never
passed to the controller.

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

from cosim.blocks import PythonBlock
from estimation import EkfConfig, Estimate, NavigationEKF, SensorConfig, SensorSuite
from satsta.config import Table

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
# Where the held samples go among the outputs.
_DEPTH, _HEADING = _N_ESTIMATE, _N_ESTIMATE + 1
_ACCEL = slice(_N_ESTIMATE + 2, _N_ESTIMATE + 5)
_GYRO = slice(_N_ESTIMATE + 5, _N_ESTIMATE + 8)


class Navigation:
    """Sensor suite + EKF stepped by the master (see the module docstring)."""

    def __init__(self, sensors: SensorConfig, estimator: EkfConfig, seed: int) -> None:
        self.suite = SensorSuite(sensors, seed)
        self.ekf = NavigationEKF(estimator)
        self.t_last = -math.inf
        self._estimate: Estimate | None = None

    def __call__(self, t: float, inputs: np.ndarray, out: np.ndarray) -> None:
        if t <= self.t_last:
            return  # a repeated call: the outputs of t_last hold
        if self.t_last == -math.inf and not inputs[1:4].any():
            out[:] = 0.0  # the master's pre-initialisation call: no plant outputs yet
            return
        self.t_last = t
        # The inputs are SensorSignals' fields in order (SIGNALS_IN), the form
        # SensorSuite.sample_flat reads without building a SensorSignals.
        m = self.suite.sample_flat(t, inputs)
        if m.imu is None and not self.ekf.initialized:
            out[:] = 0.0
            return
        estimate = self.ekf.step(t, m.imu, m.depth, m.mag)
        # The master keeps a block's outputs between its calls: what is not
        # written holds, the estimate between epochs and each sensor's sample
        # until its next one.
        if estimate is not self._estimate:
            self._estimate = estimate
            out[:_N_ESTIMATE] = estimate.flat(0.0)  # x, y and their rates output as 0
        if m.depth is not None:
            out[_DEPTH] = m.depth
        if m.mag is not None:
            out[_HEADING] = m.mag
        if m.imu is not None:
            out[_ACCEL] = m.imu.accel
            out[_GYRO] = m.imu.gyro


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
