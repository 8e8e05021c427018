"""Durable telemetry recording: one CSV per maneuver, append-only, flushed at least once a second.

File format (engineering units, the debrief's flat table, facts.md §5): a header row of
``name [unit]`` columns in channel order plus ``maneuver_id``, then one row per frame.
NaN is written as an empty cell. Rows are flushed and fsynced at least once a second and on
close, so a process killed mid-maneuver leaves every row up to the last flush readable; a
torn last line is dropped on reading.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ftplan.core.boundedio import clip, read_bounded
from ftplan.core.durability import sync_file
from ftplan.core.errors import ConfigError, FtplanError
from ftplan.core.fileio import move_aside
from ftplan.telemetry.channels import CHANNELS, Channel

MANEUVER_COLUMN = "maneuver_id"


class RecordingError(FtplanError):
    """A telemetry CSV cannot be written or read (exists, corrupt, unreadable)."""


def _header_cell(c: Channel) -> str:
    return f"{c.name} [{c.unit}]"


def _cell(v: float | None) -> str:
    if v is None or not math.isfinite(v):
        return ""
    return repr(float(v))  # shortest round-trip text of the double


class Recorder:
    """Append frames of one maneuver to `csv_path` (thread-safe).

    Refuses an existing non-empty file unless force=True; then the old file is moved into
    discarded/ beside it (fileio.move_aside, never destroyed). Each row is handed to the OS as
    it is written (a killed process loses nothing but possibly a torn last line); rows are
    fsynced (safe from power loss) at least every ``flush_every_s`` <= 1 s, by a background
    timer during silences, and on close.
    """

    def __init__(
        self,
        csv_path: str | Path,
        maneuver_id: str,
        channels: Sequence[Channel] = CHANNELS,
        *,
        force: bool = False,
        flush_every_s: float = 0.5,
        fsync: bool = True,
    ) -> None:
        if "," in maneuver_id or "\n" in maneuver_id or "\r" in maneuver_id:
            raise RecordingError(f"maneuver id {maneuver_id!r} may not contain commas or newlines")
        self.path = Path(csv_path)
        self.maneuver_id = maneuver_id
        self.channels = tuple(channels)
        self.flush_every_s = min(max(flush_every_s, 0.01), 1.0)  # contract: at least once a second
        self.fsync = fsync
        self.moved_aside: Path | None = None
        self.rows = 0  # rows written (already with the OS: they survive the process dying)
        self.rows_flushed = 0  # rows fsynced: they survive a power cut too
        self._lock = threading.Lock()
        if self.path.exists() and self.path.stat().st_size > 0:
            if not force:
                raise RecordingError(
                    f"{self.path}: telemetry already recorded here; refusing to overwrite "
                    "(use force to move it aside and start again)"
                )
            self.moved_aside = move_aside(self.path)
        elif self.path.exists():
            self.path.unlink()  # an empty file holds nothing to protect
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            # "x": exclusive create, so a concurrent recorder cannot interleave into this file;
            # line buffering: every row reaches the OS in one write.
            self._f = open(self.path, "x", encoding="ascii", newline="", buffering=1)  # noqa: SIM115
            header = [_header_cell(c) for c in self.channels] + [MANEUVER_COLUMN]
            self._f.write(",".join(header) + "\n")
            self._sync()
        except OSError as e:
            raise RecordingError(f"{self.path}: cannot create: {e.strerror or e}") from None
        self._suffix = "," + maneuver_id + "\n"
        self._closed = threading.Event()
        self._timer = threading.Thread(target=self._sync_loop, name="ftplan-recorder", daemon=True)
        self._timer.start()

    @property
    def closed(self) -> bool:
        return self._f.closed

    def write(self, frame: Mapping[str, float]) -> None:
        """Append one frame (missing or NaN channels are empty cells); fsyncs when due."""
        row = ",".join(_cell(frame.get(c.name)) for c in self.channels) + self._suffix
        with self._lock:
            if self._f.closed:
                raise RecordingError(f"{self.path}: recorder is closed")
            try:
                self._f.write(row)
                self.rows += 1
                if time.monotonic() - self._last_sync >= self.flush_every_s:
                    self._sync()
            except OSError as e:
                raise RecordingError(f"{self.path}: write failed: {e.strerror or e}") from None

    def flush(self) -> None:
        with self._lock:
            if not self._f.closed:
                self._sync()

    def _sync(self) -> None:
        self._f.flush()
        if self.fsync:
            sync_file(self._f.fileno())
        self.rows_flushed = self.rows
        self._last_sync = time.monotonic()

    def _sync_loop(self) -> None:
        # During a silence no write() comes to trigger the fsync: do it from here.
        while not self._closed.wait(self.flush_every_s):
            with self._lock:
                if self._f.closed or self.rows_flushed == self.rows:
                    continue
                with contextlib.suppress(OSError):  # the next write() reports it
                    self._sync()

    def close(self) -> None:
        with self._lock:
            if self._f.closed:
                return
            self._closed.set()
            try:
                self._sync()
            except OSError as e:
                raise RecordingError(
                    f"{self.path}: final flush failed: {e.strerror or e}"
                ) from None
            finally:
                self._f.close()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------- reading


def has_data_rows(csv_path: str | Path) -> bool:
    """Whether a telemetry CSV holds a complete row beyond its header (a fly killed before
    any data leaves the header alone)."""
    if not Path(csv_path).is_file():
        return True  # a FIFO would block open(); let the reader name the problem
    try:
        with open(csv_path, "rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return True
    first = head.find(b"\n")
    return first >= 0 and head.find(b"\n", first + 1) >= 0


@dataclass(frozen=True)
class Telemetry:
    """A recorded maneuver: float columns keyed by channel name, the maneuver id, provenance."""

    columns: dict[str, np.ndarray]
    maneuver_id: str
    units: dict[str, str]
    path: str = ""
    dropped_partial_line: bool = False

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: object) -> bool:
        return name in self.columns

    def __len__(self) -> int:
        return len(self.columns["time_s"]) if "time_s" in self.columns else 0

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(self.columns)


def _parse_header(line: str, path: Path) -> tuple[list[str], dict[str, str]]:
    cells = line.rstrip("\r\n").split(",")
    if not cells or cells[-1] != MANEUVER_COLUMN:
        raise RecordingError(f"{path}: line 1: bad header (last column must be {MANEUVER_COLUMN})")
    names, units = [], {}
    for cell in cells[:-1]:
        name, sep, rest = cell.partition(" [")
        if not sep or not rest.endswith("]") or not name:
            raise RecordingError(f"{path}: line 1: bad header cell {clip(cell)}")
        if name in units:
            raise RecordingError(f"{path}: line 1: column {clip(name)} appears twice")
        names.append(name)
        units[name] = rest[:-1]
    if "time_s" not in units:
        raise RecordingError(f"{path}: line 1: bad header (no time_s column)")
    return names, units


def read_telemetry(csv_path: str | Path) -> Telemetry:
    """Load a recorder CSV. A torn last line (killed mid-write) is dropped; anything else
    malformed raises RecordingError naming the file and line."""
    path = Path(csv_path)
    try:
        data = read_bounded(path)  # regular file, size cap: never a FIFO hang
    except ConfigError as e:
        raise RecordingError(str(e)) from None
    return parse_telemetry(data, path)


def parse_telemetry(data: bytes, path: Path) -> Telemetry:
    """A recorder CSV's bytes (read from `path`, named in errors) as read_telemetry reads them."""
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise RecordingError(f"{path}: not a telemetry CSV (non-ASCII bytes)") from None
    lines = text.split("\n")
    # Every complete row ends in "\n"; whatever follows the last newline is a torn write.
    partial = lines.pop() != ""
    if not lines:
        raise RecordingError(f"{path}: empty file (no header)")
    names, units = _parse_header(lines[0], path)
    ncol = len(names) + 1
    rows: list[list[float]] = []
    maneuver_id = ""
    for lineno, line in enumerate(lines[1:], start=2):
        cells = line.rstrip("\r").split(",")
        if len(cells) != ncol:
            raise RecordingError(f"{path}: line {lineno}: {len(cells)} cells, expected {ncol}")
        mid = cells[-1]
        if maneuver_id and mid != maneuver_id:
            raise RecordingError(
                f"{path}: line {lineno}: maneuver id {clip(mid)} != {clip(maneuver_id)}"
            )
        maneuver_id = mid
        try:
            rows.append([float(c) if c else math.nan for c in cells[:-1]])
        except ValueError:
            raise RecordingError(f"{path}: line {lineno}: non-numeric cell") from None
    data = np.array(rows, dtype=float).reshape(len(rows), len(names))
    columns = {name: data[:, j].copy() for j, name in enumerate(names)}
    return Telemetry(columns, maneuver_id, units, str(path), partial)


