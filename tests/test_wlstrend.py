"""Oracle tests of the least-squares trend (gp.trend_fit: wls, belief/wlstrend.py): beta-hat
and Cov_beta against an independent weighted least squares, the propagated variance against a
Monte Carlo over beta, the gradient, the store, the settings check and the fit path."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_trend import _data, check_mean_slope  # the same synthetic records and slope check

from ftplan.belief.derivatives import posterior_gradient
from ftplan.belief.gp import GPBelief, morelli_mean_from_settings
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.mean import MorelliMean
from ftplan.belief.noise import QbarNoise
from ftplan.belief.scaling import InputScaling
from ftplan.belief.trend import TrendBasis, trend_coefficients
from ftplan.belief.wlstrend import TrendMean, WlsTrend, wls_mean
from ftplan.core.errors import ConfigError
from ftplan.settings import load_settings

CHORD = 7.79
ZERO = MorelliMean((0.0,) * 10, CHORD)


def _belief() -> tuple[GPBelief, TrendBasis]:
    x, y, trims = _data()
    noise = QbarNoise(300.0)
    basis = TrendBasis(trims, CHORD)
    mean = wls_mean(ZERO, basis, x, y, noise)
    kern = Matern52ARD(np.full(8, 0.7), 1e-4)
    gp = GPBelief(x, y, kernel=kern, mean=mean, noise_variance=1e-6,
                  scaling=InputScaling.from_data(x), noise_model=noise)  # fmt: skip
    return gp, basis


def test_coefficients_and_covariance_are_weighted_least_squares() -> None:
    x, y, trims = _data()
    basis = TrendBasis(trims, CHORD)
    w = 1.0 / QbarNoise(300.0).scale(x)  # the q-bar weights: 1 / (300 / qbar)^2
    h = basis.features(x)
    a = h.T @ (w[:, None] * h)  # normal equations, explicitly
    beta = np.linalg.solve(a, h.T @ (w * y))
    e = y - h @ beta
    s2 = float(w @ (e * e)) / (len(y) - h.shape[1])
    t = WlsTrend.fit(basis, x, y, QbarNoise(300.0).scale(x))
    np.testing.assert_allclose(t.coef, beta, rtol=1e-10)
    np.testing.assert_allclose(t.cov, s2 * np.linalg.inv(a), rtol=1e-9)
    assert t.residual_variance == pytest.approx(s2, rel=1e-12)
    ols = WlsTrend.fit(basis, x, y, None)  # constant noise: ordinary least squares
    np.testing.assert_allclose(ols.coef, np.linalg.lstsq(h, y, rcond=None)[0], rtol=1e-10)


def test_predictive_variance_adds_the_coefficient_term_monte_carlo() -> None:
    """Brute force: the posterior mean with beta drawn from N(beta-hat, Cov_beta), refactorised
    per draw from its definition; its spread plus the Matern's latent variance is predict's."""
    gp, basis = _belief()
    xs, _, _ = _data(12, seed=3)
    mu, var = gp.predict(xs)
    plain = GPBelief(gp.x, gp.y, kernel=gp.kernel, mean=ZERO, noise_variance=1e-6,
                     scaling=gp.scaling, noise_model=gp.noise_model)  # fmt: skip
    _, latent = plain.predict(xs)  # the Matern part alone, same K
    t = gp.mean.trend
    z, zs = gp.scaling.transform(gp.x), gp.scaling.transform(xs)
    ky = gp.kernel(z) + np.diag(1e-6 * QbarNoise(300.0).scale(gp.x))
    ks = gp.kernel(z, zs)
    w = np.linalg.solve(ky, ks)  # K^-1 k*, independent of predict's Cholesky
    h, hs = basis.features(gp.x), basis.features(xs)
    draws = np.random.default_rng(7).multivariate_normal(t.coef, t.cov, size=40000)
    means = draws @ hs.T + (gp.y[None, :] - draws @ h.T) @ w  # (draws, m)
    np.testing.assert_allclose(mu, t.coef @ hs.T + (gp.y - h @ t.coef) @ w, rtol=1e-8)
    np.testing.assert_allclose(var - latent, means.var(axis=0), rtol=0.03)
    r = hs - w.T @ h  # the explicit formula r^T Cov r
    np.testing.assert_allclose(var - latent, np.einsum("mi,ij,mj->m", r, t.cov, r), rtol=1e-8)
    assert np.all(var - latent > 0)
    np.testing.assert_allclose(gp.latent_variance(xs), var, rtol=1e-10)


def test_gradient_mean_and_variance() -> None:
    gp, basis = _belief()
    x0 = gp.x[:4].copy()
    dims = [6, 7, 4, 2]
    g, v = posterior_gradient(gp, x0, dims)
    plain = GPBelief(gp.x, gp.y, kernel=gp.kernel, mean=ZERO, noise_variance=1e-6,
                     scaling=gp.scaling, noise_model=gp.noise_model)  # fmt: skip
    _, v_plain = posterior_gradient(plain, x0, dims)
    z = gp.scaling.transform(gp.x)
    ky = gp.kernel(z) + np.diag(1e-6 * QbarNoise(300.0).scale(gp.x))
    h = basis.features(gp.x)
    t = gp.mean.trend
    for j, d in enumerate(dims):
        eps, hi, lo = check_mean_slope(gp, x0, g[:, j], d)
        # r_d = dh*/dx - H^T K^-1 dk*/dx, dk*/dx by central differences of the kernel itself
        dk = gp.kernel(z, gp.scaling.transform(hi)) - gp.kernel(z, gp.scaling.transform(lo))
        r = basis.gradient(x0, d) - (np.linalg.solve(ky, dk / (2 * eps))).T @ h
        ref = np.einsum("mi,ij,mj->m", r, t.cov, r)
        np.testing.assert_allclose(v[:, j] - v_plain[:, j], ref, rtol=1e-4, atol=1e-14)


def test_store_round_trip_and_coefficients(tmp_path) -> None:
    gp, basis = _belief()
    path = tmp_path / "gp.npz"
    gp.to_npz(path)
    back = GPBelief.from_npz(path)
    assert isinstance(back.mean, TrendMean) and isinstance(back.kernel, Matern52ARD)
    xs, _, _ = _data(9, seed=5)
    for a, b in zip(gp.predict(xs), back.predict(xs), strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(back.mean.trend.cov, gp.mean.trend.cov)
    coef = trend_coefficients(back)
    assert coef is not None and list(coef) == list(basis.names)
    t = gp.mean.trend
    assert coef["d_de"]["mean"] == t.coef[1]
    assert coef["qhat"]["sd"] == pytest.approx(np.sqrt(t.cov[2, 2]), rel=1e-14)


def _settings(**gp: object):
    s = load_settings(profile="ftplan")
    base = dict(trend="trim", noise_model="qbar", noise_floor_from_trend=True, restarts=0,
                max_iterations=30, fit_noise=True, length_scale_prior="none",
                length_scale_prior_overrides={}, scaling="data", mach_warp="none")  # fmt: skip
    return dataclasses.replace(s, gp=dataclasses.replace(s.gp, **{**base, **gp}))


def test_fit_puts_the_least_squares_trend_in_the_mean() -> None:
    x, y, trims = _data()
    s = _settings(trend_fit="wls")
    gp = GPBelief.fit(x, y, s, trims=trims)
    assert isinstance(gp.mean, TrendMean) and isinstance(gp.kernel, Matern52ARD)
    m0 = gp.mean.base
    basis = TrendBasis(trims, s.aircraft.mean_chord_ft)
    ref = WlsTrend.fit(basis, x, y - m0(x), QbarNoise(300.0).scale(x))
    np.testing.assert_allclose(gp.mean.trend.coef, ref.coef, rtol=1e-12)
    assert gp.noise_variance >= ref.residual_variance * (1 - 1e-9)  # the floor is sigma-hat^2
    again = gp.refit(s)  # a refit keeps the least-squares form, beta-hat refitted on its data
    assert isinstance(again.mean, TrendMean)
    np.testing.assert_allclose(again.mean.trend.coef, ref.coef, rtol=1e-12)
    joint = GPBelief.fit(x, y, _settings(), trims=trims)
    assert not isinstance(joint.mean, TrendMean)


def test_bad_trend_fit_is_a_one_line_error() -> None:
    with pytest.raises(ConfigError, match=r"gp\.trend_fit: one of joint, wls"):
        load_settings(overrides={"gp": {"trend_fit": "gls"}})


def test_nested_variant_names() -> None:
    from ftplan.evaluation.nested import VARIANTS

    assert VARIANTS["trim/qbar/s5/wls"]["trend_fit"] == "wls"
    assert VARIANTS["trim/qbar/s5"]["trend_fit"] == "joint"  # earlier rounds' names unchanged
    assert {k: v for k, v in VARIANTS["trim/qbar/s5/wls"].items() if k != "trend_fit"} == {
        k: v for k, v in VARIANTS["trim/qbar/s5"].items() if k != "trend_fit"
    }


def test_the_gate_keeps_the_joint_trend_where_least_squares_is_no_aircraft() -> None:
    """gp.trend_gate: Cm = m(x) + h^T beta with Cm_alpha = +0.5 (statically unstable) is
    refused with its reason and the fit keeps the joint (kernel-term) trend; Cm_alpha = -0.5
    passes; a refit whose new beta-hat fails keeps the start's."""
    x, _, trims = _data()
    s = _settings(trend_fit="wls", trend_gate=True)
    h = TrendBasis(trims, s.aircraft.mean_chord_ft).features(x)
    base = morelli_mean_from_settings(s)(x)
    noise = 1e-4 * np.random.default_rng(1).standard_normal(len(x))
    y_stable = base + h @ np.array([-0.5, -0.6, -10.0]) + noise
    y_unstable = base + h @ np.array([+0.5, -0.6, -10.0]) + noise
    stable = GPBelief.fit(x, y_stable, s, trims=trims)
    assert isinstance(stable.mean, TrendMean) and "trend_gate_refused" not in stable.fit_report
    refused = GPBelief.fit(x, y_unstable, s, trims=trims)
    assert not isinstance(refused.mean, TrendMean)
    assert trend_coefficients(refused) is not None  # the joint trend, integrated out
    assert refused.fit_report["trend_gate_refused"].startswith("Cm_alpha = +0.5")
    ungated = GPBelief.fit(x, y_unstable, _settings(trend_fit="wls"), trims=trims)
    assert isinstance(ungated.mean, TrendMean) and ungated.mean.trend.coef[0] > 0
    held = GPBelief.fit(x, y_unstable, s, start=stable)  # a refit: the start's beta-hat stays
    np.testing.assert_array_equal(held.mean.trend.coef, stable.mean.trend.coef)
    assert "trend_gate_refused" in held.fit_report
