# Stand-in settings: the JSBSim F-16 flown by ftplan's automated pilot (ftplan/sim).
# All numbers are ftplan's own choices (none come from the paper); facts.md section 3
# describes the pilot loop these gains belong to.

pilot:
  # stick = s_ff(n_cmd) + s'(n_cmd) * (nz_kp*e + nz_ki*int(e) + nz_rate_ff*ndot_cmd), e = n_cmd - Nz
  nz_kp: 5.0
  nz_ki: 6.0
  nz_rate_ff: 0.45
  # throttle = thr_ff(n_cmd) + mach_kp*eM + mach_ki*int(eM), eM = M_target - M
  mach_kp: 40.0
  mach_ki: 20.0
  # transition / hold legs: altitude error -> climb-rate command -> flight-path -> Nz command
  altitude_gain: 0.15          # 1/s: ft/s of climb commanded per ft of altitude error
  max_climb_fps: 120.0         # ~7,000 ft/min
  flight_path_gain: 0.8        # 1/s
  transition_nz_limits: [0.0, 2.5]
  bank_gain: 2.0               # wing leveller: aileron command per rad of bank

transition:
  mach_tolerance: 0.005        # |M - M_card| to call the leg stable
  altitude_tolerance_ft: 150.0
  climb_tolerance_fps: 8.0
  nz_tolerance_g: 0.05
  stable_s: 3.0                # all tolerances held this long
  time_limit_s: 400.0          # give up and report after this much simulated time

feasibility:
  peak_tolerance_g: 0.15       # in flight: missing g_peak or g_min by more than this is reported

# Seeded execution noise, drawn once per porpoise (all zero = perfect pilot).
execution_noise:
  onset_delay_s: 0.15          # half-normal scale of the late start of the pull-up
  peak_g_error: 0.04           # std of the fractional over/undershoot of g_peak and g_min excursions
  rate_error: 0.06             # std of the fractional error of the pull-up / push-over rates
  mach_hold_error: 0.004       # std of the Mach offset the pilot holds through the porpoise
