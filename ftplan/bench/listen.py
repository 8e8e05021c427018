"""Listener throughput on loopback: `python -m ftplan.bench listen [--json] [--rates ...]`.

A sender process (so it does not share the listener's GIL) paces full X-Plane DATA packets
(every mapped channel, a sequence number in alt_ft) at increasing rates; the listener in
this process counts what arrives. Reported: the highest sustained rate with nothing lost
(sent == received, every sequence number present). Bounded: at most `--max-packets` per step,
stop at the first lossy step.
"""

from __future__ import annotations

import argparse
import json
import struct
import subprocess
import sys
import time

from ftplan.settings import load_settings
from ftplan.telemetry.listener import Listener
from ftplan.telemetry.plausibility import PlausibilityGate
from ftplan.telemetry.xplane import (
    HEADER_BYTES,
    RECORD,
    decode_frame,
    default_config,
    encode_frame,
)

LOOPBACK = "127.0.0.1"
TARGET_PPS = 2000.0

# Busy-waits between sends (sleep granularity is too coarse at 10k/s); prints its elapsed time.
_SENDER = """
import socket, struct, sys, time
port, rate, count, offset = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
buf = bytearray.fromhex(sys.stdin.read().strip())
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
addr = ("127.0.0.1", port)
t0 = time.perf_counter()
for i in range(count):
    target = t0 + i / rate
    while True:
        now = time.perf_counter()
        if now >= target:
            break
        if target - now > 0.002:
            time.sleep(0.001)
    struct.pack_into("<f", buf, offset, float(i))
    s.sendto(buf, addr)
print(time.perf_counter() - t0)
"""


def _template() -> tuple[bytes, int]:
    """A full-frame packet and the byte offset of its alt_ft slot (the sequence number)."""
    cfg = default_config()
    frame = {
        "mach": 0.8,
        "rho_slugft3": 0.0015,
        "qbar_psf": 600.0,
        "p_rads": 0.01,
        "q_rads": 0.1,
        "r_rads": 0.0,
        "alpha_rad": 0.05,
        "de_rad": -0.02,
        "nz_g": 2.0,
        "vtrue_fps": 800.0,
        "alt_ft": 0.0,
        "fuel_flow_pps": 1.2,
        "fuel_lb": 6000.0,
        "m_pitch_lbft": -1000.0,
        "cm_true": -0.01,
        "throttle": 0.5,
        "sim_time_s": 1.0,
    }
    pkt = encode_frame(frame, cfg)
    (slot_map,) = [m for m in cfg.data[20] if m.channel == "alt_ft"]
    for r in range((len(pkt) - HEADER_BYTES) // RECORD.size):
        start = HEADER_BYTES + r * RECORD.size
        if struct.unpack_from("<i", pkt, start)[0] == 20:
            return pkt, start + 4 + 4 * slot_map.slots[0]
    raise RuntimeError("alt_ft record missing from the template")


def _step(rate: float, count: int, pkt: bytes, offset: int) -> dict:
    # the production path: fly and the cockpit always listen through the plausibility gate
    gate = PlausibilityGate.for_aircraft(load_settings().aircraft)
    with Listener(LOOPBACK, 0, queue_size=count + 10, gate=gate) as lis:
        proc = subprocess.run(
            [sys.executable, "-c", _SENDER, str(lis.port), str(rate), str(count), str(offset)],
            input=pkt.hex(),
            capture_output=True,
            text=True,
            timeout=120,
            check=True,
        )
        elapsed = float(proc.stdout.strip())
        # Wait for the tail to drain: done when all arrived or nothing new for 0.5 s.
        last, quiet_since = -1, time.monotonic()
        while (n := lis.link().frames) < count and time.monotonic() - quiet_since < 0.5:
            if n != last:
                last, quiet_since = n, time.monotonic()
            time.sleep(0.01)
        link = lis.link()
        seqs = {int(f["alt_ft"]) for f in lis.drain()}
    received = len(seqs & set(range(count)))
    return {
        "offered_per_s": rate,
        "sent": count,
        "achieved_send_per_s": round(count / elapsed, 1),
        "received": received,
        "lost": count - received,
        "dropped_bad": link.dropped,
    }


def _decode_us(pkt: bytes, n: int = 5000) -> float:
    cfg = default_config()
    t = time.perf_counter()
    for _ in range(n):
        decode_frame(pkt, cfg)
    return (time.perf_counter() - t) / n * 1e6


def _gate_us(pkt: bytes, n: int = 5000) -> float:
    """Plausibility gate time per frame, measured beside the decode it follows."""
    frame, _ = decode_frame(pkt, default_config())
    gate = PlausibilityGate.for_aircraft(load_settings().aircraft)
    t = time.perf_counter()
    for _ in range(n):
        gate.reason(frame, 0.0)
    return (time.perf_counter() - t) / n * 1e6


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ftplan.bench listen", description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--rates", default="1000,2000,5000,10000,20000,40000", help="pkt/s steps")
    ap.add_argument("--seconds", type=float, default=1.5, help="duration of each step")
    ap.add_argument("--max-packets", type=int, default=30000, help="cap per step")
    args = ap.parse_args(argv)
    rates = sorted(float(r) for r in args.rates.split(","))
    pkt, offset = _template()
    steps = []
    best = 0.0
    for rate in rates:
        count = max(100, min(args.max_packets, int(rate * args.seconds)))
        step = _step(rate, count, pkt, offset)
        steps.append(step)
        if not args.json:
            print(
                f"offered {rate:>8.0f}/s  sent {step['sent']:>6} at "
                f"{step['achieved_send_per_s']:>8.0f}/s  received {step['received']:>6}  "
                f"lost {step['lost']}"
            )
        if step["lost"]:
            break
        best = max(best, step["achieved_send_per_s"])
    result = {
        "bench": "listen",
        "packets_per_s": best,
        "lost": 0 if best else steps[0]["lost"],
        "target_packets_per_s": TARGET_PPS,
        "meets_target": best >= TARGET_PPS,
        "packet_bytes": len(pkt),
        "decode_us_per_packet": round(_decode_us(pkt), 2),
        "gate_us_per_frame": round(_gate_us(pkt), 2),
        "steps": steps,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"sustained {best:.0f} packets/s with nothing lost (target {TARGET_PPS:.0f}); "
            f"{len(pkt)}-byte packets, decode {result['decode_us_per_packet']} us each, "
            f"plausibility gate {result['gate_us_per_frame']} us"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
