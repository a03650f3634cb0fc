"""Navigation: sensor models and a filterpy EKF that estimates z, φ, θ, ψ and their rates.

The modules, one job each:

* :mod:`estimation.config` — the ``[sensors]`` and ``[estimator_tuning]``
  tables (:class:`SensorConfig`, :class:`EkfConfig`);
* :mod:`estimation.sensors` — the IMU, depth and magnetometer models, their
  random streams, and :class:`SensorSuite`, which samples all three on their
  schedules from :func:`satsta.plant.ideal_sensors`' signals;
* :mod:`estimation.model` — the filter's state, f(x, u) with A and B, and h, H
  per sensor;
* :mod:`estimation.ekf` — :class:`NavigationEKF`, the filter;
* :mod:`estimation.estimate` — its output :class:`Estimate` and :class:`UpdateRecord`;
* :mod:`estimation.openloop` — runs along a prescribed motion, NEES and NIS.

Examples
--------
A level vehicle at rest 2 m deep, heading 0.5 rad:

>>> import numpy as np
>>> from satsta.plant import SensorSignals
>>> from estimation import EkfConfig, NavigationEKF, SensorConfig, SensorSuite
>>> sensors = SensorConfig.from_mapping({"depth": {"noise": 0.005}})
>>> suite = SensorSuite(sensors, seed=1)
>>> ekf = NavigationEKF(EkfConfig.from_sensors(sensors, gravity=9.81))
>>> at_rest = SensorSignals(depth=2.0, specific_force=np.array([0.0, 0.0, -9.81]),
...                         angular_rate=np.zeros(3), magnetic_field=np.zeros(3), heading=0.5)
>>> for k in range(200):
...     m = suite.sample(k / 100, at_rest)
...     est = ekf.step(m.t, imu=m.imu, depth=m.depth, mag=m.mag)
>>> print(f"z = {est.eta[2]:.2f} m, yaw = {est.eta[5]:.1f} rad")
z = 2.00 m, yaw = 0.5 rad
"""

from estimation.config import DepthConfig, EkfConfig, ImuConfig, MagnetometerConfig, SensorConfig
from estimation.ekf import NavigationEKF
from estimation.estimate import Estimate, UpdateRecord
from estimation.sensors import ImuSample, Measurements, SensorSuite

__all__ = [
    "DepthConfig",
    "EkfConfig",
    "Estimate",
    "ImuConfig",
    "ImuSample",
    "MagnetometerConfig",
    "Measurements",
    "NavigationEKF",
    "SensorConfig",
    "SensorSuite",
    "UpdateRecord",
]
