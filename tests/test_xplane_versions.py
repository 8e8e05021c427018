"""X-Plane 11 vs 12: one flight state sent three ways (XP11 DATA, XP12 DATA, RREF) decodes to
one frame; misfitting DATA is refused, never published; auto asks the version over RREF; the
BECN beacon is found over loopback unicast (no multicast in tests).

Packets are built with struct and textbook constants here, not with the codec's tables.
"""

from __future__ import annotations

import dataclasses
import math
import socket
import struct
import threading
import time
from pathlib import Path

import pytest

from ftplan.telemetry.beacon import BeaconError, find_xplane, parse_beacon
from ftplan.telemetry.listener import Listener
from ftplan.telemetry.xplane import (
    decode_data,
    decode_rref,
    frame_from_records,
    frame_from_rref,
    load_xplane_config,
    xplane_map,
)
from ftplan.telemetry.xpversion import (
    VERSION_DATAREF,
    VERSION_INDEX,
    MapSelector,
    major_version,
    misfit,
)

U = -999.0
LOOP = "127.0.0.1"
KT = 1852.0 / 3600.0 / 0.3048  # ft/s per knot
LB = 0.45359237  # kg per lb
LBF_FT = LB * 9.80665 * 0.3048  # N*m per lbf*ft
SLUG = LB * 9.80665 / 0.3048  # kg per slug (lbf s^2 / ft)
RHO0 = 1.225 * 0.3048**3 / SLUG  # ISA sea-level density, slug/ft^3


def rec(index: int, *vals: float) -> bytes:
    return struct.pack("<i8f", index, *(vals + (U,) * (8 - len(vals))))


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


# One flight state, in ftplan's internal units.
KTAS, SIGMA = 430.0, 0.6292
STATE = {
    "mach": 0.72,
    "vtrue_fps": KTAS * KT,
    "rho_slugft3": SIGMA * RHO0,
    "p_rads": 0.05,
    "q_rads": 0.18,
    "r_rads": -0.02,
    "alpha_rad": math.radians(5.0),
    "nz_g": 2.5,
    "alt_ft": 15000.0,
    "fuel_flow_pps": 1.5,
    "fuel_lb": 6000.0,
    "de_rad": math.radians(-2.2),  # tail halves -2.0 and -2.4 deg
    "m_pitch_lbft": -15000.0,
    "throttle": 0.8,
    "sim_time_s": 100.0,
}
STATE["qbar_psf"] = 0.5 * STATE["rho_slugft3"] * STATE["vtrue_fps"] ** 2


def common_rows() -> list[bytes]:
    s = STATE
    return [
        rec(1, 101.0, 100.5, s["sim_time_s"]),
        rec(3, 300.0, 299.0, KTAS, 428.0),
        rec(4, s["mach"], U, 1200.0, U, s["nz_g"], 0.1, 0.0),
        rec(18, 5.0, 0.3),
        rec(20, 40.0, -120.0, s["alt_ft"], 14000.0),
        rec(25, s["throttle"]),
        rec(45, s["fuel_flow_pps"] * 3600.0),  # lb/h, one engine
        rec(62, 4000.0, 2000.0),  # lb, two tanks
        rec(64, 9000.0, 800.0, 10.0, 5.0, s["m_pitch_lbft"], 3.0),  # aero L D S L M N
        rec(74, -2.0, -2.4),  # left, right half of elevator set 0 (deg)
    ]


def xp11_packet() -> bytes:
    s = STATE
    return b"DATA*" + b"".join(
        [
            *common_rows(),
            rec(6, 16.9, -15.0, -12.0, SIGMA, 620.0, s["qbar_psf"]),
            rec(16, s["q_rads"], s["p_rads"], s["r_rads"]),  # Q, P, R rad/s
        ]
    )


