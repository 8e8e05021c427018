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
expected_fuel_lb: 54.71182370741216
rationale: 'mcts: J_acq 4.74e-05 (rank 1/136), Q 4.96, N 204, 55 lb; runner-up M0.50_up0.5_dn0.5_pk2_mn-1:
  J_acq 4.4e-05 (rank 2/136), Q 4.48, N 47, 53 lb'
