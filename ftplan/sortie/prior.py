"""A program's sortie starts from the data of the sorties flown before it (sortie.yaml `prior:`,
folders relative to this one, written by ftplan/program/). What carries over is what reached
those sorties' models: every updated (debriefed, hence accepted) recording, read and cleaned
as the sortie's own (sortie/data.py), and the last prior sortie's GP as the warm start of the
hyperparameters. A sortie without `prior:` is unchanged by all of this."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ftplan.belief.gp import GPBelief
from ftplan.core.errors import FtplanError, SortieError
from ftplan.sortie.data import clean_telemetry, gp_training_data
from ftplan.sortie.folder import ManeuverSlot, Sortie
from ftplan.telemetry.recorder import Telemetry


@dataclass(frozen=True)
class PriorSortie:
    """One earlier sortie: its updated maneuvers and their cleaned recordings, in order."""

    sortie: Sortie
    slots: list[ManeuverSlot]
    tels: list[Telemetry]


def prior_paths(sortie: Sortie) -> list[Path]:
    return [(sortie.path / p).resolve() for p in sortie.info.prior]


def prior_sorties(sortie: Sortie) -> list[PriorSortie]:
    """The sorties of `prior:`, in order, with what of each reached its model."""
    out = []
    for path in prior_paths(sortie):
        try:
            earlier = Sortie.load(path)
        except SortieError as e:
            raise SortieError(f"{sortie.path / 'sortie.yaml'}: prior: {e}") from None
        slots = [s for s in earlier.slots() if s.updated]
        out.append(
            PriorSortie(earlier, slots, [clean_telemetry(s, sortie.settings) for s in slots])
        )
    return out


def prior_training_data(
    sortie: Sortie, prior: list[PriorSortie] | None = None
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """GP inputs and Cm of every prior sample, as each prior sortie's own update computed them
    (gp_training_data with this sortie's settings: same aircraft, same stride)."""
    prior = prior_sorties(sortie) if prior is None else prior
    parts = [gp_training_data(t, sortie.settings) for p in prior for t in p.tels]
    if not parts:
        return np.empty((0, 8)), np.empty(0), ()
    return (
        np.vstack([p[0] for p in parts]),
        np.concatenate([p[1] for p in parts]),
        tuple(p[2] for p in parts),
    )


def prior_belief(sortie: Sortie) -> GPBelief | None:
    """The newest prior sortie's belief (its hyperparameters warm-start this sortie's fit)."""
    for path in reversed(prior_paths(sortie)):
        try:
            earlier = Sortie.load(path)
            if earlier.model.fitted:
                return earlier.model.load().belief
        except FtplanError as e:
            raise SortieError(f"{sortie.path / 'sortie.yaml'}: prior: {e}") from None
    return None
