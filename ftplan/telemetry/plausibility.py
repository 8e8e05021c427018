"""Plausibility gate: a well-formed frame with physically impossible values is not flight data.

The codec accepts any finite float; a packet with a mapped index and random floats decodes
to Mach 5.8e34 and Nz 2.7e38. This gate bounds every channel by the aircraft config (load
limits with a margin, the Mach/altitude envelope with a margin, stabilator travel, tank
capacity, body rates, alpha) and refuses fuel that goes up (or falls faster than any engine
burns), and a frame that lacks required channels the stream's accepted frames carry
(``incomplete_frame``: a stray packet with a single record decodes to plausible numbers).
It runs in the listener (a refused frame is dropped and counted by that reason) and again,
row by row, on a recording at ingest. NaN means "not sent" and passes the bounds.

The margins are wide on purpose: a pilot may overstress the aircraft or leave the envelope,
and that must be recorded; only values no aircraft produces are dropped.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ftplan.core import atmosphere as atm
from ftplan.settings.aircraft import AircraftLimits
from ftplan.telemetry.channels import REQUIRED_CHANNELS

if TYPE_CHECKING:
    from ftplan.settings import Aircraft

NZ_MARGIN_G = 5.0  # beyond the load limits: an overstress is still data, 15 g is not
MACH_MARGIN = 1.0
ALTITUDE_MARGIN_FT = 10000.0  # below sea level (baro setting, terrain) and above the ceiling
DE_MARGIN_RAD = 0.2
FUEL_RISE_LB = 2.0  # fuel may not go up by more than this (float32 quantisation, sloshing)
FUEL_STEP_LB = 5.0  # nor fall by more than this plus MAX_FUEL_DROP_PPS x dt
MAX_FUEL_DROP_PPS = 100.0  # afterburner (~17 lb/s) or a fuel dump (~50 lb/s), with room
FUEL_REANCHOR_FRAMES = 5  # this many refused frames agreeing on a new level: refuel/reset
MAX_FUEL_FLOW_PPS = 30.0  # an F100 in full afterburner burns ~17 lb/s
CM_MAX = 3.0  # |Cm| of any aircraft, deep stall included, is well below this
MAX_SIM_TIME_S = 1e7  # the sender's clock (~4 months)

FUEL_RISE = "implausible_fuel_rise"
FUEL_DROP = "implausible_fuel_drop"
INCOMPLETE = "incomplete_frame"


@dataclass(frozen=True)
class Bounds:
    """Closed [low, high] per channel name, internal units."""

    by_channel: Mapping[str, tuple[float, float]]

    @classmethod
    def for_aircraft(cls, aircraft: Aircraft) -> Bounds:
        lim = AircraftLimits.of(aircraft)
        mach_hi = lim.mach_max + MACH_MARGIN
        alt_lo = lim.altitude_min_ft - ALTITUDE_MARGIN_FT
        alt_hi = lim.altitude_max_ft + ALTITUDE_MARGIN_FT
        # ISA below sea level is denser: 1.5x sea level covers alt_lo
        rho_hi = 1.5 * float(atm.density_slugft3(0.0))
        qbar_hi = float(atm.dynamic_pressure_psf(mach_hi, max(alt_lo, -5000.0))) * 1.5
        vtrue_hi = mach_hi * float(atm.speed_of_sound_fps(0.0)) * 1.2
        rate = math.radians(lim.rate_max_deg_s)
        alpha = math.radians(lim.alpha_max_deg)
        de = aircraft.stabilator_limit_rad + DE_MARGIN_RAD
        m_hi = CM_MAX * qbar_hi * aircraft.wing_area_ft2 * aircraft.mean_chord_ft
        return cls(
            {
                "mach": (0.0, mach_hi),
                "alt_ft": (alt_lo, alt_hi),
                "nz_g": (lim.nz_min_g - NZ_MARGIN_G, lim.nz_max_g + NZ_MARGIN_G),
                "rho_slugft3": (0.0, rho_hi),
                "qbar_psf": (0.0, qbar_hi),
                "vtrue_fps": (0.0, vtrue_hi),
                "p_rads": (-rate, rate),
                "q_rads": (-rate, rate),
                "r_rads": (-rate, rate),
                "alpha_rad": (-alpha, alpha),
                "de_rad": (-de, de),
                "fuel_lb": (0.0, lim.fuel_max_lb),
                "fuel_flow_pps": (0.0, MAX_FUEL_FLOW_PPS),
                "throttle": (-0.01, 1.5),  # some sims report afterburner detents above 1
                "sim_time_s": (0.0, MAX_SIM_TIME_S),
                # |Cm| <= CM_MAX at the highest plausible qbar
                "m_pitch_lbft": (-m_hi, m_hi),
                "cm_true": (-CM_MAX, CM_MAX),
            }
        )


class PlausibilityGate:
    """Stateful check of a stream of frames: it remembers the last accepted fuel.

    Fuel may not rise by more than FUEL_RISE_LB nor fall faster than MAX_FUEL_DROP_PPS (plus
    FUEL_STEP_LB) between accepted frames. A new fuel state (refuel, sim reset) is accepted
    once FUEL_REANCHOR_FRAMES refused frames in a row agree with each other: random values
    in a flood never agree, so they cannot move the anchor and lock valid frames out.
    One gate per stream; not thread-safe (the listener calls it from its one thread).
    """

    def __init__(self, bounds: Bounds) -> None:
        self.bounds = bounds
        self.reset()

    @classmethod
    def for_aircraft(cls, aircraft: Aircraft) -> PlausibilityGate:
        return cls(Bounds.for_aircraft(aircraft))

    def reset(self) -> None:
        self._seen: set[str] = set()  # required channels the stream's accepted frames carry
        self._fuel: float | None = None
        self._t: float | None = None
        self._candidate: float | None = None  # a fuel level refused frames agree on
        self._agree = 0

    def reason(self, frame: Mapping[str, float], t: float | None = None) -> str | None:
        """None if the frame is plausible, else ``implausible_<channel>`` (the first failing
        channel in bound order), ``incomplete_frame``, ``implausible_fuel_rise`` or
        ``implausible_fuel_drop``.
        t: the frame's time in seconds (any clock), for the fuel-drop rate."""
        why = self.out_of_bounds(frame)
        if why is not None:
            return why
        sent = sent_required(frame)
        if not sent >= self._seen:
            # X-Plane sends every selected record in one packet: a frame lacking channels the
            # stream carries is a stray packet (each DATA record alone decodes "plausibly")
            return INCOMPLETE
        fuel = frame.get("fuel_lb")
        if fuel is None or fuel != fuel:
            self._seen |= sent
            return None
        why = self._fuel_jump(fuel, t)
        if why is not None:
            return why
        self._fuel, self._t = fuel, t
        self._candidate, self._agree = None, 0
        self._seen |= sent
        return None

    def out_of_bounds(self, frame: Mapping[str, float]) -> str | None:
        """``implausible_<channel>`` for the first channel outside its bounds, else None."""
        for name, (lo, hi) in self.bounds.by_channel.items():
            v = frame.get(name)
            if v is None or v != v:  # not sent
                continue
            if not lo <= v <= hi:
                return f"implausible_{name}"
        return None

    def expect(self, channels: Iterable[str]) -> None:
        """Required channels every frame of the stream must carry from now on (the ones its
        complete frames carry, telemetry/settle.py): a frame lacking one is incomplete."""
        self._seen |= set(channels) & set(REQUIRED_CHANNELS)

    def _fuel_jump(self, fuel: float, t: float | None) -> str | None:
        if self._fuel is None:
            return None
        dt = 0.0 if t is None or self._t is None else max(0.0, t - self._t)
        if fuel > self._fuel + FUEL_RISE_LB:
            why = FUEL_RISE
        elif fuel < self._fuel - FUEL_STEP_LB - MAX_FUEL_DROP_PPS * dt:
            why = FUEL_DROP
        else:
            return None
        if self._candidate is not None and abs(fuel - self._candidate) <= FUEL_STEP_LB:
            self._agree += 1
        else:
            self._candidate, self._agree = fuel, 1
        return None if self._agree >= FUEL_REANCHOR_FRAMES else why


def sent_required(frame: Mapping[str, float]) -> set[str]:
    """The required channels a frame carries (NaN: not sent)."""
    return {c for c in REQUIRED_CHANNELS if c in frame and frame[c] == frame[c]}
