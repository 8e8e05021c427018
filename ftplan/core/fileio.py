"""Durable files: atomic writes (temp file, fsync, os.replace), one-line-error reads, and the
one move-aside policy (a file being replaced goes to a discarded/ folder beside it under a
timestamped name; nothing recorded is ever destroyed).
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import io
import json
import os
import tempfile
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ftplan.core.boundedio import check_regular, read_bounded, read_yaml
from ftplan.core.durability import sync_dir, sync_file
from ftplan.core.errors import ConfigError, SortieError


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write via a temp file in the same folder, fsync, then os.replace: never a torn file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:  # name the file the user knows, not the random temporary name
        raise OSError(e.errno, f"cannot write: {e.strerror}", str(path)) from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            sync_file(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(e, OSError) and e.errno is not None and e.filename is None:  # disk full
            raise OSError(e.errno, e.strerror, str(path)) from None
        raise
    sync_dir(path.parent)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def atomic_write_yaml(path: Path, data: Any) -> None:
    atomic_write_text(path, yaml.safe_dump(plain(data), sort_keys=False))


def atomic_write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(plain(data), indent=1) + "\n")


def atomic_write_npz(path: Path, **arrays: Any) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def atomic_write_npz_uncompressed(path: Path, **arrays: Any) -> None:
    """As atomic_write_npz, for a file rewritten often whose bulk does not compress (the sparse
    belief's M x M statistics)."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def plain(obj: Any) -> Any:
    """numpy scalars/arrays and tuples to plain YAML/JSON types (a dataclass, e.g. a Maneuver,
    as the mapping of its fields)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, np.generic):
        return plain(obj.item())  # a numpy NaN too must become None below
    if isinstance(obj, Enum):
        return obj.value
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and obj != obj:  # NaN is not YAML/JSON-portable
        return None
    return obj


def stat_key(path: Path) -> tuple[int, int, int] | None:
    """(inode, mtime ns, size) of a file, None when it cannot be read: what the belief cache
    (store.load_belief) keys on. The files ftplan writes are atomic (a new inode) or append-only
    (a new size), so any change ftplan makes to the content changes the key."""
    try:
        st = Path(path).stat()
    except OSError:
        return None
    return (st.st_ino, st.st_mtime_ns, st.st_size)


def read_mapping(path: Path) -> dict[str, Any]:
    """A YAML file that must hold a mapping; one-line SortieError otherwise."""
    try:
        data = read_yaml(path)
    except ConfigError as e:
        raise SortieError(str(e)) from None
    if not isinstance(data, dict):
        raise SortieError(f"{path}: expected a mapping, the file is empty or hand-edited")
    return data


def read_json(path: Path) -> Any:
    try:
        return json.loads(read_bounded(path))
    except ConfigError as e:
        raise SortieError(str(e)) from None
    except json.JSONDecodeError as e:
        raise SortieError(f"{path}: not valid JSON at line {e.lineno}") from None


def read_npz(path: Path, required: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Load every array of an .npz eagerly; missing keys or a bad zip give one line."""
    try:
        if Path(path).exists():  # a FIFO or device would hang or never end in np.load
            check_regular(path)
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise SortieError(f"{path}: missing") from None
    except ConfigError as e:
        raise SortieError(str(e)) from None
    except (OSError, ValueError, EOFError) as e:
        raise SortieError(f"{path}: not a readable .npz file ({e.__class__.__name__})") from None
    except Exception as e:  # zipfile.BadZipFile and friends
        raise SortieError(f"{path}: corrupt .npz file ({e.__class__.__name__})") from None
    missing = [k for k in required if k not in data]
    if missing:
        raise SortieError(f"{path}: missing array(s) {', '.join(missing)}")
    return data


def move_aside(path: Path) -> Path:
    """Move a file into a discarded/ folder beside it under a timestamped name; return it."""
    path = Path(path)
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%S%fZ")
    dest = path.parent / "discarded" / f"{path.stem}-{stamp}{path.suffix}"
    dest.parent.mkdir(parents=True, exist_ok=True)
    n = 1
    while dest.exists():  # two moves within one microsecond must not overwrite each other
        n += 1
        dest = dest.with_name(f"{path.stem}-{stamp}-{n}{path.suffix}")
    os.replace(path, dest)
    sync_dir(path.parent)
    return dest


def drop_torn_tail(f: Any) -> None:
    """Cut a half-written last line (no newline: the writer was killed) off an append-mode log.

    Only the incomplete fragment goes, which Sortie.events() already ignores; every complete
    line stays, so the next record starts on a line of its own.
    """
    end = f.seek(0, os.SEEK_END)
    if end == 0:
        return
    f.seek(end - 1)
    if f.read(1) == b"\n":
        return
    f.seek(0)
    keep = f.read().rfind(b"\n") + 1
    f.truncate(keep)
    f.seek(keep)


def now_iso() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds").replace("+00:00", "Z")
