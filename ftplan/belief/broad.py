"""The broad part's amplitude (gp.broad: fitted; the kernel in belief/kernel.py): a second,
one-dimensional stage after the hyperparameter fit, by the evidence with the fine Matern held.

    k(x, x') = s2 [m(r) + kappa m(r / rho)],  rho = gp.broad_scale,
    kappa = argmax_kappa log p(y | l, s2, sigma_n^2, kappa)   (l, s2, sigma_n^2 as fitted)

Why a second stage and not a joint fit: fitted jointly (on the same 300-point stride) the fine
part's length scales shrank and s2 fell ~7x, and the grid's true RMSE rose 9-23% on three of
four development beliefs (fell 13% on the fourth); with the fine part held the evidence gained
5-10 nats and the RMSE fell (docs/broad-kernel.md). The fine part is then exactly the plain
Matern's fit, so the broad part adds a smooth, large-scale correction to the prior mean with its
uncertainty and nothing else.
kappa = 0 (the plain Matern) is kept whenever the broad part does not raise the evidence.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import minimize_scalar

from ftplan.belief.hyper import log_marginal_likelihood_and_grad
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.sparse_bound import collapsed_bound_and_grad

if TYPE_CHECKING:
    from ftplan.settings import GPSettings

KAPPA_BOUNDS = (1e-2, 1e4)  # of the broad variance over s2
_LOG_KAPPA_TOL = 0.02  # ~2% in kappa: far inside what moves a prediction


def fit_broad_ratio(evidence: Callable[[float], float]) -> tuple[float, float]:
    """(kappa, evidence gain over kappa = 0) maximising evidence(kappa) on KAPPA_BOUNDS; (0, 0)
    where no kappa beats the plain Matern."""
    base = evidence(0.0)
    lo, hi = (math.log(b) for b in KAPPA_BOUNDS)
    res = minimize_scalar(
        lambda t: -evidence(math.exp(t)),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": _LOG_KAPPA_TOL},
    )
    best = -float(res.fun)
    if not (math.isfinite(best) and best > base):
        return 0.0, 0.0
    return float(math.exp(res.x)), best - base


def fitted_kernel(
    gp: GPSettings,
    length_scales: np.ndarray,
    signal_variance: float,
    evidence: Callable[[float], float],
    report: dict[str, Any],
) -> tuple[Matern52ARD, dict[str, Any]]:
    """(the fitted Matern, its fit report): with gp.broad: fitted, kappa by `evidence` (from
    broad_evidence) and the report gains broad_ratio and broad_evidence_gain; else kappa = 0."""
    if gp.broad != "fitted":
        return Matern52ARD(length_scales, signal_variance, 0.0, gp.broad_scale), report
    kappa, gain = fit_broad_ratio(evidence)
    kernel = Matern52ARD(length_scales, signal_variance, kappa, gp.broad_scale)
    return kernel, {**report, "broad_ratio": kappa, "broad_evidence_gain": gain}


def _first_jitter(
    value: Callable[[float, float], float], jitter: tuple[float, ...]
) -> Callable[[float], float]:
    """kappa -> value(kappa, j) for the first jitter j whose factorisation works (-inf: none)."""

    def evidence(kappa: float) -> float:
        for j in jitter:
            try:
                return value(kappa, j)
            except np.linalg.LinAlgError:
                continue
        return -math.inf

    return evidence


def broad_evidence(
    z: np.ndarray,
    resid: np.ndarray,
    length_scales: np.ndarray,
    signal_variance: float,
    noise_variance: float,
    rho: float,
    jitter: tuple[float, ...],
    *,
    extra: np.ndarray | None = None,
    noise_scale: np.ndarray | None = None,
    inducing: np.ndarray | None = None,
) -> Callable[[float], float]:
    """kappa -> the evidence on (z, resid) with the rest held: the exact GP's log marginal
    likelihood, or with `inducing` the collapsed bound (belief/sparse_bound.py) on those Z."""
    theta = np.array([*np.log(length_scales), math.log(signal_variance)])
    if inducing is not None:
        return _first_jitter(
            lambda kappa, j: collapsed_bound_and_grad(
                theta,
                z,
                resid,
                noise_variance,
                j,
                inducing=inducing,
                with_grad=False,
                broad=(kappa, rho),
            )[0],  # fmt: skip
            jitter,
        )
    return _first_jitter(
        lambda kappa, j: log_marginal_likelihood_and_grad(
            theta, z, resid, noise_variance, j, extra, noise_scale, (kappa, rho)
        )[0],
        jitter,
    )
