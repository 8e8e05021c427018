"""X-Plane DATA / RREF codec: hand-built packets (struct, not the codec) and round trips."""

from __future__ import annotations

import math
import struct

import pytest

from ftplan.core.errors import ConfigError
from ftplan.telemetry.channels import CHANNEL_NAMES, TRUTH_CHANNELS
from ftplan.telemetry.xplane import (
    PacketError,
    XPlaneConfig,
    decode_data,
    decode_frame,
    decode_rref,
    default_config,
    encode_data,
    encode_frame,
    encode_rref_request,
    encode_rref_response,
    frame_from_rref,
    load_xplane_config,
    rref_requests,
)

U = -999.0


def rec(index: int, *vals: float) -> bytes:
    vals = vals + (U,) * (8 - len(vals))
    return struct.pack("<i8f", index, *vals)


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def test_hand_built_packet_decodes_to_internal_units() -> None:
    # What X-Plane 11 would send: ktas 432, Mach 0.7, G 2.5, density ratio 0.6292, qbar 520 psf,
    # Q P R in rad/s, alpha 4 deg, alt 15000 ft, two engines at 3600 and 1800 lb/h, 8000 lb fuel
    # in two tanks, elevator halves -2 and -2.4 deg (averaged), aero pitch moment row 64.
    pkt = b"DATA*" + b"".join(
        [
            rec(3, 250.0, 249.0, 432.0, 430.0),
            rec(4, 0.7, U, 120.0, U, 2.5, 0.1, 0.0),
            rec(6, 16.9, -15.0, U, 0.6292, 620.0, 520.0),
            rec(16, 0.2, 0.01, -0.02),
            rec(18, 4.0, 0.5),
            rec(20, 40.0, -120.0, 15000.0, 14000.0),
            rec(45, 3600.0, 1800.0),
            rec(62, 5000.0, 3000.0),
            rec(64, 9000.0, 800.0, 10.0, 5.0, -15000.0, 3.0),
            rec(74, -2.0, -2.4),
        ]
    )
    frame, unknown = decode_frame(pkt, default_config())
    assert unknown == ()
    # Expected values computed from textbook constants, not from the codec's table.
    assert frame["vtrue_fps"] == pytest.approx(432.0 * 1852.0 / 0.3048 / 3600.0, rel=1e-6)
    assert frame["mach"] == pytest.approx(0.7, rel=1e-6)
    assert frame["nz_g"] == pytest.approx(2.5)
    assert frame["rho_slugft3"] == pytest.approx(0.6292 * 0.0023769, rel=1e-4)
    assert frame["qbar_psf"] == pytest.approx(520.0)
    assert frame["q_rads"] == pytest.approx(f32(0.2))
    assert frame["p_rads"] == pytest.approx(f32(0.01))
    assert frame["r_rads"] == pytest.approx(f32(-0.02))
    assert frame["alpha_rad"] == pytest.approx(math.radians(4.0), rel=1e-6)
    assert frame["alt_ft"] == 15000.0
    assert frame["fuel_flow_pps"] == pytest.approx(5400.0 / 3600.0, rel=1e-6)
    assert frame["fuel_lb"] == pytest.approx(8000.0)
    assert frame["de_rad"] == pytest.approx(math.radians(-2.2), rel=1e-6)
    assert frame["m_pitch_lbft"] == pytest.approx(-15000.0)
    # Not sent: absent (the listener fills NaN), never zero.
    for name in ("cm_true", "throttle", "sim_time_s", "time_s"):
        assert name not in frame


def test_unknown_records_are_reported_not_fatal_but_all_unknown_is_a_drop() -> None:
    pkt = b"DATA\x00" + rec(4, 0.8) + rec(17, 5.0, 1.0, 270.0)
    frame, unknown = decode_frame(pkt)
    assert frame == {"mach": pytest.approx(0.8)}
    assert unknown == (17,)
    with pytest.raises(PacketError) as e:
        decode_frame(b"DATA*" + rec(17, 1.0) + rec(99, 2.0))
    assert e.value.reason == "unknown_index"


