"""PID pole placement for the decoupled channels, with margins, in continuous and discrete time.

Which loop
----------
Eq. (42)'s model feed-forward (M̂η η̈d + (Ĉη + D̂η) η̇d) cancels the nominal
dynamics along the reference, so with a perfect model the tracking error obeys
M ë + D ė + K e + PID(e) = (disturbance + the uncompensated g_η). Disturbance
rejection and robustness are therefore decided by the plain loop *plant + PID*
on the decoupled channel of :mod:`satsta.linear`,

    G(s) = 1 / ((m s² + d s + k)(T s + 1)),

(m, d, k, T: inertia, linearised damping, restoring stiffness, thruster lag;
k = 0 for depth and yaw). The design is done on that loop, by default with the
thruster lag (``thruster_lag=True``, the honest choice: the real plant has it);
``thruster_lag=False`` designs on the rigid-body channel alone.

Controller and pole placement
-----------------------------
C(s) = Kp + Ki/s + Kd s/(T_f s + 1)
     = (q2 s² + q1 s + q0) / (s (T_f s + 1)),
with q2 = Kp T_f + Kd, q1 = Kp + Ki T_f, q0 = Ki. (q2, q1, q0, T_f) is a
one-to-one reparameterisation of (Kp, Ki, Kd, T_f) for T_f > 0, and in it the
closed-loop characteristic polynomial

    s (T_f s + 1) a(s) + q2 s² + q1 s + q0,   a(s) = (m s² + d s + k)(T s + 1),

is *linear* in the unknowns: matching it to the desired polynomial is a square
linear system (a Diophantine equation), solved with ``numpy.linalg.solve``.

* Without the lag the loop has order 4 and four unknowns: all four poles are
  placed, a complex pair at ω_n, ζ (s² + 2ζω_n s + ω_n²) and two real poles at
  r1 ω_n and r2 ω_n (``real_pole_ratios``, default (2, 3)). The leading
  coefficient m T_f of the characteristic polynomial is the unknown scale λ of
  the monic desired polynomial, so the top-degree equation holds identically and
  the remaining four are square.
* With the lag the loop has order 5 but the filtered PID still has four
  parameters: a monic fifth-order polynomial has five free coefficients, one too
  many. The same four poles are placed and the fifth, p5, is left free: the
  desired polynomial is λ (s + p5) P4(s) = λ s P4(s) + μ P4(s) with μ = λ p5 a
  fifth (linear) unknown, which makes the system square again. The structure
  fixes p5 (it is the thruster-lag pole, moved by the loop: the sum of the
  closed-loop poles is 1/T + d/m + 1/T_f). The design fails loudly if p5 is not
  in the left half-plane, which happens when a real pole is asked near or above
  the lag pole 1/T (e.g. ratios (2, 10) for Leonard's 0.1 s lag) or, in
  practice, when the sum of the placed poles (2ζ + r1 + r2) ω_n reaches
  1/T + d/m (Leonard's depth with the lag: about ω_n < 1.5 rad/s at the default
  ratios, with p5 and 1/T_f running off to infinity as the limit nears; without
  the lag any ω_n places, but the sampled loop then loses stability near
  ω_n = 5 rad/s at h = 0.05 s).

A design must give Kp > 0, Ki > 0, Kd ≥ 0 and T_f > 0, or :func:`design_pid`
raises ``ValueError`` saying which.

Discrete time
-------------
Plant: ZOH at the controller period h plus one sample of computational delay
(:func:`satsta.linear.discretize`). PID: Tustin (default; ``pid_method=
"backward_diff"`` is the alternative) applied to C(s) including its filter,
L_d(z) = C_d(z) G_zoh(z) z⁻¹. Tustin keeps the filter pole real and positive
only for T_f > h/2; the designs here have T_f ≈ 0.1 s against h = 0.05 s.

Margins and responses
---------------------
:class:`LoopAnalysis` holds ``control.stability_margins`` of the loop (its single
gain margin is the one nearest 1 on a log scale, which for a conditionally stable
loop can be the *lower* margin, < 1; the upper and lower gain margins are
therefore also given separately), ``control.step_info`` of the reference-to-
output closed loop and its -3 dB bandwidth. ``control.bandwidth`` of
python-control 0.10.2 evaluates a discrete system at z = jω instead of
z = e^{jωh} (fixed upstream in python-control PR #1212), so the discrete
bandwidth is computed here by bisection on |T(e^{jωh})|; the continuous one is
``control.bandwidth``.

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
import warnings
from dataclasses import dataclass
from typing import Literal

import control
import numpy as np
import scipy.optimize

from satsta.conventions import ETA_NAMES, dof_index
from satsta.laws import PidGains
from satsta.linear import (
    ChannelParams,
    channel_params,
    check_positive,
    discretize,
)
from satsta.vehicle import Vehicle

PidMethod = Literal["tustin", "backward_diff"]

#: Real closed-loop poles as multiples of ω_n: (the law design's real pole, the filter pole).
DEFAULT_REAL_POLE_RATIOS = (2.0, 3.0)
_DB3 = 10.0 ** (-3.0 / 20.0)
#: Gain margins above 1/_GM_NEGLIGIBLE (160 dB) are taken as infinite.
_GM_NEGLIGIBLE = 1e-8
#: Phase crossings below _W_NEGLIGIBLE times the gain crossover are the ω → 0 asymptote.
_W_NEGLIGIBLE = 1e-3


# ---------------------------------------------------------------- loop analysis


@dataclass(frozen=True, eq=False)
class LoopAnalysis:
    """Margins, poles, bandwidth and step information of one feedback loop.

    Attributes
    ----------
    loop : control.LTI
        The loop transfer L, broken at the plant input (negative feedback).
    closed_loop : control.LTI
        Reference to output. For the unity-feedback PID this is L/(1 + L).
    poles : ndarray
        Closed-loop poles (s- or z-plane).
    stable : bool
        All poles strictly in the left half-plane (inside the unit circle).
    gain_margin : float
        ``control.stability_margins(loop)[0]`` (the one nearest 1 on a log scale).
    upper_gain_margin : float
        Smallest gain margin above 1 (``inf`` if the phase never crosses -180°
        where |L| < 1).
    lower_gain_margin : float
        Largest gain margin below 1 (0 if none): the gain reduction that
        destabilises a conditionally stable loop. Ignored for both: phase
        crossings below 10⁻³ times the gain crossover frequency (the ω → 0
        asymptote of a loop with two integrators, phase → -180° and |L| → ∞)
        and margins above 160 dB (round-off as the phase tends to -180°).
    phase_margin : float
        Degrees.
    stability_margin : float
        Minimum distance of L(jω) to -1.
    phase_crossover, gain_crossover, stability_frequency : float
        rad/s where the gain margin, phase margin, stability margin are read.
    bandwidth : float
        -3 dB bandwidth of ``closed_loop``, rad/s (NaN if unstable).
    rise_time, settling_time : float
        s (10-90 % rise, 2 % settling), from ``control.step_info`` (NaN if unstable).
    overshoot : float
        Percent (NaN if unstable).
    """

    loop: control.LTI
    closed_loop: control.LTI
    poles: np.ndarray
    stable: bool
    gain_margin: float
    upper_gain_margin: float
    lower_gain_margin: float
    phase_margin: float
    stability_margin: float
    phase_crossover: float
    gain_crossover: float
    stability_frequency: float
    bandwidth: float
    rise_time: float
    overshoot: float
    settling_time: float

    @property
    def period(self) -> float | None:
        """The sample period of a discrete loop, ``None`` for a continuous one."""
        return None if control.isctime(self.loop, strict=True) else float(self.loop.dt)


def _margins(loop: control.LTI, returnall: bool) -> tuple:
    with warnings.catch_warnings():
        # 'best' falls back to the FRD method for discrete loops and says so.
        warnings.filterwarnings("ignore", message="stability_margins: Falling back")
        return control.stability_margins(loop, returnall=returnall)


def closed_loop_bandwidth(sys: control.LTI) -> float:
    """-3 dB bandwidth of a SISO closed loop, rad/s, continuous or discrete.

    Continuous: ``control.bandwidth``. Discrete: the first frequency below the
    Nyquist frequency where |T(e^{jωh})| drops 3 dB below the DC gain, by
    bisection (python-control 0.10.2's ``bandwidth`` evaluates discrete systems
    at the wrong point, see the module docstring).

    Parameters
    ----------
    sys : control.LTI
        A SISO system with finite DC gain.

    Returns
    -------
    float
        ``inf`` if the magnitude never drops by 3 dB (below Nyquist), NaN if
        the DC gain is infinite.
    """
    if control.isctime(sys, strict=True):
        return float(control.bandwidth(sys))
    dt = float(sys.dt)
    dc = abs(complex(np.squeeze(sys(1.0))))
    if not math.isfinite(dc):
        return math.nan

    def excess(w: float) -> float:
        return abs(complex(np.squeeze(sys(np.exp(1j * w * dt))))) - dc * _DB3

    omega = np.logspace(-4, math.log10(math.pi / dt), 4000)
    mag = np.abs(np.squeeze(sys(np.exp(1j * omega * dt))))
    below = np.flatnonzero(mag < dc * _DB3)
    if below.size == 0:
        return math.inf
    i = int(below[0])
    if i == 0:
        return float(omega[0])
    return float(scipy.optimize.brentq(excess, omega[i - 1], omega[i], xtol=1e-12))


def analyse_loop(loop: control.LTI, closed_loop: control.LTI | None = None) -> LoopAnalysis:
    """Margins, poles, bandwidth and step information of a SISO loop.

    Parameters
    ----------
    loop : control.LTI
        Loop transfer L at the plant input (negative feedback).
    closed_loop : control.LTI, optional
        Reference-to-output closed loop; default ``control.feedback(loop, 1)``.

    Returns
    -------
    LoopAnalysis
    """
    if closed_loop is None:
        closed_loop = control.feedback(loop, 1)
    gm, pm, sm, wpc, wgc, wms = _margins(loop, returnall=False)
    all_margins = _margins(loop, returnall=True)
    gms = np.asarray(all_margins[0], dtype=float)
    w180 = np.asarray(all_margins[3], dtype=float)
    wc = np.asarray(all_margins[4], dtype=float)
    # Not margins: crossings far below the gain crossover (the ω → 0 asymptote of
    # a loop with two integrators, whose phase tends to -180° while |L| → ∞) and
    # gains beyond 1/_GM_NEGLIGIBLE (round-off as the phase tends to -180° at ω → ∞).
    keep = gms < 1.0 / _GM_NEGLIGIBLE
    if wc.size:
        keep &= w180 >= _W_NEGLIGIBLE * wc.min()
    above = gms[keep & (gms > 1.0)]
    below = gms[keep & (gms < 1.0)]
    poles = np.asarray(control.poles(closed_loop))
    if control.isctime(closed_loop, strict=True):
        stable = bool(np.all(poles.real < 0.0))
    else:
        stable = bool(np.all(np.abs(poles) < 1.0))
    if stable:
        info = control.step_info(closed_loop)
        bandwidth = closed_loop_bandwidth(closed_loop)
    else:  # no step response or bandwidth to speak of
        info = dict.fromkeys(("RiseTime", "Overshoot", "SettlingTime"), math.nan)
        bandwidth = math.nan
    return LoopAnalysis(
        loop=loop,
        closed_loop=closed_loop,
        poles=poles,
        stable=stable,
        gain_margin=float(gm),
        upper_gain_margin=float(above.min()) if above.size else math.inf,
        lower_gain_margin=float(below.max()) if below.size else 0.0,
        phase_margin=float(pm),
        stability_margin=float(sm),
        phase_crossover=float(wpc),
        gain_crossover=float(wgc),
        stability_frequency=float(wms),
        bandwidth=bandwidth,
        rise_time=float(info["RiseTime"]),
        overshoot=float(info["Overshoot"]),
        settling_time=float(info["SettlingTime"]),
    )


# ---------------------------------------------------------------- pole placement


def desired_poles(
    bandwidth: float,
    damping: float,
    real_pole_ratios: tuple[float, ...] = DEFAULT_REAL_POLE_RATIOS,
) -> np.ndarray:
    """The poles a design asks for: a pair at ω_n, ζ and real poles at r_i ω_n.

    Parameters
    ----------
    bandwidth : float
        ω_n, rad/s (> 0).
    damping : float
        ζ (> 0); ζ ≥ 1 gives two real poles for the "pair".
    real_pole_ratios : tuple of float
        Each r_i > 0; the real poles are at -r_i ω_n.

    Returns
    -------
    ndarray of complex
        The pair first, then the real poles.

    Raises
    ------
    ValueError
        Naming ``bandwidth``, ``damping`` or ``real_pole_ratios``.
    """
    w = check_positive("bandwidth", bandwidth)
    z = check_positive("damping", damping)
    ratios = [check_positive("real_pole_ratios", r) for r in real_pole_ratios]
    root = complex(z * z - 1.0) ** 0.5
    pair = [-z * w + w * root, -z * w - w * root]
    return np.array(pair + [-r * w for r in ratios], dtype=complex)


def _poly(roots: np.ndarray) -> np.ndarray:
    return np.real(np.poly(roots))


def _pad(p: np.ndarray, n: int) -> np.ndarray:
    """Coefficients of degree ≤ n, highest first, as a length-(n+1) vector."""
    p = np.atleast_1d(np.asarray(p, dtype=float))
    return np.concatenate([np.zeros(n + 1 - p.size), p])


@dataclass(frozen=True)
class PlacedPid:
    """The result of a pole placement.

    Attributes
    ----------
    kp, ki, kd : float
        PID gains.
    tf : float
        Derivative-filter time constant T_f, s (0 for the unfiltered law PID).
    free_pole : float or None
        The closed-loop pole the structure fixes when the loop order exceeds the
        number of parameters (with the thruster lag), as a positive number: the
        pole is at -free_pole. ``None`` when all poles are placed.
    """

    kp: float
    ki: float
    kd: float
    tf: float
    free_pole: float | None


def _check_placed(placed: PlacedPid, what: str) -> PlacedPid:
    problems = []
    if placed.free_pole is not None and not placed.free_pole > 0.0:
        problems.append(
            f"the unplaced closed-loop pole is at {-placed.free_pole:.4g} (not stable); "
            "ask for slower real poles (real_pole_ratios) or a lower bandwidth"
        )
    if what == "filtered" and not placed.tf > 0.0:
        problems.append(f"T_f = {placed.tf:.4g} s is not positive; ask for faster real poles")
    if not placed.kp > 0.0:
        problems.append(f"Kp = {placed.kp:.4g} is not positive")
    if not placed.ki > 0.0:
        problems.append(f"Ki = {placed.ki:.4g} is not positive")
    if not placed.kd >= 0.0:
        problems.append(f"Kd = {placed.kd:.4g} is negative (the damping exceeds what is asked)")
    if problems:
        raise ValueError(f"PID pole placement ({what}): " + "; ".join(problems))
    return placed


def place_filtered_pid(
    channel: ChannelParams,
    bandwidth: float,
    damping: float,
    real_pole_ratios: tuple[float, float] = DEFAULT_REAL_POLE_RATIOS,
    thruster_lag: bool = True,
) -> PlacedPid:
    """Kp, Ki, Kd, T_f of C(s) = Kp + Ki/s + Kd s/(T_f s + 1) by pole placement.

    See the module docstring for the linear system solved.

    Parameters
    ----------
    channel : ChannelParams
        The decoupled channel (:func:`satsta.linear.channel_params`).
    bandwidth, damping : float
        ω_n (rad/s) and ζ of the dominant pair.
    real_pole_ratios : (float, float)
        The two real poles, as multiples of ω_n.
    thruster_lag : bool
        Design on the channel with its thruster lag (order 5, one free pole).

    Returns
    -------
    PlacedPid

    Raises
    ------
    ValueError
        For a non-positive argument, or a design that is unstable or not a PID
        with positive gains.
    """
    if len(real_pole_ratios) != 2:
        raise ValueError(f"real_pole_ratios: expected two ratios, got {real_pole_ratios!r}")
    p4 = _poly(desired_poles(bandwidth, damping, real_pole_ratios))
    a = channel.denominator(thruster_lag)
    free = a.size == 4  # a third-order plant denominator: order-5 loop
    n = a.size - 1 + 2  # degree of the characteristic polynomial
    lead = a[0]
    target = np.polymul([1.0, 0.0], p4) if free else p4
    cols = [
        _pad(np.polymul([1.0, 0.0, 0.0], a), n) - lead * _pad(target, n),  # T_f
        _pad([1.0, 0.0, 0.0], n),  # q2
        _pad([1.0, 0.0], n),  # q1
        _pad([1.0], n),  # q0
    ]
    if free:
        cols.append(-_pad(p4, n))  # μ = λ p5
    rhs = -_pad(np.polymul([1.0, 0.0], a), n)
    # The top-degree equation is λ = m T (T_f) identically; drop it.
    sol = np.linalg.solve(np.column_stack(cols)[1:], rhs[1:])
    tf, q2, q1, q0 = (float(x) for x in sol[:4])
    ki = q0
    kp = q1 - q0 * tf
    kd = q2 - kp * tf
    free_pole = float(sol[4] / (lead * tf)) if free else None
    return _check_placed(PlacedPid(kp=kp, ki=ki, kd=kd, tf=tf, free_pole=free_pole), "filtered")


def place_law_pid(
    channel: ChannelParams,
    bandwidth: float,
    damping: float,
    real_pole_ratio: float = DEFAULT_REAL_POLE_RATIOS[0],
    thruster_lag: bool = True,
) -> PlacedPid:
    """Kp, Ki, Kd of the unfiltered PID Kp + Ki/s + Kd s (velocity measured).

    The loop s a(s) + Kd s² + Kp s + Ki is matched to m (s² + 2ζω s + ω²)(s + r ω),
    times (s + p4) with the lag (p4 free, as in :func:`place_filtered_pid`).

    Parameters
    ----------
    channel : ChannelParams
        The decoupled channel.
    bandwidth, damping : float
        ω_n (rad/s) and ζ.
    real_pole_ratio : float
        The real pole, as a multiple of ω_n.
    thruster_lag : bool
        Design on the channel with its thruster lag.

    Returns
    -------
    PlacedPid
        With ``tf = 0``.

    Raises
    ------
    ValueError
        For a non-positive argument or a design without positive gains.
    """
    p3 = _poly(desired_poles(bandwidth, damping, (real_pole_ratio,)))
    a = channel.denominator(thruster_lag)
    free = a.size == 4
    n = a.size  # degree of s a(s)
    lead = a[0]
    cols = [_pad([1.0, 0.0, 0.0], n), _pad([1.0, 0.0], n), _pad([1.0], n)]
    if free:
        cols.append(-_pad(p3, n))  # ν = lead p4
    target = np.polymul([1.0, 0.0], p3) if free else p3
    rhs = lead * _pad(target, n) - _pad(np.polymul([1.0, 0.0], a), n)
    sol = np.linalg.solve(np.column_stack(cols)[1:], rhs[1:])
    kd, kp, ki = (float(x) for x in sol[:3])
    free_pole = float(sol[3] / lead) if free else None
    return _check_placed(PlacedPid(kp=kp, ki=ki, kd=kd, tf=0.0, free_pole=free_pole), "law")


# ---------------------------------------------------------------- the design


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
    tf = check_positive("tf", tf)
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
    w = check_positive("bandwidth", bandwidth)
    z = check_positive("damping", damping)
    h = check_positive("period", vehicle.control_period if period is None else period)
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


def _per_dof(name: str, value: float | np.ndarray) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (6,))
    for x in arr:
        check_positive(name, x)
    return arr.copy()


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
    w = _per_dof("bandwidth", bandwidth)
    z = _per_dof("damping", damping)
    check_positive("real_pole_ratio", real_pole_ratio)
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


def law_loop(
    vehicle: Vehicle,
    gains: PidGains,
    dof: int | str,
    *,
    period: float | None = None,
    discrete: bool = True,
    delay: bool = True,
    thruster_lag: bool = True,
) -> LoopAnalysis:
    """The loop of ``satsta.laws``' PID on one decoupled channel, as the law runs it.

    Plant: the channel with outputs [η_j, η̇_j]. Law (regulation, η̇d = 0):
    τ_k = Kp e_k + Ki I_k − Kd η̇_k, I_{k+1} = I_k + h e_k (``Controller.sample``),
    e = r − η. The loop is broken at the plant input:
    L = [Kp + Ki h/(z − 1), Kd] P(z) (continuous: Kp + Ki/s and Kd on η̇).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (plant).
    gains : PidGains
        The law's gains.
    dof : int or str
        The channel.
    period : float, optional
        Sample period h, s; default ``vehicle.control_period``.
    discrete : bool
        Analyse the sampled loop (ZOH plant); otherwise the continuous one.
    delay : bool
        Discrete only: add one sample of computational delay (the reference
        loop of ``satsta.reference`` has none).
    thruster_lag : bool
        Include the thruster lag in the plant.

    Returns
    -------
    LoopAnalysis
        ``closed_loop`` is the reference-step response r → η_j of the law.
    """
    j = dof_index(dof)
    p = channel_params(vehicle, j)
    kp, ki, kd = float(gains.kp[j]), float(gains.ki[j]), float(gains.kd[j])
    h = check_positive("period", vehicle.control_period if period is None else period)
    # Channel state space: x = [η, η̇ (, τ)], outputs [η, η̇].
    if thruster_lag and p.time_constant > 0.0:
        t = p.time_constant
        a = np.array(
            [
                [0.0, 1.0, 0.0],
                [-p.stiffness / p.inertia, -p.damping / p.inertia, 1.0 / p.inertia],
                [0.0, 0.0, -1.0 / t],
            ]
        )
        b = np.array([[0.0], [0.0], [1.0 / t]])
    else:
        a = np.array([[0.0, 1.0], [-p.stiffness / p.inertia, -p.damping / p.inertia]])
        b = np.array([[0.0], [1.0 / p.inertia]])
    c = np.zeros((2, a.shape[0]))
    c[0, 0] = c[1, 1] = 1.0
    plant = control.ss(a, b, c, np.zeros((2, 1)))
    if discrete:
        plant = discretize(plant, h, delay=delay)
        ak, bk = np.array([[1.0]]), np.array([[h, 0.0]])
        dt: float | bool = h
    else:
        ak, bk = np.array([[0.0]]), np.array([[1.0, 0.0]])
        dt = 0
    # Feedback law on y = [η, η̇]: u' = Kp η + Ki ∫η + Kd η̇, applied as u = −u'.
    law = control.ss(ak, bk, [[ki]], [[kp, kd]], dt)
    loop = _to_tf(law * plant)
    # Reference step r → η: u = Kp (r − η) + Ki I − Kd η̇, I⁺ = I + (h or ∫)(r − η).
    pa, pb, pc = plant.A, plant.B, plant.C
    n = pa.shape[0]
    acl = np.zeros((n + 1, n + 1))
    acl[:n, :n] = pa - pb @ (kp * pc[:1] + kd * pc[1:2])
    acl[:n, n:] = pb * ki
    acl[n:, :n] = -bk[0, 0] * pc[:1]
    acl[n, n] = ak[0, 0]
    bcl = np.vstack([pb * kp, [[bk[0, 0]]]])
    ccl = np.hstack([pc[:1], [[0.0]]])
    closed = control.ss(acl, bcl, ccl, [[0.0]], dt)
    return analyse_loop(loop, closed)


def _to_tf(sys: control.StateSpace) -> control.TransferFunction:
    """SISO state space to a transfer function without round-off leading zeros."""
    g = control.ss2tf(sys)
    num = np.atleast_1d(np.squeeze(g.num[0][0]))
    den = np.atleast_1d(np.squeeze(g.den[0][0]))
    tiny = 1e-12 * np.abs(num).max()
    nz = np.flatnonzero(np.abs(num) > tiny)
    num = num[nz[0] :] if nz.size else np.array([0.0])
    return control.tf(num, den, sys.dt)
