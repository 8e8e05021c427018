"""Link and telemetry strip: link state in words, packet rate, drops by reason, live values."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from rich.console import Group, RenderableType
from rich.text import Text
from textual.reactive import reactive
from textual.widgets import Static

from ftplan.presentation import number

_STATE_STYLE = {
    "receiving": "bold green",
    "stale": "bold yellow",
    "lost": "bold red",
    "waiting": "bold yellow",
    "error": "bold white on red",
    "offline": "bold reverse",
}


@dataclass(frozen=True)
class LinkView:
    """What the strip shows; decoupled from the listener so snapshots can freeze it."""

    state: str  # receiving | stale | lost | waiting | error | offline
    endpoint: str  # e.g. "udp 0.0.0.0:49003"
    packets_per_s: float = 0.0
    drops: Mapping[str, int] = field(default_factory=dict)
    frame: Mapping[str, float] | None = None
    note: str = ""  # e.g. the bind error, or "no packets yet: set X-Plane's data output"


def _fmt(frame: Mapping[str, float] | None, key: str, fmt: str, scale: float = 1.0) -> str:
    v = None if not frame else frame.get(key)
    return number(None if v is None else v * scale, fmt)


def link_renderable(view: LinkView) -> RenderableType:
    top = Text(no_wrap=True, overflow="ellipsis")
    top.append("LINK ", style="bold")
    top.append(f" {view.state.upper()} ", style=_STATE_STYLE.get(view.state, "bold"))
    top.append(f"  {view.packets_per_s:5.1f} pkt/s  ")
    total = sum(view.drops.values())
    if total:
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(view.drops.items()) if v)
        top.append(f"dropped {total}: {reasons}", style="yellow")
    else:
        top.append("dropped 0")
    top.append(f"  {view.endpoint}", style="dim")

    f = view.frame
    values = Text(no_wrap=True, overflow="ellipsis")
    for label, text in (
        ("M", _fmt(f, "mach", ".3f")),
        ("ALT", _fmt(f, "alt_ft", ",.0f") + " ft"),
        ("Nz", _fmt(f, "nz_g", "+.2f") + " g"),
        ("α", _fmt(f, "alpha_rad", "+.1f", 180.0 / math.pi) + "°"),
        ("FUEL", _fmt(f, "fuel_lb", ",.0f") + " lb"),
    ):
        values.append(f"{label} ", style="bold")
        values.append(f"{text}   ")
    if view.note:
        values.append(view.note, style="italic")
    return Group(top, values)


class LinkStrip(Static):
    """Two lines: link health and the latest values, drawn from its `view` (a reactive: the
    10 Hz samples redraw it only when something shown has changed)."""

    view: reactive[LinkView | None] = reactive(None, init=False)

    def watch_view(self, view: LinkView | None) -> None:
        self.update("" if view is None else link_renderable(view))
