"""Why a planner chose its card: a frozen record written to plans/NN/rationale.json; its text on
the card (CLI, cockpit, card.yaml) is ftplan.presentation.why's."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ftplan.core.errors import SortieError


@dataclass(frozen=True)
class PlanningState:
    """Aircraft state the planner starts from.

    step = number of planner maneuvers already flown this sortie (0-based: the fixed card's
    entry; the card itself is planned card step + 1).
    budget_lb = fuel the sortie may still spend on planner cards (fuel budget minus burned minus
    reserve), or None for a count-limited sortie.
    """

    mach: float
    fuel_remaining_lb: float
    step: int = 0
    budget_lb: float | None = None  # fuel the sortie may still spend on cards (None: no limit)


@dataclass(frozen=True)
class CandidateScore:
    """One candidate at the root: J_acq, visits N and value Q (MCTS's mean return or
    lookahead's exact value), reward (None: over the fuel budget) and its terms."""

    id: str
    j_acq: float
    n: int | None
    q: float | None
    reward: float | None
    acq_norm: float
    fuel_term: float
    trans_term: float
    fuel_lb: float


@dataclass(frozen=True)
class Pruned:
    """A candidate the aircraft is predicted unable to fly as written (planners.feasibility)."""

    id: str
    reason: str


@dataclass(frozen=True)
class LookaheadTrace:
    """What the exact lookahead valued: its depth and beam, how many sequences, and the best
    continuation after the chosen card."""

    depth: int
    beam: int
    sequences: int
    continuation: tuple[str, ...]


@dataclass(frozen=True)
class RepeatNote:
    """A card already flown this sortie, chosen again: its expected dU (J_acq / U_0, the
    in-tree model's prediction) and value against the best card not yet flown."""

    times_flown_before: int
    expected_dU: float | None
    value: float | None
    best_new: str | None
    best_new_expected_dU: float | None
    best_new_value: float | None


@dataclass(frozen=True)
class Rationale:
    policy: str
    seed: int
    simulations: int
    jacq_median: float
    uncertainty: float
    state: PlanningState
    best: str | None
    runner_up: str | None
    candidates: tuple[CandidateScore, ...]
    objective: str | None = None  # greedy: what it maximised (jacq | reward)
    card_maneuver: str | None = None  # fixed: the test card's maneuver for this step
    wall_time_s: float | None = None
    acquisition_time_s: float | None = None
    ranking: tuple[str, ...] = ()  # candidate ids in the policy's order, best first
    lookahead: LookaheadTrace | None = None  # lookahead: depth, beam, what it valued
    repeat: RepeatNote | None = None  # the cycle: why a card already flown was chosen again
    pruned: tuple[Pruned, ...] = ()  # candidates the aircraft cannot fly as written, and why
    warning: str | None = None  # fixed: its card is predicted infeasible (flown all the same)

    def timed(self, wall_time_s: float, acquisition_time_s: float) -> Rationale:
        return dataclasses.replace(
            self, wall_time_s=wall_time_s, acquisition_time_s=acquisition_time_s
        )

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["candidates"] = [dataclasses.asdict(c) for c in self.candidates]
        d["ranking"] = list(self.ranking)
        d["pruned"] = [dataclasses.asdict(p) for p in self.pruned]
        if not self.pruned:
            del d["pruned"]  # only with feasibility pruning (ftplan profile)
        for key in (
            "objective",
            "card_maneuver",
            "wall_time_s",
            "acquisition_time_s",
            "lookahead",
            "repeat",
            "warning",
        ):
            if d[key] is None:
                del d[key]  # only the policies that have them
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: Any = "rationale") -> Rationale:
        """From rationale.json (extra keys, e.g. the cycle's plan context, are ignored)."""
        try:
            fields = {f.name for f in dataclasses.fields(cls)}
            kw = {k: v for k, v in data.items() if k in fields}
            kw["state"] = PlanningState(**data["state"])
            kw["candidates"] = tuple(CandidateScore(**c) for c in data["candidates"])
            kw["ranking"] = tuple(data.get("ranking") or ())
            if data.get("lookahead") is not None:
                trace = dict(data["lookahead"])
                trace["continuation"] = tuple(trace.get("continuation") or ())
                kw["lookahead"] = LookaheadTrace(**trace)
            if data.get("repeat") is not None:
                kw["repeat"] = RepeatNote(**data["repeat"])
            kw["pruned"] = tuple(Pruned(**p) for p in data.get("pruned") or ())
            return cls(**kw)
        except (KeyError, TypeError, AttributeError) as e:
            raise SortieError(f"{where}: not a planner rationale ({e})") from None

    def by_id(self) -> dict[str, CandidateScore]:
        return {c.id: c for c in self.candidates}

    def jacq_rank(self) -> dict[str, int]:
        """Candidate id -> rank by J_acq among the candidates the planner could choose (1 =
        highest; ties keep the candidates' order). A pruned candidate has no rank."""
        pruned = {p.id for p in self.pruned}
        ranked = sorted((c for c in self.candidates if c.id not in pruned), key=lambda c: -c.j_acq)
        return {c.id: i for i, c in enumerate(ranked, start=1)}
