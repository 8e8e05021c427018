"""X-Plane UDP wire format: packet headers and record layouts, the reasons a datagram is
rejected, and every unit conversion between X-Plane's units and ftplan's (``UNITS``, factors
built from ftplan/atmosphere.py constants). The codec is telemetry/xplane.py.
"""

from __future__ import annotations

import struct

from ftplan.core import atmosphere as atm
from ftplan.core.errors import FtplanError

DATA_HEADER = b"DATA"
RREF_HEADER = b"RREF"
HEADER_BYTES = 5  # 4-byte tag + 1 byte X-Plane fills with '*', '@', ',' or 0 depending on version
UNUSED = -999.0
RECORD = struct.Struct("<i8f")
RREF_REQUEST = struct.Struct("<4sxii400s")
RREF_VALUE = struct.Struct("<if")
SLOTS_PER_RECORD = 8

# Machine-readable reasons a packet is rejected (the listener counts drops by these).
REASONS = (
    "truncated",  # shorter than a header, or a header and no records
    "bad_header",  # not b"DATA" (or b"RREF" where RREF is accepted)
    "bad_length",  # record area not a multiple of the record size
    "non_finite",  # a NaN or inf value
    "unknown_index",  # no record (or RREF index) maps to a channel
    "duplicate_index",  # the same record index twice in one packet
    "oversized",  # longer than max_datagram_bytes
    "unknown_row",  # a DATA row the chosen X-Plane version does not have (one datagram)
    "map_misfit",  # one DATA datagram breaking another of the map's fit rules (xpversion.py)
    "map_mismatch",  # the map is refused: sustained evidence of the other version (xpversion.py)
    "awaiting_version",  # --xplane auto: the simulator has not said its version yet
    "rref_unsubscribed",  # RREF values nobody subscribed to (a stray or hostile sender)
)

_SEA_LEVEL_RHO = float(atm.density_slugft3(0.0))  # ISA, slug/ft^3: X-Plane's density ratio base
_LBF_PER_N = atm.LB_PER_KG / 9.80665  # 1 N = 1 kg m/s^2; 1 lbf = 1 lb * g0

# X-Plane unit -> factor to ftplan's internal unit (value_internal = value_xplane * factor).
UNITS: dict[str, float] = {
    "-": 1.0,
    "g": 1.0,
    "s": 1.0,
    "ft": 1.0,
    "m": atm.FT_PER_M,
    "kt": atm.FPS_PER_KT,
    "ft/s": 1.0,
    "m/s": atm.FT_PER_M,
    "deg": atm.DEG,
    "rad": 1.0,
    "deg/s": atm.DEG,
    "rad/s": 1.0,
    "psf": 1.0,
    "Pa": atm.PSF_PER_PA,
    "slug/ft^3": 1.0,
    "kg/m^3": atm.SLUGFT3_PER_KGM3,
    "density_ratio": _SEA_LEVEL_RHO,
    "lb/s": 1.0,
    "lb/h": 1.0 / 3600.0,
    "kg/s": atm.LB_PER_KG,
    "kg/h": atm.LB_PER_KG / 3600.0,
    "lb": 1.0,
    "kg": atm.LB_PER_KG,
    "ft-lb": 1.0,
    "lbf*ft": 1.0,
    "N*m": _LBF_PER_N * atm.FT_PER_M,
}


class PacketError(FtplanError):
    """A datagram that is not a usable X-Plane packet; ``reason`` is one of REASONS."""

    def __init__(self, reason: str, detail: str = "") -> None:
        self.reason = reason
        super().__init__(f"bad X-Plane packet: {reason}" + (f" ({detail})" if detail else ""))