@pytest.mark.parametrize(
    ("packet", "reason"),
    [
        (b"", "truncated"),
        (b"DAT", "truncated"),
        (b"DATA*", "truncated"),
        (b"DATX*" + rec(4, 0.7), "bad_header"),
        (b"data*" + rec(4, 0.7), "bad_header"),
        (b"DATA*" + rec(4, 0.7)[:-1], "bad_length"),
        (b"DATA*" + rec(4, 0.7) + b"\x00" * 8, "bad_length"),
        (b"DATA*" + rec(4, float("nan")), "non_finite"),
        (b"DATA*" + rec(16, 0.0, float("inf")), "non_finite"),
        (b"DATA*" + rec(4, 0.7) + rec(4, 0.8), "duplicate_index"),
        (
            b"DATA*" + rec(4, 0.7) * 1 + rec(3, 1.0) + b"".join(rec(i) for i in range(300, 560)),
            "oversized",
        ),
    ],
)
def test_bad_packets_raise_packet_error_with_reason(packet: bytes, reason: str) -> None:
    with pytest.raises(PacketError) as e:
        decode_frame(packet)
    assert e.value.reason == reason
    assert "\n" not in str(e.value)


def test_encode_data_matches_struct_and_decodes_back() -> None:
    pkt = encode_data({4: [0.7, 1.0], 250: [-0.02]})
    assert pkt == b"DATA*" + rec(4, 0.7, 1.0) + rec(250, -0.02)
    back = decode_data(pkt)
    assert list(back) == [4, 250]
    assert back[4][:3] == (f32(0.7), 1.0, U)
    with pytest.raises(ValueError):
        encode_data({4: [0.0] * 9})


def full_frame() -> dict[str, float]:
    return {
        "mach": 0.83,
        "rho_slugft3": 0.001496,
        "qbar_psf": 612.5,
        "p_rads": 0.012,
        "q_rads": -0.21,
        "r_rads": 0.003,
        "alpha_rad": 0.071,
        "de_rad": -0.044,
        "nz_g": 3.25,
        "vtrue_fps": 840.2,
        "alt_ft": 15123.0,
        "fuel_flow_pps": 1.37,
        "fuel_lb": 6120.5,
        "m_pitch_lbft": -15210.0,
        "cm_true": -0.0123,
        "throttle": 0.62,
        "sim_time_s": 123.4,
    }


def test_encode_frame_round_trip_every_mapped_channel() -> None:
    cfg = default_config()
    frame = full_frame()
    assert set(frame) == set(CHANNEL_NAMES) - {"time_s"}
    assert set(cfg.channels()) == set(frame)
    back, unknown = decode_frame(encode_frame(frame, cfg), cfg)
    assert unknown == ()
    assert set(back) == set(frame)
    for k, v in frame.items():
        assert back[k] == pytest.approx(v, rel=1e-6), k  # float32 on the wire


