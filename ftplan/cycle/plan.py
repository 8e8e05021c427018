"""plan: run the sortie's policy on the current belief and write the next card with its
rationale (the plan's inputs and reasons go to the model store's plans/NN/)."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ftplan.aero import AeroModels
from ftplan.config import Flight
from ftplan.cycle.budget import end_by_budget, fuel_budget_state
from ftplan.cycle.cost import transition_costs
from ftplan.cycle.data import last_fuel_and_mach
from ftplan.errors import SortieError
from ftplan.maneuvers import (
    Candidate,
    action_space,
    commanded_g,
    duration_s,
    synthesize,
    transition_fuel_lb,
)
from ftplan.planners import (
    CandidateScore,
    NoFeasibleActionError,
    PlanningState,
    Rationale,
    make_planner,
)
from ftplan.planners.base import ProgressFn
from ftplan.planners.feasibility import assess, pruned_candidates
from ftplan.planners.rationale import RepeatNote
from ftplan.presentation.why import why_line
from ftplan.sortie import Card, Phase, Sortie


def candidates(
    sortie: Sortie, models: AeroModels, weight_lb: float | None = None
) -> list[Candidate]:
    """Every action of the space (Table II, pruned) synthesized with the fitted models."""
    return [
        synthesize(m, models, sortie.settings, weight_lb)
        for m in action_space(sortie.settings.action_space)
    ]


def repeat_note(rationale: Rationale, flown: list[str], u0: float) -> RepeatNote | None:
    """Why a card already flown this sortie was chosen again: its expected dU (J_acq / U_0,
    the in-tree model's prediction) and the policy's value against the best card not yet flown."""
    if rationale.best not in flown:
        return None
    rows = rationale.by_id()
    new = next((i for i in rationale.ranking if i not in flown), None)
    c, n = rows.get(rationale.best), rows.get(new) if new is not None else None

    def value(row: CandidateScore | None) -> float | None:
        return None if row is None else (row.q if row.q is not None else row.reward)

    return RepeatNote(
        times_flown_before=flown.count(rationale.best),
        expected_dU=None if c is None else c.j_acq / u0,
        value=value(c),
        best_new=new,
        best_new_expected_dU=None if n is None else n.j_acq / u0,
        best_new_value=value(n),
    )


def plan(sortie: Sortie, progress: ProgressFn | None = None) -> Card | None:
    """Run the sortie's policy on the current belief and write the next card with its rationale.

    A fuel-budgeted sortie whose next card does not fit in the budget left is marked done
    (end.yaml) instead, and None is returned."""
    sortie.require_phase("plan", Phase.PLAN)
    state = sortie.model.load()
    slots = sortie.slots()
    index = len(slots) + 1
    k = sum(1 for s in slots if s.kind == "planned") + 1
    last = last_fuel_and_mach(sortie)
    if last is None:
        raise SortieError(f"{sortie.path}: no recorded maneuver to plan from")
    fuel, mach = last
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
    pruned = None
    if settings.feasibility.prune:  # cards the aircraft cannot fly as written, and why
        pruned = pruned_candidates(cands, state.models, settings, weight)
        if len(pruned) == len(cands) and sortie.policy != "fixed":
            first = next(iter(pruned.values()))
            raise SortieError(f"plan: the aircraft cannot fly any candidate (e.g. {first})")
    planner = make_planner(sortie.policy, settings, seed=sortie.seed * 1000 + index)
    budget = fuel_budget_state(sortie)
    left = None if budget is None else budget.left_lb
    t0 = time.perf_counter()
    try:
        result = planner.plan(
            state.belief,
            state.grid,
            state.weights,
            PlanningState(mach=mach, fuel_remaining_lb=fuel, step=k - 1, budget_lb=left),
            cands,
            progress,
            transitions=costs,
            pruned=pruned,
        )
    except NoFeasibleActionError as e:
        assert budget is not None  # with nothing pruned everywhere, only a budget ends the plan
        cheapest = float(
            min(
                c.base_fuel_lb + t
                for i, (c, t) in enumerate(zip(cands, trans, strict=True))
                if i not in (pruned or {})
            )
        )
        end_by_budget(sortie, budget, cheapest, str(e))
        return None
    wall = time.perf_counter() - t0
    m = result.maneuver
    flown = [sortie.read_card(s).maneuver.id for s in slots if s.kind == "planned"]
    why = dataclasses.replace(
        result.rationale, repeat=repeat_note(result.rationale, flown, state.U0)
    )
    rationale = why.to_dict()
    rationale.update(
        {"chosen_index": result.index, "maneuver": m.to_dict(), "policy": sortie.policy,
         "step": k, "n_train": state.belief.n, "mach_now": mach, "fuel_now_lb": fuel,
         "plan_wall_s": wall}
    )  # fmt: skip
    if result.index is None:  # e.g. the fixed card's M0.5 / 4 g, pruned from the action space
        chosen = synthesize(m, state.models, settings, weight)
        alone = transition_costs(sortie, state.models, [chosen], weight)
        chosen_trans = (
            transition_fuel_lb(mach, m.mach, state.models, settings)
            if alone is None
            else float(alone.root[0])
        )
        chosen_fuel = chosen.base_fuel_lb + chosen_trans
        if settings.feasibility.prune:  # the fixed card flies it all the same, warned
            verdict = assess(chosen, state.models, settings, weight)
            if not verdict.ok:
                why = dataclasses.replace(why, warning="; ".join(verdict.reasons))
                rationale = {**rationale, **why.to_dict()}
    else:
        chosen = cands[result.index]
        chosen_fuel = chosen.base_fuel_lb + trans[result.index]
        jacq = next(r["j_acq"] for r in rationale["candidates"] if r["id"] == m.id)
        rationale["dU_predicted"] = float(jacq) / state.U0
    if budget is not None and chosen_fuel > budget.left_lb:  # the fixed card's next maneuver
        end_by_budget(sortie, budget, float(chosen_fuel), f"next card {m.id} does not fit")
        return None
    if budget is not None:
        rationale["fuel_budget"] = budget.to_dict()
    sortie.model.save_plan(
        index, cands, trans, state.belief, rationale, state.models,
        _prediction(chosen, float(chosen_fuel), settings.flight),
    )  # fmt: skip
    card = Card(
        index=index,
        kind="planned",
        k=k,
        total=sortie.n_planned,
        maneuver=m,
        expected_duration_s=duration_s(m, settings.flight),
        expected_fuel_lb=float(chosen_fuel),
        rationale=why_line(why),
    )
    sortie.write_card(card)
    sortie.log("planned", index=index, policy=sortie.policy, maneuver=m.to_dict(), wall_s=wall)
    return card


def _prediction(c: Candidate, fuel_lb: float, flight: Flight) -> dict[str, np.ndarray]:
    """The chosen card's predicted trajectory, for the debrief's predicted vs flown."""
    t = c.time_s if c.time_s is not None else np.arange(c.states.shape[0]) / flight.sample_rate_hz
    nz = c.nz_g if c.nz_g is not None else commanded_g(c.maneuver, flight, t)
    return {"time_s": t, "states": c.states, "fuel_lb": np.array(fuel_lb), "nz_g": nz}
