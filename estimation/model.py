"""The navigation filter's model: the state, f(x, u) with its Jacobians, and h, H per sensor.

Each function is written once, and the filter, the initialisation and the
tests use it from here.

State vector (11); earth frame NED (z down, docs/conventions.md) for z, ż; ZYX
Euler angles; body axes for the biases:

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

x and y (and ẋ, ẏ) are not observable from an IMU, a depth sensor and a
compass; they are not in the state, and :data:`ESTIMATED` marks the η entries
that are.

**Motion model**, driven by the IMU: the input u = [f_m, ω_m] is the measured
specific force and angular rate (inputs, not measurements),

    z̈ = (R(Θ) (f_m − b_a))_z + g        gravity-compensated heave acceleration
    Θ̇ = T(Θ) (ω_m − b_g)                Euler-rate kinematics, eq. (2)
    ḃ_a = w_ba,  ḃ_g = w_bg              bias random walks

:func:`derivative` is f(x, u); :func:`jacobians` gives A = ∂f/∂x and
B = ∂f/∂u; :func:`heun_step` integrates f across one IMU interval with the
interval's first sample at its start and its last at its end (second order, so
no half-sample lag builds up in a turn); :func:`transition` turns A and B into
the interval's F = I + Δt A + Δt²/2 A² and Q = G Σ_u Gᵀ + Δt Q_b with
G = (Δt I + Δt²/2 A) B, Σ_u the IMU's per-sample white-noise variances and Q_b
the bias random-walk densities.

**Measurement models** (:data:`DEPTH`, :data:`HEADING`, :data:`TILT`), each an
h(x) and its Jacobian H(x):

* depth: h(x) = z;
* heading: h(x) = ψ, residual wrapped;
* accelerometer tilt: the roll and pitch the accelerometer reads at rest,
  h(x) = tilt(−g R(Θ)ᵀ e_z + b_a). Keeping b_a inside h puts b_a in H, which is
  what makes the horizontal accelerometer biases observable at all (once the
  vehicle turns: while the heading is constant, a tilt error and a horizontal
  bias tilt the measured gravity the same way). The measurement is
  z = tilt(f_m) with R = G_f Σ_a G_fᵀ, G_f = ∂tilt/∂f (:func:`tilt_jacobian`).

To add a sensor: write its h and H here, make a :class:`MeasurementModel` of
them, and fuse its samples with :meth:`estimation.ekf.NavigationEKF.fuse`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from satsta.conventions import wrap_angle

__all__ = [
    "ANGLE_STATES",
    "DEPTH",
    "DIM_U",
    "DIM_X",
    "ESTIMATED",
    "HEADING",
    "STATE_NAMES",
    "TILT",
    "MeasurementModel",
    "angle_residual",
    "derivative",
    "heun_step",
    "jacobians",
    "state_error",
    "tilt",
    "tilt_jacobian",
    "transition",
    "wrap_state",
]

#: Names of the state entries, in order.
STATE_NAMES: tuple[str, ...] = (
    "z", "z_dot", "phi", "theta", "psi", "b_ax", "b_ay", "b_az", "b_gx", "b_gy", "b_gz",
)
DIM_X = len(STATE_NAMES)
#: The input u = [f_m (3), ω_m (3)].
DIM_U = 6
IZ, IW, IPHI, ITHETA, IPSI = 0, 1, 2, 3, 4
IBA = slice(5, 8)
IBG = slice(8, 11)
#: Indices of the state entries that are angles (wrapped; their errors too).
ANGLE_STATES = (IPHI, IPSI)
#: η entries the filter estimates: z, φ, θ, ψ (not x, y); the same for η̇.
ESTIMATED = np.array([False, False, True, True, True, True])

_EYE = np.eye(DIM_X)
_PI = math.pi


def _floats(v: ArrayLike) -> list[float]:
    # The model's scalar arithmetic runs on Python floats: numpy scalars are
    # several times slower per operation, and the filter evaluates f at 200 Hz.
    return v.tolist() if isinstance(v, np.ndarray) else [float(a) for a in v]


def _euler_rates(phi: float, theta: float) -> tuple[tuple[float, ...], ...]:
    """T(Θ) (eq. (2), Fossen 2011 eq. 2.41) as rows of floats."""
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    return ((1.0, sf * st / ct, cf * st / ct), (0.0, cf, -sf), (0.0, sf / ct, cf / ct))


def derivative(x: ArrayLike, u: ArrayLike, gravity: float) -> NDArray[np.float64]:
    """f(x, u): the state's time derivative for the IMU input u = [f_m, ω_m].

    The biases have zero mean derivative. The third row of R(Θ) is
    [−sθ, cθ sφ, cθ cφ], so the heave acceleration is (R (f_m − b_a))_z + g.
    """
    _, w, phi, theta, _, bax, bay, baz, bgx, bgy, bgz = _floats(x)
    fx, fy, fz, wx, wy, wz = _floats(u)
    fx, fy, fz = fx - bax, fy - bay, fz - baz
    wx, wy, wz = wx - bgx, wy - bgy, wz - bgz
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    a = sf * wy + cf * wz
    return np.array((w, -st * fx + ct * sf * fy + ct * cf * fz + gravity,
                     wx + a * st / ct, cf * wy - sf * wz, a / ct,
                     0.0, 0.0, 0.0, 0.0, 0.0, 0.0))


def jacobians(x: ArrayLike, u: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A = ∂f/∂x (11×11) and B = ∂f/∂u (11×6) at (x, u) (g enters f additively)."""
    _, _, phi, theta, _, bax, bay, baz, _, bgy, bgz = _floats(x)
    fx, fy, fz, _, wy, wz = _floats(u)
    fx, fy, fz = fx - bax, fy - bay, fz - baz
    wy, wz = wy - bgy, wz - bgz  # ω_x enters f only additively: no term in A
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    tt, sec = st / ct, 1.0 / ct
    rate = sf * wy + cf * wz
    d_rate = cf * wy - sf * wz  # ∂(sφ ω_y + cφ ω_z)/∂φ
    down = (-st, ct * sf, ct * cf)  # Rᵀ e_z, the earth's down axis in body axes
    t_mat = _euler_rates(phi, theta)
    a = np.zeros((DIM_X, DIM_X))
    a[IZ, IW] = 1.0
    a[IW, IPHI] = ct * cf * fy - ct * sf * fz
    a[IW, ITHETA] = -ct * fx - st * sf * fy - st * cf * fz
    a[IW, IBA] = (-down[0], -down[1], -down[2])
    a[IPHI, IPHI] = d_rate * tt
    a[IPHI, ITHETA] = rate * sec * sec
    a[ITHETA, IPHI] = -rate
    a[IPSI, IPHI] = d_rate * sec
    a[IPSI, ITHETA] = rate * tt * sec
    a[IPHI : IPSI + 1, IBG] = np.negative(t_mat)
    b = np.zeros((DIM_X, DIM_U))
    b[IW, :3] = down
    b[IPHI : IPSI + 1, 3:] = t_mat
    return a, b