def xp12_packet() -> bytes:
    s = STATE
    deg = 180.0 / math.pi
    return b"DATA*" + b"".join(
        [
            *common_rows(),
            rec(151, 16.9, -15.0, -12.0, SIGMA, 620.0, s["qbar_psf"]),
            rec(16, s["p_rads"] * deg, s["q_rads"] * deg, s["r_rads"] * deg),  # P, Q, R deg/s
        ]
    )


def rref_values(cfg) -> dict[int, float]:
    s = STATE
    by_name = {
        "sim/flightmodel/misc/machno": s["mach"],
        "sim/weather/sigma": SIGMA,
        "sim/flightmodel/position/Prad": s["p_rads"],
        "sim/flightmodel/position/Qrad": s["q_rads"],
        "sim/flightmodel/position/Rrad": s["r_rads"],
        "sim/flightmodel/position/alpha": 5.0,
        "sim/flightmodel/forces/g_nrml": s["nz_g"],
        "sim/flightmodel/position/true_airspeed": s["vtrue_fps"] * 0.3048,
        "sim/flightmodel/position/elevation": s["alt_ft"] * 0.3048,
        "sim/flightmodel/engine/ENGN_FF_[0]": s["fuel_flow_pps"] * LB,
        "sim/flightmodel/weight/m_fuel_total": s["fuel_lb"] * LB,
        "sim/flightmodel/forces/M_aero": s["m_pitch_lbft"] * LBF_FT,
        "sim/flightmodel2/wing/elevator1_deg[8]": -2.0,
        "sim/flightmodel2/wing/elevator1_deg[9]": -2.4,
        "sim/flightmodel/engine/ENGN_thro[0]": s["throttle"],
        "sim/time/total_flight_time_sec": s["sim_time_s"],
    }
    names = [d.dataref for d in cfg.rref]
    assert set(names) == set(by_name)
    return {i: f32(by_name[n]) for i, n in enumerate(names)}


def rref_packet(values: dict[int, float]) -> bytes:
    return b"RREF," + b"".join(struct.pack("<if", i, v) for i, v in values.items())


def test_rho0_is_isa_sea_level() -> None:
    assert pytest.approx(0.0023769, rel=1e-4) == RHO0


def test_same_state_three_ways_decodes_to_the_same_frame() -> None:
    m11, m12 = xplane_map(11, "F-16"), xplane_map(12, "F-16")
    r11 = decode_data(xp11_packet())
    r12 = decode_data(xp12_packet())
    f11, u11 = frame_from_records(r11, m11)
    f12, u12 = frame_from_records(r12, m12)
    fr, ur = frame_from_rref(decode_rref(rref_packet(rref_values(m12))), m12)
    assert u11 == () and u12 == () and ur == ()
    assert misfit(r11, f11, m11) is None and misfit(r12, f12, m12) is None
    for frame in (f11, f12, fr):
        assert set(frame) == set(STATE)
        for k, v in STATE.items():
            # float32 on the wire; RREF's q-bar is derived from float32 rho and V
            assert frame[k] == pytest.approx(v, rel=3e-6, abs=1e-9), k
    for k in STATE:
        assert f11[k] == pytest.approx(f12[k], rel=3e-6, abs=1e-9), k
        assert fr[k] == pytest.approx(f11[k], rel=3e-6, abs=1e-9), k


def test_xp12_data_with_the_11_map_is_misfit_and_vice_versa() -> None:
    m11, m12 = xplane_map(11), xplane_map(12)
    r12 = decode_data(xp12_packet())
    why = misfit(r12, frame_from_records(r12, m11)[0], m11)
    assert why is not None and "row 151" in why and "--xplane 12" in why and "\n" not in why
    r11 = decode_data(xp11_packet())
    why = misfit(r11, frame_from_records(r11, m12)[0], m12)
    assert why is not None and "no row 151" in why and "--xplane 11" in why


