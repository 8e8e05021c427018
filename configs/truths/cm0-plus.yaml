# Measurement only: never fly it while choosing a change. +0.01 is about one degree of
# stabilator at every state.
name: cm0-plus
role: measurement
description: Cm offset +0.01 everywhere (nose-up)
cm0_offset: 0.01
