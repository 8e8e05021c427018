"""The telemetry-source interface and the recording loop every source shares."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

from ftplan.cycle.recording import (
    Frame,
    ManeuverRecording,
    RecordingSummary,
    begin_recording,
    require_fly,
)
from ftplan.cycle.status import next_card
from ftplan.sortie.folder import SOURCES, Card, Sortie
from ftplan.telemetry.link import LinkState
from ftplan.telemetry.listener import Listener
from ftplan.telemetry.plausibility import PlausibilityGate
from ftplan.telemetry.recorder import RecordingError

if TYPE_CHECKING:
    from ftplan.settings import Aircraft

Tick = Callable[[ManeuverRecording, Frame, LinkState], None]
"""on_tick(recording, latest frame, link): about once a second while a source records."""


def listener_for(
    source: str,
    host: str = "0.0.0.0",
    port: int = 49003,
    allow_from: Iterable[str] | None = None,
    *,
    aircraft: Aircraft,
    **kwargs: Any,
) -> Listener:
    """The listener a source records through (not started). The stand-in stamps each frame
    with its own simulated time, which stays right at any replay speed; X-Plane's DATA packets
    carry no time, so they are stamped on receipt. Every source's frames pass the aircraft's
    plausibility gate (telemetry/plausibility.py): nonsense is dropped and counted, not
    recorded."""
    if source not in SOURCES:
        raise ValueError(f"unknown source {source!r}")
    clock = "sender" if source == "sim" else "receive"
    gate = PlausibilityGate.for_aircraft(aircraft)
    return Listener(host, port, allow_from=allow_from, clock=clock, gate=gate, **kwargs)


class TelemetrySource(ABC):
    """A source of telemetry frames that can fly or record one card."""

    name: str = ""

    def __init__(self, listener: Listener) -> None:
        self.listener = listener

    # ---- lifecycle

    def start(self) -> TelemetrySource:
        self.listener.start()
        return self

    def stop(self) -> None:
        self.listener.stop()

    def __enter__(self) -> TelemetrySource:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ---- frames

    @property
    def port(self) -> int:
        return self.listener.port

    def subscribe(self, callback: Callable[[Frame], None]) -> Callable[[], None]:
        """Call callback(frame) on the listener thread for every frame; returns unsubscribe."""
        return self.listener.subscribe(callback)

    def link(self) -> LinkState:
        """Link state: frames received, rate, and drops by reason."""
        return self.listener.link()

    # ---- one card

    def record_card(
        self,
        sortie: Sortie,
        force: bool = False,
        limit_s: float | None = None,
        on_tick: Tick | None = None,
    ) -> RecordingSummary:
        """Fly/record the sortie's next card into its folder (phase fly; with force also a
        recording not yet updated, which is moved aside). limit_s: seconds of data to record
        when the source does not end the card itself (default: card duration + 5 s)."""
        require_fly(sortie, force)  # before anything is flown
        card = next_card(sortie)
        self.prepare(card)
        # subscribed before its file exists: every frame after the file appears is recorded
        rec = begin_recording(
            sortie, force=force, source=self.name, link=self.link, subscribe=self.subscribe
        )
        try:
            limit = card.expected_duration_s + 5.0 if limit_s is None else limit_s
            reason, problems = self.fly(rec, limit, on_tick)
        except BaseException:
            rec.close("write_failed" if rec.failure else "interrupted")
            raise
        if rec.failure is not None:  # a full disk: keep what was written, say which file
            reason, problems = "write_failed", (rec.failure,)
        summary = rec.close(reason, problems)  # unsubscribes
        self.recorded(rec, summary)
        if rec.failure is not None:
            raise RecordingError(
                f"{rec.failure}; the {summary.frames} rows before it are kept: free space, "
                f"then `ftplan fly {sortie.path} --force` flies the card again"
            )
        return summary

    def prepare(self, card: Card) -> None:
        """Before the recording opens (the stand-in flies its unrecorded transition)."""
        return None

    @abstractmethod
    def fly(
        self, rec: ManeuverRecording, limit_s: float, on_tick: Tick | None
    ) -> tuple[str, tuple[str, ...]]:
        """Feed the open recording until the card is done: (close reason, problems)."""

    def recorded(self, rec: ManeuverRecording, summary: RecordingSummary) -> None:
        """After the recording closed (e.g. log what the source knows about it)."""
        return None
