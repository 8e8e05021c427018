"""Affine scaling of GP inputs to [0, 1], bounds fixed when first fitted: min-max of the
baseline data (paper Sec. IV-C, gp.scaling: data) or the aircraft's envelope (gp.scaling:
envelope, the `ftplan` profile: fixed physical ranges, so a channel the baseline barely moves is
not stretched and later flights do not land far outside [0, 1]).

The bounds are set from the baseline training data and stored, so later points (new flights,
the evaluation grid) map through the same affine transform and may fall outside [0, 1].
A channel that is constant in the training data (e.g. P = R = 0 in synthetic data) gets a unit
span so it is merely shifted, never divided by zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ftplan.belief.warp import MachWarp
from ftplan.core.atmosphere import density_slugft3

if TYPE_CHECKING:
    from ftplan.settings import Envelope


@dataclass(frozen=True)
class InputScaling:
    lower: np.ndarray  # (d,)
    upper: np.ndarray  # (d,)
    # gp.mach_warp: input 0 (Mach) mapped through MachWarp before the affine map to [0, 1]
    mach_warp: MachWarp | None = None

    def __post_init__(self) -> None:
        lo = np.asarray(self.lower, float).ravel()
        hi = np.asarray(self.upper, float).ravel()
        if lo.shape != hi.shape or np.any(~np.isfinite(lo)) or np.any(~np.isfinite(hi)):
            raise ValueError("scaling bounds must be finite arrays of equal length")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    @classmethod
    def from_data(cls, x: np.ndarray) -> InputScaling:
        x = np.atleast_2d(np.asarray(x, float))
        return cls(x.min(axis=0), x.max(axis=0))

    @classmethod
    def from_envelope(cls, env: Envelope) -> InputScaling:
        """STATE_NAMES order; rho from the altitude band (the higher altitude is the lower rho)."""
        rho = sorted(float(density_slugft3(h)) for h in env.altitude_ft)
        ranges = [env.mach, rho, env.qbar_psf, env.p_rads, env.q_rads, env.r_rads]
        ranges += [env.alpha_rad, env.de_rad]
        return cls(np.array([r[0] for r in ranges]), np.array([r[1] for r in ranges]))

    @property
    def span(self) -> np.ndarray:
        s = self.upper - self.lower
        tiny = 1e-12 * np.maximum(np.abs(self.upper), np.abs(self.lower))
        return np.where(s > np.maximum(tiny, 1e-300), s, 1.0)

    def _warp_bounds(self, w: MachWarp) -> tuple[float, float]:
        lo, hi = w.forward(self.lower[0]), w.forward(self.upper[0])
        return float(lo), (float(hi - lo) if hi > lo else 1.0)

    def transform(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x, float))
        z = (x - self.lower) / self.span
        if self.mach_warp is not None:
            lo, span = self._warp_bounds(self.mach_warp)
            z[:, 0] = (self.mach_warp.forward(x[:, 0]) - lo) / span
        return z

    def inverse(self, z: np.ndarray) -> np.ndarray:
        z = np.atleast_2d(np.asarray(z, float))
        x = z * self.span + self.lower
        if self.mach_warp is not None:
            lo, span = self._warp_bounds(self.mach_warp)
            x[:, 0] = self.mach_warp.inverse(z[:, 0] * span + lo)
        return x
