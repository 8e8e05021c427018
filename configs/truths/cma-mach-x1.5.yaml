# Measurement only: never fly it while choosing a change.
name: cma-mach-x1.5
role: measurement
description: transonic Cma_M increment x1.5 (pitch-down -1.44 at M1.0)
cma_mach_scale: 1.5
