index: 5
kind: planned
k: 2
total: 7
maneuver:
  mach: 0.5
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 3.0
  g_min: -1.0
expected_duration_s: 19.0
expected_fuel_lb: 9.534868913395172
rationale: "mcts: J_acq 3.52e-05 (rank 1/136), Q 5.93, N 251, 10 lb; repeat (flown\
  \ 1x before): expected \u0394U 0.37, value 5.93 vs best new card M0.50_up0.5_dn0.5_pk2_mn-1:\
  \ \u0394U 0.365, value 5.08"
