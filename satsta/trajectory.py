"""Reference trajectories built from minimum-jerk segments.

A segment moves one DOF of ``eta = [x, y, z, phi, theta, psi]`` from the value
it holds at ``t0`` to ``target`` in ``duration`` seconds along

    p(s) = a + (b - a) (10 s^3 - 15 s^4 + 6 s^5),   s = (t - t0) / T,

whose velocity and acceleration vanish at both ends, so a chain of segments
separated by holds is C^2 and the feed-forward terms ``eta_d_dot`` and
``eta_d_ddot`` needed by the controller are continuous. Between (and before
and after) segments the DOF holds its last value.

Angles are in radians and are *not* wrapped: wrapping a reference would put
a jump into an otherwise smooth signal. Wrap tracking errors instead.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from numpy.typing import ArrayLike, NDArray

from satsta.conventions import DOF_NAMES, N_DOF, dof_index

__all__ = [
    "NOMINAL_T_FINAL",
    "Segment",
    "Trajectory",
    "min_jerk",
    "nominal_depth_yaw",
]

#: Duration [s] of the default scenario returned by :func:`nominal_depth_yaw`.
NOMINAL_T_FINAL = 60.0


def min_jerk(
    s: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Normalised minimum-jerk profile and its derivatives with respect to s.

    Parameters
    ----------
    s : array_like
        Normalised time in [0, 1] (not clipped).

    Returns
    -------
    (h, dh, ddh)
        ``h = 10 s^3 - 15 s^4 + 6 s^5``, ``dh = 30 s^2 (1 - s)^2`` and
        ``ddh = 60 s (1 - s)(1 - 2 s)``, arrays of the shape of `s`.
        Chain rule for a segment of duration T: multiply by ``1/T`` and
        ``1/T^2`` for the time derivatives.
    """
    s = np.asarray(s, dtype=float)
    h = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    dh = 30.0 * s * s * (1.0 - s) ** 2
    ddh = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
    return h, dh, ddh


