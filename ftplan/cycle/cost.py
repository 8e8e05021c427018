"""The cost models in the cycle (issue 8): fitting them on flown maneuvers and the transitions
between them, pricing transitions from where the aircraft is, and the debrief's predicted vs
flown. With the paper's cost model (`cost_model` at its base values) only the predicted vs
flown is new: the models are the paper's."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ftplan.aero import AeroModels
from ftplan.aero.transition import AircraftState
from ftplan.core.errors import FtplanError, SortieError
from ftplan.maneuvers.synthesis import Candidate
from ftplan.planners.base import TransitionCosts
from ftplan.sortie.data import clean_telemetry, fuel_and_mach_now
from ftplan.sortie.debrief import Debrief, trajectory_rms
from ftplan.sortie.folder import ManeuverSlot, Sortie
from ftplan.sortie.prior import PriorSortie, prior_sorties
from ftplan.telemetry.recorder import Telemetry


def fit_models(
    sortie: Sortie,
    slots: list[ManeuverSlot],
    tels: list[Telemetry],
    command: str,
    prior: Sequence[PriorSortie] = (),
) -> AeroModels:
    """Aero/cost models fitted on these recordings (and the transitions between them), and on
    a program's earlier sorties' (prior, sortie/prior.py) before them."""
    frames: list[dict[str, np.ndarray]] = []
    transitions: list[tuple[AircraftState, float, float]] = []
    for owner, own_slots, own_tels in [*((p.sortie, p.slots, p.tels) for p in prior),
                                       (sortie, slots, tels)]:  # fmt: skip
        frames += [t.columns for t in own_tels]
        transitions += _transitions(owner, own_slots, own_tels)
    try:
        return AeroModels.fit_from_baseline(frames, sortie.settings, transitions)
    except FtplanError as e:
        raise SortieError(f"{command}: {e}") from None


def _transitions(
    sortie: Sortie, slots: list[ManeuverSlot], tels: list[Telemetry]
) -> list[tuple[AircraftState, float, float]]:
    """(start state, target Mach, fuel) of each flown transition between these recordings."""
    zfw = sortie.settings.aircraft.zero_fuel_weight_lb
    transitions: list[tuple[AircraftState, float, float]] = []
    for prev, slot, tel in zip([None, *tels[:-1]], slots, tels, strict=False):
        if prev is None or slot.index == 1:
            continue  # the first card starts from the stand-in's (or pilot's) setup
        fuel0 = prev["fuel_lb"][np.isfinite(prev["fuel_lb"])]
        fuel1 = tel["fuel_lb"][np.isfinite(tel["fuel_lb"])]
        if fuel0.size and fuel1.size:
            start = AircraftState.from_columns(prev.columns, zfw)
            transitions.append((start, sortie.read_card(slot).maneuver.mach, fuel0[-1] - fuel1[0]))
    return transitions


def refit_on_flown(sortie: Sortie) -> AeroModels:
    """cost_model.refit: the models refitted on every recorded maneuver (after an update), a
    program's earlier sorties' included."""
    flown = [s for s in sortie.slots() if s.recorded]
    tels = [clean_telemetry(s, sortie.settings) for s in flown]
    prior = prior_sorties(sortie) if sortie.info.prior else []
    return fit_models(sortie, flown, tels, "update", prior)


def transition_costs(
    sortie: Sortie, models: AeroModels, cands: list[Candidate], weight: float
) -> TransitionCosts | None:
    """The energy transition model's costs to every candidate (None: the paper's k per knot)."""
    if models.transition is None:
        return None
    recorded = [s for s in sortie.slots() if s.recorded]
    zfw = sortie.settings.aircraft.zero_fuel_weight_lb
    h_ref = sortie.settings.flight.reference_altitude_ft
    if recorded:
        start = AircraftState.from_columns(
            clean_telemetry(recorded[-1], sortie.settings).columns, zfw
        )
    else:  # a program's sortie before its first card: level at the start Mach
        start = AircraftState.level(fuel_and_mach_now(sortie)[1], h_ref, weight)
    machs = np.array([c.maneuver.mach for c in cands])
    flows = np.array([c.fuel_flow_pps for c in cands])
    model = models.transition
    # MCTS asks at every new node (~450 a plan, 0.3 ms each) for one of a few Machs: the same
    # numbers from one evaluation per Mach (read-only: the caller stacks them into its own array)
    levels: dict[float, np.ndarray] = {}

    def from_level(mach: float) -> np.ndarray:
        if mach not in levels:
            level = AircraftState.level(mach, h_ref, weight)
            levels[mach] = model.fuel_lb(level, machs, h_ref, flows)
            levels[mach].setflags(write=False)
        return levels[mach]

    return TransitionCosts(root=model.fuel_lb(start, machs, h_ref, flows), from_level=from_level)


def predicted_vs_flown(
    sortie: Sortie, slot: ManeuverSlot, tel: Telemetry, d: Debrief
) -> dict[str, Any]:
    """Debrief fields comparing the plan's prediction with the flight (planned cards)."""
    z = sortie.model.prediction(slot.index)
    if z is None:
        return {}
    lag = d.align_lag_s or 0.0
    t = tel["time_s"] - tel["time_s"][0] - lag
    cmp = trajectory_rms(z["time_s"], z["states"], z.get("nz_g"), t, tel.columns)
    out: dict[str, Any] = {"fuel_predicted_lb": float(z["fuel_lb"]), **cmp}
    rat = sortie.model.rationale(slot.index) or {}
    if rat.get("dU_predicted") is not None:
        out["dU_predicted"] = float(rat["dU_predicted"])
    if rat.get("warning"):  # the fixed card flew a card the plan said it cannot fly
        out["predicted_infeasible"] = str(rat["warning"])
    return out
