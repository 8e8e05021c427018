"""What the main screen needs of the cockpit app (tui/app.py's CockpitApp has it): the screen
reads the sortie, the link and the recording tap, and hands the card's cycle back to the app."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from ftplan.sortie.folder import Sortie
from ftplan.tui.link import CockpitLink
from ftplan.tui.recording import CardRecording, RecordingTap


class Cockpit(Protocol):
    sortie: Sortie | None
    source: str
    live: bool
    clock: Callable[[], float]
    tap: RecordingTap
    link: CockpitLink
    recording: CardRecording | None  # the card's recording, open or just closed
    debrief_drops: dict[str, int] | None

    def open_sortie(self) -> None: ...

    def load_card(self) -> None: ...

    def open_debrief(self) -> None: ...

    def saved_path(self) -> str: ...

    def notify(self, message: str, *, severity: str = ..., timeout: float | None = ...) -> None: ...
