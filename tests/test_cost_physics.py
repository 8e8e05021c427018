"""Cost models built on flight mechanics (issue 22, item 5): the drag fuel-flow form's load term
from the drag polar, and the transition model's transonic and altitude-excursion terms. Oracles
are hand computations of the physics, independent of the code's feature builders."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from ftplan.aero import AeroFitError, AeroModels, FlightFeatures, FuelModel, LiftModel, TrimModel
from ftplan.aero.transition import AircraftState, TransitionFuelModel, features
from ftplan.core.atmosphere import G0_FPS2, dynamic_pressure_psf, speed_of_sound_fps
from ftplan.core.errors import ConfigError, FtplanError
from ftplan.settings import CostModelSettings, load_settings

K = 0.133  # 1 / (pi e AR) with AR 3.0, e 0.8
S = 300.0  # ft^2
W = 22000.0  # lb


def test_drag_form_load_term_is_the_induced_drag_per_weight() -> None:
    """ln mdot rises by b4 * D_i / W between two load factors, D_i = q S K C_L^2 (drag polar)."""
    fuel = FuelModel(beta=(-3.0, 3.0, 0.0, 6.0), induced_k=K)
    assert fuel.drag and fuel.power
    qbar = float(dynamic_pressure_psf(0.7, 15000.0))
    for n in (2.0, 3.0, 4.0):
        cl = n * W / (qbar * S)  # lift = n W
        di_over_w = qbar * S * K * cl * cl / W  # induced drag per weight, by hand
        n_cl = n * n * W / (qbar * S)
        lift_1g = float(fuel.flow_pps(0.7, 15000.0, 0.0, W / (qbar * S)))
        at_n = float(fuel.flow_pps(0.7, 15000.0, 0.0, n_cl))
        di_1g = qbar * S * K * (W / (qbar * S)) ** 2 / W
        assert np.log(at_n / lift_1g) == pytest.approx(6.0 * (di_over_w - di_1g), rel=1e-12)
    # the g dependence is quadratic in n: the 4 g increment over 1 g is 5x the 2 g one
    q2, q4 = (float(fuel.flow_pps(0.7, 15000.0, 0.0, n * n * W / (qbar * S))) for n in (2, 4))
    q1 = float(fuel.flow_pps(0.7, 15000.0, 0.0, W / (qbar * S)))
    assert np.log(q4 / q1) / np.log(q2 / q1) == pytest.approx((16 - 1) / (4 - 1), rel=1e-12)


def test_drag_form_fit_recovers_the_engine_coefficient_from_2g_data() -> None:
    """Fitted on 2 g-only flights, the one load coefficient is recovered, so a 4 g card is
    predicted by the drag polar, not by an extrapolated free n C_L slope."""
    rng = np.random.default_rng(11)
    beta = (-2.6, 2.2, 0.0, 5.5)
    flights = []
    for mach in (0.5, 0.7, 0.9):
        t = np.arange(120) * 0.2
        qbar = float(dynamic_pressure_psf(mach, 15000.0))
        n = 1.0 + 1.0 * np.sin(t / 4) ** 2  # 1 to 2 g
        ps = 0.15 * np.sin(t / 3) + rng.normal(0, 0.01, t.size)
        ncl = n * n * W / (qbar * S)
        flow = np.exp(beta[0] + beta[1] * mach + beta[3] * (ps + K * ncl))
        flights.append(FlightFeatures(t, np.full(t.size, mach), np.full(t.size, 15000.0),
                                      ps, ncl, flow))  # fmt: skip
    fuel = FuelModel(induced_k=K).fit_power(flights)
    np.testing.assert_allclose(fuel.beta, beta, atol=1e-8)
    qbar = float(dynamic_pressure_psf(0.7, 15000.0))
    ncl4 = 16 * W / (qbar * S)
    expect = np.exp(beta[0] + beta[1] * 0.7 + beta[3] * K * ncl4)
    assert float(fuel.flow_pps(0.7, 15000.0, 0.0, ncl4)) == pytest.approx(expect, rel=1e-8)


def test_transonic_term_is_the_kinetic_energy_gained_above_m_dd() -> None:
    a = float(speed_of_sound_fps(15000.0))
    start = AircraftState.level(0.7, 15000.0, W)
    x = features(start, np.array([1.0, 0.9, 0.5]), 15000.0, np.full(3, 1.0), True, True, 0.9)
    assert x.shape == (3, 8)
    ke = lambda m: (m * a) ** 2 / (2 * G0_FPS2)  # noqa: E731 - energy height of speed, ft
    # 0.7 -> 1.0: 0.9 -> 1.0 is transonic, 0.7 -> 0.9 subsonic; the sum is the whole gain
    np.testing.assert_allclose(x[0, 6], W * (ke(1.0) - ke(0.9)) / 1e6, rtol=1e-12)
    np.testing.assert_allclose(x[0, 0], W * (ke(0.9) - ke(0.7)) / 1e6, rtol=1e-12)
    assert x[1, 6] == 0.0 and x[2, 6] == 0.0  # to M_dd, or slowing: nothing transonic
    # from above M_dd the whole kinetic gain counts; altitude to regain stays subsonic-priced
    low = AircraftState(mach=0.95, alt_ft=14500.0, vtrue_fps=0.95 * a, hdot_fps=0.0, weight_lb=W)
    y = features(low, 1.0, 15000.0, np.array([1.0]), True, True, 0.9)[0]
    np.testing.assert_allclose(y[6], W * (ke(1.0) - ke(0.95)) / 1e6, rtol=1e-12)
    np.testing.assert_allclose(y[0], W * (500.0 + ke(0.95) - 0.95**2 * a * a / 64.348) / 1e6,
                               rtol=1e-3)  # fmt: skip
    # without M_dd the columns are those of the model as it was
    np.testing.assert_allclose(
        features(start, np.array([1.0]), 15000.0, np.array([1.0]), True, True)[0],
        x[0, :6] + [x[0, 6], 0, 0, 0, 0, 0],
        rtol=1e-12,
    )


def test_excursion_term_counts_altitude_off_reference_at_the_same_mach() -> None:
    a = float(speed_of_sound_fps(15000.0))
    # 300 ft high: 3 x 100 ft to fly back; 120 ft low: 1.2 (its 60 ft/s sink is the sink term's)
    high = AircraftState(mach=0.6, alt_ft=15300.0, vtrue_fps=0.6 * a, hdot_fps=0.0, weight_lb=W)
    low = AircraftState(mach=0.6, alt_ft=14880.0, vtrue_fps=0.6 * a, hdot_fps=-60.0, weight_lb=W)
    flow = np.array([0.9, 0.9])
    xh = features(high, np.array([0.6, 0.8]), 15000.0, flow, True, True, 0.9)
    xl = features(low, np.array([0.6, 0.8]), 15000.0, flow, True, True, 0.9)
    np.testing.assert_allclose(xh[:, 7], [0.9 * 3.0, 0.0])
    np.testing.assert_allclose(xl[:, 7], [0.9 * 1.2, 0.0])
    np.testing.assert_allclose(xl[:, 4], [W * 60.0 / 1e6, 0.0])


def test_transonic_excursion_counts_altitude_off_before_a_leg_from_m_dd() -> None:
    """excursion: transonic also prices |dh0| before an acceleration that starts at or above
    M_dd (the pilot captures the altitude in afterburner), not one from below it, nor a
    deceleration; same_mach (the default) prices none of them."""
    a = float(speed_of_sound_fps(15000.0))
    high = AircraftState(mach=0.9, alt_ft=15350.0, vtrue_fps=0.9 * a, hdot_fps=40.0, weight_lb=W)
    low = AircraftState(mach=0.6, alt_ft=14500.0, vtrue_fps=0.6 * a, hdot_fps=0.0, weight_lb=W)
    to, flow = np.array([1.0, 0.9, 0.7]), np.array([2.1, 1.2, 0.9])
    xh = features(high, to, 15000.0, flow, True, True, 0.9, "transonic")
    np.testing.assert_allclose(xh[:, 7], [2.1 * 3.5, 1.2 * 3.5, 0.0])  # to M1.0, same Mach, slower
    np.testing.assert_allclose(
        features(high, to, 15000.0, flow, True, True, 0.9)[:, 7], [0.0, 1.2 * 3.5, 0.0]
    )
    xl = features(low, to, 15000.0, flow, True, True, 0.9, "transonic")
    np.testing.assert_allclose(xl[:, 7], 0.0)  # an acceleration from M0.6: long enough
    np.testing.assert_array_equal(
        xh[:, :7], features(high, to, 15000.0, flow, True, True, 0.9)[:, :7]
    )


def test_separate_transonic_excursion_is_its_own_column() -> None:
    """excursion: separate keeps the same-Mach column as same_mach has it and prices the
    transonic legs' |dh0| in a ninth column; its model fits, files and prices with nine k."""
    a = float(speed_of_sound_fps(15000.0))
    high = AircraftState(mach=0.9, alt_ft=15350.0, vtrue_fps=0.9 * a, hdot_fps=40.0, weight_lb=W)
    to, flow = np.array([1.0, 0.9, 0.7]), np.array([2.1, 1.2, 0.9])
    x = features(high, to, 15000.0, flow, True, True, 0.9, "separate")
    assert x.shape == (3, 9)
    np.testing.assert_array_equal(x[:, :8], features(high, to, 15000.0, flow, True, True, 0.9))
    np.testing.assert_allclose(x[:, 8], [2.1 * 3.5, 0.0, 0.0])
    rng = np.random.default_rng(3)
    truth = np.array([0.7, 4.5, 0.8, 0.02, 5.0, 3.0, 0.7, 3.0, 2.0])
    xs = np.abs(rng.normal(0, 1, (90, 9))) * [90, 20, 0.8, 200, 2.5, 1.0, 75, 2.0, 2.0]
    model = TransitionFuelModel(transonic_mach=0.9, excursion="separate")
    model.fit(xs, xs @ truth, (0.7, 4.5, 1.5, 0.02, 5.0, 3.9, 1.0, 3.0, 2.0), prior_weight=1e-9)
    np.testing.assert_allclose(model.k, truth, rtol=1e-5)
    assert model.sink and model.slow
    np.testing.assert_allclose(model.fuel_lb(high, to, 15000.0, flow), x @ model.k)
    d = AeroModels(
        lift=LiftModel(cl0=0.05, a0=3.6, c1=0.05, a1=0.4, form="mach_linear"),
        fuel=FuelModel(beta=(-3.0, 3.0, 0.0, 6.0), lag_s=2.0, max_flow_pps=11.0, induced_k=K),
        trim=TrimModel(c0=-0.02, c1=0.7),
        transition=model,
    ).to_dict()
    assert AeroModels.from_dict(d).transition.k == model.k
    d["transition"]["k"] = d["transition"]["k"][:6]
    with pytest.raises(FtplanError, match="three with excursion separate"):
        AeroModels.from_dict(d)


