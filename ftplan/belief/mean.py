"""Physics-informed prior mean: Morelli's generic global pitch-moment model (paper eq. morelli).

Cm = t29 + t30 a + t31 qt + t32 de + t33 a qt + t34 a^2 qt + t35 a^2 de + t36 a^3 qt
     + t37 a^3 de + t38 a^4, with a = alpha (rad), de = stabilator (rad), qt = q cbar / (2 V).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MorelliMean:
    theta: tuple[float, ...]  # t29 .. t38
    mean_chord_ft: float

    def __post_init__(self) -> None:
        if len(self.theta) != 10:
            raise ValueError(f"Morelli mean needs 10 coefficients t29..t38, got {len(self.theta)}")

    @staticmethod
    def airspeed_fps(states: np.ndarray) -> np.ndarray:
        """True airspeed from the state vector itself: V = sqrt(2 qbar / rho).

        This is exactly M a(rho) on a standard day (qbar was formed as rho (M a)^2 / 2) and needs
        no ISA inversion of rho, so it stays consistent for measured telemetry on a non-standard
        day as well.
        """
        rho = states[:, 1]
        qbar = states[:, 2]
        return np.sqrt(2.0 * np.maximum(qbar, 1e-9) / np.maximum(rho, 1e-12))

    def features(self, states: np.ndarray) -> np.ndarray:
        """The ten Morelli regressors (n, 10), in the order of theta."""
        x = np.atleast_2d(np.asarray(states, float))
        a = x[:, 6]
        de = x[:, 7]
        qt = x[:, 4] * self.mean_chord_ft / (2.0 * self.airspeed_fps(x))
        a2 = a * a
        a3 = a2 * a
        one = np.ones_like(a)
        return np.column_stack(
            [one, a, qt, de, a * qt, a2 * qt, a2 * de, a3 * qt, a3 * de, a2 * a2]
        )

    def __call__(self, states: np.ndarray) -> np.ndarray:
        return self.features(states) @ np.asarray(self.theta, float)
