"""Issue 25 (field-ready), items 1, 2, 3 and 7, over real loopback UDP and real files.

Hand-built X-Plane 11 DATA frames (struct and textbook constants, not the codec's tables) go to
a real `ftplan fly --source xplane --xplane 11 --no-tui` process among garbage datagrams:
unknown rows, truncations (mid-record and at a record boundary), NaN, foreign headers, an
X-Plane 12 packet. Every frame is recorded, in order, every datagram of garbage is counted by
reason, no card is aborted; then SIGINT, SIGTERM or SIGHUP stops the fly and leaves a closed
recording. The cockpit's stop signals and a full disk (item 9): tests/test_field_stops.py.
"""

from __future__ import annotations

import json
import math
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import pytest
import yaml
from test_xplane_versions import (
    KTAS,
    SIGMA,
    STATE,
    U,
    _auto_without_reply,
    rec,
    xp11_packet,
    xp12_packet,
)
from typer.testing import CliRunner

from ftplan.cli import app
from ftplan.telemetry.listener import Listener
from ftplan.telemetry.plausibility import PlausibilityGate
from ftplan.telemetry.recorder import read_telemetry
from ftplan.telemetry.xpversion import MapSelector

pytestmark = pytest.mark.timeout(180)

LOOP = "127.0.0.1"
SLOT = Path("maneuvers") / "01_baseline"
SETTLED = 5  # frames the listener holds before it knows the stream's channels (settle.py)


def good_rows(i: int) -> list[bytes]:
    """Frame i of an X-Plane 11 DATA stream (rows in X-Plane's order); the sequence number
    rides in the altitude (exact in float32), fuel burns 0.01 lb a frame."""
    s = STATE
    return [
        rec(1, 101.0, 100.5, s["sim_time_s"] + 0.02 * i),
        rec(3, 300.0, 299.0, KTAS, 428.0),
        rec(4, s["mach"], U, 1200.0, U, s["nz_g"], 0.1, 0.0),
        rec(6, 16.9, -15.0, -12.0, SIGMA, 620.0, s["qbar_psf"]),
        rec(16, s["q_rads"], s["p_rads"], s["r_rads"]),  # Q, P, R rad/s
        rec(18, 5.0, 0.3),
        rec(20, 40.0, -120.0, 15000.0 + i, 14000.0),
        rec(25, s["throttle"]),
        rec(45, s["fuel_flow_pps"] * 3600.0),
        rec(62, 4000.0 - 0.01 * i, 2000.0),
        rec(64, 9000.0, 800.0, 10.0, 5.0, s["m_pitch_lbft"], 3.0),
        rec(74, -2.0, -2.4),
    ]


def good(i: int) -> bytes:
    return b"DATA*" + b"".join(good_rows(i))


def cut(i: int) -> bytes:
    """Frame i cut exactly at a record boundary: well formed, rows 64 and 74 missing."""
    return b"DATA*" + b"".join(good_rows(i)[:-2])


# (reason it must be counted under, datagram after good frame i)
GARBAGE: list[tuple[str, object]] = [
    ("unknown_row", lambda i: b"DATA*" + rec(9999, 1.0)),  # issue 25 item 1, verbatim
    ("incomplete_frame", cut),
    ("bad_length", lambda i: good(i)[:-7]),  # truncated mid-record
    ("non_finite", lambda i: b"DATA*" + rec(4, math.nan, U, 0.0, U, 1.0)),
    ("bad_header", lambda i: b"XPLN*" + rec(4, 0.7)),
    ("unknown_row", lambda i: xp12_packet()),  # X-Plane 12's row 151: one odd datagram
    ("truncated", lambda i: b"DAT"),
    ("non_finite", lambda i: b"DATA*" + b"".join(good_rows(i)[:3]) + rec(6, math.inf)),
    ("unknown_index", lambda i: b"DATA*" + rec(17, 1.0, 2.0)),  # a row 11 has but ftplan reads not
    ("bad_header", lambda i: b"BECN\x00" + bytes(20)),
    ("implausible_mach", lambda i: b"DATA*" + rec(4, 50.0, U, 0.0, U, 1.0)),
    ("incomplete_frame", lambda i: b"DATA*" + rec(4, 0.7, U, 0.0, U, 1.0)),  # a lone stray row
    ("unknown_row", lambda i: good(i) + rec(9999, 0.0)),  # a frame with a row 11 lacks
    ("rref_unsubscribed", lambda i: b"RREF," + struct.pack("<if", 0, 0.7)),
    ("duplicate_index", lambda i: b"DATA*" + rec(4, 0.7) + rec(4, 0.8)),
    ("oversized", lambda i: b"DATA*" + rec(4, 0.7) * 300),
]


