# The method ftplan ships (the `ftplan` profile, the default). configs/profiles/paper.yaml is the
# overlay that restores the paper's method (../shared/paper/maneuver-selection-mcts.tex, Sections
# III-IV and the appendix). A comment gives the paper's value where ours differs; why each of
# ours is what it is, with the seeds and numbers it was chosen on: docs/method-settings.md.

profile: ftplan                    # this file is the ftplan profile; paper.yaml overlays it
aircraft: aircraft/f16.yaml        # relative to this file
mean_coefficients: morelli_a7.yaml # Morelli generic global model, A-7 thetas (facts.md section 2)

flight:
  reference_altitude_ft: 15000.0   # Sec. IV-A: all maneuvers start at 15,000 ft
  steady_segment_s: 1.5            # Sec. IV-A: book-ended with 1.5 s steady wings-level flight
  sample_rate_hz: 5.0              # Sec. IV-A: data measured at 5 Hz
  peak_hold_s: 0.0                 # the paper's porpoise has no hold at g_peak / g_min
  # the paper leaves the return leg g_min -> 1 g open (facts.md section 1): "gdot_up" returns at
  # |gdot_up| g/s; a number is a fixed rate in g/s
  return_rate: gdot_up
  initial_fuel_lb: 5000.0          # internal fuel at sortie start (F-16C internal ~7,000 lb)

action_space:                      # Table II
  mach: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  g_peak: [2.0, 3.0, 4.0]
  g_min: [-0.5, -1.0]
  gdot_up: [0.5, 1.5]
  gdot_down: [-0.5, -1.5]
  prune: []                        # paper: M0.5 / 4 g by hand (Sec. IV-D); here feasibility prunes

baseline:                          # Sec. IV-A: shared initialisation, 2 g / -1 g at 0.5 g/s
  - {mach: 0.5, gdot_up: 0.5, gdot_down: -0.5, g_peak: 2.0, g_min: -1.0}
  - {mach: 0.7, gdot_up: 0.5, gdot_down: -0.5, g_peak: 2.0, g_min: -1.0}
  - {mach: 0.9, gdot_up: 0.5, gdot_down: -0.5, g_peak: 2.0, g_min: -1.0}

fixed_card:                        # Table I, flown in order
  - {mach: 0.6, gdot_up: 0.5, gdot_down: -0.5, g_peak: 2.0, g_min: -0.5}
  - {mach: 0.9, gdot_up: 0.5, gdot_down: -0.5, g_peak: 2.0, g_min: -0.5}
  - {mach: 1.0, gdot_up: 0.5, gdot_down: -0.5, g_peak: 2.0, g_min: -0.5}
  - {mach: 0.7, gdot_up: 1.5, gdot_down: -1.5, g_peak: 3.0, g_min: -0.5}
  - {mach: 0.9, gdot_up: 1.5, gdot_down: -1.5, g_peak: 3.0, g_min: -0.5}
  - {mach: 1.0, gdot_up: 1.5, gdot_down: -1.5, g_peak: 3.0, g_min: -0.5}
  - {mach: 0.5, gdot_up: 1.5, gdot_down: -1.5, g_peak: 4.0, g_min: -0.5}

feasibility:                       # prune the cards the aircraft is predicted unable to fly
  prune: true                      # paper: every action-space card is a candidate
  tolerance_g: 0.1                 # g a card may ask beyond what full stick holds (paper: 0)

planner_maneuvers: 7               # Sec. IV-A: seven planner-selected follow-up maneuvers

fuel_budget:                       # fly planner cards until a fuel budget is spent
  budget_lb: null                  # null = count-limited (planner_maneuvers), the paper's sortie
  reserve_lb: 0.0                  # kept back from the budget (the fuel model's error margin)
  max_maneuvers: 60                # cap on planner cards in a budgeted sortie

evaluation_grid:                   # Sec. IV-D: 6 x 13 x 5 = 390 states
  mach: {start: 0.5, stop: 1.0, step: 0.1}
  alpha_deg: {start: -12.0, stop: 12.0, step: 2.0}
  q_deg_s: {start: -10.0, stop: 10.0, step: 5.0}
  weights: uniform                 # the paper gives no w_i; "uniform" or a list of 390 numbers

