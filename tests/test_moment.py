"""Cm from telemetry: both methods against analytic oracles, then against the stand-in's truth."""

from __future__ import annotations

import numpy as np
import pytest

from ftplan.aero.moment import MomentError, cm_from_telemetry
from ftplan.core.errors import FtplanError
from ftplan.maneuvers.card import Maneuver
from ftplan.settings import Settings


def _columns(n: int = 60, rate_hz: float = 5.0) -> dict[str, np.ndarray]:
    t = np.arange(n) / rate_hz
    return {
        "time_s": t,
        "qbar_psf": np.full(n, 400.0) + 10 * np.sin(t),
        "p_rads": np.zeros(n),
        "q_rads": np.zeros(n),
        "r_rads": np.zeros(n),
    }


def test_moment_channel_is_used_when_present(settings: Settings):
    cols = _columns()
    a = settings.aircraft
    cols["m_pitch_lbft"] = np.linspace(-20000.0, 30000.0, len(cols["time_s"]))
    cm, method = cm_from_telemetry(cols, a)
    assert method == "moment"
    np.testing.assert_allclose(
        cm, cols["m_pitch_lbft"] / (cols["qbar_psf"] * a.wing_area_ft2 * a.mean_chord_ft)
    )


def test_pitch_rate_method_matches_the_analytic_derivative(settings: Settings):
    """q = A sin(w t): Iyy qdot = Iyy A w cos(w t); a known thrust moment is subtracted."""
    cols = _columns(n=80)
    a = settings.aircraft
    t = cols["time_s"]
    amp, w = 0.08, 2 * np.pi / 8.0  # an 8 s pitch oscillation, like a slow porpoise
    cols["q_rads"] = amp * np.sin(w * t)
    cols["m_pitch_lbft"] = np.full(len(t), np.nan)  # not sent -> fall back
    thrust = np.full(len(t), -5000.0)
    cm, method = cm_from_telemetry(cols, a, thrust_moment_lbft=thrust)
    assert method == "pitch_rate"
    ref = cols["qbar_psf"] * a.wing_area_ft2 * a.mean_chord_ft
    expected = (a.inertia_slug_ft2.iyy * amp * w * np.cos(w * t) - thrust) / ref
    swing = np.abs(expected - expected.mean()).max()
    assert np.abs(cm - expected).max() < 0.01 * swing


def test_inertial_coupling_terms(settings: Settings):
    """Constant Q: no pitch acceleration; the moment is (Ixx - Izz) P R + Ixz (P^2 - R^2)."""
    cols = _columns()
    n = len(cols["time_s"])
    cols["q_rads"] = np.full(n, 0.05)
    cols["p_rads"] = np.full(n, 0.3)
    cols["r_rads"] = np.full(n, 0.1)
    i = settings.aircraft.inertia_slug_ft2
    cm, _ = cm_from_telemetry(cols, settings.aircraft)
    a = settings.aircraft
    expected = ((i.ixx - i.izz) * 0.03 + i.ixz * (0.09 - 0.01)) / (
        cols["qbar_psf"] * a.wing_area_ft2 * a.mean_chord_ft
    )
    np.testing.assert_allclose(cm, expected, atol=1e-12)


def test_missing_channels_are_one_line_errors(settings: Settings):
    cols = _columns()
    del cols["q_rads"]
    with pytest.raises(MomentError, match="q_rads"):
        cm_from_telemetry(cols, settings.aircraft)
    assert issubclass(MomentError, FtplanError)
    short = {k: v[:2] for k, v in _columns().items()}
    with pytest.raises(MomentError, match="at least 3"):
        cm_from_telemetry(short, settings.aircraft)


@pytest.mark.slow
def test_cm_from_standin_telemetry_matches_truth(settings: Settings):
    from ftplan.sim import StandIn, load_sim_config

    card = Maneuver(mach=0.7, gdot_up=0.5, gdot_down=-0.5, g_peak=2.0, g_min=-1.0)
    r = StandIn(settings, load_sim_config().perfect_pilot(), mach=0.7).fly(card)
    cols = r.columns()
    truth = cols["cm_true"]
    cm, method = cm_from_telemetry(cols, settings.aircraft)
    assert method == "moment"
    np.testing.assert_allclose(cm, truth, rtol=1e-9, atol=1e-12)

    no_moment = {k: v for k, v in cols.items() if k != "m_pitch_lbft"}
    cm_q, method = cm_from_telemetry(no_moment, settings.aircraft, r.m_prop_lbft)
    assert method == "pitch_rate"
    rms = float(np.sqrt(np.mean((cm_q - truth) ** 2)))
    assert rms < 0.004, rms  # measured ~0.0013 at M0.7, 0.5 g/s
    assert rms < 0.5 * np.std(truth)  # it tracks the porpoise's Cm, not just its mean
    cm_nothrust, _ = cm_from_telemetry(no_moment, settings.aircraft)
    assert np.sqrt(np.mean((cm_nothrust - truth) ** 2)) > rms  # the thrust moment matters
