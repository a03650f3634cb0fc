"""The decoupled channels of the linearised vehicle, one DOF each.

Decoupled channels
------------------
Channel j is the j-th diagonal element of the linearisation: inertia M_jj,
damping (∂(Cν + Dν)/∂ν)_jj, stiffness (∂g/∂η)_jj, lag T_j,

    G_j(s) = 1 / ((M_jj s² + d_j s + k_j)(T_j s + 1)).

Depth: G_z = 1/((m + Z_ẇ) s² + Z_w s) (times the lag), Z_w the *linear* heave
damping since |w0| = 0. Yaw: G_ψ = 1/((I_z + N_ṙ) s² + N_r s) likewise. At level
attitude ż = w and ψ̇ = r, so for a diagonal M (both presets: r_g = 0) these
are exactly the z and ψ channels of the 6-DOF hover model; for x and y the
channel is the body surge/sway one, which is the earth x/y one at ψ0 = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from satsta.conventions import ETA_NAMES, TAU_NAMES, dof_index
from satsta.linear import coriolis_jacobian, dof_time_constants, operating_point, restoring_jacobian
from satsta.vehicle import Vehicle


@dataclass(frozen=True)
class ChannelParams:
    """One decoupled DOF: (inertia s² + damping s + stiffness)(time_constant s + 1).

    Attributes
    ----------
    dof : int
        Index into η (0..5).
    inertia : float
        M_jj, kg or kg m².
    damping : float
        Linearised damping d_j, N s/m or N m s/rad.
    stiffness : float
        Restoring stiffness k_j, N/m or N m/rad (non-zero for roll and pitch).
    time_constant : float
        Thruster lag T_j of the DOF, s.
    """

    dof: int
    inertia: float
    damping: float
    stiffness: float
    time_constant: float

    def denominator(self, thruster_lag: bool = False) -> np.ndarray:
        """Coefficients (highest power first) of the channel's denominator.

        Parameters
        ----------
        thruster_lag : bool
            Include the factor (T_j s + 1) when T_j > 0.

        Returns
        -------
        ndarray
        """
        den = np.array([self.inertia, self.damping, self.stiffness])
        if thruster_lag and self.time_constant > 0.0:
            den = np.polymul(den, [self.time_constant, 1.0])
        return den


def channel_params(vehicle: Vehicle, dof: int | str, surge_speed: float = 0.0) -> ChannelParams:
    """The diagonal of the linearisation for one DOF (at ψ0 = 0, z0 = 0).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    dof : int or str
        0..5 or a name (``"z"``, ``"psi"``, ``"yaw"``, ...).
    surge_speed : float
        u0 of the operating point, m/s.

    Returns
    -------
    ChannelParams

    Raises
    ------
    ValueError
        For an unknown DOF or a non-finite speed.
    """
    j = dof_index(dof)
    op = operating_point(vehicle, surge_speed=surge_speed, check_limits=False)
    d_lin = vehicle.linear_damping + 2.0 * vehicle.quadratic_damping * np.abs(op.nu)
    d_full = coriolis_jacobian(vehicle.M, op.nu) + np.diag(d_lin)
    return ChannelParams(
        dof=j,
        inertia=float(vehicle.M[j, j]),
        damping=float(d_full[j, j]),
        stiffness=float(restoring_jacobian(vehicle)[j, j]),
        time_constant=float(dof_time_constants(vehicle)[j]),
    )


def channel_tf(
    vehicle: Vehicle, dof: int | str, thruster_lag: bool = False, surge_speed: float = 0.0
) -> control.TransferFunction:
    """G_j(s) = 1/((M_jj s² + d_j s + k_j)(T_j s + 1)) from τ_j to η_j.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    dof : int or str
        The DOF.
    thruster_lag : bool
        Include the lag factor.
    surge_speed : float
        u0 of the operating point, m/s.

    Returns
    -------
    control.TransferFunction
    """
    p = channel_params(vehicle, dof, surge_speed)
    name = ETA_NAMES[p.dof]
    return control.tf(
        [1.0],
        p.denominator(thruster_lag),
        inputs=f"{TAU_NAMES[p.dof]}_cmd",
        outputs=name,
        name=f"G_{name}",
    )
