"""The sparse belief (issue 23) against independent computations: the exact GP when Z = X, a
batch rebuild for the streaming update, finite differences for the bound's gradient, the
exact GP's J_acq at n = 2,000, and the switch below/above gp.sparse_above."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from file_reader import posterior_from_file, stat_a

from ftplan.belief.derivatives import posterior_gradient
from ftplan.belief.gp import GPBelief
from ftplan.belief.hyper import log_marginal_likelihood_and_grad
from ftplan.belief.kinds import at_size, belief_from_npz, fit_belief
from ftplan.belief.sparse import SparseGPBelief
from ftplan.belief.sparse_bound import collapsed_bound_and_grad
from ftplan.bench.plan import BENCH_MODELS, synthetic_belief
from ftplan.core.errors import ConfigError
from ftplan.maneuvers.profile import action_space
from ftplan.maneuvers.synthesis import synthesize
from ftplan.planners.acquisition import evaluation_grid, grid_weights, j_acq, wivr
from ftplan.settings import load_settings


@pytest.fixture(scope="module")
def setup():
    s = load_settings(profile="ftplan")
    cands = [synthesize(m, BENCH_MODELS, s) for m in action_space(s.action_space)]
    return s, cands, evaluation_grid(s, BENCH_MODELS)


def _sparse_like(ex: GPBelief, inducing: np.ndarray, n: int | None = None) -> SparseGPBelief:
    n = ex.n if n is None else n
    return SparseGPBelief(
        ex.x[:n], ex.y[:n], kernel=ex.kernel, mean=ex.mean, noise_variance=ex.noise_variance,
        scaling=ex.scaling, inducing=inducing,
    )  # fmt: skip


def test_inducing_at_the_data_is_the_exact_posterior(setup):
    s, cands, grid = setup
    # the plain Matern: under gp.broad K(Z, Z)'s jitter floor moves this by ~1e-4
    # (tests/test_broad.py holds that case to it)
    s = dataclasses.replace(s, gp=dataclasses.replace(s.gp, broad="none"))
    ex = synthetic_belief(300, s, cands)
    sp = _sparse_like(ex, ex.x)
    assert sp.jitter_used == 0.0
    xs = np.vstack([grid, *(c.states for c in cands[::12])])
    m_e, v_e = ex.predict(xs)
    m_s, v_s = sp.predict(xs)
    assert np.max(np.abs(m_s - m_e)) < 1e-8
    assert np.max(np.abs(v_s - v_e)) < 1e-8 * ex.kernel.signal_variance
    assert sp.log_marginal_likelihood() == pytest.approx(ex.log_marginal_likelihood(), abs=1e-6)
    # wIVR: the reductions and the grid variance
    traj = [c.states for c in cands[::4]]
    d_e, g_e = wivr(ex, traj, grid)
    d_s, g_s = wivr(sp, traj, grid)
    assert np.max(np.abs(d_s - d_e)) < 1e-8 * d_e.max()
    assert np.max(np.abs(g_s - g_e)) < 1e-8 * ex.kernel.signal_variance
    # derivatives (the closed-form derivative GP)
    gm_e, gv_e = posterior_gradient(ex, grid[::7], ["alpha_rad", "de_rad", "q_rads"])
    gm_s, gv_s = posterior_gradient(sp, grid[::7], ["alpha_rad", "de_rad", "q_rads"])
    np.testing.assert_allclose(gm_s, gm_e, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(gv_s, gv_e, rtol=1e-6, atol=1e-9 * gv_e.max())


def test_streaming_update_equals_batch_rebuild(setup, tmp_path):
    s, cands, grid = setup
    ex = synthetic_belief(900, s, cands, seed=3)
    z = ex.x[::5]
    streamed = _sparse_like(ex, z, 400)
    for lo in range(400, 900, 100):  # five cards of 100 samples
        streamed.add_data(ex.x[lo : lo + 100], ex.y[lo : lo + 100])
    batch = _sparse_like(ex, z)
    m1, v1 = streamed.predict(grid)
    m2, v2 = batch.predict(grid)
    np.testing.assert_allclose(m1, m2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v1, v2, rtol=0, atol=1e-14)
    assert streamed.log_marginal_likelihood() == pytest.approx(batch.log_marginal_likelihood())
    # the file holds the statistics: reading it gives the same posterior, bit for bit
    streamed.to_npz(tmp_path / "gp.npz")
    back = belief_from_npz(tmp_path / "gp.npz")
    assert isinstance(back, SparseGPBelief)
    m3, v3 = back.predict(grid)
    assert np.array_equal(m1, m3) and np.array_equal(v1, v3)
    ex.to_npz(tmp_path / "exact.npz")  # an exact file still reads as the exact GP
    assert isinstance(belief_from_npz(tmp_path / "exact.npz"), GPBelief)
    # stat_a is kept as its upper triangle; a file of the older form (the full stat_a) reads
    # to the same posterior
    with np.load(tmp_path / "gp.npz") as d:
        data = {k: d[k] for k in d.files}
    m = data["inducing"].shape[0]
    assert "stat_a" not in data and data["stat_a_upper"].size == m * (m + 1) // 2
    full = stat_a(data, m)
    assert np.array_equal(full, full.T)
    old = {k: v for k, v in data.items() if k != "stat_a_upper"}
    np.savez(tmp_path / "old.npz", stat_a=full, **old)
    m4, v4 = belief_from_npz(tmp_path / "old.npz").predict(grid)
    assert np.array_equal(m1, m4) and np.array_equal(v1, v4)


@pytest.mark.parametrize("noise", [None, 1e-4])
def test_bound_gradient_matches_finite_differences(noise):
    rng = np.random.default_rng(0)
    n, d, m = 150, 8, 40
    z = rng.random((n, d))
    r = 0.03 * np.sin(3 * z[:, 0]) + rng.normal(0, 0.01, n)
    zu = rng.random((m, d))
    theta = np.r_[np.log(rng.uniform(0.3, 1.5, d)), np.log(1e-3)]
    if noise is None:
        theta = np.r_[theta, np.log(2e-4)]
    f, g = collapsed_bound_and_grad(theta, z, r, noise, 1e-8, inducing=zu)
    h = 1e-5
    fd = np.empty_like(theta)
    for i in range(theta.size):
        e = np.zeros_like(theta)
        e[i] = h
        up = collapsed_bound_and_grad(theta + e, z, r, noise, 1e-8, inducing=zu)[0]
        down = collapsed_bound_and_grad(theta - e, z, r, noise, 1e-8, inducing=zu)[0]
        fd[i] = (up - down) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-6)
    # Titsias (2009): the bound lies below the exact evidence, and equals it with Z = X
    exact = log_marginal_likelihood_and_grad(theta, z, r, noise)[0]
    assert f < exact
    assert collapsed_bound_and_grad(theta, z, r, noise, 0.0, inducing=z)[0] == pytest.approx(exact)


@pytest.mark.slow
def test_jacq_close_to_the_exact_gp_at_n_2000(setup):
    s, cands, grid = setup
    weights = grid_weights(s)
    traj = [c.states for c in cands]
    ex = synthetic_belief(2000, s, cands, seed=2000)
    sp = SparseGPBelief.from_exact(ex, s, grid)
    assert sp.m == s.gp.inducing_points
    j_e = j_acq(wivr(ex, traj, grid)[0], weights)
    j_s = j_acq(wivr(sp, traj, grid)[0], weights)
    assert np.max(np.abs(j_s - j_e)) <= 0.05 * j_e.max()
    assert int(np.argmax(j_s)) == int(np.argmax(j_e))


def test_switch_keeps_the_exact_gp_below_and_converts_above(setup):
    s, cands, grid = setup
    small = dataclasses.replace(s, gp=dataclasses.replace(s.gp, sparse_above=400))
    ex = synthetic_belief(300, s, cands, seed=5)
    assert at_size(ex, small, grid) is ex  # below the switch: the same object
    more = synthetic_belief(500, s, cands, seed=7)
    sp = at_size(more, small, grid)
    assert isinstance(sp, SparseGPBelief)
    assert np.array_equal(sp.kernel.length_scales, more.kernel.length_scales)
    assert np.array_equal(sp.inducing[: grid.shape[0]], grid)  # the grid anchors Z
    # below the switch fit_belief is the exact fit, bit for bit
    a = fit_belief(ex.x, ex.y, small, anchors=grid)
    b = GPBelief.fit(ex.x, ex.y, small)
    assert isinstance(a, GPBelief)
    assert np.array_equal(a.predict(grid)[1], b.predict(grid)[1])
    # a trend or q-bar noise keeps the exact GP at any n (the sparse belief has neither)
    trend = dataclasses.replace(small, gp=dataclasses.replace(small.gp, noise_model="qbar"))
    assert at_size(more, trend, grid) is more


def test_sparse_refit_warm_starts_by_the_bound(setup):
    s, cands, grid = setup
    gp = dataclasses.replace(s.gp, sparse_above=0, inducing_points=500)
    settings = dataclasses.replace(s, gp=gp)
    ex = synthetic_belief(1200, s, cands, seed=8)
    sp = SparseGPBelief.from_exact(ex, settings, grid)
    re = sp.refit(settings)
    assert isinstance(re, SparseGPBelief) and re.n == sp.n and re.m == 500
    assert np.isfinite(re.fit_report["log_posterior"])
    assert re.fit_report["iterations"] <= 3 * (gp.refit_max_iterations + 2)
    _, var = re.predict(grid)
    assert np.all(np.isfinite(var)) and np.all(var >= 0)


@pytest.mark.parametrize(
    ("gp", "match"),
    [
        ({"kind": "approx"}, r"gp.kind: one of exact, sparse"),
        ({"kind": "sparse", "optimizer": "nelder-mead", "length_scale_prior": "none",
          "length_scale_prior_overrides": {}, "noise_prior": False},
         r"gp.kind: sparse fits by the collapsed bound"),
    ],
)  # fmt: skip
def test_kind_is_validated(gp, match):
    with pytest.raises(ConfigError, match=match):
        load_settings(overrides={"gp": gp})


def _u_from_sparse_file(path, grid_file) -> float:
    """U from model/gp.npz of kind sparse and grid.npz alone (the independent reader)."""
    g = np.load(grid_file)
    _, var, kind = posterior_from_file(path, g["grid"])
    assert kind == "sparse"
    return float(g["weights"] @ np.maximum(var, 0.0))


@pytest.mark.slow
def test_a_sortie_crosses_the_switch_and_streams(tmp_path, ftplan_settings):
    from ftplan import cycle as wf
    from ftplan.sortie.folder import Sortie
    from ftplan.sources import make_standin

    gp = dataclasses.replace(ftplan_settings.gp, sparse_above=240, inducing_points=420)
    settings = dataclasses.replace(ftplan_settings, gp=gp, planner_maneuvers=3)
    sortie = Sortie.create(tmp_path / "s", "greedy", settings, seed=4, source="sim")
    standin = make_standin(sortie, seed=4)

    def fly() -> None:
        card = wf.next_card(sortie)
        standin.transition(card.maneuver)
        rec = wf.begin_recording(sortie, source="sim")
        standin.fly(card.maneuver, send=rec.write)
        rec.close("complete")

    for _ in range(3):
        fly()
        wf.update(sortie)
    fit = wf.fit_baseline(sortie)
    assert fit.n_train <= 240  # the baseline stays exact
    assert isinstance(sortie.model.load().belief, GPBelief)
    kinds = []
    for _ in range(3):
        wf.plan(sortie)
        fly()
        d = wf.update(sortie)
        belief = sortie.model.load().belief
        kinds.append(type(belief).__name__)
        grid_file = sortie.model.dir / "grid.npz"
        # 1e-5: with gp.broad's large smooth part K(Z, Z) is ~50x worse conditioned, and the
        # reader's LU solves and ftplan's triangular ones then agree to ~1e-6 on U
        u_file = _u_from_sparse_file(sortie.model.dir / "gp.npz", grid_file)
        assert u_file == pytest.approx(d.U, rel=1e-5)
        assert d.calibration is not None and 0 <= d.calibration.coverage_2sigma <= 1
    assert kinds == ["SparseGPBelief"] * 3
    assert belief.n == d.n_train and belief.m == 420


def test_the_mach_warp_survives_the_sparse_file(setup, tmp_path):
    """gp.mach_warp (issue 22) is part of the scaling: a sparse belief read back keeps it and
    predicts the same, bit for bit (without it Mach would be scaled linearly on reload)."""
    from ftplan.belief.scaling import InputScaling
    from ftplan.belief.warp import MachWarp

    s, cands, grid = setup
    ex = synthetic_belief(400, s, cands, seed=5)
    warped = InputScaling(ex.scaling.lower, ex.scaling.upper, MachWarp(0.4))
    sp = SparseGPBelief(
        ex.x, ex.y, kernel=ex.kernel, mean=ex.mean, noise_variance=ex.noise_variance,
        scaling=warped, inducing=ex.x[::4],
    )  # fmt: skip
    sp.to_npz(tmp_path / "gp.npz")
    back = belief_from_npz(tmp_path / "gp.npz")
    assert back.scaling.mach_warp is not None and back.scaling.mach_warp.floor == 0.4
    m1, v1 = sp.predict(grid)
    m2, v2 = back.predict(grid)
    assert np.array_equal(m1, m2) and np.array_equal(v1, v2)


def test_a_programs_sparse_fit_warm_starts_from_the_prior_sortie(setup):
    """fit_belief past the switch with `start` (a program's previous sortie): the bound is
    optimised from start's hyperparameters as a refit is (no restarts, the refit cap), with
    start's scaling and mean; cold, it is the restarted fit."""
    from ftplan.belief.kinds import fit_belief

    s, cands, grid = setup
    gp = dataclasses.replace(s.gp, sparse_above=1000, inducing_points=500, max_fit_points=600)
    settings = dataclasses.replace(s, gp=gp)
    ex = synthetic_belief(1500, s, cands, seed=9)
    prior = GPBelief.fit(ex.x[:800], ex.y[:800], settings)
    warm = fit_belief(ex.x, ex.y, settings, anchors=grid, start=prior)
    cold = fit_belief(ex.x, ex.y, settings, anchors=grid)
    assert isinstance(warm, SparseGPBelief) and isinstance(cold, SparseGPBelief)
    assert warm.scaling is prior.scaling and warm.mean is prior.mean
    assert warm.fit_report["iterations"] <= 3 * (gp.refit_max_iterations + 2)  # as a refit
    assert warm.fit_report["iterations"] < cold.fit_report["iterations"]


def test_the_sparse_wivr_in_two_halves_is_the_wivr_in_one(setup, monkeypatch):
    """The plan's large step runs U's rows in two threads (core/threads.py); each row is its
    own computation, so the split moves nothing, and an error in either half reaches the
    caller."""
    import ftplan.planners.sparse_wivr as sw
    from ftplan.core.threads import in_two_halves

    s, cands, grid = setup
    ex = synthetic_belief(600, s, cands)
    sp = _sparse_like(ex, ex.x[::4])
    traj = [c.states for c in cands]
    halves = wivr(sp, traj, grid)
    monkeypatch.setattr(sw, "in_two_halves", lambda work, n: work(0, n))
    one = wivr(sp, traj, grid)
    np.testing.assert_allclose(halves[0], one[0], rtol=1e-13, atol=1e-13 * one[0].max())
    np.testing.assert_array_equal(halves[1], one[1])

    def fails_low(lo: int, hi: int) -> None:
        if lo == 0:
            raise ValueError("the first half failed")

    with pytest.raises(ValueError, match="first half"):
        in_two_halves(fails_low, 4096)
