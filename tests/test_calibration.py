"""Truth and calibration metrics: hand-computed cases and scipy.stats as the oracle."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from ftplan.belief.calibration import grid_calibration, heldout_check


def test_grid_metrics_against_scipy_and_by_hand():
    rng = np.random.default_rng(0)
    grid = np.zeros((6, 8))
    grid[:, 0] = [0.5, 0.5, 0.5, 1.0, 1.0, 1.0]
    truth = rng.normal(0, 0.1, 6)
    sd = np.array([0.01, 0.02, 0.01, 0.05, 0.01, 0.02])
    z = np.array([0.0, 1.5, -2.5, 1.99, 2.01, -0.5])  # errors in units of sigma
    mu = truth + z * sd
    w = np.full(6, 1 / 6)
    c = grid_calibration(mu, sd**2, truth, grid, w)
    assert c.coverage_2sigma == pytest.approx(4 / 6)  # 0, 1.5, 1.99, 0.5 inside
    assert c.mean_abs_z == pytest.approx(np.mean(np.abs(z)))
    assert c.nlpd == pytest.approx(-np.mean(stats.norm.logpdf(truth, mu, sd)))
    err = mu - truth
    assert c.true_rmse == pytest.approx(np.sqrt(np.mean(err**2)))
    assert c.rmse_by_mach == pytest.approx(
        {"0.5": np.sqrt(np.mean(err[:3] ** 2)), "1": np.sqrt(np.mean(err[3:] ** 2))}
    )


def test_calibrated_gaussian_scores_its_textbook_values():
    """Draw truth from N(mu, sigma^2): coverage -> 0.954, mean |z| -> sqrt(2/pi)."""
    rng = np.random.default_rng(1)
    n = 200_000
    sd = rng.uniform(0.01, 0.1, n)
    mu = rng.normal(0, 1, n)
    truth = mu + sd * rng.standard_normal(n)
    c = grid_calibration(mu, sd**2, truth, np.zeros((n, 8)), np.full(n, 1 / n))
    assert c.coverage_2sigma == pytest.approx(0.9545, abs=0.003)
    assert c.mean_abs_z == pytest.approx(np.sqrt(2 / np.pi), abs=0.005)


def test_heldout_uses_the_predictive_variance(settings):
    """The held-out check adds sigma_n^2: with a huge noise every sample is covered."""
    from ftplan.belief.gp import GPBelief

    rng = np.random.default_rng(2)
    x = np.column_stack([rng.uniform(0.5, 0.9, 30), np.full(30, 0.0015), rng.uniform(200, 800, 30),
                         np.zeros(30), rng.uniform(-0.1, 0.1, 30), np.zeros(30),
                         rng.uniform(-0.1, 0.2, 30), rng.uniform(-0.1, 0.0, 30)])  # fmt: skip
    y = rng.normal(0, 0.01, 30)
    b = GPBelief.from_settings(x, y, settings, np.ones(8), 1e-4)
    xn, yn = x[:10] + 0.01, y[:10] + 1.0  # far off in Cm
    tight = heldout_check(b, xn, yn)
    assert tight.n == 10 and tight.coverage_2sigma == 0.0 and tight.rmse > 0.9
    b.noise_variance = 10.0
    assert heldout_check(b, xn, yn).coverage_2sigma == 1.0
