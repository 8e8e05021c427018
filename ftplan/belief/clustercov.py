"""A coefficient covariance for the least-squares trend that does not count serially
correlated samples as independent (gp.trend_cov: maneuver; belief/wlstrend.py's default is iid).

Within one maneuver the residuals of the trend share the differentiated pitch rate's error and
whatever the trend misses at that flight condition, so sigma-hat^2 (H^T W H)^-1 (iid) is the
covariance of ~n independent samples when the data hold only G maneuvers. Here

    Cov_beta = (G - 1)/G sum_g (beta_(g) - beta-hat)(beta_(g) - beta-hat)^T   (CV3)
             + sigma-hat^2 (H^T W H)^-1                                        (iid, the floor)

beta_(g) the same weighted least squares with maneuver g left out, beta-hat the full fit. The
first term is the delete-one-cluster jackknife (CV3 of MacKinnon, Nielsen & Webb 2023,
"Cluster-robust inference: a guide to empirical practice", J. Econometrics 232), chosen
over the CR1 sandwich with G/(G-1) because with this few clusters the sandwich is biased low
(its meat sum_g s_g s_g^T, s_g = H_g^T W_g e_g, has rank <= G - 1 since sum_g s_g = 0), while
the jackknife is close to unbiased or conservative, and because it measures directly what a
held-out maneuver does to beta-hat. It is centred on beta-hat, not on the mean of the
beta_(g), so its rank can reach G. With G clusters and p coefficients it is estimated from G
deviations, for p(p + 1)/2 entries; with G < 2p (the T-38's 3 or 4 training events against 3
coefficients) it is itself very uncertain, and in a direction the deviations do not span it is
~0, so the iid term is added as a floor: no direction gets less variance than the samples'
own noise implies (round 4's fold-to-fold spread of 5-9 sd puts it at 1-4% of the
jackknife's in the directions the jackknife spans).

A maneuver is the trim table's nearest recorded maneuver of each sample (belief/trend.py:
exact for the recorded maneuvers, each of which flies one condition).
"""

from __future__ import annotations

import numpy as np

from ftplan.core.errors import NumericalError


def jackknife_covariance(
    h: np.ndarray, w: np.ndarray, resid: np.ndarray, groups: np.ndarray, coef: np.ndarray
) -> np.ndarray:
    """CV3 of the module docstring: (G-1)/G sum_g (beta_(g) - coef)(beta_(g) - coef)^T for
    the weighted least squares of resid on h with weights w, clustered by groups."""
    labels = np.unique(groups)
    g = labels.size
    p = h.shape[1]
    if g < 2:
        raise NumericalError("gp.trend_cov: maneuver needs training data from 2+ maneuvers")
    sw = np.sqrt(w)
    hw, yw = h * sw[:, None], resid * sw
    dev = np.empty((g, p))
    for i, lab in enumerate(labels):
        keep = groups != lab
        b, _, rank, _ = np.linalg.lstsq(hw[keep], yw[keep], rcond=None)
        if rank < p:
            raise NumericalError(
                f"gp.trend_cov: maneuver: the trend's basis is rank-deficient without {lab}"
            )
        dev[i] = b - coef
    return (g - 1) / g * (dev.T @ dev)
