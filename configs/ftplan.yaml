# ftplan planning settings. Every number here comes from the paper
# (../shared/paper/maneuver-selection-mcts.tex, Sections III-IV and the appendix)
# unless a comment says it is ftplan's own choice.

aircraft: aircraft/f16.yaml        # relative to this file
mean_coefficients: morelli_a7.yaml # Morelli generic global model, A-7 thetas (facts.md section 2)

flight:
  reference_altitude_ft: 15000.0   # Sec. IV-A: all maneuvers start at 15,000 ft
  steady_segment_s: 1.5            # Sec. IV-A: book-ended with 1.5 s steady wings-level flight
  sample_rate_hz: 5.0              # Sec. IV-A: data measured at 5 Hz
  peak_hold_s: 0.0                 # ftplan: the paper's porpoise has no hold at g_peak / g_min
  # ftplan: the paper leaves the return leg g_min -> 1 g open (facts.md section 1).
  # "gdot_up" returns at |gdot_up| g/s; a number is a fixed rate in g/s.
  return_rate: gdot_up
  initial_fuel_lb: 5000.0          # ftplan: internal fuel at sortie start (F-16C internal capacity ~7,000 lb)

action_space:                      # Table II
  mach: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  g_peak: [2.0, 3.0, 4.0]
  g_min: [-0.5, -1.0]
  gdot_up: [0.5, 1.5]
  gdot_down: [-0.5, -1.5]
  # Sec. IV-D: 8 actions pruned because M 0.5 cannot be held at 4 g -> 136 candidates.
  prune:
    - {mach: 0.5, g_peak: 4.0}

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

# ftplan (issue 8): prune the candidates the aircraft is predicted unable to fly as written (the
# aircraft's pitch_authority with the fitted lift model and elevator schedule, and its limits).
feasibility:
  prune: false                     # paper: every action-space card is a candidate
  tolerance_g: 0.0                 # g a card may ask beyond what full stick is predicted to hold

planner_maneuvers: 7               # Sec. IV-A: seven planner-selected follow-up maneuvers

fuel_budget:                       # ftplan: fly planner cards until a fuel budget is spent
  budget_lb: null                  # null = count-limited (planner_maneuvers), the paper's sortie
  reserve_lb: 0.0                  # kept back from the budget (the fuel model's error margin)
  max_maneuvers: 60                # cap on planner cards in a budgeted sortie

evaluation_grid:                   # Sec. IV-D: 6 x 13 x 5 = 390 states
  mach: {start: 0.5, stop: 1.0, step: 0.1}
  alpha_deg: {start: -12.0, stop: 12.0, step: 2.0}
  q_deg_s: {start: -10.0, stop: 10.0, step: 5.0}
  weights: uniform                 # ftplan: the paper gives no w_i; "uniform" or a list of 390 numbers

gp:                                # Sec. IV-C
  kernel: matern52_ard
  noise_variance: 1.0e-4           # sigma_n^2, held fixed
  optimizer: nelder-mead           # on log length scales
  # ftplan: the paper optimises length scales only. The signal variance is optimised
  # jointly in log space (concentrated out would also do); set false to hold it at 1.
  optimize_signal_variance: true
  initial_length_scale: 0.5        # ftplan: start of the search, in scaled [0, 1] units
  length_scale_bounds: [0.01, 100.0]  # ftplan: clamp for the log-space search
  max_iterations: 2000             # ftplan
  jitter: [0.0, 1.0e-10, 1.0e-8, 1.0e-6]  # ftplan: Cholesky jitter escalation
  max_fit_points: 0                # ftplan: hyperparameters on at most N points (0 = all)
  train_stride: 1                  # ftplan: GP trained on every k-th 5 Hz sample of a maneuver (1 = all)
  # ftplan knobs below hold the paper's behaviour here; configs/profiles/ftplan.yaml changes them.
  scaling: data                    # data: min-max of the baseline (Sec. IV-C); envelope: aircraft envelope ranges
  fit_noise: false                 # false: sigma_n^2 held at noise_variance; true: fitted by either optimizer
  noise_variance_floor: 1.0e-6     # lower bound on a fitted sigma_n^2 (either optimizer)
  length_scale_prior: none         # none | dim_scaled_lognormal (Hvarfner et al. 2024, BoTorch default)
  length_scale_prior_overrides: {} # input -> [median length scale (scaled units), sd of its log]
  signal_variance_prior_sd: null   # sd of log s2 around log var(y - m(X)); null = no prior
  noise_prior: false               # log(sigma_n^2 / var(y - m)) ~ N(-4, 1) (BoTorch's noise prior)
  restarts: 0                      # extra L-BFGS-B starts drawn from the priors (map-lbfgsb)
  refit: baseline                  # baseline: hyperparameters frozen at fit-baseline (paper); every_update
  refit_max_iterations: 200        # L-BFGS-B iterations of one warm-started refit (the next update goes on)
  refit_growth: 0.0                # every_update: refit once n grew by this fraction since the last refit (0 = every update)
  mean: prior                      # prior: A-7 Morelli coefficients as given; ridge: refit to the baseline
  mean_ridge: 1.0                  # ridge: prior precision on the coefficients, relative (see belief/mean.py)

