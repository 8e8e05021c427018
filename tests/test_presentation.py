"""The CLI and the cockpit show the same card, why, debrief and fit: the same rows, the same
words, one missing-value marker (ftplan.presentation)."""

from __future__ import annotations

import asyncio
import io
import json
import re
import shutil
from pathlib import Path

import pytest
from rich.console import Console
from typer.testing import CliRunner

from ftplan.cli import app as cli_app
from ftplan.presentation import MISSING, Row, flight_rows, number, one_line, with_unit
from ftplan.sortie.folder import Sortie
from ftplan.tui.app import CockpitApp
from ftplan.tui.widgets.card import CardPanel, card_renderable

SAMPLES = Path(__file__).parent / "samples"
CARD_LABELS = ("phase", "Mach", "pull-up", "peak", "push-over", "minimum", "start alt")
CARD_LABELS += ("duration", "fuel")


def _text(renderable, width: int = 80) -> str:
    con = Console(width=width, record=True, color_system=None, file=io.StringIO())
    con.print(renderable)
    return con.export_text()


def _facts(text: str, labels: tuple[str, ...]) -> list[list[str]]:
    """For each label, in order, the words of the first line that starts with it."""
    lines = [ln.strip() for ln in text.splitlines()]
    out = []
    for label in labels:
        line = next((ln for ln in lines if re.match(rf"{re.escape(label)}(\s|$)", ln)), None)
        assert line is not None, f"no {label!r} line in:\n{text}"
        out.append(line.split())
    return out


def _cockpit_card(folder: Path) -> str:
    """The card panel's text, as the cockpit (offline) shows it at 80x24."""
    app = CockpitApp(folder, live=False)
    texts: list[str] = []

    async def run() -> None:
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            view = app.query_one("#card", CardPanel).view
            assert view is not None
            texts.append(_text(card_renderable(view), width=46))

    asyncio.run(run())
    return texts[0]


def test_new_sortie_card_is_the_same_in_the_cli_and_the_cockpit(tmp_path):
    """`ftplan new` prints the first baseline card; the cockpit shows the same rows in the same
    words and order, with no fuel prediction yet shown as the one missing marker."""
    d = tmp_path / "s"
    r = CliRunner().invoke(cli_app, ["new", str(d), "--source", "sim", "--profile", "paper"])
    assert r.exit_code == 0, r.output
    cli = _facts(r.stdout, CARD_LABELS)
    tui = _facts(_cockpit_card(d), CARD_LABELS)
    assert cli == tui
    by = {f[0]: f[1:] for f in cli}
    assert by["phase"] == ["BASELINE", "1/3", "(card", "1)"]
    assert by["Mach"] == ["0.50"] and by["peak"] == ["+2.0", "g"]  # configs/ftplan.yaml
    assert by["start"] == ["alt", "15,000", "ft"]
    assert by["fuel"] == [MISSING, "no", "model", "yet"]
    assert "n/a" not in r.stdout


def test_planned_card_and_why_are_the_same_in_the_cli_and_the_cockpit(tmp_path, monkeypatch):
    """The sample's planned card with its rationale: card rows and the why table agree, and
    the numbers are rationale.json's (the rank counted here, not by the code under test)."""
    from ftplan.cli import base

    d = tmp_path / "planned"
    shutil.copytree(SAMPLES / "planned", d)
    sortie = Sortie.load(d)
    card = sortie.read_card(sortie.slots()[-1])
    con = Console(width=120, record=True, color_system=None, file=io.StringIO())
    monkeypatch.setattr(base, "out", con)
    base.print_card(sortie, card)  # what `ftplan plan` / `fly --no-tui` print
    cli_text = con.export_text()
    tui_text = _cockpit_card(d)
    why_labels = ("J_acq", "rank", "Q", "visits", "fuel")
    # "fuel" is both a card row and a why row: the card's comes first
    assert _facts(cli_text, CARD_LABELS) == _facts(tui_text, CARD_LABELS)
    cli_why = cli_text[cli_text.index("why (") :]
    tui_why = tui_text[tui_text.index("why (") :]
    assert _facts(cli_why, why_labels) == _facts(tui_why, why_labels)

    raw = json.loads((d / "plans" / f"{card.index:02d}" / "rationale.json").read_text())
    by_id = {c["id"]: c for c in raw["candidates"]}
    chosen, runner = by_id[card.maneuver.id], by_id[raw["runner_up"]]
    n = len(raw["candidates"])
    rank = 1 + sum(c["j_acq"] > chosen["j_acq"] for c in raw["candidates"])
    rank_r = 1 + sum(c["j_acq"] > runner["j_acq"] for c in raw["candidates"])
    rows = {f[0]: f[1:] for f in _facts(tui_why, why_labels)}
    assert rows["J_acq"] == [f"{chosen['j_acq']:.3g}", f"{runner['j_acq']:.3g}"]
    assert rows["rank"] == [f"{rank}/{n}", f"{rank_r}/{n}"]
    assert rows["visits"] == [str(chosen["n"]), str(runner["n"])]
    assert rows["fuel"] == [f"{chosen['fuel_lb']:,.0f}", "lb", f"{runner['fuel_lb']:,.0f}", "lb"]
    assert f"why (mcts, {raw['simulations']} simulations)" in tui_why
    assert f"vs {raw['runner_up']}" in tui_why and f"vs {raw['runner_up']}" in cli_why


