"""Issue 25 items 2 and 9 beyond the headless fly: the cockpit on a pseudo-terminal stopped by
SIGTERM or SIGHUP, and a full disk faked with file objects that raise ENOSPC (never a real one).
"""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml
from test_field_ready import LOOP, SLOT, data_rows, good, wait_for
from typer.testing import CliRunner

from ftplan.cli import app
from ftplan.telemetry.recorder import read_telemetry

pytestmark = pytest.mark.timeout(180)


class DiskFills:
    """A text file that takes `lines` writes, then fails as a full disk does."""

    def __init__(self, f, lines: int) -> None:
        self._f = f
        self.left = lines

    def write(self, text: str) -> int:
        if self.left <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.left -= 1
        return self._f.write(text)

    def __getattr__(self, name: str):
        return getattr(self._f, name)

    def __enter__(self) -> DiskFills:
        return self

    def __exit__(self, *exc: object) -> None:
        self._f.close()


def test_a_full_disk_while_flying_names_telemetry_csv_and_keeps_the_rows(
    tmp_path, free_udp_port, monkeypatch
) -> None:
    """Item 9: ENOSPC on the 21st row ends the card (not --duration's 5 s later, as a write
    error swallowed on the listener thread did) with one line naming the file."""
    import ftplan.telemetry.recorder as recorder

    runner = CliRunner()
    sortie = tmp_path / "s"
    assert runner.invoke(app, ["new", str(sortie)]).exit_code == 0

    def fake_open(path, *args, **kwargs):
        f = open(path, *args, **kwargs)  # noqa: SIM115
        return DiskFills(f, 1 + 20) if Path(path).name == "telemetry.csv" else f

    monkeypatch.setattr(recorder, "open", fake_open, raising=False)
    port = free_udp_port()
    stop = threading.Event()

    def xplane11() -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            i = 0
            while not stop.is_set():
                tx.sendto(good(i), (LOOP, port))
                i += 1
                time.sleep(0.02)

    th = threading.Thread(target=xplane11, daemon=True)
    th.start()
    try:
        r = runner.invoke(
            app,
            ["fly", str(sortie), "--no-tui", "--xplane", "11", "--host", LOOP, "--port",
             str(port), "--duration", "5"],
        )  # fmt: skip
    finally:
        stop.set()
        th.join()
    err = r.stderr.strip()
    assert r.exit_code != 0 and err.startswith("ftplan: error:") and "\n" not in err, err
    assert str(sortie / SLOT / "telemetry.csv") in err and "No space left on device" in err
    assert len(read_telemetry(sortie / SLOT / "telemetry.csv")) == 20
    saved = yaml.safe_load((sortie / SLOT / "recording.yaml").read_text())
    assert saved["reason"] == "write_failed" and saved["frames"] == 20


def test_a_full_disk_on_an_atomic_write_or_the_event_log_names_the_file(
    tmp_path, monkeypatch
) -> None:
    """Item 9: `ftplan new` on a full disk; an event appended to a full disk."""
    import ftplan.sortie.eventlog as eventlog

    real_fdopen = os.fdopen

    def full_fdopen(fd, *args, **kwargs):
        return DiskFills(real_fdopen(fd, *args, **kwargs), 0)

    monkeypatch.setattr(os, "fdopen", full_fdopen)
    r = CliRunner().invoke(app, ["new", str(tmp_path / "s")])
    monkeypatch.undo()
    err = r.stderr.strip()
    assert r.exit_code != 0 and err.startswith("ftplan: error:") and "\n" not in err, err
    assert str(tmp_path / "s") in err and ".yaml: No space left on device" in err, err

    log = tmp_path / "events.jsonl"
    monkeypatch.setattr(
        eventlog,
        "open",
        lambda p, mode: DiskFills(open(p, mode), 0),  # noqa: SIM115
        raising=False,
    )
    with pytest.raises(OSError) as e:
        eventlog.append_event(log, "recording_started", {})
    assert e.value.errno == errno.ENOSPC and e.value.filename == str(log)


class Terminal:
    """The master side of a pseudo-terminal, read all the time (a full pty blocks the app)."""

    def __init__(self, fd: int) -> None:
        self.fd, self.seen, self.closed = fd, b"", threading.Event()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        import select

        while not self.closed.is_set():
            try:
                if select.select([self.fd], [], [], 0.05)[0]:
                    self.seen = (self.seen + os.read(self.fd, 1 << 16))[-(1 << 16) :]
            except (OSError, ValueError):
                return

    def close(self) -> None:
        if not self.closed.is_set():
            self.closed.set()
            self._thread.join()
            os.close(self.fd)


@pytest.mark.parametrize(
    "sig",
    [pytest.param(signal.SIGTERM, id="SIGTERM"), pytest.param(signal.SIGHUP, id="SIGHUP")],
)
def test_the_cockpit_saves_the_recording_on_a_stop_signal(tmp_path, free_udp_port, sig) -> None:
    """Item 2, cockpit path: `ftplan fly DIR` on a pseudo-terminal, `r`, 30 frames, then
    SIGTERM (or the terminal closed and SIGHUP): the recording is closed as a confirmed quit
    closes it."""
    import pty

    runner = CliRunner()
    sortie = tmp_path / "s"
    assert runner.invoke(app, ["new", str(sortie)]).exit_code == 0
    port = free_udp_port()
    master, slave = pty.openpty()
    env = dict(os.environ, TERM="xterm-256color", COLUMNS="100", LINES="30")
    fly = subprocess.Popen(
        [sys.executable, "-m", "ftplan.cli", "fly", str(sortie), "--source", "xplane",
         "--xplane", "11", "--host", LOOP, "--port", str(port)],
        stdin=slave, stdout=slave, stderr=slave, env=env, start_new_session=True,
    )  # fmt: skip
    os.close(slave)
    term = Terminal(master)
    csv = sortie / SLOT / "telemetry.csv"
    try:
        wait_for(lambda: b"record" in term.seen, 90.0)
        os.write(master, b"r")
        wait_for(csv.exists)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            for i in range(30):
                tx.sendto(good(i), (LOOP, port))
                time.sleep(0.01)
        wait_for(lambda: data_rows(csv) >= 30)
        if sig == signal.SIGHUP:
            term.close()  # the terminal is gone: the cockpit cannot draw any more
        fly.send_signal(sig)
        rc = fly.wait(60)
    finally:
        if fly.poll() is None:
            fly.kill()
            fly.wait()
        term.close()
    assert rc == 0
    saved = yaml.safe_load((sortie / SLOT / "recording.yaml").read_text())
    assert saved["reason"] == "interrupted" and saved["frames"] == 30
    assert saved["link"]["datagrams"] == 30 and saved["link"]["drops"] == {}
    assert list(read_telemetry(csv)["alt_ft"]) == [15000.0 + i for i in range(30)]
    st = json.loads(runner.invoke(app, ["status", str(sortie), "--json"]).stdout)
    assert st["next_command"] == f"ftplan update {sortie}"
