"""Debrief screen after a recording stops: commanded vs flown, tracking, Mach, fuel, data quality.

The director accepts (the model is updated and the next card planned) or discards the recording
(moved aside, never deleted) and flies the card again.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from rich.console import RenderableType
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import Footer, Static

from ftplan.maneuvers.card import Maneuver
from ftplan.presentation import MISSING, Row, flight_rows
from ftplan.presentation.table import rows_table
from ftplan.settings import Flight
from ftplan.sortie.debrief import Debrief
from ftplan.telemetry.recorder import GapSummary
from ftplan.tui.screens.help import ConfirmScreen
from ftplan.tui.widgets.profile import ProfilePlot

DebriefChoice = Literal["accept", "discard"]


@dataclass(frozen=True)
class DebriefView:
    """One recorded maneuver before update: the flying half of its debrief (None when the
    recording could not be read), the link's drops and what acceptance.py found incomplete."""

    title: str  # e.g. "baseline 2/3: M0.70 +2.0/-1.0 g ..."
    maneuver: Maneuver
    quality: Debrief | None  # debrief.flight_quality of the saved telemetry
    gaps: GapSummary | None = None
    drops: dict[str, int] | None = field(default_factory=dict)  # None: not known (reopened)
    flown_t: Sequence[float] = ()
    flown_nz: Sequence[float] = ()
    path: str = ""
    notes: tuple[str, ...] = ()
    after_accept: str = "update the model, then plan the next card"  # preview.after_accept


def drops_row(drops: dict[str, int] | None) -> Row:
    """What the listener dropped while recording (by reason)."""
    if drops is None:
        return Row("link drops", f"{MISSING} (earlier session)", style="dim")
    dropped = sum(drops.values())
    if not dropped:
        return Row("link drops", "0")
    reasons = ", ".join(f"{k} {v}" for k, v in sorted(drops.items()) if v)
    return Row("link drops", f"{dropped}: {reasons}", style="warn")


def debrief_rows(view: DebriefView) -> list[Row]:
    rows = [] if view.quality is None else flight_rows(view.quality, view.gaps)
    rows.append(drops_row(view.drops))
    rows += [Row("note", n, style="warn") for n in view.notes]
    return rows


def debrief_table(view: DebriefView) -> RenderableType:
    return rows_table(debrief_rows(view), label_width=12)


def keys_text(view: DebriefView, width: int = 31) -> str:
    """What a and d do, in words, folded to the side panel's width (34 less padding and its
    border) with a hanging indent:
    what accepting runs depends on the card (issue 25: planning is not run after a baseline)."""
    accept = textwrap.wrap(
        f"a accept: {view.after_accept}", width, subsequent_indent="   ", break_on_hyphens=False
    )
    accept[0] = "[b]a[/b]" + accept[0][1:]
    return "\n".join(accept) + "\n[b]d[/b] discard: fly the card again\n   (the file is kept aside)"


class DebriefScreen(Screen[DebriefChoice]):
    """Dismisses with "accept", or "discard" once the director has said yes to it."""

    BINDINGS = [
        Binding("a", "accept", "accept → update"),
        Binding("d", "discard", "discard, fly again"),
        Binding("question_mark", "app.help", "help"),
    ]

    def __init__(
        self, view: DebriefView, flight: Flight, g_limit_max: float, g_limit_min: float
    ) -> None:
        super().__init__()
        self.view = view
        self._flight = flight
        self._limits = (g_limit_max, g_limit_min)

    def compose(self) -> ComposeResult:
        yield Static(f"DEBRIEF  {self.view.title}", id="debrief-title", classes="screen-title")
        with Horizontal(id="debrief-body"):
            with Vertical(id="debrief-side"):
                yield Static(debrief_table(self.view), id="debrief-table")
                yield Static(keys_text(self.view), id="debrief-keys")
            yield ProfilePlot(id="debrief-plot")
        yield Footer()

    def on_mount(self) -> None:
        plot = self.query_one("#debrief-plot", ProfilePlot)
        plot.set_card(self.view.maneuver, self._flight, *self._limits)
        plot.add_flown(self.view.flown_t, self.view.flown_nz)

    def action_accept(self) -> None:
        self.dismiss("accept")

    def action_discard(self) -> None:
        question = (
            "Discard this recording and fly the card again?\n"
            "(the file is moved aside into discarded/, not deleted)"
        )
        self.app.push_screen(ConfirmScreen(question), self._discard_confirmed)

    def _discard_confirmed(self, yes: bool | None) -> None:
        if yes:
            self.dismiss("discard")
