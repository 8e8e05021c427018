"""The cockpit: panel rendering, the recording tap, and Pilot tests over real loopback UDP."""

from __future__ import annotations

import asyncio
import io
import math
import re
import shutil
import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console

from ftplan.maneuvers import Maneuver, commanded_g, duration_s, load_factor_profile
from ftplan.sortie import Phase, Sortie
from ftplan.telemetry.channels import CHANNEL_NAMES
from ftplan.telemetry.xplane import encode_frame
from ftplan.tui.app import CockpitApp
from ftplan.tui.card import CardPanel
from ftplan.tui.debrief import DebriefScreen
from ftplan.tui.help import ConfirmScreen, HelpScreen
from ftplan.tui.planning import PlanningScreen
from ftplan.tui.profile import FLOWN_MARK, LimitLine, render_profile
from ftplan.tui.recording import RecordingTap, RecState
from ftplan.tui.telemetry import LinkView, link_renderable

SAMPLES = Path(__file__).parent / "samples"


def plain(renderable, width: int = 100) -> str:
    con = Console(width=width, record=True, color_system=None, file=io.StringIO())
    con.print(renderable)
    return con.export_text()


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


def test_profile_survives_tiny_and_empty_inputs(settings):
    m = settings.baseline[0]
    t, g = load_factor_profile(m, settings.flight)
    for w, h in ((1, 1), (5, 3), (12, 4)):
        out = render_profile(w, h, t, g, [], [float("nan")], [float("nan")])
        assert len(out) <= max(h, 3)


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


def test_recording_state_is_in_words_not_only_colour():
    from ftplan.tui.recording import RecordingView, recording_renderable

    def words(state: RecState) -> str:
        view = RecordingView(state, 12.34, 62, 15.0, "saved maneuvers/01_baseline/telemetry.csv")
        return recording_renderable(view, lambda s: "").plain

    assert "RECORDING" in words(RecState.RECORDING) and "00:12.3" in words(RecState.RECORDING)
    assert "NOT RECORDING" in words(RecState.IDLE)
    assert "STOPPED" in words(RecState.STOPPED) and "saved" in words(RecState.STOPPED)
    assert "FAILED" in words(RecState.FAILED)
    assert len({words(s).split()[1] for s in RecState}) == len(RecState)  # all distinct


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


# --------------------------------------------------------------------------- Pilot helpers


def _frame(m: Maneuver, settings, t: float, fuel0: float = 4800.0) -> dict[str, float]:
    f = {name: math.nan for name in CHANNEL_NAMES}
    f.update(
        mach=m.mach,
        rho_slugft3=0.0014962,
        qbar_psf=0.7 * 1195.0 * m.mach**2,
        p_rads=0.0,
        q_rads=0.02 * math.sin(t),
        r_rads=0.0,
        alpha_rad=0.04 + 0.03 * math.sin(t),
        de_rad=-0.03,
        nz_g=float(commanded_g(m, settings.flight, t)),
        vtrue_fps=1058.0 * m.mach,
        alt_ft=15000.0,
        fuel_flow_pps=1.2,
        fuel_lb=fuel0 - 1.2 * t,
        sim_time_s=t,
    )
    return f


class _Sender:
    """A UDP sender standing in for X-Plane (DATA packets from synthetic frames)."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.addr = ("127.0.0.1", port)

    def send(self, data: bytes) -> None:
        self.sock.sendto(data, self.addr)

    def close(self) -> None:
        self.sock.close()


def _send_card_frames(app: CockpitApp, settings, n: int) -> None:
    """n frames of the card's maneuver at 5 Hz (t = 0, 0.2, ...) to the cockpit over UDP."""
    s = _Sender(app.listener.port)
    for i in range(n):
        s.send(encode_frame(_frame(app.card.maneuver, settings, 0.2 * i)))
    s.close()


async def _until(pilot, cond: Callable[[], bool], timeout: float = 20.0) -> None:
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError("condition not reached in time")
        await pilot.pause(0.05)


def _new_sortie(tmp_path: Path, settings, policy: str = "fixed") -> Path:
    d = tmp_path / "sortie"
    Sortie.create(d, policy, settings, seed=3)
    return d


