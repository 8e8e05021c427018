# The program's spec (ftplan/evaluation/spec.py): when the model of Cm is good enough to sign
# off. Both parts are on the belief alone (no truth), so they apply in flight test as on the
# stand-in. `ftplan program new PROG --spec FILE` snapshots the file into PROG/spec.yaml.
#
# How these numbers were chosen (development seed 0 only; measurements use other seeds): two
# 4-sortie programs on the stand-in (ftplan profile, 7 planned cards a sortie), greedy and the
# fixed test-point matrix, with a spec that is never met. The Cm 2-sigma p90 levelled off at
# 0.026-0.031 for both from the first sortie on (the M1.0 slice stays ~0.045): the level is the
# round number above that plateau. The bands are the round numbers the fixed matrix (the policy
# that flies every Mach by construction) met within 3 sorties (its Cm_alpha 0.144 -> 0.108 ->
# 0.084 1/rad, Cm_de 0.097 -> 0.066 -> 0.051 1/rad, Cm_qhat 2.7 -> 1.8 -> 1.5). They were not
# chosen on any adaptive policy's numbers (greedy's dev program stayed at Cm_de 0.10-0.11,
# Cm_qhat 2.1: it never left M0.5).
name: default
cm_2sigma:                 # the posterior 2 sigma of Cm over the reachable evaluation grid
  level: 0.035             # at most this (Cm units)
  statistic: p90           # max, or pNN: the NN-th percentile over the grid points
derivatives:               # 2-sigma half-widths at every Mach of the grid, 1 g trim line
  cm_alpha: 0.10           # 1/rad (null: not part of the spec)
  cm_de: 0.10              # 1/rad
  cm_qhat: 2.0             # dimensionless
