"""Angle helpers shared by the whole package.

Import angle wrapping from here rather than re-implementing it, so every
module agrees on the same branch cut.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["wrap_angle"]

_TWO_PI = 2.0 * np.pi


def wrap_angle(a: ArrayLike) -> float | NDArray[np.float64]:
    """Wrap angle(s) to the half-open interval (-pi, pi].

    Parameters
    ----------
    a : array_like
        Angle or array of angles in radians.

    Returns
    -------
    float or ndarray
        Wrapped angle(s), same shape as `a`; a Python float for scalar input.
        ``-pi`` maps to ``+pi``. Non-finite inputs give NaN.

    Examples
    --------
    >>> wrap_angle(3 * np.pi) == np.pi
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
