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
from typing import Any, NamedTuple

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from estimation.sensors import ImuSample, SensorConfig, config_from_mapping
from satsta.conventions import wrap_angle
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
_NA = DIM_X + 12  # columns of the augmented transition [F | G' | E_b]
#: The non-zero entries of A = ∂ẋ/∂x (A is zero below row 4), in the order in
#: which :meth:`NavigationEKF._propagate` lists their values.
_A_ENTRIES = ((0, 1), (1, 2), (1, 3), (1, 5), (1, 6), (1, 7),
              (2, 2), (2, 3), (2, 8), (2, 9), (2, 10), (3, 2), (3, 9), (3, 10),
              (4, 2), (4, 3), (4, 9), (4, 10))
_A_IDX = np.array([i * DIM_X + j for i, j in _A_ENTRIES], dtype=np.intp)
#: [I | S | 0] / 2 (11×23), S the columns 5..10 of I: (I + Δt A)² times it is
#: [(I + Δt A)² | its columns 5..10 | 0] / 2.
_CH = np.zeros((DIM_X, _NA))
_CH[:, :DIM_X] = 0.5 * np.eye(DIM_X)
_CH[5:, DIM_X:17] = 0.5 * np.eye(6)
_EYE = np.eye(DIM_X)
#: Relative change of Δt below which E_b = √Δt is kept: t = k h in floating point
#: makes consecutive intervals differ in their last bits.
_DT_RTOL = 1e-9

#: Flat indices into P of what the block outputs read: the variances of z, ż, φ,
#: θ, ψ, then the 3×3 gyro-bias block P_bg, row-major.
_OUT_IDX = np.array([i * DIM_X + i for i in (IZ, IW, IPHI, ITHETA, IPSI)]
                    + [i * DIM_X + j for i in range(8, 11) for j in range(8, 11)], dtype=np.intp)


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
        return config_from_mapping(cls, data, where)


# ----------------------------------------------------------------------- outputs


