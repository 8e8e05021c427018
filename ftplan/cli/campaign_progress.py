"""What `ftplan campaign` says while it flies: a line at once, then a heartbeat.

A sortie takes a minute or more to finish, so a campaign that reported only finished sorties
was silent for its first minute (issue 25 item 7). The heartbeat counts the cards recorded so
far in OUT (each maneuver folder's telemetry.csv), read from disk: the workers stay as they are.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from types import TracebackType
from typing import Any

import typer

FIRST_S = 5.0  # the first line: late enough that a bad option's error line stays alone
HEARTBEAT_S = 15.0


def cards_recorded(out_dir: Path) -> int:
    """Cards with a recording in OUT's sortie folders (finished or being flown), a program
    campaign's (OUT/<program>/sorties/NN/) too."""
    return sum(1 for _ in out_dir.glob("*/maneuvers/*/telemetry.csv")) + sum(
        1 for _ in out_dir.glob("*/sorties/*/maneuvers/*/telemetry.csv")
    )


class CampaignProgress:
    """On a terminal the spinner's text; off one (a log, a pipe) one stderr line per finished
    sortie and one per heartbeat, each with the elapsed time."""

    def __init__(
        self,
        status: Any,
        out_dir: Path,
        what: str,
        total: int,
        log: bool,
        first_s: float = FIRST_S,
        every_s: float = HEARTBEAT_S,
        unit: str = "sorties",
    ) -> None:
        self.status, self.out_dir, self.what, self.total, self.log = (
            status, out_dir, what, total, log,
        )  # fmt: skip
        self.first_s, self.every_s = first_s, every_s
        self.unit = unit  # what finishes: sorties, or a program campaign's programs
        self.done = 0
        self.t0 = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True, name="campaign-progress")

    def __enter__(self) -> CampaignProgress:
        self._thread.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._stop.set()
        self._thread.join()

    def _line(self, what: str) -> str:
        return f"{time.monotonic() - self.t0:6.0f} s  {what}"

    def _beat(self) -> None:
        if self._stop.wait(self.first_s):
            return
        self.status.update(f"flying {self.what} ...")
        if self.log:
            typer.echo(
                self._line(
                    f"flying {self.what} into {self.out_dir}: a line per finished "
                    f"{self.unit[:-1]} and "
                    f"the cards recorded every {self.every_s:.0f} s"
                ),
                err=True,
            )
        while not self._stop.wait(self.every_s):
            cards = cards_recorded(self.out_dir)
            what = f"{self.done}/{self.total} {self.unit} done, {cards} cards recorded"
            self.status.update(f"flying {self.unit}: {what}")
            if self.log:
                typer.echo(self._line(what), err=True)

    def finished(self, done: int, total: int, name: str) -> None:
        """run_campaign's callback: one sortie (or program) finished (or failed)."""
        self.done = done
        self.status.update(f"flying {self.unit}: {done}/{total} done (last: {name})")
        if self.log:
            typer.echo(self._line(f"{done}/{total}  {name}"), err=True)
