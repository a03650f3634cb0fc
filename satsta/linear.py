"""The vehicle model of eqs. (1)-(2) linearised about a trimmed operating point.

Operating point
---------------
The vehicle is level (φ0 = θ0 = 0) at depth z0 and heading ψ0, with body
velocity ν0 = [u0, 0, 0, 0, 0, 0] (hover when u0 = 0). The thrusters supply the
trim wrench that makes ν̇ = 0 there,

    τ0 = C(ν0) ν0 + D(ν0) ν0 + g(η0),

the net buoyancy B − W in heave (and, at a forward speed, the surge drag
(D_l + D_q |u0|) u0). The trim is part of the operating point: the linear model
is written in deviations δη = η − η0(t), δν = ν − ν0, δτ = τ − τ0. At a forward
speed η0(t) moves (ẋ = u0 cos ψ0, ẏ = u0 sin ψ0); f of ẋ = f(x, τ) does not
depend on x, y or z, so the deviation model is still time-invariant.

Jacobian, in closed form at that operating point (x = [η, ν], ẋ = f(x, τ)):

    ∂η̇/∂η : the φ, θ, ψ columns of ∂(R(Θ) ν1)/∂Θ, i.e. R_z(ψ0)(e_x × ν1),
             R_z(ψ0)(e_y × ν1) and e_z × R_z(ψ0) ν1 (zero at hover); T(Θ) ν2
             contributes nothing since ν2 = 0.
    ∂η̇/∂ν = J(η0) = diag(R_z(ψ0), I).
    ∂ν̇/∂η = −M⁻¹ ∂g/∂η, with k = Rᵀ e_z, ∂k/∂φ = e_y, ∂k/∂θ = −e_x, ∂k/∂ψ = 0:
             ∂g/∂φ = [(B − W) e_y; e_y × l], ∂g/∂θ = [−(B − W) e_x; −e_x × l],
             l = W r_g − B r_b (the roll and pitch restoring stiffness).
    ∂ν̇/∂ν = −M⁻¹ [∂(C(ν)ν)/∂ν + diag(D_l + 2 D_q |ν0|)]: the quadratic damping
             D_q |ν| ν has derivative 2 D_q |ν|, so a forward speed adds 2 D_q |u0|
             to the surge damping. With a = M11 ν1 + M12 ν2, b = M21 ν1 + M22 ν2
             and C(ν)ν = [ν2 × a; ν1 × a + ν2 × b] (Fossen 2011, Thm 3.2):
             ∂(Cν)/∂ν = [[S(ν2) M11, −S(a) + S(ν2) M12],
                         [−S(a) + S(ν1) M11 + S(ν2) M21, S(ν1) M12 − S(b) + S(ν2) M22]].
    ∂ν̇/∂τ = M⁻¹.

Thruster lag, per DOF
---------------------
The plant has one first-order lag per thruster, ḟ = (f_cmd − f)/T_i, with the
unsaturated allocation f_cmd = B⁺ τ_cmd. The applied wrench is τ = B f. When all
thrusters share one time constant T (both shipped presets) and B has full row
rank, τ̇ = B ḟ = (B B⁺ τ_cmd − τ)/T = (τ_cmd − τ)/T: exactly one lag per DOF with
that T, which is the model used here (states: the applied wrench of each lagged
DOF). With unequal time constants the true map B diag(1/(T_i s + 1)) B⁺ is not
diagonal; DOF j is then given the participation-weighted mean
T_j = Σ_i |B_ji B⁺_ij| T_i / Σ_i |B_ji B⁺_ij| (:func:`dof_time_constants`), an
approximation. A DOF whose T_j is 0 gets no lag state (τ_j follows τ_cmd,j).

Discrete time
-------------
:func:`discretize` samples a continuous model with a zero-order hold at the
controller period h and appends one sample of computational delay z⁻¹ on every
input: the command computed from the measurement at t_k acts from t_{k+1}.
(The reference loop of ``satsta.reference`` applies τ_k at once, so the delayed
model is the conservative, honest one for margins.)
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from satsta.checks import finite, positive
from satsta.conventions import ETA_NAMES, NU_NAMES, TAU_NAMES
from satsta.dynamics import coriolis, damping, restoring
from satsta.kinematics import rotation, skew
from satsta.thrusters import force_limits, time_constants
from satsta.vehicle import Vehicle

_E = np.eye(3)


@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """A trimmed operating point of the vehicle.

    Attributes
    ----------
    eta : ndarray, shape (6,)
        η0 = [x0, y0, z0, 0, 0, ψ0] (the pose at t = 0 of the trim motion).
    nu : ndarray, shape (6,)
        ν0 = [u0, 0, 0, 0, 0, 0].
    tau : ndarray, shape (6,)
        Trim wrench τ0 = C(ν0)ν0 + D(ν0)ν0 + g(η0), body frame, N and N m.
    thrust : ndarray, shape (n,)
        Thruster forces of the trim, f0 = B⁺ τ0, N.
    """

    eta: np.ndarray
    nu: np.ndarray
    tau: np.ndarray
    thrust: np.ndarray


def operating_point(
    vehicle: Vehicle,
    depth: float = 0.0,
    heading: float = 0.0,
    surge_speed: float = 0.0,
    check_limits: bool = True,
) -> OperatingPoint:
    """The level, trimmed operating point at ``depth``, ``heading`` and ``surge_speed``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    depth : float
        z0, m (NED, positive down).
    heading : float
        ψ0, rad.
    surge_speed : float
        u0, m/s (0: hover).
    check_limits : bool
        If true, the trim thrust must lie within the thrusters' force limits.

    Returns
    -------
    OperatingPoint

    Raises
    ------
    ValueError
        If an argument is not finite, or (with ``check_limits``) the thrusters
        cannot supply the trim wrench; the message names the argument or the
        thruster.
    """
    eta = np.array([0.0, 0.0, finite("depth", depth), 0.0, 0.0, finite("heading", heading)])
    nu = np.array([finite("surge_speed", surge_speed), 0.0, 0.0, 0.0, 0.0, 0.0])
    tau = coriolis(vehicle, nu) @ nu + damping(vehicle, nu) @ nu + restoring(vehicle, eta)
    thrust = vehicle.B_pinv @ tau
    if check_limits:
        lo, hi = force_limits(vehicle)
        for i, (f, a, b) in enumerate(zip(thrust, lo, hi, strict=True)):
            if not a <= f <= b:
                name = vehicle.thrusters[i].name or f"thruster[{i}]"
                raise ValueError(
                    f"operating point (surge_speed={surge_speed}, depth={depth}): the trim needs "
                    f"{f:.3f} N from {name}, outside its limits [{a}, {b}] N"
                )
    return OperatingPoint(eta=eta, nu=nu, tau=tau, thrust=thrust)


def dof_time_constants(vehicle: Vehicle) -> np.ndarray:
    """Per-DOF thruster time constants T_j, s (see the module docstring).

    T_j = Σ_i |B_ji B⁺_ij| T_i / Σ_i |B_ji B⁺_ij|, exact when all thrusters share
    one time constant; 0 for a DOF no thruster acts on.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    ndarray, shape (6,)
    """
    weights = np.abs(vehicle.B * vehicle.B_pinv.T)  # (6, n): |B_ji B⁺_ij|
    total = weights.sum(axis=1)
    tc = time_constants(vehicle)
    out = np.zeros(6)
    acted = total > 0.0
    out[acted] = (weights[acted] @ tc) / total[acted]
    return out


def _check_level(op: OperatingPoint) -> None:
    if np.any(op.eta[3:5] != 0.0) or np.any(op.nu[1:] != 0.0):
        raise ValueError(
            "operating point: the closed-form Jacobian needs a level attitude (phi = theta = 0) "
            "and nu0 = [u0, 0, 0, 0, 0, 0]"
        )


def coriolis_jacobian(m: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """∂(C(ν)ν)/∂ν for the Coriolis matrix of the symmetric inertia ``m`` (any ν).

    Parameters
    ----------
    m : ndarray, shape (6, 6)
        Inertia matrix (``vehicle.M``).
    nu : ndarray, shape (6,)
        Body velocity.

    Returns
    -------
    ndarray, shape (6, 6)
    """
    nu1, nu2 = nu[:3], nu[3:]
    m11, m12, m21, m22 = m[:3, :3], m[:3, 3:], m[3:, :3], m[3:, 3:]
    a = m11 @ nu1 + m12 @ nu2
    b = m21 @ nu1 + m22 @ nu2
    s1, s2 = skew(nu1), skew(nu2)
    out = np.zeros((6, 6))
    out[:3, :3] = s2 @ m11
    out[:3, 3:] = -skew(a) + s2 @ m12
    out[3:, :3] = -skew(a) + s1 @ m11 + s2 @ m21
    out[3:, 3:] = s1 @ m12 - skew(b) + s2 @ m22
    return out


def restoring_jacobian(vehicle: Vehicle) -> np.ndarray:
    """∂g/∂η at level attitude (any heading and depth).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    ndarray, shape (6, 6)
        Non-zero only in the φ and θ columns.
    """
    lever = vehicle.weight * vehicle.r_g - vehicle.buoyancy * vehicle.r_b
    net = vehicle.buoyancy - vehicle.weight
    out = np.zeros((6, 6))
    for col, dk in ((3, _E[1]), (4, -_E[0])):  # ∂k/∂φ = e_y, ∂k/∂θ = −e_x
        out[:3, col] = net * dk
        out[3:, col] = np.cross(dk, lever)
    return out


def jacobians(vehicle: Vehicle, op: OperatingPoint) -> tuple[np.ndarray, np.ndarray]:
    """The closed-form Jacobians of ẋ = f(x, τ), x = [η, ν], at ``op``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    op : OperatingPoint
        A level operating point with ν0 = [u0, 0, ..., 0] (:func:`operating_point`).

    Returns
    -------
    a : ndarray, shape (12, 12)
        ∂f/∂x.
    b : ndarray, shape (12, 6)
        ∂f/∂τ.

    Raises
    ------
    ValueError
        If ``op`` is not level or has a non-surge velocity.
    """
    _check_level(op)
    psi = op.eta[5]
    rz = rotation(0.0, 0.0, psi)
    nu1 = op.nu[:3]
    a = np.zeros((12, 12))
    # ∂(R ν1)/∂Θ at φ = θ = 0 (see the module docstring).
    a[:3, 3] = rz @ np.cross(_E[0], nu1)
    a[:3, 4] = rz @ np.cross(_E[1], nu1)
    a[:3, 5] = np.cross(_E[2], rz @ nu1)
    a[:3, 6:9] = rz
    a[3:6, 9:12] = np.eye(3)  # T(0, 0) = I
    m_inv = vehicle.M_inv
    a[6:, :6] = -m_inv @ restoring_jacobian(vehicle)
    d_lin = np.diag(vehicle.linear_damping + 2.0 * vehicle.quadratic_damping * np.abs(op.nu))
    a[6:, 6:] = -m_inv @ (coriolis_jacobian(vehicle.M, op.nu) + d_lin)
    b = np.zeros((12, 6))
    b[6:, :] = m_inv
    return a, b


def linearize(
    vehicle: Vehicle,
    depth: float = 0.0,
    heading: float = 0.0,
    surge_speed: float = 0.0,
    thruster_lag: bool = False,
    check_limits: bool = True,
) -> control.StateSpace:
    """The 6-DOF model linearised about the trimmed operating point.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    depth, heading, surge_speed : float
        The operating point (see :func:`operating_point`).
    thruster_lag : bool
        Add one first-order lag state per DOF with T_j > 0
        (:func:`dof_time_constants`); the state is the applied wrench τ_j.
    check_limits : bool
        Passed to :func:`operating_point`.

    Returns
    -------
    control.StateSpace
        States δη (x, y, z, phi, theta, psi), δν (u, ..., r) and, with the lag,
        the applied wrench deviations (X, Y, Z, K, M, N for the lagged DOFs);
        inputs δτ_cmd (X_cmd ... N_cmd, body frame); outputs δη.
    """
    op = operating_point(vehicle, depth, heading, surge_speed, check_limits)
    a12, b12 = jacobians(vehicle, op)
    states = [*ETA_NAMES, *NU_NAMES]
    inputs = [f"{n}_cmd" for n in TAU_NAMES]
    if thruster_lag:
        tc = dof_time_constants(vehicle)
        lagged = np.flatnonzero(tc > 0.0)
        nl = lagged.size
        a = np.zeros((12 + nl, 12 + nl))
        b = np.zeros((12 + nl, 6))
        a[:12, :12] = a12
        a[:12, 12:] = b12[:, lagged]
        instant = np.flatnonzero(tc == 0.0)
        b[:12, instant] = b12[:, instant]
        for k, j in enumerate(lagged):
            a[12 + k, 12 + k] = -1.0 / tc[j]
            b[12 + k, j] = 1.0 / tc[j]
        states += [TAU_NAMES[j] for j in lagged]
    else:
        a, b = a12, b12
    c = np.zeros((6, a.shape[0]))
    c[:, :6] = np.eye(6)
    return control.ss(
        a,
        b,
        c,
        np.zeros((6, 6)),
        states=states,
        inputs=inputs,
        outputs=list(ETA_NAMES),
        name=f"{vehicle.name}_linear",
    )


def discretize(
    sys: control.StateSpace | control.TransferFunction, period: float, delay: bool = True
) -> control.StateSpace | control.TransferFunction:
    """Zero-order-hold sampling at ``period``, with one sample of input delay.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        A continuous-time model.
    period : float
        Sample period h, s.
    delay : bool
        Append z⁻¹ on every input (computational delay).

    Returns
    -------
    control.StateSpace or control.TransferFunction
        Same type as ``sys``, with ``dt = period``. A state-space model gets one
        extra state per input, named ``<input>_held``.

    Raises
    ------
    ValueError
        If ``period`` is not positive and finite, or ``sys`` is not continuous.
    """
    h = positive("period", period)
    if not control.isctime(sys, strict=True):
        raise ValueError("sys: must be a continuous-time system")
    sysd = control.c2d(sys, h, method="zoh")
    if not delay:
        return sysd
    if isinstance(sys, control.TransferFunction):
        return sysd * control.tf([1.0], [1.0, 0.0], h)
    n, m = sysd.nstates, sysd.ninputs
    a = np.zeros((n + m, n + m))
    a[:n, :n] = sysd.A
    a[:n, n:] = sysd.B
    b = np.zeros((n + m, m))
    b[n:, :] = np.eye(m)
    c = np.hstack([sysd.C, sysd.D])
    return control.ss(
        a,
        b,
        c,
        np.zeros_like(sysd.D),
        h,
        states=[*sys.state_labels, *(f"{u}_held" for u in sys.input_labels)],
        inputs=list(sys.input_labels),
        outputs=list(sys.output_labels),
        name=f"{sys.name}_d",
    )
