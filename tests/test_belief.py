"""GP belief: scikit-learn oracle, Morelli mean, scaling, update, storage, fit, jitter."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

from ftplan.belief.gp import BeliefFileError, GPBelief, morelli_mean_from_settings
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.mean import MorelliMean
from ftplan.belief.scaling import InputScaling
from ftplan.core.errors import NumericalError

LENGTH_SCALES = np.array([0.3, 0.5, 0.4, 2.0, 0.25, 2.0, 0.2, 0.6])


def _states(rng: np.random.Generator, n: int) -> np.ndarray:
    """Plausible raw states near 15,000 ft: [M, rho, qbar, P, Q, R, alpha, de]."""
    mach = rng.uniform(0.5, 1.0, n)
    rho = rng.normal(0.001496, 2e-6, n)
    qbar = 0.5 * rho * (mach * 1057.4) ** 2
    return np.column_stack(
        [
            mach,
            rho,
            qbar,
            rng.normal(0, 0.01, n),
            rng.uniform(-0.15, 0.15, n),
            rng.normal(0, 0.01, n),
            rng.uniform(-0.2, 0.2, n),
            rng.uniform(-0.1, 0.05, n),
        ]
    )


@pytest.fixture(scope="module")
def data(settings):
    rng = np.random.default_rng(7)
    x = _states(rng, 120)
    mean = morelli_mean_from_settings(settings)
    y = mean(x) + 0.3 * np.sin(4 * x[:, 6]) * x[:, 0] + rng.normal(0, 0.01, 120)
    return x, y, _states(rng, 40)


def test_posterior_matches_scikit_learn(settings, data) -> None:
    x, y, xs = data
    s2 = 0.7
    belief = GPBelief.from_settings(x, y, settings, LENGTH_SCALES, s2)
    mean = belief.mean
    scaling = InputScaling.from_data(x)
    kernel = ConstantKernel(s2, "fixed") * Matern(LENGTH_SCALES, "fixed", nu=2.5)
    ref = GaussianProcessRegressor(kernel, alpha=settings.gp.noise_variance, optimizer=None)
    ref.fit(scaling.transform(x), y - mean(x))
    mu_ref, sd_ref = ref.predict(scaling.transform(xs), return_std=True)
    mu, var = belief.predict(xs)
    np.testing.assert_allclose(mu, mu_ref + mean(xs), rtol=0, atol=1e-8)
    np.testing.assert_allclose(var, sd_ref**2, rtol=0, atol=1e-8)
    # And the likelihood sklearn reports for the same hyperparameters.
    assert belief.log_marginal_likelihood() == pytest.approx(
        ref.log_marginal_likelihood_value_, rel=1e-9
    )


def test_kernel_matches_scikit_learn_matern() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.random((30, 8)), rng.random((20, 8))
    ours = Matern52ARD(LENGTH_SCALES, 1.3)(a, b)
    ref = (ConstantKernel(1.3) * Matern(LENGTH_SCALES, nu=2.5))(a, b)
    np.testing.assert_allclose(ours, ref, atol=1e-12)
    np.testing.assert_allclose(np.diag(Matern52ARD(LENGTH_SCALES, 1.3)(a)), 1.3)


def test_morelli_mean_term_by_term(settings) -> None:
    t = settings.mean_coefficients.vector()
    mean = MorelliMean(t, 11.32)
    # One state at M 0.8, 15,000 ft: V = M a = 0.8 * 1057.35 ft/s.
    v = 0.8 * 1057.35
    rho = 0.0014962
    x = np.array([[0.8, rho, 0.5 * rho * v * v, 0.0, 0.1, 0.0, 0.12, -0.05]])
    a, de, qt = 0.12, -0.05, 0.1 * 11.32 / (2 * v)
    terms = [1, a, qt, de, a * qt, a * a * qt, a * a * de, a**3 * qt, a**3 * de, a**4]
    assert mean(x)[0] == pytest.approx(float(np.dot(t, terms)), rel=1e-9)
    assert MorelliMean.airspeed_fps(x)[0] == pytest.approx(v, rel=1e-12)


def test_scaling_is_fixed_at_fit_and_survives_constant_columns() -> None:
    x = np.array([[0.5, 0.0, 1.0], [0.9, 0.0, 3.0]])
    sc = InputScaling.from_data(x)
    np.testing.assert_allclose(sc.transform(x), [[0, 0, 0], [1, 0, 1]])
    np.testing.assert_allclose(sc.transform([[1.3, 2.0, 5.0]]), [[2.0, 2.0, 2.0]])
    np.testing.assert_allclose(sc.inverse(sc.transform(x)), x)


def test_add_data_equals_conditioning_from_scratch(settings, data) -> None:
    x, y, xs = data
    belief = GPBelief.from_settings(x[:80], y[:80], settings, LENGTH_SCALES, 0.7)
    scaling = belief.scaling
    belief.add_data(x[80:], y[80:])
    full = GPBelief.from_settings(x, y, settings, LENGTH_SCALES, 0.7, scaling=scaling)
    mu, var = belief.predict(xs)
    mu_f, var_f = full.predict(xs)
    np.testing.assert_allclose(mu, mu_f, atol=1e-10)
    np.testing.assert_allclose(var, var_f, atol=1e-10)
    assert belief.scaling is scaling and belief.n == 120
    np.testing.assert_array_equal(belief.kernel.length_scales, LENGTH_SCALES)


def test_npz_round_trip_is_atomic_and_exact(settings, data, tmp_path) -> None:
    x, y, xs = data
    belief = GPBelief.from_settings(x, y, settings, LENGTH_SCALES, 0.7)
    path = tmp_path / "belief.npz"
    belief.to_npz(path)
    assert [p.name for p in tmp_path.iterdir()] == ["belief.npz"]  # no temp file left behind
    back = GPBelief.from_npz(path)
    for a, b in zip(belief.predict(xs), back.predict(xs), strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(back.scaling.lower, belief.scaling.lower)
    assert back.noise_variance == settings.gp.noise_variance


def test_npz_errors_are_one_line(tmp_path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(BeliefFileError, match="cannot read"):
        GPBelief.from_npz(bad)
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(BeliefFileError, match="not a ftplan GP belief"):
        GPBelief.from_npz(tmp_path / "other.npz")


def test_fit_improves_marginal_likelihood_within_bounds(settings, data) -> None:
    x, y, _ = data
    start = GPBelief.from_settings(
        x, y, settings, np.full(8, settings.gp.initial_length_scale), float(np.var(y))
    )
    fitted = GPBelief.fit(x, y, settings)
    lo, hi = settings.gp.length_scale_bounds
    ls = fitted.kernel.length_scales
    assert np.all((ls >= lo * (1 - 1e-9)) & (ls <= hi * (1 + 1e-9)))
    assert fitted.log_marginal_likelihood() > start.log_marginal_likelihood() + 1.0
    assert fitted.fit_report["log_marginal_likelihood"] == fitted.log_marginal_likelihood()
    # The residual only depends on alpha (column 6) and Mach (0): they should be relevant.
    assert ls[6] < 2.0


def test_fit_can_hold_signal_variance(settings, data) -> None:
    x, y, _ = data
    gp = dataclasses.replace(settings.gp, optimize_signal_variance=False, max_iterations=50)
    fitted = GPBelief.fit(x[:40], y[:40], dataclasses.replace(settings, gp=gp))
    assert fitted.kernel.signal_variance == 1.0


def test_jitter_escalates_then_fails_with_advice(settings) -> None:
    x = np.tile(_states(np.random.default_rng(1), 5), (2, 1))  # every row twice
    y = np.zeros(10)
    kern = Matern52ARD(LENGTH_SCALES, 1.0)
    mean = morelli_mean_from_settings(settings)
    ok = GPBelief(x, y, kernel=kern, mean=mean, noise_variance=0.0, jitter=(0.0, 1e-8))
    assert ok.jitter_used == 1e-8
    with pytest.raises(NumericalError, match="not positive definite.*gp.jitter"):
        GPBelief(x, y, kernel=kern, mean=mean, noise_variance=0.0, jitter=(0.0,))


def test_bad_training_data_is_a_clear_error(settings) -> None:
    x = _states(np.random.default_rng(2), 4)
    x[1, 2] = np.nan
    with pytest.raises(NumericalError, match="NaN"):
        GPBelief.from_settings(x, np.zeros(4), settings, LENGTH_SCALES, 1.0)


# --------------------------------------------------------------------------- MAP hyperparameters


def _residual_data(settings, data):
    x, y, _ = data
    scaling = InputScaling.from_envelope(settings.aircraft.envelope)
    return scaling.transform(x), y - morelli_mean_from_settings(settings)(x)


@pytest.mark.parametrize("fit_noise", [True, False])
def test_lml_gradient_matches_finite_differences(ftplan_settings, data, fit_noise) -> None:
    from ftplan.belief.hyper import (
        HyperPriors,
        log_marginal_likelihood_and_grad,
        log_prior_and_grad,
    )

    z, r = _residual_data(ftplan_settings, data)
    rng = np.random.default_rng(3)
    theta = np.r_[np.log(rng.uniform(0.2, 3.0, 8)), np.log(0.05)]
    noise = None if fit_noise else 1e-4
    if fit_noise:
        theta = np.r_[theta, np.log(2e-4)]
    priors = HyperPriors((2.45, 1.7), (np.log(0.05), 1.0), (np.log(1e-5), 1.0))

    def f(t):
        lml, g = log_marginal_likelihood_and_grad(t, z, r, noise)
        lp, gp = log_prior_and_grad(t, 8, priors)
        return lml + lp, g + gp

    _, g = f(theta)
    h = 1e-6
    fd = [(f(theta + e)[0] - f(theta - e)[0]) / (2 * h) for e in np.eye(theta.size) * h]
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6)


def test_map_without_priors_reaches_scikit_learns_optimum(ftplan_settings, data) -> None:
    """Oracle: on the same data and kernel (s2 Matern-5/2 ARD + noise, same bounds), the
    maximum-likelihood fit is at least as good as scikit-learn's optimiser's, and scikit-learn
    evaluates our optimum's log marginal likelihood to the same value."""
    from sklearn.gaussian_process.kernels import WhiteKernel

    from ftplan.belief.hyper import Hyper, HyperPriors, fit_map

    z, r = _residual_data(ftplan_settings, data)
    z, r = z[:60], r[:60]  # small: scikit-learn's numerical path is slow under load
    ls_b, s2_b, floor = (0.025, 100.0), (1e-8, 1e4), 1e-6
    res = fit_map(
        z, r, Hyper(np.full(8, 0.5), float(np.var(r)), 1e-4), fit_noise=True,
        priors=HyperPriors.none(), length_scale_bounds=ls_b, signal_variance_bounds=s2_b,
        noise_floor=floor, restarts=1, tolerance=(1e-13, 1e-7), max_iterations=2000,
    )  # fmt: skip
    kernel = ConstantKernel(float(np.var(r)), s2_b) * Matern(
        np.full(8, 0.5), ls_b, nu=2.5
    ) + WhiteKernel(1e-4, (floor, 1e4))
    ref = GaussianProcessRegressor(kernel, alpha=0.0, n_restarts_optimizer=1, random_state=0)
    with warnings.catch_warnings():  # length scales at the upper bound: irrelevant inputs
        warnings.simplefilter("ignore")
        ref.fit(z, r)
    assert res.log_marginal_likelihood >= ref.log_marginal_likelihood_value_ - 1e-6
    # the default (faster) tolerance stops within a hair of that optimum
    quick = fit_map(
        z, r, Hyper(np.full(8, 0.5), float(np.var(r)), 1e-4), fit_noise=True,
        priors=HyperPriors.none(), length_scale_bounds=ls_b, signal_variance_bounds=s2_b,
        noise_floor=floor, restarts=1,
    )  # fmt: skip
    assert quick.log_marginal_likelihood >= res.log_marginal_likelihood - 0.01
    h = res.hyper
    ours = ref.kernel_.clone_with_theta(
        np.log(np.r_[h.signal_variance, h.length_scales, h.noise_variance])
    )
    assert ref.log_marginal_likelihood(ours.theta) == pytest.approx(
        res.log_marginal_likelihood, rel=1e-9, abs=1e-6
    )


