"""The UDP listener over real loopback sockets: good and bad datagrams, allow-list, link state."""

from __future__ import annotations

import math
import socket
import struct
import time
from collections.abc import Callable

import pytest

from ftplan.telemetry.link import LOST, RECEIVING, STALE, STOPPED, WAITING, LinkMonitor
from ftplan.telemetry.listener import Listener, ListenerError
from ftplan.telemetry.xplane import default_config, encode_frame, encode_rref_response

# Sockets and subprocesses: fail fast instead of hanging CI.
pytestmark = pytest.mark.timeout(60)

LOOP = "127.0.0.1"


def rec(index: int, *vals: float) -> bytes:
    return struct.pack("<i8f", index, *(vals + (-999.0,) * (8 - len(vals))))


def good(seq: int) -> bytes:
    # The sequence number rides in alt_ft (exact in float32), a time stamp in sim_time_s.
    return b"DATA*" + rec(20, 0.0, 0.0, float(seq)) + rec(4, 0.7) + rec(1, -999, -999, seq * 0.2)


BAD: dict[str, bytes] = {
    "truncated": b"DAT",
    "bad_header": b"XPLN*" + rec(4, 0.7),
    "bad_length": b"DATA*" + rec(4, 0.7)[:30],
    "non_finite": b"DATA*" + rec(4, math.nan),
    "unknown_index": b"DATA*" + rec(199, 1.0),
    "oversized": b"DATA*" + rec(4, 0.7) * 300,
    "duplicate_index": b"DATA*" + rec(4, 0.7) + rec(4, 0.8),
}


def wait_for(pred: Callable[[], bool], timeout: float = 5.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.005)
    return pred()


@pytest.fixture
def sender():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    yield s
    s.close()


