# Northrop T-38A Talon, as used with the USAF TPS rollercoaster data (facts.md section 5).
# Geometry and mass: Shepherd, Jorris & Gray, "Limited aerodynamic system identification of
# the T-38A using SIDPAC", IEEE Aerospace Conf. 2010.
name: T-38A
wing_area_ft2: 170.0
mean_chord_ft: 7.79
induced_drag_k: 0.106         # 1 / (pi e AR): AR = 25.25^2 / 170 = 3.75, Oswald e = 0.8 (the drag fuel-flow form)
zero_fuel_weight_lb: 8750.0   # operating weight; weight = this + fuel on board (left + right)
inertia_slug_ft2:             # zero-fuel values; the fuel's part is added per sample:
  ixx: 1553.6
  iyy: 28333.72
  izz: 29266.0
  ixz: 47.25
fuel_inertia: t38a-sidpac-2010  # ftplan/inertia.py: Shepherd et al. (2010) fuel terms in WFL, WFR
load_limits_g:                # T-38A symmetric flight limits (flight manual, clean): +7.33 / -3.0 g
  max: 7.33
  min: -3.0
# ftplan: not in the data source. The rollercoasters used -6.6..0 deg; the T-38A stabilator
# travels further (order of +-15 deg); ftplan only uses this to clip synthesized trim.
stabilator_limit_rad: 0.26
# GP input scaling for `gp.scaling: envelope` (the ftplan profile; `ftplan import --profile
# ftplan`): fixed ranges from the aircraft, not from the data. ftplan: chosen to contain the
# five rollercoasters (M0.44-0.87, 9,000-31,000 ft) with margin; rates as the F-16's.
envelope:
  mach: [0.4, 0.95]
  altitude_ft: [5000.0, 35000.0]
  qbar_psf: [100.0, 900.0]
  p_rads: [-0.5, 0.5]
  q_rads: [-0.35, 0.35]
  r_rads: [-0.5, 0.5]
  alpha_rad: [-0.1, 0.3]
  de_rad: [-0.26, 0.26]       # = stabilator_limit_rad
limits:                       # card validation envelope (ftplan/limits.py, issue 10)
  nz_max_g: 7.33
  nz_min_g: -3.0
  mach_min: 0.4               # ftplan: below the slowest rollercoaster (M0.44) ...
  mach_max: 0.95              # ... and short of the transonic region no data cover
  altitude_min_ft: 5000.0     # ftplan: a test-block floor, not an aircraft limit
  altitude_max_ft: 40000.0    # ftplan: above the highest event (31,000 ft), below the ceiling
