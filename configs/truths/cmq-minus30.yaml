# Measurement only: never fly it while choosing a change.
name: cmq-minus30
role: measurement
description: pitch damping Cmq x0.7
cmq_scale: 0.7
