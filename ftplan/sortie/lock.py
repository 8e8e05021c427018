"""One writer per sortie folder: an OS advisory lock (flock) on DIR/.ftplan.lock.

`fly`, `update`, `fit-baseline`, `plan` and the cockpit hold it while they run, so an update
during a live fly (it ingested half the rows and marked the card done) or a `fly --force` that
moved a growing recording aside is refused with one line naming the holder's PID. The kernel
drops the lock when its holder exits, however it dies: a SIGKILLed fly leaves no stale lock.
The file itself stays (deleting it would race with a new holder); it only holds "PID command".
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from ftplan.core.errors import SortieError

LOCK_FILE = ".ftplan.lock"


def _holder(fd: int) -> str:
    with contextlib.suppress(OSError):
        text = os.pread(fd, 200, 0).decode("utf-8", "replace").split()
        if text and text[0].isdigit():
            what = " ".join(text[1:3]) or "ftplan"
            return f"`ftplan {what}` (PID {text[0]})"
    return "another ftplan process"


@contextlib.contextmanager
def sortie_lock(folder: str | Path, command: str) -> Iterator[None]:
    """Hold the folder's lock for the duration; SortieError at once if someone else holds it.

    A missing folder is not locked here: the command's own load reports it in its words.
    """
    folder = Path(folder)
    if not folder.is_dir():
        yield
        return
    path = folder / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    except OSError as e:
        raise SortieError(f"{path}: cannot open the sortie lock: {e.strerror}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SortieError(
                f"{folder}: in use by {_holder(fd)}; wait for it to finish or stop it, then "
                "run this again"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()} {command}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock
