"""The planner contract: one base class of tests that every planner inherits (gpytorch's way
with kernels). A new planner gets the whole contract by adding a four-line subclass below."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from ftplan.planners import POLICIES, PlanningState, Rationale, make_planner
from ftplan.planners.base import NoFeasibleActionError
from ftplan.presentation.why import why_line


class PlannerContract:
    """What every policy promises the cycle (cycle/plan.py) and the card's why (presentation)."""

    policy: str = ""
    chooses_from_candidates = True  # the fixed card flies Table I, whatever the candidates

    @pytest.fixture
    def planner_settings(self, settings):
        return dataclasses.replace(
            settings, mcts=dataclasses.replace(settings.mcts, simulations_per_action=2)
        )

    def _plan(self, planner_settings, world, candidates, seed=1, **kw):
        belief, grid, w = world
        state = kw.pop("state", PlanningState(mach=0.7, fuel_remaining_lb=3000.0, step=1))
        planner = make_planner(self.policy, planner_settings, seed=seed)
        return planner.plan(belief, grid, w, state, candidates, **kw), state

    def test_is_registered(self) -> None:
        assert self.policy in POLICIES

    def test_returns_a_candidate_with_a_complete_rationale(
        self, planner_settings, world, candidates
    ) -> None:
        r, state = self._plan(planner_settings, world, candidates)
        ids = [c.maneuver.id for c in candidates]
        assert r.index is not None and candidates[r.index].maneuver == r.maneuver
        why = r.rationale
        assert why.policy == self.policy and why.state == state and why.best == r.maneuver.id
        assert [c.id for c in why.candidates] == ids  # one row per candidate, in order
        assert why.runner_up in ids and why.runner_up != why.best
        assert all(np.isfinite(c.j_acq) and c.j_acq >= 0 and c.fuel_lb > 0 for c in why.candidates)
        assert why.wall_time_s is not None and why.wall_time_s >= why.acquisition_time_s > 0
        assert why_line(why).startswith(f"{self.policy}: J_acq ")

    def test_rationale_round_trips_through_json(self, planner_settings, world, candidates) -> None:
        why = self._plan(planner_settings, world, candidates)[0].rationale
        assert Rationale.from_dict(json.loads(json.dumps(why.to_dict()))) == why

    def test_same_seed_same_card(self, planner_settings, world, candidates) -> None:
        a = self._plan(planner_settings, world, candidates, seed=7)[0]
        b = self._plan(planner_settings, world, candidates, seed=7)[0]
        assert a.maneuver == b.maneuver and a.rationale.ranking == b.rationale.ranking

    def test_progress_ends_complete(self, planner_settings, world, candidates) -> None:
        seen: list[tuple[int, int]] = []
        self._plan(planner_settings, world, candidates, progress=lambda d, t: seen.append((d, t)))
        assert seen and seen[-1][0] == seen[-1][1] > 0
        assert all(d <= t for d, t in seen)

    def test_never_chooses_a_pruned_card(self, planner_settings, world, candidates) -> None:
        first = self._plan(planner_settings, world, candidates)[0]
        if not self.chooses_from_candidates:
            pytest.skip("the fixed card flies its card, warned (planners/fixed.py)")
        pruned = {first.index: "pruned for the test"}
        again = self._plan(planner_settings, world, candidates, pruned=pruned)[0]
        assert again.index != first.index and again.index not in pruned
        assert [p.id for p in again.rationale.pruned] == [first.maneuver.id]

    def test_no_card_fits_an_empty_budget(self, planner_settings, world, candidates) -> None:
        if not self.chooses_from_candidates:
            pytest.skip("the fixed card's budget end is the cycle's (cycle/plan.py)")
        empty = PlanningState(mach=0.7, fuel_remaining_lb=3000.0, step=1, budget_lb=0.0)
        with pytest.raises(NoFeasibleActionError):
            self._plan(planner_settings, world, candidates, state=empty)


class TestGreedy(PlannerContract):
    policy = "greedy"


class TestLookahead(PlannerContract):
    policy = "lookahead"


class TestMCTS(PlannerContract):
    policy = "mcts"

    def test_spends_its_simulation_budget(self, planner_settings, world, candidates) -> None:
        why = self._plan(planner_settings, world, candidates)[0].rationale
        assert why.simulations == 2 * len(candidates)  # simulations_per_action * |A|


class TestFixed(PlannerContract):
    policy = "fixed"
    chooses_from_candidates = False


def test_every_policy_has_a_contract_subclass() -> None:
    covered = {c.policy for c in PlannerContract.__subclasses__()}
    assert covered == set(POLICIES)
