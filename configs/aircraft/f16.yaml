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
