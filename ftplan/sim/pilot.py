"""The automated pilot: closes the Nz loop with the stick, holds Mach with the throttle.

The F-16 FCS in JSBSim is roughly an alpha command, not a g command (facts.md section 3), so
the pilot closes the load-factor loop itself:
    stick = s_ff(n_cmd) + s'(n_cmd) * (kp*e + ki*int(e) + k_rate*ndot_cmd),  e = n_cmd - Nz
with s_ff and s' from pull-up trims at the test Mach and integration frozen at the stick
limits (anti-windup). Throttle: thr_ff(n_cmd) + kp_M*eM + ki_M*int(eM).

Execution noise (a human pilot is never exact) is one seeded draw per porpoise: a late onset,
over/undershoot of g_peak and g_min, rate errors, and a Mach offset held through the card.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ftplan.core.atmosphere import G0_FPS2
from ftplan.maneuvers.card import Maneuver
from ftplan.sim.f16 import STICK_LIMITS, PitchSchedule, SimError, pitch_schedule
from ftplan.sim.simconfig import ExecutionNoise, PilotGains
from ftplan.sim.truths import NOMINAL, Truth


@dataclass(frozen=True)
class Execution:
    """One draw of the pilot's execution errors for one porpoise."""

    onset_delay_s: float = 0.0  # pull-up starts this late
    peak_scale: float = 1.0  # flown (g_peak - 1) = scale * card (g_peak - 1)
    min_scale: float = 1.0  # flown (1 - g_min) = scale * card (1 - g_min)
    up_rate_scale: float = 1.0
    down_rate_scale: float = 1.0
    mach_offset: float = 0.0  # Mach the pilot actually holds minus the card's

    def intended(self, m: Maneuver) -> Maneuver:
        """The porpoise the pilot actually aims for (before tracking error)."""
        return Maneuver(
            mach=m.mach + self.mach_offset,
            gdot_up=m.gdot_up * self.up_rate_scale,
            gdot_down=m.gdot_down * self.down_rate_scale,
            g_peak=1.0 + (m.g_peak - 1.0) * self.peak_scale,
            g_min=1.0 - (1.0 - m.g_min) * self.min_scale,
        )


def draw_execution(noise: ExecutionNoise, rng: np.random.Generator) -> Execution:
    """Seeded draw; scales are clipped so the flown card stays a valid porpoise."""
    z = rng.standard_normal(6)  # always six draws: the stream stays aligned if scales change

    def scale(sd: float, zi: float) -> float:
        return float(np.clip(1.0 + sd * zi, 0.5, 1.5))

    return Execution(
        onset_delay_s=abs(noise.onset_delay_s * float(z[0])),
        peak_scale=scale(noise.peak_g_error, z[1]),
        min_scale=scale(noise.peak_g_error, z[2]),
        up_rate_scale=scale(noise.rate_error, z[3]),
        down_rate_scale=scale(noise.rate_error, z[4]),
        mach_offset=float(noise.mach_hold_error * z[5]),
    )


class MachBlend:
    """Feed-forward schedules on a 0.1-Mach grid, blended linearly for the transition legs."""

    STEP = 0.1

    def __init__(self, altitude_ft: float, truth: Truth = NOMINAL) -> None:
        self.altitude_ft = altitude_ft
        self.truth = truth

    def at(self, mach: float, fuel_lb: float) -> PitchSchedule:
        lo = math.floor(mach / self.STEP + 1e-9) * self.STEP
        lo = min(max(lo, 0.5), 1.1)
        hi = lo + self.STEP
        a = self._get(lo, fuel_lb)
        b = self._get(hi, fuel_lb)
        if a is None or b is None:
            only = a or b
            if only is None:
                raise SimError(f"no trim schedule near M{mach:.2f}")
            return only
        w = float(np.clip((mach - lo) / self.STEP, 0.0, 1.0))
        nz = np.array([n for n in a.nz if n in set(b.nz)])
        pick = lambda s, arr: arr[np.isin(s.nz, nz)]  # noqa: E731
        return PitchSchedule(
            mach=mach,
            nz=nz,
            stick=(1 - w) * pick(a, a.stick) + w * pick(b, b.stick),
            throttle=(1 - w) * pick(a, a.throttle) + w * pick(b, b.throttle),
        )

    def _get(self, mach: float, fuel_lb: float) -> PitchSchedule | None:
        try:
            return pitch_schedule(round(mach, 2), self.altitude_ft, fuel_lb, self.truth)
        except SimError:
            return None


class Pilot:
    """Controller state (integrators) carried across legs so hand-overs are smooth."""

    def __init__(self, gains: PilotGains) -> None:
        self.g = gains
        self.nz_integral = 0.0
        self.mach_integral = 0.0
        self.saturated = False

    def pitch(self, s: PitchSchedule, n_cmd: float, ndot_cmd: float, nz: float, dt: float) -> float:
        e = n_cmd - nz
        slope = s.slope(n_cmd)
        i_next = self.nz_integral + e * dt
        u = s.stick_ff(n_cmd) + slope * (
            self.g.nz_kp * e + self.g.nz_ki * i_next + self.g.nz_rate_ff * ndot_cmd
        )
        lo, hi = STICK_LIMITS
        self.saturated = not lo < u < hi
        if not self.saturated:  # anti-windup: integrate only inside the stick range
            self.nz_integral = i_next
        return min(max(u, lo), hi)

    def power(
        self, s: PitchSchedule, n_cmd: float, mach_target: float, mach: float, dt: float
    ) -> float:
        e = mach_target - mach
        i_next = self.mach_integral + e * dt
        u = s.throttle_ff(n_cmd) + self.g.mach_kp * e + self.g.mach_ki * i_next
        if 0.0 < u < 1.0:
            self.mach_integral = i_next
        return min(max(u, 0.0), 1.0)

    def altitude_nz(self, h_ref: float, h: float, gamma: float, v: float) -> float:
        """Nz command that flies back to h_ref: altitude -> climb rate -> flight path -> Nz."""
        hdot_cmd = max(
            -self.g.max_climb_fps, min(self.g.max_climb_fps, self.g.altitude_gain * (h_ref - h))
        )
        gamma_cmd = math.asin(max(-0.5, min(0.5, hdot_cmd / v)))
        n = math.cos(gamma) + v / G0_FPS2 * self.g.flight_path_gain * (gamma_cmd - gamma)
        lo, hi = self.g.transition_nz_limits
        return min(max(n, lo), hi)

    def wings_level(self, phi: float) -> float:
        return max(-0.3, min(0.3, -self.g.bank_gain * phi))
