"""UDP listener: X-Plane DATA (or RREF) datagrams in, timestamped frames out.

One background thread reads the socket with a timeout, so a silent simulator never hangs
it; bad datagrams are dropped and counted by reason; socket errors are logged and survived.
Frames go to subscribed callbacks (called on the listener thread) and to a bounded queue.

``time_s`` is the receive time on a monotonic clock, relative to ``start()``. With
``clock="sender"`` it follows the sender's ``sim_time_s`` instead (a stand-in running faster
than real time keeps its true time steps), re-anchored if the sender's clock jumps back.

With a ``MapSelector`` (``--xplane 11|12|auto``) every DATA packet is checked against the
chosen X-Plane version's map and a misfit is refused, never published; in auto mode the
version is asked over RREF first (telemetry/xpversion.py, telemetry/rref.py).
"""

from __future__ import annotations

import contextlib
import errno
import logging
import math
import queue
import select
import socket
import threading
import time
from collections.abc import Callable, Iterable

from ftplan.core.errors import FtplanError
from ftplan.telemetry.channels import Frame, empty_frame
from ftplan.telemetry.link import LinkMonitor, LinkState
from ftplan.telemetry.plausibility import PlausibilityGate
from ftplan.telemetry.rref import RrefClient
from ftplan.telemetry.xplane import (
    DATA_HEADER,
    RREF_HEADER,
    PacketError,
    XPlaneConfig,
    decode_data,
    decode_rref,
    default_config,
    frame_from_records,
    frame_from_rref,
)
from ftplan.telemetry.xpversion import VERSION_INDEX, MapSelector

log = logging.getLogger("ftplan.telemetry")

DEFAULT_PORT = 49003
FrameCallback = Callable[[Frame], None]


class ListenerError(FtplanError):
    """The listener cannot start (port in use, bad address, unknown allow-list host)."""


