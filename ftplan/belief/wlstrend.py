"""The trend's coefficients by its own weighted least squares (gp.trend_fit: wls), the Matern
on the residual only, the coefficients' uncertainty propagated into the prediction.

gp.trend_fit: joint (belief/trend.py) integrates beta out with the Matern, so beta-hat is the
generalized least squares under the fitted kernel; on the T-38 records that rests beta-hat on
each maneuver's fast (q-dot) part and gives about twice least squares' elevator and q-hat
terms (docs/t38-validation.md). Here instead

    beta-hat = (H^T W H)^-1 H^T W (y - m(X)),   W = diag(1 / s(x_i))
    Cov_beta = sigma-hat^2 (H^T W H)^-1,        sigma-hat^2 = sum_i w_i e_i^2 / (n - p)

with s(x) the noise model's variance scale (q-bar: (qbar_ref / qbar)^2, constant: 1) and e the
trend's own residuals: the classic equation-error fit, its usual covariance. sigma-hat^2 is the
whole misfit of the trend (what the Matern then models included), not the fitted sigma_n^2: it
is the estimate that belongs to this fit, and being the larger of the two it partly offsets the
residuals' correlation that the independent-error formula ignores (noise.py's floor is the same
number). The GP prior mean becomes m(x) + h(x)^T beta-hat and the Matern and noise are fitted
on y - m(X) - H beta-hat with no trend kernel term. The posterior mean

    mu(x*) = m(x*) + h*^T beta + k*^T K^-1 (y - m(X) - H beta)

is linear in beta with coefficient r = h* - H^T K^-1 k* (R&W eq. 2.41's R), so with beta-hat
~ N(beta, Cov_beta) the predictive variance adds r^T Cov_beta r; the same holds for the
gradient with dh*/dx and dk*/dx in place of h* and k* (belief/derivatives.py). beta-hat is
treated as independent of the Matern part (it is fitted first), an approximation.

A refit (start with this mean) refits beta-hat on the refit's data with the same basis;
add_data conditions with beta-hat and Cov_beta held, as it holds the hyperparameters.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla

from ftplan.belief.clustercov import jackknife_covariance
from ftplan.belief.mean import MorelliMean
from ftplan.belief.noise import QbarNoise
from ftplan.belief.trend import TrendBasis
from ftplan.core.errors import NumericalError

if TYPE_CHECKING:
    from ftplan.settings import GPSettings


@dataclass(frozen=True)
class WlsTrend:
    """beta-hat, Cov_beta and sigma-hat^2 of the module docstring, on `basis`."""

    basis: TrendBasis
    coef: np.ndarray  # (p,)
    cov: np.ndarray  # (p, p)
    residual_variance: float  # sigma-hat^2, at the noise model's reference

    def __post_init__(self) -> None:
        p = self.basis.size
        coef = np.asarray(self.coef, float).ravel()
        cov = np.atleast_2d(np.asarray(self.cov, float))
        if coef.size != p or cov.shape != (p, p) or not np.all(np.isfinite(cov)):
            raise ValueError(f"a least-squares trend needs {p} coefficients and a {p}x{p} cov")
        object.__setattr__(self, "coef", coef)
        object.__setattr__(self, "cov", cov)

    @classmethod
    def fit(
        cls,
        basis: TrendBasis,
        x: np.ndarray,
        resid: np.ndarray,
        scale: np.ndarray | None,
        cov: str = "iid",
    ) -> WlsTrend:
        """Weighted least squares of resid (y - m(X)) on h(X), weights 1 / scale; cov "maneuver"
        adds the leave-one-maneuver-out jackknife (gp.trend_cov, belief/clustercov.py)."""
        h = basis.features(x)
        n, p = h.shape
        if n <= p:
            raise NumericalError(f"gp.trend_fit: wls needs more than {p} samples, got {n}")
        w = np.ones(n) if scale is None else 1.0 / np.asarray(scale, float)
        sw = np.sqrt(w)
        hw = h * sw[:, None]
        q, r = np.linalg.qr(hw)  # H^T W H = R^T R, without forming the normal equations
        if np.min(np.abs(np.diag(r))) <= 1e-12 * np.max(np.abs(np.diag(r))):
            raise NumericalError("gp.trend_fit: wls: the trend's basis is rank-deficient here")
        coef = sla.solve_triangular(r, q.T @ (resid * sw), check_finite=False)
        e = resid - h @ coef
        s2 = float(np.sum(w * e * e) / (n - p))
        rinv = sla.solve_triangular(r, np.eye(p), check_finite=False)
        cov_b = s2 * (rinv @ rinv.T)
        if cov == "maneuver":
            groups = basis.trims.maneuver(x)
            cov_b = cov_b + jackknife_covariance(h, w, resid, groups, coef)
        return cls(basis, coef, cov_b, s2)

    def value(self, x: np.ndarray) -> np.ndarray:
        return self.basis.features(x) @ self.coef

    def state_gradient(self, x: np.ndarray) -> np.ndarray:
        """d(h^T beta-hat)/dx (n, 8) in physical units."""
        x = np.atleast_2d(np.asarray(x, float))
        return np.column_stack([self.basis.gradient(x, d) @ self.coef for d in range(x.shape[1])])


@dataclass(frozen=True)
class TrendMean:
    """m(x) + h(x)^T beta-hat: a prior mean (callable on states) that stores as its base."""

    base: MorelliMean
    trend: WlsTrend

    @property
    def theta(self) -> tuple[float, ...]:
        return self.base.theta

    @property
    def mean_chord_ft(self) -> float:
        return self.base.mean_chord_ft

    def __call__(self, states: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(states, float))
        return self.base(x) + self.trend.value(x)


GATED = (("d_alpha", "Cm_alpha"), ("qhat", "Cm_qhat"))  # basis name, derivative


def unstable_reasons(coef: Mapping[str, float]) -> list[str]:
    """Why trend coefficients (by basis name) are not an aircraft's (empty: admissible):
    Cm_alpha >= 0 (statically unstable) or Cm_qhat >= 0 (no pitch damping)."""
    return [f"{label} = {coef[k]:+.3g} >= 0" for k, label in GATED if k in coef and not coef[k] < 0]


def gated_wls_mean(
    mean: MorelliMean | TrendMean,
    basis: TrendBasis,
    x: np.ndarray,
    y: np.ndarray,
    noise: QbarNoise | None,
    gp: GPSettings,
) -> tuple[MorelliMean | TrendMean | None, list[str]]:
    """wls_mean, or (None, reasons) when gp.trend_gate refuses its beta-hat: the caller keeps
    the joint trend (a cold fit) or the start's beta-hat (a refit)."""
    fitted = wls_mean(mean, basis, x, y, noise, gp.trend_cov)
    if not gp.trend_gate:
        return fitted, []
    reasons = unstable_reasons(dict(zip(basis.names, fitted.trend.coef, strict=True)))
    return (None, reasons) if reasons else (fitted, [])


