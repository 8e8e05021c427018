"""Fixed test card (paper Table I): settings.fixed_card[step], flown in order.

The card ignores the belief, but the rationale still reports every candidate's J_acq so the
debrief can compare. The card's a7 (M0.5, 4 g) is pruned from the action space, so the chosen
maneuver need not be a candidate: then index is None, unless the caller appends a synthesized
Candidate for it, in which case it is found and its J_acq reported like any other.
In a fuel-budgeted sortie the card starts again from its first maneuver when it runs out, so
it is flown in order until the budget is spent.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ftplan.core.errors import FtplanError
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.synthesis import Candidate
from ftplan.planners.base import (
    Planner,
    PlanningState,
    PlanResult,
    ProgressFn,
    SearchProblem,
    report_progress,
)

if TYPE_CHECKING:
    from ftplan.settings import Settings


class CardExhaustedError(FtplanError):
    """The fixed test card has no maneuver left for this step."""


@dataclass(frozen=True)
class FixedCard:
    """The test card's maneuvers in order; cycle: start again when it runs out (fuel-budgeted
    sorties)."""

    card: tuple[Maneuver, ...]
    cycle: bool = False


class FixedPlanner(Planner):
    name = "fixed"
    policy: FixedCard

    @staticmethod
    def policy_settings(settings: Settings) -> FixedCard:
        return FixedCard(tuple(settings.fixed_card), settings.fuel_budget.budget_lb is not None)

    def choose(
        self,
        problem: SearchProblem,
        state: PlanningState,
        candidates: Sequence[Candidate],
        progress: ProgressFn | None = None,
    ) -> PlanResult:
        card = self.policy.card
        if self.policy.cycle and state.step >= 0:
            state = dataclasses.replace(state, step=state.step % len(card))
        if not 0 <= state.step < len(card):
            raise CardExhaustedError(
                f"the fixed test card has {len(card)} maneuvers; step {state.step} is beyond it"
            )
        maneuver = card[state.step]
        index = next((i for i, c in enumerate(candidates) if c.maneuver.id == maneuver.id), None)
        rationale = dataclasses.replace(
            self.rationale(problem, state, candidates, index),
            card_maneuver=maneuver.id,
            best=maneuver.id,
            warning=None if index is None else problem.pruned.get(index),  # flown all the same
        )
        report_progress(progress, 1, 1)
        return PlanResult(index, maneuver, rationale)