def test_encode_frame_leaves_nan_channels_unsent() -> None:
    frame = full_frame() | {"m_pitch_lbft": math.nan, "cm_true": math.nan, "time_s": 9.0}
    del frame["throttle"]
    pkt = encode_frame(frame)
    back, _ = decode_frame(pkt)
    assert "m_pitch_lbft" not in back and "cm_true" not in back and "throttle" not in back
    indices = {struct.unpack_from("<i", pkt, 5 + 36 * i)[0] for i in range((len(pkt) - 5) // 36)}
    assert 250 not in indices and 64 not in indices  # records with nothing to say are left out
    assert set(TRUTH_CHANNELS) == {"cm_true"}


def test_rref_request_layout_and_response_decoding() -> None:
    req = encode_rref_request("sim/flightmodel/misc/machno", 5, 3)
    assert len(req) == 413
    assert req[:5] == b"RREF\x00"
    assert struct.unpack_from("<ii", req, 5) == (5, 3)
    assert req[13:40] == b"sim/flightmodel/misc/machno" and req[40:] == b"\x00" * 373
    cfg = default_config()
    reqs = rref_requests(cfg, freq_hz=0)  # unsubscribe
    assert len(reqs) == len(cfg.rref) and all(struct.unpack_from("<i", r, 5)[0] == 0 for r in reqs)

    names = [d.dataref for d in cfg.rref]
    i_alpha = names.index("sim/flightmodel/position/alpha")
    i_q = names.index("sim/flightmodel/position/Qrad")
    i_rho = names.index("sim/weather/sigma")
    i_v = names.index("sim/flightmodel/position/true_airspeed")
    i_ff = names.index("sim/flightmodel/engine/ENGN_FF_[0]")
    pkt = b"RREF," + b"".join(
        struct.pack("<if", i, v)
        for i, v in [(i_alpha, 4.0), (i_q, -0.17), (i_rho, 0.628), (i_v, 230.0), (i_ff, 0.5)]
    )
    assert (
        encode_rref_response({i_alpha: 4.0, i_q: -0.17, i_rho: 0.628, i_v: 230.0, i_ff: 0.5}) == pkt
    )
    values = decode_rref(pkt)
    frame, unknown = frame_from_rref(values, cfg)
    assert unknown == ()
    assert frame["alpha_rad"] == pytest.approx(math.radians(4.0), rel=1e-6)
    assert frame["q_rads"] == pytest.approx(-0.17, rel=1e-6)
    rho = f32(0.628) * 0.0023769
    v = 230.0 / 0.3048
    assert frame["rho_slugft3"] == pytest.approx(rho, rel=1e-4)
    assert frame["vtrue_fps"] == pytest.approx(v, rel=1e-6)
    assert frame["fuel_flow_pps"] == pytest.approx(0.5 * 2.20462262, rel=1e-6)
    assert frame["qbar_psf"] == pytest.approx(0.5 * rho * v * v, rel=1e-4)  # derived


@pytest.mark.parametrize(
    ("packet", "reason"),
    [
        (b"RRE", "truncated"),
        (b"RREF,", "truncated"),
        (b"DATA," + struct.pack("<if", 0, 1.0), "bad_header"),
        (b"RREF," + struct.pack("<if", 0, 1.0)[:-2], "bad_length"),
        (b"RREF," + struct.pack("<if", 0, float("nan")), "non_finite"),
    ],
)
def test_bad_rref_packets(packet: bytes, reason: str) -> None:
    with pytest.raises(PacketError) as e:
        decode_rref(packet)
    assert e.value.reason == reason


def test_rref_unknown_index() -> None:
    with pytest.raises(PacketError) as e:
        frame_from_rref({999: 1.0})
    assert e.value.reason == "unknown_index"


def write_cfg(tmp_path, text: str):
    p = tmp_path / "xplane.yaml"
    p.write_text(text)
    return p


def test_config_validation_one_line_errors(tmp_path) -> None:
    ok = load_xplane_config(
        write_cfg(tmp_path, "data:\n  4:\n    - {slot: 0, channel: mach, unit: '-'}\n")
    )
    assert isinstance(ok, XPlaneConfig) and ok.channels() == ("mach",)
    bad = {
        "unknown channel": "data:\n  4:\n    - {slot: 0, channel: speed, unit: '-'}\n",
        "unknown unit": "data:\n  4:\n    - {slot: 0, channel: mach, unit: furlongs}\n",
        "slot 9": "data:\n  4:\n    - {slot: 9, channel: mach, unit: '-'}\n",
        "already read": (
            "data:\n  4:\n    - {slot: 0, channel: mach, unit: '-'}\n"
            "  5:\n    - {slot: 0, channel: mach, unit: '-'}\n"
        ),
        "missing": "rref: []\n",
    }
    for needle, text in bad.items():
        with pytest.raises(ConfigError) as e:
            load_xplane_config(write_cfg(tmp_path, text))
        msg = str(e.value)
        assert needle in msg and "xplane.yaml" in msg and "\n" not in msg, msg


def test_random_datagrams_only_ever_raise_packet_error() -> None:
    import numpy as np

    rng = np.random.default_rng(11)
    cfg = default_config()
    reasons = set()
    for _ in range(3000):
        n = int(rng.integers(0, 400))
        body = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
        head = [b"", b"DATA*", b"RREF,", b"DATA"][int(rng.integers(0, 4))]
        if head == b"DATA*" and rng.random() < 0.5:  # well-formed length, random content
            body = body[: len(body) // 36 * 36]
        try:
            decode_frame(head + body, cfg)
        except PacketError as e:
            reasons.add(e.reason)
    assert {"truncated", "bad_header", "bad_length"} <= reasons
