"""Telemetry: channel schema, X-Plane UDP codec, UDP listener, link state, durable recorder."""

from ftplan.telemetry.channels import CHANNEL_NAMES, CHANNELS, TRUTH_CHANNELS, Channel, Frame
from ftplan.telemetry.link import LinkState
from ftplan.telemetry.listener import Listener, ListenerError
from ftplan.telemetry.recorder import (
    Recorder,
    RecordingError,
    Telemetry,
    find_gaps,
    gap_summary,
    read_telemetry,
)
from ftplan.telemetry.xplane import (
    PacketError,
    XPlaneConfig,
    decode_frame,
    default_config,
    encode_frame,
    load_xplane_config,
)

__all__ = [
    "CHANNELS",
    "CHANNEL_NAMES",
    "TRUTH_CHANNELS",
    "Channel",
    "Frame",
    "LinkState",
    "Listener",
    "ListenerError",
    "PacketError",
    "Recorder",
    "RecordingError",
    "Telemetry",
    "XPlaneConfig",
    "decode_frame",
    "default_config",
    "encode_frame",
    "find_gaps",
    "gap_summary",
    "load_xplane_config",
    "read_telemetry",
]
