"""Stand-in speed: `python -m ftplan.bench sim [--json] [--cards N]`.

Batch mode (realtime=None): the pilot flies each card's transition and porpoise while every
5 Hz frame goes out as an X-Plane DATA packet through XPlaneSender to a loopback UDP socket
drained by a thread. The card list is flown twice on one aircraft: the first pass builds the
pilot's feed-forward schedules (from the shipped trim table, live trims off it) and caches
them (`cold_realtime_factor`); the second is the steady state a campaign sees
(`realtime_factor`: simulated seconds per wall second). Target >= 100x.
"""

from __future__ import annotations

import argparse
import json
import socket
import threading
import time

from ftplan.maneuvers.card import Maneuver
from ftplan.settings import load_settings
from ftplan.sim.sender import XPlaneSender
from ftplan.sim.standin import StandIn

TARGET = 100.0


class _Sink:
    """A loopback UDP socket whose packets a background thread counts."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * 1024 * 1024)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.received = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.sock.recv(65536)
            except TimeoutError:
                continue
            self.received += 1

    def close(self) -> None:
        time.sleep(0.3)  # let the tail arrive
        self._stop.set()
        self._thread.join()
        self.sock.close()


def _cards(n: int) -> list[Maneuver]:
    """A spread of the action space: Mach up and down, both rates, 2-4 g."""
    spec = [
        (0.7, 0.5, 2.0, -1.0),
        (0.9, 1.5, 3.0, -0.5),
        (0.6, 0.5, 3.0, -1.0),
        (1.0, 1.5, 4.0, -0.5),
        (0.8, 0.5, 2.0, -0.5),
        (0.5, 1.5, 3.0, -1.0),
    ]
    out = []
    for i in range(n):
        mach, rate, peak, low = spec[i % len(spec)]
        out.append(Maneuver(mach=mach, gdot_up=rate, gdot_down=-rate, g_peak=peak, g_min=low))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ftplan.bench sim", description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--cards", type=int, default=6, help="cards flown (transition + porpoise)")
    args = ap.parse_args(argv)
    settings = load_settings()
    sink = _Sink()
    legs = []
    with XPlaneSender("127.0.0.1", sink.port) as sender:
        standin = StandIn(settings, seed=0, mach=0.5)
        cards = _cards(max(1, args.cards))
        for i, m in enumerate(cards + cards):
            sim0, wall0 = standin.time_s, time.perf_counter()
            tr = standin.transition(m, sender.send)
            r = standin.fly(m, sender.send)
            wall = time.perf_counter() - wall0
            sim = standin.time_s - sim0
            legs.append(
                {
                    "card": m.id,
                    "sim_s": round(sim, 2),
                    "wall_s": round(wall, 4),
                    "realtime_factor": round(sim / wall, 1),
                    "transition_s": round(tr.duration_s, 1),
                    "porpoise_s": round(r.duration_s, 1),
                    "nz_rms_error_g": round(r.nz_rms_error_g, 4),
                    "cold": i < len(cards),
                }
            )
            if not args.json:
                print(
                    f"{m.id:<28} {sim:6.1f} s simulated in {wall:6.3f} s wall = "
                    f"{sim / wall:6.0f}x" + ("  (first pass)" if i < len(cards) else "")
                )
        sent = sender.sent
    sink.close()
    cold = [leg for leg in legs if leg["cold"]]
    warm = [leg for leg in legs if not leg["cold"]]
    sim_total = sum(leg["sim_s"] for leg in warm)
    wall_total = sum(leg["wall_s"] for leg in warm)
    cold_factor = sum(leg["sim_s"] for leg in cold) / sum(leg["wall_s"] for leg in cold)
    result = {
        "bench": "sim",
        "realtime_factor": round(sim_total / wall_total, 1),
        "cold_realtime_factor": round(cold_factor, 1),
        "target_realtime_factor": TARGET,
        "meets_target": sim_total / wall_total >= TARGET,
        "mean_wall_s_per_card": round(wall_total / len(warm), 3),
        "packets_sent": sent,
        "packets_received": sink.received,
        "legs": legs,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"{result['realtime_factor']:.0f}x real time (target {TARGET:.0f}x; first pass "
            f"{result['cold_realtime_factor']:.0f}x); {result['mean_wall_s_per_card']:.2f} s "
            f"wall per card; {sent} packets sent, {sink.received} received"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
