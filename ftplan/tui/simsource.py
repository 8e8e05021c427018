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
from typing import TYPE_CHECKING

from textual.message import Message

from ftplan.maneuvers.card import Maneuver
from ftplan.tui.messages import StandInFailed, StandInFlown, StandInInfeasible, StandInReady

if TYPE_CHECKING:
    from ftplan.sim.standin import StandIn

# How much simulated time each idle hold covers before the thread looks for a command again.
_HOLD_STEP_S = 0.4


class StandInSource:
    """Owns one StandIn in one thread; the UI talks to it with prepare() / fly() / stop().

    post (the app's thread-safe post_message) gets, from this thread, StandInReady after each
    transition, StandInFlown after each card, StandInInfeasible when the aircraft cannot fly
    a card and StandInFailed when the stand-in stops. After a card it sends nothing until
    resume(): the hold that follows a porpoise climbs back to the start altitude, which is not
    part of the card's recording.
    """

    def __init__(
        self,
        make_standin: Callable[[], StandIn],
        host: str,
        port: int,
        speed: float,
        post: Callable[[Message], object],
    ) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        self._make = make_standin
        self._target = (host, port)
        self.speed = speed
        self._post = post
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
        if kind == "infeasible":  # the legs themselves are reported by ready and flown
            self._post(StandInInfeasible(str(payload)))

    def _run(self) -> None:
        from ftplan.sim import XPlaneSender
        from ftplan.sim.driver import StandInDriver

        try:
            standin = self._make()
        except Exception as e:  # e.g. a JSBSim trim failure: report, do not crash the UI
            self._post(StandInFailed(f"stand-in failed to start: {e}"))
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
                        ready = driver.transition(m)
                        self._post(StandInReady(ready.converged, ready.reason))
                    elif kind == "fly":
                        standin.realtime = self.speed
                        self.flying = True
                        self._hold.clear()
                        try:
                            result = driver.fly(m)
                        finally:
                            self.flying = False
                        self._post(StandInFlown(tuple(result.problems), sender.sent))
        except Exception as e:  # keep the cockpit alive and say what broke
            self._post(StandInFailed(f"stand-in stopped: {type(e).__name__}: {e}"))
