"""Navigation filter: an extended Kalman filter (filterpy) fusing IMU, depth and heading.

State vector (11), earth frame NED (z down) for z, ż; ZYX Euler angles; body axes
for the biases:

====  =========  =====================================================
 i    name       meaning
====  =========  =====================================================
 0    z          depth of the body origin, m
 1    z_dot      heave rate ż (earth frame), m/s
 2    phi        roll φ, rad (wrapped to (−π, π])
 3    theta      pitch θ, rad
 4    psi        yaw ψ, rad (wrapped to (−π, π])
 5-7  b_a        accelerometer bias, body x, y, z, m/s²
 8-10 b_g        gyro bias, body x, y, z, rad/s
====  =========  =====================================================

x and y (and ẋ, ẏ) are not observable from an IMU, a depth sensor and a compass;
they are **not estimated** and reported as NaN, with :data:`ESTIMATED` as the
mask of the η entries that are. :meth:`Estimate.filled` substitutes values for
them where a consumer needs finite numbers (the controllers evaluate C(ν), D(ν)
on the whole ν even with a depth + yaw mask).

**Prediction**, at every IMU sample, driven by the IMU (the measured specific
force f_m and rate ω_m are inputs, not measurements):

    z̈ = (R(Θ) (f_m − b_a))_z + g        gravity-compensated heave acceleration
    Θ̇ = T(Θ) (ω_m − b_g)                Euler-rate kinematics, eq. (2)
    ḃ_a = w_ba,  ḃ_g = w_bg              bias random walks

integrated by Heun's method (the trapezoidal rule) across the sample interval,
with the previous sample at its start and the current one at its end: second
order, so no half-sample lag builds up in a turn. The transition Jacobian is
F = I + Δt A + Δt²/2 A² with A = ∂ẋ/∂x at the interval's mean input, and
Q = G Σ Gᵀ + Q_b, where G = (Δt I + Δt²/2 A) ∂ẋ/∂u maps the IMU white noise
(per-sample variance ND²/Δt, see :mod:`estimation.sensors`) into the state and
Q_b = σ_bw² Δt I is the bias random walk.

**Updates**, sequential, each at its sensor's own rate with its own R:

* depth: h(x) = z, R = σ_depth²;
* heading (magnetometer): h(x) = ψ, R = σ_ψ², residual wrapped;
* accelerometer tilt, every ``imu_rate / tilt_rate`` IMU samples: the roll and
  pitch that the raw accelerometer reads, z = tilt(f_m), against
  h(x) = tilt(−g R(Θ)ᵀ e_z + b_a), the reading a biased accelerometer at rest
  would give; R = G_f σ_a² G_fᵀ with G_f = ∂tilt/∂f. Keeping b_a inside h (rather
  than subtracting b̂_a from the measurement) puts b_a in H, which is what makes
  the horizontal accelerometer biases observable at all. Used only when
  |‖f_m − b̂_a‖ − g| ≤ ``tilt_accel_gate``: otherwise the vehicle accelerates and
  the accelerometer does not point along gravity.

Every update is gated on the Mahalanobis distance d² = yᵀ S⁻¹ y of its
innovation: above the chi-square quantile of ``gate_probability`` the sample is
rejected and counted, not fused. The NIS d² of every update (fused or not) is
recorded in :attr:`NavigationEKF.records`. After ``reset_after`` consecutive
rejections of the depth or the heading sensor the filter takes that channel as
diverged and re-initialises it from the sample (:meth:`NavigationEKF.reset_channel`);
otherwise a filter that has left its own covariance would reject every later
sample and never recover.

**Observability.** z and ż and b_a,z (through depth, since b_a,z enters the heave
acceleration directly); φ, θ and b_g,x, b_g,y (through tilt); ψ and b_g,z
(through the heading). The horizontal accelerometer biases b_a,x, b_a,y are
indistinguishable from a tilt error while the heading is constant (both tilt
the measured gravity vector the same way); they become observable only when the
vehicle turns, because an earth-fixed tilt error then rotates in body axes while
a body-fixed bias does not. Their variance stays at its prior until then (small
roll/pitch oscillations make them weakly observable through the heave channel).

**Consistency range.** A Monte Carlo test (tests/test_ekf.py) holds NEES and NIS
inside their 95 % bands with true biases drawn from the prior at 0.1 m/s² (≈ 10 mg,
a calibrated MPU-6000) and 0.02 rad/s. With horizontal accelerometer biases of
several tenths of m/s² the filter still converges, but until a turn separates
bias from tilt the heave channel carries the second-order error
(b_a,x² + b_a,y²)/(2g) that no linearisation represents, and NEES exceeds its band.

**Initialisation.** Unless ``x0`` and ``P0`` are given, the first call to
:meth:`NavigationEKF.step` initialises the filter from its measurements (and does
not fuse them a second time): z from the depth sample, ψ from the heading, φ, θ
from the accelerometer tilt with the biases at zero, ż = 0. P0 follows: the tilt
error G_f (b_a + n) is correlated with the bias error −b_a, and P0 carries that
correlation. A sensor without a sample at the first step gets a wide prior
(``initial_depth_std``, ``initial_heading_std``) and is fused later.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from estimation.sensors import ImuSample, SensorConfig
from satsta.angles import wrap_angle
from satsta.kinematics import PITCH_MARGIN, PitchSingularityError

__all__ = [
    "ESTIMATED",
    "STATE_NAMES",
    "EkfConfig",
    "Estimate",
    "NavigationEKF",
    "UpdateRecord",
    "state_error",
]

#: Names of the state entries, in order.
STATE_NAMES: tuple[str, ...] = (
    "z",
    "z_dot",
    "phi",
    "theta",
    "psi",
    "b_ax",
    "b_ay",
    "b_az",
    "b_gx",
    "b_gy",
    "b_gz",
)
DIM_X = len(STATE_NAMES)
IZ, IW, IPHI, ITHETA, IPSI = 0, 1, 2, 3, 4
IBA = slice(5, 8)
IBG = slice(8, 11)
#: Indices of the state entries that are angles (wrapped; errors wrapped too).
ANGLE_STATES = (IPHI, IPSI)
#: η entries the filter estimates: z, φ, θ, ψ (x and y are NaN). The same mask
#: holds for η̇ (ż, φ̇, θ̇, ψ̇).
ESTIMATED = np.array([False, False, True, True, True, True])

_HALF_PI = 0.5 * math.pi
_DIAG = (np.arange(DIM_X), np.arange(DIM_X))
_ETA_IDX = np.array([[IZ], [IPHI], [ITHETA], [IPSI]])  # column: p[_ETA_IDX, _ETA_IDX.T]
_NAN66 = np.full((6, 6), np.nan)
_EYE3 = np.eye(3)
_PI = math.pi


def _wrap(a: float) -> float:
    # Fast path: most angles are already in range, and wrap_angle costs ~10 µs.
    return a if -_PI < a <= _PI else float(wrap_angle(a))


def state_error(x_hat: ArrayLike, x_true: ArrayLike) -> NDArray[np.float64]:
    """x̂ − x with the angle entries (φ, ψ) wrapped to (−π, π].

    Parameters
    ----------
    x_hat, x_true : array_like, shape (..., 11)
        Estimated and true state vectors (any leading shape).

    Returns
    -------
    ndarray, shape (..., 11)
    """
    e = np.asarray(x_hat, dtype=float) - np.asarray(x_true, dtype=float)
    for i in ANGLE_STATES:
        e[..., i] = wrap_angle(e[..., i])
    return e


# --------------------------------------------------------------------------- config


@dataclass(frozen=True)
class EkfConfig:
    """The filter's model of its sensors and its tuning.

    Build it with :meth:`from_sensors` to take the noise figures from the
    ``[sensors]`` table the sensors are simulated with (the filter then "knows"
    its sensors), or give the figures directly.

    Parameters
    ----------
    gravity : float
        g, m/s² (use the vehicle's).
    imu_rate : float
        Nominal IMU rate, Hz; sets the tilt-update decimation.
    gyro_noise_density, accel_noise_density : float
        White-noise densities, rad/s/√Hz and m/s²/√Hz (IMU convention of
        :mod:`estimation.sensors`).
    gyro_bias_random_walk, accel_bias_random_walk : float
        Bias random-walk densities, rad/s/√s and m/s²/√s.
    depth_noise : float
        σ of a depth sample, m.
    heading_noise : float
        σ of a heading sample, rad.
    tilt_rate : float
        Rate of the accelerometer tilt update, Hz (≤ ``imu_rate``; it is made
        an integer divisor of the IMU rate).
    tilt_accel_gate : float
        Largest |‖f − b̂_a‖ − g| (m/s²) at which the tilt update is used.
    gate_probability : float
        Innovation gate: a sample whose NIS exceeds the chi-square quantile of
        this probability (for the update's dimension) is rejected. 1 disables.
    reset_after : int
        Consecutive gate rejections of the depth or the heading sensor after
        which the filter declares that channel diverged and re-initialises it
        from the current sample (see :meth:`NavigationEKF.reset_channel`).
        Without it a filter that has drifted outside its own covariance would
        reject every later sample and never recover. A single outlier never
        triggers it. Tilt is exempt: a long run of rejected tilt samples means
        the vehicle is accelerating, and then not trusting the tilt is right.
    initial_depth_std, initial_heading_std : float
        Prior σ of z (m) and ψ (rad) used when the first step has no depth or
        heading sample.
    initial_heave_rate_std : float
        Prior σ of ż, m/s (ż is initialised to 0).
    initial_accel_bias_std, initial_gyro_bias_std : float
        Prior σ of each bias component (biases initialised to 0). Accelerometer:
        0.2 m/s², the MPU-6000 zero-g offset limits (±50 mg x, y; ±80 mg z) read
        as about 3σ. Gyro: 0.02 rad/s (≈ 1 °/s), what is left after the usual
        at-rest calibration of the ±20 °/s zero-rate offset.
    """

    gravity: float = 9.81
    imu_rate: float = 100.0
    gyro_noise_density: float = math.radians(0.005)
    accel_noise_density: float = 400e-6 * 9.80665
    gyro_bias_random_walk: float = 1.0e-5
    accel_bias_random_walk: float = 1.0e-4
    depth_noise: float = 0.01
    heading_noise: float = math.radians(1.5)
    tilt_rate: float = 20.0
    tilt_accel_gate: float = 0.5
    gate_probability: float = 0.999
    reset_after: int = 20
    initial_depth_std: float = 10.0
    initial_heading_std: float = math.pi
    initial_heave_rate_std: float = 0.1
    initial_accel_bias_std: float = 0.2
    initial_gyro_bias_std: float = 0.02
    where: str = field(default="estimator", compare=False, repr=False)

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "where":
                continue
            key = f"{self.where}.{f.name}"
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise ValueError(f"{key}: expected a number, got {value!r}")
            value = float(value)
            # Every figure here divides something (R, S, a rate), so zero is invalid.
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{key}: must be a positive finite number, got {value}")
            if f.name == "reset_after":
                if value != int(value):
                    raise ValueError(f"{key}: must be a whole number, got {value}")
                object.__setattr__(self, f.name, int(value))
                continue
            object.__setattr__(self, f.name, value)
        if self.tilt_rate > self.imu_rate:
            raise ValueError(
                f"{self.where}.tilt_rate: {self.tilt_rate} Hz exceeds the IMU rate "
                f"({self.imu_rate} Hz)"
            )
        if self.gate_probability > 1.0:
            raise ValueError(
                f"{self.where}.gate_probability: must be in (0, 1], got {self.gate_probability}"
            )

    @classmethod
    def from_sensors(
        cls, sensors: SensorConfig, gravity: float = 9.81, **overrides: Any
    ) -> EkfConfig:
        """A config whose sensor model matches the simulated sensors' figures.

        Parameters
        ----------
        sensors : SensorConfig
            Source of the noise densities, bias random walks, σs and the IMU rate.
        gravity : float
            g, m/s².
        **overrides
            Any other :class:`EkfConfig` field (tuning, priors).

        Returns
        -------
        EkfConfig

        Raises
        ------
        ValueError
            If a figure the filter divides by is zero in ``sensors`` (for
            example a noise-free depth sensor): give a positive value in
            ``overrides`` instead.
        """
        imu = sensors.imu
        base: dict[str, Any] = {
            "gravity": gravity,
            "imu_rate": imu.rate,
            "gyro_noise_density": imu.gyro_noise_density,
            "accel_noise_density": imu.accel_noise_density,
            "gyro_bias_random_walk": imu.gyro_bias_random_walk,
            "accel_bias_random_walk": imu.accel_bias_random_walk,
            "depth_noise": sensors.depth.noise,
            "heading_noise": sensors.magnetometer.heading_noise,
            "tilt_rate": min(cls.tilt_rate, imu.rate),
        }
        base.update(overrides)
        return cls(**base)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, where: str = "estimator") -> EkfConfig:
        """Build a config from a TOML-like table whose keys are the field names.

        Parameters
        ----------
        data : mapping or None
            ``{field: value}``; missing keys take their defaults.
        where : str
            Name of the table in error messages.

        Returns
        -------
        EkfConfig

        Raises
        ------
        ValueError
            For an unknown key or an invalid value, naming ``where.key``.
        """
        data = {} if data is None else data
        known = {f.name for f in fields(cls)} - {"where"}
        for key in data:
            if key not in known:
                raise ValueError(f"{where}.{key}: unknown key; expected one of {sorted(known)}")
        return cls(**dict(data), where=where)


# ----------------------------------------------------------------------- outputs


@dataclass(frozen=True)
class UpdateRecord:
    """One measurement update.

    Attributes
    ----------
    t : float
        Time, s.
    sensor : str
        ``"depth"``, ``"heading"`` or ``"tilt"``.
    nis : float
        Normalised innovation squared yᵀ S⁻¹ y (χ² with ``dof`` degrees of
        freedom when the filter is consistent).
    dof : int
        Dimension of the measurement.
    accepted : bool
        False when the innovation gate rejected the sample (it was not fused).
    """

    t: float
    sensor: str
    nis: float
    dof: int
    accepted: bool


@dataclass(frozen=True)
class Estimate:
    """The filter's output at one instant, in the controller's convention.

    Attributes
    ----------
    t : float
        Time, s.
    eta : ndarray, shape (6,)
        η̂ = [x, y, z, φ, θ, ψ]; x, y are NaN (not estimated, see :data:`ESTIMATED`).
    eta_dot : ndarray, shape (6,)
        η̂̇: [NaN, NaN, ż, φ̇, θ̇, ψ̇] with [φ̇, θ̇, ψ̇] = T(Θ̂)(ω_m − b̂_g) from the
        latest gyro sample.
    eta_cov : ndarray, shape (6, 6)
        Covariance of η̂ (NaN in the x, y rows and columns).
    eta_dot_cov : ndarray, shape (6, 6)
        Covariance of η̂̇, first order: P_żż, and T (P_bg + σ_g² I) Tᵀ for the
        Euler rates (gyro white noise plus bias uncertainty); NaN for x, y.
    x : ndarray, shape (11,)
        Full state, ordered as :data:`STATE_NAMES`.
    P : ndarray, shape (11, 11)
        Full state covariance.
    updates : tuple of UpdateRecord
        The updates made at this step.
    """

    t: float
    eta: NDArray[np.float64]
    eta_dot: NDArray[np.float64]
    eta_cov: NDArray[np.float64]
    eta_dot_cov: NDArray[np.float64]
    x: NDArray[np.float64]
    P: NDArray[np.float64]
    updates: tuple[UpdateRecord, ...] = ()

    def filled(
        self, eta_xy: ArrayLike = (0.0, 0.0), eta_dot_xy: ArrayLike = (0.0, 0.0)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """η̂ and η̂̇ with the not-estimated x, y entries replaced.

        Parameters
        ----------
        eta_xy : array_like, shape (2,)
            Values for x, y (e.g. the reference's, or the plant's if the
            horizontal position is taken from elsewhere).
        eta_dot_xy : array_like, shape (2,)
            Values for ẋ, ẏ.

        Returns
        -------
        (eta, eta_dot) : ndarray, shape (6,) each
            Copies; the estimated entries are unchanged.
        """
        eta = self.eta.copy()
        eta_dot = self.eta_dot.copy()
        eta[:2] = np.asarray(eta_xy, dtype=float)
        eta_dot[:2] = np.asarray(eta_dot_xy, dtype=float)
        return eta, eta_dot


# ------------------------------------------------------------------ the filter


def _tilt(fx: float, fy: float, fz: float) -> tuple[float, float, NDArray[np.float64]]:
    """Roll, pitch of a specific-force reading f, and G = ∂(φ, θ)/∂f (2×3).

    At rest f = −g Rᵀ e_z = g [sin θ, −cos θ sin φ, −cos θ cos φ], hence
    φ = atan2(−f_y, −f_z), θ = atan2(f_x, √(f_y² + f_z²)).
    """
    rho2 = fy * fy + fz * fz
    rho = math.sqrt(rho2)
    n2 = fx * fx + rho2
    g = np.array(
        [
            [0.0, fz / rho2, -fy / rho2],
            [rho / n2, -fx * fy / (rho * n2), -fx * fz / (rho * n2)],
        ]
    )
    return math.atan2(-fy, -fz), math.atan2(fx, rho), g


class NavigationEKF(ExtendedKalmanFilter):
    """Depth / attitude / bias navigation filter on filterpy's ExtendedKalmanFilter.

    The filterpy machinery is used as is: :meth:`predict` (with ``F`` and ``Q``
    set each step and :meth:`predict_x` overridden for the nonlinear
    propagation) and :meth:`update` (with per-sensor H, h and R, and wrapped
    angle residuals). ``x`` is a 1-D array of length 11 (see :data:`STATE_NAMES`).

    Parameters
    ----------
    config : EkfConfig, optional
        Sensor model and tuning.
    x0, P0 : array_like, optional
        Initial state (11,) and covariance (11, 11). Both or neither; without
        them the first :meth:`step` initialises from its measurements.
    t0 : float, optional
        Time of ``x0``; default: the time of the first step.

    Examples
    --------
    >>> ekf = NavigationEKF(EkfConfig.from_sensors(sensor_config))  # doctest: +SKIP
    >>> est = ekf.step(t, imu=sample, depth=z_m, mag=psi_m)  # doctest: +SKIP
    >>> est.eta[2], est.eta[5]  # depth and yaw  # doctest: +SKIP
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
            x0a = np.asarray(x0, dtype=float)
            p0a = np.asarray(P0, dtype=float)
            if x0a.shape != (DIM_X,) or p0a.shape != (DIM_X, DIM_X):
                raise ValueError(f"x0, P0: expected shapes ({DIM_X},), ({DIM_X}, {DIM_X})")
            self.x = x0a.copy()
            self.P = p0a.copy()
        self.t: float | None = None if t0 is None else float(t0)
        self._imu_prev: ImuSample | None = None
        self._imu_last: ImuSample | None = None
        self._n_imu = 0
        self._tilt_every = max(1, round(c.imu_rate / c.tilt_rate))
        # Per-sample white-noise variances of the IMU, ND² · f_s (see sensors).
        self._var_a = c.accel_noise_density**2 * c.imu_rate
        self._var_g = c.gyro_noise_density**2 * c.imu_rate
        self._var_u = np.repeat((self._var_a, self._var_g), 3)
        self._q_bias_rate = np.concatenate(
            (
                np.zeros(5),
                np.full(3, c.accel_bias_random_walk**2),
                np.full(3, c.gyro_bias_random_walk**2),
            )
        )
        self._r_depth = np.array([[c.depth_noise**2]])
        self._r_heading = np.array([[c.heading_noise**2]])
        p = c.gate_probability
        self._gate = {m: (math.inf if p >= 1.0 else float(chi2.ppf(p, m))) for m in (1, 2)}
        self._h_depth = np.zeros((1, DIM_X))
        self._h_depth[0, IZ] = 1.0
        self._h_heading = np.zeros((1, DIM_X))
        self._h_heading[0, IPSI] = 1.0
        self._eye = np.eye(DIM_X)
        #: Every update made so far, in order.
        self.records: list[UpdateRecord] = []
        #: Counts per sensor: accepted (fused), rejected (by the gate), skipped
        #: (tilt not used because the vehicle was accelerating), resets (channel
        #: re-initialised after ``reset_after`` consecutive rejections).
        self.counts: dict[str, dict[str, int]] = {
            s: {"accepted": 0, "rejected": 0, "skipped": 0, "resets": 0}
            for s in ("depth", "heading", "tilt")
        }
        self._rejected_run = {s: 0 for s in self.counts}

    # ------------------------------------------------------------- the model

    def _derivative(
        self, x: NDArray[np.float64], f: NDArray[np.float64], w: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """ẋ(x, u) for u = (f_m, ω_m); biases have zero mean derivative."""
        phi, theta = x[IPHI], x[ITHETA]
        sf, cf = math.sin(phi), math.cos(phi)
        st, ct = math.sin(theta), math.cos(theta)
        fx, fy, fz = f[0] - x[5], f[1] - x[6], f[2] - x[7]
        wx, wy, wz = w[0] - x[8], w[1] - x[9], w[2] - x[10]
        a = sf * wy + cf * wz
        out = np.zeros(DIM_X)
        out[IZ] = x[IW]
        # Third row of R(Θ) is [−sθ, cθ sφ, cθ cφ]: (R f)_z, then + g (NED, z down).
        out[IW] = -st * fx + ct * sf * fy + ct * cf * fz + self.config.gravity
        out[IPHI] = wx + a * st / ct
        out[ITHETA] = cf * wy - sf * wz
        out[IPSI] = a / ct
        return out

    def _jacobians(
        self, x: NDArray[np.float64], f: NDArray[np.float64], w: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """A = ∂ẋ/∂x and B = ∂ẋ/∂u (u = [f_m, ω_m]) at (x, u)."""
        phi, theta = x[IPHI], x[ITHETA]
        sf, cf = math.sin(phi), math.cos(phi)
        st, ct = math.sin(theta), math.cos(theta)
        tt, sec = st / ct, 1.0 / ct
        fx, fy, fz = f[0] - x[5], f[1] - x[6], f[2] - x[7]
        # ω_x enters ẋ only additively, so it has no term in A.
        wy, wz = w[1] - x[9], w[2] - x[10]
        a = sf * wy + cf * wz  # ∂a/∂φ = cf wy − sf wz
        da = cf * wy - sf * wz
        k = (-st, ct * sf, ct * cf)  # Rᵀ e_z, the down axis in body coordinates
        t = ((1.0, sf * tt, cf * tt), (0.0, cf, -sf), (0.0, sf * sec, cf * sec))  # T(Θ)
        big_a = np.zeros((DIM_X, DIM_X))
        big_a[IZ, IW] = 1.0
        big_a[IW, IPHI] = ct * cf * fy - ct * sf * fz
        big_a[IW, ITHETA] = -ct * fx - st * sf * fy - st * cf * fz
        big_a[IW, IBA] = (-k[0], -k[1], -k[2])
        big_a[IPHI, IPHI] = da * tt
        big_a[IPHI, ITHETA] = a * sec * sec
        big_a[ITHETA, IPHI] = -a
        big_a[IPSI, IPHI] = da * sec
        big_a[IPSI, ITHETA] = a * tt * sec
        big_a[IPHI : IPSI + 1, IBG] = -np.array(t)
        big_b = np.zeros((DIM_X, 6))
        big_b[IW, :3] = k
        big_b[IPHI : IPSI + 1, 3:] = t
        return big_a, big_b

    def predict_x(self, u: Any = 0) -> None:
        """Propagate x over one IMU interval by Heun's method (overrides filterpy's).

        Parameters
        ----------
        u : tuple (dt, imu_prev, imu)
            Interval length (s) and the IMU samples at its start and end.
        """
        dt, prev, cur = u
        x = self.x
        k1 = self._derivative(x, prev.accel, prev.gyro)
        k2 = self._derivative(x + dt * k1, cur.accel, cur.gyro)
        x = x + 0.5 * dt * (k1 + k2)
        x[IPHI] = _wrap(x[IPHI])
        x[IPSI] = _wrap(x[IPSI])
        self.x = x

    def propagate(self, t: float, imu: ImuSample) -> None:
        """The prediction step from the filter's time to ``t`` with the IMU sample at ``t``.

        Sets ``F`` and ``Q`` for the interval, then calls filterpy's
        :meth:`predict`, which calls :meth:`predict_x` and P = F P Fᵀ + Q.

        Parameters
        ----------
        t : float
            Time of ``imu``, s.
        imu : ImuSample
            The IMU sample at ``t``.

        Raises
        ------
        ValueError
            If ``t`` does not advance.
        PitchSingularityError
            If the pitch estimate reaches the Euler singularity.
        """
        if self.t is None or self._imu_prev is None:
            raise RuntimeError("propagate: the filter is not initialised (call step first)")
        dt = float(t) - self.t
        if not dt > 0.0:
            raise ValueError(f"EKF step at t = {t!r} s: time must advance (last {self.t!r} s)")
        prev = self._imu_prev
        f_mean = 0.5 * (prev.accel + imu.accel)
        w_mean = 0.5 * (prev.gyro + imu.gyro)
        a, b = self._jacobians(self.x, f_mean, w_mean)
        ad = dt * a
        self.F = self._eye + ad + 0.5 * (ad @ ad)
        g = dt * b + (0.5 * dt) * (ad @ b)
        q = (g * self._var_u) @ g.T
        # Bias random walks: diagonal, σ_bw² Δt.
        q[_DIAG] += dt * self._q_bias_rate
        self.Q = q
        self.predict(u=(dt, prev, imu))
        theta = self.x[ITHETA]
        if not abs(theta) < _HALF_PI - PITCH_MARGIN:
            raise PitchSingularityError(
                f"EKF step at t = {t!r} s: pitch estimate {theta!r} rad reached the Euler "
                "singularity (Assumption 1)"
            )
        self.t = float(t)
        self._imu_prev = imu

    # ------------------------------------------------------------ the updates

    def _gated_update(
        self,
        t: float,
        sensor: str,
        z: NDArray[np.float64],
        hx: NDArray[np.float64],
        h: NDArray[np.float64],
        r: NDArray[np.float64],
        angles: tuple[int, ...],
    ) -> UpdateRecord:
        """Gate on the NIS, then fuse with filterpy's update (H, h(x) precomputed)."""
        y = z - hx
        for i in angles:
            y[i] = _wrap(y[i])
        s = h @ self.P @ h.T + r
        dof = len(z)
        # NIS yᵀ S⁻¹ y in closed form for the 1×1 and 2×2 cases (np.linalg.solve
        # costs more than the whole gate for such sizes).
        if dof == 1:
            nis = float(y[0] * y[0] / s[0, 0])
        else:
            det = s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0]
            nis = float(
                (s[1, 1] * y[0] * y[0] - (s[0, 1] + s[1, 0]) * y[0] * y[1] + s[0, 0] * y[1] * y[1])
                / det
            )
        accepted = nis <= self._gate[dof]
        if accepted:
            # filterpy recomputes S and K; H, h(x) and the wrapped residual are
            # handed in as closures so the model is evaluated once.
            self.update(z, lambda _x: h, lambda _x: hx, R=r, residual=lambda _a, _b: y)
            self.x[IPHI] = _wrap(self.x[IPHI])
            self.x[IPSI] = _wrap(self.x[IPSI])
        rec = UpdateRecord(float(t), sensor, nis, dof, bool(accepted))
        self.counts[sensor]["accepted" if accepted else "rejected"] += 1
        self.records.append(rec)
        if accepted:
            self._rejected_run[sensor] = 0
        else:
            self._rejected_run[sensor] += 1
            if sensor != "tilt" and self._rejected_run[sensor] >= self.config.reset_after:
                self.reset_channel(sensor, float(z[0]))
        return rec

    def reset_channel(self, sensor: str, value: float) -> None:
        """Re-initialise the states a diverged sensor channel observes from its sample.

        ``"depth"``: z := the depth sample with variance σ_depth², the variances
        of ż and b_a,z back to their priors. ``"heading"``: ψ := the heading with
        variance σ_ψ², b_g,z back to its prior. Their cross-covariances are
        zeroed (the old correlations described a state that was wrong).

        Parameters
        ----------
        sensor : {"depth", "heading"}
            The channel.
        value : float
            The sample to re-initialise from (m or rad).
        """
        c = self.config
        if sensor == "depth":
            idx = (IZ, IW, 7)
            var = (c.depth_noise**2, c.initial_heave_rate_std**2, c.initial_accel_bias_std**2)
            self.x[IZ] = value
        elif sensor == "heading":
            idx = (IPSI, 10)
            var = (c.heading_noise**2, c.initial_gyro_bias_std**2)
            self.x[IPSI] = _wrap(value)
        else:
            raise ValueError(f"reset_channel: unknown sensor {sensor!r}")
        for i, v in zip(idx, var, strict=True):
            self.P[i, :] = 0.0
            self.P[:, i] = 0.0
            self.P[i, i] = v
        self.counts[sensor]["resets"] += 1
        self._rejected_run[sensor] = 0

    def update_depth(self, t: float, depth: float) -> UpdateRecord:
        """Fuse a depth sample: h(x) = z, R = σ_depth², gated.

        Parameters
        ----------
        t : float
            Time, s.
        depth : float
            Depth sample, m.

        Returns
        -------
        UpdateRecord
        """
        z = np.array([float(depth)])
        return self._gated_update(
            t, "depth", z, self.x[IZ : IZ + 1].copy(), self._h_depth, self._r_depth, ()
        )

    def update_heading(self, t: float, heading: float) -> UpdateRecord:
        """Fuse a heading sample: h(x) = ψ, R = σ_ψ², residual wrapped, gated.

        Parameters
        ----------
        t : float
            Time, s.
        heading : float
            Heading sample, rad (any branch).

        Returns
        -------
        UpdateRecord
        """
        z = np.array([float(heading)])
        return self._gated_update(
            t, "heading", z, self.x[IPSI : IPSI + 1].copy(), self._h_heading, self._r_heading, (0,)
        )

    def update_tilt(self, t: float, accel: ArrayLike) -> UpdateRecord | None:
        """Fuse the roll and pitch read by the accelerometer, if the vehicle is not accelerating.

        Parameters
        ----------
        t : float
            Time, s.
        accel : array_like, shape (3,)
            Raw accelerometer sample f_m, m/s².

        Returns
        -------
        UpdateRecord or None
            None when skipped because |‖f_m − b̂_a‖ − g| > ``tilt_accel_gate``.
        """
        f = np.asarray(accel, dtype=float)
        x = self.x
        g0 = self.config.gravity
        corrected = f - x[IBA]
        if abs(math.sqrt(corrected @ corrected) - g0) > self.config.tilt_accel_gate:
            self.counts["tilt"]["skipped"] += 1
            return None
        phi_m, theta_m, g_meas = _tilt(f[0], f[1], f[2])
        sf, cf = math.sin(x[IPHI]), math.cos(x[IPHI])
        st, ct = math.sin(x[ITHETA]), math.cos(x[ITHETA])
        # Predicted reading of a biased accelerometer at rest: −g Rᵀ e_z + b_a.
        f_hat = (g0 * st + x[5], -g0 * ct * sf + x[6], -g0 * ct * cf + x[7])
        phi_h, theta_h, g_hat = _tilt(*f_hat)
        df = np.zeros((3, DIM_X))
        df[:, IPHI] = (0.0, -g0 * ct * cf, g0 * ct * sf)
        df[:, ITHETA] = (g0 * ct, g0 * st * sf, g0 * st * cf)
        df[:, IBA] = _EYE3
        h = g_hat @ df
        r = self._var_a * (g_meas @ g_meas.T)
        return self._gated_update(
            t,
            "tilt",
            np.array([phi_m, theta_m]),
            np.array([phi_h, theta_h]),
            h,
            r,
            (0, 1),
        )

    # ------------------------------------------------------------ the step

    def initialize(self, t: float, imu: ImuSample, depth: float | None, mag: float | None) -> None:
        """Initialise x and P from the first samples (see the module docstring).

        Parameters
        ----------
        t : float
            Time of the samples, s.
        imu : ImuSample
            First IMU sample (tilt from its accelerometer).
        depth, mag : float or None
            First depth (m) and heading (rad) samples, if any.
        """
        c = self.config
        f = np.asarray(imu.accel, dtype=float)
        phi, theta, g_f = _tilt(f[0], f[1], f[2])
        x = np.zeros(DIM_X)
        p = np.zeros((DIM_X, DIM_X))
        x[IZ] = 0.0 if depth is None else float(depth)
        p[IZ, IZ] = (c.initial_depth_std if depth is None else c.depth_noise) ** 2
        p[IW, IW] = c.initial_heave_rate_std**2
        x[IPHI], x[ITHETA] = phi, theta
        x[IPSI] = 0.0 if mag is None else _wrap(float(mag))
        p[IPSI, IPSI] = (c.initial_heading_std if mag is None else c.heading_noise) ** 2
        pb = c.initial_accel_bias_std**2
        # Tilt error G (b_a + n), bias error −b_a: the joint covariance.
        tilt = [IPHI, ITHETA]
        p[np.ix_(tilt, tilt)] = (pb + self._var_a) * (g_f @ g_f.T)
        cross = -pb * g_f
        p[np.ix_(tilt, range(5, 8))] = cross
        p[np.ix_(range(5, 8), tilt)] = cross.T
        p[IBA, IBA] = pb * _EYE3
        p[IBG, IBG] = c.initial_gyro_bias_std**2 * np.eye(3)
        self.x = x
        self.P = p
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
            The IMU sample at ``t``. None (a missing sample) holds the last one
            over the interval. Required at the first step.
        depth : float or None
            Depth sample (m), or None when none is due: predict only.
        mag : float or None
            Heading sample (rad), or None.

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
        updates: list[UpdateRecord] = []
        if imu is None:
            if self._imu_last is None:
                raise ValueError(f"EKF step at t = {t!r} s: the first step needs an IMU sample")
            imu = self._imu_last
        imu = ImuSample(np.asarray(imu.accel, dtype=float), np.asarray(imu.gyro, dtype=float))
        tilt_due = True
        if not self.initialized:
            self.initialize(t, imu, depth, mag)
            # These samples were consumed by the initialisation: fusing them
            # again would count the same information twice.
            depth = mag = None
            tilt_due = False
            self._imu_prev = imu
        elif self._imu_prev is None:
            # Given x0/P0: the state is at t0 (or at this step if no t0).
            self._imu_prev = imu
            if self.t is None:
                self.t = float(t)
            elif float(t) > self.t:
                self.propagate(t, imu)
            elif float(t) < self.t:
                raise ValueError(f"EKF step at t = {t!r} s: before t0 = {self.t!r} s")
        else:
            self.propagate(t, imu)
        self._imu_last = imu
        self._n_imu += 1
        if depth is not None:
            updates.append(self.update_depth(t, depth))
        if mag is not None:
            updates.append(self.update_heading(t, mag))
        if tilt_due and (self._n_imu - 1) % self._tilt_every == 0:
            rec = self.update_tilt(t, imu.accel)
            if rec is not None:
                updates.append(rec)
        return self.estimate(tuple(updates))

    def estimate(self, updates: tuple[UpdateRecord, ...] = ()) -> Estimate:
        """The current :class:`Estimate` (η̂, η̂̇ and their covariances).

        Parameters
        ----------
        updates : tuple of UpdateRecord
            Records to attach (those of the current step).

        Returns
        -------
        Estimate
        """
        x = self.x.copy()
        p = self.P.copy()
        phi, theta = x[IPHI], x[ITHETA]
        sf, cf = math.sin(phi), math.cos(phi)
        st, ct = math.sin(theta), math.cos(theta)
        t_mat = np.array(
            [[1.0, sf * st / ct, cf * st / ct], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]]
        )
        nan = math.nan
        eta = np.array([nan, nan, x[IZ], phi, theta, x[IPSI]])
        w = self._imu_last.gyro if self._imu_last is not None else np.zeros(3)
        eta_dot = np.empty(6)
        eta_dot[:2] = nan
        eta_dot[2] = x[IW]
        eta_dot[3:] = t_mat @ (w - x[IBG])
        eta_cov = _NAN66.copy()
        eta_cov[2:, 2:] = p[_ETA_IDX, _ETA_IDX.T]
        eta_dot_cov = _NAN66.copy()
        eta_dot_cov[2:, 2:] = 0.0
        eta_dot_cov[2, 2] = p[IW, IW]
        eta_dot_cov[3:, 3:] = t_mat @ (p[IBG, IBG] + self._var_g * _EYE3) @ t_mat.T
        return Estimate(
            t=float(self.t) if self.t is not None else nan,
            eta=eta,
            eta_dot=eta_dot,
            eta_cov=eta_cov,
            eta_dot_cov=eta_dot_cov,
            x=x,
            P=p,
            updates=updates,
        )
