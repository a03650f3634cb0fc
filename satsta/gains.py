"""Gain conditions and gain design for the saturated super-twisting algorithm (Sat-STA).

Everything here works per DOF: each function accepts scalars or 1-d arrays of
per-DOF values and combines them with numpy broadcasting.

Sources
-------
* Sat-STA conditions, eq. (29) of the paper (Guerrero et al.), taken from
  Golkani, Koch, Reichhartinger, Horn (2018). Errata: the ε printed in (29) is
  the saturation level δ of (13) (NOTES.md §1)::

      k1 > 0,  k3 > 0,
      k2 > 4L + 9L²/(2k1²) + k1²/2,
      δ  > k2/k3² + 2k2/(6k2 + k1²).

* Nominal STA sufficient conditions (Levant 1993; NOTES.md §2)::

      k2 > L,  k1² ≥ 4L(k2 + L)/(k2 − L).

What L bounds
-------------
In the proof of (29) the constant L (L_M in (28)) multiplies the perturbation
ρ(t) = k3 w(t) + ẇ(t) of the scalar loop (18): e.g. k3 s1 ρ ≤ k3 L |s1| in (28).
So for Sat-STA, L must bound |ρ|, not only |ẇ| as (8) suggests. With
|w| ≤ W and |ẇ| ≤ W' a valid choice is L = k3 W + W' (see
:func:`perturbation_bound`). For the nominal STA (k3 = 0) the same loop has
ρ = ẇ, so an L that is valid for Sat-STA is also valid for Levant's condition.

Margins
-------
Every :class:`Condition` reports the absolute margin ``value − bound`` in the
units of the left-hand side. A condition holds when the margin is > 0
(strict inequalities) or ≥ 0 (Levant's k1² ≥ ... condition).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

__all__ = [
    "Condition",
    "DesignedGains",
    "GainReport",
    "ScalarLoopResult",
    "check_gains",
    "design_sta_gains",
    "format_table",
    "min_delta",
    "min_k2",
    "perturbation_bound",
    "sat",
    "sat_sta_conditions",
    "simulate_scalar_loop",
    "simulate_scalar_sta",
    "sta_conditions",
]

FloatOrArray = float | NDArray[np.float64]

EQ_29 = "(29)"
EQ_LEVANT = "Levant 1993"


# --------------------------------------------------------------------------- #
# Input validation
# --------------------------------------------------------------------------- #


def _as_float_array(name: str, x: ArrayLike) -> NDArray[np.float64]:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or a 1-d array of numbers, got {x!r}") from exc
    if a.ndim > 1:
        raise ValueError(
            f"{name} must be a scalar or a 1-d array of per-DOF values, got shape {a.shape}"
        )
    return a


def _first_bad(a: NDArray[np.float64], bad: NDArray[np.bool_]) -> str:
    # Name the first offending element so the message points at one DOF.
    if a.ndim == 0:
        return f"{float(a)!r}"
    i = int(np.flatnonzero(bad)[0])
    return f"{float(a[i])!r} at DOF {i}"


def _check_finite(name: str, a: NDArray[np.float64]) -> None:
    bad = ~np.isfinite(a)
    if bad.any():
        raise ValueError(f"{name} must be finite (not NaN or inf), got {_first_bad(a, bad)}")


def _check_positive(name: str, a: NDArray[np.float64]) -> None:
    _check_finite(name, a)
    bad = ~(a > 0)
    if bad.any():
        raise ValueError(f"{name} must be > 0, got {_first_bad(a, bad)}")


def _check_nonnegative(name: str, a: NDArray[np.float64]) -> None:
    _check_finite(name, a)
    bad = ~(a >= 0)
    if bad.any():
        raise ValueError(f"{name} must be >= 0, got {_first_bad(a, bad)}")


def _broadcast(**arrays: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    try:
        out = np.broadcast_arrays(*arrays.values())
    except ValueError:
        shapes = ", ".join(f"{k} (length {v.size})" for k, v in arrays.items() if v.ndim == 1)
        raise ValueError(f"mismatched per-DOF lengths: {shapes}") from None
    return [np.array(o, dtype=float) for o in out]


def _scalar_or_array(a: NDArray[np.float64]) -> FloatOrArray:
    return float(a) if a.ndim == 0 else a


# --------------------------------------------------------------------------- #
# Saturation (13)
# --------------------------------------------------------------------------- #


def sat(q: ArrayLike, delta: ArrayLike) -> FloatOrArray:
    """Saturation function sat_δ of eq. (13).

    sat_δ(q) = q for |q| < δ, δ·sgn(q) for |q| ≥ δ. In the control law (11) it is
    applied to √|σ|, so 0 ≤ sat_δ(|q|^½) ≤ δ, property (14).

    Parameters
    ----------
    q : float or array
        Argument.
    delta : float or array
        Saturation level δ > 0 (``np.inf`` gives the identity, i.e. no saturation).

    Returns
    -------
    float or ndarray
        sat_δ(q), broadcast over ``q`` and ``delta``.
    """
    d = np.asarray(delta, dtype=float)
    if np.isnan(d).any() or (d <= 0).any():
        raise ValueError(f"delta must be > 0, got {delta!r}")
    # clip is exactly (13): |q| ≥ δ maps to ±δ, including |q| = δ.
    out = np.clip(np.asarray(q, dtype=float), -d, d)
    return _scalar_or_array(np.asarray(out))


# --------------------------------------------------------------------------- #
# Bounds of (29)
# --------------------------------------------------------------------------- #


def _min_k2_raw(L: NDArray[np.float64], k1: NDArray[np.float64]) -> NDArray[np.float64]:
    # (L/k1)² instead of L²/k1² so that large L does not overflow.
    return 4.0 * L + 4.5 * (L / k1) ** 2 + 0.5 * k1**2


def _min_delta_raw(
    k1: NDArray[np.float64], k2: NDArray[np.float64], k3: NDArray[np.float64]
) -> NDArray[np.float64]:
    return k2 / k3**2 + 2.0 * k2 / (6.0 * k2 + k1**2)


def _levant_k1sq_bound(L: NDArray[np.float64], k2: NDArray[np.float64]) -> NDArray[np.float64]:
    # The formula only means something once k2 > L; below that no k1 helps,
    # so report an infinite bound instead of a misleading negative one.
    with np.errstate(divide="ignore", invalid="ignore"):
        b = 4.0 * L * (k2 + L) / (k2 - L)
    return np.where(k2 > L, b, np.inf)


def min_k2(L: ArrayLike, k1: ArrayLike) -> FloatOrArray:
    """Infimum of k2 in (29): 4L + 9L²/(2k1²) + k1²/2.

    The condition is strict (k2 > bound), so a design must add a strictly
    positive margin to this value; :func:`design_sta_gains` uses
    (1 + margin)·min_k2.

    Parameters
    ----------
    L : float or array
        Bound on |ρ| in (18) (see the module docstring), L ≥ 0.
    k1 : float or array
        Gain k1 > 0.

    Returns
    -------
    float or ndarray
        The bound, per DOF.
    """
    La = _as_float_array("L", L)
    k1a = _as_float_array("k1", k1)
    _check_nonnegative("L", La)
    _check_positive("k1", k1a)
    La, k1a = _broadcast(L=La, k1=k1a)
    return _scalar_or_array(_min_k2_raw(La, k1a))


def min_delta(k1: ArrayLike, k2: ArrayLike, k3: ArrayLike) -> FloatOrArray:
    """Infimum of the saturation level δ in (29): k2/k3² + 2k2/(6k2 + k1²).

    (29) prints ε; per the errata it is δ of (13). The condition is strict, so
    a design must add a strictly positive margin; :func:`design_sta_gains` uses
    (1 + margin)·min_delta.

    Parameters
    ----------
    k1, k2, k3 : float or array
        Positive gains, per DOF.

    Returns
    -------
    float or ndarray
        The bound, per DOF.
    """
    k1a = _as_float_array("k1", k1)
    k2a = _as_float_array("k2", k2)
    k3a = _as_float_array("k3", k3)
    for name, a in (("k1", k1a), ("k2", k2a), ("k3", k3a)):
        _check_positive(name, a)
    k1a, k2a, k3a = _broadcast(k1=k1a, k2=k2a, k3=k3a)
    return _scalar_or_array(_min_delta_raw(k1a, k2a, k3a))


def perturbation_bound(w_max: ArrayLike, w_dot_max: ArrayLike, k3: ArrayLike) -> FloatOrArray:
    """A valid L for (29): sup|ρ| ≤ k3·sup|w| + sup|ẇ|, with ρ = k3 w + ẇ from (18).

    Parameters
    ----------
    w_max : float or array
        Bound on |w(t)| (the matched disturbance of (15)), ≥ 0.
    w_dot_max : float or array
        Bound on |ẇ(t)|, the L of (8), ≥ 0.
    k3 : float or array
        Leakage gain k3 ≥ 0 (0 gives the nominal-STA bound L = sup|ẇ|).

    Returns
    -------
    float or ndarray
        L, per DOF.
    """
    wa = _as_float_array("w_max", w_max)
    wda = _as_float_array("w_dot_max", w_dot_max)
    k3a = _as_float_array("k3", k3)
    for name, a in (("w_max", wa), ("w_dot_max", wda), ("k3", k3a)):
        _check_nonnegative(name, a)
    wa, wda, k3a = _broadcast(w_max=wa, w_dot_max=wda, k3=k3a)
    return _scalar_or_array(k3a * wa + wda)


# --------------------------------------------------------------------------- #
# Conditions
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class Condition:
    """One gain condition evaluated for one DOF.

    Attributes
    ----------
    name : str
        The inequality, e.g. ``"k2 > 4L + 9L²/(2k1²) + k1²/2"``.
    equation : str
        Where it comes from: ``"(29)"`` or ``"Levant 1993"``.
    dof : int or None
        0-based DOF index, or None when all inputs were scalars.
    value : float
        Left-hand side.
    bound : float
        Right-hand side (``inf`` when it cannot be met, see :func:`sta_conditions`).
    holds : bool
        Whether the inequality holds.
    margin : float
        Absolute margin ``value − bound`` (same units as ``value``); > 0 for a
        strict inequality to hold, ≥ 0 for a non-strict one.
    strict : bool
        True for ``>``, False for ``≥``.
    """

    name: str
    equation: str
    dof: int | None
    value: float
    bound: float
    holds: bool
    margin: float
    strict: bool = True


def _rows(
    name: str,
    equation: str,
    value: NDArray[np.float64],
    bound: NDArray[np.float64],
    *,
    strict: bool = True,
) -> list[Condition]:
    holds = value > bound if strict else value >= bound
    margin = value - bound
    if value.ndim == 0:
        return [
            Condition(name, equation, None, float(value), float(bound), bool(holds),
                      float(margin), strict)
        ]
    return [
        Condition(name, equation, i, float(value[i]), float(bound[i]), bool(holds[i]),
                  float(margin[i]), strict)
        for i in range(value.size)
    ]


def _validate_sat_sta(
    L: ArrayLike, k1: ArrayLike, k2: ArrayLike, k3: ArrayLike, delta: ArrayLike
) -> list[NDArray[np.float64]]:
    La = _as_float_array("L", L)
    _check_nonnegative("L", La)
    arrays = {"k1": k1, "k2": k2, "k3": k3, "delta": delta}
    converted = {}
    for name, x in arrays.items():
        a = _as_float_array(name, x)
        _check_positive(name, a)
        converted[name] = a
    return _broadcast(L=La, **converted)


def _validate_sta(L: ArrayLike, k1: ArrayLike, k2: ArrayLike) -> list[NDArray[np.float64]]:
    La = _as_float_array("L", L)
    _check_nonnegative("L", La)
    k1a = _as_float_array("k1", k1)
    k2a = _as_float_array("k2", k2)
    _check_positive("k1", k1a)
    _check_positive("k2", k2a)
    return _broadcast(L=La, k1=k1a, k2=k2a)


def _group_by_dof(groups: list[list[Condition]]) -> list[Condition]:
    # One block per DOF reads better in a table than one block per condition.
    return [c for row in zip(*groups, strict=True) for c in row]


def sat_sta_conditions(
    L: ArrayLike, k1: ArrayLike, k2: ArrayLike, k3: ArrayLike, delta: ArrayLike
) -> list[Condition]:
    """Evaluate the Sat-STA gain conditions (29) per DOF.

    (29) with the errata applied (its ε is the saturation level δ of (13)),
    from Golkani, Koch, Reichhartinger, Horn (2018)::

        k1 > 0, k3 > 0, k2 > 4L + 9L²/(2k1²) + k1²/2, δ > k2/k3² + 2k2/(6k2 + k1²)

    Parameters
    ----------
    L : float or array
        Bound on |ρ(t)| = |k3 w + ẇ| of the loop (18), L ≥ 0 and finite.
    k1, k2, k3, delta : float or array
        Gains of (11)–(12) and the saturation level δ of (13), all > 0.

    Returns
    -------
    list of Condition
        Four conditions per DOF, ordered by DOF.

    Raises
    ------
    ValueError
        For NaN/inf, L < 0, a non-positive gain or δ (the bounds divide by k1
        and k3), or per-DOF arrays of different lengths. The message names the
        argument.
    """
    La, k1a, k2a, k3a, da = _validate_sat_sta(L, k1, k2, k3, delta)
    zero = np.zeros_like(La)
    return _group_by_dof([
        _rows("k1 > 0", EQ_29, k1a, zero),
        _rows("k3 > 0", EQ_29, k3a, zero),
        _rows("k2 > 4L + 9L²/(2k1²) + k1²/2", EQ_29, k2a, _min_k2_raw(La, k1a)),
        _rows("δ > k2/k3² + 2k2/(6k2 + k1²)", EQ_29, da, _min_delta_raw(k1a, k2a, k3a)),
    ])


def sta_conditions(L: ArrayLike, k1: ArrayLike, k2: ArrayLike) -> list[Condition]:
    """Evaluate Levant's (1993) sufficient conditions for the nominal STA (38)–(39).

    ``k2 > L`` and ``k1² ≥ 4L(k2 + L)/(k2 − L)`` (NOTES.md §2), with L the bound
    on |ẇ| (ρ of (18) with k3 = 0). When k2 ≤ L the second bound is reported as
    ``inf`` (no k1 satisfies it) rather than the formula's meaningless value.

    Parameters
    ----------
    L : float or array
        Bound on the derivative of the disturbance, L ≥ 0 and finite.
    k1, k2 : float or array
        STA gains, > 0.

    Returns
    -------
    list of Condition
        Two conditions per DOF, ordered by DOF.

    Raises
    ------
    ValueError
        For NaN/inf, L < 0, a non-positive gain, or mismatched per-DOF lengths.
    """
    La, k1a, k2a = _validate_sta(L, k1, k2)
    return _group_by_dof([
        _rows("k2 > L", EQ_LEVANT, k2a, La),
        _rows("k1² ≥ 4L(k2+L)/(k2−L)", EQ_LEVANT, k1a**2, _levant_k1sq_bound(La, k2a),
              strict=False),
    ])


def format_table(
    conditions: Sequence[Condition], dof_names: Sequence[str] | None = None
) -> str:
    """Render conditions as a plain-text table.

    Columns: DOF, condition (with its source equation), value, bound, margin, ok.

    Parameters
    ----------
    conditions : sequence of Condition
        As returned by :func:`sat_sta_conditions` / :func:`sta_conditions`.
    dof_names : sequence of str, optional
        Labels for DOF indices (e.g. ``["x", "y", "z", "φ", "θ", "ψ"]``);
        default prints the 0-based index, ``-`` for scalar inputs.

    Returns
    -------
    str
        The table, lines joined by ``\\n``, no trailing newline.
    """
    header = ("DOF", "condition", "value", "bound", "margin", "ok")
    rows: list[tuple[str, ...]] = []
    for c in conditions:
        if c.dof is None:
            dof = "-"
        elif dof_names is not None:
            dof = dof_names[c.dof]
        else:
            dof = str(c.dof)
        rows.append((
            dof,
            f"{c.name}  {c.equation}",
            f"{c.value:.6g}",
            f"{c.bound:.6g}",
            f"{c.margin:.6g}",
            "yes" if c.holds else "NO",
        ))
    widths = [max(len(r[j]) for r in [header, *rows]) for j in range(len(header))]
    # Text columns left-aligned, numbers right-aligned so digits line up.
    align = ["<", "<", ">", ">", ">", "<"]

    def line(r: tuple[str, ...]) -> str:
        return "  ".join(f"{v:{a}{w}}" for v, a, w in zip(r, align, widths, strict=True)).rstrip()

    sep = "  ".join("-" * w for w in widths)
    return "\n".join([line(header), sep, *(line(r) for r in rows)])


@dataclass(frozen=True)
class GainReport:
    """Result of :func:`check_gains`.

    Attributes
    ----------
    conditions : tuple of Condition
        All evaluated conditions.
    dof_names : tuple of str or None
        Labels used when printing.
    """

    conditions: tuple[Condition, ...]
    dof_names: tuple[str, ...] | None = None

    @property
    def ok(self) -> bool:
        """True when every condition holds."""
        return all(c.holds for c in self.conditions)

    @property
    def failures(self) -> list[Condition]:
        """The conditions that do not hold."""
        return [c for c in self.conditions if not c.holds]

    def table(self) -> str:
        """Plain-text table, see :func:`format_table`."""
        return format_table(self.conditions, self.dof_names)

    def __str__(self) -> str:
        return self.table()


def check_gains(
    L: ArrayLike,
    k1: ArrayLike,
    k2: ArrayLike,
    k3: ArrayLike,
    delta: ArrayLike,
    *,
    include_sta: bool = True,
    dof_names: Sequence[str] | None = None,
) -> GainReport:
    """Check a Sat-STA gain set against (29) and, by default, Levant's STA conditions.

    The project compares Sat-STA with the nominal STA using the same K1 and K2
    (paper, after (39)), so by default the report also contains Levant's
    conditions for (L, k1, k2); pass ``include_sta=False`` to check (29) only.
    The CLI prints ``str(report)`` and exits non-zero when ``not report.ok``.

    Parameters
    ----------
    L : float or array
        Bound on |ρ| of (18) (module docstring), ≥ 0 and finite.
    k1, k2, k3, delta : float or array
        Gains and saturation level, > 0.
    include_sta : bool
        Also evaluate Levant's conditions.
    dof_names : sequence of str, optional
        Labels for printing; must have one entry per DOF.

    Returns
    -------
    GainReport

    Raises
    ------
    ValueError
        NaN/inf, negative L, non-positive gains, mismatched lengths, or a
        ``dof_names`` of the wrong length; the message names the argument.
    """
    conds = sat_sta_conditions(L, k1, k2, k3, delta)
    n_dof = len(conds) // 4
    if include_sta:
        sta = sta_conditions(L, k1, k2)
        # Interleave per DOF so each DOF's rows stay together in the table.
        merged: list[Condition] = []
        for i in range(n_dof):
            merged += conds[4 * i:4 * i + 4] + sta[2 * i:2 * i + 2]
        conds = merged
    names = None
    if dof_names is not None:
        names = tuple(str(n) for n in dof_names)
        if conds[0].dof is not None and len(names) != n_dof:
            raise ValueError(f"dof_names has {len(names)} entries but the gains have {n_dof} DOFs")
    return GainReport(tuple(conds), names)


# --------------------------------------------------------------------------- #
# Design procedure
# --------------------------------------------------------------------------- #


@dataclass(frozen=True, eq=False)
class DesignedGains:
    """Per-DOF gains from :func:`design_sta_gains`.

    Attributes
    ----------
    k1, k2, k3 : ndarray
        Gains of (11)–(12); the nominal STA (38)–(39) uses the same k1, k2.
    delta : ndarray
        Saturation level δ of (13).
    L : ndarray
        The perturbation bound the gains were designed for.
    margin : float
        The relative margin used.
    """

    k1: NDArray[np.float64]
    k2: NDArray[np.float64]
    k3: NDArray[np.float64]
    delta: NDArray[np.float64]
    L: NDArray[np.float64]
    margin: float

    def check(self, *, include_sta: bool = True) -> GainReport:
        """Evaluate the gains against (29) (and Levant's conditions), see :func:`check_gains`."""
        return check_gains(self.L, self.k1, self.k2, self.k3, self.delta, include_sta=include_sta)


def _levant_gap_normalised(a: float, margin: float) -> float:
    b = (1.0 + margin) * (4.0 + 4.5 / a**2 + 0.5 * a**2)
    return a**2 - 4.0 * (b + 1.0) / (b - 1.0)


def _normalised_k1(margin: float) -> float:
    # Bracket [2, 4/√3], valid for every margin > 0 (see design_sta_gains).
    return float(brentq(_levant_gap_normalised, 2.0, 4.0 / math.sqrt(3.0), args=(margin,),
                        xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def design_sta_gains(
    L: ArrayLike, k3: ArrayLike, margin: float = 0.1, *, k1_min: ArrayLike = 0.0
) -> DesignedGains:
    """Design per-DOF gains that satisfy both (29) and Levant's STA conditions.

    This is the project's single design procedure, so that Sat-STA (11)–(12) and
    the nominal STA (38)–(39) share K1 and K2 as the paper does (after (39)).

    Procedure, per DOF, with m = ``margin``:

    1. k1 is the smallest k1 for which k2 = (1 + m)·min_k2(L, k1) also satisfies
       Levant's k1² ≥ 4L(k2 + L)/(k2 − L) (raised to ``k1_min`` if that is larger);
    2. k2 = (1 + m)·min_k2(L, k1), which exceeds the (29) bound by the factor 1 + m;
    3. δ = (1 + m)·min_delta(k1, k2, k3).

    How k1 is found: with k1 = a√L and k2 = bL the problem is scale-free,
    b = (1 + m)(4 + 9/(2a²) + a²/2) and Levant's condition reads
    f(a) = a² − 4(b + 1)/(b − 1) ≥ 0. Since b ≥ 7(1 + m) > 7, the term
    4(b + 1)/(b − 1) lies in (4, 16/3), so f < 0 for a ≤ 2 and f > 0 for
    a² ≥ 16/3; for a² > 3, b grows with a, so f is strictly increasing. Hence f
    has exactly one root a*(m) in (2, 4/√3), found once with
    ``scipy.optimize.brentq``, and {a : f(a) ≥ 0} = [a*, ∞): k1 = a*√L is the
    minimum, and any larger k1 (e.g. ``k1_min``) still satisfies Levant's
    condition. k2 > L holds automatically because b > 7. Rounding is handled by
    stepping k1 up by ulps until the check in :func:`sta_conditions` passes.

    L = 0 (no perturbation): every k1 > 0 satisfies both sets of conditions,
    so there is no smallest k1; the design then needs ``k1_min > 0`` and uses
    k1 = k1_min, k2 = (1 + m)·k1²/2. Without it a ValueError is raised.

    Parameters
    ----------
    L : float or array
        Bound on |ρ| = |k3 w + ẇ| of (18) (use :func:`perturbation_bound`),
        ≥ 0 and finite. It also bounds |ẇ|, so it is valid for Levant's condition.
    k3 : float or array
        Leakage gain of (12), > 0.
    margin : float
        Relative margin m > 0 added to the strict bounds of (29).
    k1_min : float or array
        Lower limit for k1, ≥ 0; required (> 0) for DOFs with L = 0.

    Returns
    -------
    DesignedGains
        Arrays shaped like the broadcast of ``L``, ``k3`` and ``k1_min``.

    Raises
    ------
    ValueError
        Naming the argument: L negative/NaN/inf, k3 ≤ 0, margin ≤ 0 or not
        finite, k1_min negative, L = 0 with k1_min = 0, mismatched lengths.
    """
    La = _as_float_array("L", L)
    _check_nonnegative("L", La)
    k3a = _as_float_array("k3", k3)
    _check_positive("k3", k3a)
    try:
        m = float(margin)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"margin must be a finite number > 0, got {margin!r}") from exc
    if not (math.isfinite(m) and m > 0):
        raise ValueError(f"margin must be a finite number > 0, got {margin!r}")
    kmin = _as_float_array("k1_min", k1_min)
    _check_nonnegative("k1_min", kmin)
    La, k3a, kmin = _broadcast(L=La, k3=k3a, k1_min=kmin)

    no_k1 = (La == 0) & (kmin == 0)
    if no_k1.any():
        where = "" if La.ndim == 0 else f" at DOF {int(np.flatnonzero(no_k1)[0])}"
        raise ValueError(
            f"L = 0{where}: every k1 > 0 satisfies the conditions, so there is no smallest k1; "
            "pass k1_min > 0 to choose one"
        )

    k1 = np.maximum(_normalised_k1(m) * np.sqrt(La), kmin)
    for _ in range(64):
        k2 = (1.0 + m) * _min_k2_raw(La, k1)
        short = ~(k1**2 >= _levant_k1sq_bound(La, k2))
        if not short.any():
            break
        k1 = np.where(short, np.nextafter(k1, np.inf), k1)
    else:  # pragma: no cover - the root is accurate to a few ulps
        raise RuntimeError("design_sta_gains: could not satisfy Levant's condition after rounding")
    delta = (1.0 + m) * _min_delta_raw(k1, k2, k3a)
    return DesignedGains(k1=k1, k2=k2, k3=k3a, delta=delta, L=La, margin=m)


# --------------------------------------------------------------------------- #
# Scalar closed loop (18)
# --------------------------------------------------------------------------- #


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


def _scalar_arg(name: str, x: float, *, allow_zero: bool = False, allow_inf: bool = False) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {x!r}") from exc
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(f"{name} must be finite, got {x!r}")
    if not (v > 0 or (allow_zero and v == 0)):
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {x!r}")
    return v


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
    t_final = _scalar_arg("t_final", t_final)
    dt = _scalar_arg("dt", dt)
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
        _scalar_arg("k1", k1),
        _scalar_arg("k2", k2),
        _scalar_arg("k3", k3),
        _scalar_arg("delta", delta, allow_inf=True),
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
    Same fixed-step explicit Euler scheme as :func:`simulate_scalar_loop`.

    Parameters
    ----------
    k1, k2 : float
        STA gains, > 0.
    rho : callable t -> float, float or None
        ρ(t) = ẇ(t).
    s0 : sequence of 2 floats
        Initial state [s1(0), s2(0)].
    t_final : float
        End time, > 0.
    dt : float
        Step, 0 < dt ≤ t_final.

    Returns
    -------
    ScalarLoopResult
    """
    return _integrate(
        _scalar_arg("k1", k1), _scalar_arg("k2", k2), 0.0, math.inf, rho, s0, t_final, dt
    )