def test_transition_fit_recovers_a_synthetic_transonic_coefficient() -> None:
    rng = np.random.default_rng(12)
    truth = np.array([0.7, 4.5, 0.8, 0.02, 5.0, 3.0, 1.3, 2.5])
    x = np.abs(rng.normal(0, 1, (80, 8))) * [90, 20, 0.8, 200, 2.5, 1.0, 75, 2.0]
    x[:, 5] = rng.integers(0, 2, 80)
    model = TransitionFuelModel(transonic_mach=0.9)
    model.fit(x, x @ truth, (0.7, 4.5, 1.5, 0.02, 5.0, 3.9, 1.0, 3.0), prior_weight=1e-9)
    np.testing.assert_allclose(model.k, truth, rtol=1e-5)
    assert model.sink and model.slow
    # with nothing flown the prior is the model
    prior = (0.7, 4.5, 1.5, 0.02, 5.0, 3.9, 1.0, 3.0)
    empty = TransitionFuelModel(transonic_mach=0.9).fit(np.empty((0, 8)), np.empty(0), prior, 3)
    np.testing.assert_allclose(empty.k, prior, atol=1e-12)


def test_physics_models_round_trip_and_paper_keeps_its_cost_model() -> None:
    m = AeroModels(
        lift=LiftModel(cl0=0.05, a0=3.6, c1=0.05, a1=0.4, form="mach_linear"),
        fuel=FuelModel(beta=(-3.0, 3.0, 0.0, 6.0), lag_s=2.0, max_flow_pps=11.0, induced_k=K),
        trim=TrimModel(c0=-0.02, c1=0.7),
        transition=TransitionFuelModel(
            k=(0.7, 4.5, 1.5, 0.02, 5.0, 3.9, 1.0, 3.0),
            n_fitted=3,
            transonic_mach=0.9,
            excursion="transonic",
        ),  # fmt: skip
    )
    back = AeroModels.from_dict(m.to_dict())
    assert back.to_dict() == m.to_dict()
    assert back.fuel.drag and back.transition.slow and back.transition.transonic_mach == 0.9
    assert back.transition.excursion == "transonic"
    older = m.to_dict()  # an aero.yaml from before the key: the same-Mach excursion
    del older["transition"]["excursion"]
    assert AeroModels.from_dict(older).transition.excursion == "same_mach"
    paper = load_settings(profile="paper").cost_model
    assert paper == CostModelSettings()  # the paper's models, none of the physics terms
    assert paper.fuel_flow == "paper" and paper.transition_physics_prior is None
    ftplan = load_settings().cost_model
    assert ftplan.fuel_flow == "drag" and ftplan.transition_physics_prior == (0.7, 3.0, 2.0)
    assert (ftplan.transition_excursion, paper.transition_excursion) == ("separate", "same_mach")


