"""Debrief screen after a recording stops: commanded vs flown, tracking, Mach, fuel, data quality.

The director accepts (the model is updated and the next card planned) or discards the recording
(moved aside, never deleted) and flies the card again.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from rich.console import RenderableType
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import Footer, Static

from ftplan.debrief import Debrief
from ftplan.maneuvers import Maneuver
from ftplan.presentation import MISSING, Row, flight_rows
from ftplan.presentation.table import rows_table
from ftplan.telemetry.recorder import GapSummary
from ftplan.tui.widgets.profile import ProfilePlot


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


class DebriefScreen(Screen[str]):
    """Dismisses with "accept" or "discard" (the app asks before discarding)."""

    BINDINGS = [
        Binding("a", "choose('accept')", "accept → update"),
        Binding("d", "choose('discard')", "discard, fly again"),
        Binding("question_mark", "app.help", "help"),
    ]

    def __init__(self, view: DebriefView, flight, g_limit_max: float, g_limit_min: float) -> None:
        super().__init__()
        self.view = view
        self._flight = flight
        self._limits = (g_limit_max, g_limit_min)

    def compose(self) -> ComposeResult:
        yield Static(f"DEBRIEF  {self.view.title}", id="debrief-title", classes="screen-title")
        with Horizontal(id="debrief-body"):
            with Vertical(id="debrief-side"):
                yield Static(debrief_table(self.view), id="debrief-table")
                yield Static(
                    "[b]a[/b] accept: update the model,\n   then plan the next card\n"
                    "[b]d[/b] discard: fly the card again\n   (the file is kept aside)",
                    id="debrief-keys",
                )
            yield ProfilePlot(id="debrief-plot")
        yield Footer()

    def on_mount(self) -> None:
        plot = self.query_one("#debrief-plot", ProfilePlot)
        plot.set_card(self.view.maneuver, self._flight, *self._limits)
        plot.add_flown(self.view.flown_t, self.view.flown_nz)

    def action_choose(self, choice: str) -> None:
        self.dismiss(choice)