gp:                                # Sec. IV-C
  kernel: matern52_ard
  noise_variance: 1.0e-4           # sigma_n^2: the start of its fit (paper: held fixed)
  optimizer: map-lbfgsb            # paper: nelder-mead on log length scales
  optimize_signal_variance: true   # the paper optimises length scales only
  initial_length_scale: 0.5        # start of the search, in scaled [0, 1] units
  length_scale_bounds: [0.025, 100.0]  # paper: [0.01, 100]
  max_iterations: 2000
  jitter: [0.0, 1.0e-10, 1.0e-8, 1.0e-6]  # Cholesky jitter escalation
  max_fit_points: 300              # hyperparameters on at most N points (0 = all; paper: all)
  train_stride: 1                  # the GP trained on every k-th 5 Hz sample (1 = all)
  scaling: envelope                # aircraft envelope ranges (paper: data, the baseline's min-max)
  fit_noise: true                  # paper: false, sigma_n^2 held at noise_variance
  noise_variance_floor: 4.0e-6     # lower bound on a fitted sigma_n^2 (issue 22; was 1e-6)
  length_scale_prior: dim_scaled_lognormal  # Hvarfner et al. 2024 (paper: none)
  length_scale_prior_overrides:    # input -> [median length scale (scaled units), sd of its log]
    mach: [0.15, 0.25]
    qbar_psf: [0.15, 0.25]
  signal_variance_prior_sd: 1.0    # sd of log s2 around log var(y - m(X)) (paper: no prior)
  noise_prior: true                # log(sigma_n^2 / var(y - m)) ~ N(-4, 1) (paper: none)
  restarts: 2                      # extra L-BFGS-B starts drawn from the priors
  refit: every_update              # paper: baseline (hyperparameters frozen at fit-baseline)
  refit_max_iterations: 3          # L-BFGS-B iterations of one warm-started refit
  refit_growth: 0.25               # refit once n grew by this fraction since the last refit
  # the belief past n = sparse_above (issue 23): exact, or sparse (SGPR, Titsias 2009) with
  # inducing_points inducing inputs; with gp.trend or q-bar noise the GP stays exact
  kind: sparse                     # paper: exact
  sparse_above: 4000
  inducing_points: 1000
  mach_warp: prandtl_glauert       # Mach seen as log(1/beta), beta floored (paper: none; issue 22)
  mach_warp_floor: 0.4
  # a broad part of the Matern at broad_scale times its length scales, its amplitude fitted
  # after the hyperparameters (belief/kernel.py, belief/broad.py; paper: none)
  broad: fitted
  broad_scale: 5.0

lift_model:                        # Appendix A
  mach_transition: 1.0             # M_t
  transition_width: 0.08           # Delta M

mcts:                              # Sec. III, IV-D
  exploration: 1.4142135623730951  # c = sqrt(2)
  depth: 3                         # paper: 2
  discount: 0.95
  simulations_per_action: 5        # m = 5 |A| (the paper's budget, used when simulations is 0)
  leaf_value: 0.0
  simulations: 4080                # total per call, 30 per action (paper: 0 = 5 |A| = 680)
  widening_alpha: 0.5              # progressive widening ceil(c N^alpha) (paper: 0 = off)
  widening_c: 1.0

lookahead:                         # exact depth-d lookahead (policy "lookahead")
  depth: 2                         # 2 = every pair of the 136 actions, exactly
  beam: 8                          # from level 3: best partial sequences kept per root action

reward:                            # Sec. III, IV-D
  lambda_fuel: 1.25                # paper: 0.02 (issue 22: 1.0 before the Mach warp)
  lambda_trans: 0.005
  mach_max: 1.8
  mach_min: 0.4
  k_accel: 0.66                    # fuel per knot ratio (accelerating)
  k_decel: 0.49                    # fuel per knot ratio (decelerating)
  # J_fuel denominator: "median" candidate base fuel (the scale of J_acq); paper: "remaining",
  # the fuel left in the tank, which makes the term ~1e-3 of the information term
  fuel_scale: median

greedy:
  # "reward": one-step MCTS reward; paper: "jacq", argmax J_acq (facts.md section 1)
  objective: reward

program:                           # a program's sortie with a spec (issue 24; none in the paper)
  # plan toward what keeps the spec open: J_acq over the excess of the posterior variance above
  # the spec's level at the Cm grid and the derivative bands (cycle/spec_targets.py); a sortie
  # without a spec plans on the grid's wIVR whatever this says
  spec_directed: true
  derivatives: true                # the bands as targets (false: as weights on the Cm grid)
  reward: per_lb                   # toward the spec per lb; "additive": the sortie's reward

cost_model:                        # how a card's cost and trajectory are predicted (issue 8)
  # flow follows the thrust required per weight, Ps/V + K n C_L with K from the drag polar (issue
  # 22; "power" fitted the load term on the 2 g baseline; paper: ln mdot = b1 + b2 M + b3 h/1e4)
  fuel_flow: drag                   # K from the aircraft file (induced_drag_k)
  engine_lag_s: 2.0                # first-order lag of fuel flow behind the demand (paper: 0)
  max_fuel_flow_pps: 11.0          # cap of the power form at full afterburner (lb/s)
  transition: energy               # fitted on the flown transitions (paper: k s of flow per knot)
  # the energy model's prior: lb per 1e6 ft-lb to gain, of climb coasted off holding Mach, s of
  # level flow to settle, lb per 1e6 ft-lb shed; its weight in pseudo-transitions per coefficient
  transition_prior: [0.70, 4.5, 1.5, 0.023]
  transition_prior_weight: 3.0
  transition_sink_prior: 5.0       # lb per 1e6 lb ft/s of sink before a same-Mach card (null: none)
  transition_slow_prior: 3.9       # lb per transition to a slower card (null: none)
  # issue 22: lb per 1e6 ft-lb of kinetic energy gained above transition_transonic_mach (the drag
  # rise; k_gain's prior), s of level flow per 100 ft of altitude excursion before a same-Mach
  # card, and (separate) before an acceleration from M >= that Mach (null: none)
  transition_physics_prior: [0.70, 3.0, 2.0]
  transition_transonic_mach: 0.9
  # separate: the transonic legs' excursion with its own coefficient (round 10, kept by its
  # declared rule); transonic, the same legs on the same-Mach coefficient, was measured and not
  # kept (docs/cost-transfer.md)
  transition_excursion: separate
  lift: mach_linear                # paper: Prandtl-Glauert blend (App. A-1)
  synthesis: climb                 # flight path, h, rho, qbar follow the pull-up (paper: constant)
  alpha_rate: backward             # q = gamma' + alpha', causal differences (paper: central)
  refit: true                      # refit the aero models on all flown data after each update
