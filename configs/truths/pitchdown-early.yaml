# The transonic pitch-down 0.1 Mach earlier at full strength (issue 22's second variant).
name: pitchdown-early
role: development
description: Cma_M 0.1 Mach earlier, full strength
cma_mach_shift: -0.1
