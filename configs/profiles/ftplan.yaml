# ftplan's improvements over the paper, deep-merged over configs/ftplan.yaml (same keys, same
# validation). Each knob's paper value and meaning is in the base file; why it changes, here.
gp:
  scaling: envelope                 # fixed ranges from the aircraft, not the baseline's min-max
  optimizer: map-lbfgsb             # analytic gradients, L-BFGS-B (belief/hyper.py)
  fit_noise: true                   # sigma_n^2 estimated, with a floor
  noise_variance_floor: 1.0e-6
  length_scale_prior: dim_scaled_lognormal
  signal_variance_prior_sd: 1.0
  noise_prior: true
  restarts: 2
  length_scale_bounds: [0.025, 100.0]  # BoTorch's lower bound with this prior
  refit: every_update               # warm-started MAP refit after every update
  # Mach, and qbar (at one altitude a proxy for Mach): Cm's pitch-down grows over ~0.1 Mach in
  # the transonic range (the stand-in's Cma_M: +0.10 at M0.8, -0.33 at M0.9, -0.96 at M1.0), a
  # change a baseline at M0.5/0.7/0.9 cannot show. With the generic prior (median ~12 scaled
  # units) the fit chose a Mach-smooth model and was overconfident off the flown Mach numbers
  # (baseline 2-sigma coverage 0.65; M0.8 slice 0.10, M1.0 0.22). Median 0.15 scaled units
  # (0.1 Mach, 180 psf) with sd 0.25 of log: chosen among four variants on the baseline data of
  # seeds 10-13 (not the campaign's seeds 0-7): coverage 0.99, true RMSE 0.0256 vs 0.0282.
  length_scale_prior_overrides:
    mach: [0.15, 0.25]
    qbar_psf: [0.15, 0.25]
  # A refit is warm-started from the previous update's optimum and moves at most 3 L-BFGS-B
  # iterations (~7 evaluations); the next update goes on from there. bench fit at n = 1000:
  # 0.90 s and a log posterior 0.04 (of ~3150) short of the uncapped refit's 1.50 s.
  refit_max_iterations: 3
  # Refit once n has grown 25% since the last refit (issue 9): a 1500-lb sortie flies 20-60
  # cards and n grows from ~240 to ~2,500, so ~10 refits instead of one per card; between them
  # the posterior is conditioned exactly with the hyperparameters held. Its cost in true RMSE and
  # 2-sigma coverage is measured in docs/planning-experiment.md.
  refit_growth: 0.25
  # A refit fits the hyperparameters on at most 300 points, an even stride through the data (the
  # posterior still conditions on all of them). In the 1500-lb sorties true RMSE drifted up late
  # (greedy 0.0095 -> 0.013) at the refit updates alone (seeds 0-7, all policies, n > 600:
  # +0.0002 to +0.0005 per refit, ~0 or less per update between them): n grows to ~2,500 with
  # 5 Hz samples of a cheap card flown again and again, and the all-data MAP, priors outweighed,
  # shortened the alpha length scale (1.0 -> 0.83) and stretched Mach's and qbar's (0.31 ->
  # 0.70), which extrapolate worse into the 79% of the grid no card reaches. 300 points (~the
  # baseline's 240) keep the priors' weight. Chosen on seeds 20-23 (1500 lb, end true RMSE greedy
  # 0.0140 -> 0.0112, mcts 0.0121 -> 0.0097; 2-sigma coverage 0.86 -> 0.91, 0.85 -> 0.90;
  # count-limited no worse), confirmed on seeds 0-2 (greedy 0.0135 -> 0.0103, mcts 0.0100 ->
  # 0.0073) and by refitting seeds 0-7's flown data offline (docs/planning-experiment.md,
  # round 4). A refit at n = 2,300: 4.1 s -> 0.4 s.
  max_fit_points: 300
