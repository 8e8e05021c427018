"""The cockpit's link to the simulator: the listener, the stand-in and what they report.

Mixed into CockpitApp (tui/app.py), whose state it reads and sets: the X-Plane listener or the
JSBSim stand-in is started here, the stand-in's events are handed to the UI thread, a
recording is refused when the telemetry stops fitting the X-Plane map, and the link strip's
view is built from the listener's state.
"""

from __future__ import annotations

import contextlib
from typing import Any

from ftplan.errors import FtplanError
from ftplan.sortie import Sortie
from ftplan.tui.widgets.link_strip import LinkView


class LinkHandling:
    """Listener, stand-in and refusal handling of the cockpit (a CockpitApp mixin)."""

    def _warn_if_open_to_all(self) -> None:
        from ftplan.telemetry.listener import open_to_all_warning

        warning = open_to_all_warning(self.host, self.allow_from)
        if warning and self.source == "xplane":
            self.notify(warning, severity="warning", timeout=15)

    def _start_link(self) -> None:
        from ftplan.sources import listener_for

        if self.listener is None:
            self.listener = listener_for(
                self.source,
                self.host,
                self.port,
                self.allow_from,
                aircraft=self.sortie.settings.aircraft,
                queue_size=1000,
            )
            self._own_listener = True
            try:
                self.listener.start()
            except FtplanError as e:
                self.link_error = str(e)
                self.listener = None
                return
        self._unsubscribe = self.listener.subscribe(self.tap.on_frame)
        if self.source == "sim":
            self._start_standin()

    def _start_standin(self) -> None:
        from ftplan.tui.simsource import StandInSource

        assert self.sortie is not None and self.listener is not None
        factory = self.standin_factory or _standin_for
        sortie = self.sortie
        # Send where the listener listens: loopback unless it is bound to one address.
        target = "127.0.0.1" if self.host in ("", "0.0.0.0", "localhost") else self.host
        self.sim = StandInSource(
            lambda: factory(sortie), target, self.listener.port, self.speed, self._sim_event
        )
        self.sim.start()
        self.sim_note = "sim: starting"

    # ------------------------------------------------------------------ stand-in events

    def _sim_event(self, kind: str, payload: Any) -> None:
        # On the stand-in thread: hand over to the UI thread.
        with contextlib.suppress(RuntimeError):  # the app has already stopped
            self.call_from_thread(self._on_sim_event, kind, payload)

    def _on_sim_event(self, kind: str, payload: Any) -> None:
        if kind == "ready":
            self.sim_ready = True
            ok = getattr(payload, "converged", True)
            self.sim_note = "sim: on condition" if ok else f"sim: {payload.reason}"
        elif kind == "flown":
            result, sent = payload
            problems = getattr(result, "problems", ())
            self.sim_note = "sim: card flown" + (f" ({'; '.join(problems)})" if problems else "")
            if self.tap.active:
                # Stop once every datagram sent has arrived (or after a second: UDP may drop).
                self._sim_expect = (sent, self.clock() + 1.0)
            elif self.sim is not None:
                self.sim.resume()
        elif kind == "infeasible":
            self.notify(f"the stand-in cannot fly this card as written: {payload}", timeout=10)
        elif kind == "error":
            self.sim_note = str(payload)
            self.notify(str(payload), severity="error", timeout=10)

    def _stop_after_card(self) -> None:
        """With the stand-in: stop at the card's end once its last datagrams are in."""
        if self._sim_expect is None:
            return
        sent, deadline = self._sim_expect
        link = self._link_state()
        arrived = link is not None and link.frames + link.dropped >= sent
        if not (arrived or self.clock() > deadline):
            return
        self._sim_expect = None
        if self.tap.active:
            self.stop_recording(show_debrief=True, reason="complete")
        if self.sim is not None:
            self.sim.resume()

    def _link_state(self) -> Any:
        return self.listener.link() if self.listener is not None else None

    def _refuse_recording(self, why: str) -> None:
        """The telemetry stopped fitting the X-Plane map mid-recording: keep none of it."""
        from ftplan import cycle

        self.stop_recording(show_debrief=False, reason="refused")
        assert self.sortie is not None and self.card is not None
        with contextlib.suppress(FtplanError):
            cycle.discard_recording(self.sortie, self.sortie.slot_for(self.card.index))
        self.notify(f"{why}; the recording was moved aside", severity="error", timeout=15)
        self.load_card()

    def _note_map(self) -> None:
        sel = self.listener.selector if self.listener is not None else None
        if self._map_noted or sel is None or sel.cfg is None:
            return
        from ftplan.telemetry.xpconnect import map_notes

        self._map_noted = True
        lines = map_notes(sel, self.listener.rref_to is not None)
        self.notify("\n".join(lines), severity="warning" if len(lines) > 1 else "information")

    def link_view(self) -> LinkView:
        endpoint = f"udp {self.host}:{self.port}"
        if self.link_error:
            return LinkView("error", endpoint, note=self.link_error)
        link = self._link_state()
        if link is None and not self.live:  # offline view: show what the tap was handed
            return LinkView("offline", "no listener", frame=self.tap.latest, note=self.sim_note)
        if link is None:
            return LinkView("lost", endpoint, note="no listener")
        endpoint = f"udp {self.host}:{link.port}"
        if link.refused:
            return LinkView("error", endpoint, note=link.refused)
        note = self.sim_note
        rref_to = self.listener.rref_to if self.listener is not None else None
        if link.state == "waiting" and rref_to is not None:
            note = f"no data yet: is X-Plane running at {rref_to[0]}:{rref_to[1]} (RREF)?"
        elif link.state == "waiting" and self.source == "xplane":
            note = "no data yet: check X-Plane's Data Output IP/port"
        elif link.state in ("stale", "lost") and link.socket_errors:
            note = f"{link.last_error} ({link.socket_errors} socket errors)"
        state = "lost" if link.state == "stopped" else link.state
        return LinkView(
            state, endpoint, link.packets_per_s, dict(link.drops), link.last_frame, note
        )


def _standin_for(sortie: Sortie) -> Any:
    """A stand-in resumed where the sortie's last recording ended (fuel, Mach)."""
    from ftplan.sources import make_standin

    return make_standin(sortie)
