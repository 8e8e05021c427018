"""Pitch authority: the stick a steady pull-up or push-over needs, and the load factor full stick
holds, predicted from what a test team has (issue 8).

Inputs: the aircraft's documented pitch control law (aircraft YAML `pitch_authority:`, see
ftplan.settings.PitchAuthority and configs/aircraft/f16.yaml), its stabilator travel, the
lift model fitted on flown data (alpha at the load factor) and the fitted elevator schedule
(the stabilator that load factor needs). Inverting the law gives the stick:

    de / de_max = (1 + kp) u + k_alpha alpha + kp (k_q q - k_n (n - 1)),  u = stick * gain(alpha)

At a steady load factor n (constant Mach, the pull-up's pitch rate q = (n - 1) g / V, no pitch
acceleration) the card's g_peak is within authority if the stick it needs is not beyond full aft
(g_min: full forward) and the stabilator within its travel. Why this and not a stabilator
limit alone: on the JSBSim F-16 the surface never nears its 25 deg travel; what runs out is the
stick, whose gain the control law scales down as alpha grows (M0.5 tops out near 3.1 g).

Units: rad, rad/s, psf, ft, lb, g (see ftplan.atmosphere).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ftplan.core.atmosphere import G0_FPS2, dynamic_pressure_psf, speed_of_sound_fps

if TYPE_CHECKING:
    from ftplan.aero.models import AeroModels
    from ftplan.settings import Aircraft, PitchAuthority

REACH_STEP_G = 0.01  # resolution of the load factor full stick is predicted to hold


def stick_needed(
    law: PitchAuthority,
    de_max_rad: float,
    de_rad: np.ndarray,
    alpha_rad: np.ndarray,
    q_rads: np.ndarray,
    nz_g: np.ndarray,
) -> np.ndarray:
    """Stick (law.stick_limits units; aft negative) that commands stabilator de at this state;
    +-inf where the stick's gain is zero (the control law gives the pilot no authority)."""
    a = np.asarray(alpha_rad, float)
    gain = np.interp(a, law.stick_gain_alpha_rad, law.stick_gain, left=0.0, right=0.0)
    rest = law.alpha_gain * a + law.loop_gain * (
        law.pitch_rate_gain * np.asarray(q_rads, float) - law.load_gain * (np.asarray(nz_g) - 1.0)
    )
    demand = np.asarray(de_rad, float) / de_max_rad - rest
    with np.errstate(divide="ignore", invalid="ignore"):
        stick = demand / ((1.0 + law.loop_gain) * gain)
    return np.where(gain > 0, stick, np.copysign(np.inf, demand))


@dataclass(frozen=True)
class SteadyPoints:
    """Steady pull-ups / push-overs at load factors nz_g (one Mach, altitude and weight)."""

    nz_g: np.ndarray
    alpha_rad: np.ndarray
    de_rad: np.ndarray
    stick: np.ndarray


def steady_points(
    models: AeroModels,
    aircraft: Aircraft,
    mach: float,
    alt_ft: float,
    weight_lb: float,
    nz_g: np.ndarray,
) -> SteadyPoints:
    """alpha from the fitted lift model, de from the fitted elevator schedule (the trim law when
    there is none), and the stick the documented control law needs for them."""
    law = aircraft.pitch_authority
    if law is None:
        raise ValueError(f"{aircraft.name}: no pitch_authority in the aircraft config")
    n = np.asarray(nz_g, float)
    v = mach * float(speed_of_sound_fps(alt_ft))
    qbar = float(dynamic_pressure_psf(mach, alt_ft))
    q = (n - 1.0) * G0_FPS2 / v
    qhat = q * aircraft.mean_chord_ft / (2.0 * v)
    alpha = models.lift.alpha(n * weight_lb / (qbar * aircraft.wing_area_ft2), mach)
    machs = np.full(n.shape, float(mach))
    if models.elevator is not None:
        de = models.elevator.de_rad(alpha, machs, qhat, np.zeros_like(n))
    else:
        de = np.full(n.shape, float(models.trim.de_rad(qbar)))
    stick = stick_needed(law, aircraft.stabilator_limit_rad, de, alpha, q, n)
    return SteadyPoints(n, np.asarray(alpha, float), np.asarray(de, float), stick)


def load_factor_reach(
    models: AeroModels,
    aircraft: Aircraft,
    mach: float,
    alt_ft: float,
    weight_lb: float,
    nz_range: tuple[float, float],
) -> tuple[float, float]:
    """(lowest, highest) steady load factor within nz_range that full forward / full aft stick
    is predicted to hold, on a REACH_STEP_G grid outward from 1 g (the limit is where the stick
    or the stabilator first runs out)."""
    law = aircraft.pitch_authority
    assert law is not None
    aft, fwd = law.stick_limits
    lo, hi = nz_range
    out = []
    for end, ok_stick in ((hi, lambda s: s >= aft), (lo, lambda s: s <= fwd)):
        steps = max(1, int(np.ceil(abs(end - 1.0) / REACH_STEP_G)))
        n = np.linspace(1.0, end, steps + 1)
        p = steady_points(models, aircraft, mach, alt_ft, weight_lb, n)
        ok = ok_stick(p.stick) & (np.abs(p.de_rad) <= aircraft.stabilator_limit_rad)
        bad = np.flatnonzero(~ok)
        out.append(float(end if bad.size == 0 else n[max(bad[0] - 1, 0)]))
    return out[1], out[0]
