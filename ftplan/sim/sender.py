"""XPlaneSender: what X-Plane's Data Output does, one DATA datagram per telemetry frame over UDP.

Packets are built by the telemetry codec (ftplan.telemetry.xplane.encode_frame) with the same
channel map the listener decodes with, so the stand-in exercises the real X-Plane path even
in batch runs (over loopback).
"""

from __future__ import annotations

import socket
from collections.abc import Mapping

from ftplan.core.errors import FtplanError
from ftplan.telemetry.xplane import XPlaneConfig, default_config, encode_frame


class SenderError(FtplanError):
    """The UDP destination cannot be used (unknown host, no route)."""


class XPlaneSender:
    """Send frames as X-Plane DATA packets to host:port. Use as a context manager or close()."""

    def __init__(self, host: str, port: int, cfg: XPlaneConfig | None = None) -> None:
        self.cfg = cfg if cfg is not None else default_config()
        if not 0 < int(port) <= 65535:  # getaddrinfo takes 99999 and the packets go nowhere
            raise SenderError(f"cannot send telemetry to {host}:{port}: not a port (1-65535)")
        try:
            infos = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)
        except (socket.gaierror, OverflowError) as e:
            raise SenderError(f"cannot send telemetry to {host}:{port}: {e}") from None
        family, _, _, _, self.address = infos[0]
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        self.sent = 0  # datagrams handed to the network
        self.errors = 0  # datagrams the OS refused (e.g. nobody listening yet on loopback)

    def send(self, frame: Mapping[str, float]) -> None:
        """Encode one frame and send it; a refused datagram is counted, not raised (UDP)."""
        packet = encode_frame(frame, self.cfg)
        try:
            self.sock.sendto(packet, self.address)
        except OSError:
            self.errors += 1
            return
        self.sent += 1

    __call__ = send  # a sender is itself a `send(frame)` callback for StandIn legs

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> XPlaneSender:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
