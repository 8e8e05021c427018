"""MCTS-wIVR (paper Sec. III, IV-D).

The GP posterior and hyperparameters stay fixed in the tree; a node's state is
(per-grid-point variance var_s, remaining fuel, current Mach). Applying action a gives reward
R(s, a) (planners.base) and the child state
    var_s' = max(var_s - dvar_a, 0),  fuel' = fuel - f_base(a) - f_trans(M_cur -> M_a),  M' = M_a.
Transitions are deterministic, so a child is identified by its action.

Each simulation descends from the root to the depth horizon d, choosing at every node by UCB1,
    a = argmax_a Q(s, a) + c sqrt(ln N(s) / N(s, a))   (untried actions first, seeded tie-break),
collects the discounted return sum_t gamma^t R(s_t, a_t) + gamma^d * leaf_value, and backs it up
as running means Q(s, a). After m = simulations_per_action * |A| simulations (or mcts.simulations,
when set) the root action with the highest Q is chosen.

Progressive widening (mcts.widening_alpha > 0, ftplan; needed from depth 3, where |A|^2 nodes
below the root cannot all be tried): a node visited N times chooses only among its
ceil(c (N + 1)^alpha) actions of highest one-step reward, so deep simulations are spent on the
promising branches. With alpha = 0 every action is eligible and the search is the paper's.
Actions that do not fit the remaining fuel budget are never taken; a node with none is terminal
(value 0).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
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
    from ftplan.settings import MCTSSettings, Settings

PROGRESS_EVERY = 10  # simulations between progress callbacks


@functools.cache
def _log_visits(n: int) -> float:
    """numpy's log of a visit count (what the vectorized UCB1 used), computed once per count."""
    return float(np.log(n))


@dataclass
class _Node:
    var: np.ndarray
    fuel_lb: float
    mach: float
    reward: np.ndarray  # R(s, a) for every action, computed once per node (-inf: unaffordable)
    fuel_cost: np.ndarray  # f_base + f_trans for every action
    budget_lb: float | None = None  # fuel budget left at this node (None: no limit)
    eligible: np.ndarray = field(default=None)  # type: ignore[assignment]
    visits: int = 0
    # N(s, a) and Q(s, a) in `eligible`'s order, as Python lists: a widened node chooses among
    # a prefix of a few to a few dozen, where numpy's per-call overhead was most of the ~12,000
    # selections of a plan (n_a, q_a: by action index)
    n_e: list[int] = field(default=None)  # type: ignore[assignment]
    q_e: list[float] = field(default=None)  # type: ignore[assignment]
    tried: int = 0  # distinct eligible actions taken so far (always a prefix's members)
    children: dict[int, _Node] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # affordable actions; in descending one-step reward when widening takes a prefix
        self.set_eligible(np.flatnonzero(np.isfinite(self.reward)))

    def set_eligible(self, eligible: np.ndarray) -> None:
        self.eligible = eligible
        self.n_e = [0] * eligible.size
        self.q_e = [0.0] * eligible.size

    @property
    def n_a(self) -> np.ndarray:
        out = np.zeros(self.reward.size, dtype=np.int64)
        out[self.eligible] = self.n_e
        return out

    @property
    def q_a(self) -> np.ndarray:
        out = np.zeros(self.reward.size)
        out[self.eligible] = self.q_e
        return out


@dataclass
class SearchOutcome:
    visits: np.ndarray  # N(root, a)
    values: np.ndarray  # Q(root, a)
    simulations: int
    choice: int
    root: _Node  # the search tree (children by action index), for inspection and tests


