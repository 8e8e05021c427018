"""Maneuver card panel: what to fly next, its numbers, and (for a planned card) why."""

from __future__ import annotations

from dataclasses import dataclass

from rich.console import Group, RenderableType
from rich.table import Table
from rich.text import Text
from textual.widgets import Static

from ftplan.sortie import Card


@dataclass(frozen=True)
class CardView:
    """Everything the card panel shows; built from the sortie and its next card."""

    sortie: str
    policy: str
    card: Card | None
    start_alt_ft: float
    status: str = ""  # a line for the sortie's state when there is no card (e.g. "complete")


def card_renderable(view: CardView) -> RenderableType:
    head = Table.grid(padding=(0, 1))
    head.add_column(style="bold")
    head.add_column()
    head.add_row("sortie", f"{view.sortie}  ({view.policy})")
    card = view.card
    if card is None:
        head.add_row("phase", view.status or "no card")
        return head
    head.add_row("phase", f"{card.kind.upper()} {card.k}/{card.total}  (card {card.index})")

    m = card.maneuver
    body = Table.grid(padding=(0, 1))
    body.add_column(style="bold", min_width=10)
    body.add_column(justify="right")
    body.add_column(style="dim")
    body.add_row("Mach", f"{m.mach:.2f}", "")
    body.add_row("pull-up", f"{m.gdot_up:+.1f}", "g/s")
    body.add_row("peak", f"{m.g_peak:+.1f}", "g")
    body.add_row("push-over", f"{m.gdot_down:+.1f}", "g/s")
    body.add_row("minimum", f"{m.g_min:+.1f}", "g")
    body.add_row("start alt", f"{view.start_alt_ft:,.0f}", "ft")
    body.add_row("duration", f"{card.expected_duration_s:.1f}", "s")
    if card.expected_fuel_lb is None:
        body.add_row("fuel", "n/a", "no model yet")
    else:
        body.add_row("fuel", f"{card.expected_fuel_lb:,.0f}", "lb")

    parts: list[RenderableType] = [head, Text(""), body]
    if card.rationale or card.kind == "planned":
        why = card.rationale or "no rationale recorded"
        parts += [Text(""), Text("why: ", style="bold").append(why, style="")]
    return Group(*parts)


class CardPanel(Static):
    """The maneuver card; `show(view)` replaces its content."""

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__("", id=id, classes=classes)
        self.view: CardView | None = None

    def show(self, view: CardView) -> None:
        self.view = view
        self.update(card_renderable(view))
