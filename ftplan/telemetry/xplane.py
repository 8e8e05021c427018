"""X-Plane UDP codec: DATA packets, RREF subscriptions, and the per-version channel maps
(telemetry/xpconfig.py), and the wire format's constants and units (telemetry/xpformat.py),
re-exported here so that `from ftplan.telemetry.xplane import X` stays the one import.

DATA packet (facts.md §4): b"DATA" + 1 byte (ignored) + N records of 36 bytes, each
``'<i8f'`` (index, 8 values); -999 marks an unused slot. RREF request: 413 bytes
``'<4sxii400s'`` (b"RREF", freq_hz, client index, NUL-padded dataref); freq 0 unsubscribes.
RREF response: 5-byte header then repeated ``'<if'`` (client index, value).

Every unit conversion between X-Plane's units and ftplan's internal units happens through
``UNITS`` (xpformat.py), applied by the decoding table each XPlaneConfig builds once.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterable, Mapping, Sequence

from ftplan.telemetry.channels import Frame
from ftplan.telemetry.xpconfig import (
    COMBINE,
    DEFAULT_XPLANE_CONFIG,
    DatarefMap,
    FitRules,
    SlotMap,
    XPlaneConfig,
    default_config,
    load_xplane_config,
    xplane_map,
)
from ftplan.telemetry.xpformat import (
    DATA_HEADER,
    HEADER_BYTES,
    REASONS,
    RECORD,
    RREF_HEADER,
    RREF_REQUEST,
    RREF_VALUE,
    SLOTS_PER_RECORD,
    UNITS,
    UNUSED,
    PacketError,
)

__all__ = [
    "COMBINE",
    "DATA_HEADER",
    "DEFAULT_XPLANE_CONFIG",
    "HEADER_BYTES",
    "REASONS",
    "RECORD",
    "RREF_HEADER",
    "RREF_REQUEST",
    "RREF_VALUE",
    "SLOTS_PER_RECORD",
    "UNITS",
    "UNUSED",
    "DatarefMap",
    "FitRules",
    "PacketError",
    "SlotMap",
    "XPlaneConfig",
    "decode_data",
    "decode_frame",
    "decode_rref",
    "default_config",
    "encode_data",
    "encode_frame",
    "encode_rref_request",
    "encode_rref_response",
    "frame_from_records",
    "frame_from_rref",
    "load_xplane_config",
    "rref_requests",
    "xplane_map",
]


# --------------------------------------------------------------------------- DATA packets


def encode_data(records: Mapping[int, Sequence[float]], tag: bytes = b"*") -> bytes:
    """A DATA packet from {index: up to 8 values}; missing slots are sent as -999."""
    out = [DATA_HEADER + tag[:1]]
    for index, values in records.items():
        vals = list(values)
        if len(vals) > SLOTS_PER_RECORD:
            raise ValueError(f"record {index}: {len(vals)} values, at most 8")
        vals += [UNUSED] * (SLOTS_PER_RECORD - len(vals))
        out.append(RECORD.pack(index, *vals))
    return b"".join(out)


def _body_bytes(
    packet: bytes, header: bytes, item: struct.Struct, kind: str, max_bytes: int
) -> int:
    """Length of the item area after the 5-byte header, or PacketError(reason) when the
    datagram is oversized, truncated, of another type, empty or not whole items."""
    n = len(packet)
    if n > max_bytes:
        raise PacketError("oversized", f"{n} bytes > {max_bytes}")
    if n < HEADER_BYTES:
        raise PacketError("truncated", f"{n} bytes")
    if packet[:4] != header:
        raise PacketError("bad_header", repr(bytes(packet[:4])))
    body = n - HEADER_BYTES
    if body == 0:
        raise PacketError("truncated", f"no {kind}s")
    if body % item.size:
        raise PacketError("bad_length", f"{kind} area {body} bytes, not a multiple of {item.size}")
    return body


def decode_data(packet: bytes, max_bytes: int = 9221) -> dict[int, tuple[float, ...]]:
    """{index: 8 values} from a DATA packet, or PacketError(reason)."""
    body = _body_bytes(packet, DATA_HEADER, RECORD, "record", max_bytes)
    flat = _records_struct(body // RECORD.size).unpack_from(packet, HEADER_BYTES)
    records: dict[int, tuple[float, ...]] = {}
    for k in range(0, len(flat), 9):
        index, values = flat[k], flat[k + 1 : k + 9]
        # NaN or inf anywhere makes the sum non-finite (float32 values cannot overflow a double).
        if not math.isfinite(sum(values)):
            raise PacketError("non_finite", f"record {index}")
        if index in records:
            raise PacketError("duplicate_index", f"record {index}")
        records[index] = values
    return records


_RECORDS_STRUCTS: dict[int, struct.Struct] = {}


def _records_struct(n: int) -> struct.Struct:
    """One struct for n records: a single unpack call instead of n (the listener's hot path)."""
    st = _RECORDS_STRUCTS.get(n)
    if st is None:
        st = _RECORDS_STRUCTS[n] = struct.Struct("<" + "i8f" * n)
    return st


def encode_frame(frame: Mapping[str, float], cfg: XPlaneConfig | None = None) -> bytes:
    """One DATA packet carrying every mapped channel of `frame` (inverse of decode_frame).

    Channels that are missing or NaN are sent as -999 (unused); a summed channel goes in its
    first slot, an averaged one in all its slots. Records with no value at all are left out.
    ``time_s`` is never sent: the receiver stamps it.
    """
    cfg = cfg or default_config()
    records: dict[int, list[float]] = {}
    for index, maps in cfg.data.items():
        vals = [UNUSED] * SLOTS_PER_RECORD
        for m in maps:
            v = frame.get(m.channel, math.nan)
            if v is not None and math.isfinite(v):
                for s in m.slots if m.combine == "mean" else m.slots[:1]:
                    vals[s] = v / m.factor
        if any(v != UNUSED for v in vals):
            records[index] = vals
    return encode_data(records)


def decode_frame(packet: bytes, cfg: XPlaneConfig | None = None) -> tuple[Frame, tuple[int, ...]]:
    """(channels present in the packet, record indices the map does not know).

    A packet none of whose records is in the map raises PacketError("unknown_index"); extra
    rows the user ticked on X-Plane's Data Output screen are reported, not fatal. Channels
    whose slots are all -999 are absent from the result (the listener fills NaN).
    """
    cfg = cfg or default_config()
    return frame_from_records(decode_data(packet, cfg.max_datagram_bytes), cfg)


def frame_from_records(
    records: Mapping[int, Sequence[float]], cfg: XPlaneConfig
) -> tuple[Frame, tuple[int, ...]]:
    """decode_frame's second half: channels from already unpacked DATA records."""
    frame: Frame = {}
    unknown: list[int] = []
    table = cfg._decode_table  # type: ignore[attr-defined]
    for index, values in records.items():
        maps = table.get(index)
        if maps is None:
            unknown.append(index)
            continue
        for channel, slots, factor, mean in maps:
            total, sent = 0.0, 0
            for s in slots:
                v = values[s]
                if v != UNUSED:
                    total += v
                    sent += 1
            if sent:
                frame[channel] = (total / sent if mean else total) * factor
    if len(unknown) == len(records):
        raise PacketError("unknown_index", "records " + ",".join(map(str, unknown)))
    return frame, tuple(unknown)


# --------------------------------------------------------------------------- RREF


def encode_rref_request(dataref: str, freq_hz: int, index: int) -> bytes:
    """A 413-byte RREF subscription request; freq_hz 0 unsubscribes."""
    name = dataref.encode("ascii")
    if not 0 < len(name) < 400:
        raise ValueError("dataref must be 1..399 ASCII characters")
    return RREF_REQUEST.pack(RREF_HEADER, freq_hz, index, name)


def rref_requests(cfg: XPlaneConfig | None = None, freq_hz: int | None = None) -> list[bytes]:
    """Subscription requests for every dataref of the config (client index = list position)."""
    cfg = cfg or default_config()
    freq = cfg.rref_freq_hz if freq_hz is None else freq_hz
    return [encode_rref_request(d.dataref, freq, i) for i, d in enumerate(cfg.rref)]


def encode_rref_response(values: Mapping[int, float] | Iterable[tuple[int, float]]) -> bytes:
    """An RREF response as X-Plane sends it (used by tests and senders)."""
    items = values.items() if isinstance(values, Mapping) else values
    return RREF_HEADER + b"," + b"".join(RREF_VALUE.pack(i, v) for i, v in items)


def decode_rref(packet: bytes, max_bytes: int = 9221) -> dict[int, float]:
    """{client index: value} from an RREF response, or PacketError(reason)."""
    _body_bytes(packet, RREF_HEADER, RREF_VALUE, "value", max_bytes)
    out: dict[int, float] = {}
    for index, value in RREF_VALUE.iter_unpack(memoryview(packet)[HEADER_BYTES:]):
        if not math.isfinite(value):
            raise PacketError("non_finite", f"index {index}")
        out[index] = value
    return out


def frame_from_rref(
    values: Mapping[int, float], cfg: XPlaneConfig | None = None
) -> tuple[Frame, tuple[int, ...]]:
    """Channels from RREF values (summing or averaging datarefs that feed one channel), unknown
    indices. `values` may hold the latest value of every index so far (RREF sends each dataref
    on its own schedule).

    qbar has no dataref: when rho and true airspeed are both present it is 0.5*rho*V^2.
    """
    cfg = cfg or default_config()
    frame: Frame = {}
    counts: dict[str, int] = {}
    unknown: list[int] = []
    for index, value in values.items():
        if not 0 <= index < len(cfg.rref):
            unknown.append(index)
            continue
        d = cfg.rref[index]
        frame[d.channel] = frame.get(d.channel, 0.0) + value * d.factor
        if d.combine == "mean":
            counts[d.channel] = counts.get(d.channel, 0) + 1
    for channel, n in counts.items():
        frame[channel] /= n
    if values and len(unknown) == len(values):
        raise PacketError("unknown_index", "indices " + ",".join(map(str, unknown)))
    if "qbar_psf" not in frame and "rho_slugft3" in frame and "vtrue_fps" in frame:
        frame["qbar_psf"] = 0.5 * frame["rho_slugft3"] * frame["vtrue_fps"] ** 2
    return frame, tuple(unknown)
