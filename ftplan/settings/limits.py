"""The aircraft's flight envelope (``limits:`` in configs/aircraft/*.yaml) and card validation.

A card is flown by a person: one that asks for 40 g, Mach 2.9 or a 1000 g/s pull must be
refused at every command that reads it (status, fly, update, plan), not flown and ingested.
``check_maneuver`` is also what a planner uses to prune the action space.

    limits: {nz_max_g, nz_min_g, mach_min, mach_max, altitude_min_ft, altitude_max_ft}

plus optional telemetry plausibility bounds (fuel_max_lb, alpha_max_deg, rate_max_deg_s) that
ftplan/telemetry/plausibility.py reads.
"""

from __future__ import annotations

import math
from typing import Any

from ftplan.core.errors import ConfigError
from ftplan.maneuvers.card import Maneuver
from ftplan.settings.aircraft import AircraftLimits
from ftplan.settings.types import ActionSpace, Settings

_TOL = 1e-9


def _outside(v: float, lo: float, hi: float) -> bool:
    return not (lo - _TOL <= v <= hi + _TOL)


def check_maneuver(
    m: Maneuver, limits: AircraftLimits, action_space: ActionSpace | None = None
) -> list[str]:
    """Why maneuver `m` may not be flown: beyond the aircraft's limits, or outside the
    action space's range per parameter (min..max of its values; the pruned points and the
    fixed card's M0.5/4 g lie inside). Empty list: acceptable."""
    out = []
    if m.g_peak > limits.nz_max_g + _TOL:
        out.append(f"g_peak {m.g_peak:g} g exceeds the load limit {limits.nz_max_g:g} g")
    if m.g_min < limits.nz_min_g - _TOL:
        out.append(f"g_min {m.g_min:g} g is below the load limit {limits.nz_min_g:g} g")
    if _outside(m.mach, limits.mach_min, limits.mach_max):
        out.append(
            f"mach {m.mach:g} is outside the envelope {limits.mach_min:g}..{limits.mach_max:g}"
        )
    if action_space is not None:
        for name in ("mach", "gdot_up", "gdot_down", "g_peak", "g_min"):
            values = getattr(action_space, name)
            if not values:
                continue
            lo, hi = min(values), max(values)
            v = getattr(m, name)
            if _outside(v, lo, hi):
                out.append(f"{name} {v:g} is outside the action space's {lo:g}..{hi:g}")
    return out


def check_card(card: Any, limits: AircraftLimits, action_space: ActionSpace | None) -> list[str]:
    """Why a card (ftplan.sortie.Card) may not be flown or ingested; empty: acceptable."""
    out = check_maneuver(card.maneuver, limits, action_space)
    d = card.expected_duration_s
    if not (math.isfinite(d) and 0 < d < 3600):
        out.append(f"expected_duration_s {d:g} must be a positive number of seconds")
    f = card.expected_fuel_lb
    if f is not None and not (math.isfinite(f) and 0 <= f <= limits.fuel_max_lb):
        out.append(f"expected_fuel_lb {f:g} must be between 0 and {limits.fuel_max_lb:g} lb")
    return out


def check_settings_limits(s: Settings, file: str) -> None:
    """ConfigError unless the limits are consistent and every configured card is within them."""
    limits = AircraftLimits.of(s.aircraft)
    bad = limits.problems()
    if bad:
        raise ConfigError(f"{file}: aircraft.limits: {bad[0]}")
    if s.flight.initial_fuel_lb > limits.fuel_max_lb:  # every frame would be implausible
        raise ConfigError(
            f"{file}: flight.initial_fuel_lb: {s.flight.initial_fuel_lb:g} exceeds "
            f"aircraft.limits.fuel_max_lb {limits.fuel_max_lb:g}"
        )
    for name, cards in (("baseline", s.baseline), ("fixed_card", s.fixed_card)):
        for i, m in enumerate(cards):
            why = check_maneuver(m, limits)
            if why:
                raise ConfigError(f"{file}: {name}[{i}]: {why[0]}")