def test_cli_update_and_the_cockpit_debrief_show_the_same_flight_rows(tmp_path):
    """The cockpit's debrief (before update) and `ftplan update` (after) share the flying half:
    the same labels, words and numbers, in the same order."""
    from ftplan.presentation.debrief import flight_rows as rows_of
    from ftplan.tui.preview import preview_debrief

    d = tmp_path / "recorded"
    shutil.copytree(SAMPLES / "recorded", d)
    sortie = Sortie.load(d)
    card = sortie.read_card(sortie.slots()[0])
    view = preview_debrief(sortie, card, {})
    from ftplan.tui.screens.debrief import debrief_table

    tui_text = _text(debrief_table(view), width=100)
    r = CliRunner().invoke(cli_app, ["update", str(d)])
    assert r.exit_code == 0, r.output
    labels = tuple(row.label.strip() for row in rows_of(view.quality))
    assert labels[:4] == ("recorded", "Nz RMS error", "Nz max error", "pilot start")
    assert _facts(r.stdout, labels) == _facts(tui_text, labels)
    # the first maneuver has no previous one: the one marker, in both
    assert _facts(tui_text, ("since prev.",)) == [["since", "prev.", MISSING]]
    deb = Sortie.load(d).read_debrief(Sortie.load(d).slots()[0])
    assert f"{deb.nz_rms_error_g:.3f} g" in r.stdout and f"{deb.nz_rms_error_g:.3f} g" in tui_text


def test_missing_values_are_one_marker_and_units_stay_on_numbers():
    assert number(None, ".3f") == MISSING and number(float("nan"), ".3f") == MISSING
    assert number(float("inf"), ".1f") == MISSING and number(True, "d") == MISSING
    assert with_unit(None, ".3f", "g") == MISSING  # no unit after the marker
    assert with_unit(0.0841, ".3f", "g") == "0.084 g"
    rows = [Row("a", "1.0", "g"), Row("b", MISSING), Row("c", "x")]
    assert one_line(rows, ("c", "b", "a")) == "c x, a 1.0 g"  # in the order asked, none missing


def test_debrief_rows_of_a_maneuver_without_tracking(settings):
    """A recording whose Nz never tracked (all NaN): tracking rows show the marker, not 'nan'."""
    import numpy as np

    from ftplan.sortie.debrief import flight_quality

    m = settings.baseline[0]
    t = np.arange(0.0, 10.0, 0.2)
    cols = {
        "time_s": t,
        "nz_g": np.full_like(t, np.nan),
        "mach": np.full_like(t, 0.5),
        "fuel_lb": 4000.0 - t,
    }
    cols["nz_g"][:1] = 1.0  # one finite sample: extremes known, tracking not
    q = flight_quality(1, "baseline", m, settings.flight, cols, "sim", None)
    rows = {r.label: r.value for r in flight_rows(q)}
    assert rows["Nz RMS error"] == MISSING and rows["pilot start"] == MISSING
    assert rows["fuel burned"] == "9.8 lb" and rows["gaps"] == "none"
    assert not any("nan" in v or "n/a" in v for v in rows.values())


@pytest.mark.parametrize("name", ["fresh", "planned"])
def test_cockpit_card_never_says_n_a(name, tmp_path):
    d = tmp_path / name
    shutil.copytree(SAMPLES / name, d)
    text = _cockpit_card(d)
    assert "n/a" not in text and "--" not in text
