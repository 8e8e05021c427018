"""Oracle tests of the maneuver-clustered coefficient covariance (gp.trend_cov: maneuver,
belief/clustercov.py): the leave-one-maneuver-out jackknife against an independent
normal-equations computation, the default iid path unchanged, the fit path and the settings."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ftplan.belief.clustercov import jackknife_covariance
from ftplan.belief.gp import GPBelief
from ftplan.belief.noise import QbarNoise
from ftplan.belief.trend import TrendBasis, TrimTable
from ftplan.belief.wlstrend import TrendMean, WlsTrend
from ftplan.core.errors import ConfigError, NumericalError
from ftplan.settings import load_settings

CHORD = 7.79
CONDITIONS = ((0.5, 1.1e-3), (0.65, 0.9e-3), (0.8, 0.7e-3), (0.9, 0.6e-3))


def _data(n_per: int = 40, seed: int = 0) -> tuple[np.ndarray, np.ndarray, TrimTable]:
    """Four maneuvers, each with its own offset in the moment (what clustering is about)."""
    rng = np.random.default_rng(seed)
    xs, ys, rows = [], [], []
    for k, (mach, rho) in enumerate(CONDITIONS):
        a0, de0 = 0.03 + 0.01 * k, -0.01 - 0.002 * k
        x = np.column_stack([
            mach + 0.01 * rng.standard_normal(n_per), np.full(n_per, rho),
            rng.uniform(200, 500, n_per), 0.01 * rng.standard_normal(n_per),
            rng.uniform(-0.1, 0.1, n_per), 0.01 * rng.standard_normal(n_per),
            a0 + rng.uniform(0.0, 0.12, n_per), de0 + rng.uniform(-0.04, 0.01, n_per),
        ])  # fmt: skip
        da, dde = x[:, 6] - a0, x[:, 7] - de0
        y = (-0.4 - 0.1 * k) * da - 0.8 * dde + 2e-3 * (k - 1.5) + 1e-3 * rng.standard_normal(n_per)
        xs.append(x)
        ys.append(y)
        rows.append([mach, rho, a0, de0])
    return np.vstack(xs), np.concatenate(ys), TrimTable(np.array(rows))


def _oracle(h: np.ndarray, w: np.ndarray, y: np.ndarray, g: np.ndarray) -> np.ndarray:
    """CV3 by explicit normal equations, one solve per left-out maneuver."""
    a = h.T @ (w[:, None] * h)
    beta = np.linalg.solve(a, h.T @ (w * y))
    labels = np.unique(g)
    dev = []
    for lab in labels:
        m = g != lab
        hm, wm = h[m], w[m]
        dev.append(np.linalg.solve(hm.T @ (wm[:, None] * hm), hm.T @ (wm * y[m])) - beta)
    d = np.array(dev)
    return (len(labels) - 1) / len(labels) * sum(np.outer(v, v) for v in d)


def test_jackknife_matches_the_normal_equations() -> None:
    x, y, trims = _data()
    basis = TrendBasis(trims, CHORD)
    h = basis.features(x)
    w = 1.0 / QbarNoise(300.0).scale(x)
    groups = trims.maneuver(x)
    assert np.array_equal(groups, np.repeat(np.arange(4), 40))  # each sample its own maneuver
    iid = WlsTrend.fit(basis, x, y, QbarNoise(300.0).scale(x))
    cl = WlsTrend.fit(basis, x, y, QbarNoise(300.0).scale(x), cov="maneuver")
    np.testing.assert_array_equal(cl.coef, iid.coef)  # beta-hat does not change
    assert cl.residual_variance == iid.residual_variance
    ref = _oracle(h, w, y, groups)
    np.testing.assert_allclose(cl.cov - iid.cov, ref, rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(jackknife_covariance(h, w, y, groups, iid.coef), ref, rtol=1e-8)
    # the maneuvers' own offsets make the between-maneuver spread dominate the iid formula
    assert np.all(np.diag(cl.cov)[:2] > 5 * np.diag(iid.cov)[:2])  # on d_alpha, d_de


def test_iid_default_is_the_round_4_formula() -> None:
    x, y, trims = _data()
    basis = TrendBasis(trims, CHORD)
    h = basis.features(x)
    w = 1.0 / QbarNoise(300.0).scale(x)
    a = h.T @ (w[:, None] * h)
    beta = np.linalg.solve(a, h.T @ (w * y))
    e = y - h @ beta
    s2 = float(w @ (e * e)) / (len(y) - h.shape[1])
    t = WlsTrend.fit(basis, x, y, QbarNoise(300.0).scale(x))
    np.testing.assert_allclose(t.cov, s2 * np.linalg.inv(a), rtol=1e-9)
    assert np.array_equal(t.cov, WlsTrend.fit(basis, x, y, QbarNoise(300.0).scale(x), "iid").cov)


def test_one_maneuver_is_a_one_line_error() -> None:
    x, y, trims = _data()
    one = trims.maneuver(x) == 0
    with pytest.raises(NumericalError, match="2\\+ maneuvers"):
        WlsTrend.fit(TrendBasis(trims, CHORD), x[one], y[one], None, cov="maneuver")


def _settings(**gp: object):
    s = load_settings(profile="ftplan")
    base = dict(trend="trim", noise_model="qbar", noise_floor_from_trend=True, restarts=0,
                max_iterations=30, fit_noise=True, length_scale_prior="none",
                length_scale_prior_overrides={}, scaling="data", mach_warp="none",
                trend_fit="wls")  # fmt: skip
    return dataclasses.replace(s, gp=dataclasses.replace(s.gp, **{**base, **gp}))


def test_fit_path_carries_the_setting_and_the_store_keeps_it(tmp_path) -> None:
    x, y, trims = _data(25)
    iid = GPBelief.fit(x, y, _settings(), trims=trims)
    cl = GPBelief.fit(x, y, _settings(trend_cov="maneuver"), trims=trims)
    assert isinstance(cl.mean, TrendMean) and isinstance(iid.mean, TrendMean)
    np.testing.assert_array_equal(cl.mean.trend.coef, iid.mean.trend.coef)
    basis = TrendBasis(trims, _settings().aircraft.mean_chord_ft)
    ref = WlsTrend.fit(basis, x, y - cl.mean.base(x), QbarNoise(300.0).scale(x), "maneuver")
    np.testing.assert_allclose(cl.mean.trend.cov, ref.cov, rtol=1e-12)
    assert cl.noise_variance == iid.noise_variance  # the Matern and noise: same residual fit
    xs = x[::7]
    assert np.all(cl.predict(xs)[1] > iid.predict(xs)[1])  # Cov_beta grew by a PSD term
    path = tmp_path / "gp.npz"
    cl.to_npz(path)
    np.testing.assert_array_equal(GPBelief.from_npz(path).mean.trend.cov, cl.mean.trend.cov)


def test_bad_trend_cov_is_a_one_line_error() -> None:
    with pytest.raises(ConfigError, match=r"gp\.trend_cov: one of iid, maneuver"):
        load_settings(overrides={"gp": {"trend_cov": "cluster"}})
    assert load_settings().gp.trend_cov == "iid"
