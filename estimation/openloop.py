"""Open-loop evaluation of the navigation filter against a known, prescribed motion.

The vehicle is made to follow a smooth motion given in closed form (no dynamics,
no controller): depth and yaw from a :class:`satsta.trajectory.Trajectory` (for
example minimum-jerk moves) plus small sinusoidal roll and pitch. Everything the
sensors read is derived from it analytically and consistently:

* Θ̇, Θ̈ in closed form; ω = T(Θ)⁻¹ Θ̇ and ω̇ by differentiating that product;
* a_earth = [ẍ, ÿ, z̈]; ν₁ = Rᵀ η̇₁ and ν̇₁ = Rᵀ a_earth − ω × ν₁;
* f_b = Rᵀ (a_earth − g e_z), which equals the specific force of
  :func:`satsta.plant.ideal_sensors` on (η, ν, ν̇) (tests/test_ekf.py holds the
  two equal: this one is an independent derivation, vectorised over time).

All of it is vectorised over time. The module then samples the sensors, runs
:class:`estimation.ekf.NavigationEKF` step by step, and computes NEES against the
true state. Used by the tests and the benchmark; a co-simulation replaces the
prescribed motion by the plant.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from estimation.config import EkfConfig, SensorConfig
from estimation.ekf import NavigationEKF
from estimation.estimate import UpdateRecord
from estimation.model import DIM_X, state_error
from estimation.sensors import MeasurementSeries, SensorSuite
from satsta.trajectory import Trajectory

__all__ = [
    "FilterRun",
    "Motion",
    "measure",
    "nees",
    "prescribed_motion",
    "run_filter",
    "true_states",
]


@dataclass(frozen=True)
class Motion:
    """A prescribed motion sampled at times ``t`` and the ideal sensor signals it gives.

    Attributes
    ----------
    t : ndarray, shape (n,)
    eta, eta_dot, eta_ddot : ndarray, shape (n, 6)
        η and its first two time derivatives.
    nu, nu_dot : ndarray, shape (n, 6)
        Body velocity ν = J(η)⁻¹ η̇ and its derivative.
    specific_force, angular_rate : ndarray, shape (n, 3)
        Ideal f_b (m/s²) and ω (rad/s).
    gravity : float
        g used for f_b, m/s².
    """

    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    eta_dot: NDArray[np.float64]
    eta_ddot: NDArray[np.float64]
    nu: NDArray[np.float64]
    nu_dot: NDArray[np.float64]
    specific_force: NDArray[np.float64]
    angular_rate: NDArray[np.float64]
    gravity: float


def _sinusoid(
    t: NDArray[np.float64], spec: Sequence[float]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    amp, freq, phase = (float(v) for v in spec)
    w = 2.0 * np.pi * freq
    arg = w * t + phase
    return amp * np.sin(arg), amp * w * np.cos(arg), -amp * w * w * np.sin(arg)


def _rotations(phi: NDArray, theta: NDArray, psi: NDArray) -> NDArray[np.float64]:
    """R(Θ) = Rz Ry Rx for arrays of angles, shape (n, 3, 3) (as satsta.kinematics.rotation)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    r = np.empty((*np.shape(phi), 3, 3))
    r[..., 0, 0] = cp * ct
    r[..., 0, 1] = -sp * cf + cp * st * sf
    r[..., 0, 2] = sp * sf + cp * cf * st
    r[..., 1, 0] = sp * ct
    r[..., 1, 1] = cp * cf + sf * st * sp
    r[..., 1, 2] = -cp * sf + st * sp * cf
    r[..., 2, 0] = -st
    r[..., 2, 1] = ct * sf
    r[..., 2, 2] = ct * cf
    return r


