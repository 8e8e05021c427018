# Measurement only: never fly it while choosing a change.
name: cmde-minus20
role: measurement
description: stabilator effectiveness x0.8 (CmDh about its de = 0 column)
cmde_scale: 0.8
