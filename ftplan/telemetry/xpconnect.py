"""How `ftplan fly --source xplane` reaches X-Plane: the version choice and the RREF target.

``--xplane 11|12|auto`` becomes a MapSelector; ``--rref HOST[:PORT]`` an address (port 49000,
X-Plane's receive port, when not given); ``--rref auto`` waits for X-Plane's BECN beacon, which
also says the version. Problems are one-line FtplanErrors.
"""

from __future__ import annotations

from ftplan.core.errors import FtplanError
from ftplan.telemetry.beacon import find_xplane
from ftplan.telemetry.xpversion import MapSelector

XPLANE_RECEIVE_PORT = 49000


def parse_host_port(text: str, default_port: int = XPLANE_RECEIVE_PORT) -> tuple[str, int]:
    """("10.0.0.5", 49000) from "10.0.0.5" or "10.0.0.5:49000"."""
    host, sep, port_text = text.strip().rpartition(":")
    if not sep:
        host, port_text = text.strip(), str(default_port)
    if not host:
        raise FtplanError(f"--rref: {text!r} has no host (HOST or HOST:PORT, or auto)")
    try:
        port = int(port_text)
    except ValueError:
        port = -1
    if not 0 < port < 65536:
        raise FtplanError(f"--rref: {text!r}: {port_text!r} is not a UDP port (1-65535)")
    return host, port


def connect(
    xplane: str, rref: str | None, aircraft: str | None, beacon_timeout_s: float = 5.0
) -> tuple[MapSelector, tuple[str, int] | None]:
    """The map selector and where to send RREF subscriptions (None: wait for DATA output)."""
    selector = MapSelector(xplane, aircraft)
    if rref is None:
        return selector, None
    if rref.strip().lower() == "auto":
        beacon = find_xplane(beacon_timeout_s)
        selector.on_version(beacon.version)
        return selector, (beacon.host, beacon.port)
    return selector, parse_host_port(rref)


def map_notes(selector: MapSelector, rref: bool) -> list[str]:
    """Lines to print once the map is known: which map, and what in it is unconfirmed."""
    cfg = selector.cfg
    if cfg is None:
        return []
    head = f"X-Plane {cfg.version} map {cfg.source} (aircraft block {cfg.aircraft or 'default'})"
    kind = "rref" if rref else "data"
    how = [selector.note] if selector.note else []  # auto without a version reply
    return [head, *how] + [f"unconfirmed: {n}" for n in cfg.unconfirmed.get(kind, ())]
