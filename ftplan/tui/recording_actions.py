"""The cockpit's recording cycle: record, stop, the debrief, accept or discard.

Mixed into CockpitApp (tui/app.py), whose state it reads and sets. A recording is begun with
ftplan.cycle and fed by the RecordingTap on the listener thread; stop closes it (flush +
fsync) and opens the debrief; discard moves the file aside, never deletes it.
"""

from __future__ import annotations

from typing import Any

from ftplan.errors import FtplanError
from ftplan.tui.screens.debrief import DebriefScreen
from ftplan.tui.screens.help import ConfirmScreen
from ftplan.tui.preview import logged_drops, preview_debrief
from ftplan.tui.widgets.profile import ProfilePlot
from ftplan.tui.recording import RecState


class RecordingActions:
    """Record / stop / accept / discard of the cockpit (a CockpitApp mixin)."""

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        main = self.screen is self.screen_stack[0] if self.screen_stack else True
        if action == "record":
            return main and self.card is not None and not self.tap.active
        if action == "stop":
            return main and self.tap.active
        return True

    def action_record(self) -> None:
        if self.card is None or self.tap.active or self.sortie is None:
            return
        if self.sim is not None and (self.sim.flying or not self.sim_ready):
            self.notify("the stand-in is not on condition yet", severity="warning")
            return
        if self.listener is not None and self.listener.refused:  # issue 14: wrong X-Plane map
            self.notify(self.listener.refused, severity="error", timeout=10)
            return
        from ftplan import cycle

        try:
            link = None if self.listener is None else self.listener.link
            # the tap feeds the recording from before its file exists: no frame falls between
            rec = cycle.begin_recording(
                self.sortie, source=self.source, link=link, subscribe=self.tap.subscribe
            )
        except FtplanError as e:
            self.notify(str(e), severity="error", timeout=8)
            return
        link = self._link_state()
        self._drops_at_start = dict(link.drops) if link is not None else {}
        self._reopened = False
        self.query_one("#profile", ProfilePlot).clear_flown()
        self._rec = rec
        self.rec_state = RecState.RECORDING
        self.rec_started = self.clock()
        self.rec_elapsed = 0.0
        if self.sim is not None:
            self.sim.fly(self.card.maneuver)
            self.sim_ready = False
            self.sim_note = "sim: flying the card"
        self.refresh_bindings()
        self._tick()

    def action_stop(self) -> None:
        self.stop_recording(show_debrief=True)

    def stop_recording(self, show_debrief: bool, reason: str = "stopped") -> Any:
        """Detach, close (flush + fsync) and summarise; returns the RecordingSummary."""
        rec = self._rec
        if not self.tap.stop() or rec is None:
            return None
        self._tick()  # draw the last points
        self.rec_elapsed = self.clock() - (self.rec_started or self.clock())
        try:
            summary = rec.close(reason)
        except FtplanError as e:
            self.rec_state = RecState.FAILED
            self.rec_detail = str(e)
            self.notify(str(e), severity="error", timeout=10)
            self.refresh_bindings()
            return None
        self.last_summary = summary
        assert self.sortie is not None and self.card is not None
        # The link's view of the recording, kept with the sortie: a reopened debrief shows it.
        self.sortie.log("recording_link", index=self.card.index, drops=self._drops_since_start())
        self.rec_state = RecState.STOPPED
        self.rec_detail = f"saved {self._saved_path()}"
        self.refresh_bindings()
        self._tick()
        if show_debrief:
            self.push_screen(self._debrief_screen(), self._debrief_done)
        return summary

    def _saved_path(self) -> str:
        assert self.sortie is not None and self.card is not None
        slot = self.sortie.slot_for(self.card.index)
        return str(slot.telemetry_path.relative_to(self.sortie.path))

    # ------------------------------------------------------------------ debrief

    def _debrief_screen(self) -> DebriefScreen:
        assert self.sortie is not None and self.card is not None
        s = self.sortie.settings
        lim = s.aircraft.load_limits_g
        if self._reopened:
            drops = logged_drops(self.sortie, self.card.index)
        else:
            drops = self._drops_since_start()
        view = preview_debrief(self.sortie, self.card, drops)
        return DebriefScreen(view, s.flight, lim.max, lim.min)

    def _drops_since_start(self) -> dict[str, int]:
        link = self._link_state()
        if link is None:
            return {}
        since = {k: v - self._drops_at_start.get(k, 0) for k, v in link.drops.items()}
        return {k: v for k, v in since.items() if v}

    def _debrief_done(self, choice: str | None) -> None:
        if choice == "accept":
            self.run_planning()
        elif choice == "discard":
            self.push_screen(
                ConfirmScreen(
                    "Discard this recording and fly the card again?\n"
                    "(the file is moved aside into discarded/, not deleted)"
                ),
                self._discard_confirmed,
            )

    def _discard_confirmed(self, yes: bool | None) -> None:
        if not yes:
            self.push_screen(self._debrief_screen(), self._debrief_done)
            return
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
        slot = self.sortie.slots()[-1]
        try:
            moved = cycle.discard_recording(self.sortie, slot)
        except FtplanError as e:
            self.notify(str(e), severity="error", timeout=10)
            return
        self.notify(f"--force: the last recording was moved to {moved.parent.name}/", timeout=8)