def heun_step(
    x: NDArray[np.float64], u_start: ArrayLike, u_end: ArrayLike, dt: float, gravity: float
) -> NDArray[np.float64]:
    """x after one interval of Heun's method (the trapezoidal rule) on f, angles unwrapped."""
    k1 = derivative(x, u_start, gravity)
    k2 = derivative(x + dt * k1, u_end, gravity)
    return x + 0.5 * dt * (k1 + k2)


def transition(
    a: NDArray[np.float64], b: NDArray[np.float64], dt: float,
    input_variance: NDArray[np.float64], walk_density: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """F and Q of one interval from A and B (see the module docstring).

    Parameters
    ----------
    a, b : ndarray
        A (11×11) and B (11×6) at the interval's mean input.
    dt : float
        Interval, s.
    input_variance : ndarray, shape (6,)
        Per-sample white-noise variances of f_m and ω_m.
    walk_density : ndarray, shape (11, 11)
        Random-walk variance per second of the states, diagonal (the biases').
    """
    # numpy's dot, not @: for matrices this small matmul's dispatch costs more
    # than the product.
    half = _EYE + (0.5 * dt) * a  # I + Δt/2 A: F = I + Δt A half, G = Δt half B
    f = _EYE + np.dot(dt * a, half)
    g = np.dot(dt * half, b)
    return f, np.dot(g * input_variance, g.T) + dt * walk_density


def wrap_state(x: NDArray[np.float64]) -> bool:
    """Wrap φ and ψ of ``x`` into (−π, π] in place; True when one was out of range."""
    out = [i for i in ANGLE_STATES if not -_PI < x[i] <= _PI]
    for i in out:
        x[i] = wrap_angle(x[i])
    return bool(out)


def state_error(x_hat: ArrayLike, x_true: ArrayLike) -> NDArray[np.float64]:
    """x̂ − x with the angle entries wrapped to (−π, π]; any leading shape (..., 11)."""
    e = np.asarray(x_hat, dtype=float) - np.asarray(x_true, dtype=float)
    for i in ANGLE_STATES:
        e[..., i] = wrap_angle(e[..., i])
    return e


# ------------------------------------------------------------- measurements


def angle_residual(z: NDArray[np.float64], hx: NDArray[np.float64]) -> NDArray[np.float64]:
    """z − h(x) wrapped to (−π, π] (a residual for filterpy's ``update``)."""
    y = np.subtract(z, hx)
    if all(-_PI < v <= _PI for v in y.tolist()):
        return y  # the usual case, at a fraction of wrap_angle's cost
    return np.asarray(wrap_angle(y), dtype=float)


class MeasurementModel(NamedTuple):
    """A sensor as the filter sees it: h(x, *args), H(x, *args) and the residual z − h.

    ``h`` returns shape (m,), ``jacobian`` (m, 11); ``residual`` is filterpy's
    (``numpy.subtract`` unless the measurement is an angle).
    """

    name: str
    h: Callable[..., NDArray[np.float64]]
    jacobian: Callable[..., NDArray[np.float64]]
    residual: Callable[[Any, Any], NDArray[np.float64]] = np.subtract


def _unit_rows(*indices: int) -> NDArray[np.float64]:
    rows = _EYE[list(indices)].copy()
    rows.flags.writeable = False
    return rows


_H_DEPTH = _unit_rows(IZ)
_H_HEADING = _unit_rows(IPSI)


def depth_h(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """h(x) = z."""
    return x[IZ : IZ + 1].copy()


def depth_jacobian(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """H = e_zᵀ."""
    return _H_DEPTH


def heading_h(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """h(x) = ψ."""
    return x[IPSI : IPSI + 1].copy()


def heading_jacobian(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """H = e_ψᵀ."""
    return _H_HEADING


def tilt(f: Sequence[float]) -> NDArray[np.float64]:
    """Roll and pitch of a specific-force reading f at rest.

    At rest f = −g Rᵀ e_z = g [sin θ, −cos θ sin φ, −cos θ cos φ], hence
    φ = atan2(−f_y, −f_z), θ = atan2(f_x, √(f_y² + f_z²)).
    """
    fx, fy, fz = _floats(f)
    return np.array((math.atan2(-fy, -fz), math.atan2(fx, math.sqrt(fy * fy + fz * fz))))


def tilt_jacobian(f: Sequence[float]) -> NDArray[np.float64]:
    """G = ∂(φ, θ)/∂f (2×3) of :func:`tilt`."""
    fx, fy, fz = _floats(f)
    rho2 = fy * fy + fz * fz
    rho = math.sqrt(rho2)
    n2 = fx * fx + rho2
    return np.array(((0.0, fz / rho2, -fy / rho2),
                     (rho / n2, -fx * fy / (rho * n2), -fx * fz / (rho * n2))))


# ∂f̂/∂x of _reading_at_rest on b_a (the identity); its φ and θ columns vary.
_D_READING = np.zeros((3, DIM_X))
_D_READING[:, IBA] = np.eye(3)


def _reading_at_rest(x: ArrayLike, gravity: float) -> tuple[list[float], NDArray[np.float64]]:
    """f̂ = −g R(Θ)ᵀ e_z + b_a, what a biased accelerometer at rest reads, and ∂f̂/∂x (3×11)."""
    _, _, phi, theta, _, bax, bay, baz, _, _, _ = _floats(x)
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    f_hat = [gravity * st + bax, -gravity * ct * sf + bay, -gravity * ct * cf + baz]
    d = _D_READING.copy()
    d[:, IPHI] = (0.0, -gravity * ct * cf, gravity * ct * sf)
    d[:, ITHETA] = (gravity * ct, gravity * st * sf, gravity * st * cf)
    return f_hat, d


def tilt_h(x: NDArray[np.float64], gravity: float) -> NDArray[np.float64]:
    """h(x) = tilt(−g R(Θ)ᵀ e_z + b_a)."""
    return tilt(_reading_at_rest(x, gravity)[0])


def tilt_h_jacobian(x: NDArray[np.float64], gravity: float) -> NDArray[np.float64]:
    """H = G(f̂) ∂f̂/∂x (2×11): the φ, θ columns and G itself on b_a."""
    f_hat, d = _reading_at_rest(x, gravity)
    return np.dot(tilt_jacobian(f_hat), d)


DEPTH = MeasurementModel("depth", depth_h, depth_jacobian)
HEADING = MeasurementModel("heading", heading_h, heading_jacobian, angle_residual)
TILT = MeasurementModel("tilt", tilt_h, tilt_h_jacobian, angle_residual)
