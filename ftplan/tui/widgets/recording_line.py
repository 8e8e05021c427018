"""The recording line: one line that says, in words and in reverse video, whether data is
being recorded, for how long, and which key does what next."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from rich.text import Text
from textual.reactive import reactive
from textual.widgets import Static


class RecState(StrEnum):
    IDLE = "idle"
    RECORDING = "recording"
    STOPPED = "stopped"
    FAILED = "failed"


@dataclass(frozen=True)
class RecordingView:
    state: RecState
    elapsed_s: float = 0.0
    frames: int = 0
    card_s: float | None = None  # expected duration of the card
    detail: str = ""  # where it was saved, or what failed
    keys: str = ""  # what the next key does, e.g. "[r] start recording"


def recording_keys(state: RecState, has_card: bool, standin: bool) -> str:
    """The key hint at the end of the line. It must fit 100 columns with the rest of a
    RECORDING line (issue 25: at 100x30 the stand-in's hint was cut mid-sentence)."""
    if state is RecState.RECORDING:
        return "[s] stop early (it stops at card end)" if standin else "[s] stop and save"
    if state is RecState.IDLE and has_card:
        return "[r] start recording"
    return ""


def _clock(seconds: float) -> str:
    m, s = divmod(max(seconds, 0.0), 60.0)
    return f"{int(m):02d}:{s:04.1f}"


def recording_renderable(view: RecordingView) -> Text:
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
    if view.keys:
        text.append(f"   {view.keys}", style="italic")
    return text


class RecordingPanel(Static):
    """The recording line, drawn from its `view` (a reactive: redrawn only on change)."""

    view: reactive[RecordingView | None] = reactive(None, init=False)

    def watch_view(self, view: RecordingView | None) -> None:
        self.set_class(view is not None and view.state is RecState.RECORDING, "recording")
        self.update("" if view is None else recording_renderable(view))
