"""Load-factor profile panel: commanded G(t), limit overlays and the as-flown Nz.

Drawn with Unicode braille (2x4 dots per cell) for the commanded curve and one marker glyph
per cell for the flown Nz, so the two stay apart without colour. Horizontal rules mark the
aircraft's structural limits (heavy) and the card's peak / minimum (dashed), each labelled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from rich.text import Text
from textual.widget import Widget

from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g, load_factor_profile, profile_segments
from ftplan.settings import Flight

_BRAILLE_BASE = 0x2800
# Dot bit for (column 0..1, row 0..3) inside one braille cell (Unicode braille patterns).
_DOT_BITS = ((0x01, 0x02, 0x04, 0x40), (0x08, 0x10, 0x20, 0x80))

FLOWN_MARK = "•"
STRUCTURAL_RULE = "━"
CARD_RULE = "╌"
ZERO_RULE = "·"

STYLE_COMMANDED = "bold cyan"
STYLE_FLOWN = "bold yellow"
STYLE_STRUCTURAL = "red"
STYLE_CARD = "magenta"
STYLE_AXIS = "dim"


@dataclass(frozen=True)
class LimitLine:
    """A horizontal overlay at `g` (g): kind 'structural' or 'card'."""

    g: float
    label: str
    kind: str


def _nice_step(span: float, target_ticks: int) -> float:
    """A 1-2-5 step giving about target_ticks intervals over span."""
    raw = span / max(target_ticks, 1)
    mag = 10 ** math.floor(math.log10(raw)) if raw > 0 else 1.0
    for m in (1.0, 2.0, 5.0, 10.0):
        if raw <= m * mag:
            return m * mag
    return 10.0 * mag


def render_profile(
    width: int,
    height: int,
    t_cmd: np.ndarray,
    g_cmd: np.ndarray,
    limits: Sequence[LimitLine],
    flown_t: Sequence[float] = (),
    flown_g: Sequence[float] = (),
    offscale_g: float = 1.0,
    flown_label: str = "flown Nz",
) -> list[Text]:
    """Render the plot into `height` lines of `width` cells (pure; no widget state).

    Layout: a 6-cell y-axis gutter, the plot area, one time-axis row and one legend row.
    Structural limits more than `offscale_g` beyond the card's range sit on the edge row.
    """
    gutter = 6
    plot_w = max(width - gutter, 4)
    plot_h = max(height - 2, 3)
    # Scale to the card and the flown data; a limit far outside that (the F-16's +9 g) would
    # squash the porpoise into a few rows, so it is pinned to the edge row and marked off-scale.
    g_values = [float(x) for x in g_cmd] + [lim.g for lim in limits if lim.kind == "card"]
    g_values += [float(x) for x in flown_g if math.isfinite(x)]
    g_lo = min(min(g_values, default=0.0), 0.0) - 0.5
    g_hi = max(max(g_values, default=1.0), 1.0) + 0.5
    for lim in limits:
        if lim.kind == "structural" and g_lo - offscale_g <= lim.g <= g_hi + offscale_g:
            g_lo, g_hi = min(g_lo, lim.g - 0.25), max(g_hi, lim.g + 0.25)
    # Reserve the edge rows for off-scale markers so they never hide the card's own lines.
    row_g = (g_hi - g_lo) / max(plot_h - 1, 1)
    if any(lim.g > g_hi for lim in limits):
        g_hi += row_g
    if any(lim.g < g_lo for lim in limits):
        g_lo -= row_g
    t_end = max(float(t_cmd[-1]) if len(t_cmd) else 1.0, max(flown_t, default=0.0), 1e-6)

    dots_w, dots_h = 2 * plot_w, 4 * plot_h

    def dot_x(t: float) -> int:
        return min(max(int(round(t / t_end * (dots_w - 1))), 0), dots_w - 1)

    def dot_y(g: float) -> int:  # 0 = top row of dots
        frac = (g_hi - g) / (g_hi - g_lo)
        return min(max(int(round(frac * (dots_h - 1))), 0), dots_h - 1)

    bits = np.zeros((plot_h, plot_w), dtype=np.int32)
    # Commanded curve: sample densely at dot resolution and join vertical steps so steep ramps
    # stay connected.
    if len(t_cmd):
        # The given samples are kept so the profile's corners (g_peak, g_min) are drawn exactly.
        ts = np.union1d(np.linspace(0.0, float(t_cmd[-1]), dots_w * 2), t_cmd)
        gs = np.interp(ts, t_cmd, g_cmd)
        prev: tuple[int, int] | None = None
        for t, g in zip(ts, gs, strict=True):
            x, y = dot_x(float(t)), dot_y(float(g))
            lo, hi = (y, y) if prev is None else (min(prev[1], y), max(prev[1], y))
            ys = range(lo, hi + 1)
            for yy in ys:
                bits[yy // 4, x // 2] |= _DOT_BITS[x % 2][yy % 4]
            prev = (x, y)

    flown_cells: set[tuple[int, int]] = set()
    for t, g in zip(flown_t, flown_g, strict=False):
        if math.isfinite(t) and math.isfinite(g) and t >= 0.0:  # before the card: not drawn
            flown_cells.add((dot_y(g) // 4, dot_x(t) // 2))

    rule_rows: dict[int, LimitLine] = {}
    for lim in limits:
        row = dot_y(lim.g) // 4
        if lim.g > g_hi:
            lim, row = LimitLine(lim.g, f"↑ {lim.label} off scale", lim.kind), 0
        elif lim.g < g_lo:
            lim, row = LimitLine(lim.g, f"↓ {lim.label} off scale", lim.kind), plot_h - 1
        # A structural limit wins a shared row over a card line (it is the one that matters).
        if row not in rule_rows or lim.kind == "structural":
            rule_rows[row] = lim
    zero_row = dot_y(0.0) // 4 if g_lo < 0.0 < g_hi else None

    step = _nice_step(g_hi - g_lo, max(plot_h // 2, 2))
    tick_rows: dict[int, float] = {}
    g_tick = math.ceil(g_lo / step) * step
    while g_tick <= g_hi:
        tick_rows.setdefault(dot_y(g_tick) // 4, g_tick)
        g_tick += step

    lines: list[Text] = []
    for row in range(plot_h):
        line = Text(no_wrap=True, overflow="crop")
        if row in tick_rows:
            line.append(f"{tick_rows[row]:+5.1f}", STYLE_AXIS)
        else:
            line.append("     ")
        line.append("┤" if row in tick_rows else "│", STYLE_AXIS)
        rule = rule_rows.get(row)
        label = f" {rule.label} " if rule else ""
        label_start = plot_w - len(label)
        for col in range(plot_w):
            rule_style = STYLE_STRUCTURAL if rule and rule.kind == "structural" else STYLE_CARD
            if (row, col) in flown_cells:
                line.append(FLOWN_MARK, STYLE_FLOWN)
            elif rule is not None and label and col >= label_start >= 0:
                line.append(label[col - label_start], rule_style)  # labels beat the curve
            elif bits[row, col]:
                line.append(chr(_BRAILLE_BASE + int(bits[row, col])), STYLE_COMMANDED)
            elif rule is not None:
                line.append(STRUCTURAL_RULE if rule.kind == "structural" else CARD_RULE, rule_style)
            elif row == zero_row:
                line.append(ZERO_RULE, STYLE_AXIS)
            else:
                line.append(" ")
        lines.append(line)

    axis = Text(no_wrap=True, overflow="crop")
    axis.append(" " * (gutter - 1) + "└", STYLE_AXIS)
    cells = [" "] * plot_w
    t_step = _nice_step(t_end, max(plot_w // 8, 2))
    t_tick = 0.0
    while t_tick <= t_end + 1e-9:
        label = f"{t_tick:g}s"
        col = lo = dot_x(t_tick) // 2
        if col + len(label) > plot_w:  # a tick near the right edge: its label ends there,
            col = plot_w - len(label)  # a space after the one before (issue 25: a 15 s
            lo = col - 1  # card's axis stopped at 10 s)
        if col >= 0 and all(c == " " for c in cells[max(lo, 0) : col + len(label) + 1]):
            cells[col : col + len(label)] = list(label)
        t_tick += t_step
    axis.append("".join(cells), STYLE_AXIS)
    lines.append(axis)

    legend = Text(no_wrap=True, overflow="crop")
    legend.append(" " * gutter)
    items = [
        ("⣿ commanded", STYLE_COMMANDED),
        (f"{FLOWN_MARK} {flown_label}", STYLE_FLOWN),
        (f"{STRUCTURAL_RULE} limit", STYLE_STRUCTURAL),
        (f"{CARD_RULE} card", STYLE_CARD),
    ]
    sep = "  " if sum(len(t) + 2 for t, _ in items) <= plot_w else " "
    for i, (label, style) in enumerate(items):
        legend.append(sep if i else "")
        legend.append(label, style)
    lines.append(legend)
    return lines[:height] if height >= 3 else lines[: max(height, 0)]


# Live alignment: the director starts recording, the pilot starts the pull some time later. The
# flown trace is shifted so its pull-up crosses this fraction of (g_peak - 1) when the command
# does. The crossing is unambiguous, so the window is wide (a director may press r early).
_ALIGN_FRACTION = 0.3
_ALIGN_WINDOW_S = (-1.0, 60.0)


def pull_up_offset(
    m: Maneuver, flight: Flight, flown_t: Sequence[float], flown_g: Sequence[float]
) -> float | None:
    """Seconds the flown pull-up lags the commanded one, or None before the pull is seen."""
    threshold = 1.0 + _ALIGN_FRACTION * (m.g_peak - 1.0)
    t_cmd = profile_segments(m, flight).t_pull + (threshold - 1.0) / m.gdot_up
    for t, g in zip(flown_t, flown_g, strict=False):
        if math.isfinite(g) and g >= threshold:
            return min(max(t - t_cmd, _ALIGN_WINDOW_S[0]), _ALIGN_WINDOW_S[1])
    return None


class ProfilePlot(Widget):
    """The card's commanded G(t) with limit overlays; `add_flown` draws the as-flown Nz live.

    live_align: shift the flown trace by the pull-up lag (pull_up_offset) so tracking is read
    at a glance while recording; off for data that is already aligned (the debrief).
    """

    def __init__(
        self, *, live_align: bool = False, id: str | None = None, classes: str | None = None
    ) -> None:
        super().__init__(id=id, classes=classes)
        self.live_align = live_align
        self._maneuver: Maneuver | None = None
        self._flight: Flight | None = None
        self._t_cmd = np.zeros(0)
        self._g_cmd = np.zeros(0)
        self._limits: list[LimitLine] = []
        self._flown_t: list[float] = []
        self._flown_g: list[float] = []

    def set_card(self, m: Maneuver, flight: Flight, g_limit_max: float, g_limit_min: float) -> None:
        """Show maneuver m (commanded profile from `flight` settings) against the limits."""
        # The profile's break points plus its 5 Hz samples: corners are exact, not sampled.
        self._maneuver, self._flight = m, flight
        seg = profile_segments(m, flight)
        t5, _ = load_factor_profile(m, flight)
        knots = [seg.t_pull, seg.t_peak, seg.t_push, seg.t_min, seg.t_return, seg.t_level]
        self._t_cmd = np.union1d(t5, [*knots, seg.t_end])
        self._g_cmd = commanded_g(m, flight, self._t_cmd)
        self._limits = [
            LimitLine(g_limit_max, f"limit {g_limit_max:+.1f} g", "structural"),
            LimitLine(g_limit_min, f"limit {g_limit_min:+.1f} g", "structural"),
            LimitLine(m.g_peak, f"peak {m.g_peak:+.1f} g", "card"),
            LimitLine(m.g_min, f"min {m.g_min:+.1f} g", "card"),
        ]
        self.clear_flown()

    def clear_flown(self) -> None:
        self._flown_t.clear()
        self._flown_g.clear()
        self.refresh()

    def add_flown(self, t: Sequence[float], nz: Sequence[float]) -> None:
        """Append as-flown samples (s since recording start, g)."""
        self._flown_t.extend(float(x) for x in t)
        self._flown_g.extend(float(x) for x in nz)
        self.refresh()

    @property
    def flown_count(self) -> int:
        return len(self._flown_t)

    @property
    def offset_s(self) -> float | None:
        """The live alignment shift in use (None: not aligning, or no pull-up seen yet)."""
        if not self.live_align or self._maneuver is None or self._flight is None:
            return None
        return pull_up_offset(self._maneuver, self._flight, self._flown_t, self._flown_g)

    def render(self) -> Text:
        w, h = self.content_size.width, self.content_size.height
        if not len(self._t_cmd):
            return Text("no card", style=STYLE_AXIS)
        offset = self.offset_s or 0.0
        flown_t = [t - offset for t in self._flown_t] if offset else self._flown_t
        label = f"flown Nz {-offset:+.1f}s" if offset else "flown Nz"
        lines = render_profile(
            w, h, self._t_cmd, self._g_cmd, self._limits, flown_t, self._flown_g, flown_label=label
        )
        return Text("\n").join(lines)
