"""Aero models: lift fit and its inverse, fuel-flow fit (incl. rank deficiency), trim, bundle."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from ftplan.aero import AeroModels, FuelModel, LiftModel, TrimModel, cl_from_load_factor
from ftplan.core.errors import FtplanError
from ftplan.maneuvers.synthesis import synthesize

TRUE_LIFT = {"cl0": 0.04, "a0": 3.2, "b0": 2.1}


def _blend(m: np.ndarray) -> np.ndarray:
    return 0.5 * (1 + np.tanh((m - 1.0) / 0.08))


def test_cl_from_load_factor_is_the_force_balance() -> None:
    # 2 g at 20,000 lb, qbar 400 psf, S 300 ft^2 -> 40,000 / 120,000
    assert cl_from_load_factor(2.0, 20000.0, 400.0, 300.0) == pytest.approx(1.0 / 3.0)


def test_lift_fit_recovers_known_coefficients_and_inverse_recovers_alpha() -> None:
    rng = np.random.default_rng(1)
    # Mach away from the floored band |M - 1| < 0.08 so the oracle below is the plain formula.
    mach = np.concatenate([rng.uniform(0.4, 0.9, 300), rng.uniform(1.1, 1.6, 300)])
    alpha = rng.uniform(-0.1, 0.25, mach.size)
    w = _blend(mach)
    # Independent oracle: the paper's blended model written out directly (App. A-1).
    cl = (
        TRUE_LIFT["cl0"]
        + (1 - w) * TRUE_LIFT["a0"] * alpha / np.sqrt(np.abs(1 - mach**2))
        + w * TRUE_LIFT["b0"] * alpha / np.sqrt(np.abs(mach**2 - 1))
    )
    lift = LiftModel().fit(cl, alpha, mach)
    assert lift.cl0 == pytest.approx(TRUE_LIFT["cl0"], abs=1e-10)
    assert lift.a0 == pytest.approx(TRUE_LIFT["a0"], rel=1e-10)
    assert lift.b0 == pytest.approx(TRUE_LIFT["b0"], rel=1e-10)
    np.testing.assert_allclose(lift.alpha(cl, mach), alpha, atol=1e-12)


def test_subsonic_inverse_multiplies_by_sqrt_not_divides() -> None:
    # facts.md section 1: alpha = (C_L - C_L0) sqrt(1 - M^2) / a0, not / (a0 sqrt(1 - M^2)).
    lift = LiftModel(cl0=0.05, a0=4.0, b0=4.0)
    mach, alpha = 0.6, 0.1
    cl = float(lift.cl(alpha, mach))
    correct = (cl - 0.05) * np.sqrt(1 - mach**2) / 4.0
    printed = (cl - 0.05) / (4.0 * np.sqrt(1 - mach**2))
    assert float(lift.alpha(cl, mach)) == pytest.approx(correct, rel=1e-4)  # w(0.6) ~ 7e-5
    assert abs(float(lift.alpha(cl, mach)) - printed) > 0.05


def test_lift_inverse_is_finite_through_mach_one() -> None:
    lift = LiftModel(cl0=0.0, a0=3.0, b0=3.0)
    mach = np.linspace(0.85, 1.15, 31)
    assert np.all(np.isfinite(lift.slope(mach))) and np.all(lift.slope(mach) > 0)
    np.testing.assert_allclose(lift.alpha(lift.cl(0.07, mach), mach), 0.07, rtol=1e-12)


def test_lift_subsonic_only_data_sets_b0_to_a0() -> None:
    rng = np.random.default_rng(2)
    mach = rng.choice([0.5, 0.7, 0.9], 200)
    alpha = rng.uniform(-0.05, 0.2, 200)
    truth = LiftModel(cl0=0.03, a0=3.5, b0=3.5)
    lift = LiftModel().fit(truth.cl(alpha, mach) + rng.normal(0, 1e-4, 200), alpha, mach)
    assert lift.a0 == pytest.approx(3.5, rel=1e-3)
    assert lift.b0 == lift.a0


def test_lift_inverse_refuses_non_positive_slope() -> None:
    with pytest.raises(FtplanError, match="lift slope"):
        LiftModel(cl0=0.0, a0=-1.0, b0=-1.0).alpha(0.5, 0.7)


def test_fuel_fit_recovers_beta_with_varying_altitude() -> None:
    rng = np.random.default_rng(3)
    beta = (0.3, 1.2, -0.15)
    mach = rng.uniform(0.5, 1.0, 200)
    alt = rng.uniform(10000, 20000, 200)
    flow = np.exp(beta[0] + beta[1] * mach + beta[2] * alt / 1e4)
    fit = FuelModel().fit(flow, mach, alt)
    np.testing.assert_allclose(fit.beta, beta, rtol=1e-9, atol=1e-12)


def test_fuel_fit_with_constant_altitude_is_rank_safe() -> None:
    rng = np.random.default_rng(4)
    beta = (0.3, 1.2, -0.15)
    mach = rng.uniform(0.5, 1.0, 200)
    alt = np.full(200, 15000.0)
    flow = np.exp(beta[0] + beta[1] * mach + beta[2] * 1.5)
    flow[:5] = 0.0  # stale readings are dropped, not logged to -inf
    fit = FuelModel().fit(flow, mach, alt)
    assert fit.beta[1] == pytest.approx(beta[1], rel=1e-9)
    assert fit.beta[2] == 0.0  # the unidentifiable direction is not invented
    m = np.array([0.5, 0.75, 1.0])
    np.testing.assert_allclose(
        fit.flow_pps(m, 15000.0), np.exp(beta[0] + beta[1] * m + beta[2] * 1.5), rtol=1e-12
    )


def test_fuel_fit_ignores_altitude_wiggle_of_porpoises() -> None:
    # +-500 ft of climb and sink is not an altitude sweep: no altitude slope is invented.
    rng = np.random.default_rng(5)
    mach = rng.choice([0.5, 0.7, 0.9], 300)
    alt = 15000.0 + rng.uniform(-500, 500, 300)
    flow = np.exp(0.1 + 1.2 * mach + rng.normal(0, 0.1, 300) + 3.0 * (alt - 15000) / 1e4)
    fit = FuelModel().fit(flow, mach, alt)
    assert fit.beta[2] == 0.0
    # ... and b1, b2 are then ordinary least squares on [1, M] alone.
    ols, *_ = np.linalg.lstsq(np.column_stack([np.ones(300), mach]), np.log(flow), rcond=None)
    np.testing.assert_allclose(fit.beta[:2], ols, rtol=1e-10)
    assert fit.beta[1] == pytest.approx(1.2, abs=0.15)


def test_trim_fit_recovers_inverse_qbar_law() -> None:
    qbar = np.array([200.0, 300.0, 450.0, 600.0])
    trim = TrimModel().fit(-0.01 - 8.0 / qbar, qbar)
    assert (trim.c0, trim.c1) == pytest.approx((-0.01, -8.0))


def _baseline_frames(settings, models: AeroModels) -> list[dict[str, np.ndarray]]:
    fuel = settings.flight.initial_fuel_lb
    weight = settings.aircraft.zero_fuel_weight_lb + fuel
    frames = []
    for m in settings.baseline:
        c = synthesize(m, models, settings, weight_lb=weight)
        s = c.states
        n = s.shape[0]
        # Load factor back from Q = (G - 1) g / (M a) with an independent speed of sound.
        nz = s[:, 4] * m.mach * _a_fps(settings.flight.reference_altitude_ft) / 32.174049 + 1.0
        frames.append(
            {
                "time_s": 100.0 + c.time_s,  # records need not start at 0
                "mach": s[:, 0],
                "rho_slugft3": s[:, 1],
                "qbar_psf": s[:, 2],
                "p_rads": s[:, 3],
                "q_rads": s[:, 4],
                "r_rads": s[:, 5],
                "alpha_rad": s[:, 6],
                "de_rad": s[:, 7],
                "nz_g": nz,
                "vtrue_fps": np.full(n, m.mach * _a_fps(15000.0)),
                "alt_ft": np.full(n, 15000.0),
                "fuel_flow_pps": np.full(n, c.fuel_flow_pps),
                "fuel_lb": np.full(n, fuel),
            }
        )
    return frames


def _a_fps(h_ft: float) -> float:
    # Independent ISA troposphere speed of sound.
    t = 288.15 - 0.0065 * h_ft * 0.3048
    return float(np.sqrt(1.4 * 287.05287 * t) / 0.3048)


def test_fit_from_baseline_round_trips_the_generating_models(settings) -> None:
    truth = AeroModels(
        LiftModel(cl0=0.06, a0=3.4, b0=3.4), FuelModel((0.1, 1.1, 0.0)), TrimModel(-0.02, -9.0)
    )
    fitted = AeroModels.fit_from_baseline(_baseline_frames(settings, truth), settings)
    assert fitted.lift.cl0 == pytest.approx(0.06, abs=1e-9)
    assert fitted.lift.a0 == pytest.approx(3.4, rel=1e-9)
    assert (fitted.trim.c0, fitted.trim.c1) == pytest.approx((-0.02, -9.0), rel=1e-9)
    m = np.array([0.5, 0.7, 0.9])
    np.testing.assert_allclose(fitted.fuel.flow_pps(m, 15000), truth.fuel.flow_pps(m, 15000))


def test_fit_from_baseline_names_a_missing_channel(settings) -> None:
    truth = AeroModels(LiftModel(0.0, 3.0, 3.0), FuelModel((0.0, 1.0, 0.0)), TrimModel(0.0, -5.0))
    frames = _baseline_frames(settings, truth)
    del frames[1]["fuel_lb"]
    with pytest.raises(FtplanError, match="maneuver 1: missing channel.*fuel_lb"):
        AeroModels.fit_from_baseline(frames, settings)


def test_aero_models_dict_round_trip_is_plain_yaml() -> None:
    models = AeroModels(
        LiftModel(0.05, 3.1, 2.2), FuelModel((0.2, 1.0, -0.1)), TrimModel(-0.02, -10.0)
    )
    text = yaml.safe_dump(models.to_dict())
    back = AeroModels.from_dict(yaml.safe_load(text))
    assert back == models
    with pytest.raises(FtplanError, match="aero models"):
        AeroModels.from_dict({"lift": {}, "fuel": {"beta": [1, 2]}, "trim": {}})