def stream(n_good: int, garbage: bool = True) -> tuple[list[bytes], Counter[str]]:
    """A cut copy of frame 0 first (before any complete frame: item 3), then good frames with
    one garbage datagram after each but the last; and the garbage counted by reason."""
    if not garbage:
        return [good(i) for i in range(n_good)], Counter()
    out, counts = [cut(0)], Counter({"incomplete_frame": 1})
    for i in range(n_good):
        out.append(good(i))
        if i < n_good - 1:
            reason, make = GARBAGE[i % len(GARBAGE)]
            out.append(make(i))  # type: ignore[operator]
            counts[reason] += 1
    return out, counts


def data_rows(csv: Path) -> int:
    try:
        return max(0, csv.read_bytes().count(b"\n") - 1)
    except FileNotFoundError:
        return -1


def wait_for(pred, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.02)


def _sigint_ignored_and_blocked() -> None:
    """A parent's leftovers (a background job, a launcher): SIGINT ignored and blocked."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGINT])


@pytest.mark.parametrize(
    ("sig", "garbage", "parent"),
    [
        pytest.param(signal.SIGINT, True, None, marks=pytest.mark.slow, id="SIGINT"),  # reference
        pytest.param(signal.SIGTERM, True, None, id="SIGTERM"),
        pytest.param(signal.SIGHUP, True, None, id="SIGHUP"),
        pytest.param(signal.SIGTERM, False, None, id="SIGTERM-clean-stream"),  # item 2 alone
        pytest.param(
            signal.SIGINT,
            True,
            _sigint_ignored_and_blocked,
            id="SIGINT-ignored-and-blocked-by-the-parent",
        ),  # fmt: skip
    ],
)
def test_fly_records_every_frame_among_garbage_and_a_stop_signal_closes_the_card(
    tmp_path, free_udp_port, sig, garbage, parent
) -> None:
    """Items 1-3 and the done-when lines: nothing aborts the card, every frame is recorded in
    order, the garbage is counted, and SIGTERM/SIGHUP leave what Ctrl-C (SIGINT) leaves, also
    when the parent left SIGINT ignored and blocked."""
    runner = CliRunner()
    sortie = tmp_path / "s"
    assert runner.invoke(app, ["new", str(sortie)]).exit_code == 0
    port = free_udp_port()
    fly = subprocess.Popen(
        [sys.executable, "-m", "ftplan.cli", "fly", str(sortie), "--no-tui", "--source",
         "xplane", "--xplane", "11", "--host", LOOP, "--port", str(port), "--duration", "120"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=parent,
    )  # fmt: skip
    csv = sortie / SLOT / "telemetry.csv"
    n = 3 * len(GARBAGE) + 2
    datagrams, dropped = stream(n, garbage)
    try:
        wait_for(lambda: csv.exists() or fly.poll() is not None)  # the recording is open
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            for d in datagrams:
                tx.sendto(d, (LOOP, port))
                time.sleep(0.002)
        # the last datagram is a good frame: once it is written, all before it were handled
        wait_for(lambda: data_rows(csv) >= n or fly.poll() is not None)
        assert fly.poll() is None, fly.communicate()  # no datagram ended the card
        fly.send_signal(sig)
        stdout, stderr = fly.communicate(timeout=60)
    finally:
        if fly.poll() is None:
            fly.kill()
            fly.wait()
    assert fly.returncode == 0 and "Traceback" not in stderr, stderr
    assert f"saved {n} frames" in stdout and f"next: ftplan update {sortie}" in stdout, stdout

    tel = read_telemetry(csv)
    assert list(tel["alt_ft"]) == [15000.0 + i for i in range(n)]  # all, in order, no cut one
    assert all(math.isfinite(tel[c][0]) for c in ("de_rad", "m_pitch_lbft", "q_rads"))

    saved = yaml.safe_load((sortie / SLOT / "recording.yaml").read_text())
    assert saved["reason"] == "interrupted" and saved["frames"] == n
    assert saved["link"]["datagrams"] == len(datagrams) and saved["link"]["frames"] == n
    assert saved["link"]["drops"] == dict(sorted(dropped.items()))
    events = [json.loads(line) for line in (sortie / "events.jsonl").read_text().splitlines()]
    closed = [e for e in events if e["event"] == "recording_closed"]
    assert len(closed) == 1 and closed[0]["reason"] == "interrupted"
    assert closed[0]["link"]["drops"] == saved["link"]["drops"]

    st = json.loads(runner.invoke(app, ["status", str(sortie), "--json"]).stdout)
    assert st["phase"] == "update" and st["next_command"] == f"ftplan update {sortie}"
    assert st["cards"][0].endswith("[recorded]"), st["cards"]


def _listener(**kw) -> Listener:
    from ftplan.settings import load_settings

    gate = PlausibilityGate.for_aircraft(load_settings().aircraft)
    return Listener(LOOP, 0, selector=MapSelector("11", "F-16"), gate=gate, poll_s=0.05, **kw)


def test_one_datagram_with_an_unknown_row_is_dropped_not_a_refusal() -> None:
    """Item 1 at the listener: one `DATA*` + row 9999 between good frames is counted."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx, _listener() as lis:
        got: list[dict] = []
        lis.subscribe(got.append)
        for i in range(8):
            tx.sendto(good(i), (LOOP, lis.port))
            if i == 3:
                tx.sendto(b"DATA*" + rec(9999, 1.0), (LOOP, lis.port))
        wait_for(lambda: lis.link().datagrams == 9, 10.0)
        wait_for(lambda: len(got) == 8 or lis.refused is not None, 10.0)  # settled or refused
        link = lis.link()
    assert lis.refused is None and link.refused == ""
    assert [f["alt_ft"] for f in got] == [15000.0 + i for i in range(8)]
    assert link.drops == {"unknown_row": 1}


