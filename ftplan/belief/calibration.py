"""How good and how honest the belief is: truth metrics on the evaluation grid (stand-in only)
and a held-out check of each new maneuver before it is ingested (any source).

On the grid, with mu, sigma^2 the latent posterior and c the stand-in's true Cm, weights w_i:

    true RMSE        sqrt(sum w (mu - c)^2), overall and per Mach slice
    2-sigma coverage sum w [|mu - c| <= 2 sigma]          (0.954 for a calibrated Gaussian)
    mean |z|         sum w |mu - c| / sigma                (0.798 for a calibrated Gaussian)
    NLPD             sum w (log(2 pi sigma^2) / 2 + (mu - c)^2 / (2 sigma^2))

Held out: the belief before a maneuver predicts that maneuver's Cm samples y with the
predictive variance sigma^2 + sigma_n^2 (y is measured, with noise): RMSE and 2-sigma coverage.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ftplan.belief.gp import GPBelief

_VAR_FLOOR = 1e-300  # a zero posterior variance makes z infinite, not a division error


@dataclass(frozen=True)
class GridCalibration:
    """Truth and calibration metrics of a belief on the evaluation grid."""

    true_rmse: float
    coverage_2sigma: float
    mean_abs_z: float
    nlpd: float
    rmse_by_mach: dict[str, float]  # "0.5" -> RMSE over that Mach slice


@dataclass(frozen=True)
class HeldOutCheck:
    """The belief before a maneuver, predicting that maneuver's measured Cm."""

    n: int
    rmse: float
    coverage_2sigma: float


def grid_calibration(
    mu: np.ndarray, var: np.ndarray, truth: np.ndarray, grid: np.ndarray, weights: np.ndarray
) -> GridCalibration:
    mu, truth, w = (np.asarray(a, float) for a in (mu, truth, weights))
    var = np.maximum(np.asarray(var, float), _VAR_FLOOR)
    err = mu - truth
    z = np.abs(err) / np.sqrt(var)
    nlpd = 0.5 * np.log(2 * math.pi * var) + 0.5 * err * err / var
    mach = np.round(np.asarray(grid, float)[:, 0], 2)
    by_mach = {}
    for m in np.unique(mach):
        sel = mach == m
        by_mach[f"{m:g}"] = float(np.sqrt(w[sel] @ (err[sel] ** 2) / w[sel].sum()))
    return GridCalibration(
        true_rmse=float(np.sqrt(w @ (err * err))),
        coverage_2sigma=float(w @ (z <= 2.0)),
        mean_abs_z=float(w @ z),
        nlpd=float(w @ nlpd),
        rmse_by_mach=by_mach,
    )


def belief_calibration(
    belief: GPBelief, grid: np.ndarray, weights: np.ndarray, truth: np.ndarray | None
) -> GridCalibration | None:
    """grid_calibration of the belief's posterior, or None without truth (X-Plane)."""
    if truth is None:
        return None
    mu, var = belief.predict(grid)
    return grid_calibration(mu, var, truth, grid, weights)


def heldout_check(belief: GPBelief, x: np.ndarray, y: np.ndarray) -> HeldOutCheck:
    mu, var = belief.predict(x)
    err = mu - np.asarray(y, float)
    sd = np.sqrt(var + belief.noise_variance)
    return HeldOutCheck(
        n=int(err.size),
        rmse=float(np.sqrt(np.mean(err * err))),
        coverage_2sigma=float(np.mean(np.abs(err) <= 2.0 * sd)),
    )
