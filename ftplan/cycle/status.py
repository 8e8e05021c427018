"""Where a sortie stands (status) and the card to fly now (next_card)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ftplan.core.errors import SortieError
from ftplan.maneuvers.profile import duration_s
from ftplan.sortie.folder import Card, Phase, Sortie


@dataclass(frozen=True)
class SortieStatus:
    name: str
    policy: str
    source: str
    profile: str
    phase: str
    next_command: str
    baseline_done: int
    baseline_total: int
    planned_done: int
    planned_total: int
    cards: tuple[str, ...]  # one line per maneuver folder, in order

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def status(sortie: Sortie) -> SortieStatus:
    slots = sortie.slots()
    lines = []
    for s in slots:
        state = "updated" if s.updated else ("recorded" if s.recorded else "to fly")
        if state == "recorded" and not s.recording_path.exists():
            # the recorder writes recording.yaml when it closes: without it a fly is still
            # running or was killed; update ingests what was saved, --force flies it again
            state = "still recording, or cut short: update uses it, fly --force redoes it"
        label = sortie.read_card(s).maneuver.label() if s.card_path.exists() else "?"
        lines.append(f"{s.path.name}  {label}  [{state}]")
    return SortieStatus(
        name=sortie.name,
        policy=sortie.policy,
        source=sortie.source,
        profile=sortie.settings.profile,
        phase=sortie.phase.value,
        next_command=sortie.next_command(),
        baseline_done=sum(1 for s in slots if s.kind == "baseline" and s.updated),
        baseline_total=sortie.n_baseline,
        planned_done=sum(1 for s in slots if s.kind == "planned" and s.updated),
        planned_total=sortie.n_planned,
        cards=tuple(lines),
    )


def baseline_card(sortie: Sortie, index: int) -> Card:
    m = sortie.settings.baseline[index - 1]
    return Card(
        index=index,
        kind="baseline",
        k=index,
        total=sortie.n_baseline,
        maneuver=m,
        expected_duration_s=duration_s(m, sortie.settings.flight),
        rationale="baseline: shared initialisation of the GP (Sec. IV-A)",
    )


def next_card(sortie: Sortie) -> Card:
    """The card to fly now (phase fly), or the one awaiting update (phase update)."""
    ph = sortie.phase
    if ph is Phase.UPDATE:
        return sortie.read_card(sortie.slots()[-1])
    sortie.require_phase("fly", Phase.FLY)
    slot = sortie.pending_slot()
    if slot is not None and slot.card_path.exists():
        return sortie.read_card(slot)
    index = len(sortie.slots()) + 1 if slot is None else slot.index
    if index > sortie.n_baseline:  # a planned folder without its card: plan again
        raise SortieError(f"{sortie.slot_for(index).path}: no card.yaml; run `ftplan plan`")
    card = baseline_card(sortie, index)
    sortie.write_card(card)
    return card