def test_a_frame_cut_at_a_record_boundary_first_is_not_kept() -> None:
    """Item 3: the cut frame arrives before any complete one, then frames, then a sparse tail
    (fewer than the settling count after a restart) still comes through."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        lis = _listener().start()
        try:
            got: list[dict] = []
            lis.subscribe(got.append)
            tx.sendto(cut(0), (LOOP, lis.port))
            for i in range(SETTLED + 2):
                tx.sendto(good(i), (LOOP, lis.port))
                tx.sendto(cut(i), (LOOP, lis.port))
            wait_for(lambda: lis.link().datagrams == 2 * SETTLED + 5, 10.0)
            wait_for(lambda: len(got) >= SETTLED + 2, 10.0)
            assert [f["alt_ft"] for f in got] == [15000.0 + i for i in range(SETTLED + 2)]
            assert lis.link().drops == {"incomplete_frame": SETTLED + 3}
            assert all(math.isfinite(f["de_rad"]) for f in got)
            lis.stop()
            lis.start()  # a new stream: two frames only, settled by the wait
            tx.sendto(good(100), (LOOP, lis.port))
            tx.sendto(good(101), (LOOP, lis.port))
            wait_for(lambda: len(got) == SETTLED + 4, 10.0)
        finally:
            lis.stop()
    assert [f["alt_ft"] for f in got] == [15000.0 + i for i in [*range(SETTLED + 2), 100, 101]]


def test_the_readmes_tick_rows_recipe_records_with_the_default_auto(
    tmp_path, free_udp_port
) -> None:
    """Item 7: `fly --no-tui` with the default `--xplane auto`, DATA only and nobody answering
    the version query: after 5 s the rows decide the map (said on the console), the card is
    recorded, and the wait shows in the counts."""
    runner = CliRunner()
    sortie = tmp_path / "s"
    assert runner.invoke(app, ["new", str(sortie)]).exit_code == 0
    port = free_udp_port()
    stop = threading.Event()

    def xplane11() -> None:  # Data Output at 20 Hz, nothing else
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            i = 0
            while not stop.is_set():
                tx.sendto(good(i), (LOOP, port))
                i += 1
                time.sleep(0.05)

    th = threading.Thread(target=xplane11, daemon=True)
    th.start()
    try:
        r = runner.invoke(
            app,
            ["fly", str(sortie), "--no-tui", "--host", LOOP, "--port", str(port),
             "--duration", "2", "--json"],
        )  # fmt: skip
    finally:
        stop.set()
        th.join()
    assert r.exit_code == 0, r.output + r.stderr
    summary = json.loads(r.stdout)
    assert summary["reason"] == "duration" and summary["frames"] >= 20
    assert "X-Plane 11 map" in r.stderr and "no reply" in r.stderr and "row 6" in r.stderr
    assert summary["link"]["drops"]["awaiting_version"] >= 5  # the rows that proved the layout
    alt = read_telemetry(sortie / SLOT / "telemetry.csv")["alt_ft"]
    assert all(b == a + 1 for a, b in zip(alt[:-1], alt[1:], strict=True))  # none skipped


@pytest.mark.parametrize("version", [11, 12])
def test_auto_without_a_version_reply_takes_the_layout_the_rows_prove(version) -> None:
    """Issue 25 item 7: a DATA-only stream (the README's tick-rows recipe) with nobody answering
    the version query is decoded with the map whose atmosphere row agrees with the airspeed."""
    sel, lis, got = _auto_without_reply(xp11_packet() if version == 11 else xp12_packet())
    assert lis.refused is None and sel.cfg is not None and sel.cfg.version == version
    assert sel.note is not None and "no reply" in sel.note and f"X-Plane {version}" in sel.note
    assert len(got) >= 1 and lis.link().drops.get("awaiting_version", 0) >= 5
    assert got[-1]["q_rads"] == pytest.approx(STATE["q_rads"], rel=1e-6)  # the right row 16
    assert got[-1]["qbar_psf"] == pytest.approx(STATE["qbar_psf"], rel=1e-5)
