"""A compressibility warp of the GP's Mach input (gp.mach_warp, the `ftplan` profile; issue 22).

A stationary kernel in Mach gives the transonic region the length scale it learns at M0.5-0.7,
where Cm barely changes with Mach; the pitch-down then changes within ~0.1 Mach and the belief,
smoothing across it, is confidently wrong between the Mach numbers it has flown. Compressibility
effects scale with the Prandtl-Glauert factor beta = sqrt(1 - M^2) (Anderson, Modern Compressible
Flow, sec. 9.6), so the kernel sees Mach through

    u(M) = -1/2 log(1 - M^2 + b^2)                 M <= 1
    u(M) = u(1) + (M - 1) / b^2                    M > 1   (the slope at M = 1: C1, monotone)

i.e. distance in log(1/beta), with beta floored smoothly at b (gp.mach_warp_floor) where linear
theory fails. u(0.5, 0.6, ..., 1.0) with b = 0.3: 0.09, 0.16, 0.26, 0.40, 0.64, 1.20: the step
from M0.9 to M1.0 is ~8x the step from M0.5 to M0.6. The warped Mach is mapped to [0, 1] over
the scaling's bounds like every other input (belief/scaling.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MachWarp:
    floor: float  # b: the Prandtl-Glauert factor's smooth floor

    def __post_init__(self) -> None:
        if not (np.isfinite(self.floor) and 0.0 < self.floor <= 1.0):
            raise ValueError(f"Mach warp floor must be in (0, 1], got {self.floor}")

    @property
    def _u1(self) -> float:
        return float(-np.log(self.floor))

    def forward(self, mach: np.ndarray) -> np.ndarray:
        m = np.asarray(mach, float)
        b2 = self.floor**2
        sub = -0.5 * np.log(np.maximum(1.0 - np.minimum(m, 1.0) ** 2, 0.0) + b2)
        return np.where(m <= 1.0, sub, self._u1 + (m - 1.0) / b2)

    def inverse(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, float)
        b2 = self.floor**2
        sub = np.sqrt(np.maximum(1.0 + b2 - np.exp(-2.0 * np.minimum(u, self._u1)), 0.0))
        return np.where(u <= self._u1, sub, 1.0 + (u - self._u1) * b2)
