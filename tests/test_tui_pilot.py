"""The cockpit driven with Textual's Pilot: the recording cycle over real loopback UDP, the
update-and-plan screen, quitting, the link strip, and the stand-in (slow)."""

from __future__ import annotations

import re
import shutil
import struct
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from textual.pilot import Pilot
from tui_support import (
    Sender,
    card_text,
    drive,
    frame,
    listener_port,
    new_sortie,
    plain,
    record,
    rewind_to_recorded,
    sample_copy,
    send_card_frames,
    until,
)

from ftplan.core.fileio import read_mapping
from ftplan.maneuvers.profile import commanded_g, duration_s
from ftplan.sortie.folder import Phase, Sortie
from ftplan.telemetry.recorder import read_telemetry
from ftplan.telemetry.xplane import encode_frame
from ftplan.tui.app import CockpitApp, run_cockpit
from ftplan.tui.screens.debrief import DebriefScreen
from ftplan.tui.screens.help import ConfirmScreen, HelpScreen
from ftplan.tui.screens.planning import PlanningScreen, StepState
from ftplan.tui.widgets.card import CardPanel
from ftplan.tui.widgets.link_strip import LinkStrip, link_renderable
from ftplan.tui.widgets.profile import ProfilePlot
from ftplan.tui.widgets.recording_line import RecState


def _loopback(d: Path, **kw: object) -> CockpitApp:
    return CockpitApp(d, host="127.0.0.1", port=0, **kw)  # type: ignore[arg-type]


def _strip(app: CockpitApp) -> str:
    view = app.main.query_one("#link", LinkStrip).view
    assert view is not None
    return plain(link_renderable(view))


async def _accept_and_plan(pilot: Pilot, app: CockpitApp, timeout: float = 20.0) -> PlanningScreen:
    """a on the debrief; wait for the update-and-plan screen to finish without a failure."""
    await pilot.press("a")
    await until(pilot, lambda: isinstance(app.screen, PlanningScreen))
    screen = app.screen
    assert isinstance(screen, PlanningScreen)
    await until(pilot, lambda: screen.finished, timeout=timeout)
    assert screen.failed is None, screen.failed
    return screen


# --------------------------------------------------------------------------- the recording cycle


def test_record_stop_accept_over_loopback_udp(tmp_path, settings):
    """A full baseline cycle on the X-Plane path: r, packets over UDP, s, debrief, a, next card."""
    d = new_sortie(tmp_path, settings)
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        assert "BASELINE 1/3" in card_text(app) and app.main.rec_state is RecState.IDLE
        await pilot.press("r")
        assert app.tap.active and app.main.rec_state is RecState.RECORDING
        m = app.card.maneuver
        ts = np.arange(0.0, duration_s(m, settings.flight) + 1e-9, 0.2)
        send_card_frames(app, settings, len(ts), pace_s=0.002)
        await until(pilot, lambda: app.tap.frames == len(ts))
        await pilot.pause(0.2)  # a sample draws the live points
        assert app.main.query_one("#profile", ProfilePlot).flown_count == len(ts)
        await pilot.press("s")
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        q = app.screen.view.quality
        assert q.samples == len(ts)
        assert q.fuel_burned_lb == pytest.approx(1.2 * ts[-1], abs=0.05)  # 1.2 lb/s sent
        assert q.mach_max_dev == pytest.approx(0.0, abs=1e-3)
        screen = await _accept_and_plan(pilot, app)
        assert [s.state for s in screen.steps[:3]] == [
            StepState.DONE,
            StepState.SKIPPED,  # no fit before the third baseline
            StepState.SKIPPED,  # baseline cards are not planned
        ]
        await pilot.press("enter")
        await until(pilot, lambda: not isinstance(app.screen, PlanningScreen))
        assert "BASELINE 2/3" in card_text(app)

    drive(app, script)
    sortie = Sortie.load(d)
    assert sortie.phase is Phase.FLY
    assert sortie.slots()[0].updated and sortie.slots()[0].recorded


