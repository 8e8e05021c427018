"""Spec-directed planning (cycle/spec_targets.py, planners/targets.py) against independent
computations.

Oracles: the derivative targets' variance against the closed-form derivative posterior
(belief/derivatives.py, R&W sec. 9.4) and their variance reduction against conditioning the GP
on the candidate's states (GPBelief.add_data) and taking the closed form again; the identity
functional with level 0 against the grid's own wIVR; the weights against the spec's 2 sigma
recomputed here from posterior_gradient; and a sortie without a spec planning as before.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ftplan.belief.derivatives import posterior_gradient
from ftplan.belief.gp import GPBelief
from ftplan.cycle.spec_targets import derivative_functionals, spec_targets
from ftplan.evaluation.spec import CmLevel, DerivativeBands, Spec
from ftplan.evaluation.stability import DIMS, qhat_factor, trim_line
from ftplan.maneuvers.synthesis import synthesize
from ftplan.planners.acquisition import evaluation_grid, grid_weights, wivr
from ftplan.planners.base import SearchProblem, SearchSettings
from ftplan.planners.targets import Targets

# central differences of a Matern-5/2 posterior: O(h) from its r^3 term, ~1e-4 at the step used
FD_REL = 5e-3


@pytest.fixture(scope="module")
def program_world(ftplan_settings, models):
    """An exact GP on cards at M0.5-0.7 only (so M1.0 stays open), ftplan settings without the
    Mach warp (the closed-form derivative posterior has no Mach slope there, and none is used)."""
    settings = dataclasses.replace(
        ftplan_settings, gp=dataclasses.replace(ftplan_settings.gp, mach_warp="none")
    )
    rng = np.random.default_rng(5)
    cards = [m for m in settings.fixed_card + settings.baseline if m.mach < 0.75]
    x = np.vstack([synthesize(m, models, settings).states[::3] for m in cards])
    y = -0.4 * x[:, 6] - 0.6 * x[:, 7] + 0.002 * rng.normal(size=len(x))
    belief = GPBelief.from_settings(x, y, settings, np.full(8, 0.4), 4e-6)
    grid = evaluation_grid(settings, models)
    cands = [synthesize(m, models, settings) for m in settings.fixed_card]
    return settings, belief, grid, cands


def _closed_form(belief, settings, models) -> np.ndarray:
    """Variance of (Cm_alpha, Cm_de, Cm_qhat) per trim Mach, flattened Mach-major."""
    tl = trim_line(settings, models)
    _, var = posterior_gradient(belief, tl, DIMS)
    qf = qhat_factor(tl, settings.aircraft.mean_chord_ft)
    return np.column_stack([var[:, 0], var[:, 1], var[:, 2] * qf**2]).ravel()


def _spec(alpha: float, de: float, qhat: float, level: float = 10.0) -> Spec:
    return Spec(CmLevel(level, "p90"), DerivativeBands(alpha, de, qhat))


def test_derivative_targets_match_the_closed_form_and_conditioning(program_world, models):
    settings, belief, _, cands = program_world
    pts, comb, labels, _ = derivative_functionals(belief, models, settings, _spec(1, 1, 1))
    assert len(labels) == 3 * 6
    dvar, var = wivr(belief, [c.states for c in cands[:3]], pts, comb)
    before = _closed_form(belief, settings, models)
    np.testing.assert_allclose(var, before, rtol=FD_REL)
    for a, c in enumerate(cands[:3]):  # condition on the card (its y does not enter a variance)
        grown = belief.copy().add_data(c.states, np.zeros(len(c.states)))  # add_data: in place
        after = _closed_form(grown, settings, models)
        np.testing.assert_allclose(dvar[a], before - after, rtol=FD_REL, atol=1e-3 * before.max())


def test_identity_targets_at_level_zero_are_the_grids_wivr(program_world):
    settings, belief, grid, cands = program_world
    w = grid_weights(settings)
    trajectories = [c.states for c in cands]
    dvar, var = wivr(belief, trajectories, grid)
    dvar_t, var_t = wivr(belief, trajectories, grid, np.eye(grid.shape[0]))
    np.testing.assert_allclose(dvar_t, dvar, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(var_t, var, rtol=1e-9, atol=1e-14)
    search = SearchSettings.from_settings(settings)
    plain = SearchProblem.from_belief(belief, grid, w, cands, search)
    t = Targets(grid, np.eye(grid.shape[0]), np.zeros(grid.shape[0]), w,
                tuple("g" * grid.shape[0]), per_lb=False)  # fmt: skip
    via = SearchProblem.from_belief(belief, grid, w, cands, search, targets=t)
    np.testing.assert_allclose(via.jacq_root, plain.jacq_root, rtol=1e-9)


def test_weights_concentrate_on_the_open_mach(program_world, models):
    """Cm_qhat's band halfway between the worst Mach (M1.0, no card near it) and the next:
    only M1.0 is open, and its weight times excess is (2 sigma / band)^2 - 1."""
    settings, belief, grid, _ = program_world
    w = np.ones(grid.shape[0]) / grid.shape[0]
    qhat = 2.0 * np.sqrt(_closed_form(belief, settings, models)).reshape(6, 3)[:, 2]
    assert np.argmax(qhat) == 5 and qhat[5] > 1.05 * qhat[4], "the fixture leaves M1.0 open"
    band = (qhat[4] + qhat[5]) / 2.0
    t = spec_targets(_spec(None, None, band), belief, grid, w, models, settings)
    assert t is not None and len(t.labels) == 6  # the Cm level (10) is met: bands only
    excess = np.maximum(wivr(belief, [grid[:1]], t.points, t.combine)[1] - t.level_var, 0)
    share = t.weights * excess
    assert [lab for lab, x in zip(t.labels, share, strict=True) if x > 0] == ["cm_qhat M1.00"]
    np.testing.assert_allclose(share[5], (qhat[5] / band) ** 2 - 1.0, rtol=10 * FD_REL)
    # met everywhere: nothing to plan toward (the sortie has stopped: cycle/stop.py)
    assert spec_targets(_spec(None, None, qhat.max() * 1.05), belief, grid, w, models,
                        settings) is None  # fmt: skip


def test_cm_only_targets_weigh_the_open_machs_grid(program_world, models):
    settings, belief, grid, _ = program_world
    settings = dataclasses.replace(
        settings, program=dataclasses.replace(settings.program, derivatives=False)
    )
    w = np.ones(grid.shape[0]) / grid.shape[0]
    qhat = 2.0 * np.sqrt(_closed_form(belief, settings, models)).reshape(6, 3)[:, 2]
    band = (qhat[4] + qhat[5]) / 2.0
    t = spec_targets(_spec(None, None, band), belief, grid, w, models, settings)
    assert t is not None
    assert np.allclose(t.points[:, 0], 1.0)  # the open Mach's grid points only
    assert t.points.shape[0] == np.isclose(grid[:, 0], 1.0).sum()
    assert np.all(t.level_var == 0.0)  # the whole variance counts there
    tau_n = (10.0 / 2.0) ** 2 * grid.shape[0]
    np.testing.assert_allclose(t.weights * tau_n, (qhat[5] / band) ** 2 - 1.0, rtol=10 * FD_REL)


def test_a_sortie_without_a_spec_plans_on_the_grid(tmp_path):
    """With the setting on, a sortie of its own (no spec.yaml) gets no targets, so its planner
    runs the grid's wIVR on the unchanged path; the same sortie inside a program gets them."""
    import shutil

    from ftplan.cycle.spec_targets import sortie_targets
    from ftplan.evaluation.spec import DEFAULT_SPEC, SPEC_FILE
    from ftplan.settings import ProgramPlanning
    from ftplan.sortie.folder import Sortie

    example = Path(__file__).resolve().parent.parent / "sorties" / "example"
    shutil.copytree(example, tmp_path / "s")
    sortie = Sortie.load(tmp_path / "s")
    sortie.settings = dataclasses.replace(sortie.settings, program=ProgramPlanning(True))
    state = sortie.model.load()
    assert sortie_targets(sortie, state) is None
    shutil.copy(DEFAULT_SPEC, sortie.path / SPEC_FILE)
    t = sortie_targets(sortie, state)
    assert t is not None and t.per_lb
    sortie.settings = dataclasses.replace(sortie.settings, program=ProgramPlanning(False))
    assert sortie_targets(sortie, state) is None  # the setting off: the grid's wIVR


