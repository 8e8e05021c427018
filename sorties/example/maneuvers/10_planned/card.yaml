index: 10
kind: planned
k: 7
total: 7
maneuver:
  mach: 0.5
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 3.0
  g_min: -1.0
expected_duration_s: 19.0
expected_fuel_lb: 9.682098815413449
rationale: "mcts: J_acq 2.38e-05 (rank 1/136), Q 6.82, N 311, 10 lb; repeat (flown\
  \ 6x before): expected \u0394U 0.25, value 6.82 vs best new card M0.50_up0.5_dn0.5_pk2_mn-1:\
  \ \u0394U 0.247, value 5.4"
