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
expected_fuel_lb: 55.4010993888058
rationale: 'mcts: J_acq 3.76e-05 (rank 1/136), Q 4.13, N 79, 55 lb; runner-up M0.50_up0.5_dn1.5_pk3_mn-1:
  J_acq 3.47e-05 (rank 3/136), Q 3.85, N 29, 53 lb'
