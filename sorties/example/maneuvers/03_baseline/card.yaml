index: 3
kind: baseline
k: 3
total: 3
maneuver:
  mach: 0.9
  gdot_up: 0.5
  gdot_down: -0.5
  g_peak: 2.0
  g_min: -1.0
expected_duration_s: 15.0
expected_fuel_lb: null
rationale: 'baseline: shared initialisation of the GP (Sec. IV-A)'