def _sample(name: str) -> Path:
    """tests/samples/<name>; skips the test when the samples have not been built."""
    src = SAMPLES / name
    if not src.exists():
        pytest.skip(f"tests/samples/{name} missing: run tests/samples/make_samples.py")
    return src


def _sample_copy(tmp_path: Path, name: str, dest: str | None = None) -> Path:
    """A copy of sample sortie `name` to work on, at tmp_path/(dest or name)."""
    d = tmp_path / (dest or name)
    shutil.copytree(_sample(name), d)
    return d


def _card_text(app: CockpitApp) -> str:
    from ftplan.tui.card import card_renderable

    view = app.query_one("#card", CardPanel).view
    assert view is not None
    return plain(card_renderable(view))


# --------------------------------------------------------------------------- Pilot tests


def test_record_stop_accept_over_loopback_udp(tmp_path, settings):
    """A full baseline cycle on the X-Plane path: r, packets over UDP, s, debrief, a, next card."""
    d = _new_sortie(tmp_path, settings)

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            assert "BASELINE 1/3" in _card_text(app)
            assert app.rec_state is RecState.IDLE
            await pilot.press("r")
            assert app.tap.active and app.rec_state is RecState.RECORDING
            m = app.card.maneuver
            sender = _Sender(app.listener.port)
            ts = np.arange(0.0, duration_s(m, settings.flight) + 1e-9, 0.2)
            for t in ts:
                sender.send(encode_frame(_frame(m, settings, float(t))))
                time.sleep(0.002)
            sender.close()
            await _until(pilot, lambda: app.tap.frames == len(ts))
            await pilot.pause(0.2)  # a tick draws the live points
            assert app.query_one("#profile").flown_count == len(ts)
            await pilot.press("s")
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
            view = app.screen.view
            assert view.quality.samples == len(ts)
            assert view.quality.fuel_burned_lb == pytest.approx(1.2 * ts[-1], abs=0.05)
            assert view.quality.mach_max_dev == pytest.approx(0.0, abs=1e-3)
            await pilot.press("a")
            await _until(pilot, lambda: isinstance(app.screen, PlanningScreen))
            await _until(pilot, lambda: app.screen.finished)
            assert app.screen.failed is None
            await pilot.press("enter")
            await _until(pilot, lambda: not isinstance(app.screen, PlanningScreen))
            assert "BASELINE 2/3" in _card_text(app)
        sortie = Sortie.load(d)
        assert sortie.phase is Phase.FLY
        first = sortie.slots()[0]
        assert first.updated and first.recorded

    asyncio.run(run())


def test_packet_storm_leaves_ui_responsive_and_recording_intact(tmp_path, settings):
    """Thousands of malformed datagrams interleaved with good ones over real loopback UDP."""
    d = _new_sortie(tmp_path, settings)
    from ftplan.telemetry.recorder import read_telemetry

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            await pilot.press("r")
            m = app.card.maneuver
            good = [encode_frame(_frame(m, settings, 0.2 * i)) for i in range(60)]
            bad = [
                b"DATA",  # truncated
                b"JUNK" + b"\x00" * 41,  # bad header
                b"DATA*" + b"\x01" * 35,  # record area not a multiple of 36
                b"DATA*" + b"\x00\x00\x00\x00" + b"\x00\x00\xc0\x7f" * 8,  # NaN
                b"DATA*" + b"\xff" * 9230,  # oversized
            ]
            sent_bad = [0]

            def storm() -> None:
                # Bursts of 40 bad datagrams per good one, as fast as the socket takes them;
                # every 10 bursts wait for the listener to have seen them all, so the kernel's
                # receive buffer never overflows and the counts below can be exact.
                s = _Sender(app.listener.port)
                sent = 0
                for i, pkt in enumerate(good):
                    for _ in range(40):
                        s.send(bad[sent_bad[0] % len(bad)])
                        sent_bad[0] += 1
                    s.send(pkt)
                    sent += 41
                    if i % 10 == 9:
                        t0 = time.monotonic()
                        while app.listener.link().datagrams < sent:
                            assert time.monotonic() - t0 < 10, "listener fell behind"
                            time.sleep(0.001)
                s.close()

            th = threading.Thread(target=storm)
            th.start()
            # The UI answers keys while the storm is on.
            t0 = time.monotonic()
            await pilot.press("question_mark")
            await _until(pilot, lambda: isinstance(app.screen, HelpScreen), timeout=5)
            await pilot.press("escape")
            await _until(pilot, lambda: not isinstance(app.screen, HelpScreen), timeout=5)
            assert time.monotonic() - t0 < 5
            th.join()
            await _until(pilot, lambda: app.tap.frames == len(good))
            link = app.listener.link()
            assert sum(link.drops.values()) == sent_bad[0]  # every bad one counted
            assert len(link.drops) >= 4  # ... by reason
            await pilot.press("s")
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
            assert sum(app.screen.view.drops.values()) == sent_bad[0]
        # Reopened later, the pending recording's debrief still knows its data quality.
        app = CockpitApp(d, live=False)
        async with app.run_test(size=(80, 24)) as pilot:
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
            assert sum(app.screen.view.drops.values()) == sent_bad[0]
        tel = read_telemetry(Sortie.load(d).slot_for(1).telemetry_path)
        want = [float(commanded_g(m, settings.flight, 0.2 * i)) for i in range(60)]
        assert np.allclose(tel.columns["nz_g"], want, atol=1e-5)

    asyncio.run(run())


