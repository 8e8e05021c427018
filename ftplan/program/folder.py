"""The program folder: sorties flown one after another until the model meets its spec.

    PROG/program.yaml     policy, profile, aircraft, seed, source, sortie_fuel_lb, cards,
                          max_sorties, created, ftplan_version
    PROG/config.yaml      the settings snapshot every sortie is created from
    PROG/spec.yaml        the spec snapshot (evaluation/spec.py); each sortie holds a copy
    PROG/sorties/NN/      one normal sortie folder per sortie (every `ftplan` command works
                          on it); sortie NN > 01 lists 01..NN-1 in its sortie.yaml `prior:`
                          and has no baseline cards unless asked

Sortie NN's belief starts from every accepted sample of the sorties before it (sortie/prior.py)
and its hyperparameters from the newest one's. The `fixed` policy flies the test-point matrix
(matrix.py) in order across the sorties: each one's fixed_card continues where the last ended.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ftplan import __version__
from ftplan.core.errors import ConfigError, SortieError
from ftplan.core.fileio import atomic_write_yaml, now_iso, read_mapping
from ftplan.cycle import next_card
from ftplan.evaluation.spec import SPEC_FILE, Spec, SpecResult, evaluate_spec, load_spec
from ftplan.program.matrix import fixed_card_for
from ftplan.settings import Settings, build, load_settings, with_fuel_budget
from ftplan.sortie.data import last_fuel_and_mach
from ftplan.sortie.folder import POLICIES, Phase, Sortie

if TYPE_CHECKING:
    from ftplan.sim.truths import Truth

PROGRAM_FILE = "program.yaml"


@dataclass(frozen=True)
class ProgramInfo:
    policy: str
    profile: str
    aircraft: str
    seed: int
    source: str
    sortie_fuel_lb: float | None
    cards: int  # planned cards per sortie at most (count-limited: all of them)
    max_sorties: int
    created: str
    ftplan_version: str
    truth: str = "nominal"  # the stand-in's aerodynamics; PROG/truth.yaml holds a non-nominal one


class ProgramError(SortieError):
    """A program folder is missing, incomplete or asked to do what it cannot."""


class Program:
    def __init__(self, path: Path, info: ProgramInfo, settings: Settings, spec: Spec) -> None:
        self.path = Path(path)
        self.info = info
        self.settings = settings
        self.spec = spec

    @classmethod
    def create(
        cls,
        path: str | Path,
        *,
        policy: str = "greedy",
        profile: str = "ftplan",
        aircraft: str | None = None,
        spec_file: str | Path | None = None,
        sortie_fuel_lb: float | None = None,
        cards: int | None = None,
        max_sorties: int = 10,
        seed: int = 0,
        source: str = "sim",
        config: str | Path | None = None,
        truth: Truth | None = None,
    ) -> Program:
        path = Path(path)
        if policy not in POLICIES:
            raise ProgramError(f"--policy: {policy!r} is not one of {', '.join(POLICIES)}")
        if source not in ("sim", "xplane"):
            raise ProgramError(f"--source: {source!r} is not one of sim, xplane")
        if not 1 <= max_sorties <= 100:
            raise ProgramError(f"--max-sorties: {max_sorties} is not between 1 and 100")
        if cards is not None and not 1 <= cards <= 1000:
            raise ProgramError(f"--cards: {cards} is not between 1 and 1000")
        if path.exists() and (not path.is_dir() or any(path.iterdir())):
            raise ProgramError(f"{path}: already exists and is not empty; choose a new folder")
        spec = load_spec(spec_file)  # a bad spec fails before anything is written
        overrides = None if aircraft is None else {"aircraft": f"aircraft/{aircraft}.yaml"}
        settings = load_settings(config, profile=profile, overrides=overrides)
        settings = with_fuel_budget(settings, sortie_fuel_lb)
        if cards is not None:
            fb = dataclasses.replace(settings.fuel_budget, max_maneuvers=cards)
            settings = dataclasses.replace(settings, planner_maneuvers=cards, fuel_budget=fb)
        info = ProgramInfo(
            policy=policy,
            profile=profile,
            aircraft=settings.aircraft.name,
            seed=int(seed),
            source=source,
            sortie_fuel_lb=settings.fuel_budget.budget_lb,
            cards=(
                settings.planner_maneuvers
                if settings.fuel_budget.budget_lb is None
                else settings.fuel_budget.max_maneuvers
            ),
            max_sorties=int(max_sorties),
            created=now_iso(),
            ftplan_version=__version__,
            truth="nominal" if truth is None else truth.name,
        )
        try:
            (path / "sorties").mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise ProgramError(f"{path}: cannot create the folder: {e.strerror}") from None
        atomic_write_yaml(path / "config.yaml", settings.to_dict())
        atomic_write_yaml(path / SPEC_FILE, spec.to_dict())
        if truth is not None and truth.name != "nominal":
            from ftplan.sim.truths import write_snapshot  # JSBSim only for stand-in truths

            write_snapshot(path, truth)
        atomic_write_yaml(path / PROGRAM_FILE, dataclasses.asdict(info))  # last: complete
        return cls.load(path)

    @classmethod
    def load(cls, path: str | Path) -> Program:
        path = Path(path)
        if not path.is_dir():
            raise ProgramError(
                f"{path}: no such program folder (create one with `ftplan program new`)"
            )
        if not (path / PROGRAM_FILE).exists():
            raise ProgramError(f"{path}: not a program folder (no {PROGRAM_FILE})")
        try:
            info: ProgramInfo = build(
                ProgramInfo, read_mapping(path / PROGRAM_FILE), path / PROGRAM_FILE
            )
            settings = load_settings(path / "config.yaml")
            spec = load_spec(path / SPEC_FILE)
        except ConfigError as e:
            raise ProgramError(str(e)) from None
        if info.policy not in POLICIES:
            raise ProgramError(f"{path / PROGRAM_FILE}: policy: {info.policy!r} is unknown")
        return cls(path, info, settings, spec)

    def truth(self) -> Truth | None:
        """The stand-in truth every sortie is flown on (None: nominal)."""
        if self.info.truth == "nominal":
            return None
        from ftplan.sim.truths import read_snapshot

        try:
            return read_snapshot(self.path, self.info.truth)
        except ConfigError as e:
            raise ProgramError(str(e)) from None

    # ---- sorties

    def sortie_path(self, number: int) -> Path:
        return self.path / "sorties" / f"{number:02d}"

    def sortie_paths(self) -> list[Path]:
        out = []
        for n in range(1, 1000):
            p = self.sortie_path(n)
            if not (p / "sortie.yaml").exists():
                break
            out.append(p)
        return out

    def sorties(self) -> list[Sortie]:
        return [Sortie.load(p) for p in self.sortie_paths()]

    def current(self) -> Sortie | None:
        """The newest sortie if it is not done yet."""
        paths = self.sortie_paths()
        if not paths:
            return None
        s = Sortie.load(paths[-1])
        return None if s.phase is Phase.DONE else s

    def spec_result(self) -> SpecResult | None:
        """The spec on the newest model of the program (None before any fit)."""
        for s in reversed(self.sorties()):
            if s.model.fitted:
                st = s.model.load()
                return evaluate_spec(
                    self.spec, st.belief, st.grid, st.weights, st.models, s.settings
                )
        return None

    @property
    def complete(self) -> bool:
        r = self.spec_result()
        return r is not None and r.met and self.current() is None

    def next_sortie(self, baseline: bool = False) -> Sortie:
        """Create sortie NN+1 starting from every sample flown so far."""
        paths = self.sortie_paths()
        cur = self.current()
        if cur is not None:
            raise ProgramError(
                f"{cur.path}: sortie {cur.name} is not finished; run `{cur.next_command()}`"
                f" (or `ftplan program fly {self.path}` on the stand-in)"
            )
        if self.complete:
            raise ProgramError(f"{self.path}: the program meets its spec; nothing to fly")
        if len(paths) >= self.info.max_sorties:
            raise ProgramError(
                f"{self.path}: {len(paths)} sorties flown, the program's limit (max_sorties)"
            )
        number = len(paths) + 1
        first = number == 1
        settings = self.settings
        if self.info.policy == "fixed":  # the matrix, continued where the last sortie ended
            flown = sum(1 for s in self.sorties() for sl in s.slots() if sl.kind == "planned")
            n = (
                settings.planner_maneuvers
                if settings.fuel_budget.budget_lb is None
                else settings.fuel_budget.max_maneuvers
            )
            settings = dataclasses.replace(settings, fixed_card=fixed_card_for(settings, flown, n))
        sortie = Sortie.create(
            self.sortie_path(number),
            self.info.policy,
            settings,
            seed=self.info.seed * 100 + number,
            source=self.info.source,
            prior=tuple(f"../{i:02d}" for i in range(1, number)),
            baseline=first or baseline,
            truth=self.truth(),
        )
        atomic_write_yaml(sortie.path / SPEC_FILE, self.spec.to_dict())
        sortie.log("program", program=str(self.path), number=number, prior=number - 1)
        if sortie.n_baseline:
            next_card(sortie)
        return sortie


def fuel_burned_lb(sortie: Sortie) -> float:
    """Fuel burned in the sortie so far: the configured start fuel minus what is left after
    its newest recording (transitions and baseline included)."""
    last = last_fuel_and_mach(sortie)
    start = sortie.settings.flight.initial_fuel_lb
    burned = 0.0 if last is None else start - last[0]
    return burned if math.isfinite(burned) else 0.0
