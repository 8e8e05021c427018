"""Planners: MCTS lookahead on a hand-built case, MCTS == greedy at depth 1 without penalties,
determinism and progress, the fixed card, rationale."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from ftplan.core.errors import FtplanError
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.synthesis import synthesize, transition_fuel_lb
from ftplan.planners import PlanningState, SearchProblem, make_planner
from ftplan.planners import SearchSettings as Search
from ftplan.planners.fixed import CardExhaustedError
from ftplan.planners.mcts import PROGRESS_EVERY
from ftplan.presentation import why_line


def _with(settings, **blocks):
    """settings with fields of its sub-blocks replaced, e.g. mcts={"depth": 1}."""
    return dataclasses.replace(
        settings,
        **{k: dataclasses.replace(getattr(settings, k), **v) for k, v in blocks.items()},
    )


def _hand_built(settings) -> SearchProblem:
    """Four grid points. A reduces three of them by 0.8 (best one-step J_acq 0.6) but leaves
    little for a follow-up (best: A then C, 0.6 + 0.95 * 0.3 = 0.885); B and C are complementary
    (B then C: 0.525 + 0.95 * 0.475 = 0.976, C then B: 0.975). Same Mach, no fuel."""
    dvar = np.array([[0.8, 0.8, 0.8, 0.0], [1.0, 1.0, 0.0, 0.1], [0.0, 0.0, 1.0, 1.0]])
    return SearchProblem(
        dvar,
        var_root=np.ones(4),
        weights=np.full(4, 0.25),
        base_fuel=np.zeros(3),
        action_mach=np.full(3, 0.7),
        flow=np.ones(3),
        settings=Search.from_settings(settings),
    )


@dataclasses.dataclass
class _Fake:
    maneuver: Maneuver


FAKES = [_Fake(Maneuver(0.7, 0.5, -0.5, g, -0.5)) for g in (2.0, 3.0, 4.0)]


def _search_settings(settings, **mcts):
    return _with(settings, mcts=mcts, reward={"lambda_fuel": 0.0, "lambda_trans": 0.0})


def test_mcts_looks_ahead_where_greedy_is_myopic(settings) -> None:
    s = _search_settings(settings, simulations_per_action=300)
    problem = _hand_built(s)
    state = PlanningState(mach=0.7, fuel_remaining_lb=3000.0)
    assert make_planner("greedy", s).choose(problem, state, FAKES).index == 0
    out = make_planner("mcts", s).search(problem, state)
    assert out.choice in (1, 2)  # B or C: the pair that covers the envelope
    assert out.visits.sum() == 900
    # Running-mean Q never exceeds the best two-step return from that root action.
    best_two_step = np.array([0.885, 0.976, 0.975]) / problem.jacq_median
    assert np.all(out.values <= best_two_step + 1e-3)
    assert out.values[out.choice] > out.values[0]


def test_in_tree_variance_state_clamps_and_floors(settings) -> None:
    # the tree MCTS builds: after A the variances are 1 - 0.8 (hand-computed), after A again
    # they floor at 0, not -0.6; J_acq in the child caps each reduction at what is left
    s = _search_settings(settings, simulations_per_action=100, depth=3)
    problem = _hand_built(s)
    out = make_planner("mcts", s).search(problem, PlanningState(mach=0.7, fuel_remaining_lb=1.0))
    after_a = out.root.children[0]
    np.testing.assert_allclose(after_a.var, [0.2, 0.2, 0.2, 1.0])
    np.testing.assert_allclose(after_a.children[0].var, [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(problem.j_acq(after_a.var), [0.15, 0.125, 0.3])
    assert problem.jacq_median == pytest.approx(0.525)


def test_mcts_depth_one_without_penalties_equals_greedy(settings, candidates, world) -> None:
    s = _search_settings(settings, depth=1)
    belief, grid, w = world
    state = PlanningState(mach=0.8, fuel_remaining_lb=4000.0)
    m = make_planner("mcts", s, seed=4).plan(belief, grid, w, state, candidates)
    g = make_planner("greedy", s).plan(belief, grid, w, state, candidates)
    assert m.index == g.index
    assert m.rationale.simulations == 5 * 136 == 680


def test_mcts_is_seeded_deterministic_and_reports_progress(settings, candidates, world) -> None:
    belief, grid, w = world
    state = PlanningState(mach=0.7, fuel_remaining_lb=3500.0, step=2)
    calls: list[tuple[int, int]] = []
    a = make_planner("mcts", settings, seed=9).plan(
        belief, grid, w, state, candidates, progress=lambda d, t: calls.append((d, t))
    )
    b = make_planner("mcts", settings, seed=9).plan(belief, grid, w, state, candidates)
    assert a.index == b.index
    assert [r.n for r in a.rationale.candidates] == [r.n for r in b.rationale.candidates]
    # progress: starts at 0 of the budget, ends at the budget, counts up in steps no larger
    # than the planner's reporting interval (so a progress bar moves)
    done = [d for d, _ in calls]
    assert calls[0] == (0, 680) and calls[-1] == (680, 680) and all(t == 680 for _, t in calls)
    assert np.all(np.diff(done) > 0) and max(np.diff(done)) <= PROGRESS_EVERY
    rows = a.rationale.candidates
    assert sum(r.n for r in rows) == 680 and min(r.n for r in rows) >= 1
    best_q = max(r.q for r in rows)
    assert rows[a.index].q == best_q and a.rationale.best == rows[a.index].id
    assert a.rationale.runner_up != a.rationale.best
    # The root reward is normalised by the median root J_acq.
    assert np.median([r.acq_norm for r in rows]) == pytest.approx(1.0)


def test_reward_terms_use_fuel_and_transition(settings, models, candidates, world) -> None:
    belief, grid, w = world
    problem = SearchProblem.from_belief(belief, grid, w, candidates, Search.from_settings(settings))
    terms = problem.reward_terms(problem.var_root, 2000.0, 0.6)
    i = next(k for k, c in enumerate(candidates) if c.maneuver.mach == 0.9)
    f = candidates[i].base_fuel_lb + transition_fuel_lb(0.6, 0.9, models, settings)
    assert terms["fuel_lb"][i] == pytest.approx(f)
    assert terms["j_fuel"][i] == pytest.approx(f / 2000.0)
    assert terms["j_trans"][i] == pytest.approx(0.3 / 1.4)
    r = settings.reward
    expected = terms["acq_norm"][i] - r.lambda_fuel * f / 2000.0 - r.lambda_trans * 0.3 / 1.4
    assert terms["total"][i] == pytest.approx(expected)


def test_greedy_reward_objective_prefers_staying_when_moving_is_expensive(
    settings, candidates, world
) -> None:
    belief, grid, w = world
    s = _with(settings, greedy={"objective": "reward"}, reward={"lambda_trans": 1e3})
    r = make_planner("greedy", s).plan(belief, grid, w, PlanningState(0.9, 4000.0), candidates)
    assert r.maneuver.mach == 0.9 and r.rationale.objective == "reward"


def test_fixed_card_in_order_even_when_pruned(settings, models, candidates, world) -> None:
    belief, grid, w = world
    planner = make_planner("fixed", settings)
    problem = SearchProblem.from_belief(belief, grid, w, candidates, Search.from_settings(settings))
    chosen = [
        planner.choose(problem, PlanningState(0.7, 4000.0, k), candidates).maneuver
        for k in range(7)
    ]
    assert chosen == list(settings.fixed_card)
    last = planner.choose(problem, PlanningState(0.7, 4000.0, 6), candidates)
    assert last.index is None and len(last.rationale.candidates) == 136  # a7 is pruned
    first = planner.choose(problem, PlanningState(0.7, 4000.0, 0), candidates)
    assert candidates[first.index].maneuver == settings.fixed_card[0]
    extra = [*candidates, synthesize(settings.fixed_card[6], models, settings)]
    r = planner.plan(belief, grid, w, PlanningState(0.7, 4000.0, 6), extra)
    assert r.index == 136 and r.rationale.candidates[136].j_acq > 0
    with pytest.raises(CardExhaustedError, match="7 maneuvers"):
        planner.choose(problem, PlanningState(0.7, 4000.0, 7), candidates)


def test_make_planner_rejects_unknown_policy(settings) -> None:
    with pytest.raises(FtplanError, match="unknown policy 'random'"):
        make_planner("random", settings)


def test_rationale_names_best_and_runner_up_and_summarises(settings) -> None:
    s = _search_settings(settings, simulations_per_action=5)
    r = make_planner("greedy", s).choose(_hand_built(s), PlanningState(0.7, 1000.0), FAKES)
    assert r.rationale.best == FAKES[0].maneuver.id and r.rationale.policy == "greedy"
    # greedy ranks by J_acq: A 0.6, B 0.525, C 0.5 (hand-computed in _hand_built)
    assert r.rationale.runner_up == FAKES[1].maneuver.id
    assert r.rationale.jacq_rank() == {f.maneuver.id: i for i, f in enumerate(FAKES, start=1)}
    assert why_line(r.rationale) == (
        f"greedy: J_acq 0.6 (rank 1/3), 0 lb; runner-up {FAKES[1].maneuver.id}: "
        "J_acq 0.525 (rank 2/3), 0 lb"
    )


def test_mcts_fuel_penalty_and_fuel_state(settings) -> None:
    # Equal information everywhere; only fuel differs. A heavy fuel weight on a nearly empty
    # tank makes MCTS take the cheapest action, and the tree's remaining fuel shrinks with depth.
    s = _with(settings, reward={"lambda_fuel": 10.0, "lambda_trans": 0.0})
    problem = SearchProblem(
        np.full((3, 2), 0.1),
        var_root=np.ones(2),
        weights=np.full(2, 0.5),
        base_fuel=np.array([30.0, 10.0, 20.0]),
        action_mach=np.full(3, 0.7),
        flow=np.ones(3),
        settings=Search.from_settings(s),
    )
    out = make_planner("mcts", s).search(problem, PlanningState(0.7, 50.0))
    assert out.choice == 1
    child = out.root.children[1]
    assert child.fuel_lb == pytest.approx(40.0) and child.mach == 0.7
    np.testing.assert_allclose(child.var, [0.9, 0.9])  # max(var - dvar, 0)
    np.testing.assert_allclose(child.reward, 0.1 / 0.1 - 10.0 * np.array([30, 10, 20]) / 40.0)
    # Running-mean Q never beats the best sequence, 1 then 1, with the child's smaller tank.
    assert out.values[1] <= (1.0 - 10.0 * 10.0 / 50.0) + 0.95 * (1.0 - 10.0 * 10.0 / 40.0) + 1e-9


def test_bench_plan_reports_json_lines(capsys) -> None:
    from ftplan.bench import plan as bench_plan

    assert bench_plan.main(["--json", "--sizes", "80", "--repeat", "1", "--ref-max", "3"]) == 0
    row = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert row["n"] == 80 and row["ref_timed"] == 3 and row["ref_scaled"] is True
    assert row["ftplan_s"] > 0 and row["reference_s"] > 0 and row["ratio"] > 0
    assert row["max_abs_diff"] < 1e-8  # the reference agrees with the batched wIVR


def test_fixed_card_cycles_in_a_fuel_budgeted_sortie(settings, candidates, world) -> None:
    belief, grid, w = world
    s = dataclasses.replace(
        settings, fuel_budget=dataclasses.replace(settings.fuel_budget, budget_lb=1500.0)
    )
    problem = SearchProblem.from_belief(belief, grid, w, candidates, Search.from_settings(s))
    r = make_planner("fixed", s).choose(problem, PlanningState(0.7, 4000.0, 8), candidates)
    assert r.maneuver == settings.fixed_card[1] and r.rationale.state.step == 1
