"""Where a program stands, in one line for the cockpit (issue 24.2): which sortie of how many,
the fuel flown so far, and the spec as the planner last checked it (the sortie's newest
`spec_check` event, cycle/stop.py), with the Mach points still open. Read from the folders
only, so the line is as cheap as a folder listing: no belief is loaded."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ftplan.core.errors import FtplanError
from ftplan.program.folder import PROGRAM_FILE, Program, fuel_burned_lb
from ftplan.sortie.folder import Sortie


@dataclass(frozen=True)
class ProgramStanding:
    program: str  # the program folder's name
    number: int  # this sortie's number in the program
    max_sorties: int
    fuel_before_lb: float  # the earlier sorties' fuel
    fuel_now_lb: float  # this sortie's so far
    statistic: str  # the spec's Cm statistic (max, p90, ...)
    level: float
    cm_2sigma: float | None  # at the newest check (None: not checked yet)
    met: bool | None
    open_points: tuple[str, ...]  # e.g. "M1.0 cm_alpha", from the newest check

    def line(self) -> str:
        head = (
            f"program {self.program} · sortie {self.number} of ≤ {self.max_sorties} · "
            f"{self.fuel_before_lb + self.fuel_now_lb:.0f} lb ({self.fuel_now_lb:.0f} this sortie)"
        )
        if self.cm_2sigma is None:
            return f"{head} · spec not checked yet (before the first plan)"
        cm = f"Cm 2σ {self.statistic} {self.cm_2sigma:.3f}"
        if self.met:
            return f"{head} · spec met: {cm} ≤ {self.level:.3f}"
        sign = "≤" if self.cm_2sigma <= self.level else ">"
        where = f" · open {grouped(self.open_points)}" if self.open_points else ""
        return f"{head} · spec open: {cm} {sign} {self.level:.3f}{where}"


_SHORT = {"cm_alpha": "Cm_α", "cm_de": "Cm_δe", "cm_qhat": "Cm_q̂"}


def grouped(points: tuple[str, ...]) -> str:
    """["M1.0 cm_alpha", "M1.0 cm_qhat", "M0.9 Cm 2σ"] -> "M1.0 Cm_α Cm_q̂, M0.9 Cm 2σ"."""
    by_mach: dict[str, list[str]] = {}
    for p in points:
        mach, _, what = p.partition(" ")
        by_mach.setdefault(mach, []).append(_SHORT.get(what, what))
    return ", ".join(f"{m} {' '.join(w)}" for m, w in by_mach.items())


def program_of(sortie: Sortie) -> Program | None:
    """The program the sortie belongs to (PROG/sorties/NN/), or None for a sortie of its own."""
    root = sortie.path.resolve().parent.parent
    if sortie.path.resolve().parent.name != "sorties" or not (root / PROGRAM_FILE).exists():
        return None
    try:
        return Program.load(root)
    except FtplanError:
        return None  # a damaged program folder: the sortie itself still flies


def program_standing(sortie: Sortie) -> ProgramStanding | None:
    program = program_of(sortie)
    name = sortie.path.resolve().name
    if program is None or not name.isdigit():
        return None
    number = int(name)
    before = 0.0
    for path in program.sortie_paths():
        if int(Path(path).name) < number:
            before += fuel_burned_lb(Sortie.load(path))
    check = next((e for e in reversed(sortie.events()) if e.get("event") == "spec_check"), None)
    spec = program.spec.cm_2sigma
    return ProgramStanding(
        program=program.path.name,
        number=number,
        max_sorties=program.info.max_sorties,
        fuel_before_lb=before,
        fuel_now_lb=fuel_burned_lb(sortie),
        statistic=spec.statistic,
        level=spec.level,
        cm_2sigma=None if check is None else float(check["cm_2sigma"]),
        met=None if check is None else bool(check["met"]),
        open_points=tuple(check.get("open", ())) if check is not None else (),
    )