def test_packet_storm_leaves_ui_responsive_and_recording_intact(tmp_path, settings):
    """Thousands of malformed datagrams interleaved with good ones over real loopback UDP."""
    d = new_sortie(tmp_path, settings)
    app = _loopback(d)
    bad = [
        b"DATA",  # truncated
        b"JUNK" + b"\x00" * 41,  # bad header
        b"DATA*" + b"\x01" * 35,  # record area not a multiple of 36
        b"DATA*" + b"\x00\x00\x00\x00" + b"\x00\x00\xc0\x7f" * 8,  # NaN
        b"DATA*" + b"\xff" * 9230,  # oversized
    ]
    sent_bad = [0]

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        await pilot.press("r")
        m = app.card.maneuver
        good = [encode_frame(frame(m, settings, 0.2 * i)) for i in range(60)]
        listener = app.link.listener

        def storm() -> None:
            # 40 bad datagrams per good one, as fast as the socket takes them; every 10 bursts
            # wait for the listener to have seen them all, so the kernel's receive buffer
            # never overflows and the counts below can be exact.
            s = Sender(listener.port)
            sent = 0
            for i, pkt in enumerate(good):
                for _ in range(40):
                    s.send(bad[sent_bad[0] % len(bad)])
                    sent_bad[0] += 1
                s.send(pkt)
                sent += 41
                if i % 10 == 9:
                    t0 = time.monotonic()
                    while listener.link().datagrams < sent:
                        assert time.monotonic() - t0 < 10, "listener fell behind"
                        time.sleep(0.001)
            s.close()

        th = threading.Thread(target=storm)
        th.start()
        # The UI answers keys while the storm is on.
        t0 = time.monotonic()
        await pilot.press("question_mark")
        await until(pilot, lambda: isinstance(app.screen, HelpScreen), timeout=5)
        await pilot.press("escape")
        await until(pilot, lambda: not isinstance(app.screen, HelpScreen), timeout=5)
        assert time.monotonic() - t0 < 5
        th.join()
        await until(pilot, lambda: app.tap.frames == len(good))
        link = listener.link()
        assert sum(link.drops.values()) == sent_bad[0]  # every bad one counted
        assert len(link.drops) >= 4  # ... by reason
        await pilot.press("s")
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        assert sum(app.screen.view.drops.values()) == sent_bad[0]

    drive(app, script)
    # Reopened later, the pending recording's debrief still knows its data quality.
    app = CockpitApp(d, live=False)

    async def reopen(pilot: Pilot) -> None:
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        assert sum(app.screen.view.drops.values()) == sent_bad[0]

    drive(app, reopen)
    tel = read_telemetry(Sortie.load(d).slot_for(1).telemetry_path)
    m = Sortie.load(d).read_card(Sortie.load(d).slot_for(1)).maneuver
    want = [float(commanded_g(m, settings.flight, 0.2 * i)) for i in range(60)]
    assert np.allclose(tel.columns["nz_g"], want, atol=1e-5)


@pytest.mark.parametrize("how", ["dialog", "abrupt"])
def test_quitting_while_recording_saves_every_frame(tmp_path, settings, how):
    """q asks first and y saves; an abrupt exit (the terminal goes away) saves too."""
    d = new_sortie(tmp_path, settings)
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        await record(pilot, app, settings, 7)
        if how == "dialog":
            await pilot.press("q")
            assert isinstance(app.screen, ConfirmScreen)
            await pilot.press("y")
        else:
            app.exit(0)
        await pilot.pause()

    drive(app, script)
    assert app.return_code == 0
    sortie = Sortie.load(d)
    slot = sortie.slot_for(1)
    assert sortie.phase is Phase.UPDATE
    assert len(slot.telemetry_path.read_text().splitlines()) == 1 + 7  # header + every frame
    assert read_mapping(slot.recording_path)["reason"] == "interrupted"


def test_a_stray_q_while_recording_loses_nothing(tmp_path, settings):
    d = new_sortie(tmp_path, settings)
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        await record(pilot, app, settings, 10)
        await pilot.press("q")
        assert isinstance(app.screen, ConfirmScreen)
        await pilot.press("n")
        assert app.tap.active and app.screen is app.main  # still recording
        await pilot.press("s")  # stop still works after the refused quit
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))

    drive(app, script)
    assert Sortie.load(d).phase is Phase.UPDATE  # saved and waiting for update