def test_ftplan_fit_uses_envelope_scaling_and_fits_noise(ftplan_settings, data, tmp_path) -> None:
    x, y, xs = data
    belief = GPBelief.fit(x, y, ftplan_settings)
    env = ftplan_settings.aircraft.envelope
    np.testing.assert_allclose(belief.scaling.lower[[0, 2, 6]], [env.mach[0], 100.0, -0.25])
    assert belief.scaling.lower[1] < belief.scaling.upper[1]  # rho at 20 kft < at 10 kft
    # noise was 0.01^2 in the data: the fit finds it (within a factor of 2), above the floor
    assert 0.5e-4 < belief.noise_variance < 2e-4
    assert belief.fit_report["converged"]
    # a warm-started refit on the same data stays at the optimum, in a few evaluations
    again = belief.refit(ftplan_settings)
    assert again.fit_report["iterations"] <= 10
    np.testing.assert_allclose(
        again.log_marginal_likelihood(), belief.log_marginal_likelihood(), rtol=1e-4
    )
    assert again.scaling is belief.scaling and again.mean is belief.mean
    # the fitted noise survives storage
    path = tmp_path / "gp.npz"
    belief.to_npz(path)
    assert GPBelief.from_npz(path).noise_variance == belief.noise_variance


def test_paper_fit_unchanged_by_the_new_keys(settings, data) -> None:
    """The paper profile still takes the min-max scaling and the fixed noise."""
    x, y, _ = data
    belief = GPBelief.fit(x, y, settings)
    np.testing.assert_allclose(belief.scaling.lower, x.min(0))
    assert belief.noise_variance == settings.gp.noise_variance


