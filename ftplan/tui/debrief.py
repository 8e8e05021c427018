"""Debrief screen after a recording stops: commanded vs flown, tracking, Mach, fuel, data quality.

The director accepts (the model is updated and the next card planned) or discards the recording
(moved aside, never deleted) and flies the card again.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from rich.console import RenderableType
from rich.table import Table
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import Footer, Static

from ftplan.maneuvers import Maneuver
from ftplan.tui.profile import ProfilePlot


@dataclass(frozen=True)
class DebriefView:
    """The numbers of one recorded maneuver (before update; ΔU appears once it is known)."""

    title: str  # e.g. "baseline 2/3: M0.70 +2.0/-1.0 g ..."
    maneuver: Maneuver
    frames: int
    duration_s: float
    rms_error_g: float | None
    max_error_g: float | None
    mach_deviation: float | None  # max |M - card Mach| over the porpoise
    fuel_burned_lb: float | None
    gaps: int
    gap_line: str  # the recorder's gap summary, e.g. "75 samples over 14.8 s, no gaps"
    drops: dict[str, int] | None = field(default_factory=dict)  # None: not known (reopened)
    flown_t: Sequence[float] = ()
    flown_nz: Sequence[float] = ()
    path: str = ""
    notes: tuple[str, ...] = ()
    nz_peak_g: float | None = None  # flown extremes, against the card's g_peak / g_min
    nz_min_g: float | None = None


def _num(v: float | None, fmt: str, unit: str = "") -> str:
    return "n/a" if v is None else f"{format(v, fmt)}{unit}"


def debrief_table(view: DebriefView) -> RenderableType:
    t = Table.grid(padding=(0, 1))
    t.add_column(style="bold", min_width=12)
    t.add_column()
    t.add_row("frames", f"{view.frames}  ({view.duration_s:.1f} s)")
    t.add_row("Nz RMS error", _num(view.rms_error_g, ".3f", " g"))
    t.add_row("Nz max error", _num(view.max_error_g, ".3f", " g"))
    if view.nz_peak_g is not None and view.nz_min_g is not None:
        m = view.maneuver
        t.add_row("peak / min", f"{view.nz_peak_g:+.2f} / {view.nz_min_g:+.2f} g")
        t.add_row("  card", f"{m.g_peak:+.2f} / {m.g_min:+.2f} g")
    t.add_row("Mach dev max", _num(view.mach_deviation, ".3f"))
    t.add_row("fuel burned", _num(view.fuel_burned_lb, ",.1f", " lb"))
    t.add_row("gaps", "none" if not view.gaps else str(view.gaps))
    if view.gap_line:
        t.add_row("data", view.gap_line)
    dropped = sum(view.drops.values()) if view.drops is not None else 0
    if view.drops is None:
        t.add_row("dropped", "n/a (recorded in an earlier session)")
    elif dropped:
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(view.drops.items()) if v)
        t.add_row("dropped", f"{dropped}: {reasons}")
    else:
        t.add_row("dropped", "0")
    for note in view.notes:
        t.add_row("note", note)
    return t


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
