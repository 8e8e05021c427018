"""Recording a card: its telemetry.csv and recording.yaml in the maneuver's folder."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ftplan.core.errors import SortieError
from ftplan.core.fileio import atomic_write_yaml, move_aside, now_iso
from ftplan.cycle.status import next_card
from ftplan.sortie.folder import Card, ManeuverSlot, Phase, Sortie
from ftplan.telemetry.link import LinkState
from ftplan.telemetry.recorder import Recorder, RecordingError, has_data_rows
from ftplan.telemetry.tally import LinkTally


@dataclass(frozen=True)
class RecordingSummary:
    """recording.yaml: how a maneuver's recording ended."""

    index: int
    kind: str
    maneuver_id: str
    source: str
    frames: int
    duration_s: float
    started: str
    ended: str
    reason: str  # complete | duration | interrupted | stopped | discarded | write_failed
    path: str  # telemetry CSV, relative to the sortie folder
    problems: tuple[str, ...] = ()  # what the stand-in's pilot reports (e.g. peak not reached)
    link: dict[str, Any] | None = None  # the link during the recording (telemetry/tally.py)


Frame = dict[str, float]
Subscribe = Callable[[Callable[[Frame], None]], Callable[[], None]]
"""subscribe(write) -> unsubscribe, as Listener.subscribe: write is called for every frame."""


class ManeuverRecording:
    """A maneuver being recorded into its folder. Thread-safe write(); close() or discard().

    With subscribe, the recording subscribes its write() before it creates telemetry.csv, so
    once the file exists every frame reaches it: the frames that come before the header is
    written are held and written right after it, in order; close() and discard() unsubscribe.
    """

    def __init__(
        self,
        sortie: Sortie,
        card: Card,
        slot: ManeuverSlot,
        source: str,
        link: Callable[[], LinkState] | None = None,
        subscribe: Subscribe | None = None,
    ) -> None:
        self.sortie = sortie
        self.card = card
        self.slot = slot
        self.source = source
        self.started = now_iso()
        self._lock = threading.Lock()
        self._recorder: Recorder  # set once telemetry.csv is open
        self._early: list[Frame] | None = []  # frames that came before it opened; then None
        self._first_t: float | None = None
        self._last_t: float | None = None
        self.summary: RecordingSummary | None = None
        # the first write error (a full disk): later frames are not written, the card ends
        self.failure: str | None = None
        # the listener's counters and state changes during this recording -> recording.yaml
        self.tally = None if link is None else LinkTally(link, lambda: self.elapsed_s)
        self._unsubscribe = None if subscribe is None else subscribe(self.write)
        try:
            self._open(Recorder(slot.telemetry_path, card.maneuver.id))
        except BaseException:
            self._detach()
            raise
        sortie.log("recording_started", index=card.index, source=source)

    def _open(self, recorder: Recorder) -> None:
        with self._lock:  # a frame arriving now waits, then follows the early ones
            try:
                for frame in self._early or ():
                    recorder.write(frame)
            except BaseException:
                recorder.close()
                raise
            self._recorder, self._early = recorder, None

    def _detach(self) -> None:
        unsubscribe, self._unsubscribe = self._unsubscribe, None
        if unsubscribe is not None:
            unsubscribe()

    @property
    def frames(self) -> int:
        return self._recorder.rows

    @property
    def elapsed_s(self) -> float:
        if self._first_t is None or self._last_t is None:
            return 0.0
        return self._last_t - self._first_t

    def write(self, frame: Frame) -> None:
        with self._lock:
            if self.summary is not None or self.failure is not None:
                return  # closed (late frames are not part of this maneuver), or failed
            if self._early is not None:
                self._early.append(frame)
            else:
                try:
                    self._recorder.write(frame)
                except RecordingError as e:  # on the listener thread: the source ends the card
                    self.failure = str(e)
                    return
            t = frame.get("time_s", math.nan)
            if t is not None and math.isfinite(t):
                self._first_t = t if self._first_t is None else self._first_t
                self._last_t = t

    def poll_link(self) -> LinkState | None:
        """Note a link state change for recording.yaml (call about once a second)."""
        return None if self.tally is None else self.tally.poll()

    def _summary(
        self,
        reason: str,
        path: str,
        problems: tuple[str, ...],
        link: dict[str, Any] | None = None,
    ) -> RecordingSummary:
        return RecordingSummary(
            index=self.card.index,
            kind=self.card.kind,
            maneuver_id=self.card.maneuver.id,
            source=self.source,
            frames=self._recorder.rows,
            duration_s=self.elapsed_s,
            started=self.started,
            ended=now_iso(),
            reason=reason,
            path=path,
            problems=tuple(problems),
            link=link,
        )

    def close(self, reason: str = "stopped", problems: tuple[str, ...] = ()) -> RecordingSummary:
        self._detach()
        with self._lock:
            if self.summary is not None:
                return self.summary
            try:
                self._recorder.close()
            except RecordingError as e:  # the rows written so far stay readable
                self.failure = self.failure or str(e)
                reason = "write_failed"
            rel = str(self.slot.telemetry_path.relative_to(self.sortie.path))
            link = None if self.tally is None else self.tally.summary()
            self.summary = self._summary(reason, rel, problems, link)
        atomic_write_yaml(self.slot.recording_path, self.summary)
        self.sortie.log(
            "recording_closed",
            index=self.card.index,
            frames=self.summary.frames,
            reason=reason,
            problems=list(problems),
            link=self.summary.link,
        )
        return self.summary

    def discard(self) -> Path:
        """Close and move the recording aside (kept under discarded/); the card can be re-flown."""
        self._detach()
        with self._lock:
            self._recorder.close()
            self.summary = self.summary or self._summary("discarded", "", ())
        return discard_recording(self.sortie, self.slot)


