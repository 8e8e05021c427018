"""fit-baseline: lift/fuel/trim models and the GP from the baseline recordings, the evaluation
grid, and U_0 (with the true RMSE and calibration metrics on the stand-in); hyperparameters are
frozen from here on unless gp.refit is every_update (the ftplan profile)."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ftplan.belief.calibration import belief_calibration
from ftplan.belief.kinds import fit_belief
from ftplan.belief.trend import maneuver_trims
from ftplan.core.errors import SortieError
from ftplan.core.fileio import now_iso
from ftplan.cycle.cost import fit_models
from ftplan.cycle.plan import candidates
from ftplan.evaluation.metrics import grid_rmse, weighted_rmse
from ftplan.planners.acquisition import evaluation_grid, grid_weights, weighted_uncertainty
from ftplan.sortie.data import clean_telemetry, gp_training_data, grid_truth
from ftplan.sortie.fitrecord import FitSummary
from ftplan.sortie.folder import Phase, Sortie
from ftplan.sortie.prior import prior_belief, prior_sorties, prior_training_data


def fit_baseline(sortie: Sortie) -> FitSummary:
    sortie.require_phase("fit-baseline", Phase.FIT_BASELINE)
    t0 = time.perf_counter()
    baseline = [s for s in sortie.slots() if s.kind == "baseline"]
    tels = [clean_telemetry(s, sortie.settings) for s in baseline]
    settings = sortie.settings
    # a program's sortie: the earlier sorties' accepted data come first (sortie/prior.py)
    prior = prior_sorties(sortie) if sortie.info.prior else []
    models = fit_models(sortie, baseline, tels, "fit-baseline", prior)
    x0, y0, methods0 = prior_training_data(sortie, prior)
    parts = [gp_training_data(t, settings) for t in tels]
    x = np.vstack([x0, *(p[0] for p in parts)])
    y = np.concatenate([y0, *(p[1] for p in parts)])
    if y.size == 0:
        raise SortieError(f"{sortie.path}: no baseline and no prior data to fit the model on")
    every = [*(t for p in prior for t in p.tels), *tels]
    start = prior_belief(sortie) if prior else None
    grid = np.asarray(evaluation_grid(settings, models), dtype=float)
    # gp.kind: the exact GP, or the sparse one (the grid anchors its inducing inputs)
    belief = fit_belief(
        x, y, settings, anchors=grid, trims=maneuver_trims(every, settings), start=start
    )
    reach = None  # evaluation_grid.weights: reachable weighs what the candidates can reach
    if settings.evaluation_grid.weights == "reachable":
        reach = [c.states for c in candidates(sortie, models)]
    weights = np.asarray(grid_weights(settings, grid, reach), dtype=float)
    mu, var = belief.predict(grid)
    u0 = weighted_uncertainty(var, weights)
    truth = grid_truth(sortie, grid)
    rmse = None if truth is None else weighted_rmse(mu, truth, weights)
    calibration = belief_calibration(belief, grid, weights, truth)
    summary = FitSummary(
        n_train=belief.n,
        U0=u0,
        true_rmse=rmse,
        true_rmse_all=None if truth is None else grid_rmse(mu, truth),
        length_scales=tuple(float(v) for v in belief.kernel.length_scales),
        signal_variance=float(belief.kernel.signal_variance),
        noise_variance=float(belief.noise_variance),
        log_marginal_likelihood=float(belief.log_marginal_likelihood()),
        cm_methods=(*methods0, *(p[2] for p in parts)),
        fit_seconds=time.perf_counter() - t0,
        profile=settings.profile,
        calibration=calibration,
        trend_gate_refused=belief.fit_report.get("trend_gate_refused"),
        broad_ratio=belief.fit_report.get("broad_ratio"),
    )
    # fit.yaml and the event as before for every belief without a refused trend (gp.trend_gate)
    gate = {k: v for k, v in belief.fit_report.items() if k == "trend_gate_refused"}
    record = {**dataclasses.asdict(summary), "fitted": now_iso()}
    for key in ("trend_gate_refused", "broad_ratio"):  # fit.yaml as before without them
        if record[key] is None:
            del record[key]
    sortie.model.save_fit(models, belief, grid, weights, truth, record)
    sortie.log("fit_baseline", U0=u0, n_train=belief.n, true_rmse=rmse, **gate)
    return summary