class UpdateRecord(NamedTuple):
    """One measurement update (immutable; a named tuple, the cheapest record to build).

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


class Estimate:
    """The filter's output at one instant, in the controller's convention.

    Read-only. Built by :meth:`NavigationEKF.estimate` from copies of x and P;
    η̂, η̂̇, their covariances and σs are computed on first access (the loop
    reads only some of them at every step).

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
    eta_std, eta_dot_std : ndarray, shape (6,)
        1σ of η̂ and η̂̇, the square roots of the diagonals of ``eta_cov`` and
        ``eta_dot_cov`` (a negative rounding of a variance reads as 0; NaN for x, y).
    x : ndarray, shape (11,)
        Full state, ordered as :data:`STATE_NAMES`.
    P : ndarray, shape (11, 11)
        Full state covariance.
    updates : tuple of UpdateRecord
        The updates made at this step.
    """

    __slots__ = (
        "_P",
        "_eta",
        "_eta_cov",
        "_eta_dot",
        "_eta_dot_cov",
        "_rates",
        "_t",
        "_updates",
        "_var_g",
        "_w",
        "_x",
    )

    def __init__(
        self,
        t: float,
        eta: NDArray[np.float64],
        eta_dot: NDArray[np.float64],
        eta_cov: NDArray[np.float64],
        eta_dot_cov: NDArray[np.float64],
        x: NDArray[np.float64],
        P: NDArray[np.float64],
        updates: tuple[UpdateRecord, ...] = (),
    ) -> None:
        self._t, self._x, self._P, self._updates = t, x, P, updates
        self._eta, self._eta_dot = eta, eta_dot
        self._eta_cov, self._eta_dot_cov = eta_cov, eta_dot_cov
        self._w = self._var_g = self._rates = None

    @classmethod
    def _lazy(
        cls, t: float, x: NDArray[np.float64], P: NDArray[np.float64], w: Any,
        var_g: float, updates: tuple[UpdateRecord, ...],
    ) -> Estimate:
        # x, P: the caller's copies; w: the latest gyro sample (3 floats).
        e = object.__new__(cls)
        e._t, e._x, e._P, e._updates, e._w, e._var_g = t, x, P, updates, w, var_g
        e._eta = e._eta_dot = e._eta_cov = e._eta_dot_cov = e._rates = None
        return e

    @property
    def t(self) -> float:
        return self._t

    @property
    def x(self) -> NDArray[np.float64]:
        return self._x

    @property
    def P(self) -> NDArray[np.float64]:
        return self._P

    @property
    def updates(self) -> tuple[UpdateRecord, ...]:
        return self._updates

    def _t_and_rates(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """T(Θ̂) and [ż, φ̇, θ̇, ψ̇] (the expressions of the original eager Estimate)."""
        if self._rates is None:
            x = self._x
            phi, theta = x[IPHI], x[ITHETA]
            sf, cf = math.sin(phi), math.cos(phi)
            st, ct = math.sin(theta), math.cos(theta)
            t_mat = np.array(
                [[1.0, sf * st / ct, cf * st / ct], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]]
            )
            w = np.zeros(3) if self._w is None else np.asarray(self._w, dtype=float)
            self._rates = (t_mat, t_mat @ (w - x[IBG]))
        return self._rates

    @property
    def eta(self) -> NDArray[np.float64]:
        if self._eta is None:
            x = self._x
            self._eta = np.array([math.nan, math.nan, x[IZ], x[IPHI], x[ITHETA], x[IPSI]])
        return self._eta

    @property
    def eta_dot(self) -> NDArray[np.float64]:
        if self._eta_dot is None:
            eta_dot = np.empty(6)
            eta_dot[:2] = math.nan
            eta_dot[2] = self._x[IW]
            eta_dot[3:] = self._t_and_rates()[1]
            self._eta_dot = eta_dot
        return self._eta_dot

    @property
    def eta_cov(self) -> NDArray[np.float64]:
        if self._eta_cov is None:
            eta_cov = _NAN66.copy()
            eta_cov[2:, 2:] = self._P[_ETA_IDX, _ETA_IDX.T]
            self._eta_cov = eta_cov
        return self._eta_cov

    @property
    def eta_dot_cov(self) -> NDArray[np.float64]:
        if self._eta_dot_cov is None:
            p = self._P
            t_mat = self._t_and_rates()[0]
            cov = _NAN66.copy()
            cov[2:, 2:] = 0.0
            cov[2, 2] = p[IW, IW]
            cov[3:, 3:] = t_mat @ (p[IBG, IBG] + self._var_g * _EYE3) @ t_mat.T
            self._eta_dot_cov = cov
        return self._eta_dot_cov

    @property
    def eta_std(self) -> NDArray[np.float64]:
        return np.sqrt(np.maximum(self.eta_cov.diagonal(), 0.0))

    @property
    def eta_dot_std(self) -> NDArray[np.float64]:
        return np.sqrt(np.maximum(self.eta_dot_cov.diagonal(), 0.0))

    def flat(self, fill: float = 0.0) -> list[float]:
        """η̂, η̂̇, σ(η̂), σ(η̂̇) as one list of 24 floats, x and y entries set to ``fill``.

        What the navigation block outputs (:meth:`NavigationEKF.flat` gives the
        same without building an Estimate). Only the diagonals are computed, in
        closed form on floats: equal to ``eta``, ``eta_dot``, ``eta_std`` and
        ``eta_dot_std`` to rounding.
        """
        return _flat(self._x, self._P, self._w, self._var_g, fill)

    def __repr__(self) -> str:
        return f"Estimate(t={self._t!r}, eta={self.eta!r}, eta_dot={self.eta_dot!r})"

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


def _sd(values: tuple[float, ...]) -> list[float]:
    """√ of variances; a negative rounding reads as 0 and NaN stays NaN."""
    try:
        return list(map(math.sqrt, values))  # the usual case: all non-negative or NaN
    except ValueError:
        return [math.sqrt(v) if v > 0.0 else (v if v != v else 0.0) for v in values]


def _flat(
    x: NDArray[np.float64], p: NDArray[np.float64], w: Any, var_g: float | None, fill: float
) -> list[float]:
    """:meth:`Estimate.flat` of the state (x, P) and the latest gyro sample ``w`` (or None)."""
    z, zd, phi, theta, psi, _, _, _, bx, by, bz = x.tolist()
    vz, vw, vphi, vtheta, vpsi, m00, m01, m02, m10, m11, m12, m20, m21, m22 = (
        p.take(_OUT_IDX).tolist()
    )
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    # T(Θ̂) = [[1, t01, t02], [0, cf, −sf], [0, t21, t22]], eq. (2).
    t01, t02, t21, t22 = sf * st / ct, cf * st / ct, sf / ct, cf / ct
    if w is None:
        wx, wy, wz = -bx, -by, -bz
    else:
        wx, wy, wz = w[0] - bx, w[1] - by, w[2] - bz
    # The variances of the Euler rates: diag T (P_bg + σ_g² I) Tᵀ, row by row.
    if var_g is not None:
        m00, m11, m22 = m00 + var_g, m11 + var_g, m22 + var_g
    v0 = (m00 + m01 * t01 + m02 * t02 + t01 * (m10 + m11 * t01 + m12 * t02)
          + t02 * (m20 + m21 * t01 + m22 * t02))
    v1 = cf * (m11 * cf - m12 * sf) - sf * (m21 * cf - m22 * sf)
    v2 = t21 * (m11 * t21 + m12 * t22) + t22 * (m21 * t21 + m22 * t22)
    sz, sw, sphi, stheta, spsi, s0, s1, s2 = _sd((vz, vw, vphi, vtheta, vpsi, v0, v1, v2))
    return [fill, fill, z, phi, theta, psi,
            fill, fill, zd, wx + t01 * wy + t02 * wz, cf * wy - sf * wz, t21 * wy + t22 * wz,
            fill, fill, sz, sphi, stheta, spsi,
            fill, fill, sw, s0, s1, s2]


# ------------------------------------------------------------------ the filter


def _tilt_f(fx: float, fy: float, fz: float) -> tuple[float, float, tuple[float, ...]]:
    """:func:`_tilt` with G as a flat tuple of 6 floats (row-major)."""
    rho2 = fy * fy + fz * fz
    rho = math.sqrt(rho2)
    n2 = fx * fx + rho2
    g = (0.0, fz / rho2, -fy / rho2, rho / n2, -fx * fy / (rho * n2), -fx * fz / (rho * n2))
    return math.atan2(-fy, -fz), math.atan2(fx, rho), g


def _tilt(fx: float, fy: float, fz: float) -> tuple[float, float, NDArray[np.float64]]:
    """Roll, pitch of a specific-force reading f, and G = ∂(φ, θ)/∂f (2×3).

    At rest f = −g Rᵀ e_z = g [sin θ, −cos θ sin φ, −cos θ cos φ], hence
    φ = atan2(−f_y, −f_z), θ = atan2(f_x, √(f_y² + f_z²)).
    """
    phi, theta, g = _tilt_f(fx, fy, fz)
    return phi, theta, np.array(g).reshape(2, 3)


# Flat indices into Haug = [H | −I] (2×13) of the tilt update's non-zero entries
# of H: φ, θ, b_a.
_H_TILT_IDX = np.array([r * (DIM_X + 2) + c for r in (0, 1) for c in (IPHI, ITHETA, 5, 6, 7)])


def _imu_lists(accel: Any, gyro: Any) -> tuple[list[float], list[float]]:
    """An IMU sample's accel and gyro as two lists of 3 floats."""
    return (np.asarray(accel, dtype=float).reshape(3).tolist(),
            np.asarray(gyro, dtype=float).reshape(3).tolist())