def test_good_and_bad_interleaved_nothing_valid_lost(sender) -> None:
    n_good = 300
    with Listener(LOOP, 0) as lis:
        assert lis.port > 0 and lis.link().state == WAITING
        bad_cycle = list(BAD.items())
        sent = 0
        for i in range(n_good):
            sender.sendto(good(i), (LOOP, lis.port))
            sent += 1
            if i % 3 == 0:
                sender.sendto(bad_cycle[(i // 3) % len(bad_cycle)][1], (LOOP, lis.port))
                sent += 1
            if i % 50 == 49:  # keep within the kernel's receive buffer on a loaded CI box
                assert wait_for(lambda n=sent: lis.link().datagrams == n)
        assert wait_for(lambda: lis.link().datagrams == sent)
        frames = lis.drain()
        link = lis.link()
    assert [int(f["alt_ft"]) for f in frames] == list(range(n_good))
    assert all(f["mach"] == pytest.approx(0.7) for f in frames)
    assert all(math.isnan(f["m_pitch_lbft"]) for f in frames)  # not sent -> NaN, not 0
    times = [f["time_s"] for f in frames]
    assert all(b >= a for a, b in zip(times, times[1:], strict=False)) and times[0] >= 0
    n_bad = sum(1 for i in range(n_good) if i % 3 == 0)
    expected: dict[str, int] = {}
    for k in range(n_bad):
        reason = bad_cycle[k % len(bad_cycle)][0]
        expected[reason] = expected.get(reason, 0) + 1
    assert link.drops == expected
    assert link.frames == n_good and link.dropped == n_bad
    assert link.last_frame is not None and link.last_frame["alt_ft"] == n_good - 1
    assert link.state == RECEIVING and lis.link().state == STOPPED


def test_unknown_extra_rows_are_counted_but_frame_kept(sender) -> None:
    with Listener(LOOP, 0) as lis:
        sender.sendto(good(7) + rec(17, 1.0, 2.0, 3.0), (LOOP, lis.port))
        frame = lis.get(timeout=5.0)
        assert frame is not None and frame["alt_ft"] == 7.0
        assert lis.link().ignored_records == {17: 1} and lis.link().dropped == 0


def test_allow_list_drops_other_senders() -> None:
    other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    allowed = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    allowed.bind(("127.0.0.2", 0))  # all of 127/8 is loopback on Linux
    try:
        with Listener("0.0.0.0", 0, allow_from=["127.0.0.2"]) as lis:
            for i in range(10):
                other.sendto(good(i), (LOOP, lis.port))
                allowed.sendto(good(100 + i), (LOOP, lis.port))
            assert wait_for(lambda: lis.link().datagrams == 20)
            frames = lis.drain()
            assert [int(f["alt_ft"]) for f in frames] == list(range(100, 110))
            assert lis.link().drops == {"not_allowed": 10}
    finally:
        other.close()
        allowed.close()


def test_empty_allow_list_means_any_sender(sender) -> None:
    """`--allow-from` given no value: no restriction (not "nobody"), every sender's frames kept."""
    other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    other.bind(("127.0.0.2", 0))  # another loopback address: another host to the listener
    try:
        with Listener("0.0.0.0", 0, allow_from=[]) as lis:
            assert lis.allow_from is None
            for i in range(5):
                sender.sendto(good(i), (LOOP, lis.port))
                other.sendto(good(100 + i), (LOOP, lis.port))
            assert wait_for(lambda: lis.link().frames == 10)
            frames = lis.drain()
            link = lis.link()
    finally:
        other.close()
    assert sorted(int(f["alt_ft"]) for f in frames) == [*range(5), *range(100, 105)]
    assert link.drops == {} and link.datagrams == 10


def test_unresolvable_allow_from_is_a_one_line_error() -> None:
    with pytest.raises(ListenerError) as e:
        Listener(LOOP, 0, allow_from=["no-such-host.invalid"]).start()
    assert "no-such-host.invalid" in str(e.value) and "\n" not in str(e.value)


def test_address_in_use_names_port_and_fix() -> None:
    squatter = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    squatter.bind((LOOP, 0))
    port = squatter.getsockname()[1]
    try:
        with pytest.raises(ListenerError) as e:
            Listener(LOOP, port).start()
        msg = str(e.value)
        assert str(port) in msg and "in use" in msg and "--port" in msg and "\n" not in msg
    finally:
        squatter.close()


def test_silence_does_not_hang_and_link_goes_stale_then_lost(sender) -> None:
    lis = Listener(LOOP, 0, stale_after_s=0.15, lost_after_s=0.4, poll_s=0.05).start()
    try:
        sender.sendto(good(1), (LOOP, lis.port))
        assert lis.get(timeout=5.0) is not None
        assert wait_for(lambda: lis.link().state == STALE, 5.0)
        assert wait_for(lambda: lis.link().state == LOST, 5.0)
        assert lis.running
        assert lis.get(timeout=0.1) is None  # a silent stream times out, never blocks forever
        sender.sendto(good(2), (LOOP, lis.port))  # X-Plane back after a pause
        frame = lis.get(timeout=5.0)
        assert frame is not None and frame["alt_ft"] == 2.0
        assert lis.link().state == RECEIVING
    finally:
        t = time.monotonic()
        lis.stop()
        assert time.monotonic() - t < 2.0
    assert not lis.running and lis.link().state == STOPPED


def test_link_monitor_states_and_rate_with_injected_clock() -> None:
    m = LinkMonitor(stale_after_s=1.0, lost_after_s=5.0, window_s=2.0, port=49003)
    m.started(100.0)
    assert m.state(100.5).state == WAITING
    for k in range(50):  # 10 Hz for 5 s
        m.frame({"time_s": k * 0.1}, 100.0 + k * 0.1)
    s = m.state(104.95)
    assert s.state == RECEIVING and s.packets_per_s == pytest.approx(10.0, abs=0.6)
    assert m.state(106.0).state == STALE and m.state(110.0).state == LOST
    assert m.state(110.0).packets_per_s == 0.0
    m.drop("non_finite")
    m.drop("non_finite")
    text = m.state(110.0).summary()
    assert "lost" in text and "2 dropped (non_finite 2)" in text
    with pytest.raises(ValueError):
        LinkMonitor(stale_after_s=5.0, lost_after_s=1.0)


def test_callbacks_get_frames_and_a_failing_callback_does_not_stop_the_stream(sender) -> None:
    got: list[float] = []

    def bad_consumer(frame: dict[str, float]) -> None:
        raise RuntimeError("consumer bug")

    with Listener(LOOP, 0) as lis:
        lis.subscribe(bad_consumer)
        unsubscribe = lis.subscribe(lambda f: got.append(f["alt_ft"]))
        for i in range(5):
            sender.sendto(good(i), (LOOP, lis.port))
        assert wait_for(lambda: len(got) == 5)
        unsubscribe()
        sender.sendto(good(99), (LOOP, lis.port))
        assert wait_for(lambda: lis.link().frames == 6)
        assert lis.running and lis.callback_errors == 6
    assert got == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_sender_clock_keeps_true_time_steps_for_fast_standin(sender) -> None:
    with Listener(LOOP, 0, clock="sender") as lis:
        for i in range(20):  # 4 s of simulated time sent in a few milliseconds
            sender.sendto(good(i), (LOOP, lis.port))
        assert wait_for(lambda: lis.link().frames == 20)
        t = [f["time_s"] for f in lis.drain()]
    steps = [b - a for a, b in zip(t, t[1:], strict=False)]
    assert steps == pytest.approx([0.2] * 19, abs=1e-5)


def test_queue_is_bounded_and_keeps_the_newest(sender) -> None:
    with Listener(LOOP, 0, queue_size=10) as lis:
        for i in range(30):
            sender.sendto(good(i), (LOOP, lis.port))
        assert wait_for(lambda: lis.link().frames == 30)
        frames = lis.drain()
    assert [int(f["alt_ft"]) for f in frames] == list(range(20, 30))
    assert lis.queue_overflows == 20


class FlakySocket:
    """recvfrom raises a socket error, then delivers one packet, then stops the listener. Its
    fileno is a socket that always reads ready, so the listener's select passes to recvfrom."""

    def __init__(self, lis: Listener) -> None:
        self.lis = lis
        self.calls = 0
        self._ready, self._feed = socket.socketpair()
        self._feed.send(b"x")

    def fileno(self) -> int:
        return self._ready.fileno()

    def recvfrom(self, bufsize: int) -> tuple[bytes, tuple[str, int]]:
        self.calls += 1
        if self.calls <= 2:
            raise OSError(105, "No buffer space available")
        if self.calls == 3:
            return good(5), (LOOP, 1234)
        self.lis._stop.set()
        raise TimeoutError


def test_socket_errors_are_survived() -> None:
    lis = Listener(LOOP, 0)
    lis._sock = FlakySocket(lis)  # type: ignore[assignment]
    lis._wake_r, lis._wake_w = socket.socketpair()  # what start() makes; never woken here
    lis._monitor.started(time.monotonic())
    lis._run()  # synchronously: returns only because the fake stops it
    link = lis.link()
    assert link.socket_errors == 2 and "No buffer space" in link.last_error
    assert link.frames == 1 and lis.drain()[0]["alt_ft"] == 5.0


def test_rref_client_subscribes_decodes_and_unsubscribes() -> None:
    cfg = default_config()
    xplane = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    xplane.bind((LOOP, 0))
    xplane.settimeout(5.0)
    try:
        lis = Listener(LOOP, 0, cfg=cfg, rref_to=xplane.getsockname()).start()
        reqs = [xplane.recvfrom(1024) for _ in cfg.rref]
        assert all(len(r) == 413 and r[:4] == b"RREF" for r, _ in reqs)
        assert {struct.unpack_from("<ii", r, 5) for r, _ in reqs} == {
            (5, i) for i in range(len(cfg.rref))
        }
        reply_to = reqs[0][1]
        names = [d.dataref for d in cfg.rref]
        i_mach = names.index("sim/flightmodel/misc/machno")
        i_alpha = names.index("sim/flightmodel/position/alpha")
        xplane.sendto(encode_rref_response({i_mach: 0.8}), reply_to)
        xplane.sendto(encode_rref_response({i_alpha: 5.0}), reply_to)
        assert wait_for(lambda: lis.link().frames == 2)
        second = lis.drain()[-1]
        assert second["mach"] == pytest.approx(0.8)  # carried forward between RREF packets
        assert second["alpha_rad"] == pytest.approx(math.radians(5.0), rel=1e-6)
        lis.stop()
        unsub = [xplane.recvfrom(1024)[0] for _ in cfg.rref]
        assert all(struct.unpack_from("<i", r, 5)[0] == 0 for r in unsub)
    finally:
        xplane.close()


def test_standin_packets_round_trip_through_the_listener(sender) -> None:
    frame = {"mach": 0.9, "q_rads": -0.05, "alpha_rad": 0.04, "cm_true": -0.011, "fuel_lb": 6000.0}
    with Listener(LOOP, 0) as lis:
        sender.sendto(encode_frame(frame), (LOOP, lis.port))
        got = lis.get(timeout=5.0)
    assert got is not None
    for k, v in frame.items():
        assert got[k] == pytest.approx(v, rel=1e-6)
    assert math.isnan(got["nz_g"])


def test_listen_benchmark_smoke(capsys) -> None:
    import json

    from ftplan.bench import listen

    assert listen.main(["--json", "--rates", "500,1000", "--seconds", "0.2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["lost"] == 0 and out["packets_per_s"] > 400
    assert [s["sent"] for s in out["steps"]] == [100, 200]


def test_sender_clock_reanchors_when_the_sender_restarts(sender) -> None:
    with Listener(LOOP, 0, clock="sender") as lis:
        for k, i in enumerate([0, 1, 2, 0, 1]):  # the stand-in (or X-Plane) restarted its clock
            sender.sendto(good(i), (LOOP, lis.port))
            assert wait_for(lambda n=k + 1: lis.link().frames == n)
        t = [f["time_s"] for f in lis.drain()]
    assert all(b >= a for a, b in zip(t, t[1:], strict=False))  # never steps back
    assert t[2] - t[0] == pytest.approx(0.4, abs=1e-5) and t[4] - t[3] == pytest.approx(
        0.2, abs=1e-5
    )


def test_listener_can_be_stopped_and_started_again(sender) -> None:
    lis = Listener(LOOP, 0)
    lis.stop()  # not started: harmless
    for k in range(2):
        lis.start()
        sender.sendto(good(k), (LOOP, lis.port))
        frame = lis.get(timeout=5.0)
        assert frame is not None and frame["alt_ft"] == k
        lis.stop()
    assert lis.link().frames == 2 and not lis.running


def test_stop_wakes_the_thread_instead_of_waiting_out_the_poll() -> None:
    # With a 10 s poll, a stop that waited for the socket timeout would take ~10 s.
    lis = Listener(LOOP, 0, poll_s=10.0).start()
    time.sleep(0.1)  # the thread is in its select
    t0 = time.monotonic()
    lis.stop()
    assert time.monotonic() - t0 < 5.0
    assert not lis.running
