"""SIGTERM and SIGHUP (a `timeout`, a closed terminal or tmux pane, systemd stopping a unit)
end a command as Ctrl-C does: a KeyboardInterrupt in the main thread, so a recording in
progress is closed and saved (recording.yaml, the stop event, the link's drop counts) and
`ftplan status` knows what comes next. Python's default for both is to die on the spot."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

STOP_SIGNALS = tuple(
    s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s is not None
)


class StopSignal(KeyboardInterrupt):
    """A stop signal, raised where Ctrl-C's KeyboardInterrupt would be."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


@contextlib.contextmanager
def stop_signals_as_interrupt() -> Iterator[None]:
    """Inside: the first SIGTERM/SIGHUP raises StopSignal; further ones are ignored while the
    recording is being saved (SIGKILL still ends the process); SIGINT is Ctrl-C's
    KeyboardInterrupt even if the parent ignored or blocked it. Only the main thread can
    install handlers; elsewhere this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: object) -> None:
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_IGN)
        raise StopSignal(signum)

    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    # Ctrl-C too, whatever the parent left: a background job or a launcher may start us with
    # SIGINT ignored (then Python installs no KeyboardInterrupt) or blocked (it would stay
    # pending), and a recording that Ctrl-C cannot stop runs on to its --duration
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, signal.default_int_handler)
    blocked = set(signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT, *STOP_SIGNALS]))
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        if blocked:
            signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
