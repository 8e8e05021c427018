"""`ftplan import`: a flight-test time history into a sortie folder, one maneuver per event.

The imported events become the sortie's baseline cards (card.yaml describes what was flown:
median Mach, Nz extremes, typical pull and push rates), each with the recorder's CSV
(telemetry.csv, the tank channels added), a recording.yaml with `source: import` and where the
rows came from, and a debrief. The sortie is then in phase fit-baseline: `fit-baseline`,
`plan` and `report` work as on any sortie; `fly` refuses it (sortie.yaml `source: import`).

The folder is built beside the target under a temporary name and renamed into place at the
end, so a failed import leaves nothing half-made.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ftplan.core.errors import ConfigError, SortieError
from ftplan.core.fileio import atomic_write_yaml, now_iso
from ftplan.importer.mapping import TANK_CHANNEL_SPECS, ImportMap, load_import_map
from ftplan.importer.table import ImportedEvent, ImportError_, read_events
from ftplan.maneuvers.card import Maneuver
from ftplan.settings import Settings, deep_merge, load_settings, profile_overlay
from ftplan.sortie.debrief import flight_quality
from ftplan.sortie.folder import IMPORT_SOURCE, Card, Sortie
from ftplan.telemetry.channels import CHANNELS
from ftplan.telemetry.recorder import Recorder

IMPORT_CHANNELS = CHANNELS + TANK_CHANNEL_SPECS


@dataclass(frozen=True)
class ImportedManeuver:
    index: int
    event: str
    rows: int
    lines: str  # "first-last" CSV lines
    maneuver: Maneuver
    duration_s: float


@dataclass(frozen=True)
class ImportSummary:
    sortie: str
    source_file: str
    sha256: str
    map: str
    aircraft: str
    maneuvers: tuple[ImportedManeuver, ...]


def flown_maneuver(event: ImportedEvent) -> Maneuver:
    """What the event flew, as a card: median Mach, Nz max/min (0.1 g), and the 90th percentile
    of the Nz rate up and down (0.1 g/s) - a description for tables and the planner's start
    state, not a command anyone followed."""
    c = event.columns
    nz, t = c["nz_g"], c["time_s"]
    g_peak, g_min = round(float(nz.max()), 1) + 0.0, round(float(nz.min()), 1) + 0.0  # no -0.0
    if not g_peak > 1.0 > g_min:
        raise ImportError_(
            f"event {event.event}: Nz {nz.min():.2f}..{nz.max():.2f} g does not cross 1 g both "
            "ways; not a porpoise (choose the events with --events)"
        )
    rate = np.gradient(nz, t)
    up = rate[rate > 0]
    down = -rate[rate < 0]
    return Maneuver(
        mach=round(float(np.median(c["mach"])), 2),
        gdot_up=max(0.1, round(float(np.percentile(up, 90)), 1) if up.size else 0.1),
        gdot_down=-max(0.1, round(float(np.percentile(down, 90)), 1) if down.size else 0.1),
        g_peak=g_peak,
        g_min=g_min,
    )


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _prepare_target(out: Path) -> None:
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise SortieError(f"{out}: already exists and is not empty; choose a new folder")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SortieError(f"{out.parent}: cannot create the folder: {e.strerror}") from None


def import_flight_test(
    csv_path: str | Path,
    out_dir: str | Path,
    map_path: str | Path,
    events: list[str] | None = None,
    *,
    policy: str = "mcts",
    seed: int = 0,
    config: str | Path | None = None,
    profile: str | None = None,
) -> ImportSummary:
    """Import the events of a flight-test CSV into a new sortie folder out_dir.

    Settings: the base file, then the profile overlay (if any), then the map's own `settings:`
    block (aircraft-specific, so it wins), then the events as the baseline."""
    csv_path, out = Path(csv_path), Path(out_dir)
    imap: ImportMap = load_import_map(map_path)
    evs = read_events(csv_path, imap, events)
    maneuvers = [flown_maneuver(e) for e in evs]
    overrides = deep_merge(profile_overlay(profile) if profile else {}, imap.settings, Settings)
    overrides = deep_merge(overrides, {"baseline": [m.to_dict() for m in maneuvers]}, Settings)
    try:
        settings = load_settings(config, overrides=overrides)
    except ConfigError as e:
        raise ConfigError(f"{e} (with the settings: block of {imap.source})") from None
    _prepare_target(out)
    digest = _sha256(csv_path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.importing-", dir=out.parent))
    try:
        sortie = Sortie.create(tmp, policy, settings, seed=seed, source=IMPORT_SOURCE)
        done = [_write_event(sortie, i, e, m, csv_path) for i, (e, m) in enumerate(
            zip(evs, maneuvers, strict=True), start=1)]  # fmt: skip
        sortie.log("imported", file=str(csv_path), sha256=digest, map=imap.source,
                   events=[e.event for e in evs])  # fmt: skip
        if out.exists():
            out.rmdir()  # empty (checked above): os.replace needs it gone on some platforms
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            shutil.rmtree(tmp)
        raise
    return ImportSummary(
        sortie=str(out),
        source_file=str(csv_path),
        sha256=digest,
        map=imap.source,
        aircraft=settings.aircraft.name,
        maneuvers=tuple(done),
    )


def _write_event(
    sortie: Sortie, index: int, ev: ImportedEvent, m: Maneuver, csv_path: Path
) -> ImportedManeuver:
    slot = sortie.slot_for(index)
    c = ev.columns
    duration = float(c["time_s"][-1] - c["time_s"][0])
    card = Card(
        index=index,
        kind="baseline",
        k=index,
        total=sortie.n_baseline,
        maneuver=m,
        expected_duration_s=duration,
        rationale=f"imported: event {ev.event} of {csv_path.name}, lines {ev.first_line}-"
        f"{ev.last_line}",
    )
    sortie.write_card(card)
    started = now_iso()
    with Recorder(slot.telemetry_path, m.id, IMPORT_CHANNELS) as rec:
        for i in range(ev.rows):
            rec.write({k: float(v[i]) for k, v in c.items()})
    atomic_write_yaml(
        slot.recording_path,
        {"index": index, "kind": "baseline", "maneuver_id": m.id, "source": IMPORT_SOURCE,
         "frames": ev.rows, "duration_s": duration, "started": started, "ended": now_iso(),
         "reason": "complete", "path": str(slot.telemetry_path.relative_to(sortie.path)),
         "problems": [], "imported_from": {"file": str(csv_path), "event": ev.event,
                                          "lines": [ev.first_line, ev.last_line]}},
    )  # fmt: skip
    prev_slots = [s for s in sortie.slots() if s.index < index]
    prev_fuel = sortie.read_debrief(prev_slots[-1]).fuel_end_lb if prev_slots else None
    d = flight_quality(index, "baseline", m, sortie.settings.flight, c, IMPORT_SOURCE, prev_fuel)
    # no card was flown: there is no commanded profile to compare the pilot's Nz with
    d = dataclasses.replace(d, nz_rms_error_g=None, nz_max_error_g=None, align_lag_s=None)
    atomic_write_yaml(slot.debrief_path, d.to_dict())
    sortie.log("recording_closed", index=index, frames=ev.rows, reason="complete", problems=[])
    return ImportedManeuver(index, ev.event, ev.rows, f"{ev.first_line}-{ev.last_line}", m,
                            duration)  # fmt: skip
