"""Trajectory synthesis: a maneuver turned into its predicted 5 Hz states in GP input space and
its base fuel (Sec. III, IV-D); the transition between cards is priced in aero/transition.py.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ftplan.aero import FlightFeatures, elevator_inputs
from ftplan.aero.transition import kt_per_mach, transition_fuel
from ftplan.core.atmosphere import (
    G0_FPS2,
    density_slugft3,
    dynamic_pressure_psf,
    speed_of_sound_fps,
    speed_of_sound_fps_scalar,
)
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g, duration_s, load_factor_profile

if TYPE_CHECKING:
    from ftplan.aero import AeroModels
    from ftplan.settings import Flight, Settings


# --------------------------------------------------------------------------- trajectory synthesis


@dataclass(frozen=True, eq=False)
class Candidate:
    """A maneuver with its predicted trajectory in GP input space (Sec. IV-D).

    states: (n, 8) array in ftplan.belief.STATE_NAMES order, sampled at the flight's sample rate.
    base_fuel_lb: fuel flow integrated over the maneuver. fuel_flow_pps: the fuel-flow model at
    the maneuver's Mach and the reference altitude (used for the transition fuel to this Mach).
    """

    maneuver: Maneuver
    states: np.ndarray
    base_fuel_lb: float
    duration_s: float
    fuel_flow_pps: float
    time_s: np.ndarray | None = None
    # ftplan synthesis ("climb"): the path the states were computed along
    alt_ft: np.ndarray | None = None
    nz_g: np.ndarray | None = None
    hdot_fps: np.ndarray | None = None


def synthesize(
    m: Maneuver, models: AeroModels, settings: Settings, weight_lb: float | None = None
) -> Candidate:
    """Predicted 5 Hz trajectory of porpoise `m` (Sec. IV-D); with cost_model.synthesis "climb"
    ftplan's instead (_synthesize_climb).

    Paper: M constant; rho, qbar from the ISA at the reference altitude; P = R = 0;
    Q(t) = (G(t) - 1) g / (M a_inf) (a_n ~ V Q); alpha(t) from the inverted fitted lift model with
    C_L(G) = G W / (qbar S); de from the trim fit at qbar (constant over the maneuver). W defaults
    to zero-fuel weight + flight.initial_fuel_lb; pass the current weight when known.
    """
    flight, ac = settings.flight, settings.aircraft
    h = flight.reference_altitude_ft
    w = ac.zero_fuel_weight_lb + flight.initial_fuel_lb if weight_lb is None else float(weight_lb)
    if settings.cost_model.synthesis == "climb":
        return _synthesize_climb(m, models, settings, w)
    t, g = load_factor_profile(m, flight)
    rho = float(density_slugft3(h))
    a_inf = float(speed_of_sound_fps(h))
    qbar = float(dynamic_pressure_psf(m.mach, h))
    n = t.size
    states = np.empty((n, 8))
    states[:, 0] = m.mach
    states[:, 1] = rho
    states[:, 2] = qbar
    states[:, 3] = 0.0
    states[:, 4] = (g - 1.0) * G0_FPS2 / (m.mach * a_inf)
    states[:, 5] = 0.0
    states[:, 6] = models.lift.alpha(g * w / (qbar * ac.wing_area_ft2), m.mach)
    states[:, 7] = float(models.trim.de_rad(qbar))
    flow = float(models.fuel.flow_pps(m.mach, h))
    dur = duration_s(m, flight)
    # Constant M and h -> constant fuel flow, so the integral is flow * duration.
    return Candidate(m, states, flow * dur, dur, flow, t)


_SUBSTEPS = 10  # flight-path integration steps per output sample


@dataclass(frozen=True, eq=False)
class ClimbPath:
    """The porpoise's flight path at constant Mach: everything in the climb synthesis that
    depends on the card and the flight settings alone, not on the fitted models (read-only
    arrays, shared by every plan of every sortie in the process through `climb_path`)."""

    time_s: np.ndarray
    nz_g: np.ndarray
    alt_ft: np.ndarray
    gamma_rad: np.ndarray  # flight-path angle
    vtrue_fps: np.ndarray
    rho: np.ndarray
    qbar: np.ndarray
    gamma_rate: np.ndarray  # flight-path angle rate (rad/s)
    hdot_fps: np.ndarray
    ps_over_v: np.ndarray  # specific excess power over V (dimensionless)


@functools.lru_cache(maxsize=1024)
def climb_path(m: Maneuver, flight: Flight) -> ClimbPath:
    """gamma' = g (G - cos gamma) / V, h' = V sin gamma (V = M a(h), the pilot holds Mach),
    Euler-integrated at _SUBSTEPS per sample from level flight at the reference altitude.

    Cached: every plan re-synthesizes all 136 cards after each model refit, but the path only
    depends on (m, flight), both frozen; the Python loop was ~9% of a long sortie's CPU."""
    h0 = flight.reference_altitude_ft
    t, g = load_factor_profile(m, flight)
    dt = 1.0 / flight.sample_rate_hz / _SUBSTEPS
    gam, h = 0.0, h0
    gam_s, h_s = np.empty(t.size), np.empty(t.size)
    gam_s[0], h_s[0] = gam, h
    # G at every substep midpoint, computed at once; V = M a(h) updated once per sample (a
    # changes ~0.1% per 100 ft of climb, less than a sample's worth)
    g_sub = commanded_g(m, flight, t[:-1, None] + (np.arange(_SUBSTEPS) + 0.5) * dt).tolist()
    for i in range(1, t.size):
        v = m.mach * speed_of_sound_fps_scalar(h)
        for gi in g_sub[i - 1]:
            gam += G0_FPS2 * (gi - math.cos(gam)) / v * dt
            h += v * math.sin(gam) * dt
        gam_s[i], h_s[i] = gam, h
    v_s = m.mach * speed_of_sound_fps(h_s)
    rho = density_slugft3(h_s)
    path = ClimbPath(
        time_s=t,
        nz_g=g,
        alt_ft=h_s,
        gamma_rad=gam_s,
        vtrue_fps=v_s,
        rho=rho,
        qbar=0.5 * rho * v_s * v_s,
        gamma_rate=G0_FPS2 * (g - np.cos(gam_s)) / v_s,
        hdot_fps=v_s * np.sin(gam_s),
        ps_over_v=np.sin(gam_s) + np.gradient(v_s, t) / G0_FPS2,
    )
    for a in vars(path).values():
        a.flags.writeable = False
    return path


