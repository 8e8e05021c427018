"""The cockpit's panels and the recording tap, without an app (Pilot tests: test_tui_pilot.py,
issue 25's 100x30 checks: test_tui_field.py, screens: test_tui_snapshots.py)."""

from __future__ import annotations

import re
import threading
from collections.abc import Callable

import numpy as np
import pytest
from tui_support import plain

from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g, duration_s, load_factor_profile
from ftplan.tui.recording import RecordingTap
from ftplan.tui.widgets.link_strip import LinkView, link_renderable
from ftplan.tui.widgets.profile import FLOWN_MARK, LimitLine, render_profile
from ftplan.tui.widgets.recording_line import (
    RecordingView,
    RecState,
    recording_keys,
    recording_renderable,
)

# --------------------------------------------------------------------------- profile plot


def _axis_map(lines: list[str]) -> Callable[[float], float]:
    """Row -> g from the plot's own tick labels (an independent read of its scale)."""
    ticks = [
        (r, float(m.group(1)))
        for r, ln in enumerate(lines)
        if (m := re.match(r"\s*([+-]\d+\.\d)┤", ln))
    ]
    assert len(ticks) >= 2, lines
    (r0, g0), (r1, g1) = ticks[0], ticks[-1]
    return lambda row: g0 + (row - r0) * (g1 - g0) / (r1 - r0)


def test_profile_braille_follows_commanded_g(settings):
    m = Maneuver(mach=0.7, gdot_up=1.5, gdot_down=-1.5, g_peak=3.0, g_min=-0.5)
    t, g = load_factor_profile(m, settings.flight)
    width, height, gutter = 70, 22, 6
    lines = [ln.plain for ln in render_profile(width, height, t, g, [])]
    assert len(lines) == height
    row_to_g = _axis_map(lines)
    g_per_row = abs(row_to_g(1) - row_to_g(0))
    plot_w = width - gutter
    end = duration_s(m, settings.flight)
    checked = 0
    for col in range(plot_w):
        rows = [r for r in range(height - 2) if "\u2800" < lines[r][gutter + col] <= "\u28ff"]
        if not rows:
            continue
        t_col = (col + 0.5) / plot_w * end
        want = float(commanded_g(m, settings.flight, t_col))
        # The cell holding the curve at this time is within one row (plus the ramp's own
        # change across the cell) of the commanded value, read on the printed axis.
        slack = g_per_row * 1.5 + 1.5 * end / plot_w
        assert min(abs(row_to_g(r) - want) for r in rows) <= slack, (col, rows, want)
        checked += 1
    assert checked >= plot_w - 2  # the curve is continuous across the plot


def test_profile_limits_labels_offscale_and_flown_marks(settings):
    m = settings.baseline[1]
    t, g = load_factor_profile(m, settings.flight)
    limits = [
        LimitLine(9.0, "limit +9.0 g", "structural"),
        LimitLine(-3.0, "limit -3.0 g", "structural"),
        LimitLine(m.g_peak, "peak +2.0 g", "card"),
        LimitLine(m.g_min, "min -1.0 g", "card"),
    ]
    flown_t = [0.0, 4.0, 8.0]
    flown_g = [1.0, 1.9, -0.4]
    lines = [ln.plain for ln in render_profile(80, 20, t, g, limits, flown_t, flown_g)]
    text = "\n".join(lines)
    assert "↑ limit +9.0 g off scale" in lines[0]  # +9 g would squash the porpoise: pinned
    assert "limit -3.0 g" in text and "off scale" not in text.split("limit -3.0 g")[0][-12:]
    assert "peak +2.0 g" in text and "min -1.0 g" in text
    assert sum(ln.count(FLOWN_MARK) for ln in lines[:-2]) == 3
    assert "commanded" in lines[-1] and "flown" in lines[-1]  # legend in words


@pytest.mark.parametrize("width, height", [(1, 1), (5, 3), (12, 4)])
def test_profile_survives_tiny_and_empty_inputs(settings, width, height):
    """A terminal squeezed to a few cells: no exception, never more lines than asked for (3 at
    least: plot, axis, legend), every line cropped to the width."""
    m = settings.baseline[0]
    t, g = load_factor_profile(m, settings.flight)
    out = render_profile(width, height, t, g, [], [float("nan")], [float("nan")])
    assert 1 <= len(out) <= max(height, 3)
    assert all(ln.cell_len <= max(width, 6 + 4) for ln in out)


def _time_labels(axis: str) -> dict[float, int]:
    """{seconds: column} of the time axis's labels ("0s", "5s", ...) after the gutter."""
    return {float(m.group(1)): m.start() for m in re.finditer(r"(\d+(?:\.\d+)?)s", axis)}


@pytest.mark.parametrize("width", [44, 64, 90, 120])
def test_time_axis_labels_reach_the_end_of_the_card(settings, width):
    """Issue 25: a 15 s card's axis stopped at 10 s (the last label did not fit at its tick).
    Every 1-2-5 tick up to the card's end has a label, in order, none past the edge; the last
    one ends at the plot's right edge when its tick is there."""
    m = settings.baseline[0]
    t, g = load_factor_profile(m, settings.flight)
    end = float(t[-1])
    axis = render_profile(width, 20, t, g, [])[-2].plain
    assert len(axis) <= width
    labels = _time_labels(axis[6:])
    assert labels, axis
    step = min(b - a for a, b in zip(sorted(labels), sorted(labels)[1:], strict=False))
    assert max(labels) == pytest.approx(end - end % step), axis  # the last tick is labelled
    cols = [labels[k] for k in sorted(labels)]
    assert cols == sorted(cols)  # left to right, in time order


