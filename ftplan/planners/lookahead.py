"""Exact lookahead: every depth-d action sequence valued under the in-tree model (issue 9).

Same model and reward as MCTS (planners.base, planners.mcts): the GP posterior is frozen, a
state is (grid variances, fuel, Mach[, budget]), action a gives R(s, a) and the child
var' = max(var - dvar_a, 0). The value of root action a is

    V(a) = max over continuations b, c, ... of  sum_t gamma^t R(s_t, a_t) + gamma^d leaf_value,

the quantity MCTS's root Q(a) estimates. Depth 2 is exhaustive: the 136 level-1 states are
expanded to all 136 actions in one vectorised (136, 136, N) pass (planners.base.reward_matrix),
18,496 sequences. From level 3 on, each root action keeps its `beam` best partial sequences
(by return so far) before the next expansion, so depth 3 costs |A| * beam * |A| rewards; with
beam >= |A| it is exhaustive again. A state with no affordable action (fuel budget) ends the
sequence with value 0.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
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
from ftplan.planners.rationale import LookaheadTrace

if TYPE_CHECKING:
    from ftplan.settings import LookaheadSettings, Settings


@dataclass
class LookaheadOutcome:
    values: np.ndarray  # V(a) per root action (-inf: not affordable)
    continuation: np.ndarray  # (A, d-1) best follow-up actions per root action (-1: none)
    sequences: int  # how many action sequences were valued
    choice: int


@dataclass(frozen=True)
class LookaheadPolicy:
    """Depth and beam from `lookahead`; discount and leaf value are MCTS's, so both value the
    same sequences."""

    lookahead: LookaheadSettings
    discount: float
    leaf_value: float = 0.0


class LookaheadPlanner(Planner):
    name = "lookahead"
    policy: LookaheadPolicy

    @staticmethod
    def policy_settings(settings: Settings) -> LookaheadPolicy:
        m = settings.mcts
        return LookaheadPolicy(settings.lookahead, float(m.discount), float(m.leaf_value))

    def evaluate(self, problem: SearchProblem, state: PlanningState) -> LookaheadOutcome:
        depth, beam = self.policy.lookahead.depth, self.policy.lookahead.beam
        gamma, leaf = self.policy.discount, self.policy.leaf_value
        n_a = problem.n_actions
        values = np.full(n_a, -np.inf)
        cont = np.full((n_a, depth - 1), -1, dtype=np.int64)

        root = self.root_terms(problem, state)
        roots = np.flatnonzero(np.isfinite(root["total"]))
        if roots.size == 0:
            raise NoFeasibleActionError(no_feasible_message(state))
        # the frontier: one row per partial sequence (root action, path, state, return so far)
        ret = root["total"][roots]
        var = np.maximum(problem.var_root - problem.dvar[roots], 0.0)
        fuel = state.fuel_remaining_lb - root["fuel_lb"][roots]
        mach = problem.action_mach[roots]
        budget = None if state.budget_lb is None else state.budget_lb - root["fuel_lb"][roots]
        path = np.empty((roots.size, 0), dtype=np.int64)
        sequences = int(roots.size)
        if depth == 1:
            values[roots] = ret + gamma * leaf
            return LookaheadOutcome(values, cont, sequences, int(np.argmax(values)))

        for level in range(2, depth + 1):
            disc = gamma ** (level - 1)
            terms = problem.reward_matrix(var, fuel, mach, budget)
            r = terms["total"]  # (F, A)
            sequences += int(np.isfinite(r).sum())
            ended = ~np.isfinite(r).any(axis=1)  # nothing affordable: the sequence stops here
            if ended.any():
                self._keep_best(values, cont, roots[ended], ret[ended], path[ended])
            live = np.flatnonzero(~ended)
            if level == depth:
                best = np.argmax(r[live], axis=1)
                total = ret[live] + disc * r[live, best] + gamma**depth * leaf
                full_path = np.column_stack([path[live], best])
                self._keep_best(values, cont, roots[live], total, full_path)
                break
            # expand every live row to every affordable action, keep `beam` per root action
            cand = ret[live, None] + disc * r[live]
            rows, acts = np.nonzero(np.isfinite(cand))
            score = cand[rows, acts]
            owner = roots[live][rows]
            order = np.lexsort((-score, owner))
            owner_sorted = owner[order]
            first = np.searchsorted(owner_sorted, owner_sorted, side="left")
            keep = order[np.arange(order.size) - first < beam]
            src = live[rows[keep]]
            a = acts[keep]
            fuel_cost = terms["fuel_lb"][rows[keep], a]
            roots, ret = roots[src], score[keep]
            var = np.maximum(var[src] - problem.dvar[a], 0.0)
            fuel = fuel[src] - fuel_cost
            mach = problem.action_mach[a]
            budget = None if budget is None else budget[src] - fuel_cost
            path = np.column_stack([path[src], a])
        return LookaheadOutcome(values, cont, sequences, int(np.argmax(values)))

    @staticmethod
    def _keep_best(
        values: np.ndarray, cont: np.ndarray, roots: np.ndarray, total: np.ndarray, path: np.ndarray
    ) -> None:
        """values[root] = max(values[root], total) per row, remembering the winning path."""
        for root, v, p in zip(roots, total, path, strict=True):
            if v > values[root]:
                values[root] = v
                cont[root] = -1
                cont[root, : p.size] = p

    def choose(
        self,
        problem: SearchProblem,
        state: PlanningState,
        candidates: Sequence[Candidate],
        progress: ProgressFn | None = None,
    ) -> PlanResult:
        out = self.evaluate(problem, state)
        trace = LookaheadTrace(
            depth=self.policy.lookahead.depth,
            beam=self.policy.lookahead.beam,
            sequences=out.sequences,
            continuation=tuple(
                candidates[int(b)].maneuver.id for b in out.continuation[out.choice] if b >= 0
            ),
        )
        rationale = dataclasses.replace(
            self.rationale(problem, state, candidates, out.choice, values=out.values),
            lookahead=trace,
        )
        report_progress(progress, 1, 1)
        return PlanResult(out.choice, candidates[out.choice].maneuver, rationale)
