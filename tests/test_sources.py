"""The telemetry-source contract (TelemetrySourceContract, one subclass per source: X-Plane's
listener, the stand-in) over real loopback UDP, and the stand-in driver's legs."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from ftplan.core.fileio import read_mapping
from ftplan.sim.sender import XPlaneSender
from ftplan.sortie.folder import Phase, Sortie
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


class TelemetrySourceContract:
    """What every telemetry source promises `ftplan fly` and the cockpit, over real loopback UDP:
    frames reach the subscribers as they come, the card's recording closes into the sortie
    (recording.yaml, the card awaits update), a junk datagram is dropped and counted by reason.
    A new source gets the whole contract by subclassing and saying how it is made."""

    kind: str = ""
    reason: str = ""  # how its recording of a card ends with limit_s=0.5
    # `--xplane auto` takes the stand-in's layout from its row 250 once 5 datagrams in a row
    # carry it: the 4 before wait (X-Plane's listener only)
    awaiting_version = 0

    def make_source(self, sortie: Sortie, settings) -> tuple[TelemetrySource, _FakeXPlane | None]:
        raise NotImplementedError

    @pytest.fixture
    def recorded(self, tmp_path, settings):
        sortie = Sortie.create(tmp_path / self.kind, "fixed", settings, source=self.kind)
        source, player = self.make_source(sortie, settings)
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
        return sortie, summary, seen, link

    def test_frames_arrive_as_they_come_and_are_recorded(self, recorded) -> None:
        sortie, summary, seen, _ = recorded
        assert len(seen) >= summary.frames > 20
        slot = sortie.slots()[0]
        assert len(read_telemetry(slot.telemetry_path)) == summary.frames

    def test_the_recording_closes_into_the_sortie(self, recorded) -> None:
        sortie, summary, _, _ = recorded
        slot = sortie.slots()[0]
        assert read_mapping(slot.recording_path)["source"] == self.kind == summary.source
        assert summary.reason == self.reason
        assert Sortie.load(sortie.path).phase is Phase.UPDATE

    def test_a_junk_datagram_is_dropped_and_counted(self, recorded) -> None:
        _, _, seen, link = recorded
        waited = link.drops.pop("awaiting_version", 0)
        assert link.drops == {"bad_header": 1} and waited == self.awaiting_version
        assert link.frames >= len(seen)


class TestXPlaneSource(TelemetrySourceContract):
    kind, reason = "xplane", "duration"  # X-Plane streams until told to stop
    awaiting_version = 4

    def make_source(self, sortie, settings):
        frames: list[dict[str, float]] = []
        make_standin(sortie).fly(settings.baseline[0], frames.append)
        source = XPlaneSource("127.0.0.1", 0, poll_s=0.05, aircraft=settings.aircraft)
        return source, _FakeXPlane(frames)


class TestStandInSource(TelemetrySourceContract):
    kind, reason = "sim", "complete"  # the stand-in flies the card to its end

    def make_source(self, sortie, settings):
        return StandInSource(make_standin(sortie)), None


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
    from ftplan.sim.driver import StandInDriver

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