cost_model:                         # issue 8: predict what the aircraft really does and burns
  fuel_flow: power                  # flow follows thrust demand: climb at constant Mach, g
  engine_lag_s: 2.0                 # the stand-in's flow trails throttle by ~2 s (spool-up)
  max_fuel_flow_pps: 11.0           # F100 full afterburner at 15,000 ft (stand-in: 9-12 lb/s)
  transition: energy                # fitted on the sortie's flown transitions
  # a card ending in a sink (-60 to -140 ft/s after 1.5 g/s porpoises) costs a same-Mach
  # transition 9-17 lb where the 4-term model said 5-9: the pull-out sinks further and climbs
  # back at constant Mach (lb per 1e6 lb ft/s).
  transition_sink_prior: 5.0
  # A deceleration costs about the same whatever the Mach (idle, then the spool back up: 1.0 ->
  # 0.8 flew 8.3 lb, 0.6 -> 0.5 5.9), which the settle term (s of level flow at the target)
  # cannot say: fitted to both, it priced the 2.4-3.8 lb same-Mach transitions at 5-6 lb. A
  # constant per deceleration takes that part off it. Priors (k_gain, k_settle, k_shed, sink,
  # slow): NNLS on the 252 flown transitions of the count-limited campaign on seeds 20-26 (not
  # the experiment's 0-7), each weighed by 1/flown as the target is a relative error; k_coast
  # stays at the random-card sweep's 4.5, as these cards hardly climb at their end (coast
  # feature <= 2.6 against a typical 50) and their fit (13) says nothing of a zoom. Prior
  # weight 3 typical transitions per coefficient (replayed refits on seeds 20-26, adaptive
  # median: weight 1 16-19%, 3 11-13%). Campaign fuel |err| median / p90, before -> after:
  # seeds 20-27 fixed 9.6/30 -> 8.0/27%, greedy 20.6/38 -> 14.5/29, lookahead 17.6/36 ->
  # 12.2/26, MCTS 17.6/36 -> 12.4/31; confirmed on seeds 0-7: fixed 9.3/36 -> 8.8/31, greedy
  # 16.1/28 -> 9.5/24, lookahead 18.7/32 -> 12.0/27, MCTS 18.9/33 -> 12.0/24. True RMSE within
  # 2% (MCTS 2% better on 20-27), 2-sigma coverage within 0.003, on both seed sets.
  transition_slow_prior: 3.9
  transition_prior: [0.70, 4.5, 1.5, 0.023]
  transition_prior_weight: 3.0
  lift: mach_linear                 # stand-in lift slope 3.9/rad at M0.5-0.8, 4.4 at M1.0
  synthesis: climb                  # the pull-up climbs 300-8,000 ft; de follows the g
  # causal q: with np.gradient the synthesized pull (and the schedule's de) began a sample before
  # the aircraft's; backward differences cut the synthesized-vs-flown RMS de of the 168 adaptive
  # cards of the 8-run campaign's replay from 1.19 to 1.07 deg (fixed card 0.52 either way)
  alpha_rate: backward
  refit: true                       # every flown card sharpens the cost models
feasibility:                        # issue 8: which cards the aircraft cannot fly as written
  prune: true                       # pitch authority from the documented control law + fitted models
  # a g target flown within 0.1 g is flown as written (a flight-test card's tolerance); the
  # model's available g at M0.5 is within ~0.1 g of the stand-in's (2.94-3.23 g predicted
  # over a campaign's refits, 2.98-3.07 g flown with the stick on its stop at ~4,650 lb)
  tolerance_g: 0.1
action_space:
  # the paper's hand-pruned M0.5 / 4 g (Sec. IV-D) is left to the feasibility model, which
  # prunes it from the flown data (full aft stick holds ~3.1 g at M0.5) and says why
  prune: []

# --- planning (issue 9; docs/planning-experiment.md has the sweep and the campaign)
reward:
  # fuel on the information term's scale: J_fuel = fuel / median candidate base fuel, so
  # lambda_fuel = 1 would price a median card's fuel like a median card's information. The
  # paper's scale (fuel / fuel in the tank, weight 0.02) is ~1e-3 of the information term.
  fuel_scale: median
  lambda_fuel: 1.0                 # sweep 0 / 0.25 / 1 (docs/planning-experiment.md): best true RMSE
greedy:
  objective: reward                # the same reward at depth 1: greedy vs lookahead isolates depth
mcts:
  depth: 3                         # d >= 3 needs progressive widening and a larger budget
  simulations: 4080                # 30 per action
  widening_alpha: 0.5              # ceil(sqrt(N + 1)) best actions by one-step reward
lookahead:
  depth: 2                         # exact over all 136^2 pairs
evaluation_grid:
  weights: uniform                 # "reachable" (12% of the 390 points) with lambda_fuel 1 made
                                   # every adaptive policy fly the cheapest card 60 times
                                   # (docs/planning-experiment.md): not the default
