"""Oracle tests of the integrated-out trend (belief/trend.py) and the q-bar noise model."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ftplan.belief.derivatives import posterior_gradient
from ftplan.belief.gp import GPBelief
from ftplan.belief.hyper import log_marginal_likelihood_and_grad
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.mean import MorelliMean
from ftplan.belief.noise import QbarNoise
from ftplan.belief.scaling import InputScaling
from ftplan.belief.trend import TrendBasis, TrendKernel, TrimTable, coefficient_posterior

CHORD = 7.79


def _data(n: int = 60, seed: int = 0) -> tuple[np.ndarray, np.ndarray, TrimTable]:
    rng = np.random.default_rng(seed)
    x = np.column_stack([
        rng.choice([0.5, 0.8], n) + 0.02 * rng.standard_normal(n),  # two conditions
        np.full(n, 1.1e-3), rng.uniform(200, 400, n), 0.01 * rng.standard_normal(n),
        rng.uniform(-0.1, 0.1, n), 0.01 * rng.standard_normal(n),
        rng.uniform(0.0, 0.15, n), rng.uniform(-0.05, 0.02, n),
    ])  # fmt: skip
    y = -0.5 * x[:, 6] - 0.6 * x[:, 7] + 0.01 * np.sin(20 * x[:, 6]) + 1e-3 * rng.standard_normal(n)
    trims = TrimTable(np.array([[0.5, 1.1e-3, 0.05, -0.01], [0.8, 1.1e-3, 0.02, -0.005]]))
    return x, y, trims


def _belief(x, y, trims, mach_terms=False, noise=None, scaling=None):
    scaling = scaling or InputScaling.from_data(x)
    basis = TrendBasis(trims, CHORD, mach_terms=mach_terms)
    sd = np.full(basis.size, 2.0)
    kern = TrendKernel(Matern52ARD(np.full(8, 0.7), 1e-4), basis, sd, scaling)
    mean = MorelliMean((0.0,) * 10, CHORD)
    return GPBelief(x, y, kernel=kern, mean=mean, noise_variance=1e-6, scaling=scaling,
                    noise_model=noise), basis, sd  # fmt: skip


def test_kernel_term_equals_explicit_basis_posterior() -> None:
    """R&W eqs. 2.41-2.42 with a proper prior N(0, B), computed with beta explicit."""
    x, y, trims = _data()
    gp, basis, sd = _belief(x, y, trims, mach_terms=True, noise=QbarNoise(300.0))
    xs, _, _ = _data(15, seed=1)
    mu, var = gp.predict(xs)
    z, zs = gp.scaling.transform(x), gp.scaling.transform(xs)
    base = gp.kernel.base
    ky = base(z) + np.diag(1e-6 * QbarNoise(300.0).scale(x))
    h, hs = basis.features(x).T, basis.features(xs).T  # (p, n) as in R&W
    kyi = np.linalg.inv(ky)
    a = np.diag(1.0 / sd**2) + h @ kyi @ h.T
    beta = np.linalg.solve(a, h @ kyi @ y)
    ks = base(z, zs)
    r = hs - h @ kyi @ ks
    mu_ref = ks.T @ kyi @ y + r.T @ beta
    var_ref = base.diag(zs) - np.einsum("ij,ik,kj->j", ks, kyi, ks)
    var_ref += np.einsum("ij,ik,kj->j", r, np.linalg.inv(a), r)
    np.testing.assert_allclose(mu, mu_ref, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(var, var_ref, rtol=1e-5, atol=1e-12)
    bmean, bcov = coefficient_posterior(gp.kernel, z, gp.cholesky, gp._alpha)
    np.testing.assert_allclose(bmean, beta, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(bcov, np.linalg.inv(a), rtol=1e-5, atol=1e-12)


def check_mean_slope(gp, x0: np.ndarray, slope: np.ndarray, d: int):
    """The posterior mean's central difference along state d (step 1e-6 of its span) against
    slope (len(x0),); returns (eps, hi, lo), the step and the shifted states."""
    eps = 1e-6 * gp.scaling.span[d]
    hi, lo = x0.copy(), x0.copy()
    hi[:, d] += eps
    lo[:, d] -= eps
    fd = (gp.predict(hi)[0] - gp.predict(lo)[0]) / (2 * eps)
    np.testing.assert_allclose(slope, fd, rtol=1e-4, atol=1e-7)
    return eps, hi, lo


def test_derivatives_match_finite_differences_of_the_posterior() -> None:
    x, y, trims = _data()
    gp, _, _ = _belief(x, y, trims, mach_terms=True)
    x0 = x[:3].copy()
    dims = [6, 7, 4, 0]
    g, v = posterior_gradient(gp, x0, dims)
    for j, d in enumerate(dims):
        eps, hi, lo = check_mean_slope(gp, x0, g[:, j], d)
        # variance of the divided difference from the joint posterior covariance (a wider
        # step: the difference of covariances cancels to rounding at 1e-6)
        eps = 1e-3 * gp.scaling.span[d]
        hi[:, d], lo[:, d] = x0[:, d] + eps, x0[:, d] - eps
        for i in range(len(x0)):
            pts = np.vstack([hi[i], lo[i]])
            zp = gp.scaled(pts)
            kxx = gp.kernel(zp)
            kxs = gp.kernel(gp.train_scaled, zp)
            w = sla.solve_triangular(gp.cholesky, kxs, lower=True)
            cov = kxx - w.T @ w
            fd_var = (cov[0, 0] + cov[1, 1] - 2 * cov[0, 1]) / (2 * eps) ** 2
            np.testing.assert_allclose(v[i, j], fd_var, rtol=2e-3)


def test_lml_gradient_with_trend_and_scaled_noise() -> None:
    x, y, trims = _data(40)
    scaling = InputScaling.from_data(x)
    kern = TrendKernel(Matern52ARD(np.ones(8)), TrendBasis(trims, CHORD), np.full(3, 2.0), scaling)
    z = scaling.transform(x)
    extra = kern.trend_cov(z)
    scale = QbarNoise(300.0).scale(x)
    theta = np.r_[np.log(np.full(8, 0.6)), np.log(1e-4), np.log(1e-6)]
    lml, g = log_marginal_likelihood_and_grad(theta, z, y, None, 0.0, extra, scale)
    k = Matern52ARD(np.full(8, 0.6), 1e-4)(z) + extra + np.diag(1e-6 * scale)
    ref = -0.5 * y @ np.linalg.solve(k, y) - 0.5 * np.linalg.slogdet(k)[1]
    np.testing.assert_allclose(lml, ref - 0.5 * len(y) * np.log(2 * np.pi), rtol=1e-8)
    for j in range(theta.size):
        e = np.zeros_like(theta)
        e[j] = 1e-6
        fd = (
            log_marginal_likelihood_and_grad(theta + e, z, y, None, 0.0, extra, scale)[0]
            - log_marginal_likelihood_and_grad(theta - e, z, y, None, 0.0, extra, scale)[0]
        )
        np.testing.assert_allclose(g[j], fd / 2e-6, rtol=1e-4, atol=1e-4)  # fmt: skip


def test_trim_lookup_and_npz_round_trip(tmp_path) -> None:
    x, y, trims = _data()
    a0, de0 = trims.lookup(x)
    np.testing.assert_array_equal(a0, np.where(x[:, 0] < 0.65, 0.05, 0.02))
    gp, _, _ = _belief(x, y, trims, mach_terms=True, noise=QbarNoise(250.0))
    gp.to_npz(tmp_path / "gp.npz")
    back = GPBelief.from_npz(tmp_path / "gp.npz")
    np.testing.assert_array_equal(back.predict(x[:5])[0], gp.predict(x[:5])[0])
    np.testing.assert_array_equal(back.noise_at(x[:5]), gp.noise_at(x[:5]))


def test_add_data_equals_a_fresh_factorisation() -> None:
    x, y, trims = _data()
    sc = InputScaling.from_data(x)
    gp, _, _ = _belief(x[:40], y[:40], trims, noise=QbarNoise(300.0), scaling=sc)
    full, _, _ = _belief(x, y, trims, noise=QbarNoise(300.0))
    gp.add_data(x[40:], y[40:])
    xs, _, _ = _data(10, seed=3)
    for a, b in zip(gp.predict(xs), full.predict(xs), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-7, atol=1e-12)
