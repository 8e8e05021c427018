"""`ftplan export`: every recorded maneuver of a sortie in one flat engineering-unit table.

One row per 5 Hz frame, all maneuvers in card order, with
- `maneuver` (card number), `kind` (baseline | planned), `maneuver_id` (the recorder's label),
  the card's parameters `card_mach`, `card_gdot_up`, `card_gdot_down`, `card_g_peak`,
  `card_g_min` (the event/maneuver columns a flight-test analysis groups by);
- `irig_time` "DDD:HH:MM:SS.ffffff" (UTC day of year, as IRIG 106 recorders and the T-38 data
  stamp frames) and `delta_irig_s` (seconds since the sortie's first exported frame) beside the
  recorder's own `time_s`. The recorder's clock is relative to its listener, so the absolute
  stamp is anchored at the recording's `started` wall time (recording.yaml, whole seconds):
  irig = started + (time_s - first time_s of that recording);
- every telemetry channel as recorded (float64, NaN where not sent), units per column;
- the sortie's metadata (aircraft, profile, policy, source, seed, created, ftplan version).

Formats: parquet (pyarrow; pandas.read_parquet), HDF5 (h5py; one dataset per column under
/telemetry with a `unit` attribute, metadata as root attributes, fixed-length ASCII strings so
MATLAB's h5read reads them), CSV (stdlib; `# key: value` metadata lines, then one header line
of plain names: pandas.read_csv(path, comment="#"), MATLAB readtable(..., "CommentStyle", "#")).
Floats are written so that they read back bit-identical to the recorded CSVs.
"""

from __future__ import annotations

import csv
import datetime as dt
import json
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ftplan.core.errors import FtplanError, SortieError
from ftplan.core.fileio import read_mapping
from ftplan.sortie.folder import Sortie
from ftplan.telemetry.recorder import RecordingError, read_telemetry

FORMATS = ("parquet", "hdf5", "csv")
EXTRA = "pip install 'ftplan[export]'"
CARD_FIELDS = ("mach", "gdot_up", "gdot_down", "g_peak", "g_min")
# (name, unit) of the columns export adds in front of the telemetry channels
EVENT_COLUMNS = (
    ("maneuver", "-"),
    ("kind", "-"),
    ("maneuver_id", "-"),
    *(
        (f"card_{f}", "g/s" if "gdot" in f else ("g" if f.startswith("g_") else "-"))
        for f in CARD_FIELDS
    ),
    ("irig_time", "DDD:HH:MM:SS.ffffff UTC"),
    ("delta_irig_s", "s"),
)


class ExportError(FtplanError):
    """Export not possible (nothing recorded, a library missing, an output in the way)."""


@dataclass
class ExportTable:
    columns: dict[str, np.ndarray]  # str columns are object arrays, the rest float64 / int64
    units: dict[str, str]
    metadata: dict[str, Any]

    @property
    def rows(self) -> int:
        return len(next(iter(self.columns.values())))


def irig_stamp(t: dt.datetime) -> str:
    """Day-of-year time code, e.g. 346:14:05:33.200000 (UTC)."""
    t = t.astimezone(dt.UTC)
    return f"{t.timetuple().tm_yday:03d}:{t:%H:%M:%S}.{t.microsecond:06d}"


def _started(slot_recording: dict[str, Any], where: Path) -> dt.datetime:
    s = slot_recording.get("started")
    try:
        return dt.datetime.fromisoformat(str(s).replace("Z", "+00:00")).astimezone(dt.UTC)
    except ValueError:
        raise SortieError(f"{where}: started: not an ISO time ({s!r})") from None


def sortie_metadata(sortie: Sortie) -> dict[str, Any]:
    meta = read_mapping(sortie.path / "sortie.yaml")
    return {
        "sortie": sortie.name,
        "aircraft": meta.get("aircraft"),
        # the profile key arrives with the profile loader; older sorties are the paper's
        "profile": meta.get("profile", "paper"),
        "policy": sortie.policy,
        "source": sortie.source,
        "seed": sortie.seed,
        "created": meta.get("created"),
        "ftplan_version": meta.get("ftplan_version"),
        "exported_by": "ftplan export",
    }


