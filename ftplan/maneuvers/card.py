"""A porpoise maneuver's parameters a = [M, gdot_up, gdot_down, g_peak, g_min] (Sec. IV-D).

Its own module, below `config` (which reads maneuvers from YAML) and `maneuvers` (profile,
action space, trajectory synthesis), so that neither imports the other to know the type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ftplan.core.boundedio import clip

_FIELDS = ("mach", "gdot_up", "gdot_down", "g_peak", "g_min")


@dataclass(frozen=True, order=True)
class Maneuver:
    mach: float
    gdot_up: float  # g/s, > 0
    gdot_down: float  # g/s, < 0
    g_peak: float  # g, > 1
    g_min: float  # g, < 1

    def __post_init__(self) -> None:
        for k in _FIELDS:
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{k} must be a finite number, got {clip(v)}")
            object.__setattr__(self, k, float(v))
        if not 0.0 < self.mach < 3.0:
            raise ValueError(f"mach {self.mach} outside (0, 3)")
        if self.gdot_up <= 0:
            raise ValueError(f"gdot_up must be > 0 g/s, got {self.gdot_up}")
        if self.gdot_down >= 0:
            raise ValueError(f"gdot_down must be < 0 g/s, got {self.gdot_down}")
        if not self.g_peak > 1.0 > self.g_min:
            raise ValueError(f"need g_peak > 1 > g_min, got {self.g_peak}, {self.g_min}")

    @property
    def id(self) -> str:
        """Stable, file-name-safe identifier, e.g. M0.70_up1.5_dn1.5_pk3.0_mn-0.5."""
        return (
            f"M{self.mach:.2f}_up{self.gdot_up:g}_dn{abs(self.gdot_down):g}"
            f"_pk{self.g_peak:g}_mn{self.g_min:g}"
        )

    def label(self) -> str:
        """The card's one label, for the cockpit, tables and the campaign JSON, e.g.
        M0.70 3/-0.5 g 1.5/1.5 g/s (peak/minimum g, pull-up/push-over rates)."""
        return (
            f"M{self.mach:.2f} {self.g_peak:g}/{self.g_min:g} g "
            f"{self.gdot_up:g}/{abs(self.gdot_down):g} g/s"
        )

    def to_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in _FIELDS}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Maneuver:
        missing = [k for k in _FIELDS if k not in d]
        if missing:
            raise KeyError(f"missing {', '.join(missing)}")
        extra = set(d) - set(_FIELDS)
        if extra:
            raise KeyError(f"unknown {', '.join(sorted(map(str, extra)))}")
        return cls(**{k: d[k] for k in _FIELDS})