def test_rate_and_qbar_rules() -> None:
    m11 = xplane_map(11)
    # XP12 row 16 (deg/s) without the tell-tale row 151: the rate rule catches it
    recs = decode_data(b"DATA*" + rec(16, 2.9, 10.3, -1.1) + rec(4, 0.7))
    why = misfit(recs, frame_from_records(recs, m11)[0], m11)
    assert why is not None and "rad/s" in why and "--xplane 12" in why
    # row 6 that is not the atmosphere (X-Plane 12's weather row): q-bar disagrees with rho V^2/2
    recs = decode_data(
        b"DATA*" + rec(3, 300.0, 299.0, 430.0) + rec(6, 29.92, 15.0, 0, 10.0, 0, 3.0)
    )
    why = misfit(recs, frame_from_records(recs, m11)[0], m11)
    assert why is not None and "q-bar" in why
    # the stand-in's private row 250 is in the map: not foreign
    recs = decode_data(b"DATA*" + rec(4, 0.7) + rec(250, -0.01))
    assert misfit(recs, frame_from_records(recs, m11)[0], m11) is None


def _drain_until(lis: Listener, pred, timeout: float = 5.0) -> None:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end and not pred():
        time.sleep(0.02)


def test_listener_refuses_xp12_packets_with_the_11_map_and_publishes_nothing() -> None:
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    with tx, Listener(LOOP, 0, selector=MapSelector("11"), poll_s=0.05) as lis:
        got: list[dict] = []
        lis.subscribe(got.append)
        t_end = time.monotonic() + 10.0
        while lis.refused is None and time.monotonic() < t_end:  # sustained: >= 5 over >= 1 s
            tx.sendto(xp12_packet(), (LOOP, lis.port))
            time.sleep(0.05)
        sent = lis.link().datagrams
        # a fitting XP11 packet after the refusal is refused too: the map is wrong for this sim
        tx.sendto(xp11_packet(), (LOOP, lis.port))
        _drain_until(lis, lambda: lis.link().datagrams == sent + 1)
        link = lis.link()
    assert got == [] and link.frames == 0 and set(link.drops) == {"unknown_row", "map_mismatch"}
    # every XP12 packet before the refusal was one odd datagram (row 151 is not on 11)
    assert link.drops["unknown_row"] >= 4 and link.drops["map_mismatch"] >= 2
    assert lis.refused is not None and "--xplane 12" in lis.refused
    assert link.summary().startswith("refused: ") and "\n" not in link.summary()