def build_table(sortie: Sortie) -> ExportTable:
    """The sortie's recorded maneuvers as one table (see module doc)."""

    parts: list[dict[str, np.ndarray]] = []
    units: dict[str, str] = dict(EVENT_COLUMNS)
    first: dt.datetime | None = None
    for slot in sortie.iter_recorded():
        try:
            tel = read_telemetry(slot.telemetry_path)
        except RecordingError as e:
            raise SortieError(str(e)) from None
        if len(tel) == 0:
            continue
        card = sortie.read_card(slot)
        rec = read_mapping(slot.recording_path) if slot.recording_path.exists() else {}
        if not rec:
            raise SortieError(f"{slot.recording_path}: missing (cannot time-stamp the frames)")
        t, t0 = tel["time_s"], _started(rec, slot.recording_path)
        stamps = [t0 + dt.timedelta(seconds=float(s - t[0])) for s in t]
        first = first or stamps[0]
        n = len(tel)
        part: dict[str, np.ndarray] = {
            "maneuver": np.full(n, slot.index, dtype=np.int64),
            "kind": np.array([slot.kind] * n, dtype=object),
            "maneuver_id": np.array([tel.maneuver_id] * n, dtype=object),
        }
        for f in CARD_FIELDS:
            part[f"card_{f}"] = np.full(n, float(getattr(card.maneuver, f)))
        part["irig_time"] = np.array([irig_stamp(s) for s in stamps], dtype=object)
        part["delta_irig_s"] = np.array([(s - first).total_seconds() for s in stamps])
        for name in tel.channels:
            part[name] = np.asarray(tel[name], dtype=float)
            units.setdefault(name, tel.units.get(name, ""))
        parts.append(part)
    if not parts:
        raise ExportError(f"{sortie.path}: nothing recorded yet (fly a card first)")
    names = list(dict.fromkeys(k for p in parts for k in p))
    columns = {}
    for k in names:  # a channel missing from one recording (older file): NaN there
        columns[k] = np.concatenate(
            [p[k] if k in p else np.full(len(p["maneuver"]), math.nan) for p in parts]
        )
    return ExportTable(columns, {k: units.get(k, "") for k in names}, sortie_metadata(sortie))


# --------------------------------------------------------------------------- writers


def _need(module: str, fmt: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ExportError(f"--format {fmt} needs {module.split('.')[0]}: {EXTRA}") from None


def _write_parquet(table: ExportTable, path: Path) -> None:
    pa = _need("pyarrow", "parquet")
    pq = _need("pyarrow.parquet", "parquet")
    fields, arrays = [], []
    for name, col in table.columns.items():
        arr = pa.array(col.tolist() if col.dtype == object else col)
        fields.append(pa.field(name, arr.type, metadata={"unit": table.units[name]}))
        arrays.append(arr)
    schema = pa.schema(
        fields,
        metadata={
            "ftplan": json.dumps({**table.metadata, "units": table.units}),
            **{k: str(v) for k, v in table.metadata.items()},
        },
    )
    pq.write_table(pa.Table.from_arrays(arrays, schema=schema), path)


def _write_hdf5(table: ExportTable, path: Path) -> None:
    h5py = _need("h5py", "hdf5")
    with h5py.File(path, "w") as f:
        for k, v in table.metadata.items():
            f.attrs[k] = "" if v is None else v if not isinstance(v, str) else np.bytes_(v)
        f.attrs["units_json"] = np.bytes_(json.dumps(table.units))
        g = f.create_group("telemetry")
        g.attrs["columns"] = np.array([np.bytes_(k) for k in table.columns])
        for name, col in table.columns.items():
            data = np.array([s.encode("ascii") for s in col]) if col.dtype == object else col
            ds = g.create_dataset(name, data=data)
            ds.attrs["unit"] = np.bytes_(table.units[name])


def _write_csv(table: ExportTable, path: Path) -> None:
    names = list(table.columns)
    cols = [table.columns[k] for k in names]
    with path.open("w", newline="", encoding="utf-8") as f:
        for k, v in table.metadata.items():
            f.write(f"# {k}: {'' if v is None else v}\n")
        f.write("# units: " + json.dumps(table.units, ensure_ascii=False) + "\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for i in range(table.rows):
            w.writerow(_cell(c[i]) for c in cols)


def _cell(v: Any) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, np.integer):
        return str(int(v))
    x = float(v)
    return "" if math.isnan(x) else repr(x)  # repr: shortest string that reads back exactly


WRITERS: dict[str, Callable[[ExportTable, Path], None]] = {
    "parquet": _write_parquet,
    "hdf5": _write_hdf5,
    "csv": _write_csv,
}


SUFFIXES = {".parquet": "parquet", ".pq": "parquet", ".h5": "hdf5", ".hdf5": "hdf5", ".csv": "csv"}


def format_for(out: Path, fmt: str | None) -> str:
    """The --format given, else the one OUT's suffix names."""
    if fmt is None:
        fmt = SUFFIXES.get(out.suffix.lower())
        if fmt is None:
            raise ExportError(f"{out}: say --format {'|'.join(FORMATS)} (no known file suffix)")
    if fmt not in FORMATS:
        raise ExportError(f"--format {fmt!r}: choose from {', '.join(FORMATS)}")
    return fmt


def export_sortie(
    sortie_dir: str | Path, out: str | Path, fmt: str | None = None, force: bool = False
) -> Path:
    """Write the table to OUT in the format; refuses to replace OUT unless force (atomic)."""
    out = Path(out)
    fmt = format_for(out, fmt)
    if out.is_dir():
        raise ExportError(f"{out}: is a folder; give a file name")
    if out.exists() and not force:
        raise ExportError(f"{out}: exists (use --force to replace it)")
    if fmt == "parquet":
        _need("pyarrow.parquet", fmt)
    elif fmt == "hdf5":
        _need("h5py", fmt)
    table = build_table(Sortie.load(sortie_dir))
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        WRITERS[fmt](table, Path(tmp))
        os.replace(tmp, out)
    finally:
        Path(tmp).unlink(missing_ok=True)
    return out
