"""The cockpit: a Textual app the test director keeps open beside the simulator for a sortie.

Main screen: link strip, maneuver card, load-factor profile, recording line, footer of keys.
Stop → debrief screen (accept / discard); accept → update-and-plan screen → next card.
Nothing here waits on the network or the planner: frames arrive on the listener thread and are
written to the recording there (RecordingTap); the UI polls at 10 Hz; the planner and the
stand-in run in threads and hand results back with call_from_thread.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.css.query import NoMatches
from textual.widgets import Footer, Static

from ftplan.errors import FtplanError
from ftplan.lock import sortie_lock
from ftplan.presentation import card_why
from ftplan.sortie import SOURCES, Card, Phase, Sortie
from ftplan.tui.card import CardPanel, CardView
from ftplan.tui.help import ConfirmScreen, HelpScreen
from ftplan.tui.link import LinkHandling
from ftplan.tui.planning import PlanningScreen
from ftplan.tui.profile import ProfilePlot
from ftplan.tui.recording import RecordingPanel, RecordingTap, RecordingView, RecState
from ftplan.tui.recording_actions import RecordingActions
from ftplan.tui.telemetry import LinkStrip

_TICK_S = 0.1


class CockpitApp(RecordingActions, LinkHandling, App[int]):
    """The cockpit over one sortie folder.

    The recording cycle (record/stop/debrief/accept/discard) is in tui/recording_actions.py,
    the listener, stand-in and refusal handling in tui/link.py.

    listener: a started ftplan.telemetry.Listener to use (run_cockpit binds it first so a busy
    port is a one-line error before the screen opens); None → the app starts its own on mount.
    live=False opens the folder without any listener or stand-in (snapshot tests, read-only
    inspection). clock: the monotonic clock behind the elapsed-time display.
    """

    CSS_PATH = "cockpit.tcss"
    TITLE = "ftplan cockpit"
    ENABLE_COMMAND_PALETTE = False  # every action has its own key; nothing to search for
    BINDINGS = [
        Binding("r", "record", "record"),
        Binding("s", "stop", "stop"),
        Binding("question_mark", "help", "help"),
        Binding("q", "quit_cockpit", "quit"),
        Binding("ctrl+q", "quit_cockpit", "quit", show=False, priority=True),
        Binding("ctrl+c", "quit_cockpit", "quit", show=False, priority=True),
    ]

    def __init__(
        self,
        sortie_dir: str | Path,
        source: str = "xplane",
        host: str = "0.0.0.0",
        port: int = 49003,
        allow_from: Iterable[str] | None = None,
        speed: float = 1.0,
        *,
        listener: Any = None,
        live: bool = True,
        clock: Callable[[], float] = time.monotonic,
        standin_factory: Callable[[Sortie], Any] | None = None,
        force: bool = False,
    ) -> None:
        super().__init__()
        if source not in SOURCES:
            raise FtplanError(f"unknown source {source!r}: choose xplane or sim")
        self.sortie_dir = Path(sortie_dir)
        self.source = source
        self.host = host
        self.port = port
        self.allow_from = None if allow_from is None else tuple(allow_from)
        self.speed = float(speed)
        self.listener = listener
        self.live = live
        self.clock = clock
        self.standin_factory = standin_factory
        self.force = force
        self.sortie: Sortie | None = None
        self.card: Card | None = None
        self.tap = RecordingTap()
        self.rec_state = RecState.IDLE
        self.rec_started: float | None = None
        self.rec_elapsed = 0.0
        self.rec_detail = ""
        self.last_summary: Any = None
        self.sim: Any = None  # StandInSource with --source sim
        self.sim_note = ""
        self.sim_ready = False  # the stand-in is on the card's start condition
        self._sim_expect: tuple[int, float] | None = None  # (datagrams sent, deadline)
        self.link_error = ""
        self._map_noted = False  # issue 14: the X-Plane map's unconfirmed entries were shown
        self._drops_at_start: dict[str, int] = {}
        self._rec: Any = None  # the ManeuverRecording in progress: its link tally is polled
        self._reopened = False
        self._own_listener = False
        self._unsubscribe: Callable[[], None] | None = None

    # ------------------------------------------------------------------ layout

    def compose(self) -> ComposeResult:
        yield Static("", id="title", classes="screen-title")
        yield LinkStrip(id="link")
        with Horizontal(id="body"):
            yield CardPanel(id="card")
            yield ProfilePlot(live_align=True, id="profile")
        yield RecordingPanel(id="rec")
        yield Footer()

    def on_mount(self) -> None:
        try:
            self.sortie = Sortie.load(self.sortie_dir)
        except FtplanError as e:
            self.exit(e.exit_code, message=str(e))
            return
        self.query_one("#rec", RecordingPanel).key_hint = self._rec_hint
        self.query_one("#title", Static).update(
            f"ftplan cockpit · sortie {self.sortie.name} · policy {self.sortie.policy} · "
            f"source {self.source}"
        )
        if self.force and self.sortie.phase is Phase.UPDATE:
            self._discard_pending()
        if self.live:
            self._start_link()
            self._warn_if_open_to_all()
            self._quit_on_stop_signals()
        self.load_card()
        self._tick()
        self.set_interval(_TICK_S, self._tick)

    # ------------------------------------------------------------------ card

    def load_card(self) -> None:
        """Show the sortie's next card; finish a half-done update/plan cycle first."""
        assert self.sortie is not None
        from ftplan import cycle

        phase = self.sortie.phase
        if phase in (Phase.FIT_BASELINE, Phase.PLAN):
            self.show_card(None, f"{phase.value} is due")
            if self.live:
                self.run_planning()
            return
        if phase is Phase.DONE:
            self.show_card(None, "sortie complete: run `ftplan report`")
            return
        try:
            card = cycle.next_card(self.sortie)  # at phase update: the card awaiting it
        except FtplanError as e:
            self.show_card(None, str(e))
            return
        self.show_card(card)
        if phase is Phase.UPDATE:
            # A recording nobody accepted or discarded yet (the last session ended on the
            # debrief): show it again and let the director decide.
            self.rec_state = RecState.STOPPED
            self.rec_detail = f"saved {self._saved_path()}, not yet accepted"
            self._reopened = True  # its drops were counted by an earlier session's listener
            self.push_screen(self._debrief_screen(), self._debrief_done)

    def show_card(self, card: Card | None, status: str = "") -> None:
        assert self.sortie is not None
        self.card = card
        s = self.sortie.settings
        self.query_one("#card", CardPanel).show(
            CardView(
                self.sortie.name,
                self.sortie.policy,
                card,
                s.flight.reference_altitude_ft,
                status,
                card_why(self.sortie, card) if card is not None else None,
            )
        )
        plot = self.query_one("#profile", ProfilePlot)
        if card is not None:
            lim = s.aircraft.load_limits_g
            plot.set_card(card.maneuver, s.flight, lim.max, lim.min)
            if self.sim is not None:
                self.sim.prepare(card.maneuver)
                self.sim_ready = False
                self.sim_note = "sim: transitioning"
        self.rec_state = RecState.IDLE
        self.refresh_bindings()

    # ------------------------------------------------------------------ update and plan

    def run_planning(self) -> None:
        assert self.sortie is not None
        self.push_screen(PlanningScreen(self.sortie, clock=self.clock), self._planning_done)

    def _planning_done(self, card: Card | None) -> None:
        self.load_card()

    # ------------------------------------------------------------------ periodic refresh

    def _tick(self) -> None:
        with contextlib.suppress(NoMatches):  # shutting down: the panels are already gone
            self._refresh_panels()

    def _refresh_panels(self) -> None:
        self._note_map()
        if self.tap.active and self.listener is not None and self.listener.refused:
            self._refuse_recording(self.listener.refused)
        self._stop_after_card()
        if self.listener is not None:
            self.listener.drain()  # frames reach us through the tap; keep the queue empty
        self.query_one("#link", LinkStrip).show(self.link_view())
        points = self.tap.drain()
        if points:
            t, nz = zip(*points, strict=True)
            self.query_one("#profile", ProfilePlot).add_flown(t, nz)
        if self.tap.active:
            self.rec_elapsed = self.clock() - (self.rec_started or self.clock())
            if self._rec is not None:
                self._rec.poll_link()  # link state changes -> recording.yaml
        if self.tap.error and self.rec_state is RecState.RECORDING:
            self.notify(self.tap.error, severity="error", timeout=10)
            self.tap.error = None
        self.query_one("#rec", RecordingPanel).show(
            RecordingView(
                self.rec_state,
                self.rec_elapsed,
                self.tap.frames if self.rec_state is not RecState.IDLE else 0,
                self.card.expected_duration_s if self.card is not None else None,
                self.rec_detail,
            )
        )

    def _rec_hint(self, state: RecState) -> str:
        if state is RecState.RECORDING:
            return "[s] stop and save" + (" (stops itself at the card's end)" if self.sim else "")
        if state is RecState.IDLE and self.card is not None:
            return "[r] start recording"
        return ""

    # ------------------------------------------------------------------ help and quit

    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen())

    def action_quit_cockpit(self) -> None:
        if isinstance(self.screen, ConfirmScreen):
            return
        if self.tap.active:
            self.push_screen(
                ConfirmScreen("RECORDING in progress.\nStop, save the recording and quit?"),
                self._quit_confirmed,
            )
            return
        if isinstance(self.screen, PlanningScreen) and not self.screen.finished:
            self.push_screen(
                ConfirmScreen(
                    "The planner is running. Quit anyway?\n"
                    "(nothing is lost: the cockpit or `ftplan plan` picks it up next time)"
                ),
                self._quit_confirmed,
            )
            return
        self.exit(0)

    def _quit_on_stop_signals(self) -> None:
        """SIGTERM and SIGHUP (a closed terminal or tmux pane, systemd) save the recording and
        quit, as a confirmed quit does; their default is to die with the recording unclosed."""
        loop = asyncio.get_running_loop()
        for name in ("SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
                if sig is not None:  # not on Windows; only in the main thread
                    loop.add_signal_handler(sig, self._quit_confirmed, True)

    def _quit_confirmed(self, yes: bool | None) -> None:
        if yes:
            self.stop_recording(show_debrief=False, reason="interrupted")
            self.exit(0)

    def shutdown(self) -> None:
        """Save any open recording and release the link and the stand-in (idempotent)."""
        if self.tap.stop() and self._rec is not None:
            with contextlib.suppress(FtplanError):
                self._rec.close("interrupted")
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        if self.sim is not None:
            self.sim.stop()
            self.sim = None
        if self._own_listener and self.listener is not None:
            self.listener.stop()
            self.listener = None

    def on_unmount(self) -> None:
        self.shutdown()


def run_cockpit(
    sortie_dir: str | Path,
    source: str = "xplane",
    host: str = "0.0.0.0",
    port: int = 49003,
    allow_from: Iterable[str] | None = None,
    speed: float = 1.0,
    force: bool = False,
    xplane: str = "auto",
    rref: str | None = None,
) -> int:
    """Open the cockpit on a sortie folder; returns the process exit code.

    source "xplane" listens for X-Plane DATA packets on host:port; "sim" also flies each card
    on the JSBSim stand-in (sending to that listener over loopback) at `speed` x real time.
    force: a recording not yet updated is moved aside (never deleted) so its card is flown
    again; without it the cockpit offers to update it. xplane / rref: the X-Plane version's
    channel map and RREF subscription (telemetry/xpconnect.py); the stand-in speaks X-Plane 11.

    Problems found before the screen opens (no such sortie, port in use) are one line on
    stderr and a non-zero code, never a traceback.
    """
    from ftplan.sources import listener_for

    with contextlib.ExitStack() as stack:
        try:
            if source not in SOURCES:
                raise FtplanError(f"unknown source {source!r}: choose xplane or sim")
            if not speed > 0:
                raise FtplanError(f"--speed must be > 0, got {speed}")
            stack.enter_context(sortie_lock(sortie_dir, "fly (cockpit)"))
            sortie = Sortie.load(sortie_dir)
            aircraft = sortie.settings.aircraft
            link: dict[str, Any] = {}
            if source == "xplane":  # issue 14: version map, refusal, RREF
                from ftplan.telemetry.xpconnect import connect

                link["selector"], link["rref_to"] = connect(xplane, rref, aircraft.name)
            listener = listener_for(
                source, host, port, allow_from, aircraft=aircraft, queue_size=1000, **link
            ).start()
        except FtplanError as e:
            print(f"ftplan: {e}", file=sys.stderr)
            return e.exit_code
        app = CockpitApp(
            sortie_dir, source, host, port, allow_from, speed, listener=listener, force=force
        )
        try:
            code = app.run()
        finally:
            app.shutdown()
            listener.stop()
        return int(code or 0)
