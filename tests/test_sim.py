"""The JSBSim F-16 stand-in: schedules, pilot noise, porpoise tracking, transitions, truth, UDP."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ftplan.core.errors import ConfigError
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import duration_s
from ftplan.settings import Settings
from ftplan.sim import SimError, StandIn, XPlaneSender, load_sim_config, serve, trimtable, true_cm
from ftplan.sim.f16 import F16, PINNED_CG_IN, PitchSchedule, live_pullup_trim
from ftplan.sim.pilot import Execution, draw_execution
from ftplan.sim.simconfig import DEFAULT_SIM_CONFIG, ExecutionNoise
from ftplan.sim.truth import STATE_COLUMNS
from ftplan.telemetry.channels import REQUIRED_CHANNELS
from ftplan.telemetry.listener import Listener

CARD_M07 = Maneuver(mach=0.7, gdot_up=0.5, gdot_down=-0.5, g_peak=2.0, g_min=-1.0)  # baseline
CARD_M05_4G = Maneuver(mach=0.5, gdot_up=1.5, gdot_down=-1.5, g_peak=4.0, g_min=-0.5)


@pytest.fixture(scope="module")
def perfect():
    return load_sim_config().perfect_pilot()


@pytest.fixture(scope="module")
def m07_flight(settings: Settings, perfect):
    """From trimmed M0.9, a transition to M0.7, then the 2 g / -1 g porpoise (perfect pilot)."""
    standin = StandIn(settings, perfect, seed=0, mach=0.9)
    fuel0 = standin.fuel_lb
    tr = standin.transition(CARD_M07)
    sent: list[dict[str, float]] = []
    flight = standin.fly(CARD_M07, sent.append)
    return standin, fuel0, tr, flight, sent


# ----------------------------------------------------------------------------- fast


def test_pitch_schedule_interpolates_and_extrapolates_linearly():
    s = PitchSchedule(
        mach=0.7,
        nz=np.array([0.0, 1.0, 3.0]),
        stick=np.array([0.1, 0.0, -0.5]),
        throttle=np.array([0.3, 0.3, 0.5]),
    )
    for n in (0.0, 0.4, 1.0, 2.2, 3.0):
        assert s.stick_ff(n) == pytest.approx(np.interp(n, s.nz, s.stick))
    assert s.slope(2.0) == pytest.approx(-0.25)
    assert s.stick_ff(4.0) == pytest.approx(-0.75)  # end slope beyond the last trim
    assert s.stick_ff(-1.0) == pytest.approx(0.2)
    assert s.throttle_ff(10.0) == 1.0  # clipped to the lever range


def test_zero_noise_is_a_perfect_pilot():
    e = draw_execution(ExecutionNoise(), np.random.default_rng(3))
    assert e == Execution()
    assert e.intended(CARD_M07) == CARD_M07


def test_execution_noise_is_seeded_and_shapes_the_intended_card():
    noise = load_sim_config().execution_noise
    a = draw_execution(noise, np.random.default_rng(11))
    b = draw_execution(noise, np.random.default_rng(11))
    c = draw_execution(noise, np.random.default_rng(12))
    assert a == b and a != c
    aim = a.intended(CARD_M07)
    assert aim.g_peak - 1 == pytest.approx((CARD_M07.g_peak - 1) * a.peak_scale)
    assert aim.gdot_down == pytest.approx(CARD_M07.gdot_down * a.down_rate_scale)
    assert aim.mach == pytest.approx(0.7 + a.mach_offset)
    assert a.onset_delay_s >= 0


def test_sim_config_rejects_bad_values(tmp_path):
    src = DEFAULT_SIM_CONFIG.read_text()
    assert "rate_error: 0.06" in src
    bad = tmp_path / "sim.yaml"
    bad.write_text(src.replace("rate_error: 0.06", "rate_error: -1"))
    with pytest.raises(ConfigError, match="execution_noise.rate_error"):
        load_sim_config(bad)


def test_resume_state_and_pinned_cg(settings: Settings):
    """StandIn(fuel_lb, mach) resumes there, trimmed level; fuel never moves the CG."""
    s = StandIn(settings, fuel_lb=3000.0, mach=0.8)
    f = s.frame()
    assert f["fuel_lb"] == pytest.approx(3000.0, abs=1.0)
    assert f["mach"] == pytest.approx(0.8, abs=1e-3)
    assert f["alt_ft"] == pytest.approx(settings.flight.reference_altitude_ft, abs=5.0)
    assert f["nz_g"] == pytest.approx(1.0, abs=0.02)
    for fuel in (500.0, 6500.0):
        a = F16(15000.0, 0.7, fuel)
        assert a["inertia/cg-x-in"] == pytest.approx(PINNED_CG_IN[0], abs=1e-6)
        assert a["inertia/cg-z-in"] == pytest.approx(PINNED_CG_IN[1], abs=1e-6)


def test_bad_start_conditions_are_one_line_errors(settings: Settings):
    with pytest.raises(SimError, match="fuel 9000 lb outside"):
        StandIn(settings, fuel_lb=9000.0)
    with pytest.raises(SimError, match="level trim failed at M0.20"):
        StandIn(settings, mach=0.2)
    with pytest.raises(SimError, match="realtime"):
        StandIn(settings, realtime=0.0).hold(0.2)


def test_realtime_pacing(settings: Settings):
    s = StandIn(settings, mach=0.7)
    s.hold(0.5)  # computes and caches the trim schedules
    t = time.monotonic()
    s.hold(2.0)
    batch = time.monotonic() - t
    s.realtime = 10.0
    t = time.monotonic()
    s.hold(2.0)
    paced = time.monotonic() - t
    assert paced >= 0.19  # 2 s simulated at 10x
    assert batch < paced


def test_default_flying_prints_nothing(settings: Settings, capfd):
    """JSBSim's pull-up trimmer writes to fd 1; the shipped table keeps the cockpit clean."""
    s = StandIn(settings, load_sim_config().perfect_pilot(), mach=0.7)
    assert s.feasible(CARD_M07)[0]
    s.hold(0.4)
    out, _ = capfd.readouterr()
    assert out == ""