def test_quit_while_recording_asks_then_saves(tmp_path, settings):
    d = _new_sortie(tmp_path, settings)

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            await pilot.press("r")
            _send_card_frames(app, settings, 10)
            await _until(pilot, lambda: app.tap.frames == 10)
            await pilot.press("q")
            assert isinstance(app.screen, ConfirmScreen)
            await pilot.press("n")  # a stray q does not lose or end the recording
            assert app.tap.active and not isinstance(app.screen, ConfirmScreen)
            await pilot.press("s")  # stop still works after the refused quit
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
        sortie = Sortie.load(d)
        assert sortie.phase is Phase.UPDATE  # saved and waiting for update

    asyncio.run(run())

    d2 = tmp_path / "second"
    Sortie.create(d2, "fixed", settings, seed=4)

    async def run_quit() -> None:
        app = CockpitApp(d2, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            await pilot.press("r")
            _send_card_frames(app, settings, 7)
            await _until(pilot, lambda: app.tap.frames == 7)
            await pilot.press("q")
            await pilot.press("y")
            await pilot.pause()
        assert app.return_code == 0

    asyncio.run(run_quit())
    sortie = Sortie.load(d2)
    assert sortie.phase is Phase.UPDATE
    rows = sortie.slot_for(1).telemetry_path.read_text().splitlines()
    assert len(rows) == 1 + 7  # header + every frame


def test_cockpit_reports_a_busy_port_without_crashing(tmp_path, settings):
    d = _new_sortie(tmp_path, settings)
    blocker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    blocker.bind(("127.0.0.1", 0))
    port = blocker.getsockname()[1]
    try:
        from ftplan.tui.app import run_cockpit

        code = run_cockpit(d, host="127.0.0.1", port=port)
        assert code != 0

        async def run() -> None:
            app = CockpitApp(d, host="127.0.0.1", port=port)
            async with app.run_test(size=(80, 24)) as pilot:
                await pilot.pause()
                assert app.link_view().state == "error"
                assert "already in use" in app.link_view().note

        asyncio.run(run())
    finally:
        blocker.close()


def test_run_cockpit_missing_sortie_is_one_line(tmp_path, capsys):
    from ftplan.tui.app import run_cockpit

    code = run_cockpit(tmp_path / "nope", port=0)
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1 and "Traceback" not in err


# --------------------------------------------------------------------------- stand-in flights


@pytest.mark.slow
def test_baseline_flown_on_the_standin_over_udp(tmp_path, settings):
    """--source sim: r flies the card on the JSBSim stand-in (fast), the recording stops itself
    at the card's end, the debrief shows the flight, a accepts."""
    d = _new_sortie(tmp_path, settings)

    async def run() -> None:
        app = CockpitApp(d, source="sim", host="127.0.0.1", port=0, speed=25.0)
        async with app.run_test(size=(100, 30)) as pilot:
            await _until(pilot, lambda: app.sim_ready, timeout=60)
            assert app.link_view().state == "receiving"
            await pilot.press("r")
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen), timeout=60)
            view = app.screen.view
            card_s = duration_s(app.card.maneuver, settings.flight)
            assert view.quality.samples >= card_s * settings.flight.sample_rate_hz
            assert view.quality.nz_rms_error_g is not None and view.quality.nz_rms_error_g < 0.15
            assert view.quality.mach_max_dev < 0.05
            await pilot.press("a")
            await _until(pilot, lambda: isinstance(app.screen, PlanningScreen))
            await _until(pilot, lambda: app.screen.finished, timeout=60)
            assert app.screen.failed is None
            await pilot.press("enter")
            await pilot.pause()
            assert "BASELINE 2/3" in _card_text(app)

    asyncio.run(run())


