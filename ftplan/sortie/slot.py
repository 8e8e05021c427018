"""One maneuver of a sortie: its folder maneuvers/NN_<kind>/ (ManeuverSlot) and the card it
holds (Card, card.yaml). The Sortie (ftplan/sortie.py) finds, orders and validates the folders."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ftplan.maneuvers.card import Maneuver


@dataclass(frozen=True)
class Card:
    """A maneuver card: what to fly next and why (card.yaml)."""

    index: int  # 1-based position in the sortie
    kind: str  # baseline | planned
    k: int  # 1-based position within its kind
    total: int  # how many cards of this kind the sortie has
    maneuver: Maneuver
    expected_duration_s: float
    expected_fuel_lb: float | None = None  # base + transition fuel, once the models exist
    rationale: str | None = None  # one-line summary of why (planned cards)

    @property
    def slot(self) -> str:
        return f"{self.index:02d}_{self.kind}"

    def title(self) -> str:
        return f"{self.kind} {self.k}/{self.total}: {self.maneuver.label()}"

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["maneuver"] = self.maneuver.to_dict()
        return d


TELEMETRY_FILE = "telemetry.csv"
DEBRIEF_FILE = "debrief.yaml"


@dataclass(frozen=True)
class ManeuverSlot:
    """One maneuvers/NN_<kind>/ folder as found on disk."""

    index: int
    kind: str
    path: Path

    @property
    def card_path(self) -> Path:
        return self.path / "card.yaml"

    @property
    def telemetry_path(self) -> Path:
        return self.path / TELEMETRY_FILE

    @property
    def recording_path(self) -> Path:
        return self.path / "recording.yaml"

    @property
    def debrief_path(self) -> Path:
        return self.path / DEBRIEF_FILE

    @property
    def recorded(self) -> bool:
        return self.telemetry_path.exists()

    @property
    def updated(self) -> bool:
        return self.debrief_path.exists()
