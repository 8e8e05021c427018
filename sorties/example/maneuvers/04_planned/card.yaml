index: 4
kind: planned
k: 1
total: 7
maneuver:
  mach: 0.5
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 3.0
  g_min: -1.0
expected_duration_s: 19.0
expected_fuel_lb: 68.39564496462252
rationale: 'mcts: J_acq 5.01e-05 (rank 1/136), Q 5.59, N 297, 68 lb; runner-up M0.50_up1.5_dn0.5_pk3_mn-1:
  J_acq 4.61e-05 (rank 3/136), Q 4.95, N 52, 66 lb'