def wls_mean(
    mean: MorelliMean | TrendMean,
    basis: TrendBasis,
    x: np.ndarray,
    y: np.ndarray,
    noise: QbarNoise | None,
    cov: str = "iid",
) -> TrendMean:
    """The least-squares trend on (x, y) around the base mean (a TrendMean's base on a refit);
    cov is gp.trend_cov."""
    base = mean.base if isinstance(mean, TrendMean) else mean
    scale = None if noise is None else noise.scale(x)
    return TrendMean(base, WlsTrend.fit(basis, x, y - base(x), scale, cov))


def coefficient_variance(
    mean: object, chol: np.ndarray, train_x: np.ndarray, h_star: np.ndarray, v: np.ndarray
) -> np.ndarray | float:
    """r^T Cov_beta r per test point, r = h* - H^T K^-1 k* (module docstring); v = L^-1 k*
    (n, m) with K = L L^T, h_star (m, p). 0 for a mean without a least-squares trend."""
    if not isinstance(mean, TrendMean):
        return 0.0
    lh = sla.solve_triangular(chol, mean.trend.basis.features(train_x), lower=True)
    r = h_star - v.T @ lh  # (m, p): H^T K^-1 k* = (L^-1 H)^T (L^-1 k*)
    return np.einsum("mi,ij,mj->m", r, mean.trend.cov, r)


def predictive_coefficient_variance(
    mean: object, chol: np.ndarray, train_x: np.ndarray, xs: np.ndarray, v: np.ndarray
) -> np.ndarray | float:
    """coefficient_variance at states xs (the value, not a gradient)."""
    if not isinstance(mean, TrendMean):
        return 0.0
    return coefficient_variance(mean, chol, train_x, mean.trend.basis.features(xs), v)
