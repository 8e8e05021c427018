"""SVG snapshots of the cockpit's screens, made from the sample sortie folders in tests/samples.

Deterministic by construction: the app runs offline (no listener, no stand-in), the clock
behind the elapsed time is frozen, and live data comes from a committed telemetry file.
Regenerate with `python -m pytest tests/test_tui_snapshots.py --snapshot-update` and look at
the SVGs before committing them.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from tui_support import StandInStub, rewind_to_recorded

from ftplan.presentation import fit_line, update_line
from ftplan.sortie.fitrecord import FitSummary
from ftplan.telemetry.recorder import read_telemetry
from ftplan.tui.app import CockpitApp
from ftplan.tui.messages import PlanProgress, StepChanged
from ftplan.tui.screens.debrief import DebriefScreen
from ftplan.tui.screens.planning import PlanningScreen, StepState, StepView

SAMPLES = Path(__file__).parent / "samples"


class FrozenClock:
    def __init__(self, t: float = 100.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


@pytest.fixture(autouse=True)
def _colour(monkeypatch):
    """Snapshots are taken in colour unless a test asks otherwise, whatever the CI shell sets."""
    monkeypatch.delenv("NO_COLOR", raising=False)


def _copy(name: str, tmp_path: Path) -> Path:
    src = SAMPLES / name
    # the samples are committed: a missing one is a broken checkout, not a reason to skip
    assert src.exists(), f"tests/samples/{name} missing: run tests/samples/make_samples.py"
    dst = tmp_path / name  # same folder name: the title shows it
    shutil.copytree(src, dst)
    return dst


def test_card_baseline_80x24(snap_compare, tmp_path):
    app = CockpitApp(_copy("fresh", tmp_path), live=False, clock=FrozenClock())
    assert snap_compare(app, terminal_size=(80, 24))


def test_card_planned_with_rationale_120x32(snap_compare, tmp_path):
    app = CockpitApp(_copy("planned", tmp_path), live=False, clock=FrozenClock())
    assert snap_compare(app, terminal_size=(120, 32))


def test_card_planned_80x24(snap_compare, tmp_path):
    app = CockpitApp(_copy("planned", tmp_path), live=False, clock=FrozenClock())
    assert snap_compare(app, terminal_size=(80, 24))


@pytest.mark.parametrize("no_color", [False, True], ids=["colour", "no-colour"])
def test_recording_with_live_nz(snap_compare, tmp_path, monkeypatch, no_color):
    """Recording, with the as-flown Nz over the command; also with NO_COLOR (monochrome), where
    the state must still read in words and the traces apart by their glyphs."""
    if no_color:
        monkeypatch.setenv("NO_COLOR", "1")
    clock = FrozenClock()
    app = CockpitApp(_copy("fresh", tmp_path), live=False, clock=clock)
    tel = read_telemetry(SAMPLES / "recorded" / "maneuvers" / "01_baseline" / "telemetry.csv")
    names = list(tel.columns)
    rows = [{k: float(tel.columns[k][i]) for k in names} for i in range(45)]

    async def run_before(pilot) -> None:
        await pilot.press("r")
        for row in rows:  # what the listener thread would hand the tap
            app.tap.on_frame(row)
        clock.t += 9.0
        app.main.sample_link()  # what the 10 Hz timer posts
        await pilot.pause()

    assert snap_compare(app, terminal_size=(100, 30), run_before=run_before)


def test_recording_on_the_standin_100x30(snap_compare, tmp_path):
    """Issue 25: with the stand-in the recording line's hint is whole at 100 columns."""
    clock = FrozenClock()
    app = CockpitApp(_copy("fresh", tmp_path), live=False, clock=clock)
    tel = read_telemetry(SAMPLES / "recorded" / "maneuvers" / "01_baseline" / "telemetry.csv")
    rows = [{k: float(tel.columns[k][i]) for k in tel.columns} for i in range(45)]

    async def run_before(pilot) -> None:
        await pilot.pause()
        app.link.sim = StandInStub()  # as --source sim would have it, without JSBSim
        app.main.sim_ready = True
        await pilot.press("r")
        for row in rows:
            app.tap.on_frame(row)
        clock.t += 9.0
        app.main.sample_link()
        await pilot.pause()

    assert snap_compare(app, terminal_size=(100, 30), run_before=run_before)
    app.link.sim = None


def test_debrief_of_the_second_baseline_100x30(snap_compare, tmp_path):
    """Issue 25: card 2's debrief shows the fuel since card 1 and that nothing is planned."""
    d = _copy("planned", tmp_path)
    rewind_to_recorded(d, 2)
    app = CockpitApp(d, live=False, clock=FrozenClock())
    assert snap_compare(app, terminal_size=(100, 30))


def test_debrief_of_a_recorded_baseline(snap_compare, tmp_path):
    app = CockpitApp(_copy("recorded", tmp_path), live=False, clock=FrozenClock())

    async def run_before(pilot) -> None:
        # A recording not yet accepted: the cockpit reopens on its debrief.
        await pilot.pause()
        assert isinstance(app.screen, DebriefScreen)

    assert snap_compare(app, terminal_size=(100, 30), run_before=run_before)


def test_planning_progress(snap_compare, tmp_path):
    """The update-and-plan screen frozen half-way through an MCTS budget."""
    app = CockpitApp(_copy("planned", tmp_path), live=False, clock=FrozenClock())

    async def run_before(pilot) -> None:
        await pilot.pause()
        sortie = app.sortie
        slot = sortie.slots()[2]
        deb = sortie.read_debrief(slot)
        fit = sortie.model.fit_record()
        screen = PlanningScreen(sortie, run=False, clock=app.clock)
        app.push_screen(screen)
        await pilot.pause()
        # what the planning thread posts
        screen.post_message(StepChanged(0, StepView("update", StepState.DONE, update_line(deb))))
        fitted = fit_line(_fit_summary(fit))
        screen.post_message(StepChanged(1, StepView("fit-baseline", StepState.DONE, fitted)))
        screen.post_message(StepChanged(2, StepView("plan", StepState.RUNNING, "policy mcts")))
        budget = sortie.settings.mcts.simulations_per_action * 136
        screen.post_message(PlanProgress(budget // 2, budget))
        await pilot.pause()

    assert snap_compare(app, terminal_size=(80, 24), run_before=run_before)


def test_help_screen(snap_compare, tmp_path):
    app = CockpitApp(_copy("fresh", tmp_path), live=False, clock=FrozenClock())
    assert snap_compare(app, press=["question_mark"], terminal_size=(100, 36))


def _fit_summary(record: dict) -> FitSummary:
    """fit.yaml back to the FitSummary fit-baseline returned (the sample has no calibration)."""
    import dataclasses

    names = {f.name for f in dataclasses.fields(FitSummary)} - {"calibration"}
    kw = {k: v for k, v in record.items() if k in names}
    kw.setdefault("true_rmse_all", None)
    return FitSummary(**kw)


def test_program_sortie_shows_where_the_program_stands_100x24(snap_compare, tmp_path):
    from ftplan.program.folder import Program

    prog = Program.create(tmp_path / "prog", policy="greedy", cards=2, max_sorties=4)
    sortie = prog.next_sortie()
    sortie.log("spec_check", index=4, n_train=140, cm_2sigma=0.041, met=False,
               derivatives_met=False, open=["M1.0 cm_alpha", "M1.0 cm_qhat"])  # fmt: skip
    app = CockpitApp(sortie.path, live=False, clock=FrozenClock())
    assert snap_compare(app, terminal_size=(100, 24))
