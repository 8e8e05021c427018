"""GP belief: scikit-learn oracle, Morelli mean, scaling, update, storage, fit, jitter."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

from ftplan.belief.gp import BeliefFileError, GPBelief, morelli_mean_from_settings
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.mean import MorelliMean
from ftplan.belief.scaling import InputScaling
from ftplan.errors import NumericalError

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
