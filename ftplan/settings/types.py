"""Typed settings: every dataclass below mirrors a block of configs/*.yaml.

ftplan.config loads them (types and ranges checked by ftplan.typedyaml.build, field metadata
value_range); Settings.to_dict() is the snapshot a sortie records.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from ftplan.maneuvers.card import Maneuver
from ftplan.settings.aircraft import (
    Aircraft,
)
from ftplan.settings.typedyaml import value_range

# a settings file that names no profile: a sortie snapshot from before profiles existed, which
# ran the paper's method (configs/ftplan.yaml names its own: ftplan)
BASE_PROFILE = "paper"


@dataclass(frozen=True)
class Flight:
    reference_altitude_ft: float = field(metadata=value_range(0.0, 60000.0))
    steady_segment_s: float = field(metadata=value_range(0.0, 60.0))
    sample_rate_hz: float = field(metadata=value_range(0.0, 1000.0, open_lo=True))
    peak_hold_s: float = field(metadata=value_range(0.0, 60.0))
    return_rate: str | float = "gdot_up"
    initial_fuel_lb: float = field(default=5000.0, metadata=value_range(0.0, 20000.0, open_lo=True))

    def return_rate_g_s(self, gdot_up: float) -> float:
        """Rate (g/s, positive) of the g_min -> 1 g return leg (paper leaves it open)."""
        if self.return_rate == "gdot_up":
            return abs(gdot_up)
        return abs(float(self.return_rate))


@dataclass(frozen=True)
class Prune:
    mach: float | None = None
    g_peak: float | None = None
    g_min: float | None = None
    gdot_up: float | None = None
    gdot_down: float | None = None

    def matches(self, m: Maneuver) -> bool:
        return all(
            v is None or math.isclose(getattr(m, k), v, abs_tol=1e-9)
            for k, v in dataclasses.asdict(self).items()
        )


@dataclass(frozen=True)
class ActionSpace:
    mach: tuple[float, ...]
    g_peak: tuple[float, ...]
    g_min: tuple[float, ...]
    gdot_up: tuple[float, ...]
    gdot_down: tuple[float, ...]
    prune: tuple[Prune, ...] = ()


@dataclass(frozen=True)
class Span:
    start: float
    stop: float
    step: float = field(metadata=value_range(0.0, None, open_lo=True))

    def values(self) -> tuple[float, ...]:
        n = int(round((self.stop - self.start) / self.step)) + 1
        return tuple(round(self.start + i * self.step, 12) for i in range(n))


@dataclass(frozen=True)
class EvaluationGrid:
    mach: Span
    alpha_deg: Span
    q_deg_s: Span
    weights: str | tuple[float, ...] = "uniform"


GP_SCALINGS = ("data", "envelope")
GP_OPTIMIZERS = ("nelder-mead", "map-lbfgsb")
GP_KINDS = ("exact", "sparse")
GP_REFITS = ("baseline", "every_update")
LENGTH_SCALE_PRIORS = ("none", "dim_scaled_lognormal")
GP_BROADS = ("none", "fitted")  # belief/broad.py
# cost_model.transition_excursion (aero/transition.py): the excursion term before same-Mach cards
# only, also before accelerations from M >= M_dd with the same coefficient, or with its own
EXCURSION_LEGS = ("same_mach", "transonic", "separate")
GP_TRENDS = ("none", "trim", "trim_mach", "trim_qs")  # belief/trend.py
GP_NOISE_MODELS = ("constant", "qbar")  # belief/noise.py
GP_TREND_FITS = ("joint", "wls")  # belief/trend.py (joint), belief/wlstrend.py (wls)
GP_TREND_COVS = ("iid", "maneuver")  # belief/wlstrend.py (iid), belief/clustercov.py (maneuver)
GP_MACH_WARPS = ("none", "prandtl_glauert")  # belief/warp.py


@dataclass(frozen=True)
class GPSettings:
    """gp: block. The defaults are the paper's behaviour; configs/profiles/ftplan.yaml changes
    scaling, optimizer, priors, noise, restarts, refit and mean (see belief/hyper.py)."""

    kernel: str
    noise_variance: float = field(metadata=value_range(0.0, None, open_lo=True))
    optimizer: str = "nelder-mead"
    optimize_signal_variance: bool = True
    initial_length_scale: float = field(default=0.5, metadata=value_range(0.0, None, open_lo=True))
    length_scale_bounds: tuple[float, float] = (1e-2, 1e2)
    max_iterations: int = field(default=2000, metadata=value_range(1, None))
    jitter: tuple[float, ...] = (0.0, 1e-10, 1e-8, 1e-6)
    # ftplan (issue 13): fit hyperparameters on at most this many training points, an even
    # stride through the data (0 = all, the paper's way); the posterior still uses them all.
    # Real 5 Hz records hold thousands of highly correlated samples.
    max_fit_points: int = field(default=0, metadata=value_range(0, None))
    # condition the GP on every k-th sample of a maneuver's recording (1 = all of the 5 Hz
    # samples); the T-38 map takes every 5th (1 s apart, past the 0.8 s window that
    # differentiates the pitch rate: the samples' errors are then nearly independent)
    train_stride: int = field(default=1, metadata=value_range(1, 50))
    scaling: str = "data"
    fit_noise: bool = False
    noise_variance_floor: float = field(default=1e-6, metadata=value_range(0.0, None, open_lo=True))
    length_scale_prior: str = "none"
    # per-input exceptions to the length-scale prior: state name -> (median length scale in
    # scaled units, sd of its log); e.g. Cm's transonic change over ~0.1 Mach
    length_scale_prior_overrides: dict[str, tuple[float, float]] = field(default_factory=dict)
    signal_variance_prior_sd: float | None = None
    noise_prior: bool = False
    restarts: int = field(default=0, metadata=value_range(0, 50))
    refit: str = "baseline"
    refit_max_iterations: int = field(default=200, metadata=value_range(1, 10000))
    # every_update refits once n has grown by this fraction since the last refit (0: after
    # every update); in between the posterior is conditioned exactly with the hyperparameters
    # held (issue 9: a refit is O(n^3) per L-BFGS-B evaluation, a block update O(n^2 m)).
    refit_growth: float = field(default=0.0, metadata=value_range(0.0, 10.0))
    # ftplan (issue 22): a broad part of the Matern, s2 [m(r) + kappa m(r / rho)] with rho =
    # broad_scale (belief/kernel.py): a smooth correction to the prior mean with its
    # uncertainty. none (the paper) | fitted: kappa by the evidence with the fine Matern held,
    # after the hyperparameter fit (belief/broad.py)
    broad: str = "none"
    broad_scale: float = field(default=5.0, metadata=value_range(1.0, 100.0))
    # ftplan (issue 22): explicit-basis trend integrated out as a kernel term (belief/trend.py):
    # none | trim (d_alpha, d_de, qhat from each maneuver's trim) | trim_mach (also x (M - 0.7))
    # | trim_qs (d_alpha, d_de - s d_alpha, qhat; s the maneuver's elevator schedule)
    trend: str = "none"
    # prior sd of the trend coefficients (alpha per rad, de per rad, qhat; the Mach terms the
    # same per unit Mach): B = diag(sd^2), vague against plausible values (|Cm_a| < 1.5/rad)
    trend_prior_sd: tuple[float, float, float] = (3.0, 3.0, 50.0)
    trend_trim_seconds: float = field(default=1.0, metadata=value_range(0.0, 60.0))
    # how the trend's coefficients are fitted: joint (integrated out with the Matern, the
    # kernel term) | wls (the trend's own weighted least squares, its covariance propagated,
    # the Matern on the residual only; belief/wlstrend.py). No effect with trend: none.
    trend_fit: str = "joint"
    # Cov_beta of trend_fit: wls: iid (sigma-hat^2 (H^T W H)^-1, independent samples) | maneuver
    # (+ a leave-one-maneuver-out jackknife of beta-hat; belief/clustercov.py)
    trend_cov: str = "iid"
    # trend_fit: wls only where the least-squares trend is an aircraft's: Cm_alpha < 0 and
    # Cm_qhat < 0 (statically stable, pitch-damped); else the joint trend is kept (a cold fit)
    # or the start's beta-hat (a refit), and the fit report says why (belief/wlstrend.py)
    trend_gate: bool = False
    # add dM = M - M0 (M0 the maneuver's trim Mach) to the basis: the speed term Cm_M of the
    # classic equation-error model, prior sd per unit Mach
    trend_mach_increment: bool = False
    trend_mach_increment_prior_sd: float = field(
        default=3.0, metadata=value_range(0.0, None, open_lo=True)
    )
    # observation noise: constant sigma_n^2, or sigma_n^2 (qbar_ref / qbar)^2 (belief/noise.py)
    noise_model: str = "constant"
    noise_qbar_ref_psf: float = field(default=300.0, metadata=value_range(0.0, None, open_lo=True))
    # hold a fitted sigma_n^2 at or above the trend's own (weighted) residual variance
    noise_floor_from_trend: bool = False
    # issue 23: exact, or sparse (SGPR, belief/sparse.py) once n exceeds sparse_above, with
    # inducing_points inducing inputs (the evaluation grid included); see belief/kinds.py
    kind: str = "exact"
    sparse_above: int = field(default=0, metadata=value_range(0, None))
    inducing_points: int = field(default=1000, metadata=value_range(16, 4000))
    # ftplan (issue 22): the kernel sees Mach through log(1 / Prandtl-Glauert factor), floored
    # smoothly at mach_warp_floor (belief/warp.py); none: Mach as it is (the paper)
    mach_warp: str = "none"
    mach_warp_floor: float = field(default=0.3, metadata=value_range(0.0, 1.0, open_lo=True))


@dataclass(frozen=True)
class LiftModelSettings:
    mach_transition: float = field(metadata=value_range(0.0, 5.0, open_lo=True))
    transition_width: float = field(metadata=value_range(0.0, 1.0, open_lo=True))


@dataclass(frozen=True)
class CostModelSettings:
    """How card cost and trajectory are predicted (issue 8). Defaults are the paper's models.

    fuel_flow: "paper" = ln mdot = b1 + b2 M + b3 h (App. A-2); "power" adds the specific excess
      power over speed Ps/V = hdot/V + Vdot/g and the load term n C_L = n^2 W / (qbar S)
      (induced drag), with the engine's lag (engine_lag_s) between demand and flow; "drag" has
      one load regressor, Ps/V + K n C_L (the thrust required per weight from the drag polar,
      K = aircraft.induced_drag_k = 1 / (pi e AR)), so the g dependence is physics, not a 2 g fit.
    transition: "paper" = k_accel / k_decel seconds of flow per knot (Sec. III); "energy" = a
      fit on the sortie's flown transitions of the energy height to gain, the climb coasted
      off after a pull-up, and the energy to shed (ftplan.transition); transition_sink_prior
      (not None) adds the sink to arrest before a same-Mach card, with that prior;
      transition_slow_prior (not None, with the sink term) a constant per deceleration;
      transition_physics_prior (not None, two numbers) prices the kinetic energy gained above
      transition_transonic_mach apart from the rest (the drag rise), and the altitude
      excursion before a same-Mach card, with those priors; transition_excursion "transonic"
      counts the excursion also before an acceleration from at or above that Mach, and
      "separate" prices those legs' with a coefficient of its own (a third prior number).
    lift: "paper" = Prandtl-Glauert blend (App. A-1); "mach_linear" = C_L = c0 + c1 M +
      (a0 + a1 M) alpha (no singularity at M 1; the stand-in's lift slope barely moves with M).
    synthesis: "paper" = constant M, h, qbar and trim de (Sec. IV-D); "climb" = the flight
      path, altitude, rho and qbar follow the pull-up at constant Mach, de from the fitted
      elevator schedule.
    alpha_rate: ("climb" only) how the synthesized q = gamma' + alpha' differentiates alpha:
      "central" (np.gradient) or "backward" (causal, the pull starts when the card says).
    refit: refit lift, fuel, elevator and transition models on every flown maneuver after each
      update (the GP is not refitted here).
    """

    fuel_flow: str = "paper"
    engine_lag_s: float = field(default=0.0, metadata=value_range(0.0, 30.0))
    max_fuel_flow_pps: float | None = None
    transition: str = "paper"
    transition_prior: tuple[float, ...] = (0.75, 4.5, 14.0, 0.02)
    transition_prior_weight: float = field(default=1.0, metadata=value_range(0.0, None))
    transition_sink_prior: float | None = None
    transition_slow_prior: float | None = None
    # not None: the priors of the transonic term (lb per 1e6 ft-lb of kinetic energy gained
    # above transition_transonic_mach, the drag-divergence Mach) and the altitude-excursion term
    # (s of level flow per 100 ft to fly back at the same Mach), fitted like the others
    transition_physics_prior: tuple[float, ...] | None = None
    transition_transonic_mach: float = field(default=0.9, metadata=value_range(0.3, 2.0))
    # where the excursion term counts: "same_mach" cards only, "transonic" (also before an
    # acceleration that starts at or above transition_transonic_mach), or "separate" (those
    # legs with a coefficient of their own: transition_physics_prior's third number)
    transition_excursion: str = "same_mach"
    lift: str = "paper"
    synthesis: str = "paper"
    alpha_rate: str = "central"
    refit: bool = False


@dataclass(frozen=True)
class FeasibilitySettings:
    """ftplan (issue 8): prune the candidates the aircraft is predicted unable to fly as written
    (ftplan/planners/feasibility.py). prune false = the paper: every action-space card is a
    candidate. tolerance_g: how far a card's g_peak (g_min) may go beyond the load factor the
    pitch authority is predicted to hold before the card is pruned. An aircraft without a
    `pitch_authority` (e.g. the T-38) is pruned by its structural limits only."""

    prune: bool = False
    tolerance_g: float = field(default=0.0, metadata=value_range(0.0, 2.0))


@dataclass(frozen=True)
class MCTSSettings:
    """UCB1 MCTS (Sec. III): a* = argmax Q(s,a) + c sqrt(ln N(s) / N(s,a)); depth d, discount gamma,
    m = simulations_per_action * |A| simulations per planning call, leaf value at the horizon."""

    exploration: float = field(metadata=value_range(0.0, None))
    depth: int = field(metadata=value_range(1, 10))
    discount: float = field(metadata=value_range(0.0, 1.0))
    simulations_per_action: int = field(metadata=value_range(1, 10000))
    leaf_value: float = 0.0
    # (no seed: a planning call is seeded by the sortie, sortie.yaml seed * 1000 + card index;
    # the old mcts.seed key was never read there and is dropped from older snapshots, config.py)
    # ftplan: total simulations per call; 0 = simulations_per_action * |A| (the paper's m)
    simulations: int = field(default=0, metadata=value_range(0, 10_000_000))
    # ftplan: progressive widening: a node visited N times considers its ceil(c N^alpha) best
    # actions by one-step reward; alpha 0 = off (every action, the paper's UCB1)
    widening_alpha: float = field(default=0.0, metadata=value_range(0.0, 1.0))
    widening_c: float = field(default=1.0, metadata=value_range(0.0, None, open_lo=True))


@dataclass(frozen=True)
class LookaheadSettings:
    """Exact lookahead (ftplan): every depth-d action sequence under the in-tree model. Depth 2
    is exhaustive; from the third level on, each root action keeps its `beam` best partial
    sequences (beam >= |A| is exhaustive). Discount and leaf value are the MCTS ones."""

    depth: int = field(default=2, metadata=value_range(1, 6))
    beam: int = field(default=8, metadata=value_range(1, 100000))


@dataclass(frozen=True)
class FuelBudget:
    """ftplan: a sortie flown until a fuel budget is spent instead of a fixed card count.
    budget_lb None = count-limited (planner_maneuvers). Fuel counts from the end of the
    baseline; a card is planned only if its predicted fuel fits in budget - burned - reserve;
    max_maneuvers caps the count."""

    budget_lb: float | None = field(default=None, metadata=value_range(0.0, None, open_lo=True))
    reserve_lb: float = field(default=0.0, metadata=value_range(0.0, None))
    max_maneuvers: int = field(default=60, metadata=value_range(1, 1000))


@dataclass(frozen=True)
class RewardSettings:
    lambda_fuel: float = field(metadata=value_range(0.0, None))
    lambda_trans: float = field(metadata=value_range(0.0, None))
    mach_max: float = field(metadata=value_range(0.0, 5.0, open_lo=True))
    mach_min: float = field(metadata=value_range(0.0, 5.0))
    k_accel: float = field(metadata=value_range(0.0, None))
    k_decel: float = field(metadata=value_range(0.0, None))
    # ftplan: J_fuel's denominator: "remaining" (the paper: fuel left in the tank) or
    # "median" (the median candidate's base fuel, the information term's scale)
    fuel_scale: str = "remaining"


@dataclass(frozen=True)
class GreedySettings:
    objective: str = "jacq"


@dataclass(frozen=True)
class ProgramPlanning:
    """ftplan: how a program's sortie plans when it has a spec (cycle/spec_targets.py). Off,
    or in a sortie without a spec, the planner sees the wIVR of the sortie alone."""

    # the acquisition's targets are what keeps the spec open: the excess of the posterior
    # variance over the spec's level at the Cm grid points and at the derivative functionals
    spec_directed: bool = False
    derivatives: bool = True  # the derivative bands as targets (false: the Cm level only)
    # "per_lb": information toward the spec per lb of the card; "additive": the sortie's
    # J_acq / J~ - lambda_fuel J_fuel - lambda_trans J_trans
    reward: str = "per_lb"


@dataclass(frozen=True)
class MeanCoefficients:
    aircraft: str
    theta: dict[str, float]

    def vector(self) -> tuple[float, ...]:
        """theta_29 .. theta_38 in the order of the Morelli terms."""
        return tuple(self.theta[f"t{i}"] for i in range(29, 39))


@dataclass(frozen=True)
class Settings:
    flight: Flight
    action_space: ActionSpace
    baseline: tuple[Maneuver, ...]
    fixed_card: tuple[Maneuver, ...]
    planner_maneuvers: int = field(metadata=value_range(0, 100))
    evaluation_grid: EvaluationGrid
    gp: GPSettings
    lift_model: LiftModelSettings
    mcts: MCTSSettings
    reward: RewardSettings
    greedy: GreedySettings
    aircraft: Aircraft
    mean_coefficients: MeanCoefficients
    profile: str = (
        BASE_PROFILE  # configs/profiles/<name>.yaml overlay these settings were built with
    )
    lookahead: LookaheadSettings = LookaheadSettings()
    fuel_budget: FuelBudget = FuelBudget()
    cost_model: CostModelSettings = field(default_factory=CostModelSettings)
    feasibility: FeasibilitySettings = FeasibilitySettings()
    program: ProgramPlanning = ProgramPlanning()
    source: str = ""  # path of the file these settings came from
    notes: tuple[str, ...] = ()  # what loading ignored (retired keys of older snapshots)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (YAML-able) snapshot, aircraft and mean coefficients inlined."""
        d = _to_plain(self)
        d.pop("source", None)
        d.pop("notes", None)
        return d


def _to_plain(obj: Any) -> Any:
    if isinstance(obj, Maneuver):
        return obj.to_dict()
    if dataclasses.is_dataclass(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [_to_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _to_plain(v) for k, v in obj.items()}
    return obj
