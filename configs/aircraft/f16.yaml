# F-16 as modelled by JSBSim's aircraft/f16 (facts.md section 3).
name: F-16
wing_area_ft2: 300.0
mean_chord_ft: 11.32
zero_fuel_weight_lb: 17630.0 # JSBSim f16 as loaded (20,630 lb) minus its 3,000 lb default fuel; weight = this + fuel on board
inertia_slug_ft2:           # body axes, JSBSim f16.xml
  ixx: 9496.0
  iyy: 55814.0
  izz: 63100.0
  ixz: -982.0             # JSBSim sign convention as in f16.xml
load_limits_g:              # structural limits shown on the card's profile
  max: 9.0
  min: -3.0
stabilator_limit_rad: 0.436
induced_drag_k: 0.133       # 1 / (pi e AR): AR = 30^2 / 300 = 3.0, Oswald e = 0.8 (the drag fuel-flow form)
# Fixed physical ranges mapped to [0, 1] for the GP inputs (gp.scaling: envelope), so that a
# channel the baseline barely excites (rho, P, R) is not blown up by its tiny data span and
# the scaling does not move as data arrive. Covers the action space (M 0.5-1.0 at 15,000 ft,
# 2 to 4 g / -0.5 to -1 g) with margin; rho comes from the altitude band through the ISA.
envelope:
  mach: [0.4, 1.05]
  altitude_ft: [10000.0, 20000.0]
  qbar_psf: [100.0, 1300.0]
  p_rads: [-0.5, 0.5]
  q_rads: [-0.35, 0.35]
  r_rads: [-0.5, 0.5]
  alpha_rad: [-0.25, 0.35]
  de_rad: [-0.436, 0.436]           # the stabilator limit
# The pitch flight-control law shipped with the model (JSBSim aircraft/f16/f16.xml, channel
# "Pitch"), read off the file, not flown: ftplan/aero/authority.py inverts it for the stick a
# steady pull-up needs. The stick acts through a gain that falls with alpha, the FCS adds
# alpha feedback nose down, and its g-load PID adds kp times (stick term + pitch rate - g); the
# PID's integrator is frozen in flight (facts.md section 3), so only kp acts.
pitch_authority:
  stick_limits: [-1.0, 0.44]          # fcs/elevator-cmd-limiter clip (full aft, full forward)
  stick_gain_alpha_rad: [-0.5236, -0.5, 0.0, 0.5, 0.5236]  # fcs/elevator-scheduler table
  stick_gain: [0.0, 0.11, 1.0, 0.11, 0.0]
  alpha_gain: 1.0472                  # fcs/alpha-limiter-norm gain (per rad of alpha)
  loop_gain: 0.3                      # fcs/g-load-pid kp
  pitch_rate_gain: 6.2                # fcs/pitch-rate-norm gain (per rad/s)
  load_gain: 0.02                     # fcs/g-load-norm gain (per g)
limits:                     # ftplan/limits.py: cards outside these are refused at every command
  nz_max_g: 9.0             # = load_limits_g
  nz_min_g: -3.0
  mach_min: 0.2             # ftplan: JSBSim f16 below M0.2 at 15,000 ft is near the stall
  mach_max: 2.0             # F-16 clean, high altitude
  altitude_min_ft: 0.0
  altitude_max_ft: 50000.0  # F-16 service ceiling
  # telemetry plausibility (ftplan/telemetry/plausibility.py): beyond these a frame is not flight
  fuel_max_lb: 7500.0       # F-16C internal fuel ~7,000 lb (no external tanks on the stand-in)
  alpha_max_deg: 90.0
  rate_max_deg_s: 400.0
