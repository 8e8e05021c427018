"""The plausibility gate: bounds from the aircraft config, fuel going up, and the listener over
real loopback UDP dropping well-formed nonsense (issue 10, item 1), plus the 100k fuzz."""

from __future__ import annotations

import math
import random
import socket
import struct
import time

import numpy as np
import pytest

from ftplan import cycle as wf
from ftplan.sortie.folder import Sortie, read_mapping
from ftplan.telemetry.channels import empty_frame
from ftplan.telemetry.listener import Listener, open_to_all_warning
from ftplan.telemetry.plausibility import FUEL_REANCHOR_FRAMES, PlausibilityGate
from ftplan.telemetry.recorder import read_telemetry
from ftplan.telemetry.xplane import default_config, encode_frame, encode_rref_response

pytestmark = pytest.mark.timeout(120)

LOOP = "127.0.0.1"


def flight_frame(i: int) -> dict[str, float]:
    """A plausible F-16 frame; the sequence number rides in alt_ft (exact in float32)."""
    f = empty_frame()
    f.update(
        mach=0.7, rho_slugft3=0.0015, qbar_psf=380.0, p_rads=0.01, q_rads=0.05, r_rads=0.0,
        alpha_rad=0.06, de_rad=-0.03, nz_g=1.5, vtrue_fps=720.0, alt_ft=15000.0 + i,
        fuel_flow_pps=1.2, fuel_lb=5000.0 - 0.25 * i, throttle=0.7,
    )  # fmt: skip
    del f["time_s"]
    return f


@pytest.fixture
def gate(settings) -> PlausibilityGate:
    return PlausibilityGate.for_aircraft(settings.aircraft)


@pytest.mark.parametrize(
    ("channel", "value", "ok"),
    [
        # F-16: load limits +9 / -3 g, Mach 2.0, 50,000 ft, 7,500 lb of tanks (configs/aircraft)
        ("nz_g", 13.9, True),  # an overstress is still flight data
        ("nz_g", 15.0, False),
        ("nz_g", -8.5, False),
        ("mach", 2.9, True),
        ("mach", 3.1, False),
        ("mach", -0.1, False),
        ("alt_ft", 59000.0, True),
        ("alt_ft", 5.8e34, False),
        ("fuel_lb", 7600.0, False),
        ("fuel_lb", -1.0, False),
        ("alpha_rad", math.radians(89.0), True),
        ("alpha_rad", math.radians(91.0), False),
        ("q_rads", math.radians(500.0), False),
        ("de_rad", 1.0, False),
        ("m_pitch_lbft", 2.7e38, False),
        ("nz_g", math.nan, True),  # not sent: the recording's completeness check decides
    ],
)
def test_bounds_per_channel(gate, channel, value, ok) -> None:
    f = flight_frame(0)
    f[channel] = value
    assert (gate.reason(f) is None) is ok
    if not ok:
        assert gate.reason(f) == f"implausible_{channel}"


def test_fuel_going_up_is_refused_and_a_random_flood_cannot_move_the_anchor(gate) -> None:
    assert gate.reason(flight_frame(0), 0.0) is None
    up = flight_frame(1) | {"fuel_lb": 5100.0}
    assert gate.reason(up, 0.2) == "implausible_fuel_rise"
    down = flight_frame(1) | {"fuel_lb": 10.0}  # 4990 lb in 0.2 s: no engine burns that
    assert gate.reason(down, 0.2) == "implausible_fuel_drop"
    rng = random.Random(1)
    for k in range(200):  # in-bounds random jumps: refused, and they never agree with each other
        fuel = rng.choice((rng.uniform(0, 4900), rng.uniform(5010, 7500)))
        assert gate.reason(flight_frame(1) | {"fuel_lb": fuel}, 0.2 + k * 1e-4) is not None
    assert gate.reason(flight_frame(2), 0.4) is None  # the real stream still passes


def test_a_new_fuel_state_that_persists_is_accepted(gate) -> None:
    """A refuel or simulator reset: refused frames that agree re-anchor after a few frames."""
    assert gate.reason(flight_frame(0), 0.0) is None
    refuel = [gate.reason(flight_frame(i) | {"fuel_lb": 6000.0}, 0.2 * i) for i in range(1, 9)]
    assert refuel[: FUEL_REANCHOR_FRAMES - 1] == ["implausible_fuel_rise"] * (
        FUEL_REANCHOR_FRAMES - 1
    )
    assert all(r is None for r in refuel[FUEL_REANCHOR_FRAMES - 1 :])


def test_open_to_all_warning() -> None:
    assert "--allow-from" in open_to_all_warning("0.0.0.0", None)
    assert open_to_all_warning("0.0.0.0", ["10.0.0.2"]) is None
    assert open_to_all_warning("127.0.0.1", None) is None


def _nonsense_data(rng: random.Random, indices: list[int]) -> bytes:
    """A well-formed DATA packet: mapped indices, random finite floats of any magnitude."""
    recs = b""
    for idx in rng.sample(indices, rng.randint(1, len(indices))):
        vals = [rng.choice((-1, 1)) * 10 ** rng.uniform(-3, 38) for _ in range(8)]
        recs += struct.pack("<i8f", idx, *vals)
    return b"DATA*" + recs


def _malformed(rng: random.Random) -> bytes:
    kind = rng.randrange(4)
    if kind == 0:
        return bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 60)))
    if kind == 1:
        return b"DATA*" + bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 35)))
    if kind == 2:
        return b"DATA*" + struct.pack("<i8f", 3, *([math.nan] * 8))
    return b"XPLN*" + bytes(40)