def test_refit_cap_limits_the_work_not_the_direction(ftplan_settings, data) -> None:
    """A capped warm-started refit does less work and ends at or below the uncapped optimum;
    refits are deterministic."""
    x, y, _ = data
    start = GPBelief.fit(x[:80], y[:80], ftplan_settings)
    capped_settings = dataclasses.replace(
        ftplan_settings, gp=dataclasses.replace(ftplan_settings.gp, refit_max_iterations=1)
    )
    full_settings = dataclasses.replace(
        ftplan_settings, gp=dataclasses.replace(ftplan_settings.gp, refit_max_iterations=200)
    )
    capped = GPBelief.fit(x, y, capped_settings, start=start)
    full = GPBelief.fit(x, y, full_settings, start=start)
    assert capped.fit_report["iterations"] < full.fit_report["iterations"]
    assert capped.fit_report["log_posterior"] <= full.fit_report["log_posterior"] + 1e-9
    held = GPBelief.fit(x, y, full_settings, start=start)  # deterministic
    assert held.fit_report["log_posterior"] == full.fit_report["log_posterior"]


def test_nelder_mead_noise_fit_stops_at_the_configured_floor(settings) -> None:
    """Both optimizers bound a fitted sigma_n^2 by gp.noise_variance_floor: noise-free data
    would otherwise drive Nelder-Mead's sigma_n^2 far below it (T-38: 2.7e-7 under 1e-6)."""
    from ftplan.belief.fitting import fit_hyperparameters

    rng = np.random.default_rng(3)
    x = _states(rng, 80)
    y = 0.02 * np.sin(3 * x[:, 6]) + 0.01 * x[:, 0]  # smooth, no noise at all
    z = InputScaling.from_data(x).transform(x)
    resid = y - y.mean()

    def fitted_noise(floor: float) -> float:
        gp = dataclasses.replace(
            settings.gp, optimizer="nelder-mead", fit_noise=True, noise_variance_floor=floor,
            max_iterations=400,
        )  # fmt: skip
        return fit_hyperparameters(z, resid, gp, None)[2]

    free = fitted_noise(1e-10)
    assert free < 1e-5  # the data want less noise than the floor below allows ...
    assert fitted_noise(1e-5) == pytest.approx(1e-5, rel=0.02)  # ... so it binds


