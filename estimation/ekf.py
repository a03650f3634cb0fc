"""The navigation filter: filterpy's extended Kalman filter on the model of :mod:`estimation.model`.

**Prediction**, at every IMU sample: the measured specific force and rate are
the input u, the state is propagated by Heun's method across the interval
between two samples (:meth:`NavigationEKF.predict_x`, filterpy's extension
point), and P by filterpy's ``predict`` with the interval's F and Q, A and B
taken at the interval's mean input.

**Updates**, each sensor at its own rate with its own R, sequentially, through
filterpy's ``update``: depth and heading whenever a sample comes, the
accelerometer tilt every ``imu_rate / tilt_rate`` IMU samples while
|‖f_m − b̂_a‖ − g| ≤ ``tilt_accel_gate`` (otherwise the vehicle accelerates and
the accelerometer does not point along gravity).

**Gate.** Before an update, its innovation y and S = H P Hᵀ + R give the NIS
d² = yᵀ S⁻¹ y; above the chi-square quantile of ``gate_probability`` the sample
is rejected and counted, not fused. Every update's NIS is recorded in
:attr:`NavigationEKF.records`. After ``reset_after`` consecutive rejections of
the depth or the heading the filter re-initialises that channel from the sample
(:meth:`NavigationEKF.reset_channel`).

**Observability.** z, ż and b_a,z through depth; φ, θ and b_g,x, b_g,y through
tilt; ψ and b_g,z through the heading; b_a,x, b_a,y only once the vehicle
turns (see :mod:`estimation.model`), their variance staying near the prior
until then.

**Consistency range.** A Monte Carlo test (tests/test_ekf.py) holds NEES and NIS
inside their 95 % bands with true biases drawn from a prior of 0.1 m/s² (≈ 10 mg,
a calibrated MPU-6000) and 0.02 rad/s. With horizontal accelerometer biases of
several tenths of m/s² the filter still converges, but until a turn separates
bias from tilt the heave channel carries the second-order error
(b_a,x² + b_a,y²)/(2g) that no linearisation represents, and NEES exceeds its band.

**Initialisation.** Unless ``x0`` and ``P0`` are given, the first step
initialises the filter from its samples (and does not fuse them again): z from
the depth, ψ from the heading, φ, θ from the accelerometer tilt with the biases
at zero, ż = 0. The tilt error G_f (b_a + n) is correlated with the bias error
−b_a, and P0 carries that correlation. A sensor without a sample at the first
step gets a wide prior (``initial_depth_std``, ``initial_heading_std``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from estimation import model
from estimation.config import EkfConfig
from estimation.estimate import Estimate, UpdateRecord
from estimation.model import DEPTH, DIM_X, HEADING, IBA, IBG, IPHI, IPSI, ITHETA, IW, IZ, TILT
from estimation.sensors import ImuSample
from satsta.conventions import wrap_angle
from satsta.kinematics import PITCH_MARGIN, PitchSingularityError

__all__ = ["NavigationEKF"]

_SENSORS = ("depth", "heading", "tilt")
# What reset_channel re-initialises per channel: (state, config field of its σ).
_RESETS = {
    "depth": ((IZ, "depth_noise"), (IW, "initial_heave_rate_std"),
              (IBA.start + 2, "initial_accel_bias_std")),
    "heading": ((IPSI, "heading_noise"), (IBG.start + 2, "initial_gyro_bias_std")),
}


class NavigationEKF(ExtendedKalmanFilter):
    """Depth, attitude and IMU-bias filter on filterpy's ExtendedKalmanFilter.

    filterpy's state is authoritative: ``x`` (1-D, length 11, see
    :data:`estimation.model.STATE_NAMES`), ``P``, ``F``, ``Q``, ``K``, ``y``,
    ``S``, ``SI``, ``z``, ``x_prior``, ``P_prior``, ``x_post``, ``P_post``
    hold filterpy's meanings after every predict and update.

    Parameters
    ----------
    config : EkfConfig, optional
        Sensor model and tuning.
    x0, P0 : array_like, optional
        Initial state (11,) and covariance (11, 11). Both or neither; without
        them the first :meth:`step` initialises from its samples.
    t0 : float, optional
        Time of ``x0``; default: the time of the first step.

    Examples
    --------
    >>> ekf = NavigationEKF(EkfConfig())
    >>> level = ImuSample(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    >>> ekf.step(0.0, imu=level, depth=2.0, mag=0.5).eta[2:].round(6).tolist()
    [2.0, -0.0, 0.0, 0.5]
    >>> float(ekf.step(0.01, imu=level).x[0].round(6))  # predicted: still 2 m deep
    2.0
    """

    def __init__(
        self,
        config: EkfConfig | None = None,
        x0: ArrayLike | None = None,
        P0: ArrayLike | None = None,
        t0: float | None = None,
    ) -> None:
        super().__init__(dim_x=DIM_X, dim_z=1)
        self.config = c = config if config is not None else EkfConfig()
        if (x0 is None) != (P0 is None):
            raise ValueError("x0 and P0: give both or neither")
        self.x = np.zeros(DIM_X)
        self.initialized = x0 is not None
        if x0 is not None:
            self.x = np.array(x0, dtype=float)
            self.P = np.array(P0, dtype=float)
            if self.x.shape != (DIM_X,) or self.P.shape != (DIM_X, DIM_X):
                raise ValueError(f"x0, P0: expected shapes ({DIM_X},), ({DIM_X}, {DIM_X})")
        self.t: float | None = None if t0 is None else float(t0)
        # u = [f_m, ω_m] at the start of the next interval, and the latest.
        self._u_prev: NDArray[np.float64] | None = None
        self._u_last: NDArray[np.float64] | None = None
        self._n_imu = 0
        self._tilt_every = max(1, round(c.imu_rate / c.tilt_rate))
        # Per-sample white-noise variances of the IMU, ND² · f_s (estimation.config).
        self._var_a = c.accel_noise_density**2 * c.imu_rate
        self._var_g = c.gyro_noise_density**2 * c.imu_rate
        self._var_u = np.repeat((self._var_a, self._var_g), 3)
        self._walk = np.diag(np.concatenate((np.zeros(5), np.full(3, c.accel_bias_random_walk**2),
                                             np.full(3, c.gyro_bias_random_walk**2))))
        self._r_depth = np.array([[c.depth_noise**2]])
        self._r_heading = np.array([[c.heading_noise**2]])
        p = c.gate_probability
        self._gate = {m: math.inf if p >= 1.0 else float(chi2.ppf(p, m)) for m in (1, 2)}
        #: Every update made so far, in order.
        self.records: list[UpdateRecord] = []
        #: Counts per sensor: accepted (fused), rejected (by the gate), skipped
        #: (tilt not used while the vehicle accelerates), resets (channel
        #: re-initialised after ``reset_after`` consecutive rejections).
        self.counts: dict[str, dict[str, int]] = {
            s: {"accepted": 0, "rejected": 0, "skipped": 0, "resets": 0} for s in _SENSORS
        }
        self._rejected_run = dict.fromkeys(_SENSORS, 0)

    # ------------------------------------------------------------ prediction

    def predict_x(self, u: Any = 0) -> None:
        """Propagate x over one IMU interval by Heun's method (overrides filterpy's).

        Parameters
        ----------
        u : tuple (dt, u_start, u_end)
            The interval (s) and the inputs [f_m, ω_m] at its start and end.
        """
        dt, u_start, u_end = u
        x = model.heun_step(self.x, u_start, u_end, dt, self.config.gravity)
        model.wrap_state(x)
        self.x = x

    def propagate(self, t: float, imu: ImuSample) -> None:
        """The prediction from the filter's time to ``t`` with the IMU sample at ``t``.

        Sets ``F`` and ``Q`` for the interval and calls filterpy's :meth:`predict`.

        Raises
        ------
        ValueError
            If ``t`` does not advance.
        PitchSingularityError
            If the pitch estimate reaches the Euler singularity.
        """
        self._propagate(float(t), np.concatenate((imu.accel, imu.gyro)))

    def _propagate(self, t: float, u: NDArray[np.float64]) -> None:
        if self.t is None or self._u_prev is None:
            raise RuntimeError("propagate: the filter is not initialised (call step first)")
        dt = t - self.t
        if not dt > 0.0:
            raise ValueError(f"EKF step at t = {t!r} s: time must advance (last {self.t!r} s)")
        a, b = model.jacobians(self.x, 0.5 * (self._u_prev + u))
        self.F, self.Q = model.transition(a, b, dt, self._var_u, self._walk)
        self.predict(u=(dt, self._u_prev, u))
        theta = self.x[ITHETA]
        if not abs(theta) < 0.5 * math.pi - PITCH_MARGIN:
            raise PitchSingularityError(
                f"EKF step at t = {t!r} s: pitch estimate {theta!r} rad reached the Euler "
                "singularity (Assumption 1)")
        self.t = t
        self._u_prev = u

    # --------------------------------------------------------------- updates

    def fuse(self, t: float, sensor: model.MeasurementModel, z: NDArray[np.float64],
             R: NDArray[np.float64], args: tuple = ()) -> UpdateRecord:
        """Gate one measurement on its NIS, then fuse it with filterpy's ``update``.

        Parameters
        ----------
        t : float
            Time, s.
        sensor : MeasurementModel
            h, H and the residual (``estimation.model.DEPTH``, ...).
        z : ndarray, shape (m,)
            The measurement.
        R : ndarray, shape (m, m)
            Its noise covariance.
        args : tuple
            Further arguments of ``sensor.h`` and ``sensor.jacobian``.

        Returns
        -------
        UpdateRecord
        """
        H = sensor.jacobian(self.x, *args)
        hx = sensor.h(self.x, *args)
        y = sensor.residual(z, hx)
        S = np.dot(H, np.dot(self.P, H.T)) + R
        # A 1×1 S needs no solve (numpy's costs several µs in checks alone).
        nis = float(y[0] * y[0] / S[0, 0] if len(y) == 1 else y.dot(np.linalg.solve(S, y)))
        accepted = nis <= self._gate[len(y)]
        if accepted:
            # filterpy evaluates H and h at this same x: hand it the gate's.
            self.update(z, lambda _x: H, lambda _x: hx, R=R, residual=sensor.residual)
            if model.wrap_state(self.x):
                self.x_post = self.x.copy()
        return self._record(t, sensor.name, nis, len(y), accepted, float(z[0]))

    def _record(self, t: float, sensor: str, nis: float, dof: int, accepted: bool,
                sample: float) -> UpdateRecord:
        """Count and record one gated update; reset a channel after a run of rejections."""
        rec = UpdateRecord(float(t), sensor, nis, dof, accepted)
        self.records.append(rec)
        if accepted:
            self.counts[sensor]["accepted"] += 1
            self._rejected_run[sensor] = 0
        else:
            self.counts[sensor]["rejected"] += 1
            self._rejected_run[sensor] += 1
            if sensor in _RESETS and self._rejected_run[sensor] >= self.config.reset_after:
                self.reset_channel(sensor, sample)
        return rec

    def reset_channel(self, sensor: str, value: float) -> None:
        """Re-initialise the states a diverged channel observes from its sample.

        ``"depth"``: z := the sample with variance σ_depth², ż and b_a,z back
        to their prior variances. ``"heading"``: ψ := the sample with variance
        σ_ψ², b_g,z back to its prior. Their cross-covariances are zeroed (the
        old correlations described a state that was wrong).

        Parameters
        ----------
        sensor : {"depth", "heading"}
            The channel.
        value : float
            The sample (m or rad).
        """
        if sensor not in _RESETS:
            raise ValueError(f"reset_channel: unknown sensor {sensor!r}")
        observed = _RESETS[sensor][0][0]
        self.x[observed] = value if observed == IZ else wrap_angle(value)
        for i, std in _RESETS[sensor]:
            self.P[i, :] = 0.0
            self.P[:, i] = 0.0
            self.P[i, i] = getattr(self.config, std) ** 2
        self.counts[sensor]["resets"] += 1
        self._rejected_run[sensor] = 0

    def update_depth(self, t: float, depth: float) -> UpdateRecord:
        """Fuse a depth sample (m): h(x) = z, R = σ_depth², gated."""
        return self.fuse(t, DEPTH, np.array([float(depth)]), self._r_depth)

    def update_heading(self, t: float, heading: float) -> UpdateRecord:
        """Fuse a heading sample (rad, any branch): h(x) = ψ, R = σ_ψ², residual wrapped."""
        return self.fuse(t, HEADING, np.array([float(heading)]), self._r_heading)

    def update_tilt(self, t: float, accel: ArrayLike) -> UpdateRecord | None:
        """Fuse the roll and pitch the accelerometer sample f_m (m/s²) reads, unless accelerating.

        Returns None (and counts a skip) when |‖f_m − b̂_a‖ − g| > ``tilt_accel_gate``.
        """
        f = np.asarray(accel, dtype=float)
        c = self.config
        if abs(math.dist(f.tolist(), self.x[IBA].tolist()) - c.gravity) > c.tilt_accel_gate:
            self.counts["tilt"]["skipped"] += 1
            return None
        g_m = model.tilt_jacobian(f)
        r = self._var_a * np.dot(g_m, g_m.T)
        return self.fuse(t, TILT, model.tilt(f), r, args=(c.gravity,))

    # ------------------------------------------------------------------ steps

    def initialize(self, t: float, imu: ImuSample, depth: float | None, mag: float | None) -> None:
        """Initialise x and P from the first samples (see the module docstring)."""
        c = self.config
        g_f = model.tilt_jacobian(imu.accel)
        x = np.zeros(DIM_X)
        p = np.zeros((DIM_X, DIM_X))
        x[IZ] = 0.0 if depth is None else float(depth)
        p[IZ, IZ] = (c.initial_depth_std if depth is None else c.depth_noise) ** 2
        p[IW, IW] = c.initial_heave_rate_std**2
        x[IPHI : ITHETA + 1] = model.tilt(imu.accel)
        x[IPSI] = 0.0 if mag is None else wrap_angle(float(mag))
        p[IPSI, IPSI] = (c.initial_heading_std if mag is None else c.heading_noise) ** 2
        pb = c.initial_accel_bias_std**2
        # Tilt error G (b_a + n), bias error −b_a: their joint covariance.
        p[IPHI : ITHETA + 1, IPHI : ITHETA + 1] = (pb + self._var_a) * np.dot(g_f, g_f.T)
        p[IPHI : ITHETA + 1, IBA] = -pb * g_f
        p[IBA, IPHI : ITHETA + 1] = -pb * g_f.T
        p[IBA, IBA] = pb * np.eye(3)
        p[IBG, IBG] = c.initial_gyro_bias_std**2 * np.eye(3)
        self.x, self.P = x, p
        self.t = float(t)
        self.initialized = True

    def step(
        self,
        t: float,
        imu: ImuSample | None,
        depth: float | None = None,
        mag: float | None = None,
    ) -> Estimate:
        """Advance the filter to ``t``: predict with the IMU, then fuse what was sampled.

        Parameters
        ----------
        t : float
            Time of the samples, s (increasing from call to call).
        imu : ImuSample or None
            The IMU sample at ``t``; None (a missing sample) holds the last one
            over the interval. Required at the first step.
        depth, mag : float or None
            Depth (m) and heading (rad) samples, or None when none is due.

        Returns
        -------
        Estimate

        Raises
        ------
        ValueError
            No IMU sample at the first step, or ``t`` not advancing.
        PitchSingularityError
            The pitch estimate reached ±π/2.
        """
        t = float(t)
        n_records = len(self.records)
        if imu is None:
            if self._u_last is None:
                raise ValueError(f"EKF step at t = {t!r} s: the first step needs an IMU sample")
            u = self._u_last
            imu = ImuSample(u[:3], u[3:])
        else:
            u = np.concatenate((imu.accel, imu.gyro))
        tilt_due = True
        if not self.initialized:
            self.initialize(t, imu, depth, mag)
            # These samples were consumed by the initialisation: fusing them
            # again would count the same information twice.
            depth = mag = None
            tilt_due = False
            self._u_prev = u
        elif self._u_prev is None:
            # Given x0, P0: the state is at t0 (or at this step without t0).
            self._u_prev = u
            if self.t is None:
                self.t = t
            elif t < self.t:
                raise ValueError(f"EKF step at t = {t!r} s: before t0 = {self.t!r} s")
            elif t > self.t:
                self._propagate(t, u)
        else:
            self._propagate(t, u)
        self._u_last = u
        self._n_imu += 1
        if depth is not None:
            self.update_depth(t, depth)
        if mag is not None:
            self.update_heading(t, mag)
        if tilt_due and (self._n_imu - 1) % self._tilt_every == 0:
            self.update_tilt(t, imu.accel)
        return self.estimate(tuple(self.records[n_records:]))

    def estimate(self, updates: tuple[UpdateRecord, ...] = ()) -> Estimate:
        """The current :class:`Estimate`, with ``updates`` (those of the current step) attached."""
        return Estimate(
            math.nan if self.t is None else float(self.t),
            self.x.copy(),
            self.P.copy(),
            None if self._u_last is None else self._u_last[3:].copy(),
            self._var_g,
            updates,
        )
