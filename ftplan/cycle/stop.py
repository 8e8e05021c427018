"""A program's sortie stops planning once its spec is met (spec.yaml in the sortie folder,
evaluation/spec.py): end.yaml records why, as a spent fuel budget does (cycle/budget.py)."""

from __future__ import annotations

from ftplan.core.errors import ConfigError, SortieError
from ftplan.core.fileio import atomic_write_yaml, now_iso
from ftplan.evaluation.spec import (
    SPEC_FILE,
    Spec,
    SpecResult,
    evaluate_spec,
    load_spec,
    open_points,
)
from ftplan.sortie.folder import Sortie
from ftplan.sortie.store import ModelState


def sortie_spec(sortie: Sortie) -> Spec | None:
    """The spec the sortie stops at (None: a sortie of its own, stopped by count or budget)."""
    path = sortie.path / SPEC_FILE
    if not path.exists():
        return None
    try:
        return load_spec(path)
    except ConfigError as e:
        raise SortieError(str(e)) from None


def spec_now(sortie: Sortie, state: ModelState) -> tuple[Spec, SpecResult] | None:
    spec = sortie_spec(sortie)
    if spec is None:
        return None
    return spec, evaluate_spec(spec, state.belief, state.grid, state.weights, state.models,
                               sortie.settings)  # fmt: skip


def end_by_spec(sortie: Sortie, state: ModelState) -> tuple[Spec, SpecResult] | None:
    """Check the sortie's spec on the belief and mark the sortie done (end.yaml) when it is met.
    Returns (spec, result), None for a sortie without a spec: the plan that follows takes its
    targets from this result rather than evaluating the spec again."""
    checked = spec_now(sortie, state)
    if checked is None:
        return None
    spec, result = checked
    # the program's burn-down reads these: the spec metric the planner saw before each card
    sortie.log(
        "spec_check",
        index=len(sortie.slots()) + 1,
        n_train=state.belief.n,
        cm_2sigma=result.cm_2sigma,
        derivatives_met=result.derivatives_met,
        met=result.met,
        open=open_points(spec, result),  # the cockpit's program line (program/standing.py)
    )
    if not result.met:
        return checked
    record = {
        "reason": "spec met",
        "cm_2sigma": result.cm_2sigma,
        "cm_level": result.cm_level,
        "statistic": result.statistic,
        "n_train": state.belief.n,
        "ended": now_iso(),
    }
    atomic_write_yaml(sortie.end_path, record)
    sortie.log("spec_met", **{k: v for k, v in record.items() if k != "ended"})
    return checked
