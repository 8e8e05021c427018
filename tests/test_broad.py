"""The broad part of the Matern (gp.broad, belief/kernel.py, belief/broad.py) against independent
computations: scikit-learn's Matern for the kernel, finite differences for the evidence's
gradients and the derivative GP, the exact evidence for the sparse bound with Z = X, and a
draw from a known two-scale prior for the fitted amplitude."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla
from file_reader import posterior_from_file
from sklearn.gaussian_process.kernels import Matern
from test_trend import check_mean_slope

from ftplan.belief.broad import broad_evidence, fit_broad_ratio
from ftplan.belief.derivatives import posterior_gradient
from ftplan.belief.gp import GPBelief
from ftplan.belief.hyper import log_marginal_likelihood_and_grad
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.kinds import belief_from_npz
from ftplan.belief.sparse import SparseGPBelief
from ftplan.belief.sparse_bound import collapsed_bound_and_grad
from ftplan.bench.plan import BENCH_MODELS, synthetic_belief
from ftplan.maneuvers.profile import action_space
from ftplan.maneuvers.synthesis import synthesize
from ftplan.settings import load_settings

RHO = 5.0


@pytest.fixture(scope="module")
def ftplan_belief():
    """A synthetic ftplan-profile belief with the broad part: the bench's Cm plus a smooth
    quadratic in alpha and Mach across the envelope (what the prior mean misses), kappa fitted."""
    s = load_settings(profile="ftplan")
    cands = [synthesize(m, BENCH_MODELS, s) for m in action_space(s.action_space)]
    ex = synthetic_belief(400, s, cands)
    z = ex.scaled(ex.x)
    y = ex.y + 0.3 * (z[:, 6] - 0.2) ** 2 + 0.1 * z[:, 0] * z[:, 6]
    return s, GPBelief.fit(ex.x, y, s)


@pytest.mark.parametrize("rho", [RHO, 4.5])  # a whole rho takes the power path, 4.5 two exps
def test_the_kernel_is_two_sklearn_materns(rho):
    rng = np.random.default_rng(0)
    a, b = rng.random((30, 8)), rng.random((20, 8))
    ls = rng.uniform(0.2, 2.0, 8)
    k = Matern52ARD(ls, 0.3, 40.0, rho)
    ref = 0.3 * (Matern(ls, nu=2.5)(a, b) + 40.0 * Matern(rho * ls, nu=2.5)(a, b))
    np.testing.assert_allclose(k(a, b), ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(
        k(a), 0.3 * (Matern(ls, nu=2.5)(a) + 40 * Matern(rho * ls, nu=2.5)(a))
    )
    assert k.diag(a) == pytest.approx(np.full(30, 0.3 * 41.0))
    # the input slope: d k(z, b) / dz_d = g(r) (z_d - b_d) / l_d^2, by central differences
    z, d, h = a[:1], 3, 1e-6
    r = np.sqrt((((z - b) / ls) ** 2).sum(1))
    e = np.eye(8)[d] * h
    fd = (k(z + e, b) - k(z - e, b))[0] / (2 * h)
    np.testing.assert_allclose(k.slope(r) * (z[0, d] - b[:, d]) / ls[d] ** 2, fd, rtol=1e-6)
    plain = Matern52ARD(ls, 0.3)
    assert k.slope_prior == pytest.approx(plain.slope_prior * (1 + 40.0 / rho**2))
    np.testing.assert_array_equal(plain(a, b), Matern52ARD(ls, 0.3, 0.0, rho)(a, b))


@pytest.mark.parametrize("noise", [None, 1e-4])
def test_evidence_gradients_with_the_broad_part(noise):
    rng = np.random.default_rng(1)
    n, d = 120, 8
    z = rng.random((n, d))
    r = 0.03 * np.sin(3 * z[:, 0]) + 0.2 * z[:, 6] ** 2 + rng.normal(0, 0.01, n)
    zu = rng.random((40, d))
    theta = np.r_[np.log(rng.uniform(0.3, 1.5, d)), np.log(1e-3)]
    if noise is None:
        theta = np.r_[theta, np.log(2e-4)]
    broad = (30.0, RHO)
    h = 1e-5
    for f in (
        lambda t: log_marginal_likelihood_and_grad(t, z, r, noise, 0.0, broad=broad),
        lambda t: collapsed_bound_and_grad(t, z, r, noise, 1e-8, inducing=zu, broad=broad),
    ):
        _, g = f(theta)
        fd = [(f(theta + e)[0] - f(theta - e)[0]) / (2 * h) for e in np.eye(theta.size) * h]
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-5)
    # Titsias (2009) with Z = X: the bound is the exact evidence, broad part and all
    exact = log_marginal_likelihood_and_grad(theta, z, r, noise, 0.0, broad=broad)[0]
    bound = collapsed_bound_and_grad(theta, z, r, noise, 0.0, inducing=z, broad=broad)[0]
    assert bound == pytest.approx(exact, abs=1e-5)


def _draw(kernel: Matern52ARD, z: np.ndarray, noise: float, seed: int) -> np.ndarray:
    """One draw of the GP prior plus noise at z (the independent way: a dense Cholesky)."""
    rng = np.random.default_rng(seed)
    c = kernel(z) + noise * np.eye(z.shape[0])
    return np.linalg.cholesky(c) @ rng.standard_normal(z.shape[0])


def test_the_fitted_amplitude_finds_a_broad_part_that_is_there():
    rng = np.random.default_rng(2)
    z = rng.random((300, 3))
    ls, s2, noise = np.array([0.2, 0.3, 0.25]), 1e-3, 1e-6
    found = []
    for truth in (0.0, 30.0):
        draws = []
        for seed in range(3):
            y = _draw(Matern52ARD(ls, s2, truth, RHO), z, noise, seed)
            evidence = broad_evidence(z, y, ls, s2, noise, RHO, (0.0, 1e-10))
            kappa, gain = fit_broad_ratio(evidence)
            assert gain >= 0 and (kappa == 0) == (gain == 0)
            draws.append(kappa)
        found.append(np.median(draws))
    assert found[0] < 3.0  # none drawn: at most a small one fitted
    assert 8.0 < found[1] < 120.0  # 30 drawn: within a factor ~4 (one 300-point draw)
    # the sparse bound with Z = X fits the same amplitude
    y = _draw(Matern52ARD(ls, s2, 30.0, RHO), z, noise, 0)
    k_e = fit_broad_ratio(broad_evidence(z, y, ls, s2, noise, RHO, (0.0,)))[0]
    k_s = fit_broad_ratio(broad_evidence(z, y, ls, s2, noise, RHO, (0.0, 1e-10), inducing=z))[0]
    assert k_s == pytest.approx(k_e, rel=0.05)


def test_no_gain_keeps_the_plain_matern():
    assert fit_broad_ratio(lambda kappa: -kappa) == (0.0, 0.0)
    assert fit_broad_ratio(lambda kappa: -np.inf if kappa > 0 else 0.0) == (0.0, 0.0)


def test_the_profiles(ftplan_belief):
    s, b = ftplan_belief
    assert s.gp.broad == "fitted"
    assert b.kernel.broad_ratio > 0 and b.fit_report["broad_ratio"] == b.kernel.broad_ratio
    assert b.fit_report["broad_evidence_gain"] > 0
    paper = load_settings(profile="paper")
    assert paper.gp.broad == "none"
    p = GPBelief.fit(b.x[:150], b.y[:150], paper)
    assert p.kernel.broad_ratio == 0.0 and "broad_ratio" not in p.fit_report
    # the fine part is the plain fit's, bit for bit: the broad part is a second stage
    plain = GPBelief.fit(
        b.x, b.y, dataclasses.replace(s, gp=dataclasses.replace(s.gp, broad="none"))
    )
    np.testing.assert_array_equal(plain.kernel.length_scales, b.kernel.length_scales)
    assert plain.kernel.signal_variance == b.kernel.signal_variance


def test_the_file_keeps_it_for_an_independent_reader(ftplan_belief, tmp_path):
    s, b = ftplan_belief
    xs = b.x[::17] + 0.01
    b.to_npz(tmp_path / "gp.npz")
    d = np.load(tmp_path / "gp.npz")
    assert float(d["broad_ratio"]) == b.kernel.broad_ratio and float(d["broad_scale"]) == RHO
    again = belief_from_npz(tmp_path / "gp.npz")
    for got, want in zip(again.predict(xs), b.predict(xs), strict=True):
        np.testing.assert_array_equal(got, want)
    mean, var, _ = posterior_from_file(tmp_path / "gp.npz", xs)
    m0, v0 = b.predict(xs)
    np.testing.assert_allclose(mean, m0, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(var, v0, rtol=1e-5, atol=1e-9)
    # the sparse belief's file too (Z = X: its posterior is the exact one)
    sp = SparseGPBelief(
        b.x, b.y, kernel=b.kernel, mean=b.mean, noise_variance=b.noise_variance,
        scaling=b.scaling, inducing=b.x,
    )  # fmt: skip
    sp.to_npz(tmp_path / "sparse.npz")
    back = belief_from_npz(tmp_path / "sparse.npz")
    assert (back.kernel.broad_ratio, back.kernel.broad_scale) == (b.kernel.broad_ratio, RHO)
    np.testing.assert_array_equal(back.predict(xs)[0], sp.predict(xs)[0])
    sm, sv, kind = posterior_from_file(tmp_path / "sparse.npz", xs)
    assert kind == "sparse"
    np.testing.assert_allclose(sm, sp.predict(xs)[0], rtol=1e-6, atol=1e-9)
    # with Z = X the exact posterior but for K(Z, Z)'s jitter floor (1e-8 k(x, x) under the
    # broad part, sparse._build): ~1e-4 of the mean, at most 1.6e-5, with sigma_n^2 = 4e-6
    np.testing.assert_allclose(sm, m0, rtol=1e-3, atol=2e-5)
    # a file from before the broad part reads as the plain Matern
    b.to_npz(tmp_path / "old.npz")
    old = dict(np.load(tmp_path / "old.npz"))
    del old["broad_ratio"], old["broad_scale"]
    np.savez(tmp_path / "old.npz", **old)
    assert belief_from_npz(tmp_path / "old.npz").kernel.broad_ratio == 0.0


def test_derivatives_with_the_broad_part(ftplan_belief):
    s, b = ftplan_belief
    x0 = b.x[5:8].copy()
    dims = [6, 7, 4]
    g, v = posterior_gradient(b, x0, dims)
    for j, d in enumerate(dims):
        _, hi, lo = check_mean_slope(b, x0, g[:, j], d)
        eps = 1e-3 * b.scaling.span[d]
        hi[:, d], lo[:, d] = x0[:, d] + eps, x0[:, d] - eps
        for i in range(len(x0)):  # the divided difference's variance from the joint posterior
            zp = b.scaled(np.vstack([hi[i], lo[i]]))
            w = sla.solve_triangular(b.cholesky, b.kernel(b.train_scaled, zp), lower=True)
            cov = b.kernel(zp) - w.T @ w
            fd_var = (cov[0, 0] + cov[1, 1] - 2 * cov[0, 1]) / (2 * eps) ** 2
            np.testing.assert_allclose(v[i, j], fd_var, rtol=5e-3)
    # the sparse belief's closed form with Z = X agrees
    sp = SparseGPBelief(
        b.x, b.y, kernel=b.kernel, mean=b.mean, noise_variance=b.noise_variance,
        scaling=b.scaling, inducing=b.x,
    )  # fmt: skip
    gs, vs = posterior_gradient(sp, x0, dims)  # to K(Z, Z)'s jitter floor (above)
    np.testing.assert_allclose(gs, g, rtol=1e-4, atol=1e-8)
    np.testing.assert_allclose(vs, v, rtol=1e-4, atol=1e-8 * v.max())


def test_a_sparse_belief_with_the_broad_part_stays_factorable(ftplan_belief):
    s, b = ftplan_belief
    sp = SparseGPBelief(
        b.x, b.y, kernel=b.kernel, mean=b.mean, noise_variance=b.noise_variance,
        scaling=b.scaling, inducing=b.x[::3],
    )  # fmt: skip
    # K(Z, Z) of the smooth broad part is near singular: its jitter is floored (sparse._build)
    assert sp.jitter_used >= 1e-8 * sp.kernel.prior_variance
    # R = I - A^-1 is semi-definite; where rounding leaves it indefinite (a long program:
    # -1e-10) its factor is that of R with those eigenvalues clipped at 0
    mu, v = np.linalg.eigh(sp._reduction_lower())  # R, from its lower triangle
    mu[0] = -1e-9
    sp._reduction_lower, sp._rfac = (lambda: (v * mu) @ v.T), None
    lf = sp.reduction_factor()
    np.testing.assert_allclose(lf @ lf.T, (v * np.maximum(mu, 0)) @ v.T, atol=1e-8)
