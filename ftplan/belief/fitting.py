"""Fitting the GP's hyperparameters to (scaled inputs, residuals y - m(X)), by gp.optimizer:

- nelder-mead (the `paper` profile): Nelder-Mead on the log marginal likelihood over log length
  scales (the paper's choice), on min-max scaled inputs, sigma_n^2 held (1e-4). The signal
  variance: with `gp.optimize_signal_variance: true` (default) its log is a ninth coordinate,
  started at the variance of the residuals y - m(X) (Cm residuals are ~1e-3, far from 1, and with
  sigma_n^2 fixed it cannot be concentrated out); with `false` it is held at 1. Frozen after
  fit-baseline: `add_data` only extends the posterior.
- map-lbfgsb (the `ftplan` profile): MAP with priors and analytic gradients, sigma_n^2 fitted
  with a floor (belief/hyper.py), on envelope-scaled inputs; `refit` re-optimises warm-started
  from the current values after each update (gp.refit: every_update).

GPBelief.fit (belief/gp.py) builds the posterior from what `fit_hyperparameters` returns.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import numpy as np
from scipy.optimize import minimize

from ftplan.belief import STATE_NAMES
from ftplan.belief.cholesky import cholesky_with_jitter, log_marginal_likelihood
from ftplan.belief.hyper import (
    LENGTH_SCALE_PRIOR_SD,
    NOISE_PRIOR_LOG_RATIO,
    Hyper,
    HyperPriors,
    fit_map,
    length_scale_prior_mean,
)
from ftplan.belief.kernel import Matern52ARD
from ftplan.core.errors import NumericalError
from ftplan.core.threads import one_blas_thread

if TYPE_CHECKING:
    from ftplan.settings import GPSettings


class Fitted(Protocol):
    """What a warm start reads of a fitted belief (GPBelief is one)."""

    kernel: Matern52ARD
    noise_variance: float


_SIGNAL_VARIANCE_BOUNDS = (1e-8, 1e4)
_NOISE_VARIANCE_MAX = 1.0


def fit_subset(n: int, max_points: int) -> np.ndarray:
    """Indices of an even stride of at most max_points of n (all when max_points is 0)."""
    if max_points <= 0 or n <= max_points:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max_points).round().astype(int))


def fit_hyperparameters(
    z: np.ndarray,
    resid: np.ndarray,
    gp: GPSettings,
    start: Fitted | None,
    extra: np.ndarray | None = None,
    noise_scale: np.ndarray | None = None,
    evidence: Callable[..., tuple[float, np.ndarray]] | None = None,
) -> tuple[np.ndarray, float, float, dict[str, float | int | bool]]:
    """(length scales, signal variance, noise variance, fit report) by gp.optimizer.

    extra: a fixed covariance added to the Matern part (the integrated-out trend,
    belief/trend.py); noise_scale: sigma^2 = sigma_n^2 noise_scale per point (belief/noise.py);
    evidence (map-lbfgsb, neither of those): replaces the log marginal likelihood (the sparse
    belief's collapsed bound, belief/sparse_bound.py).
    """
    if gp.optimizer == "nelder-mead":
        return _fit_nelder_mead(z, resid, gp, start, extra, noise_scale)
    return _fit_map(z, resid, gp, start, extra, noise_scale, evidence)


def _fit_nelder_mead(
    z: np.ndarray,
    resid: np.ndarray,
    gp: GPSettings,
    start: Fitted | None,
    extra: np.ndarray | None = None,
    noise_scale: np.ndarray | None = None,
) -> tuple[np.ndarray, float, float, dict[str, float | int | bool]]:
    """The paper's fit: Nelder-Mead on log length scales (and log signal variance, see the
    module doc), sigma_n^2 held. Warm-started from `start` when given."""
    d = z.shape[1]
    lo, hi = np.log(gp.length_scale_bounds[0]), np.log(gp.length_scale_bounds[1])
    bounds = [(lo, hi)] * d
    theta0 = [np.log(gp.initial_length_scale)] * d
    if start is not None:
        theta0 = list(np.clip(np.log(start.kernel.length_scales), lo, hi))
    s2_fixed = 1.0
    if gp.optimize_signal_variance:
        s2_0 = float(np.clip(np.var(resid), *_SIGNAL_VARIANCE_BOUNDS))
        s2_0 = max(s2_0, gp.noise_variance)
        if start is not None:
            s2_0 = float(start.kernel.signal_variance)
        theta0.append(np.log(s2_0))
        bounds.append(tuple(np.log(_SIGNAL_VARIANCE_BOUNDS)))
    if gp.fit_noise:  # last coordinate: log sigma_n^2 (real data, e.g. T-38)
        # The same floor as the MAP path: a fitted sigma_n^2 below it makes the posterior
        # overconfident where the data are thin (T-38 event 2 went to 2.7e-7).
        noise_lo, noise_hi = np.log(gp.noise_variance_floor), np.log(_NOISE_VARIANCE_MAX)
        theta0.append(float(np.clip(np.log(gp.noise_variance), noise_lo, noise_hi)))
        bounds.append((noise_lo, noise_hi))

    def noise(theta: np.ndarray) -> float:
        return float(np.exp(theta[-1])) if gp.fit_noise else gp.noise_variance

    def nll(theta: np.ndarray) -> float:
        ls = np.exp(theta[:d])
        s2 = float(np.exp(theta[d])) if gp.optimize_signal_variance else s2_fixed
        k = Matern52ARD(ls, s2)(z)
        if extra is not None:
            k += extra
        if noise_scale is not None:  # sigma_n^2 (scale - 1) on top of the sigma_n^2 I below
            k[np.diag_indices_from(k)] += noise(theta) * (noise_scale - 1.0)
        try:
            chol, _ = cholesky_with_jitter(k, noise(theta), gp.jitter)
        except NumericalError:
            return 1e25  # a region Nelder-Mead should leave
        return -log_marginal_likelihood(chol, resid)

    with one_blas_thread():  # ~250 x 250 Cholesky per step: threads only add overhead
        res = minimize(
            nll,
            np.array(theta0),
            method="Nelder-Mead",
            bounds=bounds,
            options={"maxiter": gp.max_iterations, "xatol": 1e-4, "fatol": 1e-6},
        )
    theta = res.x if np.isfinite(res.fun) and res.fun < nll(np.array(theta0)) else theta0
    theta = np.asarray(theta, float)
    ls = np.exp(theta[:d])
    s2 = float(np.exp(theta[d])) if gp.optimize_signal_variance else s2_fixed
    report = {"iterations": int(res.nit), "converged": bool(res.success)}
    return ls, s2, noise(theta), report


def _fit_map(
    z: np.ndarray,
    resid: np.ndarray,
    gp: GPSettings,
    start: Fitted | None,
    extra: np.ndarray | None = None,
    noise_scale: np.ndarray | None = None,
    evidence: Callable[..., tuple[float, np.ndarray]] | None = None,
) -> tuple[np.ndarray, float, float, dict[str, float | int | bool]]:
    """MAP by L-BFGS-B with analytic gradients (belief/hyper.py). A cold fit starts at the
    length-scale prior's mode (or gp.initial_length_scale), s2 = var(resid) and sigma_n^2 =
    gp.noise_variance, plus gp.restarts draws; a refit starts from `start` alone."""
    d = z.shape[1]
    v = float(np.clip(np.var(resid), *_SIGNAL_VARIANCE_BOUNDS))
    ls_prior = None
    if gp.length_scale_prior == "dim_scaled_lognormal":
        mu = np.full(d, length_scale_prior_mean(d))
        sd = np.full(d, LENGTH_SCALE_PRIOR_SD)
        for name, (median, spread) in gp.length_scale_prior_overrides.items():
            mu[STATE_NAMES.index(name)] = np.log(median)
            sd[STATE_NAMES.index(name)] = spread
        ls_prior = (mu, sd)
    s2_prior = (
        None if gp.signal_variance_prior_sd is None else (np.log(v), gp.signal_variance_prior_sd)
    )
    sn2_prior = None
    if gp.noise_prior:
        sn2_prior = (np.log(v) + NOISE_PRIOR_LOG_RATIO[0], NOISE_PRIOR_LOG_RATIO[1])
    priors = HyperPriors(ls_prior, s2_prior, sn2_prior)
    if start is not None:
        init = Hyper(start.kernel.length_scales, start.kernel.signal_variance, start.noise_variance)
        restarts = 0
        max_iterations = gp.refit_max_iterations
    else:
        ls0 = np.full(d, gp.initial_length_scale)
        if ls_prior is not None:  # the prior's mode, exp(mu - sd^2)
            ls0 = np.broadcast_to(np.exp(np.asarray(ls_prior[0]) - np.asarray(ls_prior[1]) ** 2), d)
        init = Hyper(np.array(ls0, float), max(v, gp.noise_variance), gp.noise_variance)
        restarts = gp.restarts
        max_iterations = 200
    with one_blas_thread():
        res = fit_map(
            z,
            resid,
            init,
            fit_noise=gp.fit_noise,
            priors=priors,
            length_scale_bounds=gp.length_scale_bounds,
            signal_variance_bounds=_SIGNAL_VARIANCE_BOUNDS,
            noise_floor=gp.noise_variance_floor,
            restarts=restarts,
            jitter=gp.jitter,
            max_iterations=max_iterations,
            extra=extra,
            noise_scale=noise_scale,
            evidence=evidence,
        )
    h = res.hyper
    report = {
        "iterations": res.evaluations,
        "converged": res.converged,
        "log_posterior": res.log_posterior,
    }
    return h.length_scales, h.signal_variance, h.noise_variance, report
