"""Baselines beside the GP in leave-one-event-out validation (issue 22), and the trims.

* TrimLinearModel: ordinary least squares of Cm on the trim-referenced features of
  belief/trend.py (d_alpha, d_de, qhat, and their Mach terms when the trend has them; no
  intercept: the measured total moment is ~0 in trim), predictive variance
  s^2 (1 + h0^T (H^T H)^-1 h0): the equation-error model a flight-test engineer would fit.
* zero_model: Cm = 0 everywhere, with the training data's mean square as its variance (what a
  model that knows only "trimmed" predicts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ftplan.belief.trend import TrendBasis, TrimTable
from ftplan.settings import Settings


def trim_basis(settings: Settings, trims: TrimTable) -> TrendBasis:
    """The configured trend's basis (gp.trend), or the plain trim one when there is none; for
    trim_qs the plain one too, so the baseline stays least squares on (d_alpha, d_de, qhat)."""
    mach = settings.gp.trend == "trim_mach"
    return TrendBasis(trims, settings.aircraft.mean_chord_ft, mach_terms=mach)


@dataclass(frozen=True)
class TrimLinearModel:
    basis: TrendBasis
    coef: np.ndarray
    gram_inv: np.ndarray
    residual_variance: float

    @classmethod
    def fit(cls, basis: TrendBasis, x: np.ndarray, y: np.ndarray) -> TrimLinearModel:
        h = basis.features(x)
        beta, *_ = np.linalg.lstsq(h, y, rcond=None)
        r = y - h @ beta
        dof = max(len(y) - h.shape[1], 1)
        return cls(basis, beta, np.linalg.pinv(h.T @ h), float(r @ r / dof))

    def predict(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = self.basis.features(x)
        lev = np.einsum("ij,jk,ik->i", h, self.gram_inv, h)
        return h @ self.coef, self.residual_variance * (1.0 + lev)


def zero_model(y_train: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(mean, variance) of Cm = 0 at n points, variance = mean(y_train^2)."""
    return np.zeros(n), np.full(n, float(np.mean(np.square(y_train))))
