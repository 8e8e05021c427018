flight:
  reference_altitude_ft: 15000.0
  steady_segment_s: 1.5
  sample_rate_hz: 5.0
  peak_hold_s: 0.0
  return_rate: gdot_up
  initial_fuel_lb: 5000.0
action_space:
  mach:
  - 0.5
  - 0.6
  - 0.7
  - 0.8
  - 0.9
  - 1.0
  g_peak:
  - 2.0
  - 3.0
  - 4.0
  g_min:
  - -0.5
  - -1.0
  gdot_up:
  - 0.5
  - 1.5
  gdot_down:
  - -0.5
  - -1.5
  prune:
  - mach: 0.5
    g_peak: 4.0
    g_min: null
    gdot_up: null
    gdot_down: null
baseline:
- mach: 0.5
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 2.0
  g_min: -1.0
- mach: 0.7
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 2.0
  g_min: -1.0
- mach: 0.9
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 2.0
  g_min: -1.0
fixed_card:
- mach: 0.6
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 2.0
  g_min: -0.5
- mach: 0.9
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 2.0
  g_min: -0.5
- mach: 1.0
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 2.0
  g_min: -0.5
- mach: 0.7
  gdot_up: 1.5
  gdot_down: -1.5
  g_peak: 3.0
  g_min: -0.5
- mach: 0.9
  gdot_up: 1.5
  gdot_down: -1.5
  g_peak: 3.0
  g_min: -0.5
- mach: 1.0
  gdot_up: 1.5
  gdot_down: -1.5
  g_peak: 3.0
  g_min: -0.5
- mach: 0.5
  gdot_up: 1.5
  gdot_down: -1.5
  g_peak: 4.0
  g_min: -0.5
planner_maneuvers: 7
evaluation_grid:
  mach:
    start: 0.5
    stop: 1.0
    step: 0.1
  alpha_deg:
    start: -12.0
    stop: 12.0
    step: 2.0
  q_deg_s:
    start: -10.0
    stop: 10.0
    step: 5.0
  weights: uniform
gp:
  kernel: matern52_ard
  noise_variance: 0.0001
  optimizer: nelder-mead
  optimize_signal_variance: true
  initial_length_scale: 0.5
  length_scale_bounds:
  - 0.01
  - 100.0
  max_iterations: 2000
  jitter:
  - 0.0
  - 1.0e-10
  - 1.0e-08
  - 1.0e-06
lift_model:
  mach_transition: 1.0
  transition_width: 0.08
mcts:
  exploration: 1.4142135623730951
  depth: 2
  discount: 0.95
  simulations_per_action: 5
  leaf_value: 0.0
  seed: 0
reward:
  lambda_fuel: 0.02
  lambda_trans: 0.005
  mach_max: 1.8
  mach_min: 0.4
  k_accel: 0.66
  k_decel: 0.49
greedy:
  objective: jacq
aircraft:
  name: F-16
  wing_area_ft2: 300.0
  mean_chord_ft: 11.32
  zero_fuel_weight_lb: 17630.0
  inertia_slug_ft2:
    ixx: 9496.0
    iyy: 55814.0
    izz: 63100.0
    ixz: -982.0
  load_limits_g:
    max: 9.0
    min: -3.0
  stabilator_limit_rad: 0.436
mean_coefficients:
  aircraft: A-7
  theta:
    t29: -0.023
    t30: -0.81
    t31: -7.033
    t32: -1.032
    t33: 0.502
    t34: 8.007
    t35: 1.215
    t36: 17.15
    t37: -1.278
    t38: -1.969
