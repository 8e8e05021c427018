"""Porpoise maneuvers: the action space and the commanded G(t) profile.

A maneuver a = [M, gdot_up, gdot_down, g_peak, g_min] (Sec. IV-D; the type is in
ftplan/maneuver.py). Its load-factor profile is
  steady 1 g (steady_segment_s) -> ramp up at gdot_up to g_peak -> (hold) -> ramp at gdot_down to
  g_min -> (hold) -> return to 1 g at the configured return rate -> steady 1 g (steady_segment_s).

Trajectory synthesis (`Candidate`, `synthesize`, `transition_fuel_lb`) turns a maneuver into its
predicted states in GP input space, base fuel and transition fuel (Sec. III, IV-D).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.signal import lfilter, lfilter_zi

from ftplan.atmosphere import (
    G0_FPS2,
    KT_PER_FPS,
    density_slugft3,
    dynamic_pressure_psf,
    speed_of_sound_fps,
    speed_of_sound_fps_scalar,
)
from ftplan.maneuver import Maneuver as Maneuver  # re-exported: its home is ftplan/maneuver.py

if TYPE_CHECKING:
    from ftplan.aero import AeroModels
    from ftplan.config import ActionSpace, Flight, RewardSettings, Settings


def action_space(space: ActionSpace) -> list[Maneuver]:
    """All combinations of Table II minus the pruned ones (144 - 8 = 136 with the paper's set)."""
    out = []
    for mach, g_peak, g_min, up, down in itertools.product(
        space.mach, space.g_peak, space.g_min, space.gdot_up, space.gdot_down
    ):
        m = Maneuver(mach=mach, gdot_up=up, gdot_down=down, g_peak=g_peak, g_min=g_min)
        if not any(p.matches(m) for p in space.prune):
            out.append(m)
    return out


@dataclass(frozen=True)
class ProfileSegments:
    """Break points (s) of the commanded profile, for plotting and for the pilot."""

    t_pull: float  # end of the leading steady segment, start of the pull-up
    t_peak: float  # g_peak reached
    t_push: float  # push-over begins (after the peak hold)
    t_min: float  # g_min reached
    t_return: float  # return to 1 g begins (after the min hold)
    t_level: float  # back at 1 g
    t_end: float  # end of the trailing steady segment


def profile_segments(m: Maneuver, flight: Flight) -> ProfileSegments:
    t_pull = flight.steady_segment_s
    t_peak = t_pull + (m.g_peak - 1.0) / m.gdot_up
    t_push = t_peak + flight.peak_hold_s
    t_min = t_push + (m.g_peak - m.g_min) / abs(m.gdot_down)
    t_return = t_min + flight.peak_hold_s
    t_level = t_return + (1.0 - m.g_min) / flight.return_rate_g_s(m.gdot_up)
    t_end = t_level + flight.steady_segment_s
    return ProfileSegments(t_pull, t_peak, t_push, t_min, t_return, t_level, t_end)


def commanded_g(m: Maneuver, flight: Flight, t: np.ndarray | float) -> np.ndarray:
    """Commanded normal load factor G(t) (g) at times t (s from the start of the card)."""
    s = profile_segments(m, flight)
    tt = np.asarray(t, dtype=float)
    knots_t = [0.0, s.t_pull, s.t_peak, s.t_push, s.t_min, s.t_return, s.t_level, s.t_end]
    knots_g = [1.0, 1.0, m.g_peak, m.g_peak, m.g_min, m.g_min, 1.0, 1.0]
    return np.interp(tt, knots_t, knots_g)


def commanded_g_rate(m: Maneuver, flight: Flight, t: np.ndarray | float) -> np.ndarray:
    """dG/dt of the commanded profile (g/s); piecewise constant."""
    s = profile_segments(m, flight)
    tt = np.asarray(t, dtype=float)
    rate = np.zeros_like(tt)
    rate = np.where((tt >= s.t_pull) & (tt < s.t_peak), m.gdot_up, rate)
    rate = np.where((tt >= s.t_push) & (tt < s.t_min), m.gdot_down, rate)
    rate = np.where((tt >= s.t_return) & (tt < s.t_level), flight.return_rate_g_s(m.gdot_up), rate)
    return rate


def load_factor_profile(m: Maneuver, flight: Flight) -> tuple[np.ndarray, np.ndarray]:
    """(t, G) sampled at the flight's sample rate from 0 to the end of the card, inclusive."""
    end = profile_segments(m, flight).t_end
    dt = 1.0 / flight.sample_rate_hz
    n = int(math.floor(end / dt + 1e-9)) + 1
    t = np.arange(n) * dt
    return t, commanded_g(m, flight, t)


def duration_s(m: Maneuver, flight: Flight) -> float:
    return profile_segments(m, flight).t_end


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
    inverts the fitted lift model at the local qbar (with a fitted pitch-rate lift, the lag it
    makes: _alpha_with_pitch_rate_lift); Q = gamma' + alpha'; P, R the flown
    wings-level means (AeroModels.lateral_rads); de from the fitted
    elevator schedule (the trim law when there is none); fuel integrates the fuel-flow model
    along the path (power form: climb and g cost fuel, with the engine's lag).
    """
    from ftplan.aero import FlightFeatures, elevator_inputs

    flight, ac = settings.flight, settings.aircraft
    h0 = flight.reference_altitude_ft
    path = climb_path(m, flight)
    t, g, h_s, v, qbar = path.time_s, path.nz_g, path.alt_ft, path.vtrue_fps, path.qbar
    if models.lift.cq > 0.0:
        alpha, alpha_dot = _alpha_with_pitch_rate_lift(m, models, settings, w, path)
        q = path.gamma_rate + alpha_dot
    else:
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


def _alpha_with_pitch_rate_lift(
    m: Maneuver,
    models: AeroModels,
    settings: Settings,
    w: float,
    path: ClimbPath,
) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, alpha') at the samples with the pitch-rate lift C_L_q (cost_model.lift_pitch_rate).

    C_L = C_L0(M) + s(M) alpha + C_L_q (gamma' + alpha') cbar / (2V) makes alpha a first-order
    lag of u = A - tau gamma' (A the static inverse, tau = C_L_q cbar / (2 V s), ~0.09 s at
    M0.5): tau alpha' + alpha = u. Solved on a grid _SUBSTEPS times finer than the samples (the
    card's corners fall between them), exactly for u linear between grid points, with tau at its
    mean over the card (V moves < 2% in the climb), from steady flight (alpha = u at t = 0). The
    climb's gamma and h are interpolated onto the grid (smooth: integrals of G), G is commanded.
    """
    flight, ac, lift = settings.flight, settings.aircraft, models.lift
    t, gam_s = path.time_s, path.gamma_rad
    n_fine = (t.size - 1) * _SUBSTEPS + 1
    step = (t[-1] - t[0]) / max(n_fine - 1, 1)
    tf = t[0] + np.arange(n_fine) * step
    gam, h = np.interp(tf, t, gam_s), np.interp(tf, t, path.alt_ft)
    g = commanded_g(m, flight, tf)
    v = m.mach * speed_of_sound_fps(h)
    qbar = 0.5 * density_slugft3(h) * v * v
    slope = float(lift.slope(m.mach))
    static = lift.alpha(g * w / (qbar * ac.wing_area_ft2), m.mach)  # also the slope check
    tau_f = lift.cq * ac.mean_chord_ft / (2.0 * v * slope)
    u = static - tau_f * G0_FPS2 * (g - np.cos(gam)) / v
    tau = float(np.mean(tau_f))
    if n_fine < 2:
        return u[:1].copy(), np.zeros(1)
    e = math.exp(-step / tau)
    beta = tau / step * (1.0 - e)
    # alpha[k+1] = e alpha[k] + (1 - beta) u[k+1] + (beta - e) u[k] (exact, u piecewise linear)
    b, a = [1.0 - beta, beta - e], [1.0, -e]
    alpha, _ = lfilter(b, a, u, zi=lfilter_zi(b, a) * u[0])
    keep = slice(0, n_fine, _SUBSTEPS)
    return alpha[keep], ((u - alpha) / tau)[keep]


def _alpha_rate(alpha: np.ndarray, t: np.ndarray, how: str) -> np.ndarray:
    """d alpha/dt of the synthesized samples. "central" (np.gradient) puts half of the pull-up's
    first alpha step into the sample before it, so the synthesized q, and the elevator schedule's
    de with it, start the pull a sample (0.2 s) before the aircraft does; "backward" is causal:
    the rate over the interval that ends at each sample (0 at the first)."""
    if how == "backward":
        return np.concatenate([[0.0], np.diff(alpha) / np.diff(t)])
    return np.gradient(alpha, t)


def kt_per_mach(h_ft: float) -> float:
    """True-airspeed knots per unit Mach at altitude h (the ISA speed of sound)."""
    return float(speed_of_sound_fps(h_ft) * KT_PER_FPS)


def transition_fuel(
    mach_from: float,
    mach_to: np.ndarray | float,
    flow_pps: np.ndarray | float,
    kt_per_mach: float,
    reward: RewardSettings,
) -> np.ndarray:
    """f_trans = max(dU, 0) k_accel mdot + |min(dU, 0)| k_decel mdot (Sec. III), in lb, for
    one or many target Machs: the one home of this formula (search, plan and card).

    dU is the true-airspeed change in knots (kt_per_mach at the reference altitude); k_accel /
    k_decel are read as seconds of fuel flow per knot (lb per knot per lb/s), so the product is
    lb.
    """
    du = (np.asarray(mach_to, float) - mach_from) * kt_per_mach
    k = np.where(du > 0, reward.k_accel, reward.k_decel)
    return np.abs(du) * k * np.asarray(flow_pps, float)


def transition_fuel_lb(
    mach_from: float, mach_to: float, models: AeroModels, settings: Settings
) -> float:
    """Transition fuel from `mach_from` to `mach_to` (lb); mdot is taken at the target Mach
    and the reference altitude, the same mdot as the target maneuver's base fuel."""
    h = settings.flight.reference_altitude_ft
    flow = float(models.fuel.flow_pps(mach_to, h))
    return float(transition_fuel(mach_from, mach_to, flow, kt_per_mach(h), settings.reward))
