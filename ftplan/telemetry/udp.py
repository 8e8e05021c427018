"""The listener's UDP socket: binding it with one-line errors, the sender allow-list, and the
warning for a port anyone on the network can feed."""

from __future__ import annotations

import contextlib
import errno
import socket
from collections.abc import Iterable

from ftplan.core.errors import FtplanError


class ListenerError(FtplanError):
    """The listener cannot start (port in use, bad address, unknown allow-list host)."""


def bind_udp(host: str, port: int, receive_buffer_bytes: int, poll_s: float) -> socket.socket:
    """A UDP socket bound to host:port with a receive timeout of poll_s; ListenerError (one
    line naming the port and the fix) when it cannot be bound."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    with contextlib.suppress(OSError):  # a smaller kernel limit only means less headroom
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, receive_buffer_bytes)
    try:
        sock.bind((host, port))
    except OverflowError:  # Python checks the range itself, before the OS sees it
        sock.close()
        raise ListenerError(f"UDP port {port}: not a port number (0-65535)") from None
    except OSError as e:
        sock.close()
        where = f"UDP port {port} on {host}"
        if e.errno == errno.EADDRINUSE:
            raise ListenerError(
                f"{where} is already in use (another ftplan or X-Plane client?): "
                "stop it or choose another port with --port"
            ) from None
        raise ListenerError(f"cannot listen on {where}: {e.strerror or e}") from None
    sock.settimeout(poll_s)
    return sock


def resolve_allow_list(hosts: Iterable[str] | None) -> frozenset[str] | None:
    """The allowed senders' IPs (host names resolved now), or None for any sender."""
    if hosts is None:
        return None
    ips = set()
    for host in hosts:
        try:
            ips.add(socket.gethostbyname(host))
        except OSError:
            raise ListenerError(f"allow-from host {host!r} does not resolve") from None
    return frozenset(ips)


def open_to_all_warning(host: str, allow_from: Iterable[str] | None) -> str | None:
    """The console warning for a listener any host on the network can feed, else None."""
    if host not in ("0.0.0.0", "", "::") or allow_from:
        return None
    return (
        f"listening on all interfaces ({host or '0.0.0.0'}) and accepting any sender: restrict "
        "it with --allow-from X-PLANE-IP (or --host 127.0.0.1 when X-Plane runs here)"
    )
