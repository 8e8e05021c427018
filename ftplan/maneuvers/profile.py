"""Porpoise maneuvers: the action space and the commanded load-factor profile G(t).

A maneuver a = [M, gdot_up, gdot_down, g_peak, g_min] (Sec. IV-D; the type is maneuvers/card.py).
Its load-factor profile is
  steady 1 g (steady_segment_s) -> ramp up at gdot_up to g_peak -> (hold) -> ramp at gdot_down to
  g_min -> (hold) -> return to 1 g at the configured return rate -> steady 1 g (steady_segment_s).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ftplan.maneuvers.card import Maneuver

if TYPE_CHECKING:
    from ftplan.settings import ActionSpace, Flight


def action_space(space: ActionSpace) -> list[Maneuver]:
    """All combinations of Table II minus the pruned ones (144 - 8 = 136 with the paper's set)."""
    out = []
    for mach, g_peak, g_min, up, down in itertools.product(
        space.mach, space.g_peak, space.g_min, space.gdot_up, space.gdot_down
    ):
        m = Maneuver(mach=mach, gdot_up=up, gdot_down=down, g_peak=g_peak, g_min=g_min)
        if not any(p.matches(m) for p in space.prune):
            out.append(m)
    return out


@dataclass(frozen=True)
class ProfileSegments:
    """Break points (s) of the commanded profile, for plotting and for the pilot."""

    t_pull: float  # end of the leading steady segment, start of the pull-up
    t_peak: float  # g_peak reached
    t_push: float  # push-over begins (after the peak hold)
    t_min: float  # g_min reached
    t_return: float  # return to 1 g begins (after the min hold)
    t_level: float  # back at 1 g
    t_end: float  # end of the trailing steady segment


def profile_segments(m: Maneuver, flight: Flight) -> ProfileSegments:
    t_pull = flight.steady_segment_s
    t_peak = t_pull + (m.g_peak - 1.0) / m.gdot_up
    t_push = t_peak + flight.peak_hold_s
    t_min = t_push + (m.g_peak - m.g_min) / abs(m.gdot_down)
    t_return = t_min + flight.peak_hold_s
    t_level = t_return + (1.0 - m.g_min) / flight.return_rate_g_s(m.gdot_up)
    t_end = t_level + flight.steady_segment_s
    return ProfileSegments(t_pull, t_peak, t_push, t_min, t_return, t_level, t_end)


def commanded_g(m: Maneuver, flight: Flight, t: np.ndarray | float) -> np.ndarray:
    """Commanded normal load factor G(t) (g) at times t (s from the start of the card)."""
    s = profile_segments(m, flight)
    tt = np.asarray(t, dtype=float)
    knots_t = [0.0, s.t_pull, s.t_peak, s.t_push, s.t_min, s.t_return, s.t_level, s.t_end]
    knots_g = [1.0, 1.0, m.g_peak, m.g_peak, m.g_min, m.g_min, 1.0, 1.0]
    return np.interp(tt, knots_t, knots_g)


def commanded_g_rate(m: Maneuver, flight: Flight, t: np.ndarray | float) -> np.ndarray:
    """dG/dt of the commanded profile (g/s); piecewise constant."""
    s = profile_segments(m, flight)
    tt = np.asarray(t, dtype=float)
    rate = np.zeros_like(tt)
    rate = np.where((tt >= s.t_pull) & (tt < s.t_peak), m.gdot_up, rate)
    rate = np.where((tt >= s.t_push) & (tt < s.t_min), m.gdot_down, rate)
    rate = np.where((tt >= s.t_return) & (tt < s.t_level), flight.return_rate_g_s(m.gdot_up), rate)
    return rate


def load_factor_profile(m: Maneuver, flight: Flight) -> tuple[np.ndarray, np.ndarray]:
    """(t, G) sampled at the flight's sample rate from 0 to the end of the card, inclusive."""
    end = profile_segments(m, flight).t_end
    dt = 1.0 / flight.sample_rate_hz
    n = int(math.floor(end / dt + 1e-9)) + 1
    t = np.arange(n) * dt
    return t, commanded_g(m, flight, t)


def duration_s(m: Maneuver, flight: Flight) -> float:
    return profile_segments(m, flight).t_end