class Listener:
    """Receive X-Plane telemetry on host:port; see the module docstring.

    allow_from: sender IPs (or host names, resolved at start) accepted; others are dropped as
    "not_allowed" (None or empty: any sender). rref_to: (host, port) of X-Plane to subscribe
    to the config's datarefs on start, again while the stream is silent, and unsubscribe on
    stop; without it the listener waits for DATA output, and RREF telemetry is dropped as
    "rref_unsubscribed" (nobody asked for it: a stray or hostile sender; the version reply
    to our own query still counts). selector: the `--xplane` choice (checks DATA against the
    version's map; cfg is then the selector's map). gate: frames it finds implausible are
    dropped and counted by its reason (``implausible_<channel>``); None: no physical check.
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
        if clock not in ("receive", "sender"):
            raise ValueError("clock must be 'receive' or 'sender'")
        self.host = host
        self._cfg = cfg or default_config()
        self.selector = selector
        # An empty list (a CLI option given no value) means no restriction, not "nobody".
        self.allow_from = tuple(allow_from or ()) or None
        self.clock = clock
        self.rref_to = rref_to
        self.poll_s = poll_s
        self.receive_buffer_bytes = receive_buffer_bytes
        self.gate = gate
        self._requested_port = port
        self._monitor = LinkMonitor(stale_after_s, lost_after_s, rate_window_s, port)
        self._queue: queue.Queue[Frame] = queue.Queue(maxsize=queue_size)
        self._callbacks: tuple[FrameCallback, ...] = ()
        self._cb_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._wake_r: socket.socket | None = None  # stop() -> thread wake-up pair (start())
        self._wake_w: socket.socket | None = None
        self._sock: socket.socket | None = None
        self._allowed: frozenset[str] | None = None
        self._t0 = 0.0
        self._sender_offset: float | None = None
        self._last_sender_t = -math.inf
        self._last = (0.0, 0.0)  # (time_s, monotonic receive time) of the last frame
        self._rref_values: dict[int, float] = {}  # latest value of every subscribed index
        self._rref = RrefClient(self._sendto, resubscribe_s)
        self._data_sender: tuple[str, int] | None = None  # where DATA comes from (version query)
        self._last_frame_at: float | None = None
        self._last_tick = -math.inf
        self.queue_overflows = 0  # oldest frames discarded because nobody drained the queue
        self.callback_errors = 0
        self.started_wall: float | None = None  # time.time() at start: time_s 0 on the wall

    # ---------------------------------------------------------------- lifecycle

    @property
    def cfg(self) -> XPlaneConfig:
        """The map in use (with a selector still awaiting the version: the X-Plane 11 one)."""
        if self.selector is not None:
            return self.selector.cfg or self.selector.maps[11]
        return self._cfg

    @property
    def refused(self) -> str | None:
        """Why the telemetry was refused as not fitting the X-Plane map (one line), or None."""
        return None if self.selector is None else self.selector.refused

    @property
    def resubscriptions(self) -> int:
        """RREF subscriptions sent after the first (the stream went silent)."""
        return max(0, self._rref.subscriptions - 1)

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
        self._allowed = self._resolve_allow_list()
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        with contextlib.suppress(OSError):  # a smaller kernel limit only means less headroom
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, self.receive_buffer_bytes)
        try:
            sock.bind((self.host, self._requested_port))
        except OverflowError:  # Python checks the range itself, before the OS sees it
            sock.close()
            raise ListenerError(
                f"UDP port {self._requested_port}: not a port number (0-65535)"
            ) from None
        except OSError as e:
            sock.close()
            where = f"UDP port {self._requested_port} on {self.host}"
            if e.errno == errno.EADDRINUSE:
                raise ListenerError(
                    f"{where} is already in use (another ftplan or X-Plane client?): "
                    "stop it or choose another port with --port"
                ) from None
            raise ListenerError(f"cannot listen on {where}: {e.strerror or e}") from None
        sock.settimeout(self.poll_s)
        self._sock = sock
        # stop() writes a byte here so the thread's select wakes at once instead of at the
        # next poll timeout (the stand-in opens a listener per card: 0.2 s each added up)
        self._wake_r, self._wake_w = socket.socketpair()
        self._monitor.port = sock.getsockname()[1]
        self._stop.clear()
        self._t0 = time.monotonic()
        self.started_wall = time.time()
        self._sender_offset = None
        self._last_sender_t = -math.inf
        self._rref_values = {}
        self._last_frame_at = None
        self._last_tick = -math.inf
        if self.gate is not None:
            self.gate.reset()
        self._monitor.started(self._t0)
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
        with self._cb_lock:
            self._callbacks = (*self._callbacks, callback)

        def unsubscribe() -> None:
            with self._cb_lock:
                self._callbacks = tuple(c for c in self._callbacks if c is not callback)

        return unsubscribe

    def frames(self) -> queue.Queue[Frame]:
        """The thread-safe queue of frames (bounded; the oldest go first when nobody drains)."""
        return self._queue

    def get(self, timeout: float | None = None) -> Frame | None:
        """The next frame, or None after `timeout` seconds of silence."""
        try:
            return self._queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def drain(self) -> list[Frame]:
        """Every frame queued so far, oldest first."""
        out: list[Frame] = []
        while True:
            try:
                out.append(self._queue.get_nowait())
            except queue.Empty:
                return out

    def link(self) -> LinkState:
        return self._monitor.state(time.monotonic())

    # ---------------------------------------------------------------- thread

    def _resolve_allow_list(self) -> frozenset[str] | None:
        if self.allow_from is None:
            return None
        ips = set()
        for host in self.allow_from:
            try:
                ips.add(socket.gethostbyname(host))
            except OSError:
                raise ListenerError(f"allow-from host {host!r} does not resolve") from None
        return frozenset(ips)

    def _run(self) -> None:
        sock = self._sock
        assert sock is not None
        max_bytes = self.cfg.max_datagram_bytes
        if self.selector is not None:
            max_bytes = self.selector.max_datagram_bytes
        bufsize = max_bytes + 1  # one more byte reveals an oversized datagram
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
        sel = self.selector
        rref_values = None
        try:
            if data[:4] == RREF_HEADER:
                values = decode_rref(data, self.cfg.max_datagram_bytes)
                if VERSION_INDEX in values and sel is not None:
                    version = values.pop(VERSION_INDEX)
                    asked = self.rref_to or self._data_sender
                    if asked is not None and addr[0] == asked[0]:  # only from whom we asked
                        sel.on_version(version)
                if not values:
                    return  # only the version reply: not telemetry
                if self.rref_to is None:
                    self._monitor.drop("rref_unsubscribed")
                    return
                if sel is not None and sel.refused is not None:
                    raise PacketError("map_mismatch", sel.refused)
                if sel is not None and sel.cfg is None:
                    raise PacketError("awaiting_version")
                # RREF sends each dataref on its own schedule: carry the latest values forward
                # (per index, so averaged datarefs stay averaged), kept once the frame is.
                rref_values = {**self._rref_values, **values}
                decoded, ignored = frame_from_rref(rref_values, self.cfg)
            elif data[:4] == DATA_HEADER or len(data) < 4:
                records = decode_data(data, self.cfg.max_datagram_bytes)
                if sel is not None and sel.awaiting_version:
                    sel.settle_from_rows(records)
                    if sel.cfg is None:
                        self._data_sender = (addr[0], sel.command_port)
                        raise PacketError("awaiting_version")
                try:
                    decoded, ignored = frame_from_records(records, self.cfg)
                except PacketError:
                    if sel is not None:  # rows of another version say more than "unknown"
                        sel.check(records, {})
                    raise
                if sel is not None:
                    sel.check(records, decoded)
            else:
                raise PacketError("bad_header")
        except PacketError as e:
            self._monitor.drop(e.reason)
            if sel is not None and sel.refused is not None:
                self._monitor.refuse(sel.refused)
            return
        frame = empty_frame()
        frame.update(decoded)
        # before the clock and the RREF carry-forward see it: a refused frame changes nothing
        why = None if self.gate is None else self.gate.reason(frame, now)
        if why is not None:
            self._monitor.drop(why)
            return
        if rref_values is not None:
            self._rref_values = rref_values
        self._last_frame_at = now
        frame["time_s"] = self._timestamp(now, frame["sim_time_s"])
        self._monitor.frame(frame, now, ignored)
        self._publish(frame)

    def _timestamp(self, now: float, sender_t: float) -> float:
        t = now - self._t0
        if self.clock != "sender" or not math.isfinite(sender_t):
            self._last = (t, now)
            return t
        if self._sender_offset is None:
            self._sender_offset = t - sender_t  # first frame: sender time 0 at its arrival
        elif sender_t < self._last_sender_t:
            # The sender restarted its clock: continue from the last stamp, never step back.
            last_t, last_now = self._last
            self._sender_offset = last_t + (now - last_now) - sender_t
        self._last_sender_t = sender_t
        stamp = sender_t + self._sender_offset
        self._last = (stamp, now)
        return stamp

    def _publish(self, frame: Frame) -> None:
        for cb in self._callbacks:
            try:
                cb(frame)
            except Exception:  # a consumer's bug must not stop the telemetry
                self.callback_errors += 1
                log.exception("telemetry callback failed")
        while True:
            try:
                self._queue.put_nowait(frame)
                return
            except queue.Full:
                try:
                    self._queue.get_nowait()
                    self.queue_overflows += 1
                except queue.Empty:
                    pass

    def _tick(self, now: float) -> None:
        """Version query, (re)subscription and refusal state, every poll_s on this thread."""
        sel = self.selector
        if sel is not None and sel.awaiting_version:
            target = self.rref_to or self._data_sender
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


def open_to_all_warning(host: str, allow_from: Iterable[str] | None) -> str | None:
    """The console warning for a listener any host on the network can feed, else None."""
    if host not in ("0.0.0.0", "", "::") or allow_from:
        return None
    return (
        f"listening on all interfaces ({host or '0.0.0.0'}) and accepting any sender: restrict "
        "it with --allow-from X-PLANE-IP (or --host 127.0.0.1 when X-Plane runs here)"
    )