def prescribed_motion(
    t: ArrayLike,
    trajectory: Trajectory,
    roll: Sequence[float] = (0.0, 0.0, 0.0),
    pitch: Sequence[float] = (0.0, 0.0, 0.0),
    gravity: float = 9.81,
) -> Motion:
    """The motion η(t) = trajectory(t) with sinusoidal roll and pitch added.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s.
    trajectory : Trajectory
        Gives x, y, z, ψ (and any φ, θ moves) with their derivatives.
    roll, pitch : (amplitude rad, frequency Hz, phase rad)
        Sinusoids added to φ and θ.
    gravity : float
        g, m/s².

    Returns
    -------
    Motion
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    eta, deta, ddeta = (a.copy() for a in trajectory.evaluate(t))
    for i, spec in ((3, roll), (4, pitch)):
        s, ds, dds = _sinusoid(t, spec)
        eta[:, i] += s
        deta[:, i] += ds
        ddeta[:, i] += dds
    phi, theta, psi = eta[:, 3], eta[:, 4], eta[:, 5]
    dphi, dtheta, dpsi = deta[:, 3], deta[:, 4], deta[:, 5]
    ddphi, ddtheta, ddpsi = ddeta[:, 3], ddeta[:, 4], ddeta[:, 5]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    # ω = T(Θ)⁻¹ Θ̇ with T⁻¹ = [[1, 0, −sθ], [0, cφ, cθ sφ], [0, −sφ, cθ cφ]].
    omega = np.stack(
        [
            dphi - st * dpsi,
            cf * dtheta + ct * sf * dpsi,
            -sf * dtheta + ct * cf * dpsi,
        ],
        axis=1,
    )
    omega_dot = np.stack(
        [
            ddphi - ct * dtheta * dpsi - st * ddpsi,
            -sf * dphi * dtheta
            + cf * ddtheta
            - st * sf * dtheta * dpsi
            + ct * cf * dphi * dpsi
            + ct * sf * ddpsi,
            -cf * dphi * dtheta
            - sf * ddtheta
            - st * cf * dtheta * dpsi
            - ct * sf * dphi * dpsi
            + ct * cf * ddpsi,
        ],
        axis=1,
    )
    r = _rotations(phi, theta, psi)
    rt = np.swapaxes(r, -1, -2)
    v_lin = np.einsum("nij,nj->ni", rt, deta[:, :3])
    a_body = np.einsum("nij,nj->ni", rt, ddeta[:, :3])
    nu = np.concatenate([v_lin, omega], axis=1)
    nu_dot = np.concatenate([a_body - np.cross(omega, v_lin), omega_dot], axis=1)
    # f_b = Rᵀ a − g Rᵀ e_z; Rᵀ e_z is the third row of R.
    f_b = a_body - gravity * r[:, 2, :]
    return Motion(t, eta, deta, ddeta, nu, nu_dot, f_b, omega, float(gravity))


def measure(
    motion: Motion, sensors: SensorConfig, seed: int | np.random.SeedSequence
) -> MeasurementSeries:
    """Sample the sensor suite along a motion sampled at the IMU times.

    Parameters
    ----------
    motion : Motion
        Sampled at t = k / imu_rate.
    sensors : SensorConfig
        Figures.
    seed : int or SeedSequence
        Root seed of the suite.

    Returns
    -------
    MeasurementSeries
    """
    suite = SensorSuite(sensors, seed)
    return suite.sample_series(
        motion.t,
        motion.eta[:, 2],
        motion.specific_force,
        motion.angular_rate,
        motion.eta[:, 5],
    )


def true_states(motion: Motion, series: MeasurementSeries) -> NDArray[np.float64]:
    """The true filter state at each sample.

    Parameters
    ----------
    motion : Motion
        The truth.
    series : MeasurementSeries
        Supplies the true IMU biases (constant plus random walk).

    Returns
    -------
    ndarray, shape (n, 11)
        [z, ż, φ, θ, ψ, b_a (3), b_g (3)], ψ unwrapped as in ``motion``.
    """
    x = np.empty((len(motion.t), DIM_X))
    x[:, 0] = motion.eta[:, 2]
    x[:, 1] = motion.eta_dot[:, 2]
    x[:, 2:5] = motion.eta[:, 3:6]
    x[:, 5:8] = series.imu.accel_bias
    x[:, 8:11] = series.imu.gyro_bias
    return x


@dataclass(frozen=True)
class FilterRun:
    """The filter's outputs along a measurement series.

    Row i holds the estimate the filter hands out at step i: at an epoch the
    estimate of t[i], between epochs the last epoch's (``epoch`` tells which;
    compare with the truth at the epochs).

    Attributes
    ----------
    t : ndarray, shape (n,)
    x : ndarray, shape (n, 11)
        Posterior state at each step.
    P : ndarray, shape (n, 11, 11)
        Posterior covariance.
    eta, eta_dot : ndarray, shape (n, 6)
        η̂ and η̂̇ (NaN for x, y).
    records : list of UpdateRecord
        All updates.
    counts : dict
        Accepted / rejected / skipped counts per sensor.
    epoch : ndarray of bool, shape (n,)
        True where step i was an epoch, so that row i is the estimate of t[i].
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    P: NDArray[np.float64]
    eta: NDArray[np.float64]
    eta_dot: NDArray[np.float64]
    records: list[UpdateRecord]
    counts: dict[str, dict[str, int]]
    epoch: NDArray[np.bool_]

    def nis(self, sensor: str) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray]:
        """The NIS of every update of one sensor.

        Parameters
        ----------
        sensor : {"depth", "heading", "tilt"}

        Returns
        -------
        (t, nis, accepted) : ndarray, shape (m,) each
        """
        rows = [r for r in self.records if r.sensor == sensor]
        return (
            np.array([r.t for r in rows]),
            np.array([r.nis for r in rows]),
            np.array([r.accepted for r in rows], dtype=bool),
        )


