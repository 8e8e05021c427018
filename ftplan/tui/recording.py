"""Recording: the thread-safe tap that writes frames, and the card's recording in progress.

Frames are written to the recording from the listener's own thread (RecordingTap.on_frame), so
a busy or stalled UI can never lose data; the UI only drains a small buffer for the live plot.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ftplan.cycle.recording import ManeuverRecording
    from ftplan.telemetry.link import LinkState


def _frame_time(frame: dict[str, float]) -> float:
    # The sender's clock when it sends one (a faster-than-real-time stand-in), else receive time.
    t = frame.get("sim_time_s", math.nan)
    if t is None or not math.isfinite(t):
        t = frame.get("time_s", math.nan)
    return float(t)


class RecordingTap:
    """Bridges the listener thread to the recording file and the UI (all methods thread-safe)."""

    def __init__(self, buffer_len: int = 20000) -> None:
        self._lock = threading.Lock()
        self._write: Callable[[dict[str, float]], None] | None = None  # the recording's
        self._t0: float | None = None
        self._points: deque[tuple[float, float]] = deque(maxlen=buffer_len)
        self.frames = 0
        self.last_time_s = 0.0  # seconds of data in the current recording
        self.error: str | None = None
        self.latest: dict[str, float] | None = None

    def on_frame(self, frame: dict[str, float]) -> None:
        """Listener callback (listener thread): write if recording, keep the latest frame."""
        with self._lock:
            self.latest = frame
            if self._write is None:
                return
            try:
                self._write(frame)
            except Exception as e:  # a failed write must reach the director, not kill the thread
                self.error = f"recording write failed: {e}"
                return
            self.frames += 1
            t = _frame_time(frame)
            if math.isfinite(t):
                if self._t0 is None:
                    self._t0 = t
                self.last_time_s = t - self._t0
                self._points.append((self.last_time_s, float(frame.get("nz_g", math.nan))))

    def subscribe(self, write: Callable[[dict[str, float]], None]) -> Callable[[], None]:
        """Feed write (a recording's, cycle.begin_recording(subscribe=)) every frame from now
        on; returns the unsubscribe that stops it (the recording's close() calls it)."""
        with self._lock:
            self._write = write
            self._t0 = None
            self._points.clear()
            self.frames = 0
            self.last_time_s = 0.0
            self.error = None

        def unsubscribe() -> None:
            with self._lock:
                if self._write is write:
                    self._write = None

        return unsubscribe

    def stop(self) -> bool:
        """Stop feeding the recording (the caller closes it); whether one was fed."""
        with self._lock:
            was, self._write = self._write is not None, None
            return was

    @property
    def active(self) -> bool:
        with self._lock:
            return self._write is not None

    def drain(self) -> list[tuple[float, float]]:
        """(t since recording start, Nz) points since the last drain, for the live plot."""
        with self._lock:
            out = list(self._points)
            self._points.clear()
            return out


@dataclass
class CardRecording:
    """The card being recorded: the cycle's ManeuverRecording (fed by the tap), when it began on
    the cockpit's clock, and the link's drop counters then (the debrief shows the difference)."""

    rec: ManeuverRecording
    index: int
    started: float
    drops_at_start: dict[str, int] = field(default_factory=dict)

    def drops_since_start(self, link: LinkState | None) -> dict[str, int]:
        if link is None:
            return {}
        since = {k: v - self.drops_at_start.get(k, 0) for k, v in link.drops.items()}
        return {k: v for k, v in since.items() if v}
