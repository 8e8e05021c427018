"""The card: what to fly next, in the words and order both the CLI and the cockpit show."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ftplan.presentation.rows import MISSING, Row, number

if TYPE_CHECKING:
    from ftplan.sortie.slot import Card


def card_phase(card: Card) -> str:
    return f"{card.kind.upper()} {card.k}/{card.total}  (card {card.index})"


def card_rows(card: Card, start_alt_ft: float) -> list[Row]:
    """The maneuver's numbers, start altitude, duration and predicted fuel (under the card's
    phase line, card_phase)."""
    m = card.maneuver
    fuel = number(card.expected_fuel_lb, ",.0f")
    return [
        Row("Mach", f"{m.mach:.2f}"),
        Row("pull-up", f"{m.gdot_up:+.1f}", "g/s"),
        Row("peak", f"{m.g_peak:+.1f}", "g"),
        Row("push-over", f"{m.gdot_down:+.1f}", "g/s"),
        Row("minimum", f"{m.g_min:+.1f}", "g"),
        Row("start alt", f"{start_alt_ft:,.0f}", "ft"),
        Row("duration", f"{card.expected_duration_s:.1f}", "s"),
        Row("fuel", fuel, "lb" if fuel != MISSING else "no model yet"),
    ]
