"""Where the listener's frames go: subscribed callbacks (called on the listener thread; a
consumer's bug is counted, never stops the stream) and a bounded queue that drops the oldest
frame when nobody drains it."""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable

from ftplan.telemetry.channels import Frame

log = logging.getLogger("ftplan.telemetry")

FrameCallback = Callable[[Frame], None]


class FrameFanout:
    def __init__(self, queue_size: int = 10_000) -> None:
        self._queue: queue.Queue[Frame] = queue.Queue(maxsize=queue_size)
        self._callbacks: tuple[FrameCallback, ...] = ()
        self._lock = threading.Lock()
        self.queue_overflows = 0  # oldest frames discarded because nobody drained the queue
        self.callback_errors = 0

    def subscribe(self, callback: FrameCallback) -> Callable[[], None]:
        """Call `callback(frame)` for every frame published; returns unsubscribe."""
        with self._lock:
            self._callbacks = (*self._callbacks, callback)

        def unsubscribe() -> None:
            with self._lock:
                self._callbacks = tuple(c for c in self._callbacks if c is not callback)

        return unsubscribe

    @property
    def queue(self) -> queue.Queue[Frame]:
        return self._queue

    def get(self, timeout: float | None = None) -> Frame | None:
        try:
            return self._queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def drain(self) -> list[Frame]:
        out: list[Frame] = []
        while True:
            try:
                out.append(self._queue.get_nowait())
            except queue.Empty:
                return out

    def publish(self, frame: Frame) -> None:
        for cb in self._callbacks:
            try:
                cb(frame)
            except Exception:  # a consumer's bug must not stop the telemetry
                self.callback_errors += 1
                log.exception("telemetry callback failed")
        while True:
            try:
                self._queue.put_nowait(frame)
                return
            except queue.Full:
                try:
                    self._queue.get_nowait()
                    self.queue_overflows += 1
                except queue.Empty:
                    pass
