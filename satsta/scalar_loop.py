"""The scalar closed loop (18) of the sliding variable under Sat-STA, and the nominal STA's.

With s1 = σ (16) and s2 = λ + w (17), one DOF of the closed loop is

    ṡ1 = −k1·sat_δ(|s1|^½)·sgn(s1) + s2,  ṡ2 = −k2·sgn(s1) − k3·s2 + ρ(t),

with ρ = k3 w + ẇ; the nominal STA is the same loop with k3 = 0 and no
saturation. These simulations check the gain conditions of
:mod:`satsta.conditions` on the loop they are proved for.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from satsta.checks import positive

__all__ = ["ScalarLoopResult", "simulate_scalar_loop", "simulate_scalar_sta"]


@dataclass(frozen=True, eq=False)
class ScalarLoopResult:
    """Trajectory of the scalar loop (18).

    Attributes
    ----------
    t : ndarray, shape (N + 1,)
        Time samples, t[0] = 0.
    s1, s2 : ndarray, shape (N + 1,)
        States of (18): s1 = σ (16), s2 = λ + w (17).
    u_prop : ndarray, shape (N + 1,)
        The proportional term −k1·sat_δ(|s1|^½)·sgn(s1) (without saturation for
        the nominal STA), so |u_prop| ≤ k1·δ for Sat-STA by (14).
    """

    t: NDArray[np.float64]
    s1: NDArray[np.float64]
    s2: NDArray[np.float64]
    u_prop: NDArray[np.float64]


def _integrate(
    k1: float,
    k2: float,
    k3: float,
    delta: float,
    rho: Callable[[float], float] | float | None,
    s0: Sequence[float],
    t_final: float,
    dt: float,
) -> ScalarLoopResult:
    t_final = positive("t_final", t_final)
    dt = positive("dt", dt)
    if dt > t_final:
        raise ValueError(f"dt must be <= t_final, got dt={dt!r}, t_final={t_final!r}")
    if k3 * dt >= 1.0:
        # Explicit Euler on the leakage −k3·s2 needs k3·dt < 1 to stay contractive.
        raise ValueError(f"dt must be < 1/k3 = {1.0 / k3!r} for explicit Euler, got {dt!r}")
    s0a = np.asarray(s0, dtype=float)
    if s0a.shape != (2,) or not np.isfinite(s0a).all():
        raise ValueError(f"s0 must be two finite numbers [s1(0), s2(0)], got {s0!r}")
    if rho is None:
        rho_fn: Callable[[float], float] = lambda _t: 0.0  # noqa: E731
    elif callable(rho):
        rho_fn = rho
    else:
        try:
            c = float(rho)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"rho must be a callable, a number or None, got {rho!r}") from exc
        if not math.isfinite(c):
            raise ValueError(f"rho must be finite, got {rho!r}")
        rho_fn = lambda _t: c  # noqa: E731

    n = math.ceil(t_final / dt - 1e-9)
    t = np.arange(n + 1) * dt
    s1 = np.empty(n + 1)
    s2 = np.empty(n + 1)
    up = np.empty(n + 1)
    x1, x2 = float(s0a[0]), float(s0a[1])
    # Plain Python floats: much faster than numpy scalars in a per-step loop.
    for i in range(n + 1):
        sg = (x1 > 0) - (x1 < 0)
        u = -k1 * min(math.sqrt(abs(x1)), delta) * sg
        s1[i], s2[i], up[i] = x1, x2, u
        if i == n:
            break
        r = float(rho_fn(float(t[i])))
        if not math.isfinite(r):
            raise ValueError(f"rho returned {r!r} at step {i} (t = {t[i]!r})")
        x1, x2 = x1 + dt * (u + x2), x2 + dt * (-k2 * sg - k3 * x2 + r)
    return ScalarLoopResult(t=t, s1=s1, s2=s2, u_prop=up)


def simulate_scalar_loop(
    k1: float,
    k2: float,
    k3: float,
    delta: float,
    rho: Callable[[float], float] | float | None,
    s0: Sequence[float],
    t_final: float,
    *,
    dt: float = 1e-4,
) -> ScalarLoopResult:
    """Integrate the scalar Sat-STA closed loop (18).

    ṡ1 = −k1·sat_δ(|s1|^½)·sgn(s1) + s2,  ṡ2 = −k2·sgn(s1) − k3·s2 + ρ(t).

    Method: explicit (forward) Euler with a fixed step ``dt``. The right-hand
    side is discontinuous in s1 (sgn), so adaptive solvers such as
    ``solve_ivp`` either shrink the step to nothing near s1 = 0 or chatter with
    error estimates that do not mean anything across the switching surface.
    A fixed step is what a sampled controller does and gives the known
    discrete sliding accuracy of the STA, |s1| = O(dt²), |s2| = O(dt).
    sgn(0) = 0. With k3·dt < 1 (enforced), |s2| stays ≤ max(|s2(0)|, (k2 + L)/k3)
    when |ρ| ≤ L, in the discrete scheme as in continuous time.

    Parameters
    ----------
    k1, k2, k3, delta : float
        Gains and saturation level of (11)–(13), > 0 (``delta`` may be ``inf``).
    rho : callable t -> float, float or None
        The perturbation ρ(t) = k3 w + ẇ of (18); a constant, or None for 0.
    s0 : sequence of 2 floats
        Initial state [s1(0), s2(0)].
    t_final : float
        End time, > 0.
    dt : float
        Step, 0 < dt ≤ t_final and dt < 1/k3.

    Returns
    -------
    ScalarLoopResult
        Samples at t = 0, dt, ..., N·dt with N = ceil(t_final/dt).
    """
    return _integrate(
        positive("k1", k1),
        positive("k2", k2),
        positive("k3", k3),
        positive("delta", delta, allow_inf=True),
        rho, s0, t_final, dt,
    )


def simulate_scalar_sta(
    k1: float,
    k2: float,
    rho: Callable[[float], float] | float | None,
    s0: Sequence[float],
    t_final: float,
    *,
    dt: float = 1e-4,
) -> ScalarLoopResult:
    """Integrate the nominal STA loop: (18) with k3 = 0 and no saturation ((38)–(39)).

    ṡ1 = −k1·|s1|^½·sgn(s1) + s2,  ṡ2 = −k2·sgn(s1) + ρ(t), where now ρ = ẇ.
    Same scheme and arguments as :func:`simulate_scalar_loop`, without k3 and δ.
    """
    return _integrate(
        positive("k1", k1), positive("k2", k2), 0.0, math.inf, rho, s0, t_final, dt
    )
