"""The linear loop of the PID design, sampled as the co-simulation samples it.

:func:`simulate_sampled_loop` simulates the decoupled channel with its
thruster lag under the law's PID exactly as the co-simulation runs it
(controller every ``period``, command held, plant output on the communication
grid). :func:`predicted_gain` is the disturbance-to-error gain of the same
loop, |G(jω) S(e^{jωh})|: G the rigid-body channel (the disturbance does not
pass through the thrusters), S = 1/(1 + L) with L the law's sampled loop (ZOH,
thruster lag, and optionally the delay).

Computational delay: the master steps the controller before the plant (Gauss-
Seidel), so the command computed from η(t_k) acts from t_k on; the co-simulation
has *no* computational delay. The predictions are therefore made without the
delay (``delay=False``); the design's margins (``satsta pid design``) are
quoted with the one-sample delay, the conservative figure for a real vehicle.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import control
import numpy as np
import scipy.linalg

from satsta.channels import ChannelParams, channel_tf
from satsta.laws import PidGains
from satsta.loop_analysis import law_loop
from satsta.vehicle import Vehicle

__all__ = ["pid_loops", "predicted_gain", "simulate_sampled_loop"]


def simulate_sampled_loop(
    channel: ChannelParams,
    gains: PidGains,
    t: np.ndarray,
    period: float,
    *,
    reference: Callable[[float], float] | None = None,
    disturbance: Callable[[float], float] | None = None,
    delay: bool = False,
) -> np.ndarray:
    """The linear channel under the law's PID, sampled as the co-simulation samples it.

    Plant: (inertia s² + damping s + stiffness) η = τ + d, with τ the thruster
    lag's output of the command (τ̇ = (u − τ)/T, none if T = 0) and d the
    disturbance; exact ZOH discretisation on the uniform grid ``t`` (the
    co-simulation's communication step), the disturbance held over each step as
    the master holds ``w_ext``. Controller: every ``period`` (a whole number of
    grid steps) u = Kp e + Ki I − Kd η̇, I ← I + period·e, e = r − η, held until
    the next sample (with ``delay``, applied one sample later). Deviation
    variables: the operating point is 0.

    Parameters
    ----------
    channel : ChannelParams
        The decoupled channel.
    gains : PidGains
        The law's gains (the channel's DOF is used).
    t : ndarray
        Uniform time grid starting at 0, s.
    period : float
        Controller sample period, s.
    reference, disturbance : callable, optional
        r(t) (m or rad) and d(t) (N or N m); default 0.
    delay : bool
        One sample of computational delay.

    Returns
    -------
    ndarray
        η at the grid times.
    """
    j = channel.dof
    kp, ki, kd = float(gains.kp[j]), float(gains.ki[j]), float(gains.kd[j])
    dt = float(t[1] - t[0])
    ratio = round(period / dt)
    if ratio < 1 or abs(ratio * dt - period) > 1e-9 * period:
        raise ValueError(f"period: {period} s is not a whole number of grid steps ({dt} s)")
    m, d, k, lag = channel.inertia, channel.damping, channel.stiffness, channel.time_constant
    if lag > 0.0:
        a = np.array([[0.0, 1.0, 0.0], [-k / m, -d / m, 1.0 / m], [0.0, 0.0, -1.0 / lag]])
        b = np.array([[0.0, 0.0], [0.0, 1.0 / m], [1.0 / lag, 0.0]])
    else:
        a = np.array([[0.0, 1.0], [-k / m, -d / m]])
        b = np.array([[0.0, 0.0], [1.0 / m, 1.0 / m]])
    nx = a.shape[0]
    big = np.zeros((nx + 2, nx + 2))
    big[:nx, :nx], big[:nx, nx:] = a * dt, b * dt
    e = scipy.linalg.expm(big)
    ad, bd = e[:nx, :nx], e[:nx, nx:]
    x = np.zeros(nx)
    integral = 0.0
    u = pending = 0.0
    out = np.zeros(t.size)
    for n, tn in enumerate(t):
        out[n] = x[0]
        if n % ratio == 0:
            err = (reference(tn) if reference else 0.0) - x[0]
            new = kp * err + ki * integral - kd * x[1]
            integral += period * err
            if delay:
                u, pending = pending, new
            else:
                u = new
        if n + 1 < t.size:
            dist = disturbance(tn) if disturbance else 0.0
            x = ad @ x + bd @ np.array([u, dist])
    return out


def predicted_gain(
    vehicle: Vehicle,
    gains: PidGains,
    dof: str,
    omegas: Sequence[float] | np.ndarray,
    *,
    discrete: bool = True,
    delay: bool = False,
    loop: control.LTI | None = None,
) -> np.ndarray:
    """|G(jω) S(ω)|: the disturbance-to-error gain of the law's linear loop.

    G is the rigid-body channel (no thruster lag: the disturbance acts on the
    body); S = 1/(1 + L) with L of :func:`satsta.loop_analysis.law_loop`
    (``discrete``: sampled with ZOH, evaluated at e^{jωh}; ``delay``: with the
    one-sample delay). ``loop``: that L, if already at hand (``discrete`` and
    ``delay`` are then ignored).
    """
    w = np.asarray(omegas, dtype=float)
    g = channel_tf(vehicle, dof, thruster_lag=False)
    if loop is None:
        loop = law_loop(vehicle, gains, dof, discrete=discrete, delay=delay).loop
    continuous = control.isctime(loop, strict=True)
    point = 1j * w if continuous else np.exp(1j * w * float(loop.dt))
    lw = np.atleast_1d(np.squeeze(loop(point)))
    gw = np.atleast_1d(np.squeeze(g(1j * w)))
    return np.abs(gw / (1.0 + lw))


def pid_loops(vehicle: Vehicle, gains: PidGains, dof: str) -> dict[str, control.LTI]:
    """The law's loop L on ``dof``: ``"sampled"`` (ZOH, no delay, as the co-simulation
    runs it), ``"delay"`` (ZOH and one sample of delay) and ``"continuous"``."""
    return {
        "sampled": law_loop(vehicle, gains, dof, delay=False).loop,
        "delay": law_loop(vehicle, gains, dof, delay=True).loop,
        "continuous": law_loop(vehicle, gains, dof, discrete=False).loop,
    }
