"""Rows as a rich table: the one layout the CLI prints and the cockpit's panels show."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from rich.console import Group, RenderableType
from rich.table import Table
from rich.text import Text

from ftplan.presentation.card import card_phase, card_rows
from ftplan.presentation.rows import Row
from ftplan.presentation.why import Why

if TYPE_CHECKING:
    from ftplan.sortie.slot import Card

_STYLE = {"dim": "dim", "warn": "yellow", "bold": "bold"}


def rows_table(rows: Sequence[Row], label_width: int = 10) -> Table:
    """label (bold) | value | unit (dim); values right-aligned when the rows carry units."""
    units = any(r.unit for r in rows)
    t = Table.grid(padding=(0, 1))
    t.add_column(style="bold", min_width=label_width, no_wrap=True)
    t.add_column(justify="right" if units else "left")
    if units:
        t.add_column(style="dim")
    for r in rows:
        style = _STYLE.get(r.style, "")
        cells = [r.label, Text(r.value, style=style)]
        t.add_row(*cells, *([r.unit] if units else []))
    return t


def card_table(card: Card, start_alt_ft: float) -> RenderableType:
    """The phase line over the card's numbers."""
    head = rows_table([Row("phase", card_phase(card))], label_width=0)
    return Group(head, rows_table(card_rows(card, start_alt_ft)))


def why_renderable(why: Why) -> RenderableType:
    parts: list[RenderableType] = []
    if why.rows:
        t = Table.grid(padding=(0, 1))
        t.add_column(style="bold", min_width=8)
        t.add_column(justify="right")
        t.add_column(justify="right")
        t.add_row("", "chosen", "runner-up")
        for row in why.rows:
            t.add_row(*row)
        parts += [Text(why.title, style="bold"), t]
        parts += [Text(n, style="dim") for n in why.notes]
    else:  # a card's own rationale line (baseline, imported)
        for n in why.notes:
            parts.append(Text(f"{why.title}: ", style="bold").append(n, style=""))
    return Group(*parts)
