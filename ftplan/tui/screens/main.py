"""The cockpit's main screen: link strip, maneuver card, load-factor profile, recording line.

Its state is reactive (the card, the recording's state, elapsed time, frames, the stand-in's
note), and each change redraws its panel. One 10 Hz timer samples the listener thread's side
and posts a LinkSampled message; the stand-in posts its own messages here. r starts recording
(fed by the RecordingTap on the listener thread), s stops it and opens the debrief.
"""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING, cast

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.css.query import NoMatches
from textual.reactive import reactive
from textual.screen import Screen
from textual.widgets import Footer, Static

from ftplan.core.errors import FtplanError
from ftplan.presentation import card_why
from ftplan.sortie.folder import Card
from ftplan.tui.cockpit import Cockpit
from ftplan.tui.messages import (
    LinkSampled,
    StandInFailed,
    StandInFlown,
    StandInInfeasible,
    StandInReady,
)
from ftplan.tui.recording import CardRecording
from ftplan.tui.widgets.card import CardPanel, CardView
from ftplan.tui.widgets.link_strip import LinkStrip
from ftplan.tui.widgets.profile import ProfilePlot
from ftplan.tui.widgets.recording_line import (
    RecordingPanel,
    RecordingView,
    RecState,
    recording_keys,
)

if TYPE_CHECKING:
    from ftplan.cycle.recording import RecordingSummary

TICK_S = 0.1  # the one timer: how often the listener thread's side is sampled


