"""The planner interface and the one-step reward every planner shares (paper Sec. III).

R(s, a) = J_acq(s, a) / J~_acq - lambda_fuel J_fuel(s, a) - lambda_trans J_trans(s, a)
  J_acq(s, a)   = sum_i w_i min(dvar_{a,i}, var_{s,i})             (in-tree variance state)
  J~_acq        = median over candidates of J_acq at the root belief
  J_fuel(s, a)  = (f_base(a) + f_trans(M_cur -> M_a)) / f_rem(s)    (reward.fuel_scale: remaining)
                = (f_base(a) + f_trans(M_cur -> M_a)) / f~_base     (reward.fuel_scale: median)
  J_trans(s, a) = |M_a - M_cur| / (M_max - M_min)

With the paper's scale (fuel over the fuel left in the tank, ~80 / 4000 lb) and lambda_fuel 0.02
the fuel term is ~1e-3 of the information term and never changes a choice; "median" puts fuel
on the information term's scale (f~_base = median candidate base fuel, like J~_acq), so
lambda_fuel = 1 trades a median card's fuel against a median card's information. A program's
sortie prices fuel at the root's best information per lb instead (planners/targets.py).

An action whose fuel exceeds the planner's remaining budget (PlanningState.budget_lb) is
infeasible: its reward is -inf and searches never take it. So is a pruned action (`pruned`:
index -> why the aircraft cannot fly it, planners.feasibility); the medians are then taken over
the candidates that are not pruned.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ftplan.aero.transition import kt_per_mach, transition_fuel
from ftplan.core.errors import FtplanError
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.synthesis import Candidate
from ftplan.planners.acquisition import j_acq, weighted_uncertainty, wivr
from ftplan.planners.rationale import CandidateScore, PlanningState, Pruned, Rationale
from ftplan.planners.targets import Targets, fuel_price, spec_reward

if TYPE_CHECKING:
    from ftplan.belief.gp import GPBelief
    from ftplan.settings import RewardSettings, Settings

ProgressFn = Callable[[int, int], None]
"""progress(done, total): completed simulations out of the budget (the UI's progress bar)."""

MIN_FUEL_LB = 1.0  # floor on f_rem in J_fuel, so an empty tank gives a large, finite penalty


class NoFeasibleActionError(FtplanError):
    """No candidate fits the remaining fuel budget."""


def no_feasible_message(state: PlanningState) -> str:
    return f"no candidate fits the remaining fuel budget ({state.budget_lb or 0.0:.0f} lb)"


@dataclass(frozen=True)
class SearchSettings:
    """What every planner's one-step reward needs: the reward weights and the altitude the
    transition fuel's airspeed change is taken at (paper Sec. III)."""

    reward: RewardSettings
    reference_altitude_ft: float

    @classmethod
    def from_settings(cls, settings: Settings) -> SearchSettings:
        return cls(settings.reward, settings.flight.reference_altitude_ft)


@dataclass(frozen=True)
class PlanResult:
    """The choice and why. `index` is into the candidates list (None if the choice is not one
    of them, e.g. a fixed-card maneuver the action space prunes)."""

    index: int | None
    maneuver: Maneuver
    rationale: Rationale


class SearchProblem:
    """Everything a search needs, precomputed once at the root belief.

    dvar (A, N) variance reductions, var_root (N,) current grid variances, weights (N,),
    base_fuel (A,) lb, action_mach (A,), flow (A,) lb/s at each action's Mach.
    """

    def __init__(
        self,
        dvar: np.ndarray,
        var_root: np.ndarray,
        weights: np.ndarray,
        base_fuel: np.ndarray,
        action_mach: np.ndarray,
        flow: np.ndarray,
        settings: SearchSettings,
        transitions: TransitionCosts | None = None,
        pruned: Mapping[int, str] | None = None,
        per_lb: bool = False,
    ) -> None:
        self.per_lb = per_lb
        self.dvar = np.asarray(dvar, float)
        self.var_root = np.asarray(var_root, float)
        self.weights = np.asarray(weights, float)
        self.base_fuel = np.asarray(base_fuel, float)
        self.action_mach = np.asarray(action_mach, float)
        self.flow = np.asarray(flow, float)
        self.transitions = transitions
        a = self.dvar.shape[0]
        if a == 0:
            raise ValueError("no candidate maneuvers to plan over")
        for name in ("base_fuel", "action_mach", "flow"):
            if getattr(self, name).shape != (a,):
                raise ValueError(f"{name} must have one entry per candidate ({a})")
        self.pruned = dict(pruned or {})
        if any(not 0 <= i < a for i in self.pruned):
            raise ValueError("pruned: candidate index out of range")
        self.feasible = None  # None: nothing pruned (the paper's search, bit for bit)
        if self.pruned:
            self.feasible = np.ones(a, dtype=bool)
            self.feasible[list(self.pruned)] = False
        kept = np.ones(a, dtype=bool) if self.feasible is None else self.feasible
        self.reward_settings = settings.reward
        self._kt_per_mach = kt_per_mach(settings.reference_altitude_ft)
        self.jacq_root = self.j_acq(self.var_root)
        med = float(np.median(self.jacq_root[kept])) if kept.any() else 0.0
        if per_lb and kept.any():  # toward a spec most cards credit nothing: the best is J~
            med = float(self.jacq_root[kept].max())
        # an all-zero acquisition (nothing to learn) must not divide by 0
        self.jacq_median = med if med > 0 else (float(self.jacq_root.max()) or 1.0)
        fmed = float(np.median(self.base_fuel[kept])) if kept.any() else 0.0
        self.fuel_median = fmed if fmed > 0 else 1.0  # J_fuel's scale with fuel_scale: median
        f_root = self.base_fuel + (0.0 if transitions is None else transitions.root)
        acq, fuel = self.jacq_root[kept] / self.jacq_median, f_root[kept] / self.fuel_median
        self.fuel_price = fuel_price(acq, fuel) if per_lb else 0.0  # a program's (targets.py)

    @classmethod
    def from_belief(
        cls,
        belief: GPBelief,
        grid: np.ndarray,
        weights: np.ndarray,
        candidates: Sequence[Candidate],
        settings: SearchSettings,
        transitions: TransitionCosts | None = None,
        pruned: Mapping[int, str] | None = None,
        targets: Targets | None = None,
    ) -> SearchProblem:
        trajectories = [c.states for c in candidates]
        if targets is None:
            dvar, var = wivr(belief, trajectories, grid)
        else:
            dvar, var = wivr(belief, trajectories, targets.points, targets.combine)
            var = np.maximum(var - targets.level_var, 0.0)  # the excess is the state
            weights = targets.weights
        return cls(
            dvar,
            var,
            weights,
            np.array([c.base_fuel_lb for c in candidates]),
            np.array([c.maneuver.mach for c in candidates]),
            np.array([c.fuel_flow_pps for c in candidates]),
            settings,
            transitions,
            pruned,
            per_lb=targets is not None and targets.per_lb,
        )

    @property
    def n_actions(self) -> int:
        return self.dvar.shape[0]

    def j_acq(self, var_state: np.ndarray) -> np.ndarray:
        """In-tree J_acq(s, a) for all a (acquisition.j_acq with the variance state)."""
        return j_acq(self.dvar, self.weights, var_state)

    def reward_terms(
        self, var_state: np.ndarray, fuel_lb: float, mach: float, budget_lb: float | None = None
    ) -> dict[str, np.ndarray]:
        """Per-action reward and its terms at one (variance, fuel, Mach[, budget]) state."""
        budget = None if budget_lb is None else np.array([budget_lb])
        terms = self.reward_matrix(
            np.asarray(var_state)[None, :],
            np.array([fuel_lb]),
            np.array([mach]),
            budget,
            at_root=var_state is self.var_root,  # the root is where the aircraft really is
        )
        return {k: v[0] for k, v in terms.items()}

    def reward_matrix(
        self,
        var_states: np.ndarray,
        fuel_lb: np.ndarray,
        mach: np.ndarray,
        budget_lb: np.ndarray | None = None,
        at_root: bool = False,
    ) -> dict[str, np.ndarray]:
        """Reward terms (S, A) for S states at once: var_states (S, N), fuel_lb, mach and the
        optional remaining budget (S,). The one place R(s, a) is computed (MCTS, lookahead,
        greedy and the rationale all call it). With fitted transition costs the single root
        state (at_root) uses the aircraft's actual state, in-tree states steady level flight."""
        r = self.reward_settings
        var_states = np.atleast_2d(var_states)
        # sum_i w_i min(dvar_{a,i}, var_{s,i}) for every (s, a): one (S, A, N) pass, chunked
        # over states so the temporary stays ~32 MB at any S.
        acq = np.empty((var_states.shape[0], self.n_actions))
        step = max(1, 4_000_000 // max(1, self.dvar.size))
        for lo in range(0, var_states.shape[0], step):
            v = var_states[lo : lo + step, None, :]
            acq[lo : lo + step] = np.minimum(self.dvar[None, :, :], v) @ self.weights
        mach = np.asarray(mach, float)[:, None]
        if self.transitions is None:
            trans_fuel = transition_fuel(
                mach, self.action_mach[None, :], self.flow[None, :], self._kt_per_mach, r
            )
        elif at_root:
            trans_fuel = np.atleast_2d(self.transitions.root)
        else:  # in the tree: from steady flight at the previous card's Mach (6 distinct)
            machs, inverse = np.unique(mach[:, 0], return_inverse=True)
            rows = np.array([self.transitions.from_level(float(m)) for m in machs])
            trans_fuel = rows[inverse]
        fuel_cost = self.base_fuel[None, :] + trans_fuel
        if r.fuel_scale == "median":
            j_fuel = fuel_cost / self.fuel_median
        else:
            j_fuel = fuel_cost / np.maximum(np.asarray(fuel_lb, float), MIN_FUEL_LB)[:, None]
        j_trans = np.abs(self.action_mach[None, :] - mach) / (r.mach_max - r.mach_min)
        acq_norm = acq / self.jacq_median
        if self.per_lb:  # a program: fuel at the rate of information per lb (targets.py)
            gaps = (var_states @ self.weights, float(self.var_root @ self.weights))
            total = spec_reward(acq_norm, self.fuel_price * fuel_cost / self.fuel_median,
                                r.lambda_trans * j_trans, *gaps)  # fmt: skip
        else:
            total = acq_norm - r.lambda_fuel * j_fuel - r.lambda_trans * j_trans
        if budget_lb is not None:
            total = np.where(fuel_cost <= np.asarray(budget_lb, float)[:, None], total, -np.inf)
        if self.feasible is not None:  # the aircraft cannot fly it: like over the budget
            total = np.where(self.feasible[None, :], total, -np.inf)
        return {"j_acq": acq, "acq_norm": acq_norm, "j_fuel": j_fuel, "j_trans": j_trans,
                "fuel_lb": fuel_cost, "total": total}  # fmt: skip


@dataclass(frozen=True)
class TransitionCosts:
    """A fitted transition fuel model's costs (ftplan cost model): `root` (A,) lb from the
    aircraft's actual state to every action; `from_level(mach)` (A,) lb from steady level
    flight at `mach` (the in-tree states, whose end of card the tree does not track)."""

    root: np.ndarray
    from_level: Callable[[float], np.ndarray]


class Planner(ABC):
    """plan(belief, grid, weights, state, candidates, progress) -> PlanResult.

    Each planner takes its own frozen settings: SearchSettings plus one frozen object of its
    policy's (`policy`: MCTSSettings, GreedySettings, LookaheadPolicy, FixedCard), so what it
    depends on is visible; `from_settings` picks them out of the whole Settings.
    """

    name: str = ""

    def __init__(self, search: SearchSettings, policy: Any, seed: int = 0) -> None:
        self.search_settings = search
        self.policy = policy
        self.seed = int(seed)

    @classmethod
    def from_settings(cls, settings: Settings, seed: int) -> Planner:
        """This planner with its settings taken from the whole Settings."""
        return cls(SearchSettings.from_settings(settings), cls.policy_settings(settings), seed)

    @staticmethod
    @abstractmethod
    def policy_settings(settings: Settings) -> Any:
        """The policy's own frozen settings, out of the whole Settings."""

    def plan(
        self,
        belief: GPBelief,
        grid: np.ndarray,
        weights: np.ndarray,
        state: PlanningState,
        candidates: Sequence[Candidate],
        progress: ProgressFn | None = None,
        transitions: TransitionCosts | None = None,
        pruned: Mapping[int, str] | None = None,
        targets: Targets | None = None,
    ) -> PlanResult:
        """`pruned`: candidate index -> why the aircraft cannot fly it (never chosen, except by
        the fixed card, whose rationale then warns). `targets`: a program's spec targets."""
        t0 = time.perf_counter()
        report_progress(progress, 0, self.budget(len(candidates)))  # wIVR runs first
        problem = SearchProblem.from_belief(
            belief, grid, weights, candidates, self.search_settings, transitions, pruned, targets
        )
        t_acq = time.perf_counter() - t0
        result = self.choose(problem, state, candidates, progress)
        timed = result.rationale.timed(time.perf_counter() - t0, t_acq)
        return PlanResult(result.index, result.maneuver, timed)

    def budget(self, n_candidates: int) -> int:
        """Total the progress callback counts up to (simulations for MCTS, else 1)."""
        return 1

    @abstractmethod
    def choose(
        self,
        problem: SearchProblem,
        state: PlanningState,
        candidates: Sequence[Candidate],
        progress: ProgressFn | None = None,
    ) -> PlanResult:
        """Pick from precomputed root quantities (what tests drive directly)."""

    def rationale(
        self,
        problem: SearchProblem,
        state: PlanningState,
        candidates: Sequence[Candidate],
        chosen: int | None,
        visits: np.ndarray | None = None,
        values: np.ndarray | None = None,
        simulations: int = 0,
    ) -> Rationale:
        """Per-candidate J_acq, N, Q and root reward terms; best and runner-up (by Q for MCTS,
        else by the policy's score); budget; seed."""
        terms = self.root_terms(problem, state)
        r = self.search_settings.reward
        fuel_terms = r.lambda_fuel * terms["j_fuel"]  # what R subtracts for fuel
        if problem.per_lb:  # a program's (targets.spec_reward)
            fuel_terms = problem.fuel_price * terms["fuel_lb"] / problem.fuel_median
        rows = tuple(
            CandidateScore(
                id=c.maneuver.id,
                j_acq=float(terms["j_acq"][i]),
                n=None if visits is None else int(visits[i]),
                q=_finite(values, i, visits),
                reward=_finite(terms["total"], i),
                acq_norm=float(terms["acq_norm"][i]),
                fuel_term=float(fuel_terms[i]),
                trans_term=float(r.lambda_trans * terms["j_trans"][i]),
                fuel_lb=float(terms["fuel_lb"][i]),
            )
            for i, c in enumerate(candidates)
        )
        score = self.score(problem, state, visits, values)
        order = [int(i) for i in np.argsort(-score, kind="stable")]
        return Rationale(
            policy=self.name,
            seed=self.seed,
            simulations=int(simulations),
            jacq_median=float(problem.jacq_median),
            uncertainty=weighted_uncertainty(problem.var_root, problem.weights),
            state=PlanningState(
                float(state.mach),
                float(state.fuel_remaining_lb),
                int(state.step),
                None if state.budget_lb is None else float(state.budget_lb),
            ),
            best=None if chosen is None else rows[chosen].id,
            runner_up=next((rows[i].id for i in order if i != chosen), None),
            candidates=rows,
            ranking=tuple(rows[i].id for i in order),
            pruned=tuple(
                Pruned(candidates[i].maneuver.id, why) for i, why in sorted(problem.pruned.items())
            ),
        )

    def root_terms(self, problem: SearchProblem, state: PlanningState) -> dict[str, np.ndarray]:
        return problem.reward_terms(
            problem.var_root, state.fuel_remaining_lb, state.mach, state.budget_lb
        )

    def score(
        self,
        problem: SearchProblem,
        state: PlanningState,
        visits: np.ndarray | None,
        values: np.ndarray | None,
    ) -> np.ndarray:
        """The policy's ranking of candidates (for the runner-up): the values the policy chose
        by (lookahead's exact ones), else root J_acq."""
        return problem.jacq_root if values is None else values


def _finite(values: np.ndarray | None, i: int, visits: np.ndarray | None = None) -> float | None:
    """values[i] as a JSON-able float; None if absent, unvisited or infinite (unaffordable)."""
    if values is None or (visits is not None and visits[i] == 0) or not np.isfinite(values[i]):
        return None
    return float(values[i])


def report_progress(progress: ProgressFn | None, done: int, total: int) -> None:
    if progress is not None:
        progress(done, total)
