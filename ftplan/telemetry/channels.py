"""The telemetry channel schema: names and internal units of every value in a frame.

A frame is a ``dict[str, float]`` keyed by these channel names, in internal units
(see ftplan/atmosphere.py). ``time_s`` is stamped by the receiver (seconds since the
listener started, monotonic clock); optional channels are NaN when the source does not
send them. ``cm_true`` is ground truth from the JSBSim stand-in, for evaluation only:
it must never reach the planner or the GP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Channel:
    name: str
    unit: str
    description: str
    required: bool = True


CHANNELS: tuple[Channel, ...] = (
    Channel("time_s", "s", "receive time since the listener started (monotonic)"),
    Channel("mach", "-", "Mach number"),
    Channel("rho_slugft3", "slug/ft^3", "air density"),
    Channel("qbar_psf", "psf", "dynamic pressure"),
    Channel("p_rads", "rad/s", "roll rate P (body)"),
    Channel("q_rads", "rad/s", "pitch rate Q (body)"),
    Channel("r_rads", "rad/s", "yaw rate R (body)"),
    Channel("alpha_rad", "rad", "angle of attack"),
    Channel("de_rad", "rad", "stabilator deflection, + trailing edge down"),
    Channel("nz_g", "g", "normal load factor, +1 in level flight"),
    Channel("vtrue_fps", "ft/s", "true airspeed"),
    Channel("alt_ft", "ft", "altitude above mean sea level"),
    Channel("fuel_flow_pps", "lb/s", "total fuel flow, all engines"),
    Channel("fuel_lb", "lb", "total fuel on board"),
    Channel("m_pitch_lbft", "lbf*ft", "aerodynamic pitch moment (NaN when not sent)", False),
    Channel("cm_true", "-", "true Cm from the stand-in (truth only, NaN otherwise)", False),
    Channel("throttle", "-", "throttle lever position 0..1", False),
    # The sender's own clock: lets a faster-than-real-time stand-in keep true time steps.
    Channel("sim_time_s", "s", "sender's simulation time (NaN when not sent)", False),
)

CHANNEL_NAMES: tuple[str, ...] = tuple(c.name for c in CHANNELS)
BY_NAME: dict[str, Channel] = {c.name: c for c in CHANNELS}
REQUIRED_CHANNELS: tuple[str, ...] = tuple(c.name for c in CHANNELS if c.required)
OPTIONAL_CHANNELS: tuple[str, ...] = tuple(c.name for c in CHANNELS if not c.required)

# Ground truth from the stand-in: recorded for evaluation, never fed to the planner.
TRUTH_CHANNELS: tuple[str, ...] = ("cm_true",)

Frame = dict[str, float]


def empty_frame() -> Frame:
    """A frame with every channel NaN (unsent)."""
    return {name: math.nan for name in CHANNEL_NAMES}


def without_truth(frame: Frame) -> Frame:
    """A copy of the frame with the truth channels removed (what the planner may see)."""
    return {k: v for k, v in frame.items() if k not in TRUTH_CHANNELS}
