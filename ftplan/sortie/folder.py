"""The sortie folder: one class that creates, loads and saves a sortie on disk.

Layout (documented for users in sorties/README.md): sortie.yaml (policy, seed, source, ...),
config.yaml (the settings snapshot), events.jsonl (append-only), maneuvers/NN_<kind>/ (card.yaml,
telemetry.csv never overwritten, recording.yaml, debrief.yaml, discarded/), model/ and plans/NN/
(sortie/store.py's ModelStore, sortie.model), end.yaml (why planning stopped early: fuel budget
spent, spec met), spec.yaml (a program's sortie: the spec it stops at, evaluation/spec.py).

The phase (which command comes next) is derived from what is on disk, so a folder left by a
killed process is still loadable and tells what to do next. Writes are atomic (core/fileio).
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ftplan import __version__
from ftplan.core.boundedio import clip
from ftplan.core.errors import ConfigError, SortieError
from ftplan.core.fileio import atomic_write_yaml, now_iso, read_mapping
from ftplan.settings import Settings, build, load_settings
from ftplan.settings.aircraft import AircraftLimits
from ftplan.settings.limits import check_card
from ftplan.sortie.debrief import Debrief
from ftplan.sortie.eventlog import append_event, read_events
from ftplan.sortie.lock import LOCK_FILE
from ftplan.sortie.slot import DEBRIEF_FILE, TELEMETRY_FILE, Card, ManeuverSlot
from ftplan.sortie.store import ModelStore
from ftplan.telemetry.recorder import has_data_rows

if TYPE_CHECKING:
    from ftplan.sim.truths import Truth

POLICIES = ("mcts", "lookahead", "greedy", "fixed")
SOURCES = ("xplane", "sim", "import")
IMPORT_SOURCE = "import"  # made by `ftplan import` from recorded flight-test data: never flown
KINDS = ("baseline", "planned")
END_FILE = "end.yaml"  # written when a fuel-budgeted sortie's next card no longer fits
_SLOT_RE = re.compile(r"^(\d{2})_(baseline|planned)$")


class Phase(StrEnum):
    """What the sortie needs next; the value is the CLI command that does it."""

    FLY = "fly"
    UPDATE = "update"
    FIT_BASELINE = "fit-baseline"
    PLAN = "plan"
    DONE = "done"


@dataclass(frozen=True)
class SortieInfo:
    """sortie.yaml."""

    policy: str
    seed: int
    source: str
    aircraft: str
    created: str
    ftplan_version: str
    profile: str = "paper"  # settings profile (configs/profiles/); folders from before: paper
    truth: str = "nominal"  # the stand-in's aerodynamics (configs/truths/; truth.yaml holds it)
    # a program's sortie: earlier sortie folders (relative) the belief starts from (sortie/prior)
    prior: tuple[str, ...] = ()
    baseline: bool = True


class Sortie:
    """A sortie folder. Create with Sortie.create, open with Sortie.load."""

    def __init__(self, path: Path, info: SortieInfo, settings: Settings) -> None:
        self.path = Path(path)
        self.info = info
        self.settings = settings
        self.model = ModelStore(self.path)  # model/ and plans/NN/

    # ---- construction

    @classmethod
    def create(
        cls,
        path: str | Path,
        policy: str,
        settings: Settings,
        seed: int = 0,
        source: str = "xplane",
        truth: Truth | None = None,
        prior: tuple[str, ...] = (),
        baseline: bool = True,
    ) -> Sortie:
        """truth: the stand-in's aerodynamics (sim/truths), snapshotted; prior: see SortieInfo."""
        path = Path(path)
        if policy not in POLICIES:
            raise SortieError(f"unknown policy {clip(policy)}: choose one of {', '.join(POLICIES)}")
        if source not in SOURCES:
            raise SortieError(f"unknown source {clip(source)}: choose one of {', '.join(SOURCES)}")
        if path.exists() and (not path.is_dir() or any(path.iterdir())):
            raise SortieError(f"{path}: already exists and is not empty; choose a new folder")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise SortieError(f"{path}: cannot create the folder: {e.strerror}") from None
        info = SortieInfo(
            policy=policy,
            seed=int(seed),
            source=source,
            aircraft=settings.aircraft.name,
            created=now_iso(),
            ftplan_version=__version__,
            profile=settings.profile,
            truth="nominal" if truth is None else truth.name,
            prior=tuple(prior),
            baseline=bool(baseline),
        )
        atomic_write_yaml(path / "config.yaml", settings.to_dict())
        if truth is not None and info.truth != "nominal":
            from ftplan.sim.truths import write_snapshot  # JSBSim only for stand-in truths

            write_snapshot(path, truth)
        data = dataclasses.asdict(info)
        if not info.prior and info.baseline:  # a sortie of its own: sortie.yaml as before
            del data["prior"], data["baseline"]
        atomic_write_yaml(path / "sortie.yaml", data)
        (path / "maneuvers").mkdir(exist_ok=True)
        ModelStore(path).create()
        (path / LOCK_FILE).touch()  # there from the start: a locked command adds no file
        sortie = cls(path, info, load_settings(path / "config.yaml"))
        sortie.log("created", policy=policy, seed=int(seed), source=source)
        return sortie

    @classmethod
    def load(cls, path: str | Path) -> Sortie:
        path = Path(path)
        if not path.is_dir():
            raise SortieError(f"{path}: no such sortie folder (create one with `ftplan new`)")
        if not (path / "sortie.yaml").exists():
            raise SortieError(f"{path}: not a sortie folder (no sortie.yaml)")
        data = read_mapping(path / "sortie.yaml")
        try:
            info: SortieInfo = build(SortieInfo, data, path / "sortie.yaml")
        except ConfigError as e:
            raise SortieError(str(e)) from None
        if info.policy not in POLICIES:
            raise SortieError(
                f"{path / 'sortie.yaml'}: policy: {clip(info.policy)} is not one of "
                f"{', '.join(POLICIES)}"
            )
        if info.source not in SOURCES:
            raise SortieError(
                f"{path / 'sortie.yaml'}: source: {clip(info.source)} is not one of "
                f"{', '.join(SOURCES)}"
            )
        try:
            settings = load_settings(path / "config.yaml")
        except ConfigError as e:
            raise SortieError(str(e)) from None
        sortie = cls(path, info, settings)
        sortie.events()  # validates the log
        sortie.slots()  # validates the maneuver folders
        return sortie

    # ---- identity

    @property
    def policy(self) -> str:
        return self.info.policy

    @property
    def profile(self) -> str:
        return self.settings.profile

    @property
    def truth_name(self) -> str:
        return self.info.truth

    @property
    def seed(self) -> int:
        return self.info.seed

    @property
    def source(self) -> str:
        return self.info.source

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def n_baseline(self) -> int:
        return len(self.settings.baseline) if self.info.baseline else 0

    @property
    def fuel_budgeted(self) -> bool:
        return self.settings.fuel_budget.budget_lb is not None

    @property
    def n_planned(self) -> int:
        """Planner cards: the configured count, or a fuel-budgeted sortie's cap."""
        if self.fuel_budgeted:
            return self.settings.fuel_budget.max_maneuvers
        return self.settings.planner_maneuvers

    @property
    def end_path(self) -> Path:
        return self.path / END_FILE

    # ---- paths

    def slot_for(self, index: int) -> ManeuverSlot:
        kind = "baseline" if index <= self.n_baseline else "planned"
        return ManeuverSlot(index, kind, self.path / "maneuvers" / f"{index:02d}_{kind}")

    def slots(self) -> list[ManeuverSlot]:
        """The maneuver folders on disk, in order; validates names and numbering."""
        root = self.path / "maneuvers"
        if not root.is_dir():
            raise SortieError(f"{root}: missing (the sortie folder is incomplete)")
        # os.scandir and string paths: the cycle asks for the slots ~25 times per card, and
        # pathlib's per-call overhead made this 5% of a 60-card sortie
        with os.scandir(root) as it:
            entries = sorted((e.name, e.is_dir()) for e in it if not e.name.startswith("."))
        found = []
        for name, is_dir in entries:
            m = _SLOT_RE.match(name)
            if not m or not is_dir:
                raise SortieError(
                    f"{root / name}: unexpected entry (maneuver folders are NN_baseline or "
                    "NN_planned)"
                )
            found.append(ManeuverSlot(int(m.group(1)), m.group(2), root / name))
        for i, s in enumerate(found, start=1):
            kind = "baseline" if i <= self.n_baseline else "planned"
            if s.index != i or s.kind != kind:
                raise SortieError(f"{s.path}: out of sequence, expected {i:02d}_{kind}")
        # The cycle only ever adds a folder after the previous one was recorded and updated,
        # and update only runs on a recording: anything else is a file deleted or moved by
        # hand, and deriving the phase from it would fly a card twice or skip one.
        folders = [str(s.path) for s in found]
        recorded = [os.path.exists(os.path.join(f, TELEMETRY_FILE)) for f in folders]
        updated = [os.path.exists(os.path.join(f, DEBRIEF_FILE)) for f in folders]
        for s, rec, upd in zip(found, recorded, updated, strict=True):
            if upd and not rec:
                raise SortieError(
                    f"{s.telemetry_path}: missing although {s.debrief_path.name} exists "
                    "(moved or deleted by hand?); put the recording back"
                )
        for s, rec, upd in zip(found[:-1], recorded, updated, strict=False):
            if not upd:
                missing = s.debrief_path if rec else s.telemetry_path
                raise SortieError(
                    f"{missing}: missing although later maneuvers exist (moved or deleted by "
                    "hand?); put it back"
                )
        return found

    # ---- phase

    @property
    def has_model(self) -> bool:
        return self.model.fitted

    @property
    def phase(self) -> Phase:
        slots = self.slots()
        last = slots[-1] if slots else None
        if last is not None and last.recorded and not last.updated:
            return Phase.UPDATE
        if last is not None and not last.recorded:
            return Phase.FLY
        # slots() checked that every folder but the last is updated, and the last is here
        done = {k: sum(1 for s in slots if s.kind == k) for k in KINDS}
        if done["baseline"] < self.n_baseline:
            return Phase.FLY
        if not self.has_model:
            if done["planned"] or any(s.kind == "planned" for s in slots):
                # rebuilding from the baselines alone would silently drop the planned data
                raise SortieError(
                    f"{self.model.belief_file()}: missing although planned maneuvers exist "
                    "(moved or deleted by hand?); put it back"
                )
            return Phase.FIT_BASELINE
        if done["planned"] < self.n_planned and not self.end_path.exists():
            return Phase.PLAN
        return Phase.DONE

    def next_command(self) -> str:
        ph = self.phase
        if ph is Phase.DONE or (ph is Phase.FLY and self.is_import):
            return f"ftplan report {self.path}"
        if ph is Phase.UPDATE and not has_data_rows(self.slots()[-1].telemetry_path):
            return f"ftplan fly {self.path} --force"  # header only: nothing to update from
        return f"ftplan {ph.value} {self.path}"

    @property
    def is_import(self) -> bool:
        return self.source == IMPORT_SOURCE

    def require_flyable(self) -> None:
        """Imported sorties hold recorded flight-test data: nothing is flown or recorded there."""
        if self.is_import:
            raise SortieError(
                f"{self.path}: an imported sortie (source: import) is read-only to `ftplan fly`; "
                f"fly its card on the aircraft, or run `ftplan report {self.path} --validate`"
            )

    def require_phase(self, command: str, *allowed: Phase) -> Phase:
        """Raise a one-line SortieError unless the sortie is in one of the allowed phases."""
        ph = self.phase
        if ph in allowed:
            return ph
        if ph is Phase.DONE:
            raise SortieError(
                f"{self.path}: the sortie is complete; `ftplan {command}` has "
                f"nothing to do (run `ftplan report {self.path}`)"
            )
        raise SortieError(
            f"{self.path}: phase is '{ph.value}', not ready for `ftplan {command}`; "
            f"run `{self.next_command()}` first"
        )

    # ---- cards

    def pending_slot(self) -> ManeuverSlot | None:
        """The newest maneuver folder if its card has not been recorded yet."""
        slots = self.slots()
        if slots and not slots[-1].recorded:
            return slots[-1]
        return None

    def write_card(self, card: Card) -> ManeuverSlot:
        slot = self.slot_for(card.index)
        if slot.kind != card.kind:
            raise SortieError(f"card {card.index} is {card.kind} but slot is {slot.kind}")
        if slot.recorded:
            raise SortieError(f"{slot.telemetry_path}: already recorded; its card cannot change")
        self._check_card(card, slot.card_path)
        atomic_write_yaml(slot.card_path, card.to_dict())
        self.log("card", index=card.index, kind=card.kind, maneuver=card.maneuver.to_dict())
        return slot

    def read_card(self, slot: ManeuverSlot) -> Card:
        data = read_mapping(slot.card_path)
        try:
            card: Card = build(Card, data, slot.card_path)
        except ConfigError as e:
            raise SortieError(str(e)) from None
        if card.index != slot.index or card.kind != slot.kind:
            raise SortieError(
                f"{slot.card_path}: index/kind {card.index}/{card.kind} do not "
                f"match the folder {slot.path.name}"
            )
        self._check_card(card, slot.card_path)
        return card

    def _check_card(self, card: Card, where: Path) -> None:
        """Refuse a card beyond the aircraft's limits or the action space (ftplan/limits.py)."""
        limits = AircraftLimits.of(self.settings.aircraft)
        # An imported card records what was flown (e.g. a T-38 event at M0.48 pulled at 0.2 g/s),
        # not a choice from the action space: only the aircraft's limits apply to it.
        space = None if self.is_import else self.settings.action_space
        why = check_card(card, limits, space)
        if why:
            raise SortieError(f"{where}: {'; '.join(why)} (hand-edited? the card is refused)")

    def cards(self) -> list[Card]:
        return [self.read_card(s) for s in self.slots() if s.card_path.exists()]

    # ---- debriefs

    def read_debrief(self, slot: ManeuverSlot) -> Debrief:
        return Debrief.from_dict(read_mapping(slot.debrief_path), slot.debrief_path)

    def debriefs(self) -> list[Debrief]:
        return [self.read_debrief(s) for s in self.slots() if s.updated]

    # ---- event log

    def log(self, event: str, **fields: Any) -> None:
        """Append one event (fsync'd) to events.jsonl; the log is never rewritten."""
        append_event(self.path / "events.jsonl", event, fields)

    def events(self) -> list[dict[str, Any]]:
        return read_events(self.path / "events.jsonl")

    # ---- convenience

    def iter_recorded(self) -> Iterator[ManeuverSlot]:
        yield from (s for s in self.slots() if s.recorded)

    def __repr__(self) -> str:
        return f"Sortie({str(self.path)!r}, policy={self.policy!r})"
