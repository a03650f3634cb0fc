"""Navigation: sensor models and the EKF that estimates η and η̇ from them.

* :mod:`estimation.sensors` — IMU, depth and magnetometer models, their
  ``[sensors]`` configuration, and :func:`~estimation.sensors.ideal_signals`;
* :mod:`estimation.ekf` — :class:`~estimation.ekf.NavigationEKF` (filterpy),
  with the step API ``step(t, imu=..., depth=..., mag=...) -> Estimate`` and,
  for the co-simulation loop, ``advance`` and ``flat`` on floats;
* :mod:`estimation.openloop` — prescribed-motion truth and offline filter runs
  (NEES, NIS) for tests and benchmarks.
"""
