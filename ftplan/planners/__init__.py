"""Planners behind one interface: MCTS-wIVR, exact lookahead, greedy-wIVR and the fixed card.

`make_planner(policy, settings, seed)` with policy in {"mcts", "lookahead", "greedy", "fixed"};
each has
`plan(belief, grid, weights, state, candidates, progress=None) -> PlanResult`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ftplan.core.errors import FtplanError
from ftplan.planners.base import (
    NoFeasibleActionError,
    Planner,
    PlanResult,
    SearchProblem,
    SearchSettings,
)
from ftplan.planners.fixed import FixedPlanner
from ftplan.planners.greedy import GreedyPlanner
from ftplan.planners.lookahead import LookaheadPlanner
from ftplan.planners.mcts import MCTSPlanner
from ftplan.planners.rationale import CandidateScore, PlanningState, Rationale

if TYPE_CHECKING:
    from ftplan.settings import Settings

POLICIES: dict[str, type[Planner]] = {
    "mcts": MCTSPlanner,
    "lookahead": LookaheadPlanner,
    "greedy": GreedyPlanner,
    "fixed": FixedPlanner,
}


class UnknownPolicyError(FtplanError):
    """The requested planning policy does not exist."""


def make_planner(policy: str, settings: Settings, seed: int | None = None) -> Planner:
    """A planner for `policy`; the cycle seeds it per card (sortie seed * 1000 + index), None
    means 0."""
    try:
        cls = POLICIES[policy]
    except KeyError:
        raise UnknownPolicyError(
            f"unknown policy {policy!r}: choose one of {', '.join(POLICIES)}"
        ) from None
    return cls.from_settings(settings, 0 if seed is None else seed)


__all__ = [
    "POLICIES",
    "CandidateScore",
    "NoFeasibleActionError",
    "Planner",
    "PlanningState",
    "PlanResult",
    "Rationale",
    "SearchProblem",
    "SearchSettings",
    "make_planner",
]
