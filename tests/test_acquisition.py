"""Evaluation grid, weights and wIVR against brute-force re-conditioning."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla

from ftplan.belief.gp import GPBelief
from ftplan.core.atmosphere import DEG, density_slugft3, dynamic_pressure_psf
from ftplan.core.errors import ConfigError, NumericalError
from ftplan.planners.acquisition import (
    evaluation_grid,
    grid_weights,
    j_acq,
    uncertainty,
    variance_reductions,
    wivr,
)

LENGTH_SCALES = np.array([0.3, 0.5, 0.4, 1.0, 0.3, 1.0, 0.25, 0.5])


@pytest.fixture(scope="module")
def belief(settings, candidates):
    """A belief of ~300 noisy states from a few porpoises; signal variance 1 so 1e-8 bites."""
    rng = np.random.default_rng(11)
    x = np.vstack([candidates[i].states for i in (3, 40, 77, 120)])
    x = x + rng.normal(0, 1, x.shape) * [0.003, 1e-6, 1.0, 0.003, 0.003, 0.003, 0.003, 0.002]
    y = rng.normal(0, 0.05, x.shape[0])
    return GPBelief.from_settings(x, y, settings, LENGTH_SCALES, 1.0)


def _brute_force(belief: GPBelief, z: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Condition a fresh GP on X plus the candidate's states; compare posterior variances."""
    before = belief.predict(grid)[1]
    after = GPBelief(
        np.vstack([belief.x, z]),
        np.concatenate([belief.y, np.zeros(z.shape[0])]),  # variances do not depend on y
        kernel=belief.kernel,
        mean=belief.mean,
        noise_variance=belief.noise_variance,
        scaling=belief.scaling,
        jitter=(0.0,),
    ).predict(grid)[1]
    return before - after


