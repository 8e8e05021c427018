"""Fuel-budgeted sorties (issue 9): what is left of the budget after the newest recording,
and the end.yaml record written when the next card no longer fits."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ftplan.core.errors import SortieError
from ftplan.core.fileio import atomic_write_yaml, now_iso
from ftplan.sortie.data import fuel_and_mach_now, last_fuel_and_mach
from ftplan.sortie.folder import Sortie


@dataclass(frozen=True)
class FuelBudgetState:
    budget_lb: float
    reserve_lb: float
    burned_lb: float  # since the end of the baseline (telemetry)

    @property
    def left_lb(self) -> float:
        """What the next planner card may cost: budget - burned - reserve."""
        return self.budget_lb - self.burned_lb - self.reserve_lb

    def to_dict(self) -> dict[str, float]:
        return {**dataclasses.asdict(self), "left_lb": self.left_lb}


def fuel_budget_state(sortie: Sortie) -> FuelBudgetState | None:
    """The budget of a fuel-budgeted sortie after its newest recording (None: count-limited)."""
    fb = sortie.settings.fuel_budget
    if fb.budget_lb is None:
        return None
    start = last_fuel_and_mach(sortie, before=sortie.n_baseline + 1)
    now = last_fuel_and_mach(sortie)
    if sortie.n_baseline == 0:  # a program's sortie without baseline: counted from its start
        start = (sortie.settings.flight.initial_fuel_lb, 0.0)
        now = fuel_and_mach_now(sortie)
    if start is None or now is None:
        raise SortieError(f"{sortie.path}: no baseline recording to count the fuel budget from")
    return FuelBudgetState(fb.budget_lb, fb.reserve_lb, start[0] - now[0])


def end_by_budget(sortie: Sortie, budget: FuelBudgetState, needed_lb: float, why: str) -> None:
    """Mark the sortie done (end.yaml): the next card does not fit in what is left."""
    record = {
        "reason": "fuel budget",
        "detail": why,
        **budget.to_dict(),
        "next_card_needs_lb": float(needed_lb),
        "ended": now_iso(),
    }
    atomic_write_yaml(sortie.end_path, record)
    sortie.log("budget_spent", **{k: v for k, v in record.items() if k != "ended"})
