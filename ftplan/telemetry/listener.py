"""UDP listener: X-Plane DATA (or RREF) datagrams in, timestamped frames out.

One background thread reads the socket with a timeout, so a silent simulator never hangs
it; bad datagrams are dropped and counted by reason; socket errors are logged and survived.
Frames go to subscribed callbacks (called on the listener thread) and to a bounded queue
(telemetry/fanout.py).

The parts, one job each: the socket and allow-list (telemetry/udp.py), one datagram to its
channels (telemetry/datagram.py, with the `--xplane` MapSelector of telemetry/xpversion.py),
the first frames held until the stream's complete channel set is known (telemetry/settle.py),
the plausibility gate (telemetry/plausibility.py), ``time_s`` (telemetry/stamp.py: receive
time since ``start()``, or with ``clock="sender"`` the sender's ``sim_time_s``), RREF
subscriptions and the version query (telemetry/rref.py), link health (telemetry/link.py).
"""

from __future__ import annotations

import contextlib
import logging
import math
import queue
import select
import socket
import threading
import time
from collections.abc import Callable, Iterable

from ftplan.telemetry.channels import Frame, empty_frame
from ftplan.telemetry.datagram import DatagramDecoder, Decoded
from ftplan.telemetry.fanout import FrameCallback, FrameFanout
from ftplan.telemetry.link import LinkMonitor, LinkState
from ftplan.telemetry.plausibility import PlausibilityGate, sent_required
from ftplan.telemetry.rref import RrefClient
from ftplan.telemetry.settle import StreamSettler
from ftplan.telemetry.stamp import FrameClock
from ftplan.telemetry.udp import ListenerError, bind_udp, open_to_all_warning, resolve_allow_list
from ftplan.telemetry.xplane import PacketError, XPlaneConfig
from ftplan.telemetry.xpversion import MapSelector

__all__ = ["DEFAULT_PORT", "FrameCallback", "Listener", "ListenerError", "open_to_all_warning"]

log = logging.getLogger("ftplan.telemetry")

DEFAULT_PORT = 49003

Held = tuple[Frame, float, Decoded]  # a frame, its receive time, what it was decoded from