@dataclass(frozen=True)
class Segment:
    """One minimum-jerk move of a single DOF.

    Parameters
    ----------
    dof : int or str
        DOF index 0..5 or name (``'z'``, ``'psi'``, ...). Normalised to the
        integer index on construction.
    t0 : float
        Start time [s].
    duration : float
        Duration T > 0 [s].
    target : float
        Value reached at ``t0 + duration`` [m or rad]. The start value is
        whatever the DOF holds at ``t0``.
    """

    dof: int | str
    t0: float
    duration: float
    target: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "dof", dof_index(self.dof))
        for name in ("t0", "duration", "target"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f"Segment.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, value)
        if self.duration <= 0.0:
            raise ValueError(f"Segment.duration must be > 0, got {self.duration!r}")

    @property
    def t_end(self) -> float:
        """End time ``t0 + duration`` [s]."""
        return self.t0 + self.duration


class _DofPlan:
    """Precomputed segment table of one DOF, shared by scalar and vector paths."""

    __slots__ = ("a", "b", "ends", "inv_t", "inv_t2", "rows", "starts", "starts_list")

    def __init__(self, start_value: float, segs: Sequence[Segment]) -> None:
        a = []
        held = start_value
        for seg in segs:
            a.append(held)
            held = seg.target
        self.starts_list = [s.t0 for s in segs]
        # Scalar path: one tuple of Python floats per segment, since indexing
        # NumPy arrays element by element is slower than plain lists.
        self.rows = [
            (s.t0, s.t_end, a_k, s.target, 1.0 / s.duration) for s, a_k in zip(segs, a, strict=True)
        ]
        self.starts = np.array(self.starts_list)
        self.ends = np.array([s.t_end for s in segs])
        self.a = np.array(a)
        self.b = np.array([s.target for s in segs])
        self.inv_t = 1.0 / np.array([s.duration for s in segs])
        self.inv_t2 = self.inv_t**2


class Trajectory:
    """Piecewise minimum-jerk reference ``eta_d(t)`` for the six DOFs.

    Parameters
    ----------
    eta0 : array_like, shape (6,)
        Initial reference, held by each DOF until its first segment.
    segments : iterable of Segment
        Moves in any order; segments of the same DOF must not overlap (one may
        start exactly when the previous one ends).
    t_final : float, optional
        Nominal end time of the scenario [s]; defaults to the end of the last
        segment (or 0 if there are none). Evaluation beyond it is allowed and
        holds the final values.

    Raises
    ------
    ValueError
        If `eta0` is not 6 finite values, segments of one DOF overlap, or
        `t_final` is before the last segment ends.
    """

    def __init__(
        self,
        eta0: ArrayLike,
        segments: Iterable[Segment] = (),
        t_final: float | None = None,
    ) -> None:
        eta0_arr = np.asarray(eta0, dtype=float)
        if eta0_arr.shape != (N_DOF,):
            raise ValueError(f"eta0 must have shape (6,), got {eta0_arr.shape}")
        if not np.all(np.isfinite(eta0_arr)):
            raise ValueError("eta0 contains non-finite values")
        segs = list(segments)
        for seg in segs:
            if not isinstance(seg, Segment):
                raise TypeError(f"segments must be Segment instances, got {type(seg).__name__}")

        per_dof: dict[int, list[Segment]] = {}
        for seg in sorted(segs, key=lambda s: (s.dof, s.t0)):
            per_dof.setdefault(int(seg.dof), []).append(seg)
        for dof, lst in per_dof.items():
            for prev, nxt in pairwise(lst):
                if nxt.t0 < prev.t_end:
                    raise ValueError(
                        f"overlapping segments on DOF {dof} ({DOF_NAMES[dof]!r}): "
                        f"[{prev.t0:g}, {prev.t_end:g}] and [{nxt.t0:g}, {nxt.t_end:g}]"
                    )

        self._eta0 = eta0_arr
        self._segments: tuple[Segment, ...] = tuple(s for lst in per_dof.values() for s in lst)
        self._plans: tuple[tuple[int, _DofPlan], ...] = tuple(
            (dof, _DofPlan(float(eta0_arr[dof]), lst)) for dof, lst in sorted(per_dof.items())
        )
        # DOFs without segments never change, so their value is a constant baseline.
        self._base = eta0_arr.copy()

        last_end = max((s.t_end for s in segs), default=0.0)
        if t_final is None:
            self._t_final = last_end
        else:
            t_final = float(t_final)
            if not math.isfinite(t_final) or t_final < last_end:
                raise ValueError(
                    f"t_final={t_final!r} must be finite and >= the last segment end {last_end:g}"
                )
            self._t_final = t_final

    @property
    def eta0(self) -> NDArray[np.float64]:
        """Initial reference, shape (6,) (a copy)."""
        return self._eta0.copy()

    @property
    def segments(self) -> tuple[Segment, ...]:
        """All segments, sorted by DOF then start time."""
        return self._segments

    @property
    def t_final(self) -> float:
        """Nominal end time of the scenario [s]."""
        return self._t_final

    def evaluate(
        self, t: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Reference position, velocity and acceleration at time(s) `t`.

        Parameters
        ----------
        t : float or array_like
            Time [s] or array of times (any values; before/after the segments
            the held values are returned with zero derivatives).

        Returns
        -------
        (eta_d, eta_d_dot, eta_d_ddot)
            Each of shape (6,) for scalar `t`, or ``np.shape(t) + (6,)`` for an
            array (``(n, 6)`` for 1-D `t`).

        Raises
        ------
        ValueError
            If `t` contains non-finite values.
        """
        if isinstance(t, (float, int)) or np.ndim(t) == 0:
            return self._evaluate_scalar(float(t))  # type: ignore[arg-type]
        return self._evaluate_array(np.asarray(t, dtype=float))

    __call__ = evaluate

    def _evaluate_scalar(
        self, t: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        # Called once per control step: stay on Python floats and bisect, and
        # allocate nothing but the three 6-vectors that are returned.
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, got {t!r}")
        pos = self._base.copy()
        vel = np.zeros(N_DOF)
        acc = np.zeros(N_DOF)
        for dof, plan in self._plans:
            k = bisect_right(plan.starts_list, t) - 1
            if k < 0:
                continue  # before the first segment: baseline eta0 already set
            t0, t_end, a, b, inv_t = plan.rows[k]
            if t < t_end:
                s = (t - t0) * inv_t
                d = b - a
                pos[dof] = a + d * (s * s * s * (10.0 + s * (-15.0 + 6.0 * s)))
                om = 1.0 - s
                vel[dof] = d * inv_t * 30.0 * s * s * om * om
                acc[dof] = d * inv_t * inv_t * 60.0 * s * om * (1.0 - 2.0 * s)
            else:
                # Hold branch also covers t == end exactly, so endpoints are exact.
                pos[dof] = b
        return pos, vel, acc

    def _evaluate_array(
        self, t: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        if not np.all(np.isfinite(t)):
            raise ValueError("t contains non-finite values")
        shape = t.shape
        tf = t.ravel()
        n = tf.shape[0]
        pos = np.tile(self._base, (n, 1))
        vel = np.zeros((n, N_DOF))
        acc = np.zeros((n, N_DOF))
        for dof, plan in self._plans:
            k = np.searchsorted(plan.starts, tf, side="right") - 1
            started = k >= 0
            kc = np.maximum(k, 0)
            inside = started & (tf < plan.ends[kc])
            a = plan.a[kc]
            b = plan.b[kc]
            inv_t = plan.inv_t[kc]
            # Only samples inside a segment use the polynomial; clipping s keeps
            # the others harmless before np.where discards them.
            s = np.clip((tf - plan.starts[kc]) * inv_t, 0.0, 1.0)
            h, dh, ddh = min_jerk(s)
            d = b - a
            pos[:, dof] = np.where(inside, a + d * h, np.where(started, b, a))
            vel[:, dof] = np.where(inside, d * inv_t * dh, 0.0)
            acc[:, dof] = np.where(inside, d * plan.inv_t2[kc] * ddh, 0.0)
        out_shape = (*shape, N_DOF)
        return pos.reshape(out_shape), vel.reshape(out_shape), acc.reshape(out_shape)

    def __repr__(self) -> str:
        return (
            f"Trajectory(eta0={self._eta0.tolist()}, segments={list(self._segments)}, "
            f"t_final={self._t_final:g})"
        )


def nominal_depth_yaw(
    z_levels: tuple[float, float, float] = (0.1, 0.5, 0.25),
    psi_peak: float = math.pi / 2.0,
    t_final: float = NOMINAL_T_FINAL,
) -> Trajectory:
    """The project's default depth-and-yaw scenario (paper, Sec. 5.4).

    Timeline (T = 10 s per move, x = y = phi = theta = 0 throughout):

    * depth z (positive down): ``z0`` until 2 s, to ``z1`` over [2, 12] s,
      hold 18 s, to ``z2`` over [30, 40] s, hold until `t_final`;
    * yaw psi: 0 until 5 s, to `psi_peak` over [5, 15] s, hold, back to 0 over
      [35, 45] s, hold until `t_final`.

    The yaw moves are offset from the depth moves by 3-5 s so the two
    DOFs are not commanded at exactly the same instant, while still both
    moving at once (coupled manoeuvre) for most of each move; every move ends
    at least 15 s before `t_final`, leaving time to observe steady state.

    Parameters
    ----------
    z_levels : (float, float, float)
        Depths ``(z0, z1, z2)`` [m]; default 0.1 -> 0.5 -> 0.25 m.
    psi_peak : float
        Yaw reached by the first turn [rad]; default pi/2 (90 deg).
    t_final : float
        Scenario duration [s], default 60 s; must be >= 45 s.

    Returns
    -------
    Trajectory
        Reference with ``eta0 = [0, 0, z0, 0, 0, 0]``.
    """
    z0, z1, z2 = (float(v) for v in z_levels)
    segments = [
        Segment("z", 2.0, 10.0, z1),
        Segment("z", 30.0, 10.0, z2),
        Segment("psi", 5.0, 10.0, psi_peak),
        Segment("psi", 35.0, 10.0, 0.0),
    ]
    return Trajectory([0.0, 0.0, z0, 0.0, 0.0, 0.0], segments, t_final=t_final)
