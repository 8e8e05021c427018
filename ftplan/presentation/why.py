"""Why the planner chose a card: the chosen candidate against the runner-up (the card panel and
the CLI's card), and the one-line form written into card.yaml's `rationale`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ftplan.core.errors import FtplanError
from ftplan.planners.rationale import CandidateScore, Rationale, RepeatNote
from ftplan.presentation.rows import MISSING, number, with_unit

if TYPE_CHECKING:
    from ftplan.sortie.folder import Sortie
    from ftplan.sortie.slot import Card

FIXED_NOTE = "the fixed test card, in order (Table I)"


@dataclass(frozen=True)
class Why:
    """title, then (label, chosen, runner-up) rows, then notes (runner-up's id, a repeat's
    reason, the fixed card); for a card without a plan only the card's own rationale line."""

    title: str
    rows: tuple[tuple[str, str, str], ...] = ()
    notes: tuple[str, ...] = ()


def why_title(r: Rationale) -> str:
    if r.simulations > 0:
        return f"why ({r.policy}, {r.simulations} simulations)"
    if r.policy == "fixed":
        return f"why (fixed card, entry {r.state.step + 1})"
    return f"why ({r.policy})"


def why_of(r: Rationale, chosen_id: str) -> Why | None:
    """The why panel of the card whose maneuver is `chosen_id`; None when the rationale has no
    row for it (e.g. a fixed card outside the action space)."""
    by_id, rank = r.by_id(), r.jacq_rank()
    chosen = by_id.get(chosen_id)
    if chosen is None:
        return None
    runner = by_id.get(r.runner_up) if r.runner_up is not None else None

    def cell(c: CandidateScore | None, key: str, spec: str, unit: str = "") -> str:
        return MISSING if c is None else with_unit(getattr(c, key), spec, unit)

    rows = [
        ("J_acq", cell(chosen, "j_acq", ".3g"), cell(runner, "j_acq", ".3g")),
        ("rank", place(rank, chosen), place(rank, runner)),
        ("Q", cell(chosen, "q", ".3g"), cell(runner, "q", ".3g")),
        ("visits", cell(chosen, "n", "d"), cell(runner, "n", "d")),
        ("fuel", cell(chosen, "fuel_lb", ",.0f", "lb"), cell(runner, "fuel_lb", ",.0f", "lb")),
    ]
    # greedy, fixed and lookahead have no visit counts (greedy and fixed no Q either)
    rows = [row for row in rows if row[1:] != (MISSING, MISSING)]
    notes = [] if runner is None else [f"vs {runner.id}"]
    if r.repeat is not None:
        notes.append(repeat_text(r.repeat))
    if r.policy == "fixed":
        notes.append(FIXED_NOTE)
    notes += infeasible_notes(r)
    return Why(why_title(r), tuple(rows), tuple(notes))


def place(rank: dict[str, int], c: CandidateScore | None) -> str:
    """A candidate's J_acq rank among the candidates the planner could choose, "k/N" (N
    counts no pruned candidate: infeasible_notes says how many were), or "pruned"."""
    if c is None:
        return MISSING
    return f"{rank[c.id]}/{len(rank)}" if c.id in rank else "pruned"


def infeasible_notes(r: Rationale) -> list[str]:
    """The fixed card's warning; how many candidates were pruned (so not ranked) and, unless
    the warning says it, the first reason."""
    notes = [f"WARNING predicted infeasible: {r.warning}"] if r.warning else []
    if r.pruned:
        p, ranked = r.pruned[0], len(r.candidates) - len(r.pruned)
        why = "" if r.warning else f" (e.g. {p.id}: {p.reason})"
        notes.append(f"rank among the {ranked} flyable; {len(r.pruned)} pruned as infeasible{why}")
    return notes


def card_why(sortie: Sortie, card: Card) -> Why | None:
    """The card's why: from its plan's rationale.json, else its own rationale line (baseline,
    imported, a plan without per-candidate data); None for a card with neither."""

    if card.kind == "planned":
        try:
            data = sortie.model.rationale(card.index)
            why = None if data is None else why_of(Rationale.from_dict(data), card.maneuver.id)
        except FtplanError:
            why = None
        if why is not None:
            return why
    if card.rationale or card.kind == "planned":
        return Why("why", notes=(card.rationale or "no rationale recorded",))
    return None


def repeat_text(note: RepeatNote) -> str:
    return (
        f"repeat (flown {note.times_flown_before}x before): expected ΔU "
        f"{number(note.expected_dU, '.3g')}, value {number(note.value, '.3g')} vs best new card "
        f"{note.best_new}: ΔU {number(note.best_new_expected_dU, '.3g')}, value "
        f"{number(note.best_new_value, '.3g')}"
    )


def why_line(r: Rationale) -> str:
    """One line (card.yaml's rationale): the chosen card's J_acq rank (and Q, N for MCTS)
    against the runner-up's."""
    by_id, rank = r.by_id(), r.jacq_rank()

    def desc(c: CandidateScore) -> str:
        bits = [f"J_acq {c.j_acq:.3g} ({'rank ' if c.id in rank else ''}{place(rank, c)})"]
        if c.q is not None:  # MCTS: mean return and visits; lookahead: exact value
            bits.append(f"Q {c.q:.3g}" + ("" if c.n is None else f", N {c.n}"))
        bits.append(f"{c.fuel_lb:.0f} lb")
        return ", ".join(bits)

    best = by_id.get(r.best) if r.best is not None else None
    if best is not None:
        line = f"{r.policy}: {desc(best)}"
    else:
        line = f"{r.policy}: card step {r.state.step + 1} (outside the action space)"
    if r.policy == "fixed":
        line = f"{line}; {FIXED_NOTE}"
    elif r.repeat is not None:  # why a card already flown beats every card not yet flown
        line = f"{line}; {repeat_text(r.repeat)}"
    else:
        runner = by_id.get(r.runner_up) if r.runner_up is not None else None
        if runner is not None:
            line += f"; runner-up {runner.id}: {desc(runner)}"
    return "; ".join([line, *infeasible_notes(r)])
