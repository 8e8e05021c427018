# -0.01 is about one degree of stabilator (Cm_de ~ -0.55/rad) at every state.
name: cm0-minus
role: development
description: Cm offset -0.01 everywhere (nose-down)
cm0_offset: -0.01
