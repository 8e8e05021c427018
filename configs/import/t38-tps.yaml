# Import map: USAF Test Pilot School T-38 rollercoaster time histories (facts.md section 5;
# ../shared/data/Rollercoasters_20240821.csv). `ftplan import CSV DIR --map THIS`.
#
# channels: ftplan channel -> the CSV column it comes from (a list is summed), the column's
# unit (the unit names of configs/xplane.yaml) and whether a sensor bias is removed. A bias is
# the mean of the first `bias_rows` rows of the file (steady flight before the first event;
# the published analysis does the same), subtracted from every row.
name: T-38A TPS rollercoasters (5 Hz, Delta_Irig time, EVENT tags)
time: {column: Delta_Irig, unit: s}
event:
  column: EVENT
  # "all tagged rollercoaster events" when --events is not given: events with at least
  # min_rows rows whose Nz spans at least min_nz_span_g (keeps 2, 7, 12, 20, 23; drops 8)
  min_rows: 100
  min_nz_span_g: 1.0
bias_rows: 10
channels:
  mach: {column: MACH_IC, unit: "-"}
  alpha_rad: {column: AOA, unit: deg}
  de_rad: {column: STAB_POS, unit: deg}
  nz_g: {column: NZ_NORMAL_ACCEL, unit: g}
  vtrue_fps: {column: ADC_TRUE_AIRSPEED, unit: kt}
  alt_ft: {column: PRESS_ALT_IC, unit: ft}
  p_rads: {column: EGI_ROLL_RATE_P, unit: deg/s, remove_bias: true}
  q_rads: {column: EGI_PITCH_RATE_Q, unit: deg/s, remove_bias: true}
  r_rads: {column: EGI_YAW_RATE_R, unit: deg/s, remove_bias: true}
  fuel_left_lb: {column: EED_LEFT_FUEL_QTY, unit: lb}
  fuel_right_lb: {column: EED_RIGHT_FUEL_QTY, unit: lb}
  fuel_lb: {column: [EED_LEFT_FUEL_QTY, EED_RIGHT_FUEL_QTY], unit: lb}
  fuel_flow_pps: {column: [EED_LEFT_ENGINE_FUEL_FLOW, EED_RIGHT_ENGINE_FUEL_FLOW], unit: lb/h}
# rho from the density altitude h_d = h_p + ft_per_kelvin (T - T_ISA(h_p)) and the ISA density
# at h_d (h_p = the alt_ft channel); qbar = rho V^2 / 2 with V = vtrue_fps.
density:
  method: density_altitude
  temperature_column: AMB_AIR_TEMP_C
  temperature_unit: degC
  ft_per_kelvin: 120.0
qbar: {method: half_rho_v2}

# Settings for a sortie made from this import, deep-merged over configs/ftplan.yaml. The
# baseline cards are replaced by the imported events themselves.
settings:
  aircraft: aircraft/t38.yaml
  # ftplan: zero prior mean (configs/zero_mean.yaml says why); the A-7 Morelli mean was
  # measured too (leave-one-event-out, docs/t38-validation.md)
  mean_coefficients: zero_mean.yaml
  flight:
    reference_altitude_ft: 20000.0   # ftplan: the middle of the events' 9,000-31,000 ft
    initial_fuel_lb: 2900.0          # ftplan: about what the first event started with
  action_space:                      # ftplan: porpoises like the ones flown, inside limits
    mach: [0.5, 0.6, 0.7, 0.8, 0.9]
    g_peak: [2.0, 2.5, 3.0]
    g_min: [0.0, 0.5]
    gdot_up: [0.5, 1.0]
    gdot_down: [-0.5, -1.0]
    prune: []
  fixed_card:
    - {mach: 0.6, gdot_up: 0.5, gdot_down: -0.5, g_peak: 2.0, g_min: 0.0}
  evaluation_grid:
    mach: {start: 0.5, stop: 0.9, step: 0.1}
    alpha_deg: {start: 0.0, stop: 12.0, step: 2.0}
    q_deg_s: {start: -6.0, stop: 6.0, step: 3.0}
  gp:
    # 2,232 samples at 5 Hz: hyperparameters from an even stride of 500 (the posterior uses
    # all); sigma_n^2 is fitted too, since Cm from a differentiated pitch rate has a noise
    # level nobody measured (the F-16 stand-in's 1e-4 is the start of the search).
    max_fit_points: 500
    fit_noise: true
    # ftplan (issue 22): the trim-referenced equation-error trend integrated out (belief/trend.py),
    # noise sigma_n^2 (300 psf / qbar)^2 held at or above the trend's residual (belief/noise.py),
    # trained on every 5th sample (1 s apart: the SG derivative's error is correlated over 0.8 s).
    # Chosen by nested leave-one-event-out (docs/t38-validation.md): in all five folds against
    # constant noise and Mach terms; in 3 of 5 against trim_qs (the elevator-schedule basis),
    # in 5 of 5 against the speed term (trend_mach_increment). Round 4: the trend's coefficients
    # by its own weighted least squares, covariance propagated, the Matern on the residual
    # (belief/wlstrend.py), chosen over the joint fit in 5 of 5 inner selections. Round 5: its
    # covariance with the leave-one-maneuver-out jackknife (belief/clustercov.py), chosen in 3 of
    # 5 outer folds with the Cm_alpha, Cm_qhat < 0 gate (the joint fit in the other 2). Round 6:
    # the gate in every fit (trend_gate): a least-squares trend that is not an aircraft's is
    # never used, the joint trend kept (on all five events, Cm_qhat = +1.46: the joint trend).
    trend: trim
    trend_fit: wls
    trend_cov: maneuver
    trend_gate: true
    noise_model: qbar
    noise_qbar_ref_psf: 300.0
    noise_floor_from_trend: true
    train_stride: 5
    # the stand-in's Mach warp and noise floor (issue 22) are not validated on these events:
    # the T-38 keeps the values its validation was measured with; the broad kernel part was
    # tested on them and lost (nested selection chose it in 1 of 5 folds; fitted anyway it is
    # worse on events 7 and 23 and on zeta_sp, docs/t38-validation.md round 7)
    mach_warp: none
    noise_variance_floor: 1.0e-6
    broad: none
  reward:
    mach_min: 0.4
    mach_max: 0.95
