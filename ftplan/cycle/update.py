"""update: debrief the newest recording and, once the GP exists, check the belief's prediction
of the maneuver (held out), condition the GP on it, refit the hyperparameters warm-started if
gp.refit is every_update (the ftplan profile; the paper's stay frozen), and record U_k, dU_k,
the true RMSE and the calibration metrics (stand-in)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ftplan.belief.calibration import HeldOutCheck, belief_calibration, heldout_check
from ftplan.belief.gp import GPBelief
from ftplan.belief.kinds import at_size
from ftplan.core.errors import SortieError
from ftplan.core.fileio import atomic_write_yaml
from ftplan.cycle.cost import predicted_vs_flown, refit_on_flown
from ftplan.cycle.status import baseline_card
from ftplan.evaluation.metrics import du_step, grid_rmse, weighted_rmse
from ftplan.maneuvers.profile import duration_s
from ftplan.planners.acquisition import weighted_uncertainty
from ftplan.sortie import acceptance
from ftplan.sortie.data import (
    gp_training_data,
    last_fuel_and_mach,
    recording_source,
    telemetry,
)
from ftplan.sortie.debrief import Debrief, flight_quality
from ftplan.sortie.folder import Phase, Sortie


def update(sortie: Sortie, accept_partial: bool = False) -> Debrief:
    """Ingest the newest recording: its debrief, and after fit-baseline the GP update. An
    incomplete recording (acceptance.py) is refused unless accept_partial, which marks the
    debrief."""
    sortie.require_phase("update", Phase.UPDATE)
    slot = sortie.slots()[-1]
    card = sortie.read_card(slot)
    flight = sortie.settings.flight
    cleaned = acceptance.clean(telemetry(slot), sortie.settings.aircraft)
    found = acceptance.problems(cleaned, card.maneuver, flight, duration_s(card.maneuver, flight))
    if found.hard or (found and not accept_partial):
        raise acceptance.refusal(slot.telemetry_path, found, sortie.path)
    tel = cleaned.telemetry
    prev = last_fuel_and_mach(sortie, before=slot.index)
    d = flight_quality(
        slot.index,
        slot.kind,
        card.maneuver,
        sortie.settings.flight,
        tel.columns,
        recording_source(sortie, slot),
        None if prev is None else prev[0],
    )
    d = dataclasses.replace(d, **acceptance.debrief_fields(cleaned, found))
    if slot.kind == "planned":
        d = _condition(sortie, d, *gp_training_data(tel, sortie.settings))
        d = dataclasses.replace(d, **predicted_vs_flown(sortie, slot, tel, d))
        if sortie.settings.cost_model.refit:  # ftplan: cost models learn from every card
            sortie.model.save_models(refit_on_flown(sortie))
    atomic_write_yaml(slot.debrief_path, d.to_dict())
    sortie.log("updated", index=slot.index, dU=d.dU, U=d.U, true_rmse=d.true_rmse)
    if slot.kind == "baseline" and slot.index < sortie.n_baseline:
        sortie.write_card(baseline_card(sortie, slot.index + 1))
    return d


def _condition(sortie: Sortie, d: Debrief, x: np.ndarray, y: np.ndarray, method: str) -> Debrief:
    """The belief half of a planned maneuver's debrief; saves the conditioned GP."""
    state = sortie.model.load()
    previous = sortie.debriefs()
    # held-out check before ingest (None on a re-run that finds the data already in)
    heldout: HeldOutCheck | None = heldout_check(state.belief, x, y)
    n_before = state.belief.n
    belief = _ingest(sortie, previous, state.belief, x, y)
    if belief.n == n_before:
        heldout = None
    belief = at_size(belief, sortie.settings, state.grid)  # gp.sparse_above: exact -> sparse
    refit = _refit_due(sortie, previous, belief.n)
    if refit:
        belief = belief.refit(sortie.settings)
    calibration = belief_calibration(belief, state.grid, state.weights, state.true_cm)
    mu, var = belief.predict(state.grid)
    u = weighted_uncertainty(var, state.weights)
    u_prev = next((p.U for p in reversed(previous) if p.U is not None), state.U0)
    cum_prev = next((p.cum_dU for p in reversed(previous) if p.cum_dU is not None), 0.0)
    du = du_step(u_prev, u, state.U0)
    rmse = rmse_all = None
    if state.true_cm is not None:
        rmse = weighted_rmse(mu, state.true_cm, state.weights)
        rmse_all = grid_rmse(mu, state.true_cm)
    sortie.model.save_belief(belief)
    return dataclasses.replace(
        d,
        cm_method=method,
        n_train=belief.n,
        U=u,
        U0=state.U0,
        dU=du,
        cum_dU=cum_prev + du,
        true_rmse=rmse,
        calibration=calibration,
        heldout=heldout,
        refit=refit,
        true_rmse_all=rmse_all,
    )


def _refit_due(sortie: Sortie, previous: list[Debrief], n: int) -> bool:
    """gp.refit every_update: refit now, or (gp.refit_growth > 0) once n has grown by that
    fraction since the last refit (or fit-baseline)."""
    gp = sortie.settings.gp
    if gp.refit != "every_update":
        return False
    if gp.refit_growth <= 0:
        return True
    last = next((p.n_train for p in reversed(previous) if p.refit and p.n_train), None)
    n_last = int(last) if last is not None else int(sortie.model.fit_record()["n_train"])
    return n >= (1.0 + gp.refit_growth) * n_last


def _ingest(
    sortie: Sortie, previous: list[Debrief], belief: GPBelief, x: np.ndarray, y: np.ndarray
) -> GPBelief:
    """Condition on the newest maneuver once: an update killed after saving the GP but before
    its debrief must not add the same data twice when it is run again."""
    prev = [d.n_train for d in previous if d.n_train is not None]
    n_before = int(prev[-1]) if prev else int(sortie.model.fit_record()["n_train"])
    if belief.n == n_before + len(y) and np.allclose(belief.y[n_before:], y):
        return belief  # already ingested
    if belief.n != n_before:
        raise SortieError(
            f"{sortie.model.belief_file()}: holds {belief.n} training points, the debriefs "
            f"account for {n_before}; the model folder was changed by hand"
        )
    return belief.add_data(x, y)
