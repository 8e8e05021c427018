"""MAP hyperparameters of the Matern-5/2 ARD GP: analytic gradient of the log marginal
likelihood plus log-normal priors, maximised by L-BFGS-B with restarts (the `ftplan` profile).

Parameters, all in log space: theta = [log l_1 .. log l_d, log s2, (log sn2)]. With
K = s2 k52(r) + sn2 I, r^2 = sum_k ((z_k - z'_k) / l_k)^2 and alpha = K^-1 (y - m):

    log p(y)         = -1/2 r^T alpha - 1/2 log|K| - n/2 log 2 pi
    d log p / d t_j  =  1/2 tr((alpha alpha^T - K^-1) dK/dt_j)        (R&W eq. 5.9)
    dk / d log l_k   =  s2 (5/3) (1 + sqrt5 r) exp(-sqrt5 r) ((z_k - z'_k) / l_k)^2
    dK / d log s2    =  s2 k52,   dK / d log sn2 = sn2 I

Priors (each optional): log l_k ~ N(sqrt2 + log(d)/2, sqrt3) -- the dimension-scaled
log-normal prior of Hvarfner et al. (2024) that BoTorch made its default (inputs in [0, 1]);
log s2 ~ N(log v, sd) and log(sn2 / v) ~ N(-4, 1) (BoTorch's noise prior on standardised
outputs) with v the variance of the residuals y - m(X), since Cm is not standardised here.
The noise has a floor (an L-BFGS-B bound). The prior is on log l, i.e. the MAP is taken in
the coordinates that are optimised (no Jacobian term).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.linalg import lapack
from scipy.optimize import minimize

from ftplan.belief.kernel import broad_terms

_SQRT5 = math.sqrt(5.0)
LENGTH_SCALE_PRIOR_SD = math.sqrt(3.0)
NOISE_PRIOR_LOG_RATIO = (-4.0, 1.0)  # mean and sd of log(sn2 / v)


def length_scale_prior_mean(d: int) -> float:
    """Mean of log l under the dimension-scaled prior: sqrt2 + log(d) / 2."""
    return math.sqrt(2.0) + 0.5 * math.log(d)


@dataclass(frozen=True)
class HyperPriors:
    """Log-normal priors; None switches a prior off (pure maximum likelihood)."""

    length_scale: tuple[Any, Any] | None  # (mean, sd) of log l: numbers, or one per input
    signal_variance: tuple[float, float] | None  # (mean, sd) of log s2
    noise_variance: tuple[float, float] | None  # (mean, sd) of log sn2

    @classmethod
    def none(cls) -> HyperPriors:
        return cls(None, None, None)


@dataclass(frozen=True)
class Hyper:
    length_scales: np.ndarray
    signal_variance: float
    noise_variance: float

    def theta(self, fit_noise: bool) -> np.ndarray:
        t = [*np.log(self.length_scales), math.log(self.signal_variance)]
        if fit_noise:
            t.append(math.log(self.noise_variance))
        return np.array(t, float)


def _unpack(theta: np.ndarray, d: int, noise: float | None) -> Hyper:
    sn2 = float(np.exp(theta[d + 1])) if noise is None else noise
    return Hyper(np.exp(theta[:d]), float(np.exp(theta[d])), sn2)


def log_marginal_likelihood_and_grad(
    theta: np.ndarray,
    z: np.ndarray,
    resid: np.ndarray,
    noise: float | None,
    jitter: float = 0.0,
    extra: np.ndarray | None = None,
    noise_scale: np.ndarray | None = None,
    broad: tuple[float, float] = (0.0, 5.0),
) -> tuple[float, np.ndarray]:
    """log p(y | theta) and its gradient in theta (noise fitted iff `noise` is None, else held).

    extra: a fixed covariance added to K (no hyperparameters: the integrated-out trend);
    noise_scale: K's noise diagonal is sn2 noise_scale_i, so dK / d log sn2 = sn2 diag(scale);
    broad: the kernel's (kappa, rho) (belief/kernel.py): K = s2 [m(r) + kappa m(r / rho)], so
    dK / d log s2 is still K and the length-scale term gains kappa / rho^2 of the broad slope.

    Raises np.linalg.LinAlgError if K is not positive definite.
    """
    n, d = z.shape
    h = _unpack(theta, d, noise)
    # n x n work arrays are built in place: at n = 1000 memory traffic, not flops, is the cost
    zs = z / h.length_scales
    sq = (zs * zs).sum(1)
    d2 = zs @ zs.T
    d2 *= -2.0
    d2 += sq[:, None]
    d2 += sq[None, :]
    np.maximum(d2, 0.0, out=d2)
    np.fill_diagonal(d2, 0.0)
    r5 = np.multiply(d2, 5.0)
    np.sqrt(r5, out=r5)
    e = np.negative(r5)
    np.exp(e, out=e)
    kappa, rho = broad
    if kappa > 0:  # the broad part at r / rho: its value, and its share of the slope below
        kb, gb = broad_terms(r5, h.signal_variance, kappa, rho)
    kf = np.multiply(d2, 5.0 / 3.0, out=d2)  # d2 is not needed again
    kf += r5
    kf += 1.0
    kf *= e
    kf *= h.signal_variance
    if kappa > 0:
        kf += kb
        del kb
    k = kf.copy()
    if extra is not None:
        k += extra
    if noise_scale is None:
        k[np.diag_indices(n)] += h.noise_variance + jitter
    else:
        k[np.diag_indices(n)] += h.noise_variance * noise_scale + jitter
    chol = sla.cholesky(k, lower=True, check_finite=False, overwrite_a=True)
    alpha = sla.cho_solve((chol, True), resid, check_finite=False)
    lml = -0.5 * resid @ alpha - np.log(np.diag(chol)).sum() - 0.5 * n * math.log(2 * math.pi)
    # K^-1 from its factor (lower triangle; the upper one holds the factor's zeros)
    kinv, info = lapack.dpotri(chol, lower=1, overwrite_c=1)
    if info != 0:
        raise np.linalg.LinAlgError("K^-1 from the Cholesky factor failed")
    kinv += np.tril(kinv, -1).T
    w = np.negative(kinv, out=kinv)
    w += np.multiply.outer(alpha, alpha)  # W = alpha alpha^T - K^-1
    # length scales: 1/2 sum_ij W_ij G_ij (zs_ik - zs_jk)^2, expanded so it is one gemm
    r5 += 1.0
    r5 *= e
    r5 *= h.signal_variance * (5.0 / 3.0)
    if kappa > 0:
        r5 += gb
        del gb
    m = np.multiply(r5, w, out=r5)  # W o G
    rows = m.sum(1)
    g_ls = (zs * zs * rows[:, None]).sum(0) - (zs * (m @ zs)).sum(0)  # 1/2 * 2 (symmetric M)
    grad = [*g_ls, 0.5 * float(np.einsum("ij,ij->", w, kf))]
    if noise is None:
        tr = np.trace(w) if noise_scale is None else np.diagonal(w) @ noise_scale  # same bits
        grad.append(0.5 * float(tr) * h.noise_variance)
    return float(lml), np.array(grad, float)


def log_prior_and_grad(theta: np.ndarray, d: int, priors: HyperPriors) -> tuple[float, np.ndarray]:
    """Sum of the log-normal log densities (in theta) and their gradient."""
    lp = 0.0
    g = np.zeros_like(theta)

    def add(idx: slice | int, prior: tuple[float, float] | None) -> None:
        nonlocal lp
        if prior is None:
            return
        mu, sd = prior
        t = theta[idx]
        mu, sd = np.asarray(mu, float), np.asarray(sd, float)  # per input, or one for all
        lp += float(np.sum(-0.5 * ((t - mu) / sd) ** 2 - np.log(sd * math.sqrt(2 * math.pi))))
        g[idx] += -(t - mu) / sd**2

    add(slice(0, d), priors.length_scale)
    add(d, priors.signal_variance)
    if theta.size > d + 1:
        add(d + 1, priors.noise_variance)
    return lp, g


@dataclass(frozen=True)
class MapResult:
    hyper: Hyper
    log_marginal_likelihood: float
    log_posterior: float
    evaluations: int
    converged: bool


def fit_map(
    z: np.ndarray,
    resid: np.ndarray,
    start: Hyper,
    *,
    fit_noise: bool,
    priors: HyperPriors,
    length_scale_bounds: tuple[float, float],
    signal_variance_bounds: tuple[float, float],
    noise_floor: float,
    restarts: int = 0,
    rng: np.random.Generator | None = None,
    jitter: tuple[float, ...] = (0.0, 1e-10, 1e-8, 1e-6),
    max_iterations: int = 200,
    tolerance: tuple[float, float] = (1e-7, 1e-3),
    extra: np.ndarray | None = None,
    noise_scale: np.ndarray | None = None,
    evidence: Callable[..., tuple[float, np.ndarray]] | None = None,
) -> MapResult:
    """Maximise log p(y | theta) + log p(theta) by L-BFGS-B from `start` and `restarts` more
    starting points drawn from the priors (or around `start` where a prior is off).
    `tolerance` is L-BFGS-B's (ftol, gtol). `evidence` replaces the log marginal likelihood
    (same signature; the sparse belief's collapsed bound, belief/sparse_bound.py)."""
    n, d = z.shape
    noise = None if fit_noise else start.noise_variance
    bounds = [tuple(np.log(length_scale_bounds))] * d + [tuple(np.log(signal_variance_bounds))]
    if fit_noise:
        bounds.append((math.log(noise_floor), math.log(max(signal_variance_bounds[1], 1.0))))
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    calls = 0
    jit = list(jitter)

    def objective(theta: np.ndarray) -> tuple[float, np.ndarray]:
        nonlocal calls
        calls += 1
        for j in jit:
            try:
                if evidence is not None:
                    lml, g = evidence(theta, z, resid, noise, j)
                else:
                    lml, g = log_marginal_likelihood_and_grad(
                        theta, z, resid, noise, j, extra, noise_scale
                    )
                break
            except np.linalg.LinAlgError:
                continue
        else:
            return 1e25, np.zeros_like(theta)  # a region the line search backs out of
        lp, gp = log_prior_and_grad(theta, d, priors)
        return -(lml + lp), -(g + gp)

    starts = [np.clip(start.theta(fit_noise), lo, hi)]
    rng = rng if rng is not None else np.random.default_rng(0)
    for _ in range(restarts):
        t = starts[0].copy()
        for idx, prior in ((slice(0, d), priors.length_scale), (d, priors.signal_variance)):
            mu, sd = prior if prior is not None else (None, 1.0)
            center = t[idx] if mu is None else mu
            t[idx] = center + sd * rng.standard_normal(np.shape(t[idx]))
        starts.append(np.clip(t, lo, hi))
    best = None
    for t0 in starts:
        res = minimize(
            objective,
            t0,
            jac=True,
            method="L-BFGS-B",
            bounds=bounds,
            # default tolerance: |d log posterior| < 1e-7 relative (~3e-4 at n = 1000) or a
            # projected gradient below 1e-3 per unit log parameter: far inside what moves a
            # prediction, and a warm-started refit stops after a handful of evaluations
            options={"maxiter": max_iterations, "ftol": tolerance[0], "gtol": tolerance[1]},
        )
        if best is None or res.fun < best.fun:
            best = res
    assert best is not None
    theta = np.asarray(best.x, float)
    try:  # the plain log marginal likelihood at the optimum (fit reports, oracle tests)
        if evidence is not None:
            lml = evidence(theta, z, resid, noise, jit[-1])[0]
        else:
            lml = log_marginal_likelihood_and_grad(theta, z, resid, noise, 0.0, extra, noise_scale)[
                0
            ]
    except np.linalg.LinAlgError:
        lml = math.nan
    return MapResult(
        hyper=_unpack(theta, d, noise),
        log_marginal_likelihood=float(lml),
        log_posterior=float(-best.fun),
        evaluations=calls,
        converged=bool(best.success),
    )