def discard_recording(sortie: Sortie, slot: ManeuverSlot) -> Path:
    """Move a not-yet-updated recording aside so its card can be flown again."""
    if slot.updated:
        raise SortieError(f"{slot.path}: already ingested by update; it cannot be discarded")
    dest = move_aside(slot.telemetry_path)
    if slot.recording_path.exists():
        move_aside(slot.recording_path)
    sortie.log("recording_discarded", index=slot.index, moved_to=str(dest))
    return dest


def require_fly(sortie: Sortie, force: bool = False) -> Phase:
    """Raise unless a card can be flown now: phase fly, or phase update with force (the
    recording not yet updated is then flown again). Changes nothing."""
    sortie.require_flyable()  # an imported sortie holds flight-test data: never flown into
    ph = sortie.phase
    if ph is Phase.UPDATE and not force:
        slot = sortie.slots()[-1]
        if not has_data_rows(slot.telemetry_path):  # the one way out `status` names too
            raise SortieError(
                f"{slot.telemetry_path}: no data rows (fly stopped before any telemetry came); "
                f"run `ftplan fly {sortie.path} --force`"
            )
        raise SortieError(
            f"{sortie.path}: card {len(sortie.slots()):02d} is already recorded; run "
            f"`ftplan update {sortie.path}`, or `ftplan fly {sortie.path} --force` to move the "
            "recording aside and fly it again"
        )
    if ph is not Phase.UPDATE:
        sortie.require_phase("fly", Phase.FLY)
    return ph


def begin_recording(
    sortie: Sortie,
    force: bool = False,
    source: str | None = None,
    link: Callable[[], LinkState] | None = None,
    subscribe: Subscribe | None = None,
) -> ManeuverRecording:
    """Open the next card's telemetry.csv. With force, a recording not yet updated is moved
    aside (never destroyed) and the card is flown again. link: the listener's link(), whose
    counters during the recording go into recording.yaml. subscribe: the listener's
    subscribe(), called before the file is created (so a frame in between is not lost)."""
    if require_fly(sortie, force) is Phase.UPDATE:
        discard_recording(sortie, sortie.slots()[-1])
    card = next_card(sortie)
    slot = sortie.slot_for(card.index)
    try:
        return ManeuverRecording(sortie, card, slot, source or sortie.source, link, subscribe)
    except RecordingError as e:
        raise SortieError(str(e)) from None
