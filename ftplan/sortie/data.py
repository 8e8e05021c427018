"""Recordings as the cycle reads them: checked telemetry, GP training data, where the
aircraft was left (fuel, Mach), and the stand-in's truth on the grid (evaluation only)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ftplan.aero.moment import cm_from_telemetry
from ftplan.belief import STATE_NAMES
from ftplan.core.boundedio import read_bounded
from ftplan.core.errors import ConfigError, SortieError
from ftplan.core.fileio import read_mapping
from ftplan.settings import Aircraft, Settings
from ftplan.sortie import acceptance
from ftplan.sortie.folder import ManeuverSlot, Sortie
from ftplan.telemetry.channels import CHANNELS
from ftplan.telemetry.recorder import RecordingError, Telemetry, parse_telemetry, read_telemetry


def telemetry(slot: ManeuverSlot, data: bytes | None = None) -> Telemetry:
    """A maneuver's recording, with every required column and at least two rows (data: the
    file's bytes, when already read)."""
    # not yet debriefed: the way on is to fly the card again (--force keeps the bad file aside)
    hint = "" if slot.updated else f"; `ftplan fly {slot.path.parent.parent} --force` redoes it"
    try:
        if data is None:
            tel = read_telemetry(slot.telemetry_path)
        else:
            tel = parse_telemetry(data, Path(slot.telemetry_path))
    except RecordingError as e:
        raise SortieError(f"{e}{hint}") from None
    # The recorder always writes every channel's column (empty cells when not sent), so a
    # missing one means the file was edited by hand; say so instead of a KeyError later.
    missing = [c.name for c in CHANNELS if c.required and c.name not in tel]
    if missing:
        raise SortieError(
            f"{slot.telemetry_path}: missing column(s) {', '.join(missing)} (hand-edited? the "
            f"recorder writes every channel){hint}"
        )
    if len(tel) < 2:
        raise SortieError(
            f"{slot.telemetry_path}: {len(tel)} row(s) recorded; fly the card again with "
            f"`ftplan fly {slot.path.parent.parent} --force`"
        )
    return tel


# Cleaned recordings this process has read, by file: (the file's bytes, aircraft, telemetry).
# Every update refits the cost models on all flown cards (cost_model.refit), which re-parsed
# and re-cleaned each earlier recording once per card: O(cards^2), ~4% of a 60-card sortie.
# Keyed on the bytes themselves (a read from the page cache and a compare), not on mtime: a
# hit is what parsing the file would give, whatever wrote it. Entries are read-only, so a
# caller cannot corrupt the next one's copy. Bounded: one long sortie's recordings per process.
_CLEAN_CACHE: dict[Path, tuple[bytes, Aircraft, Telemetry]] = {}
_CLEAN_CACHE_SIZE = 256


def clean_telemetry(slot: ManeuverSlot, settings: Settings) -> Telemetry:
    """The rows of a recording that may reach the model (acceptance.clean)."""
    path = Path(slot.telemetry_path).absolute()
    try:
        data = read_bounded(path)
    except (ConfigError, OSError):
        data = None  # telemetry() below says what is wrong with the file
    hit = _CLEAN_CACHE.get(path)
    if hit is not None and hit[0] == data and hit[1] == settings.aircraft:
        return _view(hit[2])
    tel = acceptance.clean(telemetry(slot, data), settings.aircraft).telemetry
    if data is not None:
        for col in tel.columns.values():
            col.flags.writeable = False
        _CLEAN_CACHE.pop(path, None)
        _CLEAN_CACHE[path] = (data, settings.aircraft, tel)
        while len(_CLEAN_CACHE) > _CLEAN_CACHE_SIZE:
            _CLEAN_CACHE.pop(next(iter(_CLEAN_CACHE)))
        return _view(tel)
    return tel


def _view(tel: Telemetry) -> Telemetry:
    """A Telemetry of its own over the cached (read-only) columns."""
    return dataclasses.replace(tel, columns=dict(tel.columns), units=dict(tel.units))


def recording_source(sortie: Sortie, slot: ManeuverSlot) -> str:
    """Where a maneuver was flown: recording.yaml's source, else the sortie's."""
    if slot.recording_path.exists():
        return str(read_mapping(slot.recording_path).get("source", sortie.source))
    return sortie.source


def training_data(tel: Telemetry, settings: Settings) -> tuple[np.ndarray, np.ndarray, str]:
    """GP inputs (STATE_NAMES order) and Cm targets from one recording (truth never used)."""
    missing = [k for k in STATE_NAMES if k not in tel]
    if missing:
        raise SortieError(f"{tel.path}: missing channel(s) {', '.join(missing)}")
    x = np.column_stack([tel[k] for k in STATE_NAMES])
    cm, method = cm_from_telemetry(tel.columns, settings.aircraft)
    cm = np.asarray(cm, dtype=float)
    ok = np.all(np.isfinite(x), axis=1) & np.isfinite(cm)
    if ok.sum() < 2:
        raise SortieError(f"{tel.path}: fewer than 2 rows with a complete GP state and Cm")
    return x[ok], cm[ok], str(method)


def gp_training_data(tel: Telemetry, settings: Settings) -> tuple[np.ndarray, np.ndarray, str]:
    """training_data thinned to every gp.train_stride-th complete sample (the first kept): what
    the GP is fitted and conditioned on. Validation keeps whole time histories (training_data)."""
    x, y, method = training_data(tel, settings)
    k = settings.gp.train_stride
    return x[::k], y[::k], method


def last_fuel_and_mach(sortie: Sortie, before: int | None = None) -> tuple[float, float] | None:
    """Fuel and Mach at the last row of the newest recording (optionally before index)."""
    slots = [s for s in sortie.slots() if s.recorded and (before is None or s.index < before)]
    if not slots:
        return None
    tel = clean_telemetry(slots[-1], sortie.settings)
    fuel = tel["fuel_lb"][np.isfinite(tel["fuel_lb"])]
    mach = tel["mach"][np.isfinite(tel["mach"])]
    if fuel.size == 0 or mach.size == 0:
        raise SortieError(f"{slots[-1].telemetry_path}: no fuel or Mach values")
    return float(fuel[-1]), float(mach[-1])


def fuel_and_mach_now(sortie: Sortie) -> tuple[float, float]:
    """Where the aircraft is: after the newest recording, or, before any (a program's sortie
    without baseline cards), at the sortie's start as the stand-in begins it: the configured
    initial fuel at the first baseline card's Mach."""
    last = last_fuel_and_mach(sortie)
    if last is not None:
        return last
    s = sortie.settings
    return s.flight.initial_fuel_lb, s.baseline[0].mach if s.baseline else 0.7


def grid_truth(sortie: Sortie, grid: np.ndarray) -> np.ndarray | None:
    """The stand-in's true Cm on the grid (evaluation only, never fed to the GP); None unless
    every maneuver was flown on the stand-in."""
    if any(recording_source(sortie, s) != "sim" for s in sortie.iter_recorded()):
        return None
    if sortie.source != "sim" and not any(True for _ in sortie.iter_recorded()):
        return None  # nothing flown yet (a program's sortie): the sortie's source decides
    from ftplan.sim.truth import true_cm  # JSBSim only where the stand-in flew
    from ftplan.sim.truths import sortie_truth  # the aircraft it flew (configs/truths/)

    return np.asarray(true_cm(grid, sortie.settings, sortie_truth(sortie)), dtype=float)
