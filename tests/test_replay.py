"""sim --replay: imported flight-test data sent as X-Plane DATA over real loopback UDP."""

from __future__ import annotations

import shutil
import signal
import socket
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ftplan.cli import app
from ftplan.cycle import begin_recording
from ftplan.importer import load_import_map, read_events
from ftplan.importer.replay import replay
from ftplan.settings import load_settings
from ftplan.sortie.folder import Sortie
from ftplan.telemetry.listener import Listener
from ftplan.telemetry.recorder import read_telemetry
from ftplan.telemetry.xplane import decode_frame

HERE = Path(__file__).resolve().parent
EXTRACT = HERE / "samples" / "t38" / "rollercoasters_extract.csv"
MAP = HERE.parent / "configs" / "import" / "t38-tps.yaml"
# what X-Plane DATA carries (float32) and the listener records; the tank quantities are not
SENT = ("mach", "rho_slugft3", "qbar_psf", "p_rads", "q_rads", "r_rads", "alpha_rad", "de_rad",
        "nz_g", "vtrue_fps", "alt_ft", "fuel_flow_pps", "fuel_lb")  # fmt: skip


@pytest.fixture
def extract(tmp_path: Path) -> Path:
    dest = tmp_path / "rollercoasters.csv"
    shutil.copy(EXTRACT, dest)
    return dest


def test_a_replayed_event_records_the_imported_channels_to_float32(
    extract: Path, tmp_path: Path
) -> None:
    """The `fly --source xplane` path (Listener -> begin_recording -> Recorder) on a replay."""
    sortie = Sortie.create(tmp_path / "s", "greedy", load_settings(), source="xplane")
    listener = Listener("127.0.0.1", 0, allow_from=["127.0.0.1"])
    listener.start()
    try:
        rec = begin_recording(sortie, source="xplane", subscribe=listener.subscribe)
        # 120 rows (24 s) at 40x: about 0.6 s, paced like the data so no burst overflows
        sent = replay(extract, MAP, "127.0.0.1", listener.port, ["2"], 40.0, on_event=print)
        deadline = threading.Event()
        for _ in range(50):
            if rec.frames >= sent:
                break
            deadline.wait(0.1)
        rec.close("complete")
    finally:
        listener.stop()
    ev = read_events(extract, load_import_map(MAP), ["2"])[0]
    tel = read_telemetry(sortie.slots()[0].telemetry_path)
    assert sent == ev.rows == len(tel)
    for name in SENT:  # float32 has a 2^-24 relative rounding; the unit factors add a few ulp
        np.testing.assert_allclose(tel[name], ev.columns[name], rtol=2.5e-7, atol=0, err_msg=name)
    np.testing.assert_allclose(tel["sim_time_s"], ev.columns["time_s"], rtol=2.5e-7, atol=0)


def test_fly_source_xplane_records_a_replayed_event(
    extract: Path, tmp_path: Path, free_udp_port: Callable[[], int]
) -> None:
    """`ftplan fly --source xplane --no-tui` itself, fed by a replay; Ctrl-C ends it and saves."""
    import _thread

    sortie = Sortie.create(tmp_path / "s", "greedy", load_settings(), source="xplane")
    csv_path = sortie.slot_for(1).telemetry_path
    port = free_udp_port()
    sent: list[int] = []

    def feed() -> None:
        # fly opens the recording once its listener is bound; the recording subscribes to the
        # listener before it creates the file, so from here on no frame is lost
        for _ in range(200):
            if csv_path.exists():
                break
            threading.Event().wait(0.05)
        sent.append(replay(extract, MAP, "127.0.0.1", port, ["20"], 40.0, on_event=print))
        for _ in range(400):  # up to 20 s for the last rows to reach the file under load
            if len(csv_path.read_text().splitlines()) - 1 >= sent[0]:
                break
            threading.Event().wait(0.05)
        _thread.interrupt_main()  # the director's Ctrl-C: fly saves what it has

    # a process started in the background (nohup, `cmd &`) ignores SIGINT, and then
    # interrupt_main() would do nothing: give Ctrl-C its default meaning for this test
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    t = threading.Thread(target=feed, daemon=True)
    t.start()
    try:
        res = CliRunner().invoke(
            app,
            ["fly", str(sortie.path), "--source", "xplane", "--no-tui", "--host", "127.0.0.1",
             "--port", str(port), "--allow-from", "127.0.0.1", "--duration", "60",
             "--xplane", "11"],
        )  # fmt: skip
    finally:
        signal.signal(signal.SIGINT, previous)
    t.join(10.0)
    assert res.exit_code == 0, res.output
    ev = read_events(extract, load_import_map(MAP), ["20"])[0]
    tel = read_telemetry(csv_path)
    assert sent == [ev.rows] and len(tel) == ev.rows, res.output
    for name in SENT:
        np.testing.assert_allclose(tel[name], ev.columns[name], rtol=2.5e-7, atol=0, err_msg=name)


def test_sim_replay_cli_sends_every_row_as_a_data_packet(extract: Path) -> None:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    port = sock.getsockname()[1]
    got: list[dict[str, float]] = []

    def receive() -> None:
        try:
            while True:
                got.append(decode_frame(sock.recv(65536))[0])
        except OSError:
            return

    t = threading.Thread(target=receive, daemon=True)
    t.start()
    res = CliRunner().invoke(
        app,
        ["sim", "--replay", str(extract), "--map", str(MAP), "--events", "7",
         "--port", str(port), "--realtime", "50"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    t.join(5.0)
    sock.close()
    assert "replay: event 7, 120 frames" in res.output
    assert len(got) == 120
    mach = read_events(extract, load_import_map(MAP), ["7"])[0].columns["mach"]
    np.testing.assert_allclose([f["mach"] for f in got], mach, rtol=1e-7)


def test_replay_needs_csv_and_map() -> None:
    res = CliRunner().invoke(app, ["sim", "--map", str(MAP)])
    assert res.exit_code != 0
    assert res.output.strip() == "ftplan: error: --replay CSV and --map MAP go together"
