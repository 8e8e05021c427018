"""Spec-directed planning (issue 24): a program's sortie plans toward what keeps its spec open.

The sortie's wIVR (J_acq = sum_i w_i dvar_i over the reachable Cm grid, per fuel) does not know
the spec: the spec is a percentile of the Cm 2 sigma and per-Mach derivative bands, while the
integrated variance rewards the cheapest variance. With a seed-1 program the wIVR flew the
cheap M0.5 card 13 of 14 times in sorties 2-3 while M1.0's Cm_alpha and Cm_qhat bands stayed
open. Here the acquisition's targets (planners/targets.py) are the spec's own quantities:

- Cm: the reachable grid points (weights > 0), tau = (level / 2)^2, while the spec's Cm
  statistic is above its level (once it is met they carry no weight); each point weighs
  1 / (tau n_reach), so the Cm part counts like one band;
- derivatives (program.derivatives: true): Cm_alpha, Cm_de and Cm_qhat at every Mach of the
  trim line (evaluation/stability.py, the states the spec is judged at), each a central
  difference of the latent Cm (belief/derivatives.py gives the same variance in closed form),
  tau = (band / 2)^2, weight 1 / tau.

With the excess e_t = (var_t - tau_t)^+ as the search's state, w_t e_t = (2 sigma_t / band)^2 - 1
is how far target t is from met in units of its own band, and a card's J_acq is how much of
that it closes: a met target (e = 0) draws nothing, the furthest open one draws most.

program.derivatives: false keeps Cm targets only, and lets the bands weigh the Cm grid instead:
at a Mach with an open band every reachable point there is a target with tau = 0 (its whole
variance), weighted by the band's excess (2 sigma / band)^2 - 1 of the worst band there.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ftplan.cycle.stop import sortie_spec
from ftplan.evaluation.spec import DERIVATIVES, Spec, SpecResult, evaluate_spec
from ftplan.evaluation.stability import qhat_factor, trim_line
from ftplan.planners.targets import Targets

if TYPE_CHECKING:
    from ftplan.aero import AeroModels
    from ftplan.belief.gp import GPBelief
    from ftplan.settings import Settings
    from ftplan.sortie.folder import Sortie
    from ftplan.sortie.store import ModelState

# (spec key, state column) of each band; Cm_qhat is dCm/dQ times 2V / cbar
BAND_COLUMNS = (("cm_alpha", 6), ("cm_de", 7), ("cm_qhat", 4))
FD_STEP = 3e-4  # central-difference step in the GP's scaled [0, 1] units: O(h^2) ~ 1e-5 rel.


def sortie_targets(
    sortie: Sortie, state: ModelState, checked: tuple[Spec, SpecResult] | None = None
) -> Targets | None:
    """The sortie's spec targets, or None: no spec (a sortie of its own) or the setting off,
    and the sortie plans on its wIVR exactly as without a program. `checked`: the spec and its
    result on this state, as the plan's stop step (cycle/stop.end_by_spec) just evaluated it."""
    settings = sortie.settings
    if not settings.program.spec_directed:
        return None
    if checked is None:
        spec = sortie_spec(sortie)
        if spec is None:
            return None
        checked = (spec, evaluate_spec(spec, state.belief, state.grid, state.weights,
                                       state.models, settings))  # fmt: skip
    spec, now = checked
    return spec_targets(spec, state.belief, state.grid, state.weights, state.models, settings, now)


def derivative_functionals(
    belief: GPBelief, models: AeroModels, settings: Settings, spec: Spec
) -> tuple[np.ndarray, np.ndarray, list[str], list[float]]:
    """(points (2K, 8), combine (K, 2K), labels, bands) of the spec's derivative bands along
    the trim line: row k is (f(t + h e_d) - f(t - h e_d)) / 2h, times 2V / cbar for Cm_qhat."""
    trim = trim_line(settings, models)
    qf = qhat_factor(trim, settings.aircraft.mean_chord_ft)
    span = belief.scaling.span
    points, rows, labels, bands = [], [], [], []
    for i, t in enumerate(trim):
        for key, col in BAND_COLUMNS:
            band = getattr(spec.derivatives, key)
            if band is None:
                continue
            h = FD_STEP * float(span[col])
            up, down = t.copy(), t.copy()
            up[col] += h
            down[col] -= h
            scale = (qf[i] if key == "cm_qhat" else 1.0) / (2.0 * h)
            rows.append((len(points), len(points) + 1, scale))
            points += [up, down]
            labels.append(f"{key} M{t[0]:.2f}")
            bands.append(float(band))
    combine = np.zeros((len(rows), len(points)))
    for k, (p, m, scale) in enumerate(rows):
        combine[k, p], combine[k, m] = scale, -scale
    return np.array(points).reshape(-1, 8), combine, labels, bands


def spec_targets(
    spec: Spec,
    belief: GPBelief,
    grid: np.ndarray,
    weights: np.ndarray,
    models: AeroModels,
    settings: Settings,
    now: SpecResult | None = None,
) -> Targets | None:
    """The targets of the module doc on this belief; None when nothing is open (the spec is
    met, so the sortie does not plan). `now`: the spec's result on this belief, if evaluated."""
    reach = np.flatnonzero(np.asarray(weights, float) > 0)
    if now is None:
        now = evaluate_spec(spec, belief, grid, weights, models, settings)
    if now.met:
        return None
    cm = spec.cm_2sigma
    tau_cm = (cm.level / 2.0) ** 2
    dpts, dcomb, dlabels, bands = derivative_functionals(belief, models, settings, spec)
    tau_d = (np.array(bands) / 2.0) ** 2
    use_bands = settings.program.derivatives

    cm_w = np.full(reach.size, 0.0 if now.cm_2sigma <= cm.level else 1.0 / (tau_cm * reach.size))
    cm_tau = np.full(reach.size, tau_cm)
    if not use_bands:  # the bands as weights on the Cm grid of their Mach
        for m in now.machs:
            worst = max(
                ((m.derivatives_2sigma[k] / b) ** 2 - 1.0 for k, b in _bands(spec)), default=0.0
            )
            at = np.isclose(grid[reach, 0], m.mach, atol=1e-6)
            if worst > 0:  # the whole variance counts (tau 0), weighed by how far it is open
                cm_w[at] += worst / (tau_cm * reach.size)
                cm_tau[at] = 0.0
    keep = cm_w > 0
    n_cm = int(keep.sum())
    points = [grid[reach[keep]]]
    labels = [f"cm M{grid[i, 0]:.2f}" for i in reach[keep]]
    level = [cm_tau[keep]]
    w = [cm_w[keep]]
    if use_bands and dlabels:
        points.append(dpts)
        labels += dlabels
        level.append(tau_d)
        w.append(1.0 / tau_d)
    pts = np.vstack(points)
    combine = np.zeros((len(labels), pts.shape[0]))
    combine[np.arange(n_cm), np.arange(n_cm)] = 1.0
    if use_bands and dlabels:
        combine[n_cm:, n_cm:] = dcomb
    return Targets(
        points=pts,
        combine=combine,
        level_var=np.concatenate(level),
        weights=np.concatenate(w),
        labels=tuple(labels),
        per_lb=settings.program.reward == "per_lb",
    )


def _bands(spec: Spec) -> list[tuple[str, float]]:
    return [(k, b) for k in DERIVATIVES if (b := getattr(spec.derivatives, k)) is not None]
