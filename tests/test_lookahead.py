"""Exact lookahead against a brute-force recursion, MCTS converging to it, progressive
widening, the simulation budget and fuel-budget feasibility."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ftplan.belief.gp import GPBelief
from ftplan.maneuvers.synthesis import synthesize
from ftplan.planners import PlanningState, SearchProblem, SearchSettings, make_planner
from ftplan.planners.acquisition import evaluation_grid, grid_weights
from ftplan.planners.base import NoFeasibleActionError


def _with(settings, **blocks):
    return dataclasses.replace(
        settings,
        **{k: dataclasses.replace(getattr(settings, k), **v) for k, v in blocks.items()},
    )


@pytest.fixture(scope="module")
def problem(settings, models, candidates) -> SearchProblem:
    """Nine real candidates (several Mach numbers, fuel and transition terms on) on a belief
    conditioned on the three baseline maneuvers; a heavier fuel weight so fuel matters."""
    rng = np.random.default_rng(5)
    x = np.vstack([synthesize(m, models, settings).states for m in settings.baseline])
    x = x + rng.normal(0, 1, x.shape) * [0.003, 1e-6, 1.0, 0.003, 0.003, 0.003, 0.003, 0.002]
    belief = GPBelief.from_settings(x, rng.normal(0, 0.02, len(x)), settings, np.full(8, 0.3), 1e-3)
    pick = [0, 9, 23, 41, 58, 77, 96, 115, 135]
    s = _with(settings, reward={"lambda_fuel": 0.5, "fuel_scale": "median"})
    return SearchProblem.from_belief(
        belief,
        evaluation_grid(settings, models),
        grid_weights(settings),
        [candidates[i] for i in pick],
        SearchSettings.from_settings(s),
    )


def brute_force(problem, var, fuel, mach, budget, depth, gamma, leaf=0.0):
    """max over every action sequence of sum_t gamma^t R_t + gamma^d leaf, one node at a time."""
    if depth == 0:
        return leaf
    t = problem.reward_terms(var, fuel, mach, budget)
    best = -np.inf
    for a in range(problem.n_actions):
        if not np.isfinite(t["total"][a]):
            continue
        cost = t["fuel_lb"][a]
        rest = brute_force(
            problem,
            np.maximum(var - problem.dvar[a], 0.0),
            fuel - cost,
            problem.action_mach[a],
            None if budget is None else budget - cost,
            depth - 1,
            gamma,
            leaf,
        )
        best = max(best, t["total"][a] + gamma * rest)
    return 0.0 if best == -np.inf else best  # nothing affordable: the sequence ends


def root_values(problem, state, depth, gamma, leaf=0.0):
    t = problem.reward_terms(problem.var_root, state.fuel_remaining_lb, state.mach, state.budget_lb)
    out = np.full(problem.n_actions, -np.inf)
    for a in np.flatnonzero(np.isfinite(t["total"])):
        cost = t["fuel_lb"][a]
        budget = None if state.budget_lb is None else state.budget_lb - cost
        rest = brute_force(
            problem,
            np.maximum(problem.var_root - problem.dvar[a], 0.0),
            state.fuel_remaining_lb - cost,
            problem.action_mach[a],
            budget,
            depth - 1,
            gamma,
            leaf,
        )
        out[a] = t["total"][a] + gamma * rest
    return out


@pytest.mark.parametrize("depth", [1, 2, 3])
def test_lookahead_equals_brute_force(settings, problem, depth) -> None:
    s = _with(settings, lookahead={"depth": depth, "beam": 100}, mcts={"leaf_value": 0.1})
    s = dataclasses.replace(s, reward=problem.reward_settings)
    state = PlanningState(mach=0.7, fuel_remaining_lb=3000.0)
    out = make_planner("lookahead", s).evaluate(problem, state)
    expected = root_values(problem, state, depth, s.mcts.discount, leaf=0.1)
    np.testing.assert_allclose(out.values, expected, rtol=1e-10)
    assert out.choice == int(np.argmax(expected))


def test_lookahead_hand_built_pair_beats_greedy_choice(settings) -> None:
    # tests/test_planners.py's hand-built case: A alone is best, B then C is the best pair.
    s = _with(settings, reward={"lambda_fuel": 0.0, "lambda_trans": 0.0})
    dvar = np.array([[0.8, 0.8, 0.8, 0.0], [1.0, 1.0, 0.0, 0.1], [0.0, 0.0, 1.0, 1.0]])
    ones = np.ones(3)
    search = SearchSettings.from_settings(s)
    p = SearchProblem(dvar, np.ones(4), np.full(4, 0.25), 0 * ones, 0.7 * ones, ones, search)
    out = make_planner("lookahead", s).evaluate(p, PlanningState(0.7, 3000.0))
    np.testing.assert_allclose(out.values, np.array([0.885, 0.97625, 0.975]) / 0.525)
    assert out.choice == 1 and list(out.continuation[1]) == [2]


def test_narrow_beam_is_a_lower_bound_and_exact_at_depth_two(settings, problem) -> None:
    s = dataclasses.replace(settings, reward=problem.reward_settings)
    state = PlanningState(mach=0.9, fuel_remaining_lb=2500.0)
    exact3 = make_planner("lookahead", _with(s, lookahead={"depth": 3, "beam": 100}))
    narrow3 = make_planner("lookahead", _with(s, lookahead={"depth": 3, "beam": 1}))
    v_exact = exact3.evaluate(problem, state).values
    v_narrow = narrow3.evaluate(problem, state).values
    assert np.all(v_narrow <= v_exact + 1e-12) and np.any(v_narrow < v_exact - 1e-9)
    narrow2 = make_planner("lookahead", _with(s, lookahead={"depth": 2, "beam": 1}))
    np.testing.assert_allclose(
        narrow2.evaluate(problem, state).values, root_values(problem, state, 2, 0.95)
    )


def test_mcts_root_values_converge_to_the_exhaustive_ones(settings, problem) -> None:
    """Oracle: with a large budget the well-visited root actions' Q equal the exact depth-2
    values, the choice is the exact argmax, and no running mean exceeds its exact value (a
    mean of returns cannot beat the best sequence). Rarely visited actions stay biased low:
    that is UCB1, and why the paper's 680 simulations mis-rank (issue 9). The paper's reward
    (returns of order 1, the scale c = sqrt(2) is made for)."""
    s = _with(settings, mcts={"simulations": 40_000})
    problem = SearchProblem(
        problem.dvar,
        problem.var_root,
        problem.weights,
        problem.base_fuel,
        problem.action_mach,
        problem.flow,
        SearchSettings.from_settings(s),
    )
    state = PlanningState(mach=0.7, fuel_remaining_lb=3000.0)
    exact = root_values(problem, state, 2, s.mcts.discount)
    out = make_planner("mcts", s, seed=1).search(problem, state)
    assert out.simulations == 40_000 and out.visits.sum() == 40_000
    assert out.choice == int(np.argmax(exact))
    assert np.all(out.values <= exact + 1e-9)
    top = np.argsort(-out.visits)[:2]
    np.testing.assert_allclose(out.values[top], exact[top], rtol=0.01)


def test_progressive_widening_spends_simulations_on_the_best_branches(settings, problem) -> None:
    s = dataclasses.replace(settings, reward=problem.reward_settings)
    s = _with(s, mcts={"simulations": 400, "depth": 3, "widening_alpha": 0.3, "widening_c": 1.0})
    out = make_planner("mcts", s).search(problem, PlanningState(0.7, 3000.0))
    # Every node visited N times has tried at most ceil((N + 1)^0.3) actions (the count when
    # its last new action was opened), and those are its best by one-step reward.
    nodes, checked = [out.root], 0
    while nodes:
        node = nodes.pop()
        nodes.extend(node.children.values())
        tried = np.flatnonzero(node.n_a > 0)
        if node.visits == 0:
            continue
        assert tried.size <= np.ceil(node.visits**0.3)
        by_reward = np.argsort(-node.reward, kind="stable")
        assert set(tried) == set(by_reward[: tried.size])
        checked += 1
    assert checked > 10 and (out.root.n_a > 0).sum() < problem.n_actions


def test_simulation_budget_option(settings, problem) -> None:
    s = dataclasses.replace(settings, reward=problem.reward_settings)
    assert make_planner("mcts", s).budget(9) == 45  # paper: 5 |A|
    assert make_planner("mcts", _with(s, mcts={"simulations": 123})).budget(9) == 123


@pytest.mark.parametrize("policy", ["mcts", "lookahead", "greedy"])
def test_no_plan_takes_a_card_over_the_fuel_budget(settings, problem, policy) -> None:
    s = dataclasses.replace(settings, reward=problem.reward_settings)
    free = PlanningState(0.7, 3000.0)
    cost = problem.reward_terms(problem.var_root, 3000.0, 0.7)["fuel_lb"]
    best = make_planner(policy, s).choose(problem, free, [_Fake(i) for i in range(9)]).index
    budget = float(cost[best]) - 1e-6  # the free choice no longer fits
    r = make_planner(policy, s).choose(
        problem, dataclasses.replace(free, budget_lb=budget), [_Fake(i) for i in range(9)]
    )
    assert r.index != best and cost[r.index] <= budget
    assert r.rationale.candidates[best].reward is None  # unaffordable: no reward
    with pytest.raises(NoFeasibleActionError, match="remaining fuel budget"):
        make_planner(policy, s).choose(
            problem, dataclasses.replace(free, budget_lb=float(cost.min()) / 2), []
        )


@dataclasses.dataclass
class _Fake:
    i: int

    @property
    def maneuver(self):
        from ftplan.maneuvers.card import Maneuver

        return Maneuver(0.5 + 0.05 * self.i, 0.5, -0.5, 2.0, -0.5)
