# The program's spec (ftplan/evaluation/spec.py): when the model of Cm is good enough to sign
# off. Both parts are on the belief alone (no truth), so they apply in flight test as on the
# stand-in. `ftplan program new PROG --spec FILE` snapshots the file into PROG/spec.yaml.
name: default
cm_2sigma:                 # the posterior 2 sigma of Cm over the reachable evaluation grid
  level: 0.02              # at most this (Cm units)
  statistic: p90           # max, or pNN: the NN-th percentile over the grid points
derivatives:               # 2-sigma half-widths at every Mach of the grid, 1 g trim line
  cm_alpha: 0.5            # 1/rad (null: not part of the spec)
  cm_de: 0.5               # 1/rad
  cm_qhat: 20.0            # dimensionless
