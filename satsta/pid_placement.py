"""PID pole placement on a decoupled channel: the linear (Diophantine) system and its solution.

Which loop
----------
Eq. (42)'s model feed-forward (M̂η η̈d + (Ĉη + D̂η) η̇d) cancels the nominal
dynamics along the reference, so with a perfect model the tracking error obeys
M ë + D ė + K e + PID(e) = (disturbance + the uncompensated g_η). Disturbance
rejection and robustness are therefore decided by the plain loop *plant + PID*
on the decoupled channel of :mod:`satsta.channels`,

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

"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from satsta.channels import ChannelParams
from satsta.checks import positive

#: Real closed-loop poles as multiples of ω_n: (the law design's real pole, the filter pole).
DEFAULT_REAL_POLE_RATIOS = (2.0, 3.0)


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
    w = positive("bandwidth", bandwidth)
    z = positive("damping", damping)
    ratios = [positive("real_pole_ratios", r) for r in real_pole_ratios]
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
        The decoupled channel (:func:`satsta.channels.channel_params`).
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