@pytest.mark.slow
def test_planned_card_flown_on_the_standin_then_planned_again(tmp_path, settings):
    """From a sample sortie after fit-baseline and one plan: fly the planned card on the
    stand-in, accept, and watch update → plan (progress bar) → the next planned card."""
    d = _sample_copy(tmp_path, "planned")

    async def run() -> None:
        app = CockpitApp(d, source="sim", host="127.0.0.1", port=0, speed=25.0)
        async with app.run_test(size=(100, 30)) as pilot:
            await pilot.pause()
            assert "PLANNED 1/" in _card_text(app)
            await _until(pilot, lambda: app.sim_ready, timeout=60)
            await pilot.press("r")
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen), timeout=60)
            await pilot.press("a")
            await _until(pilot, lambda: isinstance(app.screen, PlanningScreen))
            screen = app.screen
            await _until(pilot, lambda: screen.finished, timeout=120)
            assert screen.failed is None, screen.failed
            bar = screen.query_one("#plan-progress")
            assert bar.total and bar.progress == bar.total  # simulations / budget, complete
            await pilot.press("enter")
            await pilot.pause()
            assert "PLANNED 2/" in _card_text(app)

    asyncio.run(run())


def test_opening_mid_cycle_finishes_the_update_and_force_refiles(tmp_path, settings):
    """A folder left at phase update reopens on its debrief (accept runs the update); with
    force the recording is moved aside instead (the card is flown again, nothing deleted)."""
    d = _sample_copy(tmp_path, "recorded")
    d2 = _sample_copy(tmp_path, "recorded", "forced")

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
            assert app.screen.view.quality.samples > 50  # the sample's recorded porpoise
            await pilot.press("a")
            await _until(pilot, lambda: isinstance(app.screen, PlanningScreen))
            await _until(pilot, lambda: app.screen.finished)
            assert app.screen.steps[0].state.value == "done"
            await pilot.press("enter")
            await pilot.pause()
            assert "BASELINE 2/3" in _card_text(app)

        app = CockpitApp(d2, host="127.0.0.1", port=0, force=True)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            assert not isinstance(app.screen, PlanningScreen)
            assert "BASELINE 1/3" in _card_text(app)

    asyncio.run(run())
    assert Sortie.load(d2).phase is Phase.FLY
    assert len(list((d2 / "maneuvers" / "01_baseline" / "discarded").glob("telemetry-*.csv"))) == 1


def test_a_failing_step_is_one_line_and_loses_nothing(tmp_path, settings, monkeypatch):
    d = _sample_copy(tmp_path, "recorded")
    from ftplan import cycle
    from ftplan.errors import SortieError

    def broken_update(sortie, accept_partial=False):
        raise SortieError(f"{sortie.path}: telemetry.csv: line 7 is not numeric")

    monkeypatch.setattr(cycle, "update", broken_update)

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
            await pilot.press("a")
            await _until(pilot, lambda: isinstance(app.screen, PlanningScreen))
            screen = app.screen
            await _until(pilot, lambda: screen.finished)
            assert "line 7 is not numeric" in screen.failed
            assert screen.steps[0].state.value == "failed"
            await pilot.press("enter")
            # Back on the unprocessed recording's debrief: accept again or discard.
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))

    asyncio.run(run())
    assert Sortie.load(d).phase is Phase.UPDATE  # the recording is still there, unprocessed