def run_filter(
    series: MeasurementSeries,
    config: EkfConfig,
    x0: ArrayLike | None = None,
    P0: ArrayLike | None = None,
) -> FilterRun:
    """Run a fresh :class:`NavigationEKF` over a measurement series, one step per row.

    The filter steps at its epochs (:mod:`estimation.ekf`); every row records
    the estimate it hands out at that step.

    Parameters
    ----------
    series : MeasurementSeries
        Measurements (NaN depth / heading: no sample at that step).
    config : EkfConfig
        Filter configuration.
    x0, P0 : array_like, optional
        Initial state; default: initialise from the first samples.

    Returns
    -------
    FilterRun
    """
    ekf = NavigationEKF(config, x0=x0, P0=P0)
    n = len(series)
    xs = np.empty((n, DIM_X))
    ps = np.empty((n, DIM_X, DIM_X))
    eta = np.empty((n, 6))
    eta_dot = np.empty((n, 6))
    epoch = np.zeros(n, dtype=bool)
    for i in range(n):
        m = series.at(i)
        est = ekf.step(m.t, imu=m.imu, depth=m.depth, mag=m.mag)
        xs[i] = est.x
        ps[i] = est.P
        eta[i] = est.eta
        eta_dot[i] = est.eta_dot
        epoch[i] = est.t == m.t
    return FilterRun(series.t.copy(), xs, ps, eta, eta_dot, ekf.records, ekf.counts, epoch)


def nees(
    x_hat: ArrayLike, P: ArrayLike, x_true: ArrayLike, states: Sequence[int] | None = None
) -> NDArray[np.float64]:
    """Normalised estimation error squared eᵀ P⁻¹ e at each sample (angles wrapped).

    Parameters
    ----------
    x_hat : array_like, shape (n, 11)
    P : array_like, shape (n, 11, 11)
    x_true : array_like, shape (n, 11)
    states : sequence of int, optional
        Subset of state indices (the marginal NEES); default all.

    Returns
    -------
    ndarray, shape (n,)
        χ² with ``len(states)`` degrees of freedom for a consistent filter.
    """
    e = state_error(x_hat, x_true)
    p = np.asarray(P, dtype=float)
    if states is not None:
        idx = list(states)
        e = e[:, idx]
        p = p[:, idx][:, :, idx]
    sol = np.linalg.solve(p, e[..., None])[..., 0]
    return np.einsum("ni,ni->n", e, sol)
