index: 7
kind: planned
k: 4
total: 7
maneuver:
  mach: 0.5
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 3.0
  g_min: -1.0
expected_duration_s: 19.0
expected_fuel_lb: 9.513377433734908
rationale: "mcts: J_acq 2.93e-05 (rank 1/136), Q 6.25, N 242, 10 lb; repeat (flown\
  \ 3x before): expected \u0394U 0.307, value 6.25 vs best new card M0.50_up0.5_dn0.5_pk2_mn-1:\
  \ \u0394U 0.304, value 5.25"