@pytest.mark.slow
def test_ui_answers_keys_while_the_planner_runs(tmp_path, settings, monkeypatch):
    """The planner runs in a worker thread: help opens and closes mid-plan, the progress bar
    moves, and the plan still completes."""
    d = _sample_copy(tmp_path, "planned")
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

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await _until(pilot, lambda: isinstance(app.screen, PlanningScreen))
            screen = app.screen
            await _until(pilot, lambda: len(seen) > 5)
            await pilot.press("question_mark")
            await _until(pilot, lambda: isinstance(app.screen, HelpScreen), timeout=2)
            assert not screen.finished  # still planning behind the help screen
            await pilot.press("escape")
            bar = screen.query_one("#plan-progress")
            await _until(pilot, lambda: screen.finished, timeout=60)
            assert screen.failed is None
            assert bar.progress == bar.total == max(seen)
            await pilot.press("enter")
            await pilot.pause()
            assert "PLANNED 1/" in _card_text(app)

    asyncio.run(run())


@pytest.mark.slow
def test_third_baseline_accept_runs_fit_baseline_and_plan_from_the_same_screen(tmp_path):
    """Accepting the third baseline's debrief: update → fit-baseline → plan (MCTS, progress) →
    the first planned card, all on the one update-and-plan screen."""
    d = _sample_copy(tmp_path, "planned")
    # Back to "third baseline recorded, not yet updated": drop what update/fit/plan wrote.
    for sub in ("model", "plans"):
        shutil.rmtree(d / sub)
        (d / sub).mkdir()
    shutil.rmtree(d / "maneuvers" / "04_planned")
    (d / "maneuvers" / "03_baseline" / "debrief.yaml").unlink()
    # A shorter hyperparameter search keeps the test in seconds; the flow is what is tested.
    cfg = d / "config.yaml"
    cfg.write_text(re.sub(r"max_iterations: \d+", "max_iterations: 150", cfg.read_text()))
    assert Sortie.load(d).phase is Phase.UPDATE

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
            assert "baseline 3/3" in app.screen.view.title
            await pilot.press("a")
            await _until(pilot, lambda: isinstance(app.screen, PlanningScreen))
            screen = app.screen
            await _until(pilot, lambda: screen.finished, timeout=180)
            assert screen.failed is None, screen.failed
            states = [s.state.value for s in screen.steps]
            assert states == ["done", "done", "done", "done"]
            assert "U_0" in screen.steps[1].detail
            bar = screen.query_one("#plan-progress")
            assert bar.display and bar.total > 1 and bar.progress == bar.total
            await pilot.press("enter")
            await pilot.pause()
            assert "PLANNED 1/" in _card_text(app)
            assert app.query_one("#card", CardPanel).view.why is not None  # J_acq, Q, visits

    asyncio.run(run())
    assert Sortie.load(d).phase is Phase.FLY


def test_an_abrupt_exit_while_recording_still_saves(tmp_path, settings):
    """The terminal goes away mid-recording (no dialog): the recording is closed and kept."""
    d = _new_sortie(tmp_path, settings)

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            await pilot.press("r")
            _send_card_frames(app, settings, 12)
            await _until(pilot, lambda: app.tap.frames == 12)
            app.exit(0)
            await pilot.pause()

    asyncio.run(run())
    sortie = Sortie.load(d)
    slot = sortie.slot_for(1)
    assert sortie.phase is Phase.UPDATE
    assert len(slot.telemetry_path.read_text().splitlines()) == 1 + 12
    from ftplan.fileio import read_mapping

    assert read_mapping(slot.recording_path)["reason"] == "interrupted"


def test_live_trace_is_aligned_on_the_pull_up(settings):
    """A pilot who starts 2.0 s after the director pressed r: the live trace is shifted back
    by that lag, so a perfectly flown card lands on the commanded curve."""
    from ftplan.tui.profile import pull_up_offset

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


def test_link_strip_goes_receiving_then_stale_when_the_sender_stops(tmp_path, settings):
    d = _new_sortie(tmp_path, settings)

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            assert app.link_view().state == "waiting"
            _send_card_frames(app, settings, 5)
            await _until(pilot, lambda: app.link_view().state == "receiving", timeout=5)
            await pilot.pause(0.2)
            strip = plain(link_renderable(app.query_one("#link").view))
            assert "RECEIVING" in strip and "M 0.500" in strip  # the last frame's values
            await _until(pilot, lambda: app.link_view().state == "stale", timeout=5)
            await pilot.pause(0.2)
            assert "STALE" in plain(link_renderable(app.query_one("#link").view))
            assert not app.tap.active and app.tap.frames == 0  # nothing recorded unasked

    asyncio.run(run())


