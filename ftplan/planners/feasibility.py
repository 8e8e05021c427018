"""Which candidates the aircraft cannot fly as written, and why (issue 8, `feasibility.prune`).

Planner-side only: the aircraft config (limits, the documented pitch control law) and the
models fitted on flown data (lift, elevator schedule; ftplan.aero.authority), never the
stand-in. A card is pruned when

- it asks for more than the aircraft's structural limits (ftplan.limits.check_maneuver), or
- its g_peak is beyond the steady load factor full aft stick is predicted to hold at the card's
  Mach, at the altitude its pull-up has climbed to and the current weight (g_min: full forward
  stick), by more than `feasibility.tolerance_g`.

The planners then treat a pruned candidate like one over the fuel budget: reward -inf
(planners.base.SearchProblem), never chosen; the reason goes into the rationale.

Thrust is not a reason: on the stand-in the M0.6 4 g pull-ups at 0.5 g/s hold full afterburner
for ~15 s and lose up to 0.05 Mach, yet reach their g (docs/architecture.md, issue 8 notes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ftplan.aero.authority import load_factor_reach
from ftplan.settings.aircraft import AircraftLimits
from ftplan.settings.limits import check_maneuver

if TYPE_CHECKING:
    from ftplan.aero import AeroModels
    from ftplan.maneuvers.synthesis import Candidate
    from ftplan.settings import Settings


@dataclass(frozen=True)
class Verdict:
    """One card: why it cannot be flown as written (empty: it can) and the (lowest, highest)
    steady load factor full stick is predicted to hold at its Mach (None without a control law)."""

    id: str
    reasons: tuple[str, ...]
    reach_g: tuple[float, float] | None = None

    @property
    def ok(self) -> bool:
        return not self.reasons


def assess(
    c: Candidate,
    models: AeroModels,
    settings: Settings,
    weight_lb: float,
    reach_memo: dict[tuple[float, float, tuple[float, float]], tuple[float, float]] | None = None,
) -> Verdict:
    """The verdict on one synthesized candidate at the current weight. reach_memo: the
    load-factor reach by (Mach, altitude, span) for these models and weight, shared by the
    candidates of one plan (the 136 cards ask ~70 distinct questions on the g_peak side: every
    g_min and push-over rate after the same pull-up peaks at the same altitude)."""
    m, ac = c.maneuver, settings.aircraft
    limits = AircraftLimits.of(ac)
    reasons = check_maneuver(m, limits)
    if ac.pitch_authority is None:
        return Verdict(m.id, tuple(reasons))
    h0 = settings.flight.reference_altitude_ft
    tol = settings.feasibility.tolerance_g
    memo = {} if reach_memo is None else reach_memo
    reach: list[float] = []
    for sign, g in ((1, m.g_peak), (-1, m.g_min)):
        # at the altitude the synthesized pull-up (push-over) is at when it reaches g
        h = h0 if c.alt_ft is None or c.nz_g is None else float(c.alt_ft[np.argmax(sign * c.nz_g)])
        span = (min(g, 1.0), max(g, 1.0))
        key = (m.mach, h, span)
        if key not in memo:
            memo[key] = load_factor_reach(models, ac, m.mach, h, weight_lb, span)
        lo, hi = memo[key]
        held = hi if sign > 0 else lo
        reach.append(held)
        if sign * (g - held) > tol + 1e-9:
            stick = "aft" if sign > 0 else "forward"
            reasons.append(
                f"{g:g} g is beyond the {held:.2f} g full {stick} stick holds at "
                f"M{m.mach:.2f} (pitch authority)"
            )
    return Verdict(m.id, tuple(reasons), (reach[1], reach[0]))


def pruned_candidates(
    cands: Sequence[Candidate], models: AeroModels, settings: Settings, weight_lb: float
) -> dict[int, str]:
    """Candidate index -> why it is pruned ('; '-joined reasons), for the planners."""
    out = {}
    memo: dict[tuple[float, float, tuple[float, float]], tuple[float, float]] = {}
    for i, c in enumerate(cands):
        v = assess(c, models, settings, weight_lb, memo)
        if not v.ok:
            out[i] = "; ".join(v.reasons)
    return out
