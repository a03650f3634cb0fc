"""The estimator in the loop: sensors and the EKF as a block between plant and controller.

The block runs at the IMU rate. At each step it takes the plant's ideal sensor
signals at t (depth of the pressure port, specific force, angular rate, and the
heading the magnetometer model measures), samples the sensors that are due,
steps the filter, and outputs η̂, η̂̇ for the controller. x and y are not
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
import struct
from dataclasses import fields
from typing import Any

import numpy as np

from cosim.master import PythonBlock
from estimation.ekf import EkfConfig, NavigationEKF
from estimation.sensors import SensorConfig, SensorSuite

DOF6 = range(1, 7)
SIGNALS_IN = (["depth"] + [f"specific_force[{i}]" for i in range(1, 4)]
              + [f"angular_rate[{i}]" for i in range(1, 4)] + ["eta[6]"])
#: The block's outputs. The first twelve feed the controller; the others are
#: recorded beside the plant's truth (:func:`cosim.runner.run_law`):
#: ``sigma_eta_hat[i]``, ``sigma_eta_hat_dot[i]`` the filter's 1σ of η̂ and η̂̇
#: (0 for the not-estimated x, y); ``depth_meas``, ``heading_meas``,
#: ``specific_force_meas[i]``, ``angular_rate_meas[i]`` the latest sample of
#: each sensor, held until the next one (the raw measurements the filter used).
NAV_OUT = ([f"eta_hat[{i}]" for i in DOF6] + [f"eta_hat_dot[{i}]" for i in DOF6]
           + [f"sigma_eta_hat[{i}]" for i in DOF6] + [f"sigma_eta_hat_dot[{i}]" for i in DOF6]
           + ["depth_meas", "heading_meas"]
           + [f"specific_force_meas[{i}]" for i in range(1, 4)]
           + [f"angular_rate_meas[{i}]" for i in range(1, 4)])

_PACK_OUT = struct.Struct(f"{len(NAV_OUT)}d").pack_into  # native float64, as numpy's
_F8 = np.dtype(np.float64)


class Navigation:
    """Sensor suite + EKF stepped by the master (see the module docstring).

    Per call it builds no sample or estimate objects: the sensors return floats
    (:meth:`SensorSuite.sample_values`), the filter steps on them
    (:meth:`NavigationEKF.advance`), and the 32 outputs are written in one slice
    assignment from the filter's :meth:`NavigationEKF.flat` and the held
    measurements.
    """

    def __init__(self, sensors: SensorConfig, estimator: EkfConfig, seed: int) -> None:
        self.suite = SensorSuite(sensors, seed)
        self.ekf = NavigationEKF(estimator)
        self.t_last: float | None = None
        # The latest sample of each sensor, held until the next one: depth,
        # heading, specific force (3), angular rate (3); the outputs 24..31.
        self._meas = [0.0] * 8

    def __call__(self, t: float, inputs: np.ndarray, out: np.ndarray) -> None:
        if self.t_last is None and not inputs[1:4].any():
            out[:] = 0.0  # the master's pre-initialisation call: no plant outputs yet
            return
        if self.t_last is not None and t <= self.t_last:
            return  # a repeated call: the outputs of t_last hold
        self.t_last = t
        # One conversion of the inputs to floats; the sensors work on floats.
        v = inputs.tolist()
        accel, gyro, depth, mag = self.suite.sample_values(t, v[0], v[1:4], v[4:7], v[7])
        ekf = self.ekf
        if accel is None and not ekf.initialized:
            out[:] = 0.0
            return
        ekf.advance(t, accel, gyro, depth, mag)
        meas = self._meas
        if depth is not None:
            meas[0] = depth
        if mag is not None:
            meas[1] = mag
        if accel is not None:
            meas[2:] = accel + gyro
        # η̂, η̂̇ and their 1σ, then the held measurements, in one write; x, y and
        # their rates are not estimated and output as 0.
        values = ekf.flat(0.0) + meas
        if out.dtype is _F8 and out.flags.c_contiguous:
            # The 32 floats straight into the output's buffer: half the cost of
            # numpy's list conversion in out[:] = values.
            _PACK_OUT(out, 0, *values)
        else:
            out[:] = values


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
                     gravity: float, communication_step: float | None = None) -> None:
    """Validate a scenario's [sensors] and [estimator_tuning] tables (ValueError names the key).

    With ``communication_step`` (the scenario's ``plant.communication_step``), also
    check that the IMU period is a whole multiple of it: the block steps with the
    master, and a faster IMU would sample the plant's held outputs twice.
    """
    sensor_config, _ = _configs(sensors, estimator, gravity)
    if communication_step is not None:
        period = 1.0 / sensor_config.imu.rate
        k = round(period / communication_step)
        if k < 1 or abs(k * communication_step - period) > 1e-9 * period:
            raise ValueError(
                f"sensors.imu.rate: {sensor_config.imu.rate:g} Hz gives a period of "
                f"{period:.6g} s, not a whole multiple of plant.communication_step "
                f"({communication_step:g} s)")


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
