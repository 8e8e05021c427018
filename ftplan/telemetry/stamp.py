"""A frame's ``time_s``: the receive time on a monotonic clock relative to the listener's start,
or (``clock="sender"``) the sender's own ``sim_time_s`` shifted to that origin, so a stand-in
running faster than real time keeps its true time steps; re-anchored, never stepping back, when
the sender's clock restarts."""

from __future__ import annotations

import math

CLOCKS = ("receive", "sender")


class FrameClock:
    """Stamps frames in arrival order (one thread: the listener's)."""

    def __init__(self, clock: str = "receive") -> None:
        if clock not in CLOCKS:
            raise ValueError("clock must be 'receive' or 'sender'")
        self.clock = clock
        self.reset(0.0)

    def reset(self, t0: float) -> None:
        """Start again: time 0 is monotonic time t0."""
        self._t0 = t0
        self._sender_offset: float | None = None
        self._last_sender_t = -math.inf
        self._last = (0.0, 0.0)  # (time_s, monotonic receive time) of the last frame

    def stamp(self, now: float, sender_t: float) -> float:
        """time_s of a frame received at monotonic time `now` carrying sim_time_s `sender_t`."""
        t = now - self._t0
        if self.clock != "sender" or not math.isfinite(sender_t):
            self._last = (t, now)
            return t
        if self._sender_offset is None:
            self._sender_offset = t - sender_t  # first frame: sender time 0 at its arrival
        elif sender_t < self._last_sender_t:
            # The sender restarted its clock: continue from the last stamp, never step back.
            last_t, last_now = self._last
            self._sender_offset = last_t + (now - last_now) - sender_t
        self._last_sender_t = sender_t
        stamp = sender_t + self._sender_offset
        self._last = (stamp, now)
        return stamp
