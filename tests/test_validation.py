"""Leave-one-event-out scoring and the linear equation-error baseline (oracle computations)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftplan.evaluation.validation import LinearModel, scores


def test_scores_by_hand() -> None:
    y = np.array([0.0, 1.0, 2.0, 3.0])
    mu = np.array([0.0, 1.5, 2.0, 6.0])
    var = np.array([1.0, 1.0, 4.0, 1.0])
    s = scores(y, mu, var)
    assert s.rmse == pytest.approx(math.sqrt((0.25 + 9.0) / 4))
    assert s.coverage_2sigma == 0.75  # |3| > 2 sigma = 2 on the last sample only
    nlpd = np.mean([0.5 * math.log(2 * math.pi * v) + (a - b) ** 2 / (2 * v)
                    for a, b, v in zip(y, mu, var, strict=True)])  # fmt: skip
    assert s.nlpd == pytest.approx(nlpd)


def test_linear_model_is_ordinary_least_squares() -> None:
    """Coefficients and predictive variance s^2 (1 + x0^T (X^T X)^-1 x0) of textbook OLS."""
    rng = np.random.default_rng(3)
    x = np.column_stack([rng.uniform(0.4, 0.9, 200), rng.uniform(100, 500, 200),
                         rng.normal(0, 0.05, (200, 2))])  # fmt: skip
    beta = np.array([0.01, -0.2, 1e-4, 0.5, -1.0])
    y = beta[0] + x @ beta[1:] + rng.normal(0, 1e-3, 200)
    lin = LinearModel.fit(x, y)
    design = np.column_stack([np.ones(200), x])
    coef = np.linalg.inv(design.T @ design) @ design.T @ y
    np.testing.assert_allclose(lin.coef, coef, rtol=1e-8, atol=1e-12)
    s2 = np.sum((y - design @ coef) ** 2) / (200 - 5)
    x0 = np.array([[0.95, 600.0, 0.1, -0.1]])  # outside the data: leverage grows
    a0 = np.concatenate([[1.0], x0[0]])
    mu, var = lin.predict(x0)
    assert mu[0] == pytest.approx(a0 @ coef)
    assert var[0] == pytest.approx(s2 * (1 + a0 @ np.linalg.inv(design.T @ design) @ a0))
    assert var[0] > s2