# ----------------------------------------------------------------------------- flying


@pytest.mark.slow
def test_trim_table_matches_live_trims():
    from ftplan.sim import _trim_table as table

    keys = sorted(table.TRIMS)[::41]
    assert len(keys) >= 10
    for mach, fuel, nz in keys:
        live = live_pullup_trim(mach, table.ALTITUDE_FT, fuel, nz)
        tabled = table.TRIMS[(mach, fuel, nz)]
        if tabled is None:
            assert live is None, (mach, fuel, nz)
        else:
            assert live is not None, (mach, fuel, nz)
            assert (live.stick, live.throttle, live.alpha_rad) == pytest.approx(tabled, abs=1e-9)
    assert all(table.TRIMS[(0.5, f, 4.0)] is None for f in trimtable.FUELS)  # facts.md: no 4 g
    assert table.TRIMS[(0.7, 5000.0, 4.0)] is not None


def test_trim_table_generator_writes_the_shipped_file_byte_for_byte(tmp_path, monkeypatch):
    from ftplan.sim import _trim_table as table

    monkeypatch.setattr(trimtable, "generate", lambda: dict(table.TRIMS))
    out = tmp_path / "_trim_table.py"
    assert trimtable.write(out) == len(table.TRIMS)
    assert out.read_bytes() == trimtable.TABLE_FILE.read_bytes()


@pytest.mark.slow
def test_porpoise_tracks_the_card(settings: Settings, m07_flight):
    _, _, _, r, sent = m07_flight
    assert r.feasible and r.ok, r.problems
    assert r.nz_rms_error_g < 0.1
    assert abs(r.final_mach - CARD_M07.mach) < 0.02
    assert r.nz_g.max() > 1.9 and r.nz_g.min() < -0.9
    assert r.duration_s == pytest.approx(duration_s(CARD_M07, settings.flight), abs=0.21)
    assert np.allclose(np.diff(r.t_s), 1.0 / settings.flight.sample_rate_hz)
    assert [f["time_s"] for f in sent] == [f["time_s"] for f in r.frames]  # t = 0 included
    assert set(REQUIRED_CHANNELS) | {"cm_true", "m_pitch_lbft"} <= set(r.frames[0])
    assert r.fuel_used_lb > 0


@pytest.mark.slow
def test_transition_acquires_mach_and_altitude(settings: Settings, m07_flight, perfect):
    _, fuel0, tr, _, _ = m07_flight
    tol = perfect.transition
    assert tr.converged, tr.reason
    assert abs(tr.final_mach - 0.7) <= tol.mach_tolerance
    assert abs(tr.final_alt_ft - settings.flight.reference_altitude_ft) <= tol.altitude_tolerance_ft
    assert tol.stable_s <= tr.duration_s < tol.time_limit_s
    assert 0 < tr.fuel_used_lb < fuel0


@pytest.mark.slow
def test_true_cm_matches_in_flight_truth(settings: Settings, m07_flight):
    _, _, _, r, _ = m07_flight
    cols = r.columns()
    states = np.column_stack([cols[k] for k in STATE_COLUMNS])
    cm = true_cm(states, settings)
    assert np.ptp(cols["cm_true"]) > 1e-3  # the porpoise actually moves Cm
    np.testing.assert_allclose(cm, cols["cm_true"], atol=1e-4)


def test_a_trim_on_the_leading_edge_flap_switch_is_not_an_infeasible_card(settings: Settings):
    """M0.6 / 2 g at the 2,000 lb bucket: JSBSim's trim stops at alpha = 5.0 deg, where f16.xml
    switches the leading-edge flap down, so no steady state exists there; the same aircraft
    trims 0.05 g either side within stick authority, and the card is feasible. Beyond the
    envelope (M0.5 / 4 g) the bracket fails too."""
    from ftplan.sim.f16 import holds_pullup, live_pullup_trim, pullup_trim

    assert pullup_trim(0.6, 15000.0, 2000.0, 2.0) is None  # tabled as failing, and live:
    assert live_pullup_trim(0.6, 15000.0, 2000.0, 2.0) is None
    below, above = (live_pullup_trim(0.6, 15000.0, 2000.0, n) for n in (1.95, 2.05))
    assert below is not None and above is not None
    assert below.alpha_rad < 0.0873 < above.alpha_rad  # the flap's switch lies in between
    assert holds_pullup(0.6, 15000.0, 2000.0, 2.0)
    assert not holds_pullup(0.5, 15000.0, 2000.0, 4.0)
    card = Maneuver(mach=0.6, gdot_up=0.5, gdot_down=-0.5, g_peak=2.0, g_min=-1.0)
    assert StandIn(settings, fuel_lb=2000.0, mach=0.6).feasible(card) == (True, "")


