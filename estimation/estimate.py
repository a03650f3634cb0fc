"""What the navigation filter hands out: the estimate of one instant and the record of an update."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from estimation.model import IBG, IPHI, IPSI, ITHETA, IW, IZ
from satsta.kinematics import euler_rate_matrix

__all__ = ["Estimate", "UpdateRecord"]

# The rows and columns of P that η̂'s estimated entries [z, φ, θ, ψ] take.
_ETA_STATES = np.array([IZ, IPHI, ITHETA, IPSI])
# Where x and y (not estimated) sit in the output of Estimate.flat.
_XY_OUT = np.array([0, 1, 6, 7, 12, 13, 18, 19])
_XY_NAN = np.array([math.nan, math.nan])
# Estimate.flat gathers its outputs from [x (11), diag P (11), Euler rates (3),
# their variances (3), fill (1)]: the index of each output in that pool.
_X, _VAR, _RATE, _RATE_VAR, _FILL = 0, 11, 22, 25, 28
_FLAT_FROM = np.array(
    [_FILL, _FILL, IZ, IPHI, ITHETA, IPSI]
    + [_FILL, _FILL, IW, _RATE, _RATE + 1, _RATE + 2]
    + [_FILL, _FILL] + [_VAR + i for i in (IZ, IPHI, ITHETA, IPSI)]
    + [_FILL, _FILL, _VAR + IW, _RATE_VAR, _RATE_VAR + 1, _RATE_VAR + 2])
_EYE3 = np.eye(3)


class UpdateRecord(NamedTuple):
    """One gated measurement update.

    Attributes
    ----------
    t : float
        Time, s.
    sensor : str
        ``"depth"``, ``"heading"`` or ``"tilt"``.
    nis : float
        Normalised innovation squared yᵀ S⁻¹ y (χ² with ``dof`` degrees of
        freedom when the filter is consistent).
    dof : int
        Dimension of the measurement.
    accepted : bool
        False when the innovation gate rejected the sample (it was not fused).
    """

    t: float
    sensor: str
    nis: float
    dof: int
    accepted: bool


@dataclass(frozen=True, eq=False, slots=True)
class Estimate:
    """The filter's output at one instant, in the controller's convention.

    η̂ and η̂̇ follow docs/conventions.md: η = [x, y, z, φ, θ, ψ]. x and y are
    not estimated: NaN in ``eta``, ``eta_dot`` and their covariances
    (:meth:`filled` substitutes values where a consumer needs numbers).

    Attributes
    ----------
    t : float
        Time, s.
    x : ndarray, shape (11,)
        State, ordered as :data:`estimation.model.STATE_NAMES`.
    P : ndarray, shape (11, 11)
        State covariance.
    gyro : ndarray, shape (3,), or None
        The latest gyro sample ω_m, rad/s (the Euler rates are T(Θ̂)(ω_m − b̂_g)).
    gyro_variance : float
        Per-sample white-noise variance of the gyro, (rad/s)².
    updates : tuple of UpdateRecord
        The updates made at this step.
    """

    t: float
    x: NDArray[np.float64]
    P: NDArray[np.float64]
    gyro: NDArray[np.float64] | None = None
    gyro_variance: float = 0.0
    updates: tuple[UpdateRecord, ...] = ()

    def _euler_rate_matrix(self) -> NDArray[np.float64]:
        return euler_rate_matrix(self.x[IPHI], self.x[ITHETA])

    def _euler_rates(self, t_mat: NDArray[np.float64]) -> NDArray[np.float64]:
        """[φ̇, θ̇, ψ̇] = T(Θ̂)(ω_m − b̂_g)."""
        w = np.zeros(3) if self.gyro is None else self.gyro
        return np.dot(t_mat, w - self.x[IBG])

    def _euler_rate_cov(self, t_mat: NDArray[np.float64]) -> NDArray[np.float64]:
        """T (P_bg + σ_g² I) Tᵀ: gyro white noise plus bias uncertainty, first order."""
        return np.dot(t_mat, self.P[IBG, IBG] + self.gyro_variance * _EYE3).dot(t_mat.T)

    @property
    def eta(self) -> NDArray[np.float64]:
        """η̂ = [NaN, NaN, z, φ, θ, ψ]."""
        return np.concatenate((_XY_NAN, self.x[_ETA_STATES]))

    @property
    def eta_dot(self) -> NDArray[np.float64]:
        """η̂̇ = [NaN, NaN, ż, φ̇, θ̇, ψ̇]."""
        return np.concatenate((_XY_NAN, self.x[IW : IW + 1],
                               self._euler_rates(self._euler_rate_matrix())))

    @property
    def eta_cov(self) -> NDArray[np.float64]:
        """Covariance of η̂ (6×6; NaN in the x, y rows and columns)."""
        cov = np.full((6, 6), math.nan)
        cov[2:, 2:] = self.P[np.ix_(_ETA_STATES, _ETA_STATES)]
        return cov

    @property
    def eta_dot_cov(self) -> NDArray[np.float64]:
        """Covariance of η̂̇, first order (6×6; NaN for x, y).

        P_żż for the heave rate and T (P_bg + σ_g² I) Tᵀ for the Euler rates
        (gyro white noise plus bias uncertainty); their cross terms are left 0.
        """
        cov = np.full((6, 6), math.nan)
        cov[2:, 2:] = 0.0
        cov[2, 2] = self.P[IW, IW]
        cov[3:, 3:] = self._euler_rate_cov(self._euler_rate_matrix())
        return cov

    @property
    def eta_std(self) -> NDArray[np.float64]:
        """1σ of η̂ (a variance rounded below 0 reads as 0; NaN for x, y)."""
        return np.concatenate((_XY_NAN, _std(self.P.diagonal()[_ETA_STATES])))

    @property
    def eta_dot_std(self) -> NDArray[np.float64]:
        """1σ of η̂̇ (as :attr:`eta_std`)."""
        return np.concatenate((_XY_NAN, _std(self.P[IW : IW + 1, IW]),
                               _std(self._euler_rate_cov(self._euler_rate_matrix()).diagonal())))

    def filled(
        self, eta_xy: ArrayLike = (0.0, 0.0), eta_dot_xy: ArrayLike = (0.0, 0.0)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """η̂ and η̂̇ with the not-estimated x, y entries replaced by the values given."""
        eta, eta_dot = self.eta, self.eta_dot
        eta[:2] = eta_xy
        eta_dot[:2] = eta_dot_xy
        return eta, eta_dot

    def flat(self, fill: float = 0.0) -> NDArray[np.float64]:
        """η̂, η̂̇, σ(η̂), σ(η̂̇) as one array of 24, the x and y entries set to ``fill``.

        What the navigation block outputs (:data:`cosim.navigation.NAV_OUT`):
        the values of :attr:`eta`, :attr:`eta_dot`, :attr:`eta_std` and
        :attr:`eta_dot_std`, gathered in one pass (the block needs them at
        every IMU step).
        """
        t_mat = self._euler_rate_matrix()
        rate_var = np.einsum("ij,jk,ik->i", t_mat,
                             self.P[IBG, IBG] + self.gyro_variance * _EYE3, t_mat)
        pool = np.concatenate((self.x, self.P.diagonal(), self._euler_rates(t_mat), rate_var,
                               (fill,)))
        out = pool[_FLAT_FROM]
        out[12:] = _std(out[12:])
        out[_XY_OUT] = fill  # after the square roots: a negative fill stays as given
        return out


def _std(variances: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.sqrt(np.maximum(variances, 0.0))
