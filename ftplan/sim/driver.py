"""`StandInDriver`: the one sequence of a card's legs on the stand-in (feasibility said up front,
transition, porpoise), shared by the stand-in telemetry source (`ftplan fly`), the cockpit's
stand-in thread (tui/simsource.py) and the standalone `ftplan sim` (sim/serve.py)."""

from __future__ import annotations

from collections.abc import Callable

from ftplan.maneuvers.card import Maneuver
from ftplan.sim.standin import FlightResult, Frame, StandIn, TransitionResult


class StandInDriver:
    """Flies one card at a time on a StandIn, every frame through send; the caller may do what
    it must between the legs (open a recording, wait for the pilot's go) and sets the pace.

    on_leg(kind, payload), if given, is told before each leg: "infeasible" (why the aircraft
    cannot fly the card; it is flown anyway, as a pilot would try, but said up front), then
    "transition" and "porpoise" (the Maneuver). Without it the card is not checked up front
    (`ftplan fly` has the check's verdict in the flight's problems)."""

    def __init__(
        self,
        standin: StandIn,
        send: Callable[[Frame], None],
        on_leg: Callable[[str, object], None] | None = None,
    ) -> None:
        self.standin = standin
        self.send = send
        self.on_leg = on_leg

    def transition(self, m: Maneuver) -> TransitionResult:
        """To the card's start condition (Mach, reference altitude); not part of its recording."""
        if self.on_leg is not None:
            ok, why = self.standin.feasible(m)
            if not ok:
                self.on_leg("infeasible", why)
            self.on_leg("transition", m)
        return self.standin.transition(m, self.send)

    def fly(self, m: Maneuver) -> FlightResult:
        """The porpoise, from where the transition left the aircraft."""
        if self.on_leg is not None:
            self.on_leg("porpoise", m)
        return self.standin.fly(m, self.send)

    def hold(self, seconds: float) -> None:
        """Steady level flight between cards (keeps the link live)."""
        self.standin.hold(seconds, self.send)
