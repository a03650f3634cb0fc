"""The conventions every module shares: DOF names and units, and the wrap of angles.

Frames (docs/conventions.md): the earth frame is NED, z positive down (depth);
the body frame has x forward, y starboard, z down (Fossen 2011). SI units
throughout; angles in radians (degrees only in reports).

η = [x, y, z, φ, θ, ψ] (earth frame position and ZYX Euler angles),
ν = [u, v, w, p, q, r] (body-frame velocities), τ = [X, Y, Z, K, M, N]
(body-frame forces and moments). Index ``i`` means the same DOF in all three.

Examples
--------
>>> ETA_NAMES[dof_index("yaw")], ETA_UNITS[2], TAU_UNITS[5]
('psi', 'm', 'N m')
>>> dof_mask(["z", "psi"]).tolist()
[False, False, True, False, False, True]
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "DOF_NAMES",
    "ETA_NAMES",
    "ETA_SYMBOLS",
    "ETA_UNITS",
    "NU_NAMES",
    "N_DOF",
    "TAU_NAMES",
    "TAU_UNITS",
    "dof_index",
    "dof_mask",
    "wrap_angle",
]

N_DOF = 6
#: Names of the entries of η, as used in files, on the command line and in reports.
ETA_NAMES: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi")
#: The DOFs are named by their η entry.
DOF_NAMES = ETA_NAMES
#: η as the paper and the figures write it.
ETA_SYMBOLS: tuple[str, ...] = ("x", "y", "z", "φ", "θ", "ψ")
NU_NAMES: tuple[str, ...] = ("u", "v", "w", "p", "q", "r")
TAU_NAMES: tuple[str, ...] = ("X", "Y", "Z", "K", "M", "N")
ETA_UNITS: tuple[str, ...] = ("m", "m", "m", "rad", "rad", "rad")
TAU_UNITS: tuple[str, ...] = ("N", "N", "N", "N m", "N m", "N m")

_DOF_ALIASES: dict[str, int] = {
    **{name: i for i, name in enumerate(ETA_NAMES)},
    "roll": 3,
    "pitch": 4,
    "yaw": 5,
}
_TWO_PI = 2.0 * np.pi


def dof_index(dof: int | str) -> int:
    """Resolve a DOF given as index 0..5 or name to its index in η.

    Parameters
    ----------
    dof : int or str
        ``0..5`` or one of ``'x', 'y', 'z', 'phi', 'theta', 'psi'``
        (aliases ``'roll', 'pitch', 'yaw'``; case-insensitive).

    Returns
    -------
    int
        Index into η.

    Raises
    ------
    ValueError
        If ``dof`` is not a known name or is out of range.
    """
    if isinstance(dof, str):
        try:
            return _DOF_ALIASES[dof.strip().lower()]
        except KeyError:
            raise ValueError(f"unknown DOF name {dof!r}; expected one of {DOF_NAMES}") from None
    # bool is an int subclass; True as a DOF is almost certainly a bug.
    if isinstance(dof, bool) or not isinstance(dof, (int, np.integer)):
        raise ValueError(f"DOF must be an int 0..5 or a name, got {dof!r}")
    if not 0 <= int(dof) < N_DOF:
        raise ValueError(f"DOF index must be in 0..5, got {dof}")
    return int(dof)


def dof_mask(names: Iterable[str | int]) -> NDArray[np.bool_]:
    """The boolean mask over the six DOFs that selects ``names``.

    Raises
    ------
    ValueError
        For a name :func:`dof_index` does not know.
    """
    mask = np.zeros(N_DOF, dtype=bool)
    for name in names:
        mask[dof_index(name)] = True
    return mask


def wrap_angle(a: ArrayLike) -> float | NDArray[np.float64]:
    """Wrap angle(s) to the half-open interval (−π, π].

    Every module wraps through this function, so all agree on the branch cut.

    Parameters
    ----------
    a : array_like
        Angle or array of angles in radians.

    Returns
    -------
    float or ndarray
        Wrapped angle(s), same shape as ``a``; a Python float for scalar input.
        ``-pi`` maps to ``+pi``. Non-finite inputs give NaN.

    Examples
    --------
    >>> wrap_angle(3 * np.pi) == np.pi
    True
    >>> wrap_angle([-np.pi, 0.5]).tolist() == [np.pi, 0.5]
    True
    """
    arr = np.asarray(a, dtype=float)
    # mod(a + pi) - pi rather than pi - mod(pi - a): for a just above -pi the sum
    # a + pi is exact (Sterbenz), so such angles are not rounded over to +pi.
    w = np.mod(arr + np.pi, _TWO_PI) - np.pi
    # The branch above yields [-pi, pi); move the -pi end onto +pi.
    w = np.where(w <= -np.pi, w + _TWO_PI, w)
    # Angles already in range are returned bit-for-bit instead of picking up
    # an ulp of pi from the round trip.
    w = np.where((arr > -np.pi) & (arr <= np.pi), arr, w)
    if w.ndim == 0:
        return float(w)
    return w