def test_per_lb_greedy_flies_the_best_rate_and_the_sum_is_dinkelbachs(ftplan_settings):
    """Fuel priced at the root's best rate mu: at depth 1 the best-ratio card scores 0 and every
    other one below, so greedy takes argmax J / f (computed here by hand)."""
    from ftplan.planners.greedy import GreedyPlanner
    from ftplan.planners.rationale import PlanningState

    rng = np.random.default_rng(2)
    a, n = 12, 30
    dvar = rng.random((a, n)) * 1e-4
    var = np.full(n, 2e-4)
    fuel = 10.0 + 200.0 * rng.random(a)
    r = dataclasses.replace(ftplan_settings.reward, lambda_trans=0.0)
    search = SearchSettings(r, 15000.0)
    w = np.full(n, 1.0 / n)
    p = SearchProblem(dvar, var, w, fuel, np.full(a, 0.8), np.ones(a), search, per_lb=True)
    jacq = np.minimum(dvar, var) @ w
    ratio = jacq / fuel
    assert np.isclose(p.fuel_price, ratio.max() * np.median(fuel) / jacq.max())
    total = p.reward_terms(var, 4000.0, 0.8)["total"]
    assert np.isclose(total.max(), 0.0, atol=1e-12) and np.argmax(total) == np.argmax(ratio)
    planner = GreedyPlanner(search, ftplan_settings.greedy)
    assert np.argmax(planner.score(p, PlanningState(0.8, 4000.0, 0))) == np.argmax(ratio)
    # a state with no excess left has met the spec: nothing more is flown, every reward is 0
    np.testing.assert_array_equal(p.reward_terms(np.zeros(n), 4000.0, 0.8)["total"], 0.0)
