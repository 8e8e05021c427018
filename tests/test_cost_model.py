"""The ftplan cost model (issue 8): power-form fuel flow, energy transition model, Mach-linear
lift, elevator schedule, climb-following synthesis. Oracles are independent computations."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftplan.aero import (
    AeroModels,
    ElevatorSchedule,
    FlightFeatures,
    FuelModel,
    LiftModel,
    TrimModel,
    engine_lag,
)
from ftplan.aero.transition import AircraftState, TransitionFuelModel, features
from ftplan.core.atmosphere import G0_FPS2, speed_of_sound_fps
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g
from ftplan.maneuvers.synthesis import climb_path, synthesize
from ftplan.settings import CostModelSettings, load_settings

FTPLAN = CostModelSettings(
    fuel_flow="power",
    engine_lag_s=2.0,
    max_fuel_flow_pps=11.0,
    transition="energy",
    lift="mach_linear",
    synthesis="climb",
    refit=True,
)


@pytest.fixture(scope="module")
def ftplan_settings():
    return dataclasses.replace(load_settings(), cost_model=FTPLAN)


def _models() -> AeroModels:
    return AeroModels(
        lift=LiftModel(cl0=0.05, a0=3.6, c1=0.05, a1=0.4, form="mach_linear"),
        fuel=FuelModel(beta=(-3.0, 3.0, 0.0, 6.0, 1.5), lag_s=2.0, max_flow_pps=11.0),
        trim=TrimModel(c0=-0.02, c1=0.7),
        elevator=ElevatorSchedule(coef=(-0.02, -0.5, 0, 0, 0, -5.0, -20.0, 0, 0, 0)),
        transition=TransitionFuelModel(),
    )


def test_mach_linear_lift_recovers_coefficients_and_inverts() -> None:
    rng = np.random.default_rng(4)
    mach = rng.choice([0.5, 0.7, 0.9], 300)
    alpha = rng.uniform(-0.05, 0.25, 300)
    cl = 0.06 + 0.04 * mach + (3.7 + 0.5 * mach) * alpha  # the form written out
    lift = LiftModel(form="mach_linear").fit(cl, alpha, mach)
    assert (lift.cl0, lift.c1, lift.a0, lift.a1) == pytest.approx((0.06, 0.04, 3.7, 0.5))
    assert float(lift.slope(1.0)) == pytest.approx(4.2)  # no Prandtl-Glauert blow-up at M1
    np.testing.assert_allclose(lift.alpha(lift.cl(0.1, mach), mach), 0.1, atol=1e-12)


def test_mach_linear_lift_at_one_mach_holds_mach_terms_at_zero() -> None:
    alpha = np.linspace(-0.05, 0.2, 50)
    lift = LiftModel(form="mach_linear").fit(0.1 + 4.0 * alpha, alpha, np.full(50, 0.7))
    assert lift.c1 == pytest.approx(0.0, abs=1e-9) and lift.a1 == pytest.approx(0.0, abs=1e-9)
    assert float(lift.slope(0.7)) == pytest.approx(4.0)


def test_power_fuel_fit_recovers_generating_coefficients() -> None:
    rng = np.random.default_rng(5)
    beta = (-2.5, 2.0, 0.0, 5.0, 1.2)
    flights = []
    for mach in (0.5, 0.7, 0.9):
        t = np.arange(100) * 0.2
        ps = 0.2 * np.sin(t / 3) + rng.normal(0, 0.01, t.size)
        ncl = 0.3 + 0.5 * np.sin(t / 2) ** 2
        h = np.full(t.size, 15000.0)
        flow = np.exp(beta[0] + beta[1] * mach + beta[3] * ps + beta[4] * ncl)
        flights.append(FlightFeatures(t, np.full(t.size, mach), h, ps, ncl, flow))
    fuel = FuelModel().fit_power(flights)
    np.testing.assert_allclose(fuel.beta, beta, atol=1e-8)
    assert fuel.power


def test_engine_lag_is_a_first_order_lag() -> None:
    t = np.arange(0, 20, 0.2)
    step = np.where(t > 0, 1.0, 0.0)[:, None]
    step[0] = 0.0
    lagged = engine_lag(step, t, 2.0)[:, 0]
    # oracle: the exact step response of dy/dt = (u - y) / tau sampled after the step at t=0.2
    np.testing.assert_allclose(lagged[1:], 1 - np.exp(-t[1:] / 2.0), rtol=1e-12)


def test_power_fuel_flow_is_capped_at_full_afterburner() -> None:
    fuel = FuelModel(beta=(-3.0, 3.0, 0.0, 6.0, 1.5), max_flow_pps=11.0)
    assert float(fuel.flow_pps(0.5, 15000.0, 2.0, 3.0)) == 11.0
    assert float(fuel.flow_pps(0.5, 15000.0, 0.0, 0.3)) == pytest.approx(np.exp(-1.5 + 0.45))


def test_transition_features_price_energy_coast_and_shedding() -> None:
    w = 22000.0
    a = float(speed_of_sound_fps(15000.0))
    start = AircraftState(mach=0.5, alt_ft=15000.0, vtrue_fps=0.5 * a, hdot_fps=100.0, weight_lb=w)
    x = features(start, np.array([0.7, 0.3]), 15000.0, np.array([0.6, 0.4]))
    gain = ((0.7 * a) ** 2 - (0.5 * a) ** 2) / (2 * G0_FPS2)
    shed = ((0.5 * a) ** 2 - (0.3 * a) ** 2) / (2 * G0_FPS2)
    coast = 100.0**2 / (2 * G0_FPS2)
    np.testing.assert_allclose(x[0], [w * gain / 1e6, w * coast / 1e6, 0.6, 0.0])
    # slowing down: the coasting climb trades speed for height, no Mach to hold
    np.testing.assert_allclose(x[1], [0.0, 0.0, 0.4, w * shed / 1e6])


def test_transition_sink_term_counts_only_before_a_same_mach_card() -> None:
    w = 21500.0
    a = float(speed_of_sound_fps(15000.0))
    start = AircraftState(
        mach=0.505, alt_ft=14870.0, vtrue_fps=0.505 * a, hdot_fps=-60.0, weight_lb=w
    )
    x = features(start, np.array([0.5, 0.7, 0.3]), 15000.0, np.full(3, 0.45), sink=True)
    assert x.shape == (3, 5)
    # same Mach: 60 ft/s of sink to arrest; faster or slower: the energy exchange absorbs it
    np.testing.assert_allclose(x[:, 4], [w * 60.0 / 1e6, 0.0, 0.0])
    np.testing.assert_allclose(
        x[:, :4], features(start, np.array([0.5, 0.7, 0.3]), 15000.0, np.full(3, 0.45))
    )
    climbing = AircraftState(
        mach=0.5, alt_ft=15200.0, vtrue_fps=0.5 * a, hdot_fps=40.0, weight_lb=w
    )
    assert features(climbing, 0.5, 15000.0, np.array([0.45]), sink=True)[0, 4] == 0.0


def test_transition_fit_recovers_five_coefficients_with_the_sink() -> None:
    rng = np.random.default_rng(8)
    k = np.array([0.8, 0.5, 12.0, 0.05, 3.0])
    x = np.abs(rng.normal(0, 1, (60, 5))) * [90, 20, 0.8, 200, 2.5]
    model = TransitionFuelModel().fit(x, x @ k, (0.7, 0.7, 10.0, 0.0, 1.0), prior_weight=1e-9)
    np.testing.assert_allclose(model.k, k, rtol=1e-5)
    assert model.sink
    start = AircraftState(mach=0.5, alt_ft=15000.0, vtrue_fps=520.0, hdot_fps=-100.0, weight_lb=2e4)
    # fuel_lb uses the fifth column: 3.0 lb per 1e6 lb ft/s of 2e4 lb sinking at 100 ft/s = 6 lb
    flat = TransitionFuelModel(k=(0.0, 0.0, 0.0, 0.0, 3.0))
    assert float(flat.fuel_lb(start, 0.5, 15000.0, 0.4)[0]) == pytest.approx(6.0)


def test_transition_slow_term_counts_only_before_a_slower_card() -> None:
    w = 21500.0
    a = float(speed_of_sound_fps(15000.0))
    start = AircraftState(mach=0.8, alt_ft=15000.0, vtrue_fps=0.8 * a, hdot_fps=-30.0, weight_lb=w)
    machs = np.array([0.6, 0.79, 0.8, 1.0])
    x = features(start, machs, 15000.0, np.full(4, 0.5), sink=True, slow=True)
    assert x.shape == (4, 6)
    np.testing.assert_array_equal(x[:, 5], [1.0, 0.0, 0.0, 0.0])  # within 0.02 M: same Mach
    np.testing.assert_array_equal(x[:, :5], features(start, machs, 15000.0, np.full(4, 0.5), True))
    k = (0.0, 0.0, 2.0, 0.0, 0.0, 3.9)
    model = TransitionFuelModel(k=k)
    assert model.sink and model.slow
    # 2 s of 0.5 lb/s level flow everywhere, plus 3.9 lb for the deceleration only
    np.testing.assert_allclose(model.fuel_lb(start, machs, 15000.0, 0.5), [4.9, 1.0, 1.0, 1.0])
    rng = np.random.default_rng(9)
    truth = np.array([0.8, 0.5, 12.0, 0.05, 3.0, 4.0])
    xs = np.abs(rng.normal(0, 1, (60, 6))) * [90, 20, 0.8, 200, 2.5, 1.0]
    xs[:, 5] = rng.integers(0, 2, 60)
    fit = TransitionFuelModel().fit(xs, xs @ truth, (0.7, 0.7, 10.0, 0.0, 1.0, 1.0), 1e-9)
    np.testing.assert_allclose(fit.k, truth, rtol=1e-5)


def test_transition_fit_recovers_k_and_falls_back_to_the_prior() -> None:
    rng = np.random.default_rng(6)
    k = np.array([0.8, 0.5, 12.0, 0.05])
    x = np.abs(rng.normal(0, 1, (40, 4))) * [90, 20, 0.8, 200]
    model = TransitionFuelModel().fit(x, x @ k, prior=(0.7, 0.7, 10.0, 0.0), prior_weight=1e-9)
    np.testing.assert_allclose(model.k, k, rtol=1e-5)
    assert model.n_fitted == 40
    prior = TransitionFuelModel().fit(np.empty((0, 4)), np.empty(0), (0.7, 0.7, 10.0, 0.0), 0.3)
    np.testing.assert_allclose(prior.k, (0.7, 0.7, 10.0, 0.0), atol=1e-12)


def test_elevator_schedule_recovers_coefficients() -> None:
    rng = np.random.default_rng(7)
    n = 400
    alpha, mach = rng.uniform(-0.05, 0.2, n), rng.choice([0.5, 0.7, 0.9, 1.0], n)
    qhat, qdq = rng.normal(0, 0.005, n), rng.normal(0, 1e-4, n)
    coef = rng.normal(0, 1, 10)
    de = ElevatorSchedule.basis(alpha, mach, qhat, qdq) @ coef
    sched = ElevatorSchedule().fit(de, alpha, mach, qhat, qdq)
    np.testing.assert_allclose(sched.coef, coef, rtol=1e-6, atol=1e-8)


def test_climb_synthesis_follows_an_independent_flight_path_integration(ftplan_settings) -> None:
    m = Maneuver(mach=0.7, gdot_up=0.5, gdot_down=-0.5, g_peak=3.0, g_min=-0.5)
    c = synthesize(m, _models(), ftplan_settings, weight_lb=22000.0)
    flight = ftplan_settings.flight

    def rhs(t: float, y: np.ndarray) -> list[float]:
        gam, h = y
        v = 0.7 * float(speed_of_sound_fps(h))
        return [G0_FPS2 * (float(commanded_g(m, flight, t)) - np.cos(gam)) / v, v * np.sin(gam)]

    sol = solve_ivp(
        rhs, (0, c.time_s[-1]), [0.0, 15000.0], t_eval=c.time_s, rtol=1e-9, max_step=0.05
    )
    np.testing.assert_allclose(c.alt_ft, sol.y[1], atol=15.0)  # ft over a ~2,000 ft climb
    assert c.alt_ft.max() - 15000.0 > 1000.0
    # rho and qbar follow the climb; Mach held
    assert c.states[-1, 1] < c.states[0, 1] and c.states[-1, 2] < c.states[0, 2]
    np.testing.assert_allclose(c.states[:, 0], 0.7)
    # the pull costs fuel: more than level flight for the same time
    assert c.base_fuel_lb > 1.5 * c.fuel_flow_pps * c.duration_s


def test_causal_alpha_rate_starts_the_pull_when_the_card_does(ftplan_settings) -> None:
    m = Maneuver(mach=0.5, gdot_up=1.5, gdot_down=-1.5, g_peak=2.0, g_min=-1.0)
    cm = dataclasses.replace(ftplan_settings.cost_model, alpha_rate="backward")
    causal = synthesize(m, _models(), dataclasses.replace(ftplan_settings, cost_model=cm), 22000.0)
    central = synthesize(m, _models(), ftplan_settings, weight_lb=22000.0)
    t, a, q = causal.time_s, causal.states[:, 6], causal.states[:, 4]
    v = 0.5 * speed_of_sound_fps(causal.alt_ft)
    gamdot = G0_FPS2 * (causal.nz_g - np.cos(np.arcsin(causal.hdot_fps / v))) / v
    # q = gamma' + (alpha_k - alpha_{k-1}) / dt, written out sample by sample
    np.testing.assert_allclose(q[1:], gamdot[1:] + np.diff(a) / np.diff(t), atol=1e-9)
    first = int(np.searchsorted(t, ftplan_settings.flight.steady_segment_s))  # first in the pull
    assert np.all(np.abs(q[:first]) < 1e-6) and q[first] > 0.01  # level until the pull begins
    assert central.states[first - 1, 4] > 0.01  # the central difference leaks it a sample early
    np.testing.assert_allclose(causal.states[:, 6], central.states[:, 6])  # alpha unchanged


def test_paper_profile_synthesis_is_unchanged() -> None:
    s = load_settings(profile="paper")
    assert s.cost_model == CostModelSettings()
    m = Maneuver(mach=0.7, gdot_up=0.5, gdot_down=-0.5, g_peak=3.0, g_min=-0.5)
    c = synthesize(m, _models(), s, weight_lb=22000.0)
    np.testing.assert_allclose(c.states[:, 1], c.states[0, 1])  # constant rho
    np.testing.assert_allclose(c.states[:, 7], c.states[0, 7])  # constant trim de
    assert c.alt_ft is None


def test_ftplan_models_round_trip_through_a_plain_dict() -> None:
    m = _models()
    back = AeroModels.from_dict(m.to_dict())
    assert back.to_dict() == m.to_dict()
    assert back.lift.form == "mach_linear" and back.fuel.max_flow_pps == 11.0
    six = dataclasses.replace(
        m, transition=TransitionFuelModel(k=(0.7, 4.5, 1.5, 0.02, 5.0, 3.9), n_fitted=4)
    )
    back = AeroModels.from_dict(six.to_dict())
    assert back.transition.slow and back.to_dict() == six.to_dict()


@pytest.mark.slow
def test_sortie_with_the_ftplan_cost_model_records_predicted_vs_flown(tmp_path) -> None:
    """A real sortie on the stand-in (fixed card, 2 planned): the debriefs carry the predicted
    fuel for the same span as the flown one, the trajectory RMS and dU predicted; every update
    refits the cost models (aero.yaml changes, transitions counted); the report tabulates it."""
    import yaml

    from ftplan.campaign.run import SortieJob, fly_sortie
    from ftplan.core.fileio import read_mapping
    from ftplan.report import build_report
    from ftplan.sortie.folder import Sortie

    base = yaml.safe_load((Path(__file__).parents[1] / "configs" / "ftplan.yaml").read_text())
    base["cost_model"].update(dataclasses.asdict(FTPLAN))
    for key in ("aircraft", "mean_coefficients"):
        base[key] = str(Path(__file__).parents[1] / "configs" / base[key])
    cfg = tmp_path / "ftplan.yaml"
    cfg.write_text(yaml.safe_dump(base))
    settings = dataclasses.replace(load_settings(cfg), planner_maneuvers=2)
    path = fly_sortie(SortieJob(str(tmp_path / "s"), "fixed", 3, settings))
    sortie = Sortie.load(path)
    aero = read_mapping(sortie.model.dir / "aero.yaml")
    assert aero["lift"]["form"] == "mach_linear" and len(aero["fuel"]["beta"]) == 5
    # refit after the last update: the transitions before cards 2, 3, 4 and 5
    assert aero["transition"]["n_fitted"] == 4
    planned = [s for s in sortie.slots() if s.kind == "planned"]
    for slot in planned:
        d = sortie.read_debrief(slot)
        card = sortie.read_card(slot)
        assert d.fuel_predicted_lb == pytest.approx(card.expected_fuel_lb)
        assert d.fuel_since_previous_lb > 0
        assert 0 <= d.rms_alpha_deg < 3 and 0 <= d.rms_de_deg < 5
        assert 0 <= d.rms_mach < 0.05 and 0 <= d.rms_nz_g < 0.5
        assert d.dU_predicted > 0
    rep = build_report([path])
    assert "predicted vs flown" in rep.text()
    assert rep.summary["prediction"]["fixed"]["fuel_rel_error"]["n"] == 2


def test_trajectory_rms_interpolates_the_prediction_onto_the_flown_samples() -> None:
    from ftplan.sortie.debrief import trajectory_rms

    t_pred = np.arange(0, 10.01, 0.2)
    states = np.zeros((t_pred.size, 8))
    states[:, 0] = 0.7
    states[:, 6] = np.radians(2.0) * t_pred  # alpha ramps 2 deg/s
    t_flown = np.arange(-1.0, 11.0, 0.2) + 0.1  # offset samples, some outside the card
    cols = {
        "alpha_rad": np.radians(2.0) * t_flown + np.radians(0.5),  # 0.5 deg high everywhere
        "de_rad": np.full(t_flown.size, np.radians(-1.0)),
        "mach": np.full(t_flown.size, 0.71),
        "nz_g": np.ones(t_flown.size),
    }
    r = trajectory_rms(t_pred, states, np.ones(t_pred.size), t_flown, cols)
    assert r["rms_alpha_deg"] == pytest.approx(0.5, abs=1e-9)
    assert r["rms_de_deg"] == pytest.approx(1.0, abs=1e-9)
    assert r["rms_mach"] == pytest.approx(0.01, abs=1e-12)
    assert r["rms_nz_g"] == pytest.approx(0.0, abs=1e-12)


def test_climb_path_is_shared_read_only_and_the_models_still_enter(ftplan_settings) -> None:
    m = Maneuver(mach=0.6, gdot_up=1.0, gdot_down=-1.0, g_peak=3.0, g_min=0.0)
    a = synthesize(m, _models(), ftplan_settings, weight_lb=22000.0)
    b = synthesize(m, _models(), ftplan_settings, weight_lb=18000.0)
    # one integration per (card, flight), shared: the path does not depend on weight or models
    assert climb_path(m, ftplan_settings.flight) is climb_path(m, ftplan_settings.flight)
    assert a.alt_ft is b.alt_ft and not a.alt_ft.flags.writeable
    with pytest.raises(ValueError):
        a.alt_ft[0] = 0.0  # a caller cannot corrupt the next plan's path
    # ... but alpha does (lighter: less lift needed, less alpha at every g > 0 sample)
    pull = a.nz_g > 1.5
    assert np.all(b.states[pull, 6] < a.states[pull, 6])
    other = dataclasses.replace(ftplan_settings.flight, steady_segment_s=4.0)
    assert climb_path(m, other).time_s[-1] != a.time_s[-1]  # flight settings are in the key


def test_in_tree_transition_costs_are_one_evaluation_per_mach(monkeypatch) -> None:
    """MCTS asks from_level at every new node: one model evaluation per Mach, the same numbers
    as a fresh one, and read-only (tree nodes stack them into arrays of their own)."""
    from types import SimpleNamespace

    import ftplan.cycle.cost as cost

    s = load_settings()
    model = TransitionFuelModel(k=(0.7, 4.5, 1.5, 0.02, 5.0, 3.9, 0.7, 3.0, 2.0),
                                transonic_mach=0.9, excursion="separate")  # fmt: skip
    calls: list[float] = []
    real = model.fuel_lb

    def counted(start, *args):  # type: ignore[no-untyped-def]
        calls.append(start.mach)
        return real(start, *args)

    monkeypatch.setattr(model, "fuel_lb", counted)
    monkeypatch.setattr(cost, "fuel_and_mach_now", lambda _: (3000.0, 0.7))
    sortie = SimpleNamespace(slots=lambda: [], settings=s)
    cands = [SimpleNamespace(maneuver=SimpleNamespace(mach=m), fuel_flow_pps=1.0 + m)
             for m in (0.5, 0.7, 0.9, 1.0)]  # fmt: skip
    costs = cost.transition_costs(sortie, SimpleNamespace(transition=model), cands, 22000.0)
    first = costs.from_level(0.9)
    for mach in (0.9, 0.5, 0.9, 0.5, 1.0):
        costs.from_level(mach)
    assert calls == [0.7, 0.9, 0.5, 1.0]  # the root, then once per Mach
    h = s.flight.reference_altitude_ft
    fresh = real(AircraftState.level(0.9, h, 22000.0), np.array([0.5, 0.7, 0.9, 1.0]), h,
                 np.array([1.5, 1.7, 1.9, 2.0]))  # fmt: skip
    np.testing.assert_array_equal(first, fresh)
    assert not first.flags.writeable