lift_model:                        # Appendix A
  mach_transition: 1.0             # M_t
  transition_width: 0.08           # Delta M

mcts:                              # Sec. III, IV-D
  exploration: 1.4142135623730951  # c = sqrt(2)
  depth: 2
  discount: 0.95
  simulations_per_action: 5        # m = 5 |A| = 680
  leaf_value: 0.0
  simulations: 0                   # ftplan: total per call; 0 = simulations_per_action * |A|
  widening_alpha: 0.0              # ftplan: progressive widening ceil(c N^alpha); 0 = off (paper)
  widening_c: 1.0

lookahead:                         # ftplan: exact depth-d lookahead (policy "lookahead")
  depth: 2                         # 2 = every pair of the 136 actions, exactly
  beam: 8                          # from level 3: best partial sequences kept per root action

reward:                            # Sec. III, IV-D
  lambda_fuel: 0.02
  lambda_trans: 0.005
  mach_max: 1.8
  mach_min: 0.4
  k_accel: 0.66                    # fuel per knot ratio (accelerating)
  k_decel: 0.49                    # fuel per knot ratio (decelerating)
  # ftplan: J_fuel denominator. "remaining" (paper): fuel left in the tank, so the term is
  # ~1e-3 of the information term; "median": median candidate base fuel (same scale as J_acq)
  fuel_scale: remaining

greedy:
  # "jacq": argmax J_acq (the paper's greedy-wIVR); "reward": one-step MCTS reward (facts.md section 1)
  objective: jacq

cost_model:                        # how a card's cost and trajectory are predicted (issue 8)
  # Every value here is the paper's model; configs/profiles/ftplan.yaml holds ftplan's.
  fuel_flow: paper                 # paper: ln mdot = b1 + b2 M + b3 h/1e4 (App. A-2) | power
  engine_lag_s: 0.0                # ftplan: first-order lag of fuel flow behind the demand
  max_fuel_flow_pps: null          # ftplan: cap of the power form at full afterburner (lb/s)
  transition: paper                # paper: k_accel/k_decel s of flow per knot (Sec. III) | energy
  # ftplan ("energy" only): prior of the transition fit, lb per 1e6 ft-lb of energy to gain,
  # of climb coasted off holding Mach, s of level flow to settle, lb per 1e6 ft-lb shed; and
  # its weight against the flown transitions (typical pseudo-transitions per coefficient). The prior
  # is the NNLS fit on an 84-transition sweep of random cards on the stand-in (seeds 1 and 2,
  # not a campaign's); each sortie's own transitions then pull it toward its aircraft.
  transition_prior: [0.75, 4.5, 14.0, 0.02]
  transition_prior_weight: 1.0
  # ftplan ("energy" only): null = no sink term; a number adds k_sink W max(-hdot, 0) / 1e6 (lb
  # per 1e6 lb ft/s of sink at the end of the card) before a card at the same Mach, with this prior
  transition_sink_prior: null
  # ftplan ("energy", with the sink term): null = none; a number adds k_slow lb per transition to
  # a slower card (idle, then spool back up to level flow), with this prior
  transition_slow_prior: null
  lift: paper                      # paper: Prandtl-Glauert blend (App. A-1) | mach_linear
  # ftplan (mach_linear): + C_L_q q cbar/(2V) in the lift fit, alpha solved with it along the
  # synthesized path. Meets issue 8's alpha target but worsens true RMSE (1-16%), so no profile
  # sets it: docs/trajectory-error.md
  lift_pitch_rate: false
  synthesis: paper                 # paper: constant M, h, qbar, trim de (Sec. IV-D) | climb
  alpha_rate: central              # ftplan ("climb" only): q = gamma' + alpha', np.gradient | backward
  refit: false                     # ftplan: refit the aero models on all flown data after update
