"""Maneuver card panel: what to fly next, its numbers, and (for a planned card) why.

The content is ftplan.presentation's (the CLI prints the same rows); this panel lays it out.
"""

from __future__ import annotations

from dataclasses import dataclass

from rich.console import Group, RenderableType
from rich.text import Text
from textual.reactive import reactive
from textual.widgets import Static

from ftplan.presentation import Row, Why
from ftplan.presentation.table import card_table, rows_table, why_renderable
from ftplan.sortie.slot import Card


@dataclass(frozen=True)
class CardView:
    """Everything the card panel shows; built from the sortie and its next card."""

    sortie: str
    policy: str
    card: Card | None
    start_alt_ft: float
    status: str = ""  # a line for the sortie's state when there is no card (e.g. "complete")
    why: Why | None = None  # presentation.card_why: the plan's why, or the card's own line


def card_renderable(view: CardView) -> RenderableType:
    # The sortie and policy are in the title bar; the card starts with its phase.
    if view.card is None:
        rows = [
            Row("sortie", f"{view.sortie}  ({view.policy})"),
            Row("phase", view.status or "no card"),
        ]
        return rows_table(rows)
    parts: list[RenderableType] = [card_table(view.card, view.start_alt_ft)]
    if view.why is not None:
        parts += [Text(""), why_renderable(view.why)]
    return Group(*parts)


class CardPanel(Static):
    """The maneuver card, drawn from its `view` (None until the sortie is open)."""

    view: reactive[CardView | None] = reactive(None, init=False)

    def watch_view(self, view: CardView | None) -> None:
        self.update("" if view is None else card_renderable(view))