class Listener:
    """Receive X-Plane telemetry on host:port; see the module docstring.

    allow_from: sender IPs (or host names, resolved at start) accepted; others are dropped as
    "not_allowed" (None or empty: any sender). rref_to: (host, port) of X-Plane to subscribe
    to the config's datarefs on start, again while the stream is silent, and unsubscribe on
    stop; without it the listener waits for DATA output, and RREF telemetry is dropped as
    "rref_unsubscribed" (nobody asked for it: a stray or hostile sender; the version reply
    to our own query still counts). selector: the `--xplane` choice (checks DATA against the
    version's map; cfg is then the selector's map). gate: frames it finds implausible are
    dropped and counted by its reason (``implausible_<channel>``, ``incomplete_frame``: the
    first frames wait until the stream's channel set is settled); None: no physical check.
    """

    def __init__(
        self,
        host: str = "0.0.0.0",
        port: int = DEFAULT_PORT,
        cfg: XPlaneConfig | None = None,
        allow_from: Iterable[str] | None = None,
        *,
        stale_after_s: float = 1.0,
        lost_after_s: float = 5.0,
        rate_window_s: float = 2.0,
        queue_size: int = 10_000,
        clock: str = "receive",
        rref_to: tuple[str, int] | None = None,
        poll_s: float = 0.2,
        receive_buffer_bytes: int = 4 * 1024 * 1024,
        selector: MapSelector | None = None,
        resubscribe_s: float = 2.0,
        gate: PlausibilityGate | None = None,
    ) -> None:
        self._clock = FrameClock(clock)
        self.host = host
        self.selector = selector
        # An empty list (a CLI option given no value) means no restriction, not "nobody".
        self.allow_from = tuple(allow_from or ()) or None
        self.rref_to = rref_to
        self.poll_s = poll_s
        self.receive_buffer_bytes = receive_buffer_bytes
        self.gate = gate
        self._requested_port = port
        self._decoder = DatagramDecoder(cfg, selector, rref_to)
        self._settler: StreamSettler[Held] = StreamSettler()
        self._monitor = LinkMonitor(stale_after_s, lost_after_s, rate_window_s, port)
        self._fanout = FrameFanout(queue_size)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._wake_r: socket.socket | None = None  # stop() -> thread wake-up pair (start())
        self._wake_w: socket.socket | None = None
        self._sock: socket.socket | None = None
        self._allowed: frozenset[str] | None = None
        self._rref = RrefClient(self._sendto, resubscribe_s)
        self._last_frame_at: float | None = None
        self._last_tick = -math.inf
        self.started_wall: float | None = None  # time.time() at start: time_s 0 on the wall

    # ---------------------------------------------------------------- lifecycle

    @property
    def clock(self) -> str:
        return self._clock.clock

    @property
    def cfg(self) -> XPlaneConfig:
        """The map in use (with a selector still awaiting the version: the X-Plane 11 one)."""
        return self._decoder.cfg

    @property
    def refused(self) -> str | None:
        """Why the telemetry was refused as not fitting the X-Plane map (one line), or None."""
        return None if self.selector is None else self.selector.refused

    @property
    def resubscriptions(self) -> int:
        """RREF subscriptions sent after the first (the stream went silent)."""
        return max(0, self._rref.subscriptions - 1)

    @property
    def queue_overflows(self) -> int:
        """Oldest frames discarded because nobody drained the queue."""
        return self._fanout.queue_overflows

    @property
    def callback_errors(self) -> int:
        return self._fanout.callback_errors

    @property
    def port(self) -> int:
        """The bound port (the ephemeral one when constructed with port 0)."""
        return self._monitor.port

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> Listener:
        if self.running:
            return self
        self._allowed = resolve_allow_list(self.allow_from)
        sock = bind_udp(self.host, self._requested_port, self.receive_buffer_bytes, self.poll_s)
        self._sock = sock
        # stop() writes a byte here so the thread's select wakes at once instead of at the
        # next poll timeout (the stand-in opens a listener per card: 0.2 s each added up)
        self._wake_r, self._wake_w = socket.socketpair()
        self._monitor.port = sock.getsockname()[1]
        self._stop.clear()
        t0 = time.monotonic()
        self.started_wall = time.time()
        self._clock.reset(t0)
        self._decoder.reset()
        self._settler.reset()
        self._last_frame_at = None
        self._last_tick = -math.inf
        if self.gate is not None:
            self.gate.reset()
        self._monitor.started(t0)
        self._thread = threading.Thread(target=self._run, name="ftplan-listener", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        if self._thread is None:
            return
        self._stop.set()
        with contextlib.suppress(OSError):
            self._wake_w.send(b"\0")
        self._thread.join(timeout=max(2.0, 5 * self.poll_s))
        self._thread = None
        self._wake_r.close()
        self._wake_w.close()
        self._rref.unsubscribe()  # after the thread: the socket is ours alone now
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        self._monitor.stopped()

    def __enter__(self) -> Listener:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ---------------------------------------------------------------- consumers

    def subscribe(self, callback: FrameCallback) -> Callable[[], None]:
        """Call `callback(frame)` on the listener thread for every frame; returns unsubscribe."""
        return self._fanout.subscribe(callback)

    def frames(self) -> queue.Queue[Frame]:
        """The thread-safe queue of frames (bounded; the oldest go first when nobody drains)."""
        return self._fanout.queue

    def get(self, timeout: float | None = None) -> Frame | None:
        """The next frame, or None after `timeout` seconds of silence."""
        return self._fanout.get(timeout)

    def drain(self) -> list[Frame]:
        """Every frame queued so far, oldest first."""
        return self._fanout.drain()

    def link(self) -> LinkState:
        return self._monitor.state(time.monotonic())

    # ---------------------------------------------------------------- thread

    def _run(self) -> None:
        sock = self._sock
        assert sock is not None
        bufsize = self._decoder.max_datagram_bytes + 1  # one more byte reveals an oversized one
        while not self._stop.is_set():
            now = time.monotonic()
            if now - self._last_tick >= self.poll_s:
                self._last_tick = now
                self._tick(now)
            try:
                ready, _, _ = select.select([sock, self._wake_r], [], [], self.poll_s)
                if not ready or self._wake_r in ready:
                    continue  # silence (link() reports stale/lost), or stop() woke us
                data, addr = sock.recvfrom(bufsize)
            except TimeoutError:
                continue
            except OSError as e:
                if self._stop.is_set():
                    break
                # e.g. ECONNREFUSED after an RREF request to a closed port, ENOBUFS: survive.
                msg = f"socket error: {e.strerror or e}"
                log.warning(msg)
                self._monitor.socket_error(msg)
                self._stop.wait(0.05)  # no busy loop if the error repeats
                continue
            try:
                self._handle(data, addr, time.monotonic())
            except Exception:  # never let one datagram end the stream
                log.exception("telemetry datagram handling failed")
                self._monitor.drop("internal_error")

    def _handle(self, data: bytes, addr: tuple[str, int], now: float) -> None:
        self._monitor.datagram()
        if self._allowed is not None and addr[0] not in self._allowed:
            self._monitor.drop("not_allowed")
            return
        try:
            decoded = self._decoder.decode(data, addr, now)
        except PacketError as e:
            self._monitor.drop(e.reason)
            if self.refused is not None:
                self._monitor.refuse(self.refused)
            return
        if decoded is None:
            return  # our version query's reply
        frame = empty_frame()
        frame.update(decoded.channels)
        if self.gate is not None and not self._settler.settled:
            why = self.gate.out_of_bounds(frame)  # nonsense does not get to shape the stream
            if why is not None:
                self._monitor.drop(why)
                return
            self._release(*self._settler.hold((frame, now, decoded), sent_required(frame), now))
            return
        self._accept(frame, now, decoded)

    def _release(self, expected: set[str], held: list[Held]) -> None:
        """The stream's channel set is settled: judge the held frames against it, in order."""
        if not held:
            return
        assert self.gate is not None
        self.gate.expect(expected)
        for frame, now, decoded in held:
            self._accept(frame, now, decoded)

    def _accept(self, frame: Frame, now: float, decoded: Decoded) -> None:
        # before the clock and the RREF carry-forward see it: a refused frame changes nothing
        why = None if self.gate is None else self.gate.reason(frame, now)
        if why is not None:
            self._monitor.drop(why)
            return
        self._decoder.keep(decoded)
        self._last_frame_at = now
        frame["time_s"] = self._clock.stamp(now, frame["sim_time_s"])
        self._monitor.frame(frame, now, decoded.ignored)
        self._fanout.publish(frame)

    def _tick(self, now: float) -> None:
        """Version query, (re)subscription, refusal state and a sparse stream's settling,
        every poll_s on this thread."""
        if self.gate is not None and not self._settler.settled:
            self._release(*self._settler.due(now))
        sel = self.selector
        if sel is not None and sel.awaiting_version:
            target = self.rref_to or self._decoder.data_sender
            if target is not None and self._rref.query_version(target, now) > sel.timeout_s:
                sel.no_version_reply(f"{target[0]}:{target[1]}")
        elif sel is not None:
            self._rref.end_query()
        if sel is not None and sel.refused is not None:
            self._monitor.refuse(sel.refused)
        elif self.rref_to is not None and (sel is None or sel.cfg is not None):
            self._rref.keep_subscribed(self.cfg, self.rref_to, now, self._last_frame_at)

    def _sendto(self, data: bytes, to: tuple[str, int]) -> bool:
        sock = self._sock
        if sock is None:
            return False
        try:
            sock.sendto(data, to)
        except OSError as e:
            msg = f"cannot send RREF request to {to[0]}:{to[1]}: {e.strerror or e}"
            log.warning(msg)
            self._monitor.socket_error(msg)
            return False
        return True
