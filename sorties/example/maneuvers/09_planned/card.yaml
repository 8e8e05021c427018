index: 9
kind: planned
k: 6
total: 7
maneuver:
  mach: 0.5
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 3.0
  g_min: -1.0
expected_duration_s: 19.0
expected_fuel_lb: 10.464096815446727
rationale: "mcts: J_acq 2.52e-05 (rank 1/136), Q 6.52, N 335, 10 lb; repeat (flown\
  \ 5x before): expected \u0394U 0.265, value 6.52 vs best new card M0.50_up0.5_dn0.5_pk2_mn-1:\
  \ \u0394U 0.262, value 5.24"
