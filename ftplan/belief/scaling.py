"""Min-max scaling of GP inputs to [0, 1] (paper Sec. IV-C), bounds fixed when first fitted.

The bounds are set from the baseline training data and stored, so later points (new flights,
the evaluation grid) map through the same affine transform and may fall outside [0, 1].
A channel that is constant in the training data (e.g. P = R = 0 in synthetic data) gets a unit
span so it is merely shifted, never divided by zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class InputScaling:
    lower: np.ndarray  # (d,)
    upper: np.ndarray  # (d,)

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

    @property
    def span(self) -> np.ndarray:
        s = self.upper - self.lower
        tiny = 1e-12 * np.maximum(np.abs(self.upper), np.abs(self.lower))
        return np.where(s > np.maximum(tiny, 1e-300), s, 1.0)

    def transform(self, x: np.ndarray) -> np.ndarray:
        return (np.atleast_2d(np.asarray(x, float)) - self.lower) / self.span

    def inverse(self, z: np.ndarray) -> np.ndarray:
        return np.atleast_2d(np.asarray(z, float)) * self.span + self.lower
