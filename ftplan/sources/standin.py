"""The JSBSim stand-in as a telemetry source: it flies the card and sends X-Plane DATA packets
over real loopback UDP to its own listener, the same Listener -> Recorder path X-Plane data
takes. The transition to the card's start condition is sent but not recorded.

The card's legs are flown by sim/driver.py's StandInDriver, shared with the cockpit's stand-in
thread (tui/simsource.py) and the standalone `ftplan sim` (sim/serve.py)."""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

from ftplan.cycle.recording import ManeuverRecording, RecordingSummary
from ftplan.sim.driver import StandInDriver
from ftplan.sortie.data import last_fuel_and_mach
from ftplan.sortie.folder import Card, Sortie
from ftplan.sources.base import Frame, TelemetrySource, Tick, listener_for

if TYPE_CHECKING:
    from ftplan.sim.sender import XPlaneSender
    from ftplan.sim.simconfig import SimConfig
    from ftplan.sim.standin import StandIn, TransitionResult


def make_standin(
    sortie: Sortie,
    seed: int | None = None,
    realtime: float | None = None,
    sim_cfg: SimConfig | None = None,
) -> StandIn:
    """A stand-in that resumes where the sortie's last recording ended (fuel and Mach).
    sim_cfg: the stand-in's settings (default: read configs/sim.yaml now). The aircraft is the
    sortie's truth (its truth.yaml; the stock F-16 when nominal)."""
    from ftplan.sim.standin import StandIn
    from ftplan.sim.truths import sortie_truth

    last = last_fuel_and_mach(sortie)
    n = len([s for s in sortie.slots() if s.recorded])
    return StandIn(
        sortie.settings,
        sim_cfg,
        seed=sortie.seed * 1000 + n if seed is None else seed,
        fuel_lb=None if last is None else last[0],
        mach=None if last is None else last[1],
        realtime=realtime,
        truth=sortie_truth(sortie),
    )


class StandInSource(TelemetrySource):
    """The stand-in flying cards into a loopback listener (port 0: an ephemeral port)."""

    name = "sim"

    def __init__(self, standin: StandIn, port: int = 0, realtime: float | None = None) -> None:
        super().__init__(
            listener_for(
                "sim",
                "127.0.0.1",
                port,
                allow_from=["127.0.0.1"],
                aircraft=standin.settings.aircraft,
            )
        )
        self.standin = standin
        self.standin.realtime = realtime
        self.driver = StandInDriver(standin, self.send)
        self.received = Counter()
        self.sent = Counter()
        self.subscribe(self.received)
        self._sender: XPlaneSender | None = None
        self._transition: TransitionResult | None = None
        self._sent_at_start = 0

    def start(self) -> StandInSource:
        from ftplan.sim import XPlaneSender

        super().start()
        self._sender = XPlaneSender("127.0.0.1", self.listener.port)
        return self

    def stop(self) -> None:
        if self._sender is not None:
            self._sender.close()
            self._sender = None
        super().stop()

    def send(self, frame: Frame) -> None:
        assert self._sender is not None, "start() the source first"
        self._sender.send(frame)
        self.sent(frame)

    def prepare(self, card: Card) -> None:
        self._transition = self.driver.transition(card.maneuver)
        self.received.wait_for(self.sent.n)  # the transition's frames are not recorded

    def fly(
        self, rec: ManeuverRecording, limit_s: float, on_tick: Tick | None
    ) -> tuple[str, tuple[str, ...]]:
        self._sent_at_start = self.sent.n
        flown = self.driver.fly(rec.card.maneuver)
        self.received.wait_for(self.sent.n)
        return "complete", tuple(flown.problems)

    def recorded(self, rec: ManeuverRecording, summary: RecordingSummary) -> None:
        sent = self.sent.n - self._sent_at_start
        if summary.frames < sent:
            rec.sortie.log("frames_lost", index=rec.card.index, sent=sent, recorded=summary.frames)
        tr = self._transition
        if tr is not None:
            rec.sortie.log(
                "transition",
                index=rec.card.index,
                converged=tr.converged,
                reason=tr.reason,
                duration_s=tr.duration_s,
                fuel_lb=tr.fuel_used_lb,
            )


class Counter:
    """Counts frames (thread-safe) and lets a caller wait until a count is reached."""

    def __init__(self) -> None:
        self.n = 0
        self._cond = threading.Condition()

    def __call__(self, _frame: Frame) -> None:
        with self._cond:
            self.n += 1
            self._cond.notify_all()

    def wait_for(self, n: int, timeout_s: float = 3.0) -> bool:
        """Wait until n frames arrived; after timeout_s of no progress give up (UDP may drop)."""
        with self._cond:
            last = self.n
            while self.n < n:
                if not self._cond.wait(timeout_s) and self.n == last:
                    return False
                last = self.n
            return True