class FakeXPlane:
    """A UDP socket standing in for X-Plane's receive port: logs RREF requests, can answer."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((LOOP, 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.requests: list[tuple[int, int, str, tuple[str, int]]] = []

    def poll(self) -> None:
        try:
            data, addr = self.sock.recvfrom(1024)
        except TimeoutError:
            return
        freq, index, name = struct.unpack("<4sxii400s", data)[1:]
        self.requests.append((freq, index, name.rstrip(b"\0").decode(), addr))

    def close(self) -> None:
        self.sock.close()


@pytest.mark.parametrize(("internal", "version"), [(120100, 12), (115101, 11)])
def test_auto_asks_the_version_over_rref_then_decodes_with_that_map(internal, version) -> None:
    xp = FakeXPlane()
    maps = {v: dataclasses.replace(xplane_map(v), command_port=xp.port) for v in (11, 12)}
    packet = xp12_packet() if version == 12 else xp11_packet()
    sel = MapSelector("auto", maps=maps, timeout_s=5.0)
    try:
        with Listener(LOOP, 0, selector=sel, poll_s=0.05) as lis:
            got: list[dict] = []
            lis.subscribe(got.append)
            xp.sock.sendto(packet, (LOOP, lis.port))  # DATA first: tells where X-Plane is
            _drain_until(lis, lambda: (xp.poll(), xp.requests)[1])
            freq, index, name, reply_to = xp.requests[0]
            assert (freq, index, name) == (1, VERSION_INDEX, VERSION_DATAREF)
            assert lis.link().drops == {"awaiting_version": 1} and got == []
            xp.sock.sendto(b"RREF," + struct.pack("<if", VERSION_INDEX, internal), reply_to)
            _drain_until(lis, lambda: sel.cfg is not None)
            xp.sock.sendto(packet, (LOOP, lis.port))
            _drain_until(lis, lambda: len(got) == 1)
            _drain_until(lis, lambda: (xp.poll(), any(r[0] == 0 for r in xp.requests))[1])
    finally:
        xp.close()
    assert sel.cfg.version == version and sel.refused is None and major_version(internal) == version
    assert got[0]["q_rads"] == pytest.approx(STATE["q_rads"], rel=1e-6)
    assert (0, VERSION_INDEX, VERSION_DATAREF) in [r[:3] for r in xp.requests]  # query cancelled


def _auto_without_reply(packet: bytes) -> tuple[MapSelector, Listener, list[dict]]:
    """Send `packet` at 20 Hz to an auto listener whose version query nobody answers."""
    xp = FakeXPlane()  # never answers
    maps = {v: dataclasses.replace(xplane_map(v), command_port=xp.port) for v in (11, 12)}
    sel = MapSelector("auto", maps=maps, timeout_s=0.4)
    got: list[dict] = []
    try:
        with Listener(LOOP, 0, selector=sel, poll_s=0.05) as lis:
            lis.subscribe(got.append)
            t_end = time.monotonic() + 5.0
            while time.monotonic() < t_end and lis.refused is None and len(got) < 3:
                xp.sock.sendto(packet, (LOOP, lis.port))
                time.sleep(0.05)
    finally:
        xp.close()
    return sel, lis, got


def test_auto_without_a_version_reply_and_no_layout_shown_is_refused_in_one_line() -> None:
    # rows 4, 16, 18 read alike on both maps and carry no atmosphere row: nothing proves one
    sel, lis, got = _auto_without_reply(b"DATA*" + rec(4, 0.7) + rec(16, 0.1) + rec(18, 5.0))
    assert got == [] and lis.refused is not None
    assert "no reply" in lis.refused and "--xplane 11 or 12" in lis.refused
    assert "\n" not in lis.refused and sel.cfg is None


def test_explicit_version_contradicted_by_the_simulator_is_refused() -> None:
    sel = MapSelector("11")
    sel.on_version(120100)
    assert sel.refused is not None and "--xplane 12" in sel.refused


def test_fuel_units_per_aircraft_all_engines_and_elevator_halves(tmp_path) -> None:
    base = Path(xplane_map(11).source).read_text()
    piston = (
        "  Piston:\n    engines: 4\n    fuel_flow_unit: gal/h\n    fuel_weight_unit: gal\n"
        "    fuel_density_lb_per_gal: 6.0\n    elevator_slots: [2, 3]\n"
        "    elevator_surfaces: [4, 5]\n"
    )
    p = tmp_path / "xplane11.yaml"
    p.write_text(base.replace("  F-16:\n", piston + "  F-16:\n", 1))
    cfg = load_xplane_config(p, "Piston")
    assert cfg.aircraft == "Piston"
    # row 45: 10 + 5 gal/h on two engines at 6 lb/gal = 90 lb/h; row 62: 100 gal = 600 lb;
    # row 74 set 1 (slots 2, 3) averaged
    recs = decode_data(b"DATA*" + rec(45, 10.0, 5.0) + rec(62, 60.0, 40.0) + rec(74, 0, 0, -1, -3))
    frame, _ = frame_from_records(recs, cfg)
    assert frame["fuel_flow_pps"] == pytest.approx(90.0 / 3600.0, rel=1e-6)
    assert frame["fuel_lb"] == pytest.approx(600.0, rel=1e-6)
    assert frame["de_rad"] == pytest.approx(math.radians(-2.0), rel=1e-6)
    names = [d.dataref for d in cfg.rref]
    ff = [i for i, n in enumerate(names) if "ENGN_FF_" in n]
    assert [names[i] for i in ff] == [f"sim/flightmodel/engine/ENGN_FF_[{i}]" for i in range(4)]
    assert [n for n in names if "elevator1_deg" in n] == [
        "sim/flightmodel2/wing/elevator1_deg[4]",
        "sim/flightmodel2/wing/elevator1_deg[5]",
    ]
    frame, _ = frame_from_rref({i: 0.25 for i in ff}, cfg)
    assert frame["fuel_flow_pps"] == pytest.approx(1.0 / LB, rel=1e-6)  # 4 x 0.25 kg/s summed
    # the sortie's aircraft not in the map: the default block
    assert load_xplane_config(p, "T-38").aircraft == "default"


def hand_beacon(version: int, role: int = 1, app: int = 1, port: int = 49000) -> bytes:
    # b"BECN\0", major 1, minor 2, host id, version, role, port, name\0, raknet port
    return (
        b"BECN\x00" + struct.pack("<BBiiIH", 1, 2, app, version, role, port) + b"sim-pc\x00\x00\x00"
    )


def test_beacon_found_over_loopback_unicast(free_udp_port) -> None:
    port = free_udp_port()
    found: list = []
    th = threading.Thread(
        target=lambda: found.append(find_xplane(3.0, port=port, group=None, bind=LOOP))
    )
    th.start()
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    with tx:
        t_end = time.monotonic() + 3.0
        while th.is_alive() and time.monotonic() < t_end:
            tx.sendto(hand_beacon(120100, role=2), (LOOP, port))  # an external visual: ignored
            tx.sendto(b"DATA*" + rec(4, 0.7), (LOOP, port))  # not a beacon
            tx.sendto(hand_beacon(120100, port=49010), (LOOP, port))
            time.sleep(0.05)
    th.join()
    (b,) = found
    assert (b.host, b.port, b.version, b.name) == (LOOP, 49010, 120100, "sim-pc")
    assert parse_beacon(hand_beacon(110000, app=2), LOOP) is None  # Plane Maker


def test_no_beacon_is_one_line_error(free_udp_port) -> None:
    with pytest.raises(BeaconError) as e:
        find_xplane(0.2, port=free_udp_port(), group=None, bind=LOOP)
    assert "--rref HOST" in str(e.value) and "\n" not in str(e.value)


def test_auto_takes_the_11_map_from_the_stand_ins_private_row_without_asking() -> None:
    sel = MapSelector("auto")
    sel.settle_from_rows(decode_data(xp12_packet()))
    assert sel.cfg is None  # X-Plane's own rows: ask the simulator
    standin = decode_data(b"DATA*" + rec(4, 0.7) + rec(250, -0.01))
    for packet in [standin] * 4 + [decode_data(xp12_packet())] + [standin] * 4:
        sel.settle_from_rows(packet)  # the X-Plane packet breaks the run of row 250s
    assert sel.cfg is None  # 4 in a row: not yet (one stray datagram never decides)
    sel.settle_from_rows(standin)
    assert sel.cfg is not None and sel.cfg.version == 11 and sel.refused is None


def test_a_version_reply_from_anyone_but_the_asked_host_is_ignored() -> None:
    xp = FakeXPlane()
    maps = {v: dataclasses.replace(xplane_map(v), command_port=xp.port) for v in (11, 12)}
    sel = MapSelector("auto", maps=maps, timeout_s=5.0)
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stranger.bind(("127.0.0.2", 0))  # another loopback address: another host to the listener
    try:
        with Listener(LOOP, 0, selector=sel, poll_s=0.05) as lis:
            xp.sock.sendto(xp11_packet(), (LOOP, lis.port))
            _drain_until(lis, lambda: (xp.poll(), xp.requests)[1])
            reply_to = xp.requests[0][3]
            stranger.sendto(b"RREF," + struct.pack("<if", VERSION_INDEX, 120100.0), reply_to)
            time.sleep(0.2)
            assert sel.cfg is None  # not asked: ignored
            xp.sock.sendto(b"RREF," + struct.pack("<if", VERSION_INDEX, 115101.0), reply_to)
            _drain_until(lis, lambda: sel.cfg is not None)
    finally:
        stranger.close()
        xp.close()
    assert sel.cfg is not None and sel.cfg.version == 11