def test_grid_is_6x13x5_with_atmosphere_and_trim(settings, models) -> None:
    g = evaluation_grid(settings, models)
    assert g.shape == (390, 8)
    cube = g.reshape(6, 13, 5, 8)
    np.testing.assert_allclose(cube[:, 0, 0, 0], [0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
    np.testing.assert_allclose(cube[0, :, 0, 6], np.arange(-12, 13, 2) * DEG)
    np.testing.assert_allclose(cube[0, 0, :, 4], np.arange(-10, 11, 5) * DEG)
    assert np.all(g[:, 3] == 0) and np.all(g[:, 5] == 0)
    np.testing.assert_allclose(g[:, 1], density_slugft3(15000.0))
    qbar = dynamic_pressure_psf(g[:, 0], 15000.0)
    np.testing.assert_allclose(g[:, 2], qbar)
    np.testing.assert_allclose(g[:, 7], -0.02 - 10.0 / qbar)


def test_weights_uniform_or_validated_list(settings) -> None:
    w = grid_weights(settings)
    assert w.shape == (390,) and w.sum() == pytest.approx(1.0) and np.ptp(w) == 0
    custom = tuple(float(i % 3 + 1) for i in range(390))
    eg = dataclasses.replace(settings.evaluation_grid, weights=custom)
    w2 = grid_weights(dataclasses.replace(settings, evaluation_grid=eg))
    assert w2.sum() == pytest.approx(1.0) and w2[2] == pytest.approx(3 * w2[0])
    for bad, msg in [((1.0,) * 389, "need 390"), ((-1.0,) + (1.0,) * 389, "non-negative")]:
        eg = dataclasses.replace(settings.evaluation_grid, weights=bad)
        with pytest.raises(ConfigError, match=msg):
            grid_weights(dataclasses.replace(settings, evaluation_grid=eg))


def test_reachable_weights_by_hand(settings, models, candidates) -> None:
    grid = evaluation_grid(settings, models)
    eg = dataclasses.replace(settings.evaluation_grid, weights="reachable")
    s = dataclasses.replace(settings, evaluation_grid=eg)
    # one trajectory at M0.5 with alpha -2.4, -0.9 and 0.9 deg, Q 0 and 3 deg/s: within half a
    # step (1 deg, 2.5 deg/s) of (alpha -2, Q 0), (0, 0) ... and (0, 5) for (0.9 deg, 3 deg/s)
    traj = np.zeros((3, 8))
    traj[:, 0] = 0.5
    traj[:, 6] = np.array([-2.4, -0.9, 0.9]) * DEG
    traj[:, 4] = np.array([0.0, 0.0, 3.0]) * DEG
    w = grid_weights(s, grid, [traj])
    hit = {(round(a / DEG), round(q / DEG)) for a, q in grid[w > 0][:, [6, 4]]}
    assert hit == {(-2, 0), (0, 0), (0, 5)} and np.all(grid[w > 0][:, 0] == 0.5)
    assert w.sum() == pytest.approx(1.0) and np.allclose(w[w > 0], 1 / 3)
    # the paper's action space: the porpoises reach a minority of the grid (issue 9: ~21%)
    full = grid_weights(s, grid, [c.states for c in candidates])
    assert 0.1 < np.mean(full > 0) < 0.4
    with pytest.raises(ConfigError, match="reachable needs the candidates"):
        grid_weights(s)


def test_variance_reductions_equal_brute_force(settings, models, candidates, belief) -> None:
    grid = evaluation_grid(settings, models)
    picks = [0, 3, 57, 100, 135]  # 3 overlaps the training porpoise it came from
    dvar = variance_reductions(belief, [c.states for c in candidates], grid)
    assert dvar.shape == (136, 390)
    for a in picks:
        np.testing.assert_allclose(
            dvar[a], _brute_force(belief, candidates[a].states, grid), rtol=0, atol=1e-8
        )
    assert dvar[picks].max() > 1e-3  # the comparison is not between zeros


def test_per_candidate_path_equals_brute_force(settings, models, belief) -> None:
    # Distinct random states in every candidate: takes the per-candidate (not shared-Gram) path.
    rng = np.random.default_rng(5)
    lo, hi = belief.scaling.lower, belief.scaling.upper
    trajs = [lo + (hi - lo) * rng.random((6, 8)) for _ in range(25)]
    trajs[0] = np.vstack([trajs[0], trajs[0][:2]])  # repeated states merge exactly
    grid = evaluation_grid(settings, models)
    dvar = variance_reductions(belief, trajs, grid)
    for a in (0, 1, 24):
        np.testing.assert_allclose(dvar[a], _brute_force(belief, trajs[a], grid), rtol=0, atol=1e-8)


def test_j_acq_is_the_drop_in_weighted_uncertainty(settings, models, candidates, belief) -> None:
    grid = evaluation_grid(settings, models)
    w = grid_weights(settings)
    dvar, var = wivr(belief, [c.states for c in candidates[:20]], grid)
    assert np.all(dvar >= 0) and np.all(dvar <= var)
    assert uncertainty(belief, grid, w) == pytest.approx(float(w @ var))
    a = int(np.argmax(j_acq(dvar, w)))
    z = candidates[a].states
    after = GPBelief(
        np.vstack([belief.x, z]),
        np.concatenate([belief.y, np.zeros(len(z))]),
        kernel=belief.kernel,
        mean=belief.mean,
        noise_variance=belief.noise_variance,
        scaling=belief.scaling,
    )
    drop = uncertainty(belief, grid, w) - uncertainty(after, grid, w)
    assert j_acq(dvar, w)[a] == pytest.approx(drop, rel=1e-9)


def test_non_finite_candidate_states_are_named(settings, models, belief) -> None:
    grid = evaluation_grid(settings, models)
    good = belief.x[:5]
    bad = belief.x[:5].copy()
    bad[2, 6] = np.nan
    with pytest.raises(NumericalError, match="candidate 1 has non-finite states"):
        variance_reductions(belief, [good, bad, good], grid)


def test_lower_solve_is_lapacks_triangular_solve_in_place() -> None:
    # oracle: scipy's LAPACK trtrs; the BLAS right-side trsm works in b's own memory
    from ftplan.belief.cholesky import lower_solve

    rng = np.random.default_rng(4)
    a = rng.random((300, 300))
    chol = np.linalg.cholesky(a @ a.T + 300 * np.eye(300))
    b = rng.standard_normal((300, 1100))
    ref = sla.solve_triangular(chol, b, lower=True)
    out = lower_solve(chol, b)
    assert out.shape == b.shape and np.shares_memory(out, b)
    np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-14)


def test_latent_variance_is_predicts_variance(settings) -> None:
    # oracle: R&W eq. 2.26 written out with a dense inverse, and predict's own variance
    from ftplan.belief.gp import GPBelief

    rng = np.random.default_rng(7)
    x = rng.random((120, 8))
    y = np.sin(3 * x[:, 6]) + rng.normal(0, 0.01, 120)
    b = GPBelief.from_settings(x, y, settings, np.full(8, 0.4), 0.5)
    xs = rng.random((300, 8))
    var = b.latent_variance(xs)
    zt, zs = b.train_scaled, b.scaled(xs)
    k = b.kernel(zt) + b.observation_variance * np.eye(120)
    ks = b.kernel(zt, zs)
    dense = b.kernel.diag(xs) - np.einsum("ij,ij->j", ks, np.linalg.solve(k, ks))
    np.testing.assert_allclose(var, np.maximum(dense, 0), rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(var, b.predict(xs)[1], rtol=1e-12, atol=1e-15)