# --------------------------------------------------------------------------- gaps


def find_gaps(
    time_s: Sequence[float] | np.ndarray, rate_hz: float = 5.0
) -> list[tuple[float, float]]:
    """(t_start, t_end) of every interval longer than 1.5 sample periods (a missed sample)."""
    t = np.asarray(time_s, dtype=float)
    t = t[np.isfinite(t)]
    if t.size < 2:
        return []
    dt = np.diff(t)
    idx = np.nonzero(dt > 1.5 / rate_hz)[0]
    return [(float(t[i]), float(t[i + 1])) for i in idx]


@dataclass(frozen=True)
class GapSummary:
    """What the debrief says about the stream's continuity."""

    samples: int
    duration_s: float
    expected_samples: int
    gaps: tuple[tuple[float, float], ...]
    missing_samples: int
    longest_gap_s: float

    def line(self) -> str:
        if not self.gaps:
            return f"{self.samples} samples over {self.duration_s:.1f} s, no gaps"
        return (
            f"{self.samples} samples over {self.duration_s:.1f} s, {len(self.gaps)} gap(s), "
            f"~{self.missing_samples} samples missing, longest {self.longest_gap_s:.2f} s"
        )


def gap_summary(time_s: Sequence[float] | np.ndarray, rate_hz: float = 5.0) -> GapSummary:
    t = np.asarray(time_s, dtype=float)
    t = t[np.isfinite(t)]
    gaps = find_gaps(t, rate_hz)
    duration = float(t[-1] - t[0]) if t.size >= 2 else 0.0
    period = 1.0 / rate_hz
    # A gap of length L held round(L/period) - 1 missed samples.
    missing = sum(max(0, round((b - a) / period) - 1) for a, b in gaps)
    return GapSummary(
        samples=int(t.size),
        duration_s=duration,
        expected_samples=int(round(duration / period)) + 1 if t.size else 0,
        gaps=tuple(gaps),
        missing_samples=int(missing),
        longest_gap_s=max((b - a for a, b in gaps), default=0.0),
    )
