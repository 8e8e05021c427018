"""Greedy-wIVR: the best one-step acquisition value (paper Sec. IV; facts.md section 1).

objective "jacq" (default, the paper's baseline): argmax_a J_acq(a) at the current belief.
objective "reward": argmax_a of the MCTS one-step reward (same penalties, depth 1), which
isolates the effect of lookahead. Either way a card over the remaining fuel budget is not taken.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ftplan.maneuvers.synthesis import Candidate
from ftplan.planners.base import (
    NoFeasibleActionError,
    Planner,
    PlanningState,
    PlanResult,
    ProgressFn,
    SearchProblem,
    no_feasible_message,
    report_progress,
)

if TYPE_CHECKING:
    from ftplan.settings import GreedySettings, Settings


class GreedyPlanner(Planner):
    name = "greedy"
    policy: GreedySettings

    @staticmethod
    def policy_settings(settings: Settings) -> GreedySettings:
        return settings.greedy

    def score(
        self,
        problem: SearchProblem,
        state: PlanningState,
        visits: np.ndarray | None = None,
        values: np.ndarray | None = None,
    ) -> np.ndarray:
        total = self.root_terms(problem, state)["total"]  # -inf where over the fuel budget
        if self.policy.objective == "reward":
            return total
        return np.where(np.isfinite(total), problem.jacq_root, -np.inf)

    def choose(
        self,
        problem: SearchProblem,
        state: PlanningState,
        candidates: Sequence[Candidate],
        progress: ProgressFn | None = None,
    ) -> PlanResult:
        score = self.score(problem, state)
        if not np.isfinite(score).any():
            raise NoFeasibleActionError(no_feasible_message(state))
        choice = int(np.argmax(score))  # ties -> lowest index
        rationale = dataclasses.replace(
            self.rationale(problem, state, candidates, choice), objective=self.policy.objective
        )
        report_progress(progress, 1, 1)
        return PlanResult(choice, candidates[choice].maneuver, rationale)
