"""Which channels a stream's complete frames carry, decided before its first frame is kept.

X-Plane sends every ticked row in one DATA packet, so a frame lacking channels the stream
carries is a stray or a cut packet (one cut at a record boundary is well formed), and the
plausibility gate drops it as ``incomplete_frame``. But the gate can only know what the stream
carries from frames it has seen: a cut frame that came first used to be kept, with every one
after it until the first complete frame. So the listener holds a stream's first frames (the
first SETTLE_FRAMES, or those of the first SETTLE_S seconds when fewer come), takes the union
of the required channels they carry as the expected set, and only then lets the gate judge
them, in arrival order. The wait happens once per listener start, before any card's data
(a recording opens after the listener has been running).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Generic, TypeVar

SETTLE_FRAMES = 5  # 1 s of X-Plane output at its 5 Hz minimum
SETTLE_S = 1.0  # a slower or sparse stream is settled on what came in this long

T = TypeVar("T")


class StreamSettler(Generic[T]):
    """Holds items (frames with whatever the listener needs to keep them) until settled."""

    def __init__(self, frames: int = SETTLE_FRAMES, wait_s: float = SETTLE_S) -> None:
        self.frames = frames
        self.wait_s = wait_s
        self.reset()

    def reset(self) -> None:
        self.settled = False
        self._held: list[T] = []
        self._channels: set[str] = set()
        self._since: float | None = None

    def hold(self, item: T, channels: Iterable[str], now: float) -> tuple[set[str], list[T]]:
        """Hold one more item; once settled: (expected channels, every held item in order),
        else (set(), [])."""
        self._held.append(item)
        self._channels |= set(channels)
        self._since = now if self._since is None else self._since
        if len(self._held) >= self.frames:
            return self._release()
        return self.due(now)

    def due(self, now: float) -> tuple[set[str], list[T]]:
        """Settle on what came when the first held item is wait_s old (call it while idle)."""
        if self._since is not None and now - self._since >= self.wait_s:
            return self._release()
        return set(), []

    def _release(self) -> tuple[set[str], list[T]]:
        held, channels = self._held, self._channels
        self.settled = True
        self._held, self._channels, self._since = [], set(), None
        return channels, held
