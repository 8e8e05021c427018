"""Help screen and the yes/no confirmation dialog."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical, VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

HELP_TEXT = """\
[b]ftplan cockpit[/b]: one maneuver card at a time, for the test director.

[b]The cycle[/b]
1. Read the card: Mach, pull-up rate, peak g, push-over rate, minimum g, start altitude. \
The plot shows the commanded load factor G(t) against the card's peak and minimum (dashed) \
and the aircraft's structural limits (heavy).
2. Press [b]r[/b] when the pilot is stable on condition: RECORDING starts and the as-flown Nz \
is drawn over the commanded profile (• marks), shifted so its pull-up lines up with the \
command (the legend shows the shift).
3. Press [b]s[/b] after the trailing steady segment: the recording is saved and the debrief \
shows commanded vs flown, tracking error, Mach deviation, fuel burned and data quality.
4. [b]a[/b] accepts it and the next card appears. Baseline cards are fixed: after one, \
nothing is planned; after the last, the baseline fit runs and then the planner, with a \
progress bar, as after every planned card. [b]d[/b] discards it (the \
file is moved aside, never deleted) to fly the card again.

[b]Keys[/b]
  r  start recording          s  stop recording
  a  accept (debrief)         d  discard, fly again (debrief)
  ?  this help                q  quit (asks first while recording, and saves)
  escape or enter closes this help

[b]Link[/b]: RECEIVING = packets arriving; STALE = a short silence; LOST = nothing for a while \
(X-Plane paused, or its Data Output not set to this host and port?). Bad packets are dropped \
and counted by reason; they never stop a recording.

[b]Stand-in[/b]: with --source sim the JSBSim F-16 flies the card when you press r, and the \
recording stops by itself at the card's end.
"""


class HelpScreen(ModalScreen[None]):
    BINDINGS = [
        Binding("escape", "close_help", "close"),
        Binding("enter", "close_help", "close"),
        Binding("question_mark", "close_help", "close", show=False),
        Binding("q", "close_help", "close", show=False),
    ]

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="help-body"):
            yield Static(HELP_TEXT, id="help-text")

    def action_close_help(self) -> None:
        self.dismiss(None)


class ConfirmScreen(ModalScreen[bool]):
    """A question answered with y or n (escape = n)."""

    BINDINGS = [
        Binding("y", "answer(True)", "yes"),
        Binding("n", "answer(False)", "no"),
        Binding("escape", "answer(False)", "no", show=False),
    ]

    def __init__(self, question: str) -> None:
        super().__init__()
        self.question = question

    def compose(self) -> ComposeResult:
        with Vertical(id="confirm-box"):
            yield Static(self.question, id="confirm-text")
            yield Static("[b]y[/b] yes    [b]n[/b] no", id="confirm-keys")

    def action_answer(self, yes: bool) -> None:
        self.dismiss(yes)
