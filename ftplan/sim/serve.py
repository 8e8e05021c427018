"""The standalone stand-in process (`ftplan sim`): looks like X-Plane to a listener.

It trims the F-16, sends DATA packets at the sample rate while holding level flight, flies
each card (transition, then porpoise), reports every leg through `on_event`, and keeps holding
until stopped (Ctrl-C, SIGTERM, or the `stop` event).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator, Sequence

from ftplan.maneuvers.card import Maneuver
from ftplan.settings import Settings, load_settings
from ftplan.sim.driver import StandInDriver
from ftplan.sim.sender import XPlaneSender
from ftplan.sim.simconfig import SimConfig
from ftplan.sim.standin import Frame, StandIn
from ftplan.sim.truths import NOMINAL, Truth

HOLD_CHUNK_S = 1.0  # holds run in chunks so a stop request is seen within a second


class _Stopped(Exception):
    """Raised from inside a leg when a stop was requested."""


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM unwinds like Ctrl-C (only the main thread may install handlers)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def serve(
    cards: Sequence[Maneuver],
    host: str = "127.0.0.1",
    port: int = 49003,
    realtime: float | None = 1.0,
    seed: int = 0,
    settings: Settings | None = None,
    on_event: Callable[[str], None] = print,
    *,
    sim_cfg: SimConfig | None = None,
    lead_in_s: float = 10.0,
    hold_after_s: float | None = None,
    stop: threading.Event | None = None,
    truth: Truth = NOMINAL,
) -> int:
    """Fly `cards` on the stand-in, sending X-Plane DATA packets to host:port.

    realtime: speed factor (1.0 = real time, 4.0 = four times faster, None = as fast as
    possible). lead_in_s: level flight before the first card (a listener sees a live link).
    hold_after_s: level flight after the last card; None = until stopped. Returns the number
    of cards flown. truth: the aircraft's pitch aerodynamics (ftplan.sim.truths).
    """
    settings = settings if settings is not None else load_settings()
    stop = stop if stop is not None else threading.Event()
    standin = StandIn(settings, sim_cfg, seed=seed, realtime=realtime, truth=truth)
    flown = 0
    with XPlaneSender(host, port) as sender, _sigterm_as_interrupt():

        def send(frame: Frame) -> None:
            if stop.is_set():
                raise _Stopped
            sender.send(frame)

        tag = ""

        def on_leg(kind: str, why: object) -> None:
            if kind == "infeasible":
                on_event(f"{tag}: WARNING infeasible, flying it anyway: {why}")
            else:
                on_event(f"{tag}: {kind}")

        driver = StandInDriver(standin, send, on_leg)

        def hold(seconds: float | None) -> None:
            left = float("inf") if seconds is None else seconds
            while left > 0:
                driver.hold(min(HOLD_CHUNK_S, left))
                left -= HOLD_CHUNK_S

        speed = "as fast as possible" if realtime is None else f"{realtime:g}x real time"
        on_event(
            f"stand-in F-16 trimmed at M{standin.mach_target:.2f}, {standin.altitude_ft:.0f} ft, "
            f"{standin.fuel_lb:.0f} lb fuel; sending X-Plane DATA to {host}:{port} ({speed})"
        )
        try:
            hold(lead_in_s)
            for i, m in enumerate(cards, 1):
                tag = f"card {i}/{len(cards)} {m.label()}"
                tr = driver.transition(m)
                on_event(
                    f"{tag}: transition {'stable' if tr.converged else 'NOT stable'} after "
                    f"{tr.duration_s:.1f} s, {tr.fuel_used_lb:.0f} lb, M{tr.final_mach:.3f} "
                    f"{tr.final_alt_ft:.0f} ft" + (f" ({tr.reason})" if tr.reason else "")
                )
                r = driver.fly(m)
                flown += 1
                on_event(
                    f"{tag}: flown in {r.duration_s:.1f} s, Nz RMS error {r.nz_rms_error_g:.3f} g, "
                    f"Mach deviation {r.mach_deviation:.3f}, {r.fuel_used_lb:.0f} lb"
                    + ("" if r.ok else "; " + "; ".join(r.problems))
                )
            on_event("all cards flown; holding level flight" if cards else "holding level flight")
            hold(hold_after_s)
        except (_Stopped, KeyboardInterrupt):
            on_event("stopping")
        on_event(
            f"stand-in stopped: {sender.sent} packets sent, {standin.fuel_lb:.0f} lb fuel left"
        )
    return flown