def test_physics_prior_needs_its_non_negative_numbers() -> None:
    for bad in ([1.0], [1.0, -2.0, 1.0]):  # the profile's excursion is separate: three
        with pytest.raises(ConfigError, match="need null or 3 numbers"):
            load_settings(overrides={"cost_model": {"transition_physics_prior": bad}})
    with pytest.raises(ConfigError, match="transition_excursion: must be one of"):
        load_settings(overrides={"cost_model": {"transition_excursion": "always"}})
    with pytest.raises(ConfigError, match="need null or 2 numbers"):
        load_settings(overrides={"cost_model": {"transition_excursion": "same_mach"}})


def test_drag_form_takes_k_from_the_aircraft_and_refuses_without_it() -> None:
    s = load_settings()
    assert s.aircraft.induced_drag_k == pytest.approx(1 / (np.pi * 0.8 * 30.0**2 / 300.0), abs=1e-3)
    t38 = yaml.safe_load((Path(__file__).parents[1] / "configs/aircraft/t38.yaml").read_text())
    assert t38["induced_drag_k"] == pytest.approx(1 / (np.pi * 0.8 * 25.25**2 / 170.0), abs=1e-3)
    bare = dataclasses.replace(s, aircraft=dataclasses.replace(s.aircraft, induced_drag_k=None))
    t = np.arange(40) * 0.2
    frame = {k: np.full(t.size, v) for k, v in {
        "mach": 0.7, "qbar_psf": 400.0, "alpha_rad": 0.05, "de_rad": -0.02, "nz_g": 1.0,
        "alt_ft": 15000.0, "fuel_flow_pps": 1.0, "fuel_lb": 4000.0, "vtrue_fps": 730.0,
        "q_rads": 0.0, "p_rads": 0.0, "r_rads": 0.0}.items()}  # fmt: skip
    frame["time_s"] = t
    frame["nz_g"] = 1.0 + np.sin(t / 3) ** 2  # a pull to 2 g: the lift fit needs alpha to vary
    frame["alpha_rad"] = 0.02 + 0.04 * frame["nz_g"]
    with pytest.raises(AeroFitError, match="induced_drag_k"):
        AeroModels.fit_from_baseline([frame], bare)
