"""The factorisation under the exact GP: the Cholesky factor of K + sigma_n^2 I with jitter
escalation, and the log marginal likelihood from it (Rasmussen & Williams Alg. 2.1). Shared by the
posterior (belief/gp.py) and the Nelder-Mead fit (belief/fitting.py)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.linalg import blas

from ftplan.core.errors import NumericalError


def cholesky_with_jitter(
    k: np.ndarray, noise_variance: float, jitter: tuple[float, ...]
) -> tuple[np.ndarray, float]:
    """Lower Cholesky factor of K + (sigma_n^2 + j) I for the first jitter j that works.

    Raises NumericalError with advice if none does (R&W Alg. 2.1 step 2, made robust).
    """
    n = k.shape[0]
    eye = np.eye(n)
    for j in jitter:
        try:
            return sla.cholesky(k + (noise_variance + j) * eye, lower=True, check_finite=True), j
        except (np.linalg.LinAlgError, ValueError):
            continue
    raise NumericalError(
        f"GP covariance ({n} points) is not positive definite even with jitter {max(jitter):g}: "
        "check the training data for NaNs, or add a larger value to gp.jitter"
    )


def log_marginal_likelihood(chol: np.ndarray, resid: np.ndarray) -> float:
    # R&W Alg. 2.1 step 8: -1/2 r^T alpha - sum log L_ii - n/2 log 2 pi.
    alpha = sla.cho_solve((chol, True), resid, check_finite=False)
    n = resid.size
    return float(-0.5 * resid @ alpha - np.log(np.diag(chol)).sum() - 0.5 * n * np.log(2.0 * np.pi))


def lower_solve(chol: np.ndarray, b: np.ndarray) -> np.ndarray:
    """L^-1 b for a C-ordered b (n, m), in b's memory: BLAS trsm from the right on b^T (b's
    own bytes read in Fortran order), X L^T = b^T. LAPACK's trtrs (solve_triangular) would first
    copy b to Fortran order and then solve from the left: 1.5x the time at n = 2,500,
    m = 5,400, with results equal to ~1e-15 relative (a different but as exact operation order)."""
    return blas.dtrsm(1.0, chol, b.T, side=1, lower=1, trans_a=1, overwrite_b=1).T