class MCTSPlanner(Planner):
    name = "mcts"
    policy: MCTSSettings

    @staticmethod
    def policy_settings(settings: Settings) -> MCTSSettings:
        return settings.mcts

    def _node(
        self,
        problem: SearchProblem,
        var: np.ndarray,
        fuel: float,
        mach: float,
        budget_lb: float | None = None,
    ) -> _Node:
        terms = problem.reward_terms(var, fuel, mach, budget_lb)
        node = _Node(var, fuel, mach, terms["total"], terms["fuel_lb"], budget_lb)
        if self.policy.widening_alpha > 0:
            r = node.reward[node.eligible]
            node.set_eligible(node.eligible[np.argsort(-r, kind="stable")])
        return node

    def budget(self, n_candidates: int) -> int:
        m = self.policy
        return m.simulations or m.simulations_per_action * n_candidates

    def search(
        self, problem: SearchProblem, state: PlanningState, progress: ProgressFn | None = None
    ) -> SearchOutcome:
        rng = np.random.default_rng(self.seed)
        total = self.budget(problem.n_actions)
        root = self._node(
            problem, problem.var_root, state.fuel_remaining_lb, state.mach, state.budget_lb
        )
        if root.eligible.size == 0:
            raise NoFeasibleActionError(no_feasible_message(state))
        for k in range(1, total + 1):
            self._simulate(problem, root, 0, rng)
            if k % PROGRESS_EVERY == 0 or k == total:
                report_progress(progress, k, total)
        n_a, q_a = root.n_a, root.q_a
        q = np.where(n_a > 0, q_a, -np.inf)
        choice = int(np.argmax(q))  # highest Q; ties -> lowest index
        return SearchOutcome(n_a, q_a, total, choice, root)

    def _select(self, node: _Node, rng: np.random.Generator) -> int:
        """The position in node.eligible of the action UCB1 takes (untried ones first)."""
        m = self.policy
        k = node.eligible.size
        if m.widening_alpha > 0:
            k = min(k, max(1, math.ceil(m.widening_c * (node.visits + 1) ** m.widening_alpha)))
        n = node.n_e
        if node.tried < k:  # rng.choice among the untried, in eligible order, as before
            untried = [i for i in range(k) if n[i] == 0]
            return untried[int(rng.integers(0, len(untried)))]
        # UCB1 in Python floats: sqrt, /, * and + are IEEE-rounded as numpy's are, and the log
        # is numpy's own (cached per visit count), so the same bits as the vectorized form
        log_n = _log_visits(node.visits)
        c, q = m.exploration, node.q_e
        best, choice = -math.inf, 0
        for i in range(k):
            u = q[i] + c * math.sqrt(log_n / n[i])
            if u > best:  # strict: the first of equal maxima, as argmax
                best, choice = u, i
        return choice

    def _simulate(
        self, problem: SearchProblem, node: _Node, depth: int, rng: np.random.Generator
    ) -> float:
        m = self.policy
        if depth >= m.depth:
            return m.leaf_value
        if node.eligible.size == 0:
            return 0.0  # nothing affordable: the sortie ends here
        j = self._select(node, rng)
        a = int(node.eligible[j])
        ret = float(node.reward[a])
        if depth + 1 < m.depth:
            child = node.children.get(a)
            if child is None:
                var = np.maximum(node.var - problem.dvar[a], 0.0)
                fuel = node.fuel_lb - float(node.fuel_cost[a])
                budget = None if node.budget_lb is None else node.budget_lb - node.fuel_cost[a]
                child = self._node(problem, var, fuel, float(problem.action_mach[a]), budget)
                node.children[a] = child
            ret += m.discount * self._simulate(problem, child, depth + 1, rng)
        else:
            ret += m.discount * m.leaf_value
        node.visits += 1
        if node.n_e[j] == 0:
            node.tried += 1
        node.n_e[j] += 1
        node.q_e[j] += (ret - node.q_e[j]) / node.n_e[j]
        return ret

    def choose(
        self,
        problem: SearchProblem,
        state: PlanningState,
        candidates: Sequence[Candidate],
        progress: ProgressFn | None = None,
    ) -> PlanResult:
        out = self.search(problem, state, progress)
        rationale = self.rationale(
            problem, state, candidates, out.choice, out.visits, out.values, out.simulations
        )
        return PlanResult(out.choice, candidates[out.choice].maneuver, rationale)

    def score(
        self,
        problem: SearchProblem,
        state: PlanningState,
        visits: np.ndarray | None,
        values: np.ndarray | None,
    ) -> np.ndarray:
        if visits is None or values is None:
            return problem.jacq_root
        return np.where(visits > 0, values, -np.inf)