class MainScreen(Screen[None]):
    """The screen the cockpit opens on and returns to after each debrief and plan."""

    BINDINGS = [
        Binding("r", "record", "record"),
        Binding("s", "stop", "stop"),
    ]

    card: reactive[Card | None] = reactive(None, always_update=True, bindings=True, init=False)
    rec_state: reactive[RecState] = reactive(RecState.IDLE, bindings=True, init=False)
    rec_elapsed: reactive[float] = reactive(0.0, init=False)  # seconds on the cockpit's clock
    rec_frames: reactive[int] = reactive(0, init=False)
    rec_detail: reactive[str] = reactive("", init=False)  # where it was saved, or what failed
    sim_note: reactive[str] = reactive("", init=False)  # the stand-in's state, in words
    sim_ready: reactive[bool] = reactive(False, bindings=True, init=False)  # on condition

    def __init__(self) -> None:
        super().__init__()
        self._sim_expect: tuple[int, float] | None = None  # (datagrams sent, deadline)

    @property
    def cockpit(self) -> Cockpit:
        return cast("Cockpit", self.app)

    def compose(self) -> ComposeResult:
        yield Static("", id="title", classes="screen-title")
        yield Static("", id="program")  # shown only for a program's sortie (program/standing.py)
        yield LinkStrip(id="link")
        with Horizontal(id="body"):
            yield CardPanel(id="card")
            yield ProfilePlot(live_align=True, id="profile")
        yield RecordingPanel(id="rec")
        yield Footer()

    def on_mount(self) -> None:
        self.cockpit.open_sortie()
        self._draw_recording()
        self.sample_link()
        self.set_interval(TICK_S, self.sample_link)

    # ------------------------------------------------------------------ the card

    def show_card(self, card: Card | None, status: str = "") -> None:
        sortie = self.cockpit.sortie
        assert sortie is not None
        self.query_one("#card", CardPanel).view = CardView(
            sortie.name,
            sortie.policy,
            card,
            sortie.settings.flight.reference_altitude_ft,
            status,
            card_why(sortie, card) if card is not None else None,
        )
        self.card = card
        self.rec_state = RecState.IDLE

    def watch_card(self, card: Card | None) -> None:
        self._draw_recording()  # the card's length and the keys that apply to it
        sortie = self.cockpit.sortie
        if card is None or sortie is None:
            return
        s = sortie.settings
        lim = s.aircraft.load_limits_g
        self.query_one("#profile", ProfilePlot).set_card(card.maneuver, s.flight, lim.max, lim.min)
        if (sim := self.cockpit.link.sim) is not None:
            sim.prepare(card.maneuver)
            self.sim_ready = False
            self.sim_note = "sim: transitioning"

    # ------------------------------------------------------------------ what is shown

    def sample_link(self) -> None:
        """The one timer: look at the listener thread's side and post what is there."""
        self.post_message(self.cockpit.link.sample())

    def on_link_sampled(self, msg: LinkSampled) -> None:
        with contextlib.suppress(NoMatches):  # shutting down: the panels are already gone
            self._take_sample(msg)

    def _take_sample(self, msg: LinkSampled) -> None:
        app, link, tap = self.cockpit, self.cockpit.link, self.cockpit.tap
        if notes := link.map_notes():
            app.notify("\n".join(notes), severity="warning" if len(notes) > 1 else "information")
        if tap.active and link.refused:
            self._refuse_recording(link.refused)
        self._stop_after_card(msg)
        self.query_one("#link", LinkStrip).view = link.view(msg.link, app.live, self.sim_note)
        if msg.points:
            t, nz = zip(*msg.points, strict=True)
            self.query_one("#profile", ProfilePlot).add_flown(t, nz)
        if tap.active and app.recording is not None:
            self.rec_elapsed = app.clock() - app.recording.started
            app.recording.rec.poll_link()  # link state changes -> recording.yaml
        if tap.error and self.rec_state is RecState.RECORDING:
            app.notify(tap.error, severity="error", timeout=10)
            tap.error = None
        self.rec_frames = tap.frames if self.rec_state is not RecState.IDLE else 0

    def _draw_recording(self) -> None:
        with contextlib.suppress(NoMatches):
            standin = self.cockpit.link.sim is not None
            self.query_one("#rec", RecordingPanel).view = RecordingView(
                self.rec_state,
                self.rec_elapsed,
                self.rec_frames if self.rec_state is not RecState.IDLE else 0,
                self.card.expected_duration_s if self.card is not None else None,
                self.rec_detail,
                recording_keys(self.rec_state, self.card is not None, standin),
            )

    watch_rec_state = watch_rec_elapsed = watch_rec_frames = watch_rec_detail = _draw_recording

    def watch_sim_note(self, note: str) -> None:
        link = self.cockpit.link
        with contextlib.suppress(NoMatches):
            view = link.view(link.state(), self.cockpit.live, note)
            self.query_one("#link", LinkStrip).view = view

    # ------------------------------------------------------------------ the stand-in

    def on_stand_in_ready(self, msg: StandInReady) -> None:
        self.sim_ready = True
        self.sim_note = "sim: on condition" if msg.converged else f"sim: {msg.reason}"

    def on_stand_in_flown(self, msg: StandInFlown) -> None:
        extra = f" ({'; '.join(msg.problems)})" if msg.problems else ""
        self.sim_note = "sim: card flown" + extra
        if self.cockpit.tap.active:
            # Stop once every datagram sent has arrived (or after a second: UDP may drop).
            self._sim_expect = (msg.sent, self.cockpit.clock() + 1.0)
        elif (sim := self.cockpit.link.sim) is not None:
            sim.resume()

    def on_stand_in_infeasible(self, msg: StandInInfeasible) -> None:
        self.notify(f"the stand-in cannot fly this card as written: {msg.why}", timeout=10)

    def on_stand_in_failed(self, msg: StandInFailed) -> None:
        self.sim_note = msg.message
        self.notify(msg.message, severity="error", timeout=10)

    def _stop_after_card(self, msg: LinkSampled) -> None:
        """With the stand-in: stop at the card's end once its last datagrams are in."""
        if self._sim_expect is None:
            return
        sent, deadline = self._sim_expect
        arrived = msg.link is not None and msg.link.frames + msg.link.dropped >= sent
        if not (arrived or self.cockpit.clock() > deadline):
            return
        self._sim_expect = None
        if self.cockpit.tap.active:
            self.stop_recording(show_debrief=True, reason="complete")
        if (sim := self.cockpit.link.sim) is not None:
            sim.resume()

    # ------------------------------------------------------------------ record and stop

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        if action in ("record", "stop") and self.app.screen is not self:
            return False  # under help or a dialog: not offered in the footer either
        if action == "record":
            return self.card is not None and not self.cockpit.tap.active
        if action == "stop":
            return self.cockpit.tap.active
        return True

    def action_record(self) -> None:
        app, link = self.cockpit, self.cockpit.link
        if self.card is None or app.tap.active or app.sortie is None:
            return
        if link.sim is not None and (link.sim.flying or not self.sim_ready):
            self.notify("the stand-in is not on condition yet", severity="warning")
            return
        if link.refused:  # issue 14: the telemetry does not fit the X-Plane map
            self.notify(link.refused, severity="error", timeout=10)
            return
        from ftplan import cycle

        try:
            # the tap feeds the recording from before its file exists: no frame falls between
            rec = cycle.begin_recording(
                app.sortie,
                source=app.source,
                link=None if link.listener is None else link.listener.link,
                subscribe=app.tap.subscribe,
            )
        except FtplanError as e:
            self.notify(str(e), severity="error", timeout=8)
            return
        state = link.state()
        drops = dict(state.drops) if state is not None else {}
        app.recording = CardRecording(rec, self.card.index, app.clock(), drops)
        self.query_one("#profile", ProfilePlot).clear_flown()
        self.rec_elapsed = 0.0
        self.rec_state = RecState.RECORDING
        if link.sim is not None:
            link.sim.fly(self.card.maneuver)
            self.sim_ready = False
            self.sim_note = "sim: flying the card"
        self.sample_link()

    def action_stop(self) -> None:
        self.stop_recording(show_debrief=True)

    def stop_recording(
        self, show_debrief: bool, reason: str = "stopped"
    ) -> RecordingSummary | None:
        """Detach, close (flush + fsync) and summarise; None when nothing was recording."""
        app = self.cockpit
        cur = app.recording
        if not app.tap.stop() or cur is None:
            return None
        self.on_link_sampled(app.link.sample())  # draw the last points
        self.rec_elapsed = app.clock() - cur.started
        try:
            summary = cur.rec.close(reason)
        except FtplanError as e:
            self.rec_detail = str(e)
            self.rec_state = RecState.FAILED
            self.notify(str(e), severity="error", timeout=10)
            return None
        assert app.sortie is not None
        # The link's view of the recording, kept with the sortie: a reopened debrief shows it.
        app.debrief_drops = cur.drops_since_start(app.link.state())
        app.sortie.log("recording_link", index=cur.index, drops=app.debrief_drops)
        self.rec_detail = f"saved {app.saved_path()}"
        self.rec_state = RecState.STOPPED
        if show_debrief:
            app.open_debrief()
        return summary

    def _refuse_recording(self, why: str) -> None:
        """The telemetry stopped fitting the X-Plane map mid-recording: keep none of it."""
        from ftplan import cycle

        self.stop_recording(show_debrief=False, reason="refused")
        app = self.cockpit
        assert app.sortie is not None and self.card is not None
        with contextlib.suppress(FtplanError):
            cycle.discard_recording(app.sortie, app.sortie.slot_for(self.card.index))
        self.notify(f"{why}; the recording was moved aside", severity="error", timeout=15)
        app.load_card()