def test_ftplan_refit_takes_hyperparameters_from_an_even_stride_of_300(ftplan_settings) -> None:
    """gp.max_fit_points (ftplan: 300): a refit at n = 700 sees 300 evenly spaced points only,
    the posterior all 700 (issue 9: all-data refits at large n overfit the grid's truth)."""
    assert ftplan_settings.gp.max_fit_points == 300
    rng = np.random.default_rng(11)
    x = _states(rng, 700)
    mean = morelli_mean_from_settings(ftplan_settings)
    y = mean(x) + 0.3 * np.sin(4 * x[:, 6]) * x[:, 0] + rng.normal(0, 0.01, 700)
    start = GPBelief.fit(x[:200], y[:200], ftplan_settings)
    seen = np.unique(np.linspace(0, 699, 300).round().astype(int))  # even stride, both ends
    unseen = np.setdiff1d(np.arange(700), seen)
    y_other = y.copy()
    y_other[unseen] += rng.normal(0, 0.05, unseen.size)  # changes only what the fit must not see
    a = GPBelief.fit(x, y, ftplan_settings, start=start)
    b = GPBelief.fit(x, y_other, ftplan_settings, start=start)
    np.testing.assert_array_equal(a.kernel.length_scales, b.kernel.length_scales)
    assert a.kernel.signal_variance == b.kernel.signal_variance
    assert a.noise_variance == b.noise_variance
    assert a.n == b.n == 700  # the posterior conditions on every point
    assert np.abs(a.predict(x[unseen[:20]])[0] - b.predict(x[unseen[:20]])[0]).max() > 1e-3
    # all 700 points (the base value 0) give other hyperparameters
    every = dataclasses.replace(ftplan_settings.gp, max_fit_points=0)
    c = GPBelief.fit(x, y_other, dataclasses.replace(ftplan_settings, gp=every), start=start)
    assert not np.array_equal(c.kernel.length_scales, b.kernel.length_scales)
