index: 8
kind: planned
k: 5
total: 7
maneuver:
  mach: 0.5
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 3.0
  g_min: -1.0
expected_duration_s: 19.0
expected_fuel_lb: 10.257424841495679
rationale: 'mcts: J_acq 2.67e-05 (rank 1/136), Q 6.29, N 314, 10 lb; runner-up M0.50_up0.5_dn0.5_pk2_mn-1:
  J_acq 2.64e-05 (rank 2/136), Q 5.07, N 68, 8 lb'