def _last_update_attribute(name: str) -> property:
    """filterpy's ``name`` of the last update, built only when something reads or sets it."""
    private = f"_{name}"

    def get(self: NavigationEKF) -> Any:
        self._materialize_update()
        return getattr(self, private)

    def put(self: NavigationEKF, value: Any) -> None:
        self._materialize_update()
        setattr(self, private, value)

    return property(get, put, doc=f"filterpy's ``{name}`` of the last update (built on access).")


class NavigationEKF(ExtendedKalmanFilter):
    """Depth / attitude / bias navigation filter on filterpy's ExtendedKalmanFilter.

    filterpy's filter, with its state variables authoritative: ``x`` (a 1-D
    array of length 11, see :data:`STATE_NAMES`), ``P``, ``F``, ``Q``, ``K``,
    ``y``, ``S``, ``SI``, ``z``, ``x_prior``, ``P_prior``, ``x_post``,
    ``P_post`` hold filterpy's meanings after every predict and update.
    :meth:`predict_x` is overridden for the nonlinear propagation (filterpy's
    documented extension point). The covariance steps are filterpy's equations,
    P = F P Fᵀ + Q and the Joseph-form update
    P = (I − K H) P (I − K H)ᵀ + K R Kᵀ with K = P Hᵀ S⁻¹, evaluated in the
    form that fits each sensor (H = e_iᵀ for depth and heading, five non-zero
    columns for tilt) instead of through filterpy's generic ``update``, whose
    deep copies, generic products and ``linalg.inv`` of a 1×1 S cost several
    times the filter's own arithmetic at 100 Hz; ``S``, ``SI``, ``y``, ``z``
    and ``Q`` are built only when read. tests/test_ekf.py holds both against
    filterpy's own ``predict`` and ``update`` on the same F, Q, H, R.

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
        # The IMU samples at the start of the next interval and the latest one,
        # as (accel, gyro) lists of 3 floats.
        self._u_prev: tuple[list[float], list[float]] | None = None
        self._u_last: tuple[list[float], list[float]] | None = None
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
        p = c.gate_probability
        self._gate = {m: (math.inf if p >= 1.0 else float(chi2.ppf(p, m))) for m in (1, 2)}
        # The prediction's covariance step as one product (see predict):
        # Fa = [F | G' | E_b] (11×23), Pa = blkdiag(P, Σ_u, Q_b / Δt) (23×23), so
        # that Fa Pa Faᵀ = F P Fᵀ + G' Σ_u G'ᵀ + E_b (Q_b / Δt) E_bᵀ with
        # G' = −G = F[:, 5:11] on rows 0-4 (∂ẋ/∂u = −∂ẋ/∂b; its rows 5-10 are
        # zero) and E_b = √Δt on the bias rows, i.e. F P Fᵀ + Q. Fa is built as
        # Ia + (I + Δt A)² CH (see _propagate) with
        # Ia = [I/2 | −I/2 on rows 5-10 | E_b], which takes out the identity
        # rows 5-10 of (I + Δt A)² from G'.
        self._fa = np.zeros((DIM_X, _NA))
        self._fa[:, :DIM_X] = _EYE
        self._ia = np.zeros((DIM_X, _NA))
        self._ia[:, :DIM_X] = 0.5 * _EYE
        self._ia[5:, DIM_X:17] = -0.5 * np.eye(6)
        # The diagonal of E_b in Ia, a strided view: (5, 17), (6, 18), ...
        self._ia_eb = self._ia.reshape(-1)[5 * _NA + 17 :: _NA + 1]
        self._g = np.eye(DIM_X)  # I + Δt A, written on _A_IDX
        self._g_flat = self._g.reshape(-1)
        self._pa = np.zeros((_NA, _NA))
        self._pa[11:17, 11:17] = np.diag(self._var_u)
        self._pa[17:, 17:] = np.diag(self._q_bias_rate[5:])
        self._dt_b = math.nan  # the interval of E_b in Ia (see _DT_RTOL)
        self._fresh = False  # F, Q (in Fa, Pa) are those of the interval just set
        # The Joseph-form products of the updates (see _update_unit, update_tilt):
        # [I | 0] and the rows [e_iᵀ, −1] of M = [I − K H | K] for H = e_iᵀ, and
        # blkdiag(P, R) for the depth and heading R.
        self._m1_eye = np.eye(DIM_X, DIM_X + 1)
        self._m1_row = {i: np.append(_EYE[i], -1.0)[None, :] for i in (IZ, IPSI)}
        self._p1a = {}
        for i, r in ((IZ, c.depth_noise**2), (IPSI, c.heading_noise**2)):
            self._p1a[i] = np.zeros((DIM_X + 1, DIM_X + 1))
            self._p1a[i][DIM_X, DIM_X] = r
        # The tilt update: Haug = [H | −I] (2×13), written in place on the
        # non-zero entries of H, so that [I | 0] − K Haug = [I − K H | K].
        self._haug = np.zeros((2, DIM_X + 2))
        self._haug[:, DIM_X:] = -np.eye(2)
        self._haug_flat = self._haug.reshape(-1)
        self._ht = self._haug[:, :DIM_X].T  # Hᵀ, a view
        self._m2_eye = np.eye(DIM_X, DIM_X + 2)
        self._p2a = np.zeros((DIM_X + 2, DIM_X + 2))
        self._r_depth_f = c.depth_noise**2
        self._r_heading_f = c.heading_noise**2
        self._gravity = c.gravity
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
        """ẋ(x, u) for u = (f_m, ω_m); biases have zero mean derivative.

        The reference form of the model: :meth:`predict_x` evaluates it on floats.
        """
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
        """A = ∂ẋ/∂x and B = ∂ẋ/∂u (u = [f_m, ω_m]) at (x, u).

        The reference form: :meth:`_propagate` writes Δt A from it entry by entry, and
        F and G follow from A and B (tests/test_ekf.py holds them equal).
        """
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

    # ------------------------------------- filterpy results of the last update

    S = _last_update_attribute("S")
    SI = _last_update_attribute("SI")
    y = _last_update_attribute("y")
    z = _last_update_attribute("z")

    # ---------------------------------------------- F and Q of the last interval

    @property
    def F(self) -> NDArray[np.float64]:
        """State transition of the last interval (11×11; set by :meth:`propagate`).

        Read-only while it is the one :meth:`propagate` computed (a copy: an
        in-place edit would be lost); assign ``F`` to replace it.
        """
        if self._fresh:
            f = self._fa[:, :DIM_X].copy()
            f.flags.writeable = False
            return f
        return self._F

    @F.setter
    def F(self, value: Any) -> None:
        self._materialize_fq()
        self._F = value

    @property
    def Q(self) -> NDArray[np.float64]:
        """Process noise of the last interval, G Σ_u Gᵀ + Q_b (computed on access)."""
        if self._fresh:
            g = self._fa[:, DIM_X:17]
            q = (g * self._var_u) @ g.T
            q[_DIAG] += self._dt_b * self._q_bias_rate
            q.flags.writeable = False  # as F: computed on access, assign Q to replace it
            return q
        return self._Q

    @Q.setter
    def Q(self, value: Any) -> None:
        self._materialize_fq()
        self._Q = value

    def _materialize_fq(self) -> None:
        # Before F or Q is set by hand: freeze the other one at its current value.
        if getattr(self, "_fresh", False):
            f, q = self.F, self.Q
            self._fresh = False
            self._F, self._Q = np.array(f), np.array(q)  # writable, as assigned ones

    def predict(self, u: Any = 0) -> None:
        """filterpy's predict: :meth:`predict_x`, then P = F P Fᵀ + Q, then the prior saved.

        After :meth:`propagate` has set F and Q for the interval, P = F P Fᵀ + Q
        is evaluated as the single product Fa Pa Faᵀ (see ``__init__``), equal
        to it to rounding; otherwise filterpy's own predict runs.
        """
        if not self._fresh:
            super().predict(u)
            return
        self.predict_x(u)
        pa = self._pa
        pa[:DIM_X, :DIM_X] = self.P
        fa = self._fa
        self.P = fa.dot(pa).dot(fa.T)
        # The filter never writes x or P in place (reset_channel copies first),
        # so the prior can share them.
        self.x_prior = self.x
        self.P_prior = self.P

    def predict_x(self, u: Any = 0) -> None:
        """Propagate x over one IMU interval by Heun's method (overrides filterpy's).

        Parameters
        ----------
        u : tuple (dt, imu_prev, imu) or (dt, imu_prev, imu, at_x)
            Interval length (s) and the IMU samples at its start and end; the
            samples may also be given as (accel, gyro) lists of floats.
            :meth:`_propagate` adds ``at_x = (x.tolist(), sin φ, cos φ, sin θ,
            cos θ)``, which it has computed already.
        """
        if len(u) == 4:
            dt, (pf, pw), (cf_, cw), (x, sf, cf, st, ct) = u
        else:
            dt, prev, cur = u
            pf, pw = (prev.accel, prev.gyro) if isinstance(prev, ImuSample) else prev
            cf_, cw = (cur.accel, cur.gyro) if isinstance(cur, ImuSample) else cur
            if isinstance(pf, np.ndarray):
                pf, pw = pf.tolist(), pw.tolist()
            if isinstance(cf_, np.ndarray):
                cf_, cw = cf_.tolist(), cw.tolist()
            x = self.x.tolist()
            sf, cf = math.sin(x[IPHI]), math.cos(x[IPHI])
            st, ct = math.sin(x[ITHETA]), math.cos(x[ITHETA])
        g0 = self._gravity
        # ẋ(x, u) on floats, the operations of _derivative in its order (bit-identical).
        z, w, phi, theta, psi, bax, bay, baz, bgx, bgy, bgz = x
        fx, fy, fz = pf[0] - bax, pf[1] - bay, pf[2] - baz
        wx, wy, wz = pw[0] - bgx, pw[1] - bgy, pw[2] - bgz
        a = sf * wy + cf * wz
        k1w, k1phi = -st * fx + ct * sf * fy + ct * cf * fz + g0, wx + a * st / ct
        k1theta, k1psi = cf * wy - sf * wz, a / ct
        # x + dt k1 (the biases have zero derivative).
        w2, phi2, theta2 = w + dt * k1w, phi + dt * k1phi, theta + dt * k1theta
        sf, cf = math.sin(phi2), math.cos(phi2)
        st, ct = math.sin(theta2), math.cos(theta2)
        fx, fy, fz = cf_[0] - bax, cf_[1] - bay, cf_[2] - baz
        wx, wy, wz = cw[0] - bgx, cw[1] - bgy, cw[2] - bgz
        a = sf * wy + cf * wz
        h = 0.5 * dt
        phi = phi + h * (k1phi + (wx + a * st / ct))
        psi = psi + h * (k1psi + a / ct)
        self.x = np.array((
            z + h * (w + w2),
            w + h * (k1w + (-st * fx + ct * sf * fy + ct * cf * fz + g0)),
            phi if -_PI < phi <= _PI else _wrap(phi),
            theta + h * (k1theta + (cf * wy - sf * wz)),
            psi if -_PI < psi <= _PI else _wrap(psi),
            bax, bay, baz, bgx, bgy, bgz,
        ))

    def propagate(self, t: float, imu: ImuSample) -> None:
        """The prediction step from the filter's time to ``t`` with the IMU sample at ``t``.

        Sets ``F`` and ``Q`` for the interval, then calls :meth:`predict`, which
        calls :meth:`predict_x` and P = F P Fᵀ + Q.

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
        self._propagate(float(t), *_imu_lists(imu.accel, imu.gyro))

    def _propagate(self, t: float, cf_: list[float], cw: list[float]) -> None:
        """:meth:`propagate` on an IMU sample given as (accel, gyro) lists of floats."""
        if self.t is None or self._u_prev is None:
            raise RuntimeError("propagate: the filter is not initialised (call step first)")
        dt = t - self.t
        if not dt > 0.0:
            raise ValueError(f"EKF step at t = {t!r} s: time must advance (last {self.t!r} s)")
        pf, pw = self._u_prev
        # A = ∂ẋ/∂x at x and the interval's mean input, as in _jacobians, and
        # F = I + Δt A + Δt²/2 A² = (I + (I + Δt A)²) / 2, G' = F[:, 5:11] =
        # −(Δt B + Δt²/2 A B) on rows 0-4: with I + Δt A written on A's
        # non-zero entries, Fa = [F | G' | E_b] = Ia + (I + Δt A)² CH.
        x = self.x.tolist()
        phi, theta = x[IPHI], x[ITHETA]
        sf, cf = math.sin(phi), math.cos(phi)
        st, ct = math.sin(theta), math.cos(theta)
        tt, sec = st / ct, 1.0 / ct
        fx = 0.5 * (pf[0] + cf_[0]) - x[5]
        fy = 0.5 * (pf[1] + cf_[1]) - x[6]
        fz = 0.5 * (pf[2] + cf_[2]) - x[7]
        wy = 0.5 * (pw[1] + cw[1]) - x[9]
        wz = 0.5 * (pw[2] + cw[2]) - x[10]
        a = sf * wy + cf * wz
        da = cf * wy - sf * wz
        ha, hs, hc = dt * a, dt * sf, dt * cf
        # Δt A entry by entry: row 1 the heave channel (−k on b_a), rows 2-4 the
        # Euler rates (−T(Θ) on b_g); the (2, 2) entry on the diagonal of I.
        self._g_flat[_A_IDX] = (
            dt,
            ct * (hc * fy - hs * fz), -dt * (ct * fx + st * (sf * fy + cf * fz)),
            dt * st, -ct * hs, -ct * hc,
            1.0 + dt * (da * tt), ha * sec * sec, -dt, -hs * tt, -hc * tt,
            -ha, -hc, hs,
            dt * (da * sec), ha * tt * sec, -hs * sec, -hc * sec,
        )
        if not abs(dt - self._dt_b) <= _DT_RTOL * dt:
            self._ia_eb[:] = math.sqrt(dt)
            self._dt_b = dt
        g = self._g
        self._fa = self._ia + g.dot(g).dot(_CH)
        self._fresh = True
        self.predict(u=(dt, (pf, pw), (cf_, cw), (x, sf, cf, st, ct)))
        theta = self.x.item(ITHETA)
        if not abs(theta) < _HALF_PI - PITCH_MARGIN:
            raise PitchSingularityError(
                f"EKF step at t = {t!r} s: pitch estimate {theta!r} rad reached the Euler "
                "singularity (Assumption 1)"
            )
        self.t = t
        self._u_prev = (cf_, cw)

    # ------------------------------------------------------------ the updates

    def _record(
        self, t: float, sensor: str, nis: float, dof: int, accepted: bool, z0: float
    ) -> UpdateRecord:
        """Count and record one gated update; reset a channel after a run of rejections."""
        rec = UpdateRecord(float(t), sensor, nis, dof, accepted)
        self.records.append(rec)
        if accepted:
            self.counts[sensor]["accepted"] += 1
            self._rejected_run[sensor] = 0
        else:
            self.counts[sensor]["rejected"] += 1
            run = self._rejected_run[sensor] = self._rejected_run[sensor] + 1
            if sensor != "tilt" and run >= self.config.reset_after:
                self.reset_channel(sensor, z0)
        return rec

    def _wrap_x(self) -> None:
        # Keep φ, ψ in (−π, π] after an update (x is a fresh array here).
        x = self.x
        phi, psi = x.item(IPHI), x.item(IPSI)
        if not -_PI < phi <= _PI:
            x[IPHI] = _wrap(phi)
        if not -_PI < psi <= _PI:
            x[IPSI] = _wrap(psi)

    def _set_update_results(self, z: Any, y: Any, s: Any, si: Any) -> None:
        # filterpy's bookkeeping after an update; S, SI, y, z built on access
        # (floats for a scalar update, nested sequences for the tilt update).
        self._pending = (z, y, s, si)
        self.x_post = self.x
        self.P_post = self.P
        self._log_likelihood = None
        self._likelihood = None
        self._mahalanobis = None

    def _materialize_update(self) -> None:
        pending = self.__dict__.get("_pending")
        if pending is None:
            return
        self._pending = None
        z, y, s, si = pending
        if np.ndim(s) == 0:
            self._z, self._y = np.array([z]), np.array([y])
            self._S, self._SI = np.array([[s]]), np.array([[si]])
        else:
            self._z, self._y = np.array(z), np.array(y)
            self._S, self._SI = np.array(s), np.array(si)

    def _update_scalar(
        self, t: float, sensor: str, z: float, i: int, r: float, angle: bool
    ) -> UpdateRecord:
        """Gate on the NIS, then fuse a measurement of one state, h(x) = x[i], H = e_iᵀ.

        P Hᵀ is column i of P and S = H P Hᵀ + R is the scalar P_ii + r, so the
        gate's NIS y² / S and S⁻¹ = 1 / S need no matrix inversion.
        """
        y = z - self.x.item(i)
        if angle:
            y = _wrap(y)
        s = self.P.item(i, i) + r
        nis = y * y / s
        accepted = nis <= self._gate[1]
        if accepted:
            self._update_unit(i, z, y, s, r)
        return self._record(t, sensor, nis, 1, accepted, z)

    def _update_unit(self, i: int, z: float, y: float, s: float, r: float) -> None:
        """filterpy's update for H = e_iᵀ, the same equations without the generic products.

        P Hᵀ is column i of P and H P Hᵀ + R is P_ii + r; K = P Hᵀ S⁻¹,
        x += K y, and the Joseph form P = (I − K H) P (I − K H)ᵀ + K R Kᵀ as
        the single product M blkdiag(P, R) Mᵀ with M = [I − K H | K] (11×12):
        M is [I | 0] − K [e_iᵀ, −1], one outer product.
        """
        p = self.P
        si = 1.0 / s
        kv = p[:, i] * si
        k = kv[:, None]
        self.K = k
        self.x = self.x + kv * y
        m = self._m1_eye - k.dot(self._m1_row[i])
        pa = self._p1a[i]
        pa[:DIM_X, :DIM_X] = p
        self.P = m.dot(pa).dot(m.T)
        self._wrap_x()
        self._set_update_results(z, y, s, si)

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
        # Copies, never writes in place: the prior, posterior and the last
        # Estimate may share the arrays.
        self.x = self.x.copy()
        self.P = self.P.copy()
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
        return self._update_scalar(t, "depth", float(depth), IZ, self._r_depth_f, False)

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
        return self._update_scalar(t, "heading", float(heading), IPSI, self._r_heading_f, True)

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
        f0, f1, f2 = accel if type(accel) is list else np.asarray(accel, dtype=float).tolist()
        x = self.x.tolist()
        g0 = self._gravity
        cx, cy, cz = f0 - x[5], f1 - x[6], f2 - x[7]
        if abs(math.sqrt(cx * cx + cy * cy + cz * cz) - g0) > self.config.tilt_accel_gate:
            self.counts["tilt"]["skipped"] += 1
            return None
        phi_m, theta_m, gm = _tilt_f(f0, f1, f2)
        sf, cf = math.sin(x[IPHI]), math.cos(x[IPHI])
        st, ct = math.sin(x[ITHETA]), math.cos(x[ITHETA])
        # Predicted reading of a biased accelerometer at rest: −g Rᵀ e_z + b_a.
        phi_h, theta_h, gh = _tilt_f(g0 * st + x[5], -g0 * ct * sf + x[6], -g0 * ct * cf + x[7])
        # H = G_hat ∂f̂/∂x: the φ and θ columns, and G_hat itself on b_a; written
        # into Haug = [H | −I] on its non-zero entries.
        d_phi = (0.0, -g0 * ct * cf, g0 * ct * sf)
        d_theta = (g0 * ct, g0 * st * sf, g0 * st * cf)
        self._haug_flat[_H_TILT_IDX] = (
            gh[0] * d_phi[0] + gh[1] * d_phi[1] + gh[2] * d_phi[2],
            gh[0] * d_theta[0] + gh[1] * d_theta[1] + gh[2] * d_theta[2],
            gh[0], gh[1], gh[2],
            gh[3] * d_phi[0] + gh[4] * d_phi[1] + gh[5] * d_phi[2],
            gh[3] * d_theta[0] + gh[4] * d_theta[1] + gh[5] * d_theta[2],
            gh[3], gh[4], gh[5],
        )
        # R = σ_a² G_m G_mᵀ.
        va = self._var_a
        r00 = va * (gm[0] * gm[0] + gm[1] * gm[1] + gm[2] * gm[2])
        r01 = va * (gm[0] * gm[3] + gm[1] * gm[4] + gm[2] * gm[5])
        r11 = va * (gm[3] * gm[3] + gm[4] * gm[4] + gm[5] * gm[5])
        y0, y1 = _wrap(phi_m - phi_h), _wrap(theta_m - theta_h)
        # The gate: S = H P Hᵀ + R and the NIS yᵀ S⁻¹ y in closed form.
        ht = self._ht
        pht = self.P.dot(ht)
        (a00, a01), (a10, a11) = ht.T.dot(pht).tolist()
        s00, s01, s10, s11 = a00 + r00, a01 + r01, a10 + r01, a11 + r11
        det = s00 * s11 - s01 * s10
        nis = (s11 * y0 * y0 - (s01 + s10) * y0 * y1 + s00 * y1 * y1) / det
        accepted = nis <= self._gate[2]
        if accepted:
            # filterpy's update on the gate's S⁻¹ (2×2, closed form) and P Hᵀ;
            # the Joseph form as M blkdiag(P, R) Mᵀ, M = [I − K H | K] (see
            # _update_unit).
            si = [[s11 / det, -s01 / det], [-s10 / det, s00 / det]]
            k = pht.dot(np.array(si))
            self.K = k
            self.x = self.x + k.dot((y0, y1))
            m = self._m2_eye - k.dot(self._haug)
            pa = self._p2a
            pa[:DIM_X, :DIM_X] = self.P
            pa[DIM_X:, DIM_X:] = ((r00, r01), (r01, r11))
            self.P = m.dot(pa).dot(m.T)
            self._wrap_x()
            self._set_update_results(
                (phi_m, theta_m), (y0, y1), ((s00, s01), (s10, s11)), si
            )
        return self._record(t, "tilt", nis, 2, accepted, phi_m)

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

    def advance(
        self,
        t: float,
        accel: list[float] | None,
        gyro: list[float] | None,
        depth: float | None = None,
        mag: float | None = None,
    ) -> None:
        """:meth:`step` on floats, without building the :class:`Estimate` (the loop's form).

        The result is read from the filter: ``x``, ``P``, :meth:`flat`,
        :attr:`records`. Raises as :meth:`step` does.

        Parameters
        ----------
        t : float
            Time of the samples, s (increasing from call to call).
        accel, gyro : list of 3 float, or None
            The IMU sample at ``t`` (e.g. an array's ``tolist()``); None holds
            the last sample over the interval. The filter keeps them for the
            next interval, so they are copied (a caller may reuse its lists).
        depth, mag : float or None
            Depth (m) and heading (rad) samples, or None.
        """
        t = float(t)
        if accel is not None and gyro is not None:
            accel, gyro = list(accel), list(gyro)
        if accel is None or gyro is None:
            if self._u_last is None:
                raise ValueError(f"EKF step at t = {t!r} s: the first step needs an IMU sample")
            accel, gyro = self._u_last
        tilt_due = True
        if not self.initialized:
            self.initialize(t, ImuSample(np.array(accel), np.array(gyro)), depth, mag)
            # These samples were consumed by the initialisation: fusing them
            # again would count the same information twice.
            depth = mag = None
            tilt_due = False
            self._u_prev = (accel, gyro)
        elif self._u_prev is None:
            # Given x0/P0: the state is at t0 (or at this step if no t0).
            self._u_prev = (accel, gyro)
            if self.t is None:
                self.t = t
            elif t > self.t:
                self._propagate(t, accel, gyro)
            elif t < self.t:
                raise ValueError(f"EKF step at t = {t!r} s: before t0 = {self.t!r} s")
        else:
            self._propagate(t, accel, gyro)
        self._u_last = (accel, gyro)
        self._n_imu += 1
        if depth is not None:
            self.update_depth(t, depth)
        if mag is not None:
            self.update_heading(t, mag)
        if tilt_due and (self._n_imu - 1) % self._tilt_every == 0:
            self.update_tilt(t, accel)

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
        n = len(self.records)
        if imu is None:
            self.advance(t, None, None, depth, mag)
        else:
            self.advance(t, *_imu_lists(imu.accel, imu.gyro), depth, mag)
        return self.estimate(tuple(self.records[n:]))

    def flat(self, fill: float = 0.0) -> list[float]:
        """:meth:`Estimate.flat` of the current state, without building the Estimate.

        Parameters
        ----------
        fill : float
            Value of the not-estimated x, y entries.

        Returns
        -------
        list of 24 float
            η̂, η̂̇, σ(η̂), σ(η̂̇).
        """
        w = None if self._u_last is None else self._u_last[1]
        return _flat(self.x, self.P, w, self._var_g, fill)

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
        # Copies: the filter replaces x and P rather than writing them, but a
        # caller may write into its own state. The rest is computed on access.
        return Estimate._lazy(
            float(self.t) if self.t is not None else math.nan,
            self.x.copy(),
            self.P.copy(),
            None if self._u_last is None else self._u_last[1],
            self._var_g,
            updates,
        )
