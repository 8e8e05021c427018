"""The cockpit's link to the simulator: the listener, the stand-in, and what they report.

CockpitLink owns the X-Plane listener (or the JSBSim stand-in and the listener it sends to),
subscribes the recording tap to its frames, and turns the listener's state into what the link
strip shows. It is not a widget: the app samples it on its one timer (sample() → LinkSampled)
and the stand-in posts its own messages (tui/simsource.py).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

from textual.message import Message

from ftplan.core.errors import FtplanError
from ftplan.sortie.folder import Sortie
from ftplan.tui.messages import LinkSampled
from ftplan.tui.recording import RecordingTap
from ftplan.tui.widgets.link_strip import LinkView

if TYPE_CHECKING:
    from ftplan.sim.standin import StandIn
    from ftplan.telemetry.link import LinkState
    from ftplan.telemetry.listener import Listener
    from ftplan.tui.simsource import StandInSource

StandInFactory = Callable[[Sortie], "StandIn"]


class CockpitLink:
    """The listener and (with source "sim") the stand-in behind one cockpit.

    listener: a started Listener to use (run_cockpit binds it first, so a busy port is a
    one-line error before the screen opens); None → start() opens one and stop() closes it.
    """

    def __init__(
        self,
        tap: RecordingTap,
        source: str,
        host: str,
        port: int,
        allow_from: Iterable[str] | None,
        speed: float,
        *,
        listener: Listener | None = None,
        standin_factory: StandInFactory | None = None,
    ) -> None:
        self.tap = tap
        self.source = source
        self.host = host
        self.port = port
        self.allow_from = None if allow_from is None else tuple(allow_from)
        self.speed = speed
        self.listener = listener
        self.standin_factory = standin_factory
        self.sim: StandInSource | None = None
        self.error = ""  # why the listener could not start (the strip says it)
        self._own_listener = False
        self._map_noted = False  # issue 14: the X-Plane map's unconfirmed entries were shown
        self._unsubscribe: Callable[[], None] | None = None

    @property
    def endpoint(self) -> str:
        return f"udp {self.host}:{self.port}"

    def open_to_all_warning(self) -> str | None:
        """Issue 10: listening on every interface to any sender is said in the cockpit."""
        from ftplan.telemetry.listener import open_to_all_warning

        return open_to_all_warning(self.host, self.allow_from) if self.source == "xplane" else None

    def start(self, sortie: Sortie, post: Callable[[Message], object]) -> None:
        """Open the listener (unless given one), feed the tap, start the stand-in (source sim).
        post: where the stand-in's messages go (the app's post_message)."""
        from ftplan.sources import listener_for

        if self.listener is None:
            listener = listener_for(
                self.source,
                self.host,
                self.port,
                self.allow_from,
                aircraft=sortie.settings.aircraft,
                queue_size=1000,
            )
            try:
                listener.start()
            except FtplanError as e:
                self.error = str(e)
                return
            self.listener, self._own_listener = listener, True
        self._unsubscribe = self.listener.subscribe(self.tap.on_frame)
        if self.source == "sim":
            self._start_standin(sortie, post)

    def _start_standin(self, sortie: Sortie, post: Callable[[Message], object]) -> None:
        from ftplan.tui.simsource import StandInSource

        assert self.listener is not None
        factory = self.standin_factory or _standin_for
        # Send where the listener listens: loopback unless it is bound to one address.
        target = "127.0.0.1" if self.host in ("", "0.0.0.0", "localhost") else self.host
        self.sim = StandInSource(
            lambda: factory(sortie), target, self.listener.port, self.speed, post
        )
        self.sim.start()

    def state(self) -> LinkState | None:
        return self.listener.link() if self.listener is not None else None

    @property
    def refused(self) -> str | None:
        """Why the telemetry does not fit the X-Plane map (issue 14), or None."""
        return self.listener.refused if self.listener is not None else None

    def sample(self) -> LinkSampled:
        """What the listener thread's side holds now (called by the cockpit's one timer)."""
        if self.listener is not None:
            self.listener.drain()  # frames reach the UI through the tap; keep the queue empty
        return LinkSampled(self.state(), self.tap.drain())

    def map_notes(self) -> list[str] | None:
        """The X-Plane map's notes, once, when the version is known (None: not now)."""
        sel = self.listener.selector if self.listener is not None else None
        if self._map_noted or sel is None or sel.cfg is None:
            return None
        from ftplan.telemetry.xpconnect import map_notes

        assert self.listener is not None
        self._map_noted = True
        return map_notes(sel, self.listener.rref_to is not None)

    def view(self, link: LinkState | None, live: bool, sim_note: str) -> LinkView:
        """What the link strip shows, from one LinkState."""
        if self.error:
            return LinkView("error", self.endpoint, note=self.error)
        if link is None and not live:  # offline view: show what the tap was handed
            return LinkView("offline", "no listener", frame=self.tap.latest, note=sim_note)
        if link is None:
            return LinkView("lost", self.endpoint, note="no listener")
        endpoint = f"udp {self.host}:{link.port}"
        if link.refused:
            return LinkView("error", endpoint, note=link.refused)
        note = sim_note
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

    def stop(self) -> None:
        """Release the tap, the stand-in and a listener of our own (idempotent)."""
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        if self.sim is not None:
            self.sim.stop()
            self.sim = None
        if self._own_listener and self.listener is not None:
            self.listener.stop()
            self.listener = None


def _standin_for(sortie: Sortie) -> StandIn:
    """A stand-in resumed where the sortie's last recording ended (fuel, Mach)."""
    from ftplan.sources import make_standin

    return make_standin(sortie)