def test_discard_asks_then_moves_the_recording_aside(tmp_path, settings):
    d = new_sortie(tmp_path, settings)
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        await record(pilot, app, settings, 10)
        await pilot.press("s")
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        await pilot.press("d")
        await until(pilot, lambda: isinstance(app.screen, ConfirmScreen))
        await pilot.press("n")  # second thoughts: back to the debrief, nothing moved
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        assert Sortie.load(d).phase is Phase.UPDATE
        await pilot.press("d")
        await until(pilot, lambda: isinstance(app.screen, ConfirmScreen))
        await pilot.press("y")
        await until(pilot, lambda: app.screen is app.main)
        assert "BASELINE 1/3" in card_text(app) and app.main.rec_state is RecState.IDLE

    drive(app, script)
    assert Sortie.load(d).phase is Phase.FLY
    kept = list((d / "maneuvers" / "01_baseline" / "discarded").glob("telemetry-*.csv"))
    assert len(kept) == 1 and len(kept[0].read_text().splitlines()) == 1 + 10


@pytest.mark.parametrize("force", [False, True], ids=["reopen", "force"])
def test_opening_mid_cycle(tmp_path, force):
    """A folder left at phase update reopens on its debrief and accepting runs the update; with
    force the recording is moved aside instead (the card is flown again, nothing deleted)."""
    d = sample_copy(tmp_path, "recorded")
    app = _loopback(d, force=force)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        if force:
            assert app.screen is app.main and "BASELINE 1/3" in card_text(app)
            return
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        assert app.screen.view.quality.samples > 50  # the sample's recorded porpoise
        screen = await _accept_and_plan(pilot, app)
        assert screen.steps[0].state is StepState.DONE
        await pilot.press("enter")
        await pilot.pause()
        assert "BASELINE 2/3" in card_text(app)

    drive(app, script)
    assert Sortie.load(d).phase is Phase.FLY
    discarded = list((d / "maneuvers" / "01_baseline" / "discarded").glob("telemetry-*.csv"))
    assert len(discarded) == (1 if force else 0)


def test_a_failing_step_is_one_line_and_loses_nothing(tmp_path, monkeypatch):
    d = sample_copy(tmp_path, "recorded")
    from ftplan import cycle
    from ftplan.core.errors import SortieError

    def broken_update(sortie, accept_partial=False):
        raise SortieError(f"{sortie.path}: telemetry.csv: line 7 is not numeric")

    monkeypatch.setattr(cycle, "update", broken_update)
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        await pilot.press("a")
        await until(pilot, lambda: isinstance(app.screen, PlanningScreen))
        screen = app.screen
        await until(pilot, lambda: screen.finished)
        assert "line 7 is not numeric" in screen.failed
        assert screen.steps[0].state is StepState.FAILED
        assert "nothing was lost" in str(screen.query_one("#plan-status").render())
        await pilot.press("enter")
        # Back on the unprocessed recording's debrief: accept again or discard.
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))

    drive(app, script)
    assert Sortie.load(d).phase is Phase.UPDATE  # the recording is still there, unprocessed


# --------------------------------------------------------------------------- the link


def test_link_strip_goes_receiving_then_stale_when_the_sender_stops(tmp_path, settings):
    d = new_sortie(tmp_path, settings)
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        assert "WAITING" in _strip(app)
        send_card_frames(app, settings, 5)
        await until(pilot, lambda: "RECEIVING" in _strip(app), timeout=5)
        assert "M 0.500" in _strip(app)  # the last frame's values
        await until(pilot, lambda: "STALE" in _strip(app), timeout=5)
        assert not app.tap.active and app.tap.frames == 0  # nothing recorded unasked

    drive(app, script)


