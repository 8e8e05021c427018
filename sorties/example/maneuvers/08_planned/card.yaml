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
rationale: "mcts: J_acq 2.67e-05 (rank 1/136), Q 6.29, N 314, 10 lb; repeat (flown\
  \ 4x before): expected \u0394U 0.28, value 6.29 vs best new card M0.50_up0.5_dn0.5_pk2_mn-1:\
  \ \u0394U 0.277, value 5.07"
