index: 6
kind: planned
k: 3
total: 7
maneuver:
  mach: 0.5
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 3.0
  g_min: -1.0
expected_duration_s: 19.0
expected_fuel_lb: 9.4237323152837
rationale: "mcts: J_acq 3.16e-05 (rank 1/136), Q 6.15, N 266, 9 lb; repeat (flown\
  \ 2x before): expected \u0394U 0.331, value 6.15 vs best new card M0.50_up0.5_dn0.5_pk2_mn-1:\
  \ \u0394U 0.328, value 5.13"
