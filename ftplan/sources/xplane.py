"""X-Plane as a telemetry source: DATA packets on a UDP port (or RREF replies) while the pilot
flies the card.

``xplane`` (11, 12, auto) picks the version's channel map; telemetry that does not fit it is
refused (telemetry/xpversion.py): the recording closes as "refused", is moved aside, and
record_card raises a one-line SortieError. ``rref`` (HOST[:PORT] or auto) subscribes every
channel over RREF instead of waiting for ticked Data Output rows (telemetry/xpconnect.py).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import TYPE_CHECKING

from ftplan.core.errors import SortieError
from ftplan.cycle.recording import ManeuverRecording, RecordingSummary, discard_recording
from ftplan.sources.base import Frame, TelemetrySource, Tick, listener_for
from ftplan.telemetry.xpconnect import connect, map_notes

if TYPE_CHECKING:
    from ftplan.settings import Aircraft


class XPlaneSource(TelemetrySource):
    """Records what X-Plane sends for limit_s seconds of data; Ctrl-C stops and keeps it."""

    name = "xplane"

    def __init__(
        self,
        host: str = "0.0.0.0",
        port: int = 49003,
        allow_from: Iterable[str] | None = None,
        poll_s: float = 1.0,
        xplane: str = "auto",
        rref: str | None = None,
        *,
        aircraft: Aircraft,
    ) -> None:
        # aircraft: the sortie's config; its name picks the X-Plane map's surface index, its
        # limits the plausibility gate every frame passes
        self.selector, self.rref_to = connect(xplane, rref, aircraft.name)
        super().__init__(
            listener_for(
                "xplane",
                host,
                port,
                allow_from,
                aircraft=aircraft,
                selector=self.selector,
                rref_to=self.rref_to,
            )
        )
        self.poll_s = poll_s
        self._noted = False

    def notes(self) -> list[str]:
        """Once, when the version is known: which map is in use and what in it is unconfirmed."""
        if self._noted or self.selector.cfg is None:
            return []
        self._noted = True
        return map_notes(self.selector, self.rref_to is not None)

    def fly(
        self, rec: ManeuverRecording, limit_s: float, on_tick: Tick | None
    ) -> tuple[str, tuple[str, ...]]:
        latest: Frame = {}
        unsubscribe = self.subscribe(latest.update)
        try:
            while rec.elapsed_s < limit_s:
                time.sleep(self.poll_s)
                if self.listener.refused:  # the wire does not fit the map: keep nothing of it
                    return "refused", (self.listener.refused,)
                if rec.failure is not None:  # telemetry.csv cannot be written (disk full)
                    return "write_failed", (rec.failure,)
                link = rec.poll_link() or self.link()  # state changes -> recording.yaml
                if on_tick is not None:
                    on_tick(rec, latest, link)
        except KeyboardInterrupt:
            return "interrupted", ()
        finally:
            unsubscribe()
        return "duration", ()

    def recorded(self, rec: ManeuverRecording, summary: RecordingSummary) -> None:
        if summary.reason != "refused":
            return
        moved = discard_recording(rec.sortie, rec.slot)
        kept = f"the {summary.frames} frames before were moved aside to {moved}"
        raise SortieError(
            f"{summary.problems[0]}; " + (kept if summary.frames else "nothing was recorded")
        )
