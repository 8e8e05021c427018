"""plan: run the sortie's policy on the current belief and write the next card with its
rationale, in five steps: candidates (gather) -> prune -> choose -> stop (the fuel budget) ->
record (plans/NN/ in the model store, and the card)."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ftplan.aero import AeroModels
from ftplan.core.errors import SortieError
from ftplan.cycle.budget import FuelBudgetState, end_by_budget, fuel_budget_state
from ftplan.cycle.cost import transition_costs
from ftplan.cycle.spec_targets import sortie_targets
from ftplan.cycle.stop import end_by_spec
from ftplan.evaluation.spec import Spec, SpecResult
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import action_space, commanded_g, duration_s
from ftplan.maneuvers.synthesis import Candidate, synthesize, transition_fuel_lb
from ftplan.planners import (
    CandidateScore,
    NoFeasibleActionError,
    PlanningState,
    Rationale,
    make_planner,
)
from ftplan.planners.base import ProgressFn, TransitionCosts
from ftplan.planners.feasibility import assess, pruned_candidates
from ftplan.planners.rationale import RepeatNote
from ftplan.presentation.why import why_line
from ftplan.settings import Flight
from ftplan.sortie.data import fuel_and_mach_now, last_fuel_and_mach
from ftplan.sortie.folder import Card, Phase, Sortie
from ftplan.sortie.store import ModelState


def candidates(
    sortie: Sortie, models: AeroModels, weight_lb: float | None = None
) -> list[Candidate]:
    """Every action of the space (Table II, pruned) synthesized with the fitted models."""
    return [
        synthesize(m, models, sortie.settings, weight_lb)
        for m in action_space(sortie.settings.action_space)
    ]


def repeat_note(rationale: Rationale, flown: list[str], u0: float | None) -> RepeatNote | None:
    """Why a card already flown this sortie was chosen again: its expected dU (J_acq / U_0,
    the in-tree model's prediction) and the policy's value against the best card not yet flown.
    u0 None: a spec-directed plan, whose J_acq is over the spec's targets, not U's grid."""
    if rationale.best not in flown:
        return None
    rows = rationale.by_id()
    new = next((i for i in rationale.ranking if i not in flown), None)
    c, n = rows.get(rationale.best), rows.get(new) if new is not None else None

    def value(row: CandidateScore | None) -> float | None:
        return None if row is None else (row.q if row.q is not None else row.reward)

    return RepeatNote(
        times_flown_before=flown.count(rationale.best),
        expected_dU=None if c is None or u0 is None else c.j_acq / u0,
        value=value(c),
        best_new=new,
        best_new_expected_dU=None if n is None or u0 is None else n.j_acq / u0,
        best_new_value=value(n),
    )


@dataclass(frozen=True)
class PlanRecord:
    """What plans/NN/rationale.json holds: the planner's typed rationale and the cycle's context
    of the plan (the keys after the rationale's own, in this order)."""

    rationale: Rationale
    chosen_index: int | None  # into the candidates; None: a card outside the action space
    maneuver: Maneuver
    policy: str
    step: int  # k of the planned cards, from 1
    n_train: int
    mach_now: float
    fuel_now_lb: float
    plan_wall_s: float
    dU_predicted: float | None = None  # J_acq of the chosen card / U_0
    fuel_budget: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        d = self.rationale.to_dict()
        d.update(
            {"chosen_index": self.chosen_index, "maneuver": self.maneuver.to_dict(),
             "policy": self.policy, "step": self.step, "n_train": self.n_train,
             "mach_now": self.mach_now, "fuel_now_lb": self.fuel_now_lb,
             "plan_wall_s": self.plan_wall_s}
        )  # fmt: skip
        if self.dU_predicted is not None:
            d["dU_predicted"] = self.dU_predicted
        if self.fuel_budget is not None:
            d["fuel_budget"] = self.fuel_budget
        return d


@dataclass(frozen=True)
class PlanInputs:
    """Step 1, candidates: where the aircraft is and every card it could fly next, priced."""

    state: ModelState
    index: int  # the card's number in the sortie
    k: int  # the planned card's number
    mach: float
    fuel_lb: float
    weight_lb: float
    cands: list[Candidate]
    costs: TransitionCosts | None
    trans: np.ndarray  # transition fuel to each candidate, lb
    flown: list[str]  # the planned cards flown so far this sortie, by maneuver id


@dataclass(frozen=True)
class Chosen:
    """Step 3, choose: the planner's card with its rationale and predicted cost."""

    candidate: Candidate
    index: int | None
    fuel_lb: float  # transition + maneuver
    rationale: Rationale
    wall_s: float
    spec_directed: bool = False  # J_acq on the spec's targets, not the grid's U (no dU)


def plan(sortie: Sortie, progress: ProgressFn | None = None) -> Card | None:
    """Run the sortie's policy on the current belief and write the next card with its rationale:
    candidates -> prune -> choose -> stop -> record.

    A fuel-budgeted sortie whose next card does not fit in the budget left, or a program's
    sortie whose belief meets its spec (cycle/stop.py), is marked done (end.yaml) instead, and
    None is returned."""
    sortie.require_phase("plan", Phase.PLAN)
    inputs = gather(sortie)
    checked = end_by_spec(sortie, inputs.state)
    if checked is not None and checked[1].met:
        return None
    pruned = prune(sortie, inputs)
    budget = fuel_budget_state(sortie)
    try:
        chosen = choose(sortie, inputs, pruned, budget, progress, checked)
    except NoFeasibleActionError as e:
        assert budget is not None  # with nothing pruned everywhere, only a budget ends the plan
        end_by_budget(sortie, budget, cheapest_fuel(inputs, pruned), str(e))
        return None
    if budget is not None and chosen.fuel_lb > budget.left_lb:  # the fixed card's next one
        m = chosen.candidate.maneuver
        end_by_budget(sortie, budget, chosen.fuel_lb, f"next card {m.id} does not fit")
        return None
    return record(sortie, inputs, chosen, budget)


def gather(sortie: Sortie) -> PlanInputs:
    """Step 1: the model, the aircraft's fuel and Mach after the last card, every candidate
    synthesized with the fitted models and its transition fuel."""
    state = sortie.model.load()
    slots = sortie.slots()
    if last_fuel_and_mach(sortie) is None and sortie.n_baseline:
        raise SortieError(f"{sortie.path}: no recorded maneuver to plan from")
    fuel, mach = fuel_and_mach_now(sortie)  # a program's sortie may start with a planned card
    settings = sortie.settings
    weight = settings.aircraft.zero_fuel_weight_lb + fuel
    cands = candidates(sortie, state.models, weight)
    costs = transition_costs(sortie, state.models, cands, weight)
    if costs is None:
        trans = np.array(
            [transition_fuel_lb(mach, c.maneuver.mach, state.models, settings) for c in cands]
        )
    else:
        trans = costs.root
    flown = [sortie.read_card(s).maneuver.id for s in slots if s.kind == "planned"]
    return PlanInputs(
        state, len(slots) + 1, len(flown) + 1, mach, fuel, weight, cands, costs, trans, flown
    )


def prune(sortie: Sortie, inputs: PlanInputs) -> dict[int, str] | None:
    """Step 2: the cards the aircraft cannot fly as written, and why (feasibility.prune)."""
    settings = sortie.settings
    if not settings.feasibility.prune:
        return None
    pruned = pruned_candidates(inputs.cands, inputs.state.models, settings, inputs.weight_lb)
    if len(pruned) == len(inputs.cands) and sortie.policy != "fixed":
        first = next(iter(pruned.values()))
        raise SortieError(f"plan: the aircraft cannot fly any candidate (e.g. {first})")
    return pruned


def choose(
    sortie: Sortie,
    inputs: PlanInputs,
    pruned: dict[int, str] | None,
    budget: FuelBudgetState | None,
    progress: ProgressFn | None,
    checked: tuple[Spec, SpecResult] | None = None,
) -> Chosen:
    """Step 3: the policy's card on the current belief, with why (NoFeasibleActionError when no
    card fits the budget left). `checked`: the stop step's spec result (a program's sortie)."""
    settings, state = sortie.settings, inputs.state
    planner = make_planner(sortie.policy, settings, seed=sortie.seed * 1000 + inputs.index)
    t0 = time.perf_counter()
    targets = None if sortie.policy == "fixed" else sortie_targets(sortie, state, checked)
    result = planner.plan(
        state.belief,
        state.grid,
        state.weights,
        PlanningState(
            mach=inputs.mach,
            fuel_remaining_lb=inputs.fuel_lb,
            step=inputs.k - 1,
            budget_lb=None if budget is None else budget.left_lb,
        ),
        inputs.cands,
        progress,
        transitions=inputs.costs,
        pruned=pruned,
        targets=targets,
    )
    wall = time.perf_counter() - t0
    m = result.maneuver
    why = dataclasses.replace(
        result.rationale,
        repeat=repeat_note(
            result.rationale, inputs.flown, None if targets is not None else state.U0
        ),
    )
    if result.index is not None:
        c = inputs.cands[result.index]
        fuel = c.base_fuel_lb + float(inputs.trans[result.index])
        return Chosen(c, result.index, fuel, why, wall, targets is not None)
    # a card outside the action space (the fixed card's M0.5 / 4 g when pruned from it)
    chosen = synthesize(m, state.models, settings, inputs.weight_lb)
    alone = transition_costs(sortie, state.models, [chosen], inputs.weight_lb)
    trans = (
        transition_fuel_lb(inputs.mach, m.mach, state.models, settings)
        if alone is None
        else float(alone.root[0])
    )
    if settings.feasibility.prune:  # the fixed card flies it all the same, warned
        verdict = assess(chosen, state.models, settings, inputs.weight_lb)
        if not verdict.ok:
            why = dataclasses.replace(why, warning="; ".join(verdict.reasons))
    return Chosen(chosen, None, chosen.base_fuel_lb + trans, why, wall)


def cheapest_fuel(inputs: PlanInputs, pruned: dict[int, str] | None) -> float:
    """The cheapest flyable card's fuel, transition included (what a budget end reports)."""
    return float(
        min(
            c.base_fuel_lb + t
            for i, (c, t) in enumerate(zip(inputs.cands, inputs.trans, strict=True))
            if i not in (pruned or {})
        )
    )


def record(
    sortie: Sortie, inputs: PlanInputs, chosen: Chosen, budget: FuelBudgetState | None
) -> Card:
    """Step 5: the plan's inputs and reasons into plans/NN/, the card into its folder."""
    settings, state = sortie.settings, inputs.state
    m = chosen.candidate.maneuver
    du = None
    if chosen.index is not None and not chosen.spec_directed:
        jacq = next(c.j_acq for c in chosen.rationale.candidates if c.id == m.id)
        du = float(jacq) / state.U0
    plan_record = PlanRecord(
        rationale=chosen.rationale,
        chosen_index=chosen.index,
        maneuver=m,
        policy=sortie.policy,
        step=inputs.k,
        n_train=state.belief.n,
        mach_now=inputs.mach,
        fuel_now_lb=inputs.fuel_lb,
        plan_wall_s=chosen.wall_s,
        dU_predicted=du,
        fuel_budget=None if budget is None else budget.to_dict(),
    )
    sortie.model.save_plan(
        inputs.index, inputs.cands, inputs.trans, state.belief, plan_record.to_dict(),
        state.models, _prediction(chosen.candidate, chosen.fuel_lb, settings.flight),
    )  # fmt: skip
    card = Card(
        index=inputs.index,
        kind="planned",
        k=inputs.k,
        total=sortie.n_planned,
        maneuver=m,
        expected_duration_s=duration_s(m, settings.flight),
        expected_fuel_lb=float(chosen.fuel_lb),
        rationale=why_line(chosen.rationale),
    )
    sortie.write_card(card)
    sortie.log(
        "planned", index=inputs.index, policy=sortie.policy, maneuver=m.to_dict(),
        wall_s=chosen.wall_s,
    )  # fmt: skip
    return card


def _prediction(c: Candidate, fuel_lb: float, flight: Flight) -> dict[str, np.ndarray]:
    """The chosen card's predicted trajectory, for the debrief's predicted vs flown."""
    t = c.time_s if c.time_s is not None else np.arange(c.states.shape[0]) / flight.sample_rate_hz
    nz = c.nz_g if c.nz_g is not None else commanded_g(c.maneuver, flight, t)
    return {"time_s": t, "states": c.states, "fuel_lb": np.array(fuel_lb), "nz_g": nz}
