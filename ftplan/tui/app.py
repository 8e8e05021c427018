"""The cockpit: a Textual app the test director keeps open beside the simulator for a sortie.

Main screen (tui/screens/main.py): link strip, maneuver card, load-factor profile, recording
line, footer of keys. Stop → debrief screen (accept / discard); accept → update-and-plan
screen → next card. Nothing here waits on the network or the planner: frames arrive on the
listener thread and are written to the recording there (RecordingTap); one 10 Hz timer samples
that side and posts a message; the stand-in and the planner run in threads and post their own
messages (tui/messages.py). The app holds what every screen shares (the sortie, the link, the
recording) and moves between the screens.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from textual.app import App
from textual.binding import Binding
from textual.message import Message
from textual.widgets import Static

from ftplan.core.errors import FtplanError
from ftplan.sortie.folder import SOURCES, Card, Phase, Sortie
from ftplan.sortie.lock import sortie_lock
from ftplan.tui.link import CockpitLink, StandInFactory
from ftplan.tui.preview import logged_drops, preview_debrief
from ftplan.tui.recording import CardRecording, RecordingTap
from ftplan.tui.screens.debrief import DebriefChoice, DebriefScreen
from ftplan.tui.screens.help import ConfirmScreen, HelpScreen
from ftplan.tui.screens.main import MainScreen
from ftplan.tui.screens.planning import PlanningScreen
from ftplan.tui.widgets.recording_line import RecState

if TYPE_CHECKING:
    from ftplan.telemetry.listener import Listener


class CockpitApp(App[int]):
    """The cockpit over one sortie folder.

    listener: a started Listener to use (see CockpitLink); None → the app starts its own on
    mount. live=False opens the folder without any listener or stand-in (snapshot tests,
    read-only inspection). clock: the monotonic clock behind the elapsed-time display.
    """

    CSS_PATH = "cockpit.tcss"
    TITLE = "ftplan cockpit"
    ENABLE_COMMAND_PALETTE = False  # every action has its own key; nothing to search for
    BINDINGS = [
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
        listener: Listener | None = None,
        live: bool = True,
        clock: Callable[[], float] = time.monotonic,
        standin_factory: StandInFactory | None = None,
        force: bool = False,
    ) -> None:
        super().__init__()
        if source not in SOURCES:
            raise FtplanError(f"unknown source {source!r}: choose xplane or sim")
        self.sortie_dir = Path(sortie_dir)
        self.source = source
        self.live = live
        self.clock = clock
        self.force = force
        self.sortie: Sortie | None = None
        self.tap = RecordingTap()
        self.link = CockpitLink(
            self.tap,
            source,
            host,
            port,
            allow_from,
            float(speed),
            listener=listener,
            standin_factory=standin_factory,
        )
        self.main = MainScreen()
        self.recording: CardRecording | None = None  # the card's recording, open or just closed
        self.debrief_drops: dict[str, int] | None = None  # None: read from the event log

    def get_default_screen(self) -> MainScreen:
        return self.main

    @property
    def card(self) -> Card | None:
        """The card on the main screen (None: none to fly, e.g. a plan is due)."""
        return self.main.card

    def open_sortie(self) -> None:
        """Load the folder, start the link and show the first card (the main screen's mount)."""
        try:
            self.sortie = Sortie.load(self.sortie_dir)
        except FtplanError as e:
            self.exit(e.exit_code, message=str(e))
            return
        self.main.query_one("#title", Static).update(
            f"ftplan cockpit · sortie {self.sortie.name} · policy {self.sortie.policy} · "
            f"source {self.source}"
        )
        if self.force and self.sortie.phase is Phase.UPDATE:
            self._discard_pending()
        if self.live:
            self.link.start(self.sortie, self.post_from_thread)
            if self.link.sim is not None:
                self.main.sim_note = "sim: starting"
            if warning := self.link.open_to_all_warning():
                self.notify(warning, severity="warning", timeout=15)
            self._quit_on_stop_signals()
        self.load_card()

    def post_from_thread(self, message: Message) -> None:
        """The stand-in's messages, to the main screen (dropped once the app has closed)."""
        with contextlib.suppress(RuntimeError):  # the event loop is gone
            self.main.post_message(message)

    # ------------------------------------------------------------------ card

    def show_program(self) -> None:
        """The program line under the title: where the program stands (its sorties only)."""
        assert self.sortie is not None
        from ftplan.program.standing import program_standing  # the science, as cycle below

        standing = program_standing(self.sortie)
        line = self.main.query_one("#program", Static)
        line.set_class(standing is not None, "in-program")
        line.update("" if standing is None else standing.line())

    def load_card(self) -> None:
        """Show the sortie's next card; finish a half-done update/plan cycle first."""
        assert self.sortie is not None
        from ftplan import cycle

        self.show_program()  # after every update and plan: the fuel and the spec moved
        phase = self.sortie.phase
        if phase in (Phase.FIT_BASELINE, Phase.PLAN):
            self.main.show_card(None, f"{phase.value} is due")
            if self.live:
                self.run_planning()
            return
        if phase is Phase.DONE:
            self.main.show_card(None, "sortie complete: run `ftplan report`")
            return
        try:
            card = cycle.next_card(self.sortie)  # at phase update: the card awaiting it
        except FtplanError as e:
            self.main.show_card(None, str(e))
            return
        self.main.show_card(card)
        if phase is Phase.UPDATE:
            # A recording nobody accepted or discarded yet (the last session ended on the
            # debrief): show it again and let the director decide.
            self.main.rec_detail = f"saved {self.saved_path()}, not yet accepted"
            self.main.rec_state = RecState.STOPPED
            self.debrief_drops = None  # counted by an earlier session's listener: logged
            self.open_debrief()

    def saved_path(self) -> str:
        """The card's telemetry file, relative to the sortie folder."""
        assert self.sortie is not None and self.card is not None
        slot = self.sortie.slot_for(self.card.index)
        return str(slot.telemetry_path.relative_to(self.sortie.path))

    # ------------------------------------------------------------------ debrief, update, plan

    def open_debrief(self) -> None:
        assert self.sortie is not None and self.card is not None
        s = self.sortie.settings
        lim = s.aircraft.load_limits_g
        drops = self.debrief_drops
        if drops is None:
            drops = logged_drops(self.sortie, self.card.index)
        view = preview_debrief(self.sortie, self.card, drops)
        self.push_screen(DebriefScreen(view, s.flight, lim.max, lim.min), self._debrief_done)

    def _debrief_done(self, choice: DebriefChoice | None) -> None:
        if choice == "accept":
            self.run_planning()
        elif choice == "discard":  # the debrief screen asked first
            self._discard()

    def _discard(self) -> None:
        assert self.sortie is not None and self.card is not None
        from ftplan import cycle

        try:
            cycle.discard_recording(self.sortie, self.sortie.slot_for(self.card.index))
        except FtplanError as e:
            self.notify(str(e), severity="error", timeout=10)
        else:
            self.notify("recording moved aside; fly the card again", timeout=5)
        self.load_card()  # either the card again, or (if nothing moved) its debrief

    def _discard_pending(self) -> None:
        """--force: the recorded-but-not-updated maneuver is moved aside to fly it again."""
        from ftplan import cycle

        assert self.sortie is not None
        try:
            moved = cycle.discard_recording(self.sortie, self.sortie.slots()[-1])
        except FtplanError as e:
            self.notify(str(e), severity="error", timeout=10)
            return
        self.notify(f"--force: the last recording was moved to {moved.parent.name}/", timeout=8)

    def run_planning(self) -> None:
        assert self.sortie is not None
        self.push_screen(PlanningScreen(self.sortie, clock=self.clock), self._planning_done)

    def _planning_done(self, card: Card | None) -> None:
        self.load_card()

    # ------------------------------------------------------------------ help and quit

    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen())

    def action_quit_cockpit(self) -> None:
        if isinstance(self.screen, ConfirmScreen):
            return
        if self.tap.active:
            question = "RECORDING in progress.\nStop, save the recording and quit?"
            self.push_screen(ConfirmScreen(question), self._quit_confirmed)
            return
        if isinstance(self.screen, PlanningScreen) and not self.screen.finished:
            question = (
                "The planner is running. Quit anyway?\n"
                "(nothing is lost: the cockpit or `ftplan plan` picks it up next time)"
            )
            self.push_screen(ConfirmScreen(question), self._quit_confirmed)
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
            self.main.stop_recording(show_debrief=False, reason="interrupted")
            self.exit(0)

    def shutdown(self) -> None:
        """Save any open recording and release the link and the stand-in (idempotent)."""
        if self.tap.stop() and self.recording is not None:
            with contextlib.suppress(FtplanError):
                self.recording.rec.close("interrupted")
        self.link.stop()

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
            selector, rref_to = None, None
            if source == "xplane":  # issue 14: version map, refusal, RREF
                from ftplan.telemetry.xpconnect import connect

                selector, rref_to = connect(xplane, rref, aircraft.name)
            listener = listener_for(
                source,
                host,
                port,
                allow_from,
                aircraft=aircraft,
                queue_size=1000,
                selector=selector,
                rref_to=rref_to,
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
