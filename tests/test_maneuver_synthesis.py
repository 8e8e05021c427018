"""Action space, fixed card and trajectory synthesis in GP input space (Sec. IV-D)."""

from __future__ import annotations

import numpy as np
import pytest

from ftplan.belief import STATE_NAMES
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import action_space, load_factor_profile
from ftplan.maneuvers.synthesis import synthesize, transition_fuel_lb

# Table I of the paper: M, gdot_up, gdot_down, g_peak, g_min.
TABLE_I = [
    (0.6, 0.5, -0.5, 2.0, -0.5),
    (0.9, 0.5, -0.5, 2.0, -0.5),
    (1.0, 0.5, -0.5, 2.0, -0.5),
    (0.7, 1.5, -1.5, 3.0, -0.5),
    (0.9, 1.5, -1.5, 3.0, -0.5),
    (1.0, 1.5, -1.5, 3.0, -0.5),
    (0.5, 1.5, -1.5, 4.0, -0.5),
]


def _isa(h_ft: float) -> tuple[float, float]:
    """Independent troposphere ISA: (rho slug/ft^3, a ft/s)."""
    h = h_ft * 0.3048
    t = 288.15 - 0.0065 * h
    p = 101325.0 * (t / 288.15) ** 5.25588
    rho = p / (287.05287 * t) / 515.378818
    return rho, float(np.sqrt(1.4 * 287.05287 * t) / 0.3048)


def test_136_candidates_and_table_i_card(settings) -> None:
    cands = action_space(settings.action_space)
    assert len(cands) == 136 and len(set(cands)) == 136
    assert not any(m.mach == 0.5 and m.g_peak == 4.0 for m in cands)
    assert [
        (m.mach, m.gdot_up, m.gdot_down, m.g_peak, m.g_min) for m in settings.fixed_card
    ] == TABLE_I


@pytest.mark.parametrize("mach", [0.5, 0.8, 1.0])
def test_synthesized_states_follow_sec_iv_d(settings, models, mach: float) -> None:
    m = Maneuver(mach=mach, gdot_up=1.5, gdot_down=-0.5, g_peak=3.0, g_min=-1.0)
    weight = 21000.0
    c = synthesize(m, models, settings, weight_lb=weight)
    t, g = load_factor_profile(m, settings.flight)
    assert c.states.shape == (t.size, len(STATE_NAMES))
    # By name: the GP trains on telemetry columns picked by STATE_NAMES (cycle/data.py) and
    # predicts on these synthesized columns, so each must hold what its name says.
    s = dict(zip(STATE_NAMES, c.states.T, strict=True))
    assert np.allclose(np.diff(c.time_s), 1.0 / settings.flight.sample_rate_hz)
    rho, a = _isa(15000.0)
    qbar = 0.5 * rho * (mach * a) ** 2
    np.testing.assert_allclose(s["mach"], mach)
    np.testing.assert_allclose(s["rho_slugft3"], rho, rtol=1e-5)
    np.testing.assert_allclose(s["qbar_psf"], qbar, rtol=1e-5)
    assert np.all(s["p_rads"] == 0) and np.all(s["r_rads"] == 0)
    np.testing.assert_allclose(s["q_rads"], (g - 1) * 32.174049 / (mach * a), rtol=1e-6)
    # The 5 Hz samples bracket the 3 g peak (2.95 g at t = 2.8 s for a 1.5 g/s pull).
    assert 1.9 * 32.174049 / (mach * a) < s["q_rads"].max() <= 2 * 32.174049 / (mach * a)
    # alpha reproduces the force-balance lift coefficient through the fitted lift model.
    np.testing.assert_allclose(
        models.lift.cl(s["alpha_rad"], mach), g * weight / (qbar * 300.0), rtol=1e-5
    )
    np.testing.assert_allclose(s["de_rad"], -0.02 - 10.0 / qbar, rtol=1e-5)
    assert c.duration_s == pytest.approx(t[-1], abs=0.2)
    flow = np.exp(0.2 + 1.0 * mach - 0.1 * 1.5)
    assert c.fuel_flow_pps == pytest.approx(flow)
    assert c.base_fuel_lb == pytest.approx(flow * c.duration_s)


def test_default_weight_is_zero_fuel_plus_initial_fuel(settings, models) -> None:
    m = settings.baseline[0]
    w = settings.aircraft.zero_fuel_weight_lb + settings.flight.initial_fuel_lb
    np.testing.assert_array_equal(
        synthesize(m, models, settings).states, synthesize(m, models, settings, w).states
    )
    heavier = synthesize(m, models, settings, w + 2000.0).states
    assert heavier[:, 6].max() > synthesize(m, models, settings).states[:, 6].max()


def test_transition_fuel_uses_k_per_knot_and_target_mach_flow(settings, models) -> None:
    _, a = _isa(15000.0)
    kt = 0.3 * a * 3600.0 / 6076.115485564304  # 0.3 Mach in knots at 15,000 ft
    flow_09 = float(models.fuel.flow_pps(0.9, 15000.0))
    flow_06 = float(models.fuel.flow_pps(0.6, 15000.0))
    assert transition_fuel_lb(0.6, 0.9, models, settings) == pytest.approx(kt * 0.66 * flow_09)
    assert transition_fuel_lb(0.9, 0.6, models, settings) == pytest.approx(kt * 0.49 * flow_06)
    assert transition_fuel_lb(0.7, 0.7, models, settings) == 0.0
