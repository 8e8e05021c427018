"""X-Plane's BECN beacon: find the simulator on the LAN for `ftplan fly --rref auto`.

X-Plane (10.40 and later) multicasts a "BECN" datagram about once a second to 239.255.1.1,
port 49707. Layout, little-endian (Avacee/XPlane-Wireshark-Dissector-C packet-xplane.c, and a
public Python client of the beacon; read for facts): b"BECN\\0", then uint8 beacon major
version (1), uint8 minor (2), int32 application host id (1 = X-Plane, 2 = Plane Maker), int32
X-Plane version (e.g. 120100), uint32 role (1 master, 2 external visual, 3 IOS), uint16 the
port X-Plane receives on (49000), the computer name NUL-terminated, and (beacon 1.2) uint16
the RakNet port.
"""

from __future__ import annotations

import contextlib
import socket
import struct
import time
from dataclasses import dataclass

from ftplan.core.errors import FtplanError

BEACON_GROUP = "239.255.1.1"
BEACON_PORT = 49707
HEADER = b"BECN\x00"
FIXED = struct.Struct("<BBiiIH")
HOST_XPLANE = 1
ROLE_MASTER = 1


class BeaconError(FtplanError):
    """No X-Plane beacon (or the beacon port cannot be opened)."""


@dataclass(frozen=True)
class Beacon:
    host: str  # where the beacon came from: X-Plane's address
    port: int  # X-Plane's UDP receive port (RREF requests go there)
    version: int  # e.g. 120100
    role: int
    name: str


def encode_beacon(version: int, port: int = 49000, name: str = "xplane", role: int = 1) -> bytes:
    """A beacon as X-Plane sends it (for tests and fakes)."""
    body = FIXED.pack(1, 2, HOST_XPLANE, version, role, port)
    return HEADER + body + name.encode() + b"\x00" + struct.pack("<H", 0)


def parse_beacon(data: bytes, host: str) -> Beacon | None:
    """The beacon in a datagram, or None when it is not an X-Plane master's beacon."""
    if not data.startswith(HEADER) or len(data) < len(HEADER) + FIXED.size:
        return None
    major, _minor, app, version, role, port = FIXED.unpack_from(data, len(HEADER))
    if major != 1 or app != HOST_XPLANE or role != ROLE_MASTER or port == 0:
        return None  # Plane Maker, an external visual or IOS: not the one flying
    name = data[len(HEADER) + FIXED.size :].split(b"\x00", 1)[0]
    return Beacon(host, port, version, role, name.decode("utf-8", "replace"))


def find_xplane(
    timeout_s: float = 5.0,
    port: int = BEACON_PORT,
    group: str | None = BEACON_GROUP,
    bind: str = "",
) -> Beacon:
    """Wait up to timeout_s for an X-Plane master's beacon. group=None does not join the
    multicast group (tests send the beacon by unicast to `port` on loopback)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    with contextlib.closing(sock):
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # X-Plane tools share it
        try:
            sock.bind((bind, port))
            if group is not None:
                mreq = struct.pack("=4sl", socket.inet_aton(group), socket.INADDR_ANY)
                sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
        except OSError as e:
            raise BeaconError(
                f"cannot listen for the X-Plane beacon on UDP {port}: {e.strerror or e}; "
                "give --rref HOST[:PORT] instead"
            ) from None
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            sock.settimeout(left)
            try:
                data, addr = sock.recvfrom(2048)
            except TimeoutError:
                break
            except OSError:
                continue
            beacon = parse_beacon(data, addr[0])
            if beacon is not None:
                return beacon
    raise BeaconError(
        f"no X-Plane beacon on UDP {port} in {timeout_s:g} s (is X-Plane running on this "
        "network?); give --rref HOST[:PORT] instead"
    )
