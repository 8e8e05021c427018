"""A sortie's event log, events.jsonl: append-only, one JSON object per line, never rewritten.

Each append is fsync'd; a line cut short by a killed process is dropped before the next append
and skipped when read, so the log stays readable (ftplan.fileio.drop_torn_tail).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ftplan.core.boundedio import read_bounded
from ftplan.core.durability import sync_file
from ftplan.core.errors import ConfigError, SortieError
from ftplan.core.fileio import drop_torn_tail, now_iso, plain


def append_event(p: Path, event: str, fields: dict[str, Any]) -> None:
    """Append one event record {time, event, **fields} to the log at p."""
    rec = {"time": now_iso(), "event": event, **plain(fields)}
    line = json.dumps(rec, separators=(",", ":")) + "\n"
    try:
        with open(p, "a+b") as f:
            drop_torn_tail(f)
            f.write(line.encode("utf-8"))
            f.flush()
            sync_file(f.fileno())
    except OSError as e:  # a full disk's ENOSPC carries no file name of its own
        if e.errno is None or e.filename is not None:
            raise
        raise OSError(e.errno, e.strerror, str(p)) from None


def read_events(p: Path) -> list[dict[str, Any]]:
    """The event records of the log at p, in order; a one-line SortieError if it is not a log."""
    if not p.exists():
        raise SortieError(f"{p}: missing (the sortie folder is incomplete)")
    try:
        raw = read_bounded(p)
    except ConfigError as e:
        raise SortieError(str(e)) from None
    lines = raw.split(b"\n")
    torn = lines.pop()  # b"" unless the last write was cut short (no newline yet)
    out = []
    for n, line in enumerate(lines + [torn], start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            if line is torn:  # a killed process's half-written last line: not an event
                continue
            raise SortieError(
                f"{p}: line {n} is not valid JSON (hand-edited? fix or delete that line)"
            ) from None
        if not isinstance(rec, dict) or "event" not in rec:
            raise SortieError(f"{p}: line {n} is not an event record")
        out.append(rec)
    return out
