"""Recording control: the thread-safe tap that writes frames, and the panel that shows its state.

Frames are written to the recording from the listener's own thread (RecordingTap.on_frame), so
a busy or stalled UI can never lose data; the UI only drains a small buffer for the live plot.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

from rich.text import Text
from textual.widgets import Static


class RecState(StrEnum):
    IDLE = "idle"
    RECORDING = "recording"
    STOPPED = "stopped"
    FAILED = "failed"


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


@dataclass(frozen=True)
class RecordingView:
    state: RecState
    elapsed_s: float = 0.0
    frames: int = 0
    card_s: float | None = None  # expected duration of the card
    detail: str = ""  # where it was saved, or what failed


def _clock(seconds: float) -> str:
    m, s = divmod(max(seconds, 0.0), 60.0)
    return f"{int(m):02d}:{s:04.1f}"


def recording_renderable(view: RecordingView, keys: Callable[[RecState], str]) -> Text:
    text = Text(no_wrap=True, overflow="ellipsis")
    if view.state is RecState.RECORDING:
        text.append(" ● REC  RECORDING ", style="bold white on red")
        text.append(f"  {_clock(view.elapsed_s)}", style="bold")
        if view.card_s is not None:
            text.append(f" / card {view.card_s:.1f} s")
        text.append(f"  {view.frames} frames", style="")
    elif view.state is RecState.STOPPED:
        text.append(" ■ STOPPED ", style="bold black on yellow")
        text.append(f"  {_clock(view.elapsed_s)}  {view.frames} frames  ")
        text.append(view.detail, style="dim")
    elif view.state is RecState.FAILED:
        text.append(" ✖ RECORDING FAILED ", style="bold white on red")
        text.append(f"  {view.detail}")
    else:
        text.append(" ○ NOT RECORDING ", style="bold reverse")
    hint = keys(view.state)
    if hint:
        text.append(f"   {hint}", style="italic")
    return text


def _default_keys(state: RecState) -> str:
    if state is RecState.RECORDING:
        return "[s] stop"
    if state is RecState.IDLE:
        return "[r] start recording"
    return ""


class RecordingPanel(Static):
    """One line that says, in words and in reverse video, whether data is being recorded."""

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__("", id=id, classes=classes)
        self.view: RecordingView | None = None  # None until first shown
        self.key_hint: Callable[[RecState], str] = _default_keys
        self._shown: tuple[RecordingView, str] | None = None

    def show(self, view: RecordingView) -> None:
        hint = self.key_hint(view.state)
        if (view, hint) != self._shown:  # redraw only on change (the app polls at 10 Hz)
            self.view, self._shown = view, (view, hint)
            self.set_class(view.state is RecState.RECORDING, "recording")
            self.update(recording_renderable(view, lambda _state: hint))