def test_cockpit_reports_a_busy_port_without_crashing(tmp_path, settings):
    d = new_sortie(tmp_path, settings)
    blocker = Sender(0).sock
    blocker.bind(("127.0.0.1", 0))
    port = blocker.getsockname()[1]
    try:
        assert run_cockpit(d, host="127.0.0.1", port=port) != 0
        app = CockpitApp(d, host="127.0.0.1", port=port)

        async def script(pilot: Pilot) -> None:
            await pilot.pause()
            strip = _strip(app)
            assert "ERROR" in strip and "already in use" in strip

        drive(app, script)
    finally:
        blocker.close()


def test_run_cockpit_missing_sortie_is_one_line(tmp_path, capsys):
    code = run_cockpit(tmp_path / "nope", port=0)
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1 and "Traceback" not in err


def test_cockpit_warns_when_listening_to_anyone(tmp_path, settings) -> None:
    """Issue 10: listening on all interfaces with no allow-list is said in the cockpit."""
    d = tmp_path / "s"
    Sortie.create(d, "fixed", settings, source="xplane")
    app = CockpitApp(d, host="0.0.0.0", port=0)

    async def script(pilot: Pilot) -> list[str]:
        await pilot.pause()
        return [str(n.message) for n in app._notifications]

    notes = drive(app, script, size=(100, 30))
    assert any("--allow-from" in n for n in notes), notes


def test_cockpit_refuses_telemetry_that_does_not_fit_the_xplane_map(tmp_path, settings):
    """Issue 14: X-Plane 12 DATA arriving while the 11 map is chosen stops the recording and
    moves it aside; the link strip says why in one line; `r` will not record again. Issue 25:
    one such datagram is only counted; it takes them sustained (5 over a second)."""
    from ftplan.telemetry.listener import Listener
    from ftplan.telemetry.xpversion import MapSelector

    d = new_sortie(tmp_path, settings)
    lis = Listener("127.0.0.1", 0, selector=MapSelector("11"), queue_size=1000).start()
    xp12 = b"DATA*" + struct.pack("<i8f", 151, 16.9, 15.0, 0.0, 0.63, 620.0, 400.0, -999, -999)
    app = CockpitApp(d, host="127.0.0.1", port=0, listener=lis)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        await record(pilot, app, settings, 10)
        s = Sender(lis.port)
        s.send(xp12)
        await until(pilot, lambda: lis.link().drops.get("unknown_row") == 1)
        assert app.tap.active and lis.refused is None  # one odd datagram
        for _ in range(40):
            if not app.tap.active:
                break
            s.send(xp12)
            await pilot.pause(0.05)
        s.close()
        await until(pilot, lambda: not app.tap.active)
        await pilot.pause(0.2)
        view = app.main.query_one("#link", LinkStrip).view
        assert view.state == "error" and "row 151" in view.note and "\n" not in view.note
        await pilot.press("r")
        await pilot.pause(0.2)
        assert not app.tap.active and app.main.rec_state is not RecState.RECORDING

    try:
        drive(app, script)
    finally:
        lis.stop()
    assert Sortie.load(d).phase is Phase.FLY  # nothing recorded for the card
    kept = list((d / "maneuvers" / "01_baseline" / "discarded").glob("telemetry-*.csv"))
    assert len(kept) == 1


# --------------------------------------------------------------------------- planning (slow)


@pytest.mark.slow
def test_ui_answers_keys_while_the_planner_runs(tmp_path, monkeypatch):
    """The planner runs in its own thread: help opens and closes mid-plan, the progress bar
    moves, and the plan still completes."""
    d = sample_copy(tmp_path, "planned")
    sortie = Sortie.load(d)
    # Back to phase plan: drop the sample's planned card (it is not flown yet).
    shutil.rmtree(sortie.slot_for(4).path)
    shutil.rmtree(sortie.model.plan_dir(4))
    assert sortie.phase is Phase.PLAN
    from ftplan import cycle

    real_plan = cycle.plan
    seen: list[int] = []

    def slow_plan(s, progress=None):
        def p(done: int, total: int) -> None:
            seen.append(done)
            progress(done, total)
            time.sleep(0.05)  # a slower machine: the search takes a few seconds

        return real_plan(s, progress=p)

    monkeypatch.setattr(cycle, "plan", slow_plan)
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await until(pilot, lambda: isinstance(app.screen, PlanningScreen))
        screen = app.screen
        await until(pilot, lambda: len(seen) > 5)
        await pilot.press("question_mark")
        await until(pilot, lambda: isinstance(app.screen, HelpScreen), timeout=2)
        assert not screen.finished  # still planning behind the help screen
        await pilot.press("escape")
        await until(pilot, lambda: screen.finished, timeout=60)
        assert screen.failed is None
        bar = screen.query_one("#plan-progress")
        assert bar.progress == bar.total == max(seen)
        await pilot.press("enter")
        await pilot.pause()
        assert "PLANNED 1/" in card_text(app)

    drive(app, script)


