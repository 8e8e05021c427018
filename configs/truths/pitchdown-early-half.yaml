# The transonic pitch-down 0.1 Mach earlier at half strength, with pitch damping x1.3 (the first
# variant issue 22 describes; its results are published there, so it is a development member).
name: pitchdown-early-half
role: development
description: Cma_M 0.1 Mach earlier at half strength, Cmq x1.3
cma_mach_shift: -0.1
cma_mach_scale: 0.5
cmq_scale: 1.3
