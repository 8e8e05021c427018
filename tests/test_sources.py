"""One contract over both telemetry sources (X-Plane listener, stand-in), over real loopback UDP:
frames arrive as they come, the recording of a card closes into the sortie, drops are counted."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from ftplan.fileio import read_mapping
from ftplan.sim.sender import XPlaneSender
from ftplan.sortie import Phase, Sortie
from ftplan.sources import StandInSource, TelemetrySource, XPlaneSource, make_standin
from ftplan.telemetry.recorder import read_telemetry

pytestmark = pytest.mark.slow


class _FakeXPlane:
    """Plays a stand-in's frames of the card to a port at ~200 Hz, as X-Plane's Data Output."""

    def __init__(self, frames: list[dict[str, float]]) -> None:
        self.frames = frames
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self, port: int) -> None:
        def run() -> None:
            with XPlaneSender("127.0.0.1", port) as sender:
                for f in self.frames:
                    if self._stop.is_set():
                        return
                    sender.send(f)
                    time.sleep(0.005)
                # then holds the last state until recording stops (replaying the card from its
                # start would send fuel going up, which the plausibility gate drops)
                while not self._stop.is_set():
                    sender.send(self.frames[-1])
                    time.sleep(0.005)

        self._thread = threading.Thread(target=run, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5)


def _junk(port: int) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(b"not an X-Plane packet", ("127.0.0.1", port))


@pytest.mark.parametrize("kind", ["xplane", "sim"])
def test_every_source_records_a_card_and_counts_drops(kind, tmp_path, settings) -> None:
    sortie = Sortie.create(tmp_path / kind, "fixed", settings, source=kind)
    standin = make_standin(sortie)
    player = None
    source: TelemetrySource
    if kind == "xplane":
        frames: list[dict[str, float]] = []
        standin.fly(settings.baseline[0], frames.append)
        player = _FakeXPlane(frames)
        source = XPlaneSource("127.0.0.1", 0, poll_s=0.05, aircraft=settings.aircraft)
    else:
        source = StandInSource(standin)
    seen: list[dict[str, float]] = []
    with source:
        source.subscribe(seen.append)
        _junk(source.port)
        if player is not None:
            player.start(source.port)
        try:
            summary = source.record_card(sortie, limit_s=0.5)
        finally:
            if player is not None:
                player.stop()
        link = source.link()
    # frames arrived as they came, and the recording holds them
    assert len(seen) >= summary.frames > 20
    slot = sortie.slots()[0]
    assert len(read_telemetry(slot.telemetry_path)) == summary.frames
    # the recording closed: recording.yaml written, the card awaits update
    assert read_mapping(slot.recording_path)["source"] == kind == summary.source
    assert summary.reason == ("duration" if kind == "xplane" else "complete")
    assert Sortie.load(sortie.path).phase is Phase.UPDATE
    # the junk datagram is counted as a drop, by reason; `--xplane auto` takes the stand-in's
    # layout from its row 250 once 5 datagrams in a row carry it: the 4 before wait
    waited = link.drops.pop("awaiting_version", 0)
    assert link.drops == {"bad_header": 1} and waited == (4 if kind == "xplane" else 0)
    assert link.frames >= len(seen)


class _ScriptedStandIn:
    """Records what the driver asks of the aircraft (the legs' physics is tested in test_sim)."""

    def __init__(self, feasible: bool) -> None:
        self._feasible = feasible
        self.calls: list[str] = []

    def feasible(self, m: object) -> tuple[bool, str]:
        self.calls.append("feasible")
        return self._feasible, "cannot reach 4 g"

    def transition(self, m: object, send: object) -> str:
        self.calls.append("transition")
        return "transition result"

    def fly(self, m: object, send: object) -> str:
        self.calls.append("fly")
        return "flight result"


@pytest.mark.parametrize("feasible", [True, False])
def test_standin_driver_says_infeasible_before_the_transition(feasible: bool):
    from ftplan.sources.standin import StandInDriver

    aircraft, legs = _ScriptedStandIn(feasible), []
    driver = StandInDriver(aircraft, print, lambda kind, payload: legs.append((kind, payload)))  # type: ignore[arg-type]
    assert driver.transition("M") == "transition result"
    assert driver.fly("M") == "flight result"
    said = [("infeasible", "cannot reach 4 g")] if not feasible else []
    assert legs == [*said, ("transition", "M"), ("porpoise", "M")]
    assert aircraft.calls == ["feasible", "transition", "fly"]

    unchecked = _ScriptedStandIn(feasible)  # `ftplan fly`: no up-front check, nothing said
    StandInDriver(unchecked, print).transition("M")  # type: ignore[arg-type]
    assert unchecked.calls == ["transition"]


class _Wire(TelemetrySource):
    """A source whose frames arrive the instant a consumer subscribes, and then while it flies:
    the worst timing for a recording that created its file before subscribing."""

    name = "xplane"

    def __init__(self, csv_path, frames: list[dict[str, float]]) -> None:
        from ftplan.telemetry.listener import Listener

        super().__init__(Listener("127.0.0.1", 0))  # never started: only its link() is read
        self.csv_path, self.frames = csv_path, frames
        self.file_at_subscribe: list[bool] = []
        self._consumers: list = []

    def subscribe(self, callback):
        self.file_at_subscribe.append(self.csv_path.exists())
        self._consumers.append(callback)
        callback(self.frames[0])  # a frame in the gap between subscription and header
        return lambda: self._consumers.remove(callback)

    def fly(self, rec, limit_s, on_tick):
        for f in self.frames[1:]:
            for cb in list(self._consumers):
                cb(f)
        return "duration", ()


def test_a_recording_subscribes_before_its_file_exists_and_keeps_the_first_frame(
    tmp_path, settings
) -> None:
    """record_card: "telemetry.csv exists" implies "subscribed"; the frame that came before the
    header follows it, in order, and nothing is left subscribed after the card."""
    sortie = Sortie.create(tmp_path / "s", "fixed", settings, source="xplane")
    csv_path = sortie.slot_for(1).telemetry_path
    frames = [{"time_s": 0.2 * i, "alt_ft": 15000.0 + i} for i in range(6)]
    source = _Wire(csv_path, frames)
    summary = source.record_card(sortie, limit_s=1.0)
    assert source.file_at_subscribe == [False]
    tel = read_telemetry(csv_path)
    assert summary.frames == len(tel) == 6
    assert list(tel["alt_ft"]) == [f["alt_ft"] for f in frames]
    assert summary.duration_s == pytest.approx(1.0)
    assert source._consumers == []


def test_frames_racing_the_file_creation_are_recorded_whole_and_in_order(tmp_path, settings):
    """A sender thread writes from the instant of subscription, while telemetry.csv and its
    header are being created: the file holds an unbroken run of its frames from the first,
    in order (the early ones held, then handed over); close() unsubscribes and ends it."""
    from ftplan.cycle import begin_recording

    sortie = Sortie.create(tmp_path / "s", "fixed", settings, source="xplane")
    stop, senders = threading.Event(), []

    def subscribe(write):
        def pump() -> None:
            i = 0
            while not stop.is_set() and i < 20000:
                write({"time_s": 0.2 * i, "alt_ft": float(i)})
                i += 1

        senders.append(threading.Thread(target=pump))
        senders[0].start()
        return stop.set

    rec = begin_recording(sortie, source="xplane", subscribe=subscribe)
    time.sleep(0.05)
    summary = rec.close("stopped")
    senders[0].join(5)
    alt = read_telemetry(sortie.slot_for(1).telemetry_path)["alt_ft"]
    assert summary.frames == len(alt) > 0 and stop.is_set()
    assert list(alt) == [float(i) for i in range(len(alt))]
