"""Observation noise of measured Cm (gp.noise_model, gp.noise_floor_from_trend).

Cm = M / (qbar S cbar) with M from Iyy qdot (the pitch equation): an error in the moment
(mostly the differentiated pitch rate) is divided by qbar, so its variance in Cm grows as
1 / qbar^2. QbarNoise: sigma^2(x) = sigma_n^2 (qbar_ref / qbar)^2, sigma_n^2 the variance at
qbar_ref (fitted as before); gp.noise_model: constant keeps sigma_n^2 everywhere.

The floor (gp.noise_floor_from_trend): the trend's own residual variance by weighted least
squares, at qbar_ref. Samples 0.2 s apart share the error of a Savitzky-Golay derivative
(0.8 s window), which a fitted GP can explain as signal with short length scales (on the T-38
data sigma_n^2 went to 1.4-3.8e-7, 25x below the equation-error model's residual); holding
sigma_n^2 at the residual of a model that cannot follow a 0.8 s error keeps it noise.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ftplan.belief.trend import TrendKernel

if TYPE_CHECKING:
    from ftplan.settings import GPSettings, Settings

QBAR = 2


@dataclass(frozen=True)
class QbarNoise:
    qbar_ref_psf: float

    def scale(self, states: np.ndarray) -> np.ndarray:
        """(qbar_ref / qbar)^2 per row: the noise variance relative to sigma_n^2."""
        q = np.maximum(np.atleast_2d(states)[:, QBAR], 1e-6)
        return (self.qbar_ref_psf / q) ** 2


def noise_from_settings(settings: Settings) -> QbarNoise | None:
    gp = settings.gp
    return QbarNoise(gp.noise_qbar_ref_psf) if gp.noise_model == "qbar" else None


def trend_residual_variance(
    trend: TrendKernel, z: np.ndarray, resid: np.ndarray, scale: np.ndarray | None
) -> float:
    """Weighted least-squares residual variance of resid on the trend's basis (weights
    1 / scale), i.e. at the noise's reference: sum(e^2 / scale) / (n - p)."""
    h = trend.basis.features(trend.scaling.inverse(z))
    w = np.ones(len(resid)) if scale is None else 1.0 / scale
    sw = np.sqrt(w)
    beta, *_ = np.linalg.lstsq(h * sw[:, None], resid * sw, rcond=None)
    e = resid - h @ beta
    dof = max(len(resid) - h.shape[1], 1)
    return float(np.sum(w * e * e) / dof)


def with_floor(gp: GPSettings, floor: float) -> GPSettings:
    """gp with its noise floor raised to `floor` (the fitted sigma_n^2 and its start)."""
    new = max(gp.noise_variance_floor, floor)
    return dataclasses.replace(
        gp, noise_variance_floor=new, noise_variance=max(gp.noise_variance, new)
    )
