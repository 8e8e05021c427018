"""`--source sim`: the JSBSim stand-in flies the card in a background thread, sending X-Plane
DATA packets over loopback UDP to the cockpit's own listener (the same path X-Plane data takes).

Between cards it transitions as fast as possible (not recorded), then holds steady level flight
paced at `speed` x real time so the link stays live; when the director starts recording it
flies the porpoise at that pace and reports the end of the card.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from typing import Any

from ftplan.maneuvers.card import Maneuver

# How much simulated time each idle hold covers before the thread looks for a command again.
_HOLD_STEP_S = 0.4


class StandInSource:
    """Owns one StandIn in one thread; the UI talks to it with prepare() / fly() / stop().

    on_event(kind, payload) is called on this thread: kind "ready" (a TransitionResult),
    "flown" ((FlightResult, datagrams sent so far)), "infeasible" (why the aircraft cannot fly
    the card) or "error" (a one-line message). Use
    call_from_thread in it. After a card it sends nothing until resume(): the hold that follows
    a porpoise climbs back to the start altitude, which is not part of the card's recording.
    """

    def __init__(
        self,
        make_standin: Callable[[], Any],
        host: str,
        port: int,
        speed: float,
        on_event: Callable[[str, Any], None],
    ) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        self._make = make_standin
        self._target = (host, port)
        self.speed = speed
        self._on_event = on_event
        self._commands: queue.Queue[tuple[str, Maneuver | None]] = queue.Queue()
        self._stop = threading.Event()
        self._hold = threading.Event()
        self._hold.set()
        self._thread: threading.Thread | None = None
        self.flying = False

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="ftplan-standin", daemon=True)
        self._thread.start()

    def prepare(self, m: Maneuver) -> None:
        """Transition to the card's start condition (Mach, reference altitude)."""
        self._commands.put(("prepare", m))

    def fly(self, m: Maneuver) -> None:
        """Fly the porpoise now (the director has started recording)."""
        self._commands.put(("fly", m))

    def resume(self) -> None:
        """Keep the link live again (steady level hold) once the recording is closed."""
        self._hold.set()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=timeout)

    def _on_leg(self, kind: str, payload: object) -> None:
        if kind == "infeasible":  # the legs themselves are reported by "ready" and "flown"
            self._on_event(kind, payload)

    def _run(self) -> None:
        from ftplan.sim import XPlaneSender
        from ftplan.sim.driver import StandInDriver

        try:
            standin = self._make()
        except Exception as e:  # e.g. a JSBSim trim failure: report, do not crash the UI
            self._on_event("error", f"stand-in failed to start: {e}")
            return
        try:
            with XPlaneSender(*self._target) as sender:
                driver = StandInDriver(standin, sender.send, on_leg=self._on_leg)
                while not self._stop.is_set():
                    try:
                        kind, m = self._commands.get_nowait()
                    except queue.Empty:
                        if self._hold.wait(0.05):
                            standin.realtime = self.speed
                            driver.hold(_HOLD_STEP_S)
                        continue
                    assert m is not None
                    if kind == "prepare":
                        standin.realtime = None  # the transition is not recorded: no waiting
                        self._on_event("ready", driver.transition(m))
                    elif kind == "fly":
                        standin.realtime = self.speed
                        self.flying = True
                        self._hold.clear()
                        try:
                            result = driver.fly(m)
                        finally:
                            self.flying = False
                        self._on_event("flown", (result, sender.sent))
        except Exception as e:  # keep the cockpit alive and say what broke
            self._on_event("error", f"stand-in stopped: {type(e).__name__}: {e}")