@pytest.mark.slow
def test_third_baseline_accept_runs_fit_baseline_and_plan_from_the_same_screen(tmp_path):
    """Accepting the third baseline's debrief: update → fit-baseline → plan (MCTS, progress) →
    the first planned card, all on the one update-and-plan screen."""
    d = sample_copy(tmp_path, "planned")
    rewind_to_recorded(d, 3)
    # A shorter hyperparameter search keeps the test in seconds; the flow is what is tested.
    cfg = d / "config.yaml"
    cfg.write_text(re.sub(r"max_iterations: \d+", "max_iterations: 150", cfg.read_text()))
    assert Sortie.load(d).phase is Phase.UPDATE
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        assert "baseline 3/3" in app.screen.view.title
        screen = await _accept_and_plan(pilot, app, timeout=180)
        assert [s.state for s in screen.steps] == [StepState.DONE] * 4
        assert "U_0" in screen.steps[1].detail
        bar = screen.query_one("#plan-progress")
        assert bar.display and bar.total > 1 and bar.progress == bar.total
        await pilot.press("enter")
        await pilot.pause()
        assert "PLANNED 1/" in card_text(app)
        assert app.main.query_one("#card", CardPanel).view.why is not None  # J_acq, Q, visits

    drive(app, script)
    assert Sortie.load(d).phase is Phase.FLY


# --------------------------------------------------------------------------- the stand-in (slow)


@pytest.mark.slow
@pytest.mark.parametrize(
    "sample, before, after",
    [(None, "BASELINE 1/3", "BASELINE 2/3"), ("planned", "PLANNED 1/", "PLANNED 2/")],
    ids=["baseline", "planned"],
)
def test_a_card_flown_on_the_standin_over_udp(tmp_path, settings, sample, before, after):
    """--source sim: r flies the card on the JSBSim stand-in (fast), the recording stops itself
    at the card's end, the debrief shows the flight, a accepts, and the next card follows (for
    a planned card after update → plan with the progress bar run to the full budget)."""
    d = new_sortie(tmp_path, settings) if sample is None else sample_copy(tmp_path, sample)
    app = CockpitApp(d, source="sim", host="127.0.0.1", port=0, speed=25.0)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        assert before in card_text(app)
        await until(pilot, lambda: app.main.sim_ready, timeout=60)
        assert "RECEIVING" in _strip(app)
        await pilot.press("r")
        await until(pilot, lambda: isinstance(app.screen, DebriefScreen), timeout=60)
        q = app.screen.view.quality
        card_s = duration_s(app.card.maneuver, Sortie.load(d).settings.flight)
        assert q.samples >= card_s * Sortie.load(d).settings.flight.sample_rate_hz
        assert q.nz_rms_error_g is not None and q.nz_rms_error_g < 0.15
        assert q.mach_max_dev < 0.05
        screen = await _accept_and_plan(pilot, app, timeout=120)
        if sample == "planned":
            bar = screen.query_one("#plan-progress")
            assert bar.total and bar.progress == bar.total  # simulations / budget, complete
        await pilot.press("enter")
        await pilot.pause()
        assert after in card_text(app)

    drive(app, script, size=(100, 30))


def test_listener_port_helper_matches_the_strip(tmp_path, settings):
    """The strip names the port the listener really bound (port 0 → the kernel's choice)."""
    d = new_sortie(tmp_path, settings)
    app = _loopback(d)

    async def script(pilot: Pilot) -> None:
        await pilot.pause()
        assert f"127.0.0.1:{listener_port(app)}" in _strip(app)

    drive(app, script)
