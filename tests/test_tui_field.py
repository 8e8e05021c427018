"""Issue 25 item 8: the cockpit as a director sees it at 100x30, read off the screen.

Each test reads what a widget shows (its rendered lines), so it checks the screen, not an
internal string: the recording line is not cut, the debrief says what accepting really runs,
the fuel since the previous card is a number from card 2 on, and the time axis reaches the
end of the card.
"""

from __future__ import annotations

import re

import pytest
from textual.pilot import Pilot
from tui_support import SAMPLES, StandInStub, drive, lines, rewind_to_recorded, sample_copy

from ftplan.telemetry.recorder import read_telemetry
from ftplan.tui.app import CockpitApp
from ftplan.tui.screens.debrief import DebriefScreen

SIZE = (100, 30)


def test_the_recording_line_is_whole_at_100x30_with_the_standin(tmp_path):
    """Recording with the stand-in: the line ends with its whole key hint, no ellipsis."""
    d = sample_copy(tmp_path, "fresh")
    app = CockpitApp(d, live=False)
    tel = read_telemetry(SAMPLES / "recorded" / "maneuvers" / "01_baseline" / "telemetry.csv")

    async def script(pilot: Pilot) -> list[str]:
        await pilot.pause()
        app.link.sim = StandInStub()  # as --source sim would have it
        app.main.sim_ready = True
        await pilot.press("r")
        for i in range(45):
            app.tap.on_frame({k: float(tel.columns[k][i]) for k in tel.columns})
        await pilot.pause(0.3)  # a few 10 Hz samples
        app.link.sim = None  # nothing to stop at exit
        return lines(app.screen.query_one("#rec"))

    (line,) = drive(app, script, SIZE)
    assert "RECORDING" in line and "45 frames" in line
    assert "…" not in line and line.rstrip().endswith("card end)"), line


def _debrief_side(tmp_path, index: int) -> str:
    """The debrief's side panel (table and keys) for baseline `index` recorded, at 100x30."""
    d = sample_copy(tmp_path, "planned")
    rewind_to_recorded(d, index)
    app = CockpitApp(d, live=False)

    async def script(pilot: Pilot) -> str:
        await pilot.pause()
        assert isinstance(app.screen, DebriefScreen)
        return "\n".join(lines(app.screen.query_one("#debrief-side")))

    return drive(app, script, SIZE)


@pytest.mark.parametrize(
    "index, says, not_says",
    [
        (1, "baseline card 2/3", ("plan the next", "fit-baseline")),
        (2, "baseline card 3/3", ("plan the next", "fit-baseline")),
        (3, "fit-baseline", ("baseline card",)),
    ],
)
def test_the_debrief_says_what_accepting_runs(tmp_path, index, says, not_says):
    """After a baseline card nothing is planned (the next baseline is fixed); after the last
    one fit-baseline runs and then the first plan."""
    side = " ".join(_debrief_side(tmp_path, index).split())  # the wrapped lines as one text
    assert says in side, side
    assert not any(s in side for s in not_says), side


@pytest.mark.parametrize("index", [2, 3])
def test_the_debrief_shows_the_fuel_since_the_previous_card(tmp_path, index):
    """From card 2 on, 'since prev.' is the fuel between the previous card's last row and this
    card's last row (an oracle from the two telemetry files), not the missing marker."""
    side = _debrief_side(tmp_path, index)
    (row,) = [ln for ln in side.splitlines() if "since prev." in ln]
    got = re.search(r"since prev\.\s+([\d,]+\.\d) lb", row)
    assert got, row
    d = tmp_path / "planned" / "maneuvers"
    prev = read_telemetry(next(d.glob(f"{index - 1:02d}_*")) / "telemetry.csv").columns["fuel_lb"]
    this = read_telemetry(next(d.glob(f"{index:02d}_*")) / "telemetry.csv").columns["fuel_lb"]
    assert float(got.group(1).replace(",", "")) == pytest.approx(prev[-1] - this[-1], abs=0.05)


def test_the_load_factor_axis_reaches_the_end_of_a_15_s_card(tmp_path):
    """The main screen's plot at 100x30: the time labels go to 15 s on the 15.2 s first card."""
    d = sample_copy(tmp_path, "fresh")
    app = CockpitApp(d, live=False)

    async def script(pilot: Pilot) -> list[str]:
        await pilot.pause()
        assert app.card is not None and 15.0 <= app.card.expected_duration_s < 20.0
        return lines(app.screen.query_one("#profile"))

    plot = drive(app, script, SIZE)
    (axis,) = [ln for ln in plot if "└" in ln]
    assert re.findall(r"(\d+)s", axis) == ["0", "5", "10", "15"], axis
