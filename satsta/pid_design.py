"""PID designs on the decoupled channels, analysed in continuous and discrete time.

:func:`design_pid` places a filtered PID (:mod:`satsta.pid_placement`) and
analyses it (:mod:`satsta.loop_analysis`); :func:`pid_gains_for_laws` gives the
gains of the laws' own PID, eq. (42).

Discrete time
-------------
Plant: ZOH at the controller period h plus one sample of computational delay
(:func:`satsta.linear.discretize`). PID: Tustin (default; ``pid_method=
"backward_diff"`` is the alternative) applied to C(s) including its filter,
L_d(z) = C_d(z) G_zoh(z) z⁻¹. Tustin keeps the filter pole real and positive
only for T_f > h/2; the designs here have T_f ≈ 0.1 s against h = 0.05 s.

The laws' PID
-------------
``satsta.laws`` implements eq. (42) with Kp e + Ki ∫e + Kd ė where ė = η̇d − η̇
uses the *measured* η̇: there is no derivative filter, and none is needed (the
derivative is not computed from e). :func:`pid_gains_for_laws` therefore places
the poles of the unfiltered loop s a(s) + Kd s² + Kp s + Ki, the T_f → 0 limit of
the filtered design (the real pole at r2 ω_n, the filter pole, goes to infinity):
the pair and one real pole at r1 ω_n, plus with the lag a free fourth pole as
above. :func:`law_loop` analyses the loop as the law actually runs it in
discrete time: forward-Euler integral I_{k+1} = I_k + h e_k, velocity feedback
Kd η̇_k sampled from the plant, ZOH, and optionally the one-sample delay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import control
import numpy as np

from satsta.channels import ChannelParams, channel_params
from satsta.checks import positive, positive_per_dof
from satsta.conventions import ETA_NAMES, dof_index
from satsta.laws import PidGains
from satsta.linear import discretize
from satsta.loop_analysis import LoopAnalysis, analyse_loop
from satsta.pid_placement import (
    DEFAULT_REAL_POLE_RATIOS,
    desired_poles,
    place_filtered_pid,
    place_law_pid,
)
from satsta.vehicle import Vehicle

PidMethod = Literal["tustin", "backward_diff"]


@dataclass(frozen=True, eq=False)
class PidDesign:
    """A filtered-PID design on one decoupled channel, analysed in continuous and discrete time.

    Attributes
    ----------
    channel : ChannelParams
        The plant channel designed on.
    bandwidth, damping : float
        The asked ω_n (rad/s) and ζ.
    real_pole_ratios : tuple of float
        The asked real poles, multiples of ω_n.
    thruster_lag : bool
        Whether the plant includes the thruster lag.
    period : float
        Controller sample period h of the discrete analysis, s.
    delay : bool
        Whether the discrete plant includes the one-sample delay.
    pid_method : str
        Discretisation of C(s).
    kp, ki, kd, tf : float
        The gains and the derivative-filter time constant.
    poles_asked : ndarray
        Placed poles: the pair, then the real poles.
    free_pole : float or None
        With the lag, the fifth pole is at ``-free_pole`` (not asked, see the
        module docstring).
    poles_achieved : ndarray
        ``control.poles`` of the continuous closed loop.
    plant, controller : control.TransferFunction
        G(s) and C(s).
    plant_discrete, controller_discrete : control.TransferFunction
        G_zoh(z) z⁻¹ (or without the delay) and C_d(z).
    continuous, discrete : LoopAnalysis
        The two loops.
    """

    channel: ChannelParams
    bandwidth: float
    damping: float
    real_pole_ratios: tuple[float, ...]
    thruster_lag: bool
    period: float
    delay: bool
    pid_method: str
    kp: float
    ki: float
    kd: float
    tf: float
    poles_asked: np.ndarray
    free_pole: float | None
    poles_achieved: np.ndarray
    plant: control.TransferFunction
    controller: control.TransferFunction
    plant_discrete: control.TransferFunction
    controller_discrete: control.TransferFunction
    continuous: LoopAnalysis
    discrete: LoopAnalysis

    @property
    def dof_name(self) -> str:
        """Name of the DOF (``"z"``, ``"psi"``, ...)."""
        return ETA_NAMES[self.channel.dof]

    def summary(self) -> str:
        """A few lines with the gains, poles and margins, for reports.

        Returns
        -------
        str
        """
        lines = [
            f"{self.dof_name}: w_n = {self.bandwidth:g} rad/s, zeta = {self.damping:g}, "
            f"real poles x{list(self.real_pole_ratios)}, thruster lag {self.thruster_lag}",
            f"  Kp = {self.kp:.6g}, Ki = {self.ki:.6g}, Kd = {self.kd:.6g}, T_f = {self.tf:.6g} s"
            + ("" if self.free_pole is None else f", free pole {-self.free_pole:.6g}"),
        ]
        for label, a in (("continuous", self.continuous), ("discrete", self.discrete)):
            lines.append(
                f"  {label}: GM {_db(a.upper_gain_margin)} (lower {_db(a.lower_gain_margin)}), "
                f"PM {a.phase_margin:.2f} deg, SM {a.stability_margin:.3f}, "
                f"bandwidth {a.bandwidth:.3f} rad/s, rise {a.rise_time:.3f} s, "
                f"overshoot {a.overshoot:.1f} %, settling {a.settling_time:.3f} s"
            )
        return "\n".join(lines)


def _db(gm: float) -> str:
    if gm == 0.0:
        return "-inf dB"
    return "inf dB" if math.isinf(gm) else f"{20.0 * math.log10(gm):.2f} dB"


def pid_controller(kp: float, ki: float, kd: float, tf: float) -> control.TransferFunction:
    """C(s) = Kp + Ki/s + Kd s/(T_f s + 1) as one transfer function.

    Parameters
    ----------
    kp, ki, kd : float
        Gains.
    tf : float
        Filter time constant, s (> 0).

    Returns
    -------
    control.TransferFunction
    """
    tf = positive("tf", tf)
    return control.tf([kp * tf + kd, kp + ki * tf, ki], [tf, 1.0, 0.0], name="C")


def design_pid(
    vehicle: Vehicle,
    dof: int | str,
    bandwidth: float = 1.0,
    damping: float = 0.9,
    *,
    real_pole_ratios: tuple[float, float] = DEFAULT_REAL_POLE_RATIOS,
    thruster_lag: bool = True,
    period: float | None = None,
    delay: bool = True,
    pid_method: PidMethod = "tustin",
) -> PidDesign:
    """Place the poles of a filtered PID on one decoupled channel and analyse the loop.

    Parameters
    ----------
    vehicle : Vehicle
        The (estimated) vehicle.
    dof : int or str
        The channel (``"z"`` for depth, ``"psi"`` for yaw, or any DOF).
    bandwidth : float
        ω_n of the dominant closed-loop pair, rad/s.
    damping : float
        ζ of the pair.
    real_pole_ratios : (float, float)
        The other two placed poles, at -r ω_n.
    thruster_lag : bool
        Design (and analyse) with the thruster lag.
    period : float, optional
        Sample period h, s; default ``vehicle.control_period``.
    delay : bool
        Include one sample of computational delay in the discrete loop.
    pid_method : {"tustin", "backward_diff"}
        Discretisation of C(s).

    Returns
    -------
    PidDesign

    Raises
    ------
    ValueError
        For non-positive ``bandwidth``, ``damping``, ``real_pole_ratios`` or
        ``period``, an unknown ``pid_method``, or an infeasible design.
    """
    w = positive("bandwidth", bandwidth)
    z = positive("damping", damping)
    h = positive("period", vehicle.control_period if period is None else period)
    if pid_method not in ("tustin", "backward_diff"):
        raise ValueError(f"pid_method: expected 'tustin' or 'backward_diff', got {pid_method!r}")
    channel = channel_params(vehicle, dof_index(dof))
    placed = place_filtered_pid(channel, w, z, real_pole_ratios, thruster_lag)
    name = ETA_NAMES[channel.dof]
    plant = control.tf([1.0], channel.denominator(thruster_lag), name=f"G_{name}")
    controller = pid_controller(placed.kp, placed.ki, placed.kd, placed.tf)
    continuous = analyse_loop(plant * controller)
    plant_d = discretize(plant, h, delay=delay)
    controller_d = control.c2d(controller, h, method=pid_method)
    discrete = analyse_loop(controller_d * plant_d)
    return PidDesign(
        channel=channel,
        bandwidth=w,
        damping=z,
        real_pole_ratios=tuple(float(r) for r in real_pole_ratios),
        thruster_lag=thruster_lag and channel.time_constant > 0.0,
        period=h,
        delay=delay,
        pid_method=pid_method,
        kp=placed.kp,
        ki=placed.ki,
        kd=placed.kd,
        tf=placed.tf,
        poles_asked=desired_poles(w, z, real_pole_ratios),
        free_pole=placed.free_pole,
        poles_achieved=continuous.poles,
        plant=plant,
        controller=controller,
        plant_discrete=plant_d,
        controller_discrete=controller_d,
        continuous=continuous,
        discrete=discrete,
    )


def pid_gains_for_laws(
    vehicle: Vehicle,
    bandwidth: float | np.ndarray,
    damping: float | np.ndarray,
    *,
    real_pole_ratio: float = DEFAULT_REAL_POLE_RATIOS[0],
    thruster_lag: bool = True,
) -> PidGains:
    """Per-DOF Kp, Ki, Kd for ``satsta.laws``' PID (eq. (42)), by pole placement.

    Each DOF j uses its own decoupled channel (inertia M_jj, hover damping,
    restoring stiffness for roll and pitch, thruster lag) and
    :func:`place_law_pid`: no derivative filter, because the law's Kd multiplies
    ė = η̇d − η̇ with η̇ measured (the T_f → 0 limit of :func:`design_pid`).

    Parameters
    ----------
    vehicle : Vehicle
        The (estimated) vehicle.
    bandwidth : float or array_like, shape (6,)
        ω_n per DOF, rad/s.
    damping : float or array_like, shape (6,)
        ζ per DOF.
    real_pole_ratio : float
        The real pole at -r ω_n.
    thruster_lag : bool
        Design on the channels with the thruster lag.

    Returns
    -------
    PidGains
        ``kp``, ``ki``, ``kd``: 6 values each (earth-frame DOF order).

    Raises
    ------
    ValueError
        For a non-positive argument (named) or an infeasible DOF (named).
    """
    w = positive_per_dof("bandwidth", bandwidth)
    z = positive_per_dof("damping", damping)
    positive("real_pole_ratio", real_pole_ratio)
    kp, ki, kd = np.zeros(6), np.zeros(6), np.zeros(6)
    for j in range(6):
        try:
            placed = place_law_pid(
                channel_params(vehicle, j), w[j], z[j], real_pole_ratio, thruster_lag
            )
        except ValueError as exc:
            raise ValueError(f"DOF {ETA_NAMES[j]}: {exc}") from None
        kp[j], ki[j], kd[j] = placed.kp, placed.ki, placed.kd
    return PidGains(kp=kp, ki=ki, kd=kd)


