# No pitch-down at M0.9, the full one at M1.0 (issue 22's third variant): the stock Cma_M rows
# with the M0.9 value set to 0.
name: pitchdown-late
role: development
description: Cma_M 0 at M0.9, stock from M1.0
cma_mach_table: [[0.6, 0.0], [0.8, 0.0974], [0.9, 0.0], [1.0, -0.9626], [1.1, -0.848], [1.2, -0.7907]]