def _synthesize_climb(m: Maneuver, models: AeroModels, settings: Settings, w: float) -> Candidate:
    """ftplan synthesis: the porpoise flown at constant Mach with its real flight path.

    gamma' = g (G - cos gamma) / V, h' = V sin gamma (V = M a(h), the pilot holds Mach), so
    altitude, rho and qbar follow the pull-up's climb (300-8,000 ft on the stand-in); alpha
    inverts the fitted lift model at the local qbar; Q = gamma' + alpha'; P, R the flown
    wings-level means (AeroModels.lateral_rads); de from the fitted
    elevator schedule (the trim law when there is none); fuel integrates the fuel-flow model
    along the path (power form: climb and g cost fuel, with the engine's lag).
    """

    flight, ac = settings.flight, settings.aircraft
    h0 = flight.reference_altitude_ft
    path = climb_path(m, flight)
    t, g, h_s, v, qbar = path.time_s, path.nz_g, path.alt_ft, path.vtrue_fps, path.qbar
    alpha = models.lift.alpha(g * w / (qbar * ac.wing_area_ft2), m.mach)
    q = path.gamma_rate + _alpha_rate(alpha, t, settings.cost_model.alpha_rate)
    states = np.empty((t.size, 8))
    states[:, 0] = m.mach
    states[:, 1] = path.rho
    states[:, 2] = qbar
    p_rads, r_rads = models.lateral_rads or (0.0, 0.0)
    states[:, 3] = p_rads
    states[:, 4] = q
    states[:, 5] = r_rads
    states[:, 6] = alpha
    cols = {
        "time_s": t, "q_rads": q, "vtrue_fps": v, "alpha_rad": alpha,
        "mach": np.full(t.size, m.mach), "qbar_psf": qbar,
    }  # fmt: skip
    if models.elevator is not None:
        states[:, 7] = models.elevator.de_rad(*elevator_inputs(cols, ac.mean_chord_ft))
    else:
        states[:, 7] = models.trim.de_rad(qbar)
    feats = FlightFeatures(
        time_s=t,
        mach=cols["mach"],
        alt_ft=h_s,
        ps_over_v=path.ps_over_v,
        n_cl=g * g * w / (qbar * ac.wing_area_ft2),
        flow_pps=np.full(t.size, np.nan),
    )
    flow = models.fuel.maneuver_flow(feats)
    level = float(models.fuel.flow_pps(m.mach, h0, 0.0, w / (qbar[0] * ac.wing_area_ft2)))
    return Candidate(
        m, states, float(np.trapezoid(flow, t)), duration_s(m, flight), level, t,
        alt_ft=h_s, nz_g=g, hdot_fps=path.hdot_fps,
    )  # fmt: skip


def _alpha_rate(alpha: np.ndarray, t: np.ndarray, how: str) -> np.ndarray:
    """d alpha/dt of the synthesized samples. "central" (np.gradient) puts half of the pull-up's
    first alpha step into the sample before it, so the synthesized q, and the elevator schedule's
    de with it, start the pull a sample (0.2 s) before the aircraft does; "backward" is causal:
    the rate over the interval that ends at each sample (0 at the first)."""
    if how == "backward":
        return np.concatenate([[0.0], np.diff(alpha) / np.diff(t)])
    return np.gradient(alpha, t)


def transition_fuel_lb(
    mach_from: float, mach_to: float, models: AeroModels, settings: Settings
) -> float:
    """Transition fuel from `mach_from` to `mach_to` (lb); mdot is taken at the target Mach
    and the reference altitude, the same mdot as the target maneuver's base fuel."""
    h = settings.flight.reference_altitude_ft
    flow = float(models.fuel.flow_pps(mach_to, h))
    return float(transition_fuel(mach_from, mach_to, flow, kt_per_mach(h), settings.reward))
