# The paper's method as published (../shared/paper/maneuver-selection-mcts.tex), deep-merged over
# configs/ftplan.yaml: every key where ftplan's method differs, set back to the paper's value.
# `ftplan new DIR --profile paper` reproduces docs/campaign-8x3.txt on its seeds.
action_space:
  prune:                           # Sec. IV-D: M 0.5 cannot be held at 4 g -> 136 candidates
    - {mach: 0.5, g_peak: 4.0}
feasibility:
  prune: false                     # every action-space card is a candidate
  tolerance_g: 0.0
gp:                                # Sec. IV-C
  kind: exact                      # the exact GP at every n
  optimizer: nelder-mead           # on log length scales
  length_scale_bounds: [0.01, 100.0]
  max_fit_points: 0                # all points
  scaling: data                    # min-max of the baseline
  fit_noise: false                 # sigma_n^2 held at noise_variance
  length_scale_prior: none
  length_scale_prior_overrides: {} # none (a mapping value is replaced, not merged)
  signal_variance_prior_sd: null
  noise_prior: false
  restarts: 0
  refit: baseline                  # hyperparameters frozen at fit-baseline
  refit_max_iterations: 200
  refit_growth: 0.0
  noise_variance_floor: 1.0e-6     # unused with fit_noise: false; kept at its old value
  mach_warp: none                  # Mach as it is
  broad: none                      # the Matern alone
mcts:                              # Sec. III, IV-D
  depth: 2
  simulations: 0                   # m = 5 |A| = 680
  widening_alpha: 0.0
reward:                            # Sec. III, IV-D
  lambda_fuel: 0.02
  fuel_scale: remaining            # fuel left in the tank
greedy:
  objective: jacq                  # argmax J_acq, the paper's greedy-wIVR
program:
  spec_directed: false             # the paper plans one sortie, on the grid's wIVR
cost_model:                        # Appendix A and Sec. III-IV
  fuel_flow: paper                 # ln mdot = b1 + b2 M + b3 h/1e4 (App. A-2)
  engine_lag_s: 0.0
  max_fuel_flow_pps: null
  transition: paper                # k_accel / k_decel s of flow per knot (Sec. III)
  transition_prior: [0.75, 4.5, 14.0, 0.02]  # unused by "paper"; the round-3 prior, as recorded
  transition_prior_weight: 1.0
  transition_sink_prior: null
  transition_slow_prior: null
  transition_physics_prior: null   # unused by "paper"
  transition_excursion: same_mach  # unused by "paper"
  lift: paper                      # Prandtl-Glauert blend (App. A-1)
  synthesis: paper                 # constant M, h, qbar, trim de (Sec. IV-D)
  alpha_rate: central
  refit: false