# --------------------------------------------------------------------------- panels


def test_link_strip_says_state_and_drops_in_words():
    view = LinkView(
        "stale",
        "udp 0.0.0.0:49003",
        4.0,
        {"truncated": 3, "bad_header": 1},
        {"mach": 0.7012, "alt_ft": 15012.0, "nz_g": 1.02, "alpha_rad": 0.05, "fuel_lb": 4812.0},
    )
    text = plain(link_renderable(view))
    assert "STALE" in text and "dropped 4" in text
    assert "bad_header 1" in text and "truncated 3" in text
    assert "M 0.701" in text and "15,012 ft" in text and "4,812 lb" in text
    assert "+2.9°" in text  # 0.05 rad


@pytest.mark.parametrize(
    "state, words",
    [
        (RecState.RECORDING, ("RECORDING", "00:12.3", "/ card 15.0 s", "62 frames")),
        (RecState.IDLE, ("NOT RECORDING",)),
        (RecState.STOPPED, ("STOPPED", "saved maneuvers/01_baseline")),
        (RecState.FAILED, ("RECORDING FAILED",)),
    ],
)
def test_recording_state_is_in_words_not_only_colour(state, words):
    view = RecordingView(state, 12.34, 62, 15.0, "saved maneuvers/01_baseline/telemetry.csv")
    text = recording_renderable(view).plain
    assert all(w in text for w in words), text
    assert "NOT RECORDING" not in text or state is RecState.IDLE


@pytest.mark.parametrize("standin", [False, True], ids=["xplane", "stand-in"])
@pytest.mark.parametrize("frames", [45, 12000])
def test_the_recording_line_fits_100_columns(standin, frames):
    """Issue 25: at 100x30 the RECORDING line was cut ("...(stops itself at the"). With the
    panel's padding it has 98 cells: the whole line, key hint included, fits in them, even
    after ten minutes and 12,000 frames."""
    keys = recording_keys(RecState.RECORDING, True, standin)
    view = RecordingView(RecState.RECORDING, 599.9, frames, 120.5, "", keys)
    text = recording_renderable(view)
    assert text.cell_len <= 98, text.plain
    assert keys.startswith("[s]") and ("card end" in keys) == standin


class _ListRecording:
    def __init__(self) -> None:
        self.rows: list[dict[str, float]] = []

    def write(self, frame: dict[str, float]) -> None:
        self.rows.append(frame)


def test_recording_tap_writes_from_many_threads_and_stops_cleanly():
    tap = RecordingTap()
    rec = _ListRecording()
    tap.on_frame({"time_s": 0.0, "nz_g": 1.0})  # before start: not recorded
    unsubscribe = tap.subscribe(rec.write)

    def feed(k: int) -> None:
        for i in range(500):
            tap.on_frame({"time_s": k * 1000 + i * 0.2, "nz_g": 1.0})

    threads = [threading.Thread(target=feed, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert tap.stop() and not tap.active and not tap.stop()
    tap.on_frame({"time_s": 1e6, "nz_g": 1.0})  # after stop: not recorded
    assert len(rec.rows) == tap.frames == 2000
    assert len(tap.drain()) == 2000 and tap.drain() == []
    later = _ListRecording()
    tap.subscribe(later.write)
    unsubscribe()  # the first recording's unsubscribe does not detach a later one
    tap.on_frame({"time_s": 2e6, "nz_g": 1.0})
    assert tap.active and len(later.rows) == 1


def test_live_trace_is_aligned_on_the_pull_up(settings):
    """A pilot who starts 2.0 s after the director pressed r: the live trace is shifted back
    by that lag, so a perfectly flown card lands on the commanded curve."""
    from ftplan.tui.widgets.profile import pull_up_offset

    m = settings.baseline[1]
    lag = 2.0
    t = np.arange(0.0, duration_s(m, settings.flight) + lag, 0.2)
    g = commanded_g(m, settings.flight, t - lag)
    assert pull_up_offset(m, settings.flight, t[:5], g[:5]) is None  # still level: no guess
    off = pull_up_offset(m, settings.flight, t, g)
    assert off == pytest.approx(lag, abs=0.2 + 1e-9)  # one 5 Hz sample
    t_cmd, g_cmd = load_factor_profile(m, settings.flight)
    lines = [ln.plain for ln in render_profile(90, 24, t_cmd, g_cmd, [], t - off, g)]
    row_to_g = _axis_map(lines)
    marks = [(r, c) for r, ln in enumerate(lines[:-2]) for c, ch in enumerate(ln) if ch == "•"]
    assert len(marks) > 40
    plot_w, end = 90 - 6, float(t_cmd[-1])
    for r, c in marks:  # each mark sits on the commanded value at its time (within a row)
        want = float(commanded_g(m, settings.flight, (c - 6 + 0.5) / plot_w * end))
        assert abs(row_to_g(r) - want) <= abs(row_to_g(1) - row_to_g(0)) * 1.5 + 0.15
