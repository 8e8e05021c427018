"""When written bytes are forced to disk: every fsync in ftplan goes through here.

By default each atomic write, log append and recorder flush is fsync'd (and the folder after a
rename), so recorded flight data survives a power loss. `sync_deferred()` suspends that for the
sorties a campaign flies on the stand-in and makes everything durable with one os.sync() when
the sortie ends. Those sorties are synthetic: a campaign re-flies an incomplete one from its
seed, so a per-file guarantee buys nothing there, and the ~25 fsyncs per card cost ~5% of a
long sortie's time. Interactive sorties (`ftplan fly`, `update`, `plan`) and imports never
enter it. Process-wide: a campaign worker flies one sortie at a time.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

_deferred = 0  # depth of sync_deferred() blocks in this process


def sync_file(fd: int) -> None:
    """fsync an open file descriptor (skipped inside sync_deferred)."""
    if not _deferred:
        os.fsync(fd)


def sync_dir(folder: str | Path) -> None:
    """Make a rename in `folder` durable (skipped inside sync_deferred); not every platform
    lets a folder be opened."""
    if _deferred:
        return
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def sync_deferred() -> Iterator[None]:
    """Writes inside skip their fsyncs; leaving (also by an exception) syncs everything once."""
    global _deferred
    _deferred += 1
    try:
        yield
    finally:
        _deferred -= 1
        if not _deferred:
            os.sync()