@pytest.mark.slow
def test_m05_4g_is_reported_infeasible(settings: Settings, perfect):
    s = StandIn(settings, perfect, mach=0.5)
    ok, why = s.feasible(CARD_M05_4G)
    assert not ok and "4 g" in why
    assert s.feasible(replace(CARD_M05_4G, g_peak=3.0))[0]
    r = s.fly(CARD_M05_4G)
    assert not r.feasible and not r.peak_reached and not r.ok
    assert r.nz_g.max() < 3.6  # facts.md: ~3.2 g with the stick fully aft
    assert any("peak not reached" in p for p in r.problems)


@pytest.mark.slow
def test_execution_noise_repeats_per_seed(settings: Settings):
    def fly(seed: int) -> np.ndarray:
        return StandIn(settings, seed=seed, mach=0.7).fly(CARD_M07).nz_g

    a, b, c = fly(7), fly(7), fly(8)
    np.testing.assert_array_equal(a, b)
    n = min(len(a), len(c))  # the onset delay can add a sample
    assert np.abs(a[:n] - c[:n]).max() > 0.02


@pytest.mark.slow
def test_packets_decode_over_loopback(settings: Settings):
    """StandIn -> XPlaneSender -> real UDP socket -> Listener: every frame arrives, same values."""
    got: list[dict[str, float]] = []
    done = threading.Event()
    sent: list[dict[str, float]] = []
    with Listener("127.0.0.1", 0, allow_from=["127.0.0.1"]) as lis:
        lis.subscribe(lambda f: (got.append(f), len(got) >= 16 and done.set()))
        with XPlaneSender("127.0.0.1", lis.port) as sender:
            s = StandIn(settings, mach=0.8)

            def send(f: dict[str, float]) -> None:
                sent.append(f)
                sender.send(f)

            s.hold(3.0, send)
            s.hold(0.2, send)  # sends the last sample of the first hold
            assert sender.sent == len(sent) == 16  # the initial state + 15 samples
        assert done.wait(3.0)
    for a, b in zip(sent, got, strict=True):
        for ch in ("mach", "alt_ft", "nz_g", "q_rads", "cm_true", "m_pitch_lbft", "sim_time_s"):
            assert b[ch] == pytest.approx(a[ch], rel=1e-5, abs=1e-6), ch


@pytest.mark.slow
def test_serve_flies_cards_and_stops(settings: Settings):
    events: list[str] = []
    stop = threading.Event()
    frames: list[dict[str, float]] = []

    def on_frame(f: dict[str, float]) -> None:
        frames.append(f)
        if any("all cards flown" in e for e in events):
            stop.set()  # hold_after_s=None holds until stopped

    with Listener("127.0.0.1", 0) as lis:
        lis.subscribe(on_frame)
        n = serve(
            [CARD_M07],
            port=lis.port,
            realtime=None,
            settings=settings,
            on_event=events.append,
            lead_in_s=0.4,
            hold_after_s=None,
            stop=stop,
        )
        # Flat out, the sender finishes long before the listener has read the socket: drain
        # what is still queued before the listener closes (else this test races).
        deadline, seen = time.monotonic() + 3.0, -1
        while time.monotonic() < deadline and len(frames) != seen:
            seen = len(frames)
            time.sleep(0.2)
    assert n == 1
    assert any("porpoise" in e for e in events)
    assert "stopped" in events[-1]
    assert len(frames) > duration_s(CARD_M07, settings.flight) * 5


@pytest.mark.slow
def test_serve_process_stops_cleanly_on_sigterm():
    """`ftplan sim` as a process: streams in real time, exits 0 on SIGTERM, says so."""
    with Listener("127.0.0.1", 0) as lis:
        code = (
            f"from ftplan.sim import serve; serve([], port={lis.port}, realtime=1.0, lead_in_s=0.4)"
        )
        proc = subprocess.Popen(
            [sys.executable, "-c", code],
            cwd=Path(__file__).resolve().parents[1],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            deadline = time.monotonic() + 30.0
            while lis.link().frames < 3 and time.monotonic() < deadline:
                time.sleep(0.05)
            assert lis.link().frames >= 3
            proc.send_signal(signal.SIGTERM)
            out, err = proc.communicate(timeout=15)
        finally:
            proc.kill()
    assert proc.returncode == 0, err
    assert "holding level flight" in out and "stand-in stopped" in out
    assert "Traceback" not in err
