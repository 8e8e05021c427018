"""Read a flight-test CSV through an import map into per-event channel columns (internal units).

The CSV is a flat engineering-unit table (facts.md section 5): one header row (a UTF-8 BOM is
allowed), one row per sample, a time column and an event-tag column. Every problem is one line
naming the file and the column (and the line, for a bad cell): a column the map needs is
missing, a cell is empty or not a number, time does not increase within an event, an event
asked for is not in the file. Nothing is silently dropped or filled in.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ftplan.core.atmosphere import density_slugft3, temperature_k
from ftplan.core.errors import FtplanError
from ftplan.importer.mapping import TANK_CHANNELS, TEMPERATURE_UNITS, ImportMap
from ftplan.telemetry.channels import CHANNEL_NAMES
from ftplan.telemetry.xplane import UNITS


class ImportError_(FtplanError):  # noqa: N801 - ImportError is a builtin
    """The flight-test file cannot be imported as mapped (one line naming file and column)."""


@dataclass(frozen=True)
class ImportedEvent:
    """One tagged event: its channel columns in internal units and where it came from."""

    event: str
    first_line: int  # 1-based line numbers in the CSV (the header is line 1)
    last_line: int
    columns: dict[str, np.ndarray] = field(repr=False)

    @property
    def rows(self) -> int:
        return int(self.columns["time_s"].size)


def _event_label(text: str) -> str:
    """'2', '2.0' and ' 2' are the same event."""
    t = text.strip()
    try:
        v = float(t)
    except ValueError:
        return t
    return str(int(v)) if math.isfinite(v) and v == int(v) else t


def _read_table(path: Path, imap: ImportMap) -> tuple[list[str], dict[str, np.ndarray]]:
    """(event label per row, {needed column: float array}); one-line errors."""
    try:
        f = open(path, encoding="utf-8-sig", newline="")  # noqa: SIM115 - utf-8-sig: drops a BOM
    except OSError as e:
        raise ImportError_(f"{path}: cannot read: {e.strerror}") from None
    need = imap.columns_needed()
    with f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise ImportError_(f"{path}: empty file (no header row)") from None
        except (UnicodeDecodeError, csv.Error) as e:
            raise ImportError_(f"{path}: not a readable CSV ({e.__class__.__name__})") from None
        where = {name: i for i, name in enumerate(header)}
        for col, used_by in need.items():
            if col not in where:
                raise ImportError_(f"{path}: no column {col!r} (the map's {used_by} needs it)")
        numeric = [c for c in need if c != imap.event.column]
        values: dict[str, list[float]] = {c: [] for c in numeric}
        events: list[str] = []
        ev_i = where[imap.event.column]
        try:
            for line, row in enumerate(reader, start=2):
                if not row or all(not c.strip() for c in row):
                    continue  # a blank line, e.g. at the end of the file
                if len(row) != len(header):
                    raise ImportError_(
                        f"{path}: line {line}: {len(row)} cells, the header has {len(header)}"
                    )
                events.append(_event_label(row[ev_i]))
                for c in numeric:
                    cell = row[where[c]].strip()
                    try:
                        v = float(cell)
                    except ValueError:
                        what = "empty" if not cell else f"{cell!r} is not a number"
                        raise ImportError_(f"{path}: line {line}: column {c}: {what}") from None
                    if not math.isfinite(v):
                        raise ImportError_(f"{path}: line {line}: column {c}: {cell!r}")
                    values[c].append(v)
        except (UnicodeDecodeError, csv.Error) as e:
            raise ImportError_(f"{path}: not a readable CSV ({e.__class__.__name__})") from None
    if not events:
        raise ImportError_(f"{path}: no data rows")
    return events, {c: np.array(v) for c, v in values.items()}


def _channels(imap: ImportMap, table: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Every channel of the file in internal units, biases removed, rho and qbar derived."""
    n = next(iter(table.values())).size
    out = {name: np.full(n, math.nan) for name in CHANNEL_NAMES}
    for ch, cm in imap.channels.items():
        v = sum(table[c] for c in cm.columns) * UNITS[cm.unit]
        if cm.remove_bias:
            v = v - v[: imap.bias_rows].mean()  # sensor bias: the file's first steady rows
        out[ch] = np.asarray(v, float)
    out["time_s"] = table[imap.time.column] * UNITS[imap.time.unit]
    h_p = out["alt_ft"]
    if imap.density.method == "density_altitude":
        d = imap.density
        t_k = table[d.temperature_column] + TEMPERATURE_UNITS[d.temperature_unit]
        h_d = h_p + d.ft_per_kelvin * (t_k - temperature_k(h_p))
        out["rho_slugft3"] = np.asarray(density_slugft3(h_d), float)
    else:
        out["rho_slugft3"] = np.asarray(density_slugft3(h_p), float)
    v = out["vtrue_fps"]
    out["qbar_psf"] = 0.5 * out["rho_slugft3"] * v * v
    return out


def tagged_events(imap: ImportMap, labels: list[str], nz: np.ndarray) -> list[str]:
    """The events selected by default: enough rows and a real Nz excursion (map `event:`)."""
    found = []
    for ev in dict.fromkeys(labels):
        if not ev:
            continue
        idx = np.array([lab == ev for lab in labels])
        if idx.sum() >= imap.event.min_rows and np.ptp(nz[idx]) >= imap.event.min_nz_span_g:
            found.append(ev)
    return found


def read_events(
    path: str | Path, imap: ImportMap, events: list[str] | None = None
) -> list[ImportedEvent]:
    """The requested events (default: every tagged rollercoaster) in file order."""
    path = Path(path)
    labels, table = _read_table(path, imap)
    cols = _channels(imap, table)
    present = list(dict.fromkeys(lab for lab in labels if lab))
    if events is None:
        wanted = tagged_events(imap, labels, cols["nz_g"])
        if not wanted:
            raise ImportError_(
                f"{path}: column {imap.event.column}: no event has {imap.event.min_rows}+ rows "
                f"and an Nz span of {imap.event.min_nz_span_g:g} g (events: {', '.join(present)})"
            )
    else:
        wanted = [_event_label(e) for e in events]
        absent = [e for e in wanted if e not in present]
        if absent:
            raise ImportError_(
                f"{path}: column {imap.event.column}: no event {', '.join(absent)} "
                f"(the file has {', '.join(present)})"
            )
    lab = np.array(labels)
    out = []
    for ev in wanted:
        rows = np.flatnonzero(lab == ev)
        if np.any(np.diff(rows) != 1):
            raise ImportError_(
                f"{path}: column {imap.event.column}: event {ev} is not one contiguous block "
                f"of rows"
            )
        ev_cols = {k: v[rows] for k, v in cols.items() if k in CHANNEL_NAMES or k in TANK_CHANNELS}
        t = ev_cols["time_s"]
        bad = np.flatnonzero(np.diff(t) <= 0)
        if bad.size:
            raise ImportError_(
                f"{path}: line {rows[bad[0] + 1] + 2}: column {imap.time.column}: time does not "
                f"increase within event {ev}"
            )
        if rows.size < 2:
            raise ImportError_(f"{path}: event {ev} has only {rows.size} row")
        out.append(ImportedEvent(ev, int(rows[0]) + 2, int(rows[-1]) + 2, ev_cols))
    return out