def _flood(
    listener: Listener, n_valid: int, n_bad: int, seed: int, batch: int = 400
) -> tuple[int, int, int]:
    """Send n_valid flight frames among n_bad bad datagrams (a third well-formed nonsense, a
    third RREF nobody subscribed to, a third malformed), paced by the listener's own count
    so the kernel buffer never overflows. Returns (sent, nonsense, rref)."""
    rng = random.Random(seed)
    cfg = default_config()
    indices = sorted(cfg.data)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    to = (LOOP, listener.port)
    slots = sorted(rng.sample(range(n_valid + n_bad), n_valid))
    valid_at = set(slots)
    sent, seq, nonsense, rref = 0, 0, 0, 0
    try:
        for k in range(n_valid + n_bad):
            if k in valid_at:
                tx.sendto(encode_frame(flight_frame(seq), cfg), to)
                seq += 1
            else:
                kind = k % 3
                if kind == 0:
                    tx.sendto(_nonsense_data(rng, indices), to)
                    nonsense += 1
                elif kind == 1:
                    vals = {i: rng.uniform(-1e6, 1e6) for i in range(len(cfg.rref))}
                    tx.sendto(encode_rref_response(vals), to)
                    rref += 1
                else:
                    tx.sendto(_malformed(rng), to)
            sent += 1
            if sent % batch == 0:
                _wait(lambda n=sent: listener.link().datagrams >= n)
        _wait(lambda: listener.link().datagrams >= sent)
    finally:
        tx.close()
    return sent, nonsense, rref


def _wait(pred, timeout: float = 10.0) -> None:
    end = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < end, "listener fell behind"
        time.sleep(0.001)


def _assert_every_row_plausible(csv, settings) -> np.ndarray:
    """Independent of the gate: the issue's criterion (|Mach| <= 3, |Nz| <= 15) and the tanks."""
    tel = read_telemetry(csv)
    mach, nz, fuel = (np.nan_to_num(tel[c], nan=0.0) for c in ("mach", "nz_g", "fuel_lb"))
    assert np.all(np.abs(mach) <= 3.0) and np.all(np.abs(nz) <= 15.0)
    assert np.all((fuel >= 0) & (fuel <= settings.aircraft.limits.fuel_max_lb))
    # a flight frame: exactly our constants (a random packet matching them all is impossible)
    ours = (np.float32(tel["mach"]) == np.float32(0.7)) & (tel["qbar_psf"] == 380.0)
    return tel["alt_ft"][ours]


def _recording_run(tmp_path, settings, n_valid: int, n_bad: int, seed: int):
    sortie = Sortie.create(tmp_path / "s", "fixed", settings, source="xplane")
    lis = Listener(LOOP, 0, gate=PlausibilityGate.for_aircraft(settings.aircraft)).start()
    try:
        rec = wf.begin_recording(sortie, source="xplane", link=lis.link)
        lis.subscribe(rec.write)
        sent, nonsense, rref = _flood(lis, n_valid, n_bad, seed)
        summary = rec.close("stopped")
        link = lis.link()
    finally:
        lis.stop()
    return sortie, summary, link, sent, nonsense, rref


def test_listener_drops_nonsense_and_unsubscribed_rref_over_udp(tmp_path, settings) -> None:
    """Item 1: DATA packets with a mapped index and random floats, and RREF in DATA mode, were
    recorded as frames; now every valid frame is recorded and no implausible one."""
    sortie, summary, link, sent, nonsense, rref = _recording_run(tmp_path, settings, 300, 900, 7)
    slot = sortie.slots()[-1]
    alt = _assert_every_row_plausible(slot.telemetry_path, settings)
    assert list(alt) == [15000.0 + i for i in range(300)]  # every one, in order
    assert link.drops["rref_unsubscribed"] == rref
    implausible = sum(v for k, v in link.drops.items() if k.startswith("implausible_"))
    assert implausible >= 0.9 * nonsense  # a few random packets happen to be in bounds
    # counted: every datagram is a frame or a drop; the tally went to recording.yaml and log
    assert link.datagrams == sent == link.frames + link.dropped
    saved = read_mapping(slot.recording_path)["link"]
    assert saved["datagrams"] == sent and saved["frames"] == link.frames
    assert saved["drops"] == {k: v for k, v in sorted(link.drops.items())}
    closed = [e for e in sortie.events() if e["event"] == "recording_closed"][-1]
    assert closed["link"]["drops"]["rref_unsubscribed"] == rref


@pytest.mark.slow
def test_fuzz_100k_datagrams_every_valid_frame_recorded_none_implausible(tmp_path, settings):
    """The issue's fuzz at full loopback speed: 100,000 bad datagrams among 3,000 valid."""
    t0 = time.monotonic()
    sortie, summary, link, sent, *_ = _recording_run(tmp_path, settings, 3000, 100_000, 11)
    slot = sortie.slots()[-1]
    alt = _assert_every_row_plausible(slot.telemetry_path, settings)
    assert list(alt) == [15000.0 + i for i in range(3000)]
    assert link.datagrams == sent == link.frames + link.dropped
    assert summary.link["datagrams"] == sent
    assert time.monotonic() - t0 < 100  # ~15 s on a quiet 2-core box


def test_a_stray_packet_lacking_channels_the_stream_carries_is_dropped(gate) -> None:
    """A DATA packet with one record of plausible random numbers, amid full X-Plane frames."""
    assert gate.reason(flight_frame(0)) is None
    stray = empty_frame() | {"alpha_rad": 0.01, "alt_ft": 30000.0}
    assert gate.reason(stray) == "incomplete_frame"
    assert gate.reason(flight_frame(1)) is None
    partial = PlausibilityGate(gate.bounds)  # a source that never sends some channels
    assert partial.reason(stray) is None and partial.reason(stray) is None