def test_discard_asks_then_moves_the_recording_aside(tmp_path, settings):
    d = _new_sortie(tmp_path, settings)

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            await pilot.press("r")
            _send_card_frames(app, settings, 10)
            await _until(pilot, lambda: app.tap.frames == 10)
            await pilot.press("s")
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
            await pilot.press("d")
            await _until(pilot, lambda: isinstance(app.screen, ConfirmScreen))
            await pilot.press("n")  # second thoughts: back to the debrief, nothing moved
            await _until(pilot, lambda: isinstance(app.screen, DebriefScreen))
            assert Sortie.load(d).phase is Phase.UPDATE
            await pilot.press("d")
            await _until(pilot, lambda: isinstance(app.screen, ConfirmScreen))
            await pilot.press("y")
            await _until(pilot, lambda: app.screen is app.screen_stack[0])
            assert "BASELINE 1/3" in _card_text(app) and app.rec_state is RecState.IDLE

    asyncio.run(run())
    assert Sortie.load(d).phase is Phase.FLY
    kept = list((d / "maneuvers" / "01_baseline" / "discarded").glob("telemetry-*.csv"))
    assert len(kept) == 1 and len(kept[0].read_text().splitlines()) == 1 + 10


def test_cockpit_warns_when_listening_to_anyone(tmp_path, settings) -> None:
    """Issue 10: listening on all interfaces with no allow-list is said in the cockpit."""
    from ftplan.sortie import Sortie as _Sortie

    d = tmp_path / "s"
    _Sortie.create(d, "fixed", settings, source="xplane")

    async def run() -> list[str]:
        app = CockpitApp(d, host="0.0.0.0", port=0)
        async with app.run_test(size=(100, 30)) as pilot:
            await pilot.pause()
            return [str(n.message) for n in app._notifications]

    notes = asyncio.run(run())
    assert any("--allow-from" in n for n in notes), notes


def test_cockpit_refuses_telemetry_that_does_not_fit_the_xplane_map(tmp_path, settings):
    """Issue 14: X-Plane 12 DATA arriving while the 11 map is chosen stops the recording and
    moves it aside; the link strip says why in one line; `r` will not record again. Issue 25:
    one such datagram is only counted; it takes them sustained (5 over a second)."""
    import struct

    from ftplan.telemetry.listener import Listener
    from ftplan.telemetry.xpversion import MapSelector

    d = _new_sortie(tmp_path, settings)
    lis = Listener("127.0.0.1", 0, selector=MapSelector("11"), queue_size=1000).start()
    xp12 = b"DATA*" + struct.pack("<i8f", 151, 16.9, 15.0, 0.0, 0.63, 620.0, 400.0, -999, -999)

    async def run() -> None:
        app = CockpitApp(d, host="127.0.0.1", port=0, listener=lis)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            await pilot.press("r")
            _send_card_frames(app, settings, 10)
            await _until(pilot, lambda: app.tap.frames == 10)
            s = _Sender(lis.port)
            s.send(xp12)
            await _until(pilot, lambda: lis.link().drops.get("unknown_row") == 1)
            assert app.tap.active and lis.refused is None  # one odd datagram
            for _ in range(40):
                if not app.tap.active:
                    break
                s.send(xp12)
                await pilot.pause(0.05)
            s.close()
            await _until(pilot, lambda: not app.tap.active)
            view = app.link_view()
            assert view.state == "error" and "row 151" in view.note and "\n" not in view.note
            await pilot.press("r")
            await pilot.pause(0.2)
            assert not app.tap.active and app.rec_state is not RecState.RECORDING

    try:
        asyncio.run(run())
    finally:
        lis.stop()
    assert Sortie.load(d).phase is Phase.FLY  # nothing recorded for the card
    kept = list((d / "maneuvers" / "01_baseline" / "discarded").glob("telemetry-*.csv"))
    assert len(kept) == 1
